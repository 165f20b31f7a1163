//! ROS1 message serialization of the two message types slamcorr reads from bags:
//! `sensor_msgs/LaserScan` and `nav_msgs/Odometry` (little-endian, strings and arrays prefixed by
//! a `u32` length, `time` as `u32` seconds + `u32` nanoseconds; see the ROS wiki page
//! "msg/serialization"). Hand-written: the `rosbag` crate leaves message decoding to the user and
//! the two layouts are fixed.
//!
//! The writers exist for tests, fuzz seeds and conversions; they produce exactly what `rosbag`
//! (Python or C++) writes for the same message.

use slamcorr_geom::{Odometry, Pose2, Scan};

pub const LASER_SCAN_TYPE: &str = "sensor_msgs/LaserScan";
pub const LASER_SCAN_MD5: &str = "90c7ef2dc6895d81024acba2ac42f369";
pub const ODOMETRY_TYPE: &str = "nav_msgs/Odometry";
pub const ODOMETRY_MD5: &str = "cd5e73d190d741a2f92e81eda573aca7";

/// The message types slamcorr decodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MsgKind {
    LaserScan,
    Odometry,
}

impl MsgKind {
    pub fn type_name(self) -> &'static str {
        match self {
            MsgKind::LaserScan => LASER_SCAN_TYPE,
            MsgKind::Odometry => ODOMETRY_TYPE,
        }
    }

    pub fn md5sum(self) -> &'static str {
        match self {
            MsgKind::LaserScan => LASER_SCAN_MD5,
            MsgKind::Odometry => ODOMETRY_MD5,
        }
    }
}

/// A decoding failure at a byte of the message.
#[derive(Debug, PartialEq)]
pub struct MsgError {
    pub offset: usize,
    pub msg: String,
}

/// A message read field by field, in the order of its definition: ROS1 serialization here,
/// CDR in `cdr.rs`. The decoders below are written once against it, so a ROS 2 message means
/// what the ROS1 message with the same fields means.
pub(crate) trait FieldReader<'a> {
    /// The type names in error messages.
    const LASER_SCAN: &'static str;
    const ODOMETRY: &'static str;
    const TF_MESSAGE: &'static str;
    const POINT_CLOUD2: &'static str;
    fn u8(&mut self, what: &str) -> Result<u8, MsgError>;
    fn u32(&mut self, what: &str) -> Result<u32, MsgError>;
    fn f32(&mut self, what: &str) -> Result<f32, MsgError>;
    fn f64(&mut self, what: &str) -> Result<f64, MsgError>;
    /// A string's bytes (without a terminator).
    fn string(&mut self, what: &str) -> Result<&'a [u8], MsgError>;
    fn f32_array(&mut self, what: &str) -> Result<Vec<f32>, MsgError>;
    /// A `uint8[]`'s bytes.
    fn bytes(&mut self, what: &str) -> Result<&'a [u8], MsgError>;
    /// `std_msgs/Header`: the stamp in seconds and the `frame_id`.
    fn header_with_frame(&mut self) -> Result<(f64, &'a [u8]), MsgError>;
    /// The message must end here.
    fn finish(&self, type_name: &str) -> Result<(), MsgError>;
}

/// Reads `n` bytes at `*pos` of `buf`, or says which field the message ends in.
pub(crate) fn take<'a>(buf: &'a [u8], pos: &mut usize, n: usize, what: &str) -> Result<&'a [u8], MsgError> {
    if buf.len() - *pos < n {
        return Err(MsgError {
            offset: *pos,
            msg: format!("message ends inside {what}: {n} bytes needed, {} left", buf.len() - *pos),
        });
    }
    let s = &buf[*pos..*pos + n];
    *pos += n;
    Ok(s)
}

/// Little-endian `f32`s.
pub(crate) fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes.chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect()
}

/// ROS1 serialization: little-endian, no alignment, strings and arrays prefixed by a `u32`.
pub(crate) struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(buf: &'a [u8]) -> Self {
        Cursor { buf, pos: 0 }
    }
}

