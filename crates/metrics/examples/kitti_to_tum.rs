//! Converts a KITTI pose file (+ times file) to a 2D TUM file with slamcorr's own reader and
//! writer (`slamcorr_io`), as `slamcorr convert --in-format kitti --times T --out-format tum`
//! does. Used by `bench/evo_golden.sh` to feed evo the same 2D poses the metrics tests read.
//!
//! ```text
//! cargo run --release -p slamcorr-metrics --example kitti_to_tum -- IN.txt TIMES.txt OUT.tum
//! ```

use slamcorr_io::{read_trajectory, write_trajectory, TrajectoryFormat};
use std::path::Path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, times, output] = args.as_slice() else {
        eprintln!("usage: kitti_to_tum IN.txt TIMES.txt OUT.tum");
        return ExitCode::from(2);
    };
    let result = read_trajectory(Path::new(input), TrajectoryFormat::Kitti, Some(Path::new(times)))
        .and_then(|traj| write_trajectory(Path::new(output), TrajectoryFormat::Tum, &traj).map(|()| traj.len()));
    match result {
        Ok(n) => {
            eprintln!("{output}: {n} poses");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
