//! The fluid pair loop: continuity (Eq. 4) and momentum with artificial
//! viscosity (Eq. 5-7) for one fluid particle, gathered over its neighbours
//! (fluid and dummy alike), plus the optional delta-SPH density diffusion;
//! and the same terms as a sweep that visits each pair once (`momentum_band`,
//! `continuity_band`, the default).

use sph::{ArtificialViscosity, CellGrid, Kernel, PairVisitor};

/// Constants of the pair loop.
#[derive(Clone, Copy, Debug)]
pub struct PairParams {
    pub kernel: Kernel,
    /// Sound speed c_f, m/s.
    pub c: f64,
    pub g: [f64; 2],
    pub rho0: f64,
    /// delta of delta-SPH (0: off).
    pub delta: f64,
    /// Eq. 6-7 with this h and c and the artificial viscosity's alpha.
    pub viscosity: ArtificialViscosity,
}

impl PairParams {
    pub fn new(kernel: Kernel, c: f64, alpha: f64, g: [f64; 2], rho0: f64, delta: f64) -> Self {
        PairParams { kernel, c, g, rho0, delta, viscosity: ArtificialViscosity::new(kernel.h, alpha, c) }
    }
}

/// The pressure term p_i / rho_i^2 + p_j / rho_j^2 of Eq. 5 for a pair;
/// `floored` (option `no_wall_attraction`, for fluid-dummy pairs): at least 0,
/// so the pair pushes apart or not at all, never pulls together.
#[inline]
pub fn pair_pressure_term(p_rho2_i: f64, p_rho2_j: f64, floored: bool) -> f64 {
    let t = p_rho2_i + p_rho2_j;
    if floored {
        t.max(0.0)
    } else {
        t
    }
}

/// The bracket of Eq. 5 for a pair, p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij (Eq. 6-7),
/// with vr = (v_i - v_j) . (r_i - r_j) and `floored` as in `pair_pressure_term`;
/// symmetric in i and j.
#[inline(always)]
fn momentum_pair_term(prm: &PairParams, vr: f64, r2: f64, rho_i: f64, rho_j: f64, p_rho2_i: f64, p_rho2_j: f64, floored: bool) -> f64 {
    let pij = prm.viscosity.pi(vr, r2, 0.5 * (rho_i + rho_j));
    pair_pressure_term(p_rho2_i, p_rho2_j, floored) + pij
}

/// delta-SPH's psi_ij . grad_i W_ij (Molteni and Colagrossi 2009, with the
/// hydrostatic part of the density difference removed, Fourtakas et al. 2019):
///   2 (rho_j - rho_i - rho0 g . (r_j - r_i) / c^2) (r_j - r_i) . grad_i W / (r^2 + 0.01 h^2),
/// with (dx, dy) = r_i - r_j and dcoef = rho0 / c^2; antisymmetric in i and j.
#[inline(always)]
fn density_diffusion_term(prm: &PairParams, dcoef: f64, rho_i: f64, rho_j: f64, dx: f64, dy: f64, gf: f64) -> f64 {
    let h = prm.kernel.h;
    let r2 = dx * dx + dy * dy;
    let hydro = dcoef * (prm.g[0] * (-dx) + prm.g[1] * (-dy));
    2.0 * (rho_j - rho_i - hydro) * (-gf * r2) / (r2 + 0.01 * h * h)
}

/// Read-only view of the particle arrays the pair loop needs.
pub struct PairInputs<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub vx: &'a [f64],
    pub vy: &'a [f64],
    pub rho: &'a [f64],
    pub p: &'a [f64],
    /// Volumes of dummies, indexed from the first dummy (n_fluid).
    pub dummy_volume: &'a [f64],
    /// Fluid masses.
    pub mass: &'a [f64],
    /// Every particle's m, p / rho^2 and V (see `Particles::update_pair_factors`).
    pub pair_mass: &'a [f64],
    pub p_rho2: &'a [f64],
    pub volume: &'a [f64],
    pub n_fluid: usize,
    /// Pairs with a j at or past this index never attract (option
    /// `no_wall_attraction`: n_fluid, the first dummy; usize::MAX: off).
    pub no_attraction_from: usize,
}

