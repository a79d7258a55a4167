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
    /// Position of each particle in `sorted` (its inverse).
    position: Vec<u32>,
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
        CellGrid {
            origin: lo,
            cell,
            inv_cell: 1.0 / cell,
            span,
            nx,
            ny,
            cell_start: vec![0; nx * ny + 1],
            sorted: Vec::new(),
            cell_of: Vec::new(),
            position: Vec::new(),
            cursor: vec![0; nx * ny],
            first_end: vec![0; nx * ny],
            chunk_sums: Vec::new(),
        }
    }

    /// Becomes a copy of `o` in the buffers it has (a retake's rewind).
    pub fn copy_from(&mut self, o: &CellGrid) {
        let CellGrid { origin, cell, inv_cell, span, nx, ny, cell_start, sorted, cell_of, position, cursor, first_end, chunk_sums } = o;
        (self.origin, self.cell, self.inv_cell, self.span, self.nx, self.ny) = (*origin, *cell, *inv_cell, *span, *nx, *ny);
        for (d, s) in [
            (&mut self.cell_start, cell_start),
            (&mut self.sorted, sorted),
            (&mut self.cell_of, cell_of),
            (&mut self.position, position),
            (&mut self.cursor, cursor),
            (&mut self.first_end, first_end),
            (&mut self.chunk_sums, chunk_sums),
        ] {
            d.clone_from(s);
        }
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
        self.position.resize(n, 0);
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
            self.position[i] = *slot;
            *slot += 1;
        }
        self.first_end.par_chunks_mut(SCAN_CHUNK).zip(self.cursor.par_chunks(SCAN_CHUNK)).for_each(|(d, s)| d.copy_from_slice(s));
        for (i, &c) in self.cell_of.iter().enumerate().skip(n_first) {
            let slot = &mut self.cursor[c as usize];
            self.sorted[*slot as usize] = i as u32;
            self.position[i] = *slot;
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

    /// Bands of the pair sweep: rows of cells `span` tall, bottom to top.
    pub fn n_bands(&self) -> usize {
        self.ny.div_ceil(self.span)
    }

    /// The positions in `sorted_indices` of band k's particles: a contiguous
    /// range, as cells are numbered row by row (k may be n_bands: empty).
    #[inline]
    pub fn band_positions(&self, k: usize) -> (usize, usize) {
        let row = |r: usize| self.cell_start[r.min(self.ny) * self.nx] as usize;
        (row(k * self.span), row((k + 1) * self.span))
    }

    /// The band of particle i and its position in `sorted_indices`.
    #[inline]
    pub fn band_and_position(&self, i: usize) -> (usize, usize) {
        ((self.cell_of[i] as usize / self.nx) / self.span, self.position[i] as usize)
    }

    /// Visits once each unordered pair {a, b} with r2 = |x_a - x_b|^2 < r2max
    /// whose first cell in the half stencil lies in band k, but pairs of two
    /// particles at or past the `n_first` of the last `rebuild_split` (two
    /// dummies): for each particle a of the band, `v.open(pa, a)`, then
    /// `v.pair(.., pb, b, dx, dy, r2)` for its pairs, then `v.close`
    /// (pa, pb: positions in `sorted_indices`; (dx, dy) = x_a - x_b). The
    /// half stencil of a cell: the particles after a in a's own cell, the
    /// next `span` cells of its row, and the 2 span + 1 cells around its
    /// column in each of the `span` rows above. So b lies in band k or k + 1:
    /// a sweep of band k reaches only the positions of bands k and k + 1,
    /// whatever the other bands do, and every pair is visited once over all
    /// bands, in a fixed order. `r2max` must not exceed (span * cell size)^2.
    pub fn sweep_band<V: PairVisitor>(&self, k: usize, r2max: f64, x: &[f64], y: &[f64], v: &mut V) {
        let (nx, ny, sp) = (self.nx, self.ny, self.span);
        let mut batch = Batch::new();
        let r1 = ((k + 1) * sp).min(ny);
        for row in k * sp..r1 {
            let up = (row + sp).min(ny - 1);
            for cx in 0..nx {
                let c = row * nx + cx;
                let (s, fe, e) = (self.cell_start[c] as usize, self.first_end[c] as usize, self.cell_start[c + 1] as usize);
                if s == e {
                    continue;
                }
                let (x_lo, x_hi) = (cx.saturating_sub(sp), (cx + sp).min(nx - 1));
                for pa in s..e {
                    let a = self.sorted[pa] as usize;
                    let (xa, ya) = (x[a], y[a]);
                    let mut own = v.open(pa, a);
                    // a's candidates, range by range, into one batch (a
                    // second only if they overflow it), so that its pairs
                    // run as one loop: one loop exit per particle to
                    // mispredict, not one per range.
                    let visit = |lo: usize, hi: usize, v: &mut V, own: &mut V::Own, batch: &mut Batch| {
                        for (chunk, js) in self.sorted[lo..hi].chunks(BATCH).enumerate() {
                            if batch.n + js.len() > BATCH_CAP {
                                batch.flush(v, own);
                            }
                            batch.filter(lo + chunk * BATCH, js, xa, ya, r2max, x, y);
                        }
                    };
                    if pa < fe {
                        // A leading (fluid) particle meets everything.
                        visit(pa + 1, self.cell_start[row * nx + x_hi + 1] as usize, v, &mut own, &mut batch);
                        for r in row + 1..=up {
                            visit(self.cell_start[r * nx + x_lo] as usize, self.cell_start[r * nx + x_hi + 1] as usize, v, &mut own, &mut batch);
                        }
                    } else {
                        // A dummy meets the leading group of each cell only
                        // (in its own cell, those come before it).
                        for cc in c + 1..=row * nx + x_hi {
                            visit(self.cell_start[cc] as usize, self.first_end[cc] as usize, v, &mut own, &mut batch);
                        }
                        for r in row + 1..=up {
                            for cc in r * nx + x_lo..=r * nx + x_hi {
                                visit(self.cell_start[cc] as usize, self.first_end[cc] as usize, v, &mut own, &mut batch);
                            }
                        }
                    }
                    batch.flush(v, &mut own);
                    v.close(pa, a, own);
                }
            }
        }
    }
}

