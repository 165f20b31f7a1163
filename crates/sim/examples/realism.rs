//! Realism check of simulated tracks: runs the project's SLAM (`slamcorr-slam`, with
//! odometry prediction, default configuration) on track directories written by
//! `slamcorr simulate`, and prints the per-frame errors of the paper (lin MAE / MSD in cm, rot
//! MAE / MSD in degrees, via `slamcorr-metrics`) and their correlation with speed and yaw rate.
//!
//! ```text
//! cargo run --release -p slamcorr-sim --example realism -- [--constant-velocity] DIR [DIR ...]
//! ```
//! With `--constant-velocity` the SLAM ignores the odometry (lidar only).

use slamcorr_geom::Trajectory;
use slamcorr_metrics::{component_stats, frame_errors};
use slamcorr_slam::{MotionModel, Slam, SlamConfig};

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("| track | sensor | frames | km | lin MAE cm | lin MSD cm | rot MAE ° | rot MSD ° | corr(|lin|, v) | corr(|rot|, |ω|) | SLAM s |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    let args: Vec<String> = std::env::args().skip(1).collect();
    let cv = args.iter().any(|a| a == "--constant-velocity");
    let mut cfg = SlamConfig::default();
    if cv {
        cfg.motion.model = MotionModel::ConstantVelocity;
    }
    for dir in args.iter().filter(|a| !a.starts_with("--")) {
        let track = slamcorr_io::read_track(std::path::Path::new(dir))?;
        let gt = track.ground_truth.clone().ok_or("no ground truth")?;
        let odom = track.odometry.clone().ok_or("no odometry")?;
        let mut slam = Slam::new(cfg.clone())?;
        let mut est = Trajectory::with_capacity(track.scans.len());
        let t = std::time::Instant::now();
        for (k, scan) in track.scans.iter().enumerate() {
            let f = slam.process(scan, Some(&odom.poses()[k]))?;
            est.push(scan.stamp_s, f.world_from_robot);
        }
        let secs = t.elapsed().as_secs_f64();
        let e = frame_errors(&gt, &est)?;
        let (lin, rot) = (e.lin_m(), e.rot_rad());
        let (ls, rs) = (component_stats(&lin), component_stats(&rot));
        let d = gt.displacements();
        let dt: Vec<f64> = gt.stamps().windows(2).map(|w| w[1] - w[0]).collect();
        let speed: Vec<f64> = d.iter().zip(&dt).map(|(p, t)| p.lin() / t).collect();
        let yaw: Vec<f64> = d.iter().zip(&dt).map(|(p, t)| (p.rot() / t).abs()).collect();
        let abs_lin: Vec<f64> = lin.iter().map(|x| x.abs()).collect();
        let abs_rot: Vec<f64> = rot.iter().map(|x| x.abs()).collect();
        let km = gt.path_lengths_m().last().copied().unwrap_or(0.0) / 1000.0;
        let name = std::path::Path::new(dir).file_name().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        println!(
            "| {name}{} | {} | {} | {km:.2} | {:.2} | {:+.2} | {:.3} | {:+.4} | {:+.2} | {:+.2} | {secs:.0} |",
            if cv { " (CV)" } else { "" },
            track.meta.sensor,
            track.scans.len(),
            ls.mae * 100.0,
            ls.msd * 100.0,
            rs.mae.to_degrees(),
            rs.msd.to_degrees(),
            pearson(&abs_lin, &speed),
            pearson(&abs_rot, &yaw)
        );
    }
    Ok(())
}
