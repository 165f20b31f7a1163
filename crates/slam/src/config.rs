//! Configuration of the SLAM (docs/design.md §4): one struct per component, each with `Default`, nested
//! one-to-one like the `[grid]`, `[field]`, `[candidates]`, `[coarse]` and `[motion]` tables of
//! `slam.toml`, validated once by [`SlamConfig::validate`] (called by `Slam::new`).

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Everything the SLAM can be told. `SlamConfig::default()` is the one configuration used on all
/// four Freiburg logs (README, "SLAM on the Freiburg benchmark"): 5 cm cells, 30 m beams, field
/// σ 0.1 m, coarse stage on (±0.3 m, ±7.5°), odometry motion model with a 0.1 m / 2° prior, no
/// de-skew (the paper's PML-style SLAM; `motion.deskew` for a spinning sensor, docs/design.md
/// §4.1), a scan integrated into the map after 0.1 m or 2° of motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct SlamConfig {
    pub grid: GridConfig,
    pub field: FieldConfig,
    pub candidates: CandidateConfig,
    pub coarse: CoarseConfig,
    pub motion: MotionConfig,
}

/// Log-odds fixed-point scale of the grid's cells (shared by the map and its field): the stored
/// `i16` is `round(1000 · l)`.
pub const LOG_ODDS_SCALE: f64 = 1000.0;

/// The tiled log-odds occupancy grid and its map manager.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridConfig {
    /// Side of a cell, metres.
    pub cell_size_m: f64,
    /// Side of a tile, cells (tiles are the unit the map manager loads and evicts).
    pub tile_cells: u32,
    /// Beams are used (for scoring and mapping) up to this range; longer returns only clear
    /// space up to it, like max-range readings.
    pub max_range_m: f64,
    /// How far a beam without return (at or beyond the sensor's `range_max`) clears space,
    /// metres (0 = such beams are ignored). Many laser logs use the maximum value for errors
    /// (dazzle, glass) as well as for "nothing within range".
    pub no_return_clear_m: f64,
    /// Free space is ray-traced along every beam only where the beams are more than this many
    /// cells apart; nearer the sensor, where neighbouring beams cross the same cells, only every
    /// 2nd, 4th, 8th … beam is traced, so that the traced beams stay at most this far apart
    /// (beam `i` clears from `gap · cell / (Δθ · 2^(tz(i)+1))` metres on, `tz` = trailing zero
    /// bits of its index, `Δθ` the beam spacing). Hits are always marked. 0 = trace every beam
    /// from the sensor. The cost of the map update then follows the area seen, not beams × range.
    pub free_space_gap_cells: f64,
    /// Motion filter: a scan is integrated into the map only once the estimate has moved this
    /// far (or turned `update_min_turn_deg`) since the last integrated scan; 0 and 0 = every scan.
    pub update_min_travel_m: f64,
    pub update_min_turn_deg: f64,
    /// Extra room between the farthest used beam and the edge of the in-memory window, metres.
    pub window_margin_m: f64,
    /// Log-odds added to a cell hit by a beam endpoint.
    pub log_odds_hit: f64,
    /// Log-odds added to a cell a beam passed through (negative).
    pub log_odds_miss: f64,
    /// Clamping bounds of the log-odds.
    pub log_odds_min: f64,
    pub log_odds_max: f64,
}

impl Default for GridConfig {
    fn default() -> Self {
        GridConfig {
            cell_size_m: 0.05,
            tile_cells: 64,
            max_range_m: 30.0,
            no_return_clear_m: 0.0,
            free_space_gap_cells: 1.0,
            update_min_travel_m: 0.1,
            update_min_turn_deg: 2.0,
            window_margin_m: 2.0,
            log_odds_hit: 0.9,
            log_odds_miss: -0.4,
            log_odds_min: -2.0,
            log_odds_max: 3.5,
        }
    }
}

/// The log-likelihood field the candidates are scored on.
///
/// `G(c) = max_n occ(n)·exp(−|n−c|²/2σ²)` over the cells `n` within `ceil(2σ)` cells of `c`, with
/// `occ = clamp(l / l_max, 0, 1)` from the log-odds `l`; the field is `F = ln(z_rand + (1 −
/// z_rand)·G)`, a per-beam log-likelihood in `[ln z_rand, 0]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FieldConfig {
    /// Standard deviation of the hit model, metres.
    pub sigma_m: f64,
    /// Weight of the uniform ("random return") part of the beam model, in (0, 1).
    pub z_rand: f64,
    /// Temperature τ of the distribution: `p_k ∝ exp((s_k − s_max) / (τ · n))`, with `s_k` the
    /// summed log-likelihood of candidate k and `n` the number of beams scored, i.e. τ is in units
    /// of the mean per-beam log-likelihood.
    pub temperature: f64,
}