impl<'a> FieldReader<'a> for Cursor<'a> {
    const LASER_SCAN: &'static str = LASER_SCAN_TYPE;
    const ODOMETRY: &'static str = ODOMETRY_TYPE;
    const TF_MESSAGE: &'static str = TF_MESSAGE_TYPE;
    const POINT_CLOUD2: &'static str = "sensor_msgs/PointCloud2";
    fn u8(&mut self, what: &str) -> Result<u8, MsgError> {
        Ok(take(self.buf, &mut self.pos, 1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, MsgError> {
        Ok(u32::from_le_bytes(take(self.buf, &mut self.pos, 4, what)?.try_into().unwrap_or([0; 4])))
    }
    fn f32(&mut self, what: &str) -> Result<f32, MsgError> {
        Ok(f32::from_bits(self.u32(what)?))
    }
    fn f64(&mut self, what: &str) -> Result<f64, MsgError> {
        Ok(f64::from_le_bytes(take(self.buf, &mut self.pos, 8, what)?.try_into().unwrap_or([0; 8])))
    }
    fn string(&mut self, what: &str) -> Result<&'a [u8], MsgError> {
        let n = self.u32(what)? as usize;
        take(self.buf, &mut self.pos, n, what)
    }
    fn f32_array(&mut self, what: &str) -> Result<Vec<f32>, MsgError> {
        let n = self.u32(what)? as usize;
        Ok(f32s(take(self.buf, &mut self.pos, n.saturating_mul(4), what)?))
    }
    fn bytes(&mut self, what: &str) -> Result<&'a [u8], MsgError> {
        let n = self.u32(what)? as usize;
        take(self.buf, &mut self.pos, n, what)
    }
    fn header_with_frame(&mut self) -> Result<(f64, &'a [u8]), MsgError> {
        self.u32("header.seq")?;
        let sec = self.u32("header.stamp")?;
        let nsec = self.u32("header.stamp")?;
        let frame = self.string("header.frame_id")?;
        Ok((stamp_s(sec, nsec), frame))
    }
    fn finish(&self, type_name: &str) -> Result<(), MsgError> {
        if self.pos != self.buf.len() {
            return Err(MsgError {
                offset: self.pos,
                msg: format!("{} bytes left after a complete {type_name}", self.buf.len() - self.pos),
            });
        }
        Ok(())
    }
}

/// A ROS `time` (seconds + nanoseconds) in seconds.
pub fn stamp_s(sec: u32, nsec: u32) -> f64 {
    sec as f64 + nsec as f64 * 1e-9
}

/// Decodes a `sensor_msgs/LaserScan` into a [`Scan`] (stamp from the message header; the
/// mounting is the identity, a bag carries it in `/tf`, which is not read). A non-zero
/// `time_increment` gives per-beam time offsets `i · time_increment`.
pub fn decode_laser_scan(data: &[u8]) -> Result<Scan, MsgError> {
    Ok(decode_laser_scan_in_frame(data)?.0)
}

/// [`decode_laser_scan`], also returning the `header.frame_id` of the scan.
pub fn decode_laser_scan_in_frame(data: &[u8]) -> Result<(Scan, String), MsgError> {
    read_laser_scan(&mut Cursor { buf: data, pos: 0 })
}

/// A `sensor_msgs/LaserScan` and its `header.frame_id`, in either serialization.
pub(crate) fn read_laser_scan<'a, R: FieldReader<'a>>(c: &mut R) -> Result<(Scan, String), MsgError> {
    let (stamp_s, frame) = c.header_with_frame()?;
    let frame = String::from_utf8_lossy(frame).into_owned();
    let angle_min = c.f32("angle_min")?;
    let _angle_max = c.f32("angle_max")?;
    let angle_increment = c.f32("angle_increment")?;
    let time_increment = c.f32("time_increment")?;
    let _scan_time = c.f32("scan_time")?;
    let range_min = c.f32("range_min")?;
    let range_max = c.f32("range_max")?;
    let ranges = c.f32_array("ranges")?;
    let _intensities = c.f32_array("intensities")?;
    c.finish(R::LASER_SCAN)?;
    if ranges.is_empty() {
        return Err(MsgError {
            offset: 0,
            msg: "LaserScan with no beams (docs/design.md §8: a scan needs beams)".into(),
        });
    }
    crate::bounds::check_scan_geometry(angle_min as f64, angle_increment as f64, ranges.len(), range_min, range_max)
        .and_then(|()| crate::bounds::check_ranges(&ranges))
        .map_err(|m| MsgError { offset: 0, msg: format!("LaserScan {m}") })?;
    let time_offsets_s = (time_increment != 0.0 && time_increment.is_finite())
        .then(|| (0..ranges.len()).map(|i| i as f32 * time_increment).collect());
    let scan = Scan {
        stamp_s,
        angle_min_rad: angle_min as f64,
        angle_increment_rad: angle_increment as f64,
        range_min_m: range_min,
        range_max_m: range_max,
        ranges_m: ranges,
        time_offsets_s,
        robot_from_sensor: Pose2::identity(),
    };
    Ok((scan, frame))
}

