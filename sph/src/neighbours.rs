//! Cell-linked-list neighbour search in `D` = 2 or 3 dimensions: a uniform
//! grid of cells as wide as the kernel support (or a fraction of it), rebuilt
//! each step by a stable counting sort of particles by cell. All buffers are
//! kept between rebuilds (no allocation per step once the particle count is
//! steady). Neighbours of a point are visited in a fixed order (planes, then
//! rows, bottom to top, then sorted order within a row), so sums over them are
//! bit-for-bit repeatable whatever the thread count.
//!
//! The grid is held as three levels of cells: (x, y, z) in 3-D and (x, 1, y)
//! in 2-D, so that cells are numbered row by row within planes stacked along
//! the last axis, and one walk serves both dimensions (a 2-D grid is a single
//! plane of rows). The pair sweep's bands are slabs of planes along that
//! last axis: a band's pairs reach only the next band, which is what a split
//! of the grid over processes by slabs with a one-band halo needs.
//!
//! Any axis may be periodic (`with_periods`): its cells then tile the period
//! exactly, a search window that runs past a face continues at the other
//! with the point shifted by a period, and every pair is found at its
//! nearest image. The pair sweep's bands run along the last axis, so
//! `sweep_band` needs that axis bounded (a band's pairs reach only the band
//! above); the searches from a point take any.

use rayon::prelude::*;

#[derive(Clone, Debug)]
pub struct CellGrid<const D: usize> {
    origin: [f64; D],
    cell: f64,
    /// 1 / cell width at each level (a periodic level's cells tile its period).
    inv_cell: [f64; 3],
    /// The period of each level (0: bounded), of `periods`' axes.
    period: [f64; 3],
    periods: crate::Periods<D>,
    /// Cells scanned on each side of a point's own cell (support = span * cell).
    span: usize,
    /// Cells along the three levels: [nx, ny, nz] in 3-D, [nx, 1, ny] in 2-D.
    n: [usize; 3],
    /// Start of each cell in `sorted`; length n0 n1 n2 + 1.
    cell_start: Vec<u32>,
    /// Particle indices ordered by cell (stable: by index within a cell).
    sorted: Vec<u32>,
    cell_of: Vec<u32>,
    /// Position of each particle in `sorted` (its inverse).
    position: Vec<u32>,
    cursor: Vec<u32>,
    /// End of each cell's leading group in `sorted`: the particles with index
    /// below the `n_first` of the last rebuild (the sort is stable, so they
    /// come first in their cell). One per cell.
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

/// The grid level of each axis: x, y, z in 3-D; x and the last level in 2-D.
#[inline(always)]
const fn level_of(d: usize, axis: usize) -> usize {
    if d == 2 && axis == 1 {
        2
    } else {
        axis
    }
}

impl<const D: usize> CellGrid<D> {
    /// A grid covering [lo, hi] with cells as wide as `cell` (the kernel support).
    pub fn new(lo: [f64; D], hi: [f64; D], cell: f64) -> Self {
        Self::with_span(lo, hi, cell, 1)
    }

    /// A grid for searches within `support`, with cells support / span wide:
    /// span = 2 scans 5 x 5 half-size cells in 2-D, an area of 6.25 support^2
    /// instead of 9 (5^3 of 15.6 support^3 instead of 27 in 3-D), so fewer
    /// candidates are tested and rejected.
    pub fn with_span(lo: [f64; D], hi: [f64; D], support: f64, span: usize) -> Self {
        Self::with_periods(lo, hi, support, span, [false; D])
    }

