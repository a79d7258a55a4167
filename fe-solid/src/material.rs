//! First Piola-Kirchhoff stress from the deformation gradient, for the
//! contract's three stress models. Written apart from the TLSPH solid's
//! (`tlsph::stress`) so that the cross-check shares none of its code.
//!
//! In plane stress the out-of-plane stress vanishes; with the reduced
//! constant lambda* = 2 lambda mu / (lambda + 2 mu) = E nu / (1 - nu^2) this
//! is exact for St Venant-Kirchhoff and Hooke's law, and the small-strain
//! limit of the others (the TLSPH solid's Eq. 15 does the same).

use nalgebra::Matrix2;

pub type M2 = Matrix2<f64>;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Law {
    /// Hooke's law on the Euler-Almansi strain, P = J sigma F^-T (the paper's).
    HookeAlmansi,
    StVenantKirchhoff,
    NeoHookean,
}

#[derive(Clone, Copy, Debug)]
pub struct Material {
    pub law: Law,
    pub rho0: f64,
    pub youngs: f64,
    pub nu: f64,
    pub plane_strain: bool,
    pub lambda: f64,
    pub mu: f64,
}

/// The stress at a point: P, Cauchy sigma and the strain energy per reference area.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stress {
    pub p: M2,
    pub sigma: M2,
    pub energy: f64,
}

impl Material {
    pub fn new(law: Law, rho0: f64, youngs: f64, nu: f64, plane_strain: bool) -> Self {
        let mu = youngs / (2.0 * (1.0 + nu));
        let lambda3 = youngs * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let lambda = if plane_strain { lambda3 } else { 2.0 * lambda3 * mu / (lambda3 + 2.0 * mu) };
        Material { law, rho0, youngs, nu, plane_strain, lambda, mu }
    }

    /// The P-wave speed sqrt((lambda + 2 mu) / rho0), m/s.
    pub fn wave_speed(&self) -> f64 {
        ((self.lambda + 2.0 * self.mu) / self.rho0).sqrt()
    }

    /// sigma = lambda tr(e) I + 2 mu e.
    pub fn hooke(&self, e: &M2) -> M2 {
        M2::identity() * (self.lambda * e.trace()) + e * (2.0 * self.mu)
    }

    /// None where F is not invertible with J > 0.
    pub fn stress(&self, f: &M2) -> Option<Stress> {
        let j = f.determinant();
        if !(j > 0.0) {
            return None;
        }
        let fi = f.try_inverse()?;
        let c = f.transpose() * f;
        let e = (c - M2::identity()) * 0.5;
        let (p, energy) = match self.law {
            Law::HookeAlmansi => {
                let almansi = fi.transpose() * e * fi;
                let p = self.hooke(&almansi) * fi.transpose() * j;
                let s = fi * p;
                (p, 0.5 * s.component_mul(&e).sum())
            }
            Law::StVenantKirchhoff => {
                let s = self.hooke(&e);
                (f * s, 0.5 * s.component_mul(&e).sum())
            }
            Law::NeoHookean => {
                let ci = c.try_inverse()?;
                let lj = j.ln();
                let s = (M2::identity() - ci) * self.mu + ci * (self.lambda * lj);
                (f * s, 0.5 * self.mu * (c.trace() - 2.0) - self.mu * lj + 0.5 * self.lambda * lj * lj)
            }
        };
        let sigma = p * f.transpose() / j;
        Some(Stress { p, sigma, energy })
    }

    /// Von Mises stress; in plane strain sigma_zz = nu (sigma_xx + sigma_yy).
    pub fn von_mises(&self, s: &M2) -> f64 {
        let (sx, sy, t) = (s[(0, 0)], s[(1, 1)], s[(0, 1)]);
        let sz = if self.plane_strain { self.nu * (sx + sy) } else { 0.0 };
        (0.5 * ((sx - sy).powi(2) + (sy - sz).powi(2) + (sz - sx).powi(2)) + 3.0 * t * t).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_is_stress_free_and_small_strain_is_hooke() {
        for law in [Law::HookeAlmansi, Law::StVenantKirchhoff, Law::NeoHookean] {
            for plane_strain in [false, true] {
                let m = Material::new(law, 1000.0, 2e6, 0.3, plane_strain);
                let a: f64 = 1.1;
                let r = M2::new(a.cos(), -a.sin(), a.sin(), a.cos());
                assert!(m.stress(&r).unwrap().p.norm() < 1e-8);
                // Uniaxial strain e along x: sigma_xx = (lambda + 2 mu) e, with
                // lambda = E nu / (1 - nu^2) in plane stress.
                let e = 1e-8;
                let s = m.stress(&M2::new(1.0 + e, 0.0, 0.0, 1.0)).unwrap();
                let lambda = if plane_strain { 2e6 * 0.3 / (1.3 * 0.4) } else { 2e6 * 0.3 / (1.0 - 0.09) };
                let expect = (lambda + 2.0 * 2e6 / 2.6) * e;
                assert!((s.sigma[(0, 0)] / expect - 1.0).abs() < 1e-6, "{law:?} {plane_strain}: {} vs {expect}", s.sigma[(0, 0)]);
            }
        }
    }
}
