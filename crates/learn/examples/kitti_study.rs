//! The KITTI +dS study (DESIGN §7.2, issue 6 acceptance): train on SiMpLE estimates of sequences
//! 00–07, correct 08–10, print the frame-level table and the KITTI segment metric before and
//! after. Metrics are computed here from DESIGN §3 directly (the metrics crate is separate).
//!
//! `cargo run --release -p slamcorr-learn --example kitti_study -- [--mirror] [--rot off|center|hp:TAU]
//!  [--lin ...] [--hidden H] [--members M] [--n N] [--opt adam|lbfgs] [--kind ensemble|bias|ridge]
//!  [--seed S] [--outputs 2|3] [--full]`

use slamcorr_geom::{Pose2, Trajectory};
use slamcorr_io::{read_trajectory, TrajectoryFormat};
use slamcorr_learn::*;
use std::path::Path;

fn load(seq: &str) -> (Vec<Pose2>, Vec<Pose2>) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/kitti");
    let gt = read_trajectory(&root.join(format!("poses/{seq}.txt")), TrajectoryFormat::Kitti, None).expect("gt");
    let est =
        read_trajectory(&root.join(format!("simple_online/{seq}.txt")), TrajectoryFormat::Kitti, None).expect("est");
    (gt.poses().to_vec(), est.poses().to_vec())
}

/// (MAE, RMSE, MSD) of the frame errors ε.x (m) and ε.θ (rad) over frames `from..`.
fn table(gt: &[Pose2], est: &[Pose2], from: usize) -> [[f64; 3]; 2] {
    let mut s = [[0f64; 3]; 2];
    let n = (gt.len() - from) as f64;
    for t in from..gt.len() {
        let e = features::frame_error(gt, est, t);
        for (c, v) in [e.x, e.theta].into_iter().enumerate() {
            s[c][0] += v.abs();
            s[c][1] += v * v;
            s[c][2] += v;
        }
    }
    for c in s.iter_mut() {
        c[0] /= n;
        c[1] = (c[1] / n).sqrt();
        c[2] /= n;
    }
    s
}

/// KITTI devkit segment metric on SE(2): segments of 100..800 m every 10 frames;
/// returns (t_err %, r_err deg/100 m).
fn kitti(gt: &[Pose2], est: &[Pose2]) -> (f64, f64) {
    let dist = Trajectory::from_poses(gt.to_vec()).path_lengths_m();
    let (mut t_sum, mut r_sum, mut count) = (0.0, 0.0, 0usize);
    for first in (0..gt.len()).step_by(10) {
        for len in [100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0] {
            let Some(last) = (first..gt.len()).find(|&i| dist[i] > dist[first] + len) else { continue };
            let d_gt = gt[last].relative_to(&gt[first]);
            let d_est = est[last].relative_to(&est[first]);
            let e = d_gt.relative_to(&d_est); // (Δ_est)⁻¹ Δ_gt
            t_sum += e.translation_norm() / len;
            r_sum += e.theta.abs() / len;
            count += 1;
        }
    }
    (100.0 * t_sum / count as f64, 100.0 * (r_sum / count as f64).to_degrees())
}