/// Neighbours of a chunk of fluid particles as the momentum pass found them:
/// for each particle its neighbour indices and (1/r) dW/dr. The continuity pass
/// of the next step reuses them (same positions), so it needs no neighbour
/// search and no kernel evaluation. Buffers keep their capacity between steps.
#[derive(Clone, Debug, Default)]
pub struct ChunkPairs {
    pub start: Vec<u32>,
    pub j: Vec<u32>,
    pub gf: Vec<f64>,
}

impl ChunkPairs {
    pub fn copy_from(&mut self, o: &ChunkPairs) {
        let ChunkPairs { start, j, gf } = o;
        self.start.clone_from(start);
        self.j.clone_from(j);
        self.gf.clone_from(gf);
    }

    pub fn clear(&mut self) {
        self.start.clear();
        self.j.clear();
        self.gf.clear();
    }
}

/// Eq. 4 (sign corrected) with delta-SPH: density rate of fluid particle i,
///   drho_i/dt = rho_i sum_j V_j (v_i - v_j) . grad_i W_ij  [+ delta h c sum_f V_f psi_if . grad_i W_if],
/// with V_j = m_j / rho_j (a dummy's own volume). The paper's Eq. 1 and 4 print
/// the continuity equation with the opposite sign (compression would lower the
/// density); grad_i W_ij is the gradient with respect to r_i throughout.
/// delta-SPH is Molteni and Colagrossi (2009) with the hydrostatic part of the
/// density difference removed (Fourtakas et al. 2019), over fluid neighbours only.
/// `js`, `gfs`: the neighbours and (1/r) dW/dr of the last momentum pass, at
/// the current positions.
#[inline]
pub fn continuity_rate(i: usize, js: &[u32], gfs: &[f64], inp: &PairInputs, prm: &PairParams) -> f64 {
    let h = prm.kernel.h;
    let (xi, yi, vxi, vyi, rhoi) = (inp.x[i], inp.y[i], inp.vx[i], inp.vy[i], inp.rho[i]);
    let (mut div, mut diff) = (0.0, 0.0);
    let dcoef = prm.rho0 / (prm.c * prm.c);
    for (&j, &gf) in js.iter().zip(gfs) {
        let j = j as usize;
        let dx = xi - inp.x[j];
        let dy = yi - inp.y[j];
        let vol_j = inp.volume[j];
        div += vol_j * gf * ((vxi - inp.vx[j]) * dx + (vyi - inp.vy[j]) * dy);
        if prm.delta > 0.0 && j < inp.n_fluid {
            diff += vol_j * density_diffusion_term(prm, dcoef, rhoi, inp.rho[j], dx, dy, gf);
        }
    }
    rhoi * div + prm.delta * h * prm.c * diff
}

/// Eq. 5 with Eq. 6-7: acceleration of fluid particle i,
///   dv_i/dt = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij + g,
/// where a dummy j has m_j = rho_j V_j (its Eq. 9 density and its own volume).
#[inline]
pub fn momentum_rate(i: usize, grid: &CellGrid, inp: &PairInputs, prm: &PairParams, cache: &mut ChunkPairs) -> (f64, f64) {
    let r2max = prm.kernel.support() * prm.kernel.support();
    let (xi, yi, vxi, vyi, rhoi, pi_r2) = (inp.x[i], inp.y[i], inp.vx[i], inp.vy[i], inp.rho[i], inp.p_rho2[i]);
    let (mut ax, mut ay) = (0.0, 0.0);
    grid.for_each_neighbour(xi, yi, r2max, inp.x, inp.y, |j, dx, dy, r2| {
        if j == i {
            return;
        }
        let gf = prm.kernel.grad_factor_r2(r2);
        cache.j.push(j as u32);
        cache.gf.push(gf);
        // grad_i W_ij = gf (r_i - r_j) = gf (dx, dy)
        let (gx, gy) = (gf * dx, gf * dy);
        let vr = (vxi - inp.vx[j]) * dx + (vyi - inp.vy[j]) * dy;
        let s = inp.pair_mass[j] * momentum_pair_term(prm, vr, r2, rhoi, inp.rho[j], pi_r2, inp.p_rho2[j], j >= inp.no_attraction_from);
        ax -= s * gx;
        ay -= s * gy;
    });
    (ax + prm.g[0], ay + prm.g[1])
}

