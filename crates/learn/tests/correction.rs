//! End-to-end tests of the learn crate on a synthetic SLAM with likelihoods: online equals offline
//! bit for bit, the inputs are the raw poses, the model file round-trips exactly, and bad inputs
//! are refused with a clear message.

mod common;

use common::{nrmse_pct, Rng};
use slamcorr_geom::Pose2;
use slamcorr_learn::*;

/// A synthetic track: a curvy ground truth, an estimate whose displacements carry an oscillating
/// error, and 845 "likelihoods" peaked at a candidate that depends on the heading error.
fn track(seed: u64, frames: usize) -> TrainTrack {
    let mut r = Rng::new(seed);
    let layout = CandidateLayout::paper();
    let (mut gt, mut est) = (vec![Pose2::identity()], vec![Pose2::new(1.0, 2.0, 0.3)]);
    let mut values = vec![0f32; frames * layout.len()];
    for t in 1..frames {
        let v = 1.0 + 0.3 * (t as f64 / 40.0).sin();
        let w = 0.02 * (t as f64 / 70.0 + seed as f64).cos();
        let delta = Pose2::new(v, 0.0, w);
        let e_theta = 2e-3 * if t % 2 == 0 { 1.0 } else { -1.0 } + 5e-4 * (r.next_f64() - 0.5);
        let e_x = 0.02 * v * if t % 3 == 0 { 1.0 } else { -0.5 };
        gt.push(gt[t - 1].compose(&delta));
        est.push(est[t - 1].compose(&delta.compose(&Pose2::new(e_x, 0.0, e_theta).inverse())));
        peaked_row(&mut values[t * layout.len()..(t + 1) * layout.len()], e_theta > 0.0, &mut r);
    }
    with_likelihoods(format!("synthetic-{seed}"), gt, est, values)
}

/// One frame's likelihoods (`row`, 845 values): half the mass on the candidate at no position
/// offset one heading step up (`up`) or down from the centre, the rest spread evenly, and a little
/// noise drawn from `r`.
fn peaked_row(row: &mut [f32], up: bool, r: &mut Rng) {
    let peak = if up { 33 } else { 31 } * 13 + 6;
    for (c, v) in row.iter_mut().enumerate() {
        *v = if c == peak { 0.5 } else { 0.5 / 844.0 } + 1e-4 * r.next_f64() as f32;
    }
}

/// The training track of a reference, an estimate and their likelihoods (845 a frame).
fn with_likelihoods(name: String, reference: Vec<Pose2>, estimate: Vec<Pose2>, values: Vec<f32>) -> TrainTrack {
    TrainTrack { name, reference, estimate, likelihoods: Some(Likelihoods { candidates: 845, values }) }
}

fn config(features: Features) -> TrainConfig {
    let mut cfg = TrainConfig::paper(features);
    cfg.spec.k = 6;
    cfg.ensemble.members = 3;
    cfg.ensemble.optim.max_epochs = 30;
    cfg
}

fn trained(features: Features) -> (Model, TrainTrack) {
    trained_with(config(features))
}

fn trained_with(cfg: TrainConfig) -> (Model, TrainTrack) {
    let tracks: Vec<TrainTrack> = (0..3).map(|s| track(s, 600)).collect();
    let model = Trainer::new(cfg).unwrap().fit(&tracks).unwrap();
    (model, track(9, 500))
}

#[test]
fn online_corrector_equals_offline_correct_bit_for_bit() {
    for (features, ml_frames) in
        [(Features::DS, 1), (Features::ML, 1), (Features::DSML, 1), (Features::ML, 2), (Features::DSML, 2)]
    {
        let mut cfg = config(features);
        cfg.spec.ml_frames = ml_frames;
        let (model, test) = trained_with(cfg);
        assert_eq!(
            model.spec.inputs(),
            if features == Features::DS { 6 } else { 6 * ml_frames + if features == Features::DSML { 6 } else { 0 } }
        );
        let l = test.likelihoods.as_ref().filter(|_| features.uses_likelihoods());
        let offline = correct(&model, "test", &test.estimate, l).unwrap();
        let mut online = Corrector::new(model.clone());
        for (t, pose) in test.estimate.iter().enumerate() {
            let frame = Frame { pose: *pose, likelihoods: l.map(|l| l.row(t)) };
            let got = online.push(frame).unwrap();
            // PartialEq on f64 fields: bit-identical values (no NaN here)
            assert_eq!(got, offline[t], "{features} m {ml_frames} frame {t}");
        }
        assert_eq!(offline.iter().filter(|c| !c.corrected).count(), model.spec.first_frame());
        assert!(offline.iter().any(|c| c.uncertainty.theta > 0.0), "ensemble spread is exposed");
    }
}

