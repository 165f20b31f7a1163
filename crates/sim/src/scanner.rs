//! Scanning (docs/design.md §5): every beam is cast from where the sensor really is at that beam's own
//! time (motion distortion; the head's calibrated mounting ⊕ its residual mounting error), at
//! its reported bearing give or take half an encoder tick, in the scan plane tilted by the car's
//! pitch and roll (elevation of a beam at robot bearing α: `e = e₀ − pitch·cos α + roll·sin α`),
//! against the static world, the ground and the moving objects; then the measurement effects:
//! mixed pixels at depth edges, drop-outs (more at long range, on glass, at grazing incidence),
//! returns from inside foliage, range noise and quantisation. The merge places each return
//! with the calibrated mounting and the reported bearing: what it cannot know stays in the data.
//!
//! No-echo beams (nothing within range, or a drop-out) read `range_max_m`, as real drivers
//! report them; a return closer than `range_min_m` and a merged bin that no beam fell into are
//! NaN (no reading at all).

use slamcorr_geom::{Pose2, Scan};

use crate::movers::{self, ActiveMover};
use crate::raycast::{Beam, CastCache};
use crate::rng::Rng;
use crate::sensor::{Head, Layout, SensorConfig};
use crate::vehicle::Drive;
use crate::world::{Material, World};

/// Mean free path of a beam inside foliage (hedges, bushes), metres: dense garden hedges and
/// hedgerows stop most pulses within a few decimetres.
pub const VEGETATION_FREE_PATH_M: f64 = 0.25;

/// Produces the scans of one sensor; owns its noise stream and reusable buffers.
pub struct Scanner {
    cfg: SensorConfig,
    rng: Rng,
    active: Vec<ActiveMover>,
    /// Per head beam, in time order: true slant range (NaN: no echo) and material.
    range: Vec<f64>,
    material: Vec<Material>,
    cos_incidence: Vec<f64>,
}

impl Scanner {
    pub fn new(cfg: SensorConfig, rng: Rng) -> Scanner {
        Scanner { cfg, rng, active: Vec::new(), range: Vec::new(), material: Vec::new(), cos_incidence: Vec::new() }
    }

    pub fn config(&self) -> &SensorConfig {
        &self.cfg
    }

    /// The scan whose sweep starts at `t0_s`.
    pub fn scan(&mut self, world: &World, drive: &Drive, t0_s: f64) -> Scan {
        let period = 1.0 / self.cfg.rate_hz;
        let st0 = drive.at(t0_s);
        movers::activate(
            &world.plan.movers,
            [st0.pose.x, st0.pose.y],
            t0_s,
            t0_s + period,
            self.cfg.range_max_m + 5.0,
            &mut self.active,
        );
        let n_out = self.cfg.output_beams();
        let mut ranges = vec![f32::NAN; n_out];
        let mut offsets = vec![0f32; n_out];
        // Taken out for the sweep (it borrows `self` mutably) and put back below: no copy.
        let layout = std::mem::replace(&mut self.cfg.layout, Layout::Native { angle_min_rad: 0.0, increment_rad: 0.0 });
        let heads = std::mem::take(&mut self.cfg.heads);
        for head in &heads {
            self.sweep(world, drive, head, t0_s);
            self.apply_effects();
            for j in 0..head.beams() {
                let r = self.range[j];
                let dt = head.offsets_s[j] as f32;
                // The bearing the encoder reports; the merge places the return with the
                // calibrated mounting (the residual error is invisible to it).
                let beta = head.bearings_rad[j];
                match &layout {
                    Layout::Native { angle_min_rad, increment_rad } => {
                        let k = ((beta - angle_min_rad) / increment_rad).round() as i64;
                        let k = k.rem_euclid(n_out as i64) as usize;
                        ranges[k] = self.reading(r);
                        offsets[k] = dt;
                    }
                    Layout::Merged { robot_from_sensor, angle_min_rad, increment_rad, count } => {
                        let echo = r.is_finite();
                        let reach = if echo { r } else { self.cfg.range_max_m };
                        if reach < self.cfg.range_min_m {
                            continue;
                        }
                        let p_head = [reach * beta.cos(), reach * beta.sin()];
                        let p_robot = head.robot_from_head.transform_point(p_head);
                        let p = Pose2::new(p_robot[0], p_robot[1], 0.0).relative_to(robot_from_sensor);
                        let (rr, bearing) = (p.x.hypot(p.y), p.y.atan2(p.x));
                        let k = (((bearing - angle_min_rad) / increment_rad).round() as i64).rem_euclid(*count as i64)
                            as usize;
                        let value = if echo { rr as f32 } else { self.cfg.range_max_m as f32 };
                        let old = ranges[k];
                        let old_is_echo = old.is_finite() && old < self.cfg.range_max_m as f32;
                        if old.is_nan() || (echo && (!old_is_echo || value < old)) {
                            ranges[k] = value;
                            offsets[k] = dt;
                        }
                    }
                }
            }
        }
        let (angle_min_rad, angle_increment_rad, robot_from_sensor) = match &layout {
            Layout::Native { angle_min_rad, increment_rad } => {
                (*angle_min_rad, *increment_rad, heads[0].robot_from_head)
            }
            Layout::Merged { robot_from_sensor, angle_min_rad, increment_rad, .. } => {
                (*angle_min_rad, *increment_rad, *robot_from_sensor)
            }
        };
        self.cfg.heads = heads;
        self.cfg.layout = layout;
        Scan {
            stamp_s: t0_s,
            angle_min_rad,
            angle_increment_rad,
            range_min_m: self.cfg.range_min_m as f32,
            range_max_m: self.cfg.range_max_m as f32,
            ranges_m: ranges,
            time_offsets_s: Some(offsets),
            robot_from_sensor,
        }
    }

