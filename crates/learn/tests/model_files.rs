//! Model files written by an earlier slamcorr still load and correct as they did: the files in
//! `tests/data` were written by commit b176b05 (before the Levenberg–Marquardt, Gauss–Newton and
//! variable-projection optimisers were removed), `b176b05-corrected.json` holds the poses that
//! commit's `correct` gave with them on the track below.

use slamcorr_geom::Pose2;
use slamcorr_learn::*;
use std::path::Path;

/// The test track the expected poses were computed on (no random numbers: a formula).
fn track(seed: u64, frames: usize) -> (Vec<Pose2>, Likelihoods) {
    let layout = CandidateLayout::paper();
    let mut est = vec![Pose2::identity()];
    let mut values = vec![0f32; frames * layout.len()];
    let s = seed as f64;
    for t in 1..frames {
        let tf = t as f64;
        let v = 1.0 + 0.3 * (tf / 40.0 + s).sin();
        let delta = Pose2::new(v, 0.0, 0.02 * (tf / 70.0 + s).cos());
        let e = Pose2::new(0.02 * v * if t % 3 == 0 { 1.0 } else { -0.5 }, 0.0, 1e-3 * (tf * 1.7 + s).sin());
        est.push(est[t - 1].compose(&delta.compose(&e.inverse())));
        let peak = ((t * 7 + seed as usize) % 65) * 13 + 6;
        for c in 0..layout.len() {
            values[t * layout.len() + c] =
                if c == peak { 0.5 } else { 1e-3 * (0.5 + 0.5 * ((c * 31 + t * 17) as f64).sin()) as f32 };
        }
    }
    (est, Likelihoods { candidates: 845, values })
}

#[test]
fn files_of_an_earlier_version_load_and_correct_as_they_did() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let expected: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("b176b05-corrected.json")).unwrap()).unwrap();
    let (estimate, likelihoods) = track(5, 120);
    for (name, features) in [("ds", Features::DS), ("dsml", Features::DSML)] {
        let model = Model::from_bytes(&std::fs::read(dir.join(format!("{name}-b176b05.model"))).unwrap()).unwrap();
        assert_eq!(model.spec.features, features);
        assert_eq!((model.spec.n, model.spec.k, model.spec.ml_frames), (3, 4, 2), "{name}");
        let l = Some(&likelihoods).filter(|_| features.uses_likelihoods());
        let out = correct(&model, name, &estimate, l).unwrap();
        let want: Vec<[f64; 3]> = serde_json::from_value(expected[name].clone()).unwrap();
        assert_eq!(out.len(), want.len());
        for (t, (c, w)) in out.iter().zip(&want).enumerate() {
            assert_eq!([c.pose.x, c.pose.y, c.pose.theta], *w, "{name} frame {t}");
        }
        // the correction is not the identity (the check above would otherwise be weak)
        assert!(out.iter().zip(&estimate).any(|(c, e)| (c.pose.x - e.x).abs() > 1e-3), "{name}");
        // and a file written now reads back as the same model
        assert_eq!(Model::from_bytes(&model.to_bytes().unwrap()).unwrap(), model, "{name}");
    }
}
