//! Sensor presets (docs/design.md §5): `hdl64-cut`, the horizontal cut of KITTI's spinning Velodyne
//! HDL-64E (360°, 0.09° = 4000 beams, 10 Hz, 1.73 m above the ground, every beam at its own
//! time), and `ibeo-lux-x5`, five IBEO Lux around the car at bumper height (110° each at 12.5 Hz,
//! 0.125° / 0.25° / 0.5° by sector, synchronised, each unit with its own residual mounting
//! error), merged into one 360° scan of 0.25° bins as the Lux fusion box does.

use slamcorr_geom::Pose2;

use crate::error::{check_range, Error, Result};
use crate::rng::Rng;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SensorPreset {
    Hdl64Cut,
    IbeoLuxX5,
}

impl SensorPreset {
    pub const ALL: [SensorPreset; 2] = [SensorPreset::Hdl64Cut, SensorPreset::IbeoLuxX5];

    pub fn name(self) -> &'static str {
        match self {
            SensorPreset::Hdl64Cut => "hdl64-cut",
            SensorPreset::IbeoLuxX5 => "ibeo-lux-x5",
        }
    }
}

impl std::fmt::Display for SensorPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SensorPreset {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        SensorPreset::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| Error::Unknown {
            field: "sensor",
            value: s.to_string(),
            expected: "hdl64-cut, ibeo-lux-x5",
        })
    }
}

/// One scanning head: where it sits, and the bearing and time of each of its beams.
#[derive(Clone, Debug, PartialEq)]
pub struct Head {
    /// The mounting as calibrated: what the merge (and the SLAM, through the scan's
    /// `robot_from_sensor`) believes.
    pub robot_from_head: Pose2,
    /// The residual extrinsic calibration error: the head really sits at
    /// `robot_from_head ⊕ calibration_error` (identity until
    /// [`SensorConfig::with_calibration_errors`] draws one).
    pub calibration_error: Pose2,
    pub height_m: f64,
    /// Elevation of the scan layer when the car is level, rad (positive up).
    pub elevation_rad: f64,
    /// Bearing (head frame, as the encoder reports it) of each beam, in time order, rad.
    pub bearings_rad: Vec<f64>,
    /// Time of each beam after the start of the sweep, s.
    pub offsets_s: Vec<f64>,
}

impl Head {
    /// A head with evenly spaced beams: `beams` bearings from `first_bearing_rad` in steps of
    /// `step_rad` (negative: clockwise), `beam_dt_s` apart in time.
    pub fn uniform(
        robot_from_head: Pose2,
        height_m: f64,
        elevation_rad: f64,
        first_bearing_rad: f64,
        step_rad: f64,
        beams: usize,
        beam_dt_s: f64,
    ) -> Head {
        Head {
            robot_from_head,
            calibration_error: Pose2::identity(),
            height_m,
            elevation_rad,
            bearings_rad: (0..beams).map(|j| first_bearing_rad + j as f64 * step_rad).collect(),
            offsets_s: (0..beams).map(|j| j as f64 * beam_dt_s).collect(),
        }
    }

    /// A head whose mirror turns clockwise once per `1 / rate_hz` at constant speed, firing at
    /// the angular step of each sector: `sectors` are `(from_deg, step_deg)` in sweep order
    /// (decreasing bearing), the last one ending at `end_deg`. A beam at bearing β fires when
    /// the mirror gets there, `(β₀ − β) / (360° · rate)` after the first.
    pub fn sectors(
        robot_from_head: Pose2,
        height_m: f64,
        elevation_rad: f64,
        rate_hz: f64,
        sectors: &[(f64, f64)],
        end_deg: f64,
    ) -> Head {
        let mut bearings_deg = Vec::new();
        for (i, &(from, step)) in sectors.iter().enumerate() {
            let to = sectors.get(i + 1).map_or(end_deg, |s| s.0);
            let n = ((from - to) / step).round() as usize;
            bearings_deg.extend((0..n).map(|j| from - j as f64 * step));
        }
        bearings_deg.push(end_deg);
        let first = bearings_deg[0];
        Head {
            robot_from_head,
            calibration_error: Pose2::identity(),
            height_m,
            elevation_rad,
            offsets_s: bearings_deg.iter().map(|b| (first - b) / (360.0 * rate_hz)).collect(),
            bearings_rad: bearings_deg.iter().map(|b| b.to_radians()).collect(),
        }
    }