/// What `CellGrid::sweep_band` calls: per particle a, `open` (its own state:
/// values held for its pairs, its own sums), `pair` for each of its pairs,
/// then `close`.
pub trait PairVisitor {
    type Own;
    fn open(&mut self, pa: usize, a: usize) -> Self::Own;
    fn pair(&mut self, own: &mut Self::Own, pb: usize, b: usize, dx: f64, dy: f64, r2: f64);
    fn close(&mut self, pa: usize, a: usize, own: Self::Own);
}

/// Candidates per call of `Batch::filter`.
const BATCH: usize = 64;
/// Pairs a batch holds (a power of two, at least BATCH).
const BATCH_CAP: usize = 128;

/// The candidates of a particle that lie within the support, found without a
/// branch per candidate: every candidate's values are written at the next
/// free slot and the slot advances only for those within reach. Whether a
/// candidate is a neighbour is a coin toss for the branch predictor (about
/// half of those scanned), so the filter and the pair terms that follow run
/// as two loops whose branches it can predict. The same pairs in the same
/// order as the test-and-call scan, so the same sums bit for bit.
struct Batch {
    /// Each kept candidate's position in the sorted order.
    pos: [u32; BATCH_CAP],
    j: [u32; BATCH_CAP],
    dx: [f64; BATCH_CAP],
    dy: [f64; BATCH_CAP],
    r2: [f64; BATCH_CAP],
    /// Pairs held.
    n: usize,
}

impl Batch {
    fn new() -> Self {
        Batch { pos: [0; BATCH_CAP], j: [0; BATCH_CAP], dx: [0.0; BATCH_CAP], dy: [0.0; BATCH_CAP], r2: [0.0; BATCH_CAP], n: 0 }
    }

    /// Adds, in order, the candidates `js` (at positions `lo..`, at most
    /// BATCH_CAP - n of them) with r2 = |p - x_j|^2 < r2max, each with
    /// (dx, dy) = p - x_j.
    #[inline(always)]
    fn filter(&mut self, lo: usize, js: &[u32], px: f64, py: f64, r2max: f64, x: &[f64], y: &[f64]) {
        let mut n = self.n;
        for (at, &j) in js.iter().enumerate() {
            let dx = px - x[j as usize];
            let dy = py - y[j as usize];
            let r2 = dx * dx + dy * dy;
            // n < BATCH_CAP (the caller's bound), so the mask only drops the bounds checks.
            let slot = n & (BATCH_CAP - 1);
            self.pos[slot] = (lo + at) as u32;
            self.j[slot] = j;
            self.dx[slot] = dx;
            self.dy[slot] = dy;
            self.r2[slot] = r2;
            n += (r2 < r2max) as usize;
        }
        self.n = n;
    }

