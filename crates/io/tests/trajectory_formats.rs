//! Round trips of every trajectory format, the projection of real KITTI files, and the
//! bad-input messages. The round trips run on random trajectories from a fixed seed: every run
//! tests the same cases.

use approx::assert_abs_diff_eq;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use slamcorr_geom::{Pose2, Trajectory};
use slamcorr_io::{parse_trajectory, read_relations, read_trajectory, Error, TrajectoryFormat};
use std::path::{Path, PathBuf};

fn shared_data(rel: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    assert!(root.is_dir(), "real data missing: {} must exist (the repo's ../shared/data)", root.display());
    root.join(rel)
}

fn format_to_string(format: TrajectoryFormat, traj: &Trajectory) -> String {
    let mut buf = Vec::new();
    slamcorr_io::trajectory::format_trajectory(&mut buf, format, traj).unwrap();
    String::from_utf8(buf).unwrap()
}

fn trajectory_strategy() -> impl Strategy<Value = Trajectory> {
    prop::collection::vec((0.001..10.0f64, -1e4..1e4f64, -1e4..1e4f64, -3.1..3.1f64), 1..40).prop_map(|rows| {
        let mut t = 1.5e9;
        let mut traj = Trajectory::with_capacity(rows.len());
        for (dt, x, y, th) in rows {
            t += dt;
            traj.push(t, Pose2::new(x, y, th));
        }
        traj
    })
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(0x5eed_0003), ..ProptestConfig::default() })]

    #[test]
    fn csv_round_trip_is_exact(traj in trajectory_strategy()) {
        let text = format_to_string(TrajectoryFormat::Csv, &traj);
        let back = parse_trajectory(&text, Path::new("t.csv"), TrajectoryFormat::Csv).unwrap();
        prop_assert_eq!(back, traj);
    }

    #[test]
    fn tum_round_trip(traj in trajectory_strategy()) {
        let text = format_to_string(TrajectoryFormat::Tum, &traj);
        let back = parse_trajectory(&text, Path::new("t.tum"), TrajectoryFormat::Tum).unwrap();
        prop_assert_eq!(back.stamps(), traj.stamps());
        for (a, b) in back.poses().iter().zip(traj.poses()) {
            prop_assert_eq!(a.x, b.x);
            prop_assert_eq!(a.y, b.y);
            prop_assert!(slamcorr_geom::wrap_angle(a.theta - b.theta).abs() < 1e-12);
        }
    }

    #[test]
    fn kitti_round_trip(traj in trajectory_strategy()) {
        let text = format_to_string(TrajectoryFormat::Kitti, &traj);
        let back = parse_trajectory(&text, Path::new("t.txt"), TrajectoryFormat::Kitti).unwrap();
        prop_assert_eq!(back.len(), traj.len());
        for (a, b) in back.poses().iter().zip(traj.poses()) {
            prop_assert_eq!(a.x, b.x);
            prop_assert_eq!(a.y, b.y);
            prop_assert!(slamcorr_geom::wrap_angle(a.theta - b.theta).abs() < 1e-12);
        }
    }
}

#[test]
fn kitti_projection_by_hand() {
    // Camera turned so that its forward axis z points along camera-0's −x (to the left of the
    // start heading seen from above: +Y in the plane), 2 m forward and 1 m to the left.
    // R = rotation by −90° about y: [[0,0,−1],[0,1,0],[1,0,0]] has z-axis column (−1, 0, 0).
    let text = "0 0 -1 -1 0 1 0 0 1 0 0 2\n";
    let traj = parse_trajectory(text, Path::new("h.txt"), TrajectoryFormat::Kitti).unwrap();
    let p = traj.poses()[0];
    assert_abs_diff_eq!(p.x, 2.0);
    assert_abs_diff_eq!(p.y, 1.0);
    assert_abs_diff_eq!(p.theta, std::f64::consts::FRAC_PI_2, epsilon = 1e-15);
    assert_eq!(traj.stamps(), &[0.0]);
}

