//! The solid solver: configure from a [`SolidConfig`], advance, snapshot.
//!
//! Reference kernel gradients and the neighbour list are built once (total
//! Lagrangian: they never change). One substep is velocity Verlet
//! (kick-drift-kick, second order, symplectic for the elastic forces):
//!   v += dt/2 a(n);  x += dt v;  a(n+1) = accelerations();  v += dt/2 a(n+1),
//! with `accelerations` the pipeline: deformation gradient (Eq. 14/19) ->
//! stress (Eq. 13, 15-18) -> momentum (Eq. 20-21) + loads + gravity.

use crate::forces::{deformation_gradient, internal_acceleration, Bonds, MomentumInputs, MomentumParams, Motion, RefPair, Stress, V2};
use crate::interface::{coupling_kinematics, Chain};
use crate::verlet;
use crate::stress::{neo_hookean, paper_hooke_almansi, st_venant_kirchhoff, von_mises, Hooke2D, StressState, M2};
use cosim_proto::{BlowUp, FluidLoads, Kernel as ProtoKernel, ProbeKind, SolidConfig, SolidDescription, SolidKinematics, SolidSnapshot, SolverError, StepStats, StressModel};
use rayon::prelude::*;
use sph::reduce::{first_index, fixed_order_sum, max_of};
use sph::{CellGrid, Kernel, KernelKind, Rect};

mod mirror;
mod outline;
mod retake;
mod setup;
mod state;

pub use cosim_proto::SolverError as SolidError;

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
    /// c_s = sqrt(E / rho0) of Eq. 21 and 24.
    c: f64,
    /// The dilatational (P) wave speed sqrt((lambda + 2 mu) / rho0), the
    /// fastest of the material: nearly 4 c_s at nu = 0.49 in plane strain.
    c_p: f64,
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
    /// When the Advance in progress must stop, and why the solver stopped if one did.
    advancing: cosim_proto::Advancing,
    /// Step bound from the discrete stiffness (second-order gradient or
    /// mirror clamp only).
    dt_eigen: Option<f64>,
    /// Mirror clamp (option): (ghost, image) pairs, the ghost a clamped
    /// particle that takes minus its image's displacement; and a buffer for
    /// the ghosts' elastic accelerations.
    ghosts: Vec<mirror::Ghost>,
    ghost_acc: Vec<V2>,
    /// Per probe, the weights of its material point (`Probe.interpolate`),
    /// or None: the nearest particle.
    probe_points: Vec<Option<Vec<(usize, f64)>>>,
    /// The state a tentative step started from (`Retake`), once one has.
    kept: Option<retake::Kept>,
}


fn rect(r: &Option<cosim_proto::Rect>) -> Option<Rect> {
    r.as_ref().map(|r| Rect::new(r.x0, r.y0, r.x1, r.y1))
}

