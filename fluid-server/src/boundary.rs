//! Dummy-particle boundary condition of Adami, Hu and Adams (2012), Eq. 8-9.

use crate::eos::Tait;
use sph::math::dot;
use sph::{CellGrid, Kernel};

/// Eq. 8: pressure of dummy particle d from its fluid neighbours f,
///   p_d = [sum_f p_f W_df + (g - a_d) . sum_f rho_f (r_d - r_f) W_df] / sum_f W_df.
/// The paper prints (r_f - r_d); with gravity pointing down that gives a wall
/// pressure *below* the fluid's, so we use Adami's r_d - r_f (their Eq. 27),
/// which gives p_d = p_f + rho g depth for a wall under a resting column.
/// Returns (p_d, rho_d) with rho_d from Eq. 9; a dummy with no fluid neighbour
/// gets p = 0, rho = rho0.
/// `outward`: for the interface force only, count just the fluid on the
/// outward side of the interface particle ((r_f - r_d) . n > 0). Without it a
/// body thinner than the kernel support feels, on its dry face, the fluid
/// seen through it, and the two faces' forces nearly cancel (a plate under
/// water was pushed up).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn adami_wall_pressure<const D: usize>(
    xd: [f64; D],
    a_d: [f64; D],
    g: [f64; D],
    kernel: &Kernel,
    grid: &CellGrid<D>,
    x: [&[f64]; D],
    p: &[f64],
    rho: &[f64],
    n_fluid: usize,
    eos: &Tait,
    outward: Option<[f64; D]>,
) -> (f64, f64) {
    let r2max = kernel.support() * kernel.support();
    let (mut sw, mut spw, mut sr) = (0.0, 0.0, [0.0; D]);
    grid.for_each_neighbour_below(xd, r2max, x, |f, d, r2| {
        let facing = match outward {
            Some(n) => -dot(&d, &n) > 0.0,
            None => true,
        };
        if f < n_fluid && facing {
            let w = kernel.w_r2(r2);
            sw += w;
            spw += p[f] * w;
            for k in 0..D {
                sr[k] += rho[f] * d[k] * w;
            }
        }
    });
    if sw <= 0.0 {
        return (0.0, eos.rho0);
    }
    let mut num = spw + (g[0] - a_d[0]) * sr[0];
    for k in 1..D {
        num += (g[k] - a_d[k]) * sr[k];
    }
    let pd = num / sw;
    (pd, eos.density(pd))
}
