//! The incremental maximum-likelihood SLAM loop (docs/design.md §4; PML-SLAM, Alsayed et al. 2015):
//! predict (motion model), optional coarse search, score the fine candidate set, keep the arg-max
//! (paper §IV-C: "the simple choice of the candidate that has the maximum score"), expose the
//! distribution, update the map at the estimate once it has moved `grid.update_min_travel_m` or
//! turned `grid.update_min_turn_deg` since the last update (motion filter). No loop closure.

use slamcorr_geom::{Pose2, Scan};

use crate::config::SlamConfig;
use crate::error::{ConfigError, Error, Result};
use crate::grid::{Grid, MapExport, Ray};
use crate::matcher::{distribution, score, Backend, Centre};
use crate::motion::MotionState;
use crate::tiles::TileStore;
use slamcorr_geom::CandidateLayout;

/// How much better (in log-likelihood units of the reported distribution, `(s − s')/(τ n)`) the
/// best coarse candidate around the motion model's second hypothesis must score to replace the
/// first. Measured on the four Freiburg logs at every scan and every 3rd and 4th (relation
/// errors, `BENCHMARKS.md`): 0 lets a corridor's look-alike win (intel at full rate 0.275 m, fr079
/// every 4th 1.51 m), 10 keeps wrong odometry too often (fr079 every 3rd 0.293 m); 3 is the best
/// of the three.
const ALTERNATIVE_MARGIN_NATS: f64 = 3.0;

/// What the SLAM says about one scan.
#[derive(Debug)]
pub struct Frame<'a> {
    pub stamp_s: f64,
    /// The estimate: the best fine candidate.
    pub world_from_robot: Pose2,
    /// The motion model's prediction.
    pub predicted: Pose2,
    /// Centre of the fine set (the prediction, or the coarse stage's best).
    pub centre: Pose2,
    /// Index of the estimate in the candidate order.
    pub best_index: usize,
    /// Mean per-beam log-likelihood of the estimate (0 = every beam on a confirmed obstacle).
    pub best_score: f32,
    pub beams_scored: usize,
    /// The distribution over the fine candidates, summing to 1, candidate order.
    pub likelihoods: &'a [f32],
}

pub struct Slam {
    cfg: SlamConfig,
    grid: Grid,
    fine: CandidateLayout,
    cells_per_step: i32,
    coarse: Option<CandidateLayout>,
    /// The coarse step in cells, when it is a whole number of them (fast kernel).
    coarse_cells_per_step: Option<i32>,
    motion: MotionState,
    pool: Option<rayon::ThreadPool>,
    points: Vec<[f32; 2]>,
    coarse_points: Vec<[f32; 2]>,
    /// Map-update beams: endpoint (robot frame), hit, where the clearing starts (`Ray`).
    beams: Vec<([f64; 2], bool, f64)>,
    rays: Vec<Ray>,
    /// `sin_cos` of every beam's bearing, for the scan geometry `trig_key` (angle_min,
    /// increment, beam count): computed again only when the geometry changes.
    trig: Vec<(f64, f64)>,
    trig_key: (u64, u64, usize),
    /// Scratch of `argmax_with_prior`.
    prior_terms: Vec<f64>,
    scores: Vec<f32>,
    likelihoods: Vec<f32>,
    coarse_scores: Vec<f32>,
    frames: u64,
    /// Estimate of the last scan integrated into the map (motion filter).
    last_integrated: Option<Pose2>,
}

impl Slam {
    /// A single-threaded SLAM with the in-memory compressed tile store.
    pub fn new(cfg: SlamConfig) -> std::result::Result<Slam, ConfigError> {
        Slam::with_threads(cfg, 1)
    }

    /// Scores the headings on `threads` threads (1 = the calling thread); results are identical
    /// for any count.
    pub fn with_threads(cfg: SlamConfig, threads: usize) -> std::result::Result<Slam, ConfigError> {
        cfg.validate()?;
        let grid = Grid::new(&cfg.grid, &cfg.field);
        Slam::build(cfg, threads, grid)
    }