impl SolidSolver {
    /// Builds the solver in the stages of `setup`: the bodies' lattices,
    /// clamps and outer chains, the reference neighbours and gradients, the
    /// initial velocity and loads, the coupling set.
    pub fn new(cfg: SolidConfig) -> Result<Self, SolidError> {
        setup::build(cfg)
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

    /// Eq. 24, solid term: cfl h / c_s (paper: 0.8 h / c_s), also bounded by
    /// cfl x 2 / omega_max of the discrete stiffness (power iteration at
    /// set-up). c_s = sqrt(E / rho) is not the fastest wave: at nu = 0.49 in
    /// plane strain the dilatational one is 4 c_s, and 0.8 h / c_s diverges;
    /// with the second-order gradient the weights at the free end's corners
    /// are larger than grad W and the linear cantilever diverges above cfl
    /// 0.5. The eigenvalue holds every such case.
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
        let clamped = self.clamped.clone();
        let lambda = verlet::largest_eigenvalue(&clamped, iterations, |d| {
            for i in 0..n {
                self.x[i] = x_save[i] + d[i] * eps;
            }
            self.accelerations();
            (0..n).map(|i| -(self.a[i] - a0[i]) / eps).collect()
        });
        self.x = x_save;
        self.v = v_save;
        self.accelerations();
        lambda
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
            for (g, image) in &self.ghosts {
                u[*g] = match image.as_slice() {
                    [(m, w)] if *w == 1.0 => -u[*m],
                    _ => -image.iter().fold(V2::zeros(), |s, &(m, w)| s + u[m] * w),
                };
            }
        }
        let (bonds, u, bodies, body_of) = (&self.bonds, &self.u, &self.bodies, &self.body_of);
        let mirror = self.cfg.tlsph_options().mirror_clamp;
        let ghost_wall = |i: usize| mirror && self.clamped[i];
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
        let inp = MomentumInputs { motion: Motion { x: &self.x, v: &self.v, u: &self.u }, stress: Stress { pk1: &self.pk1, jfit: &self.jfit, f: &self.f } };
        let ramp = |t: f64, r: f64| if r > 0.0 { (t / r).min(1.0) } else { 1.0 };
        let (clamped, fluid, g, damping) = (&self.clamped, &self.fluid_acc, self.g, self.cfg.damping);
        let (cfg, h, v) = (&self.cfg, self.h, &self.v);
        self.a.par_iter_mut().enumerate().with_min_len(256).for_each(|(i, a)| {
            if clamped[i] {
                *a = V2::zeros();
                return;
            }
            let b = &bodies[body_of[i] as usize];
            let prm = MomentumParams { rho0: b.rho0, h, alpha: cfg.tlsph_options().alpha, c: b.c, hourglass: cfg.tlsph_options().hourglass, youngs: b.youngs };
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
            // With the image a fit, u_ghost = -sum_m w_m u_m: each m takes its weight's share.
            for (k, (g, image)) in ghosts.iter().enumerate() {
                for &(m, w) in image {
                    let ratio = bodies[body_of[*g] as usize].rho0 * vol0[*g] / (bodies[body_of[m] as usize].rho0 * vol0[m]);
                    self.a[m] -= self.ghost_acc[k] * (ratio * w);
                }
            }
        }
        for &(i, acc, ramp_time) in &self.load_particles {
            if !self.clamped[i] {
                self.a[i] += acc * ramp(self.t, ramp_time);
            }
        }
        singular
    }

    /// One velocity-Verlet substep; the first particle whose F went singular.
    fn verlet_substep(&mut self, dt: f64) -> Option<usize> {
        verlet::kick_drift(&mut self.v, &mut self.x, &self.a, &self.clamped, dt);
        self.t += dt;
        self.step += 1;
        let bad = self.accelerations();
        verlet::kick(&mut self.v, &self.a, &self.clamped, dt);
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
        if let Some(i) = singular {
            return Some(BlowUp { step: self.step, time: self.t, particle: i as u64, reason: format!("solid particle {i}: deformation gradient singular or stress not finite") });
        }
        // A particle faster than the fastest wave of its material: c_s is
        // not that bound for a nearly incompressible one.
        let (c, d) = (self.bodies.iter().map(|b| b.c_p).fold(0.0, f64::max), &self.domain);
        let why = |i: usize| sph::lattice::out_of_bounds(self.x[i].x, self.x[i].y, self.v[i].x, self.v[i].y, d, c);
        let i = first_index(self.len(), |i| why(i).is_some())?;
        Some(BlowUp { step: self.step, time: self.t, particle: i as u64, reason: format!("solid particle {i}: {}", why(i).unwrap_or_default()) })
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
        // A clamped particle is wall: its F (the mirror clamp's image of
        // the root's, which inverts under a large rotation) is no volume change.
        let particle = |k: usize| {
            let i = self.coupling[k];
            (self.x[i], self.v[i], self.a[i], if self.clamped[i] { self.vol0[i] } else { self.vol0[i] * self.f[i].determinant() })
        };
        coupling_kinematics(self.coupling.len(), self.cfg.omit_acceleration, particle, &self.iface, &self.chains, &self.x)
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

    /// The smallest and largest stretch |x_j - x_i| / |X_j - X_i| of body
    /// `b`'s lattice-neighbour pairs (dp apart in the reference lattice, not
    /// both clamped), in particle order. Total Lagrangian SPH has no tensile
    /// instability in theory (its kernels never move); this measures it.
    pub fn pair_stretch(&self, b: u16) -> (f64, f64) {
        let dp = self.cfg.dp;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in (0..self.len()).filter(|&i| self.body_of[i] == b) {
            for &j in &self.bonds.j[self.bonds.start[i]..self.bonds.start[i + 1]] {
                let j = j as usize;
                if j <= i || self.body_of[j] != b || (self.clamped[i] && self.clamped[j]) {
                    continue;
                }
                let d0 = (self.x0[j] - self.x0[i]).norm();
                if (d0 - dp).abs() > 1e-6 * dp {
                    continue;
                }
                let s = (self.x[j] - self.x[i]).norm() / d0;
                lo = lo.min(s);
                hi = hi.max(s);
            }
        }
        (lo, hi)
    }

    pub fn probe(&self, k: usize) -> f64 {
        let pr = &self.cfg.probes[k];
        if let Some(w) = &self.probe_points[k] {
            // The weights are all of one body's particles.
            let b = &self.bodies[w.first().map_or(0, |&(j, _)| self.body_of[j] as usize)];
            let at = |f: &dyn Fn(usize) -> f64| w.iter().map(|&(j, wj)| wj * f(j)).sum::<f64>();
            let sigma = || M2::from_fn(|r, c| at(&|j| self.state[j].sigma[(r, c)]));
            return match ProbeKind::try_from(pr.kind) {
                Ok(ProbeKind::ProbeDisplacementX) => at(&|j| self.x[j].x - self.x0[j].x),
                Ok(ProbeKind::ProbeDisplacementY) => at(&|j| self.x[j].y - self.x0[j].y),
                Ok(ProbeKind::ProbeStressYy) => sigma()[(1, 1)],
                Ok(ProbeKind::ProbeVonMises) => von_mises(&sigma(), b.plane_strain, b.nu),
                _ => f64::NAN,
            };
        }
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
            Ok(ProbeKind::ProbePairStretchMin) => self.pair_stretch(self.body_of[i]).0,
            Ok(ProbeKind::ProbePairStretchMax) => self.pair_stretch(self.body_of[i]).1,
            _ => f64::NAN,
        }
    }

