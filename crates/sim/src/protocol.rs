//! The paper's track protocol (seed paper §V, Table I; docs/design.md §7.1), simulated: 46 training
//! tracks (city, residential, road; ≈ 13.8 km, 17 372 frames, `hdl64-cut`), 4 test tracks (city,
//! residential, residential, road; ≈ 2.24 km, 2 673 frames — the frame counts of KITTI drives
//! 0117, 0064, 09_30 0020 and 09_29 0004), and the validation circuit (≈ 9 km, 23 677 frames,
//! `ibeo-lux-x5`). Each track's length and frame count are fixed here; the simulator picks the
//! cruise speed that drives it in that time. `quick` keeps the test tracks whole (the paper's
//! tracks, the same drives as at paper scale: their figures are comparable), scales the training
//! tracks by 0.35 and the validation circuit by 0.25 ([`Factors`]).

use crate::error::{Error, Result};
use crate::rng::Rng;
use crate::sensor::SensorPreset;
use crate::track::TrackSpec;
use crate::world::WorldKind;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Quick,
    Paper,
}

/// How much of the paper's length and frames each split gets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Factors {
    pub train: f64,
    pub test: f64,
    pub validation: f64,
}

impl Factors {
    /// The same factor for every split.
    pub fn uniform(f: f64) -> Factors {
        Factors { train: f, test: f, validation: f }
    }
}

impl Scale {
    pub fn factors(self) -> Factors {
        match self {
            Scale::Quick => Factors { train: 0.6, test: 1.0, validation: 0.25 },
            Scale::Paper => Factors::uniform(1.0),
        }
    }
}

