//! `sensor_msgs/PointCloud2` cut to a 2D scan exactly as a KITTI raw Velodyne sweep is
//! ([`Cutter::cut`], `kitti_raw.rs`): the points' `x`, `y`, `z` (and `intensity` when present)
//! are found by field name, at any `point_step` and offsets, and the scan is stamped with the
//! message header's stamp (the sweep's start, as KITTI's `timestamps_start.txt`).
//!
//! The message (ROS 2 `sensor_msgs/msg/PointCloud2`, the same fields as ROS1's): `header`,
//! `uint32 height, width`, `PointField[] fields` (`string name, uint32 offset, uint8 datatype,
//! uint32 count`), `bool is_bigendian`, `uint32 point_step, row_step`, `uint8[] data`,
//! `bool is_dense`. Refused, naming the field: big-endian data, a missing `x`/`y`/`z`, a used
//! field that is not one `FLOAT32` (datatype 7) or does not fit in `point_step`, a `row_step`
//! shorter than `width · point_step`, and `data` whose length is not `row_step · height`.

use super::kitti_raw::Cutter;
use super::ros_msg::{FieldReader, MsgError};
use slamcorr_geom::Scan;

pub const POINT_CLOUD2_TYPE: &str = "sensor_msgs/msg/PointCloud2";
/// `sensor_msgs/PointField` datatype of a 32-bit float.
const FLOAT32: u8 = 7;

fn err(msg: String) -> MsgError {
    MsgError { offset: 0, msg: format!("PointCloud2 {msg}") }
}

