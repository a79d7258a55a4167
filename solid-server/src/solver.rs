//! The solid solver: configure from a [`SolidConfig`], advance, snapshot.
//!
//! Reference kernel gradients and the neighbour list are built once (total
//! Lagrangian: they never change). One substep is velocity Verlet
//! (kick-drift-kick, second order, symplectic for the elastic forces):
//!   v += dt/2 a(n);  x += dt v;  a(n+1) = accelerations();  v += dt/2 a(n+1),
//! with `accelerations` the pipeline: deformation gradient (Eq. 14/19) ->
//! stress (Eq. 13, 15-18) -> momentum (Eq. 20-21) + loads + gravity.

use crate::forces::{deformation_gradient, internal_acceleration, Bonds, MomentumInputs, MomentumParams, RefPair, V2};
use crate::interface::{interface_segment, Chain};
use crate::stress::{neo_hookean, paper_hooke_almansi, st_venant_kirchhoff, von_mises, Hooke2D, StressState, M2};
use cosim_proto::{BlowUp, FluidLoads, Kernel as ProtoKernel, Probe, ProbeKind, SolidConfig, SolidKinematics, SolidSnapshot, StepStats, StressModel};
use rayon::prelude::*;
use sph::reduce::{first_index, fixed_order_sum, max_of};
use sph::{fill_rect, CellGrid, Kernel, KernelKind, Rect};
use std::time::Instant;

#[derive(Debug, thiserror::Error)]
pub enum SolidError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("invalid request: {0}")]
    Request(String),
}

/// Eq. 25-26: transverse velocity of the first bending mode of a clamped-free
/// plate, v_y(s) = v_tip f(s) / f(L), s the distance from the clamp.
pub fn plate_mode_velocity(s: f64, length: f64, kl: f64, v_tip: f64) -> f64 {
    let k = kl / length;
    let f = |s: f64| (kl.cos() + kl.cosh()) * ((k * s).cosh() - (k * s).cos()) + (kl.sin() - kl.sinh()) * ((k * s).sinh() - (k * s).sin());
    v_tip * f(s) / f(length)
}

/// Per-body material data.
#[derive(Clone, Copy, Debug)]
struct Body {
    rho0: f64,
    youngs: f64,
    nu: f64,
    plane_strain: bool,
    hooke: Hooke2D,
    c: f64,
}

pub struct SolidSolver {
    pub cfg: SolidConfig,
    bodies: Vec<Body>,
    pub body_of: Vec<u16>,
    pub x0: Vec<V2>,
    pub x: Vec<V2>,
    pub v: Vec<V2>,
    pub a: Vec<V2>,
    u: Vec<V2>,
    pub vol0: Vec<f64>,
    pub clamped: Vec<bool>,
    /// Reference neighbour list with its gradient weights.
    bonds: Bonds,
    f: Vec<M2>,
    /// Packed copies of P and J F^-T from `state` for the momentum loop,
    /// which reads them for every neighbour (a StressState is 104 bytes).
    pk1: Vec<M2>,
    jfit: Vec<M2>,
    state: Vec<StressState>,
    /// External acceleration from loads (cases) and from the fluid.
    load_particles: Vec<(usize, V2, f64)>,
    fluid_acc: Vec<V2>,
    /// Coupling set: solid particle indices, and which of them are interface.
    pub coupling: Vec<usize>,
    chains: Vec<Chain>,
    /// (chain, node) of each interface entry, and its coupling index.
    iface: Vec<(usize, usize, u32)>,
    kernel: Kernel,
    h: f64,
    g: V2,
    pub t: f64,
    pub step: u64,
    domain: Rect,
    blow_up: Option<BlowUp>,
    /// Step bound from the discrete stiffness (second-order gradient or
    /// mirror clamp only).
    dt_eigen: Option<f64>,
    /// Mirror clamp (option): (ghost, image) pairs, the ghost a clamped
    /// particle that takes minus its image's displacement; and a buffer for
    /// the ghosts' elastic accelerations.
    ghosts: Vec<(usize, usize)>,
    ghost_acc: Vec<V2>,
}

/// Fraction of the Verlet stability limit 2 / omega_max used with the
/// second-order gradient (room for stiffening under large strain and for the
/// artificial viscosity).
const EIGEN_SAFETY: f64 = 0.8;

fn rect(r: &Option<cosim_proto::Rect>) -> Option<Rect> {
    r.as_ref().map(|r| Rect::new(r.x0, r.y0, r.x1, r.y1))
}

