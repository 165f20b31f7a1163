//! CDR, the serialization of ROS 2 messages (rosbag2's `cdr`: XCDR1 as DDS-RTPS frames it): a
//! 4-byte encapsulation header (`00 01 00 00` for little-endian CDR), then each primitive at an
//! offset from the end of that header that is a multiple of its size (`float64` at 8, `uint32`
//! at 4), strings as a `uint32` length that counts a terminating NUL, then the bytes and the NUL,
//! sequences as a `uint32` count then the elements. `builtin_interfaces/Time` is `int32 sec,
//! uint32 nanosec`, and `std_msgs/Header` has no `seq`. The fields of `LaserScan`, `Odometry`
//! and `TFMessage` (and `PointCloud2`, `point_cloud.rs`) are otherwise those of ROS1, so the
//! decoders are `ros_msg`'s, read through
//! [`CdrReader`]. Big-endian CDR and XCDR2 are refused, naming the representation.

use super::ros_msg::{self, take, FieldReader, MsgError};

pub const LASER_SCAN_TYPE: &str = "sensor_msgs/msg/LaserScan";
pub const ODOMETRY_TYPE: &str = "nav_msgs/msg/Odometry";
pub const TF_MESSAGE_TYPE: &str = "tf2_msgs/msg/TFMessage";

/// A CDR message after its encapsulation header; error offsets count from the message's start.
pub(crate) struct CdrReader<'a> {
    body: &'a [u8],
    pos: usize,
}

/// Bytes of the encapsulation header.
const HEADER_LEN: usize = 4;

impl<'a> CdrReader<'a> {
    /// Checks the encapsulation header: only little-endian plain CDR is read.
    pub(crate) fn new(data: &'a [u8]) -> Result<Self, MsgError> {
        let head = data.get(..HEADER_LEN).ok_or_else(|| MsgError {
            offset: 0,
            msg: format!("{} bytes: shorter than the 4-byte CDR encapsulation header", data.len()),
        })?;
        match [head[0], head[1]] {
            [0x00, 0x01] => Ok(CdrReader { body: &data[HEADER_LEN..], pos: 0 }),
            [0x00, 0x00] => Err(MsgError { offset: 0, msg: "big-endian CDR (encapsulation 00 00) is not supported".into() }),
            [a, b] => Err(MsgError {
                offset: 0,
                msg: format!("encapsulation {a:02x} {b:02x} is not little-endian plain CDR (00 01): XCDR2 and parameter lists are not supported"),
            }),
        }
    }

    fn err(&self, msg: String) -> MsgError {
        MsgError { offset: self.pos + HEADER_LEN, msg }
    }

    fn aligned(&mut self, n: usize, what: &str) -> Result<&'a [u8], MsgError> {
        let pad = (n - self.pos % n) % n;
        take(self.body, &mut self.pos, pad, what).map_err(|e| self.shift(e))?;
        take(self.body, &mut self.pos, n, what).map_err(|e| self.shift(e))
    }

    fn shift(&self, e: MsgError) -> MsgError {
        MsgError { offset: e.offset + HEADER_LEN, msg: e.msg }
    }

    fn i32(&mut self, what: &str) -> Result<i32, MsgError> {
        Ok(i32::from_le_bytes(self.aligned(4, what)?.try_into().unwrap_or([0; 4])))
    }
}