impl Default for FieldConfig {
    fn default() -> Self {
        FieldConfig { sigma_m: 0.1, z_rand: 0.05, temperature: 0.02 }
    }
}

/// Shape of the fine set of candidate positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PositionLayout {
    /// Offsets `(i, j)` with `|i| + |j| ≤ radius` (radius 2: 13 positions).
    Diamond,
    /// Offsets with `max(|i|, |j|) ≤ radius` (radius 2: 25 positions).
    Square,
}

/// The fine candidate set: the likelihood distribution is always over these.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CandidateConfig {
    pub layout: PositionLayout,
    /// Radius of the layout in position steps.
    pub radius: u32,
    /// Distance between neighbouring positions, metres; a whole number of grid cells.
    pub position_step_m: f64,
    /// Number of headings, odd (symmetric around the prediction): 65 = ±32 steps.
    pub heading_count: u32,
    /// Angle between neighbouring headings, degrees.
    pub heading_step_deg: f64,
}

impl Default for CandidateConfig {
    fn default() -> Self {
        CandidateConfig {
            layout: PositionLayout::Diamond,
            radius: 2,
            position_step_m: 0.05,
            heading_count: 65,
            heading_step_deg: 0.1,
        }
    }
}

/// The optional coarse stage: a wider, coarser square of candidates scored first; the fine set is
/// then centred on its best candidate. For robots that turn in place or have a poor motion prior.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CoarseConfig {
    pub enabled: bool,
    /// Half-width of the square of positions, in coarse position steps.
    pub radius: u32,
    pub position_step_m: f64,
    /// Number of headings, odd.
    pub heading_count: u32,
    pub heading_step_deg: f64,
    /// Score every `beam_stride`-th beam only.
    pub beam_stride: u32,
}

impl Default for CoarseConfig {
    fn default() -> Self {
        CoarseConfig {
            enabled: true,
            radius: 3,
            position_step_m: 0.1,
            heading_count: 31,
            heading_step_deg: 0.5,
            beam_stride: 2,
        }
    }
}

/// Where the prediction around which the candidates are laid comes from (docs/design.md §4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionModel {
    /// `x̂_t = x_{t−1} ⊕ δ_{t−1}·(dt_t / dt_{t−1})`: the last displacement, scaled by time.
    ConstantVelocity,
    /// `x̂_t = x_{t−1} ⊕ (o_t ⊖ o_{t−1})` with `o` the odometry pose at the scan stamps; falls
    /// back to constant velocity on a scan without odometry.
    Odometry,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionConfig {
    pub model: MotionModel,
    /// Standard deviation of the motion prior on position, metres (0 = no prior: the estimate is
    /// the plain arg-max of the likelihood). The estimate maximises `L_k − |Δp_k|²/2σ² −
    /// Δθ_k²/2σ_θ²`, with `L_k = (s_k − s_max)/(τ n)` the log of the reported distribution and
    /// `Δ` the candidate's offset from the prediction; the reported distribution stays the
    /// likelihood's.
    pub prior_sigma_m: f64,
    /// Standard deviation of the motion prior on heading, degrees (0 = none).
    pub prior_sigma_deg: f64,
    /// Undo a spinning sensor's motion distortion: each beam that carries a time offset
    /// (`Scan::time_offsets_s`) is moved to the scan's stamp along the twist from the last
    /// estimate to this scan's prediction (the odometry's motion when there is odometry), before
    /// matching and mapping (docs/design.md §4.1). Scans without offsets are unchanged.
    pub deskew: bool,
}

impl Default for MotionConfig {
    fn default() -> Self {
        MotionConfig { model: MotionModel::Odometry, prior_sigma_m: 0.1, prior_sigma_deg: 2.0, deskew: false }
    }
}

fn positive(field: &'static str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(field, format!("must be a positive number, got {value}")))
    }
}