    /// A measured range as stored: NaN below the minimum, `range_max_m` for no echo.
    fn reading(&self, r: f64) -> f32 {
        if !r.is_finite() {
            self.cfg.range_max_m as f32
        } else if r < self.cfg.range_min_m {
            f32::NAN
        } else {
            r.min(self.cfg.range_max_m) as f32
        }
    }

    /// Casts every beam of `head` at its own time from where the head really is (its
    /// calibrated mounting ⊕ the residual error); fills the true slant ranges.
    fn sweep(&mut self, world: &World, drive: &Drive, head: &Head, t0_s: f64) {
        self.range.clear();
        self.material.clear();
        self.cos_incidence.clear();
        let max_d = self.cfg.range_max_m;
        let mut cache = CastCache::default();
        let robot_from_head = head.robot_from_head_true();
        let tick = self.cfg.angle_tick_rad;
        for j in 0..head.beams() {
            let t = t0_s + head.offsets_s[j];
            let st = drive.at(t);
            let sensor = st.pose.compose(&robot_from_head);
            // The beam leaves within half an encoder tick of the bearing it is reported at.
            let beta = head.bearings_rad[j] + tick * (self.rng.uniform() - 0.5);
            let alpha = robot_from_head.theta + beta;
            let (sa, ca) = alpha.sin_cos();
            let elevation = head.elevation_rad - st.pitch_rad * ca + st.roll_rad * sa;
            let (s, c) = (sensor.theta + beta).sin_cos();
            let beam = Beam {
                origin: [sensor.x, sensor.y],
                dir: [c, s],
                height_m: head.height_m,
                tan_elevation: elevation.tan(),
                max_distance_m: max_d,
            };
            let mut hit = world.geometry.cast_coherent(&beam, &mut cache);
            let limit = hit.map_or(max_d, |h| h.distance_m);
            if let Some(m) = movers::cast(&self.active, &beam, t, limit) {
                hit = Some(m);
            }
            match hit {
                Some(h) => {
                    self.range.push(h.distance_m / elevation.cos());
                    self.material.push(h.material);
                    self.cos_incidence.push(h.cos_incidence);
                }
                None => {
                    self.range.push(f64::NAN);
                    self.material.push(Material::Facade);
                    self.cos_incidence.push(1.0);
                }
            }
        }
    }

    /// Mixed pixels, drop-outs, noise and quantisation, in place on `self.range`.
    fn apply_effects(&mut self) {
        let cfg = &self.cfg;
        let n = self.range.len();
        // Mixed pixels: a beam at a depth edge sees both surfaces and returns a range between.
        for j in 0..n.saturating_sub(1) {
            let (a, b) = (self.range[j], self.range[j + 1]);
            if a.is_finite() && b.is_finite() && (a - b).abs() > 0.3 && self.rng.chance(cfg.mixed_pixel) {
                let (near, far_idx) = if a < b { (a, j + 1) } else { (b, j) };
                let far = self.range[far_idx];
                self.range[far_idx] = near + self.rng.range(0.1, 0.9) * (far - near);
            }
        }
        for j in 0..n {
            let r = self.range[j];
            if !r.is_finite() {
                continue;
            }
            let frac = (r / cfg.range_max_m).min(1.0);
            let (extra_drop, noise_scale) = match self.material[j] {
                Material::Glass => (0.6, 1.0),
                Material::Vegetation => (0.05, 1.5),
                Material::Ground => (0.2, 2.0),
                _ => (0.0, 1.0),
            };
            let ci = self.cos_incidence[j];
            let grazing = if ci < 0.15 { 0.7 * (1.0 - ci / 0.15) } else { 0.0 };
            let p_drop = cfg.dropout + cfg.far_dropout * frac * frac + extra_drop + grazing;
            if self.rng.chance(p_drop) {
                self.range[j] = f64::NAN;
                continue;
            }
            let mut m = r + cfg.range_sigma_m * noise_scale * (1.0 + frac) * self.rng.normal();
            if self.material[j] == Material::Vegetation {
                // Foliage is porous: the pulse goes into the hedge until it meets a leaf. With
                // leaves scattered at random the free path is exponential (Beer–Lambert gap
                // probability, as in canopy lidar), so each beam returns from its own depth
                // behind the hedge's outline and no two scans see the same surface.
                m += -VEGETATION_FREE_PATH_M * (1.0 - self.rng.uniform()).ln();
            }
            if cfg.range_resolution_m > 0.0 {
                m = (m / cfg.range_resolution_m).round() * cfg.range_resolution_m;
            }
            self.range[j] = m.max(0.0);
        }
    }
}