    /// Like [`Slam::with_threads`] with the evicted tiles going to `store` (e.g. files).
    pub fn with_store(
        cfg: SlamConfig,
        threads: usize,
        store: Box<dyn TileStore>,
    ) -> std::result::Result<Slam, ConfigError> {
        cfg.validate()?;
        let grid = Grid::with_store(&cfg.grid, &cfg.field, store);
        Slam::build(cfg, threads, grid)
    }

    fn build(cfg: SlamConfig, threads: usize, grid: Grid) -> std::result::Result<Slam, ConfigError> {
        if threads == 0 {
            return Err(ConfigError::new("threads", "must be at least 1, got 0"));
        }
        let pool = if threads > 1 {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build();
            Some(pool.map_err(|e| ConfigError::new("threads", e.to_string()))?)
        } else {
            None
        };
        let fine = crate::candidates::layout(&cfg.candidates);
        let cells_per_step = (cfg.candidates.position_step_m / cfg.grid.cell_size_m).round() as i32;
        let k = &cfg.coarse;
        let coarse = k.enabled.then(|| {
            crate::candidates::lattice(
                crate::config::PositionLayout::Square,
                k.radius as i32,
                k.position_step_m,
                k.heading_count as usize,
                k.heading_step_deg.to_radians(),
            )
        });
        let coarse_cells = k.position_step_m / cfg.grid.cell_size_m;
        let coarse_cells_per_step = ((coarse_cells - coarse_cells.round()).abs() < 1e-9 && coarse_cells.round() >= 1.0)
            .then_some(coarse_cells.round() as i32);
        let n = fine.len();
        let nc = coarse.as_ref().map_or(0, |c| c.len());
        Ok(Slam {
            cfg,
            grid,
            fine,
            cells_per_step,
            coarse,
            coarse_cells_per_step,
            motion: MotionState::default(),
            pool,
            points: Vec::new(),
            coarse_points: Vec::new(),
            beams: Vec::new(),
            rays: Vec::new(),
            trig: Vec::new(),
            trig_key: (0, 0, 0),
            prior_terms: Vec::new(),
            scores: vec![0.0; n],
            likelihoods: vec![0.0; n],
            coarse_scores: vec![0.0; nc],
            frames: 0,
            last_integrated: None,
        })
    }

    pub fn config(&self) -> &SlamConfig {
        &self.cfg
    }

