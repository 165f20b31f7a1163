//! `slamcorr bench correct`: the correction figures of docs/design.md §9 on synthetic likelihood-like
//! data (built in, so that the figure does not depend on a simulation): µs per frame of the
//! online `Corrector` for dS and dSML (PCA of 845 likelihoods included), and the training time
//! of 5 × [30 × 25 × 2] on 17k frames with its held-out RMSE. The synthetic distributions have
//! the SLAM's form (the exponential of a score, normalised: a peak near the frame's error and
//! tails that fall off fast), and the bench prints the share of candidates above the model's
//! likelihood floor next to the simulated SLAM runs' (about 11 %). The online figure is given
//! twice: each frame's likelihoods read from the 10 MB test track (memory-bound), and copied
//! into a buffer before each push, as a SLAM that has just written them (the online case). `--dump DIR` writes the standardised design matrices as `.npy` so that
//! `bench/sklearn_mlp.py` trains scikit-learn's `MLPRegressor` on exactly the same numbers.

use anyhow::Result;
use clap::Args;
use slamcorr_geom::Pose2;
use slamcorr_io::write_bytes_atomic;
use slamcorr_learn::{
    frame_error, CandidateLayout, Corrector, Features, Frame, Likelihoods, Model, Predictor, TrainConfig, TrainTrack,
    Trainer, Workspace,
};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args)]
pub struct BenchCorrectArgs {
    /// Training frames (split into four tracks).
    #[arg(long, default_value_t = 17_000)]
    frames: usize,
    /// Timing repetitions (the median is reported).
    #[arg(long, default_value_t = 15)]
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

/// SplitMix64 (Steele et al. 2014): the seeded noise of the synthetic tracks.
struct Rng(u64);

impl Rng {
    /// Uniform in [0, 1).
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A synthetic SLAM track: displacement errors that oscillate and depend on the motion, and
/// likelihoods `∝ exp(−d²/2 + noise)`, `d` the distance of a candidate to the frame's error (its
/// position part turned into the map axes by the heading, as the SLAM's offsets are) in
/// units of σ = 0.6 position steps and 1 heading step (peak mass ≈ 0.18, as on the simulated
/// tracks' SLAM runs).
fn synthetic(seed: u64, frames: usize) -> TrainTrack {
    let layout = CandidateLayout::paper();
    let mut r = Rng(seed);
    let (mut gt, mut est) = (vec![Pose2::identity()], vec![Pose2::identity()]);
    let mut values = vec![0f32; frames * layout.len()];
    for t in 1..frames {
        let v = 1.0 + 0.4 * (t as f64 / 50.0 + seed as f64).sin();
        let w = 0.03 * (t as f64 / 90.0 + 2.0 * seed as f64).cos();
        let osc = if t % 2 == 0 { 1.0 } else { -1.0 };
        let e_x = 0.02 * v * osc + 0.01 * (r.next_f64() - 0.5);
        let e_th = 8.0 * w * w * osc + 1e-3 * (r.next_f64() - 0.5);
        let delta = Pose2::new(v, 0.0, w);
        gt.push(gt[t - 1].compose(&delta));
        est.push(est[t - 1].compose(&delta.compose(&Pose2::new(e_x, 0.0, e_th).inverse())));
        // The SLAM's candidate offsets are along the map axes (docs/design.md §4.2): the along-track
        // error `e_x` shows at its map-axes offset for the pose's heading.
        let th = est[t].theta;
        let (cx, cy, ch) = (
            e_x * th.cos() / layout.position_step_m,
            e_x * th.sin() / layout.position_step_m,
            e_th / layout.heading_step_rad,
        );
        let row = &mut values[t * layout.len()..(t + 1) * layout.len()];
        let mut sum = 0f32;
        for (h, dh) in layout.headings.iter().enumerate() {
            for (p, dp) in layout.positions.iter().enumerate() {
                let d2 = ((dp[0] as f64 - cx).powi(2) + (dp[1] as f64 - cy).powi(2)) / 0.36 + (*dh as f64 - ch).powi(2);
                let v = (-0.5 * d2 + 0.5 * (r.next_f64() - 0.5)).exp() as f32;
                row[h * layout.positions.len() + p] = v;
                sum += v;
            }
        }
        row.iter_mut().for_each(|v| *v /= sum);
    }
    TrainTrack {
        name: format!("synthetic-{seed}"),
        reference: gt,
        estimate: est,
        likelihoods: Some(Likelihoods { candidates: 845, values }),
    }
}

fn npy(rows: usize, cols: usize, data: &[f32]) -> Vec<u8> {
    let mut h = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({rows}, {cols}), }}").into_bytes();
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(b' ');
    }
    h.push(b'\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((h.len() as u16).to_le_bytes());
    out.extend(h);
    out.extend(data.iter().flat_map(|v| v.to_le_bytes()));
    out
}