    pub fn beams(&self) -> usize {
        self.bearings_rad.len()
    }

    /// Where the head really is (its calibrated mounting with the residual error).
    pub fn robot_from_head_true(&self) -> Pose2 {
        self.robot_from_head.compose(&self.calibration_error)
    }
}

/// How the heads' beams become one [`slamcorr_geom::Scan`].
#[derive(Clone, Debug, PartialEq)]
pub enum Layout {
    /// One head; its beams reordered by bearing from `angle_min_rad` in steps of
    /// `increment_rad` (the sensor frame is the head's).
    Native { angle_min_rad: f64, increment_rad: f64 },
    /// Several heads; each return re-projected into a virtual sensor at `robot_from_sensor`
    /// and binned by bearing, the nearest return per bin kept.
    Merged { robot_from_sensor: Pose2, angle_min_rad: f64, increment_rad: f64, count: usize },
}

#[derive(Clone, Debug, PartialEq)]
pub struct SensorConfig {
    pub preset: SensorPreset,
    pub rate_hz: f64,
    pub heads: Vec<Head>,
    pub layout: Layout,
    pub range_min_m: f64,
    pub range_max_m: f64,
    /// Standard deviation of the range noise on a facade, metres.
    pub range_sigma_m: f64,
    /// Range quantisation step (0: none), metres.
    pub range_resolution_m: f64,
    /// Drop-out probability of a return at short range.
    pub dropout: f64,
    /// Extra drop-out probability at maximum range (grows with range²).
    pub far_dropout: f64,
    /// Probability that a beam straddling a depth edge returns a mixed range.
    pub mixed_pixel: f64,
    /// Resolution of the encoder that reports each beam's bearing, rad: a beam really leaves
    /// anywhere within ±½ tick of the bearing it is reported at (0: exact).
    pub angle_tick_rad: f64,
    /// Standard deviation of each head's residual mounting yaw error, rad: drawn once per track
    /// by [`SensorConfig::with_calibration_errors`] (a fixed fact of the car, not noise).
    pub calibration_yaw_sigma_rad: f64,
    /// Standard deviation of each head's residual mounting position error, per axis, metres.
    pub calibration_offset_sigma_m: f64,
}

