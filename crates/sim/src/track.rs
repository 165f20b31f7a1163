//! One simulated track (docs/design.md §5, §8): world → route → drive → scans, ground truth and
//! odometry, in memory. `slamcorr_io` writes it as a track directory.
//!
//! The frame stamps are `t_k = k / rate` (the start of each sweep); the ground truth is the
//! rear-axle pose at each stamp; each scan's beams carry their own time offsets. When the spec
//! fixes a duration (the paper protocol fixes each track's length and frame count), the cruise
//! speed is chosen by bisection so that the drive takes that long.

use slamcorr_geom::{Odometry, Scan, Trajectory};

use crate::error::{check_range, Result};
use crate::odometry::{odometry, OdometryConfig};
use crate::rng::Rng;
use crate::route::{speed_profile, DriverLimits, Route, DS_M};
use crate::scanner::Scanner;
use crate::sensor::{SensorConfig, SensorPreset};
use crate::vehicle::{drive, estimated_duration_s, Drive, Stop, VehicleConfig};
use crate::world::{World, WorldKind};

/// What to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackSpec {
    pub name: String,
    pub world: WorldKind,
    pub sensor: SensorPreset,
    pub length_m: f64,
    pub seed: u64,
    /// Drive duration to aim for (cruise speed chosen to match), seconds; `None`: the world's
    /// usual cruise speed.
    pub duration_s: Option<f64>,
}

impl TrackSpec {
    /// A validated spec: `length_m` in [10 m, 100 km], `seed` at most `i64::MAX`, `duration_s`
    /// in [1 s, 10⁶ s].
    pub fn new(
        name: &str,
        world: WorldKind,
        sensor: SensorPreset,
        length_m: f64,
        seed: u64,
        duration_s: Option<f64>,
    ) -> Result<TrackSpec> {
        check_range("length_m", length_m, 10.0, 100_000.0)?;
        if seed > i64::MAX as u64 {
            // track.toml stores the seed, and TOML integers are signed 64-bit.
            return Err(crate::Error::Invalid {
                field: "seed",
                value: seed as f64,
                why: format!("must be at most {}", i64::MAX),
            });
        }
        if let Some(d) = duration_s {
            check_range("duration_s", d, 1.0, 1.0e6)?;
        }
        Ok(TrackSpec { name: name.to_string(), world, sensor, length_m, seed, duration_s })
    }
}

/// What describes a track besides its data (written to `track.toml`).
#[derive(Clone, Debug, PartialEq)]
pub struct TrackMeta {
    pub name: String,
    pub world: WorldKind,
    pub sensor: SensorPreset,
    pub seed: u64,
    pub rate_hz: f64,
    pub frames: usize,
    pub beams: usize,
    /// Length of the ground-truth path, metres.
    pub length_m: f64,
    pub duration_s: f64,
    pub cruise_mps: f64,
    pub stops: usize,
    pub movers: usize,
    pub segments: usize,
}

/// A simulated track in memory.
#[derive(Clone, Debug)]
pub struct Track {
    pub meta: TrackMeta,
    pub scans: Vec<Scan>,
    pub groundtruth: Trajectory,
    pub odometry: Vec<Odometry>,
}

/// A track being simulated: everything but the scans is ready after [`Simulation::new`]
/// (cheap), so frame counts and lengths are known before the ray casting.
pub struct Simulation {
    pub world: World,
    pub route: Route,
    pub drive: Drive,
    pub stamps_s: Vec<f64>,
    pub meta: TrackMeta,
    scanner: Scanner,
    odometry: Vec<Odometry>,
}

