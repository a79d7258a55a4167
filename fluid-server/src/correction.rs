//! Kernel-gradient correction (option `fluid.kernel_correction`, beyond the
//! paper): the renormalisation of Randles and Libersky (1996) and Bonet and
//! Lok (1999) applied to the fluid's momentum equation (Eq. 5-7).
//!
//! A fluid particle's kernel gradients, summed as in Eq. 5, differentiate a
//! linear field exactly only if the moment matrix
//!   A_i = sum_j V_j (r_j - r_i) (x) grad_i W_ij
//! is the identity. On the square lattice at h = 1.33 dp it is 0.999 I for the
//! Gaussian but 0.979 I for Wendland C2, so a resting column with Wendland
//! holds a pressure gradient 2 % too steep (its bed pressure 3 % high). The
//! correction replaces grad_i W_ij in Eq. 5 by L~_ij grad_i W_ij with
//! L_i = A_i^-1 and, so that each pair's forces stay equal and opposite
//! (momentum conserved), L~_ij = (L_i + L_j) / 2 for two fluid particles and
//! the fluid particle's own L for a fluid-dummy pair. Where the support is
//! cut (the free surface, a splash) A_i is near singular: L blends to the
//! identity as det A_i falls from `FULL_DET` to `NO_DET`, so a particle with
//! half a support or less is not corrected at all.
//!
//! The continuity equation (Eq. 4) keeps the paper's gradient. Correcting its
//! divergence too, the textbook form, let a fluid particle through the elastic
//! obstacle's face as the dam-break tongue struck it (t = 0.14 s at dp 0.0012;
//! at 0.20 s with the blend moved to det 0.5-0.8), where the momentum-only form
//! runs the case through with the obstacle's curve closer to the references
//! than the paper's scheme.

use crate::forces::{gather_band, BandPairs, PairGradient, PairInputs, PairParams};
use sph::{CellGrid, PairVisitor};

/// A symmetric matrix by its upper triangle, row by row: [xx, xy, yy] in
/// 2-D (the last three entries unused), [xx, xy, xz, yy, yz, zz] in 3-D.
pub type Sym = [f64; 6];

/// The entries of a symmetric D x D matrix.
pub const fn n_sym(d: usize) -> usize {
    d * (d + 1) / 2
}

