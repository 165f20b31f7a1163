//! Trajectory overlays (paper Figures 5/6) and error histograms (paper Figure 7), as PNG bytes.

use crate::{Error, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::sync::Once;

const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
pub(crate) const FAMILY: &str = "sans-serif";

/// Series colours in order: ground truth, raw estimate, corrected, then others.
pub(crate) const COLORS: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is a fixed asset; failing to parse it is a build defect, not user input.
        assert!(
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok(),
            "embedded DejaVu Sans must parse"
        );
    });
}

/// One path of a trajectory figure: `(x, y)` in metres.
#[derive(Clone, Debug)]
pub struct PathSeries {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// One distribution of a histogram panel.
#[derive(Clone, Debug)]
pub struct HistogramSeries {
    pub name: String,
    pub values: Vec<f64>,
}

/// One panel: a quantity (`x_label`, with its unit) and the distributions to overlay.
#[derive(Clone, Debug)]
pub struct HistogramPanel {
    pub title: String,
    pub x_label: String,
    pub series: Vec<HistogramSeries>,
}

pub(crate) fn draw_err<E: std::fmt::Debug>(title: &str) -> impl Fn(E) -> Error + '_ {
    move |e| Error::Draw { title: title.to_string(), msg: format!("{e:?}") }
}

pub(crate) fn encode_png(title: &str, rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(draw_err(title))?;
    writer.write_image_data(rgb).map_err(draw_err(title))?;
    writer.finish().map_err(draw_err(title))?;
    Ok(out)
}

/// The charts of this crate: f64 axes drawn into an in-memory RGB buffer.
pub(crate) type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The mesh with its axis descriptions; `sizes` are the tick labels' and the descriptions' points.
pub(crate) fn draw_axes(chart: &mut Chart, title: &str, x_desc: &str, y_desc: &str, sizes: (u32, u32)) -> Result<()> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FAMILY, sizes.0))
        .axis_desc_style((FAMILY, sizes.1))
        .draw()
        .map_err(draw_err(title))
}

/// The series names in a framed, nearly opaque white box.
pub(crate) fn draw_legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    title: &str,
    font_size: u32,
    position: SeriesLabelPosition,
) -> Result<()> {
    chart
        .configure_series_labels()
        .label_font((FAMILY, font_size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(position)
        .draw()
        .map_err(draw_err(title))
}

/// A line series' legend mark: a short thick stroke of its colour.
pub(crate) fn line_mark(color: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
}

/// Padded range of values, never empty.
fn padded_range(lo: f64, hi: f64, pad_frac: f64) -> (f64, f64) {
    let span = (hi - lo).max(1e-9);
    (lo - pad_frac * span, hi + pad_frac * span)
}

/// Paths over a metric plane with equal scale on both axes (a metre is a metre either way).
pub fn path_figure(title: &str, series: &[PathSeries]) -> Result<Vec<u8>> {
    register_font();
    let points = series.iter().flat_map(|s| s.points.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in points {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x0 > x1 {
        return Err(Error::Empty { title: title.to_string() });
    }
    let (width, height) = (1000u32, 900u32);
    // Plot area after caption, label areas and margins (set below), to equalise the scales.
    let (area_w, area_h) = (f64::from(width - 90 - 40), f64::from(height - 60 - 60 - 40));
    let (mut x0, mut x1) = padded_range(x0, x1, 0.04);
    let (mut y0, mut y1) = padded_range(y0, y1, 0.04);
    let m_per_px = ((x1 - x0) / area_w).max((y1 - y0) / area_h);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (x0, x1) = (cx - 0.5 * m_per_px * area_w, cx + 0.5 * m_per_px * area_w);
    (y0, y1) = (cy - 0.5 * m_per_px * area_h, cy + 0.5 * m_per_px * area_h);

    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FAMILY, 28))
            .margin(20)
            .x_label_area_size(60)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_err(title))?;
        draw_axes(&mut chart, title, "x (m)", "y (m)", (16, 18))?;
        for (i, s) in series.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let style = ShapeStyle::from(&color).stroke_width(if i == 0 { 3 } else { 2 });
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(draw_err(title))?
                .label(s.name.clone())
                .legend(line_mark(color));
        }
        draw_legend(&mut chart, title, 18, SeriesLabelPosition::UpperLeft)?;
        root.present().map_err(draw_err(title))?;
    }
    encode_png(title, &rgb, width, height)
}