fn odd_count(field: &'static str, value: u32) -> Result<(), ConfigError> {
    if value % 2 == 1 {
        Ok(())
    } else {
        Err(ConfigError::new(field, format!("must be odd (headings are symmetric around the prediction), got {value}")))
    }
}

/// Largest in-memory window of the grid accepted, bytes. The window holds `W × W` cells in five
/// flat arrays (`grid.rs`): log-odds `i16` and field `u32`, their spares for moving the window
/// (`i16` + `u32`) and a `u32` mark, 16 bytes a cell, every one written at construction (resident
/// from the first scan). `W = (2N + 1) · T` with `T = grid.tile_cells` and
/// `N = ceil((max_range_m + window_margin_m) / (cell_size_m · T)) + 1` tiles (`Grid::with_store`). The default (5 cm
/// cells, 32 m reach, 64-cell tiles) is a 1472-cell window, 35 MB. 1 GiB leaves room under the
/// 2 GB a command may use for the scans, the compressed tiles that left the window and
/// `map.png`; the per-scan map update (at most `W` cells a beam) and a window move (one copy of
/// the window) are bounded with it.
pub const MAX_WINDOW_BYTES: u64 = 1 << 30;

/// Bytes of the window per cell (see [`MAX_WINDOW_BYTES`]).
const WINDOW_BYTES_PER_CELL: u64 = 16;

/// Most candidates (positions × headings) of one stage, fine or coarse. Scoring a scan costs
/// candidates × beams field lookups: the default is 845 fine + 1519 coarse on every 2nd beam.
/// Measured on the mit-csail bag (first 100 scans, 2-core machine under load): the default 917
/// scans/s; a fine square of radius 8 × 69 headings (19941) with a coarse square of radius 50
/// (10201), both stages near this bound, 7 scans/s, 0.15 s a scan: slow, not minutes a scan. The arrays
/// per candidate (scores `f64`, likelihoods `f32`, prior terms, the layout's offsets) are a few
/// hundred kB at this bound, and each frame's row of `likelihoods.npy` 80 kB.
pub const MAX_CANDIDATES: u64 = 20_000;

/// The window's side in cells for `g` (f64: a huge reach must not overflow before it is refused).
fn window_side_cells(g: &GridConfig) -> f64 {
    let tile = f64::from(g.tile_cells);
    let half_tiles = ((g.max_range_m + g.window_margin_m) / (g.cell_size_m * tile)).ceil() + 1.0;
    (2.0 * half_tiles + 1.0) * tile
}

fn window_fits(g: &GridConfig) -> Result<(), ConfigError> {
    let side = window_side_cells(g);
    let bytes = side * side * WINDOW_BYTES_PER_CELL as f64;
    if bytes <= MAX_WINDOW_BYTES as f64 {
        return Ok(());
    }
    // Name the field that makes the window large: the cell when the reach is modest.
    let field = if g.window_margin_m > g.max_range_m {
        "grid.window_margin_m"
    } else if g.cell_size_m < 0.01 {
        "grid.cell_size_m"
    } else {
        "grid.max_range_m"
    };
    Err(ConfigError::new(
        field,
        format!(
            "the in-memory map window would be {side:.0} × {side:.0} cells ({:.1} GB: (max_range_m + window_margin_m) / cell_size_m = {:.0} cells each way), more than the {} GB accepted; use larger cells, a shorter max_range_m or a smaller window_margin_m",
            bytes / 1e9,
            (g.max_range_m + g.window_margin_m) / g.cell_size_m,
            MAX_WINDOW_BYTES as f64 / 1e9
        ),
    ))
}

fn candidates_fit(field: &'static str, positions: u64, headings: u32) -> Result<(), ConfigError> {
    let n = positions.saturating_mul(u64::from(headings));
    if n <= MAX_CANDIDATES {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!(
                "{positions} positions × {headings} headings = {n} candidates, more than the {MAX_CANDIDATES} accepted (each is scored on every beam of every scan)"
            ),
        ))
    }
}

