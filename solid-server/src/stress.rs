//! Constitutive update: from the deformation gradient to the first
//! Piola-Kirchhoff stress.
//!
//! A new stress model is a function here, its arm where `SolidSolver`'s
//! stress stage matches `StressModel` (`solver.rs`), and a variant of
//! `StressModel` in the case schema (`coordinator/src/case/schema.rs`) and
//! in the contract (`proto/cosim.proto`).

use nalgebra::Matrix2;

pub type M2 = Matrix2<f64>;

/// Isotropic linear elasticity in 2-D as sigma = lambda tr(eps) I + 2 mu eps
/// (tensor shear strain), which is Eq. 15 for plane stress and Eq. 16 for plane
/// strain with the lambda given here.
#[derive(Clone, Copy, Debug)]
pub struct Hooke2D {
    pub lambda: f64,
    pub mu: f64,
}

impl Hooke2D {
    pub fn new(e: f64, nu: f64, plane_strain: bool) -> Self {
        let mu = e / (2.0 * (1.0 + nu));
        let lambda = if plane_strain {
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)) // Eq. 16
        } else {
            e * nu / (1.0 - nu * nu) // Eq. 15
        };
        Hooke2D { lambda, mu }
    }
    /// Eq. 15 / 16.
    #[inline]
    pub fn stress(&self, eps: &M2) -> M2 {
        M2::identity() * (self.lambda * eps.trace()) + eps * (2.0 * self.mu)
    }
    /// Stiffest wave speed factor: P-wave modulus lambda + 2 mu.
    pub fn p_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu
    }
}

/// Eq. 18: Green-Lagrange strain E = (L + L^T + L^T L) / 2 from the
/// displacement gradient L = F - I.
#[inline]
pub fn green_lagrange_strain(l: &M2) -> M2 {
    (l + l.transpose() + l.transpose() * l) * 0.5
}

/// Eq. 17, corrected: the Euler-Almansi strain is the push-forward
/// eps = F^-T E F^-1. The paper prints F^-T E F^T, which is not.
#[inline]
pub fn euler_almansi_strain(e: &M2, f_inv: &M2) -> M2 {
    f_inv.transpose() * e * f_inv
}

/// Eq. 13: P = J sigma F^-T. (The paper prints sigma F^-1; for the symmetric
/// sigma of Hooke's law the pull-back that makes div_0 P = J div sigma is
/// sigma F^-T.)
#[inline]
pub fn piola_kirchhoff_stress(sigma: &M2, j: f64, f_inv: &M2) -> M2 {
    sigma * f_inv.transpose() * j
}

/// The result of the constitutive update at one particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct StressState {
    /// First Piola-Kirchhoff stress.
    pub p: M2,
    /// Cauchy stress.
    pub sigma: M2,
    /// Strain energy density per reference area, J/m^3 (1/2 S:E).
    pub energy: f64,
    /// J F^-T (the pull-back of an isotropic stress, Eq. 21).
    pub j_f_inv_t: M2,
}

/// The paper's scheme (Eq. 13, 15-18): Hooke on the Euler-Almansi strain,
/// pulled back to P.
pub fn paper_hooke_almansi(f: &M2, hooke: &Hooke2D) -> Option<StressState> {
    let j = f.determinant();
    let f_inv = f.try_inverse()?;
    let l = f - M2::identity();
    let e = green_lagrange_strain(&l);
    let eps = euler_almansi_strain(&e, &f_inv);
    let sigma = hooke.stress(&eps);
    let p = piola_kirchhoff_stress(&sigma, j, &f_inv);
    // Second Piola-Kirchhoff S = F^-1 P for the energy measure.
    let s = f_inv * p;
    Some(StressState { p, sigma, energy: 0.5 * s.component_mul(&e).sum(), j_f_inv_t: f_inv.transpose() * j })
}

/// Option: St Venant-Kirchhoff, S = C:E, P = F S.
pub fn st_venant_kirchhoff(f: &M2, hooke: &Hooke2D) -> Option<StressState> {
    let j = f.determinant();
    let f_inv = f.try_inverse()?;
    let e = green_lagrange_strain(&(f - M2::identity()));
    let s = hooke.stress(&e);
    let p = f * s;
    let sigma = f * s * f.transpose() / j;
    Some(StressState { p, sigma, energy: 0.5 * s.component_mul(&e).sum(), j_f_inv_t: f_inv.transpose() * j })
}

/// Option: compressible neo-Hookean with the same small-strain constants,
/// S = mu (I - C^-1) + lambda ln(J) C^-1, P = F S. Unlike SVK (whose stress
/// peaks at a compressive stretch of 1/sqrt(3)) it stiffens under compression.
pub fn neo_hookean(f: &M2, hooke: &Hooke2D) -> Option<StressState> {
    let j = f.determinant();
    if j <= 0.0 {
        return None;
    }
    let f_inv = f.try_inverse()?;
    let c = f.transpose() * f;
    let c_inv = c.try_inverse()?;
    let s = (M2::identity() - c_inv) * hooke.mu + c_inv * (hooke.lambda * j.ln());
    let p = f * s;
    let sigma = f * s * f.transpose() / j;
    // W = mu/2 (tr C - 2) - mu ln J + lambda/2 (ln J)^2 (2-D).
    let energy = 0.5 * hooke.mu * (c.trace() - 2.0) - hooke.mu * j.ln() + 0.5 * hooke.lambda * j.ln() * j.ln();
    Some(StressState { p, sigma, energy, j_f_inv_t: f_inv.transpose() * j })
}

/// Von Mises stress; in plane strain sigma_zz = nu (sigma_xx + sigma_yy).
pub fn von_mises(sigma: &M2, plane_strain: bool, nu: f64) -> f64 {
    let (sx, sy, txy) = (sigma[(0, 0)], sigma[(1, 1)], sigma[(0, 1)]);
    let sz = if plane_strain { nu * (sx + sy) } else { 0.0 };
    (0.5 * ((sx - sy).powi(2) + (sy - sz).powi(2) + (sz - sx).powi(2)) + 3.0 * txy * txy).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_rotation_is_stress_free() {
        let h = Hooke2D::new(1e6, 0.3, true);
        let a = std::f64::consts::FRAC_PI_2;
        let f = M2::new(a.cos(), -a.sin(), a.sin(), a.cos());
        for s in [paper_hooke_almansi(&f, &h).unwrap(), st_venant_kirchhoff(&f, &h).unwrap(), neo_hookean(&f, &h).unwrap()] {
            assert!(s.p.norm() < 1e-9, "{:?}", s.p);
        }
    }

    #[test]
    fn small_strain_limit_is_hooke() {
        let h = Hooke2D::new(2e6, 0.25, false);
        let e = 1e-7;
        let f = M2::new(1.0 + e, 0.0, 0.0, 1.0);
        let s = paper_hooke_almansi(&f, &h).unwrap();
        // Plane stress uniaxial strain: sigma_xx = E/(1-nu^2) e.
        let expect = 2e6 / (1.0 - 0.0625) * e;
        assert!((s.sigma[(0, 0)] - expect).abs() < 1e-6 * expect);
    }
}
