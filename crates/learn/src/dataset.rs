//! The training data of a correction model (docs/design.md §6): tracks of raw SLAM poses with their
//! ground truth and, for ML models, the SLAM's likelihood distributions; the checks every
//! entry point runs on them (lengths, enough frames, finite values, likelihoods of the layout's
//! size), and the mirror image of a track (docs/design.md §6, turn balance).

use crate::features::FeatureSpec;
use crate::layout::CandidateLayout;
use crate::{Error, Result};
use slamcorr_geom::Pose2;

/// One likelihood distribution per frame (the type lives in `slamcorr-geom`, shared with the run
/// directory).
pub use slamcorr_geom::Likelihoods;

/// One training track: the raw SLAM estimate, its ground truth (same frames) and, for ML models,
/// the SLAM's likelihoods per frame.
#[derive(Clone, Debug, PartialEq)]
pub struct TrainTrack {
    pub name: String,
    pub reference: Vec<Pose2>,
    pub estimate: Vec<Pose2>,
    pub likelihoods: Option<Likelihoods>,
}

impl TrainTrack {
    /// The mirror image (`y → −y`, headings negated) of the track, its likelihoods reordered by
    /// `perm`, the layout's mirror permutation (candidate `i` goes to `perm[i]`).
    pub(crate) fn mirrored(&self, perm: &[usize]) -> TrainTrack {
        TrainTrack {
            name: format!("{} (mirrored)", self.name),
            reference: self.reference.iter().map(Pose2::mirrored).collect(),
            estimate: self.estimate.iter().map(Pose2::mirrored).collect(),
            likelihoods: self.likelihoods.as_ref().map(|l| mirror_likelihoods(l, perm)),
        }
    }
}

fn mirror_likelihoods(l: &Likelihoods, perm: &[usize]) -> Likelihoods {
    let mut values = vec![0f32; l.values.len()];
    for (src, dst) in l.values.chunks_exact(l.candidates).zip(values.chunks_exact_mut(l.candidates)) {
        for (i, &p) in perm.iter().enumerate() {
            dst[p] = src[i];
        }
    }
    Likelihoods { candidates: l.candidates, values }
}

/// Checks one track against the feature spec: matching lengths, enough frames, finite values,
/// likelihoods of the layout's size when needed.
pub fn check_track(tr: &TrainTrack, spec: &FeatureSpec, layout: Option<&CandidateLayout>) -> Result<()> {
    if tr.reference.len() != tr.estimate.len() {
        return Err(Error::Shape(format!(
            "{}: {} ground-truth poses for {} estimated poses (they must be frame-aligned)",
            tr.name,
            tr.reference.len(),
            tr.estimate.len()
        )));
    }
    check_frames(&tr.name, tr.estimate.len(), spec)?;
    if let Some(i) = tr.estimate.iter().chain(&tr.reference).position(|p| !p.is_finite()) {
        return Err(Error::Numeric(format!("{}: non-finite pose at frame {}", tr.name, i % tr.estimate.len())));
    }
    check_likelihoods(&tr.name, tr.estimate.len(), tr.likelihoods.as_ref(), spec, layout.map(|l| l.len()))
}

/// Enough frames for the spec's inputs (`n + 1` poses for dS).
pub(crate) fn check_frames(name: &str, frames: usize, spec: &FeatureSpec) -> Result<()> {
    if frames <= spec.first_frame() {
        return Err(Error::TooFew(format!(
            "{name}: {frames} frames, but {} features with n = {} need at least {}",
            spec.features,
            spec.n,
            spec.first_frame() + 1
        )));
    }
    Ok(())
}

/// Likelihoods present, of the right size, one row per frame, finite.
pub(crate) fn check_likelihoods(
    name: &str,
    frames: usize,
    l: Option<&Likelihoods>,
    spec: &FeatureSpec,
    candidates: Option<usize>,
) -> Result<()> {
    if !spec.features.uses_likelihoods() {
        return Ok(());
    }
    let Some(l) = l else {
        return Err(Error::Shape(format!(
            "{name}: {} features need the SLAM's likelihoods, and this run has none",
            spec.features
        )));
    };
    let want = candidates.unwrap_or(l.candidates);
    if l.candidates != want || l.values.len() != frames * want {
        return Err(Error::Shape(format!(
            "{name}: likelihoods of {} frames × {} candidates, expected {frames} × {want}",
            l.values.len() / l.candidates.max(1),
            l.candidates
        )));
    }
    if let Some(i) = l.values.iter().position(|v| !v.is_finite()) {
        return Err(Error::Numeric(format!(
            "{name}: non-finite likelihood at frame {}, candidate {}",
            i / want,
            i % want
        )));
    }
    Ok(())
}
