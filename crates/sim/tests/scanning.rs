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
    let cfg = SensorConfig { range_sigma_m: 0.0, range_resolution_m: 0.0, dropout: 0.0, far_dropout: 0.0, mixed_pixel: 0.0, ..SensorConfig::preset(preset) };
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
    let (p, q) = (world.route_m[0], world.route_m[1]);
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
