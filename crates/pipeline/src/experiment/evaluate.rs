//! Stage 4: every module corrects the test tracks and the validation circuit (paper eq. 3), the
//! corrected paths go to `corrected/<track>/<module>.tum` (on the test tracks the de-skewed
//! SLAM's path too, as `deskew.tum`), and every estimate is scored against the ground truth
//! (docs/design.md §3).
//! Redone on every run (seconds).

use std::collections::BTreeMap;

use slamcorr_geom::Trajectory;
use slamcorr_io::{write_trajectory, TrajectoryFormat};
use slamcorr_learn as learn;
use slamcorr_metrics as metrics;
use slamcorr_metrics::{Evaluation, SpreadCalibration};
use slamcorr_report::{Module, Results, TrackInfo};
use slamcorr_sim::{ProtocolTrack, Split};

use super::paths::Paths;
use super::slam::has_deskewed_run;
use super::train::Trained;
use crate::evaluation::correction_spread;
use crate::pairs::{paired_run, track_truth};
use crate::progress::Progress;
use crate::Result;

/// Scores of one estimate against the ground truth (the experiment's metrics,
/// `EvalParams::default()`: consecutive-frame RPE, APE from the first pose); relative fields
/// against `raw` when given.
pub fn score(gt: &Trajectory, est: &Trajectory, raw: Option<&Evaluation>) -> Result<Evaluation> {
    Ok(metrics::evaluate(gt, est, raw, &metrics::EvalParams::default())?)
}

/// The corrected path of `estimate` by `model` (likelihoods passed only to the models that use
/// them) and, for an ensemble, the calibration of its spread against `reference` (paired by index).
pub fn corrected(
    model: &learn::Model,
    name: &str,
    estimate: &Trajectory,
    likelihoods: Option<&learn::Likelihoods>,
    reference: &Trajectory,
) -> Result<(Trajectory, Option<SpreadCalibration>)> {
    let likelihoods = likelihoods.filter(|_| model.spec.features.uses_likelihoods());
    let out = learn::correct(model, name, estimate.poses(), likelihoods)?;
    let path = Trajectory::new(estimate.stamps().to_vec(), out.iter().map(|c| c.pose).collect());
    let spread = correction_spread(reference, &path, &out)?;
    Ok((path, spread))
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
        let truth = track_truth(&paths.track(t))?;
        let p = paired_run(&truth, &paths.slam(name), true)?;
        let raw = score(&p.reference, &p.run.trajectory, None)?;
        let mut rows = BTreeMap::new();
        for (&m, model) in &trained.models {
            let (c, spread) = corrected(model, name, &p.run.trajectory, p.run.likelihoods.as_ref(), &p.reference)?;
            write_trajectory(&paths.corrected(name, m), TrajectoryFormat::Tum, &c)?;
            rows.insert(m, score(&p.reference, &c, Some(&raw))?);
            if let Some(s) = spread {
                results.spread.entry(name.clone()).or_default().insert(m, s);
            }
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
        // The de-skewed SLAM of a test track (stage 2), scored like a correction and kept beside
        // them.
        if has_deskewed_run(t) {
            let skew = paired_run(&truth, &paths.slam_deskew(name), false)?;
            write_trajectory(&paths.corrected(name, Module::Deskew), TrajectoryFormat::Tum, &skew.run.trajectory)?;
            rows.insert(Module::Deskew, score(&skew.reference, &skew.run.trajectory, Some(&raw))?);
        }
        rows.insert(Module::Slam, raw);
        results.tracks.insert(name.clone(), rows);
        progress.advance(1);
    }
    progress.finish();
    Ok(())
}
