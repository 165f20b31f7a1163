//! The tiled log-odds occupancy grid with its map manager and likelihood field (docs/design.md §4.4–4.5;
//! PML-SLAM, Alsayed et al. 2015).
//!
//! The world is cut into square tiles of `T × T` cells. Only a window of `(2N+1) × (2N+1)` tiles
//! centred on the vehicle's tile lives in flat arrays (log-odds as fixed-point `i16` in units of
//! 1/1000, the log-likelihood field quantised to `u16` (`field.rs`) and stored as the pairs
//! `q[c] | q[c+1] << 16`, row-major, one row of the window after the other), which is what the
//! scorer reads: one 32-bit load gives both horizontal neighbours of a bilinear lookup. `N` is chosen so that every beam up to `max_range_m` stays
//! inside the window. When the vehicle enters another tile the window moves by whole tiles: tiles
//! that leave are encoded (`tiles::encode_tile`) into the [`TileStore`], tiles that enter are
//! decoded from it (or start unknown), so memory does not grow with the distance driven.
//!
//! Map update: hits first (`+log_odds_hit`), then the cells the beams traversed (`+log_odds_miss`,
//! Bresenham lines to the end cell, `line.rs`), each cell changed at most once per scan and never
//! freed by the scan that hit it; values clamped, and a cell already at the lower bound is skipped without
//! further work. Near the sensor, where neighbouring beams cross the same cells, only a subset of
//! the beams clears space (`Ray::free_from`, `GridConfig::free_space_gap_cells`), so the cost
//! follows the area seen rather than beams × range. The field (`field.rs`) is updated only
//! around the cells whose occupancy changed: a gain is a max splat of the cell's own term, a
//! loss recomputes the neighbours whose value it may have set. A move of the window copies and
//! clears only the rectangle of cells ever written (`Rect`).

use slamcorr_geom::Pose2;

use crate::config::{FieldConfig, GridConfig, LOG_ODDS_SCALE};
use crate::error::{Error, Result};
use crate::field::FieldKernel;
use crate::line::for_each_cell;
use crate::tiles::{decode_tile, encode_tile, MemoryStore, TileKey, TileStore};

/// One beam for the map update, in world metres.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub end_x_m: f64,
    pub end_y_m: f64,
    /// `true`: the endpoint is an obstacle; `false`: max-range beam, clears space only.
    pub hit: bool,
    /// Where along the beam the clearing of free space starts: 0 = at the sensor, 1 = nowhere
    /// (`GridConfig::free_space_gap_cells`).
    pub free_from: f64,
}

pub struct Grid {
    pub(crate) cell_m: f64,
    tile: i32,
    half_tiles: i32,
    side_tiles: i32,
    /// Width (= height) of the window, cells.
    pub(crate) width: usize,
    /// World tile index of the window's lower-left tile.
    origin_tile: TileKey,
    pub(crate) log_odds: Vec<i16>,
    /// `field[c] = q[c] | q[c + 1] << 16` (flat index; the last cell pairs with 0).
    pub(crate) field: Vec<u32>,
    mark: Vec<u32>,
    generation: u32,
    /// Cells whose log-odds changed this scan (and were or became positive), with the old value.
    dirty: Vec<(u32, i16)>,
    recompute: Vec<u32>,
    /// The kernel's `(flat index offset, table row of its class)` in this window.
    kernel_steps: Vec<(isize, usize)>,
    hit: i16,
    miss: i16,
    min: i16,
    max: i16,
    pub(crate) kernel: FieldKernel,
    store: Box<dyn TileStore>,
    scratch_tile: Vec<i16>,
    /// Second buffers the window moves into (swapped), so moving allocates nothing.
    spare_log_odds: Vec<i16>,
    spare_field: Vec<u32>,
    /// Cells outside these rectangles are 0 in `log_odds` and `field` (resp. the spare
    /// buffers): a move copies and clears only what was ever written.
    touched: Rect,
    spare_touched: Rect,
    /// Tiles moved out of / into the window so far.
    pub evictions: u64,
    pub reloads: u64,
}