#[test]
fn tum_quaternion_to_yaw_by_hand() {
    // 90° about z, and the same heading under a small roll that must not change the yaw.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let text = format!("1.0 3 4 5 0 0 {h} {h}\n2.0 0 0 0 0 0 0 -1\n");
    let traj = parse_trajectory(&text, Path::new("q.tum"), TrajectoryFormat::Tum).unwrap();
    assert_abs_diff_eq!(traj.poses()[0].theta, std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
    assert_eq!((traj.poses()[0].x, traj.poses()[0].y), (3.0, 4.0));
    assert_abs_diff_eq!(traj.poses()[1].theta, 0.0, epsilon = 1e-12); // q and −q are one rotation
}

#[test]
fn real_kitti_ground_truth_projects_to_the_plane() {
    let traj = read_trajectory(
        &shared_data("kitti/poses/08.txt"),
        TrajectoryFormat::Kitti,
        Some(&shared_data("kitti/times/08.txt")),
    )
    .unwrap();
    assert_eq!(traj.len(), 4071);
    assert_eq!(traj.stamps()[1], 0.103992);
    // Line 2: t = (3.879738e-03, −1.849906e-01, 8.085136e-01), R[0][2] = 6.839952e-04,
    // R[2][2] = 9.999974e-01.
    let p = traj.poses()[1];
    assert_eq!(p.x, 8.085136e-01);
    assert_eq!(p.y, -3.879738e-03);
    assert_abs_diff_eq!(p.theta, (-6.839952e-04f64).atan2(9.999974e-01), epsilon = 0.0);
    // The car drives forward: travelled distance of sequence 08 is about 3.2 km.
    let length = *traj.path_lengths_m().last().unwrap();
    assert!((3100.0..3300.0).contains(&length), "length {length}");
}

#[test]
fn every_kitti_file_has_its_documented_frame_count() {
    let frames = [4541, 1101, 4661, 801, 271, 2761, 1101, 1101, 4071, 1591, 1201];
    for (seq, &n) in frames.iter().enumerate() {
        for dir in ["poses", "simple_online"] {
            let path = shared_data(&format!("kitti/{dir}/{seq:02}.txt"));
            let times = shared_data(&format!("kitti/times/{seq:02}.txt"));
            let traj = read_trajectory(&path, TrajectoryFormat::Kitti, Some(&times)).unwrap();
            assert_eq!(traj.len(), n, "{}", path.display());
        }
    }
}

#[test]
fn real_relations_parse() {
    let counts = [("aces", 1279), ("intel", 2984), ("fr079", 1685), ("mit-csail", 1172)];
    for (name, n) in counts {
        let rel = read_relations(&shared_data(&format!("freiburg/relations/{name}.relations"))).unwrap();
        assert_eq!(rel.len(), n, "{name}");
    }
    let intel = read_relations(&shared_data("freiburg/relations/intel.relations")).unwrap();
    assert_eq!(intel[0].t1_s, 976052905.167303);
    assert_eq!(intel[0].delta, Pose2::new(-0.056990, -0.128430, -1.682210));
}

fn parse_err(text: &str, format: TrajectoryFormat) -> String {
    match parse_trajectory(text, Path::new("in.traj"), format) {
        Err(e @ Error::Line { .. }) | Err(e @ Error::File { .. }) => e.to_string(),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

#[test]
fn bad_input_names_file_line_and_field() {
    use TrajectoryFormat::*;
    assert_eq!(
        parse_err("0 1 2 0 0 0 0 1\n1 1 2 0 0 0 1\n", Tum),
        "in.traj:2: expected 8 fields (t x y z qx qy qz qw), found 7"
    );
    assert_eq!(parse_err("# c\n0,1,x,0\n", Csv), "in.traj:2: field 3 (y): not a number: \"x\"");
    assert_eq!(parse_err("0,1,NaN,0\n", Csv), "in.traj:1: field 3 (y): not a finite number: \"NaN\"");
    assert_eq!(parse_err("", Kitti), "in.traj: no poses: the kitti file is empty");
    assert_eq!(parse_err("# only a comment\n\n", Tum), "in.traj: no poses: the tum file is empty");
    assert_eq!(
        parse_err("1 0 0 0 0 0 0 1\n\n0.5 0 0 0 0 0 0 1\n", Tum),
        "in.traj:3: timestamp 0.5 out of order: previous (line 1) is 1; timestamps must strictly increase"
    );
    assert_eq!(
        parse_err("t,x,y,theta\n1,0,0,0\n1,0,0,0\n", Csv),
        "in.traj:3: timestamp 1 duplicate: previous (line 2) is 1; timestamps must strictly increase"
    );
    assert_eq!(
        parse_err("0 1 2 0 0 0 0 0\n", Tum),
        "in.traj:1: quaternion qx qy qz qw has norm 0, expected 1 (tolerance 0.001)"
    );
    assert_eq!(
        parse_err("0 1 0 0 1 0 0 0 0 0 0 3\n", Kitti),
        "in.traj:1: the 3×3 part is not a rotation: row 3 · row 3 = 0, expected 1 (tolerance 0.001)"
    );
    assert_eq!(
        parse_err("1 0 0 0 0 1 0 0 0 0 1\n", Kitti),
        "in.traj:1: expected 12 fields (r00 r01 r02 tx r10 r11 r12 ty r20 r21 r22 tz), found 11"
    );
}

#[test]
fn times_file_must_match_the_pose_count() {
    let dir = std::env::temp_dir().join(format!("slamcorr-times-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let poses = dir.join("p.txt");
    let times = dir.join("t.txt");
    std::fs::write(&poses, "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 1\n").unwrap();
    std::fs::write(&times, "0.0\n").unwrap();
    let err = read_trajectory(&poses, TrajectoryFormat::Kitti, Some(&times)).unwrap_err();
    assert_eq!(err.to_string(), format!("{}: 1 timestamps for the 2 poses of {}", times.display(), poses.display()));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_file_is_named() {
    let err = read_trajectory(Path::new("/nonexistent/x.tum"), TrajectoryFormat::Tum, None).unwrap_err();
    assert!(err.to_string().starts_with("/nonexistent/x.tum: "), "{err}");
    assert!(err.is_bad_input());
}
