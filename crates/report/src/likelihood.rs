//! The paper's Figure 3 analogue: the SLAM's likelihood over its candidate positions at the best
//! heading, one panel per frame (e.g. a distinctive and an ambiguous one), as PNG bytes.

use crate::figures::{draw_axes, draw_err, encode_png, register_font, FAMILY};
use crate::{Error, Result};
use plotters::prelude::*;

/// One frame: the probability of each candidate position (offsets in metres from the predicted
/// pose) at the frame's best heading.
#[derive(Clone, Debug)]
pub struct LikelihoodPanel {
    pub title: String,
    /// `(dx_m, dy_m, probability)` per candidate position.
    pub cells: Vec<(f64, f64, f64)>,
    /// Spacing of the positions, metres (the cell size drawn).
    pub step_m: f64,
}

/// Side-by-side panels; each position is a square shaded by its probability (white 0 → dark
/// blue at the panel's sum), labelled with the value.
pub fn likelihood_figure(title: &str, panels: &[LikelihoodPanel]) -> Result<Vec<u8>> {
    register_font();
    if panels.is_empty() || panels.iter().any(|p| p.cells.is_empty() || p.step_m.is_nan() || p.step_m <= 0.0) {
        return Err(Error::Empty { title: title.to_string() });
    }
    let (panel_w, height) = (560u32, 600u32);
    let width = panel_w * panels.len() as u32;
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        let root = root.titled(title, (FAMILY, 26)).map_err(draw_err(title))?;
        let areas = root.split_evenly((1, panels.len()));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            let r = panel.cells.iter().map(|c| c.0.abs().max(c.1.abs())).fold(0.0, f64::max) + panel.step_m;
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FAMILY, 20))
                .margin(15)
                .x_label_area_size(55)
                .y_label_area_size(70)
                .build_cartesian_2d(-r..r, -r..r)
                .map_err(draw_err(title))?;
            draw_axes(&mut chart, title, "x offset (m, map frame)", "y offset (m, map frame)", (15, 17))?;
            let h = 0.5 * panel.step_m * 0.95;
            let shade = |p: f64| {
                let f = p.clamp(0.0, 1.0);
                RGBColor((255.0 - 224.0 * f) as u8, (255.0 - 136.0 * f) as u8, (255.0 - 75.0 * f) as u8)
            };
            chart
                .draw_series(
                    panel
                        .cells
                        .iter()
                        .map(|&(x, y, p)| Rectangle::new([(x - h, y - h), (x + h, y + h)], shade(p).filled())),
                )
                .map_err(draw_err(title))?;
            chart
                .draw_series(
                    panel
                        .cells
                        .iter()
                        .map(|&(x, y, _)| Rectangle::new([(x - h, y - h), (x + h, y + h)], BLACK.stroke_width(1))),
                )
                .map_err(draw_err(title))?;
            chart
                .draw_series(panel.cells.iter().map(|&(x, y, p)| {
                    let color = if p > 0.5 { WHITE } else { BLACK };
                    Text::new(format!("{p:.3}"), (x - 0.6 * h, y), (FAMILY, 15).into_font().color(&color))
                }))
                .map_err(draw_err(title))?;
        }
        root.present().map_err(draw_err(title))?;
    }
    encode_png(title, &rgb, width, height)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_one_panel_per_frame_and_rejects_empty_ones() {
        let cells = |peak: f64| {
            (-2..=2)
                .flat_map(|i| (-2..=2).map(move |j| (i, j)))
                .filter(|(i, j): &(i32, i32)| i.abs() + j.abs() <= 2)
                .map(|(i, j)| {
                    (0.05 * i as f64, 0.05 * j as f64, if i == 0 && j == 0 { peak } else { (1.0 - peak) / 12.0 })
                })
                .collect::<Vec<_>>()
        };
        let panels = [
            LikelihoodPanel { title: "distinctive".into(), cells: cells(0.9), step_m: 0.05 },
            LikelihoodPanel { title: "ambiguous".into(), cells: cells(0.1), step_m: 0.05 },
        ];
        let img = crate::figures::test_png::decode(&likelihood_figure("Figure 3", &panels).unwrap());
        assert_eq!((img.width, img.height), (1120, 600));
        // Shades: p = 0.9 → (255 − 224·0.9, 255 − 136·0.9, 255 − 75·0.9) = (53, 132, 187), the
        // distinctive panel's peak; p = 0.1 → (232, 241, 247), the ambiguous panel's peak; the
        // other cells (p = 0.1/12 and 0.9/12) are nearly white.
        let (left, right) = (0..560, 560..1120);
        let (dark, pale) = ([53, 132, 187], [232, 241, 247]);
        assert!(img.count(dark, 0, left.clone()) > 500, "the distinctive peak is dark");
        assert_eq!(img.count(dark, 0, right.clone()), 0, "no dark cell in the ambiguous panel");
        assert!(img.count(pale, 0, right) > 500, "the ambiguous peak is pale");
        assert_eq!(img.count(pale, 0, left), 0);
        assert!(matches!(likelihood_figure("e", &[]), Err(Error::Empty { .. })));
        let empty = LikelihoodPanel { title: "x".into(), cells: vec![], step_m: 0.05 };
        assert!(matches!(likelihood_figure("e", &[empty]), Err(Error::Empty { .. })));
    }
}