/// The identity.
pub const fn identity(d: usize) -> Sym {
    if d == 2 {
        [1.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    } else {
        [1.0, 0.0, 0.0, 1.0, 0.0, 1.0]
    }
}

/// det A at and above which L = A^-1 in full: twice `no_det`.
pub fn full_det(d: usize) -> f64 {
    2.0 * no_det(d)
}
/// det A at and below which L = I: a half support (0.5 on each diagonal
/// entry), 0.25 in 2-D and 0.125 in 3-D.
pub fn no_det(d: usize) -> f64 {
    0.5f64.powi(d as i32)
}

/// One pair's share of the moment matrix at either end: with grad_a W_ab =
/// gf (r_a - r_b) and d = r_a - r_b, (r_b - r_a) (x) grad_a W_ab =
/// -gf d (x) d, the same from b's side (times the other's V).
#[inline(always)]
pub fn moment_term<const D: usize>(gf: f64, d: &[f64; D]) -> Sym {
    let s = -gf;
    if D == 2 {
        [s * d[0] * d[0], s * d[0] * d[1], s * d[1] * d[1], 0.0, 0.0, 0.0]
    } else {
        [s * d[0] * d[0], s * d[0] * d[1], s * d[0] * d[2], s * d[1] * d[1], s * d[1] * d[2], s * d[2] * d[2]]
    }
}

/// L = A^-1, blended towards the identity where det A is small (see the module docs).
#[inline]
pub fn correction_matrix<const D: usize>(a: Sym) -> Sym {
    let (det, inv) = if D == 2 {
        let det = a[0] * a[2] - a[1] * a[1];
        (det, [a[2] / det, -a[1] / det, a[0] / det, 0.0, 0.0, 0.0])
    } else {
        let [xx, xy, xz, yy, yz, zz] = a;
        // Cofactors of the symmetric matrix.
        let c = [yy * zz - yz * yz, xz * yz - xy * zz, xy * yz - xz * yy, xx * zz - xz * xz, xy * xz - xx * yz, xx * yy - xy * xy];
        let det = xx * c[0] + xy * c[1] + xz * c[2];
        (det, c.map(|v| v / det))
    };
    let id = identity(D);
    if !(det > no_det(D)) {
        return id;
    }
    if det >= full_det(D) {
        return inv;
    }
    let s = (det - no_det(D)) / (full_det(D) - no_det(D));
    let w = s * s * (3.0 - 2.0 * s);
    let mut l = [0.0; 6];
    for c in 0..n_sym(D) {
        l[c] = if id[c] == 1.0 { 1.0 + w * (inv[c] - 1.0) } else { w * inv[c] };
    }
    l
}

/// M d for a symmetric M.
#[inline(always)]
fn sym_times<const D: usize>(m: &Sym, d: &[f64; D]) -> [f64; D] {
    let mut r = [0.0; D];
    if D == 2 {
        r[0] = m[0] * d[0] + m[1] * d[1];
        r[1] = m[1] * d[0] + m[2] * d[1];
    } else {
        r[0] = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
        r[1] = m[1] * d[0] + m[3] * d[1] + m[4] * d[2];
        r[2] = m[2] * d[0] + m[4] * d[1] + m[5] * d[2];
    }
    r
}

/// The corrected kernel gradient of a pair: L~_ab = (L_a + L_b) / 2 for two
/// fluid particles, the fluid particle's own L for a fluid-dummy pair.
pub struct Corrected<'a> {
    pub l: &'a [Sym],
    pub n_fluid: usize,
}

#[derive(Clone, Copy)]
pub struct CorrectedOwn {
    /// L_a / 2 (fluid a) or 0 (dummy a).
    half: Sym,
    /// b's weight: 1/2 (fluid a) or 1 (dummy a: the pair takes b's own L).
    w: f64,
}

impl<const D: usize> PairGradient<D> for Corrected<'_> {
    type Own = CorrectedOwn;
    #[inline(always)]
    fn own(&self, a: usize) -> CorrectedOwn {
        if a < self.n_fluid {
            let l = &self.l[a];
            CorrectedOwn { half: l.map(|v| 0.5 * v), w: 0.5 }
        } else {
            CorrectedOwn { half: [0.0; 6], w: 1.0 }
        }
    }
    #[inline(always)]
    fn displacement(&self, o: &CorrectedOwn, b: usize, d: &[f64; D]) -> [f64; D] {
        let mut m = [0.0; 6];
        if b < self.n_fluid {
            let l = &self.l[b];
            for c in 0..n_sym(D) {
                m[c] = o.half[c] + o.w * l[c];
            }
        } else {
            for c in 0..n_sym(D) {
                m[c] = 2.0 * o.half[c];
            }
        }
        sym_times(&m, d)
    }
}

struct MomentOwn {
    la: usize,
    vol: f64,
    fluid: bool,
    sum: Sym,
}

struct MomentSweep<'a, 'b, const D: usize> {
    inp: &'b PairInputs<'a, D>,
    prm: &'b PairParams<D>,
    band: &'b mut BandPairs<D>,
}

