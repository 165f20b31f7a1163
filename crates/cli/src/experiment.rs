//! `slamcorr experiment [--scale quick|paper] [--out DIR] [--force] [--jobs N] [--data DIR]
//! [--seed S]`: the paper's study end to end, [`slamcorr_pipeline::experiment::run`]. `--scale
//! tiny` (hidden) is the test suite's protocol.

use std::path::PathBuf;

use anyhow::Result;
use slamcorr_pipeline::experiment::{self, ExperimentConfig};

#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// Protocol scale: quick (minutes) or paper (the paper's lengths).
    #[arg(long, default_value = "quick")]
    pub scale: String,
    /// Output directory.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Redo every stage even when its cached outputs match.
    #[arg(long)]
    pub force: bool,
    /// Tracks (or models) processed at once, 1 to 256 (default: the cores); the results do not
    /// depend on it.
    #[arg(long, value_parser = crate::input::count(1, crate::input::MAX_THREADS))]
    pub jobs: Option<usize>,
    /// The shared real data (KITTI, Freiburg) for the real-data sections.
    #[arg(long, default_value = "../shared/data")]
    pub data: PathBuf,
    /// Seed of the protocol (worlds, drives, noise) and of the training.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

pub fn run(args: &ExperimentArgs) -> Result<()> {
    let cfg = ExperimentConfig {
        scale: args.scale.parse()?,
        out: args.out.clone(),
        force: args.force,
        jobs: args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
        data: args.data.clone(),
        seed: args.seed,
    };
    let outcome = experiment::run(&cfg, &crate::progress::Bars::new(false))?;
    let summary: Vec<String> = experiment::dsml_summary(&outcome.results)
        .iter()
        .map(|(n, lin, rot)| format!("{n} lin {lin:.1} % rot {rot:.1} %"))
        .collect();
    println!(
        "experiment ({} scale) in {:.1} s -> {}; +dSML NRMSE: {}",
        cfg.scale.name(),
        outcome.elapsed_s,
        outcome.report.display(),
        summary.join(", ")
    );
    Ok(())
}
