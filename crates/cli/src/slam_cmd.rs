//! `slamcorr slam --log FILE | --track DIR --out DIR [--config FILE] [--threads N]`: runs the
//! PML-style SLAM (`slamcorr-slam`, DESIGN §4) on a laser log or a track directory and writes
//! (DESIGN §8) `trajectory.tum`, `likelihoods.npy` (f32, frames × candidates, streamed to disk so
//! memory stays flat), `slam.toml` (candidate layout, steps, order, the full configuration),
//! `map.png` (final map with the path in red), `memory.csv` (resident memory along the run) and
//! `odometry.tum` (the odometry paired with each scan, when every scan has one). TUM needs strictly
//! increasing stamps: when the log's are not (intel), `trajectory.tum` is sorted by stamp and
//! `frame_stamps.txt` lists the stamp of each `likelihoods.npy` row (file order).
//!
//! Odometry is paired with each scan by file order: the odometry records just before and just
//! after the scan in the file are interpolated at the scan stamp when they bracket it, else the
//! one with the nearer stamp is used (within 0.5 s). This is robust to the backward time steps of
//! the original Freiburg logs (intel: 631).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use serde::Serialize;
use slamcorr_geom::{Odometry, Pose2, Scan, Trajectory};
use slamcorr_io::{LaserLog, LogRecord, TrajectoryFormat};
use slamcorr_slam::{Slam, SlamConfig};

use crate::bail_input;
use crate::info::LogInputArgs;

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["log", "track"])))]
pub struct SlamArgs {
    /// A laser log: ROS1 bag or CARMEN (plain or gzip).
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// A track directory written by `slamcorr simulate`.
    #[arg(long, value_name = "DIR")]
    pub track: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// SLAM configuration (TOML, the `[config]` table layout of `slam.toml`); default: built in.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Threads for scoring the headings (results are identical for any count).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Replay the input this many times in a row (odometry and stamps continued): long runs for
    /// the memory figures.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Spill the map tiles that leave the in-memory window to files under OUT/.tiles (removed at
    /// the end) instead of keeping them compressed in memory: memory flat on unbounded drives.
    #[arg(long)]
    pub spill_tiles: bool,
    /// Use only the first N scans of the input.
    #[arg(long, value_name = "N")]
    pub max_scans: Option<usize>,
    /// Longest side of map.png, pixels (the map is downsampled to fit).
    #[arg(long, default_value_t = 4000)]
    pub map_max_px: usize,
    /// Do not draw a progress bar.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub input: LogInputArgs,
}

impl SlamArgs {
    /// The default configuration on one input, quietly, one thread: how the experiment runs the
    /// SLAM on a simulated track (`track`) or a laser log (`log`).
    pub(crate) fn quiet_default(log: Option<PathBuf>, track: Option<PathBuf>, out: PathBuf) -> SlamArgs {
        SlamArgs {
            log,
            track,
            out,
            config: None,
            threads: 1,
            repeat: 1,
            spill_tiles: false,
            max_scans: None,
            map_max_px: 1600,
            quiet: true,
            input: crate::info::LogInputArgs {
                scan_topic: None,
                odom_topic: None,
                ground_truth_topic: None,
                carmen_odometry: crate::info::CarmenOdom::Auto,
            },
        }
    }
}

/// Scans with the odometry pose paired to each.
struct Input {
    scans: Vec<Scan>,
    odometry: Vec<Option<Pose2>>,
    source: String,
}