impl Grid {
    /// A grid with the default in-memory compressed tile store. The config must be validated.
    pub fn new(grid: &GridConfig, field: &FieldConfig) -> Grid {
        Grid::with_store(grid, field, Box::new(MemoryStore::default()))
    }

    pub fn with_store(grid: &GridConfig, field: &FieldConfig, store: Box<dyn TileStore>) -> Grid {
        let tile = grid.tile_cells as i32;
        let reach_m = grid.max_range_m + grid.window_margin_m;
        let half_tiles = (reach_m / (grid.cell_size_m * f64::from(tile))).ceil() as i32 + 1;
        let side_tiles = 2 * half_tiles + 1;
        let width = (side_tiles * tile) as usize;
        let kernel = FieldKernel::new(field, grid.cell_size_m, grid.log_odds_max);
        let q = |l: f64| (l * LOG_ODDS_SCALE).round() as i16;
        // Every buffer is written once here (not left to lazily mapped zero pages), so resident
        // memory is the working set from the first scan on and stays flat.
        fn touched<T: Copy + Default + From<u8>>(mut v: Vec<T>) -> Vec<T> {
            v.fill(T::from(1));
            std::hint::black_box(&mut v);
            v.fill(T::default());
            v
        }
        let mut mark = vec![1u32; width * width];
        std::hint::black_box(&mut mark);
        mark.fill(0);
        Grid {
            cell_m: grid.cell_size_m,
            tile,
            half_tiles,
            side_tiles,
            width,
            origin_tile: (-half_tiles, -half_tiles),
            log_odds: touched(vec![0i16; width * width]),
            field: touched(vec![0u32; width * width]),
            mark,
            spare_log_odds: touched(vec![0i16; width * width]),
            spare_field: touched(vec![0u32; width * width]),
            touched: Rect::EMPTY,
            spare_touched: Rect::EMPTY,
            generation: 0,
            dirty: Vec::new(),
            recompute: Vec::new(),
            kernel_steps: kernel
                .offsets
                .iter()
                .map(|&(dx, dy, class)| (dy as isize * width as isize + dx as isize, kernel.row(class)))
                .collect(),
            hit: q(grid.log_odds_hit),
            miss: q(grid.log_odds_miss),
            min: q(grid.log_odds_min),
            max: q(grid.log_odds_max),
            kernel,
            store,
            scratch_tile: vec![0; (tile * tile) as usize],
            evictions: 0,
            reloads: 0,
        }
    }

    /// World position (metres) of the lower-left corner of the window.
    pub fn window_origin_m(&self) -> (f64, f64) {
        let s = self.cell_m * f64::from(self.tile);
        (f64::from(self.origin_tile.0) * s, f64::from(self.origin_tile.1) * s)
    }

    /// The field value (log-likelihood) of the cell containing a world point, if in the window.
    pub fn field_at(&self, x_m: f64, y_m: f64) -> Option<f32> {
        self.local_cell(x_m, y_m).map(|(cx, cy)| self.kernel.dequantize(self.field[cy * self.width + cx] as u16))
    }

    /// The log-odds of the cell containing a world point, if in the window.
    pub fn log_odds_at(&self, x_m: f64, y_m: f64) -> Option<f64> {
        self.local_cell(x_m, y_m).map(|(cx, cy)| f64::from(self.log_odds[cy * self.width + cx]) / LOG_ODDS_SCALE)
    }

    fn local_cell(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let (ox, oy) = self.window_origin_m();
        let cx = (x_m - ox) / self.cell_m;
        let cy = (y_m - oy) / self.cell_m;
        let w = self.width as f64;
        // Truncation is the floor on [0, w) (no libm `floor` call on baseline x86-64).
        (cx >= 0.0 && cy >= 0.0 && cx < w && cy < w).then_some((cx as usize, cy as usize))
    }

    /// Memory held by the map: the window's arrays plus the store's bytes.
    pub fn bytes_in_memory(&self) -> usize {
        let cells = self.width * self.width;
        cells * (2 * (2 + 4) + 4) + self.store.bytes_in_memory()
    }