impl std::str::FromStr for Scale {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "quick" => Ok(Scale::Quick),
            "paper" => Ok(Scale::Paper),
            _ => Err(Error::Unknown { field: "scale", value: s.to_string(), expected: "quick, paper" }),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Split {
    Train,
    Test,
    Validation,
}

impl Split {
    pub fn name(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Test => "test",
            Split::Validation => "validation",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct ProtocolTrack {
    pub split: Split,
    pub spec: TrackSpec,
    /// The frame count the protocol aims for.
    pub target_frames: usize,
}

pub const TRAIN_TRACKS: usize = 46;
pub const TRAIN_LENGTH_M: f64 = 13_800.0;
pub const TRAIN_FRAMES: usize = 17_372;
/// Test tracks: world, length (m), frames (KITTI 0117, 0064, 09_30 0020, 09_29 0004).
pub const TEST_TRACKS: [(WorldKind, f64, usize); 4] = [
    (WorldKind::City, 500.0, 660),
    (WorldKind::Residential, 450.0, 570),
    (WorldKind::Residential, 900.0, 1104),
    (WorldKind::Road, 390.0, 339),
];
pub const VALIDATION_LENGTH_M: f64 = 9_000.0;
pub const VALIDATION_FRAMES: usize = 23_677;

/// The 51 tracks of the protocol at `scale`, training first, for a master seed.
pub fn paper_protocol(scale: Scale, seed: u64) -> Result<Vec<ProtocolTrack>> {
    scaled_protocol(scale.factors(), seed)
}

/// The 51 tracks of the protocol with each split's lengths and frames scaled by `factors`.
pub fn scaled_protocol(factors: Factors, seed: u64) -> Result<Vec<ProtocolTrack>> {
    let f = factors.train;
    let mut rng = Rng::new(seed).fork("protocol");
    let mut out = Vec::new();
    // Training: 18 city, 18 residential, 10 road, shuffled; log-normal lengths normalised to
    // the total; frames shared in proportion to length over a typical speed of each kind.
    let mut kinds: Vec<WorldKind> = std::iter::repeat_n(WorldKind::City, 18)
        .chain(std::iter::repeat_n(WorldKind::Residential, 18))
        .chain(std::iter::repeat_n(WorldKind::Road, 10))
        .collect();
    for i in (1..kinds.len()).rev() {
        kinds.swap(i, rng.below(i + 1));
    }
    let raw: Vec<f64> = (0..TRAIN_TRACKS).map(|_| (0.6 * rng.normal()).exp().max(0.25)).collect();
    let total: f64 = raw.iter().sum();
    let lengths: Vec<f64> = raw.iter().map(|r| r / total * TRAIN_LENGTH_M).collect();
    let speed = |k: WorldKind| match k {
        WorldKind::Road => 11.0,
        WorldKind::Residential => 8.0,
        _ => 7.0,
    };
    let times: Vec<f64> = lengths.iter().zip(&kinds).map(|(l, &k)| l / speed(k)).collect();
    let time_total: f64 = times.iter().sum();
    for i in 0..TRAIN_TRACKS {
        let frames = ((times[i] / time_total * TRAIN_FRAMES as f64) * f).round().max(20.0) as usize;
        out.push(track(
            Split::Train,
            i,
            kinds[i],
            SensorPreset::Hdl64Cut,
            (lengths[i] * f).max(15.0),
            frames,
            10.0,
            seed,
        )?);
    }
    let f = factors.test;
    for (i, &(kind, len, frames)) in TEST_TRACKS.iter().enumerate() {
        let frames = (frames as f64 * f).round() as usize;
        out.push(track(Split::Test, i, kind, SensorPreset::Hdl64Cut, len * f, frames, 10.0, seed)?);
    }
    let f = factors.validation;
    let frames = (VALIDATION_FRAMES as f64 * f).round() as usize;
    out.push(track(
        Split::Validation,
        0,
        WorldKind::Circuit,
        SensorPreset::IbeoLuxX5,
        VALIDATION_LENGTH_M * f,
        frames,
        12.5,
        seed,
    )?);
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn track(
    split: Split,
    i: usize,
    kind: WorldKind,
    sensor: SensorPreset,
    length_m: f64,
    frames: usize,
    rate_hz: f64,
    seed: u64,
) -> Result<ProtocolTrack> {
    let name = format!("{}-{:02}-{}", split.name(), i + 1, kind.name());
    // 52 bits: exact in TOML (signed 64-bit), JSON and f64.
    let track_seed = Rng::new(seed).fork(&name).next_u64() >> 12;
    let spec = TrackSpec::new(&name, kind, sensor, length_m, track_seed, Some(frames as f64 / rate_hz))?;
    Ok(ProtocolTrack { split, spec, target_frames: frames })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn protocol_totals_match_the_paper_table() {
        let p = paper_protocol(Scale::Paper, 1).unwrap();
        assert_eq!(p.len(), 51);
        let sum = |s: Split| -> (f64, usize) {
            p.iter().filter(|t| t.split == s).fold((0.0, 0), |a, t| (a.0 + t.spec.length_m, a.1 + t.target_frames))
        };
        let (l, f) = sum(Split::Train);
        assert!((l - 13_800.0).abs() < 1.0 && (f as i64 - 17_372).abs() < 30, "{l} {f}");
        assert_eq!(sum(Split::Test), (2240.0, 2673));
        assert_eq!(sum(Split::Validation), (9000.0, 23_677));
        let kinds: Vec<_> = p.iter().filter(|t| t.split == Split::Test).map(|t| t.spec.world).collect();
        assert_eq!(kinds, [WorldKind::City, WorldKind::Residential, WorldKind::Residential, WorldKind::Road]);
        assert_eq!(
            "huge".parse::<Scale>().unwrap_err().to_string(),
            "unknown scale `huge` (expected one of: quick, paper)"
        );
    }

    #[test]
    fn quick_scale_keeps_the_paper_test_tracks() {
        let (quick, paper) = (paper_protocol(Scale::Quick, 1).unwrap(), paper_protocol(Scale::Paper, 1).unwrap());
        let test = |p: &[ProtocolTrack]| p.iter().filter(|t| t.split == Split::Test).cloned().collect::<Vec<_>>();
        assert_eq!(test(&quick), test(&paper));
        let frames =
            |p: &[ProtocolTrack], s: Split| p.iter().filter(|t| t.split == s).map(|t| t.target_frames).sum::<usize>();
        assert!((frames(&quick, Split::Train) as f64 - 0.6 * 17_372.0).abs() < 60.0);
        assert_eq!(frames(&quick, Split::Validation), 5919);
    }
}
