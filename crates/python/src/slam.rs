//! `slamcorr.Slam`: the PML-style grid SLAM (`slamcorr-slam`, docs/design.md §4) one scan at a
//! time, or over a whole `Log` as `slamcorr slam` runs it (the same poses and likelihoods, bit
//! for bit).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use slamcorr_geom::{Pose2, Scan};
use slamcorr_pipeline::slam_run::{load_config, parse_config};
use slamcorr_pipeline::Context;
use slamcorr_slam::SlamConfig;

use crate::arrays::{checked, finite, pose, require_finite, values, Dim, PoseTuple};
use crate::error::{bad, to_py};
use crate::log::Log;
use crate::trajectory::Trajectory;

/// Most threads a SLAM scores its headings with (the CLI's `--threads` bound).
const MAX_THREADS: usize = 256;

/// A configuration argument: None (built in), a path (`str` without `=` or a newline, or a
/// `PathLike`), TOML text, or a dict of the same tables; returned with its name for messages.
fn config(obj: Option<&Bound<'_, PyAny>>) -> PyResult<(SlamConfig, String)> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else { return Ok((SlamConfig::default(), "built-in config".into())) };
    if let Ok(d) = obj.cast::<PyDict>() {
        let json: String = obj.py().import("json")?.call_method1("dumps", (d,))?.extract()?;
        let cfg: SlamConfig = serde_json::from_str(&json).map_err(|e| bad(format!("config: {e}")))?;
        cfg.validate().map_err(|e| bad(format!("config: {e}")))?;
        return Ok((cfg, "config".into()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let text = s.to_cow()?;
        if text.contains('=') || text.contains('\n') {
            return Ok((parse_config(&text, "config").map_err(to_py)?, "config".into()));
        }
    }
    let path: PathBuf = obj.extract().map_err(|_| bad("config: expected None, a path, TOML text or a dict"))?;
    Ok((load_config(&path).map_err(to_py)?, path.display().to_string()))
}

/// The SLAM: `process` one scan at a time, or `run` over a log.
#[pyclass(module = "slamcorr", unsendable)]
pub struct Slam {
    slam: slamcorr_slam::Slam,
    cfg: SlamConfig,
    config_name: String,
    threads: usize,
}

fn build(cfg: &SlamConfig, config_name: &str, threads: usize) -> PyResult<slamcorr_slam::Slam> {
    slamcorr_slam::Slam::with_threads(cfg.clone(), threads).map_err(|e| bad(format!("{config_name}: {e}")))
}

#[pymethods]
impl Slam {
    /// A SLAM with `config` (None: built in; a path, TOML text or a dict with the tables of
    /// `slamcorr slam --config`), scoring headings on `threads` threads (same results for any count).
    #[new]
    #[pyo3(signature = (config=None, *, threads=1))]
    fn py_new(config: Option<&Bound<'_, PyAny>>, threads: usize) -> PyResult<Slam> {
        if !(1..=MAX_THREADS).contains(&threads) {
            return Err(bad(format!("threads must be 1 to {MAX_THREADS}, got {threads}")));
        }
        let (cfg, config_name) = self::config(config)?;
        let slam = build(&cfg, &config_name, threads)?;
        Ok(Slam { slam, cfg, config_name, threads })
    }

    /// Processes one scan: `scan` its ranges (float32, metres; NaN or inf: no return), `stamp`
    /// (s), `odometry` its odometry pose (x, y, theta) or None, and its beam geometry
    /// (`Log.geometry(i)` gives it for a log's scan). Returns the pose (x, y, theta) and the
    /// likelihoods over the candidates (float32, summing to 1).
    #[pyo3(signature = (scan, stamp, odometry=None, *, angle_min, angle_increment, range_min=0.0, range_max=f32::INFINITY, robot_from_sensor=None, time_offsets=None))]
    #[allow(clippy::too_many_arguments)]
    fn process<'py>(
        &mut self,
        py: Python<'py>,
        scan: &Bound<'py, PyAny>,
        stamp: f64,
        odometry: Option<&Bound<'py, PyAny>>,
        angle_min: f64,
        angle_increment: f64,
        range_min: f32,
        range_max: f32,
        robot_from_sensor: Option<&Bound<'py, PyAny>>,
        time_offsets: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(PoseTuple, Bound<'py, PyArray1<f32>>)> {
        let ranges = checked::<f32>(scan, "scan", "float32", &[Dim::Any])?;
        let ranges_m = values(&ranges, "scan")?.to_vec();
        let time_offsets_s = match time_offsets.filter(|t| !t.is_none()) {
            Some(t) => {
                let a = checked::<f32>(t, "time_offsets", "float32", &[Dim::Is(ranges_m.len())])?;
                let v = values(&a, "time_offsets")?;
                require_finite(v, 1, "time_offsets")?;
                Some(v.to_vec())
            }
            None => None,
        };
        let robot_from_sensor = match robot_from_sensor.filter(|r| !r.is_none()) {
            Some(r) => pose(r, "robot_from_sensor")?,
            None => Pose2::identity(),
        };
        let odometry = odometry.filter(|o| !o.is_none()).map(|o| pose(o, "odometry")).transpose()?;
        let scan = Scan {
            stamp_s: finite(stamp, "stamp")?,
            angle_min_rad: finite(angle_min, "angle_min")?,
            angle_increment_rad: finite(angle_increment, "angle_increment")?,
            range_min_m: range_min,
            range_max_m: range_max,
            ranges_m,
            time_offsets_s,
            robot_from_sensor,
        };
        let frame = self.slam.process(&scan, odometry.as_ref()).map_err(to_py)?;
        let p = frame.world_from_robot;
        Ok(((p.x, p.y, p.theta), PyArray1::from_slice(py, frame.likelihoods)))
    }

    /// Runs a fresh SLAM of this configuration over `log` (this one is left as it is), as
    /// `slamcorr slam --log` does: the trajectory (one pose per scan, in the log's order) and the
    /// likelihoods, a (frames, candidates) float32 array — the numbers of the run directory's
    /// `trajectory.tum` and `likelihoods.npy`.
    fn run<'py>(&self, py: Python<'py>, log: &Log) -> PyResult<(Trajectory, Bound<'py, PyArray2<f32>>)> {
        let (cfg, name, threads) = (&self.cfg, self.config_name.as_str(), self.threads);
        let input = &log.input;
        let (trajectory, likelihoods, candidates) = py
            .detach(|| {
                let mut slam = slamcorr_slam::Slam::with_threads(cfg.clone(), threads)
                    .map_err(|e| slamcorr_pipeline::Error::BadInput(format!("{name}: {e}")))?;
                let candidates = slam.candidates().len();
                let mut trajectory = slamcorr_geom::Trajectory::with_capacity(input.scans.len());
                let mut likelihoods = Vec::with_capacity(input.scans.len() * candidates);
                for (i, (scan, odom)) in input.scans.iter().zip(&input.odometry).enumerate() {
                    let frame = slam.process(scan, odom.as_ref()).context(|| format!("{}: scan {i}", input.source))?;
                    trajectory.push(frame.stamp_s, frame.world_from_robot);
                    likelihoods.extend_from_slice(frame.likelihoods);
                }
                Ok::<_, slamcorr_pipeline::Error>((trajectory, likelihoods, candidates))
            })
            .map_err(to_py)?;
        let frames = trajectory.len();
        let array = PyArray1::from_vec(py, likelihoods).reshape([frames, candidates])?;
        Ok((Trajectory::new(trajectory, true, format!("SLAM on {}", input.source)), array))
    }

    /// The number of candidates of each frame's likelihoods.
    #[getter]
    fn candidates(&self) -> usize {
        self.slam.candidates().len()
    }

    fn __repr__(&self) -> String {
        format!("Slam({}, {} candidates, {} threads)", self.config_name, self.slam.candidates().len(), self.threads)
    }
}
