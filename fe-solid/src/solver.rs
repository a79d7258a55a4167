//! The finite-element solid: configure from a [`SolidConfig`], advance,
//! answer the contract's probes and snapshots.
//!
//! One substep is explicit central differences in kick-drift-kick form,
//! with the lumped mass M:
//!   v += dt/2 a;  x += dt v;  a = M^-1 (f_ext - f_int(x)) + g - damping v;  v += dt/2 a,
//! f_int_k = sum over the element's Gauss points of w_g P(F_g) grad N_k,
//! F_g = I + sum_k u_k (grad N_k)^T. The step is 2 / omega_max of the mesh's
//! stiffness (power iteration at set-up) times `cfl`.

use crate::element::{gradients, shape, Quadrature, GAUSS, NODES, V2};
use crate::material::{Law, Material, Stress, M2};
use crate::mesh::Mesh;
use cosim_proto::{BlowUp, FluidLoads, ProbeKind, SolidConfig, SolidDescription, SolidKinematics, SolidSnapshot, SolverError, StepStats, StressModel};
use rayon::prelude::*;
use sph::reduce::{first_index, fixed_order_sum, max_of};
use sph::Rect;
use tlsph::interface::{coupling_kinematics, open_chains, outer_ring, Chain};
use tlsph::verlet;

mod probes;
mod retake;
mod setup;
mod state;

use setup::{case_loads, coupling_set, probe_points};

pub use cosim_proto::SolverError as FeError;

/// Fraction of 2 / omega_max taken at `cfl` = 1: room for the stiffening
/// of large strain (the stiffness is measured at the reference state) and
/// for the grid-scale damping, whose limit is (sqrt(1 + z^2) - z) 2 / omega_max
/// = 0.905 x 2 / omega_max at z = GRID_DAMPING.
const STEP_SAFETY: f64 = 0.85;

/// Damping ratio of the mesh's highest mode (stiffness-proportional, a
/// Kelvin-Voigt viscosity of retardation time 2 z / omega_max): a mode of
/// frequency omega is damped at z omega / omega_max, so the grid-scale
/// noise of the fluid's loads dies out in a few of its periods while a
/// body's bending modes (omega / omega_max ~ 1e-3 or less) keep theirs. It
/// plays the part of the TLSPH solid's artificial viscosity (Eq. 21); without
/// it the paper's Hooke law on the Euler-Almansi strain, which is not
/// hyperelastic, gains energy at the grid scale under large rotation (the
/// large-deflection cantilever blew up at t = 0.0149 s).
const GRID_DAMPING: f64 = 0.1;

pub struct FeSolver {
    pub cfg: SolidConfig,
    pub mesh: Mesh,
    materials: Vec<Material>,
    quad: Quadrature,
    /// Per node: current position, velocity, acceleration, and the fluid's force (N/m).
    pub x: Vec<V2>,
    pub v: Vec<V2>,
    pub a: Vec<V2>,
    fluid: Vec<V2>,
    /// The cases' loads: (node, force N/m, ramp time).
    loads: Vec<(usize, V2, f64)>,
    /// Per element: the nodal internal forces, and the stress, F and energy at its centre.
    elem_force: Vec<[V2; NODES]>,
    centre: Vec<(M2, Stress)>,
    energy: Vec<f64>,
    bad: Vec<bool>,
    /// Particle positions (centre nodes), for the interface's chains.
    px: Vec<V2>,
    pub particle_clamped: Vec<bool>,
    /// Coupling particles, the chains of the bodies' outer layers and the interface entries (chain, node, coupling index).
    pub coupling: Vec<usize>,
    chains: Vec<Chain>,
    iface: Vec<(usize, usize, u32)>,
    /// Per probe: the element and natural coordinates of its material point (`interpolate`), or None: the nearest particle.
    probe_points: Vec<Option<(usize, f64, f64)>>,
    g: V2,
    pub t: f64,
    pub step: u64,
    dt_stable: f64,
    /// beta of the grid-scale damping (GRID_DAMPING), s.
    retardation: f64,
    domain: Rect,
    blow_up: Option<BlowUp>,
    advancing: cosim_proto::Advancing,
    /// The state a tentative step started from (`Retake`), once one has.
    kept: Option<retake::Kept>,
}

