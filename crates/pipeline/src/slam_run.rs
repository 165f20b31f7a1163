//! The SLAM over a laser log or a simulated track, into a run directory (docs/design.md §4, §8): what
//! `slamcorr slam` does and the study's SLAM stage calls.
//!
//! Odometry is paired with each scan by file order: the odometry records just before and just
//! after the scan in the file are interpolated at the scan stamp when they bracket it, else the
//! one with the nearer stamp is used (within 0.5 s). This is robust to the backward time steps of
//! the original Freiburg logs (intel: 631). The likelihoods stream to disk, so memory stays flat
//! however long the input; `repeat` replays the input with its odometry and clock continued, for
//! the memory figures of long drives.

use std::path::Path;
use std::time::Instant;

use slamcorr_geom::{Odometry, Pose2, Scan};
use slamcorr_io::tile_dir::TileDir;
use slamcorr_io::{LaserLog, LogOptions, LogRecord, SlamRunWriter};
use slamcorr_slam::{Slam, SlamConfig, TileKey, TileStore};

use crate::progress::Progress;
use crate::{bad_input, Context, Result};

/// The SLAM configuration of the TOML file `path` (the `[config]` table layout of `slam.toml`:
/// `slamcorr slam --config`), validated; errors name the file and the line.
pub fn load_config(path: &Path) -> Result<SlamConfig> {
    let text = slamcorr_io::read_text(path)?;
    parse_config(&text, &path.display().to_string())
}

/// The SLAM configuration of a TOML text, validated; `name` (a file, `config`) prefixes errors,
/// with the line of a parse error.
pub fn parse_config(text: &str, name: &str) -> Result<SlamConfig> {
    match toml::from_str::<SlamConfig>(text) {
        Ok(cfg) => match cfg.validate() {
            Ok(()) => Ok(cfg),
            Err(e) => bad_input!("{name}: {e}"),
        },
        Err(e) => {
            let line = e.span().map(|s| 1 + text[..s.start.min(text.len())].matches('\n').count()).unwrap_or(1);
            bad_input!("{name}:{line}: {}", e.message())
        }
    }
}

/// Scans with the odometry pose paired to each.
pub struct SlamInput {
    pub scans: Vec<Scan>,
    pub odometry: Vec<Option<Pose2>>,
    /// What the scans came from (a path), for messages and `slam.toml`.
    pub source: String,
    /// The reference pose of each scan, when the input is restricted to a reference's scans
    /// ([`SlamInput::on_reference`]).
    pub reference: Option<Vec<Pose2>>,
}

impl SlamInput {
    /// The scans of a laser log (ROS1 bag, CARMEN, KITTI raw), odometry paired by file order.
    pub fn from_log(path: &Path, options: &LogOptions) -> Result<SlamInput> {
        let mut scans = Vec::new();
        let mut odom: Vec<Odometry> = Vec::new();
        let mut odom_before: Vec<usize> = Vec::new(); // odometry records seen before each scan
        for record in LaserLog::open(path, options)? {
            match record? {
                LogRecord::Scan(s) => {
                    scans.push(s);
                    odom_before.push(odom.len());
                }
                LogRecord::Odometry(o) => odom.push(o),
                LogRecord::GroundTruth(_) => {}
            }
        }
        // A log without time stamps (every scan stamped alike, as the FLASER lines of
        // freiburg-campus-corrected): the motion model and the trajectory need them; going on
        // would write a one-pose trajectory (equal stamps are dropped from trajectory.tum).
        if let [first, _, ..] = scans.as_slice() {
            if scans.iter().all(|s| s.stamp_s == first.stamp_s) {
                bad_input!(
                    "{}: all {} scans carry the same time stamp ({} s): the log has no scan times, \
                     which the SLAM's motion model and its trajectory need",
                    path.display(),
                    scans.len(),
                    first.stamp_s
                );
            }
        }
        let odometry = scans.iter().zip(&odom_before).map(|(s, &n)| pair_odometry(&odom, n, s.stamp_s)).collect();
        Ok(SlamInput { scans, odometry, source: path.display().to_string(), reference: None })
    }

    /// The scans of a track directory (`slamcorr simulate`), with its odometry when it has one.
    pub fn from_track(dir: &Path) -> Result<SlamInput> {
        let track = slamcorr_io::read_track(dir)?;
        let odometry = match &track.odometry {
            Some(o) => o.poses().iter().map(|p| Some(*p)).collect(),
            None => vec![None; track.scans.len()],
        };
        Ok(SlamInput { scans: track.scans, odometry, source: dir.display().to_string(), reference: None })
    }

