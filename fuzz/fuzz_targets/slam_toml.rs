//! The run directory's `slam.toml` parser (input, frames, the candidate layout) on arbitrary
//! text: a layout that agrees with its counts, or an error naming the file, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::slam_run::parse_slam_toml;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match parse_slam_toml(text, Path::new("slam.toml")) {
        Ok(meta) => {
            let l = &meta.layout;
            assert!(!l.is_empty());
            assert_eq!(l.len(), l.position_count() * l.heading_count());
        }
        Err(e) => assert!(e.to_string().starts_with("slam.toml"), "{e}"),
    }
});