impl SlamConfig {
    /// Checks every field, and that the memory and work it implies are bounded
    /// ([`MAX_WINDOW_BYTES`], [`MAX_CANDIDATES`]); the first problem is returned, naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let g = &self.grid;
        positive("grid.cell_size_m", g.cell_size_m)?;
        if g.tile_cells < 8 || g.tile_cells > 1024 {
            return Err(ConfigError::new("grid.tile_cells", format!("must be in 8..=1024, got {}", g.tile_cells)));
        }
        positive("grid.max_range_m", g.max_range_m)?;
        if !(g.no_return_clear_m.is_finite() && g.no_return_clear_m >= 0.0 && g.no_return_clear_m <= g.max_range_m) {
            return Err(ConfigError::new(
                "grid.no_return_clear_m",
                format!("must be in [0, grid.max_range_m], got {}", g.no_return_clear_m),
            ));
        }
        if !(g.free_space_gap_cells.is_finite() && g.free_space_gap_cells >= 0.0) {
            return Err(ConfigError::new(
                "grid.free_space_gap_cells",
                format!("must be ≥ 0, got {}", g.free_space_gap_cells),
            ));
        }
        if !(g.update_min_travel_m.is_finite() && g.update_min_travel_m >= 0.0) {
            return Err(ConfigError::new(
                "grid.update_min_travel_m",
                format!("must be ≥ 0, got {}", g.update_min_travel_m),
            ));
        }
        if !(g.update_min_turn_deg.is_finite() && g.update_min_turn_deg >= 0.0) {
            return Err(ConfigError::new(
                "grid.update_min_turn_deg",
                format!("must be ≥ 0, got {}", g.update_min_turn_deg),
            ));
        }
        if !(g.window_margin_m.is_finite() && g.window_margin_m >= 0.0) {
            return Err(ConfigError::new("grid.window_margin_m", format!("must be ≥ 0, got {}", g.window_margin_m)));
        }
        window_fits(g)?;
        positive("grid.log_odds_hit", g.log_odds_hit)?;
        if !(g.log_odds_miss.is_finite() && g.log_odds_miss < 0.0) {
            return Err(ConfigError::new("grid.log_odds_miss", format!("must be negative, got {}", g.log_odds_miss)));
        }
        if !(g.log_odds_min.is_finite() && g.log_odds_min < 0.0) {
            return Err(ConfigError::new("grid.log_odds_min", format!("must be negative, got {}", g.log_odds_min)));
        }
        positive("grid.log_odds_max", g.log_odds_max)?;
        if g.log_odds_max > 30.0 || g.log_odds_min < -30.0 {
            return Err(ConfigError::new("grid.log_odds_max", "log-odds bounds must lie within ±30"));
        }

        let f = &self.field;
        positive("field.sigma_m", f.sigma_m)?;
        if f.sigma_m / g.cell_size_m > 4.0 {
            return Err(ConfigError::new("field.sigma_m", "must be at most 4 cells"));
        }
        if !(f.z_rand > 0.0 && f.z_rand < 1.0) {
            return Err(ConfigError::new("field.z_rand", format!("must be in (0, 1), got {}", f.z_rand)));
        }
        positive("field.temperature", f.temperature)?;

        let c = &self.candidates;
        positive("candidates.position_step_m", c.position_step_m)?;
        let cells = c.position_step_m / g.cell_size_m;
        if (cells - cells.round()).abs() > 1e-6 || cells.round() < 1.0 {
            return Err(ConfigError::new(
                "candidates.position_step_m",
                format!("must be a whole number of cells ({} m), got {} m", g.cell_size_m, c.position_step_m),
            ));
        }
        if c.radius > 8 {
            return Err(ConfigError::new("candidates.radius", format!("must be at most 8, got {}", c.radius)));
        }
        if c.heading_count == 0 {
            return Err(ConfigError::new("candidates.heading_count", "must be at least 1, got 0"));
        }
        odd_count("candidates.heading_count", c.heading_count)?;
        positive("candidates.heading_step_deg", c.heading_step_deg)?;
        if c.heading_step_deg * f64::from(c.heading_count) >= 360.0 {
            return Err(ConfigError::new("candidates.heading_count", "headings span 360° or more"));
        }
        if cells.round() > f64::from(g.tile_cells) {
            return Err(ConfigError::new(
                "candidates.position_step_m",
                format!("must be at most one tile ({} cells), got {} cells", g.tile_cells, cells.round()),
            ));
        }
        let positions = match c.layout {
            PositionLayout::Diamond => 2 * u64::from(c.radius) * u64::from(c.radius + 1) + 1,
            PositionLayout::Square => (2 * u64::from(c.radius) + 1).pow(2),
        };
        candidates_fit("candidates.heading_count", positions, c.heading_count)?;

