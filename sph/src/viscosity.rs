//! Artificial viscosity shared by both solvers.

/// Eq. 6-7: Monaghan-Gingold artificial viscosity Pi_ij for a pair with
/// r_ij = r_i - r_j, v_ij = v_i - v_j (so v_ij . r_ij = (v_j - v_i) . (r_j - r_i)),
/// given vr = v_ij . r_ij, r2 = |r_ij|^2, the sound speed c (c_f for the fluid,
/// c_s for the solid, Eq. 21) and the mean density of the pair; the constants
/// -alpha c h and 0.01 h^2 folded once per loop, not per pair.
#[derive(Clone, Copy, Debug)]
pub struct ArtificialViscosity {
    /// -alpha c h.
    factor: f64,
    /// 0.01 h^2 (Eq. 7).
    eps2: f64,
}

impl ArtificialViscosity {
    pub fn new(h: f64, alpha: f64, c: f64) -> Self {
        ArtificialViscosity { factor: -alpha * c * h, eps2: 0.01 * h * h }
    }
    /// Pi_ij of a pair with vr = v_ij . r_ij and r2 = |r_ij|^2.
    #[inline(always)]
    pub fn pi(&self, vr: f64, r2: f64, rho_mean: f64) -> f64 {
        // Eq. 6, -alpha mu c / rho_mean, with Eq. 7's mu = h vr / (r2 + 0.01 h^2):
        // one division for the two (the pair loop's costliest operation).
        // No branch: approach and separation alternate at random, so a branch
        // mispredicts on a good share of pairs. A pair moving apart gets
        // min(vr, 0) = 0 and a product of -0; adding +0 makes it the +0 of
        // Eq. 6 and leaves every other value as it is.
        self.factor * vr.min(0.0) / ((r2 + self.eps2) * rho_mean) + 0.0
    }
}

/// Eq. 6-7 for pairs of one constant density (the solid's rho0): the constant
/// factors folded once, and no branch (a pair moving apart gets
/// min(vr, 0) = 0), for a loop where approach and separation alternate at random.
#[derive(Clone, Copy, Debug)]
pub struct ConstantDensityViscosity {
    /// -alpha h c / rho.
    factor: f64,
    /// 0.01 h^2 (Eq. 7).
    eps2: f64,
}

impl ConstantDensityViscosity {
    pub fn new(h: f64, alpha: f64, c: f64, rho: f64) -> Self {
        ConstantDensityViscosity { factor: -alpha * h * c / rho, eps2: 0.01 * h * h }
    }
    /// Pi_ij, equal to [`ArtificialViscosity::pi`] up to round-off.
    #[inline]
    pub fn pi(&self, vr: f64, r2: f64) -> f64 {
        self.factor * vr.min(0.0) / (r2 + self.eps2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    /// The branch-free form is Eq. 6's case split, bit for bit (+0 apart).
    #[test]
    fn branch_free_form_is_the_case_split() {
        let v = ArtificialViscosity::new(0.002, 1.5, 57.0);
        for &(vr, r2) in &[(-3e-4, 4e-6), (-1e-300, 1e-6), (-0.0, 1e-6), (0.0, 1e-6), (2e-4, 4e-6), (f64::MIN_POSITIVE, 1e-6)] {
            let split = if vr < 0.0 { v.factor * vr / ((r2 + v.eps2) * 1000.0) } else { 0.0 };
            assert_eq!(v.pi(vr, r2, 1000.0).to_bits(), split.to_bits(), "vr = {vr}");
        }
    }

    #[test]
    fn folded_form_matches_eq_6_7() {
        let v = ConstantDensityViscosity::new(0.002, 1.5, 57.0, 1000.0);
        for &(vr, r2) in &[(-3e-4, 4e-6), (-1e-9, 1e-6), (2e-4, 4e-6), (0.0, 1e-6)] {
            let a = ArtificialViscosity::new(0.002, 1.5, 57.0).pi(vr, r2, 1000.0);
            let b = v.pi(vr, r2);
            assert!((a - b).abs() <= 1e-14 * a.abs().max(1e-300), "{a} vs {b}");
        }
    }
}