    /// Every `n`-th scan (the first, the `n+1`-th, …) with its odometry and reference: the scan
    /// rate of a slower sensor, or of a SLAM that skips scans.
    pub fn every(self, n: usize) -> Result<SlamInput> {
        if n == 0 {
            bad_input!("every must be at least 1 (1 keeps every scan)");
        }
        fn pick<T>(v: Vec<T>, n: usize) -> Vec<T> {
            v.into_iter().step_by(n).collect()
        }
        Ok(SlamInput {
            scans: pick(self.scans, n),
            odometry: pick(self.odometry, n),
            source: self.source,
            reference: self.reference.map(|r| pick(r, n)),
        })
    }
}

/// The odometry pose at `t` from the records `odom[n-1]` (last before the scan in the file) and
/// `odom[n]` (first after it).
fn pair_odometry(odom: &[Odometry], n: usize, t: f64) -> Option<Pose2> {
    let before = n.checked_sub(1).and_then(|i| odom.get(i));
    let after = odom.get(n);
    if let (Some(a), Some(b)) = (before, after) {
        if a.stamp_s <= t && t <= b.stamp_s {
            return slamcorr_slam::odometry_at(&[*a, *b], t);
        }
    }
    [before, after]
        .into_iter()
        .flatten()
        .filter(|o| (o.stamp_s - t).abs() <= 0.5)
        .min_by(|a, b| (a.stamp_s - t).abs().total_cmp(&(b.stamp_s - t).abs()))
        .map(|o| o.odom_from_robot)
}

/// How to run: threads for the headings (results identical for any count), replays, tile
/// spilling, a scan limit and the size of `map.png`.
#[derive(Clone, Debug)]
pub struct SlamRunOptions {
    pub threads: usize,
    pub repeat: usize,
    /// Spill the tiles that leave the in-memory window to files under `.tiles` of the run
    /// directory being written (removed before it is renamed into place) instead of keeping them
    /// compressed in memory.
    pub spill_tiles: bool,
    pub max_scans: Option<usize>,
    /// Longest side of `map.png`, pixels.
    pub map_max_px: usize,
}

