//! The SLAM run directory (docs/design.md §8), written by `slamcorr slam` and read by `train`, `correct`,
//! `eval` and the experiment: one reader ([`read_slam_run`]) and one writer ([`SlamRunWriter`]).
//!
//! | file | content |
//! |---|---|
//! | `trajectory.tum` | the estimated pose of every frame (TUM; sorted by stamp, see below) |
//! | `likelihoods.npy` | f32, frames × candidates: each frame's distribution, in the order of `slam.toml` (the reader checks each row: finite, ≥ 0, sum 1 within 1e-3) |
//! | `slam.toml` | `format_version`, `input`, `frames`, `[candidates]` (the layout), `[config]` (the SLAM's) |
//! | `odometry.tum` | the odometry pose paired with each frame, when every frame has one |
//! | `reference.tum` | the reference pose of each frame, when the SLAM ran on the scans of a reference (`slam --reference`) |
//! | `frame_stamps.txt` | only when the input's stamps are not strictly increasing (intel): the stamp of each `likelihoods.npy` row, in input order |
//! | `map.png`, `memory.csv` | the final map; resident memory along the run |
//!
//! `[candidates]` stores the [`CandidateLayout`]: `order` (`heading_major`: `k = h · positions +
//! p`, or `position_major`), `position_step_m`, `heading_step_deg`, `position_offsets_steps`
//! (`[dx, dy]` in steps along the map axes, in `p` order) and `heading_offsets_deg` (in `h`
//! order, whole multiples of the step), with `count`, `positions` and `headings` for readers.
//!
//! TUM needs strictly increasing stamps: when the input's are not, `trajectory.tum` is written
//! sorted by stamp (the first of equal stamps kept) and `frame_stamps.txt` keeps the input order
//! of the likelihood rows; such a run cannot be paired frame by frame with its likelihoods, and
//! the reader says so when they are asked for. The directory is written whole into a temporary
//! sibling (`.NAME.tmp-PID`, the likelihoods streamed, so memory stays flat however long the run)
//! and renamed into place with its `manifest.toml` ([`crate::OutputDir`]): a killed run leaves no
//! run directory, or the previous complete one; the reader refuses one whose files do not match
//! its manifest, naming the missing or wrong file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use slamcorr_geom::{CandidateLayout, CandidateOrder, Likelihoods, Pose2, Trajectory};

use crate::npy::StreamWriter;
use crate::trajectory::{read_trajectory, write_trajectory, TrajectoryFormat};
use crate::{check_manifest, read_text, write_bytes_atomic, Error, OutputDir, Result};

pub const TRAJECTORY: &str = "trajectory.tum";
pub const LIKELIHOODS: &str = "likelihoods.npy";
pub const META: &str = "slam.toml";
pub const ODOMETRY: &str = "odometry.tum";
pub const REFERENCE: &str = "reference.tum";
pub const FRAME_STAMPS: &str = "frame_stamps.txt";
pub const MAP: &str = "map.png";
pub const MEMORY: &str = "memory.csv";

/// Every name a run directory may hold: its files, the tiles a `--spill-tiles` run spills while it
/// runs, and the experiment's stage mark. An existing directory holding anything else is not
/// replaced.
const KNOWN: [&str; 10] =
    [TRAJECTORY, LIKELIHOODS, META, ODOMETRY, REFERENCE, FRAME_STAMPS, MAP, MEMORY, ".tiles", "stage.json"];

/// What [`read_slam_run`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct SlamRun {
    pub trajectory: Trajectory,
    /// Present when asked for ([`read_slam_run`]'s `likelihoods`).
    pub likelihoods: Option<Likelihoods>,
    /// The candidate layout of `slam.toml`; None for a directory without one (a bare trajectory).
    pub layout: Option<CandidateLayout>,
    /// `slam.toml`'s `input`: what the SLAM ran on.
    pub input: Option<String>,
    /// `reference.tum`, when the run has one.
    pub reference: Option<Trajectory>,
}

#[derive(Serialize, Deserialize)]
struct MetaToml<C> {
    format_version: u32,
    input: String,
    frames: usize,
    candidates: CandidatesToml,
    config: C,
}

#[derive(Serialize, Deserialize)]
struct CandidatesToml {
    count: usize,
    order: String,
    #[serde(default)]
    index: String,
    positions: usize,
    headings: usize,
    position_step_m: f64,
    heading_step_deg: f64,
    /// Axes of the position offsets: always `map`.
    position_axes: String,
    position_offsets_steps: Vec<[i32; 2]>,
    heading_offsets_deg: Vec<f64>,
    /// How the distribution is made from the scores (documentation for readers).
    distribution: String,
    /// Frame 0 (empty map): uniform distribution, estimate = identity.
    first_frame: String,
}

