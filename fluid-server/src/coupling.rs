//! Loads the fluid returns to the solid (paper section 4).

use crate::forces::{pair_pressure_term, PairGradient, PairInputs, PairParams};
use sph::CellGrid;

/// Eq. 22: f_k = p_k dS_k n_k on interface particle k. The paper's n is the
/// normal pointing into the solid; the contract sends the outward normal, so
/// the force pushing the solid is -p dS n_out.
#[inline]
pub fn interface_pressure_force(p: f64, segment_length: f64, n_out: [f64; 2]) -> [f64; 2] {
    [-p * segment_length * n_out[0], -p * segment_length * n_out[1]]
}

/// Option `normal_solid_acceleration`: the part of the solid's acceleration
/// along the interface particle's outward normal, (a . n) n, for Eq. 8 at
/// that particle. A slip wall fixes only the fluid's normal acceleration, so
/// only it belongs in the pressure that Eq. 22 turns into a normal force.
#[inline]
pub fn normal_part(a: [f64; 2], n: [f64; 2]) -> [f64; 2] {
    let an = a[0] * n[0] + a[1] * n[1];
    [an * n[0], an * n[1]]
}

/// Momentum-conserving option: the exact reaction on dummy particle d of the
/// pressure and viscous forces the fluid feels from it in Eq. 5,
///   F_d = -sum_f m_f m_d (p_f/rho_f^2 + p_d/rho_d^2 + Pi_fd) grad_f W_fd,
/// evaluated with the same operands in the same order as the fluid pass
/// (and the same kernel gradient, `grad`), so fluid plus solid momentum
/// balances to round-off.
pub fn pairwise_reaction_force<G: PairGradient>(d: usize, grid: &CellGrid, inp: &PairInputs, prm: &PairParams, grad: &G) -> [f64; 2] {
    let r2max = prm.kernel.support() * prm.kernel.support();
    let (xd, yd, vxd, vyd, rhod) = (inp.x[d], inp.y[d], inp.vx[d], inp.vy[d], inp.rho[d]);
    let (md, pd_r2) = (inp.pair_mass[d], inp.p_rho2[d]);
    let gd = grad.own(d);
    let (mut fx, mut fy) = (0.0, 0.0);
    grid.for_each_neighbour_below(xd, yd, r2max, inp.x, inp.y, |f, dx, dy, r2| {
        if f >= inp.n_fluid {
            return;
        }
        // Operands as the fluid pass sees them, with i = f, j = d.
        let (rdx, rdy) = (-dx, -dy); // r_f - r_d
        let gf = prm.kernel.grad_factor_r2(rdx * rdx + rdy * rdy);
        // grad_f W_fd = -grad_d W_df: the displacement from d's side, negated.
        let (rx, ry) = grad.displacement(&gd, f, dx, dy);
        let (rx, ry) = (-rx, -ry);
        let (gx, gy) = (gf * rx, gf * ry);
        let rhof = inp.rho[f];
        let (dvx, dvy) = (inp.vx[f] - vxd, inp.vy[f] - vyd);
        let vr = dvx * rdx + dvy * rdy;
        let pij = prm.viscosity.pi(vr, rdx * rdx + rdy * rdy, 0.5 * (rhof + rhod));
        let s = md * (pair_pressure_term(inp.p_rho2[f], pd_r2, d >= inp.no_attraction_from) + pij);
        // The fluid particle gets m_f * (-s grad_f W); the dummy the opposite.
        fx += inp.mass[f] * (s * gx);
        fy += inp.mass[f] * (s * gy);
        let _ = r2;
    });
    [fx, fy]
}