fn read_log(path: &Path, args: &LogInputArgs) -> Result<Input> {
    let mut scans = Vec::new();
    let mut odom: Vec<Odometry> = Vec::new();
    let mut odom_before: Vec<usize> = Vec::new(); // odometry records seen before each scan
    for record in LaserLog::open(path, &args.options())? {
        match record? {
            LogRecord::Scan(s) => {
                scans.push(s);
                odom_before.push(odom.len());
            }
            LogRecord::Odometry(o) => odom.push(o),
            LogRecord::GroundTruth(_) => {}
        }
    }
    let odometry = scans.iter().zip(&odom_before).map(|(s, &n)| pair_odometry(&odom, n, s.stamp_s)).collect();
    Ok(Input { scans, odometry, source: path.display().to_string() })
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

fn read_track_dir(dir: &Path) -> Result<Input> {
    let track = slamcorr_io::track::read_track(dir)?;
    let odometry = match &track.odometry {
        Some(o) => o.poses().iter().map(|p| Some(*p)).collect(),
        None => vec![None; track.scans.len()],
    };
    Ok(Input { scans: track.scans, odometry, source: dir.display().to_string() })
}

fn load_config(path: Option<&Path>) -> Result<SlamConfig> {
    let Some(path) = path else { return Ok(SlamConfig::default()) };
    let text = slamcorr_io::read_text(path)?;
    match toml::from_str::<SlamConfig>(&text) {
        Ok(cfg) => Ok(cfg),
        Err(e) => {
            let line = e.span().map(|s| 1 + text[..s.start.min(text.len())].matches('\n').count()).unwrap_or(1);
            bail_input!("{}:{line}: {}", path.display(), e.message())
        }
    }
}

/// The `slam.toml` written beside the outputs.
#[derive(Serialize)]
struct SlamToml {
    format_version: u32,
    input: String,
    frames: usize,
    candidates: CandidatesToml,
    config: SlamConfig,
}

#[derive(Serialize)]
struct CandidatesToml {
    count: usize,
    /// `heading_major`: candidate `k = h * positions + p`.
    order: &'static str,
    index: &'static str,
    positions: usize,
    headings: usize,
    position_step_m: f64,
    heading_step_deg: f64,
    /// Axes of the position offsets: the map frame (x, y), not the robot's.
    position_axes: &'static str,
    /// `[i, j]` in position steps, in `p` order.
    position_offsets_steps: Vec<[i32; 2]>,
    /// Heading offsets in `h` order, degrees.
    heading_offsets_deg: Vec<f64>,
    /// How the distribution is made from the scores.
    distribution: &'static str,
    /// Frame 0 (empty map): uniform distribution, estimate = identity.
    first_frame: &'static str,
}

fn slam_toml(slam: &Slam, input: &str, frames: usize) -> Result<String> {
    let set = slam.candidates();
    let doc = SlamToml {
        format_version: 1,
        input: input.to_string(),
        frames,
        candidates: CandidatesToml {
            count: set.len(),
            order: "heading_major",
            index: "k = h * positions + p",
            positions: set.position_count(),
            headings: set.heading_count,
            position_step_m: set.position_step_m,
            heading_step_deg: set.heading_step_rad.to_degrees(),
            position_axes: "map",
            position_offsets_steps: set.offsets.iter().map(|&(i, j)| [i, j]).collect(),
            heading_offsets_deg: (0..set.heading_count)
                .map(|h| (set.heading_offset_rad(h).to_degrees() * 1e9).round() / 1e9)
                .collect(),
            distribution:
                "p_k = exp((s_k - s_max) / (field.temperature * beams)) / sum, s_k = summed log-likelihood of the beams",
            first_frame: "uniform",
        },
        config: slam.config().clone(),
    };
    Ok(toml::to_string(&doc)?)
}

/// Streams `frames × cols` little-endian f32 rows into `DIR/likelihoods.npy` (temp + rename).
struct NpyStream {
    tmp: PathBuf,
    path: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl NpyStream {
    fn create(path: &Path, frames: usize, cols: usize) -> Result<NpyStream> {
        let tmp = path.with_extension("npy.tmp");
        let file = std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut out = std::io::BufWriter::with_capacity(1 << 20, file);
        // The .npy 1.0 header of `slamcorr_io::npy` (NEP 1), written ahead of the streamed rows.
        let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({frames}, {cols}), }}");
        header.push_str(&" ".repeat((64 - (10 + header.len() + 1) % 64) % 64));
        header.push('\n');
        out.write_all(b"\x93NUMPY\x01\x00")?;
        out.write_all(&(header.len() as u16).to_le_bytes())?;
        out.write_all(header.as_bytes())?;
        Ok(NpyStream { tmp, path: path.to_path_buf(), out })
    }

    fn row(&mut self, values: &[f32]) -> Result<()> {
        for v in values {
            self.out.write_all(&v.to_le_bytes())?;
        }
        Ok(())
    }

    fn finish(self) -> Result<()> {
        let file = self.out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&self.tmp, &self.path).with_context(|| format!("renaming to {}", self.path.display()))?;
        Ok(())
    }
}

/// The trajectory sorted by stamp (stable), keeping the first pose of equal stamps; and how many
/// were dropped.
fn by_stamp(traj: &Trajectory) -> (Trajectory, usize) {
    let mut idx: Vec<usize> = (0..traj.len()).collect();
    idx.sort_by(|&a, &b| traj.stamps()[a].total_cmp(&traj.stamps()[b]));
    let mut keep = Vec::with_capacity(idx.len());
    for i in idx {
        if keep.last().is_none_or(|&j: &usize| traj.stamps()[j] < traj.stamps()[i]) {
            keep.push(i);
        }
    }
    let dropped = traj.len() - keep.len();
    (traj.select(&keep), dropped)
}

/// A [`TileStore`](slamcorr_slam::TileStore) over files: one `TX_TY.lz4` per evicted tile.
struct DirStore {
    dir: PathBuf,
    keys: std::collections::BTreeSet<slamcorr_slam::TileKey>,
}