fn order_name(order: CandidateOrder) -> &'static str {
    match order {
        CandidateOrder::HeadingMajor => "heading_major",
        CandidateOrder::PositionMajor => "position_major",
    }
}

impl CandidatesToml {
    fn of(layout: &CandidateLayout) -> CandidatesToml {
        CandidatesToml {
            count: layout.len(),
            order: order_name(layout.order).into(),
            index: match layout.order {
                CandidateOrder::HeadingMajor => "k = h * positions + p",
                CandidateOrder::PositionMajor => "k = p * headings + h",
            }
            .into(),
            positions: layout.position_count(),
            headings: layout.heading_count(),
            position_step_m: layout.position_step_m,
            heading_step_deg: layout.heading_step_rad.to_degrees(),
            position_axes: "map".into(),
            position_offsets_steps: layout.positions.clone(),
            // Rounded to 1e-9° so that the text is stable (0.1° steps are not exact in binary).
            heading_offsets_deg: (0..layout.heading_count())
                .map(|h| (layout.heading_offset_rad(h).to_degrees() * 1e9).round() / 1e9)
                .collect(),
            distribution:
                "p_k = exp((s_k - s_max) / (field.temperature * beams)) / sum, s_k = summed log-likelihood of the beams"
                    .into(),
            first_frame: "uniform".into(),
        }
    }

    fn layout(&self, path: &Path) -> Result<CandidateLayout> {
        let bad = |msg: String| Error::file(path, msg);
        let order = match self.order.as_str() {
            "heading_major" => CandidateOrder::HeadingMajor,
            "position_major" => CandidateOrder::PositionMajor,
            other => return Err(bad(format!("candidates.order {other:?}: expected heading_major or position_major"))),
        };
        if !(self.heading_step_deg > 0.0 && self.heading_step_deg.is_finite()) {
            return Err(bad(format!("candidates.heading_step_deg {}: must be positive", self.heading_step_deg)));
        }
        if !(self.position_step_m > 0.0 && self.position_step_m.is_finite()) {
            return Err(bad(format!("candidates.position_step_m {}: must be positive", self.position_step_m)));
        }
        if self.position_axes != "map" {
            return Err(bad(format!("candidates.position_axes {:?}: expected \"map\"", self.position_axes)));
        }
        let mut headings = Vec::with_capacity(self.heading_offsets_deg.len());
        for &deg in &self.heading_offsets_deg {
            let steps = deg / self.heading_step_deg;
            if !steps.is_finite() || (steps - steps.round()).abs() > 1e-6 || steps.abs() > f64::from(i32::MAX) {
                return Err(bad(format!(
                    "candidates.heading_offsets_deg: {deg}° is not a whole number of {}° steps",
                    self.heading_step_deg
                )));
            }
            headings.push(steps.round() as i32);
        }
        let layout = CandidateLayout {
            positions: self.position_offsets_steps.clone(),
            headings,
            position_step_m: self.position_step_m,
            heading_step_rad: self.heading_step_deg.to_radians(),
            order,
        };
        if layout.is_empty()
            || layout.len() != self.count
            || layout.position_count() != self.positions
            || layout.heading_count() != self.headings
        {
            return Err(bad(format!(
                "candidates: {} position offsets × {} heading offsets, but positions {}, headings {}, count {}",
                layout.position_count(),
                layout.heading_count(),
                self.positions,
                self.headings,
                self.count
            )));
        }
        Ok(layout)
    }
}

/// What a run's `slam.toml` says of it: the input, the frame count and the candidate layout.
#[derive(Clone, Debug, PartialEq)]
pub struct SlamMeta {
    pub input: String,
    pub frames: usize,
    pub layout: CandidateLayout,
}

/// Parses the text of a `slam.toml` (`path` names it in errors, with the line of the field).
pub fn parse_slam_toml(text: &str, path: &Path) -> Result<SlamMeta> {
    #[derive(Deserialize)]
    struct Head {
        input: String,
        frames: usize,
        candidates: CandidatesToml,
    }
    let head: Head = toml::from_str(text).map_err(|e| crate::text::toml_error(path, text, &e))?;
    Ok(SlamMeta { input: head.input, frames: head.frames, layout: head.candidates.layout(path)? })
}

/// The files of the run directory `dir` that [`read_slam_run`] reads, whether they exist or
/// not: what a command that reads the run must not write over.
pub fn run_files(dir: &Path) -> Vec<PathBuf> {
    [TRAJECTORY, LIKELIHOODS, META, FRAME_STAMPS, REFERENCE, crate::MANIFEST].iter().map(|f| dir.join(f)).collect()
}