        let m = &self.motion;
        if !(m.prior_sigma_m.is_finite() && m.prior_sigma_m >= 0.0) {
            return Err(ConfigError::new("motion.prior_sigma_m", format!("must be ≥ 0, got {}", m.prior_sigma_m)));
        }
        if !(m.prior_sigma_deg.is_finite() && m.prior_sigma_deg >= 0.0) {
            return Err(ConfigError::new("motion.prior_sigma_deg", format!("must be ≥ 0, got {}", m.prior_sigma_deg)));
        }

        let k = &self.coarse;
        if k.enabled {
            positive("coarse.position_step_m", k.position_step_m)?;
            if k.radius > 50 {
                return Err(ConfigError::new("coarse.radius", format!("must be at most 50, got {}", k.radius)));
            }
            if k.heading_count == 0 {
                return Err(ConfigError::new("coarse.heading_count", "must be at least 1, got 0"));
            }
            odd_count("coarse.heading_count", k.heading_count)?;
            positive("coarse.heading_step_deg", k.heading_step_deg)?;
            if k.heading_step_deg * f64::from(k.heading_count) >= 360.0 {
                return Err(ConfigError::new("coarse.heading_count", "headings span 360° or more"));
            }
            candidates_fit("coarse.heading_count", (2 * u64::from(k.radius) + 1).pow(2), k.heading_count)?;
            if k.beam_stride == 0 {
                return Err(ConfigError::new("coarse.beam_stride", "must be at least 1, got 0"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(cfg: &SlamConfig) -> ConfigError {
        cfg.validate().expect_err("config should be refused")
    }

    #[test]
    fn the_default_window_is_a_few_tens_of_megabytes() {
        let g = GridConfig::default();
        assert_eq!(window_side_cells(&g), 1472.0);
        SlamConfig::default().validate().unwrap();
    }

    #[test]
    fn windows_beyond_a_gigabyte_are_refused_naming_the_field() {
        let mut cfg = SlamConfig::default();
        cfg.grid.cell_size_m = 0.001;
        cfg.candidates.position_step_m = 0.001;
        cfg.field.sigma_m = 0.002;
        assert_eq!(refused(&cfg).field, "grid.cell_size_m");
        let mut cfg = SlamConfig::default();
        cfg.grid.window_margin_m = 1e300;
        let e = refused(&cfg);
        assert_eq!(e.field, "grid.window_margin_m");
        assert!(e.msg.contains("GB"), "{e}");
        let mut cfg = SlamConfig::default();
        cfg.grid.max_range_m = 1000.0;
        assert_eq!(refused(&cfg).field, "grid.max_range_m");
        // 5 cm cells, 64-cell tiles: 190 m (+ 2 m margin) is 2 · (60 + 1) + 1 = 123 tiles a side,
        // 7872 cells, 0.92 GiB, accepted; 200 m is 131 tiles, 8384 cells, 1.05 GiB, refused.
        cfg.grid.max_range_m = 190.0;
        cfg.validate().unwrap();
        assert_eq!(window_side_cells(&cfg.grid), 7872.0);
        cfg.grid.max_range_m = 200.0;
        assert_eq!(refused(&cfg).field, "grid.max_range_m");
    }

    #[test]
    fn candidate_sets_beyond_the_bound_are_refused() {
        let mut cfg = SlamConfig::default();
        cfg.coarse.radius = 50;
        cfg.coarse.heading_count = 719;
        cfg.coarse.heading_step_deg = 0.5;
        let e = refused(&cfg);
        assert_eq!(e.field, "coarse.heading_count");
        assert!(e.msg.contains("7334519 candidates"), "{e}");
        let mut cfg = SlamConfig::default();
        cfg.candidates.layout = PositionLayout::Square;
        cfg.candidates.radius = 8;
        cfg.candidates.heading_count = 71;
        assert_eq!(refused(&cfg).field, "candidates.heading_count");
        cfg.candidates.heading_count = 69; // 289 × 69 = 19941
        cfg.validate().unwrap();
    }

    #[test]
    fn a_position_step_longer_than_a_tile_is_refused() {
        let mut cfg = SlamConfig::default();
        cfg.candidates.position_step_m = 0.05 * 65.0;
        assert_eq!(refused(&cfg).field, "candidates.position_step_m");
    }
}