impl DirStore {
    fn path(&self, key: slamcorr_slam::TileKey) -> PathBuf {
        self.dir.join(format!("{}_{}.lz4", key.0, key.1))
    }
}

impl slamcorr_slam::TileStore for DirStore {
    fn put(&mut self, key: slamcorr_slam::TileKey, bytes: Vec<u8>) -> std::result::Result<(), String> {
        slamcorr_io::write_bytes_atomic(&self.path(key), &bytes).map_err(|e| e.to_string())?;
        self.keys.insert(key);
        Ok(())
    }

    fn take(&mut self, key: slamcorr_slam::TileKey) -> std::result::Result<Option<Vec<u8>>, String> {
        let bytes = self.get(key)?;
        if bytes.is_some() {
            std::fs::remove_file(self.path(key)).map_err(|e| format!("{}: {e}", self.path(key).display()))?;
            self.keys.remove(&key);
        }
        Ok(bytes)
    }

    fn get(&self, key: slamcorr_slam::TileKey) -> std::result::Result<Option<Vec<u8>>, String> {
        if !self.keys.contains(&key) {
            return Ok(None);
        }
        std::fs::read(self.path(key)).map(Some).map_err(|e| format!("{}: {e}", self.path(key).display()))
    }

    fn keys(&self) -> Vec<slamcorr_slam::TileKey> {
        self.keys.iter().copied().collect()
    }

    fn bytes_in_memory(&self) -> usize {
        self.keys.len() * std::mem::size_of::<slamcorr_slam::TileKey>() * 3
    }
}

/// Resident set size of this process, kB (Linux `/proc/self/statm`), if readable.
pub fn rss_kb() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = text.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