fn rect(r: &Option<cosim_proto::Rect>) -> Option<Rect> {
    r.as_ref().map(|r| Rect::new(r.x0, r.y0, r.x1, r.y1))
}

impl FeSolver {
    pub fn new(cfg: SolidConfig) -> Result<Self, FeError> {
        let bad = |s: String| Err(FeError::Config(s));
        if cfg.contract_version / 100 != cosim_proto::CONTRACT_VERSION / 100 {
            return Err(FeError::Unsupported(format!("contract version {} not spoken (this solver speaks {})", cfg.contract_version, cosim_proto::CONTRACT_VERSION)));
        }
        if !(cfg.dp.is_finite() && cfg.dp > 0.0) {
            return bad(format!("dp must be positive and finite, got {}", cfg.dp));
        }
        use cosim_proto::bounds;
        for (name, v, r) in cfg.ranges() {
            bounds::check(name, v, r).map_err(FeError::Config)?;
        }
        bounds::gravity(cfg.gravity_x, cfg.gravity_y).map_err(FeError::Config)?;
        let law = match StressModel::try_from(cfg.stress_model) {
            Ok(StressModel::PaperHookeAlmansi) => Law::HookeAlmansi,
            Ok(StressModel::StVenantKirchhoff) => Law::StVenantKirchhoff,
            Ok(StressModel::NeoHookean) => Law::NeoHookean,
            Err(_) => return bad(format!("unknown stress_model {}", cfg.stress_model)),
        };
        let domain = rect(&cfg.domain).ok_or_else(|| FeError::Config("domain missing".into()))?;
        if cfg.bodies.is_empty() {
            return bad("no solid bodies".into());
        }
        let mut rects = Vec::new();
        let mut materials = Vec::new();
        for (name, n) in [("bodies", cfg.bodies.len()), ("clamps", cfg.clamps.len()), ("loads", cfg.loads.len()), ("probes", cfg.probes.len())] {
            bounds::items(name, n).map_err(FeError::Config)?;
        }
        for (b, body) in cfg.bodies.iter().enumerate() {
            if body.shape.is_some() {
                return bad(format!("bodies[{b}]: fe-solid meshes rectangles only (its Describe does not list \"shapes\")"));
            }
            let r = rect(&body.rect).ok_or_else(|| FeError::Config(format!("bodies[{b}].rect missing")))?;
            if !(r.x1 > r.x0 && r.y1 > r.y0) || ![r.x0, r.y0, r.x1, r.y1].iter().all(|v| v.is_finite()) || !domain.contains(r.x0, r.y0) || !domain.contains(r.x1, r.y1) {
                return bad(format!("bodies[{b}].rect {r:?} must be finite, non-empty and inside the domain"));
            }
            let m = body.material.ok_or_else(|| FeError::Config(format!("bodies[{b}].material missing")))?;
            for (name, v, range) in [("rho0", m.rho0, bounds::DENSITY), ("youngs_modulus", m.youngs_modulus, bounds::YOUNGS_MODULUS)] {
                bounds::check(&format!("bodies[{b}].material.{name}"), v, range).map_err(FeError::Config)?;
            }
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                return bad(format!("bodies[{b}].poisson_ratio must lie in (-1, 0.5), got {}", m.poisson_ratio));
            }
            rects.push(r);
            materials.push(Material::new(law, m.rho0, m.youngs_modulus, m.poisson_ratio, body.plane_strain));
        }
        sph::check_lattice_size(&domain, &rects, cfg.dp).map_err(FeError::Config)?;
        let mut mesh = Mesh::new(&rects, &materials, cfg.dp).map_err(FeError::Config)?;
        for (c, cl) in cfg.clamps.iter().enumerate() {
            if cl.shape.is_some() {
                return bad(format!("clamps[{c}]: fe-solid takes rectangular clamps only"));
            }
            let r = rect(&cl.region).ok_or_else(|| FeError::Config(format!("clamps[{c}].region missing")))?;
            if mesh.clamp(&r) == 0 {
                return bad(format!("clamps[{c}] {r:?} holds no node"));
            }
        }
        let np = mesh.particles();
        let n = mesh.x0.len();
        let particle_clamped: Vec<bool> = (0..np).map(|p| mesh.fixed[mesh.particle_node(p)]).collect();
        let px: Vec<V2> = (0..np).map(|p| mesh.x0[mesh.particle_node(p)]).collect();
        let rings: Vec<(Vec<usize>, Vec<usize>)> = mesh
            .blocks
            .iter()
            .map(|&(_, first, nx, ny)| {
                let (ring, corners) = outer_ring(first, nx, ny);
                (ring, corners.to_vec())
            })
            .collect();
        let chains = open_chains(rings, &particle_clamped);
        let (coupling, iface) = coupling_set(&cfg, &mesh, &px, &chains);
        let loads = case_loads(&cfg, &mesh, &px, &particle_clamped)?;
        let probe_points = probe_points(&cfg, &mesh, &domain)?;
        let mut v = vec![V2::zeros(); n];
        if let Some(pm) = &cfg.initial_velocity {
            if !(pm.length > 0.0 && pm.kl > 0.0 && pm.v_tip.is_finite()) {
                return bad("initial_velocity needs length > 0, kl > 0 and a finite v_tip".into());
            }
            for (a, x) in mesh.x0.iter().enumerate() {
                let s = x.x - pm.x_clamp;
                if s > 0.0 && !mesh.fixed[a] {
                    v[a].y = tlsph::solver::plate_mode_velocity(s, pm.length, pm.kl, pm.v_tip);
                }
            }
        }
        let ne = mesh.elements.len();
        let mut s = FeSolver {
            quad: Quadrature::new(cfg.dp),
            x: mesh.x0.clone(),
            v,
            a: vec![V2::zeros(); n],
            fluid: vec![V2::zeros(); n],
            loads,
            elem_force: vec![[V2::zeros(); NODES]; ne],
            centre: vec![(M2::identity(), Stress::default()); ne],
            energy: vec![0.0; ne],
            bad: vec![false; ne],
            px,
            particle_clamped,
            coupling,
            chains,
            iface,
            probe_points,
            g: V2::new(cfg.gravity_x, cfg.gravity_y),
            t: 0.0,
            step: 0,
            dt_stable: f64::INFINITY,
            retardation: 0.0,
            domain,
            blow_up: None,
            advancing: Default::default(),
            kept: None,
            materials,
            mesh,
            cfg,
        };
        let w2 = s.largest_stiffness_eigenvalue(300);
        if !(w2.is_finite() && w2 > 0.0) {
            return bad("the mesh has no stiffness to step (every node clamped?)".into());
        }
        s.dt_stable = s.cfg.cfl * STEP_SAFETY * 2.0 / w2.sqrt();
        s.retardation = 2.0 * GRID_DAMPING / w2.sqrt();
        if let Some(e) = s.accelerations() {
            return bad(format!("element {e} is degenerate in the reference state"));
        }
        Ok(s)
    }

    /// Particles (elements, whose centre nodes the contract calls particles).
    pub fn len(&self) -> usize {
        self.mesh.particles()
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn clamped_count(&self) -> usize {
        self.particle_clamped.iter().filter(|&&c| c).count()
    }
    /// c_s = sqrt(E / rho0), the largest over the bodies, m/s.
    pub fn sound_speed(&self) -> f64 {
        self.materials.iter().map(|m| (m.youngs / m.rho0).sqrt()).fold(0.0, f64::max)
    }
    pub fn stable_dt(&self) -> f64 {
        self.dt_stable
    }

    /// Internal forces element by element, then each node's acceleration
    /// gathered from its elements in a fixed order. With `external`, the
    /// loads, the fluid, gravity and damping too. Returns the first element
    /// whose F is not invertible with J > 0.
    fn forces(&mut self, external: bool) -> Option<usize> {
        let (x, mesh, quad, materials) = (&self.x, &self.mesh, &self.quad, &self.materials);
        let (x0, v) = (&mesh.x0, &self.v);
        let retardation = if external { self.retardation } else { 0.0 };
        self.elem_force.par_iter_mut().zip(self.centre.par_iter_mut()).zip(self.energy.par_iter_mut().zip(self.bad.par_iter_mut())).enumerate().with_min_len(64).for_each(
            |(e, ((fe, centre), (energy, bad)))| {
                let nodes = &mesh.elements[e];
                let mat = &materials[mesh.body_of[e] as usize];
                *fe = [V2::zeros(); NODES];
                *energy = 0.0;
                *bad = false;
                for g in 0..GAUSS {
                    let grad = &quad.grad[g];
                    // F = I + sum_k u_k (grad N_k)^T: exactly I where the body is at rest.
                    let f = (0..NODES).fold(M2::identity(), |f, k| f + (x[nodes[k] as usize] - x0[nodes[k] as usize]) * grad[k].transpose());
                    let Some(st) = mat.stress(&f) else {
                        *bad = true;
                        return;
                    };
                    let mut p = st.p;
                    if retardation > 0.0 {
                        // Kelvin-Voigt on the Green-Lagrange strain rate: S_v = beta C : dE/dt, P_v = F S_v.
                        let fdot = (0..NODES).fold(M2::zeros(), |s, k| s + v[nodes[k] as usize] * grad[k].transpose());
                        let edot = (f.transpose() * fdot + fdot.transpose() * f) * 0.5;
                        p += f * mat.hooke(&edot) * retardation;
                    }
                    for k in 0..NODES {
                        fe[k] += p * grad[k] * quad.weight[g];
                    }
                    *energy += st.energy * quad.weight[g];
                    if g == quad.centre {
                        *centre = (f, st);
                    }
                }
            },
        );
        let (elem_force, fixed, mass) = (&self.elem_force, &mesh.fixed, &mesh.mass);
        let (fluid, v, g, damping) = (&self.fluid, &self.v, self.g, self.cfg.damping);
        let (start, inc) = (&mesh.incidence_start, &mesh.incidence);
        self.a.par_iter_mut().enumerate().with_min_len(256).for_each(|(a, acc)| {
            if fixed[a] {
                *acc = V2::zeros();
                return;
            }
            let fint = inc[start[a]..start[a + 1]].iter().fold(V2::zeros(), |s, &(e, k)| s + elem_force[e as usize][k as usize]);
            *acc = if external { (fluid[a] - fint) / mass[a] + g - v[a] * damping } else { -fint / mass[a] };
        });
        if external {
            for &(node, f, ramp) in &self.loads {
                let s = if ramp > 0.0 { (self.t / ramp).min(1.0) } else { 1.0 };
                self.a[node] += f * (s / mesh.mass[node]);
            }
        }
        first_index(self.bad.len(), |e| self.bad[e])
    }

    fn accelerations(&mut self) -> Option<usize> {
        self.forces(true)
    }

    /// omega_max^2 of M^-1 K at the reference state, by power iteration on
    /// finite differences of the internal force (a fixed start vector).
    fn largest_stiffness_eigenvalue(&mut self, iterations: usize) -> f64 {
        let n = self.x.len();
        let eps = 1e-6 * self.cfg.dp;
        let fixed = self.mesh.fixed.clone();
        let lambda = verlet::largest_eigenvalue(&fixed, iterations, |d| {
            for i in 0..n {
                self.x[i] = self.mesh.x0[i] + d[i] * eps;
            }
            self.forces(false);
            (0..n).map(|i| -self.a[i] / eps).collect()
        });
        self.x.clone_from(&self.mesh.x0);
        lambda
    }

    /// One central-difference (velocity-Verlet) substep; the first element whose F went bad.
    fn verlet_substep(&mut self, dt: f64) -> Option<usize> {
        verlet::kick_drift(&mut self.v, &mut self.x, &self.a, &self.mesh.fixed, dt);
        self.t += dt;
        self.step += 1;
        let bad = self.accelerations();
        verlet::kick(&mut self.v, &self.a, &self.mesh.fixed, dt);
        bad
    }

    /// The fluid's force on each coupling particle goes to its centre node
    /// (a point force at the element's centre, whose consistent nodal load is
    /// that node's alone); a clamped particle's goes into the clamp.
    pub fn set_loads(&mut self, loads: &FluidLoads) -> Result<(), FeError> {
        loads.validate(self.coupling.len()).map_err(FeError::Request)?;
        for (k, &p) in self.coupling.iter().enumerate() {
            let node = self.mesh.particle_node(p);
            self.fluid[node] = if self.particle_clamped[p] { V2::zeros() } else { V2::new(loads.force_x[k], loads.force_y[k]) };
        }
        Ok(())
    }

    fn check_blow_up(&self, bad: Option<usize>) -> Option<BlowUp> {
        if let Some(e) = bad {
            return Some(BlowUp { step: self.step, time: self.t, particle: e as u64, reason: format!("solid element {e}: deformation gradient not invertible with J > 0 at a Gauss point") });
        }
        let (c, d) = (self.sound_speed(), &self.domain);
        let why = |i: usize| sph::lattice::out_of_bounds(self.x[i].x, self.x[i].y, self.v[i].x, self.v[i].y, d, c);
        let i = first_index(self.x.len(), |i| why(i).is_some())?;
        let e = self.mesh.incidence[self.mesh.incidence_start[i]].0;
        Some(BlowUp { step: self.step, time: self.t, particle: e as u64, reason: format!("solid node {i} (of element {e}): {}", why(i).unwrap_or_default()) })
    }

    fn update_particles(&mut self) {
        for p in 0..self.px.len() {
            self.px[p] = self.x[self.mesh.particle_node(p)];
        }
    }

    pub fn stats(&self) -> StepStats {
        let (n, m) = (self.x.len(), &self.mesh.mass);
        StepStats {
            v_max: max_of(n, |i| self.v[i].norm()),
            kinetic_energy: fixed_order_sum(n, |i| 0.5 * m[i] * self.v[i].norm_squared()),
            strain_energy: fixed_order_sum(self.energy.len(), |e| self.energy[e]),
            momentum_x: fixed_order_sum(n, |i| m[i] * self.v[i].x),
            momentum_y: fixed_order_sum(n, |i| m[i] * self.v[i].y),
            mass: fixed_order_sum(n, |i| m[i]),
            ..Default::default()
        }
    }

    /// The coupling particles' state (solid -> fluid): their centre nodes'.
    pub fn kinematics(&self) -> SolidKinematics {
        let area = self.cfg.dp * self.cfg.dp;
        let particle = |k: usize| {
            let p = self.coupling[k];
            let node = self.mesh.particle_node(p);
            (self.x[node], self.v[node], self.a[node], if self.particle_clamped[p] { area } else { area * self.centre[p].0.determinant() })
        };
        coupling_kinematics(self.coupling.len(), self.cfg.omit_acceleration, particle, &self.iface, &self.chains, &self.px)
    }
}

