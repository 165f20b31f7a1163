//! The map export: block-maximum downsampling keeps one-cell walls, evicted tiles are included,
//! and `extent_cells` agrees with a full-resolution export without decoding it.

use slamcorr_slam::grid::Grid;
use slamcorr_slam::{FieldConfig, GridConfig};

#[test]
fn export_keeps_single_cells_and_evicted_tiles() {
    let cfg = GridConfig::default();
    let mut g = Grid::new(&cfg, &FieldConfig::default());
    assert_eq!(g.extent_cells(), (0, 0), "empty map");
    assert_eq!(g.export(4).unwrap().width, 0);
    // One occupied cell near the origin, inside a cell rather than on a boundary.
    assert!(g.set_log_odds(0.125, 0.125, 3.0));
    // Drive the window 1 km away: the first tile is evicted to the store, a second one is set there.
    g.recentre(1000.0, 0.0).unwrap();
    assert!(g.evictions > 0, "the first tile left the window");
    assert!(g.set_log_odds(1000.125, 0.125, 3.0));
    let (w, h) = g.extent_cells();
    let full = g.export(1).unwrap();
    assert_eq!((full.width, full.height), (w, h), "extent_cells = the full export's size");
    let tile_m = cfg.cell_size_m * f64::from(cfg.tile_cells);
    assert!(
        full.width as f64 * cfg.cell_size_m >= 1000.0 && full.width as f64 * cfg.cell_size_m <= 1000.0 + 2.0 * tile_m,
        "{}",
        full.width
    );
    let p = 1.0 - 1.0 / (1.0 + 3.0f64.exp());
    let at = |m: &slamcorr_slam::MapExport, x: f64, y: f64| {
        let c = ((x - m.origin_x_m) / m.cell_m).floor() as usize;
        let r = ((y - m.origin_y_m) / m.cell_m).floor() as usize;
        m.occupancy[r * m.width + c]
    };
    assert!((f64::from(at(&full, 0.125, 0.125)) - p).abs() < 1e-3, "evicted tile exported");
    assert!((f64::from(at(&full, 1000.125, 0.125)) - p).abs() < 1e-3, "window tile exported");
    let observed = full.occupancy.iter().filter(|v| !v.is_nan()).count();
    assert_eq!(observed, 2, "only the two set cells are observed");
    // Downsampled 7×: each block holds its maximum, so both single cells survive.
    let small = g.export(7).unwrap();
    assert_eq!((small.width, small.height), (w.div_ceil(7), h.div_ceil(7)));
    assert!((f64::from(at(&small, 0.125, 0.125)) - p).abs() < 1e-3);
    assert!((f64::from(at(&small, 1000.125, 0.125)) - p).abs() < 1e-3);
    assert_eq!(small.occupancy.iter().filter(|v| !v.is_nan()).count(), 2);
}
