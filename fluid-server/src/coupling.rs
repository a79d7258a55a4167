//! Loads the fluid returns to the solid (paper section 4).

use crate::forces::{pair_pressure_term, PairGradient, PairInputs, PairParams};
use sph::math::{dot, norm2};
use sph::CellGrid;

/// Eq. 22: f_k = p_k dS_k n_k on interface particle k. The paper's n is the
/// normal pointing into the solid; the contract sends the outward normal, so
/// the force pushing the solid is -p dS n_out.
#[inline]
pub fn interface_pressure_force<const D: usize>(p: f64, segment_length: f64, n_out: [f64; D]) -> [f64; D] {
    std::array::from_fn(|k| -p * segment_length * n_out[k])
}

/// Option `normal_solid_acceleration`: the part of the solid's acceleration
/// along the interface particle's outward normal, (a . n) n, for Eq. 8 at
/// that particle. A slip wall fixes only the fluid's normal acceleration, so
/// only it belongs in the pressure that Eq. 22 turns into a normal force.
#[inline]
pub fn normal_part<const D: usize>(a: [f64; D], n: [f64; D]) -> [f64; D] {
    let an = dot(&a, &n);
    std::array::from_fn(|k| an * n[k])
}

/// Momentum-conserving option: the exact reaction on dummy particle d of the
/// pressure and viscous forces the fluid feels from it in Eq. 5,
///   F_d = -sum_f m_f m_d (p_f/rho_f^2 + p_d/rho_d^2 + Pi_fd) grad_f W_fd,
/// evaluated with the same operands in the same order as the fluid pass
/// (and the same kernel gradient, `grad`), so fluid plus solid momentum
/// balances to round-off.
pub fn pairwise_reaction_force<const D: usize, G: PairGradient<D>>(d: usize, grid: &CellGrid<D>, inp: &PairInputs<D>, prm: &PairParams<D>, grad: &G) -> [f64; D] {
    let r2max = prm.kernel.support() * prm.kernel.support();
    let (xd, vd, rhod) = (inp.pos(d), inp.vel(d), inp.rho[d]);
    let (md, pd_r2) = (inp.pair_mass[d], inp.p_rho2[d]);
    let gd = grad.own(d);
    let mut f = [0.0; D];
    grid.for_each_neighbour_below(xd, r2max, inp.x, |fl, dd, _r2| {
        if fl >= inp.n_fluid {
            return;
        }
        // Operands as the fluid pass sees them, with i = f, j = d.
        let rd: [f64; D] = std::array::from_fn(|k| -dd[k]); // r_f - r_d
        let rd2 = norm2(&rd);
        let gf = prm.kernel.grad_factor_r2(rd2);
        // grad_f W_fd = -grad_d W_df: the displacement from d's side, negated.
        let r = grad.displacement(&gd, fl, &dd);
        let g: [f64; D] = std::array::from_fn(|k| gf * -r[k]);
        let rhof = inp.rho[fl];
        let dv: [f64; D] = std::array::from_fn(|k| inp.v[k][fl] - vd[k]);
        let vr = dot(&dv, &rd);
        let pij = prm.viscosity.pi(vr, rd2, 0.5 * (rhof + rhod));
        let s = md * (pair_pressure_term(inp.p_rho2[fl], pd_r2, d >= inp.no_attraction_from) + pij);
        // The fluid particle gets m_f * (-s grad_f W); the dummy the opposite.
        for k in 0..D {
            f[k] += inp.mass[fl] * (s * g[k]);
        }
    });
    f
}
