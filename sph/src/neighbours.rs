//! Cell-linked-list neighbour search: a uniform grid of cells as wide as the
//! kernel support, rebuilt each step by a stable counting sort of particles by
//! cell. All buffers are kept between rebuilds (no allocation per step once
//! the particle count is steady). Neighbours of a point are visited in a fixed
//! order (cell rows bottom to top, then sorted order within a row), so sums over
//! them are bit-for-bit repeatable whatever the thread count.

use rayon::prelude::*;

#[derive(Clone, Debug)]
pub struct CellGrid {
    origin: [f64; 2],
    cell: f64,
    inv_cell: f64,
    /// Cells scanned on each side of a point's own cell (support = span * cell).
    span: usize,
    nx: usize,
    ny: usize,
    /// Start of each cell in `sorted`; length nx * ny + 1.
    cell_start: Vec<u32>,
    /// Particle indices ordered by cell (stable: by index within a cell).
    sorted: Vec<u32>,
    cell_of: Vec<u32>,
    cursor: Vec<u32>,
    /// End of each cell's leading group in `sorted`: the particles with index
    /// below the `n_first` of the last rebuild (the sort is stable, so they
    /// come first in their cell). Length nx * ny.
    first_end: Vec<u32>,
    /// Per-chunk totals of the parallel prefix sum.
    chunk_sums: Vec<u32>,
}

/// Cells per task of the rebuild's parallel passes over the grid.
const SCAN_CHUNK: usize = 16 * 1024;

/// Replaces each entry of c by the sum of the entries up to and including it
/// (with the counts of cell k in c[k + 1] and c[0] = 0, c[k] becomes the start
/// of cell k): chunk totals in parallel, their scan, then each
/// chunk offset in parallel. Integer sums, so the result is exact whatever
/// the thread count.
fn running_totals_in_place(c: &mut [u32], sums: &mut Vec<u32>) {
    sums.clear();
    sums.par_extend(c.par_chunks(SCAN_CHUNK).map(|ch| ch.iter().sum::<u32>()));
    let mut run = 0u32;
    for s in sums.iter_mut() {
        let total = *s;
        *s = run;
        run += total;
    }
    c.par_chunks_mut(SCAN_CHUNK).zip(sums.par_iter()).for_each(|(ch, &offset)| {
        let mut run = offset;
        for v in ch.iter_mut() {
            run += *v;
            *v = run;
        }
    });
}

impl CellGrid {
    /// A grid covering [lo, hi] with cells as wide as `cell` (the kernel support).
    pub fn new(lo: [f64; 2], hi: [f64; 2], cell: f64) -> Self {
        Self::with_span(lo, hi, cell, 1)
    }

    /// A grid for searches within `support`, with cells support / span wide:
    /// span = 2 scans 5 x 5 half-size cells, an area of 6.25 support^2 instead
    /// of 9, so fewer candidates are tested and rejected.
    pub fn with_span(lo: [f64; 2], hi: [f64; 2], support: f64, span: usize) -> Self {
        let span = span.max(1);
        let cell = support / span as f64;
        assert!(cell > 0.0 && hi[0] >= lo[0] && hi[1] >= lo[1]);
        let nx = (((hi[0] - lo[0]) / cell).floor() as usize + 1).max(1);
        let ny = (((hi[1] - lo[1]) / cell).floor() as usize + 1).max(1);
        CellGrid { origin: lo, cell, inv_cell: 1.0 / cell, span, nx, ny, cell_start: vec![0; nx * ny + 1], sorted: Vec::new(), cell_of: Vec::new(), cursor: vec![0; nx * ny], first_end: vec![0; nx * ny], chunk_sums: Vec::new() }
    }

    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// Cell coordinates of a point, clamped to the grid (a particle outside the
    /// grid is a blow-up the solver reports; clamping keeps the search safe).
    #[inline]
    pub fn cell_coords(&self, x: f64, y: f64) -> (usize, usize) {
        self.clone_shape().cell_coords(x, y)
    }

    /// Re-sorts the particles at positions (x, y) into cells.
    pub fn rebuild(&mut self, x: &[f64], y: &[f64]) {
        self.rebuild_split(x, y, x.len());
    }

