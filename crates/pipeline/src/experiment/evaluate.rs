//! Stage 4: every module corrects the test tracks and the validation circuit (paper eq. 3), the
//! corrected paths go to `corrected/<track>/<module>.tum`, and every estimate is scored against
//! the ground truth (DESIGN §3). Redone on every run (seconds).

use std::collections::BTreeMap;

use slamcorr_geom::Trajectory;
use slamcorr_io::{write_trajectory, TrajectoryFormat};
use slamcorr_learn as learn;
use slamcorr_metrics as metrics;
use slamcorr_report::{Module, ModuleScores, Results, TrackInfo};
use slamcorr_sim::{ProtocolTrack, Split};

use super::paths::Paths;
use super::train::Trained;
use crate::pairs::{anchored, paired_run};
use crate::progress::Progress;
use crate::{Context, Result};

const CM: f64 = 100.0;
const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Scores of one estimate against the ground truth; relative fields against `raw` when given.
pub fn score(
    gt: &Trajectory,
    est: &Trajectory,
    raw: Option<&metrics::ErrorTable>,
) -> Result<(ModuleScores, metrics::ErrorTable)> {
    let errors = metrics::frame_errors(gt, est).context(|| "frame errors")?;
    let t = metrics::error_table(&errors);
    let rpe = metrics::rpe(gt, est, &metrics::RpeParams::default()).context(|| "RPE")?;
    // APE with both paths started at the same pose (the SLAM's frame is its first pose).
    let ape = metrics::ape(gt, &anchored(gt, est), metrics::Alignment::None).context(|| "APE")?;
    let kitti = metrics::kitti_segments(gt, est).context(|| "KITTI segments")?;
    let mut s = ModuleScores { frames: t.frames, ..ModuleScores::default() };
    s.lin.mae_cm = t.lin_m.mae * CM;
    s.lin.rmse_cm = t.lin_m.rmse * CM;
    s.lin.msd_cm = t.lin_m.msd * CM;
    s.rot.mae_deg = t.rot_rad.mae * DEG;
    s.rot.rmse_deg = t.rot_rad.rmse * DEG;
    s.rot.msd_deg = t.rot_rad.msd * DEG;
    if let Some(r) = raw {
        let lin = metrics::compare(&r.lin_m, &t.lin_m);
        let rot = metrics::compare(&r.rot_rad, &t.rot_rad);
        s.lin.nmae_pct = Some(lin.nmae_pct);
        s.lin.nrmse_pct = Some(lin.nrmse_pct);
        s.lin.dmsd_cm = Some(lin.dmsd * CM);
        s.rot.nmae_pct = Some(rot.nmae_pct);
        s.rot.nrmse_pct = Some(rot.nrmse_pct);
        s.rot.dmsd_deg = Some(rot.dmsd * DEG);
    }
    s.trajectory.ape_trans_rmse_m = ape.trans.rmse;
    s.trajectory.rpe_trans_rmse_m = rpe.trans.rmse;
    s.trajectory.rpe_rot_rmse_deg = rpe.rot.rmse * DEG;
    s.trajectory.kitti_t_err_pct = kitti.as_ref().map(|k| k.t_err_pct);
    s.trajectory.kitti_r_err_deg_per_100m = kitti.as_ref().map(|k| k.r_err_deg_per_100m);
    Ok((s, t))
}

/// The corrected path of `estimate` by `model` (likelihoods passed only to the models that use them).
pub fn corrected(
    model: &learn::Model,
    name: &str,
    estimate: &Trajectory,
    likelihoods: Option<&learn::Likelihoods>,
) -> Result<Trajectory> {
    let likelihoods = likelihoods.filter(|_| model.spec.features.uses_likelihoods());
    let out = learn::correct(model, name, estimate.poses(), likelihoods)?;
    Ok(Trajectory::new(estimate.stamps().to_vec(), out.iter().map(|c| c.pose).collect()))
}

/// Corrects and scores every non-training track into `results` (`tracks`, `track_info`).
pub fn stage(
    tracks: &[ProtocolTrack],
    paths: &Paths,
    trained: &Trained,
    results: &mut Results,
    progress: &dyn Progress,
) -> Result<()> {
    let eval: Vec<&ProtocolTrack> = tracks.iter().filter(|t| t.split != Split::Train).collect();
    progress.start("evaluate", eval.len());
    let mut test_index = 0;
    for t in eval {
        let name = &t.spec.name;
        progress.item(name);
        let p = paired_run(&paths.track(t), &paths.slam(name), true)?;
        let (raw, raw_table) = score(&p.reference, &p.run.trajectory, None)?;
        let mut rows = BTreeMap::new();
        rows.insert(Module::Slam, raw);
        for (&m, model) in &trained.models {
            let c = corrected(model, name, &p.run.trajectory, p.run.likelihoods.as_ref())?;
            write_trajectory(&paths.corrected(name, m), TrajectoryFormat::Tum, &c)?;
            rows.insert(m, score(&p.reference, &c, Some(&raw_table))?.0);
        }
        let paper_table = match t.split {
            Split::Validation => Some("VII".to_string()),
            _ => {
                test_index += 1;
                slamcorr_report::paper::test_table(test_index - 1).map(|p| p.table.to_string())
            }
        };
        let length_m = p.reference.path_lengths_m().last().copied().unwrap_or(0.0);
        results.track_info.insert(
            name.clone(),
            TrackInfo { split: t.split.name().into(), frames: p.reference.len(), length_m, paper_table },
        );
        results.tracks.insert(name.clone(), rows);
        progress.advance(1);
    }
    progress.finish();
    Ok(())
}
