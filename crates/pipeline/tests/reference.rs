//! The corrected CARMEN logs of the four Freiburg datasets as references for their bags: the
//! association counts (measured beforehand with an independent Python script over `slamcorr
//! convert`'s CARMEN output: intel 910 of 13 631 scans, the first at scan 169; aces 440 of 7 374,
//! first 136; fr079 4 791 of 4 934, first 1; mit-csail 406 of 1 988, first 61), and the errors for a
//! reference of another log and for one whose scans are out of order.

use std::path::{Path, PathBuf};

use slamcorr_io::LogOptions;
use slamcorr_pipeline::slam_run::SlamInput;

fn freiburg(rel: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/freiburg");
    assert!(root.is_dir(), "real data missing: {} must exist (the repo's ../shared/data)", root.display());
    root.join(rel)
}

fn bag(name: &str) -> SlamInput {
    SlamInput::from_log(&freiburg(&format!("bags/{name}.orig.bag")), &LogOptions::default()).expect("the bag reads")
}

#[test]
fn each_corrected_log_associates_with_its_bag() {
    // intel's clock steps back at 4 of the 910 associated scans (stamps 0.05–0.86 s before the
    // previous scan's): the run leaves them out.
    for (log, reference, log_scans, frames, first, backward) in [
        ("intel", "intel", 13_631, 910, 169, 4),
        ("aces", "aces", 7_374, 440, 136, 0),
        ("fr079", "freiburg-079", 4_934, 4_791, 1, 0),
        ("mit-csail", "csail", 1_988, 406, 61, 0),
    ] {
        let (input, a) =
            bag(log).on_reference(&freiburg(&format!("carmen/{reference}-corrected.log.gz")), 0.01).unwrap();
        assert_eq!((a.log_scans, a.reference_poses, a.scans.len()), (log_scans, frames, frames), "{log}");
        assert_eq!(a.method, "scan content");
        assert_eq!(a.scans[0], first, "{log}: first associated scan");
        assert!(a.scans.windows(2).all(|w| w[0] < w[1]), "{log}: in order");
        assert_eq!(a.backward_stamps, backward, "{log}");
        let kept = frames - backward;
        assert_eq!((input.scans.len(), input.odometry.len()), (kept, kept));
        assert_eq!(input.reference.as_ref().map(Vec::len), Some(kept));
        assert!(input.scans.windows(2).all(|w| w[0].stamp_s < w[1].stamp_s), "{log}: increasing stamps");
    }
}

#[test]
fn a_reference_of_another_log_or_out_of_order_is_bad_input_naming_it() {
    let aces = freiburg("carmen/aces-corrected.log.gz");
    let e = bag("mit-csail").on_reference(&aces, 0.01).err().expect("aces's reference on mit-csail");
    assert!(e.is_bad_input() && e.to_string().contains(&aces.display().to_string()), "{e}");
    assert!(e.to_string().contains("only 0 of its 440 poses"), "{e}");

    // The mit-csail reference with its laser lines in reverse order: only the first matches.
    let r = slamcorr_io::read_carmen_reference(&freiburg("carmen/csail-corrected.log.gz")).unwrap();
    let reversed = std::env::temp_dir().join(format!("slamcorr-reversed-{}.log", std::process::id()));
    let mut w = slamcorr_io::log::carmen::CarmenWriter::new(std::fs::File::create(&reversed).unwrap()).unwrap();
    for (scan, pose) in r.scans.iter().zip(&r.poses).rev() {
        w.write_scan(scan, pose).unwrap();
    }
    drop(w);
    let e = bag("mit-csail").on_reference(&reversed, 0.01).err().expect("a reversed reference");
    assert!(e.is_bad_input() && e.to_string().contains(&reversed.display().to_string()), "{e}");
    assert!(e.to_string().contains("out of order"), "{e}");
    std::fs::remove_file(&reversed).unwrap();
}

#[test]
fn every_keeps_one_scan_in_n_with_its_odometry_and_reference() {
    let input = bag("mit-csail");
    let stamps: Vec<f64> = input.scans.iter().map(|s| s.stamp_s).collect();
    let odometry = input.odometry.clone();
    let third = input.every(3).unwrap();
    assert_eq!(third.scans.len(), 1988_usize.div_ceil(3));
    for (k, s) in third.scans.iter().enumerate() {
        assert_eq!((s.stamp_s, third.odometry[k]), (stamps[3 * k], odometry[3 * k]));
    }
    let (on_ref, _) = bag("mit-csail").on_reference(&freiburg("carmen/csail-corrected.log.gz"), 0.01).unwrap();
    let every2 = on_ref.every(2).unwrap();
    assert_eq!((every2.scans.len(), every2.reference.as_ref().map(Vec::len)), (203, Some(203)));
    let e = bag("mit-csail").every(0).err().expect("every 0");
    assert!(e.is_bad_input() && e.to_string().contains("every must be at least 1"), "{e}");
}

#[test]
fn a_tum_reference_associates_by_stamp() {
    // The mit-csail reference poses at the bag's stamps, written as TUM: the same 406 scans.
    let carmen = freiburg("carmen/csail-corrected.log.gz");
    let (by_content, a) = bag("mit-csail").on_reference(&carmen, 0.01).unwrap();
    let stamps = by_content.scans.iter().map(|s| s.stamp_s).collect();
    let tum = std::env::temp_dir().join(format!("slamcorr-reference-{}.tum", std::process::id()));
    let reference = slamcorr_geom::Trajectory::new(stamps, by_content.reference.clone().unwrap());
    slamcorr_io::write_trajectory(&tum, slamcorr_io::TrajectoryFormat::Tum, &reference).unwrap();
    let (by_stamp, b) = bag("mit-csail").on_reference(&tum, 0.01).unwrap();
    assert_eq!((b.method, &b.scans, b.reference_poses), ("stamp", &a.scans, 406));
    let same = by_stamp.scans.iter().zip(&by_content.scans).all(|(x, y)| x.stamp_s == y.stamp_s);
    assert!(same && by_stamp.scans.len() == 406);
    std::fs::remove_file(&tum).unwrap();
}
