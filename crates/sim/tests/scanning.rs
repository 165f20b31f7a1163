//! End-to-end behaviour of the simulator: motion distortion that matches the beam timing,
//! determinism, and clear errors on bad settings.

use slamcorr_geom::Pose2;
use slamcorr_sim::rng::Rng;
use slamcorr_sim::scanner::Scanner;
use slamcorr_sim::vehicle::{Drive, State};
use slamcorr_sim::world::{Band, Material, WorldBuilder};
use slamcorr_sim::{simulate, Error, SensorConfig, SensorPreset, TrackSpec, World, WorldKind};

/// A vehicle driving along +x at `v_mps` from x = 0, level, for 1 s.
fn straight_drive(v_mps: f64) -> Drive {
    let dt_s = 0.001;
    let states = (0..=1000)
        .map(|i| {
            let t_s = i as f64 * dt_s;
            State { t_s, pose: Pose2::new(v_mps * t_s, 0.0, 0.0), v_mps, s_m: v_mps * t_s, ..State::default() }
        })
        .collect();
    Drive { dt_s, states }
}

/// A noiseless preset: the geometry alone shows in the ranges.
fn ideal(preset: SensorPreset) -> SensorConfig {
    let cfg = SensorConfig {
        range_sigma_m: 0.0,
        range_resolution_m: 0.0,
        dropout: 0.0,
        far_dropout: 0.0,
        mixed_pixel: 0.0,
        angle_tick_rad: 0.0,
        ..SensorConfig::preset(preset)
    };
    SensorConfig::new(cfg).unwrap()
}

/// A wall across the road at x = 20 m.
fn wall_ahead() -> World {
    let mut b = WorldBuilder::default();
    b.add_segment([20.0, -30.0], [20.0, 30.0], Band::Tall, Material::Facade);
    World::hand_built(WorldKind::City, b.segments, Vec::new(), vec![[0.0, 0.0], [100.0, 0.0]])
}

/// Apparent x of the wall (robot frame at the scan stamp) for each beam within ±40° ahead,
/// with the beam's time offset.
fn wall_profile(v_mps: f64) -> Vec<(f64, f64, f64)> {
    let world = wall_ahead();
    let drive = straight_drive(v_mps);
    let mut scanner = Scanner::new(ideal(SensorPreset::Hdl64Cut), Rng::new(1));
    let scan = scanner.scan(&world, &drive, 0.2);
    let offsets = scan.time_offsets_s.clone().unwrap();
    (0..scan.beam_count())
        .filter(|&i| scan.angle_rad(i).abs() < 40f64.to_radians() && scan.is_hit(i))
        .map(|i| {
            let a = scan.angle_rad(i);
            let r = scan.ranges_m[i] as f64;
            let x = scan.robot_from_sensor.x + r * a.cos();
            (a, x, offsets[i] as f64)
        })
        .collect()
}

#[test]
fn a_sensor_moving_towards_a_wall_sees_the_skew_its_speed_and_beam_timing_predict() {
    // Standing still the wall is straight: robot at x = 0, wall at 20 m.
    let still = wall_profile(0.0);
    assert!(still.len() > 800, "{} beams on the wall", still.len());
    for &(a, x, _) in &still {
        assert!((x - 20.0).abs() < 2e-4, "bearing {a}: {x}");
    }
    // At 10 m/s the car is at x = v·0.2 s = 2 m at the stamp, and each beam sees the wall from
    // where the car is at its own time: x_apparent = 20 − v (0.2 + offset), offsets as stored.
    let v = 10.0;
    let moving = wall_profile(v);
    for &(a, x, dt) in &moving {
        let want = 20.0 - v * (0.2 + dt);
        assert!((x - want).abs() < 2e-4, "bearing {a}: {x} vs {want}");
    }
    // The clockwise sweep reaches +40° before −40°: 80° of a 0.1 s turn = 22.2 ms, i.e. the
    // wall looks 22 cm nearer on the right than on the left, the skew a static SLAM must absorb.
    let left = moving.iter().find(|m| m.0 > 39.9f64.to_radians()).unwrap();
    let right = moving.iter().find(|m| m.0 < -39.9f64.to_radians()).unwrap();
    let want_skew = v * 0.1 * (left.0 - right.0) / std::f64::consts::TAU;
    assert!((right.2 - left.2 - (left.0 - right.0) / std::f64::consts::TAU * 0.1).abs() < 1e-6, "beam timing");
    assert!(((left.1 - right.1) - want_skew).abs() < 1e-3, "skew {} vs {want_skew}", left.1 - right.1);
    assert!(want_skew > 0.2);
}