impl SensorConfig {
    /// The preset's configuration.
    pub fn preset(preset: SensorPreset) -> SensorConfig {
        use std::f64::consts::PI;
        match preset {
            SensorPreset::Hdl64Cut => {
                let n = 4000;
                let inc = 2.0 * PI / n as f64;
                SensorConfig {
                    preset,
                    rate_hz: 10.0,
                    // Spins clockwise seen from above, starting behind the car.
                    heads: vec![Head::uniform(Pose2::new(0.9, 0.0, 0.0), 1.73, 0.0, PI, -inc, n, 0.1 / n as f64)],
                    layout: Layout::Native { angle_min_rad: -PI, increment_rad: inc },
                    range_min_m: 0.9,
                    range_max_m: 80.0,
                    range_sigma_m: 0.02,
                    range_resolution_m: 0.0,
                    dropout: 0.01,
                    far_dropout: 0.05,
                    mixed_pixel: 0.5,
                    // HDL-64E data packets give the rotational position in 0.01° units.
                    angle_tick_rad: 0.01f64.to_radians(),
                    // One head: a mounting error turns the whole scan rigidly, which the SLAM
                    // absorbs into its map frame (KITTI's Velodyne-to-IMU calibration).
                    calibration_yaw_sigma_rad: 0.0,
                    calibration_offset_sigma_m: 0.0,
                }
            }
            SensorPreset::IbeoLuxX5 => {
                // The Lux at 12.5 Hz scans with a resolution that depends on the sector: 0.125°
                // straight ahead (±10°), 0.25° out to ±30°, 0.5° towards the edges of its 110°
                // (ibeo LUX / SICK LD-MRS datasheets: "0.125° / 0.25° / 0.5°"; the fused scan
                // of the ibeo ECU lists each unit's sectors as `ResolutionInfo` start angle +
                // resolution, data type 0x2205, e.g. AutonomouStuff's `ibeo_core` driver).
                // Its mirror turns once per 80 ms, clockwise from +55° to −55°.
                let sectors = [(55.0, 0.5), (30.0, 0.25), (10.0, 0.125), (-10.0, 0.25), (-30.0, 0.5)];
                let mount = |x: f64, y: f64, yaw_deg: f64| {
                    Head::sectors(
                        Pose2::new(x, y, yaw_deg.to_radians()),
                        0.5,
                        0.4f64.to_radians(),
                        12.5,
                        &sectors,
                        -55.0,
                    )
                };
                SensorConfig {
                    preset,
                    rate_hz: 12.5,
                    // Synchronised by the fusion ECU's sync pulse: every unit starts its sweep
                    // at the frame stamp; each beam still carries its own time.
                    heads: vec![
                        mount(3.75, 0.0, 0.0),
                        mount(3.45, 0.8, 60.0),
                        mount(3.45, -0.8, -60.0),
                        mount(-0.85, 0.8, 150.0),
                        mount(-0.85, -0.8, -150.0),
                    ],
                    layout: Layout::Merged {
                        robot_from_sensor: Pose2::new(1.4, 0.0, 0.0),
                        angle_min_rad: -PI,
                        increment_rad: 0.25f64.to_radians(),
                        count: 1440,
                    },
                    range_min_m: 0.3,
                    range_max_m: 80.0,
                    // Datasheet accuracy 10 cm, resolution 4 cm; the same σ as Webots' Lux model
                    // (`noise 0.0005  # 0.1 / 200`, `resolution 0.04`, cyberbotics/webots
                    // projects/devices/ibeo/protos/IbeoLux.proto).
                    range_sigma_m: 0.10,
                    range_resolution_m: 0.04,
                    dropout: 0.01,
                    far_dropout: 0.10,
                    mixed_pixel: 0.6,
                    // The Lux/LD-MRS mirror encoder: 11 520 ticks per turn (1/32°; LD-MRS
                    // parameter 0x1105 `angleTicksPerRotation`), angles reported in ticks.
                    angle_tick_rad: (360.0f64 / 11_520.0).to_radians(),
                    // Five units calibrated to the car one by one (targets, or aligning
                    // overlapping scans): residual errors of a few tenths of a degree in yaw
                    // and about a centimetre in position remain, and nothing in the merge can
                    // see them.
                    calibration_yaw_sigma_rad: 0.15f64.to_radians(),
                    calibration_offset_sigma_m: 0.01,
                }
            }
        }
    }

    /// The same sensor with each head's residual calibration error drawn from `rng` (a fixed
    /// per-unit fact of one car, so one draw per track).
    pub fn with_calibration_errors(mut self, rng: &mut Rng) -> SensorConfig {
        for h in &mut self.heads {
            let (dx, dy) =
                (self.calibration_offset_sigma_m * rng.normal(), self.calibration_offset_sigma_m * rng.normal());
            h.calibration_error = Pose2::new(dx, dy, self.calibration_yaw_sigma_rad * rng.normal());
        }
        self
    }