#[test]
fn inputs_are_the_raw_poses_never_the_corrected_ones() {
    let (model, test) = trained(Features::DS);
    let out = correct(&model, "test", &test.estimate, None).unwrap();
    // The corrected path really differs from the raw one …
    let moved = out.iter().zip(&test.estimate).filter(|(c, e)| (c.pose.x - e.x).abs() > 1e-6).count();
    assert!(moved > 400, "only {moved} poses moved");
    // … yet each frame's prediction is exactly the model applied to the raw poses.
    let mut ws = model.workspace();
    let (mut mean, mut spread) = ([0f64; 2], [0f64; 2]);
    for (t, c) in out.iter().enumerate().skip(model.spec.first_frame()) {
        model.raw_inputs(&test.estimate, t, None, &mut ws);
        model.predict(&mut ws, &mut mean, &mut spread);
        assert_eq!(c.predicted, model.outputs.correction(&mean), "frame {t}");
    }
    // and predictions from the corrected poses would differ
    let corrected: Vec<Pose2> = out.iter().map(|c| c.pose).collect();
    let t = 300;
    model.raw_inputs(&corrected, t, None, &mut ws);
    model.predict(&mut ws, &mut mean, &mut spread);
    assert_ne!(out[t].predicted, model.outputs.correction(&mean));
}

#[test]
fn correction_beats_raw_and_the_baselines_on_held_out_data() {
    let tracks: Vec<TrainTrack> = (0..3).map(|s| track(s, 1500)).collect();
    let test = track(7, 1500);
    let nrmse = |kind: ModelKind| {
        let mut cfg = config(Features::DS);
        cfg.kind = kind;
        cfg.ensemble.optim.max_epochs = 100;
        cfg.guard = DriftGuard::OFF;
        let model = Trainer::new(cfg).unwrap().fit(&tracks).unwrap();
        let cor: Vec<Pose2> = correct(&model, "t", &test.estimate, None).unwrap().iter().map(|c| c.pose).collect();
        nrmse_pct(&test.reference, &test.estimate, &cor)
    };
    let ens = nrmse(ModelKind::Ensemble);
    let ridge = nrmse(ModelKind::Ridge);
    let bias = nrmse(ModelKind::Bias);
    eprintln!("held-out NRMSE lin / rot %: ensemble {ens:.3?}, ridge {ridge:.3?}, bias {bias:.3?}");
    assert!(ens[0] < 90.0 && ens[1] < 30.0, "ensemble NRMSE {ens:?} % (raw: 100 %)");
    assert!(bias[0] > 99.0 && bias[1] > 99.0, "a constant cannot predict an oscillation: {bias:?} %");
    assert!(ens[0] < bias[0] && ens[1] < bias[1], "ensemble {ens:?} % vs bias {bias:?} %");
    assert!(ens[0] < ridge[0] && ens[1] < ridge[1], "ensemble {ens:?} % vs ridge {ridge:?} %");
}

/// A track whose heading error at frame `t` is announced by the likelihood peak of frame `t − 1`
/// only (a random sign each frame): the current distribution says nothing about it.
fn track_with_lagged_peaks(seed: u64, frames: usize) -> TrainTrack {
    let mut r = Rng::new(seed + 100);
    let layout = CandidateLayout::paper();
    let signs: Vec<f64> = (0..frames + 1).map(|_| if r.next_f64() < 0.5 { -1.0 } else { 1.0 }).collect();
    let (mut gt, mut est) = (vec![Pose2::identity()], vec![Pose2::identity()]);
    let mut values = vec![0f32; frames * layout.len()];
    for t in 0..frames {
        if t > 0 {
            let delta = Pose2::new(1.0, 0.0, 0.01);
            gt.push(gt[t - 1].compose(&delta));
            est.push(est[t - 1].compose(&delta.compose(&Pose2::new(0.0, 0.0, 2e-3 * signs[t]).inverse())));
        }
        peaked_row(&mut values[t * layout.len()..(t + 1) * layout.len()], signs[t + 1] > 0.0, &mut r);
    }
    with_likelihoods(format!("lagged-{seed}"), gt, est, values)
}

