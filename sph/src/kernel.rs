//! Two-dimensional smoothing kernels W(r, h) and their gradients.

use std::f64::consts::PI;

/// exp(-9): the Gaussian at its truncation radius 3h.
const GAUSS_TAIL: f64 = 1.2340980408667956e-4;

/// exp(x) for x in [-700, 700], inlined (no libm call): x = (m + j/128) ln 2 + r
/// with |r| <= ln 2 / 256, exp(x) = 2^m 2^(j/128) p(r), p the degree-6 Taylor
/// polynomial (truncation below 1e-19), 2^(j/128) from a table and 2^m from the
/// exponent bits. Within 1e-15 relative of libm's exp (tested); the Gaussian
/// kernel spends most of a fluid step in exp.
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's split of ln 2, as printed there
pub fn fast_exp(x: f64) -> f64 {
    const N_LN2_INV: f64 = 128.0 * std::f64::consts::LOG2_E;
    const LN2_N_HI: f64 = 6.93147180369123816490e-01 / 128.0;
    const LN2_N_LO: f64 = 1.90821492927058770002e-10 / 128.0;
    // Round to nearest by adding 1.5 * 2^52 (no libm call for round()).
    const SHIFTER: f64 = 6755399441055744.0;
    let shifted = x * N_LN2_INV + SHIFTER;
    let kf = shifted - SHIFTER;
    let k = kf as i64;
    let r = (x - kf * LN2_N_HI) - kf * LN2_N_LO;
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))));
    let j = (k & 127) as usize;
    let m = k >> 7;
    let scale = f64::from_bits(((m + 1023) as u64) << 52);
    scale * EXP2_TABLE[j] * p
}

const EXP2_TABLE: [f64; 128] = [
    1.0,
    1.0054299011128027,
    1.0108892860517005,
    1.016378314910953,
    1.0218971486541166,
    1.0274459491187637,
    1.0330248790212284,
    1.0386341019613787,
    1.0442737824274138,
    1.0499440858006872,
    1.0556451783605572,
    1.061377227289262,
    1.0671404006768237,
    1.0729348675259756,
    1.0787607977571199,
    1.0846183622133092,
    1.0905077326652577,
    1.0964290818163769,
    1.102382583307841,
    1.1083684117236787,
    1.1143867425958924,
    1.1204377524096067,
    1.1265216186082418,
    1.1326385195987192,
    1.1387886347566916,
    1.1449721444318042,
    1.1511892299529827,
    1.1574400736337511,
    1.1637248587775775,
    1.1700437696832502,
    1.1763969916502812,
    1.182784710984341,
    1.189207115002721,
    1.1956643920398273,
    1.202156731452703,
    1.2086843236265816,
    1.215247359980469,
    1.2218460329727576,
    1.22848053610687,
    1.2351510639369334,
    1.241857812073484,
    1.2486009771892048,
    1.255380757024691,
    1.2621973503942507,
    1.2690509571917332,
    1.275941778396392,
    1.2828700160787783,
    1.2898358734066657,
    1.2968395546510096,
    1.3038812651919358,
    1.3109612115247644,
    1.318079601266064,
    1.3252366431597413,
    1.3324325470831615,
    1.339667524053303,
    1.3469417862329458,
    1.3542555469368927,
    1.3616090206382248,
    1.3690024229745905,
    1.3764359707545302,
    1.383909881963832,
    1.3914243757719262,
    1.3989796725383112,
    1.4065759938190154,
    std::f64::consts::SQRT_2,
    1.4218926021691656,
    1.42961333839197,
    1.4373759974489824,
    1.4451808069770467,
    1.4530279958490526,
    1.460917794180647,
    1.4688504333369818,
    1.4768261459394993,
    1.4848451658727524,
    1.4929077282912648,
    1.5010140696264256,
    1.5091644275934228,
    1.5173590411982147,
    1.5255981507445384,
    1.533881997840956,
    1.5422108254079407,
    1.550584877685,
    1.559004400237837,
    1.567469639965553,
    1.5759808451078865,
    1.5845382652524937,
    1.593142151342267,
    1.6017927556826934,
    1.6104903319492543,
    1.6192351351948637,
    1.6280274218573478,
    1.6368674497669644,
    1.645755478153965,
    1.6546917676561943,
    1.6636765803267364,
    1.6727101796415966,
    1.681792830507429,
    1.6909247992693053,
    1.7001063537185235,
    1.709337763100463,
    1.718619298122478,
    1.7279512309618377,
    1.7373338352737062,
    1.746767386199169,
    1.7562521603732995,
    1.7657884359332727,
    1.7753764925265212,
    1.785016611318935,
    1.7947090750031072,
    1.804454167806624,
    1.8142521755003989,
    1.8241033854070534,
    1.8340080864093424,
    1.843966568958626,
    1.8539791250833855,
    1.864046048397789,
    1.8741676341103,
    1.8843441790323345,
    1.8945759815869656,
    1.9048633418176741,
    1.9152065613971474,
    1.925605943636125,
    1.9360617934922943,
    1.9465744175792332,
    1.9571441241754002,
    1.9677712232331759,
    1.978456026387951,
    1.9891988469672663,
];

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
    support: f64,
    norm: f64,
    inv_h2: f64,
}

impl Kernel {
    pub fn new(kind: KernelKind, h: f64) -> Self {
        let inv_h2 = 1.0 / (h * h);
        let (support, norm) = match kind {
            // (exp(-q^2) - exp(-9)) / (pi h^2 (1 - 10 exp(-9))): the Gaussian truncated at
            // q = 3, shifted by its tail value so W is continuous there and
            // renormalised so the disk integrates to 1 (a 1e-4 change).
            KernelKind::Gaussian => (3.0 * h, inv_h2 / (PI * (1.0 - 10.0 * GAUSS_TAIL))),
            KernelKind::WendlandC2 => (2.0 * h, 7.0 * inv_h2 / (4.0 * PI)),
        };
        Kernel { kind, h, support, norm, inv_h2 }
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
        let k = Kernel::new(kind, h);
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

    #[test]
    fn fast_exp_matches_libm() {
        let mut worst: f64 = 0.0;
        for k in 0..=200_000 {
            let x = -9.0 * k as f64 / 200_000.0;
            let (a, b) = (fast_exp(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
        }
        assert!(worst < 1e-15, "relative error {worst}");
    }

    #[test]
    fn gradient_matches_finite_difference() {
        for kind in [KernelKind::Gaussian, KernelKind::WendlandC2] {
            let k = Kernel::new(kind, 0.7);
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
