//! `slamcorr slam --log FILE | --track DIR --out DIR [--config FILE] [--threads N]`: runs the
//! PML-style SLAM (`slamcorr-slam`, docs/design.md §4) on a laser log or a track directory into a run
//! directory (`slamcorr_io::slam_run`: `trajectory.tum`, `likelihoods.npy`, `slam.toml`,
//! `map.png`, `memory.csv`, `odometry.tum`, and `frame_stamps.txt` when the log's stamps are not
//! increasing; `reference.tum` with `--reference`), through
//! [`slamcorr_pipeline::slam_run::run_slam`].

use std::path::{Path, PathBuf};

use anyhow::Result;
use slamcorr_pipeline::slam_run::{run_slam, SlamInput, SlamRunOptions};
use slamcorr_slam::SlamConfig;

use crate::bail_input;
use crate::info::LogInputArgs;

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["log", "track"])))]
pub struct SlamArgs {
    /// A laser log: ROS1 bag, ROS 2 bag (MCAP or SQLite), CARMEN (plain or gzip) or KITTI raw.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// A track directory written by `slamcorr simulate`.
    #[arg(long, value_name = "DIR")]
    pub track: Option<PathBuf>,
    /// A reference trajectory for the log: a corrected CARMEN log (associated by scan content) or
    /// a TUM file (by stamp, within 0.01 s). The SLAM runs on the scans it associates with, and
    /// the run gets `reference.tum`, their reference poses (`train --gt OUT/reference.tum`).
    #[arg(long, value_name = "FILE", requires = "log")]
    pub reference: Option<PathBuf>,
    /// Keep every N-th scan of the input (after --reference): the scan rate of a slower sensor.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = crate::input::count(1, u64::MAX))]
    pub every: usize,
    /// Output directory: written whole beside it (.DIR.tmp-PID) and renamed into place at the
    /// end, replacing a previous run directory only then.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// SLAM configuration (TOML, the `[config]` table layout of `slam.toml`); default: built in.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Threads for scoring the headings (results are identical for any count), 1 to 256.
    #[arg(long, default_value_t = 1, value_parser = crate::input::count(1, crate::input::MAX_THREADS))]
    pub threads: usize,
    /// Replay the input this many times in a row (odometry and stamps continued): long runs for
    /// the memory figures. Scans × replays is at most 1000000 frames.
    #[arg(long, default_value_t = 1, value_parser = crate::input::count(1, MAX_FRAMES as u64))]
    pub repeat: usize,
    /// Spill the map tiles that leave the in-memory window to files (under .tiles of the run
    /// directory being written, removed before it is renamed to OUT) instead of keeping them
    /// compressed in memory: memory flat on unbounded drives.
    #[arg(long)]
    pub spill_tiles: bool,
    /// Use only the first N scans of the input.
    #[arg(long, value_name = "N")]
    pub max_scans: Option<usize>,
    /// Longest side of map.png, pixels (the map is downsampled to fit), 16 to 8192.
    #[arg(long, default_value_t = 4000, value_parser = crate::input::count(16, 8192))]
    pub map_max_px: usize,
    /// Do not draw a progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub input: LogInputArgs,
}

/// Most frames (scans × `--repeat`) a run may have. Each frame keeps its pose, stamp and odometry
/// in memory until `trajectory.tum` is written sorted (≈ 64 bytes, twice while sorting) and
/// writes a row of `likelihoods.npy` (845 × 4 bytes by default): 10⁶ frames are ≈ 0.2 GB of
/// memory, 3.4 GB of disk and, at the §9 target of 1500 scans/s, about 11 minutes; an absurd
/// `--repeat` is refused before anything is allocated.
pub const MAX_FRAMES: usize = 1_000_000;

fn load_config(path: Option<&Path>) -> Result<SlamConfig> {
    // Checked here, before the input is read: a refused configuration costs nothing.
    Ok(path.map(slamcorr_pipeline::slam_run::load_config).transpose()?.unwrap_or_default())
}

/// Runs the SLAM and writes its outputs; returns the summary (one line, plus a note when the
/// input's stamps had to be sorted) for the caller to print.
pub fn run(args: &SlamArgs) -> Result<String> {
    crate::input::refuse_overwrite(
        &[Some(&args.out)],
        &[args.log.as_deref(), args.track.as_deref(), args.config.as_deref(), args.reference.as_deref()],
    )?;
    let cfg = load_config(args.config.as_deref())?;
    let input = match (&args.log, &args.track) {
        (Some(log), None) => SlamInput::from_log(log, &args.input.options())?,
        (None, Some(dir)) => SlamInput::from_track(dir)?,
        _ => bail_input!("give exactly one of --log and --track"),
    };
    let (input, association) = match &args.reference {
        Some(r) => {
            let (input, a) = input.on_reference(r, 0.01)?;
            (input, Some(a))
        }
        None => (input, None),
    };
    let input = input.every(args.every)?;
    let scans = args.max_scans.map_or(input.scans.len(), |m| m.min(input.scans.len()));
    if scans.checked_mul(args.repeat).is_none_or(|frames| frames > MAX_FRAMES) {
        bail_input!(
            "--repeat {}: {scans} scans × {} replays is more than {MAX_FRAMES} frames (each keeps its pose in memory and a row of likelihoods on disk)",
            args.repeat,
            args.repeat
        );
    }
    let opts = SlamRunOptions {
        threads: args.threads,
        repeat: args.repeat,
        spill_tiles: args.spill_tiles,
        max_scans: args.max_scans,
        map_max_px: args.map_max_px,
    };
    let config_name = args.config.as_ref().map_or("built-in config".to_string(), |p| p.display().to_string());
    let bars = crate::progress::Bars::new(args.quiet);
    let s = run_slam(input, cfg, &config_name, &opts, &args.out, &bars)?;
    let mut line = format!(
        "slam: {} scans in {:.1} s ({:.0} scans/s), {} odometry fallbacks, map {:.1} MB in memory ({} tile evictions, {} reloads) -> {}",
        s.frames,
        s.elapsed_s,
        s.frames as f64 / s.elapsed_s,
        s.odometry_fallbacks,
        s.map_bytes_in_memory as f64 / 1e6,
        s.tile_evictions,
        s.tile_reloads,
        args.out.display()
    );
    if let Some(a) = association {
        line.push_str(&format!(
            "\nslam: reference {}: {} of its {} poses associated with the {} scans of the log by {}; {} left out for a stamp that steps back",
            args.reference.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
            a.scans.len(),
            a.reference_poses,
            a.log_scans,
            a.method,
            a.backward_stamps
        ));
    }
    if s.resorted {
        line.push_str(&format!(
            "\nslam: stamps not strictly increasing: trajectory.tum sorted by stamp, {} duplicate stamps dropped; rows of likelihoods.npy are in file order (frame_stamps.txt)",
            s.duplicate_stamps
        ));
    }
    Ok(line)
}
