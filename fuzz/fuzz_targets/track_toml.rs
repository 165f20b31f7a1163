//! The `track.toml` parser on arbitrary text: a header with a sane geometry, or an error naming
//! the file, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::track::parse_track_toml;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match parse_track_toml(text, Path::new("track.toml")) {
        Ok(h) => {
            assert!(h.frames > 0 && h.beams > 0);
            let g = &h.geometry;
            assert!(g.angle_increment_rad != 0.0 && g.angle_increment_rad.is_finite());
            assert!(g.range_min_m >= 0.0 && g.range_min_m < g.range_max_m);
            assert!(h.meta.rate_hz.is_finite());
        }
        Err(e) => assert!(e.to_string().starts_with("track.toml"), "{e}"),
    }
});