    /// Checks a (possibly edited) configuration once.
    pub fn new(cfg: SensorConfig) -> Result<SensorConfig> {
        check_range("rate_hz", cfg.rate_hz, 0.1, 1000.0)?;
        check_range("range_min_m", cfg.range_min_m, 0.0, 1000.0)?;
        check_range("range_max_m", cfg.range_max_m, cfg.range_min_m + 0.1, 1000.0)?;
        check_range("range_sigma_m", cfg.range_sigma_m, 0.0, 1.0)?;
        check_range("range_resolution_m", cfg.range_resolution_m, 0.0, 1.0)?;
        check_range("angle_tick_rad", cfg.angle_tick_rad, 0.0, 0.01)?;
        check_range("calibration_yaw_sigma_rad", cfg.calibration_yaw_sigma_rad, 0.0, 0.1)?;
        check_range("calibration_offset_sigma_m", cfg.calibration_offset_sigma_m, 0.0, 0.5)?;
        for (f, p) in [("dropout", cfg.dropout), ("far_dropout", cfg.far_dropout), ("mixed_pixel", cfg.mixed_pixel)] {
            check_range(f, p, 0.0, 1.0)?;
        }
        if cfg.heads.is_empty() {
            return Err(Error::Invalid { field: "heads", value: 0.0, why: "a sensor needs a head".into() });
        }
        for h in &cfg.heads {
            check_range("beams", h.beams() as f64, 1.0, 100_000.0)?;
            check_range("height_m", h.height_m, 0.05, 10.0)?;
            if h.offsets_s.len() != h.beams() || h.bearings_rad.iter().chain(&h.offsets_s).any(|v| !v.is_finite()) {
                return Err(Error::Invalid {
                    field: "heads",
                    value: h.beams() as f64,
                    why: "every beam needs a finite bearing and time".into(),
                });
            }
            let sweep = h.offsets_s.iter().fold(0.0f64, |a, &b| a.max(b));
            check_range("beam time offset", sweep, 0.0, 1.0 / cfg.rate_hz + 1e-9)?;
        }
        if matches!(cfg.layout, Layout::Native { .. }) && cfg.heads.len() != 1 {
            return Err(Error::Invalid {
                field: "layout",
                value: cfg.heads.len() as f64,
                why: "a native layout has one head".into(),
            });
        }
        Ok(cfg)
    }

    /// Beams in the output scan.
    pub fn output_beams(&self) -> usize {
        match &self.layout {
            Layout::Native { .. } => self.heads[0].beams(),
            Layout::Merged { count, .. } => *count,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_match_the_paper() {
        let h = SensorConfig::new(SensorConfig::preset(SensorPreset::Hdl64Cut)).unwrap();
        assert_eq!(h.output_beams(), 4000);
        let b = &h.heads[0].bearings_rad;
        assert!(((b[0] - b[1]).to_degrees() - 0.09).abs() < 1e-12);
        assert!((h.heads[0].offsets_s[3999] + 0.1 / 4000.0 - 0.1).abs() < 1e-12);
        let i = SensorConfig::new(SensorConfig::preset(SensorPreset::IbeoLuxX5)).unwrap();
        assert_eq!(i.heads.len(), 5);
        assert_eq!(i.output_beams(), 1440);
        assert_eq!(i.rate_hz, 12.5);
        // Sector resolution of one Lux: 0.5° at the edges, 0.125° ahead; 110° in 80 ms × 110/360.
        let lux = &i.heads[0];
        assert_eq!(lux.beams(), 50 + 80 + 160 + 80 + 50 + 1);
        let step_deg = |j: usize| (lux.bearings_rad[j] - lux.bearings_rad[j + 1]).to_degrees();
        assert!(
            (step_deg(0) - 0.5).abs() < 1e-9
                && (step_deg(200) - 0.125).abs() < 1e-9
                && (step_deg(400) - 0.5).abs() < 1e-9
        );
        assert!((lux.offsets_s[lux.beams() - 1] - 0.08 * 110.0 / 360.0).abs() < 1e-12);
        assert!(i.heads.iter().all(|h| h.calibration_error == Pose2::identity()));
        let drawn = i.clone().with_calibration_errors(&mut Rng::new(3));
        let yaws: Vec<f64> = drawn.heads.iter().map(|h| h.calibration_error.theta.to_degrees()).collect();
        assert!(yaws.iter().all(|y| y.abs() < 0.75) && yaws.iter().any(|y| y.abs() > 0.01), "{yaws:?}");
        assert_eq!(drawn, i.clone().with_calibration_errors(&mut Rng::new(3)), "one draw per seed");
        assert_eq!("ibeo-lux-x5".parse::<SensorPreset>().unwrap(), SensorPreset::IbeoLuxX5);
        let err = "lidar".parse::<SensorPreset>().unwrap_err().to_string();
        assert!(err.contains("unknown sensor `lidar`") && err.contains("hdl64-cut"), "{err}");
        let bad = SensorConfig { range_max_m: 0.5, ..h };
        assert!(SensorConfig::new(bad).is_err());
    }
}