fn filter(s: &str) -> Filter {
    match s {
        "off" => Filter::Off,
        "center" => Filter::Center,
        "zero" => Filter::Zero,
        _ => Filter::HighPass { frames: s.trim_start_matches("hp:").parse().expect("hp:TAU") },
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let get = |k: &str| args.iter().position(|a| a == k).map(|i| args[i + 1].clone());
    let mut cfg = TrainConfig::paper(Features::DS);
    cfg.mirror = args.iter().any(|a| a == "--mirror");
    cfg.guard = DriftGuard {
        lin: filter(&get("--lin").unwrap_or("off".into())),
        rot: filter(&get("--rot").unwrap_or("off".into())),
    };
    if let Some(v) = get("--hidden") {
        cfg.ensemble.hidden = v.parse().unwrap();
    }
    if let Some(v) = get("--members") {
        cfg.ensemble.members = v.parse().unwrap();
    }
    if let Some(v) = get("--n") {
        cfg.spec.n = v.parse().unwrap();
    }
    if let Some(v) = get("--seed") {
        cfg.seed = v.parse().unwrap();
    }
    if let Some(v) = get("--l2") {
        cfg.ensemble.optim.l2 = v.parse().unwrap();
    }
    if let Some(v) = get("--epochs") {
        cfg.ensemble.optim.max_epochs = v.parse().unwrap();
    }
    if let Some(v) = get("--patience") {
        cfg.ensemble.optim.patience = v.parse().unwrap();
    }
    if get("--outputs").as_deref() == Some("3") {
        cfg.outputs = Outputs::Three;
    }
    if get("--opt").as_deref() == Some("lbfgs") {
        cfg.ensemble.optim.optimizer = Optimizer::Lbfgs;
    }
    cfg.kind = match get("--kind").as_deref() {
        Some("bias") => ModelKind::Bias,
        Some("ridge") => ModelKind::Ridge,
        _ => ModelKind::Ensemble,
    };
    let full = args.iter().any(|a| a == "--full");
    if args.iter().any(|a| a == "--cv") {
        return cv(&cfg);
    }
    let tracks: Vec<TrainTrack> = ["00", "01", "02", "03", "04", "05", "06", "07"]
        .iter()
        .map(|s| {
            let (gt, est) = load(s);
            TrainTrack { name: s.to_string(), reference: gt, estimate: est, likelihoods: None }
        })
        .collect();
    let t0 = std::time::Instant::now();
    let model = Trainer::new(cfg.clone()).unwrap().fit(&tracks).unwrap();
    let train_s = t0.elapsed().as_secs_f64();
    let epochs: Vec<usize> = model.info.members.iter().map(|m| m.best_epoch).collect();
    println!("train {train_s:.2}s best epochs {epochs:?} train mean pred {:?}", model.train_mean_prediction);
    let mut worst = (0f64, 0f64, 0f64, 0f64);
    for seq in ["08", "09", "10"] {
        let (gt, est) = load(seq);
        let out = correct(&model, seq, &est, None).unwrap();
        let cor: Vec<Pose2> = out.iter().map(|c| c.pose).collect();
        let from = model.spec.first_frame();
        let raw = table(&gt, &est, from);
        let new = table(&gt, &cor, from);
        let (tr, rr) = kitti(&gt, &est);
        let (tc, rc) = kitti(&gt, &cor);
        let nrmse = [100.0 * new[0][1] / raw[0][1], 100.0 * new[1][1] / raw[1][1]];
        println!(
            "{seq}: NRMSE lin {:5.1}% rot {:5.1}% | t_err {tr:.3} -> {tc:.3} ({:+.1}%)  r_err {rr:.4} -> {rc:.4} ({:+.1}%) | MSD rot raw {:+.2e} cor {:+.2e}",
            nrmse[0], nrmse[1], 100.0 * (tc / tr - 1.0), 100.0 * (rc / rr - 1.0), raw[1][2], new[1][2]
        );
        if full {
            for (c, name, unit) in [(0usize, "lin", 100.0), (1, "rot", 180.0 / std::f64::consts::PI)] {
                println!(
                    "   {name} raw MAE {:.4} RMSE {:.4} MSD {:+.4} | cor MAE {:.4} RMSE {:.4} MSD {:+.4} | NMAE {:.1}% NRMSE {:.1}% dMSD {:+.4}",
                    raw[c][0] * unit, raw[c][1] * unit, raw[c][2] * unit, new[c][0] * unit, new[c][1] * unit, new[c][2] * unit,
                    100.0 * new[c][0] / raw[c][0], 100.0 * new[c][1] / raw[c][1], (new[c][2].abs() - raw[c][2].abs()) * unit
                );
            }
        }
        worst.0 = worst.0.max(nrmse[0]);
        worst.1 = worst.1.max(nrmse[1]);
        worst.2 = worst.2.max(tc / tr);
        worst.3 = worst.3.max(rc / rr);
    }
    println!("WORST nrmse lin {:.1} rot {:.1} t_ratio {:.3} r_ratio {:.3}", worst.0, worst.1, worst.2, worst.3);
}

/// Leave-one-sequence-out over the training sequences 00–07 only: one model per fold, every
/// drift-guard setting evaluated on the held-out sequence (the guard does not change training).
fn cv(cfg: &TrainConfig) {
    let seqs = ["00", "01", "02", "03", "04", "05", "06", "07"];
    let data: Vec<(Vec<Pose2>, Vec<Pose2>)> = seqs.iter().map(|s| load(s)).collect();
    let hp = |f: f64| Filter::HighPass { frames: f };
    let guards = [
        ("off/off", DriftGuard::OFF),
        ("hp30/hp30", DriftGuard { lin: hp(30.0), rot: hp(30.0) }),
        ("hp10/hp10", DriftGuard { lin: hp(10.0), rot: hp(10.0) }),
        ("hp10/hp5", DriftGuard { lin: hp(10.0), rot: hp(5.0) }),
        ("hp10/hp3", DriftGuard { lin: hp(10.0), rot: hp(3.0) }),
        ("hp5/hp5", DriftGuard { lin: hp(5.0), rot: hp(5.0) }),
        ("hp5/hp3", DriftGuard { lin: hp(5.0), rot: hp(3.0) }),
        ("hp3/hp3", DriftGuard { lin: hp(3.0), rot: hp(3.0) }),
        ("hp10/zero", DriftGuard { lin: hp(10.0), rot: Filter::Zero }),
    ];
    // per guard: sums of NRMSE lin, rot, log t ratio, log r ratio; and worst ratios
    let mut acc = vec![[0f64; 6]; guards.len()];
    for (i, seq) in seqs.iter().enumerate() {
        let tracks: Vec<TrainTrack> = (0..seqs.len())
            .filter(|&j| j != i)
            .map(|j| TrainTrack {
                name: seqs[j].into(),
                reference: data[j].0.clone(),
                estimate: data[j].1.clone(),
                likelihoods: None,
            })
            .collect();
        let mut model = Trainer::new(cfg.clone()).unwrap().fit(&tracks).unwrap();
        let (gt, est) = &data[i];
        let raw = table(gt, est, model.spec.first_frame());
        let (tr, rr) = kitti(gt, est);
        for (g, (_, guard)) in guards.iter().enumerate() {
            model.guard = *guard;
            let cor: Vec<Pose2> = correct(&model, seq, est, None).unwrap().iter().map(|c| c.pose).collect();
            let new = table(gt, &cor, model.spec.first_frame());
            let (tc, rc) = kitti(gt, &cor);
            let a = &mut acc[g];
            a[0] += new[0][1] / raw[0][1] / seqs.len() as f64;
            a[1] += new[1][1] / raw[1][1] / seqs.len() as f64;
            a[2] += (tc / tr).ln() / seqs.len() as f64;
            a[3] += (rc / rr).ln() / seqs.len() as f64;
            a[4] = a[4].max(tc / tr);
            a[5] = a[5].max(rc / rr);
        }
    }
    for ((name, _), a) in guards.iter().zip(&acc) {
        println!(
            "CV {name:10} mean NRMSE lin {:5.1}% rot {:5.1}% | geo-mean t ratio {:.3} r ratio {:.3} | worst t {:.3} r {:.3}",
            100.0 * a[0], 100.0 * a[1], a[2].exp(), a[3].exp(), a[4], a[5]
        );
    }
}