impl<const D: usize> PairVisitor<D> for MomentSweep<'_, '_, D> {
    type Own = MomentOwn;
    #[inline(always)]
    fn open(&mut self, pa: usize, a: usize) -> MomentOwn {
        MomentOwn { la: pa - self.band.base, vol: self.inp.volume[a], fluid: a < self.inp.n_fluid, sum: [0.0; 6] }
    }
    #[inline(always)]
    fn pair(&mut self, o: &mut MomentOwn, pb: usize, b: usize, d: [f64; D], r2: f64) {
        let gf = self.prm.kernel.grad_factor_r2(r2);
        let lb = pb - self.band.base;
        self.band.idx.push([b as u32, lb as u32]);
        self.band.gf.push(gf);
        let t = moment_term(gf, &d);
        let vb = self.inp.volume[b];
        for c in 0..n_sym(D) {
            o.sum[c] += vb * t[c];
        }
        if b < self.inp.n_fluid {
            let m = &mut self.band.moment[lb];
            for c in 0..n_sym(D) {
                m[c] += o.vol * t[c];
            }
        }
    }
    #[inline(always)]
    fn close(&mut self, _pa: usize, a: usize, o: MomentOwn) {
        self.band.close_particle(a, o.la);
        if o.fluid {
            let m = &mut self.band.moment[o.la];
            for c in 0..n_sym(D) {
                m[c] += o.sum[c];
            }
        }
    }
}

/// The moment matrices of band k's fluid particles (their sums over the
/// band's pairs, as `forces::momentum_band` sums the momentum) and the
/// band's pairs with their (1/r) dW/dr, for `momentum_cached_band`.
pub fn moment_band<const D: usize>(k: usize, grid: &CellGrid<D>, inp: &PairInputs<D>, prm: &PairParams<D>, band: &mut BandPairs<D>) {
    let (base, _) = grid.band_positions(k);
    let (_, end) = grid.band_positions(k + 2);
    band.reset(base, end - base);
    band.moment.clear();
    band.moment.resize(end - base, [0.0; 6]);
    let r2max = prm.kernel.support() * prm.kernel.support();
    let mut v = MomentSweep { inp, prm, band };
    grid.sweep_band(k, r2max, inp.x, &mut v);
}

/// Particle i's moment matrix A over the bands.
#[inline]
pub fn gather_band_moments<const D: usize>(i: usize, grid: &CellGrid<D>, bands: &[BandPairs<D>]) -> Sym {
    gather_band(i, grid, bands, |b| &b.moment)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_support_is_inverted_and_a_cut_one_is_left_alone() {
        let a = [0.98, 0.01, 0.97, 0.0, 0.0, 0.0];
        let l = correction_matrix::<2>(a);
        // L A = I.
        let p = [l[0] * a[0] + l[1] * a[1], l[0] * a[1] + l[1] * a[2], l[1] * a[1] + l[2] * a[2]];
        assert!((p[0] - 1.0).abs() < 1e-14 && p[1].abs() < 1e-14 && (p[2] - 1.0).abs() < 1e-14, "{p:?}");
        let id = identity(2);
        assert_eq!(correction_matrix::<2>([0.5, 0.0, 0.45, 0.0, 0.0, 0.0]), id);
        assert_eq!(correction_matrix::<2>([f64::NAN, 0.0, 1.0, 0.0, 0.0, 0.0]), id);
        // Between: continuous at both ends of the blend.
        let lo = correction_matrix::<2>([0.5, 0.0, 0.5 + 1e-9, 0.0, 0.0, 0.0]);
        let hi = correction_matrix::<2>([1.0, 0.0, 0.5 - 1e-12, 0.0, 0.0, 0.0]);
        assert!((lo[0] - 1.0).abs() < 1e-6 && (lo[2] - 1.0).abs() < 1e-6, "{lo:?}");
        assert!((hi[2] - 2.0).abs() < 1e-6 && (hi[0] - 1.0).abs() < 1e-6, "{hi:?}");
    }

    /// In 3-D, L A = I for a full support; a half support is left alone.
    #[test]
    fn the_3d_inverse_is_an_inverse() {
        let a = [0.97, 0.01, -0.02, 0.99, 0.015, 0.96];
        let l = correction_matrix::<3>(a);
        let full = |m: &Sym| [[m[0], m[1], m[2]], [m[1], m[3], m[4]], [m[2], m[4], m[5]]];
        let (la, aa) = (full(&l), full(&a));
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| la[i][k] * aa[k][j]).sum();
                assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14, "{i}{j}: {p}");
            }
        }
        assert_eq!(correction_matrix::<3>([0.5, 0.0, 0.0, 0.5, 0.0, 0.5]), identity(3));
    }
}
