//! The two unit factors of the reports (docs/design.md §3: SI inside, centimetres and degrees only in
//! tables and figures). Everything that shows a metre as centimetres or a radian as degrees
//! multiplies by these, so a printed number is the same wherever it appears.
//!
//! ```
//! use slamcorr_geom::units::{CM_PER_M, DEG_PER_RAD};
//!
//! assert_eq!(0.0305 * CM_PER_M, 3.05);
//! assert_eq!(std::f64::consts::PI * DEG_PER_RAD, 180.0);
//! assert_eq!(0.25f64 * DEG_PER_RAD, 0.25f64.to_degrees()); // the same bits as std's conversion
//! ```

/// Centimetres per metre.
pub const CM_PER_M: f64 = 100.0;

/// Degrees per radian (`f64::to_degrees` multiplies by the same constant).
pub const DEG_PER_RAD: f64 = 180.0 / std::f64::consts::PI;