/// CPU seconds of the whole process so far (user + system, every thread; `/proc/self/stat`, 100
/// ticks a second), NaN where it cannot be read. Waiting for a core on a loaded machine does
/// not count, so it compares runs at different loads better than the wall time.
fn process_cpu_s() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else { return f64::NAN };
    // fields after the parenthesised command name: state is field 3, utime 14, stime 15
    let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else { return f64::NAN };
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (f.get(11).and_then(|v| v.parse::<f64>().ok()), f.get(12).and_then(|v| v.parse::<f64>().ok())) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub fn run(args: &BenchCorrectArgs) -> Result<()> {
    let per = args.frames.div_ceil(4);
    let train: Vec<TrainTrack> = (0..4).map(|s| synthetic(s, per)).collect();
    let test = synthetic(99, 3000);
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "all cores".into());
    eprintln!(
        "bench correct: training threads (RAYON_NUM_THREADS) {threads}, kernels {}",
        slamcorr_learn::simd_level()
    );
    let runs: &[(Features, usize)] =
        if args.train_only { &[(Features::DSML, 25)] } else { &[(Features::DSML, 25), (Features::DS, 4)] };
    for &(features, hidden) in runs {
        let mut cfg = TrainConfig::paper(features);
        cfg.ensemble.hidden = hidden;
        args.optim.apply(&mut cfg.ensemble.optim)?;
        cfg.ensemble.val_fraction = args.val;
        let trainer = Trainer::new(cfg)?;
        let design = trainer.design(&train)?;
        let (ni, no) = (design.model.spec.inputs(), design.model.outputs.count());
        if let (Some(dir), Features::DSML) = (&args.dump, features) {
            std::fs::create_dir_all(dir)?;
            // test inputs standardised with the *training* scalers
            let m = &design.model;
            let mut ws = m.workspace();
            let (mut xt, mut yt) = (Vec::new(), Vec::new());
            let mut row = vec![0f32; ni];
            let mut target = vec![0f64; no];
            let mut yrow = vec![0f32; no];
            for t in m.spec.first_frame()..test.estimate.len() {
                m.x_scaler.apply(&design_raw(m, &test, t, &mut ws), &mut row);
                xt.extend_from_slice(&row);
                m.outputs.target(&frame_error(&test.reference, &test.estimate, t), &mut target);
                m.y_scaler.apply(&target, &mut yrow);
                yt.extend_from_slice(&yrow);
            }
            let rows = design.groups.len();
            write_bytes_atomic(&dir.join("x_train.npy"), &npy(rows, ni, &design.x))?;
            write_bytes_atomic(&dir.join("y_train.npy"), &npy(rows, no, &design.y))?;
            write_bytes_atomic(&dir.join("x_test.npy"), &npy(xt.len() / ni, ni, &xt))?;
            write_bytes_atomic(&dir.join("y_test.npy"), &npy(yt.len() / no, no, &yt))?;
        }
        let rows = design.groups.len();
        let (start, cpu) = (Instant::now(), process_cpu_s());
        let model = trainer.fit_design(design)?;
        let train_s = start.elapsed().as_secs_f64();
        let train_cpu = process_cpu_s() - cpu;
        if let Predictor::Ensemble(e) = &model.predictor {
            let epochs: Vec<usize> = e.reports.iter().map(|r| r.epochs).collect();
            eprintln!("  {features}: epochs per member {epochs:?}");
        }
        // held-out RMSE in standardised target units (what sklearn reports on the dumped data)
        let mut sq = 0f64;
        let mut count = 0usize;
        let mut ws = model.workspace();
        let (mut mean, mut spread) = (vec![0f64; no], vec![0f64; no]);
        let mut target = vec![0f64; no];
        let l = test.likelihoods.as_ref().expect("synthetic likelihoods");
        for t in model.spec.first_frame()..test.estimate.len() {
            model.raw_inputs(&test.estimate, t, Some(l), &mut ws);
            model.predict(&mut ws, &mut mean, &mut spread);
            model.outputs.target(&frame_error(&test.reference, &test.estimate, t), &mut target);
            for o in 0..no {
                sq += ((mean[o] - target[o]) / model.y_scaler.std[o]).powi(2);
                count += 1;
            }
        }
        let rmse = (sq / count as f64).sqrt();
        if args.train_only {
            println!("{features}: train 5 × [{ni} × {hidden} × {no}] on {rows} frames in {train_s:.3} s, CPU {train_cpu:.2} s (held-out RMSE {rmse:.4} std units)");
            continue;
        }
        // online corrector, µs per frame: rows read from the whole test track …
        let mut times = Vec::new();
        for _ in 0..args.reps {
            let mut c = Corrector::new(model.clone());
            let start = Instant::now();
            let mut guard = 0f64;
            for (t, p) in test.estimate.iter().enumerate() {
                let out = c.push(Frame { pose: *p, likelihoods: Some(l.row(t)) })?;
                guard += out.pose.x;
            }
            let el = start.elapsed().as_secs_f64();
            std::hint::black_box(guard);
            times.push(el * 1e6 / test.estimate.len() as f64);
        }
        // … and each row freshly written into a buffer, only the push timed (two clock reads
        // per frame, ~0.05 µs, included)
        let mut fresh = Vec::new();
        let mut row = vec![0f32; l.candidates];
        for _ in 0..args.reps {
            let mut c = Corrector::new(model.clone());
            let (mut el, mut guard) = (0f64, 0f64);
            for (t, p) in test.estimate.iter().enumerate() {
                row.copy_from_slice(l.row(t));
                let start = Instant::now();
                let out = c.push(Frame { pose: *p, likelihoods: Some(&row) })?;
                el += start.elapsed().as_secs_f64();
                guard += out.pose.x;
            }
            std::hint::black_box(guard);
            fresh.push(el * 1e6 / test.estimate.len() as f64);
        }
        let fastest = times.iter().copied().fold(f64::INFINITY, f64::min);
        let above = match &model.pca {
            Some(p) => format!(
                ", {:.1} % of the likelihoods above the floor {:e}",
                100.0 * l.values.iter().filter(|v| v.abs() >= p.floor).count() as f64 / l.values.len() as f64,
                p.floor
            ),
            None => String::new(),
        };
        println!(
            "{features}: train 5 × [{ni} × {} × {no}] on {rows} frames in {train_s:.3} s (held-out RMSE {rmse:.4} std units); online Corrector median {:.3} µs/frame (fastest rep {fastest:.3}), rows freshly written {:.3} µs/frame, over {} reps of {} frames{above}",
            hidden,
            median(times),
            median(fresh),
            args.reps,
            test.estimate.len()
        );
    }
    Ok(())
}

fn design_raw(m: &Model, test: &TrainTrack, t: usize, ws: &mut Workspace) -> Vec<f64> {
    let l = test.likelihoods.as_ref().expect("synthetic likelihoods");
    m.raw_inputs(&test.estimate, t, Some(l), ws);
    ws.raw().to_vec()
}
