//! Where the study keeps what: the directories of one experiment's output.

use std::path::{Path, PathBuf};

use slamcorr_report::Module;
use slamcorr_sim::ProtocolTrack;

/// Paths of one experiment directory.
pub struct Paths {
    pub root: PathBuf,
}

impl Paths {
    pub fn new(root: &Path) -> Paths {
        Paths { root: root.to_path_buf() }
    }
    /// `tracks/<split>/<name>`: a simulated track directory.
    pub fn track(&self, t: &ProtocolTrack) -> PathBuf {
        self.track_by(t.split.name(), &t.spec.name)
    }
    pub fn track_by(&self, split: &str, name: &str) -> PathBuf {
        self.root.join("tracks").join(split).join(name)
    }
    /// `slam/<name>`: the SLAM run directory of a track.
    pub fn slam(&self, name: &str) -> PathBuf {
        self.root.join("slam").join(name)
    }
    /// `slam-deskew/<name>`: the SLAM run of a test track with de-skew.
    pub fn slam_deskew(&self, name: &str) -> PathBuf {
        self.root.join("slam-deskew").join(name)
    }
    /// `models/<module>`: a model with its `selection.json`.
    pub fn model(&self, m: Module) -> PathBuf {
        self.root.join("models").join(m.key())
    }
    /// `corrected/<name>/<module>.tum`.
    pub fn corrected(&self, name: &str, m: Module) -> PathBuf {
        self.root.join("corrected").join(name).join(format!("{}.tum", m.key()))
    }
    pub fn figures(&self) -> PathBuf {
        self.root.join("figures")
    }
    pub fn results(&self) -> PathBuf {
        self.root.join("results.json")
    }
    pub fn report(&self) -> PathBuf {
        self.root.join("report.md")
    }
}
