//! The numbers of an experiment (docs/design.md §7): what `results.json` holds and `report.md` shows.
//! Everything is plain serde data so a report can be regenerated from the JSON alone.
//!
//! Layout: `tracks.<name>.<module>` is the module's [`Evaluation`] on the track (SI units, named
//! in the fields: `lin.mae_m`, `rot.nrmse_pct`, `rpe.trans_m.rmse`, ...; the relative fields are
//! against the raw SLAM); `track_info.<name>` (split, frames, length); `parameters` (Table VI
//! analogue); `sections` (KITTI, Freiburg, laser logs), `real.<log>.<module>` (the laser logs' frame and
//! relation errors) and `notes`. The report converts to centimetres and
//! degrees when it prints.

use serde::{Deserialize, Serialize};
use slamcorr_metrics::Evaluation;
use std::collections::BTreeMap;

/// The `format_version` of `results.json` written by this version (2: the metrics'
/// [`Evaluation`] per module, SI units; 1 had cm / degree blocks).
pub const RESULTS_FORMAT_VERSION: u32 = 2;

/// The rows of the paper's tables: the raw SLAM, the three correction modules and the baselines,
/// and the SLAM run again with de-skew (`[motion] deskew`, simulated tracks: the alternative to
/// learning the motion distortion, docs/design.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Module {
    Slam,
    Deskew,
    Ds,
    Ml,
    Dsml,
    Bias,
    Ridge,
}

impl Module {
    pub const ALL: [Module; 7] =
        [Module::Slam, Module::Deskew, Module::Ds, Module::Ml, Module::Dsml, Module::Bias, Module::Ridge];

    /// The rows that a model makes (all but the SLAM's own runs).
    pub fn is_learned(self) -> bool {
        !matches!(self, Module::Slam | Module::Deskew)
    }

    /// Key in `results.json`.
    pub fn key(self) -> &'static str {
        match self {
            Module::Slam => "slam",
            Module::Deskew => "deskew",
            Module::Ds => "ds",
            Module::Ml => "ml",
            Module::Dsml => "dsml",
            Module::Bias => "bias",
            Module::Ridge => "ridge",
        }
    }

    /// Row label in the paper's tables.
    pub fn label(self) -> &'static str {
        match self {
            Module::Slam => "SLAM",
            Module::Deskew => "SLAM de-skewed",
            Module::Ds => "+dS",
            Module::Ml => "+ML",
            Module::Dsml => "+dSML",
            Module::Bias => "bias",
            Module::Ridge => "ridge",
        }
    }

    pub fn from_key(key: &str) -> Option<Module> {
        Module::ALL.into_iter().find(|m| m.key() == key)
    }
}

/// What a track is.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackInfo {
    /// `test`, `validation`, or a section's own split name.
    pub split: String,
    pub frames: usize,
    pub length_m: f64,
    /// The paper table this track stands in for ("II" … "V", "VII"), if any.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub paper_table: Option<String>,
}

/// One row of the Table VI analogue.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub module: Module,
    /// `ensemble`, `bias` or `ridge`.
    pub kind: String,
    pub inputs: usize,
    pub n: usize,
    pub k: usize,
    /// Likelihood distributions in the inputs (0: none, 1: the frame's, 2: also the previous
    /// frame's).
    #[serde(default)]
    pub ml_frames: usize,
    pub hidden: usize,
    pub members: usize,
    /// How they were chosen.
    pub selection: String,
    /// The out-of-fold shrinkage gain per output (lin, rot), 1 = applied in full.
    #[serde(default)]
    pub gain: Vec<f64>,
}

/// A real-data section (KITTI, Freiburg): its own tracks, or the reason it was skipped.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Section {
    pub title: String,
    /// Set when the section was skipped (data missing): why.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub skipped: Option<String>,
    /// What was done (training / test split, models).
    pub description: String,
    pub tracks: BTreeMap<String, BTreeMap<Module, Evaluation>>,
    pub track_info: BTreeMap<String, TrackInfo>,
    /// Freiburg-style relation errors per log (the section's SLAM runs).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub relations: BTreeMap<String, RelationScores>,
    /// As [`Results::spread`], for this section's tracks.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub spread: SpreadByTrack,
}

/// Relation errors of one SLAM run (Kümmerle et al. 2009) beside the published ones.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RelationScores {
    pub relations: usize,
    pub unmatched: usize,
    pub trans_abs_mean_m: f64,
    pub trans_abs_std_m: f64,
    pub rot_abs_mean_deg: f64,
    pub rot_abs_std_deg: f64,
    /// Published absolute translational errors, "mean ± std" m: scan matching, GMapping, graph mapping.
    pub published: [String; 3],
}

/// Everything in `results.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Results {
    pub format_version: u32,
    /// `tiny`, `quick` or `paper`.
    pub scale: String,
    pub seed: u64,
    pub train_tracks: usize,
    pub train_frames: usize,
    pub tracks: BTreeMap<String, BTreeMap<Module, Evaluation>>,
    pub track_info: BTreeMap<String, TrackInfo>,
    pub parameters: Vec<Parameters>,
    pub sections: Vec<Section>,
    /// Seconds per stage (0 when it came from the cache).
    pub stage_seconds: BTreeMap<String, f64>,
    /// Figures written beside the report, relative to it.
    pub figures: Vec<String>,
    pub notes: Vec<String>,
    /// The laser-log section's numbers by log (`real.<log>.<module>.{lin,rot}.nrmse_pct`,
    /// `real.<log>.<module>.relations`); absent in files written before it existed, so the
    /// format version stays 2 (a reader of version 2 takes it as empty).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub real: BTreeMap<String, RealLog>,
    /// The calibration of each ensemble module's spread against the error left in the corrected
    /// frames, by track (`spread.<track>.<module>`); absent in files written before it existed
    /// (read as empty, the format version stays 2).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub spread: SpreadByTrack,
}

/// Spread calibrations by track and module.
pub type SpreadByTrack = BTreeMap<String, BTreeMap<Module, slamcorr_metrics::SpreadCalibration>>;

/// One laser log of the real-data leave-one-log-out section: how its reference associated with
/// the log's scans, and each estimate's frame errors and relation errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RealLog {
    /// Scans in the log.
    pub log_scans: usize,
    /// Reference poses associated with a scan of the log (by scan content).
    pub associated: usize,
    /// Associated scans left out for a stamp that steps back; frames = associated − this.
    pub backward_stamps: usize,
    pub frames: usize,
    /// By module key (`slam`, `ds`, …) and `dsml_sim` (the simulated protocol's +dSML model).
    #[serde(flatten)]
    pub modules: BTreeMap<String, RealScores>,
}

/// An estimate of a laser log: frame errors against the reference poses and relation errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RealScores {
    pub lin: slamcorr_metrics::LinearErrors,
    pub rot: slamcorr_metrics::AngularErrors,
    pub relations: RelationScores,
}
