//! TLSPH pair sums over the fixed reference neighbour list.

use crate::stress::M2;
use nalgebra::Vector2;

pub type V2 = Vector2<f64>;

/// One reference neighbour j of particle i: grad_0 W_ij (gradient with
/// respect to X_i, uncorrected), W_ij, X_j - X_i, and V_0j.
#[derive(Clone, Copy, Debug)]
pub struct RefPair {
    pub j: u32,
    pub grad: V2,
    pub w: f64,
    pub dx0: V2,
    pub vol_j: f64,
}

/// Eq. 19 and 14: displacement gradient L_i = sum_j V_j (u_j - u_i) (x) B_i grad_0 W_ij
/// and F_i = I + L_i. B_i is the Bonet-Lok correction (identity without it);
/// with it, F from Eq. 14 and I + L from Eq. 19 coincide exactly; without it
/// they differ where the kernel is truncated, and we take F = I + L so that
/// an undeformed body has F = I everywhere.
#[inline]
pub fn deformation_gradient(i: usize, pairs: &[RefPair], u: &[V2], b: &M2) -> M2 {
    let mut l = M2::zeros();
    for q in pairs {
        let du = u[q.j as usize] - u[i];
        l += du * (b * q.grad).transpose() * q.vol_j;
    }
    M2::identity() + l
}

/// Eq. 6-7 for the solid (Eq. 21 pulls it back to the reference
/// configuration), with c_s and the reference density.
#[inline]
pub fn solid_viscosity(dv: V2, dx: V2, h: f64, alpha: f64, c: f64, rho0: f64) -> f64 {
    sph::artificial_viscosity(dv.dot(&dx), dx.norm_squared(), h, alpha, c, rho0)
}

/// Inputs of the momentum sum that change each step.
pub struct MomentumInputs<'a> {
    pub x: &'a [V2],
    pub v: &'a [V2],
    pub u: &'a [V2],
    /// P_i B_i (PK1 times the gradient correction).
    pub pb: &'a [M2],
    /// J F^-T per particle.
    pub jfit: &'a [M2],
    pub f: &'a [M2],
}

/// Constants of the momentum sum.
pub struct MomentumParams {
    pub rho0: f64,
    pub h: f64,
    pub alpha: f64,
    pub c: f64,
    /// Hourglass coefficient (0: off), and Young's modulus it scales with.
    pub hourglass: f64,
    pub youngs: f64,
}

/// Eq. 20 with Eq. 21: internal acceleration of particle i,
///   dv_i/dt = (1/rho0) sum_j V_j [P_i B_i + P_j B_j - rho0^2 Pi_ij (J F^-T)_ij] grad_0 W_ij,
/// which for B = I is the paper's sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2 + P_nu,ij) grad W
/// (the paper's sign convention writes grad W_ij for grad_j; we use grad_i).
/// The viscous term Pi_ij (Eq. 6-7 with c_s) is pulled back with the mean of
/// J F^-T of the pair (Eq. 21, whose printed F^-1 we read as F^-T, as for Eq. 13).
/// Hourglass option (Ganzenmueller 2015): a pair force along the current bond
/// opposing the part of the bond stretch the linear map F does not explain.
#[inline]
pub fn internal_acceleration(i: usize, pairs: &[RefPair], inp: &MomentumInputs, prm: &MomentumParams) -> V2 {
    let mut a = V2::zeros();
    let r0 = prm.rho0;
    for q in pairs {
        let j = q.j as usize;
        let dx = inp.x[i] - inp.x[j];
        let pi = solid_viscosity(inp.v[i] - inp.v[j], dx, prm.h, prm.alpha, prm.c, r0);
        let mut s = inp.pb[i] + inp.pb[j];
        if pi != 0.0 {
            s -= (inp.jfit[i] + inp.jfit[j]) * (0.5 * r0 * r0 * pi);
        }
        a += s * q.grad * (q.vol_j / r0);
        if prm.hourglass > 0.0 {
            let xij = -dx; // x_j - x_i
            let r = xij.norm();
            if r > 0.0 {
                let e = xij / r;
                let di = (inp.f[i] * q.dx0 - xij).dot(&e);
                let dj = (inp.f[j] * q.dx0 - xij).dot(&e);
                let x2 = q.dx0.norm_squared();
                a -= e * (0.5 * prm.hourglass * q.vol_j * q.w * prm.youngs / r0 * (di + dj) / x2);
            }
        }
    }
    a
}
