//! The calibration figure of a correction's spread (docs/design.md §3, "Uncertainty"): per
//! component, the mean |error| left in the corrected frames of each quantile bin of the
//! predicted spread against the bin's mean spread, one line per dataset, its Spearman
//! correlation in the legend. A spread that ranks the errors rises from left to right; a flat
//! line predicts nothing. Along-track in centimetres, heading in degrees. `slamcorr eval --plot`
//! draws it with `--spread`.

use crate::figures::{draw_axes, draw_err, draw_legend, encode_png, line_mark, register_font, COLORS, FAMILY};
use crate::{Error, Result};
use plotters::prelude::*;
use slamcorr_geom::units::{CM_PER_M, DEG_PER_RAD};
use slamcorr_metrics::{Calibration, SpreadCalibration};

/// Two panels (lin in cm, rot in degrees), one line per named dataset, in order.
pub fn spread_figure(title: &str, datasets: &[(&str, &SpreadCalibration)]) -> Result<Vec<u8>> {
    register_font();
    if datasets.iter().all(|(_, c)| c.lin_m.bins.is_empty()) {
        return Err(Error::Empty { title: title.to_string() });
    }
    let (panel_w, height) = (700u32, 600u32);
    let width = 2 * panel_w;
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        let root = root.titled(title, (FAMILY, 28)).map_err(draw_err(title))?;
        let areas = root.split_evenly((1, 2));
        let lin: Vec<(&str, &Calibration)> = datasets.iter().map(|(n, c)| (*n, &c.lin_m)).collect();
        let rot: Vec<(&str, &Calibration)> = datasets.iter().map(|(n, c)| (*n, &c.rot_rad)).collect();
        draw_panel(title, "along-track", "cm", CM_PER_M, &lin, &areas[0])?;
        draw_panel(title, "heading", "deg", DEG_PER_RAD, &rot, &areas[1])?;
        root.present().map_err(draw_err(title))?;
    }
    encode_png(title, &rgb, width, height)
}

fn draw_panel(
    title: &str,
    what: &str,
    unit: &str,
    scale: f64,
    datasets: &[(&str, &Calibration)],
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
) -> Result<()> {
    let points = |c: &Calibration| -> Vec<(f64, f64)> {
        c.bins.iter().map(|b| (b.mean_spread * scale, b.mean_abs_error * scale)).collect()
    };
    let all: Vec<(f64, f64)> = datasets.iter().flat_map(|(_, c)| points(c)).collect();
    let x1 = all.iter().map(|p| p.0).fold(0.0, f64::max) * 1.08 + 1e-12;
    let y1 = all.iter().map(|p| p.1).fold(0.0, f64::max) * 1.15 + 1e-12;
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{what}: |error| by spread bin"), (FAMILY, 22))
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..x1, 0.0..y1)
        .map_err(draw_err(title))?;
    let (x_desc, y_desc) =
        (format!("mean ensemble spread of the bin ({unit})"), format!("mean |error| of the corrected frames ({unit})"));
    draw_axes(&mut chart, title, &x_desc, &y_desc, (15, 17))?;
    for (i, (name, c)) in datasets.iter().enumerate() {
        // The series colours after the ground truth's black.
        let color = COLORS[(i + 1) % COLORS.len()];
        let rho = c.spearman.map_or_else(|| "n/a".to_string(), |r| format!("{r:+.2}"));
        chart
            .draw_series(LineSeries::new(points(c), color.stroke_width(2)))
            .map_err(draw_err(title))?
            .label(format!("{name} (Spearman {rho})"))
            .legend(line_mark(color));
        chart.draw_series(points(c).into_iter().map(|p| Circle::new(p, 4, color.filled()))).map_err(draw_err(title))?;
    }
    draw_legend(&mut chart, title, 16, SeriesLabelPosition::LowerRight)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::test_png::decode;
    use slamcorr_metrics::CalibrationBin;

    fn calibration(slope: f64) -> SpreadCalibration {
        let bins = |unit: f64| Calibration {
            spearman: Some(0.5),
            bins: (1..=10)
                .map(|i| CalibrationBin {
                    mean_spread: unit * i as f64,
                    mean_abs_error: unit * (1.0 + slope * i as f64),
                    count: 100,
                })
                .collect(),
        };
        SpreadCalibration { frames: 1000, lin_m: bins(1e-3), rot_rad: bins(1e-5) }
    }

    #[test]
    fn one_line_per_dataset_in_both_panels() {
        const RED: [u8; 3] = [214, 39, 40];
        const BLUE: [u8; 3] = [31, 119, 180];
        let (a, b) = (calibration(1.0), calibration(0.0));
        let img = decode(&spread_figure("t", &[("KITTI 08", &a), ("KITTI 09", &b)]).unwrap());
        assert_eq!((img.width, img.height), (1400, 600));
        for panel in [0..700, 700..1400] {
            assert!(img.count(RED, 0, panel.clone()) > 300, "first dataset in {panel:?}");
            assert!(img.count(BLUE, 0, panel.clone()) > 300, "second dataset in {panel:?}");
        }
        // The rising line (error grows with the spread) climbs: its red pixels reach rows near
        // the top of the plot, the flat one's stay in a band.
        let rows_of = |color: [u8; 3]| img.rows_with(color, 0, 80..650);
        let (red_rows, blue_rows) = (rows_of(RED), rows_of(BLUE));
        assert!(red_rows > 3 * blue_rows, "rising line {red_rows} rows, flat line {blue_rows} rows");
        let img = decode(&spread_figure("t", &[("KITTI 08", &a)]).unwrap());
        assert_eq!(img.count(BLUE, 0, 0..img.width), 0, "one dataset, one colour");
        let empty = SpreadCalibration {
            frames: 0,
            lin_m: Calibration { spearman: None, bins: vec![] },
            rot_rad: Calibration { spearman: None, bins: vec![] },
        };
        assert!(matches!(spread_figure("t", &[("e", &empty)]), Err(Error::Empty { .. })));
        assert!(matches!(spread_figure("t", &[]), Err(Error::Empty { .. })));
    }
}