impl Default for SlamRunOptions {
    fn default() -> SlamRunOptions {
        SlamRunOptions { threads: 1, repeat: 1, spill_tiles: false, max_scans: None, map_max_px: 4000 }
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct SlamSummary {
    pub frames: usize,
    pub elapsed_s: f64,
    pub odometry_fallbacks: u64,
    pub map_bytes_in_memory: usize,
    pub tile_evictions: u64,
    pub tile_reloads: u64,
    /// The input's stamps were not strictly increasing: `trajectory.tum` sorted, `frame_stamps.txt` written.
    pub resorted: bool,
    pub duplicate_stamps: usize,
}

/// A [`TileStore`] over a directory of tile files (`slamcorr_io::tile_dir`).
struct DirStore {
    tiles: TileDir,
    keys: std::collections::BTreeSet<TileKey>,
}

impl TileStore for DirStore {
    fn put(&mut self, key: TileKey, bytes: Vec<u8>) -> std::result::Result<(), String> {
        self.tiles.put(key.0, key.1, &bytes).map_err(|e| e.to_string())?;
        self.keys.insert(key);
        Ok(())
    }

    fn take(&mut self, key: TileKey) -> std::result::Result<Option<Vec<u8>>, String> {
        let bytes = self.get(key)?;
        if bytes.is_some() {
            self.tiles.remove(key.0, key.1).map_err(|e| e.to_string())?;
            self.keys.remove(&key);
        }
        Ok(bytes)
    }

    fn get(&self, key: TileKey) -> std::result::Result<Option<Vec<u8>>, String> {
        if !self.keys.contains(&key) {
            return Ok(None);
        }
        self.tiles.get(key.0, key.1).map(Some).map_err(|e| e.to_string())
    }

    fn keys(&self) -> Vec<TileKey> {
        self.keys.iter().copied().collect()
    }

    fn bytes_in_memory(&self) -> usize {
        self.keys.len() * std::mem::size_of::<TileKey>() * 3
    }
}

/// Resident set size of this process, kB (Linux `/proc/self/statm`), if readable.
pub fn rss_kb() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = text.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

/// Runs the SLAM over `input` and writes the run directory `out`: whole, or not at all (it is
/// written into a temporary sibling and renamed into place at the end, see `slamcorr_io::OutputDir`).
/// `config_name` names the configuration's origin in error messages (a file, or "built-in config").
pub fn run_slam(
    mut input: SlamInput,
    cfg: SlamConfig,
    config_name: &str,
    opts: &SlamRunOptions,
    out: &Path,
    progress: &dyn Progress,
) -> Result<SlamSummary> {
    if opts.threads == 0 {
        bad_input!("threads must be at least 1");
    }
    if opts.repeat == 0 {
        bad_input!("repeat must be at least 1");
    }
    if opts.repeat > 1 && input.reference.is_some() {
        bad_input!("repeat {} with a reference: a reference has one pose per scan, replays have none", opts.repeat);
    }
    if let Some(m) = opts.max_scans {
        input.scans.truncate(m);
        input.odometry.truncate(m);
        if let Some(r) = &mut input.reference {
            r.truncate(m);
        }
    }
    if input.scans.is_empty() {
        bad_input!("{}: no scans", input.source);
    }
    let n = input.scans.len();
    let Some(frames) = n.checked_mul(opts.repeat) else {
        bad_input!("{} scans repeated {} times: too many frames", n, opts.repeat);
    };
    cfg.validate().map_err(|e| crate::Error::BadInput(format!("{config_name}: {e}")))?;
    let layout = slamcorr_slam::candidate_layout(&cfg.candidates);
    let mut run = SlamRunWriter::create(out, frames, &layout)?;
    let spill_dir = run.scratch_dir().join(".tiles");
    let built = if opts.spill_tiles {
        let tiles = TileDir::create(&spill_dir)?;
        Slam::with_store(cfg, opts.threads, Box::new(DirStore { tiles, keys: Default::default() }))
    } else {
        Slam::with_threads(cfg, opts.threads)
    };
    let mut slam = built.map_err(|e| crate::Error::BadInput(format!("{config_name}: {e}")))?;
    assert_eq!(slam.candidates(), &layout, "the run's layout is the SLAM's");
    progress.start("slam", frames);
    // Replays continue the odometry and the clock where the previous pass ended.
    let first_odom = input.odometry.iter().flatten().next().copied();
    let last_odom = input.odometry.iter().rev().flatten().next().copied();
    let (t0, t1) =
        input.scans.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, s| (a.0.min(s.stamp_s), a.1.max(s.stamp_s)));
    let period_s = t1 - t0 + 1.0;
    let mut odom_offset = Pose2::identity();
    let started = Instant::now();
    let mut scan = input.scans[0].clone();
    for pass in 0..opts.repeat {
        for (i, (src, odom)) in input.scans.iter().zip(&input.odometry).enumerate() {
            scan.clone_from(src);
            scan.stamp_s += pass as f64 * period_s;
            let odom = odom.map(|o| odom_offset.compose(&o));
            let frame = slam.process(&scan, odom.as_ref()).context(|| format!("{}: scan {i}", input.source))?;
            run.push(frame.stamp_s, frame.world_from_robot, odom, frame.likelihoods)?;
            if let Some(r) = &input.reference {
                run.push_reference(r[i]);
            }
            let k = pass * n + i;
            if k.is_multiple_of(100) || k + 1 == frames {
                run.memory_sample(k, rss_kb().unwrap_or(0), slam.grid().bytes_in_memory());
            }
            progress.advance(1);
        }
        if let (Some(f), Some(l)) = (first_odom, last_odom) {
            // offset' ∘ first = offset ∘ last
            odom_offset = odom_offset.compose(&l).compose(&f.inverse());
        }
    }
    progress.finish();
    let elapsed_s = started.elapsed().as_secs_f64();
    let png = map_png(&mut slam, run.trajectory(), opts.map_max_px.max(16))?;
    if opts.spill_tiles {
        TileDir::create(&spill_dir)?.remove_all()?;
    }
    let done = run.finish(&input.source, slam.config(), &png)?;
    Ok(SlamSummary {
        frames,
        elapsed_s,
        odometry_fallbacks: slam.odometry_fallbacks(),
        map_bytes_in_memory: slam.grid().bytes_in_memory(),
        tile_evictions: slam.grid().evictions,
        tile_reloads: slam.grid().reloads,
        resorted: done.resorted,
        duplicate_stamps: done.duplicate_stamps,
    })
}

/// The final map, downsampled (block maximum: walls stay visible) so that its longer side is at
/// most `max_px` pixels, with the path.
fn map_png(slam: &mut Slam, traj: &slamcorr_geom::Trajectory, max_px: usize) -> Result<Vec<u8>> {
    let (full_w, full_h) = slam.map_extent_cells();
    let every = full_w.max(full_h).div_ceil(max_px).max(1);
    let map = slam.export_map(every)?;
    let image = slamcorr_report::OccupancyImage {
        width: map.width,
        height: map.height,
        occupancy: &map.occupancy,
        origin_m: (map.origin_x_m, map.origin_y_m),
        cell_m: map.cell_m,
    };
    let path: Vec<(f64, f64)> = traj.poses().iter().map(|p| (p.x, p.y)).collect();
    Ok(slamcorr_report::map_figure(&image, &path)?)
}
