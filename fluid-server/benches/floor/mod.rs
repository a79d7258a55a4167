//! The floor of a fluid step: the bare pair loop on the dam-break layout (a
//! 1 x 2 m column, cell-ordered): for each pair the kernel gradient,
//! continuity and momentum with artificial viscosity, in one gather pass per
//! particle. No neighbour build, no integration, no walls. Shared by the
//! criterion bench (`benches/pair_loop.rs`) and the scaling example
//! (`examples/fluid_scaling.rs`), so both time the same loop.
use rayon::prelude::*;
use sph::{fill_rect, CellGrid, Kernel, Rect};

pub struct Layout {
    pub x: Vec<f64>,
    y: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    rho: Vec<f64>,
    p: Vec<f64>,
    grid: CellGrid<2>,
    /// Particle mass, kg/m (rho0 dp^2).
    m: f64,
}

pub fn layout(kernel: &Kernel, dp: f64) -> Layout {
    let pts = fill_rect(&Rect::new(0.0, 0.0, 1.0, 2.0), dp);
    let s = kernel.support();
    let mut grid = CellGrid::with_span([-s, -s], [1.0 + s, 2.0 + s], s, 2);
    let x0: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let y0: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    grid.rebuild([&x0, &y0]);
    let order = grid.sorted_indices().to_vec();
    let x: Vec<f64> = order.iter().map(|&i| x0[i as usize]).collect();
    let y: Vec<f64> = order.iter().map(|&i| y0[i as usize]).collect();
    grid.rebuild([&x, &y]);
    let n = x.len();
    let c = 44.3;
    let rho: Vec<f64> = y.iter().map(|&yy| 1000.0 * (1.0 + 1000.0 * 9.8 * (2.0 - yy) / (1000.0 * c * c))).collect();
    let p: Vec<f64> = rho.iter().map(|r| 1000.0 * c * c / 7.0 * ((r / 1000.0f64).powi(7) - 1.0)).collect();
    let vx: Vec<f64> = (0..n).map(|i| 0.01 * ((i * 7919) % 101) as f64 / 101.0).collect();
    let vy: Vec<f64> = (0..n).map(|i| -0.01 * ((i * 104729) % 97) as f64 / 97.0).collect();
    Layout { x, y, vx, vy, rho, p, grid, m: 1000.0 * dp * dp }
}

pub fn bare_pair_loop(l: &Layout, k: &Kernel, out: &mut [[f64; 3]]) {
    let (m, h, c, alpha) = (l.m, k.h, 44.3, 0.1);
    let r2max = k.support() * k.support();
    out.par_iter_mut().enumerate().with_min_len(512).for_each(|(i, o)| {
        let (xi, yi, vxi, vyi, rhoi) = (l.x[i], l.y[i], l.vx[i], l.vy[i], l.rho[i]);
        let pi = l.p[i] / (rhoi * rhoi);
        let (mut d, mut ax, mut ay) = (0.0, 0.0, 0.0);
        l.grid.for_each_neighbour([xi, yi], r2max, [&l.x, &l.y], |j, [dx, dy], r2| {
            if j == i {
                return;
            }
            let gf = k.grad_factor_r2(r2);
            let (dvx, dvy) = (vxi - l.vx[j], vyi - l.vy[j]);
            d += m / l.rho[j] * gf * (dvx * dx + dvy * dy);
            let vr = dvx * dx + dvy * dy;
            let pij = if vr < 0.0 { -alpha * h * vr / (r2 + 0.01 * h * h) * c / (0.5 * (rhoi + l.rho[j])) } else { 0.0 };
            let s = m * (pi + l.p[j] / (l.rho[j] * l.rho[j]) + pij) * gf;
            ax -= s * dx;
            ay -= s * dy;
        });
        *o = [rhoi * d, ax, ay - 9.8];
    });
}
