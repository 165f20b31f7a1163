//! `slamcorr`: the command-line program (the lead's main.rs replaces this minimal one).

mod bench_sim;
mod convert_log;
mod info;
mod simulate;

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
    /// Convert a laser log (bag, CARMEN) to CARMEN or to a track directory.
    Convert(convert_log::ConvertLogArgs),
    /// Simulate a track, or the paper's protocol, as track directories.
    Simulate(simulate::SimulateArgs),
    /// Performance figures (DESIGN §9).
    #[command(subcommand)]
    Bench(Bench),
}

#[derive(Subcommand)]
enum Bench {
    /// Scans per second of the simulator.
    Sim(bench_sim::BenchSimArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Info(args) => info::run(args),
        Command::Convert(args) => convert_log::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Bench(Bench::Sim(args)) => bench_sim::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slamcorr: {e:#}");
            let bad_input = e.downcast_ref::<slamcorr_io::Error>().is_some_and(|e| e.is_bad_input())
                || e.downcast_ref::<slamcorr_sim::Error>().is_some();
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