impl SolidSolver {
    pub fn new(cfg: SolidConfig) -> Result<Self, SolidError> {
        let bad = |s: String| Err(SolidError::Config(s));
        if cfg.contract_version / 100 != cosim_proto::CONTRACT_VERSION / 100 {
            return bad(format!("contract version {} not spoken (this solver speaks {})", cfg.contract_version, cosim_proto::CONTRACT_VERSION));
        }
        for (name, v) in [("dp", cfg.dp), ("h_factor", cfg.h_factor), ("cfl", cfg.cfl)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be positive and finite, got {v}"));
            }
        }
        for (name, v) in [("alpha", cfg.alpha), ("hourglass", cfg.hourglass), ("damping", cfg.damping), ("coupling_reach", cfg.coupling_reach)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} must be >= 0, got {v}"));
            }
        }
        if cfg.bodies.is_empty() {
            return bad("no solid bodies".into());
        }
        if StressModel::try_from(cfg.stress_model).is_err() {
            return bad(format!("unknown stress_model {}", cfg.stress_model));
        }
        let domain = rect(&cfg.domain).ok_or_else(|| SolidError::Config("domain missing".into()))?;
        let filled: Vec<Rect> = cfg.bodies.iter().filter_map(|b| rect(&b.rect)).collect();
        sph::check_lattice_size(&domain, &filled, cfg.dp).map_err(SolidError::Config)?;
        let dp = cfg.dp;
        let h = cfg.h_factor * dp;
        let kind = match ProtoKernel::try_from(cfg.kernel) {
            Ok(ProtoKernel::Gaussian) => KernelKind::Gaussian,
            Ok(ProtoKernel::WendlandC2) => KernelKind::WendlandC2,
            Err(_) => return bad(format!("unknown kernel {}", cfg.kernel)),
        };
        let kernel = Kernel::new(kind, h);
        let mut bodies = Vec::new();
        let (mut x0, mut body_of, mut vol0) = (Vec::new(), Vec::new(), Vec::new());
        let mut chains = Vec::new();
        for (b, sb) in cfg.bodies.iter().enumerate() {
            let m = sb.material.unwrap_or_default();
            if !(m.youngs_modulus > 0.0 && m.youngs_modulus.is_finite()) {
                return bad(format!("bodies[{b}].youngs_modulus must be > 0, got {}", m.youngs_modulus));
            }
            if !(m.rho0 > 0.0 && m.rho0.is_finite()) {
                return bad(format!("bodies[{b}].rho0 must be > 0, got {}", m.rho0));
            }
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                return bad(format!("bodies[{b}].poisson_ratio must lie in (-1, 0.5), got {}", m.poisson_ratio));
            }
            let r = rect(&sb.rect).ok_or_else(|| SolidError::Config(format!("bodies[{b}].rect missing")))?;
            if !(domain.contains(r.x0, r.y0) && domain.contains(r.x1, r.y1)) {
                return bad(format!("bodies[{b}] {r:?} lies outside the domain {domain:?}"));
            }
            let hooke = Hooke2D::new(m.youngs_modulus, m.poisson_ratio, sb.plane_strain);
            bodies.push(Body { rho0: m.rho0, youngs: m.youngs_modulus, nu: m.poisson_ratio, plane_strain: sb.plane_strain, hooke, c: (m.youngs_modulus / m.rho0).sqrt() });
            let first = x0.len();
            let pts = fill_rect(&r, dp);
            if pts.is_empty() {
                return bad(format!("bodies[{b}] holds no particle at dp = {dp}"));
            }
            let nx = sph::lattice::cells_across(r.width(), dp);
            let ny = sph::lattice::cells_across(r.height(), dp);
            if cfg.second_order_gradient && nx.min(ny) < 3 {
                return bad(format!("bodies[{b}] is {} particle rows thick at dp = {dp}: the second-order gradient needs at least 3 (use a smaller dp, or kernel_correction instead)", nx.min(ny)));
            }
            for p in pts {
                x0.push(V2::new(p[0], p[1]));
                body_of.push(b as u16);
                vol0.push(dp * dp);
            }
            // Outer layer, counter-clockwise: bottom, right, top, left.
            let id = |i: usize, j: usize| first + j * nx + i;
            let mut ring = Vec::new();
            for i in 0..nx {
                ring.push(id(i, 0));
            }
            for j in 1..ny {
                ring.push(id(nx - 1, j));
            }
            if ny > 1 {
                for i in (0..nx.saturating_sub(1)).rev() {
                    ring.push(id(i, ny - 1));
                }
            }
            if nx > 1 {
                for j in (1..ny.saturating_sub(1)).rev() {
                    ring.push(id(0, j));
                }
            }
            let corners = [id(0, 0), id(nx - 1, 0), id(nx - 1, ny - 1), id(0, ny - 1)];
            chains.push((ring, corners));
        }
        let n = x0.len();
        let mut clamped = vec![false; n];
        for (c, cl) in cfg.clamps.iter().enumerate() {
            let r = rect(&cl.region).ok_or_else(|| SolidError::Config(format!("clamps[{c}].region missing")))?;
            let mut any = false;
            for i in 0..n {
                if r.contains(x0[i].x, x0[i].y) {
                    clamped[i] = true;
                    any = true;
                }
            }
            if !any {
                return bad(format!("clamps[{c}] {r:?} holds no solid particle"));
            }
        }
        // Split rings at clamped particles into open chains.
        let mut out_chains = Vec::new();
        for (ring, corners) in chains {
            let free: Vec<bool> = ring.iter().map(|&i| !clamped[i]).collect();
            let mk = |nodes: Vec<usize>, closed| Chain { corner: nodes.iter().map(|i| corners.contains(i)).collect(), nodes, closed };
            if free.iter().all(|&f| f) {
                out_chains.push(mk(ring, true));
                continue;
            }
            // Start just after a clamped node so that chains do not wrap.
            let m = ring.len();
            let s0 = (0..m).find(|&k| !free[k]).unwrap();
            let mut cur = Vec::new();
            for d in 1..=m {
                let k = (s0 + d) % m;
                if free[k] {
                    cur.push(ring[k]);
                } else if !cur.is_empty() {
                    out_chains.push(mk(std::mem::take(&mut cur), false));
                }
            }
            if !cur.is_empty() {
                out_chains.push(mk(cur, false));
            }
        }

        // Reference neighbour list, kernel gradients and the correction.
        let s = kernel.support();
        let (lo, hi) = x0.iter().fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), p| ([lo[0].min(p.x), lo[1].min(p.y)], [hi[0].max(p.x), hi[1].max(p.y)]));
        let mut grid = CellGrid::new(lo, hi, s);
        let xs: Vec<f64> = x0.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = x0.iter().map(|p| p.y).collect();
        grid.rebuild(&xs, &ys);
        let mut start = vec![0usize; n + 1];
        let mut pairs = Vec::new();
        for i in 0..n {
            let mut list = Vec::new();
            grid.for_each_neighbour(xs[i], ys[i], s * s, &xs, &ys, |j, dx, dy, r2| {
                if j != i && body_of[j] == body_of[i] {
                    let (w, gf) = kernel.w_and_grad_factor_r2(r2);
                    let grad = V2::new(gf * dx, gf * dy);
                    list.push(RefPair { j: j as u32, grad, gi: grad, gj: grad, w, dx0: V2::new(-dx, -dy), vol_j: vol0[j] });
                }
            });
            list.sort_by_key(|q| q.j);
            pairs.extend(list);
            start[i + 1] = pairs.len();
        }
        // Gradient weights g_ij of Eq. 14/19 (see RefPair): the paper's
        // grad W, the Bonet-Lok corrected B_i grad W, or the second-order ones.
        if cfg.second_order_gradient {
            for i in 0..n {
                let list = &mut pairs[start[i]..start[i + 1]];
                let g = crate::forces::quadratic_gradient_weights(list, h).ok_or_else(|| SolidError::Config(format!("second-order gradient singular at particle {i} (too few neighbours)")))?;
                for (q, g) in list.iter_mut().zip(g) {
                    q.gi = g;
                }
            }
        } else if cfg.kernel_correction {
            for i in 0..n {
                let list = &mut pairs[start[i]..start[i + 1]];
                let mut m = M2::zeros();
                for q in list.iter() {
                    m += q.dx0 * q.grad.transpose() * q.vol_j;
                }
                let b = m.try_inverse().map(|mi| mi.transpose()).ok_or_else(|| SolidError::Config(format!("kernel correction singular at particle {i}")))?;
                for q in list.iter_mut() {
                    q.gi = b * q.grad;
                }
            }
        }
        // gj = -g_ji: look up the reverse pair (lists are sorted by j).
        if cfg.second_order_gradient || cfg.kernel_correction {
            let gij: Vec<V2> = pairs.iter().map(|q| q.gi).collect();
            for i in 0..n {
                for k in start[i]..start[i + 1] {
                    let j = pairs[k].j as usize;
                    let r = &pairs[start[j]..start[j + 1]];
                    let kk = r.binary_search_by_key(&(i as u32), |q| q.j).map_err(|_| SolidError::Config(format!("neighbour list not symmetric at particles {i}, {j}")))?;
                    pairs[k].gj = -gij[start[j] + kk];
                }
            }
        }
        let ghosts = if cfg.mirror_clamp {
            let regions: Vec<Rect> = cfg.clamps.iter().filter_map(|c| rect(&c.region)).collect();
            mirror_ghosts(&regions, &x0, &body_of, &clamped, &grid, &xs, &ys, s, dp)?
        } else {
            Vec::new()
        };
        let mut v = vec![V2::zeros(); n];
        if let Some(pm) = &cfg.initial_velocity {
            if !(pm.length > 0.0 && pm.kl > 0.0 && pm.v_tip.is_finite()) {
                return bad("initial_velocity needs length > 0, kl > 0 and a finite v_tip".into());
            }
            for i in 0..n {
                let sd = x0[i].x - pm.x_clamp;
                if sd > 0.0 && !clamped[i] {
                    v[i].y = plate_mode_velocity(sd, pm.length, pm.kl, pm.v_tip);
                }
            }
        }
        // Loads.
        let mut load_particles = Vec::new();
        for (l, ld) in cfg.loads.iter().enumerate() {
            let r = rect(&ld.region).ok_or_else(|| SolidError::Config(format!("loads[{l}].region missing")))?;
            let ids: Vec<usize> = (0..n).filter(|&i| r.contains(x0[i].x, x0[i].y) && !clamped[i]).collect();
            if ids.is_empty() {
                return bad(format!("loads[{l}] {r:?} holds no free solid particle"));
            }
            if !(ld.fx.is_finite() && ld.fy.is_finite() && ld.ramp_time >= 0.0) {
                return bad(format!("loads[{l}] needs finite fx, fy and ramp_time >= 0"));
            }
            for &i in &ids {
                let b = &cfg.bodies[body_of[i] as usize];
                let thick = if b.plane_strain || b.thickness <= 0.0 { 1.0 } else { b.thickness };
                let m = bodies[body_of[i] as usize].rho0 * vol0[i];
                load_particles.push((i, V2::new(ld.fx, ld.fy) / (thick * ids.len() as f64 * m), ld.ramp_time));
            }
        }
        // Coupling set: particles within the fluid kernel's reach of their body's surface.
        let mut coupling = Vec::new();
        if cfg.coupling_reach > 0.0 {
            for i in 0..n {
                let r = rect(&cfg.bodies[body_of[i] as usize].rect).unwrap();
                let d = (x0[i].x - r.x0).min(r.x1 - x0[i].x).min(x0[i].y - r.y0).min(r.y1 - x0[i].y);
                if d < cfg.coupling_reach {
                    coupling.push(i);
                }
            }
        }
        let mut cidx = vec![u32::MAX; n];
        for (k, &i) in coupling.iter().enumerate() {
            cidx[i] = k as u32;
        }
        let mut iface = Vec::new();
        if !coupling.is_empty() {
            for (c, ch) in out_chains.iter().enumerate() {
                for (k, &i) in ch.nodes.iter().enumerate() {
                    // Eq. 23 leaves the corners out (option: their faces' share).
                    if (cfg.interface_corners || !ch.corner[k]) && cidx[i] != u32::MAX {
                        iface.push((c, k, cidx[i]));
                    }
                }
            }
        }
        let gvec = V2::new(cfg.gravity_x, cfg.gravity_y);
        let mut solver = SolidSolver {
            bodies,
            body_of,
            x: x0.clone(),
            u: vec![V2::zeros(); n],
            a: vec![V2::zeros(); n],
            v,
            x0,
            vol0,
            clamped,
            bonds: Bonds::new(start, &pairs, cfg.hourglass > 0.0),
            f: vec![M2::identity(); n],
            pk1: vec![M2::zeros(); n],
            jfit: vec![M2::identity(); n],
            state: vec![StressState::default(); n],
            load_particles,
            fluid_acc: vec![V2::zeros(); n],
            coupling,
            chains: out_chains,
            iface,
            kernel,
            h,
            g: gvec,
            t: 0.0,
            step: 0,
            domain,
            blow_up: None,
            dt_eigen: None,
            ghost_acc: vec![V2::zeros(); ghosts.len()],
            ghosts,
            cfg,
        };
        if let Some(i) = solver.accelerations() {
            return bad(format!("deformation gradient singular at particle {i} in the reference state"));
        }
        if solver.cfg.second_order_gradient || solver.cfg.mirror_clamp {
            let w2 = solver.largest_stiffness_eigenvalue(200);
            // No free particle (or no stiffness): the cfl bound stands alone.
            solver.dt_eigen = (w2.is_finite() && w2 > 0.0).then(|| EIGEN_SAFETY * 2.0 / w2.sqrt());
        }
        Ok(solver)
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }
    /// Largest c_s = sqrt(E / rho0) of the bodies.
    pub fn sound_speed(&self) -> f64 {
        self.bodies.iter().map(|b| b.c).fold(0.0, f64::max)
    }

    /// Eq. 24, solid term: cfl h / c_s (paper: 0.8 h / c_s). With the
    /// second-order gradient the weights at the free end's corners are larger
    /// than grad W and 0.8 h / c_s is not stable (measured: the linear
    /// cantilever diverges above cfl 0.5), so the step is also bounded by
    /// 0.8 x 2 / omega_max of the discrete stiffness (power iteration at set-up).
    pub fn stable_dt(&self) -> f64 {
        let dt = self.cfg.cfl * self.h / self.sound_speed();
        self.dt_eigen.map_or(dt, |d| d.min(dt))
    }

    /// omega_max^2: the largest eigenvalue of the stiffness about the
    /// reference state (acceleration per displacement, 1/s^2), by power
    /// iteration on finite differences of the internal acceleration with the
    /// velocities zero (no viscosity, no damping). Deterministic start vector.
    fn largest_stiffness_eigenvalue(&mut self, iterations: usize) -> f64 {
        let n = self.len();
        let (x_save, v_save) = (self.x.clone(), std::mem::replace(&mut self.v, vec![V2::zeros(); n]));
        self.accelerations();
        let a0 = self.a.clone();
        let eps = 1e-6 * self.cfg.dp;
        // A start vector with every wavelength in it: a fixed pseudo-random field.
        let mut d: Vec<V2> = (0..n)
            .map(|i| {
                let h = (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11;
                let s = (h as f64 / (1u64 << 53) as f64) * std::f64::consts::TAU;
                if self.clamped[i] {
                    V2::zeros()
                } else {
                    V2::new(s.cos(), s.sin())
                }
            })
            .collect();
        let mut lambda = 0.0;
        for _ in 0..iterations {
            let norm = fixed_order_sum(n, |i| d[i].norm_squared()).sqrt();
            if !(norm > 0.0) {
                break;
            }
            for i in 0..n {
                d[i] /= norm;
                self.x[i] = x_save[i] + d[i] * eps;
            }
            self.accelerations();
            let kd: Vec<V2> = (0..n).map(|i| -(self.a[i] - a0[i]) / eps).collect();
            lambda = fixed_order_sum(n, |i| d[i].dot(&kd[i]));
            d = kd;
        }
        self.x = x_save;
        self.v = v_save;
        self.accelerations();
        lambda.abs()
    }

    /// Recomputes deformation gradients, stresses and accelerations from the
    /// current positions (after positions were set by hand, as tests do).
    pub fn update_stress(&mut self) -> Option<usize> {
        self.accelerations()
    }

    /// Deformation gradient F of particle i at the last update.
    pub fn deformation_gradient(&self, i: usize) -> M2 {
        self.f[i]
    }

    /// Cauchy stress of particle i at the last update.
    pub fn cauchy_stress(&self, i: usize) -> M2 {
        self.state[i].sigma
    }

    /// The stress pipeline and the momentum equation at the current state.
    /// Returns the first particle whose F is singular, if any.
    fn accelerations(&mut self) -> Option<usize> {
        let n = self.len();
        let model = StressModel::try_from(self.cfg.stress_model).unwrap_or(StressModel::PaperHookeAlmansi);
        {
            let (x, x0, u) = (&self.x, &self.x0, &mut self.u);
            u.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, u)| *u = x[i] - x0[i]);
            // Mirror clamp: the ghost's displacement is minus its image's, so
            // the displacement field is odd about the clamp face and vanishes on it.
            for &(g, m) in &self.ghosts {
                u[g] = -u[m];
            }
        }
        let (bonds, u, bodies, body_of) = (&self.bonds, &self.u, &self.bodies, &self.body_of);
        let ghost_wall = |i: usize| self.cfg.mirror_clamp && self.clamped[i];
        self.f.par_iter_mut().zip(self.state.par_iter_mut()).enumerate().with_min_len(256).for_each(|(i, (f, st))| {
            *f = deformation_gradient(i, bonds.row(i), u);
            if ghost_wall(i) {
                // Mirror clamp: the wall stores no strain energy (P = 0); the
                // ghost's F (which may invert: it mirrors the root's rotation)
                // serves only the viscous pull-back J F^-T, identity if singular.
                let jfit = f.try_inverse().map_or(M2::identity(), |fi| fi.transpose() * f.determinant());
                *st = StressState { p: M2::zeros(), sigma: M2::zeros(), energy: 0.0, j_f_inv_t: jfit };
                return;
            }
            let b = &bodies[body_of[i] as usize];
            let s = match model {
                StressModel::PaperHookeAlmansi => paper_hooke_almansi(f, &b.hooke),
                StressModel::StVenantKirchhoff => st_venant_kirchhoff(f, &b.hooke),
                StressModel::NeoHookean => neo_hookean(f, &b.hooke),
            };
            *st = s.unwrap_or(StressState { p: M2::from_element(f64::NAN), sigma: M2::from_element(f64::NAN), energy: f64::NAN, j_f_inv_t: M2::from_element(f64::NAN) });
        });
        let singular = first_index(n, |i| !self.state[i].p[(0, 0)].is_finite());
        {
            let state = &self.state;
            self.pk1.par_iter_mut().zip(self.jfit.par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, (pk1, jf))| {
                *pk1 = state[i].p;
                *jf = state[i].j_f_inv_t;
            });
        }
        let inp = MomentumInputs { x: &self.x, v: &self.v, u: &self.u, pk1: &self.pk1, jfit: &self.jfit, f: &self.f };
        let ramp = |t: f64, r: f64| if r > 0.0 { (t / r).min(1.0) } else { 1.0 };
        let (clamped, fluid, g, damping) = (&self.clamped, &self.fluid_acc, self.g, self.cfg.damping);
        let (cfg, h, v) = (&self.cfg, self.h, &self.v);
        self.a.par_iter_mut().enumerate().with_min_len(256).for_each(|(i, a)| {
            if clamped[i] {
                *a = V2::zeros();
                return;
            }
            let b = &bodies[body_of[i] as usize];
            let prm = MomentumParams { rho0: b.rho0, h, alpha: cfg.alpha, c: b.c, hourglass: cfg.hourglass, youngs: b.youngs };
            *a = internal_acceleration(i, bonds.row(i), &inp, &prm) + g + fluid[i] - v[i] * damping;
        });
        if !self.ghosts.is_empty() {
            // Chain rule of the constraint u_ghost = -u_image: the elastic
            // force the energy puts on a ghost acts, with its sign flipped, on
            // its image (a_image -= m_ghost / m_image a_ghost). Elastic part
            // only: viscosity and hourglass see the ghost as the fixed wall.
            let (ghosts, vol0) = (&self.ghosts, &self.vol0);
            self.ghost_acc.par_iter_mut().enumerate().with_min_len(256).for_each(|(k, ag)| {
                let g = ghosts[k].0;
                let b = &bodies[body_of[g] as usize];
                let prm = MomentumParams { rho0: b.rho0, h, alpha: 0.0, c: b.c, hourglass: 0.0, youngs: b.youngs };
                *ag = internal_acceleration(g, bonds.row(g), &inp, &prm);
            });
            for (k, &(g, m)) in ghosts.iter().enumerate() {
                let ratio = bodies[body_of[g] as usize].rho0 * vol0[g] / (bodies[body_of[m] as usize].rho0 * vol0[m]);
                self.a[m] -= self.ghost_acc[k] * ratio;
            }
        }
        for &(i, acc, ramp_time) in &self.load_particles {
            if !self.clamped[i] {
                self.a[i] += acc * ramp(self.t, ramp_time);
            }
        }
        singular
    }

    fn substep(&mut self, dt: f64) -> Option<usize> {
        let half = 0.5 * dt;
        let (clamped, a) = (&self.clamped, &self.a);
        self.v.par_iter_mut().zip(self.x.par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, (v, x))| {
            if !clamped[i] {
                *v += a[i] * half;
                *x += *v * dt;
            }
        });
        self.t += dt;
        self.step += 1;
        let bad = self.accelerations();
        let (clamped, a) = (&self.clamped, &self.a);
        self.v.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, v)| {
            if !clamped[i] {
                *v += a[i] * half;
            }
        });
        bad
    }

    /// Sets the fluid loads (force per coupling particle, N/m), held fixed
    /// until the next call.
    pub fn set_loads(&mut self, loads: &FluidLoads) -> Result<(), SolidError> {
        loads.validate(self.coupling.len()).map_err(SolidError::Request)?;
        for (k, &i) in self.coupling.iter().enumerate() {
            let m = self.bodies[self.body_of[i] as usize].rho0 * self.vol0[i];
            self.fluid_acc[i] = if self.clamped[i] { V2::zeros() } else { V2::new(loads.force_x[k], loads.force_y[k]) / m };
        }
        Ok(())
    }

    fn check_blow_up(&self, singular: Option<usize>) -> Option<BlowUp> {
        let c = self.sound_speed();
        let d = &self.domain;
        let bad = |i: usize| {
            let (x, v) = (self.x[i], self.v[i]);
            !(x.x.is_finite() && x.y.is_finite() && v.norm_squared().is_finite()) || !d.contains(x.x, x.y) || v.norm() > c
        };
        if let Some(i) = singular {
            return Some(BlowUp { step: self.step, time: self.t, particle: i as u64, reason: format!("solid particle {i}: deformation gradient singular or stress not finite") });
        }
        let i = first_index(self.len(), bad)?;
        let (x, v) = (self.x[i], self.v[i]);
        let why = if !(x.x.is_finite() && x.y.is_finite() && v.norm().is_finite()) {
            "NaN or infinite state".to_string()
        } else if !d.contains(x.x, x.y) {
            format!("left the domain at ({:.6}, {:.6})", x.x, x.y)
        } else {
            format!("speed {:.4} m/s above the sound speed {c:.4} m/s", v.norm())
        };
        Some(BlowUp { step: self.step, time: self.t, particle: i as u64, reason: format!("solid particle {i}: {why}") })
    }

    /// Advances from t to t + dt in equal substeps no larger than the stable
    /// step, with the fluid loads held fixed.
    pub fn advance(&mut self, t: f64, dt: f64, loads: Option<&FluidLoads>) -> Result<(SolidKinematics, f64, StepStats), SolidError> {
        if !(t.is_finite() && dt.is_finite() && dt > 0.0) {
            return Err(SolidError::Request(format!("t = {t} and dt = {dt} must be finite with dt > 0")));
        }
        if (t - self.t).abs() > 1e-9 * (1.0 + t.abs()) {
            return Err(SolidError::Request(format!("t = {t} does not match the solver's time {}", self.t)));
        }
        if let Some(b) = &self.blow_up {
            return Err(SolidError::Request(format!("solver stopped after a blow-up: {}", b.reason)));
        }
        if let Some(l) = loads {
            if !(l.pressure.is_empty() && l.force_x.is_empty() && self.coupling.is_empty()) {
                self.set_loads(l)?;
            }
        }
        let start = Instant::now();
        let sub = (dt / self.stable_dt() * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let h = dt / sub as f64;
        let t0 = self.t;
        let mut taken = 0;
        for k in 0..sub {
            let bad = self.substep(h);
            taken += 1;
            if let Some(b) = self.check_blow_up(bad) {
                self.blow_up = Some(b);
                break;
            }
            // Keep time exact: t0 + k h accumulates no drift.
            self.t = t0 + (k + 1) as f64 * h;
        }
        if self.blow_up.is_none() {
            self.t = t0 + dt;
        }
        let mut stats = self.stats();
        stats.substeps = taken;
        stats.compute_seconds = start.elapsed().as_secs_f64();
        stats.blow_up = self.blow_up.clone();
        Ok((self.kinematics(), self.stable_dt(), stats))
    }

    fn mass(&self, i: usize) -> f64 {
        self.bodies[self.body_of[i] as usize].rho0 * self.vol0[i]
    }

    pub fn stats(&self) -> StepStats {
        let n = self.len();
        StepStats {
            v_max: max_of(n, |i| self.v[i].norm()),
            kinetic_energy: fixed_order_sum(n, |i| 0.5 * self.mass(i) * self.v[i].norm_squared()),
            strain_energy: fixed_order_sum(n, |i| self.vol0[i] * self.state[i].energy),
            momentum_x: fixed_order_sum(n, |i| self.mass(i) * self.v[i].x),
            momentum_y: fixed_order_sum(n, |i| self.mass(i) * self.v[i].y),
            mass: fixed_order_sum(n, |i| self.mass(i)),
            ..Default::default()
        }
    }

    /// The coupling particles' state (solid -> fluid).
    pub fn kinematics(&self) -> SolidKinematics {
        let (n, m) = (self.coupling.len(), self.iface.len());
        let v = |len: usize| Vec::with_capacity(len);
        // Each array allocated once, at its length (pushes would regrow them).
        let mut k = SolidKinematics {
            x: v(n),
            y: v(n),
            vx: v(n),
            vy: v(n),
            ax: v(n),
            ay: v(n),
            volume: v(n),
            interface_index: Vec::with_capacity(m),
            normal_x: v(m),
            normal_y: v(m),
            segment_length: v(m),
            ..Default::default()
        };
        for &i in &self.coupling {
            k.x.push(self.x[i].x);
            k.y.push(self.x[i].y);
            k.vx.push(self.v[i].x);
            k.vy.push(self.v[i].y);
            k.ax.push(self.a[i].x);
            k.ay.push(self.a[i].y);
            k.volume.push(self.vol0[i] * self.f[i].determinant());
        }
        for &(c, node, ci) in &self.iface {
            let (ds, n) = interface_segment(&self.chains[c], node, &self.x);
            if self.chains[c].corner[node] {
                k.corner_index.push(ci);
            }
            k.interface_index.push(ci);
            k.normal_x.push(n.x);
            k.normal_y.push(n.y);
            k.segment_length.push(ds);
        }
        k
    }

    pub fn clamped_count(&self) -> usize {
        self.clamped.iter().filter(|&&c| c).count()
    }

    fn nearest(&self, x: f64, y: f64) -> usize {
        let p = V2::new(x, y);
        (0..self.len()).min_by(|&a, &b| (self.x0[a] - p).norm_squared().total_cmp(&(self.x0[b] - p).norm_squared())).unwrap_or(0)
    }

    /// Total fluid load on body `b` (N/m), summed in particle order.
    pub fn fluid_force_on_body(&self, b: u16) -> V2 {
        let on = |i: usize| self.body_of[i] == b;
        let fx = fixed_order_sum(self.len(), |i| if on(i) { self.mass(i) * self.fluid_acc[i].x } else { 0.0 });
        let fy = fixed_order_sum(self.len(), |i| if on(i) { self.mass(i) * self.fluid_acc[i].y } else { 0.0 });
        V2::new(fx, fy)
    }

    /// Moment of the fluid load on body `b` about `o` (N m/m, counter-clockwise
    /// positive), at the particles' current positions.
    pub fn fluid_moment_on_body(&self, b: u16, o: V2) -> f64 {
        fixed_order_sum(self.len(), |i| {
            if self.body_of[i] != b {
                return 0.0;
            }
            let (r, f) = (self.x[i] - o, self.mass(i) * self.fluid_acc[i]);
            r.x * f.y - r.y * f.x
        })
    }

    pub fn probe(&self, pr: &Probe) -> f64 {
        let i = self.nearest(pr.x, pr.y);
        let b = &self.bodies[self.body_of[i] as usize];
        match ProbeKind::try_from(pr.kind) {
            Ok(ProbeKind::ProbeDisplacementX) => self.x[i].x - self.x0[i].x,
            Ok(ProbeKind::ProbeDisplacementY) => self.x[i].y - self.x0[i].y,
            Ok(ProbeKind::ProbeStressYy) => self.state[i].sigma[(1, 1)],
            Ok(ProbeKind::ProbeVonMises) => von_mises(&self.state[i].sigma, b.plane_strain, b.nu),
            Ok(ProbeKind::ProbeFluidForceX) => self.fluid_force_on_body(self.body_of[i]).x,
            Ok(ProbeKind::ProbeFluidForceY) => self.fluid_force_on_body(self.body_of[i]).y,
            Ok(ProbeKind::ProbeFluidMoment) => self.fluid_moment_on_body(self.body_of[i], V2::new(pr.x, pr.y)),
            _ => f64::NAN,
        }
    }

    pub fn probe_values(&self) -> Vec<f64> {
        self.cfg.probes.iter().map(|p| self.probe(p)).collect()
    }

    pub fn snapshot(&self, particles: bool) -> SolidSnapshot {
        let mut s = SolidSnapshot { t: self.t, probe_values: self.probe_values(), ..Default::default() };
        if particles {
            for i in 0..self.len() {
                let b = &self.bodies[self.body_of[i] as usize];
                s.x.push(self.x[i].x);
                s.y.push(self.x[i].y);
                s.ux.push(self.x[i].x - self.x0[i].x);
                s.uy.push(self.x[i].y - self.x0[i].y);
                s.vx.push(self.v[i].x);
                s.vy.push(self.v[i].y);
                s.sigma_yy.push(self.state[i].sigma[(1, 1)]);
                s.von_mises.push(von_mises(&self.state[i].sigma, b.plane_strain, b.nu));
                s.clamped.push(self.clamped[i] as u32);
            }
        }
        s
    }
}

