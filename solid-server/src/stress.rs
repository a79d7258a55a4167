//! Constitutive update: from the deformation gradient to the first
//! Piola-Kirchhoff stress.
//!
//! A new stress model is a function here, its arm where `SolidSolver`'s
//! stress stage matches `StressModel` (`solver.rs`), and a variant of
//! `StressModel` in the case schema (`coordinator/src/case/schema.rs`) and
//! in the contract (`proto/cosim.proto`).

use crate::math::{det, Matrix};
pub use crate::math::M2;

/// Isotropic linear elasticity as sigma = lambda tr(eps) I + 2 mu eps
/// (tensor shear strain): in 2-D Eq. 15 for plane stress and Eq. 16 for
/// plane strain with the lambda given here; in 3-D the lambda of Eq. 16
/// (plane strain is the 3-D law with eps_zz = 0).
#[derive(Clone, Copy, Debug)]
pub struct Hooke {
    pub lambda: f64,
    pub mu: f64,
}

impl Hooke {
    /// `plane_strain`: Eq. 16's lambda (also the 3-D one); else Eq. 15's.
    pub fn new(e: f64, nu: f64, plane_strain: bool) -> Self {
        let mu = e / (2.0 * (1.0 + nu));
        let lambda = if plane_strain {
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)) // Eq. 16
        } else {
            e * nu / (1.0 - nu * nu) // Eq. 15
        };
        Hooke { lambda, mu }
    }
    /// Eq. 15 / 16.
    #[inline]
    pub fn stress<const D: usize>(&self, eps: &Matrix<D>) -> Matrix<D> {
        Matrix::<D>::identity() * (self.lambda * eps.trace()) + eps * (2.0 * self.mu)
    }
    /// Stiffest wave speed factor: P-wave modulus lambda + 2 mu.
    pub fn p_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu
    }
}

/// Eq. 18: Green-Lagrange strain E = (L + L^T + L^T L) / 2 from the
/// displacement gradient L = F - I.
#[inline]
pub fn green_lagrange_strain<const D: usize>(l: &Matrix<D>) -> Matrix<D> {
    (l + l.transpose() + l.transpose() * l) * 0.5
}

/// Eq. 17, corrected: the Euler-Almansi strain is the push-forward
/// eps = F^-T E F^-1. The paper prints F^-T E F^T, which is not.
#[inline]
pub fn euler_almansi_strain<const D: usize>(e: &Matrix<D>, f_inv: &Matrix<D>) -> Matrix<D> {
    f_inv.transpose() * e * f_inv
}

/// Eq. 13: P = J sigma F^-T. (The paper prints sigma F^-1; for the symmetric
/// sigma of Hooke's law the pull-back that makes div_0 P = J div sigma is
/// sigma F^-T.)
#[inline]
pub fn piola_kirchhoff_stress<const D: usize>(sigma: &Matrix<D>, j: f64, f_inv: &Matrix<D>) -> Matrix<D> {
    sigma * f_inv.transpose() * j
}

/// The result of the constitutive update at one particle.
#[derive(Clone, Copy, Debug)]
pub struct StressState<const D: usize> {
    /// First Piola-Kirchhoff stress.
    pub p: Matrix<D>,
    /// Cauchy stress.
    pub sigma: Matrix<D>,
    /// Strain energy density per reference volume, J/m^3 (1/2 S:E).
    pub energy: f64,
    /// J F^-T (the pull-back of an isotropic stress, Eq. 21).
    pub j_f_inv_t: Matrix<D>,
}

impl<const D: usize> Default for StressState<D> {
    fn default() -> Self {
        StressState { p: Matrix::zeros(), sigma: Matrix::zeros(), energy: 0.0, j_f_inv_t: Matrix::zeros() }
    }
}

impl<const D: usize> StressState<D> {
    /// What a singular F leaves: NaN, which the blow-up check reports.
    pub fn not_finite() -> Self {
        let nan = Matrix::from_element(f64::NAN);
        StressState { p: nan, sigma: nan, energy: f64::NAN, j_f_inv_t: nan }
    }
}

/// The paper's scheme (Eq. 13, 15-18): Hooke on the Euler-Almansi strain,
/// pulled back to P.
pub fn paper_hooke_almansi<const D: usize>(f: &Matrix<D>, hooke: &Hooke) -> Option<StressState<D>> {
    let j = det(f);
    let f_inv = f.try_inverse()?;
    let l = f - Matrix::<D>::identity();
    let e = green_lagrange_strain(&l);
    let eps = euler_almansi_strain(&e, &f_inv);
    let sigma = hooke.stress(&eps);
    let p = piola_kirchhoff_stress(&sigma, j, &f_inv);
    // Second Piola-Kirchhoff S = F^-1 P for the energy measure.
    let s = f_inv * p;
    Some(StressState { p, sigma, energy: 0.5 * s.component_mul(&e).sum(), j_f_inv_t: f_inv.transpose() * j })
}

/// Option: St Venant-Kirchhoff, S = C:E, P = F S.
pub fn st_venant_kirchhoff<const D: usize>(f: &Matrix<D>, hooke: &Hooke) -> Option<StressState<D>> {
    let j = det(f);
    let f_inv = f.try_inverse()?;
    let e = green_lagrange_strain(&(f - Matrix::<D>::identity()));
    let s = hooke.stress(&e);
    let p = f * s;
    let sigma = f * s * f.transpose() / j;
    Some(StressState { p, sigma, energy: 0.5 * s.component_mul(&e).sum(), j_f_inv_t: f_inv.transpose() * j })
}

