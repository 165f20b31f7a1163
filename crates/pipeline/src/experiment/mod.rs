//! The paper's study end to end (docs/design.md §7): simulate the protocol → SLAM on every track → train
//! +dS, +ML, +dSML and the baselines on the training tracks only (model selection by CV) →
//! correct and score the test tracks and the validation circuit → the real-data sections (KITTI,
//! Freiburg, the laser logs leave-one-log-out) → `report.md`, `results.json`, `figures/`. No test or validation frame is seen
//! before evaluation.
//!
//! Stages 1–3 and the real-data models and runs are cached ([`cache`]) under a key of their
//! inputs and configuration; a rerun redoes only what changed (or everything with `force`).
//! Correction, scoring and the report are redone every time (seconds). Every stage directory is
//! complete or not current ([`cache`]); the directory as a whole is complete once its
//! `manifest.toml` is written, last (`report`). Tracks and models run in
//! parallel on `jobs` threads ([`jobs`]); the results do not depend on it.

pub mod cache;
mod evaluate;
mod freiburg;
pub mod jobs;
mod kitti;
mod laser_logs;
pub mod paths;
mod report;
mod scale;
mod simulate;
mod slam;
mod train;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use slamcorr_report::{Module, Results};
use slamcorr_sim::Split;

pub use paths::Paths;
pub use report::{read_results, rewrite_report, write_figures, write_markdown};
pub use scale::Scale;

use crate::progress::Progress;
use crate::{bad_input, Error, Result};

/// What to run: the scale, where, and with which data and seed.
#[derive(Clone, Debug)]
pub struct ExperimentConfig {
    pub scale: Scale,
    pub out: PathBuf,
    /// Redo every stage even when its cached outputs match.
    pub force: bool,
    /// Tracks (or models) processed at once; the results do not depend on it.
    pub jobs: usize,
    /// The shared real data (KITTI, Freiburg) of the real-data sections.
    pub data: PathBuf,
    /// Seed of the protocol (worlds, drives, noise) and of the training.
    pub seed: u64,
}

/// What a run produced.
pub struct Outcome {
    pub results: Results,
    pub report: PathBuf,
    pub elapsed_s: f64,
}

/// Seconds of each stage, 0 for a stage served from the cache.
#[derive(Default)]
struct Clock(BTreeMap<String, f64>);

impl Clock {
    fn record(&mut self, stage: &str, started: Instant, worked: bool) {
        self.0.insert(stage.to_string(), if worked { started.elapsed().as_secs_f64() } else { 0.0 });
    }
}

/// Runs the study; see the module documentation.
pub fn run(cfg: &ExperimentConfig, progress: &dyn Progress) -> Result<Outcome> {
    let started = Instant::now();
    if cfg.jobs == 0 {
        bad_input!("jobs must be at least 1");
    }
    let tracks = scale::protocol(cfg.scale, cfg.seed)?;
    let paths = Paths::new(&cfg.out);
    std::fs::create_dir_all(&paths.root)
        .map_err(|e| Error::Failed(format!("creating {}: {e}", paths.root.display())))?;
    // Temporaries of a killed run go; until its products are closed the directory is incomplete.
    slamcorr_io::remove_stale_temporaries(&paths.root, 4)?;
    report::begin_products(&paths)?;
    let mut clock = Clock::default();

    let t = Instant::now();
    let (sim_keys, worked) = simulate::stage(&tracks, &paths, cfg.force, cfg.jobs, progress)?;
    clock.record("1 simulate", t, worked);

    let t = Instant::now();
    let (slam_keys, worked) = slam::stage(&tracks, &sim_keys, &paths, cfg.force, cfg.jobs, progress)?;
    clock.record("2 slam", t, worked);

    let t = Instant::now();
    let trained = train::stage(&tracks, &slam_keys, &paths, cfg.scale, cfg.seed, cfg.force, cfg.jobs, progress)?;
    clock.record("3 train", t, trained.worked);

    let t = Instant::now();
    let mut results = Results {
        format_version: slamcorr_report::RESULTS_FORMAT_VERSION,
        scale: cfg.scale.name().into(),
        seed: cfg.seed,
        train_tracks: trained.train_tracks,
        train_frames: trained.train_frames,
        ..Results::default()
    };
    evaluate::stage(&tracks, &paths, &trained, &mut results, progress)?;
    clock.record("4 correct + evaluate", t, true);
    results.parameters = train::parameters(&paths, &trained)?;
    let count = |s: Split| tracks.iter().filter(|t| t.split == s).count();
    results.notes.push(format!(
        "Protocol: {} training tracks, {} test tracks, {} validation track(s); models never see a test or validation frame.",
        count(Split::Train),
        count(Split::Test),
        count(Split::Validation)
    ));
    results.notes.push(
        "Stages 1-3 are cached under a key of their inputs and configuration (stage.json); stage 4 and the report are redone on every run."
            .into(),
    );

    let t = Instant::now();
    results.sections.push(kitti::section(&cfg.data, &paths.root, cfg.force, cfg.seed, &mut results.figures)?);
    results.sections.push(freiburg::section(&cfg.data, &paths.root, cfg.force, cfg.jobs)?);
    clock.record("5 real data", t, true);

    let t = Instant::now();
    let sim_dsml = trained.models.get(&Module::Dsml);
    let laser = laser_logs::section(&cfg.data, &paths.root, cfg.force, cfg.seed, cfg.jobs, sim_dsml, &mut results)?;
    results.sections.push(laser);
    clock.record("5b laser logs", t, true);

    let t = Instant::now();
    clock.record("6 report", t, false);
    results.stage_seconds = std::mem::take(&mut clock.0);
    report::write_figures(&paths, &mut results)?;
    results.stage_seconds.insert("6 report".to_string(), t.elapsed().as_secs_f64());
    report::write_results(&paths, &results)?;
    report::write_markdown(&paths, &results)?;
    report::close_products(&paths, &results)?;
    Ok(Outcome { results, report: paths.report(), elapsed_s: started.elapsed().as_secs_f64() })
}

/// The +dSML NRMSE lin / rot (%) of every evaluated track, for a summary line.
pub fn dsml_summary(results: &Results) -> Vec<(String, f64, f64)> {
    results
        .tracks
        .iter()
        .filter_map(|(n, rows)| {
            let s = rows.get(&Module::Dsml)?;
            Some((n.clone(), s.lin.nrmse_pct.unwrap_or(f64::NAN), s.rot.nrmse_pct.unwrap_or(f64::NAN)))
        })
        .collect()
}