    /// The fine candidate set (its order is the order of [`Frame::likelihoods`]).
    pub fn candidates(&self) -> &CandidateLayout {
        &self.fine
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Scans predicted by constant velocity because no odometry came with them.
    pub fn odometry_fallbacks(&self) -> u64 {
        self.motion.odometry_fallbacks
    }

    /// Width and height in cells of the whole map (see [`Grid::extent_cells`]).
    pub fn map_extent_cells(&self) -> (usize, usize) {
        self.grid.extent_cells()
    }

    /// The whole map, downsampled by `every` cells (block maximum, see [`Grid::export`]).
    pub fn export_map(&mut self, every: usize) -> Result<MapExport> {
        self.grid.export(every)
    }

    /// Processes one scan; `odom_from_robot` is the odometry pose at the scan's stamp, if any.
    /// The first scan defines the map frame (estimate = identity, uniform distribution).
    pub fn process(&mut self, scan: &Scan, odom_from_robot: Option<&Pose2>) -> Result<Frame<'_>> {
        let bad = |msg: &str| Error::BadScan { stamp_s: scan.stamp_s, msg: msg.to_string() };
        if scan.ranges_m.is_empty() {
            return Err(bad("no beams"));
        }
        if !(scan.stamp_s.is_finite() && scan.angle_min_rad.is_finite() && scan.angle_increment_rad.is_finite()) {
            return Err(bad("non-finite stamp or angles"));
        }
        if !scan.robot_from_sensor.is_finite() {
            return Err(bad("non-finite sensor mounting"));
        }
        if odom_from_robot.is_some_and(|o| !o.is_finite()) {
            return Err(bad("non-finite odometry"));
        }
        let prediction = self.motion.predict(self.cfg.motion.model, scan.stamp_s, odom_from_robot);
        let velocity = match (self.cfg.motion.deskew, prediction) {
            (true, Some(p)) => self.motion.velocity(scan.stamp_s, &p.pose),
            _ => None,
        };
        self.collect_beams(scan, velocity);
        let mut predicted = prediction.map_or_else(Pose2::identity, |p| p.pose);
        let (mut centre, mut pose, mut best, mut best_score) = (
            predicted,
            predicted,
            self.fine.index(
                self.fine.positions.iter().position(|&o| o == [0, 0]).unwrap_or(0),
                self.fine.headings.iter().position(|&h| h == 0).unwrap_or(0),
            ),
            0.0,
        );
        if self.frames == 0 || self.points.is_empty() {
            self.likelihoods.fill(1.0 / self.fine.len() as f32);
        } else {
            self.grid.recentre(predicted.x, predicted.y)?;
            if self.coarse.is_some() {
                // Two hypotheses (motion.rs): the coarse stage around each; the alternative is
                // the prediction when its best coarse candidate scores higher by the margin.
                let (c, s) = self.coarse_stage(&predicted);
                centre = c;
                let alternative =
                    prediction.and_then(|p| p.alternative).filter(|a| self.outside_half_coarse(a, &predicted));
                if let Some(a) = alternative {
                    let margin = ALTERNATIVE_MARGIN_NATS * self.cfg.field.temperature * self.coarse_points.len() as f64;
                    let (c_alt, s_alt) = self.coarse_stage(&a);
                    if f64::from(s_alt) > f64::from(s) + margin {
                        (centre, predicted) = (c_alt, a);
                    }
                }
            }
            let view = self.grid.field_view();
            let c = Centre { x_m: centre.x, y_m: centre.y, theta_rad: centre.theta };
            score(
                Backend::best(),
                &view,
                &self.fine,
                Some(self.cells_per_step),
                &self.points,
                c,
                &mut self.scores,
                self.pool.as_ref(),
            );
            distribution(&self.scores, self.cfg.field.temperature, self.points.len(), &mut self.likelihoods);
            best = argmax_with_prior(
                &self.scores,
                &self.fine,
                &predicted,
                &centre,
                self.points.len(),
                &self.cfg,
                &mut self.prior_terms,
            );
            best_score = self.scores[best] / self.points.len() as f32;
            let (dx, dy, dth) = self.fine.offset(best);
            pose = Pose2::new(centre.x + dx, centre.y + dy, slamcorr_geom::wrap_angle(centre.theta + dth));
        }
        centre.theta = slamcorr_geom::wrap_angle(centre.theta);

        // Map update at the estimate (unless the motion filter holds it back).
        self.grid.recentre(pose.x, pose.y)?;
        let g = &self.cfg.grid;
        let integrate = match self.last_integrated {
            None => true,
            Some(last) => {
                let d = pose.relative_to(&last);
                d.translation_norm() >= g.update_min_travel_m || d.theta.abs() >= g.update_min_turn_deg.to_radians()
            }
        };
        if integrate {
            self.last_integrated = Some(pose);
            let world_from_sensor = pose.compose(&scan.robot_from_sensor);
            self.rays.clear();
            for &(p, hit, free_from) in &self.beams {
                let [x, y] = pose.transform_point(p);
                self.rays.push(Ray { end_x_m: x, end_y_m: y, hit, free_from });
            }
            self.grid.integrate(&world_from_sensor, &self.rays);
        }
        self.motion.update(scan.stamp_s, pose, odom_from_robot);
        self.frames += 1;
        Ok(Frame {
            stamp_s: scan.stamp_s,
            world_from_robot: pose,
            predicted,
            centre,
            best_index: best,
            best_score,
            beams_scored: self.points.len(),
            likelihoods: &self.likelihoods,
        })
    }

