//! The TUM, KITTI and CSV trajectory parsers (the first byte picks the format) on arbitrary text:
//! a trajectory of finite poses that writes and reads back to the same length, or an error that
//! names the file, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slamcorr_io::trajectory::{format_trajectory, parse_trajectory, TrajectoryFormat};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&pick, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    let format = TrajectoryFormat::ALL[usize::from(pick) % TrajectoryFormat::ALL.len()];
    let path = Path::new("fuzz.traj");
    match parse_trajectory(text, path, format) {
        Ok(traj) => {
            assert!(traj.poses().iter().all(|p| p.x.is_finite() && p.y.is_finite() && p.theta.is_finite()));
            assert!(traj.stamps().iter().all(|s| s.is_finite()));
            let mut out = Vec::new();
            format_trajectory(&mut out, format, &traj).unwrap();
            let again = parse_trajectory(std::str::from_utf8(&out).unwrap(), path, format).unwrap();
            assert_eq!(again.len(), traj.len());
        }
        Err(e) => assert!(e.to_string().starts_with("fuzz.traj"), "{e}"),
    }
});
