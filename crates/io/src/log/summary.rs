//! What `slamcorr info` reports about a log, like `rosbag info`: counts, beams, angles, time span
//! and the backward time steps of each stream. A fold over the records, so it streams.

use super::laser_log::LaserLog;
use super::record::LogRecord;
use crate::Result;
use serde::Serialize;

/// The summary of a log. Time steps are counted in file order per stream (scans, odometry,
/// ground truth); a step is backward when a stamp is smaller than the one before it.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct LogSummary {
    pub file: String,
    pub format: String,
    pub scans: u64,
    pub beams_min: u64,
    pub beams_max: u64,
    pub angle_min_deg: f64,
    pub angle_max_deg: f64,
    pub odometry: u64,
    pub ground_truth: u64,
    /// Backward steps of the scan stamps.
    pub backward_steps: u64,
    pub odometry_backward_steps: u64,
    pub ground_truth_backward_steps: u64,
    /// Earliest and latest stamp over all records, seconds.
    pub t_start: f64,
    pub t_end: f64,
    pub duration_s: f64,
    /// Scans per second over the span.
    pub scan_rate_hz: f64,
}

#[derive(Default)]
struct Stream {
    last: Option<f64>,
    backward: u64,
}

impl Stream {
    fn push(&mut self, t: f64) {
        if self.last.is_some_and(|l| t < l) {
            self.backward += 1;
        }
        self.last = Some(t);
    }
}

impl LogSummary {
    /// Reads the log to its end and summarises it; the first bad record is the error.
    pub fn of(log: LaserLog) -> Result<LogSummary> {
        let mut s = LogSummary {
            file: log.path().display().to_string(),
            format: log.format().name().to_string(),
            beams_min: u64::MAX,
            angle_min_deg: f64::INFINITY,
            angle_max_deg: f64::NEG_INFINITY,
            t_start: f64::INFINITY,
            t_end: f64::NEG_INFINITY,
            ..LogSummary::default()
        };
        let (mut scans, mut odom, mut gt) = (Stream::default(), Stream::default(), Stream::default());
        for record in log {
            let record = record?;
            let t = record.stamp_s();
            s.t_start = s.t_start.min(t);
            s.t_end = s.t_end.max(t);
            match &record {
                LogRecord::Scan(scan) => {
                    s.scans += 1;
                    scans.push(t);
                    let n = scan.beam_count() as u64;
                    s.beams_min = s.beams_min.min(n);
                    s.beams_max = s.beams_max.max(n);
                    if n > 0 {
                        s.angle_min_deg = s.angle_min_deg.min(scan.angle_rad(0).to_degrees());
                        s.angle_max_deg = s.angle_max_deg.max(scan.angle_rad(n as usize - 1).to_degrees());
                    }
                }
                LogRecord::Odometry(_) => {
                    s.odometry += 1;
                    odom.push(t);
                }
                LogRecord::GroundTruth(_) => {
                    s.ground_truth += 1;
                    gt.push(t);
                }
            }
        }
        if s.beams_min == u64::MAX {
            s.beams_min = 0;
        }
        if !s.angle_min_deg.is_finite() {
            (s.angle_min_deg, s.angle_max_deg) = (0.0, 0.0);
        }
        if !s.t_start.is_finite() {
            (s.t_start, s.t_end) = (0.0, 0.0);
        }
        s.backward_steps = scans.backward;
        s.odometry_backward_steps = odom.backward;
        s.ground_truth_backward_steps = gt.backward;
        s.duration_s = s.t_end - s.t_start;
        s.scan_rate_hz = if s.duration_s > 0.0 { s.scans as f64 / s.duration_s } else { 0.0 };
        Ok(s)
    }
}
