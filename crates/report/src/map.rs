//! The SLAM's final map as a picture (`map.png` of a run directory): free white, occupied black,
//! unknown grey, the path in red, one pixel per (downsampled) cell, north up.

use crate::{Error, Result};

/// An occupancy grid to draw: `width × height` probabilities (row 0 at the south edge, NaN =
/// unknown), lower-left corner at `origin_m`, `cell_m` a pixel.
pub struct OccupancyImage<'a> {
    pub width: usize,
    pub height: usize,
    pub occupancy: &'a [f32],
    pub origin_m: (f64, f64),
    pub cell_m: f64,
}

/// The map with `path` (x, y in m) drawn over it, as RGB PNG bytes.
pub fn map_figure(map: &OccupancyImage<'_>, path: &[(f64, f64)]) -> Result<Vec<u8>> {
    let (w, h) = (map.width.max(1), map.height.max(1));
    let mut rgb = vec![0u8; w * h * 3];
    for row in 0..h {
        for col in 0..w {
            let p = map.occupancy.get((h - 1 - row) * map.width + col).copied().unwrap_or(f32::NAN);
            let v = if p.is_nan() { 200 } else { (255.0 * (1.0 - p)).round().clamp(0.0, 255.0) as u8 };
            rgb[(row * w + col) * 3..][..3].copy_from_slice(&[v, v, v]);
        }
    }
    let pixel = |&(x, y): &(f64, f64)| {
        let col = ((x - map.origin_m.0) / map.cell_m).floor();
        let row = (h as f64 - 1.0) - ((y - map.origin_m.1) / map.cell_m).floor();
        (col, row)
    };
    for pair in path.windows(2) {
        let ((c0, r0), (c1, r1)) = (pixel(&pair[0]), pixel(&pair[1]));
        let steps = (c1 - c0).abs().max((r1 - r0).abs()).ceil().max(1.0) as usize;
        for s in 0..=steps.min(100_000) {
            let f = s as f64 / steps as f64;
            let (c, r) = (c0 + f * (c1 - c0), r0 + f * (r1 - r0));
            if c >= 0.0 && r >= 0.0 && (c as usize) < w && (r as usize) < h {
                rgb[((r as usize) * w + c as usize) * 3..][..3].copy_from_slice(&[220, 20, 20]);
            }
        }
    }
    let draw_err = |e: png::EncodingError| Error::Draw { title: "map".into(), msg: e.to_string() };
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, w as u32, h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(draw_err)?;
        writer.write_image_data(&rgb).map_err(draw_err)?;
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_and_path_land_on_their_pixels() {
        // 3 × 2 cells: south row free / occupied / unknown, north row occupied everywhere.
        let occ = [0.0, 1.0, f32::NAN, 1.0, 1.0, 1.0];
        let map = OccupancyImage { width: 3, height: 2, occupancy: &occ, origin_m: (0.0, 0.0), cell_m: 1.0 };
        let png_bytes = map_figure(&map, &[(0.5, 1.5), (2.5, 1.5)]).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (3, 2));
        let px = |row: usize, col: usize| &buf[(row * 3 + col) * 3..][..3];
        // Image row 0 is the north row: the path runs along it.
        assert_eq!(px(0, 0), [220, 20, 20]);
        assert_eq!(px(0, 2), [220, 20, 20]);
        assert_eq!(px(1, 0), [255, 255, 255]);
        assert_eq!(px(1, 1), [0, 0, 0]);
        assert_eq!(px(1, 2), [200, 200, 200]);
    }
}
