//! Artificial viscosity shared by both solvers.

/// Eq. 6-7: Monaghan-Gingold artificial viscosity Pi_ij for a pair with
/// r_ij = r_i - r_j, v_ij = v_i - v_j (so v_ij . r_ij = (v_j - v_i) . (r_j - r_i)),
/// given vr = v_ij . r_ij, r2 = |r_ij|^2, the sound speed c (c_f for the fluid,
/// c_s for the solid, Eq. 21) and the mean density of the pair.
#[inline]
pub fn artificial_viscosity(vr: f64, r2: f64, h: f64, alpha: f64, c: f64, rho_mean: f64) -> f64 {
    if vr < 0.0 {
        let mu = h * vr / (r2 + 0.01 * h * h); // Eq. 7
        -alpha * mu * c / rho_mean // Eq. 6
    } else {
        0.0
    }
}