    /// The held pairs to `v`, in order; empties the batch.
    #[inline(always)]
    fn flush<V: PairVisitor>(&mut self, v: &mut V, own: &mut V::Own) {
        for slot in 0..self.n.min(BATCH_CAP) {
            v.pair(own, self.pos[slot] as usize, self.j[slot] as usize, self.dx[slot], self.dy[slot], self.r2[slot]);
        }
        self.n = 0;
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
            // The band sweep: every pair once (but two past n_first), b in
            // band k or k + 1, positions consistent with the indices.
            let mut pairs = sweep_pairs(&gs, r2, &x, &y);
            let n = pairs.len();
            pairs.sort();
            pairs.dedup();
            prop_assert_eq!(n, pairs.len());
            let mut brute = Vec::new();
            for a in 0..x.len() {
                for b in a + 1..x.len() {
                    let (dx, dy) = (x[a] - x[b], y[a] - y[b]);
                    if dx * dx + dy * dy < r2 && (a < n_first || b < n_first) {
                        brute.push((a, b));
                    }
                }
            }
            prop_assert_eq!(pairs, brute);
            }
        }
    }

    /// Every band's pairs as (min, max) indices, each band checked by `Collect`.
    fn sweep_pairs(g: &CellGrid, r2: f64, x: &[f64], y: &[f64]) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for k in 0..g.n_bands() {
            let (lo, _) = g.band_positions(k);
            let (_, hi) = g.band_positions(k + 1);
            let mut v = Collect { g, k, lo, hi, x, y, pairs: &mut pairs };
            g.sweep_band(k, r2, x, y, &mut v);
        }
        pairs
    }

    struct Collect<'a> {
        g: &'a CellGrid,
        k: usize,
        lo: usize,
        hi: usize,
        x: &'a [f64],
        y: &'a [f64],
        pairs: &'a mut Vec<(usize, usize)>,
    }

    impl PairVisitor for Collect<'_> {
        /// (pa, a, the last pb visited).
        type Own = (usize, usize, usize);
        fn open(&mut self, pa: usize, a: usize) -> (usize, usize, usize) {
            assert_eq!(self.g.sorted_indices()[pa] as usize, a);
            assert_eq!(self.g.band_and_position(a), (self.k, pa));
            (pa, a, pa)
        }
        fn pair(&mut self, own: &mut (usize, usize, usize), pb: usize, b: usize, dx: f64, dy: f64, r2: f64) {
            let a = own.1;
            // a's pairs in storage order, after a itself (the order of the
            // sums, so a change in it would show here).
            assert!(pb > own.2, "pairs of {a} out of order");
            own.2 = pb;
            assert_eq!(r2, dx * dx + dy * dy);
            assert_eq!(self.g.sorted_indices()[pb] as usize, b);
            assert!(pb >= self.lo && pb < self.hi && self.g.band_and_position(b).0 <= self.k + 1);
            assert_eq!((dx, dy), (self.x[a] - self.x[b], self.y[a] - self.y[b]));
            self.pairs.push((a.min(b), a.max(b)));
        }
        fn close(&mut self, pa: usize, a: usize, own: (usize, usize, usize)) {
            assert_eq!((own.0, own.1), (pa, a));
        }
    }

    /// The sweep's branch-free filter works in batches of candidates: a
    /// cluster far denser than a batch (every point within reach of every
    /// other, in one cell) still gives each pair once, in order.
    #[test]
    fn sweep_band_in_a_dense_cluster() {
        let n = 700;
        let x: Vec<f64> = (0..n).map(|i| 0.5 + 0.01 * ((i * 37 % 101) as f64 / 101.0)).collect();
        let y: Vec<f64> = (0..n).map(|i| 0.5 + 0.01 * ((i * 53 % 97) as f64 / 97.0)).collect();
        let r2 = 0.1 * 0.1;
        let mut g = CellGrid::with_span([0.0, 0.0], [1.0, 1.0], 0.1, 2);
        g.rebuild_split(&x, &y, n);
        let mut pairs = sweep_pairs(&g, r2, &x, &y);
        assert_eq!(pairs.len(), n * (n - 1) / 2);
        pairs.sort();
        pairs.dedup();
        assert_eq!(pairs.len(), n * (n - 1) / 2);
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
