//! End-to-end runs on the built-in synthetic scenes: tracking against ground truth with drifting
//! odometry, thread-count invariance, and the map manager on an out-and-back street drive.

use slamcorr_geom::{Pose2, SplitMix64};
use slamcorr_slam::{scene::Scene, Slam, SlamConfig};

/// Gaussian noise: Box–Muller over the workspace's seeded generator (open interval (0, 1)).
struct Rng(SplitMix64);
impl Rng {
    fn normal(&mut self) -> f64 {
        let mut u = || ((self.0.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }
}

/// A loop through the hall: straight legs and turns (some in place), 0.08 m or 4° per frame.
fn hall_path() -> Vec<Pose2> {
    let mut poses = vec![Pose2::new(-8.013, -5.017, 0.0)];
    let legs: &[(f64, f64, usize)] = &[
        (0.08, 0.0, 150),
        (0.0, 4f64.to_radians(), 22),
        (0.08, 0.0, 120),
        (0.05, 3f64.to_radians(), 30),
        (0.08, 0.0, 100),
        (0.0, -4f64.to_radians(), 45),
        (0.08, 0.0, 60),
    ];
    for &(v, w, n) in legs {
        for _ in 0..n {
            let last = *poses.last().unwrap();
            poses.push(last.compose(&Pose2::new(v, 0.0, w)));
        }
    }
    poses
}

fn run(slam: &mut Slam, truth: &[Pose2], odom_noise: f64, beams: usize) -> (Vec<Pose2>, Vec<Pose2>, Vec<f32>) {
    let hall = Scene::hall();
    let mut rng = Rng(SplitMix64::new(7));
    let mut odom = Pose2::identity();
    let (mut est, mut odo, mut lik) = (Vec::new(), Vec::new(), Vec::new());
    for (k, t) in truth.iter().enumerate() {
        if k > 0 {
            let d = t.relative_to(&truth[k - 1]);
            let noisy = Pose2::new(
                d.x * (1.0 + odom_noise * 5.0 * rng.normal()),
                d.y + odom_noise * 0.2 * rng.normal(),
                d.theta * (1.0 + odom_noise * 5.0 * rng.normal()) + odom_noise * 0.05 * rng.normal(),
            );
            odom = odom.compose(&noisy);
        }
        let scan = hall.scan(t, 0.1 * k as f64, beams, 270f64.to_radians(), 30.0);
        let f = slam.process(&scan, Some(&odom)).unwrap();
        est.push(f.world_from_robot);
        lik.extend_from_slice(f.likelihoods);
        odo.push(odom);
    }
    (est, odo, lik)
}

#[test]
fn tracks_the_truth_with_drifting_odometry_where_odometry_alone_drifts() {
    let truth = hall_path();
    let start = truth[0];
    let mut slam = Slam::new(SlamConfig::default()).unwrap();
    let (est, odo, _) = run(&mut slam, &truth, 0.03, 360);
    let err = |a: &Pose2, t: &Pose2| {
        let e = a.relative_to(&t.relative_to(&start));
        (e.translation_norm(), e.theta.abs())
    };
    let (mut max_t, mut max_r) = (0.0f64, 0.0f64);
    for (e, t) in est.iter().zip(&truth) {
        let (dt, dr) = err(e, t);
        if std::env::var("TRACE").is_ok() {
            let q = t.relative_to(&start);
            println!(
                "{:.3} {:.3} {:.2} | {:.3} {:.3} {:.2}",
                q.x,
                q.y,
                q.theta.to_degrees(),
                e.x,
                e.y,
                e.theta.to_degrees()
            );
        }
        max_t = max_t.max(dt);
        max_r = max_r.max(dr);
    }
    let (odo_t, _) = err(odo.last().unwrap(), truth.last().unwrap());
    println!("SLAM max error {max_t:.3} m {:.2}°, odometry final {odo_t:.3} m", max_r.to_degrees());
    assert!(odo_t > 0.5, "the odometry must drift for this test to mean anything: {odo_t}");
    assert!(max_t < 0.12, "SLAM max translation error {max_t}");
    assert!(max_r < 1f64.to_radians(), "SLAM max heading error {}°", max_r.to_degrees());
}

#[test]
fn one_and_two_threads_give_identical_results() {
    let truth = &hall_path()[..120];
    let mut one = Slam::with_threads(SlamConfig::default(), 1).unwrap();
    let mut two = Slam::with_threads(SlamConfig::default(), 2).unwrap();
    let a = run(&mut one, truth, 0.01, 400);
    let b = run(&mut two, truth, 0.01, 400);
    for (p, q) in a.0.iter().zip(&b.0) {
        assert_eq!(
            (p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()),
            (q.x.to_bits(), q.y.to_bits(), q.theta.to_bits())
        );
    }
    assert!(a.2.iter().zip(&b.2).all(|(x, y)| x.to_bits() == y.to_bits()), "likelihoods differ");
}

#[test]
fn the_map_manager_evicts_and_reloads_tiles_on_an_out_and_back_drive() {
    let street = Scene::street(260.0);
    let mut cfg = SlamConfig::default();
    cfg.grid.max_range_m = 20.0;
    let mut slam = Slam::new(cfg).unwrap();
    let mut truth = Vec::new();
    for k in 0..=400 {
        truth.push(Pose2::new(0.5 * k as f64, 0.0, 0.0));
    }
    for k in 0..=400 {
        truth.push(Pose2::new(200.0 - 0.5 * k as f64, 0.0, std::f64::consts::PI));
    }
    let mut mem = Vec::new();
    let mut est = Vec::new();
    for (k, t) in truth.iter().enumerate() {
        let scan = street.scan(t, 0.1 * k as f64, 360, 2.0 * std::f64::consts::PI - 0.01, 20.0);
        let f = slam.process(&scan, Some(t)).unwrap();
        est.push(f.world_from_robot);
        mem.push(slam.grid().bytes_in_memory());
    }
    let g = slam.grid();
    assert!(g.evictions > 50, "evictions {}", g.evictions);
    assert!(g.reloads > 50, "reloads {}", g.reloads);
    let end = est.last().unwrap();
    assert!(end.translation_norm() < 0.3, "back at the start: {end:?}");
    // The window is fixed; only the compressed store grows with the explored area.
    let window = mem[0];
    let peak = *mem.iter().max().unwrap();
    println!("map memory: first {window} B, peak {peak} B, evictions {}, reloads {}", g.evictions, g.reloads);
    assert!(peak < window + window / 4, "peak {peak} vs window {window}");
    let map = slam.export_map(4).unwrap();
    assert!(map.width * 4 >= 200 * 20, "the export covers the whole street: {} cells", map.width);
}

/// Odometry that reports forward motion while the robot reverses (fr079 does, for seconds), at
/// 0.25 m a frame: the odometry prediction is 0.5 m off, outside the coarse window, and only the
/// constant-velocity hypothesis beside it (`motion::Prediction::alternative`) keeps the track.
#[test]
fn odometry_with_the_wrong_sign_is_overruled_by_the_scans() {
    let mut truth = vec![Pose2::new(-8.013, -5.017, 0.0)];
    for k in 0..120 {
        let step = if (40..60).contains(&k) { -0.25 } else { 0.25 };
        let last = *truth.last().unwrap();
        truth.push(last.compose(&Pose2::new(step, 0.0, if k < 30 { 0.0 } else { 0.3f64.to_radians() })));
    }
    let hall = Scene::hall();
    let mut slam = Slam::new(SlamConfig::default()).unwrap();
    let mut odom = Pose2::identity();
    let (mut max_err, mut odom_err) = (0.0f64, 0.0f64);
    for (k, t) in truth.iter().enumerate() {
        if k > 0 {
            let d = t.relative_to(&truth[k - 1]);
            odom = odom.compose(&Pose2::new(d.x.abs(), d.y, d.theta)); // always forward
        }
        let scan = hall.scan(t, 0.1 * k as f64, 360, 270f64.to_radians(), 30.0);
        let f = slam.process(&scan, Some(&odom)).unwrap();
        let truth_in_map = t.relative_to(&truth[0]);
        max_err = max_err.max(f.world_from_robot.relative_to(&truth_in_map).translation_norm());
        odom_err = odom_err.max(odom.relative_to(&truth_in_map).translation_norm());
    }
    println!("SLAM max error {max_err:.3} m, odometry {odom_err:.3} m");
    assert!(odom_err > 5.0, "the odometry must be wrong for this test to mean anything: {odom_err}");
    // 0.103 m measured (at the switches, where both hypotheses are 0.5 m off); 2.39 m with the
    // second hypothesis never taken.
    assert!(max_err < 0.2, "SLAM max translation error {max_err} m");
}

/// Scans of a spinning sensor along `truth` (0.1 s a frame, one sweep a frame): beam `i` of `n`
/// is cast from the pose a fraction `i / n` of the way to the next frame (the constant twist
/// between the two), and carries that time offset. The SLAM's estimate is for the stamp.
fn swept_scans(truth: &[Pose2], beams: usize) -> Vec<slamcorr_geom::Scan> {
    let hall = Scene::hall();
    let fov = 2.0 * std::f64::consts::PI;
    (0..truth.len() - 1)
        .map(|k| {
            let mut scan = hall.scan(&truth[k], 0.1 * k as f64, beams, fov, 30.0);
            let twist = truth[k + 1].relative_to(&truth[k]).log();
            let mut offsets = Vec::with_capacity(beams);
            for i in 0..beams {
                let f = i as f64 / beams as f64;
                let at = truth[k].compose(&Pose2::exp(twist.map(|v| v * f)));
                let a = at.theta + scan.angle_rad(i);
                scan.ranges_m[i] = hall.cast(at.x, at.y, a.cos(), a.sin(), 30.0) as f32;
                offsets.push((0.1 * f) as f32);
            }
            scan.time_offsets_s = Some(offsets);
            scan
        })
        .collect()
}

#[test]
fn deskewing_a_spinning_sensor_removes_its_motion_distortion() {
    let truth = hall_path();
    let scans = swept_scans(&truth, 720);
    let start = truth[0];
    let rms = |deskew: bool| {
        let mut cfg = SlamConfig::default();
        cfg.motion.deskew = deskew;
        let mut slam = Slam::new(cfg).unwrap();
        let (mut se_t, mut se_r) = (0.0, 0.0);
        for (k, scan) in scans.iter().enumerate() {
            let odom = truth[k].relative_to(&start);
            let est = slam.process(scan, Some(&odom)).unwrap().world_from_robot;
            let e = est.relative_to(&odom);
            se_t += e.translation_norm().powi(2);
            se_r += e.theta.powi(2);
        }
        let n = scans.len() as f64;
        ((se_t / n).sqrt(), (se_r / n).sqrt().to_degrees())
    };
    let (raw_t, raw_r) = rms(false);
    let (fix_t, fix_r) = rms(true);
    println!("RMS error, distorted {raw_t:.4} m {raw_r:.3}°, de-skewed {fix_t:.4} m {fix_r:.3}°");
    assert!(raw_r > 0.3, "the sweep must distort for this test to mean anything: {raw_r}°");
    // The de-skew uses the motion since the last scan for the sweep that follows it, so it is
    // wrong for the scan after each change of leg; the heading gains most.
    assert!(fix_r < 0.5 * raw_r && fix_t < 0.8 * raw_t, "de-skewing must cut the errors");
}