/// Side-by-side histograms, one panel per quantity, distributions overlaid as outlined bars
/// normalised to a fraction of frames (so series of different lengths compare).
pub fn histogram_figure(title: &str, panels: &[HistogramPanel]) -> Result<Vec<u8>> {
    register_font();
    if panels.is_empty() {
        return Err(Error::Empty { title: title.to_string() });
    }
    let (panel_w, height) = (700u32, 600u32);
    let width = panel_w * panels.len() as u32;
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        let root = root.titled(title, (FAMILY, 28)).map_err(draw_err(title))?;
        let areas = root.split_evenly((1, panels.len()));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_histogram_panel(title, panel, area)?;
        }
        root.present().map_err(draw_err(title))?;
    }
    encode_png(title, &rgb, width, height)
}

fn draw_histogram_panel(
    title: &str,
    panel: &HistogramPanel,
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
) -> Result<()> {
    const BINS: usize = 60;
    // Robust range: the 0.5 … 99.5 % quantiles over all series, so one outlier does not squash
    // the bulk of the distribution into a single bin.
    let mut all: Vec<f64> =
        panel.series.iter().flat_map(|s| s.values.iter().copied()).filter(|v| v.is_finite()).collect();
    if all.is_empty() {
        return Err(Error::Empty { title: format!("{title}: {}", panel.title) });
    }
    all.sort_by(f64::total_cmp);
    let q = |f: f64| all[((all.len() - 1) as f64 * f).round() as usize];
    let (lo, hi) = padded_range(q(0.005), q(0.995), 0.02);
    let bin_w = (hi - lo) / BINS as f64;
    let fractions: Vec<Vec<f64>> = panel
        .series
        .iter()
        .map(|s| {
            let mut counts = vec![0usize; BINS];
            for &v in s.values.iter().filter(|v| v.is_finite()) {
                let b = ((v - lo) / bin_w).floor().clamp(0.0, (BINS - 1) as f64) as usize;
                counts[b] += 1;
            }
            let n = s.values.len().max(1) as f64;
            counts.iter().map(|&c| c as f64 / n).collect()
        })
        .collect();
    let top = fractions.iter().flatten().copied().fold(0.0, f64::max) * 1.1 + 1e-12;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FAMILY, 22))
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(80)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(draw_err(title))?;
    draw_axes(&mut chart, title, &panel.x_label, "fraction of frames", (15, 17))?;
    for (i, (s, frac)) in panel.series.iter().zip(&fractions).enumerate() {
        // Skip the ground-truth colour: histograms show estimates only.
        let color = COLORS[(i + 1) % COLORS.len()];
        let bars = frac.iter().enumerate().map(move |(b, &f)| {
            let x = lo + b as f64 * bin_w;
            Rectangle::new([(x, 0.0), (x + bin_w, f)], color.mix(0.35).filled())
        });
        chart
            .draw_series(bars)
            .map_err(draw_err(title))?
            .label(format!("{} (n = {})", s.name, s.values.len()))
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], color.mix(0.6).filled()));
    }
    draw_legend(&mut chart, title, 16, SeriesLabelPosition::MiddleRight)
}

/// PNG decoding and pixel counting for the figure tests of this crate.
#[cfg(test)]
pub(crate) mod test_png {
    /// An RGB image decoded from PNG bytes.
    pub struct Image {
        pub width: u32,
        pub height: u32,
        rgb: Vec<u8>,
    }

