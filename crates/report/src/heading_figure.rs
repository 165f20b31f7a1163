//! The accumulated heading of a correction (docs/design.md §7.2): against the frame index, the
//! SLAM's accumulated heading error `Σ ε_θ` (what a perfect correction adds up to) and, for each
//! corrected estimate, the heading it applied `Σ (ε_θ − ε′_θ)` (its frame errors `ε′`). A module
//! that follows the first line removes the drift; one that departs from it adds heading the
//! trajectory then carries, whatever its frame-level NRMSE. Degrees.

use crate::figures::{draw_axes, draw_err, draw_legend, encode_png, line_mark, register_font, COLORS, FAMILY};
use crate::{Error, Result};
use plotters::prelude::*;
use slamcorr_geom::units::DEG_PER_RAD;
use slamcorr_metrics::FrameErrors;

/// Cumulative sums, in degrees, of the heading series.
fn cumulative_deg(values: impl Iterator<Item = f64>) -> Vec<f64> {
    values
        .scan(0.0, |sum, v| {
            *sum += v * DEG_PER_RAD;
            Some(*sum)
        })
        .collect()
}

/// The curves of the figure: the SLAM's accumulated heading error, then what each corrected
/// estimate applied (frames paired by index; every estimate must have the SLAM's frames).
pub fn heading_curves(raw: &FrameErrors, corrected: &[(&str, &FrameErrors)]) -> Result<Vec<(String, Vec<f64>)>> {
    let e_raw = raw.rot_rad();
    let mut curves = vec![("SLAM's accumulated heading error".to_string(), cumulative_deg(e_raw.iter().copied()))];
    for (name, c) in corrected {
        let e = c.rot_rad();
        if e.len() != e_raw.len() {
            return Err(Error::Empty { title: format!("{name}: {} frames, the SLAM has {}", e.len(), e_raw.len()) });
        }
        curves.push((format!("applied by {name}"), cumulative_deg(e_raw.iter().zip(&e).map(|(a, b)| a - b))));
    }
    Ok(curves)
}

/// One panel: accumulated heading (°) against the frame, the SLAM's error in black.
pub fn heading_figure(title: &str, raw: &FrameErrors, corrected: &[(&str, &FrameErrors)]) -> Result<Vec<u8>> {
    register_font();
    let curves = heading_curves(raw, corrected)?;
    let frames = curves[0].1.len();
    if frames == 0 {
        return Err(Error::Empty { title: title.to_string() });
    }
    let values = curves.iter().flat_map(|c| c.1.iter().copied()).filter(|v| v.is_finite());
    let (lo, hi) = values.fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let pad = 0.08 * (hi - lo).max(1e-3);
    let (width, height) = (1100u32, 650u32);
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 26))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(85)
            .build_cartesian_2d(0.0..frames as f64, (lo - pad)..(hi + pad))
            .map_err(draw_err(title))?;
        draw_axes(&mut chart, title, "frame", "accumulated heading (°)", (16, 18))?;
        for (i, (name, ys)) in curves.iter().enumerate() {
            // Black for the SLAM's error, then the estimates' colours after red (the SLAM's in
            // the other figures).
            let color = if i == 0 { COLORS[0] } else { COLORS[(i + 1) % COLORS.len()] };
            let points = ys.iter().enumerate().map(|(t, &y)| ((t + 1) as f64, y));
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(if i == 0 { 3 } else { 2 })))
                .map_err(draw_err(title))?
                .label(name.clone())
                .legend(line_mark(color));
        }
        draw_legend(&mut chart, title, 16, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(draw_err(title))?;
    }
    encode_png(title, &rgb, width, height)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::test_png::decode;
    use slamcorr_geom::{Pose2, Trajectory};

    /// Frame errors of `steps` (heading per frame, rad) against a reference that drives 1 m
    /// straight each frame.
    fn errors(turns: &[f64]) -> FrameErrors {
        let reference = Trajectory::from_poses((0..=turns.len()).map(|i| Pose2::new(i as f64, 0.0, 0.0)).collect());
        let mut p = Pose2::identity();
        let mut poses = vec![p];
        for &t in turns {
            p = p.compose(&Pose2::new(1.0, 0.0, t));
            poses.push(p);
        }
        slamcorr_metrics::frame_errors(&reference, &Trajectory::from_poses(poses)).unwrap()
    }

    #[test]
    fn curves_add_up_the_error_and_what_each_correction_applied() {
        // The SLAM turns 0.01 rad a frame on a straight road: its frame heading errors are
        // −0.01 rad each (ε = δ ⊖ δ̂), −0.573° per frame accumulated. A perfect module leaves
        // none; a half one leaves half.
        let raw = errors(&[0.01; 4]);
        let perfect = errors(&[0.0; 4]);
        let half = errors(&[0.005; 4]);
        let curves = heading_curves(&raw, &[("perfect", &perfect), ("half", &half)]).unwrap();
        let deg = 0.01f64.to_degrees();
        let want = |k: f64| (1..=4).map(|t| k * t as f64 * deg).collect::<Vec<_>>();
        for (got, want) in [(&curves[0].1, want(-1.0)), (&curves[1].1, want(-1.0)), (&curves[2].1, want(-0.5))] {
            assert_eq!(got.len(), 4);
            for (g, w) in got.iter().zip(&want) {
                assert!((g - w).abs() < 1e-9, "{got:?} vs {want:?}");
            }
        }
        assert_eq!(curves[2].0, "applied by half");
        let short = errors(&[0.0; 3]);
        assert!(heading_curves(&raw, &[("short", &short)]).is_err(), "frames must pair");
    }

    #[test]
    fn the_figure_draws_the_slam_curve_in_black_and_each_estimate_in_colour() {
        let raw = errors(&[0.01; 50]);
        let half = errors(&[0.005; 50]);
        let img = decode(&heading_figure("test", &raw, &[("half", &half)]).unwrap());
        assert_eq!((img.width, img.height), (1100, 650));
        let plot = 120..1080;
        // Lines of 3 px (black) and 2 px (blue) over ~960 columns; the legend adds a few.
        let blue = img.count([31, 119, 180], 10, plot.clone());
        assert!(blue > 900, "the estimate's curve: {blue} blue pixels");
        assert!(img.count([0, 0, 0], 10, plot) > 2000, "the SLAM's curve and the axes");
    }
}