    /// Whether `a` lies outside half the coarse window around `b` (in position or heading): then
    /// a coarse stage around `b` alone could miss it. The position test is a square in `b`'s own
    /// frame, not along the map axes of the window's offsets: the map-axes square, a circle and
    /// no test at all (always scoring `a`) were measured and lost on fr079 at every 4th scan
    /// (BENCHMARKS.md, "Alternatives measured and removed").
    fn outside_half_coarse(&self, a: &Pose2, b: &Pose2) -> bool {
        let k = &self.cfg.coarse;
        let d = a.relative_to(b);
        let half_m = 0.5 * f64::from(k.radius) * k.position_step_m;
        let half_rad = 0.25 * f64::from(k.heading_count - 1) * k.heading_step_deg.to_radians();
        d.x.abs().max(d.y.abs()) > half_m || d.theta.abs() > half_rad
    }

    /// The coarse stage around `predicted`: the centre of the fine set (its best candidate, motion
    /// prior included) and that candidate's score.
    fn coarse_stage(&mut self, predicted: &Pose2) -> (Pose2, f32) {
        let Some(coarse) = &self.coarse else { return (*predicted, 0.0) };
        let view = self.grid.field_view();
        let c = Centre { x_m: predicted.x, y_m: predicted.y, theta_rad: predicted.theta };
        score(
            Backend::best(),
            &view,
            coarse,
            self.coarse_cells_per_step,
            &self.coarse_points,
            c,
            &mut self.coarse_scores,
            self.pool.as_ref(),
        );
        let k = argmax_with_prior(
            &self.coarse_scores,
            coarse,
            predicted,
            predicted,
            self.coarse_points.len(),
            &self.cfg,
            &mut self.prior_terms,
        );
        let (dx, dy, dth) = coarse.offset(k);
        (Pose2::new(predicted.x + dx, predicted.y + dy, predicted.theta + dth), self.coarse_scores[k])
    }

    /// Fills the scoring points (hits within `max_range_m`, robot frame) and the map-update beams.
    /// With `velocity` (`MotionState::velocity`) and per-beam time offsets, each endpoint is
    /// moved from the robot's pose at its beam's time to the pose at the stamp: a beam `τ`
    /// seconds after the stamp saw the robot at `exp(τ · [vx, vy, ω])` of the stamp's pose
    /// (constant velocity, as KISS-ICP de-skews).
    fn collect_beams(&mut self, scan: &Scan, velocity: Option<[f64; 3]>) {
        let skew = scan.time_offsets_s.as_deref().filter(|t| t.len() == scan.beam_count()).zip(velocity);
        let max_range = self.cfg.grid.max_range_m;
        let no_return_clear = self.cfg.grid.no_return_clear_m;
        let stride = self.cfg.coarse.beam_stride.max(1) as usize;
        // Free-space subsampling (GridConfig::free_space_gap_cells): beam i clears from
        // gap / 2^(tz(i)+1) beam spacings' worth of range, in metres `reach / 2^(tz+1)`.
        let reach_m =
            self.cfg.grid.free_space_gap_cells * self.cfg.grid.cell_size_m / scan.angle_increment_rad.abs().max(1e-12);
        self.points.clear();
        self.coarse_points.clear();
        self.beams.clear();
        let key = (scan.angle_min_rad.to_bits(), scan.angle_increment_rad.to_bits(), scan.beam_count());
        if key != self.trig_key {
            self.trig.clear();
            self.trig.extend((0..scan.beam_count()).map(|i| scan.angle_rad(i).sin_cos()));
            self.trig_key = key;
        }
        for i in 0..scan.beam_count() {
            let r = f64::from(scan.ranges_m[i]);
            if r.is_nan() || r < f64::from(scan.range_min_m) {
                continue;
            }
            let no_return = r >= f64::from(scan.range_max_m);
            if no_return && no_return_clear == 0.0 {
                continue;
            }
            let hit = scan.is_hit(i) && r < max_range;
            let (s, c) = self.trig[i];
            let r_use = if no_return { no_return_clear } else { r.min(max_range) };
            let mut p = scan.robot_from_sensor.transform_point([r_use * c, r_use * s]);
            if let Some((t, [vx, vy, w])) = skew {
                let tau = f64::from(t[i]);
                p = Pose2::exp([vx * tau, vy * tau, w * tau]).transform_point(p);
            }
            if hit {
                if self.points.len().is_multiple_of(stride) {
                    self.coarse_points.push([p[0] as f32, p[1] as f32]);
                }
                self.points.push([p[0] as f32, p[1] as f32]);
            }
            let free_from_m =
                if i == 0 || reach_m == 0.0 { 0.0 } else { reach_m / f64::from(2u32 << i.trailing_zeros().min(30)) };
            let free_from = if r_use > 0.0 { (free_from_m / r_use).min(1.0) } else { 1.0 };
            self.beams.push((p, hit, free_from));
        }
    }
}