    pub fn decode(png_bytes: &[u8]) -> Image {
        let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        Image { width: info.width, height: info.height, rgb: buf }
    }

    /// `color` drawn at opacity `alpha` over white, as plotters blends it (to ±3 per channel).
    pub fn tint(color: [u8; 3], alpha: f64) -> [u8; 3] {
        color.map(|c| (255.0 - (255.0 - c as f64) * alpha) as u8)
    }

    impl Image {
        fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
            let i = 3 * (y * self.width + x) as usize;
            [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
        }

        /// Pixels within ±`tol` of `color` per channel in columns `xs`.
        pub fn count(&self, color: [u8; 3], tol: u8, xs: std::ops::Range<u32>) -> usize {
            self.columns_with(color, tol, xs).iter().sum()
        }

        /// Per column of `xs`, the pixels within ±`tol` of `color`.
        pub fn columns_with(&self, color: [u8; 3], tol: u8, xs: std::ops::Range<u32>) -> Vec<usize> {
            let near = |p: [u8; 3]| p.iter().zip(color).all(|(a, b)| a.abs_diff(b) <= tol);
            xs.map(|x| (0..self.height).filter(|&y| near(self.pixel(x, y))).count()).collect()
        }

        /// Rows with at least one pixel within ±`tol` of `color` in columns `xs`.
        pub fn rows_with(&self, color: [u8; 3], tol: u8, xs: std::ops::Range<u32>) -> usize {
            let near = |p: [u8; 3]| p.iter().zip(color).all(|(a, b)| a.abs_diff(b) <= tol);
            (0..self.height).filter(|&y| xs.clone().any(|x| near(self.pixel(x, y)))).count()
        }

