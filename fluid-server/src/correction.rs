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

/// A symmetric 2 x 2 matrix as [xx, xy, yy].
pub type Sym2 = [f64; 3];

/// det A at and above which L = A^-1 in full.
pub const FULL_DET: f64 = 0.5;
/// det A at and below which L = I (a half support gives about 0.25).
pub const NO_DET: f64 = 0.25;

/// One pair's share of the moment matrix at either end: with grad_a W_ab =
/// gf (r_a - r_b) and (dx, dy) = r_a - r_b, (r_b - r_a) (x) grad_a W_ab =
/// -gf (dx, dy) (x) (dx, dy), the same from b's side (times the other's V).
#[inline(always)]
pub fn moment_term(gf: f64, dx: f64, dy: f64) -> Sym2 {
    let s = -gf;
    [s * dx * dx, s * dx * dy, s * dy * dy]
}

/// L_i from A_i: A_i^-1 where the support is full, blended to I by a smooth
/// step in det A_i between `NO_DET` and `FULL_DET`.
#[inline]
pub fn correction_matrix(a: Sym2) -> Sym2 {
    let det = a[0] * a[2] - a[1] * a[1];
    if !(det > NO_DET) {
        return [1.0, 0.0, 1.0];
    }
    let inv = [a[2] / det, -a[1] / det, a[0] / det];
    if det >= FULL_DET {
        return inv;
    }
    let s = (det - NO_DET) / (FULL_DET - NO_DET);
    let w = s * s * (3.0 - 2.0 * s);
    [1.0 + w * (inv[0] - 1.0), w * inv[1], 1.0 + w * (inv[2] - 1.0)]
}

/// The corrected displacement L~_ab (r_a - r_b), so that the corrected
/// gradient is gf times it (`PairGradient`).
pub struct Corrected<'a> {
    /// L of each fluid particle (`correction_matrix`).
    pub l: &'a [Sym2],
    pub n_fluid: usize,
}

/// What particle a brings to its pairs: L_a / 2 and the weight of L_b,
/// (L_a / 2, 1/2) for a fluid particle, (0, 1) for a dummy (whose pairs are
/// all with fluid particles: L~ = L_b).
#[derive(Clone, Copy)]
pub struct CorrectedOwn {
    half: Sym2,
    w: f64,
}

impl PairGradient for Corrected<'_> {
    type Own = CorrectedOwn;
    #[inline(always)]
    fn own(&self, a: usize) -> CorrectedOwn {
        if a < self.n_fluid {
            let l = &self.l[a];
            CorrectedOwn { half: [0.5 * l[0], 0.5 * l[1], 0.5 * l[2]], w: 0.5 }
        } else {
            CorrectedOwn { half: [0.0; 3], w: 1.0 }
        }
    }
    #[inline(always)]
    fn displacement(&self, o: &CorrectedOwn, b: usize, dx: f64, dy: f64) -> (f64, f64) {
        let m = if b < self.n_fluid {
            let l = &self.l[b];
            [o.half[0] + o.w * l[0], o.half[1] + o.w * l[1], o.half[2] + o.w * l[2]]
        } else {
            // A fluid a and a dummy b: a's own L.
            [2.0 * o.half[0], 2.0 * o.half[1], 2.0 * o.half[2]]
        };
        (m[0] * dx + m[1] * dy, m[1] * dx + m[2] * dy)
    }
}

/// Particle a's values, held over its pairs, and its own moment sum.
struct MomentOwn {
    la: usize,
    vol: f64,
    fluid: bool,
    sum: Sym2,
}

struct MomentSweep<'a, 'b> {
    inp: &'b PairInputs<'a>,
    prm: &'b PairParams,
    band: &'b mut BandPairs,
}

impl PairVisitor for MomentSweep<'_, '_> {
    type Own = MomentOwn;
    #[inline(always)]
    fn open(&mut self, pa: usize, a: usize) -> MomentOwn {
        MomentOwn { la: pa - self.band.base, vol: self.inp.volume[a], fluid: a < self.inp.n_fluid, sum: [0.0; 3] }
    }
    #[inline(always)]
    fn pair(&mut self, o: &mut MomentOwn, pb: usize, b: usize, dx: f64, dy: f64, r2: f64) {
        let gf = self.prm.kernel.grad_factor_r2(r2);
        let lb = pb - self.band.base;
        self.band.idx.push([b as u32, lb as u32]);
        self.band.gf.push(gf);
        let t = moment_term(gf, dx, dy);
        let vb = self.inp.volume[b];
        for c in 0..3 {
            o.sum[c] += vb * t[c];
        }
        if b < self.inp.n_fluid {
            let m = &mut self.band.moment[lb];
            for c in 0..3 {
                m[c] += o.vol * t[c];
            }
        }
    }
    #[inline(always)]
    fn close(&mut self, _pa: usize, a: usize, o: MomentOwn) {
        self.band.close_particle(a, o.la);
        if o.fluid {
            let m = &mut self.band.moment[o.la];
            for c in 0..3 {
                m[c] += o.sum[c];
            }
        }
    }
}

/// The first pass of a corrected evaluation over band k: finds and caches
/// the band's pairs and their (1/r) dW/dr, as `forces::momentum_band` does,
/// and sums the moment matrices A instead of the momentum; the momentum
/// follows over the cached pairs (`forces::momentum_cached_band`) once each
/// particle's L is known.
pub fn moment_band(k: usize, grid: &CellGrid, inp: &PairInputs, prm: &PairParams, band: &mut BandPairs) {
    let (base, _) = grid.band_positions(k);
    let (_, end) = grid.band_positions(k + 2);
    band.reset(base, end - base);
    band.moment.clear();
    band.moment.resize(end - base, [0.0; 3]);
    let r2max = prm.kernel.support() * prm.kernel.support();
    let mut v = MomentSweep { inp, prm, band };
    grid.sweep_band(k, r2max, inp.x, inp.y, &mut v);
}

/// Particle i's moment matrix over the bands (its band's, then the band
/// below's: a fixed order whatever the thread count).
#[inline]
pub fn gather_band_moments(i: usize, grid: &CellGrid, bands: &[BandPairs]) -> Sym2 {
    gather_band(i, grid, bands, |b| &b.moment)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_support_is_inverted_and_a_cut_one_is_left_alone() {
        let a = [0.98, 0.01, 0.97];
        let l = correction_matrix(a);
        // L A = I.
        let p = [l[0] * a[0] + l[1] * a[1], l[0] * a[1] + l[1] * a[2], l[1] * a[1] + l[2] * a[2]];
        assert!((p[0] - 1.0).abs() < 1e-14 && p[1].abs() < 1e-14 && (p[2] - 1.0).abs() < 1e-14, "{p:?}");
        assert_eq!(correction_matrix([0.5, 0.0, 0.45]), [1.0, 0.0, 1.0]);
        assert_eq!(correction_matrix([f64::NAN, 0.0, 1.0]), [1.0, 0.0, 1.0]);
        // Between: continuous at both ends of the blend.
        let lo = correction_matrix([0.5, 0.0, 0.5 + 1e-9]);
        let hi = correction_matrix([1.0, 0.0, 0.5 - 1e-12]);
        assert!((lo[0] - 1.0).abs() < 1e-6 && (lo[2] - 1.0).abs() < 1e-6, "{lo:?}");
        assert!((hi[2] - 2.0).abs() < 1e-6 && (hi[0] - 1.0).abs() < 1e-6, "{hi:?}");
    }
}