/// The pairs of one band of the symmetric sweep (`CellGrid::sweep_band`) and
/// its accumulators. Each pair is evaluated once and its terms added to both
/// particles; the accumulators cover the positions of bands k and k + 1
/// (offset `base`), the only ones the band's pairs reach, so bands run in
/// parallel without sharing a write, and each particle's total is its own
/// band's sum plus the band below's, in that fixed order. The continuity pass
/// of the next step reuses the pairs and their (1/r) dW/dr. Buffers keep their
/// capacity between steps.
#[derive(Clone, Debug, Default)]
pub struct BandPairs {
    /// Per particle a with pairs: its index, its position less `base`, and
    /// the end of its pairs in `idx` and `gf`.
    pub heads: Vec<[u32; 3]>,
    /// Per pair: b's index and position less `base`.
    pub idx: Vec<[u32; 2]>,
    pub gf: Vec<f64>,
    pub base: usize,
    pub acc: Vec<[f64; 2]>,
    /// Option `kernel_correction`: the moment matrices A (`correction.rs`)
    /// of the same positions.
    pub moment: Vec<[f64; 3]>,
}

impl BandPairs {
    pub fn copy_from(&mut self, o: &BandPairs) {
        let BandPairs { heads, idx, gf, base, acc, moment } = o;
        self.heads.clone_from(heads);
        self.idx.clone_from(idx);
        self.gf.clone_from(gf);
        self.acc.clone_from(acc);
        self.moment.clone_from(moment);
        self.base = *base;
    }

    /// Empties the pairs and zeroes `len` accumulators from position `base`.
    pub fn reset(&mut self, base: usize, len: usize) {
        self.heads.clear();
        self.idx.clear();
        self.gf.clear();
        self.base = base;
        self.acc.clear();
        self.acc.resize(len, [0.0; 2]);
    }

    /// Ends particle a's pairs (at position `la` less `base`): a head if it had any.
    #[inline(always)]
    pub fn close_particle(&mut self, a: usize, la: usize) {
        let end = self.idx.len() as u32;
        let start = self.heads.last().map_or(0, |h| h[2]);
        if end > start {
            self.heads.push([a as u32, la as u32, end]);
        }
    }
}

/// How the pair passes take a pair's kernel gradient: grad_a W_ab is gf
/// times the displacement this returns for (dx, dy) = r_a - r_b, which is
/// (dx, dy) itself in the paper's scheme (`Plain`) and L~_ab (dx, dy) with
/// the kernel-gradient correction (`correction::Corrected`). `own` is what
/// particle a contributes, taken once for all its pairs.
pub trait PairGradient: Sync {
    type Own: Copy;
    fn own(&self, a: usize) -> Self::Own;
    fn displacement(&self, own: &Self::Own, b: usize, dx: f64, dy: f64) -> (f64, f64);
}

/// The paper's kernel gradient, uncorrected.
pub struct Plain;

impl PairGradient for Plain {
    type Own = ();
    #[inline(always)]
    fn own(&self, _a: usize) {}
    #[inline(always)]
    fn displacement(&self, _own: &(), _b: usize, dx: f64, dy: f64) -> (f64, f64) {
        (dx, dy)
    }
}

/// Particle a's values, held over its pairs, and its own sums.
struct MomentumOwn {
    a: usize,
    la: usize,
    vx: f64,
    vy: f64,
    rho: f64,
    p_rho2: f64,
    m: f64,
    fluid: bool,
    sum: [f64; 2],
}

struct MomentumSweep<'a, 'b> {
    inp: &'b PairInputs<'a>,
    prm: &'b PairParams,
    band: &'b mut BandPairs,
}

