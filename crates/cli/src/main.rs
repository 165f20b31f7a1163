// Minimal entry point so that `slamcorr slam` and `slamcorr bench slam` run; the lead's main.rs
// replaces this file (keep the `Slam` variant, the `Bench` sub-variant and their match arms).
use clap::{Parser, Subcommand};

mod bench_slam;

#[derive(Parser)]
#[command(name = "slamcorr", version, about = "Predict and correct the per-frame errors of a 2D SLAM")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Performance figures (DESIGN §9).
    #[command(subcommand)]
    Bench(Bench),
}

#[derive(Subcommand)]
enum Bench {
    /// Scans per second of the SLAM.
    Slam(bench_slam::BenchSlamArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Bench(Bench::Slam(args)) => bench_slam::run(args),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
