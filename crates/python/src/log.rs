//! `slamcorr.read_log` and `slamcorr.Log`: a laser log (ROS 1 or ROS 2 MCAP / SQLite bag, CARMEN, KITTI raw) read by
//! `slamcorr-io`, its odometry paired with each scan as `slamcorr slam` pairs it
//! (`pipeline::slam_run::SlamInput::from_log`).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use slamcorr_io::log::bag::BagTopics;
use slamcorr_io::log::carmen::{CarmenOdometry, CarmenOptions};
use slamcorr_io::{LogFormat, LogOptions};
use slamcorr_pipeline::slam_run::SlamInput;

use crate::error::{bad, to_py};

/// A laser log in memory: one frame per scan, with the odometry pose paired to it.
#[pyclass(module = "slamcorr", frozen)]
pub struct Log {
    pub(crate) input: SlamInput,
    format: LogFormat,
}

fn carmen_odometry(name: &str) -> PyResult<CarmenOdometry> {
    match name {
        "auto" => Ok(CarmenOdometry::Auto),
        "odom" => Ok(CarmenOdometry::OdomLines),
        "embedded" => Ok(CarmenOdometry::Embedded),
        other => Err(bad(format!("carmen_odometry: {other:?}; expected \"auto\", \"odom\" or \"embedded\""))),
    }
}

/// Reads a whole laser log: a ROS 1 bag, a ROS 2 bag (MCAP or SQLite `.db3` file, or a rosbag2
/// directory), a CARMEN log (plain or gzip), a KITTI raw drive directory or Velodyne `.bin`. The
/// options are `slamcorr slam`'s: `scan_topic`, `odom_topic`, `ground_truth_topic`, `cloud_topic`
/// (ROS 2 PointCloud2 cut into scans) for bags, `carmen_odometry` (`auto`, `odom`, `embedded`).
#[pyfunction]
#[pyo3(signature = (path, *, scan_topic=None, odom_topic=None, ground_truth_topic=None, cloud_topic=None, carmen_odometry="auto"))]
pub fn read_log(
    py: Python<'_>,
    path: PathBuf,
    scan_topic: Option<String>,
    odom_topic: Option<String>,
    ground_truth_topic: Option<String>,
    cloud_topic: Option<String>,
    carmen_odometry: &str,
) -> PyResult<Log> {
    let options = LogOptions {
        bag: BagTopics { scan: scan_topic, odometry: odom_topic, ground_truth: ground_truth_topic, cloud: cloud_topic },
        carmen: CarmenOptions { odometry: self::carmen_odometry(carmen_odometry)?, ..CarmenOptions::default() },
        ..LogOptions::default()
    };
    let format = LogFormat::detect(&path).map_err(to_py)?;
    let input = py.detach(|| SlamInput::from_log(&path, &options)).map_err(to_py)?;
    Ok(Log { input, format })
}

#[pymethods]
impl Log {
    /// The log's path.
    #[getter]
    fn path(&self) -> &str {
        &self.input.source
    }

    /// `carmen`, `rosbag`, `rosbag2-mcap`, `rosbag2-sqlite3` or `kitti-raw`.
    #[getter]
    fn format(&self) -> &'static str {
        self.format.name()
    }

    fn __len__(&self) -> usize {
        self.input.scans.len()
    }

    /// The ranges, a (frames, beams) float32 array in metres (NaN or inf: no return), when every
    /// scan has the same number of beams.
    #[getter]
    fn scans<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let scans = &self.input.scans;
        let beams = scans.first().map_or(0, |s| s.beam_count());
        if let Some(i) = scans.iter().position(|s| s.beam_count() != beams) {
            return Err(bad(format!(
                "{}: scan {i} has {} beams, scan 0 has {beams}; not one (frames, beams) array",
                self.input.source,
                scans[i].beam_count()
            )));
        }
        let flat: Vec<f32> = scans.iter().flat_map(|s| s.ranges_m.iter().copied()).collect();
        PyArray1::from_vec(py, flat).reshape([scans.len(), beams])
    }

    /// The stamp of each scan (its first beam), seconds.
    #[getter]
    fn stamps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.input.scans.iter().map(|s| s.stamp_s).collect())
    }

    /// The odometry pose paired with each scan, a (frames, 3) float64 array (x m, y m, theta rad);
    /// NaN rows where a scan has none (`has_odometry`).
    #[getter]
    fn odometry<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> =
            self.input.odometry.iter().flat_map(|o| o.map_or([f64::NAN; 3], |p| [p.x, p.y, p.theta])).collect();
        PyArray1::from_vec(py, flat).reshape([self.input.odometry.len(), 3])
    }

    /// Whether each scan has an odometry pose.
    #[getter]
    fn has_odometry<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.input.odometry.iter().map(Option::is_some).collect())
    }

    /// The beam geometry of scan `i`, the keyword arguments of `Slam.process`: `angle_min`,
    /// `angle_increment` (rad), `range_min`, `range_max` (m), `robot_from_sensor` (x, y, theta)
    /// and `time_offsets` (per-beam seconds after the stamp, or None).
    fn geometry<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let Some(s) = self.input.scans.get(i) else {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "scan {i}: the log has {} scans",
                self.input.scans.len()
            )));
        };
        let d = PyDict::new(py);
        d.set_item("angle_min", s.angle_min_rad)?;
        d.set_item("angle_increment", s.angle_increment_rad)?;
        d.set_item("range_min", s.range_min_m)?;
        d.set_item("range_max", s.range_max_m)?;
        let m = s.robot_from_sensor;
        d.set_item("robot_from_sensor", (m.x, m.y, m.theta))?;
        d.set_item("time_offsets", s.time_offsets_s.as_ref().map(|t| PyArray1::from_slice(py, t)))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("Log({} scans, {}, {})", self.input.scans.len(), self.format.name(), self.input.source)
    }
}