/// Runs the SLAM and writes its outputs; returns the summary (one line, plus a note when the
/// input's stamps had to be sorted) for the caller to print.
pub fn run(args: &SlamArgs) -> Result<String> {
    if args.threads == 0 {
        bail_input!("--threads must be at least 1");
    }
    if args.repeat == 0 {
        bail_input!("--repeat must be at least 1");
    }
    let cfg = load_config(args.config.as_deref())?;
    let mut input = match (&args.log, &args.track) {
        (Some(log), None) => read_log(log, &args.input)?,
        (None, Some(dir)) => read_track_dir(dir)?,
        _ => bail_input!("give exactly one of --log and --track"),
    };
    if let Some(m) = args.max_scans {
        input.scans.truncate(m);
        input.odometry.truncate(m);
    }
    if input.scans.is_empty() {
        bail_input!("{}: no scans", input.source);
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
    let spill_dir = args.out.join(".tiles");
    let built = if args.spill_tiles {
        std::fs::create_dir_all(&spill_dir).with_context(|| format!("creating {}", spill_dir.display()))?;
        Slam::with_store(cfg, args.threads, Box::new(DirStore { dir: spill_dir.clone(), keys: Default::default() }))
    } else {
        Slam::with_threads(cfg, args.threads)
    };
    let mut slam = match built {
        Ok(s) => s,
        Err(e) => bail_input!(
            "{}: {e}",
            args.config.as_ref().map_or("built-in config".to_string(), |p| p.display().to_string())
        ),
    };

    let n = input.scans.len();
    let frames = n * args.repeat;
    let cols = slam.candidates().len();
    let mut npy = NpyStream::create(&args.out.join("likelihoods.npy"), frames, cols)?;
    let mut traj = Trajectory::with_capacity(frames);
    let mut odom_traj = Trajectory::with_capacity(frames);
    let mut memory = String::from("frame,rss_kb,map_bytes\n");
    let bar = if args.quiet { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new(frames as u64) };
    bar.set_style(
        indicatif::ProgressStyle::with_template("slam {bar:40} {pos}/{len} scans, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // Replays continue the odometry and the clock where the previous pass ended.
    let first_odom = input.odometry.iter().flatten().next().copied();
    let last_odom = input.odometry.iter().rev().flatten().next().copied();
    let (t0, t1) =
        input.scans.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, s| (a.0.min(s.stamp_s), a.1.max(s.stamp_s)));
    let period_s = t1 - t0 + 1.0;
    let mut odom_offset = Pose2::identity();
    let started = Instant::now();
    let mut scan = input.scans[0].clone();
    for pass in 0..args.repeat {
        for (i, (src, odom)) in input.scans.iter().zip(&input.odometry).enumerate() {
            scan.clone_from(src);
            scan.stamp_s += pass as f64 * period_s;
            let odom = odom.map(|o| odom_offset.compose(&o));
            let frame = slam.process(&scan, odom.as_ref()).with_context(|| format!("{}: scan {i}", input.source))?;
            traj.push(frame.stamp_s, frame.world_from_robot);
            if let Some(o) = odom {
                odom_traj.push(scan.stamp_s, o);
            }
            npy.row(frame.likelihoods)?;
            let k = pass * n + i;
            if k % 100 == 0 || k + 1 == frames {
                memory.push_str(&format!("{k},{},{}\n", rss_kb().unwrap_or(0), slam.grid().bytes_in_memory()));
            }
            bar.inc(1);
        }
        if let (Some(f), Some(l)) = (first_odom, last_odom) {
            // offset' ∘ first = offset ∘ last
            odom_offset = odom_offset.compose(&l).compose(&f.inverse());
        }
    }
    bar.finish_and_clear();
    let elapsed = started.elapsed().as_secs_f64();
    npy.finish()?;
    let (sorted, dropped) = by_stamp(&traj);
    let mut note = String::new();
    if dropped > 0 || sorted.stamps() != traj.stamps() {
        // The log's stamps are not strictly increasing (intel): TUM needs them to be, so the
        // trajectory is written sorted; `frame_stamps.txt` gives the stamp of each likelihoods row.
        let text: String = traj.stamps().iter().map(|t| format!("{t:.6}\n")).collect();
        slamcorr_io::write_bytes_atomic(&args.out.join("frame_stamps.txt"), text.as_bytes())?;
        note = format!("\nslam: stamps not strictly increasing: trajectory.tum sorted by stamp, {dropped} duplicate stamps dropped; rows of likelihoods.npy are in file order (frame_stamps.txt)");
    }
    slamcorr_io::write_trajectory(&args.out.join("trajectory.tum"), TrajectoryFormat::Tum, &sorted)?;
    if odom_traj.len() == frames {
        slamcorr_io::write_trajectory(&args.out.join("odometry.tum"), TrajectoryFormat::Tum, &by_stamp(&odom_traj).0)?;
    }
    slamcorr_io::write_bytes_atomic(&args.out.join("slam.toml"), slam_toml(&slam, &input.source, frames)?.as_bytes())?;
    slamcorr_io::write_bytes_atomic(&args.out.join("memory.csv"), memory.as_bytes())?;
    let png = render_map(&mut slam, &traj, args.map_max_px.max(16))?;
    slamcorr_io::write_bytes_atomic(&args.out.join("map.png"), &png)?;
    if args.spill_tiles {
        std::fs::remove_dir_all(&spill_dir).with_context(|| format!("removing {}", spill_dir.display()))?;
    }
    Ok(format!(
        "slam: {frames} scans in {elapsed:.1} s ({:.0} scans/s), {} odometry fallbacks, map {:.1} MB in memory ({} tile evictions, {} reloads) -> {}",
        frames as f64 / elapsed,
        slam.odometry_fallbacks(),
        slam.grid().bytes_in_memory() as f64 / 1e6,
        slam.grid().evictions,
        slam.grid().reloads,
        args.out.display()
    ) + &note)
}

/// The final map as an RGB PNG: free white, occupied black, unknown grey, the path in red; one
/// pixel per cell, downsampled (block maximum: walls stay visible) so that the longer side is at
/// most `max_px` pixels.
fn render_map(slam: &mut Slam, traj: &Trajectory, max_px: usize) -> Result<Vec<u8>> {
    let (full_w, full_h) = slam.map_extent_cells();
    let every = full_w.max(full_h).div_ceil(max_px).max(1);
    let map = slam.export_map(every)?;
    let (w, h) = (map.width.max(1), map.height.max(1));
    let mut rgb = vec![0u8; w * h * 3];
    for row in 0..h {
        for col in 0..w {
            let p = map.occupancy.get((h - 1 - row) * map.width + col).copied().unwrap_or(f32::NAN);
            let v = if p.is_nan() { 200 } else { (255.0 * (1.0 - p)).round().clamp(0.0, 255.0) as u8 };
            rgb[(row * w + col) * 3..][..3].copy_from_slice(&[v, v, v]);
        }
    }
    let pixel = |pose: &Pose2| {
        let col = ((pose.x - map.origin_x_m) / map.cell_m).floor();
        let row = (h as f64 - 1.0) - ((pose.y - map.origin_y_m) / map.cell_m).floor();
        (col, row)
    };
    for pair in traj.poses().windows(2) {
        let ((c0, r0), (c1, r1)) = (pixel(&pair[0]), pixel(&pair[1]));
        let steps = (c1 - c0).abs().max((r1 - r0).abs()).ceil().max(1.0) as usize;
        for s in 0..=steps.min(100_000) {
            let f = s as f64 / steps as f64;
            let (c, r) = (c0 + f * (c1 - c0), r0 + f * (r1 - r0));
            if c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h {
                rgb[((r as usize) * w + c as usize) * 3..][..3].copy_from_slice(&[220, 20, 20]);
            }
        }
    }
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(&rgb)?;
    }
    Ok(bytes)
}
