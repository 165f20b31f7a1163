//! The SLAM's scans per second (`slamcorr bench slam`) of the SLAM (docs/design.md §9), one thread, 845 candidates ×
//! 1080 beams and × 4000 beams, on the fixed built-in scene (`slamcorr_slam::scene::Scene::hall`).
//!
//! Each figure is the median of 5 runs; a run drives a fixed 240-frame path through the hall
//! (scans generated before timing), times frames 40..240 of the full `Slam::process` (prediction,
//! scoring of the 845 fine candidates, distribution, map and field update) with the coarse stage
//! off, and reports frames / seconds. `*_with_coarse` repeats it with the default coarse stage,
//! `score_only_*` times the fine scorer alone on the final map. Each figure is also given per
//! second of the thread's own CPU time (`*_per_cpu_s`, `/proc/thread-self/schedstat`, Linux),
//! which other processes sharing the cores do not inflate.

use std::time::Instant;

use slamcorr_geom::{Pose2, Scan};
use slamcorr_slam::matcher::{score, Backend, Centre};
use slamcorr_slam::{scene::Scene, Slam, SlamConfig};

use super::clock::{median, thread_cpu_s};
use crate::{bad_input, Result};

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

fn run_once(cfg: &SlamConfig, data: &[(Scan, Pose2)]) -> Result<Rates> {
    let mut slam = Slam::new(cfg.clone()).map_err(slamcorr_slam::Error::from)?;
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

fn score_only(data: &[(Scan, Pose2)]) -> Result<Rates> {
    let mut cfg = SlamConfig::default();
    cfg.coarse.enabled = false;
    let mut slam = Slam::new(cfg).map_err(slamcorr_slam::Error::from)?;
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
        score(
            Backend::best(),
            &view,
            slam.candidates(),
            Some(1),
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

/// Every figure, by name (`scans_per_s_1080`, `scans_per_s_with_coarse_4000`, `score_only_per_s_1080`,
/// each also `..._per_cpu_s_...`), medians of `runs` runs, rounded to 0.1.
pub fn run(runs: usize) -> Result<Vec<(String, f64)>> {
    if runs == 0 {
        bad_input!("runs must be at least 1");
    }
    let mut fine = SlamConfig::default();
    fine.coarse.enabled = false;
    let coarse = SlamConfig::default();
    let mut figures = Vec::new();
    for beams in [1080usize, 4000] {
        let data = scans(beams);
        let mut put = |key: String, (wall, cpu): Rates| {
            let cpu_key = key.replace("_per_s", "_per_cpu_s");
            figures.push((key, (wall * 10.0).round() / 10.0));
            figures.push((cpu_key, (cpu * 10.0).round() / 10.0));
        };
        for (key, cfg) in [("scans_per_s", &fine), ("scans_per_s_with_coarse", &coarse)] {
            let v = medians((0..runs).map(|_| run_once(cfg, &data)).collect::<Result<_>>()?);
            put(format!("{key}_{beams}"), v);
        }
        let v = medians((0..runs).map(|_| score_only(&data)).collect::<Result<_>>()?);
        put(format!("score_only_per_s_{beams}"), v);
    }
    Ok(figures)
}
