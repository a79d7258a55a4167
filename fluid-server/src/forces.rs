//! The fluid pair loop: continuity (Eq. 4) and momentum with artificial
//! viscosity (Eq. 5-7) for one fluid particle, gathered over its neighbours
//! (fluid and dummy alike), plus the optional delta-SPH density diffusion;
//! and the same terms as a sweep that visits each pair once (`momentum_band`,
//! `continuity_band`, the default).

use sph::math::{dot, norm2};
use sph::{ArtificialViscosity, CellGrid, Kernel, PairVisitor, Periods};

/// Constants of the pair loop.
#[derive(Clone, Copy, Debug)]
pub struct PairParams<const D: usize> {
    pub kernel: Kernel,
    /// Sound speed c_f, m/s.
    pub c: f64,
    pub g: [f64; D],
    pub rho0: f64,
    /// delta of delta-SPH (0: off).
    pub delta: f64,
    /// Eq. 6-7 with this h and c and the artificial viscosity's alpha.
    pub viscosity: ArtificialViscosity,
    /// The periodic axes: a cached pair's separation at its nearest image.
    pub periods: Periods<D>,
}

impl<const D: usize> PairParams<D> {
    pub fn new(kernel: Kernel, c: f64, alpha: f64, g: [f64; D], rho0: f64, delta: f64) -> Self {
        PairParams { kernel, c, g, rho0, delta, viscosity: ArtificialViscosity::new(kernel.h, alpha, c), periods: Periods::default() }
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
fn momentum_pair_term<const D: usize>(prm: &PairParams<D>, vr: f64, r2: f64, rho_i: f64, rho_j: f64, p_rho2_i: f64, p_rho2_j: f64, floored: bool) -> f64 {
    let pij = prm.viscosity.pi(vr, r2, 0.5 * (rho_i + rho_j));
    pair_pressure_term(p_rho2_i, p_rho2_j, floored) + pij
}

/// delta-SPH's psi_ij . grad_i W_ij (Molteni and Colagrossi 2009, with the
/// hydrostatic part of the density difference removed, Fourtakas et al. 2019):
///   2 (rho_j - rho_i - rho0 g . (r_j - r_i) / c^2) (r_j - r_i) . grad_i W / (r^2 + 0.01 h^2),
/// with d = r_i - r_j and dcoef = rho0 / c^2; antisymmetric in i and j.
#[inline(always)]
fn density_diffusion_term<const D: usize>(prm: &PairParams<D>, dcoef: f64, rho_i: f64, rho_j: f64, d: &[f64; D], gf: f64) -> f64 {
    let h = prm.kernel.h;
    let r2 = norm2(d);
    let hydro = dcoef * dot(&prm.g, &std::array::from_fn(|k| -d[k]));
    2.0 * (rho_j - rho_i - hydro) * (-gf * r2) / (r2 + 0.01 * h * h)
}

/// Read-only view of the particle arrays the pair loop needs.
pub struct PairInputs<'a, const D: usize> {
    pub x: [&'a [f64]; D],
    pub v: [&'a [f64]; D],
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

impl<const D: usize> PairInputs<'_, D> {
    /// Particle i's position.
    #[inline(always)]
    pub fn pos(&self, i: usize) -> [f64; D] {
        sph::math::at(self.x, i)
    }
    /// Particle i's velocity.
    #[inline(always)]
    pub fn vel(&self, i: usize) -> [f64; D] {
        sph::math::at(self.v, i)
    }
    /// (v_i - v_j) . d for particle i's velocity `vi`.
    #[inline(always)]
    pub fn vr(&self, vi: &[f64; D], j: usize, d: &[f64; D]) -> f64 {
        let mut s = (vi[0] - self.v[0][j]) * d[0];
        for k in 1..D {
            s += (vi[k] - self.v[k][j]) * d[k];
        }
        s
    }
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
pub fn continuity_rate<const D: usize>(i: usize, js: &[u32], gfs: &[f64], inp: &PairInputs<D>, prm: &PairParams<D>) -> f64 {
    let h = prm.kernel.h;
    let (xi, vi, rhoi) = (inp.pos(i), inp.vel(i), inp.rho[i]);
    let (mut div, mut diff) = (0.0, 0.0);
    let dcoef = prm.rho0 / (prm.c * prm.c);
    for (&j, &gf) in js.iter().zip(gfs) {
        let j = j as usize;
        let d = prm.periods.separation(&xi, &inp.pos(j));
        let vol_j = inp.volume[j];
        div += vol_j * gf * inp.vr(&vi, j, &d);
        if prm.delta > 0.0 && j < inp.n_fluid {
            diff += vol_j * density_diffusion_term(prm, dcoef, rhoi, inp.rho[j], &d, gf);
        }
    }
    rhoi * div + prm.delta * h * prm.c * diff
}

/// Eq. 5 with Eq. 6-7: acceleration of fluid particle i,
///   dv_i/dt = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij + g,
/// where a dummy j has m_j = rho_j V_j (its Eq. 9 density and its own volume).
#[inline]
pub fn momentum_rate<const D: usize>(i: usize, grid: &CellGrid<D>, inp: &PairInputs<D>, prm: &PairParams<D>, cache: &mut ChunkPairs) -> [f64; D] {
    let r2max = prm.kernel.support() * prm.kernel.support();
    let (xi, vi, rhoi, pi_r2) = (inp.pos(i), inp.vel(i), inp.rho[i], inp.p_rho2[i]);
    let mut acc = [0.0; D];
    grid.for_each_neighbour(xi, r2max, inp.x, |j, d, r2| {
        if j == i {
            return;
        }
        let gf = prm.kernel.grad_factor_r2(r2);
        cache.j.push(j as u32);
        cache.gf.push(gf);
        let vr = inp.vr(&vi, j, &d);
        let s = inp.pair_mass[j] * momentum_pair_term(prm, vr, r2, rhoi, inp.rho[j], pi_r2, inp.p_rho2[j], j >= inp.no_attraction_from);
        // grad_i W_ij = gf (r_i - r_j) = gf d
        for k in 0..D {
            acc[k] -= s * (gf * d[k]);
        }
    });
    std::array::from_fn(|k| acc[k] + prm.g[k])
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
pub struct BandPairs<const D: usize> {
    /// Per particle a with pairs: its index, its position less `base`, and
    /// the end of its pairs in `idx` and `gf`.
    pub heads: Vec<[u32; 3]>,
    /// Per pair: b's index and position less `base`.
    pub idx: Vec<[u32; 2]>,
    pub gf: Vec<f64>,
    pub base: usize,
    /// The momentum pass's D components, or the continuity pass's two sums
    /// (the first two entries).
    pub acc: Vec<[f64; D]>,
    /// Option `kernel_correction`: the moment matrices A (`correction.rs`)
    /// of the same positions.
    pub moment: Vec<crate::correction::Sym>,
}

impl<const D: usize> BandPairs<D> {
    pub fn copy_from(&mut self, o: &BandPairs<D>) {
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
        self.acc.resize(len, [0.0; D]);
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
/// times the displacement this returns for d = r_a - r_b, which is d itself
/// in the paper's scheme (`Plain`) and L~_ab d with the kernel-gradient
/// correction (`correction::Corrected`). `own` is what particle a
/// contributes, taken once for all its pairs.
pub trait PairGradient<const D: usize>: Sync {
    type Own: Copy;
    fn own(&self, a: usize) -> Self::Own;
    fn displacement(&self, own: &Self::Own, b: usize, d: &[f64; D]) -> [f64; D];
}

/// The paper's kernel gradient, uncorrected.
pub struct Plain;

impl<const D: usize> PairGradient<D> for Plain {
    type Own = ();
    #[inline(always)]
    fn own(&self, _a: usize) {}
    #[inline(always)]
    fn displacement(&self, _own: &(), _b: usize, d: &[f64; D]) -> [f64; D] {
        *d
    }
}

/// Particle a's values, held over its pairs, and its own sums.
struct MomentumOwn<const D: usize> {
    a: usize,
    la: usize,
    v: [f64; D],
    rho: f64,
    p_rho2: f64,
    m: f64,
    fluid: bool,
    sum: [f64; D],
}

struct MomentumSweep<'a, 'b, const D: usize> {
    inp: &'b PairInputs<'a, D>,
    prm: &'b PairParams<D>,
    band: &'b mut BandPairs<D>,
}

impl<const D: usize> PairVisitor<D> for MomentumSweep<'_, '_, D> {
    type Own = MomentumOwn<D>;
    #[inline(always)]
    fn open(&mut self, pa: usize, a: usize) -> MomentumOwn<D> {
        let inp = self.inp;
        MomentumOwn { a, la: pa - self.band.base, v: inp.vel(a), rho: inp.rho[a], p_rho2: inp.p_rho2[a], m: inp.pair_mass[a], fluid: a < inp.n_fluid, sum: [0.0; D] }
    }
    #[inline(always)]
    fn pair(&mut self, o: &mut MomentumOwn<D>, pb: usize, b: usize, d: [f64; D], r2: f64) {
        let (inp, prm) = (self.inp, self.prm);
        let gf = prm.kernel.grad_factor_r2(r2);
        let lb = pb - self.band.base;
        self.band.idx.push([b as u32, lb as u32]);
        self.band.gf.push(gf);
        // grad_a W_ab = gf (r_a - r_b) = gf d
        let g: [f64; D] = std::array::from_fn(|k| gf * d[k]);
        let vr = inp.vr(&o.v, b, &d);
        let u = momentum_pair_term(prm, vr, r2, o.rho, inp.rho[b], o.p_rho2, inp.p_rho2[b], o.a.max(b) >= inp.no_attraction_from);
        let s = inp.pair_mass[b] * u;
        for k in 0..D {
            o.sum[k] -= s * g[k];
        }
        if b < inp.n_fluid {
            let s = o.m * u;
            let acc = &mut self.band.acc[lb];
            for k in 0..D {
                acc[k] += s * g[k];
            }
        }
    }
    #[inline(always)]
    fn close(&mut self, _pa: usize, a: usize, o: MomentumOwn<D>) {
        let band = &mut *self.band;
        band.close_particle(a, o.la);
        if o.fluid {
            let acc = &mut band.acc[o.la];
            for k in 0..D {
                acc[k] += o.sum[k];
            }
        }
    }
}

/// The momentum pass (Eq. 5-7) over band k as a sweep over pairs: the same
/// pair terms as `momentum_rate`, bit for bit (m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij)
/// times gf (r_i - r_j), antisymmetric in i, j), each pair evaluated once; a
/// dummy takes no acceleration. Without gravity: `gather_band_sums` adds it.
pub fn momentum_band<const D: usize>(k: usize, grid: &CellGrid<D>, inp: &PairInputs<D>, prm: &PairParams<D>, band: &mut BandPairs<D>) {
    let (base, _) = grid.band_positions(k);
    let (_, end) = grid.band_positions(k + 2);
    band.reset(base, end - base);
    let r2max = prm.kernel.support() * prm.kernel.support();
    let mut v = MomentumSweep { inp, prm, band };
    grid.sweep_band(k, r2max, inp.x, &mut v);
}

/// The momentum pass (Eq. 5-7) over band k's pairs as cached by the sweep
/// before it (`correction::moment_band`), with the kernel gradient `grad`
/// gives: the terms of `momentum_band`, each pair once. With `Plain` the same
/// bits as `momentum_band` (tested); with the correction the pass that needs
/// every particle's L before the first pair.
pub fn momentum_cached_band<const D: usize, G: PairGradient<D>>(inp: &PairInputs<D>, prm: &PairParams<D>, grad: &G, band: &mut BandPairs<D>) {
    let nf = inp.n_fluid;
    let BandPairs { heads, idx, gf: gfs, acc, .. } = band;
    acc.iter_mut().for_each(|v| *v = [0.0; D]);
    let mut start = 0;
    for &[a, la, end] in heads.iter() {
        let (a, la, end) = (a as usize, la as usize, end as usize);
        let (xa, va, rhoa, pa, ma) = (inp.pos(a), inp.vel(a), inp.rho[a], inp.p_rho2[a], inp.pair_mass[a]);
        let ga = grad.own(a);
        let mut sum = [0.0; D];
        for (&[b, lb], &gf) in idx[start..end].iter().zip(&gfs[start..end]) {
            let (b, lb) = (b as usize, lb as usize);
            let d = prm.periods.separation(&xa, &inp.pos(b));
            let r2 = norm2(&d);
            let r = grad.displacement(&ga, b, &d);
            let g: [f64; D] = std::array::from_fn(|k| gf * r[k]);
            let vr = inp.vr(&va, b, &d);
            let u = momentum_pair_term(prm, vr, r2, rhoa, inp.rho[b], pa, inp.p_rho2[b], a.max(b) >= inp.no_attraction_from);
            let s = inp.pair_mass[b] * u;
            for k in 0..D {
                sum[k] -= s * g[k];
            }
            if b < nf {
                let s = ma * u;
                for k in 0..D {
                    acc[lb][k] += s * g[k];
                }
            }
        }
        if a < nf {
            for k in 0..D {
                acc[la][k] += sum[k];
            }
        }
        start = end;
    }
}

/// The continuity pass (Eq. 4, with delta-SPH) over band k's pairs of the
/// last momentum pass: the terms of `continuity_rate`, each pair once, with
/// the paper's kernel gradient also under option `kernel_correction`
/// (`correction.rs` says why).
/// Accumulates sum_j V_j (v_i - v_j) . grad_i W_ij and the diffusion sum
/// (in `acc`'s first two entries); `gather_band_sums` then forms
/// rho_i div + delta h c diff.
pub fn continuity_band<const D: usize>(inp: &PairInputs<D>, prm: &PairParams<D>, band: &mut BandPairs<D>) {
    let nf = inp.n_fluid;
    let dcoef = prm.rho0 / (prm.c * prm.c);
    let BandPairs { heads, idx, gf: gfs, acc, .. } = band;
    acc.iter_mut().for_each(|v| *v = [0.0; D]);
    let mut start = 0;
    for &[a, la, end] in heads.iter() {
        let (a, la, end) = (a as usize, la as usize, end as usize);
        let (xa, va, rhoa, vola) = (inp.pos(a), inp.vel(a), inp.rho[a], inp.volume[a]);
        let a_fluid = a < nf;
        let (mut div, mut diff) = (0.0, 0.0);
        for (&[b, lb], &gf) in idx[start..end].iter().zip(&gfs[start..end]) {
            let (b, lb) = (b as usize, lb as usize);
            let d = prm.periods.separation(&xa, &inp.pos(b));
            let vr = inp.vr(&va, b, &d);
            div += inp.volume[b] * gf * vr;
            if b < nf {
                acc[lb][0] += vola * gf * vr;
                if prm.delta > 0.0 && a_fluid {
                    // psi_ab . grad_a W, antisymmetric in a and b.
                    let t = density_diffusion_term(prm, dcoef, rhoa, inp.rho[b], &d, gf);
                    diff += inp.volume[b] * t;
                    acc[lb][1] -= vola * t;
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
pub fn gather_band_sums<const D: usize>(i: usize, grid: &CellGrid<D>, bands: &[BandPairs<D>]) -> [f64; D] {
    gather_band(i, grid, bands, |b| &b.acc)
}

/// Particle i's value of one of the bands' accumulator arrays (`acc`, or the
/// correction's `moment`): its own band's plus the band below's.
#[inline(always)]
pub fn gather_band<const D: usize, const N: usize>(i: usize, grid: &CellGrid<D>, bands: &[BandPairs<D>], field: impl Fn(&BandPairs<D>) -> &[[f64; N]]) -> [f64; N] {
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
