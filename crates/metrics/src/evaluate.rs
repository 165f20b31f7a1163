//! Every metric of one estimate against its reference in one serde type (docs/design.md §3): the seed
//! paper's frame table (eq. 1–2, Tables II–V) per component, relative to a raw estimate when one
//! is given, next to the trajectory-level RPE, APE and KITTI segments. `slamcorr eval --json`
//! writes it and `results.json` holds one per track and module.
//!
//! Units are SI and named in every serialized field (`mae_m`, `rmse_rad`, `trans_m.rmse`);
//! reports convert to centimetres and degrees when they print (`slamcorr_geom::units`). The one
//! exception is the KITTI segment metric, kept in the benchmark's own units (`t_err_pct`,
//! `r_err_deg_per_100m`) as every KITTI table prints them.

use crate::table::{compare, error_table, ComponentStats, Relative};
use crate::{ape, frame_errors, kitti_segments, rpe, Alignment, Error, KittiResult, Result, RpeParams, Stats};
use serde::{Deserialize, Serialize};
use slamcorr_geom::Trajectory;

/// What [`evaluate`] computes. `Default` is the experiment's setting: RPE over consecutive frames
/// and the APE of the estimate anchored at the reference's first pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalParams {
    pub rpe: RpeParams,
    pub alignment: Alignment,
}

impl Default for EvalParams {
    fn default() -> Self {
        EvalParams { rpe: RpeParams::default(), alignment: Alignment::FirstPose }
    }
}

/// Frame-table statistics of a length component (along-track `ε.x` or lateral `ε.y`), metres.
/// The relative fields are against the raw estimate and absent without one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearErrors {
    /// mean |e|
    pub mae_m: f64,
    /// sqrt(mean e²)
    pub rmse_m: f64,
    /// mean e (signed: the bias)
    pub msd_m: f64,
    /// 100 · MAE′ / MAE
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nmae_pct: Option<f64>,
    /// 100 · RMSE′ / RMSE
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nrmse_pct: Option<f64>,
    /// |MSD′| − |MSD| (negative: the correction reduced the bias)
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dmsd_m: Option<f64>,
}

/// Frame-table statistics of the heading component `ε.θ`, radians (fields as [`LinearErrors`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngularErrors {
    pub mae_rad: f64,
    pub rmse_rad: f64,
    pub msd_rad: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nmae_pct: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nrmse_pct: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dmsd_rad: Option<f64>,
}

/// The RPE's parameters (flattened: `delta`, `delta_unit`, ...) and evo's statistics of its
/// translation (metres) and rotation (radians) parts; `trans_m.n` is the number of pairs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RpeSummary {
    #[serde(flatten)]
    pub params: RpeParams,
    pub trans_m: Stats,
    pub rot_rad: Stats,
}

/// The APE's alignment and evo's statistics of its translation (metres) and rotation (radians)
/// parts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ApeSummary {
    pub alignment: Alignment,
    pub trans_m: Stats,
    pub rot_rad: Stats,
}

/// Every number of one estimate against its reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Number of frame errors (paired poses − 1).
    pub frames: usize,
    pub lin: LinearErrors,
    pub rot: AngularErrors,
    pub lateral: LinearErrors,
    pub rpe: RpeSummary,
    pub ape: ApeSummary,
    /// `None` when the reference path is shorter than the shortest KITTI segment (100 m).
    #[serde(default)]
    pub kitti: Option<KittiResult>,
}

/// Scores `estimate` against `reference` (paired pose by pose: [`crate::pair_frames`] first).
/// With `raw`, the evaluation of the uncorrected estimate on the same frames, the frame table
/// gets its relative fields (NMAE, NRMSE, dMSD).
pub fn evaluate(
    reference: &Trajectory,
    estimate: &Trajectory,
    raw: Option<&Evaluation>,
    params: &EvalParams,
) -> Result<Evaluation> {
    let table = error_table(&frame_errors(reference, estimate)?);
    if let Some(raw) = raw.filter(|r| r.frames != table.frames) {
        return Err(Error::RawMismatch { raw: raw.frames, frames: table.frames });
    }
    let rpe = rpe(reference, estimate, &params.rpe)?;
    let ape = ape(reference, estimate, params.alignment)?;
    let kitti = kitti_segments(reference, estimate)?;
    let relative =
        |pick: fn(&Evaluation) -> ComponentStats, ours: &ComponentStats| raw.map(|r| compare(&pick(r), ours));
    Ok(Evaluation {
        frames: table.frames,
        lin: LinearErrors::new(&table.lin_m, relative(|e| e.lin.stats(e.frames), &table.lin_m)),
        rot: AngularErrors::new(&table.rot_rad, relative(|e| e.rot.stats(e.frames), &table.rot_rad)),
        lateral: LinearErrors::new(&table.lateral_m, relative(|e| e.lateral.stats(e.frames), &table.lateral_m)),
        rpe: RpeSummary { params: params.rpe, trans_m: rpe.trans, rot_rad: rpe.rot },
        ape: ApeSummary { alignment: params.alignment, trans_m: ape.trans, rot_rad: ape.rot },
        kitti,
    })
}

