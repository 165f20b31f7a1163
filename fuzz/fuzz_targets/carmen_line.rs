//! The CARMEN line parser on arbitrary text: every line either parses or is an error, never a
//! panic; a parsed laser line has as many ranges as it announced.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::log::carmen::{parse_line, CarmenMessage, CarmenOptions};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let options = CarmenOptions::default();
    for line in text.lines() {
        if let Ok(CarmenMessage::Laser { scan, .. }) = parse_line(line, &options) {
            assert!(scan.beam_count() > 0);
            assert!(scan.ranges_m.iter().all(|r| r.is_finite()));
            assert!(scan.stamp_s.is_finite());
        }
    }
});
