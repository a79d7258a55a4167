//! Smoothing kernels W(r, h) and their gradients, in two and three dimensions
//! (the same function of q = r / h; only the normalisation differs).
//!
//! A new kernel is a `KernelKind` here (value, gradient, support) and a
//! variant of `Kernel` in the case schema and in the contract; the fluid's
//! `Describe` reports its support, so the coordinator needs nothing more.

use std::f64::consts::PI;

mod exp2_table;
use exp2_table::EXP2_TABLE;

/// exp(-9): the Gaussian at its truncation radius 3h.
const GAUSS_TAIL: f64 = 1.2340980408667956e-4;
/// erf(3), for the 3-D Gaussian's normalisation.
const ERF_3: f64 = 0.999_977_909_503_001_4;

/// exp(x) for x in [-700, 700], inlined (no libm call): x = (m + j/512) ln 2 + r
/// with |r| <= ln 2 / 1024, exp(x) = 2^m 2^(j/512) p(r), p the degree-4 Taylor
/// polynomial (truncation below 2e-18), evaluated in Estrin's form (a short
/// dependency chain: the pair loop waits on it), 2^(j/512) from a table
/// (correctly rounded) and 2^m from the exponent bits. Within 1e-15 relative
/// of libm's exp (tested); the Gaussian kernel spends most of a fluid step in exp.
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's split of ln 2, as printed there
pub fn fast_exp(x: f64) -> f64 {
    const N_LN2_INV: f64 = 512.0 * std::f64::consts::LOG2_E;
    const LN2_N_HI: f64 = 6.93147180369123816490e-01 / 512.0;
    const LN2_N_LO: f64 = 1.90821492927058770002e-10 / 512.0;
    // Round to nearest by adding 1.5 * 2^52 (no libm call for round()).
    const SHIFTER: f64 = 6755399441055744.0;
    let shifted = x * N_LN2_INV + SHIFTER;
    let kf = shifted - SHIFTER;
    let k = kf as i64;
    let r = (x - kf * LN2_N_HI) - kf * LN2_N_LO;
    let r2 = r * r;
    let p = (1.0 + r) + r2 * ((0.5 + r * (1.0 / 6.0)) + r2 * (1.0 / 24.0));
    let j = (k & 511) as usize;
    let m = k >> 9;
    let scale = f64::from_bits(((m + 1023) as u64) << 52);
    scale * EXP2_TABLE[j] * p
}

/// Which kernel function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelKind {
    /// Gaussian truncated at 3h (the paper, section 2.2; Monaghan 1994).
    Gaussian,
    /// Wendland C2 with support 2h (option: about half the neighbours).
    WendlandC2,
}

/// A kernel of a given smoothing length, with its constants precomputed.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    pub kind: KernelKind,
    pub h: f64,
    /// 2 or 3.
    pub dim: usize,
    support: f64,
    norm: f64,
    inv_h2: f64,
}

impl Kernel {
    /// The kernel of smoothing length h in `dim` (2 or 3) dimensions.
    pub fn new(kind: KernelKind, h: f64, dim: usize) -> Self {
        assert!(dim == 2 || dim == 3, "kernels are 2-D or 3-D, not {dim}-D");
        let inv_h2 = 1.0 / (h * h);
        let inv_h3 = inv_h2 / h;
        let (support, norm) = match (kind, dim) {
            // (exp(-q^2) - exp(-9)) / (pi h^2 (1 - 10 exp(-9))): the Gaussian truncated at
            // q = 3, shifted by its tail value so W is continuous there and
            // renormalised so the disk integrates to 1 (a 1e-4 change).
            (KernelKind::Gaussian, 2) => (3.0 * h, inv_h2 / (PI * (1.0 - 10.0 * GAUSS_TAIL))),
            // The same over the ball: int_0^3 4 pi q^2 (exp(-q^2) - exp(-9)) dq
            // = pi^(3/2) erf(3) - 6 pi exp(-9) - 36 pi exp(-9).
            (KernelKind::Gaussian, _) => (3.0 * h, inv_h3 / (PI.powf(1.5) * ERF_3 - 42.0 * PI * GAUSS_TAIL)),
            // Wendland (1995) C2, (1 - q/2)^4 (2q + 1): 7 / (4 pi h^2) in 2-D, 21 / (16 pi h^3) in 3-D.
            (KernelKind::WendlandC2, 2) => (2.0 * h, 7.0 * inv_h2 / (4.0 * PI)),
            (KernelKind::WendlandC2, _) => (2.0 * h, 21.0 * inv_h3 / (16.0 * PI)),
        };
        Kernel { kind, h, dim, support, norm, inv_h2 }
    }

    /// Radius beyond which W = 0.
    #[inline]
    pub fn support(&self) -> f64 {
        self.support
    }

    /// W(r) for r = |r_i - r_j| given as r^2.
    #[inline]
    pub fn w_r2(&self, r2: f64) -> f64 {
        self.w_and_grad_factor_r2(r2).0
    }

    #[inline]
    pub fn w(&self, r: f64) -> f64 {
        self.w_r2(r * r)
    }

    /// (1/r) dW/dr, so that grad_i W_ij = grad_factor * (r_i - r_j).
    /// Finite at r = 0 for both kernels, so no division by r is needed.
    #[inline]
    pub fn grad_factor_r2(&self, r2: f64) -> f64 {
        self.w_and_grad_factor_r2(r2).1
    }