    /// As `with_span`, with the axes flagged in `periodic` repeating over
    /// [lo, hi) (`Periods`): along each, the period split into the fewest
    /// cells at least support / span wide, and at least 2 span + 1 of them
    /// (a period over 2.5 supports for span 2), so that a window never meets
    /// a cell twice. With the last axis periodic, `sweep_band` is refused.
    pub fn with_periods(lo: [f64; D], hi: [f64; D], support: f64, span: usize, periodic: [bool; D]) -> Self {
        assert!(D == 2 || D == 3, "a cell grid is 2-D or 3-D");
        let span = span.max(1);
        let cell = support / span as f64;
        assert!(cell > 0.0 && (0..D).all(|a| hi[a] >= lo[a]));
        let (mut n, mut inv_cell, mut period) = ([1usize; 3], [1.0 / cell; 3], [0.0; 3]);
        for a in 0..D {
            let (l, len) = (level_of(D, a), hi[a] - lo[a]);
            if periodic[a] {
                n[l] = (len / cell).floor() as usize;
                assert!(n[l] > 2 * span, "a period of {len} holds {} cells of {cell}: at least {} needed", n[l], 2 * span + 1);
                (inv_cell[l], period[l]) = (n[l] as f64 / len, len);
            } else {
                n[l] = ((len / cell).floor() as usize + 1).max(1);
            }
        }
        let nc = n[0] * n[1] * n[2];
        CellGrid {
            origin: lo,
            cell,
            inv_cell,
            period,
            periods: crate::Periods::new(lo, hi, periodic),
            span,
            n,
            cell_start: vec![0; nc + 1],
            sorted: Vec::new(),
            cell_of: Vec::new(),
            position: Vec::new(),
            cursor: vec![0; nc],
            first_end: vec![0; nc],
            chunk_sums: Vec::new(),
        }
    }

