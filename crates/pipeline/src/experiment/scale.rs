//! The protocol of the study at a scale: `quick` and `paper` (the simulator's protocol,
//! `slamcorr_sim::paper_protocol`), and `tiny`, the test suite's (4 training tracks and 2 test
//! tracks of the protocol at a tenth of their lengths, and a 120 m circuit).

use slamcorr_sim::{
    paper_protocol, scaled_protocol, Factors, ProtocolTrack, SensorPreset, Split, TrackSpec, WorldKind,
};

use crate::{bad_input, Result};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Tiny,
    Quick,
    Paper,
}

impl Scale {
    pub fn name(self) -> &'static str {
        match self {
            Scale::Tiny => "tiny",
            Scale::Quick => "quick",
            Scale::Paper => "paper",
        }
    }
}

impl std::str::FromStr for Scale {
    type Err = crate::Error;

    fn from_str(s: &str) -> Result<Scale> {
        Ok(match s {
            "tiny" => Scale::Tiny,
            "quick" => Scale::Quick,
            "paper" => Scale::Paper,
            _ => bad_input!("scale {s:?}: expected quick or paper"),
        })
    }
}

/// The tracks of the protocol at `scale`.
pub fn protocol(scale: Scale, seed: u64) -> Result<Vec<ProtocolTrack>> {
    match scale {
        Scale::Quick => Ok(paper_protocol(slamcorr_sim::Scale::Quick, seed)?),
        Scale::Paper => Ok(paper_protocol(slamcorr_sim::Scale::Paper, seed)?),
        Scale::Tiny => {
            let all = scaled_protocol(Factors::uniform(0.1), seed)?;
            let mut out: Vec<ProtocolTrack> = all.iter().filter(|t| t.split == Split::Train).take(4).cloned().collect();
            out.extend(all.iter().filter(|t| t.split == Split::Test).take(2).cloned());
            let spec = TrackSpec::new(
                "validation-01-circuit",
                WorldKind::Circuit,
                SensorPreset::IbeoLuxX5,
                120.0,
                seed,
                None,
            )?;
            out.push(ProtocolTrack { split: Split::Validation, spec, target_frames: 0 });
            Ok(out)
        }
    }
}