impl cosim_proto::Solid for FeSolver {
    fn configure(cfg: SolidConfig) -> Result<Self, SolverError> {
        FeSolver::new(cfg)
    }

    /// The core, every probe kind, the three stress models in plane stress and
    /// plane strain; not the TLSPH numerics, nor shaped bodies.
    fn description() -> SolidDescription {
        let options = ["loads", "initial_velocity", "damping", "interface_corners", "omit_acceleration", "interpolate", "save_state", "retake"];
        SolidDescription::every_model("fe-solid", env!("CARGO_PKG_VERSION"), "total-Lagrangian Q9 finite elements, explicit central differences", &options, ProbeKind::SOLID.iter().copied())
    }

    cosim_proto::solver_clock!();

    fn particles(&self) -> usize {
        self.mesh.particles()
    }
    fn clamped_particles(&self) -> usize {
        self.particle_clamped.iter().filter(|&&c| c).count()
    }
    fn coupling(&self) -> &[usize] {
        &self.coupling
    }
    fn stable_dt(&self) -> f64 {
        self.dt_stable
    }
    fn sound_speed(&self) -> f64 {
        FeSolver::sound_speed(self)
    }
    fn kinematics(&self) -> SolidKinematics {
        FeSolver::kinematics(self)
    }
    fn set_loads(&mut self, loads: &FluidLoads) -> Result<(), SolverError> {
        FeSolver::set_loads(self, loads)
    }

    fn integrate(&mut self, h: f64) -> Option<BlowUp> {
        let bad = self.verlet_substep(h);
        self.check_blow_up(bad)
    }

    /// The particles (centre nodes) where the nodes went.
    fn integrated(&mut self) {
        self.update_particles();
    }

    fn stats(&self) -> StepStats {
        FeSolver::stats(self)
    }
    fn probe(&self, k: usize) -> f64 {
        FeSolver::probe(self, k)
    }
    fn probe_count(&self) -> usize {
        self.cfg.probes.len()
    }
    fn snapshot(&self, particles: bool) -> SolidSnapshot {
        FeSolver::snapshot(self, particles)
    }
}