    /// Moves the window (by whole tiles) so that the tile containing `(x, y)` is its centre.
    pub fn recentre(&mut self, x_m: f64, y_m: f64) -> Result<()> {
        let s = self.cell_m * f64::from(self.tile);
        let want = ((x_m / s).floor() as i32 - self.half_tiles, (y_m / s).floor() as i32 - self.half_tiles);
        if want == self.origin_tile {
            return Ok(());
        }
        let (old, n, t, w) = (self.origin_tile, self.side_tiles, self.tile as usize, self.width);
        let inside = |o: TileKey, k: TileKey| k.0 >= o.0 && k.1 >= o.1 && k.0 < o.0 + n && k.1 < o.1 + n;
        let tile_rect = |i: usize, j: usize| Rect { x0: i * t, y0: j * t, x1: (i + 1) * t, y1: (j + 1) * t };
        // Evict the tiles that leave.
        for j in 0..n {
            for i in 0..n {
                let key = (old.0 + i, old.1 + j);
                if !inside(want, key)
                    && self.touched.meets(&tile_rect(i as usize, j as usize))
                    && self.copy_tile_out(i as usize, j as usize)
                {
                    let bytes = encode_tile(&self.scratch_tile);
                    self.store.put(key, bytes).map_err(|msg| Error::BadTile { tx: key.0, ty: key.1, msg })?;
                    self.evictions += 1;
                }
            }
        }
        // Move the arrays: new slot (i, j) holds world tile want + (i, j).
        let mut log_odds = std::mem::take(&mut self.spare_log_odds);
        let mut field = std::mem::take(&mut self.spare_field);
        let stale = self.spare_touched;
        for y in stale.y0..stale.y1 {
            log_odds[y * w + stale.x0..y * w + stale.x1].fill(0);
            field[y * w + stale.x0..y * w + stale.x1].fill(0);
        }
        let k = self.kernel.radius_cells;
        let mut touched = Rect::EMPTY;
        let mut loaded = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let key = (want.0 + i, want.1 + j);
                let dst0 = (j as usize * t) * w + i as usize * t;
                if inside(old, key) {
                    let (oi, oj) = ((key.0 - old.0) as usize, (key.1 - old.1) as usize);
                    if !self.touched.meets(&tile_rect(oi, oj)) {
                        continue;
                    }
                    touched = touched.union(&tile_rect(i as usize, j as usize));
                    let src0 = (oj * t) * w + oi * t;
                    for r in 0..t {
                        log_odds[dst0 + r * w..dst0 + r * w + t]
                            .copy_from_slice(&self.log_odds[src0 + r * w..src0 + r * w + t]);
                        field[dst0 + r * w..dst0 + r * w + t]
                            .copy_from_slice(&self.field[src0 + r * w..src0 + r * w + t]);
                    }
                } else if let Some(bytes) =
                    self.store.take(key).map_err(|msg| Error::BadTile { tx: key.0, ty: key.1, msg })?
                {
                    decode_tile(key, &bytes, &mut self.scratch_tile)?;
                    for r in 0..t {
                        log_odds[dst0 + r * w..dst0 + r * w + t]
                            .copy_from_slice(&self.scratch_tile[r * t..(r + 1) * t]);
                    }
                    loaded.push((i as usize, j as usize));
                    touched = touched.union(&tile_rect(i as usize, j as usize).grown(k, w));
                    self.reloads += 1;
                }
            }
        }
        self.spare_log_odds = std::mem::replace(&mut self.log_odds, log_odds);
        self.spare_field = std::mem::replace(&mut self.field, field);
        self.spare_touched = std::mem::replace(&mut self.touched, touched);
        // The marks need no reset: they hold earlier generations, never the next ones.
        self.origin_tile = want;
        // The field of a reloaded tile (and of its neighbours' borders) is recomputed.
        for (i, j) in loaded {
            let (x0, y0) = ((i * t).saturating_sub(k), (j * t).saturating_sub(k));
            let (x1, y1) = (((i + 1) * t + k).min(w), ((j + 1) * t + k).min(w));
            for cy in y0..y1 {
                for cx in x0..x1 {
                    let q = self.kernel.quantized_at(&self.log_odds, w, cx, cy);
                    self.set_field(cy * w + cx, q);
                }
            }
        }
        // Pairs across the tiles' right edges were copied from other neighbours: re-pair them
        // (elsewhere both halves are 0).
        let r = self.touched.grown(1, w);
        for y in r.y0..r.y1 {
            for i in (1..=n as usize).filter(|&i| i * t > r.x0 && i * t <= r.x1) {
                let c = y * w + i * t - 1;
                let right = self.field.get(c + 1).map_or(0, |&p| p & 0xFFFF);
                self.field[c] = (self.field[c] & 0xFFFF) | right << 16;
            }
        }
        Ok(())
    }

    /// Copies window tile `(i, j)` into the scratch tile; `false` if it is all unknown (such
    /// tiles are not stored).
    fn copy_tile_out(&mut self, i: usize, j: usize) -> bool {
        let (t, w) = (self.tile as usize, self.width);
        let src0 = (j * t) * w + i * t;
        for r in 0..t {
            self.scratch_tile[r * t..(r + 1) * t].copy_from_slice(&self.log_odds[src0 + r * w..src0 + r * w + t]);
        }
        self.scratch_tile.iter().any(|&v| v != 0)
    }

    fn next_generation(&mut self) -> u32 {
        if self.generation >= u32::MAX - 2 {
            self.mark.fill(0);
            self.generation = 0;
        }
        self.generation += 1;
        self.generation
    }

    /// Integrates one scan: `rays` end in world metres, the sensor sits at `world_from_sensor`.
    /// Rays with an end outside the window are skipped (the window covers `max_range_m`).
    /// Returns the number of rays integrated.
    pub fn integrate(&mut self, world_from_sensor: &Pose2, rays: &[Ray]) -> usize {
        let w = self.width;
        let Some((sx, sy)) = self.local_cell(world_from_sensor.x, world_from_sensor.y) else {
            return 0;
        };
        let g = self.next_generation();
        self.dirty.clear();
        let mut used = 0;
        let mut reach = Rect { x0: sx, y0: sy, x1: sx + 1, y1: sy + 1 };
        // Hits first, so that a grazing ray of the same scan cannot free a wall cell.
        for ray in rays.iter().filter(|r| r.hit) {
            if let Some((cx, cy)) = self.local_cell(ray.end_x_m, ray.end_y_m) {
                let c = cy * w + cx;
                if self.mark[c] != g {
                    self.mark[c] = g;
                    self.add(c, self.hit);
                }
            }
        }
        for ray in rays {
            let Some((ex, ey)) = self.local_cell(ray.end_x_m, ray.end_y_m) else { continue };
            used += 1;
            reach = reach.union(&Rect { x0: ex, y0: ey, x1: ex + 1, y1: ey + 1 });
            let (sx, sy) = if ray.free_from <= 0.0 {
                (sx, sy)
            } else if ray.free_from >= 1.0 {
                continue;
            } else {
                let f = ray.free_from;
                let (x, y) = (
                    world_from_sensor.x + f * (ray.end_x_m - world_from_sensor.x),
                    world_from_sensor.y + f * (ray.end_y_m - world_from_sensor.y),
                );
                let Some(start) = self.local_cell(x, y) else { continue };
                start
            };
            // The path stays in the box of its two ends, hence in the window (`line.rs`).
            clear_line(
                &mut self.log_odds,
                &mut self.mark,
                &mut self.dirty,
                w,
                ((sx, sy), (ex, ey)),
                g,
                (self.min, self.max, self.miss),
            );
        }
        self.touched = self.touched.union(&reach.grown(self.kernel.radius_cells, w));
        self.refresh_field();
        used
    }

    #[inline]
    fn add(&mut self, c: usize, delta: i16) {
        add_to(&mut self.log_odds, &mut self.dirty, c, delta, self.min, self.max);
    }

    /// Brings the field up to date after the log-odds changes listed in `dirty` (exact: the same
    /// values as recomputing every cell within the kernel radius of a change, `field.rs`).
    /// A neighbour whose value may have come from a cell that lost log-odds is recomputed; then
    /// every cell that gained raises its neighbours to its own term (max splat).
    fn refresh_field(&mut self) {
        let g = self.next_generation();
        let (w, r) = (self.width, self.kernel.radius_cells);
        // Flat indices are below w² < 2^32 (they are stored as u32): 32-bit divisions.
        let interior = |d: usize| {
            let (x, y) = ((d as u32 % w as u32) as usize, (d as u32 / w as u32) as usize);
            x >= r && y >= r && x + r < w && y + r < w
        };
        self.recompute.clear();
        for i in 0..self.dirty.len() {
            let (d, old) = self.dirty[i];
            let d = d as usize;
            if self.log_odds[d] >= old || !interior(d) {
                if !interior(d) {
                    self.recompute_around(d, g);
                }
                continue;
            }
            for &(step, row) in &self.kernel_steps {
                let c = d.wrapping_add_signed(step);
                let t = self.kernel.term_in_row(row, old);
                if t > 0 && (self.field[c] & 0xFFFF) as u16 == t && self.mark[c] != g {
                    self.mark[c] = g;
                    self.recompute.push(c as u32);
                }
            }
        }
        for i in 0..self.dirty.len() {
            let (d, old) = self.dirty[i];
            let (d, new) = (d as usize, self.log_odds[d as usize]);
            if new <= old || !interior(d) {
                continue;
            }
            for k in 0..self.kernel_steps.len() {
                let (step, row) = self.kernel_steps[k];
                let c = d.wrapping_add_signed(step);
                let t = self.kernel.term_in_row(row, new);
                if t > (self.field[c] & 0xFFFF) as u16 {
                    self.set_field(c, t);
                }
            }
        }
        for i in 0..self.recompute.len() {
            let c = self.recompute[i] as usize;
            let q = if interior(c) {
                self.quantized_interior(c)
            } else {
                self.kernel.quantized_at(&self.log_odds, w, c % w, c / w)
            };
            self.set_field(c, q);
        }
    }

    /// [`FieldKernel::quantized_at`] of a cell at least the kernel radius from the window's
    /// edges, on the flat index.
    fn quantized_interior(&self, c: usize) -> u16 {
        let mut q = 0;
        for &(step, row) in &self.kernel_steps {
            q = q.max(self.kernel.term_in_row(row, self.log_odds[c.wrapping_add_signed(step)]));
        }
        q
    }

    /// Marks for recomputation every cell within the kernel radius of `d` (near the window edge).
    fn recompute_around(&mut self, d: usize, g: u32) {
        let (w, k) = (self.width as i64, self.kernel.radius_cells as i64);
        let (dx, dy) = (d as i64 % w, d as i64 / w);
        for cy in (dy - k).max(0)..=(dy + k).min(w - 1) {
            for cx in (dx - k).max(0)..=(dx + k).min(w - 1) {
                let c = (cy * w + cx) as usize;
                if self.mark[c] != g {
                    self.mark[c] = g;
                    self.recompute.push(c as u32);
                }
            }
        }
    }

    /// Stores the quantised field of cell `c` in both pairs that hold it.
    #[inline]
    fn set_field(&mut self, c: usize, q: u16) {
        let q = u32::from(q);
        self.field[c] = (self.field[c] & 0xFFFF_0000) | q;
        if c > 0 {
            self.field[c - 1] = (self.field[c - 1] & 0xFFFF) | q << 16;
        }
    }

    /// Keys of the tiles holding any observed cell: the window's non-empty tiles and every stored
    /// tile, sorted.
    fn observed_tiles(&self) -> Vec<TileKey> {
        let (t, w, n) = (self.tile as usize, self.width, self.side_tiles);
        let mut keys = self.store.keys();
        for j in 0..n as usize {
            for i in 0..n as usize {
                let src0 = (j * t) * w + i * t;
                if (0..t).any(|r| self.log_odds[src0 + r * w..src0 + r * w + t].iter().any(|&v| v != 0)) {
                    keys.push((self.origin_tile.0 + i as i32, self.origin_tile.1 + j as i32));
                }
            }
        }
        keys.sort_unstable();
        keys.dedup();
        keys
    }

    /// Width and height in cells of the box of tiles holding any observed cell (`(0, 0)` for an
    /// empty map): what [`Grid::export`] with `every = 1` would return, without decoding a tile.
    pub fn extent_cells(&self) -> (usize, usize) {
        let keys = self.observed_tiles();
        match tile_bounds(&keys) {
            Some(((tx0, ty0), (tx1, ty1))) => {
                ((tx1 - tx0 + 1) as usize * self.tile as usize, (ty1 - ty0 + 1) as usize * self.tile as usize)
            }
            None => (0, 0),
        }
    }

    /// The whole map (window and stored tiles) as occupancy probabilities: returns the world
    /// cell index of the lower-left cell, the width and height in cells and the values
    /// (row-major from the bottom row; `NaN` = never observed), downsampled by `every` cells:
    /// each output cell holds the *largest* occupancy of the observed cells of its
    /// `every × every` block, so that one-cell walls stay visible at any zoom.
    ///
    /// Tiles are decoded one at a time into a scratch buffer: memory is the output plus one
    /// tile, whatever the length of the drive (a 9 km circuit at 5 cm spans ~10⁹ cells).
    pub fn export(&mut self, every: usize) -> Result<MapExport> {
        let every = every.max(1);
        let t = self.tile as usize;
        let keys = self.observed_tiles();
        let Some(((tx0, ty0), (tx1, ty1))) = tile_bounds(&keys) else {
            return Ok(MapExport {
                origin_x_m: 0.0,
                origin_y_m: 0.0,
                cell_m: self.cell_m * every as f64,
                width: 0,
                height: 0,
                occupancy: Vec::new(),
            });
        };
        let full_w = (tx1 - tx0 + 1) as usize * t;
        let full_h = (ty1 - ty0 + 1) as usize * t;
        let (width, height) = (full_w.div_ceil(every), full_h.div_ceil(every));
        let mut occupancy = vec![f32::NAN; width * height];
        for key in keys {
            let (i, j) = (key.0 - self.origin_tile.0, key.1 - self.origin_tile.1);
            let in_window = (0..self.side_tiles).contains(&i) && (0..self.side_tiles).contains(&j);
            if in_window {
                self.copy_tile_out(i as usize, j as usize);
            } else {
                let bytes = self.store.get(key).map_err(|msg| Error::BadTile { tx: key.0, ty: key.1, msg })?;
                let Some(bytes) = bytes else { continue };
                decode_tile(key, &bytes, &mut self.scratch_tile)?;
            }
            let (bx, by) = ((key.0 - tx0) as usize * t, (key.1 - ty0) as usize * t);
            for r in 0..t {
                let row = &self.scratch_tile[r * t..(r + 1) * t];
                let out_row = ((by + r) / every) * width;
                for (c, &v) in row.iter().enumerate() {
                    if v != 0 {
                        let l = f64::from(v) / LOG_ODDS_SCALE;
                        let p = (1.0 - 1.0 / (1.0 + l.exp())) as f32;
                        let o = &mut occupancy[out_row + (bx + c) / every];
                        // NaN (unobserved) loses against any observed value.
                        if o.is_nan() || *o < p {
                            *o = p;
                        }
                    }
                }
            }
        }
        let s = self.cell_m * t as f64;
        Ok(MapExport {
            origin_x_m: f64::from(tx0) * s,
            origin_y_m: f64::from(ty0) * s,
            cell_m: self.cell_m * every as f64,
            width,
            height,
            occupancy,
        })
    }
}

