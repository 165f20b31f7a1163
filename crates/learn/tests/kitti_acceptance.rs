//! Acceptance on real data, with the defaults (`TrainConfig::default()`, what `slamcorr train
//! --features ds` trains): +dS trained on the SiMpLE estimates of KITTI 00–07, applied to 08, 09,
//! 10. Frame-level NRMSE (metrics crate: `frame_errors`, `error_table`, `compare`) lin ≤ 60 % and
//! rot ≤ 82 %, and the KITTI segment drift (`kitti_segments`) of the corrected path at most
//! 1.02 × the raw one, on each sequence. The ensemble's spread (`CorrectedPose::uncertainty`)
//! is scored too (`metrics::calibration` against the error left in each corrected frame): it
//! ranks the frames' errors only weakly, Spearman between 0 and 0.3 on each sequence and
//! component (README, "Correction models").
//!
//! The defaults are mirror augmentation, n = 7, λ = 8, ξ = 5, the drift guard τ 5 / 3 frames,
//! out-of-fold shrinkage and Adam then L-BFGS, chosen by leave-one-sequence-out cross-validation
//! on 00–07 and by the optimiser measurements (BENCHMARKS.md, "learn" and "Training").

use slamcorr_geom::Trajectory;
use slamcorr_io::{read_trajectory, TrajectoryFormat};
use slamcorr_learn::{correct, Features, TrainConfig, TrainTrack, Trainer};
use slamcorr_metrics as metrics;
use std::path::Path;

fn load(kind: &str, seq: &str) -> Trajectory {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/kitti");
    assert!(root.is_dir(), "real data missing: {} must exist (the repo's ../shared/data)", root.display());
    read_trajectory(&root.join(format!("{kind}/{seq}.txt")), TrajectoryFormat::Kitti, None).expect("KITTI file reads")
}

#[test]
fn kitti_ds_with_the_defaults_lowers_frame_errors_without_adding_drift() {
    let tracks: Vec<TrainTrack> = ["00", "01", "02", "03", "04", "05", "06", "07"]
        .iter()
        .map(|s| TrainTrack {
            name: s.to_string(),
            reference: load("poses", s).poses().to_vec(),
            estimate: load("simple_online", s).poses().to_vec(),
            likelihoods: None,
        })
        .collect();
    let cfg = TrainConfig::default();
    // what the CLI's `--features ds` starts from
    assert_eq!(TrainConfig::for_features(Features::DS), cfg);
    assert_eq!((cfg.spec.features, cfg.spec.n, cfg.ensemble.hidden, cfg.mirror), (Features::DS, 7, 8, true));
    let model = Trainer::new(cfg).unwrap().fit(&tracks).unwrap();
    for seq in ["08", "09", "10"] {
        let gt = load("poses", seq);
        let est = load("simple_online", seq);
        let out = correct(&model, seq, est.poses(), None).unwrap();
        let cor = Trajectory::new(est.stamps().to_vec(), out.iter().map(|c| c.pose).collect());
        let raw_t = metrics::error_table(&metrics::frame_errors(&gt, &est).unwrap());
        let cor_e = metrics::frame_errors(&gt, &cor).unwrap();
        let cor_t = metrics::error_table(&cor_e);
        // ε_t is errors[t − 1]; the spread of frame t is that of its correction.
        let pairs: Vec<_> =
            (1..out.len()).filter(|&t| out[t].corrected).map(|t| (cor_e.errors[t - 1], out[t])).collect();
        let calibrated = |err: fn(&slamcorr_geom::Pose2) -> f64| {
            let (e, s): (Vec<f64>, Vec<f64>) = pairs.iter().map(|(e, c)| (err(e).abs(), err(&c.uncertainty))).unzip();
            metrics::calibration(&e, &s, 10).unwrap().spearman.unwrap()
        };
        let (rho_lin, rho_rot) = (calibrated(|p| p.x), calibrated(|p| p.theta));
        let lin = metrics::compare(&raw_t.lin_m, &cor_t.lin_m).nrmse_pct;
        let rot = metrics::compare(&raw_t.rot_rad, &cor_t.rot_rad).nrmse_pct;
        let k_raw = metrics::kitti_segments(&gt, &est).unwrap().expect("segments");
        let k_cor = metrics::kitti_segments(&gt, &cor).unwrap().expect("segments");
        let t_ratio = k_cor.t_err_pct / k_raw.t_err_pct;
        let r_ratio = k_cor.r_err_deg_per_100m / k_raw.r_err_deg_per_100m;
        eprintln!(
            "{seq}: NRMSE lin {lin:.2} % rot {rot:.2} %, t_err {:.4} -> {:.4} % (×{t_ratio:.4}), r_err {:.5} -> {:.5} (×{r_ratio:.4})",
            k_raw.t_err_pct, k_cor.t_err_pct, k_raw.r_err_deg_per_100m, k_cor.r_err_deg_per_100m
        );
        eprintln!("{seq}: spread vs |error| of the corrected frames: Spearman lin {rho_lin:+.3} rot {rho_rot:+.3}");
        for rho in [rho_lin, rho_rot] {
            assert!((0.0..0.3).contains(&rho), "{seq}: Spearman {rho:.3}; the README says weak (0 .. 0.3)");
        }
        assert!(lin <= 60.0, "{seq}: NRMSE lin {lin:.1} %");
        assert!(rot <= 82.0, "{seq}: NRMSE rot {rot:.1} %");
        assert!(t_ratio <= 1.02, "{seq}: t_err ratio {t_ratio:.4}");
        assert!(r_ratio <= 1.02, "{seq}: r_err ratio {r_ratio:.4}");
    }
}