pub const TF_MESSAGE_TYPE: &str = "tf2_msgs/TFMessage";

/// One transform of a `tf2_msgs/TFMessage`, projected to the plane (yaw from the quaternion).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarTransform {
    pub parent: String,
    pub child: String,
    pub parent_from_child: Pose2,
}

/// Decodes a `tf2_msgs/TFMessage` (`geometry_msgs/TransformStamped[] transforms`).
pub fn decode_tf_message(data: &[u8]) -> Result<Vec<PlanarTransform>, MsgError> {
    read_tf_message(&mut Cursor { buf: data, pos: 0 })
}

/// A `tf2_msgs/TFMessage`, in either serialization.
pub(crate) fn read_tf_message<'a, R: FieldReader<'a>>(c: &mut R) -> Result<Vec<PlanarTransform>, MsgError> {
    let n = c.u32("transforms")? as usize;
    let mut out = Vec::with_capacity(n.min(1024));
    for _ in 0..n {
        let (_, parent) = c.header_with_frame()?;
        let child = c.string("child_frame_id")?;
        let mut v = [0.0; 7];
        for x in &mut v {
            *x = c.f64("transform")?;
        }
        let [x, y, _z, qx, qy, qz, qw] = v;
        let yaw = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
        out.push(PlanarTransform {
            parent: String::from_utf8_lossy(parent).into_owned(),
            child: String::from_utf8_lossy(child).into_owned(),
            parent_from_child: Pose2::new(x, y, yaw),
        });
    }
    c.finish(R::TF_MESSAGE)?;
    Ok(out)
}

/// Decodes a `nav_msgs/Odometry`: the planar pose (yaw from the quaternion), forward speed
/// `twist.linear.x` and yaw rate `twist.angular.z`.
pub fn decode_odometry(data: &[u8]) -> Result<Odometry, MsgError> {
    read_odometry(&mut Cursor { buf: data, pos: 0 })
}

/// A `nav_msgs/Odometry`, in either serialization.
pub(crate) fn read_odometry<'a, R: FieldReader<'a>>(c: &mut R) -> Result<Odometry, MsgError> {
    let (stamp_s, _) = c.header_with_frame()?;
    c.string("child_frame_id")?;
    let mut p = [0.0; 7];
    for v in &mut p {
        *v = c.f64("pose.pose")?;
    }
    for _ in 0..36 {
        c.f64("pose.covariance")?;
    }
    let mut t = [0.0; 6];
    for v in &mut t {
        *v = c.f64("twist.twist")?;
    }
    for _ in 0..36 {
        c.f64("twist.covariance")?;
    }
    c.finish(R::ODOMETRY)?;
    let [x, y, z, qx, qy, qz, qw] = p;
    let plausible = || -> Result<(), String> {
        for (name, v) in [("x", x), ("y", y), ("z", z), ("twist.linear.x", t[0]), ("twist.angular.z", t[5])] {
            crate::bounds::check_bounded(name, v, crate::bounds::MAX_ABS_M)?;
        }
        crate::bounds::check_quaternion([qx, qy, qz, qw])
    };
    plausible().map_err(|m| MsgError { offset: 0, msg: format!("Odometry pose {p:?}: {m}") })?;
    let yaw = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
    Ok(Odometry { stamp_s, odom_from_robot: Pose2::new(x, y, yaw), linear_mps: Some(t[0]), angular_radps: Some(t[5]) })
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}

fn put_header(out: &mut Vec<u8>, seq: u32, stamp_s: f64, frame_id: &str) {
    let (sec, nsec) = split_stamp(stamp_s);
    put_u32(out, seq);
    put_u32(out, sec);
    put_u32(out, nsec);
    put_u32(out, frame_id.len() as u32);
    out.extend_from_slice(frame_id.as_bytes());
}

