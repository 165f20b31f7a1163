//! `slamcorr convert`: trajectories between TUM, KITTI and the 2D CSV (DESIGN §8).

use crate::common::{load, resolve_format};
use anyhow::Result;
use clap::Args;
use slamcorr_io::{write_times, write_trajectory, TrajectoryFormat};
use std::path::PathBuf;

#[derive(Args)]
pub struct ConvertArgs {
    /// Input trajectory, or a laser log (ROS1 bag, CARMEN .log/.clf/.gz, KITTI raw drive).
    #[arg(long = "in", value_name = "FILE")]
    input: PathBuf,
    /// Input format (default: from the extension: .tum, .csv, .txt = kitti).
    #[arg(long, value_name = "F")]
    in_format: Option<TrajectoryFormat>,
    /// Output trajectory (written atomically); for a log, a CARMEN file or a track directory.
    #[arg(long = "out", value_name = "FILE")]
    output: PathBuf,
    /// Output format (default: from the extension).
    #[arg(long, value_name = "F")]
    out_format: Option<TrajectoryFormat>,
    /// Timestamps of a KITTI input, one a line (without it, KITTI poses are stamped 0, 1, 2, … s).
    #[arg(long, value_name = "FILE")]
    times: Option<PathBuf>,
    /// With a KITTI output: also write its timestamps to this file.
    #[arg(long, value_name = "FILE")]
    out_times: Option<PathBuf>,
    #[command(flatten)]
    log: crate::convert_log::LogConvertArgs,
}

pub fn run(args: &ConvertArgs) -> Result<()> {
    if crate::convert_log::is_log(&args.input) {
        return crate::convert_log::run(&args.input, &args.output, &args.log);
    }
    let in_format = resolve_format(&args.input, args.in_format, None, "--in-format")?;
    let out_format = resolve_format(&args.output, args.out_format, None, "--out-format")?;
    if args.times.is_some() && in_format != TrajectoryFormat::Kitti {
        crate::bail_input!("--times applies to a KITTI input only; {} is {in_format}", args.input.display());
    }
    let input = load(&args.input, in_format, args.times.as_deref())?;
    write_trajectory(&args.output, out_format, &input.trajectory)?;
    if let Some(times) = &args.out_times {
        write_times(times, input.trajectory.stamps())?;
    }
    println!(
        "converted {} poses: {} ({in_format}) -> {} ({out_format})",
        input.trajectory.len(),
        args.input.display(),
        args.output.display()
    );
    Ok(())
}
