//! Stage 2: the SLAM (default configuration) on every track into `slam/<name>`, and with de-skew
//! (`[motion] deskew`) on the test tracks into `slam-deskew/<name>`, tracks in parallel (one
//! thread each), cached per run under the key of its simulation and the configuration. The
//! validation circuit is not run de-skewed: its heading bias comes from its units' mounting, not
//! from the sweep (docs/design.md §5), and a second 9 km run made the paper-scale study 23–29 s
//! longer for a 3 % change of its t_err (BENCHMARKS.md).

use slamcorr_sim::{ProtocolTrack, Split};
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
    text_of(&SlamConfig::default())
}

/// A configuration as TOML, for a cache key.
fn text_of(cfg: &SlamConfig) -> Result<String> {
    toml::to_string(cfg).map_err(|e| Error::Failed(e.to_string()))
}

/// Whether a track gets a de-skewed run (the row `SLAM de-skewed`): the test tracks.
pub(super) fn has_deskewed_run(t: &ProtocolTrack) -> bool {
    t.split == Split::Test
}

/// The default configuration with de-skew, the baseline row `SLAM de-skewed`.
fn deskewed() -> SlamConfig {
    let mut cfg = SlamConfig::default();
    cfg.motion.deskew = true;
    cfg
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
    // A run's cache key: its track's simulation and its configuration.
    let run_key = |sim_key: &str, cfg: &str| key_of(&format!("slam v1 {sim_key} {cfg}"));
    let cfg = config_text()?;
    let keys: Vec<String> = sim_keys.iter().map(|k| run_key(k, &cfg)).collect();
    let skew_cfg = text_of(&deskewed())?;
    // Every run to do: (track, de-skewed?, key).
    let mut todo: Vec<(usize, bool, String)> = Vec::new();
    for (i, t) in tracks.iter().enumerate() {
        if force || !cached(&paths.slam(&t.spec.name), &keys[i]) {
            todo.push((i, false, keys[i].clone()));
        }
        if has_deskewed_run(t) {
            let skew_key = run_key(&sim_keys[i], &skew_cfg);
            if force || !cached(&paths.slam_deskew(&t.spec.name), &skew_key) {
                todo.push((i, true, skew_key));
            }
        }
    }
    // Longest first, so the long validation circuit does not run alone at the end.
    todo.sort_by_key(|&(i, _, _)| std::cmp::Reverse(tracks[i].spec.length_m as u64));
    progress.start("slam", todo.len());
    parallel(todo.len(), jobs, &|j| {
        let (i, skew, key) = &todo[j];
        let t = &tracks[*i];
        let (out, config, what) = if *skew {
            (paths.slam_deskew(&t.spec.name), deskewed(), "slamcorr slam, default configuration with [motion] deskew")
        } else {
            (paths.slam(&t.spec.name), SlamConfig::default(), "slamcorr slam, default configuration")
        };
        progress.item(&t.spec.name);
        unmark(&out)?;
        let input = SlamInput::from_track(&paths.track(t))?;
        run_slam(input, config, "built-in config", &options(), &out, &Quiet)
            .context(|| format!("SLAM on {}", t.spec.name))?;
        mark(&out, key, what)?;
        progress.advance(1);
        Ok(())
    })?;
    progress.finish();
    Ok((keys, !todo.is_empty()))
}
