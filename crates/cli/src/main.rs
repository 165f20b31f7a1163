//! `slamcorr`: the command-line program (the lead's main.rs replaces this minimal one).

mod bench_slam;
mod info;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "slamcorr", version, about = "2D SLAM correction prediction")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Summarise a laser log (ROS1 bag, CARMEN), like `rosbag info`.
    Info(info::InfoArgs),
    /// Performance figures (DESIGN §9).
    #[command(subcommand)]
    Bench(Bench),
}

#[derive(Subcommand)]
enum Bench {
    /// Scans per second of the SLAM.
    Slam(bench_slam::BenchSlamArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Info(args) => info::run(args),
        Command::Bench(Bench::Slam(args)) => bench_slam::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slamcorr: {e:#}");
            let bad_input = e.downcast_ref::<slamcorr_io::Error>().is_some_and(|e| e.is_bad_input());
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
