//! The KITTI Velodyne `.bin` decoder and the cut to a 2D scan on arbitrary bytes: points cut into
//! a scan of finite ranges, or an error naming the file, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::log::kitti_raw::{cut_velodyne, decode_velodyne, CutConfig};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    match decode_velodyne(data, Path::new("fuzz.bin")) {
        Ok(points) => {
            assert_eq!(points.len() * 16, data.len());
            if let Ok(scan) = cut_velodyne(&points, 0.0, &CutConfig::default()) {
                assert!(scan.ranges_m.iter().all(|r| r.is_nan() || (r.is_finite() && *r >= 0.0)));
            }
        }
        Err(e) => assert!(e.to_string().starts_with("fuzz.bin"), "{e}"),
    }
});
