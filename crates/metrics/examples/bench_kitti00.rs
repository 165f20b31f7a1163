//! Times the metrics on KITTI 00 (4541 frames, SiMpLE estimate against the ground truth):
//! timestamp association, frame errors + paper table, RPE (1 frame), APE (SE(2) aligned), KITTI segments, and their sum.
//! Prints the median and the spread of `REPS` runs each; no I/O inside the timed code.
//!
//! ```text
//! cargo run --release -p slamcorr-metrics --example bench_kitti00 [-- REPS]
//! ```

use slamcorr_io::{read_trajectory, TrajectoryFormat};
use slamcorr_metrics::{
    ape, associate, error_table, frame_errors, kitti_segments, rpe, Alignment, DeltaUnit, RpeParams,
};
use std::hint::black_box;
use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

type Job<'a> = (&'static str, Box<dyn Fn() + 'a>);

fn median_us(mut f: impl FnMut(), reps: usize) -> (f64, f64, f64) {
    f(); // warm-up
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[reps / 2], t[0], t[reps - 1])
}

fn main() -> ExitCode {
    let reps: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(200).max(1);
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/kitti");
    let read = |p: &str| read_trajectory(&data.join(p), TrajectoryFormat::Kitti, None);
    let (gt, est) = match (read("poses/00.txt"), read("simple_online/00.txt")) {
        (Ok(g), Ok(e)) => (g, e),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    println!("KITTI 00: {} frames, {reps} runs per line, microseconds (median [min, max])", gt.len());
    let m10 = RpeParams { delta: 10.0, unit: DeltaUnit::Meters, ..Default::default() };
    let m10_all = RpeParams { all_pairs: true, ..m10 };
    let lines: [Job; 8] = [
        ("associate (0.01 s)", Box::new(|| drop(black_box(associate(&gt, &est, 0.01))))),
        ("frame errors + table", Box::new(|| drop(black_box(frame_errors(&gt, &est).map(|e| error_table(&e)))))),
        ("RPE 1 frame", Box::new(|| drop(black_box(rpe(&gt, &est, &RpeParams::default()))))),
        ("RPE 10 m", Box::new(|| drop(black_box(rpe(&gt, &est, &m10))))),
        ("RPE 10 m all pairs", Box::new(|| drop(black_box(rpe(&gt, &est, &m10_all))))),
        ("APE SE(2) aligned", Box::new(|| drop(black_box(ape(&gt, &est, Alignment::Se2))))),
        ("KITTI segments", Box::new(|| drop(black_box(kitti_segments(&gt, &est))))),
        (
            "sum: frame+RPE 1f+APE+KITTI",
            Box::new(|| {
                black_box(frame_errors(&gt, &est).map(|e| error_table(&e)).ok());
                black_box(rpe(&gt, &est, &RpeParams::default()).ok());
                black_box(ape(&gt, &est, Alignment::Se2).ok());
                black_box(kitti_segments(&gt, &est).ok());
            }),
        ),
    ];
    for (name, f) in &lines {
        let (med, lo, hi) = median_us(f, reps);
        println!("{name:30} {med:10.1}  [{lo:.1}, {hi:.1}]");
    }
    ExitCode::SUCCESS
}
