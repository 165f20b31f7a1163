//! `slamcorr bench correct`: the correction's training time and online µs per frame on synthetic
//! likelihood-like data (docs/design.md §9). The measurement is
//! [`slamcorr_pipeline::bench::correct`]'s; this prints it.

use anyhow::Result;
use clap::Args;
use slamcorr_learn::OptimConfig;
use slamcorr_pipeline::bench::correct::{self, CorrectBench};
use std::path::PathBuf;

#[derive(Args)]
pub struct BenchCorrectArgs {
    /// Training frames (split into four tracks), 100 to 100000 (frames × 845 likelihoods are
    /// made in memory: 0.34 GB at the bound, where the run peaks at 0.40 GB resident).
    #[arg(long, default_value_t = 17_000, value_parser = crate::input::count(100, 100_000))]
    frames: usize,
    /// Timing repetitions (the median is reported), 1 to 1000.
    #[arg(long, default_value_t = 15, value_parser = crate::input::count(1, 1000))]
    reps: usize,
    #[command(flatten)]
    optim: crate::train::OptimArgs,
    /// Fraction of the training frames (whole tracks) held out for early stopping; 0 trains a
    /// fixed budget of `--epochs` on every frame (what `bench/sklearn_mlp.py fixed` does).
    #[arg(long, default_value_t = 0.15)]
    val: f64,
    /// Only the training figure of dSML (no online timing, no dS model).
    #[arg(long)]
    train_only: bool,
    /// Write x_train, y_train, x_test, y_test (f32 .npy) into this directory.
    #[arg(long, value_name = "DIR")]
    dump: Option<PathBuf>,
}

pub fn run(args: &BenchCorrectArgs) -> Result<()> {
    let mut optim = OptimConfig::default();
    args.optim.apply(&mut optim)?;
    let bench = CorrectBench {
        frames: args.frames,
        reps: args.reps,
        optim,
        val_fraction: args.val,
        train_only: args.train_only,
        dump: args.dump.clone(),
    };
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all cores".into());
    eprintln!(
        "bench correct: training threads (RAYON_NUM_THREADS) {threads}, kernels {}",
        slamcorr_learn::simd_level()
    );
    for f in correct::run(&bench)? {
        let [ni, hidden, no] = f.shape;
        eprintln!("  {}: epochs per member {:?}", f.features, f.epochs_per_member);
        let trained = format!(
            "{}: train 5 × [{ni} × {hidden} × {no}] on {} frames in {:.3} s, CPU {:.2} s (held-out RMSE {:.4} std units)",
            f.features, f.rows, f.train_wall_s, f.train_cpu_s, f.held_out_rmse
        );
        let Some(o) = &f.online else {
            println!("{trained}");
            continue;
        };
        let above = match f.above_floor {
            Some((pct, floor)) => format!(", {pct:.1} % of the likelihoods above the floor {floor:e}"),
            None => String::new(),
        };
        println!(
            "{trained}; online Corrector median {:.3} µs/frame (fastest rep {:.3}), rows freshly written {:.3} µs/frame, over {} reps of {} frames{above}",
            o.median_us, o.fastest_us, o.fresh_median_us, o.reps, o.frames
        );
    }
    Ok(())
}
