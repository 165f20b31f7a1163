//! `slamcorr`: the command-line program. It parses arguments, loads inputs through
//! `slamcorr-io`, calls the pure library functions and renders their results; nothing more.
//!
//! Exit codes: 0 on success, 2 on bad input (a message naming the file, line and field) or bad
//! usage, 1 when an output cannot be written or an internal step fails.

mod bench_correct;
mod bench_sim;
mod bench_slam;
mod convert;
mod convert_log;
mod correct;
mod eval;
mod experiment;
mod info;
mod input;
mod progress;
mod report_cmd;
mod simulate;
mod slam_cmd;
mod train;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "slamcorr", version, about = "Predict and correct the per-frame errors of a 2D SLAM")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Summarise a laser log (ROS1 bag, ROS 2 MCAP bag, CARMEN, KITTI raw), like `rosbag info`.
    Info(info::InfoArgs),
    /// Score an estimate against ground truth: the paper's frame-level table, RPE, APE, KITTI
    /// segments, Freiburg relations.
    Eval(eval::EvalArgs),
    /// Convert a trajectory (TUM, KITTI, CSV) or a laser log (bag, CARMEN, KITTI raw → CARMEN or a
    /// track directory).
    Convert(convert::ConvertArgs),
    /// Simulate a track, or the paper's protocol, as track directories.
    Simulate(simulate::SimulateArgs),
    /// Run the PML-style SLAM on a laser log or a track: trajectory, likelihoods, map.
    Slam(slam_cmd::SlamArgs),
    /// Train a correction model (+dS, +ML, +dSML) on ground truth and raw SLAM output.
    Train(train::TrainArgs),
    /// Apply a correction model to a raw SLAM output.
    Correct(correct::CorrectArgs),
    /// The paper's study end to end: simulate, SLAM, train, correct, evaluate, report (docs/design.md §7).
    Experiment(experiment::ExperimentArgs),
    /// Regenerate report.md and the figures of an experiment directory from its cached results.
    Report(report_cmd::ReportArgs),
    /// Performance figures (docs/design.md §9).
    #[command(subcommand)]
    Bench(Bench),
}

#[derive(Subcommand)]
enum Bench {
    /// Scans per second of the SLAM.
    Slam(bench_slam::BenchSlamArgs),
    /// Online correction µs per frame (dS, dSML) and ensemble training time.
    Correct(bench_correct::BenchCorrectArgs),
    /// Scans per second of the simulator.
    Sim(bench_sim::BenchSimArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Info(args) => info::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Convert(args) => convert::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Slam(args) => slam_cmd::run(args).map(|summary| println!("{summary}")),
        Command::Train(args) => train::run(args),
        Command::Correct(args) => correct::run(args),
        Command::Bench(Bench::Slam(args)) => bench_slam::run(args),
        Command::Bench(Bench::Correct(args)) => bench_correct::run(args),
        Command::Bench(Bench::Sim(args)) => bench_sim::run(args),
        Command::Experiment(args) => experiment::run(args),
        Command::Report(args) => report_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(input::exit_code(&err))
        }
    }
}