/// Reads a `PointCloud2` and cuts it into a scan.
pub(crate) fn read_point_cloud2<'a, R: FieldReader<'a>>(c: &mut R, cutter: &Cutter) -> Result<Scan, MsgError> {
    let (stamp_s, _frame) = c.header_with_frame()?;
    let height = c.u32("height")? as u64;
    let width = c.u32("width")? as u64;
    let n_fields = c.u32("fields")?;
    // x, y, z, intensity: the byte offset of each within a point.
    let mut offsets: [Option<u64>; 4] = [None; 4];
    for _ in 0..n_fields {
        let name = c.string("fields.name")?;
        let offset = c.u32("fields.offset")? as u64;
        let datatype = c.u8("fields.datatype")?;
        let count = c.u32("fields.count")?;
        let Some(slot) = [&b"x"[..], b"y", b"z", b"intensity"].iter().position(|n| *n == name) else { continue };
        let shown = String::from_utf8_lossy(name);
        if datatype != FLOAT32 || count != 1 {
            return Err(err(format!(
                "field {shown:?} has datatype {datatype} and count {count}, expected one FLOAT32 ({FLOAT32})"
            )));
        }
        if offsets[slot].replace(offset).is_some() {
            return Err(err(format!("field {shown:?} appears twice")));
        }
    }
    let is_bigendian = c.u8("is_bigendian")?;
    let point_step = c.u32("point_step")? as u64;
    let row_step = c.u32("row_step")? as u64;
    let data = c.bytes("data")?;
    c.u8("is_dense")?;
    c.finish(R::POINT_CLOUD2)?;
    if is_bigendian != 0 {
        return Err(err("data is big-endian (is_bigendian = true): not supported".into()));
    }
    let [Some(x), Some(y), Some(z), intensity] = offsets else {
        let missing: Vec<_> =
            ["x", "y", "z"].iter().zip(&offsets).filter(|(_, o)| o.is_none()).map(|(n, _)| *n).collect();
        return Err(err(format!("has no field {} (the cut needs x, y and z)", missing.join(", "))));
    };
    for (name, offset) in [("x", x), ("y", y), ("z", z), ("intensity", intensity.unwrap_or(0))] {
        if offset + 4 > point_step {
            return Err(err(format!("field {name:?} at offset {offset} does not fit in point_step {point_step}")));
        }
    }
    // Products of u32s: no overflow in u64.
    if row_step < width * point_step {
        return Err(err(format!("row_step {row_step} is shorter than width {width} × point_step {point_step}")));
    }
    if row_step * height != data.len() as u64 {
        return Err(err(format!(
            "data holds {} bytes, row_step {row_step} × height {height} = {}",
            data.len(),
            row_step * height
        )));
    }
    let f32_at = |at: u64| {
        let at = at as usize;
        f32::from_le_bytes([data[at], data[at + 1], data[at + 2], data[at + 3]])
    };
    let mut points = Vec::with_capacity((width * height) as usize);
    for row in 0..height {
        for col in 0..width {
            let p = row * row_step + col * point_step;
            let i = intensity.map_or(0.0, |o| f32_at(p + o));
            points.push([f32_at(p + x), f32_at(p + y), f32_at(p + z), i]);
        }
    }
    Ok(cutter.cut(&points, stamp_s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::cdr::CdrReader;
    use crate::log::kitti_raw::CutConfig;

    /// Little-endian CDR: each primitive aligned to its size from the end of the 4-byte header.
    struct Cdr(Vec<u8>);
    impl Cdr {
        fn new() -> Self {
            Cdr(vec![0x00, 0x01, 0x00, 0x00])
        }
        fn align(&mut self, n: usize) {
            while !(self.0.len() - 4).is_multiple_of(n) {
                self.0.push(0);
            }
        }
        fn u8(&mut self, v: u8) -> &mut Self {
            self.0.push(v);
            self
        }
        fn u32(&mut self, v: u32) -> &mut Self {
            self.align(4);
            self.0.extend(v.to_le_bytes());
            self
        }
        fn string(&mut self, s: &str) -> &mut Self {
            self.u32(s.len() as u32 + 1);
            self.0.extend(s.as_bytes());
            self.0.push(0);
            self
        }
    }

    /// A cloud of `points` as `fields` (name, offset, datatype) at `point_step`, in one row.
    fn cloud(
        fields: &[(&str, u32, u8)],
        point_step: u32,
        points: &[[f32; 3]],
        tweak: impl Fn(&mut [u32; 2]),
    ) -> Vec<u8> {
        let mut c = Cdr::new();
        c.u32(100).u32(250_000_000).string("velo_link"); // header: stamp 100.25 s
        let mut sizes = [point_step * points.len() as u32, 1]; // row_step, height
        tweak(&mut sizes);
        c.u32(sizes[1]).u32(points.len() as u32).u32(fields.len() as u32);
        for (name, offset, datatype) in fields {
            c.string(name).u32(*offset).u8(*datatype).u32(1);
        }
        c.u8(0).u32(point_step).u32(sizes[0]);
        let mut data = Vec::new();
        for p in points {
            let mut point = vec![0u8; point_step as usize];
            for (i, (_, offset, _)) in fields.iter().take(3).enumerate() {
                if let Some(b) = point.get_mut(*offset as usize..*offset as usize + 4) {
                    b.copy_from_slice(&p[i].to_le_bytes());
                }
            }
            data.extend(point);
        }
        c.u32(data.len() as u32);
        c.0.extend(data);
        c.u8(1);
        c.0
    }

    fn read(bytes: &[u8]) -> Result<Scan, MsgError> {
        let cutter = Cutter::new(CutConfig { step_deg: 90.0, ..CutConfig::default() }).unwrap();
        read_point_cloud2(&mut CdrReader::new(bytes).unwrap(), &cutter)
    }

    const XYZ: [(&str, u32, u8); 3] = [("x", 0, 7), ("y", 4, 7), ("z", 8, 7)];

    #[test]
    fn points_at_any_offsets_cut_into_the_bins_of_their_azimuth() {
        // z first, a padding byte, y, x: point_step 20. Bins of 90°: [-180, -90), ..., [90, 180).
        let shuffled = [("z", 0, 7), ("y", 5, 7), ("x", 12, 7)];
        let pts = [[10.0, 0.1, 0.0], [-0.1, 5.0, 0.1], [3.0, 0.0, 0.0], [-4.0, -0.1, 0.0], [6.0, 6.0, 2.0]];
        // `cloud` writes the fields in the given order: x y z values go to the named offsets.
        let reorder = |p: &[f32; 3]| [p[2], p[1], p[0]];
        let bytes = cloud(&shuffled, 20, &pts.iter().map(reorder).collect::<Vec<_>>(), |_| {});
        let scan = read(&bytes).unwrap();
        assert_eq!(scan.stamp_s, 100.25);
        assert_eq!(scan.ranges_m.len(), 4);
        // Bin 2 ([0°, 90°)): (10, 0.1) at 10.0005 m and (3, 0) at 3 m, the nearer kept; bin 3
        // ([90°, 180°)): (-0.1, 5) at 5.001 m; bin 0: (-4, -0.1) at 4.00125 m; z = 2 is out of the
        // height band; bin 1 is empty.
        assert_eq!(scan.ranges_m[2], 3.0);
        assert!((scan.ranges_m[3] - 5.001).abs() < 1e-5, "{:?}", scan.ranges_m);
        assert!((scan.ranges_m[0] - 4.00125).abs() < 1e-5, "{:?}", scan.ranges_m);
        assert!(scan.ranges_m[1].is_nan());
    }

    #[test]
    fn refuses_clouds_it_cannot_cut() {
        let pts = [[3.0, 0.0, 0.0]];
        let msg = |bytes: Vec<u8>| read(&bytes).unwrap_err().msg;
        let mut be = cloud(&XYZ, 16, &pts, |_| {});
        // is_bigendian follows the last field's count.
        let at = be.len() - 1 - 16 - 4 - 4 - 4 - 4;
        assert_eq!(be[at], 0);
        be[at] = 1;
        assert!(msg(be).contains("big-endian"));
        assert!(msg(cloud(&XYZ[..2], 16, &pts, |_| {})).contains("has no field z"));
        assert!(msg(cloud(&[("x", 0, 7), ("y", 4, 8), ("z", 8, 7)], 16, &pts, |_| {}))
            .contains("field \"y\" has datatype 8 and count 1, expected one FLOAT32"));
        assert!(msg(cloud(&[("x", 0, 7), ("y", 4, 7), ("z", 14, 7)], 16, &pts, |_| {}))
            .contains("field \"z\" at offset 14 does not fit in point_step 16"));
        assert!(msg(cloud(&XYZ, 16, &pts, |s| s[1] = 2)).contains("data holds 16 bytes, row_step 16 × height 2 = 32"));
        assert!(msg(cloud(&XYZ, 16, &pts, |s| s[0] = 8)).contains("row_step 8 is shorter than width 1 × point_step 16"));
        // Huge declared sizes are refused by the sizes, before any allocation.
        let mut huge = cloud(&XYZ, 16, &pts, |_| {});
        let width_at = 4 + 4 + 4 + 4 + 10 + 2 + 4; // after the header (padded) and height
        assert_eq!(huge[width_at..width_at + 4], 1u32.to_le_bytes());
        huge[width_at..width_at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(msg(huge).contains("row_step 16 is shorter than width 4294967295 × point_step 16"));
        assert!(msg(cloud(&XYZ, 16, &pts, |s| s[1] = u32::MAX))
            .contains("data holds 16 bytes, row_step 16 × height 4294967295 = 68719476720"));
    }
}
