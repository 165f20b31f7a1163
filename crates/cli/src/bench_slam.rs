//! `slamcorr bench slam`: scans per second of the SLAM (docs/design.md §9), one thread, 845 candidates ×
//! 1080 beams and × 4000 beams, on the fixed built-in scene (`slamcorr_slam::scene::Scene::hall`).
//!
//! Each figure is the median of 5 runs; a run drives a fixed 240-frame path through the hall
//! (scans generated before timing), times frames 40..240 of the full `Slam::process` (prediction,
//! scoring of the 845 fine candidates, distribution, map and field update) with the coarse stage
//! off, and reports frames / seconds. `*_with_coarse` repeats it with the default coarse stage,
//! `score_only_*` times the fine scorer alone on the final map. Each figure is also given per
//! second of the thread's own CPU time (`*_per_cpu_s`, `/proc/thread-self/schedstat`, Linux),
//! which other processes sharing the cores do not inflate.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use slamcorr_geom::{Pose2, Scan};
use slamcorr_slam::matcher::{score_fine, Centre};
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
    path()
        .iter()
        .enumerate()
        .map(|(k, p)| (hall.scan(p, 0.05 * k as f64, beams, 270f64.to_radians(), 30.0), p.relative_to(&start)))
        .collect()
}

const WARMUP: usize = 40;

/// Rates (per wall-clock second, per CPU second of this thread) of `count` iterations.
type Rates = (f64, f64);

fn run_once(cfg: &SlamConfig, data: &[(Scan, Pose2)]) -> anyhow::Result<Rates> {
    let mut slam = Slam::new(cfg.clone())?;
    let (mut t0, mut c0) = (Instant::now(), thread_cpu_s());
    for (k, (scan, odom)) in data.iter().enumerate() {
        if k == WARMUP {
            (t0, c0) = (Instant::now(), thread_cpu_s());
        }
        slam.process(scan, Some(odom))?;
    }
    Ok(rates((data.len() - WARMUP) as f64, t0, c0))
}

fn rates(count: f64, t0: Instant, c0: Option<f64>) -> Rates {
    let wall = count / t0.elapsed().as_secs_f64();
    let cpu = match (c0, thread_cpu_s()) {
        (Some(a), Some(b)) if b > a => count / (b - a),
        _ => f64::NAN,
    };
    (wall, cpu)
}

/// CPU time this thread has run, seconds (first field of `/proc/thread-self/schedstat`, ns).
fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse::<f64>().ok().map(|ns| ns * 1e-9)
}

fn score_only(data: &[(Scan, Pose2)]) -> anyhow::Result<Rates> {
    let mut cfg = SlamConfig::default();
    cfg.coarse.enabled = false;
    let mut slam = Slam::new(cfg)?;
    let mut last = Pose2::identity();
    for (scan, odom) in data {
        last = slam.process(scan, Some(odom))?.world_from_robot;
    }
    let grid = slam.grid();
    let view = grid.field_view();
    let (scan, _) = &data[data.len() - 1];
    let pts: Vec<[f32; 2]> = scan.hits_in_robot().map(|p| [p[0] as f32, p[1] as f32]).collect();
    let mut out = vec![0.0; slam.candidates().len()];
    let reps = 200;
    let (t0, c0) = (Instant::now(), thread_cpu_s());
    for _ in 0..reps {
        score_fine(
            &view,
            slam.candidates(),
            1,
            &pts,
            Centre { x_m: last.x, y_m: last.y, theta_rad: last.theta },
            &mut out,
            None,
        );
    }
    Ok(rates(f64::from(reps), t0, c0))
}

/// Medians of the wall-clock and CPU rates of `runs` runs.
fn medians(runs: Vec<Rates>) -> Rates {
    (median(runs.iter().map(|r| r.0).collect()), median(runs.iter().map(|r| r.1).collect()))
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
        let mut put = |key: String, (wall, cpu): Rates| {
            println!("{key}: {wall:.0} (per CPU second: {cpu:.0})");
            let cpu_key = key.replace("_per_s", "_per_cpu_s");
            figures.insert(key, serde_json::json!((wall * 10.0).round() / 10.0));
            figures.insert(cpu_key, serde_json::json!((cpu * 10.0).round() / 10.0));
        };
        for (key, cfg) in [("scans_per_s", &fine), ("scans_per_s_with_coarse", &coarse)] {
            let v = medians((0..args.runs).map(|_| run_once(cfg, &data)).collect::<anyhow::Result<_>>()?);
            put(format!("{key}_{beams}"), v);
        }
        let v = medians((0..args.runs).map(|_| score_only(&data)).collect::<anyhow::Result<_>>()?);
        put(format!("score_only_per_s_{beams}"), v);
    }
    figures.insert("candidates".into(), serde_json::json!(845));
    figures.insert("threads".into(), serde_json::json!(1));
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&serde_json::Value::Object(figures))? + "\n";
        slamcorr_io::write_bytes_atomic(path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
