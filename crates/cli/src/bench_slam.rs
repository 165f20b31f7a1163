//! `slamcorr bench slam`: scans per second of the SLAM (DESIGN §9), one thread, 845 candidates ×
//! 1080 beams and × 4000 beams, on the fixed built-in scene (`slamcorr_slam::scene::Scene::hall`).
//!
//! Each figure is the median of 5 runs; a run drives a fixed 240-frame path through the hall
//! (scans generated before timing), times frames 40..240 of the full `Slam::process` (prediction,
//! scoring of the 845 fine candidates, distribution, map and field update) with the coarse stage
//! off, and reports frames / seconds. `*_with_coarse` repeats it with the default coarse stage,
//! `score_only_*` times the fine scorer alone on the final map.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use slamcorr_geom::{Pose2, Scan};
use slamcorr_slam::matcher::{score_fine, Centre, FieldView};
use slamcorr_slam::{scene::Scene, Slam, SlamConfig};

#[derive(clap::Args, Debug)]
pub struct BenchSlamArgs {
    /// Write the figures as JSON here (atomically).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Runs per figure (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
}

fn path() -> Vec<Pose2> {
    let mut poses = vec![Pose2::new(-8.013, -5.017, 0.1)];
    for k in 0..239 {
        let last = *poses.last().unwrap_or(&Pose2::identity());
        let turn = if (60..80).contains(&k) || (150..170).contains(&k) { 4f64.to_radians() } else { 0.0 };
        poses.push(last.compose(&Pose2::new(0.07, 0.0, turn)));
    }
    poses
}

fn scans(beams: usize) -> Vec<(Scan, Pose2)> {
    let hall = Scene::hall();
    let start = path()[0];
    path().iter().enumerate().map(|(k, p)| (hall.scan(p, 0.05 * k as f64, beams, 270f64.to_radians(), 30.0), p.relative_to(&start))).collect()
}

const WARMUP: usize = 40;

fn run_once(cfg: &SlamConfig, data: &[(Scan, Pose2)]) -> anyhow::Result<f64> {
    let mut slam = Slam::new(cfg.clone())?;
    let mut t0 = Instant::now();
    for (k, (scan, odom)) in data.iter().enumerate() {
        if k == WARMUP {
            t0 = Instant::now();
        }
        slam.process(scan, Some(odom))?;
    }
    Ok((data.len() - WARMUP) as f64 / t0.elapsed().as_secs_f64())
}

fn score_only(data: &[(Scan, Pose2)]) -> anyhow::Result<f64> {
    let mut cfg = SlamConfig::default();
    cfg.coarse.enabled = false;
    let mut slam = Slam::new(cfg)?;
    let mut last = Pose2::identity();
    for (scan, odom) in data {
        last = slam.process(scan, Some(odom))?.world_from_robot;
    }
    let grid = slam.grid();
    let (ox, oy) = grid.window_origin_m();
    let view = FieldView { field: grid.field_slice(), width: grid.width(), origin_x_m: ox, origin_y_m: oy, cell_m: 0.05, floor: 0.05f32.ln() };
    let (scan, _) = &data[data.len() - 1];
    let pts: Vec<[f32; 2]> = scan.hits_in_robot().map(|p| [p[0] as f32, p[1] as f32]).collect();
    let mut out = vec![0.0; slam.candidates().len()];
    let reps = 200;
    let t0 = Instant::now();
    for _ in 0..reps {
        score_fine(&view, slam.candidates(), 1, &pts, Centre { x_m: last.x, y_m: last.y, theta_rad: last.theta }, &mut out, None);
    }
    Ok(f64::from(reps) / t0.elapsed().as_secs_f64())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub fn run(args: &BenchSlamArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.runs >= 1, "--runs must be at least 1");
    let mut fine = SlamConfig::default();
    fine.coarse.enabled = false;
    let coarse = SlamConfig::default();
    let mut figures = serde_json::Map::new();
    for beams in [1080usize, 4000] {
        let data = scans(beams);
        for (key, cfg) in [("scans_per_s", &fine), ("scans_per_s_with_coarse", &coarse)] {
            let v = median((0..args.runs).map(|_| run_once(cfg, &data)).collect::<anyhow::Result<_>>()?);
            println!("{key}_{beams}: {v:.0}");
            figures.insert(format!("{key}_{beams}"), serde_json::json!((v * 10.0).round() / 10.0));
        }
        let v = median((0..args.runs).map(|_| score_only(&data)).collect::<anyhow::Result<_>>()?);
        println!("score_only_per_s_{beams}: {v:.0}");
        figures.insert(format!("score_only_per_s_{beams}"), serde_json::json!((v * 10.0).round() / 10.0));
    }
    figures.insert("candidates".into(), serde_json::json!(845));
    figures.insert("threads".into(), serde_json::json!(1));
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&serde_json::Value::Object(figures))? + "\n";
        slamcorr_io::write_bytes_atomic(path, text.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