    pub fn snapshot(&self, particles: bool) -> SolidSnapshot {
        let mut s = SolidSnapshot { t: self.t, probe_values: cosim_proto::Solver::probe_values(self), ..Default::default() };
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

impl cosim_proto::Solid for SolidSolver {
    fn configure(cfg: SolidConfig) -> Result<Self, SolverError> {
        SolidSolver::new(cfg)
    }

    /// Everything the contract's SolidConfig offers: this solver is the one it was written for.
    fn description() -> SolidDescription {
        let options = ["tlsph", "loads", "initial_velocity", "damping", "interface_corners", "omit_acceleration", "shapes", "interpolate", "save_state", "retake"];
        SolidDescription::every_model("solid-server", env!("CARGO_PKG_VERSION"), "total-Lagrangian SPH (He et al., section 3)", &options, ProbeKind::SOLID.iter().copied().chain(ProbeKind::PAIR_STRETCH))
    }

    cosim_proto::solver_clock!();

    fn particles(&self) -> usize {
        self.x.len()
    }
    fn clamped_particles(&self) -> usize {
        self.clamped.iter().filter(|&&c| c).count()
    }
    fn coupling(&self) -> &[usize] {
        &self.coupling
    }
    fn stable_dt(&self) -> f64 {
        SolidSolver::stable_dt(self)
    }
    fn sound_speed(&self) -> f64 {
        SolidSolver::sound_speed(self)
    }
    fn kinematics(&self) -> SolidKinematics {
        SolidSolver::kinematics(self)
    }
    fn set_loads(&mut self, loads: &FluidLoads) -> Result<(), SolverError> {
        SolidSolver::set_loads(self, loads)
    }

    fn integrate(&mut self, h: f64) -> Option<BlowUp> {
        let bad = self.verlet_substep(h);
        self.check_blow_up(bad)
    }

    fn stats(&self) -> StepStats {
        SolidSolver::stats(self)
    }
    fn probe(&self, k: usize) -> f64 {
        SolidSolver::probe(self, k)
    }
    fn probe_count(&self) -> usize {
        self.cfg.probes.len()
    }
    fn snapshot(&self, particles: bool) -> SolidSnapshot {
        SolidSolver::snapshot(self, particles)
    }
}