impl PairVisitor for MomentumSweep<'_, '_> {
    type Own = MomentumOwn;
    #[inline(always)]
    fn open(&mut self, pa: usize, a: usize) -> MomentumOwn {
        let inp = self.inp;
        MomentumOwn { a, la: pa - self.band.base, vx: inp.vx[a], vy: inp.vy[a], rho: inp.rho[a], p_rho2: inp.p_rho2[a], m: inp.pair_mass[a], fluid: a < inp.n_fluid, sum: [0.0; 2] }
    }
    #[inline(always)]
    fn pair(&mut self, o: &mut MomentumOwn, pb: usize, b: usize, dx: f64, dy: f64, r2: f64) {
        let (inp, prm) = (self.inp, self.prm);
        let gf = prm.kernel.grad_factor_r2(r2);
        let lb = pb - self.band.base;
        self.band.idx.push([b as u32, lb as u32]);
        self.band.gf.push(gf);
        // grad_a W_ab = gf (r_a - r_b) = gf (dx, dy)
        let (gx, gy) = (gf * dx, gf * dy);
        let vr = (o.vx - inp.vx[b]) * dx + (o.vy - inp.vy[b]) * dy;
        let u = momentum_pair_term(prm, vr, r2, o.rho, inp.rho[b], o.p_rho2, inp.p_rho2[b], o.a.max(b) >= inp.no_attraction_from);
        let s = inp.pair_mass[b] * u;
        o.sum[0] -= s * gx;
        o.sum[1] -= s * gy;
        if b < inp.n_fluid {
            let s = o.m * u;
            let acc = &mut self.band.acc[lb];
            acc[0] += s * gx;
            acc[1] += s * gy;
        }
    }
    #[inline(always)]
    fn close(&mut self, _pa: usize, a: usize, o: MomentumOwn) {
        let band = &mut *self.band;
        band.close_particle(a, o.la);
        if o.fluid {
            let acc = &mut band.acc[o.la];
            acc[0] += o.sum[0];
            acc[1] += o.sum[1];
        }
    }
}

/// The momentum pass (Eq. 5-7) over band k as a sweep over pairs: the same
/// pair terms as `momentum_rate`, bit for bit (m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij)
/// times gf (r_i - r_j), antisymmetric in i, j), each pair evaluated once; a
/// dummy takes no acceleration. Without gravity: `gather_band_sums` adds it.
pub fn momentum_band(k: usize, grid: &CellGrid, inp: &PairInputs, prm: &PairParams, band: &mut BandPairs) {
    let (base, _) = grid.band_positions(k);
    let (_, end) = grid.band_positions(k + 2);
    band.reset(base, end - base);
    let r2max = prm.kernel.support() * prm.kernel.support();
    let mut v = MomentumSweep { inp, prm, band };
    grid.sweep_band(k, r2max, inp.x, inp.y, &mut v);
}

/// The momentum pass (Eq. 5-7) over band k's pairs as cached by the sweep
/// before it (`correction::moment_band`), with the kernel gradient `grad`
/// gives: the terms of `momentum_band`, each pair once. With `Plain` the same
/// bits as `momentum_band` (tested); with the correction the pass that needs
/// every particle's L before the first pair.
pub fn momentum_cached_band<G: PairGradient>(inp: &PairInputs, prm: &PairParams, grad: &G, band: &mut BandPairs) {
    let nf = inp.n_fluid;
    let BandPairs { heads, idx, gf: gfs, acc, .. } = band;
    acc.iter_mut().for_each(|v| *v = [0.0; 2]);
    let mut start = 0;
    for &[a, la, end] in heads.iter() {
        let (a, la, end) = (a as usize, la as usize, end as usize);
        let (xa, ya, vxa, vya, rhoa, pa, ma) = (inp.x[a], inp.y[a], inp.vx[a], inp.vy[a], inp.rho[a], inp.p_rho2[a], inp.pair_mass[a]);
        let ga = grad.own(a);
        let mut sum = [0.0; 2];
        for (&[b, lb], &gf) in idx[start..end].iter().zip(&gfs[start..end]) {
            let (b, lb) = (b as usize, lb as usize);
            let dx = xa - inp.x[b];
            let dy = ya - inp.y[b];
            let r2 = dx * dx + dy * dy;
            let (rx, ry) = grad.displacement(&ga, b, dx, dy);
            let (gx, gy) = (gf * rx, gf * ry);
            let vr = (vxa - inp.vx[b]) * dx + (vya - inp.vy[b]) * dy;
            let u = momentum_pair_term(prm, vr, r2, rhoa, inp.rho[b], pa, inp.p_rho2[b], a.max(b) >= inp.no_attraction_from);
            let s = inp.pair_mass[b] * u;
            sum[0] -= s * gx;
            sum[1] -= s * gy;
            if b < nf {
                let s = ma * u;
                acc[lb][0] += s * gx;
                acc[lb][1] += s * gy;
            }
        }
        if a < nf {
            acc[la][0] += sum[0];
            acc[la][1] += sum[1];
        }
        start = end;
    }
}

