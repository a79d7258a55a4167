//! The fluid pair loop: continuity (Eq. 4) and momentum with artificial
//! viscosity (Eq. 5-7) for one fluid particle, gathered over its neighbours
//! (fluid and dummy alike), plus the optional delta-SPH density diffusion.

use sph::{CellGrid, Kernel};

/// Constants of the pair loop.
#[derive(Clone, Copy, Debug)]
pub struct PairParams {
    pub kernel: Kernel,
    /// Sound speed c_f, m/s.
    pub c: f64,
    /// Artificial viscosity alpha (Eq. 6).
    pub alpha: f64,
    pub g: [f64; 2],
    pub rho0: f64,
    /// delta of delta-SPH (0: off).
    pub delta: f64,
}

/// The pressure term p_i / rho_i^2 + p_j / rho_j^2 of Eq. 5 for a pair;
/// `floored` (option `no_wall_attraction`, for fluid-dummy pairs): at least 0,
/// so the pair pushes apart or not at all, never pulls together.
#[inline]
pub fn pair_pressure_term(p_rho2_i: f64, p_rho2_j: f64, floored: bool) -> f64 {
    let t = p_rho2_i + p_rho2_j;
    if floored {
        t.max(0.0)
    } else {
        t
    }
}

pub use sph::artificial_viscosity;

/// Read-only view of the particle arrays the pair loop needs.
pub struct PairInputs<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub vx: &'a [f64],
    pub vy: &'a [f64],
    pub rho: &'a [f64],
    pub p: &'a [f64],
    /// Volumes of dummies, indexed from the first dummy (n_fluid).
    pub dummy_volume: &'a [f64],
    /// Fluid masses.
    pub mass: &'a [f64],
    /// Every particle's m, p / rho^2 and V (see `Particles::update_pair_factors`).
    pub pair_mass: &'a [f64],
    pub p_rho2: &'a [f64],
    pub volume: &'a [f64],
    pub n_fluid: usize,
    /// Pairs with a j at or past this index never attract (option
    /// `no_wall_attraction`: n_fluid, the first dummy; usize::MAX: off).
    pub no_attraction_from: usize,
}

/// Neighbours of a chunk of fluid particles as the momentum pass found them:
/// for each particle its neighbour indices and (1/r) dW/dr. The continuity pass
/// of the next step reuses them (same positions), so it needs no neighbour
/// search and no kernel evaluation. Buffers keep their capacity between steps.
#[derive(Clone, Debug, Default)]
pub struct ChunkPairs {
    pub start: Vec<u32>,
    pub j: Vec<u32>,
    pub gf: Vec<f64>,
}

impl ChunkPairs {
    pub fn clear(&mut self) {
        self.start.clear();
        self.j.clear();
        self.gf.clear();
    }
}

/// Eq. 4 (sign corrected) with delta-SPH: density rate of fluid particle i,
///   drho_i/dt = rho_i sum_j V_j (v_i - v_j) . grad_i W_ij  [+ delta h c sum_f V_f psi_if . grad_i W_if],
/// with V_j = m_j / rho_j (a dummy's own volume). The paper's Eq. 1 and 4 print
/// the continuity equation with the opposite sign (compression would lower the
/// density); grad_i W_ij is the gradient with respect to r_i throughout.
/// delta-SPH is Molteni and Colagrossi (2009) with the hydrostatic part of the
/// density difference removed (Fourtakas et al. 2019), over fluid neighbours only.
/// `js`, `gfs`: the neighbours and (1/r) dW/dr of the last momentum pass, at
/// the current positions.
#[inline]
pub fn continuity_rate(i: usize, js: &[u32], gfs: &[f64], inp: &PairInputs, prm: &PairParams) -> f64 {
    let h = prm.kernel.h;
    let (xi, yi, vxi, vyi, rhoi) = (inp.x[i], inp.y[i], inp.vx[i], inp.vy[i], inp.rho[i]);
    let (mut div, mut diff) = (0.0, 0.0);
    let dcoef = prm.rho0 / (prm.c * prm.c);
    for (&j, &gf) in js.iter().zip(gfs) {
        let j = j as usize;
        let dx = xi - inp.x[j];
        let dy = yi - inp.y[j];
        let rhoj = inp.rho[j];
        let vol_j = inp.volume[j];
        div += vol_j * gf * ((vxi - inp.vx[j]) * dx + (vyi - inp.vy[j]) * dy);
        if prm.delta > 0.0 && j < inp.n_fluid {
            // psi_ij . grad_i W = 2 (rho_j - rho_i - hydrostatic part) (r_j - r_i) . grad_i W / r^2
            let r2 = dx * dx + dy * dy;
            let hydro = dcoef * (prm.g[0] * (-dx) + prm.g[1] * (-dy));
            diff += vol_j * 2.0 * (rhoj - rhoi - hydro) * (-gf * r2) / (r2 + 0.01 * h * h);
        }
    }
    rhoi * div + prm.delta * h * prm.c * diff
}

/// Eq. 5 with Eq. 6-7: acceleration of fluid particle i,
///   dv_i/dt = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad_i W_ij + g,
/// where a dummy j has m_j = rho_j V_j (its Eq. 9 density and its own volume).
#[inline]
pub fn momentum_rate(i: usize, grid: &CellGrid, inp: &PairInputs, prm: &PairParams, cache: &mut ChunkPairs) -> (f64, f64) {
    let h = prm.kernel.h;
    let r2max = prm.kernel.support() * prm.kernel.support();
    let (xi, yi, vxi, vyi, rhoi, pi_r2) = (inp.x[i], inp.y[i], inp.vx[i], inp.vy[i], inp.rho[i], inp.p_rho2[i]);
    let (mut ax, mut ay) = (0.0, 0.0);
    grid.for_each_neighbour(xi, yi, r2max, inp.x, inp.y, |j, dx, dy, r2| {
        if j == i {
            return;
        }
        let gf = prm.kernel.grad_factor_r2(r2);
        cache.j.push(j as u32);
        cache.gf.push(gf);
        // grad_i W_ij = gf (r_i - r_j) = gf (dx, dy)
        let (gx, gy) = (gf * dx, gf * dy);
        let rhoj = inp.rho[j];
        let vr = (vxi - inp.vx[j]) * dx + (vyi - inp.vy[j]) * dy;
        let pij = artificial_viscosity(vr, r2, h, prm.alpha, prm.c, 0.5 * (rhoi + rhoj));
        let s = inp.pair_mass[j] * (pair_pressure_term(pi_r2, inp.p_rho2[j], j >= inp.no_attraction_from) + pij);
        ax -= s * gx;
        ay -= s * gy;
    });
    (ax + prm.g[0], ay + prm.g[1])
}
