//! The spread file of `slamcorr correct --spread` (docs/design.md §8): the ensemble spread of the
//! correction of each corrected frame, the uncertainty the model gives beside its prediction
//! (docs/design.md §6). Text, one line per corrected frame:
//!
//! ```text
//! # stamp_s spread_x_m spread_y_m spread_theta_rad
//! 0.3 0.0021 0 0.00043
//! ```
//!
//! - `stamp_s`: the frame's timestamp as in the corrected trajectory (for a KITTI file without a
//!   times file, its index), strictly increasing;
//! - `spread_x_m`, `spread_y_m`, `spread_theta_rad`: the population standard deviation of the
//!   members' predicted correction along the frame's displacement axes, as the model outputs it:
//!   x is the along-track component (the frame errors' `lin`), y the lateral one (0 for a
//!   two-output model), θ the heading (`rot`). The components stay apart rather than folded into
//!   one `hypot(x, y)`: the frame error they describe has the same three parts, scored apart
//!   (docs/design.md §3), and a norm would mix the lateral spread of a three-output model into
//!   the along-track one. A baseline model (bias, ridge) writes 0.
//!
//! Frames that are not corrected (those before the model's inputs exist) have no line: they have
//! no prediction, and a 0 would read as a certain one. Each value is finite, ≥ 0 and bounded
//! ([`crate::bounds`]); a file without a line is an error. Numbers are written in shortest
//! round-trip form, so reading gives back the same bits.

use crate::text::{check_increasing, rows};
use crate::{atomic, Error, Result};
use std::path::Path;

const FIELDS: [&str; 4] = ["stamp_s", "spread_x_m", "spread_y_m", "spread_theta_rad"];

/// The spread of one corrected frame's correction (docs/design.md §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSpread {
    pub stamp_s: f64,
    /// Along-track (the displacement's x), metres.
    pub x_m: f64,
    /// Lateral (the displacement's y), metres.
    pub y_m: f64,
    /// Heading, radians.
    pub theta_rad: f64,
}

pub fn read_spread(path: &Path) -> Result<Vec<FrameSpread>> {
    parse_spread(&crate::read_text(path)?, path)
}

pub fn parse_spread(text: &str, path: &Path) -> Result<Vec<FrameSpread>> {
    let (mut out, mut lines) = (Vec::new(), Vec::new());
    for row in rows(text, None) {
        let v = row.numbers(path, &FIELDS)?;
        let plausible = (|| {
            crate::bounds::check_stamp(v[0])?;
            for (i, max) in
                [(1, crate::bounds::MAX_ABS_M), (2, crate::bounds::MAX_ABS_M), (3, crate::bounds::MAX_ABS_RAD)]
            {
                // Finite already (`numbers`).
                if v[i] < 0.0 {
                    return Err(format!("field {} ({}): {} is negative; a spread is ≥ 0", i + 1, FIELDS[i], v[i]));
                }
                if v[i] > max {
                    return Err(format!("field {} ({}): {:e} is out of range (≤ {max:e})", i + 1, FIELDS[i], v[i]));
                }
            }
            Ok(())
        })();
        plausible.map_err(|msg| Error::line(path, row.line, msg))?;
        out.push(FrameSpread { stamp_s: v[0], x_m: v[1], y_m: v[2], theta_rad: v[3] });
        lines.push(row.line);
    }
    if out.is_empty() {
        return Err(Error::file(path, "no frames: the spread file is empty"));
    }
    let stamps: Vec<f64> = out.iter().map(|s| s.stamp_s).collect();
    check_increasing(path, &stamps, &lines)?;
    Ok(out)
}

/// Writes `spreads` with the header comment (complete or absent).
pub fn write_spread(path: &Path, spreads: &[FrameSpread]) -> Result<()> {
    atomic::write_atomic(path, |w| format_spread(w, spreads))
}

/// The file's text, as [`write_spread`] writes it.
pub fn format_spread(w: &mut dyn std::io::Write, spreads: &[FrameSpread]) -> std::io::Result<()> {
    writeln!(w, "# {}", FIELDS.join(" "))?;
    for s in spreads {
        writeln!(w, "{} {} {} {}", s.stamp_s, s.x_m, s.y_m, s.theta_rad)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text_of(spreads: &[FrameSpread]) -> String {
        let mut buf = Vec::new();
        format_spread(&mut buf, spreads).unwrap();
        String::from_utf8(buf).unwrap()
    }

    fn err(text: &str) -> String {
        parse_spread(text, Path::new("s.txt")).unwrap_err().to_string()
    }

    #[test]
    fn round_trip_is_exact_through_a_file() {
        let spreads = vec![
            FrameSpread { stamp_s: 7.0, x_m: 0.0021, y_m: 0.0, theta_rad: 1.0 / 3.0 * 1e-3 },
            FrameSpread { stamp_s: 1.3e9 + 0.1, x_m: 1e-17, y_m: 0.5, theta_rad: 0.0 },
        ];
        let text = text_of(&spreads);
        assert_eq!(text.lines().next(), Some("# stamp_s spread_x_m spread_y_m spread_theta_rad"));
        assert_eq!(text.lines().nth(1), Some("7 0.0021 0 0.0003333333333333333"));
        let path = std::env::temp_dir().join(format!("slamcorr-io-spread-{}.txt", std::process::id()));
        write_spread(&path, &spreads).unwrap();
        let back = read_spread(&path);
        let _ = std::fs::remove_file(&path);
        assert_eq!(back.unwrap(), spreads, "the same bits back");
    }

    #[test]
    fn bad_input_names_the_file_line_and_field() {
        assert_eq!(
            err("1 0 0 0\n2 0.1 0\n"),
            "s.txt:2: expected 4 fields (stamp_s spread_x_m spread_y_m spread_theta_rad), found 3"
        );
        assert_eq!(err("# c\n1 0 x 0\n"), "s.txt:2: field 3 (spread_y_m): not a number: \"x\"");
        assert_eq!(err("1 0 0 nan\n"), "s.txt:1: field 4 (spread_theta_rad): not a finite number: \"nan\"");
        assert_eq!(err("1 -0.1 0 0\n"), "s.txt:1: field 2 (spread_x_m): -0.1 is negative; a spread is ≥ 0");
        assert_eq!(err("1 1e300 0 0\n"), "s.txt:1: field 2 (spread_x_m): 1e300 is out of range (≤ 1e7)");
        assert!(err("1 0 0 0\n1 0 0 0\n").starts_with("s.txt:2: timestamp 1 duplicate"));
        assert!(err("2 0 0 0\n1 0 0 0\n").starts_with("s.txt:2: timestamp 1 out of order"));
        assert_eq!(err("# only a header\n"), "s.txt: no frames: the spread file is empty");
        assert_eq!(err(""), "s.txt: no frames: the spread file is empty");
    }
}
