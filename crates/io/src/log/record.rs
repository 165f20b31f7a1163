//! What a laser log holds: one stream of records, scans, odometry and ground truth, in file order.

use slamcorr_geom::{Odometry, Pose2, Scan};

/// A ground-truth pose of the robot (CARMEN `TRUEPOS`, a ground-truth odometry topic, OXTS).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundTruth {
    pub stamp_s: f64,
    pub world_from_robot: Pose2,
}

/// One record of a laser log.
#[derive(Clone, Debug, PartialEq)]
pub enum LogRecord {
    Scan(Scan),
    Odometry(Odometry),
    GroundTruth(GroundTruth),
}

impl LogRecord {
    pub fn stamp_s(&self) -> f64 {
        match self {
            LogRecord::Scan(s) => s.stamp_s,
            LogRecord::Odometry(o) => o.stamp_s,
            LogRecord::GroundTruth(g) => g.stamp_s,
        }
    }
}
