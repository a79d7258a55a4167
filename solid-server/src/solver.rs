//! The solid solver: configure from a [`SolidConfig`], advance, snapshot.
//!
//! Reference kernel gradients and the neighbour list are built once (total
//! Lagrangian: they never change). One substep is velocity Verlet
//! (kick-drift-kick, second order, symplectic for the elastic forces):
//!   v += dt/2 a(n);  x += dt v;  a(n+1) = accelerations();  v += dt/2 a(n+1),
//! with `accelerations` the pipeline: deformation gradient (Eq. 14/19) ->
//! stress (Eq. 13, 15-18) -> momentum (Eq. 20-21) + loads + gravity.

use crate::forces::{deformation_gradient, internal_acceleration, Bonds, MomentumInputs, MomentumParams, Motion, RefPair, Stress};
use crate::interface::{coupling_kinematics, Chain};
use crate::math::{det, Matrix, Vector, V2};
use crate::stress::{neo_hookean, paper_hooke_almansi, st_venant_kirchhoff, von_mises, Hooke, StressState};
use crate::verlet;
use cosim_proto::{BlowUp, FluidLoads, Kernel as ProtoKernel, ProbeKind, SolidConfig, SolidDescription, SolidKinematics, SolidSnapshot, SolverError, StepStats, StressModel};
use rayon::prelude::*;
use sph::reduce::{first_index, fixed_order_sum, max_of};
use sph::lattice::Aabb;
use sph::{CellGrid, Kernel, KernelKind, Rect};

mod any;
mod mirror;
mod observe;
mod outline;
mod reference;
mod retake;
mod setup;
mod state;

pub use any::AnySolid;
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
    hooke: Hooke,
    /// c_s = sqrt(E / rho0) of Eq. 21 and 24.
    c: f64,
    /// The dilatational (P) wave speed sqrt((lambda + 2 mu) / rho0), the
    /// fastest of the material: nearly 4 c_s at nu = 0.49 in plane strain.
    c_p: f64,
}

/// The 2-D solid (the tests' and the finite-element cross-check's).
pub type SolidSolver = Tlsph<2>;

/// The TLSPH solid in `D` = 2 or 3 dimensions (`AnySolid` picks D from the
/// configuration).
pub struct Tlsph<const D: usize> {
    pub cfg: SolidConfig,
    bodies: Vec<Body>,
    pub body_of: Vec<u16>,
    pub x0: Vec<Vector<D>>,
    pub x: Vec<Vector<D>>,
    pub v: Vec<Vector<D>>,
    pub a: Vec<Vector<D>>,
    u: Vec<Vector<D>>,
    pub vol0: Vec<f64>,
    pub clamped: Vec<bool>,
    /// Reference neighbour list with its gradient weights.
    bonds: Bonds<D>,
    f: Vec<Matrix<D>>,
    /// Packed copies of P and J F^-T from `state` for the momentum loop,
    /// which reads them for every neighbour (a StressState is 104 bytes).
    pk1: Vec<Matrix<D>>,
    jfit: Vec<Matrix<D>>,
    state: Vec<StressState<D>>,
    /// External acceleration from loads (cases) and from the fluid.
    load_particles: Vec<(usize, Vector<D>, f64)>,
    fluid_acc: Vec<Vector<D>>,
    /// Coupling set: solid particle indices, and which of them are interface
    /// (2-D: the chains along the bodies' outer layers).
    pub coupling: Vec<usize>,
    chains: Vec<Chain>,
    /// (chain, node) of each interface entry, and its coupling index (2-D).
    iface: Vec<(usize, usize, u32)>,
    /// 3-D: each interface entry's coupling index, the reference area vector
    /// N dA it carries (its face's, or at an edge or corner with
    /// `interface_corners` the sum of its faces'), and whether it is an edge
    /// or a corner.
    surface: Vec<(u32, Vector<D>, bool)>,
    kernel: Kernel,
    h: f64,
    g: Vector<D>,
    pub t: f64,
    pub step: u64,
    domain: Aabb<D>,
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
    ghost_acc: Vec<Vector<D>>,
    /// Per probe, the weights of its material point (`Probe.interpolate`),
    /// or None: the nearest particle.
    probe_points: Vec<Option<Vec<(usize, f64)>>>,
    /// The state a tentative step started from (`Retake`), once one has.
    kept: Option<retake::Kept<D>>,
}


