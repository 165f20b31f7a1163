//! The paper's Figure 7 analogue: histograms of the per-frame errors (docs/design.md §3, eq. 1–2) of one
//! or more estimates of the same track (the raw SLAM beside its corrections), along-track in
//! centimetres and heading in degrees. `slamcorr eval --plot` and the experiment both draw it here.

use crate::figures::{histogram_figure, HistogramPanel, HistogramSeries};
use crate::Result;
use slamcorr_geom::units::{CM_PER_M, DEG_PER_RAD};
use slamcorr_metrics::FrameErrors;

/// Two panels (`ε_d` in cm, `ε_θ` in degrees), one distribution per named estimate, in order.
pub fn frame_error_figure(title: &str, estimates: &[(&str, &FrameErrors)]) -> Result<Vec<u8>> {
    let panel = |name: &str, x_label: &str, pick: fn(&FrameErrors) -> Vec<f64>, scale: f64| HistogramPanel {
        title: name.to_string(),
        x_label: x_label.to_string(),
        series: estimates
            .iter()
            .map(|(n, e)| HistogramSeries { name: n.to_string(), values: pick(e).iter().map(|v| v * scale).collect() })
            .collect(),
    };
    let panels = [
        panel(
            "along-track error ε_d",
            "ε_d (cm); the 1 % tails are folded into the end bins",
            FrameErrors::lin_m,
            CM_PER_M,
        ),
        panel(
            "heading error ε_θ",
            "ε_θ (deg); the 1 % tails are folded into the end bins",
            FrameErrors::rot_rad,
            DEG_PER_RAD,
        ),
    ];
    histogram_figure(title, &panels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::test_png::{decode, tint};
    use slamcorr_geom::Pose2;

    fn errors(scale: f64) -> FrameErrors {
        let e = |i: usize| {
            Pose2::new(scale * 0.02 * ((i as f64) * 0.37).sin(), 0.0, scale * 1e-3 * ((i as f64) * 0.7).cos())
        };
        FrameErrors { errors: (0..400).map(e).collect() }
    }

    #[test]
    fn raw_and_corrected_in_both_panels() {
        let (raw, corrected) = (errors(1.0), errors(0.5));
        let img = decode(&frame_error_figure("t", &[("SLAM", &raw), ("corrected", &corrected)]).unwrap());
        assert_eq!((img.width, img.height), (1400, 600));
        let (red, blue) = (tint([214, 39, 40], 0.35), tint([31, 119, 180], 0.35));
        for panel in [0..700, 700..1400] {
            assert!(img.count(red, 3, panel.clone()) > 2000, "raw bars in {panel:?}");
            assert!(img.count(blue, 3, panel.clone()) > 2000, "corrected bars in {panel:?}");
        }
        let img = decode(&frame_error_figure("t", &[("SLAM", &raw)]).unwrap());
        assert_eq!(img.count(blue, 3, 0..img.width), 0, "one estimate, one colour");
        assert!(frame_error_figure("t", &[]).is_err(), "nothing to draw is an error");
    }
}
