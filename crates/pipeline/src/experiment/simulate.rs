//! Stage 1: every track of the protocol simulated into `tracks/<split>/<name>`, cached per track.

use slamcorr_sim::ProtocolTrack;

use super::cache::{cached, key_of, mark, unmark};
use super::jobs::parallel;
use super::paths::Paths;
use crate::progress::Progress;
use crate::{Context, Result};

/// Simulates the tracks whose cache key changed (all with `force`), longest first; returns every
/// track's key and whether any work was done.
pub fn stage(
    tracks: &[ProtocolTrack],
    paths: &Paths,
    force: bool,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<(Vec<String>, bool)> {
    let keys: Vec<String> = tracks.iter().map(|t| key_of(&format!("simulate v1 {:?} {:?}", t.split, t.spec))).collect();
    let mut todo: Vec<usize> =
        (0..tracks.len()).filter(|&i| force || !cached(&paths.track(&tracks[i]), &keys[i])).collect();
    todo.sort_by_key(|&i| std::cmp::Reverse(tracks[i].spec.length_m as u64));
    progress.start("simulate", todo.len());
    parallel(todo.len(), jobs, &|j| {
        let t = &tracks[todo[j]];
        let dir = paths.track(t);
        progress.item(&t.spec.name);
        unmark(&dir)?;
        crate::simulation::simulate_track(&t.spec, Some(t.split), &dir, &mut || {})
            .context(|| format!("simulating {}", t.spec.name))?;
        mark(&dir, &keys[todo[j]], &format!("{:?}", t.spec))?;
        progress.advance(1);
        Ok(())
    })?;
    progress.finish();
    Ok((keys, !todo.is_empty()))
}