    /// Re-sorts into cells as `rebuild`, and records in each cell where the
    /// particles with index below `n_first` end, for
    /// `for_each_neighbour_below` (fluid first, then walls and solid dummies:
    /// a dummy's sums run over the fluid only).
    pub fn rebuild_split(&mut self, x: &[f64], y: &[f64], n_first: usize) {
        let n = x.len();
        let n_first = n_first.min(n);
        assert_eq!(n, y.len());
        self.cell_of.resize(n, 0);
        self.sorted.resize(n, 0);
        let nx = self.nx;
        let g = self.clone_shape();
        let cells: &mut [u32] = &mut self.cell_of;
        cells.par_iter_mut().enumerate().with_min_len(4096).for_each(|(i, c)| {
            let (cx, cy) = g.cell_coords(x[i], y[i]);
            *c = (cy * nx + cx) as u32;
        });
        // Stable counting sort: counts, their prefix sum (in parallel: a grid
        // has many more cells than particles), then the scatter in index order.
        self.cell_start.par_chunks_mut(SCAN_CHUNK).for_each(|c| c.fill(0));
        for &c in self.cell_of.iter() {
            self.cell_start[c as usize + 1] += 1;
        }
        running_totals_in_place(&mut self.cell_start, &mut self.chunk_sums);
        let nc = self.nx * self.ny;
        self.cursor.par_chunks_mut(SCAN_CHUNK).zip(self.cell_start[..nc].par_chunks(SCAN_CHUNK)).for_each(|(d, s)| d.copy_from_slice(s));
        for (i, &c) in self.cell_of[..n_first].iter().enumerate() {
            let slot = &mut self.cursor[c as usize];
            self.sorted[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.first_end.par_chunks_mut(SCAN_CHUNK).zip(self.cursor.par_chunks(SCAN_CHUNK)).for_each(|(d, s)| d.copy_from_slice(s));
        for (i, &c) in self.cell_of.iter().enumerate().skip(n_first) {
            let slot = &mut self.cursor[c as usize];
            self.sorted[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    fn clone_shape(&self) -> GridShape {
        GridShape { origin: self.origin, inv_cell: self.inv_cell, nx: self.nx, ny: self.ny }
    }

    /// Particle indices in cell order (a permutation that makes storage cell-ordered).
    pub fn sorted_indices(&self) -> &[u32] {
        &self.sorted
    }

    /// The cells a search from (px, py) scans: columns x_lo..=x_hi and rows
    /// y_lo..=y_hi, `span` on each side of its own, within the grid.
    #[inline]
    fn window(&self, px: f64, py: f64) -> (usize, usize, usize, usize) {
        let (cx, cy) = self.cell_coords(px, py);
        let sp = self.span;
        let x_lo = cx.saturating_sub(sp);
        let x_hi = (cx + sp).min(self.nx - 1);
        let y_lo = cy.saturating_sub(sp);
        let y_hi = (cy + sp).min(self.ny - 1);
        (x_lo, x_hi, y_lo, y_hi)
    }

    /// Calls `f(j, dx, dy, r2)` for every particle j with r2 = |p - x_j|^2 < r2max,
    /// where (dx, dy) = p - x_j. `r2max` must not exceed (span * cell size)^2.
    #[inline]
    pub fn for_each_neighbour<F: FnMut(usize, f64, f64, f64)>(&self, px: f64, py: f64, r2max: f64, x: &[f64], y: &[f64], mut f: F) {
        let (x_lo, x_hi, y_lo, y_hi) = self.window(px, py);
        for row in y_lo..=y_hi {
            let a = self.cell_start[row * self.nx + x_lo] as usize;
            let b = self.cell_start[row * self.nx + x_hi + 1] as usize;
            scan(&self.sorted[a..b], px, py, r2max, x, y, &mut f);
        }
    }

    /// As `for_each_neighbour`, over the particles with index below the
    /// `n_first` of the last `rebuild_split` only, in the same order (so a sum
    /// over them is bit for bit the one `for_each_neighbour` with a filter
    /// gives), without testing the others: cell by cell, each cell's leading
    /// group.
    #[inline]
    pub fn for_each_neighbour_below<F: FnMut(usize, f64, f64, f64)>(&self, px: f64, py: f64, r2max: f64, x: &[f64], y: &[f64], mut f: F) {
        let (x_lo, x_hi, y_lo, y_hi) = self.window(px, py);
        for row in y_lo..=y_hi {
            for c in row * self.nx + x_lo..=row * self.nx + x_hi {
                let a = self.cell_start[c] as usize;
                let b = self.first_end[c] as usize;
                scan(&self.sorted[a..b], px, py, r2max, x, y, &mut f);
            }
        }
    }
}

/// Calls `f(j, dx, dy, r2)` for each j of `js` within sqrt(r2max) of (px, py).
#[inline(always)]
fn scan<F: FnMut(usize, f64, f64, f64)>(js: &[u32], px: f64, py: f64, r2max: f64, x: &[f64], y: &[f64], f: &mut F) {
    for &j in js {
        let j = j as usize;
        let dx = px - x[j];
        let dy = py - y[j];
        let r2 = dx * dx + dy * dy;
        if r2 < r2max {
            f(j, dx, dy, r2);
        }
    }
}

#[derive(Clone, Copy)]
struct GridShape {
    origin: [f64; 2],
    inv_cell: f64,
    nx: usize,
    ny: usize,
}

impl GridShape {
    #[inline]
    fn cell_coords(&self, x: f64, y: f64) -> (usize, usize) {
        // floor, then clamp to the grid, without a call to libm's floor (the
        // baseline x86-64 target has no rounding instruction): `as` truncates
        // towards zero and saturates, sending negatives and NaN to 0, and
        // truncation is floor for the non-negative rest.
        let cx = (((x - self.origin[0]) * self.inv_cell) as usize).min(self.nx - 1);
        let cy = (((y - self.origin[1]) * self.inv_cell) as usize).min(self.ny - 1);
        (cx, cy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The cell list finds exactly the pairs brute force finds, also for points
        /// outside the grid (clamped into its edge cells).
        #[test]
        fn matches_brute_force(pts in proptest::collection::vec((-0.4f64..1.4, -0.3f64..1.1), 1..400),
                               radius in 0.01f64..0.3) {
            let x: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let y: Vec<f64> = pts.iter().map(|p| p.1).collect();
            for span in [1, 2, 3] {
            let mut g = CellGrid::with_span([-0.2, -0.1], [1.2, 0.9], radius, span);
            g.rebuild(&x, &y);
            let n_first = x.len() / 3;
            let mut gs = g.clone();
            gs.rebuild_split(&x, &y, n_first);
            let r2 = radius * radius;
            for i in 0..x.len() {
                let mut found = Vec::new();
                g.for_each_neighbour(x[i], y[i], r2, &x, &y, |j, _, _, _| found.push(j));
                found.sort();
                let brute: Vec<usize> = (0..x.len()).filter(|&j| {
                    let (dx, dy) = (x[i] - x[j], y[i] - y[j]);
                    dx * dx + dy * dy < r2
                }).collect();
                prop_assert_eq!(found, brute);
                // The leading group alone, in the order the full walk visits it.
                let mut all = Vec::new();
                gs.for_each_neighbour(x[i], y[i], r2, &x, &y, |j, _, _, _| if j < n_first { all.push(j) });
                let mut below = Vec::new();
                gs.for_each_neighbour_below(x[i], y[i], r2, &x, &y, |j, _, _, _| below.push(j));
                prop_assert_eq!(below, all);
            }
            }
        }
    }

    #[test]
    fn sorted_is_a_stable_permutation() {
        let x = vec![0.9, 0.1, 0.5, 0.1, 0.9];
        let y = vec![0.1, 0.1, 0.1, 0.1, 0.1];
        let mut g = CellGrid::new([0.0, 0.0], [1.0, 1.0], 0.3);
        g.rebuild(&x, &y);
        assert_eq!(g.sorted_indices(), &[1, 3, 2, 0, 4]);
    }
}