/// The continuity pass (Eq. 4, with delta-SPH) over band k's pairs of the
/// last momentum pass: the terms of `continuity_rate`, each pair once, with
/// the paper's kernel gradient also under option `kernel_correction`
/// (`correction.rs` says why).
/// Accumulates sum_j V_j (v_i - v_j) . grad_i W_ij and the diffusion sum;
/// `gather_band_sums` then forms rho_i div + delta h c diff.
pub fn continuity_band(inp: &PairInputs, prm: &PairParams, band: &mut BandPairs) {
    let nf = inp.n_fluid;
    let dcoef = prm.rho0 / (prm.c * prm.c);
    let BandPairs { heads, idx, gf: gfs, acc, .. } = band;
    acc.iter_mut().for_each(|v| *v = [0.0; 2]);
    let mut start = 0;
    for &[a, la, end] in heads.iter() {
        let (a, la, end) = (a as usize, la as usize, end as usize);
        let (xa, ya, vxa, vya, rhoa, vola) = (inp.x[a], inp.y[a], inp.vx[a], inp.vy[a], inp.rho[a], inp.volume[a]);
        let a_fluid = a < nf;
        let (mut div, mut diff) = (0.0, 0.0);
        for (&[b, lb], &gf) in idx[start..end].iter().zip(&gfs[start..end]) {
            let (b, lb) = (b as usize, lb as usize);
            let dx = xa - inp.x[b];
            let dy = ya - inp.y[b];
            let vr = (vxa - inp.vx[b]) * dx + (vya - inp.vy[b]) * dy;
            div += inp.volume[b] * gf * vr;
            if b < nf {
                acc[lb][0] += vola * gf * vr;
                if prm.delta > 0.0 && a_fluid {
                    // psi_ab . grad_a W, antisymmetric in a and b.
                    let d = density_diffusion_term(prm, dcoef, rhoa, inp.rho[b], dx, dy, gf);
                    diff += inp.volume[b] * d;
                    acc[lb][1] -= vola * d;
                }
            }
        }
        if a_fluid {
            acc[la][0] += div;
            acc[la][1] += diff;
        }
        start = end;
    }
}

/// Particle i's total over the bands' accumulators: its own band's, then the
/// band below's (a fixed order, whatever the thread count).
#[inline]
pub fn gather_band_sums(i: usize, grid: &CellGrid, bands: &[BandPairs]) -> [f64; 2] {
    gather_band(i, grid, bands, |b| &b.acc)
}

/// Particle i's value of one of the bands' accumulator arrays (`acc`, or the
/// correction's `moment`): its own band's plus the band below's.
#[inline(always)]
pub fn gather_band<const N: usize>(i: usize, grid: &CellGrid, bands: &[BandPairs], field: impl Fn(&BandPairs) -> &[[f64; N]]) -> [f64; N] {
    let (k, p) = grid.band_and_position(i);
    let mut v = field(&bands[k])[p - bands[k].base];
    if k > 0 {
        let below = field(&bands[k - 1])[p - bands[k - 1].base];
        for c in 0..N {
            v[c] += below[c];
        }
    }
    v
}