    /// W and (1/r) dW/dr together (one exp for the Gaussian).
    #[inline]
    pub fn w_and_grad_factor_r2(&self, r2: f64) -> (f64, f64) {
        let q2 = r2 * self.inv_h2;
        match self.kind {
            KernelKind::Gaussian => {
                if q2 >= 9.0 {
                    (0.0, 0.0)
                } else {
                    let e = fast_exp(-q2);
                    (self.norm * (e - GAUSS_TAIL), -2.0 * self.inv_h2 * self.norm * e)
                }
            }
            KernelKind::WendlandC2 => {
                let q = q2.sqrt();
                if q >= 2.0 {
                    (0.0, 0.0)
                } else {
                    let a = 1.0 - 0.5 * q;
                    let a3 = a * a * a;
                    (self.norm * a3 * a * (2.0 * q + 1.0), -5.0 * self.inv_h2 * self.norm * a3)
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Integrate over a fine lattice: sum W dA -> 1, sum grad W dA -> 0,
    /// and the first moment sum (r_j - r_i) x grad_i W dA -> identity.
    fn moments(kind: KernelKind) -> (f64, [f64; 2], [[f64; 2]; 2]) {
        let h = 1.0;
        let k = Kernel::new(kind, h, 2);
        let d = 0.02;
        let n = (k.support() / d).ceil() as i64 + 1;
        let (mut s, mut g, mut m) = (0.0, [0.0; 2], [[0.0; 2]; 2]);
        for i in -n..=n {
            for j in -n..=n {
                let (x, y) = (i as f64 * d + 0.3 * d, j as f64 * d + 0.1 * d);
                let r2 = x * x + y * y;
                s += k.w_r2(r2) * d * d;
                let f = k.grad_factor_r2(r2);
                // r_i = 0, r_j = (x, y): grad_i W = f (r_i - r_j).
                let gr = [-f * x, -f * y];
                g[0] += gr[0] * d * d;
                g[1] += gr[1] * d * d;
                let rj = [x, y];
                for a in 0..2 {
                    for b in 0..2 {
                        m[a][b] += rj[a] * gr[b] * d * d;
                    }
                }
            }
        }
        (s, g, m)
    }

    #[test]
    fn kernels_are_normalised_and_consistent() {
        for kind in [KernelKind::Gaussian, KernelKind::WendlandC2] {
            let (s, g, m) = moments(kind);
            assert!((s - 1.0).abs() < 1e-6, "{kind:?}: integral of W = {s}");
            assert!(g[0].abs() < 1e-6 && g[1].abs() < 1e-6, "{kind:?}: integral of grad W = {g:?}");
            assert!((m[0][0] - 1.0).abs() < 1e-4 && (m[1][1] - 1.0).abs() < 1e-4, "{kind:?}: {m:?}");
            assert!(m[0][1].abs() < 1e-6 && m[1][0].abs() < 1e-6, "{kind:?}: {m:?}");
        }
    }

    /// The 3-D kernels over a lattice: sum W dV -> 1 and the first moment
    /// -> identity (the consistency the pair sums rely on).
    #[test]
    fn kernels_are_normalised_in_3d() {
        for kind in [KernelKind::Gaussian, KernelKind::WendlandC2] {
            let k = Kernel::new(kind, 1.0, 3);
            let d = 0.04;
            let n = (k.support() / d).ceil() as i64 + 1;
            let (mut s, mut m) = (0.0, [[0.0; 3]; 3]);
            for i in -n..=n {
                for j in -n..=n {
                    for l in -n..=n {
                        let r = [i as f64 * d + 0.3 * d, j as f64 * d + 0.1 * d, l as f64 * d + 0.2 * d];
                        let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                        let (w, f) = k.w_and_grad_factor_r2(r2);
                        s += w * d * d * d;
                        for a in 0..3 {
                            for b in 0..3 {
                                m[a][b] += r[a] * (-f * r[b]) * d * d * d;
                            }
                        }
                    }
                }
            }
            assert!((s - 1.0).abs() < 1e-6, "{kind:?}: integral of W = {s}");
            for a in 0..3 {
                for b in 0..3 {
                    let want = if a == b { 1.0 } else { 0.0 };
                    assert!((m[a][b] - want).abs() < 1e-4, "{kind:?}: {m:?}");
                }
            }
        }
    }

    #[test]
    fn fast_exp_matches_libm() {
        let mut worst: f64 = 0.0;
        // Densely over the Gaussian's range [-9, 0], sparsely over the rest.
        let dense = (0..=200_000).map(|k| -9.0 * k as f64 / 200_000.0);
        let sparse = (0..=14_000).map(|k| -700.0 + 0.1 * k as f64 + 1e-7 * (k % 7) as f64);
        for x in dense.chain(sparse) {
            let (a, b) = (fast_exp(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        println!("fast_exp: worst relative error {worst:.2e}");
        assert!(worst < 1e-15, "relative error {worst}");
    }

    #[test]
    fn gradient_matches_finite_difference() {
        for kind in [KernelKind::Gaussian, KernelKind::WendlandC2] {
            let k = Kernel::new(kind, 0.7, 2);
            for &r in &[0.1, 0.5, 1.0, 1.3, 1.9] {
                let e = 1e-6;
                let fd = (k.w(r + e) - k.w(r - e)) / (2.0 * e);
                let an = k.grad_factor_r2(r * r) * r;
                assert!((fd - an).abs() < 1e-6 * (1.0 + an.abs()), "{kind:?} r={r}: {fd} vs {an}");
                let (w, gf) = k.w_and_grad_factor_r2(r * r);
                assert_eq!(w, k.w(r));
                assert_eq!(gf, k.grad_factor_r2(r * r));
            }
        }
    }
}