/// Seconds to a ROS `time` (rounded to the nanosecond; negative stamps clamp to 0).
pub fn split_stamp(stamp_s: f64) -> (u32, u32) {
    let ns = (stamp_s.max(0.0) * 1e9).round() as u64;
    ((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

/// Encodes a [`Scan`] as a `sensor_msgs/LaserScan` (no intensities).
pub fn encode_laser_scan(scan: &Scan, seq: u32, frame_id: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(64 + 4 * scan.ranges_m.len());
    put_header(&mut out, seq, scan.stamp_s, frame_id);
    let n = scan.ranges_m.len();
    let angle_max = scan.angle_rad(n.saturating_sub(1));
    let time_increment = match &scan.time_offsets_s {
        Some(t) if t.len() > 1 => t[t.len() - 1] / (t.len() - 1) as f32,
        _ => 0.0,
    };
    for v in [scan.angle_min_rad as f32, angle_max as f32, scan.angle_increment_rad as f32, time_increment, 0.0] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&scan.range_min_m.to_le_bytes());
    out.extend_from_slice(&scan.range_max_m.to_le_bytes());
    put_u32(&mut out, n as u32);
    for r in &scan.ranges_m {
        out.extend_from_slice(&r.to_le_bytes());
    }
    put_u32(&mut out, 0);
    out
}

/// Encodes an [`Odometry`] as a `nav_msgs/Odometry` (zero covariances; missing velocities as 0).
pub fn encode_odometry(odom: &Odometry, seq: u32, frame_id: &str, child_frame_id: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(720);
    put_header(&mut out, seq, odom.stamp_s, frame_id);
    put_u32(&mut out, child_frame_id.len() as u32);
    out.extend_from_slice(child_frame_id.as_bytes());
    let p = odom.odom_from_robot;
    let (qz, qw) = (0.5 * p.theta).sin_cos();
    let mut values = vec![p.x, p.y, 0.0, 0.0, 0.0, qz, qw];
    values.extend([0.0; 36]);
    values.extend([odom.linear_mps.unwrap_or(0.0), 0.0, 0.0, 0.0, 0.0, odom.angular_radps.unwrap_or(0.0)]);
    values.extend([0.0; 36]);
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laser_scan_round_trips_and_rejects_a_short_message() {
        let scan = Scan {
            stamp_s: 1134864629.895182,
            angle_min_rad: -std::f32::consts::FRAC_PI_2 as f64,
            angle_increment_rad: (std::f32::consts::PI / 360.0) as f64,
            range_min_m: 0.0,
            range_max_m: 81.9,
            ranges_m: vec![1.0, 2.5, 81.9],
            time_offsets_s: None,
            robot_from_sensor: Pose2::identity(),
        };
        let bytes = encode_laser_scan(&scan, 7, "laser");
        let back = decode_laser_scan(&bytes).unwrap();
        assert_eq!(back.ranges_m, scan.ranges_m);
        assert!((back.stamp_s - scan.stamp_s).abs() < 1e-6);
        assert_eq!(back.angle_increment_rad, scan.angle_increment_rad);
        let err = decode_laser_scan(&bytes[..bytes.len() - 6]).unwrap_err();
        assert!(err.msg.contains("ranges"), "{err:?}");
        let empty = Scan { ranges_m: vec![], ..scan };
        let err = decode_laser_scan(&encode_laser_scan(&empty, 0, "laser")).unwrap_err();
        assert!(err.msg.contains("no beams"), "{err:?}");
    }

    #[test]
    fn odometry_round_trips_its_yaw() {
        let odom = Odometry {
            stamp_s: 5.25,
            odom_from_robot: Pose2::new(1.0, -2.0, 2.5),
            linear_mps: Some(0.3),
            angular_radps: Some(-0.1),
        };
        let back = decode_odometry(&encode_odometry(&odom, 0, "odom", "base_link")).unwrap();
        assert!((back.odom_from_robot.theta - 2.5).abs() < 1e-12);
        assert_eq!(back.linear_mps, Some(0.3));
        assert_eq!(back.angular_radps, Some(-0.1));
        assert_eq!(back.stamp_s, 5.25);
    }
}
