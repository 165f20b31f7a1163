//! Cross-checks between the metrics on random trajectories (seeded by proptest): identities that
//! hold by the algebra, so a sign or frame slip in one metric shows up against another. The seed
//! is fixed: every run tests the same cases.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use slamcorr_geom::{Pose2, Relation, Trajectory};
use slamcorr_metrics::{ape, frame_errors, kitti_segments, relations_error, rpe, Alignment, RpeParams};

fn walk(steps: Vec<(f64, f64, f64)>) -> Trajectory {
    let mut t = Trajectory::with_capacity(steps.len() + 1);
    let mut p = Pose2::identity();
    t.push(0.0, p);
    for (k, (x, y, th)) in steps.into_iter().enumerate() {
        p = p.compose(&Pose2::new(x, y, th));
        t.push((k + 1) as f64, p);
    }
    t
}

fn noisy_pair(n: usize) -> impl Strategy<Value = (Trajectory, Trajectory)> {
    // Forward steps of at least 1.3 m: 80 of them make a path longer than KITTI's 100 m.
    let step = (1.3..3.0f64, -0.2..0.2f64, -0.3..0.3f64);
    let noise = (-0.05..0.05f64, -0.02..0.02f64, -0.01..0.01f64);
    (prop::collection::vec(step, n), prop::collection::vec(noise, n)).prop_map(|(steps, noise)| {
        let est: Vec<_> = steps.iter().zip(&noise).map(|(s, e)| (s.0 + e.0, s.1 + e.1, s.2 + e.2)).collect();
        (walk(steps), walk(est))
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, rng_seed: RngSeed::Fixed(0x5eed_0002), ..ProptestConfig::default() })]

    /// RPE with Δ = 1 frame is `E = δ̂ ⊖ δ`, the inverse of the frame error `ε = δ ⊖ δ̂`:
    /// same translation norm, opposite angle.
    #[test]
    fn rpe_one_frame_is_the_inverse_frame_error((gt, est) in noisy_pair(20)) {
        let fe = frame_errors(&gt, &est).unwrap();
        let r = rpe(&gt, &est, &RpeParams::default()).unwrap();
        for (e, (t, a)) in fe.errors.iter().zip(r.trans_m.iter().zip(&r.rot_rad)) {
            prop_assert!((e.translation_norm() - t).abs() < 1e-9);
            prop_assert!((e.theta.abs() - a).abs() < 1e-12);
        }
    }

    /// Moving the whole estimate rigidly changes neither frame errors, RPE, KITTI segments nor
    /// the aligned APE.
    #[test]
    fn relative_metrics_ignore_a_rigid_motion_of_the_estimate(
        (gt, est) in noisy_pair(80), x in -50.0..50.0f64, y in -50.0..50.0f64, th in -3.0..3.0f64,
    ) {
        let moved = est.transformed(&Pose2::new(x, y, th));
        let a = frame_errors(&gt, &est).unwrap();
        let b = frame_errors(&gt, &moved).unwrap();
        for (p, q) in a.errors.iter().zip(&b.errors) {
            prop_assert!((p.x - q.x).abs() < 1e-9 && (p.y - q.y).abs() < 1e-9 && (p.theta - q.theta).abs() < 1e-9);
        }
        let r1 = rpe(&gt, &est, &RpeParams { delta: 5.0, all_pairs: true, ..Default::default() }).unwrap();
        let r2 = rpe(&gt, &moved, &RpeParams { delta: 5.0, all_pairs: true, ..Default::default() }).unwrap();
        prop_assert!((r1.trans.rmse - r2.trans.rmse).abs() < 1e-9);
        let k1 = kitti_segments(&gt, &est).unwrap().unwrap();
        let k2 = kitti_segments(&gt, &moved).unwrap().unwrap();
        prop_assert_eq!(k1.segments, k2.segments);
        prop_assert!((k1.t_err_pct - k2.t_err_pct).abs() < 1e-7);
        let a1 = ape(&gt, &est, Alignment::Se2).unwrap();
        let a2 = ape(&gt, &moved, Alignment::Se2).unwrap();
        prop_assert!((a1.trans.rmse - a2.trans.rmse).abs() < 1e-7);
    }

    /// The SE(2) alignment never does worse than no alignment (it is the least-squares optimum).
    #[test]
    fn alignment_never_increases_the_position_rmse((gt, est) in noisy_pair(30)) {
        let raw = ape(&gt, &est, Alignment::None).unwrap();
        let aligned = ape(&gt, &est, Alignment::Se2).unwrap();
        prop_assert!(aligned.trans.rmse <= raw.trans.rmse + 1e-12);
    }

    /// Relations taken from the ground truth itself score the estimate like RPE with the same
    /// pairs (E = δ_gt ⊖ δ_est is the inverse of RPE's E).
    #[test]
    fn relations_from_ground_truth_agree_with_rpe((gt, est) in noisy_pair(30)) {
        let r = rpe(&gt, &est, &RpeParams { delta: 3.0, ..Default::default() }).unwrap();
        let relations: Vec<Relation> = r.pairs.iter().map(|&(i, j)| Relation {
            t1_s: gt.stamps()[i],
            t2_s: gt.stamps()[j],
            delta: gt.poses()[j].relative_to(&gt.poses()[i]),
        }).collect();
        let rel = relations_error(&est, &relations, 0.01, 0.0).unwrap();
        prop_assert_eq!((rel.count, rel.unmatched), (r.pairs.len(), 0));
        prop_assert!((rel.trans_abs_m.mean - r.trans.mean).abs() < 1e-9);
        prop_assert!((rel.rot_abs_rad.mean - r.rot.mean).abs() < 1e-12);
    }
}