impl Simulation {
    pub fn new(spec: &TrackSpec) -> Result<Simulation> {
        let spec = TrackSpec::new(&spec.name, spec.world, spec.sensor, spec.length_m, spec.seed, spec.duration_s)?;
        let rng = Rng::new(spec.seed);
        let sensor =
            SensorConfig::new(SensorConfig::preset(spec.sensor))?.with_calibration_errors(&mut rng.fork("calibration"));
        let world = World::generate(spec.world, spec.seed, spec.length_m)?;
        let route =
            Route::new(&world.plan.route_m, world.plan.corner_radius_m).with_wander(0.2, &mut rng.fork("wander"));
        let limits = DriverLimits::default();
        let vcfg = VehicleConfig::default();
        let mut stop_rng = rng.fork("stops");
        let mut stops = Vec::new();
        for &s in &world.plan.intersections_m {
            let stop = stop_rng.chance(world.plan.stop_probability);
            let dwell_s = stop_rng.range(vcfg.dwell_s.0, vcfg.dwell_s.1);
            if stop && s > 20.0 && s < spec.length_m {
                stops.push(Stop { s_m: s, dwell_s });
            }
        }
        let stop_index =
            |stops: &[Stop]| -> Vec<usize> { stops.iter().map(|s| (s.s_m / DS_M).round() as usize).collect() };
        let profile_for = |cruise: f64, stops: &[Stop]| {
            speed_profile(&route, cruise, &stop_index(stops), &limits, &mut rng.fork("profile"))
        };
        let duration_at = |cruise: f64, stops: &[Stop]| {
            estimated_duration_s(&profile_for(cruise, stops), stops, spec.length_m, vcfg.creep_mps)
        };
        let mut cruise = world.plan.cruise_mps;
        if let Some(target) = spec.duration_s {
            // The fastest a driver would go here is twice the usual cruise speed; if even that
            // is too slow for the target, the drive meets fewer red lights (last ones first).
            let cap = 2.0 * world.plan.cruise_mps;
            while !stops.is_empty() && duration_at(cap, &stops) > target {
                stops.pop();
            }
            let (mut lo, mut hi) = (1.5f64, cap);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                if duration_at(mid, &stops) > target {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            cruise = 0.5 * (lo + hi);
        }
        let profile = profile_for(cruise, &stops);
        let drive = drive(&route, &profile, &stops, spec.length_m, &vcfg, &mut rng.fork("vehicle"));
        let period = 1.0 / sensor.rate_hz;
        let frames = ((drive.duration_s() - period) * sensor.rate_hz).floor().max(0.0) as usize + 1;
        let stamps_s: Vec<f64> = (0..frames).map(|k| k as f64 / sensor.rate_hz).collect();
        let odometry = odometry(&drive, &stamps_s, &OdometryConfig::default(), &mut rng.fork("odometry"));
        let gt = groundtruth(&drive, &stamps_s);
        let meta = TrackMeta {
            name: spec.name.clone(),
            world: spec.world,
            sensor: spec.sensor,
            seed: spec.seed,
            rate_hz: sensor.rate_hz,
            frames,
            beams: sensor.output_beams(),
            length_m: gt.path_lengths_m().last().copied().unwrap_or(0.0),
            duration_s: frames as f64 / sensor.rate_hz,
            cruise_mps: cruise,
            stops: stops.len(),
            movers: world.plan.movers.len(),
            segments: world.segments.len(),
        };
        let scanner = Scanner::new(sensor, rng.fork("sensor"));
        Ok(Simulation { world, route, drive, stamps_s, meta, scanner, odometry })
    }

    pub fn frames(&self) -> usize {
        self.stamps_s.len()
    }

    /// The odometry at the frame stamps.
    pub fn odometry(&self) -> &[Odometry] {
        &self.odometry
    }

    /// The ground truth at the frame stamps.
    pub fn groundtruth(&self) -> Trajectory {
        groundtruth(&self.drive, &self.stamps_s)
    }

    /// Scan of frame `k` (frames must be taken in order for the noise stream to be the same
    /// as in [`Simulation::run`]).
    pub fn scan(&mut self, k: usize) -> Scan {
        self.scanner.scan(&self.world, &self.drive, self.stamps_s[k])
    }

    /// Simulates every scan; `progress(done)` after each.
    pub fn run(mut self, progress: &mut dyn FnMut(usize)) -> (Track, World) {
        let mut scans = Vec::with_capacity(self.frames());
        for k in 0..self.frames() {
            scans.push(self.scan(k));
            progress(k + 1);
        }
        let groundtruth = self.groundtruth();
        (Track { meta: self.meta, scans, groundtruth, odometry: self.odometry }, self.world)
    }
}

fn groundtruth(drive: &Drive, stamps_s: &[f64]) -> Trajectory {
    let mut gt = Trajectory::with_capacity(stamps_s.len());
    for &t in stamps_s {
        gt.push(t, drive.at(t).pose);
    }
    gt
}

/// Simulates a whole track.
pub fn simulate(spec: &TrackSpec) -> Result<Track> {
    Ok(Simulation::new(spec)?.run(&mut |_| {}).0)
}