/// (ghost, image) pairs of the mirror clamp. A clamp's faces are the edges of
/// its region with free particles of the same body just beyond them; each
/// clamped particle within the kernel support of a face is paired with the
/// free particle at its mirror image across the nearest face. The image must
/// be a particle: the face has to lie midway between two particle rows.
#[allow(clippy::too_many_arguments)]
fn mirror_ghosts(clamps: &[Rect], x0: &[V2], body_of: &[u16], clamped: &[bool], grid: &CellGrid, xs: &[f64], ys: &[f64], support: f64, dp: f64) -> Result<Vec<(usize, usize)>, SolidError> {
    let n = x0.len();
    let coord = |p: &V2, axis: usize| if axis == 0 { p.x } else { p.y };
    let mut taken = vec![false; n];
    let mut out = Vec::new();
    for (c, r) in clamps.iter().enumerate() {
        let across = |p: &V2, axis: usize| if axis == 0 { p.y >= r.y0 && p.y <= r.y1 } else { p.x >= r.x0 && p.x <= r.x1 };
        // (axis, coordinate of the edge, outward sign)
        let faces: Vec<(usize, f64, f64)> = [(0, r.x0, -1.0), (0, r.x1, 1.0), (1, r.y0, -1.0), (1, r.y1, 1.0)]
            .into_iter()
            .filter(|&(axis, e, sgn)| {
                (0..n).any(|i| {
                    let d = (coord(&x0[i], axis) - e) * sgn;
                    !clamped[i] && d > 0.0 && d < dp && across(&x0[i], axis)
                })
            })
            .collect();
        for j in 0..n {
            if !clamped[j] || taken[j] || !r.contains(x0[j].x, x0[j].y) {
                continue;
            }
            let Some(&(axis, e, _)) =
                faces.iter().filter(|&&(axis, e, sgn)| (e - coord(&x0[j], axis)) * sgn < support).min_by(|a, b| ((a.1 - coord(&x0[j], a.0)) * a.2).total_cmp(&((b.1 - coord(&x0[j], b.0)) * b.2)))
            else {
                continue;
            };
            let mut m = x0[j];
            if axis == 0 {
                m.x = 2.0 * e - m.x;
            } else {
                m.y = 2.0 * e - m.y;
            }
            let mut image = None;
            grid.for_each_neighbour(m.x, m.y, (1e-3 * dp).powi(2), xs, ys, |k, _, _, _| {
                if !clamped[k] && body_of[k] == body_of[j] {
                    image = Some(k);
                }
            });
            let Some(k) = image else {
                let name = if axis == 0 { "x" } else { "y" };
                return Err(SolidError::Config(format!(
                    "clamps[{c}]: mirror_clamp finds no free particle at ({:.6}, {:.6}), the image of clamped particle {j} across the face {name} = {e}: put the clamp face midway between two particle rows",
                    m.x, m.y
                )));
            };
            taken[j] = true;
            out.push((j, k));
        }
    }
    Ok(out)
}
