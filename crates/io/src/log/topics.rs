//! What the messages of a bag topic become, shared by the ROS1 and ROS 2 bag readers: the topic
//! selection of [`BagTopics`], and the decoding of a message by its use (a scan takes its
//! mounting from the `/tf_static` transforms seen before it).

use super::cdr::{self, CdrReader};
use super::kitti_raw::Cutter;
use super::point_cloud::{read_point_cloud2, POINT_CLOUD2_TYPE};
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
    /// `sensor_msgs/msg/PointCloud2` topic (ROS 2 bags) cut into scans (default: none). When it
    /// is given, LaserScan topics are read only if `scan` names one.
    pub cloud: Option<String>,
}

/// What a topic's messages become.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Use {
    Scan,
    Odometry,
    GroundTruth,
    /// `/tf_static`: the sensor mountings.
    TfStatic,
    /// PointCloud2 cut into a scan.
    Cloud,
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
    } else if topics.scan.is_none() && topics.cloud.is_none() && is_type(MsgKind::LaserScan) {
        (Use::Scan, Some(MsgKind::LaserScan))
    } else if topics.odometry.is_none() && is_type(MsgKind::Odometry) {
        (Use::Odometry, Some(MsgKind::Odometry))
    } else if topic == "/tf_static" && is_tf {
        (Use::TfStatic, None)
    } else {
        (Use::Ignored, None)
    }
}

/// The ROS 2 type name of a kind.
fn ros2_type_name(kind: MsgKind) -> &'static str {
    match kind {
        MsgKind::LaserScan => cdr::LASER_SCAN_TYPE,
        MsgKind::Odometry => cdr::ODOMETRY_TYPE,
    }
}

/// The use of a ROS 2 topic (MCAP channel or SQLite `topics` row) of type `msg_type` (empty when
/// unknown) and serialization `encoding`: a selected topic must have its kind's type, and a topic
/// that is read must be CDR.
pub(crate) fn ros2_topic_use(topics: &BagTopics, topic: &str, msg_type: &str, encoding: &str) -> Result<Use, String> {
    if topics.cloud.as_deref() == Some(topic) {
        if msg_type != POINT_CLOUD2_TYPE {
            return Err(format!("wrong message type: topic {topic:?} is {msg_type}, expected {POINT_CLOUD2_TYPE}"));
        }
        if encoding != "cdr" {
            return Err(format!("topic {topic:?} has message encoding {encoding:?}, expected \"cdr\""));
        }
        return Ok(Use::Cloud);
    }
    let is_type = |kind: MsgKind| msg_type == ros2_type_name(kind);
    let (use_, kind) = topic_use(topics, topic, is_type, msg_type == cdr::TF_MESSAGE_TYPE);
    if let Some(kind) = kind {
        if !is_type(kind) {
            let shown = if msg_type.is_empty() { "without a schema" } else { msg_type };
            return Err(format!("wrong message type: topic {topic:?} is {shown}, expected {}", ros2_type_name(kind)));
        }
    }
    if use_ != Use::Ignored && encoding != "cdr" {
        return Err(format!("topic {topic:?} has message encoding {encoding:?}, expected \"cdr\""));
    }
    Ok(use_)
}

/// The error when a selected topic is not in the bag.
pub(crate) fn check_selected_topics<'t>(
    topics: &BagTopics,
    present: impl Iterator<Item = &'t str> + Clone,
) -> Result<(), String> {
    for (what, topic) in [
        ("scan", &topics.scan),
        ("odometry", &topics.odometry),
        ("ground-truth", &topics.ground_truth),
        ("point-cloud", &topics.cloud),
    ] {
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
    /// The cut of point clouds into scans.
    pub(crate) cloud_cutter: Option<Cutter>,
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
            Use::Cloud => {
                let cutter = self.cloud_cutter.as_ref().ok_or_else(|| MsgError {
                    offset: 0,
                    msg: "point cloud topic read without a cut configuration".into(),
                })?;
                Some(LogRecord::Scan(read_point_cloud2(reader, cutter)?))
            }
            Use::GroundTruth => {
                let o = ros_msg::read_odometry(reader)?;
                Some(LogRecord::GroundTruth(GroundTruth { stamp_s: o.stamp_s, world_from_robot: o.odom_from_robot }))
            }
        })
    }

    /// [`Self::decode`] on a CDR message of a ROS 2 bag.
    pub(crate) fn decode_cdr(&mut self, use_: Use, data: &[u8]) -> Result<Option<LogRecord>, MsgError> {
        CdrReader::new(data).and_then(|mut r| self.decode(use_, &mut r))
    }
}
