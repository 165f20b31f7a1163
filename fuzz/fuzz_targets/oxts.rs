//! The KITTI OXTS packet parser (30 fields a line) and the KITTI stamp parser on arbitrary text:
//! finite values, or an error naming the file, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::log::kitti_raw::{parse_kitti_stamp, parse_oxts};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match parse_oxts(text, Path::new("fuzz.oxts")) {
        Ok(p) => assert!(p.lat_deg.is_finite() && p.lon_deg.is_finite() && p.alt_m.is_finite()),
        Err(e) => assert!(e.to_string().starts_with("fuzz.oxts"), "{e}"),
    }
    for line in text.lines() {
        if let Ok(s) = parse_kitti_stamp(line) {
            assert!(s.is_finite());
        }
    }
});