        /// Pixels in columns `xs` that are not white.
        pub fn inked(&self, xs: std::ops::Range<u32>) -> usize {
            xs.map(|x| (0..self.height).filter(|&y| self.pixel(x, y) != [255, 255, 255]).count()).sum()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::test_png::{decode, tint};
    use super::*;

    const RED: [u8; 3] = [214, 39, 40];
    const BLUE: [u8; 3] = [31, 119, 180];
    const GREEN: [u8; 3] = [44, 160, 44];

    fn line(name: &str, slope: f64) -> PathSeries {
        PathSeries { name: name.into(), points: (0..100).map(|i| (i as f64, slope * i as f64)).collect() }
    }

    #[test]
    fn path_figure_draws_each_series_in_its_colour() {
        let series = [line("ground truth", 0.0), line("SLAM", 0.1), line("corrected", 0.05)];
        let img = decode(&path_figure("test", &series).unwrap());
        assert_eq!((img.width, img.height), (1000, 900));
        let all = 0..img.width;
        let red = img.count(RED, 0, all.clone());
        let blue = img.count(BLUE, 0, all.clone());
        assert!(red > 200 && blue > 200, "the estimates' lines are drawn (red {red} px, blue {blue} px)");
        assert_eq!(img.count(GREEN, 0, all.clone()), 0, "no fourth series, no green");
        let dark = img.count([0, 0, 0], 60, all.clone());
        assert!(dark > 1000, "axes, labels and the black ground truth are drawn ({dark} px)");
        // Two series: the third colour is absent.
        let img = decode(&path_figure("test", &series[..2]).unwrap());
        assert_eq!(img.count(BLUE, 0, 0..img.width), 0);
        assert!(img.count(RED, 0, 0..img.width) > 200);
    }

    #[test]
    fn path_figure_keeps_a_metre_a_metre() {
        // A 100 m × 10 m path: with equal scales the red line spans far more columns than rows.
        let img = decode(&path_figure("flat", &[line("gt", 0.0), line("SLAM", 0.1)]).unwrap());
        let cols = img.columns_with(RED, 0, 0..img.width);
        let (first, last) = (cols.iter().position(|&c| c > 0).unwrap(), cols.iter().rposition(|&c| c > 0).unwrap());
        let tallest = *cols.iter().max().unwrap();
        // The legend's sample stroke is red too (24 px wide); the line itself runs across the plot.
        assert!(last - first > 500, "the 100 m line spans {} px", last - first);
        assert!(tallest < 20, "a 0.1 slope rises at most a few px per column ({tallest})");
    }

    fn series(name: &str, values: Vec<f64>) -> HistogramSeries {
        HistogramSeries { name: name.into(), values }
    }

    fn spread(k: f64) -> Vec<f64> {
        (0..500).map(|i| k * ((i as f64) * 0.37).sin()).collect()
    }

    #[test]
    fn histogram_figure_has_one_panel_per_quantity_with_its_series() {
        let panels = vec![
            HistogramPanel {
                title: "lin".into(),
                x_label: "ε_d (cm)".into(),
                series: vec![series("SLAM", spread(2.0)), series("corrected", spread(1.0))],
            },
            HistogramPanel {
                title: "rot".into(),
                x_label: "ε_θ (deg)".into(),
                series: vec![series("SLAM", spread(0.05))],
            },
        ];
        let img = decode(&histogram_figure("errors", &panels).unwrap());
        assert_eq!((img.width, img.height), (1400, 600));
        let (left, right) = (0..700, 700..1400);
        // The first series is red, the second blue (the ground-truth black is skipped), as bars at
        // 35 % opacity.
        let (red, blue) = (tint(RED, 0.35), tint(BLUE, 0.35));
        assert!(img.count(red, 3, left.clone()) > 2000, "red bars in the first panel");
        assert!(img.count(blue, 3, left.clone()) > 2000, "blue bars in the first panel");
        assert!(img.count(red, 3, right.clone()) > 2000, "red bars in the second panel");
        assert_eq!(img.count(blue, 3, right.clone()), 0, "the second panel has one series");
        assert!(img.inked(right) > 10_000, "the second panel is drawn");
    }

    #[test]
    fn a_single_value_fills_one_bin_and_a_spread_many() {
        let draw = |values: Vec<f64>| {
            let panel =
                HistogramPanel { title: "lin".into(), x_label: "x".into(), series: vec![series("SLAM", values)] };
            decode(&histogram_figure("bins", &[panel]).unwrap())
        };
        let bar_columns = |img: &test_png::Image| {
            // Columns where the red tint fills more than a legend swatch's height (12 px).
            img.columns_with(tint(RED, 0.35), 3, 0..img.width).iter().filter(|&&c| c > 12).count()
        };
        let one = draw(vec![1.0; 200]);
        // 600 values evenly over [0, 1): 10 per bin, so every bar has the same height.
        let even = draw((0..600).map(|i| i as f64 / 600.0).collect());
        // 60 bins over ~575 px: one bin is about 10 px wide.
        let (n_one, n_even) = (bar_columns(&one), bar_columns(&even));
        assert!((3..=15).contains(&n_one), "one bin: {n_one} columns");
        assert!(n_even > 450, "an even distribution fills every bin: {n_even} columns");
        // The single bin holds every frame: its bar rises to the top of the value axis.
        let tallest = one.columns_with(tint(RED, 0.35), 3, 0..one.width).into_iter().max().unwrap_or(0);
        assert!(tallest > 300, "the one bar is {tallest} px tall");
    }

    #[test]
    fn empty_inputs_are_errors_not_panics() {
        assert!(matches!(path_figure("e", &[]), Err(Error::Empty { .. })));
        let nan = PathSeries { name: "nan".into(), points: vec![(f64::NAN, 0.0)] };
        assert!(matches!(path_figure("e", &[nan]), Err(Error::Empty { .. })));
        assert!(matches!(histogram_figure("e", &[]), Err(Error::Empty { .. })));
        let no_values = HistogramPanel { title: "p".into(), x_label: "x".into(), series: vec![series("s", vec![])] };
        assert!(matches!(histogram_figure("e", &[no_values]), Err(Error::Empty { .. })));
    }
}