/// Reads a run directory: its trajectory, the candidate layout of its `slam.toml` (if any), and
/// with `likelihoods` its distributions (which must then exist, pair one row per pose, and have
/// the layout's number of columns).
/// A directory with a `manifest.toml` (every directory `slamcorr slam` writes) must match it.
pub fn read_slam_run(dir: &Path, likelihoods: bool) -> Result<SlamRun> {
    check_manifest(dir)?;
    let traj_path = dir.join(TRAJECTORY);
    let trajectory = read_trajectory(&traj_path, TrajectoryFormat::Tum, None)?;
    let meta_path = dir.join(META);
    let (layout, input) = if meta_path.is_file() {
        let meta = parse_slam_toml(&read_text(&meta_path)?, &meta_path)?;
        if meta.frames < trajectory.len() {
            return Err(Error::file(
                &meta_path,
                format!("frames {}, but {} has {} poses", meta.frames, traj_path.display(), trajectory.len()),
            ));
        }
        (Some(meta.layout), Some(meta.input))
    } else {
        (None, None)
    };
    let ref_path = dir.join(REFERENCE);
    let reference =
        if ref_path.is_file() { Some(read_trajectory(&ref_path, TrajectoryFormat::Tum, None)?) } else { None };
    let mut run = SlamRun { trajectory, likelihoods: None, layout, input, reference };
    if !likelihoods {
        return Ok(run);
    }
    let l_path = dir.join(LIKELIHOODS);
    if !l_path.is_file() {
        return Err(Error::file(&l_path, "missing; ML models need the SLAM's likelihoods (run slamcorr slam)"));
    }
    if dir.join(FRAME_STAMPS).is_file() {
        return Err(Error::file(
            &dir.join(FRAME_STAMPS),
            "the rows of likelihoods.npy are in input order, not in the (sorted) order of trajectory.tum: \
             such runs cannot be paired frame by frame",
        ));
    }
    let Some(layout) = &run.layout else {
        return Err(Error::file(&meta_path, "missing; the likelihoods need the candidate layout it records"));
    };
    let (shape, values) = crate::npy::read::<f32>(&l_path)?;
    let [rows, cols] = shape[..] else {
        return Err(Error::file(&l_path, format!("shape {shape:?}: expected 2 dimensions (frames × candidates)")));
    };
    if rows != run.trajectory.len() {
        return Err(Error::file(
            &l_path,
            format!("{rows} likelihood rows for the {} poses of {}", run.trajectory.len(), traj_path.display()),
        ));
    }
    if cols != layout.len() {
        return Err(Error::file(
            &l_path,
            format!("{cols} columns, but {} lists {} candidates", meta_path.display(), layout.len()),
        ));
    }
    check_distributions(&l_path, cols, &values)?;
    run.likelihoods = Some(Likelihoods { candidates: cols, values });
    Ok(run)
}

/// Tolerance on the sum of a likelihood row: f32 rounding over thousands of candidates stays
/// far below it.
const ROW_SUM_TOL: f64 = 1e-3;

/// Each row of `likelihoods.npy` is a distribution over the candidates (`slam.toml`'s
/// `distribution`): finite, non-negative values summing to 1 within [`ROW_SUM_TOL`]. The error
/// names the row, the column and the byte of the offending value.
fn check_distributions(path: &Path, cols: usize, values: &[f32]) -> Result<()> {
    let file_len = std::fs::metadata(path).map_err(|cause| Error::Read { path: path.to_path_buf(), cause })?.len();
    let byte = |k: usize| file_len - 4 * (values.len() - k) as u64;
    for (row, p) in values.chunks_exact(cols).enumerate() {
        if let Some(c) = p.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            let k = row * cols + c;
            return Err(Error::offset(
                path,
                byte(k),
                format!("row {row}, column {c}: {} is not a probability (finite, ≥ 0)", p[c]),
            ));
        }
        let sum: f64 = p.iter().map(|&v| f64::from(v)).sum();
        if (sum - 1.0).abs() > ROW_SUM_TOL {
            return Err(Error::offset(
                path,
                byte(row * cols),
                format!("row {row} sums to {sum}, not 1 (tolerance {ROW_SUM_TOL}): not a distribution"),
            ));
        }
    }
    Ok(())
}

/// Writes a run directory frame by frame ([`SlamRunWriter::push`]); the directory appears whole
/// at [`SlamRunWriter::finish`] (until then it is a temporary sibling, removed if the writer is
/// dropped unfinished).
pub struct SlamRunWriter {
    out: OutputDir,
    layout: CandidateLayout,
    frames: usize,
    likelihoods: StreamWriter<f32>,
    trajectory: Trajectory,
    odometry: Trajectory,
    reference: Trajectory,
    memory: String,
}

