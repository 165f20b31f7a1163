//! `slamcorr report DIR`: regenerates `DIR/report.md` and `DIR/figures/*.png` of a `slamcorr
//! experiment` run from its cached results (`DIR/results.json`, the ground truth under
//! `DIR/tracks`, the SLAM runs under `DIR/slam`, the corrected paths under `DIR/corrected`).

use std::path::PathBuf;

use anyhow::Result;
use slamcorr_pipeline::experiment::{rewrite_report, Paths};

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The output directory of `slamcorr experiment`.
    pub dir: PathBuf,
}

pub fn run(args: &ReportArgs) -> Result<()> {
    let paths = Paths::new(&args.dir);
    let results = rewrite_report(&args.dir)?;
    println!("report regenerated: {} ({} figures)", paths.report().display(), results.figures.len());
    Ok(())
}
