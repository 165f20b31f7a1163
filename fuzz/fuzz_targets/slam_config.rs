//! The SLAM configuration (`slam --config FILE`, TOML) on arbitrary text: refused by parsing or
//! validation, or a SLAM that starts and matches two small scans within libFuzzer's memory limit
//! (`-rss_limit_mb`), never a panic. Validation is what bounds memory and work.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_geom::{Pose2, Scan};
use slamcorr_slam::{Slam, SlamConfig};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(cfg) = toml::from_str::<SlamConfig>(text) else { return };
    let Ok(mut slam) = Slam::new(cfg) else { return };
    let beams = 90;
    for (k, x) in [0.0, 0.2].into_iter().enumerate() {
        let scan = Scan {
            stamp_s: 0.1 * k as f64,
            angle_min_rad: -std::f64::consts::FRAC_PI_2,
            angle_increment_rad: std::f64::consts::PI / beams as f64,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges_m: (0..beams).map(|b| 5.0 + (b % 7) as f32 * 0.3).collect(),
            time_offsets_s: None,
            robot_from_sensor: Pose2::new(0.0, 0.0, 0.0),
        };
        let frame = slam.process(&scan, Some(&Pose2::new(x, 0.0, 0.0))).expect("a valid scan is processed");
        let _ = frame;
    }
});