    /// Becomes a copy of `o` in the buffers it has (a retake's rewind).
    pub fn copy_from(&mut self, o: &CellGrid<D>) {
        let CellGrid { origin, cell, inv_cell, period, periods, span, n, cell_start, sorted, cell_of, position, cursor, first_end, chunk_sums } = o;
        (self.origin, self.cell, self.inv_cell, self.period, self.periods, self.span, self.n) = (*origin, *cell, *inv_cell, *period, *periods, *span, *n);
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

    /// The periodic axes the grid searches across.
    pub fn periods(&self) -> &crate::Periods<D> {
        &self.periods
    }

    /// Cells along each axis.
    pub fn dims(&self) -> [usize; D] {
        std::array::from_fn(|a| self.n[level_of(D, a)])
    }

    /// Cell coordinates of a point along each axis, clamped to the grid (a
    /// particle outside the grid is a blow-up the solver reports; clamping
    /// keeps the search safe).
    #[inline]
    pub fn cell_coords(&self, p: [f64; D]) -> [usize; D] {
        let l = self.clone_shape().levels(p);
        std::array::from_fn(|a| l[level_of(D, a)])
    }

    /// Re-sorts the particles at positions `pos` (one slice per axis) into cells.
    pub fn rebuild(&mut self, pos: [&[f64]; D]) {
        self.rebuild_split(pos, pos[0].len());
    }

    /// Re-sorts into cells as `rebuild`, and records in each cell where the
    /// particles with index below `n_first` end, for
    /// `for_each_neighbour_below` (fluid first, then walls and solid dummies:
    /// a dummy's sums run over the fluid only).
    pub fn rebuild_split(&mut self, pos: [&[f64]; D], n_first: usize) {
        let n = pos[0].len();
        let n_first = n_first.min(n);
        assert!(pos.iter().all(|c| c.len() == n));
        self.cell_of.resize(n, 0);
        self.sorted.resize(n, 0);
        self.position.resize(n, 0);
        let g = self.clone_shape();
        let cells: &mut [u32] = &mut self.cell_of;
        cells.par_iter_mut().enumerate().with_min_len(4096).for_each(|(i, c)| {
            *c = g.index(g.levels(std::array::from_fn(|a| pos[a][i]))) as u32;
        });
        // Stable counting sort: counts, their prefix sum (in parallel: a grid
        // has many more cells than particles), then the scatter in index order.
        self.cell_start.par_chunks_mut(SCAN_CHUNK).for_each(|c| c.fill(0));
        for &c in self.cell_of.iter() {
            self.cell_start[c as usize + 1] += 1;
        }
        running_totals_in_place(&mut self.cell_start, &mut self.chunk_sums);
        let nc = self.n[0] * self.n[1] * self.n[2];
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

    fn clone_shape(&self) -> GridShape<D> {
        GridShape { origin: self.origin, inv_cell: self.inv_cell, n: self.n }
    }

    /// The cells `from..=to` (signed) at level l as at most two runs within
    /// the grid: a bounded level clips them; a periodic one continues past a
    /// face at the other, with the shift s the point takes there (p - s is
    /// the point's image beside those cells: +L past the top, -L below 0).
    #[inline(always)]
    fn runs(&self, l: usize, from: isize, to: isize) -> Runs {
        let n = self.n[l] as isize;
        let mut r = Runs { len: 0, run: [(0, 0, 0.0); 2] };
        let mut push = |lo: isize, hi: isize, s: f64| {
            if lo <= hi {
                r.run[r.len] = (lo as usize, hi as usize, s);
                r.len += 1;
            }
        };
        if self.period[l] > 0.0 {
            push(from.max(-n) + n, (-1).min(to) + n, -self.period[l]);
            push(from.max(0), to.min(n - 1), 0.0);
            push(from.max(n) - n, to.min(2 * n - 1) - n, self.period[l]);
        } else {
            push(from.max(0), to.min(n - 1), 0.0);
        }
        r
    }

    /// p - s for the shifts of the runs at levels (x, y, z): the point's
    /// image (p itself, bit for bit, where every shift is 0).
    #[inline(always)]
    fn image(p: [f64; D], s: [f64; 3]) -> [f64; D] {
        std::array::from_fn(|a| p[a] - s[level_of(D, a)])
    }

    /// Particle indices in cell order (a permutation that makes storage cell-ordered).
    pub fn sorted_indices(&self) -> &[u32] {
        &self.sorted
    }

    /// The first cell of row (plane z, row y) at the grid's levels.
    #[inline(always)]
    fn row(&self, z: usize, y: usize) -> usize {
        (z * self.n[1] + y) * self.n[0]
    }

    /// Calls `f(j, d, r2)` for every particle j with r2 = |p - x_j|^2 < r2max,
    /// where d = p - x_j (at j's nearest image along a periodic axis).
    /// `r2max` must not exceed (span * cell size)^2.
    #[inline]
    pub fn for_each_neighbour<F: FnMut(usize, [f64; D], f64)>(&self, p: [f64; D], r2max: f64, pos: [&[f64]; D], mut f: F) {
        self.for_each_window_row(p, |q, row, x0, x1| {
            let a = self.cell_start[row + x0] as usize;
            let b = self.cell_start[row + x1 + 1] as usize;
            scan(&self.sorted[a..b], q, r2max, pos, &mut f);
        });
    }

    /// As `for_each_neighbour`, over the particles with index below the
    /// `n_first` of the last `rebuild_split` only, in the same order (so a sum
    /// over them is bit for bit the one `for_each_neighbour` with a filter
    /// gives), without testing the others: cell by cell, each cell's leading
    /// group.
    #[inline]
    pub fn for_each_neighbour_below<F: FnMut(usize, [f64; D], f64)>(&self, p: [f64; D], r2max: f64, pos: [&[f64]; D], mut f: F) {
        self.for_each_window_row(p, |q, row, x0, x1| {
            for c in row + x0..=row + x1 {
                let a = self.cell_start[c] as usize;
                let b = self.first_end[c] as usize;
                scan(&self.sorted[a..b], q, r2max, pos, &mut f);
            }
        });
    }

    /// The window a search from p scans, `span` cells on each side of its
    /// own at each level, as runs of cells along rows: `f(q, row, x0, x1)`
    /// for the cells x0..=x1 of the row starting at cell `row`, with q the
    /// point's image beside them. Planes, then rows, bottom to top.
    #[inline(always)]
    fn for_each_window_row(&self, p: [f64; D], mut f: impl FnMut([f64; D], usize, usize, usize)) {
        let c = self.clone_shape().levels(p);
        let sp = self.span as isize;
        let [rx, ry, rz] = std::array::from_fn::<Runs, 3, _>(|l| self.runs(l, c[l] as isize - sp, c[l] as isize + sp));
        for &(z0, z1, sz) in rz.runs() {
            for z in z0..=z1 {
                for &(y0, y1, sy) in ry.runs() {
                    for y in y0..=y1 {
                        let row = self.row(z, y);
                        for &(x0, x1, sx) in rx.runs() {
                            f(Self::image(p, [sx, sy, sz]), row, x0, x1);
                        }
                    }
                }
            }
        }
    }

    /// Bands of the pair sweep: slabs of cells `span` thick along the last
    /// axis, bottom to top.
    pub fn n_bands(&self) -> usize {
        self.n[2].div_ceil(self.span)
    }

    /// The positions in `sorted_indices` of band k's particles: a contiguous
    /// range, as cells are numbered plane by plane (k may be n_bands: empty).
    #[inline]
    pub fn band_positions(&self, k: usize) -> (usize, usize) {
        let plane = |r: usize| self.cell_start[r.min(self.n[2]) * self.n[1] * self.n[0]] as usize;
        (plane(k * self.span), plane((k + 1) * self.span))
    }

    /// The band of particle i and its position in `sorted_indices`.
    #[inline]
    pub fn band_and_position(&self, i: usize) -> (usize, usize) {
        ((self.cell_of[i] as usize / (self.n[0] * self.n[1])) / self.span, self.position[i] as usize)
    }

    /// Visits once each unordered pair {a, b} with r2 = |x_a - x_b|^2 < r2max
    /// whose first cell in the half stencil lies in band k, but pairs of two
    /// particles at or past the `n_first` of the last `rebuild_split` (two
    /// dummies): for each particle a of the band, `v.open(pa, a)`, then
    /// `v.pair(.., pb, b, d, r2)` for its pairs, then `v.close`
    /// (pa, pb: positions in `sorted_indices`; d = x_a - x_b). The half
    /// stencil of a cell: the particles after a in a's own cell, the next
    /// `span` cells of its row, the 2 span + 1 cells around its column in
    /// each of the `span` rows above in its plane, and the (2 span + 1)^2
    /// cells around it in each of the `span` planes above (in 2-D, a single
    /// plane of rows: the rows above). So b lies in band k or k + 1: a sweep
    /// of band k reaches only the positions of bands k and k + 1, whatever
    /// the other bands do, and every pair is visited once over all bands, in
    /// a fixed order. `r2max` must not exceed (span * cell size)^2.
    pub fn sweep_band<V: PairVisitor<D>>(&self, k: usize, r2max: f64, pos: [&[f64]; D], v: &mut V) {
        assert!(self.period[2] == 0.0, "the bands run along the last axis: it must be bounded for the sweep");
        let ([_, n1, n2], sp) = (self.n, self.span);
        let spi = sp as isize;
        let mut batch = Batch::<D>::new();
        let z1 = ((k + 1) * sp).min(n2);
        for z in k * sp..z1 {
            let z_up = (z + sp).min(n2 - 1);
            for y in 0..n1 {
                let yi = y as isize;
                // The rows above in the plane, and those around y in the planes above.
                let (above, around) = (self.runs(1, yi + 1, yi + spi), self.runs(1, yi - spi, yi + spi));
                let row = self.row(z, y);
                for cx in 0..self.n[0] {
                    let c = row + cx;
                    let (s, fe, e) = (self.cell_start[c] as usize, self.first_end[c] as usize, self.cell_start[c + 1] as usize);
                    if s == e {
                        continue;
                    }
                    let xi = cx as isize;
                    let (ahead, xs) = (self.runs(0, xi + 1, xi + spi), self.runs(0, xi - spi, xi + spi));
                    for pa in s..e {
                        let a = self.sorted[pa] as usize;
                        let pa_x: [f64; D] = std::array::from_fn(|ax| pos[ax][a]);
                        let mut own = v.open(pa, a);
                        // a's candidates, range by range, into one batch (a
                        // second only if they overflow it), so that its pairs
                        // run as one loop: one loop exit per particle to
                        // mispredict, not one per range. q: a's image
                        // beside the range.
                        let visit = |lo: usize, hi: usize, q: [f64; D], v: &mut V, own: &mut V::Own, batch: &mut Batch<D>| {
                            for (chunk, js) in self.sorted[lo..hi].chunks(BATCH).enumerate() {
                                if batch.n + js.len() > BATCH_CAP {
                                    batch.flush(v, own);
                                }
                                batch.filter(lo + chunk * BATCH, js, q, r2max, pos);
                            }
                        };
                        // Each run of cells of a row, as the leading (fluid)
                        // particle a meets them (all of each cell) or as a
                        // dummy does (each cell's leading group only).
                        let dummy = pa >= fe;
                        let cells = |r: usize, x0: usize, x1: usize, q: [f64; D], v: &mut V, own: &mut V::Own, batch: &mut Batch<D>| {
                            if dummy {
                                for cc in r + x0..=r + x1 {
                                    visit(self.cell_start[cc] as usize, self.first_end[cc] as usize, q, v, own, batch);
                                }
                            } else {
                                visit(self.cell_start[r + x0] as usize, self.cell_start[r + x1 + 1] as usize, q, v, own, batch);
                            }
                        };
                        // Its own row: the rest of its cell (for a dummy, the
                        // leading group comes before it: nothing), then the
                        // cells ahead; the unshifted run ahead joins the
                        // cell's rest in one range.
                        let mut runs_ahead = ahead.runs();
                        if !dummy {
                            match runs_ahead.first() {
                                Some(&(x0, x1, sx)) if sx == 0.0 && x0 == cx + 1 => {
                                    visit(pa + 1, self.cell_start[row + x1 + 1] as usize, pa_x, v, &mut own, &mut batch);
                                    runs_ahead = &runs_ahead[1..];
                                }
                                _ => visit(pa + 1, e, pa_x, v, &mut own, &mut batch),
                            }
                        }
                        for &(x0, x1, sx) in runs_ahead {
                            cells(row, x0, x1, Self::image(pa_x, [sx, 0.0, 0.0]), v, &mut own, &mut batch);
                        }
                        for &(y0, y1, sy) in above.runs() {
                            for yy in y0..=y1 {
                                for &(x0, x1, sx) in xs.runs() {
                                    cells(self.row(z, yy), x0, x1, Self::image(pa_x, [sx, sy, 0.0]), v, &mut own, &mut batch);
                                }
                            }
                        }
                        for zz in z + 1..=z_up {
                            for &(y0, y1, sy) in around.runs() {
                                for yy in y0..=y1 {
                                    for &(x0, x1, sx) in xs.runs() {
                                        cells(self.row(zz, yy), x0, x1, Self::image(pa_x, [sx, sy, 0.0]), v, &mut own, &mut batch);
                                    }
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
}

/// What `CellGrid::sweep_band` calls: per particle a, `open` (its own state:
/// values held for its pairs, its own sums), `pair` for each of its pairs,
/// then `close`.
pub trait PairVisitor<const D: usize> {
    type Own;
    fn open(&mut self, pa: usize, a: usize) -> Self::Own;
    fn pair(&mut self, own: &mut Self::Own, pb: usize, b: usize, d: [f64; D], r2: f64);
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
struct Batch<const D: usize> {
    /// Each kept candidate's position in the sorted order.
    pos: [u32; BATCH_CAP],
    j: [u32; BATCH_CAP],
    d: [[f64; BATCH_CAP]; D],
    r2: [f64; BATCH_CAP],
    /// Pairs held.
    n: usize,
}

impl<const D: usize> Batch<D> {
    fn new() -> Self {
        Batch { pos: [0; BATCH_CAP], j: [0; BATCH_CAP], d: [[0.0; BATCH_CAP]; D], r2: [0.0; BATCH_CAP], n: 0 }
    }

    /// Adds, in order, the candidates `js` (at positions `lo..`, at most
    /// BATCH_CAP - n of them) with r2 = |p - x_j|^2 < r2max, each with
    /// d = p - x_j.
    #[inline(always)]
    fn filter(&mut self, lo: usize, js: &[u32], p: [f64; D], r2max: f64, x: [&[f64]; D]) {
        let mut n = self.n;
        for (at, &j) in js.iter().enumerate() {
            let d: [f64; D] = std::array::from_fn(|a| p[a] - x[a][j as usize]);
            let r2 = crate::math::norm2(&d);
            // n < BATCH_CAP (the caller's bound), so the mask only drops the bounds checks.
            let slot = n & (BATCH_CAP - 1);
            self.pos[slot] = (lo + at) as u32;
            self.j[slot] = j;
            for a in 0..D {
                self.d[a][slot] = d[a];
            }
            self.r2[slot] = r2;
            n += (r2 < r2max) as usize;
        }
        self.n = n;
    }

    /// The held pairs to `v`, in order; empties the batch.
    #[inline(always)]
    fn flush<V: PairVisitor<D>>(&mut self, v: &mut V, own: &mut V::Own) {
        for slot in 0..self.n.min(BATCH_CAP) {
            v.pair(own, self.pos[slot] as usize, self.j[slot] as usize, std::array::from_fn(|a| self.d[a][slot]), self.r2[slot]);
        }
        self.n = 0;
    }
}

/// Calls `f(j, d, r2)` for each j of `js` within sqrt(r2max) of p.
#[inline(always)]
fn scan<const D: usize, F: FnMut(usize, [f64; D], f64)>(js: &[u32], p: [f64; D], r2max: f64, x: [&[f64]; D], f: &mut F) {
    for &j in js {
        let j = j as usize;
        let d: [f64; D] = std::array::from_fn(|a| p[a] - x[a][j]);
        let r2 = crate::math::norm2(&d);
        if r2 < r2max {
            f(j, d, r2);
        }
    }
}

#[derive(Clone, Copy)]
struct GridShape<const D: usize> {
    origin: [f64; D],
    inv_cell: [f64; 3],
    n: [usize; 3],
}

/// At most two runs of cells along a level, each (first, last, shift).
#[derive(Clone, Copy)]
struct Runs {
    len: usize,
    run: [(usize, usize, f64); 2],
}

impl Runs {
    #[inline(always)]
    fn runs(&self) -> &[(usize, usize, f64)] {
        &self.run[..self.len]
    }
}

impl<const D: usize> GridShape<D> {
    /// A point's cell at the grid's three levels.
    #[inline]
    fn levels(&self, p: [f64; D]) -> [usize; 3] {
        // floor, then clamp to the grid, without a call to libm's floor (the
        // baseline x86-64 target has no rounding instruction): `as` truncates
        // towards zero and saturates, sending negatives and NaN to 0, and
        // truncation is floor for the non-negative rest.
        let mut l = [0usize; 3];
        for a in 0..D {
            let lv = level_of(D, a);
            l[lv] = (((p[a] - self.origin[a]) * self.inv_cell[lv]) as usize).min(self.n[lv] - 1);
        }
        l
    }

    #[inline(always)]
    fn index(&self, l: [usize; 3]) -> usize {
        (l[2] * self.n[1] + l[1]) * self.n[0] + l[0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Every check of the search against brute force, for points `x` (one
    /// Vec per axis) in a grid over [lo, hi].
    fn check_against_brute_force<const D: usize>(x: &[Vec<f64>; D], lo: [f64; D], hi: [f64; D], radius: f64, periodic: [bool; D]) -> Result<(), TestCaseError> {
        let n = x[0].len();
        let pos: [&[f64]; D] = std::array::from_fn(|a| x[a].as_slice());
        let pt = |i: usize| -> [f64; D] { std::array::from_fn(|a| x[a][i]) };
        let periods = crate::Periods::new(lo, hi, periodic);
        let dist2 = |i: usize, j: usize| crate::math::norm2(&periods.separation(&pt(i), &pt(j)));
        for span in [1, 2, 3] {
            // (A period must hold 2 span + 1 cells.)
            if (0..D).any(|a| periodic[a] && (hi[a] - lo[a]) * span as f64 / radius < (2 * span + 1) as f64) {
                continue;
            }
            let mut g = CellGrid::<D>::with_periods(lo, hi, radius, span, periodic);
            g.rebuild(pos);
            let n_first = n / 3;
            let mut gs = g.clone();
            gs.rebuild_split(pos, n_first);
            let r2 = radius * radius;
            for i in 0..n {
                let mut found = Vec::new();
                g.for_each_neighbour(pt(i), r2, pos, |j, d, r2| {
                    assert_eq!((d, r2), (periods.separation(&pt(i), &pt(j)), crate::math::norm2(&d)));
                    found.push(j)
                });
                found.sort();
                let brute: Vec<usize> = (0..n).filter(|&j| dist2(i, j) < r2).collect();
                prop_assert_eq!(found, brute);
                // The leading group alone, in the order the full walk visits it.
                let mut all = Vec::new();
                gs.for_each_neighbour(pt(i), r2, pos, |j, _, _| {
                    if j < n_first {
                        all.push(j)
                    }
                });
                let mut below = Vec::new();
                gs.for_each_neighbour_below(pt(i), r2, pos, |j, _, _| below.push(j));
                prop_assert_eq!(below, all);
            }
            if periodic[D - 1] {
                continue;
            }
            // The band sweep: every pair once (but two past n_first), b in
            // band k or k + 1, positions consistent with the indices.
            let mut pairs = sweep_pairs(&gs, r2, pos, periods);
            let m = pairs.len();
            pairs.sort();
            pairs.dedup();
            prop_assert_eq!(m, pairs.len());
            let mut brute = Vec::new();
            for a in 0..n {
                for b in a + 1..n {
                    if dist2(a, b) < r2 && (a < n_first || b < n_first) {
                        brute.push((a, b));
                    }
                }
            }
            prop_assert_eq!(pairs, brute);
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The cell list finds exactly the pairs brute force finds, also for points
        /// outside the grid (clamped into its edge cells).
        #[test]
        fn matches_brute_force(pts in proptest::collection::vec((-0.4f64..1.4, -0.3f64..1.1), 1..400),
                               radius in 0.01f64..0.3) {
            let x = [pts.iter().map(|p| p.0).collect(), pts.iter().map(|p| p.1).collect()];
            check_against_brute_force(&x, [-0.2, -0.1], [1.2, 0.9], radius, [false; 2])?;
        }

        /// The same with x periodic (pairs at their nearest image), or y too
        /// (the searches from a point; the sweep needs y bounded).
        #[test]
        fn matches_brute_force_periodic(pts in proptest::collection::vec((-0.2f64..1.2, -0.1f64..0.9), 1..400),
                                        radius in 0.01f64..0.3, both in proptest::bool::ANY) {
            let x = [pts.iter().map(|p| p.0).collect(), pts.iter().map(|p| p.1).collect()];
            check_against_brute_force(&x, [-0.2, -0.1], [1.2, 0.9], radius, [true, both])?;
        }

        /// The same in 3-D.
        #[test]
        fn matches_brute_force_in_3d(pts in proptest::collection::vec((-0.4f64..1.4, -0.3f64..0.8, -0.2f64..0.9), 1..300),
                                     radius in 0.05f64..0.4) {
            let x = [pts.iter().map(|p| p.0).collect(), pts.iter().map(|p| p.1).collect(), pts.iter().map(|p| p.2).collect()];
            check_against_brute_force(&x, [-0.2, -0.1, 0.0], [1.2, 0.6, 0.7], radius, [false; 3])?;
        }

        /// The same in 3-D with x and y periodic, or y alone.
        #[test]
        fn matches_brute_force_in_3d_periodic(pts in proptest::collection::vec((-0.2f64..1.2, -0.1f64..0.6, -0.2f64..0.9), 1..300),
                                              radius in 0.05f64..0.23, both in proptest::bool::ANY) {
            let x = [pts.iter().map(|p| p.0).collect(), pts.iter().map(|p| p.1).collect(), pts.iter().map(|p| p.2).collect()];
            check_against_brute_force(&x, [-0.2, -0.1, 0.0], [1.2, 0.6, 0.7], radius, [both, true, false])?;
        }
    }

    /// Every band's pairs as (min, max) indices, each band checked by `Collect`.
    fn sweep_pairs<const D: usize>(g: &CellGrid<D>, r2: f64, x: [&[f64]; D], periods: crate::Periods<D>) -> Vec<(usize, usize)> {
        let mut pairs = Vec::new();
        for k in 0..g.n_bands() {
            let (lo, _) = g.band_positions(k);
            let (_, hi) = g.band_positions(k + 1);
            let mut v = Collect { g, k, lo, hi, x, periods, pairs: &mut pairs };
            g.sweep_band(k, r2, x, &mut v);
        }
        pairs
    }

    struct Collect<'a, const D: usize> {
        g: &'a CellGrid<D>,
        k: usize,
        lo: usize,
        hi: usize,
        x: [&'a [f64]; D],
        periods: crate::Periods<D>,
        pairs: &'a mut Vec<(usize, usize)>,
    }

    impl<const D: usize> PairVisitor<D> for Collect<'_, D> {
        /// (pa, a, the last pb visited).
        type Own = (usize, usize, usize);
        fn open(&mut self, pa: usize, a: usize) -> (usize, usize, usize) {
            assert_eq!(self.g.sorted_indices()[pa] as usize, a);
            assert_eq!(self.g.band_and_position(a), (self.k, pa));
            (pa, a, pa)
        }
        fn pair(&mut self, own: &mut (usize, usize, usize), pb: usize, b: usize, d: [f64; D], r2: f64) {
            let a = own.1;
            // a's pairs in storage order, after a itself (the order of the
            // sums, so a change in it would show here); across a periodic
            // face, the wrapped cells come after the row's own.
            assert!(self.periods.any || pb > own.2, "pairs of {a} out of order");
            own.2 = pb;
            assert_eq!(r2, crate::math::norm2(&d));
            assert_eq!(self.g.sorted_indices()[pb] as usize, b);
            assert!(pb >= self.lo && pb < self.hi && self.g.band_and_position(b).0 <= self.k + 1);
            let want = self.periods.separation(&std::array::from_fn(|ax| self.x[ax][a]), &std::array::from_fn(|ax| self.x[ax][b]));
            assert_eq!(d, want);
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
        g.rebuild_split([&x, &y], n);
        let mut pairs = sweep_pairs(&g, r2, [&x, &y], crate::Periods::default());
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
        g.rebuild([&x, &y]);
        assert_eq!(g.sorted_indices(), &[1, 3, 2, 0, 4]);
        // In 3-D, cells are numbered row by row within planes along z.
        let z = vec![0.9, 0.9, 0.1, 0.1, 0.1];
        let mut g3 = CellGrid::new([0.0; 3], [1.0; 3], 0.3);
        g3.rebuild([&x, &y, &z]);
        assert_eq!(g3.sorted_indices(), &[3, 2, 4, 1, 0]);
    }
}