fn rect(r: &Option<cosim_proto::Rect>) -> Option<Rect> {
    r.as_ref().map(|r| Rect::new(r.x0, r.y0, r.x1, r.y1))
}

impl<const D: usize> Tlsph<D> {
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
        let (x_save, v_save) = (self.x.clone(), std::mem::replace(&mut self.v, vec![Vector::<D>::zeros(); n]));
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
    pub fn deformation_gradient(&self, i: usize) -> Matrix<D> {
        self.f[i]
    }

    /// Cauchy stress of particle i at the last update.
    pub fn cauchy_stress(&self, i: usize) -> Matrix<D> {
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
                    _ => -image.iter().fold(Vector::<D>::zeros(), |s, &(m, w)| s + u[m] * w),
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
                let jfit = f.try_inverse().map_or(Matrix::<D>::identity(), |fi| fi.transpose() * det(f));
                *st = StressState { p: Matrix::zeros(), sigma: Matrix::zeros(), energy: 0.0, j_f_inv_t: jfit };
                return;
            }
            let b = &bodies[body_of[i] as usize];
            let s = match model {
                StressModel::PaperHookeAlmansi => paper_hooke_almansi(f, &b.hooke),
                StressModel::StVenantKirchhoff => st_venant_kirchhoff(f, &b.hooke),
                StressModel::NeoHookean => neo_hookean(f, &b.hooke),
            };
            *st = s.unwrap_or_else(StressState::not_finite);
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
                *a = Vector::<D>::zeros();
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
            let f = Vector::<D>::from_fn(|c, _| [&loads.force_x, &loads.force_y, &loads.force_z][c][k]);
            self.fluid_acc[i] = if self.clamped[i] { Vector::<D>::zeros() } else { f / m };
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
        let why = |i: usize| sph::lattice::out_of_bounds_at(&crate::math::array(&self.x[i]), &crate::math::array(&self.v[i]), d, c);
        let i = first_index(self.len(), |i| why(i).is_some())?;
        Some(BlowUp { step: self.step, time: self.t, particle: i as u64, reason: format!("solid particle {i}: {}", why(i).unwrap_or_default()) })
    }

    fn mass(&self, i: usize) -> f64 {
        self.bodies[self.body_of[i] as usize].rho0 * self.vol0[i]
    }

}

impl<const D: usize> cosim_proto::Solid for Tlsph<D> {
    fn configure(cfg: SolidConfig) -> Result<Self, SolverError> {
        Tlsph::new(cfg)
    }

    /// Everything the contract's SolidConfig offers: this solver is the one it was written for.
    fn description() -> SolidDescription {
        AnySolid::description()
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
        Tlsph::stable_dt(self)
    }
    fn sound_speed(&self) -> f64 {
        Tlsph::sound_speed(self)
    }
    fn kinematics(&self) -> SolidKinematics {
        Tlsph::kinematics(self)
    }
    fn set_loads(&mut self, loads: &FluidLoads) -> Result<(), SolverError> {
        Tlsph::set_loads(self, loads)
    }

    fn integrate(&mut self, h: f64) -> Option<BlowUp> {
        let bad = self.verlet_substep(h);
        self.check_blow_up(bad)
    }

    fn stats(&self) -> StepStats {
        Tlsph::stats(self)
    }
    fn probe(&self, k: usize) -> f64 {
        Tlsph::probe(self, k)
    }
    fn probe_count(&self) -> usize {
        self.cfg.probes.len()
    }
    fn snapshot(&self, particles: bool) -> SolidSnapshot {
        Tlsph::snapshot(self, particles)
    }
}
