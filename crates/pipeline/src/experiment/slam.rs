//! Stage 2: the SLAM (default configuration) on every track into `slam/<name>`, tracks in
//! parallel (one thread each), cached per track under the key of its simulation and the
//! configuration.

use slamcorr_sim::ProtocolTrack;
use slamcorr_slam::SlamConfig;

use super::cache::{cached, key_of, mark, unmark};
use super::jobs::parallel;
use super::paths::Paths;
use crate::progress::{Progress, Quiet};
use crate::slam_run::{run_slam, SlamInput, SlamRunOptions};
use crate::{Context, Error, Result};

/// How the study runs the SLAM: the default configuration, one thread, a 1600-pixel map.
pub fn options() -> SlamRunOptions {
    SlamRunOptions { map_max_px: 1600, ..SlamRunOptions::default() }
}

/// The default configuration as TOML: part of every SLAM stage's cache key.
pub fn config_text() -> Result<String> {
    toml::to_string(&SlamConfig::default()).map_err(|e| Error::Failed(e.to_string()))
}

/// Runs the SLAM on the tracks whose key changed; returns every run's key and whether any work
/// was done.
pub fn stage(
    tracks: &[ProtocolTrack],
    sim_keys: &[String],
    paths: &Paths,
    force: bool,
    jobs: usize,
    progress: &dyn Progress,
) -> Result<(Vec<String>, bool)> {
    let cfg = config_text()?;
    let keys: Vec<String> = sim_keys.iter().map(|k| key_of(&format!("slam v1 {k} {cfg}"))).collect();
    let mut todo: Vec<usize> =
        (0..tracks.len()).filter(|&i| force || !cached(&paths.slam(&tracks[i].spec.name), &keys[i])).collect();
    // Longest first, so the long validation circuit does not run alone at the end.
    todo.sort_by_key(|&i| std::cmp::Reverse(tracks[i].spec.length_m as u64));
    progress.start("slam", todo.len());
    parallel(todo.len(), jobs, &|j| {
        let t = &tracks[todo[j]];
        let out = paths.slam(&t.spec.name);
        progress.item(&t.spec.name);
        unmark(&out)?;
        let input = SlamInput::from_track(&paths.track(t))?;
        run_slam(input, SlamConfig::default(), "built-in config", &options(), &out, &Quiet)
            .context(|| format!("SLAM on {}", t.spec.name))?;
        mark(&out, &keys[todo[j]], "slamcorr slam, default configuration")?;
        progress.advance(1);
        Ok(())
    })?;
    progress.finish();
    Ok((keys, !todo.is_empty()))
}