#[test]
fn the_previous_distribution_feeds_the_ml_part_with_two_frames() {
    let tracks: Vec<TrainTrack> = (0..3).map(|s| track_with_lagged_peaks(s, 800)).collect();
    let test = track_with_lagged_peaks(11, 800);
    let rot = |ml_frames: usize| {
        let mut cfg = config(Features::ML);
        cfg.spec.ml_frames = ml_frames;
        cfg.guard = DriftGuard::OFF;
        cfg.shrink = Shrink::Off;
        cfg.ensemble.optim.max_epochs = 100;
        let model = Trainer::new(cfg).unwrap().fit(&tracks).unwrap();
        let cor: Vec<Pose2> =
            correct(&model, "t", &test.estimate, test.likelihoods.as_ref()).unwrap().iter().map(|c| c.pose).collect();
        nrmse_pct(&test.reference, &test.estimate, &cor)[1]
    };
    let (one, two) = (rot(1), rot(2));
    assert!(one > 90.0, "the current frame's distribution cannot know the next error: NRMSE rot {one} %");
    assert!(two < 30.0, "the previous frame's distribution announces it: NRMSE rot {two} %");
}

#[test]
fn model_file_round_trips_and_training_is_deterministic() {
    let tracks: Vec<TrainTrack> = (0..3).map(|s| track(s, 400)).collect();
    let cfg = config(Features::DSML);
    let a = Trainer::new(cfg.clone()).unwrap().fit(&tracks).unwrap();
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let b = one_thread.install(|| Trainer::new(cfg.clone()).unwrap().fit(&tracks).unwrap());
    let bytes = a.to_bytes().unwrap();
    assert_eq!(bytes, b.to_bytes().unwrap(), "same seed, any thread count: same bytes");
    let back = Model::from_bytes(&bytes).unwrap();
    assert!(back.pca == a.pca, "pca");
    assert!(back.x_scaler == a.x_scaler && back.y_scaler == a.y_scaler, "scalers");
    assert!(back.predictor == a.predictor, "predictor");
    assert!(back.info == a.info, "info");
    assert!(back == a, "model");
    let mut other = cfg;
    other.seed = 1;
    assert_ne!(Trainer::new(other).unwrap().fit(&tracks).unwrap().to_bytes().unwrap(), bytes);
    // ridge and bias models too
    for kind in [ModelKind::Ridge, ModelKind::Bias] {
        let mut c = config(Features::DS);
        c.kind = kind;
        let m = Trainer::new(c).unwrap().fit(&tracks).unwrap();
        assert!(Model::from_bytes(&m.to_bytes().unwrap()).unwrap() == m, "{kind:?} round trip");
    }
}