#[test]
fn merged_ibeo_scan_sees_the_wall_at_the_right_range() {
    let world = wall_ahead();
    let drive = straight_drive(0.0);
    let mut scanner = Scanner::new(ideal(SensorPreset::IbeoLuxX5), Rng::new(1));
    let scan = scanner.scan(&world, &drive, 0.2);
    assert_eq!(scan.beam_count(), 1440);
    // Straight ahead of the merged frame (x = 1.4 m on the car): the wall is 18.6 m away.
    let i = scan.beam_count() / 2;
    assert!(scan.angle_rad(i).abs() < 1e-9);
    assert!((scan.ranges_m[i] as f64 - 18.6).abs() < 1e-3, "{}", scan.ranges_m[i]);
    // Behind: nothing within 80 m → max-range readings.
    assert_eq!(scan.ranges_m[0], 80.0);
}

/// Apparent points (robot frame) of the merged scan's hits within `max_deg` of straight ahead.
fn merged_points_ahead(cfg: SensorConfig, world: &World, max_deg: f64) -> Vec<[f64; 2]> {
    let mut scanner = Scanner::new(cfg, Rng::new(1));
    let scan = scanner.scan(world, &straight_drive(0.0), 0.2);
    (0..scan.beam_count())
        .filter(|&i| scan.angle_rad(i).abs() < max_deg.to_radians() && scan.is_hit(i))
        .map(|i| {
            let (a, r) = (scan.angle_rad(i), scan.ranges_m[i] as f64);
            scan.robot_from_sensor.transform_point([r * a.cos(), r * a.sin()])
        })
        .collect()
}

/// Least-squares slope dx/dy of points.
fn slope_x_over_y(points: &[[f64; 2]]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = (points.iter().map(|p| p[0]).sum::<f64>() / n, points.iter().map(|p| p[1]).sum::<f64>() / n);
    let sxy: f64 = points.iter().map(|p| (p[0] - mx) * (p[1] - my)).sum();
    let syy: f64 = points.iter().map(|p| (p[1] - my) * (p[1] - my)).sum();
    sxy / syy
}

#[test]
fn a_lux_with_a_mounting_yaw_error_sees_the_wall_turned_about_itself() {
    let world = wall_ahead();
    // Merged into 0.25° bins, each return keeps its range but takes its bin's bearing: within
    // 0.125°, i.e. a few millimetres off the wall here.
    // Within ±5° of the merged frame only the front unit sees the wall (the side units' fields
    // start 5° off their own axes at ±60°).
    let exact = merged_points_ahead(ideal(SensorPreset::IbeoLuxX5), &world, 5.0);
    assert!(exact.len() > 35, "{} bins on the wall", exact.len());
    for p in &exact {
        assert!((p[0] - 20.0).abs() < 0.01, "{p:?}");
    }
    assert!(slope_x_over_y(&exact).abs() < 1e-3, "{}", slope_x_over_y(&exact));
    // The front unit (at x = 3.75 m) really looks 0.5° further left than its calibration says.
    // Every beam flies 0.5° left of the bearing it is merged at, so the wall is drawn turned by
    // −0.5° about the unit: a point of the wall q = (20, y_q) shows at c + R(−e)(q − c), on a
    // line of slope dx/dy = tan e through x = 3.75 + 16.25 / cos e.
    let e = 0.5f64.to_radians();
    let mut cfg = ideal(SensorPreset::IbeoLuxX5);
    cfg.heads[0].calibration_error = Pose2::new(0.0, 0.0, e);
    let turned = merged_points_ahead(cfg, &world, 5.0);
    assert!(turned.len() > 35);
    let (cx, d) = (3.75, 20.0 - 3.75);
    for p in &turned {
        let y_q = (p[1] + d * e.sin()) / e.cos();
        let want_x = cx + d * e.cos() + y_q * e.sin();
        assert!((p[0] - want_x).abs() < 0.01, "{p:?} vs x {want_x}");
    }
    let slope = slope_x_over_y(&turned);
    assert!((slope - e.tan()).abs() < 1e-3, "slope {slope} vs {}", e.tan());
    // At the unit's ±55° edges the wall is (16.25 m · tan 55°) · sin 0.5° ≈ ±20 cm off its true
    // place: a skew that the merge cannot see, different for each unit.
}