impl LinearErrors {
    fn new(s: &ComponentStats, rel: Option<Relative>) -> Self {
        LinearErrors {
            mae_m: s.mae,
            rmse_m: s.rmse,
            msd_m: s.msd,
            nmae_pct: rel.map(|r| r.nmae_pct),
            nrmse_pct: rel.map(|r| r.nrmse_pct),
            dmsd_m: rel.map(|r| r.dmsd),
        }
    }

    fn stats(&self, n: usize) -> ComponentStats {
        ComponentStats { n, mae: self.mae_m, rmse: self.rmse_m, msd: self.msd_m }
    }
}

impl AngularErrors {
    fn new(s: &ComponentStats, rel: Option<Relative>) -> Self {
        AngularErrors {
            mae_rad: s.mae,
            rmse_rad: s.rmse,
            msd_rad: s.msd,
            nmae_pct: rel.map(|r| r.nmae_pct),
            nrmse_pct: rel.map(|r| r.nrmse_pct),
            dmsd_rad: rel.map(|r| r.dmsd),
        }
    }

    fn stats(&self, n: usize) -> ComponentStats {
        ComponentStats { n, mae: self.mae_rad, rmse: self.rmse_rad, msd: self.msd_rad }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DeltaUnit;
    use approx::assert_abs_diff_eq;
    use slamcorr_geom::Pose2;

    /// 1 m steps along +x.
    fn reference() -> Trajectory {
        Trajectory::from_poses((0..4).map(|i| Pose2::new(i as f64, 0.0, 0.0)).collect())
    }

    /// An estimate integrating `steps` from a start far from the reference's frame.
    fn estimate(steps: &[Pose2]) -> Trajectory {
        let mut p = Pose2::new(5.0, -3.0, std::f64::consts::FRAC_PI_2);
        let mut poses = vec![p];
        for s in steps {
            p = p.compose(s);
            poses.push(p);
        }
        Trajectory::from_poses(poses)
    }

    /// Steps 0.9 m, 1.2 m, then 1 m with a 0.1 rad turn: frame errors ε = (0.1, 0, 0),
    /// (−0.2, 0, 0), (0, 0, −0.1) (docs/design.md §3: ε = δ ⊖ δ̂, δ = (1, 0, 0)).
    fn raw() -> Trajectory {
        estimate(&[Pose2::new(0.9, 0.0, 0.0), Pose2::new(1.2, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.1)])
    }

    #[test]
    fn four_pose_track_by_hand() {
        let e = evaluate(&reference(), &raw(), None, &EvalParams::default()).unwrap();
        assert_eq!(e.frames, 3);
        // lin: 0.1, −0.2, 0 → MAE 0.1, RMSE sqrt(0.05 / 3), MSD −0.1 / 3.
        assert_abs_diff_eq!(e.lin.mae_m, 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(e.lin.rmse_m, (0.05f64 / 3.0).sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(e.lin.msd_m, -0.1 / 3.0, epsilon = 1e-12);
        // rot: 0, 0, −0.1 → MAE 0.1 / 3, RMSE sqrt(0.01 / 3), MSD −0.1 / 3.
        assert_abs_diff_eq!(e.rot.mae_rad, 0.1 / 3.0, epsilon = 1e-12);
        assert_abs_diff_eq!(e.rot.rmse_rad, (0.01f64 / 3.0).sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(e.rot.msd_rad, -0.1 / 3.0, epsilon = 1e-12);
        assert_abs_diff_eq!(e.lateral.rmse_m, 0.0, epsilon = 1e-12);
        assert_eq!((e.lin.nmae_pct, e.rot.dmsd_rad), (None, None));
        // RPE, 1 frame: E = P_rel ⊖ Q_rel = (−0.1, 0, 0), (0.2, 0, 0), (0, 0, 0.1):
        // trans 0.1, 0.2, 0 (mean 0.1, median 0.1, std sqrt(0.02 / 3), sse 0.05); rot 0, 0, 0.1.
        let t = &e.rpe.trans_m;
        assert_eq!(t.n, 3);
        assert_abs_diff_eq!(t.rmse, (0.05f64 / 3.0).sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(t.mean, 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(t.median, 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(t.std, (0.02f64 / 3.0).sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(t.sse, 0.05, epsilon = 1e-12);
        assert_abs_diff_eq!(t.max, 0.2, epsilon = 1e-12);
        assert_abs_diff_eq!(e.rpe.rot_rad.rmse, (0.01f64 / 3.0).sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(e.rpe.rot_rad.max, 0.1, epsilon = 1e-12);
        // APE anchored at the first pose: the estimate becomes (0,0,0), (0.9,0,0), (2.1,0,0),
        // (3.1,0,0.1): position errors 0, 0.1, 0.1, 0.1 → RMSE sqrt(0.03 / 4), mean 0.075.
        assert_eq!(e.ape.alignment, Alignment::FirstPose);
        assert_abs_diff_eq!(e.ape.trans_m.rmse, (0.03f64 / 4.0).sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(e.ape.trans_m.mean, 0.075, epsilon = 1e-12);
        assert_abs_diff_eq!(e.ape.rot_rad.max, 0.1, epsilon = 1e-12);
        // 3 m of path: no KITTI segment.
        assert_eq!(e.kitti, None);
    }

    #[test]
    fn parameters_reach_rpe_and_ape() {
        let params = EvalParams {
            rpe: RpeParams { delta: 3.0, unit: DeltaUnit::Frames, ..RpeParams::default() },
            alignment: Alignment::None,
        };
        let e = evaluate(&reference(), &raw(), None, &params).unwrap();
        // One pair (0, 3): Q_rel = (3, 0, 0); P_rel = (0.9, 0, 0) ⊕ (1.2, 0, 0) ⊕ (1, 0, 0.1) =
        // (3.1, 0, 0.1); E = (0.1, 0, 0.1) seen from Q_rel: trans 0.1, rot 0.1.
        assert_eq!(e.rpe.trans_m.n, 1);
        assert_abs_diff_eq!(e.rpe.trans_m.rmse, 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(e.rpe.rot_rad.rmse, 0.1, epsilon = 1e-12);
        // Unaligned, the estimate runs up x = 5 from (5, −3) to (5, 0.1): its first pose is the
        // farthest (sqrt(34) m from the origin), its last the nearest (sqrt(4.01) m from (3, 0)).
        assert_abs_diff_eq!(e.ape.trans_m.max, 34f64.sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(e.ape.trans_m.min, 4.01f64.sqrt(), epsilon = 1e-12);
        assert_eq!(e.ape.alignment, Alignment::None);
        let too_far = EvalParams { rpe: RpeParams { delta: 4.0, ..RpeParams::default() }, ..params };
        assert!(matches!(evaluate(&reference(), &raw(), None, &too_far), Err(Error::NoPairs { .. })));
    }

    #[test]
    fn corrected_against_raw_by_hand() {
        let params = EvalParams::default();
        let raw_eval = evaluate(&reference(), &raw(), None, &params).unwrap();
        // Half the raw errors: ε = (0.05, 0, 0), (−0.1, 0, 0), (0, 0, −0.05).
        let corrected = estimate(&[Pose2::new(0.95, 0.0, 0.0), Pose2::new(1.1, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.05)]);
        let e = evaluate(&reference(), &corrected, Some(&raw_eval), &params).unwrap();
        assert_abs_diff_eq!(e.lin.nmae_pct.unwrap(), 50.0, epsilon = 1e-9);
        assert_abs_diff_eq!(e.lin.nrmse_pct.unwrap(), 50.0, epsilon = 1e-9);
        // dMSD = |−0.05 / 3| − |−0.1 / 3| = −0.05 / 3 (m), the same in radians for the heading.
        assert_abs_diff_eq!(e.lin.dmsd_m.unwrap(), -0.05 / 3.0, epsilon = 1e-12);
        assert_abs_diff_eq!(e.rot.nrmse_pct.unwrap(), 50.0, epsilon = 1e-9);
        assert_abs_diff_eq!(e.rot.dmsd_rad.unwrap(), -0.05 / 3.0, epsilon = 1e-12);
        // The raw estimate against itself: exactly 100 % and 0.
        let same = evaluate(&reference(), &raw(), Some(&raw_eval), &params).unwrap();
        assert_eq!((same.lin.nmae_pct, same.rot.nrmse_pct, same.lin.dmsd_m), (Some(100.0), Some(100.0), Some(0.0)));
        // A raw evaluation of other frames is refused.
        let short = Trajectory::from_poses(reference().poses()[..3].to_vec());
        let shorter = Trajectory::from_poses(corrected.poses()[..3].to_vec());
        assert_eq!(evaluate(&short, &shorter, Some(&raw_eval), &params), Err(Error::RawMismatch { raw: 3, frames: 2 }));
    }

    #[test]
    fn serialized_fields_name_their_si_units() {
        let raw_eval = evaluate(&reference(), &raw(), None, &EvalParams::default()).unwrap();
        let v = serde_json::to_value(&raw_eval).unwrap();
        assert_eq!(v["frames"], 3);
        assert_eq!(v["lin"]["mae_m"].as_f64(), Some(raw_eval.lin.mae_m));
        assert_eq!(v["rot"]["rmse_rad"].as_f64(), Some(raw_eval.rot.rmse_rad));
        assert!(v["lin"].get("nmae_pct").is_none(), "no relative fields without a raw estimate: {v}");
        assert_eq!(v["rpe"]["delta"], 1.0);
        assert_eq!(v["rpe"]["delta_unit"], "frames");
        assert_eq!(v["rpe"]["all_pairs"], false);
        assert_eq!(v["rpe"]["trans_m"]["n"], 3);
        assert_eq!(v["ape"]["alignment"], "first_pose");
        assert!(v["kitti"].is_null());
        let back: Evaluation = serde_json::from_value(v).unwrap();
        assert_eq!(back, raw_eval);
    }
}