/// Option: compressible neo-Hookean with the same small-strain constants,
/// S = mu (I - C^-1) + lambda ln(J) C^-1, P = F S. Unlike SVK (whose stress
/// peaks at a compressive stretch of 1/sqrt(3)) it stiffens under compression.
pub fn neo_hookean<const D: usize>(f: &Matrix<D>, hooke: &Hooke) -> Option<StressState<D>> {
    let j = det(f);
    if j <= 0.0 {
        return None;
    }
    let f_inv = f.try_inverse()?;
    let c = f.transpose() * f;
    let c_inv = c.try_inverse()?;
    let s = (Matrix::<D>::identity() - c_inv) * hooke.mu + c_inv * (hooke.lambda * j.ln());
    let p = f * s;
    let sigma = f * s * f.transpose() / j;
    // W = mu/2 (tr C - D) - mu ln J + lambda/2 (ln J)^2.
    let energy = 0.5 * hooke.mu * (c.trace() - D as f64) - hooke.mu * j.ln() + 0.5 * hooke.lambda * j.ln() * j.ln();
    Some(StressState { p, sigma, energy, j_f_inv_t: f_inv.transpose() * j })
}

/// Von Mises stress; in 2-D plane strain sigma_zz = nu (sigma_xx + sigma_yy),
/// plane stress sigma_zz = 0 (`plane_strain` and `nu` are not read in 3-D).
pub fn von_mises<const D: usize>(sigma: &Matrix<D>, plane_strain: bool, nu: f64) -> f64 {
    let (sx, sy, txy) = (sigma[(0, 0)], sigma[(1, 1)], sigma[(0, 1)]);
    if D == 3 {
        let (sz, tyz, tzx) = (sigma[(2, 2)], sigma[(1, 2)], sigma[(2, 0)]);
        return (0.5 * ((sx - sy).powi(2) + (sy - sz).powi(2) + (sz - sx).powi(2)) + 3.0 * (txy * txy + tyz * tyz + tzx * tzx)).sqrt();
    }
    let sz = if plane_strain { nu * (sx + sy) } else { 0.0 };
    (0.5 * ((sx - sy).powi(2) + (sy - sz).powi(2) + (sz - sx).powi(2)) + 3.0 * txy * txy).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_rotation_is_stress_free() {
        let h = Hooke::new(1e6, 0.3, true);
        let a = std::f64::consts::FRAC_PI_2;
        let f = M2::new(a.cos(), -a.sin(), a.sin(), a.cos());
        for s in [paper_hooke_almansi(&f, &h).unwrap(), st_venant_kirchhoff(&f, &h).unwrap(), neo_hookean(&f, &h).unwrap()] {
            assert!(s.p.norm() < 1e-9, "{:?}", s.p);
        }
    }

    #[test]
    fn small_strain_limit_is_hooke() {
        let h = Hooke::new(2e6, 0.25, false);
        let e = 1e-7;
        let f = M2::new(1.0 + e, 0.0, 0.0, 1.0);
        let s = paper_hooke_almansi(&f, &h).unwrap();
        // Plane stress uniaxial strain: sigma_xx = E/(1-nu^2) e.
        let expect = 2e6 / (1.0 - 0.0625) * e;
        assert!((s.sigma[(0, 0)] - expect).abs() < 1e-6 * expect);
    }

    /// In 3-D: uniaxial stretch gives sigma_xx = (lambda + 2 mu) e, sigma_yy =
    /// lambda e; a rotation about any axis is stress free.
    #[test]
    fn the_3d_law_is_hooke_and_objective() {
        let (e_mod, nu) = (2e6, 0.3);
        let h = Hooke::new(e_mod, nu, true);
        let e = 1e-7;
        let f = nalgebra::Matrix3::new(1.0 + e, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        for s in [paper_hooke_almansi(&f, &h).unwrap(), st_venant_kirchhoff(&f, &h).unwrap(), neo_hookean(&f, &h).unwrap()] {
            assert!((s.sigma[(0, 0)] - (h.lambda + 2.0 * h.mu) * e).abs() < 1e-5 * h.mu * e, "{:?}", s.sigma);
            assert!((s.sigma[(1, 1)] - h.lambda * e).abs() < 1e-5 * h.mu * e && (s.sigma[(2, 2)] - h.lambda * e).abs() < 1e-5 * h.mu * e);
        }
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(nalgebra::Vector3::new(1.0, 2.0, -0.5)), 0.9).into_inner();
        for s in [paper_hooke_almansi(&r, &h).unwrap(), st_venant_kirchhoff(&r, &h).unwrap(), neo_hookean(&r, &h).unwrap()] {
            assert!(s.p.norm() < 1e-8 * h.mu, "{:?}", s.p);
        }
        // Von Mises of a pure shear tau: sqrt(3) tau.
        let tau = 5.0;
        let sig = nalgebra::Matrix3::new(0.0, 0.0, tau, 0.0, 0.0, 0.0, tau, 0.0, 0.0);
        assert!((von_mises(&sig, false, 0.0) - 3f64.sqrt() * tau).abs() < 1e-12);
    }
}
