//! What the messages of a bag topic become, shared by the ROS1 and ROS 2 bag readers: the topic
//! selection of [`BagTopics`], and the decoding of a message by its use (a scan takes its
//! mounting from the `/tf_static` transforms seen before it).

use super::record::{GroundTruth, LogRecord};
use super::ros_msg::{self, FieldReader, MsgError, MsgKind};
use slamcorr_geom::Pose2;
use std::collections::BTreeMap;

/// Which topics of a bag (ROS1 or ROS 2) to read. `None`: every connection of the message type; `Some(topic)`: that topic
/// only, which must have the message type (a wrong type is an error).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BagTopics {
    /// `sensor_msgs/LaserScan` topic (default: all LaserScan topics).
    pub scan: Option<String>,
    /// `nav_msgs/Odometry` topic for odometry (default: all Odometry topics but `ground_truth`).
    pub odometry: Option<String>,
    /// `nav_msgs/Odometry` topic read as ground truth (default: none).
    pub ground_truth: Option<String>,
}

/// What a topic's messages become.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Use {
    Scan,
    Odometry,
    GroundTruth,
    /// `/tf_static`: the sensor mountings.
    TfStatic,
    Ignored,
}

/// The use of `topic` under `topics`, and the message type it must then have. `is_type` tells
/// whether the topic's type is that of a kind, `is_tf` whether it is a `tf2_msgs/TFMessage`.
pub(crate) fn topic_use(
    topics: &BagTopics,
    topic: &str,
    is_type: impl Fn(MsgKind) -> bool,
    is_tf: bool,
) -> (Use, Option<MsgKind>) {
    let want = |selected: &Option<String>| selected.as_deref().map(|t| t == topic);
    if want(&topics.ground_truth) == Some(true) {
        (Use::GroundTruth, Some(MsgKind::Odometry))
    } else if want(&topics.scan) == Some(true) {
        (Use::Scan, Some(MsgKind::LaserScan))
    } else if want(&topics.odometry) == Some(true) {
        (Use::Odometry, Some(MsgKind::Odometry))
    } else if topics.scan.is_none() && is_type(MsgKind::LaserScan) {
        (Use::Scan, Some(MsgKind::LaserScan))
    } else if topics.odometry.is_none() && is_type(MsgKind::Odometry) {
        (Use::Odometry, Some(MsgKind::Odometry))
    } else if topic == "/tf_static" && is_tf {
        (Use::TfStatic, None)
    } else {
        (Use::Ignored, None)
    }
}

/// The error when a selected topic is not in the bag.
pub(crate) fn check_selected_topics<'t>(
    topics: &BagTopics,
    present: impl Iterator<Item = &'t str> + Clone,
) -> Result<(), String> {
    for (what, topic) in
        [("scan", &topics.scan), ("odometry", &topics.odometry), ("ground-truth", &topics.ground_truth)]
    {
        if let Some(t) = topic {
            if !present.clone().any(|p| p == t) {
                let names: Vec<_> = present.collect();
                return Err(format!("{what} topic {t:?} is not in the bag (topics: {})", names.join(", ")));
            }
        }
    }
    Ok(())
}

/// Decodes messages by their use, keeping the static transforms by child frame.
#[derive(Default)]
pub(crate) struct MessageDecoder {
    /// `parent_from_child` of each `/tf_static` child frame.
    mountings: BTreeMap<String, Pose2>,
}

impl MessageDecoder {
    /// The record a message of `use_` becomes (none for transforms and ignored topics).
    pub(crate) fn decode<'a, R: FieldReader<'a>>(
        &mut self,
        use_: Use,
        reader: &mut R,
    ) -> Result<Option<LogRecord>, MsgError> {
        Ok(match use_ {
            Use::Ignored => None,
            Use::Scan => {
                let (mut scan, frame) = ros_msg::read_laser_scan(reader)?;
                if let Some(m) = self.mountings.get(&frame) {
                    scan.robot_from_sensor = *m;
                }
                Some(LogRecord::Scan(scan))
            }
            Use::TfStatic => {
                for t in ros_msg::read_tf_message(reader)? {
                    self.mountings.insert(t.child, t.parent_from_child);
                }
                None
            }
            Use::Odometry => Some(LogRecord::Odometry(ros_msg::read_odometry(reader)?)),
            Use::GroundTruth => {
                let o = ros_msg::read_odometry(reader)?;
                Some(LogRecord::GroundTruth(GroundTruth { stamp_s: o.stamp_s, world_from_robot: o.odom_from_robot }))
            }
        })
    }
}
