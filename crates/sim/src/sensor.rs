//! Sensor presets (DESIGN §5): `hdl64-cut`, the horizontal cut of KITTI's spinning Velodyne
//! HDL-64E (360°, 0.09° = 4000 beams, 10 Hz, 1.73 m above the ground, every beam at its own
//! time), and `ibeo-lux-x5`, five IBEO Lux around the car at bumper height (110° each, 0.25°,
//! 12.5 Hz, synchronised), merged into one 360° scan as the Lux fusion box does.

use slamcorr_geom::Pose2;

use crate::error::{check_range, Error, Result};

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

/// One scanning head: where it sits, and the order and timing of its beams.
#[derive(Clone, Debug, PartialEq)]
pub struct Head {
    pub robot_from_head: Pose2,
    pub height_m: f64,
    /// Elevation of the scan layer when the car is level, rad (positive up).
    pub elevation_rad: f64,
    /// Bearing (head frame) of the first beam in time, rad.
    pub first_bearing_rad: f64,
    /// Bearing step from one beam to the next in time (negative: clockwise sweep), rad.
    pub step_rad: f64,
    pub beams: usize,
    /// Time between consecutive beams, s.
    pub beam_dt_s: f64,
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
                    heads: vec![Head {
                        robot_from_head: Pose2::new(0.9, 0.0, 0.0),
                        height_m: 1.73,
                        elevation_rad: 0.0,
                        // Spins clockwise seen from above, starting behind the car.
                        first_bearing_rad: PI,
                        step_rad: -inc,
                        beams: n,
                        beam_dt_s: 0.1 / n as f64,
                    }],
                    layout: Layout::Native { angle_min_rad: -PI, increment_rad: inc },
                    range_min_m: 0.9,
                    range_max_m: 80.0,
                    range_sigma_m: 0.02,
                    range_resolution_m: 0.0,
                    dropout: 0.01,
                    far_dropout: 0.05,
                    mixed_pixel: 0.5,
                }
            }
            SensorPreset::IbeoLuxX5 => {
                let step = 0.25f64.to_radians();
                let beams = 440; // 110° / 0.25°
                let mount = |x: f64, y: f64, yaw_deg: f64| Head {
                    robot_from_head: Pose2::new(x, y, yaw_deg.to_radians()),
                    height_m: 0.5,
                    elevation_rad: 0.4f64.to_radians(),
                    first_bearing_rad: 55f64.to_radians(),
                    step_rad: -step,
                    beams,
                    // The mirror turns once per 80 ms; 0.25° of it takes 55.6 µs.
                    beam_dt_s: 0.08 * 0.25 / 360.0,
                };
                SensorConfig {
                    preset,
                    rate_hz: 12.5,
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
                        increment_rad: step,
                        count: 1440,
                    },
                    range_min_m: 0.3,
                    range_max_m: 80.0,
                    range_sigma_m: 0.04,
                    range_resolution_m: 0.04,
                    dropout: 0.01,
                    far_dropout: 0.10,
                    mixed_pixel: 0.6,
                }
            }
        }
    }

    /// Checks a (possibly edited) configuration once.
    pub fn new(cfg: SensorConfig) -> Result<SensorConfig> {
        check_range("rate_hz", cfg.rate_hz, 0.1, 1000.0)?;
        check_range("range_min_m", cfg.range_min_m, 0.0, 1000.0)?;
        check_range("range_max_m", cfg.range_max_m, cfg.range_min_m + 0.1, 1000.0)?;
        check_range("range_sigma_m", cfg.range_sigma_m, 0.0, 1.0)?;
        check_range("range_resolution_m", cfg.range_resolution_m, 0.0, 1.0)?;
        for (f, p) in [("dropout", cfg.dropout), ("far_dropout", cfg.far_dropout), ("mixed_pixel", cfg.mixed_pixel)] {
            check_range(f, p, 0.0, 1.0)?;
        }
        if cfg.heads.is_empty() {
            return Err(Error::Invalid { field: "heads", value: 0.0, why: "a sensor needs a head".into() });
        }
        for h in &cfg.heads {
            check_range("beams", h.beams as f64, 1.0, 100_000.0)?;
            check_range("height_m", h.height_m, 0.05, 10.0)?;
            let sweep = h.beams as f64 * h.beam_dt_s;
            check_range("beam_dt_s", sweep, 0.0, 1.0 / cfg.rate_hz + 1e-9)?;
        }
        if matches!(cfg.layout, Layout::Native { .. }) && cfg.heads.len() != 1 {
            return Err(Error::Invalid { field: "layout", value: cfg.heads.len() as f64, why: "a native layout has one head".into() });
        }
        Ok(cfg)
    }

    /// Beams in the output scan.
    pub fn output_beams(&self) -> usize {
        match &self.layout {
            Layout::Native { .. } => self.heads[0].beams,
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
        assert!((h.heads[0].step_rad.abs().to_degrees() - 0.09).abs() < 1e-12);
        assert!((h.heads[0].beams as f64 * h.heads[0].beam_dt_s - 0.1).abs() < 1e-12);
        let i = SensorConfig::new(SensorConfig::preset(SensorPreset::IbeoLuxX5)).unwrap();
        assert_eq!(i.heads.len(), 5);
        assert_eq!(i.output_beams(), 1440);
        assert_eq!(i.rate_hz, 12.5);
        assert_eq!("ibeo-lux-x5".parse::<SensorPreset>().unwrap(), SensorPreset::IbeoLuxX5);
        let err = "lidar".parse::<SensorPreset>().unwrap_err().to_string();
        assert!(err.contains("unknown sensor `lidar`") && err.contains("hdl64-cut"), "{err}");
        let bad = SensorConfig { range_max_m: 0.5, ..h };
        assert!(SensorConfig::new(bad).is_err());
    }
}
