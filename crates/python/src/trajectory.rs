//! `slamcorr.Trajectory`: stamps and SE(2) poses (`geom::Trajectory`), read and written in the
//! CLI's formats (TUM, KITTI, CSV) through `slamcorr-io`.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use slamcorr_geom::Pose2;
use slamcorr_io::TrajectoryFormat;

use crate::arrays::{checked, require_finite, values, Dim};
use crate::error::{bad, to_py};

/// A trajectory: `stamps` (seconds) and `poses` (x m, y m, theta rad), one row a frame.
#[pyclass(module = "slamcorr", frozen)]
pub struct Trajectory {
    pub(crate) inner: slamcorr_geom::Trajectory,
    /// Whether the stamps are the trajectory's own (TUM, CSV, a KITTI file with `times`), so
    /// that evaluation pairs by stamp; else frames pair by index, as `slamcorr eval` does.
    pub(crate) stamped: bool,
    /// What it came from, for messages.
    pub(crate) name: String,
}

/// A format name (`tum`, `kitti`, `csv`), or the format of `path`'s extension, as the CLI resolves it.
pub fn resolve_format(path: &std::path::Path, format: Option<&str>, arg: &str) -> PyResult<TrajectoryFormat> {
    if let Some(f) = format {
        return f.parse::<TrajectoryFormat>().map_err(|e| bad(format!("{arg}: {e}")));
    }
    TrajectoryFormat::from_extension(path).ok_or_else(|| {
        bad(format!(
            "{}: cannot tell the trajectory format from the extension; give {arg} (tum, kitti or csv)",
            path.display()
        ))
    })
}

impl Trajectory {
    pub(crate) fn new(inner: slamcorr_geom::Trajectory, stamped: bool, name: String) -> Trajectory {
        Trajectory { inner, stamped, name }
    }

    /// Reads a trajectory file as `slamcorr eval` does (`times` stamps a KITTI file).
    pub(crate) fn read_file(path: PathBuf, format: Option<&str>, times: Option<PathBuf>) -> PyResult<Trajectory> {
        let format = resolve_format(&path, format, "format")?;
        let times = times.filter(|_| format == TrajectoryFormat::Kitti);
        let inner = slamcorr_io::read_trajectory(&path, format, times.as_deref()).map_err(to_py)?;
        Ok(Trajectory::new(inner, format.has_stamps() || times.is_some(), path.display().to_string()))
    }
}

#[pymethods]
impl Trajectory {
    /// A trajectory from an (N, 3) float64 array of poses and, optionally, N float64 stamps
    /// (without them the frames are numbered 0, 1, … and pair by index in `evaluate`).
    #[new]
    #[pyo3(signature = (poses, stamps=None))]
    fn py_new(poses: &Bound<'_, PyAny>, stamps: Option<&Bound<'_, PyAny>>) -> PyResult<Trajectory> {
        let a = checked::<f64>(poses, "poses", "float64", &[Dim::Any, Dim::Is(3)])?;
        let p = values(&a, "poses")?;
        require_finite(p, 3, "poses")?;
        let poses: Vec<Pose2> = p.chunks_exact(3).map(|r| Pose2::new(r[0], r[1], r[2])).collect();
        let (stamps, stamped) = match stamps {
            Some(s) => {
                let a = checked::<f64>(s, "stamps", "float64", &[Dim::Is(poses.len())])?;
                let v = values(&a, "stamps")?;
                require_finite(v, 1, "stamps")?;
                (v.to_vec(), true)
            }
            None => ((0..poses.len()).map(|i| i as f64).collect(), false),
        };
        Ok(Trajectory::new(slamcorr_geom::Trajectory::new(stamps, poses), stamped, "<trajectory>".into()))
    }

    /// Reads a trajectory file: `format` `tum`, `kitti` or `csv` (default: from the extension,
    /// `.txt` is KITTI); `times` gives a KITTI file its stamps.
    #[staticmethod]
    #[pyo3(signature = (path, format=None, times=None))]
    fn read(path: PathBuf, format: Option<&str>, times: Option<PathBuf>) -> PyResult<Trajectory> {
        Trajectory::read_file(path, format, times)
    }

    /// Writes the trajectory (complete or absent), in `format` or the one of the extension.
    #[pyo3(signature = (path, format=None))]
    fn write(&self, path: PathBuf, format: Option<&str>) -> PyResult<()> {
        let format = resolve_format(&path, format, "format")?;
        slamcorr_io::write_trajectory(&path, format, &self.inner).map_err(to_py)
    }

    /// The poses, an (N, 3) float64 array: x (m), y (m), theta (rad, in (−π, π]).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.inner.poses().iter().flat_map(|p| [p.x, p.y, p.theta]).collect();
        PyArray1::from_vec(py, flat).reshape([self.inner.len(), 3])
    }

    /// The stamps, seconds (frame numbers when the trajectory has none of its own).
    #[getter]
    fn stamps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.stamps())
    }

    /// Whether the stamps are the trajectory's own (evaluation pairs by stamp, else by index).
    #[getter]
    fn stamped(&self) -> bool {
        self.stamped
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Trajectory({} poses, {}, {})",
            self.inner.len(),
            if self.stamped { "stamped" } else { "by index" },
            self.name
        )
    }
}
