//! Golden numbers on real data: SiMpLE on KITTI 08 against the ground truth, KITTI projection of
//! the io reader, compared with the values of an independent implementation of DESIGN §3
//! (issue 2), to 1e-4 relative.

use slamcorr_io::{read_trajectory, TrajectoryFormat};
use slamcorr_metrics::{error_table, frame_errors, kitti_segments};
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    assert!(dir.is_dir(), "shared data missing at {} (tests need ../shared/data)", dir.display());
    dir
}

fn close(what: &str, got: f64, want: f64) {
    let rel = ((got - want) / want).abs();
    assert!(rel < 1e-4, "{what}: got {got}, expected {want} (relative difference {rel:e})");
}

#[test]
fn kitti_08_simple_online_matches_the_independent_implementation() {
    let d = data();
    let gt = read_trajectory(&d.join("kitti/poses/08.txt"), TrajectoryFormat::Kitti, None).expect("read gt");
    let est = read_trajectory(&d.join("kitti/simple_online/08.txt"), TrajectoryFormat::Kitti, None).expect("read est");
    let table = error_table(&frame_errors(&gt, &est).expect("frame errors"));
    assert_eq!(table.frames, 4070);
    close("lin RMSE cm", table.lin_m.rmse * 100.0, 3.05048);
    close("lin MSD cm", table.lin_m.msd * 100.0, -0.104456);
    close("rot RMSE deg", table.rot_rad.rmse.to_degrees(), 0.0289923);
    let k = kitti_segments(&gt, &est).expect("kitti").expect("08 is longer than 100 m");
    close("KITTI t_err %", k.t_err_pct, 0.603911);
    close("KITTI r_err deg/100m", k.r_err_deg_per_100m, 0.136958);
    eprintln!(
        "08: frames {} lin RMSE {:.6} cm, MSD {:.6} cm, rot RMSE {:.7} deg, KITTI {} segments t_err {:.6} % r_err {:.6} deg/100m",
        table.frames,
        table.lin_m.rmse * 100.0,
        table.lin_m.msd * 100.0,
        table.rot_rad.rmse.to_degrees(),
        k.segments,
        k.t_err_pct,
        k.r_err_deg_per_100m
    );
}