/// Adds `miss` to the cells of the line from `s` to `e` (end excluded, `line.rs`) not yet
/// changed in generation `g`, and marks them.
fn clear_line(
    log_odds: &mut [i16],
    mark: &mut [u32],
    dirty: &mut Vec<(u32, i16)>,
    w: usize,
    (s, e): ((usize, usize), (usize, usize)),
    g: u32,
    (min, max, miss): (i16, i16, i16),
) {
    assert!(
        s.0 < w && s.1 < w && e.0 < w && e.1 < w && log_odds.len() == w * w && mark.len() == w * w,
        "line inside the window"
    );
    for_each_cell(w, s, e, |c| {
        // A cell at the lower bound cannot change (and was not hit by this scan: a hit lifts it
        // off the bound), so its mark is not even read.
        // SAFETY: every cell of the line lies in the box of its two ends (`line.rs`), both inside
        // the w × w window (asserted), so c < w² = log_odds.len() = mark.len().
        if unsafe { *log_odds.get_unchecked(c) } != min && unsafe { *mark.get_unchecked(c) } != g {
            mark[c] = g;
            add_to(log_odds, dirty, c, miss, min, max);
        }
    });
}

/// Adds `delta` to the log-odds of cell `c` (clamped to `[min, max]`) and lists the change in
/// `dirty` when the cell was or becomes positive (the field depends only on positive cells).
#[inline(always)]
fn add_to(log_odds: &mut [i16], dirty: &mut Vec<(u32, i16)>, c: usize, delta: i16, min: i16, max: i16) {
    let old = log_odds[c];
    let new = old.saturating_add(delta).clamp(min, max);
    if new != old {
        log_odds[c] = new;
        if old > 0 || new > 0 {
            dirty.push((c as u32, old));
        }
    }
}

