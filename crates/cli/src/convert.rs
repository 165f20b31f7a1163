//! `slamcorr convert`: trajectories between TUM, KITTI and the 2D CSV, and laser logs (ROS1 bag,
//! CARMEN, KITTI raw) to CARMEN or to the track directory of docs/design.md §8. The input kind is the
//! given `--in-format`, else detected (a bag by its magic, CARMEN by `.log`/`.clf`/`.gz`, a
//! KITTI raw drive directory; anything else is a trajectory, its format from the extension).

use crate::convert_log::{self, LogTarget};
use crate::info::LogInputArgs;
use crate::input::{load, resolve_format};
use anyhow::Result;
use clap::{Args, ValueEnum};
use slamcorr_io::{write_times, write_trajectory, TrajectoryFormat};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum InFormat {
    Tum,
    Kitti,
    Csv,
    /// A laser log: ROS1 bag, ROS 2 MCAP bag, CARMEN or KITTI raw (detected from the content).
    Log,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum OutFormat {
    Tum,
    Kitti,
    Csv,
    /// CARMEN text log (gzip when the name ends in .gz); from a laser log only.
    Carmen,
    /// Track directory (track.toml, scans.npy, …); from a laser log only.
    Track,
}

impl OutFormat {
    fn trajectory(self) -> Option<TrajectoryFormat> {
        match self {
            OutFormat::Tum => Some(TrajectoryFormat::Tum),
            OutFormat::Kitti => Some(TrajectoryFormat::Kitti),
            OutFormat::Csv => Some(TrajectoryFormat::Csv),
            OutFormat::Carmen | OutFormat::Track => None,
        }
    }
}

#[derive(Args)]
pub struct ConvertArgs {
    /// Input trajectory or laser log.
    #[arg(long = "in", value_name = "FILE")]
    input: PathBuf,
    /// Input format (default: detected; trajectories by extension: .tum, .csv, .txt = kitti).
    #[arg(long, value_enum, value_name = "F")]
    in_format: Option<InFormat>,
    /// Output file or, for a track, directory (written atomically).
    #[arg(long = "out", value_name = "FILE")]
    output: PathBuf,
    /// Output format (default: from the extension; a log goes to CARMEN for .log/.clf/.gz, else
    /// to a track directory).
    #[arg(long, value_enum, value_name = "F")]
    out_format: Option<OutFormat>,
    /// Timestamps of a KITTI input, one a line (without it, KITTI poses are stamped 0, 1, 2, … s).
    #[arg(long, value_name = "FILE")]
    times: Option<PathBuf>,
    /// With a KITTI output: also write its timestamps to this file.
    #[arg(long, value_name = "FILE")]
    out_times: Option<PathBuf>,
    /// Sensor name written to track.toml (log to track).
    #[arg(long, default_value = "laser")]
    sensor: String,
    #[command(flatten)]
    log: LogInputArgs,
}

pub fn run(args: &ConvertArgs) -> Result<()> {
    crate::input::refuse_overwrite(
        &[Some(&args.output), args.out_times.as_deref()],
        &[Some(&args.input), args.times.as_deref()],
    )?;
    let is_log = match args.in_format {
        Some(f) => f == InFormat::Log,
        None => convert_log::is_log(&args.input),
    };
    if is_log {
        let target = match args.out_format {
            None => convert_log::default_target(&args.output),
            Some(OutFormat::Carmen) => LogTarget::Carmen,
            Some(OutFormat::Track) => LogTarget::Track,
            Some(other) => crate::bail_input!(
                "{}: a laser log converts to carmen or track, not to {other:?}",
                args.input.display()
            ),
        };
        return convert_log::run(&args.input, &args.output, target, &args.sensor, &args.log);
    }
    let explicit_in = match args.in_format {
        Some(InFormat::Tum) => Some(TrajectoryFormat::Tum),
        Some(InFormat::Kitti) => Some(TrajectoryFormat::Kitti),
        Some(InFormat::Csv) => Some(TrajectoryFormat::Csv),
        Some(InFormat::Log) | None => None,
    };
    let in_format = resolve_format(&args.input, explicit_in, None, "--in-format")?;
    let explicit_out = match args.out_format {
        Some(f) => match f.trajectory() {
            Some(t) => Some(t),
            None => {
                crate::bail_input!("{}: a trajectory converts to tum, kitti or csv, not to {f:?}", args.input.display())
            }
        },
        None => None,
    };
    let out_format = resolve_format(&args.output, explicit_out, None, "--out-format")?;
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