/// The arg-max over `set` (centred at `centre`) of `(s_k − s_max)/(τ n) − |Δp|²/2σ² − Δθ²/2σ_θ²`,
/// the log of likelihood × motion prior, `Δ` the candidate's offset from the prediction. With
/// no prior (both σ = 0) the plain arg-max of the scores.
/// `positions` is scratch space (no allocation per scan once it has grown).
fn argmax_with_prior(
    scores: &[f32],
    set: &CandidateLayout,
    predicted: &Pose2,
    centre: &Pose2,
    beams: usize,
    cfg: &SlamConfig,
    positions: &mut Vec<f64>,
) -> usize {
    let m = &cfg.motion;
    let best = argmax(scores);
    if m.prior_sigma_m == 0.0 && m.prior_sigma_deg == 0.0 {
        return best;
    }
    let scale = 1.0 / (cfg.field.temperature * beams.max(1) as f64);
    let wp = if m.prior_sigma_m > 0.0 { 0.5 / (m.prior_sigma_m * m.prior_sigma_m) } else { 0.0 };
    let sr = m.prior_sigma_deg.to_radians();
    let wr = if sr > 0.0 { 0.5 / (sr * sr) } else { 0.0 };
    let (cx, cy) = (centre.x - predicted.x, centre.y - predicted.y);
    let ct = slamcorr_geom::wrap_angle(centre.theta - predicted.theta);
    let s_max = f64::from(scores[best]);
    // The prior's terms per position and per heading (`set.offset(k)` split into its two
    // indices), then one pass in candidate order.
    let step = set.position_step_m;
    positions.clear();
    positions.extend(
        set.positions
            .iter()
            .map(|&[i, j]| (cx + f64::from(i) * step, cy + f64::from(j) * step))
            .map(|(ex, ey)| wp * (ex * ex + ey * ey)),
    );
    let (mut arg, mut top) = (best, f64::NEG_INFINITY);
    for (h, row) in scores.chunks(positions.len()).enumerate() {
        let et = ct + set.heading_offset_rad(h);
        let heading = wr * et * et;
        for (p, (&s, &position)) in row.iter().zip(positions.iter()).enumerate() {
            let v = (f64::from(s) - s_max) * scale - position - heading;
            if v > top {
                top = v;
                arg = h * positions.len() + p;
            }
        }
    }
    arg
}

fn argmax(v: &[f32]) -> usize {
    let mut best = 0;
    for (k, &s) in v.iter().enumerate() {
        if s > v[best] {
            best = k;
        }
    }
    best
}