/// The lower-left and upper-right tile keys of a set of tiles.
fn tile_bounds(keys: &[TileKey]) -> Option<(TileKey, TileKey)> {
    if keys.is_empty() {
        return None;
    }
    let lo = keys.iter().fold((i32::MAX, i32::MAX), |a, k| (a.0.min(k.0), a.1.min(k.1)));
    let hi = keys.iter().fold((i32::MIN, i32::MIN), |a, k| (a.0.max(k.0), a.1.max(k.1)));
    Some((lo, hi))
}

/// A half-open rectangle of window cells, `[x0, x1) × [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Rect {
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl Rect {
    const EMPTY: Rect = Rect { x0: 0, y0: 0, x1: 0, y1: 0 };

    fn is_empty(&self) -> bool {
        self.x0 >= self.x1 || self.y0 >= self.y1
    }

    fn union(&self, o: &Rect) -> Rect {
        if self.is_empty() {
            return *o;
        }
        if o.is_empty() {
            return *self;
        }
        Rect { x0: self.x0.min(o.x0), y0: self.y0.min(o.y0), x1: self.x1.max(o.x1), y1: self.y1.max(o.y1) }
    }

    fn meets(&self, o: &Rect) -> bool {
        !self.is_empty() && !o.is_empty() && self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// Grown by `k` cells on every side, within a `w × w` window.
    fn grown(&self, k: usize, w: usize) -> Rect {
        if self.is_empty() {
            return *self;
        }
        Rect {
            x0: self.x0.saturating_sub(k),
            y0: self.y0.saturating_sub(k),
            x1: (self.x1 + k).min(w),
            y1: (self.y1 + k).min(w),
        }
    }
}

/// A rendered map: `occupancy[row * width + col]`, row 0 at `origin_y_m` (bottom), `NaN` where
/// no beam ever reached.
#[derive(Clone, Debug)]
pub struct MapExport {
    pub origin_x_m: f64,
    pub origin_y_m: f64,
    pub cell_m: f64,
    pub width: usize,
    pub height: usize,
    pub occupancy: Vec<f32>,
}

impl Grid {
    /// What the scorer reads: the field window (pairs of quantised values, row-major, `width()`
    /// cells a row), lower-left at `window_origin_m()`.
    pub fn field_view(&self) -> crate::matcher::FieldView<'_> {
        let (ox, oy) = self.window_origin_m();
        crate::matcher::FieldView {
            pairs: &self.field,
            width: self.width,
            origin_x_m: ox,
            origin_y_m: oy,
            cell_m: self.cell_m,
            floor: self.kernel.floor,
        }
    }

    pub fn width(&self) -> usize {
        self.width
    }

    /// Sets the log-odds of the cell containing a world point (hand-built maps in tests and
    /// tools) and refreshes the field around it; `false` if the point is outside the window.
    pub fn set_log_odds(&mut self, x_m: f64, y_m: f64, log_odds: f64) -> bool {
        let Some((cx, cy)) = self.local_cell(x_m, y_m) else { return false };
        let c = cy * self.width + cx;
        let v = (log_odds * LOG_ODDS_SCALE).round().clamp(f64::from(self.min), f64::from(self.max)) as i16;
        self.dirty.clear();
        self.touched = self
            .touched
            .union(&Rect { x0: cx, y0: cy, x1: cx + 1, y1: cy + 1 }.grown(self.kernel.radius_cells, self.width));
        let delta = v.saturating_sub(self.log_odds[c]);
        self.add(c, delta);
        self.refresh_field();
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SlamConfig;
    use crate::scene::Scene;

    /// The incremental field (max splat + selective recomputation) and the pairs equal the field
    /// recomputed from scratch, after scans that raise and lower cells and a move of the window.
    #[test]
    fn the_incremental_field_equals_the_field_recomputed_from_scratch() {
        let cfg = SlamConfig::default();
        let mut grid = Grid::new(&cfg.grid, &cfg.field);
        let hall = Scene::hall();
        let w = grid.width;
        let check = |grid: &Grid, when: &str| {
            let mut positive = 0;
            for c in 0..w * w {
                let q = grid.kernel.quantized_at(&grid.log_odds, w, c % w, c / w);
                assert_eq!((grid.field[c] & 0xFFFF) as u16, q, "{when}: cell {c}");
                let right = if c + 1 < w * w { grid.field[c + 1] & 0xFFFF } else { 0 };
                assert_eq!(grid.field[c] >> 16, right, "{when}: pair {c}");
                positive += usize::from(q > 0);
            }
            assert!(positive > 1000, "{when}: a real map ({positive} cells)");
        };
        let mut lowered = 0;
        for k in 0..40 {
            // Zig-zag through the hall so that walls are hit, then grazed and lowered.
            let pose = Pose2::new(-9.0 + 0.45 * k as f64, -5.0 + 2.0 * ((k % 4) as f64 - 1.5), 0.3 * k as f64);
            grid.recentre(pose.x, pose.y).unwrap();
            let scan = hall.scan(&pose, 0.0, 500, 6.0, 30.0);
            let rays: Vec<Ray> = (0..scan.beam_count())
                .map(|i| {
                    let (r, a) = (f64::from(scan.ranges_m[i]), scan.angle_rad(i));
                    let [x, y] = pose.transform_point([r * a.cos(), r * a.sin()]);
                    Ray { end_x_m: x, end_y_m: y, hit: r < 30.0, free_from: if i % 2 == 1 { 0.3 } else { 0.0 } }
                })
                .collect();
            let before = grid.log_odds.clone();
            grid.integrate(&pose, &rays);
            lowered += before.iter().zip(&grid.log_odds).filter(|(a, b)| **a > 0 && b < a).count();
            if k % 10 == 9 {
                check(&grid, &format!("scan {k}"));
            }
        }
        assert!(lowered > 100, "occupied cells were lowered too ({lowered})");
        // Moves of the window by whole tiles, away (twice, so that both buffer pairs are reused)
        // and back: the same window again, nothing stale left over.
        grid.recentre(-9.0, -5.0).unwrap();
        let (lo, field, moves) = (grid.log_odds.clone(), grid.field.clone(), grid.evictions);
        grid.recentre(40.0, 3.0).unwrap();
        grid.recentre(80.0, 3.0).unwrap();
        grid.recentre(-9.0, -5.0).unwrap();
        assert!(grid.evictions > moves && grid.reloads > 0);
        check(&grid, "after moving away and back");
        assert!(grid.log_odds == lo && grid.field == field, "the same window after the round trip");
    }
}
