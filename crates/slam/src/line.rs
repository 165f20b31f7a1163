//! The cells a beam crosses (docs/design.md §4.4, "traced free space"): the 8-connected Bresenham line
//! from a start cell to an end cell of a `w`-wide window, end excluded, as flat cell indices.
//!
//! [`bresenham`] is the textbook symmetric form (error term, one step along x and/or y per
//! cell), the reference. [`for_each_cell`] visits the same cells in the same order without its
//! loop-carried error term and its two data-dependent branches per cell: with `A = |Δmajor|`,
//! `B = |Δminor|` (`A ≥ B`, `A` cells visited), cell `n` of the line sits `n` cells along the
//! major axis and `⌊(2nB + A) / 2A⌋` along the minor one (rounding `n·B/A` half up, which is
//! where the symmetric error term steps; tested exhaustively against [`bresenham`] up to 200
//! cells and on long random lines). The division is a multiplication by a rounded-up
//! reciprocal `M = ⌈2^40 / 2A⌉`, accumulated one addition per cell: `⌊x·M / 2^40⌋ = ⌊x / 2A⌋`
//! exactly while `x · 2A ≤ 2^40` (the error `x·(M·2A − 2^40) / 2^40 < x · 2A / 2^40 ≤ 1` cannot
//! carry past the next multiple), which holds for lines shorter than [`FAST_MAX_CELLS`]; longer
//! ones take [`bresenham`].

/// Lines of this many cells or more (along the major axis) take [`bresenham`]: below it,
/// `x < 2^25` and `2A < 2^13` keep `x · 2A < 2^40`, and the accumulator `x·M ≤ 2^40 · (A + 1)`
/// fits `u64`.
pub const FAST_MAX_CELLS: usize = 4096;
const SHIFT: u32 = 40;

/// Calls `visit` with the flat index of every cell of the line from `(sx, sy)` to `(ex, ey)` in
/// a window `w` cells wide, end excluded, in order from the start; the same cells as
/// [`bresenham`].
#[inline(always)]
pub fn for_each_cell(w: usize, (sx, sy): (usize, usize), (ex, ey): (usize, usize), mut visit: impl FnMut(usize)) {
    let (a, b) = (ex.abs_diff(sx), ey.abs_diff(sy));
    let (stx, sty) = (if ex >= sx { 1isize } else { -1 }, if ey >= sy { w as isize } else { -(w as isize) });
    // Major axis: the longer one (x on a tie, where both forms step diagonally anyway).
    let (major, minor, n_cells, m_cells) = if a >= b { (stx, sty, a, b) } else { (sty, stx, b, a) };
    if n_cells == 0 {
        return;
    }
    if n_cells >= FAST_MAX_CELLS {
        return bresenham(w, (sx, sy), (ex, ey), visit);
    }
    let (big, small) = (n_cells as u64, m_cells as u64);
    let recip = (1u64 << SHIFT).div_ceil(2 * big);
    let (mut acc, inc) = (big * recip, 2 * small * recip);
    let mut along = (sy * w + sx) as isize;
    for _ in 0..n_cells {
        let across = (acc >> SHIFT) as isize;
        visit(along.wrapping_add(across.wrapping_mul(minor)) as usize);
        along = along.wrapping_add(major);
        acc += inc;
    }
}

/// The symmetric Bresenham line (reference of [`for_each_cell`], and its path for lines of
/// [`FAST_MAX_CELLS`] or more).
pub fn bresenham(w: usize, (sx, sy): (usize, usize), (ex, ey): (usize, usize), mut visit: impl FnMut(usize)) {
    let (dx, dy) = ((ex as i64 - sx as i64).abs(), -(ey as i64 - sy as i64).abs());
    let (stx, sty) = (if ex >= sx { 1isize } else { -1 }, if ey >= sy { w as isize } else { -(w as isize) });
    let (mut c, end, mut err) = (sy * w + sx, ey * w + ex, dx + dy);
    while c != end {
        visit(c);
        let e2 = 2 * err;
        let (step_x, step_y) = (e2 >= dy, e2 <= dx);
        err += if step_x { dy } else { 0 } + if step_y { dx } else { 0 };
        c = c.wrapping_add_signed(if step_x { stx } else { 0 } + if step_y { sty } else { 0 });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn both(w: usize, s: (usize, usize), e: (usize, usize)) -> (Vec<usize>, Vec<usize>) {
        let (mut fast, mut reference) = (Vec::new(), Vec::new());
        for_each_cell(w, s, e, |c| fast.push(c));
        bresenham(w, s, e, |c| reference.push(c));
        (fast, reference)
    }

    #[test]
    fn the_reciprocal_form_visits_the_bresenham_cells_exhaustively_up_to_200_cells() {
        let (w, o) = (401, 200);
        for dy in -200i64..=200 {
            for dx in -200i64..=200 {
                let e = ((o as i64 + dx) as usize, (o as i64 + dy) as usize);
                let (fast, reference) = both(w, (o, o), e);
                assert_eq!(fast, reference, "line (0, 0) -> ({dx}, {dy})");
            }
        }
    }

    #[test]
    fn long_lines_agree_too() {
        let w = 9000;
        // A fixed pseudo-random set of lines up to the window size (splitmix64), both sides of
        // FAST_MAX_CELLS.
        let mut state = 11u64;
        let mut next = |n: u64| {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let z = (state ^ (state >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            ((z ^ (z >> 29)) % n) as usize
        };
        for k in 0..3000 {
            let span = if k % 3 == 0 { 9000 } else { 4200 };
            let (s, e) = ((next(span as u64), next(span as u64)), (next(span as u64), next(span as u64)));
            let (fast, reference) = both(w, s, e);
            assert_eq!(fast, reference, "line {s:?} -> {e:?}");
        }
    }
}
