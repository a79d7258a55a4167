//! Fluid probes.

use crate::particles::Particles;
use sph::lattice::Aabb;
use sph::math::slices;
use sph::{CellGrid, Kernel};

/// Kernel-sum fluid fraction c(x, y) = sum_f (m / rho_f) W(|r - r_f|): about 1
/// inside the fluid, falling to 0 across the free surface.
fn fluid_fraction<const D: usize>(at: [f64; D], p: &Particles<D>, grid: &CellGrid<D>, k: &Kernel) -> f64 {
    let mut c = 0.0;
    grid.for_each_neighbour_below(at, k.support() * k.support(), slices(&p.x), |j, _, r2| {
        if j < p.n_fluid {
            c += p.mass[j] / p.rho[j] * k.w_r2(r2);
        }
    });
    c
}

/// Free-surface elevation at x: the surface is where the kernel-sum fluid
/// fraction crosses 1/2. Scanned from the top of the domain down in steps of
/// h/4, the first crossing is located by linear interpolation (so spray above
/// the surface does not count unless it forms a layer as thick as the kernel).
/// The scan stops at the probe point's own height (the floor a gauge stands
/// on: its y in 2-D, z in 3-D), which a dry gauge reads.
pub fn surface_elevation<const D: usize>(at: [f64; D], p: &Particles<D>, grid: &CellGrid<D>, k: &Kernel, domain: &Aabb<D>) -> f64 {
    let step = 0.25 * k.h;
    let up = D - 1;
    let floor = at[up].max(domain.lo[up]);
    let height = |y: f64| {
        let mut q = at;
        q[up] = y;
        q
    };
    let mut y = domain.hi[up];
    let mut c_above = fluid_fraction(height(y), p, grid, k);
    while y > floor {
        let y_below = y - step;
        let c = fluid_fraction(height(y_below), p, grid, k);
        if c >= 0.5 && c_above < 0.5 {
            return y_below + step * (c - 0.5) / (c - c_above);
        }
        y = y_below;
        c_above = c;
    }
    floor
}

/// Pressure at a point, Shepard-interpolated from fluid particles (0 in air).
pub fn pressure_at<const D: usize>(at: [f64; D], p: &Particles<D>, grid: &CellGrid<D>, k: &Kernel) -> f64 {
    let (mut sw, mut spw) = (0.0, 0.0);
    grid.for_each_neighbour_below(at, k.support() * k.support(), slices(&p.x), |j, _, r2| {
        if j < p.n_fluid {
            let w = p.mass[j] / p.rho[j] * k.w_r2(r2);
            sw += w;
            spw += p.p[j] * w;
        }
    });
    if sw > 0.0 {
        spw / sw
    } else {
        0.0
    }
}

/// Pressure at a point by a linear moving-least-squares fit over the fluid
/// particles within the kernel's support (`Probe.interpolate`): exact for a
/// pressure linear in space, so a hydrostatic pressure is read without the
/// Shepard average's one-sided bias at a wall or a bed. The wall's dummy
/// particles are left out (their pressure is itself extrapolated from the
/// fluid, Eq. 8), so at a wall the value is extrapolated from the fluid's
/// side. Where the fluid particles do not fix a plane (in air, a thin
/// sheet), the Shepard average.
pub fn pressure_fitted<const D: usize>(at: [f64; D], p: &Particles<D>, grid: &CellGrid<D>, k: &Kernel) -> f64 {
    let (mut nb, mut ids): (Vec<([f64; D], f64)>, Vec<usize>) = (Vec::new(), Vec::new());
    grid.for_each_neighbour_below(at, k.support() * k.support(), slices(&p.x), |j, _, r2| {
        if j < p.n_fluid {
            nb.push((grid.periods().separation(&p.pos(j), &at), p.mass[j] / p.rho[j] * k.w_r2(r2)));
            ids.push(j);
        }
    });
    let mut w = Vec::new();
    if !sph::mls::linear_weights(&nb, k.h, &mut w) {
        return pressure_at(at, p, grid, k);
    }
    // In neighbour-visit order, which the cell list fixes: thread-count independent.
    ids.iter().zip(&w).map(|(&j, wj)| wj * p.p[j]).sum()
}
