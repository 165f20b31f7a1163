//! A picture of a world and the drive through it (PNG bytes; the CLI writes the file):
//! facades and walls black, low obstacles grey, vegetation green, guard rails blue, the driven
//! path red from a green start dot, moving objects orange at t = 0, and a 100 m scale bar.

use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::world::{Band, Material, World};
use slamcorr_geom::Trajectory;

/// Renders `world` and the ground-truth path `path` into a PNG at most `max_px` wide or high.
pub fn render_png(world: &World, path: &Trajectory, max_px: u32) -> Result<Vec<u8>> {
    let poses = path.poses();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in poses {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    if poses.is_empty() {
        (x0, y0, x1, y1) = (0.0, 0.0, 1.0, 1.0);
    }
    let margin = 60.0;
    let (x0, y0, x1, y1) = (x0 - margin, y0 - margin, x1 + margin, y1 + margin);
    let m_per_px = ((x1 - x0).max(y1 - y0) / max_px.max(64) as f64).max(0.05);
    let (w, h) = (((x1 - x0) / m_per_px).ceil() as u32, ((y1 - y0) / m_per_px).ceil() as u32);
    let px = |x: f64, y: f64| (((x - x0) / m_per_px) as i32, ((y1 - y) / m_per_px) as i32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let draw_err = Error::Render;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        for s in &world.segments {
            let inside = |p: [f64; 2]| p[0] > x0 && p[0] < x1 && p[1] > y0 && p[1] < y1;
            if !inside(s.a) && !inside(s.b) {
                continue;
            }
            let color = match (s.band, s.material) {
                (_, Material::Vegetation) | (_, Material::Trunk) => RGBColor(30, 140, 40),
                (Band::Rail, _) => RGBColor(40, 80, 220),
                (Band::Car, _) | (Band::Van, _) => RGBColor(150, 150, 150),
                (_, Material::Glass) => RGBColor(90, 170, 230),
                _ => RGBColor(0, 0, 0),
            };
            root.draw(&PathElement::new(vec![px(s.a[0], s.a[1]), px(s.b[0], s.b[1])], color.stroke_width(1)))
                .map_err(|e| draw_err(e.to_string()))?;
        }
        for m in &world.plan.movers {
            let (c, _) = m.pose_at(0.0);
            root.draw(&Circle::new(px(c[0], c[1]), 3, RGBColor(255, 140, 0).filled()))
                .map_err(|e| draw_err(e.to_string()))?;
        }
        let line: Vec<(i32, i32)> = poses.iter().step_by(10).map(|p| px(p.x, p.y)).collect();
        root.draw(&PathElement::new(line, RGBColor(220, 20, 20).stroke_width(2)))
            .map_err(|e| draw_err(e.to_string()))?;
        if let Some(p) = poses.first() {
            root.draw(&Circle::new(px(p.x, p.y), 6, RGBColor(0, 200, 0).filled()))
                .map_err(|e| draw_err(e.to_string()))?;
        }
        let bar = (100.0 / m_per_px) as i32;
        let (bx, by) = (20, h as i32 - 20);
        root.draw(&PathElement::new(vec![(bx, by), (bx + bar, by)], BLACK.stroke_width(3)))
            .map_err(|e| draw_err(e.to_string()))?;
        root.present().map_err(|e| draw_err(e.to_string()))?;
    }
    encode(&buf, w, h)
}

/// Renders one scan's returns in the robot frame (robot at the centre, x up the picture),
/// `half_width_m` metres around it, `px` pixels square: returns black, max-range directions as
/// faint grey rays' ends, the sensor origin red.
pub fn render_scan_png(scan: &slamcorr_geom::Scan, half_width_m: f64, px: u32) -> Result<Vec<u8>> {
    let mut buf = vec![255u8; (px * px * 3) as usize];
    let scale = px as f64 / (2.0 * half_width_m);
    // Robot x (forward) points up, y (left) points left.
    let to_px = |p: [f64; 2]| ((px as f64 / 2.0 - p[1] * scale) as i32, (px as f64 / 2.0 - p[0] * scale) as i32);
    {
        let root = BitMapBackend::with_buffer(&mut buf, (px, px)).into_drawing_area();
        for i in 0..scan.beam_count() {
            let r = scan.ranges_m[i];
            if !r.is_finite() {
                continue;
            }
            let a = scan.angle_rad(i);
            let p = scan.robot_from_sensor.transform_point([r as f64 * a.cos(), r as f64 * a.sin()]);
            let color = if scan.is_hit(i) { RGBColor(0, 0, 0) } else { RGBColor(200, 200, 200) };
            root.draw_pixel(to_px(p), &color).map_err(|e| Error::Render(e.to_string()))?;
        }
        let o = scan.robot_from_sensor;
        root.draw(&Circle::new(to_px([o.x, o.y]), 3, RGBColor(220, 20, 20).filled()))
            .map_err(|e| Error::Render(e.to_string()))?;
        root.present().map_err(|e| Error::Render(e.to_string()))?;
    }
    encode(&buf, px, px)
}

fn encode(buf: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| Error::Render(e.to_string()))?;
        writer.write_image_data(buf).map_err(|e| Error::Render(e.to_string()))?;
    }
    Ok(out)
}