/// What [`SlamRunWriter::finish`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Finished {
    /// The input's stamps were not strictly increasing: `trajectory.tum` is sorted and
    /// `frame_stamps.txt` written.
    pub resorted: bool,
    /// Poses dropped from `trajectory.tum` for a stamp equal to an earlier one.
    pub duplicate_stamps: usize,
}

impl SlamRunWriter {
    /// Starts a run of `frames` frames over `layout` that will become `dir` (its parents are
    /// created). An existing `dir` is replaced at the finish, and only when it holds nothing but a
    /// run directory's files.
    pub fn create(dir: &Path, frames: usize, layout: &CandidateLayout) -> Result<SlamRunWriter> {
        let out = OutputDir::begin(dir, &KNOWN)?;
        let likelihoods = StreamWriter::create(&out.path().join(LIKELIHOODS), frames, layout.len())?;
        Ok(SlamRunWriter {
            out,
            layout: layout.clone(),
            frames,
            likelihoods,
            trajectory: Trajectory::with_capacity(frames),
            odometry: Trajectory::with_capacity(frames),
            reference: Trajectory::with_capacity(0),
            memory: String::from("frame,rss_kb,map_bytes\n"),
        })
    }

    /// One frame: its stamp, estimated pose, the odometry pose paired with it (if any) and its
    /// distribution over the layout's candidates.
    pub fn push(&mut self, stamp_s: f64, pose: Pose2, odometry: Option<Pose2>, likelihoods: &[f32]) -> Result<()> {
        self.likelihoods.row(likelihoods)?;
        self.trajectory.push(stamp_s, pose);
        if let Some(o) = odometry {
            self.odometry.push(stamp_s, o);
        }
        Ok(())
    }

    /// The reference pose of the frame just pushed (`reference.tum` is written when every frame
    /// has one).
    pub fn push_reference(&mut self, pose: Pose2) {
        if let Some(&stamp_s) = self.trajectory.stamps().last() {
            self.reference.push(stamp_s, pose);
        }
    }

    /// A line of `memory.csv`: resident memory (kB) and map bytes after `frame`.
    pub fn memory_sample(&mut self, frame: usize, rss_kb: u64, map_bytes: usize) {
        self.memory.push_str(&format!("{frame},{rss_kb},{map_bytes}\n"));
    }

    /// The temporary directory the run is written into until the finish: scratch space that
    /// goes with it (the SLAM's spilled tiles), which must be emptied of subdirectories before.
    pub fn scratch_dir(&self) -> &Path {
        self.out.path()
    }

    /// The poses pushed so far, in input order.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }

    /// Writes every file: `input` and `config` (any serde value, the SLAM's configuration) go to
    /// `slam.toml`, `map_png` to `map.png`; then the manifest, and the directory is renamed into
    /// place.
    pub fn finish(self, input: &str, config: &impl Serialize, map_png: &[u8]) -> Result<Finished> {
        let dir = self.out.path().to_path_buf();
        let frames = self.trajectory.len();
        assert_eq!(frames, self.frames, "run closed after {frames} of {} frames", self.frames);
        self.likelihoods.finish()?;
        let (sorted, duplicate_stamps) = by_stamp(&self.trajectory);
        let resorted = duplicate_stamps > 0 || sorted.stamps() != self.trajectory.stamps();
        if resorted {
            let text: String = self.trajectory.stamps().iter().map(|t| format!("{t:.6}\n")).collect();
            write_bytes_atomic(&dir.join(FRAME_STAMPS), text.as_bytes())?;
        }
        write_trajectory(&dir.join(TRAJECTORY), TrajectoryFormat::Tum, &sorted)?;
        if self.odometry.len() == frames {
            write_trajectory(&dir.join(ODOMETRY), TrajectoryFormat::Tum, &by_stamp(&self.odometry).0)?;
        }
        if self.reference.len() == frames {
            write_trajectory(&dir.join(REFERENCE), TrajectoryFormat::Tum, &by_stamp(&self.reference).0)?;
        }
        let meta = MetaToml {
            format_version: 1,
            input: input.to_string(),
            frames,
            candidates: CandidatesToml::of(&self.layout),
            config,
        };
        let text = toml::to_string(&meta)
            .map_err(|e| Error::Write { path: dir.join(META), cause: std::io::Error::other(e.to_string()) })?;
        write_bytes_atomic(&dir.join(META), text.as_bytes())?;
        write_bytes_atomic(&dir.join(MEMORY), self.memory.as_bytes())?;
        write_bytes_atomic(&dir.join(MAP), map_png)?;
        self.out.commit()?;
        Ok(Finished { resorted, duplicate_stamps })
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