#[test]
fn bad_model_files_and_inputs_are_refused_with_a_message() {
    let tracks: Vec<TrainTrack> = (0..2).map(|s| track(s, 300)).collect();
    let model = Trainer::new(config(Features::DSML)).unwrap().fit(&tracks).unwrap();
    let bytes = model.to_bytes().unwrap();
    // truncated
    for cut in [0, 7, 100, bytes.len() / 2, bytes.len() - 1] {
        let err = Model::from_bytes(&bytes[..cut]).unwrap_err().to_string();
        assert!(err.contains("truncated"), "cut at {cut}: {err}");
    }
    // other features
    let err = model.check_compatible(Features::DS, None).unwrap_err().to_string();
    assert!(err.contains("trained on dsml features") && err.contains("ds features"), "{err}");
    // other candidate layout
    let mut layout = CandidateLayout::paper();
    layout.order = CandidateOrder::PositionMajor;
    let err = model.check_compatible(Features::DSML, Some(&layout)).unwrap_err().to_string();
    assert!(err.contains("candidate layout differs"), "{err}");
    assert!(model.check_compatible(Features::DSML, Some(&CandidateLayout::paper())).is_ok());
    // too few frames
    let short = &tracks[0].estimate[..3];
    let err = correct(&model, "short", short, tracks[0].likelihoods.as_ref()).unwrap_err().to_string();
    assert!(err.contains("3 frames") && err.contains("at least 4"), "{err}");
    // no likelihoods for an ML model
    let err = correct(&model, "run", &tracks[0].estimate, None).unwrap_err().to_string();
    assert!(err.contains("need the SLAM's likelihoods"), "{err}");
    // wrong likelihood width online
    let mut c = Corrector::new(model.clone());
    for t in 0..3 {
        c.push(Frame { pose: tracks[0].estimate[t], likelihoods: None }).unwrap();
    }
    let err = c.push(Frame { pose: tracks[0].estimate[3], likelihoods: Some(&[0.0; 10]) }).unwrap_err().to_string();
    assert!(err.contains("10 likelihoods") && err.contains("845"), "{err}");
    // a tampered shape in the header is caught: the header says 24 hidden units, the tensors
    // hold 25 (the same length, so the file is still a readable safetensors file)
    let (from, to) = (br#"\"hidden\":25"#, br#"\"hidden\":24"#);
    let at = bytes.windows(from.len()).position(|w| w == from).expect("the header holds the hidden size");
    let mut tampered = bytes.clone();
    tampered[at..at + to.len()].copy_from_slice(to);
    let err = Model::from_bytes(&tampered).unwrap_err().to_string();
    assert!(err.contains("checksum mismatch"), "{err}");
    // the shape check on its own: the same tampering in a version-4 file (no checksum)
    let (from, to) = (br#"\"version\":5"#, br#"\"version\":4"#);
    let at = tampered.windows(from.len()).position(|w| w == from).expect("the header holds the version");
    tampered[at..at + to.len()].copy_from_slice(to);
    let err = Model::from_bytes(&tampered).unwrap_err().to_string();
    assert!(err.contains("tensor member0_w1: F32 [12, 25], expected F32 [12, 24]"), "{err}");
    // invalid configs
    let mut cfg = config(Features::ML);
    cfg.layout = None;
    assert!(Trainer::new(cfg).is_err());
}

#[test]
fn selection_scores_every_candidate_on_held_out_tracks_only() {
    let tracks: Vec<TrainTrack> = (0..3).map(|s| track(s, 1500)).collect();
    let mut base = config(Features::DS);
    base.guard = DriftGuard::OFF;
    base.ensemble.optim.max_epochs = 100;
    let grid = SelectConfig {
        n: vec![1, 3],
        k: vec![24],
        ml_frames: vec![1],
        hidden: vec![8],
        members: vec![2],
        folds: 3,
        guards: vec![],
    };
    let mut calls = Vec::new();
    let (best, scores) = select(&base, &grid, &tracks, &mut |d, t| calls.push((d, t))).unwrap();
    assert_eq!(scores.len(), 2);
    assert_eq!(calls.last(), Some(&(6, 6)), "2 candidates × 3 folds");
    // n = 1 cannot see the lag-2/3 structure of this error; n = 3 can
    assert!(scores[1].score < scores[0].score, "{scores:?}");
    assert_eq!(best.spec.n, 3);
    assert!(select(&base, &grid, &tracks[..1], &mut |_, _| {}).is_err(), "one track cannot be cross-validated");
}

#[test]
fn a_version_3_file_reads_as_map_axes_and_a_vehicle_model_round_trips() {
    let mut cfg = config(Features::ML);
    cfg.spec.ml_axes = MlAxes::Map;
    let (model, _) = trained_with(cfg);
    let bytes = model.to_bytes().unwrap();
    // The same file as version 3 wrote it: no `ml_axes` in the spec.
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
    let v3_header = header.replace(r#"\"version\":5"#, r#"\"version\":3"#).replace(r#",\"ml_axes\":\"Map\""#, "");
    assert_eq!(v3_header.len() + r#",\"ml_axes\":\"Map\""#.len(), header.len(), "{header}");
    let mut v3 = (v3_header.len() as u64).to_le_bytes().to_vec();
    v3.extend_from_slice(v3_header.as_bytes());
    v3.extend_from_slice(&bytes[8 + n..]);
    let back = Model::from_bytes(&v3).unwrap();
    assert_eq!(back.spec.ml_axes, MlAxes::Map);
    assert_eq!(back, model);
    // The default (vehicle axes) survives the file, and differs from the map-axes model.
    let (vehicle, test) = trained(Features::ML);
    assert_eq!(vehicle.spec.ml_axes, MlAxes::Vehicle);
    assert_eq!(Model::from_bytes(&vehicle.to_bytes().unwrap()).unwrap(), vehicle);
    let l = test.likelihoods.as_ref();
    assert_ne!(correct(&vehicle, "t", &test.estimate, l).unwrap(), correct(&model, "t", &test.estimate, l).unwrap());
    // Online equals offline through every quarter turn (a track turning 0.05 rad a frame), over
    // two distributions (the previous frame's turned by its own heading).
    let mut cfg = config(Features::DSML);
    cfg.spec.ml_frames = 2;
    let (vehicle, mut test) = trained_with(cfg);
    for (t, p) in test.estimate.iter_mut().enumerate() {
        *p = Pose2::new(0.0, 0.0, 0.05 * t as f64).compose(p);
    }
    let l = test.likelihoods.as_ref();
    let offline = correct(&vehicle, "turning", &test.estimate, l).unwrap();
    let mut online = Corrector::new(vehicle);
    for (t, pose) in test.estimate.iter().enumerate() {
        assert_eq!(
            online.push(Frame { pose: *pose, likelihoods: l.map(|l| l.row(t)) }).unwrap(),
            offline[t],
            "frame {t}"
        );
    }
}