impl<'a> FieldReader<'a> for CdrReader<'a> {
    const LASER_SCAN: &'static str = LASER_SCAN_TYPE;
    const ODOMETRY: &'static str = ODOMETRY_TYPE;
    const TF_MESSAGE: &'static str = TF_MESSAGE_TYPE;
    const POINT_CLOUD2: &'static str = super::point_cloud::POINT_CLOUD2_TYPE;
    fn u8(&mut self, what: &str) -> Result<u8, MsgError> {
        Ok(self.aligned(1, what)?[0])
    }
    fn u32(&mut self, what: &str) -> Result<u32, MsgError> {
        Ok(u32::from_le_bytes(self.aligned(4, what)?.try_into().unwrap_or([0; 4])))
    }
    fn f32(&mut self, what: &str) -> Result<f32, MsgError> {
        Ok(f32::from_bits(self.u32(what)?))
    }
    fn f64(&mut self, what: &str) -> Result<f64, MsgError> {
        Ok(f64::from_le_bytes(self.aligned(8, what)?.try_into().unwrap_or([0; 8])))
    }
    fn string(&mut self, what: &str) -> Result<&'a [u8], MsgError> {
        let n = self.u32(what)? as usize;
        let at = self.pos;
        let bytes = take(self.body, &mut self.pos, n, what).map_err(|e| self.shift(e))?;
        match bytes.split_last() {
            Some((0, text)) => Ok(text),
            _ => Err(MsgError {
                offset: at + HEADER_LEN,
                msg: format!("{what}: a CDR string of {n} bytes must end in a NUL"),
            }),
        }
    }
    fn f32_array(&mut self, what: &str) -> Result<Vec<f32>, MsgError> {
        let n = self.u32(what)? as usize;
        let bytes = take(self.body, &mut self.pos, n.saturating_mul(4), what).map_err(|e| self.shift(e))?;
        Ok(ros_msg::f32s(bytes))
    }
    fn bytes(&mut self, what: &str) -> Result<&'a [u8], MsgError> {
        let n = self.u32(what)? as usize;
        take(self.body, &mut self.pos, n, what).map_err(|e| self.shift(e))
    }
    fn header_with_frame(&mut self) -> Result<(f64, &'a [u8]), MsgError> {
        let sec = self.i32("header.stamp.sec")?;
        let nanosec = self.u32("header.stamp.nanosec")?;
        if sec < 0 {
            return Err(self.err(format!("header.stamp.sec {sec} is negative")));
        }
        let frame = self.string("header.frame_id")?;
        Ok((ros_msg::stamp_s(sec as u32, nanosec), frame))
    }
    /// Up to 3 zero bytes may follow (DDS pads a payload to a multiple of 4).
    fn finish(&self, type_name: &str) -> Result<(), MsgError> {
        let rest = &self.body[self.pos..];
        if rest.len() > 3 || rest.iter().any(|&b| b != 0) {
            return Err(self.err(format!("{} bytes left after a complete {type_name}", rest.len())));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A LaserScan laid out by hand: header at 0, the floats at 4-byte offsets, the ranges.
    fn laser_scan_bytes(ranges: &[f32]) -> Vec<u8> {
        let mut b = vec![0x00, 0x01, 0x00, 0x00];
        b.extend(7i32.to_le_bytes()); // sec
        b.extend(500_000_000u32.to_le_bytes()); // nanosec
        b.extend(6u32.to_le_bytes()); // "laser" + NUL
        b.extend(b"laser\0");
        b.extend([0, 0]); // to the next multiple of 4 (body offset 14 -> 16)
        for v in [-1.5f32, 1.5, 0.5, 0.0, 0.1, 0.0, 30.0] {
            b.extend(v.to_le_bytes());
        }
        b.extend((ranges.len() as u32).to_le_bytes());
        for r in ranges {
            b.extend(r.to_le_bytes());
        }
        b.extend(0u32.to_le_bytes()); // no intensities
        b
    }

    #[test]
    fn laser_scan_with_padding_after_the_frame_id() {
        let bytes = laser_scan_bytes(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        let (scan, frame) = ros_msg::read_laser_scan(&mut CdrReader::new(&bytes).unwrap()).unwrap();
        assert_eq!(frame, "laser");
        assert_eq!(scan.stamp_s, 7.5);
        assert_eq!(scan.angle_min_rad, -1.5);
        assert_eq!(scan.angle_increment_rad, 0.5);
        assert_eq!(scan.range_max_m, 30.0);
        assert_eq!(scan.ranges_m, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    }

    #[test]
    fn refuses_other_representations_and_cut_messages() {
        let mut bytes = laser_scan_bytes(&[1.0]);
        let err = ros_msg::read_laser_scan(&mut CdrReader::new(&bytes[..bytes.len() - 5]).unwrap()).unwrap_err();
        assert!(err.msg.contains("ranges"), "{err:?}");
        bytes.extend([0, 0, 0, 0]);
        let err = ros_msg::read_laser_scan(&mut CdrReader::new(&bytes).unwrap()).unwrap_err();
        assert!(err.msg.contains("4 bytes left after a complete sensor_msgs/msg/LaserScan"), "{err:?}");
        bytes[1] = 0x00;
        assert!(CdrReader::new(&bytes).err().unwrap().msg.contains("big-endian"));
        bytes[1] = 0x07;
        assert!(CdrReader::new(&bytes).err().unwrap().msg.contains("XCDR2"));
        let mut no_nul = laser_scan_bytes(&[1.0]);
        no_nul[21] = b'x'; // the NUL after "laser" (message bytes 16..22)
        let err = ros_msg::read_laser_scan(&mut CdrReader::new(&no_nul).unwrap()).unwrap_err();
        assert_eq!(err.offset, 16, "{err:?}");
        assert!(err.msg.contains("must end in a NUL"), "{err:?}");
    }
}