#[test]
fn a_hedge_returns_from_inside_its_foliage() {
    // A hedge across the road at x = 10 m, seen by a noiseless roof sensor.
    let mut b = WorldBuilder::default();
    b.add_segment([10.0, -30.0], [10.0, 30.0], Band::Tall, Material::Vegetation);
    let world = World::hand_built(WorldKind::Road, b.segments, Vec::new(), vec![[0.0, 0.0], [100.0, 0.0]]);
    let mut scanner = Scanner::new(ideal(SensorPreset::Hdl64Cut), Rng::new(4));
    let scan = scanner.scan(&world, &straight_drive(0.0), 0.2);
    let depth: Vec<f64> = (0..scan.beam_count())
        .filter(|&i| scan.angle_rad(i).abs() < 40f64.to_radians() && scan.is_hit(i))
        .map(|i| scan.robot_from_sensor.x + scan.ranges_m[i] as f64 * scan.angle_rad(i).cos() - 10.0)
        .collect();
    assert!(depth.len() > 700, "{} returns", depth.len());
    // Never in front of the outline; behind it by the free path of the foliage, on average.
    assert!(depth.iter().all(|&d| d > -1e-3), "a return in front of the hedge");
    let mean = depth.iter().sum::<f64>() / depth.len() as f64;
    // Exponential free path along each beam, seen along x: times the mean of cos a over ±40°.
    let want = slamcorr_sim::scanner::VEGETATION_FREE_PATH_M * 40f64.to_radians().sin() / 40f64.to_radians();
    assert!((mean - want).abs() < 0.03, "mean depth {mean} vs {want}");
    let spread = depth.iter().map(|d| (d - mean) * (d - mean)).sum::<f64>() / depth.len() as f64;
    assert!(spread.sqrt() > 0.15, "a porous surface, not a noisy line: σ {}", spread.sqrt());
}

#[test]
fn the_same_spec_gives_the_same_track_and_another_seed_another() {
    let spec = TrackSpec::new("t", WorldKind::Residential, SensorPreset::Hdl64Cut, 30.0, 11, None).unwrap();
    let a = simulate(&spec).unwrap();
    let b = simulate(&spec).unwrap();
    assert!(a.scans.len() > 20);
    for (x, y) in a.scans.iter().zip(&b.scans) {
        let bits = |s: &slamcorr_geom::Scan| s.ranges_m.iter().map(|r| r.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(x), bits(y));
        assert_eq!(x.time_offsets_s, y.time_offsets_s);
    }
    assert_eq!(a.groundtruth, b.groundtruth);
    assert_eq!(a.odometry, b.odometry);
    let c = simulate(&TrackSpec { seed: 12, ..spec }).unwrap();
    assert_ne!(a.groundtruth, c.groundtruth);
}

#[test]
fn odometry_drifts_but_stays_close_over_a_short_drive() {
    let spec = TrackSpec::new("t", WorldKind::City, SensorPreset::Hdl64Cut, 200.0, 5, None).unwrap();
    let t = simulate(&spec).unwrap();
    let (gt, odo) = (t.groundtruth.poses(), &t.odometry);
    assert_eq!(odo.len(), gt.len());
    let last = gt.len() - 1;
    // Compare the odometry's relative motion with the truth's over the whole drive.
    let truth = gt[last].relative_to(&gt[0]);
    let est = odo[last].odom_from_robot.relative_to(&odo[0].odom_from_robot);
    let err = (truth.x - est.x).hypot(truth.y - est.y);
    assert!(err > 1e-4, "odometry must not be perfect");
    assert!(err < 0.05 * 200.0, "{err} m after 200 m");
}

#[test]
fn bad_settings_are_clear_errors() {
    let e = "town".parse::<WorldKind>().unwrap_err();
    assert_eq!(e.to_string(), "unknown world `town` (expected one of: city, residential, road, circuit)");
    let e = TrackSpec::new("t", WorldKind::City, SensorPreset::Hdl64Cut, -5.0, 1, None).unwrap_err();
    assert!(matches!(e, Error::Invalid { field: "length_m", .. }));
    assert_eq!(e.to_string(), "length_m = -5 is invalid: must be at least 10");
    let e = TrackSpec::new("t", WorldKind::City, SensorPreset::Hdl64Cut, f64::NAN, 1, None).unwrap_err();
    assert!(e.to_string().contains("not a finite number"));
    assert!(World::generate(WorldKind::Road, 1, 1e9).is_err());
}

#[test]
fn coherent_casting_gives_the_same_hits_as_independent_casts() {
    use slamcorr_sim::raycast::{Beam, CastCache};
    let world = World::generate(WorldKind::City, 3, 300.0).unwrap();
    let (p, q) = (world.plan.route_m[0], world.plan.route_m[1]);
    let o = [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])];
    let mut cache = CastCache::default();
    let mut hits = 0;
    for i in 0..4000 {
        let a = i as f64 * std::f64::consts::TAU / 4000.0;
        for tan_elevation in [0.0, -0.02] {
            let beam = Beam { origin: o, dir: [a.cos(), a.sin()], height_m: 1.0, tan_elevation, max_distance_m: 80.0 };
            let (x, y) = (world.geometry.cast(&beam), world.geometry.cast_coherent(&beam, &mut cache));
            assert_eq!(x.is_some(), y.is_some(), "beam {i}");
            if let (Some(x), Some(y)) = (x, y) {
                assert!((x.distance_m - y.distance_m).abs() < 1e-5, "beam {i}: {} vs {}", x.distance_m, y.distance_m);
                hits += 1;
            }
        }
    }
    assert!(hits > 4000, "{hits}");
}
