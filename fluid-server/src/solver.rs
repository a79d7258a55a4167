//! The fluid solver: configure from a [`FluidConfig`], advance, snapshot.
//!
//! One step is Stormer-Verlet with the density as a position-like variable:
//!   v += dt/2 a(n);                          (kick)
//!   rho += dt drho(x(n), v(n+1/2));          (continuity pass, Eq. 4)
//!   x += dt v;  t += dt;                     (drift)
//!   a(n+1) = evaluate();  v += dt/2 a(n+1).  (force pass, Eq. 3, 5-9; kick)
//! Second order and symplectic for the acoustic (rho, v) system: it keeps the
//! amplitude of sound waves exactly for omega dt < 2. The one-evaluation
//! kick-drift-kick that updates rho and v together at their half step (and
//! PySPH-style predict-evaluate-correct) both amplify acoustic modes
//! (|g| = 1.22 and 1.15 at omega dt = 0.7) and a resting column blew up at the
//! paper's CFL 0.25, so the continuity pass is kept separate. It runs at the
//! positions of the last momentum pass and reuses that pass's neighbours and
//! kernel gradients, so it costs a fraction of a pair loop (the geometry of
//! drho is taken at x(n), first order in that factor only; the acoustic
//! (rho, v) update stays symplectic). Solid dummies moved by the coupling
//! since then keep their cached kernel gradient (they move by v dt << dp).
//! `evaluate` is the pipeline: move walls -> sort into cells -> equation of
//! state -> dummy pressures (Eq. 8-9) -> momentum pass (Eq. 5-7) -> loads.
//! The two pair passes visit each pair once by default (bands of cell rows,
//! `forces::momentum_band`), or, with `pair_sweep = GATHER`, each particle
//! gathers over all its neighbours (`forces::momentum_rate`).

use crate::boundary::adami_wall_pressure;
use crate::correction::{correction_matrix, gather_band_moments, identity, moment_band, Corrected, Sym};
use crate::coupling::{interface_pressure_force, normal_part, pairwise_reaction_force};
use crate::eos::Tait;
use crate::forces::{continuity_band, continuity_rate, gather_band_sums, momentum_band, momentum_cached_band, momentum_rate, BandPairs, ChunkPairs, PairInputs, PairParams, Plain};
use crate::particles::Particles;
use cosim_proto::{
    BlowUp, EosReference, FluidConfig, FluidConfigureResponse, FluidDescription, FluidLoads, FluidSnapshot, Kernel as ProtoKernel, PairSweep, Probe, ProbeKind, SolidKinematics, StepStats,
    Substepping, WallMotion,
};
use rayon::prelude::*;
use sph::lattice::Aabb;
use sph::math::{norm2, slices};
use sph::reduce::{first_index, fixed_order_sum, max_of};
use sph::{CellGrid, Kernel, KernelKind};

mod any;
mod observe;
mod retake;
mod setup;
mod solid_dummies;
mod state;
mod walls;
pub use any::AnyFluid;
pub use setup::{describe, dimension};

/// The 2-D fluid, as the 2-D tests and tools name it.
pub type FluidSolver = Fluid<2>;

/// The pair loop's view of the particle arrays (`no_wall_attraction`: no
/// fluid-dummy pair attracts). A macro, not a function: it borrows the fields
/// one by one, so the loop can write the others (drho, ax, ay).
macro_rules! pair_inputs {
    ($p:expr, $no_wall_attraction:expr) => {
        PairInputs {
            x: slices(&$p.x),
            v: slices(&$p.v),
            rho: &$p.rho,
            p: &$p.p,
            dummy_volume: &$p.dummy_volume,
            mass: &$p.mass,
            pair_mass: &$p.pair_mass,
            p_rho2: &$p.p_rho2,
            volume: &$p.volume,
            n_fluid: $p.n_fluid,
            no_attraction_from: if $no_wall_attraction { $p.n_fluid } else { usize::MAX },
        }
    };
}

pub use cosim_proto::SolverError as FluidError;

/// Re-sort fluid storage into cell order every this many steps.
const RESORT_EVERY: u64 = 20;
/// Fluid particles per task of the pair loops (fixed: results do not depend on threads).
const CHUNK: usize = 512;

/// The fluid in `D` = 2 or 3 dimensions (`AnyFluid` picks D from the
/// configuration).
pub struct Fluid<const D: usize> {
    pub cfg: FluidConfig,
    pub parts: Particles<D>,
    kernel: Kernel,
    eos: Tait,
    pair: PairParams<D>,
    grid: CellGrid<D>,
    domain: Aabb<D>,
    pub c: f64,
    pub h: f64,
    pub t: f64,
    pub step: u64,
    g: [f64; D],
    /// Prescribed wall motions: the tank's (moving every wall of
    /// `wall_blocks` and `wall_shapes`, and the probe points), then each
    /// moving wall's; `mover[k]` is wall particle k's (`FIXED`: none), and
    /// `moved` each motion's (S, v, a) at the last `move_walls`.
    motions: Vec<WallMotion>,
    tank_moves: bool,
    mover: Vec<u16>,
    moved: Vec<(f64, f64, f64)>,
    /// Interface of the solid: coupling index, outward normal, segment
    /// length (a face's area in 3-D).
    iface: Vec<(usize, [f64; D], f64)>,
    /// The outward normal of each coupling particle that has one (interface
    /// particles but corners), for the penetration check.
    iface_normal: Vec<Option<[f64; D]>>,
    /// Loads of the last evaluation (length n_solid).
    pub loads: FluidLoads,
    /// Each fluid particle's acceleration as the pair pass leaves it.
    rows: Vec<[f64; D]>,
    /// The re-sort's buffers (`Particles::permute_fluid`).
    scratch: Vec<f64>,
    id_scratch: Vec<u32>,
    pairs: Vec<ChunkPairs>,
    /// The symmetric sweep's bands (option `pair_sweep`).
    bands: Vec<BandPairs<D>>,
    symmetric: bool,
    /// Option `kernel_correction`: each fluid particle's L of the last
    /// evaluation (`correction.rs`); empty when off.
    correction: Vec<Sym>,
    wall_reaction: [f64; D],
    /// Momentum-conserving option: the pairwise reaction on each wall or
    /// solid dummy of the last evaluation (kept to spare an allocation per step).
    reaction: Vec<[f64; D]>,
    blow_up: Option<BlowUp>,
    /// When the Advance in progress must stop, and why the solver stopped if one did.
    advancing: cosim_proto::Advancing,
    /// What the Advance in progress found: particles that escaped (option
    /// `remove_escaped`), the first of them, and fluid inside the solid
    /// (option `penetration_warn_only`).
    escaped: (u64, Option<BlowUp>),
    penetration: Option<BlowUp>,
    /// The solid's coupling particles as last exchanged: time, and per
    /// particle position, velocity and acceleration (for the extrapolation
    /// between exchanges).
    solid_exchange: (f64, Vec<[[f64; D]; 3]>),
    /// `total_mass`'s buffer: the stored particles' masses by id (ids run
    /// 0..n at set-up), kept between calls; and the mass removed so far with
    /// `remove_escaped`.
    mass_by_id: Vec<f64>,
    escaped_mass: f64,
    /// The state a tentative step started from (`Retake`), once one has.
    kept: Option<Box<retake::Kept<D>>>,
}

/// `Fluid::mover` of a wall particle that stays where it is.
pub(crate) const FIXED: u16 = u16::MAX;

impl<const D: usize> Fluid<D> {
    /// Builds the solver in the stages of `setup`: the checks, the fluid
    /// lattice at hydrostatic pressure, the wall dummies within reach, the
    /// solid's coupling particles, a first evaluation.
    pub fn new(cfg: FluidConfig) -> Result<Self, FluidError> {
        setup::build(cfg)
    }

    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }
    pub fn p0(&self) -> f64 {
        self.eos.p0
    }

    /// The evaluation pipeline at the current state (see the module docs).
    fn evaluate(&mut self) {
        self.move_walls(self.t);
        if self.step.is_multiple_of(RESORT_EVERY) {
            self.resort();
        }
        self.evaluate_in_place();
    }

    /// The pipeline from the cell grid on, the particles where they are (a
    /// restored state rebuilds its grid and pair caches with it).
    fn evaluate_in_place(&mut self) {
        let p = &mut self.parts;
        let (nf, nd) = (p.n_fluid, p.n_dummy());
        // Fluid first in each cell: the dummies' sums walk the fluid alone.
        self.grid.rebuild_split(slices(&p.x), nf);
        let eos = self.eos;
        // Equation of state (Eq. 3).
        p.p[..nf].par_iter_mut().zip(p.rho[..nf].par_iter()).with_min_len(1024).for_each(|(pp, &r)| *pp = eos.pressure(r));
        // Dummy pressure and density (Eq. 8-9).
        {
            let (x, grid, kernel, g) = (slices(&p.x), &self.grid, &self.kernel, self.g);
            let (fp, frho) = p.p.split_at_mut(nf);
            let (fr, drh) = p.rho.split_at_mut(nf);
            let (fp, fr): (&[f64], &[f64]) = (fp, fr);
            let da = slices(&p.dummy_a);
            let floor = self.cfg.wall_pressure_floor;
            frho[..nd].par_iter_mut().zip(drh[..nd].par_iter_mut()).enumerate().with_min_len(256).for_each(|(k, (pd, rd))| {
                let xd = std::array::from_fn(|c| x[c][nf + k]);
                let (pp, rr) = adami_wall_pressure(xd, std::array::from_fn(|c| da[c][k]), g, kernel, grid, x, fp, fr, nf, &eos, None);
                if floor && pp < 0.0 {
                    (*pd, *rd) = (0.0, eos.density(0.0));
                } else {
                    (*pd, *rd) = (pp, rr);
                }
            });
        }
        // Momentum pass (Eq. 5-7).
        p.update_pair_factors();
        let inp = pair_inputs!(p, self.cfg.no_wall_attraction);
        let (grid, pair) = (&self.grid, &self.pair);
        let corrected = self.cfg.kernel_correction;
        // Each fluid particle's acceleration into `rows`, then into its
        // component arrays.
        let rows = &mut self.rows;
        rows.resize(nf, [0.0; D]);
        if self.symmetric {
            self.bands.resize_with(grid.n_bands(), BandPairs::default);
            if corrected {
                // Kernel-gradient correction: the moments and the pairs, each
                // particle's L, then the momentum over the cached pairs.
                self.bands.par_iter_mut().enumerate().with_max_len(1).for_each(|(k, band)| moment_band(k, grid, &inp, pair, band));
                let bands = &self.bands;
                self.correction.resize(nf, identity(D));
                self.correction.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, l)| *l = correction_matrix::<D>(gather_band_moments(i, grid, bands)));
                let grad = Corrected { l: &self.correction, n_fluid: nf };
                self.bands.par_iter_mut().with_max_len(1).for_each(|band| momentum_cached_band(&inp, pair, &grad, band));
            } else {
                self.bands.par_iter_mut().enumerate().with_max_len(1).for_each(|(k, band)| momentum_band(k, grid, &inp, pair, band));
            }
            let (bands, g) = (&self.bands, self.g);
            rows.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, a)| {
                let s = gather_band_sums(i, grid, bands);
                *a = std::array::from_fn(|k| s[k] + g[k]);
            });
        } else {
            self.pairs.resize_with(nf.div_ceil(CHUNK), ChunkPairs::default);
            rows.par_chunks_mut(CHUNK).zip(self.pairs.par_iter_mut()).enumerate().for_each(|(c, (a, cache))| {
                cache.clear();
                for k in 0..a.len() {
                    cache.start.push(cache.j.len() as u32);
                    a[k] = momentum_rate(c * CHUNK + k, grid, &inp, pair, cache);
                }
                cache.start.push(cache.j.len() as u32);
            });
        }
        let rows = &self.rows;
        for (k, a) in p.a.iter_mut().enumerate() {
            a[..nf].par_iter_mut().zip(rows.par_iter()).with_min_len(4096).for_each(|(a, r)| *a = r[k]);
        }
        if self.cfg.momentum_conserving_interface {
            // Walls and solid dummies in one pass; the walls' total in index order.
            let f = &mut self.reaction;
            f.resize(nd, [0.0; D]);
            if corrected {
                let grad = Corrected { l: &self.correction, n_fluid: nf };
                f.par_iter_mut().enumerate().with_min_len(64).for_each(|(k, f)| *f = pairwise_reaction_force(nf + k, grid, &inp, pair, &grad));
            } else {
                f.par_iter_mut().enumerate().with_min_len(64).for_each(|(k, f)| *f = pairwise_reaction_force(nf + k, grid, &inp, pair, &Plain));
            }
            self.wall_reaction = std::array::from_fn(|c| f[..p.n_wall].iter().map(|v| v[c]).sum());
        }
        // Loads for the solid (Eq. 22 or the pairwise reaction).
        let ns = p.n_solid;
        if ns > 0 {
            let base = p.first_solid();
            let loads = &mut self.loads;
            loads.pressure.copy_from_slice(&p.p[base..base + ns]);
            if self.cfg.momentum_conserving_interface {
                let f = &self.reaction[base - nf..];
                for k in 0..ns {
                    set_force(loads, k, f[k]);
                }
            } else {
                for v in [&mut loads.force_x, &mut loads.force_y, &mut loads.force_z] {
                    v.iter_mut().for_each(|v| *v = 0.0);
                }
                let (x, kernel, g, eos) = (slices(&p.x), &self.kernel, self.g, &self.eos);
                let (da, nw) = (slices(&p.dummy_a), p.n_wall);
                let normal_a = self.cfg.normal_solid_acceleration;
                for &(k, n, ds) in &self.iface {
                    let d = base + k;
                    let a = std::array::from_fn(|c| da[c][nw + k]);
                    let a = if normal_a { normal_part(a, n) } else { a };
                    let (pk, _) = adami_wall_pressure(std::array::from_fn(|c| x[c][d]), a, g, kernel, grid, x, &p.p, &p.rho, nf, eos, Some(n));
                    let pk = if self.cfg.no_interface_suction { pk.max(0.0) } else { pk };
                    set_force(loads, k, interface_pressure_force(pk, ds, n));
                }
            }
        }
    }

    /// Re-orders fluid storage by cell for cache locality (the grid of the last
    /// rebuild gives the order).
    fn resort(&mut self) {
        let nf = self.parts.n_fluid;
        let x = &self.parts.x;
        self.grid.rebuild(std::array::from_fn(|k| &x[k][..nf]));
        self.parts.permute_fluid(self.grid.sorted_indices(), &mut self.scratch, &mut self.id_scratch);
    }

    /// Eq. 24, fluid terms: min(cfl h / (c_f + v_max), 0.25 sqrt(h / |g|)).
    pub fn stable_dt(&self) -> f64 {
        let vmax = self.v_max();
        let acoustic = self.cfg.cfl * self.h / (self.c + vmax);
        let gn = norm2(&self.g).sqrt();
        if gn > 0.0 {
            acoustic.min(0.25 * (self.h / gn).sqrt())
        } else {
            acoustic
        }
    }

    pub fn v_max(&self) -> f64 {
        let p = &self.parts;
        max_of(p.n_fluid, |i| norm2(&p.vel(i)).sqrt())
    }

    /// One kick-drift-kick substep of the fluid (Eq. 1-9): Stormer-Verlet of
    /// size dt (see the module docs).
    fn verlet_substep(&mut self, dt: f64) {
        let nf = self.parts.n_fluid;
        let half = 0.5 * dt;
        self.kick(half);
        // Walls at mid-step velocity for the continuity pass (positions stay
        // those of the last grid; the pass shifts everything by dt/2 v).
        self.walls_at_velocity(self.t + half);
        if self.cfg.wall_no_penetration {
            self.hold_out();
        }
        {
            let p = &mut self.parts;
            let inp = pair_inputs!(p, self.cfg.no_wall_attraction);
            let pair = &self.pair;
            if self.symmetric {
                self.bands.par_iter_mut().with_max_len(1).for_each(|band| continuity_band(&inp, pair, band));
                let (bands, grid, rho) = (&self.bands, &self.grid, &p.rho);
                let coef = pair.delta * pair.kernel.h * pair.c;
                p.drho[..nf].par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, dr)| {
                    let s = gather_band_sums(i, grid, bands);
                    *dr = rho[i] * s[0] + coef * s[1];
                });
            } else {
                p.drho.par_chunks_mut(CHUNK).zip(self.pairs.par_iter()).enumerate().for_each(|(c, (dr, cache))| {
                    for k in 0..dr.len() {
                        let (a, b) = (cache.start[k] as usize, cache.start[k + 1] as usize);
                        dr[k] = continuity_rate(c * CHUNK + k, &cache.j[a..b], &cache.gf[a..b], &inp, pair);
                    }
                });
            }
            let (rho, dr) = (&mut p.rho[..nf], &p.drho);
            rho.par_iter_mut().zip(dr.par_iter()).with_min_len(1024).for_each(|(r, d)| *r += dt * d);
            let periods = self.grid.periods();
            for (k, (x, v)) in p.x.iter_mut().zip(&p.v).enumerate() {
                if periods.is_periodic(k) {
                    x[..nf].par_iter_mut().zip(v.par_iter()).with_min_len(1024).for_each(|(x, v)| *x = periods.wrap(k, *x + dt * v));
                } else {
                    x[..nf].par_iter_mut().zip(v.par_iter()).with_min_len(1024).for_each(|(x, v)| *x += dt * v);
                }
            }
        }
        self.t += dt;
        self.step += 1;
        self.evaluate();
        self.kick(half);
    }

    fn kick(&mut self, h: f64) {
        let p = &mut self.parts;
        let nf = p.n_fluid;
        for (v, a) in p.v.iter_mut().zip(&p.a) {
            v[..nf].par_iter_mut().zip(a.par_iter()).with_min_len(1024).for_each(|(v, a)| *v += h * a);
        }
    }

    /// Option `remove_escaped`: removes the fluid particles outside the domain
    /// (with a finite state: NaN stays a blow-up) and re-evaluates the rates
    /// without them. Returns how many, and the first (lowest id) as a record.
    fn remove_escaped(&mut self) -> Option<(u64, BlowUp)> {
        let (p, d) = (&self.parts, &self.domain);
        let out = |i: usize| {
            let x = p.pos(i);
            x.iter().all(|c| c.is_finite()) && !d.contains(&x)
        };
        first_index(p.n_fluid, out)?;
        let nf = p.n_fluid;
        let (gone, kept): (Vec<u32>, Vec<u32>) = (0..nf as u32).partition(|&i| out(i as usize));
        let k = *gone.iter().min_by_key(|&&i| p.id[i as usize]).unwrap() as usize;
        let first =
            BlowUp { step: self.step, time: self.t, particle: p.id[k] as u64, reason: format!("fluid particle {} left the domain at {}: removed (fluid.remove_escaped)", p.id[k], point(&p.pos(k))) };
        self.escaped_mass += gone.iter().map(|&i| p.mass[i as usize]).sum::<f64>();
        let perm: Vec<u32> = kept.into_iter().chain(gone.iter().copied()).collect();
        self.parts.permute_fluid(&perm, &mut self.scratch, &mut self.id_scratch);
        self.parts.truncate_fluid(gone.len());
        self.evaluate();
        Some((gone.len() as u64, first))
    }

    /// NaN, a particle out of the domain, or a speed above c_f.
    fn check_blow_up(&self) -> Option<BlowUp> {
        let p = &self.parts;
        let d = &self.domain;
        let c = self.c;
        let finite = |i: usize| p.pos(i).iter().all(|v| v.is_finite()) && norm2(&p.vel(i)).is_finite() && p.rho[i].is_finite();
        let bad = |i: usize| !finite(i) || !d.contains(&p.pos(i)) || norm2(&p.vel(i)) > c * c;
        let i = first_index(p.n_fluid, bad)?;
        let v = norm2(&p.vel(i)).sqrt();
        let reason = if !finite(i) {
            "NaN or infinite state".to_string()
        } else if !d.contains(&p.pos(i)) {
            format!("left the domain at {}", point(&p.pos(i)))
        } else {
            format!("speed {v:.4} m/s above the sound speed {c:.4} m/s")
        };
        Some(BlowUp { step: self.step, time: self.t, particle: p.id[i] as u64, reason: format!("fluid particle {}: {reason}", p.id[i]) })
    }
}

/// A point as the reports print it: (x, y) or (x, y, z), to the micrometre.
pub(crate) fn point<const D: usize>(p: &[f64; D]) -> String {
    let c: Vec<String> = p.iter().map(|v| format!("{v:.6}")).collect();
    format!("({})", c.join(", "))
}

/// Coupling particle k's force into the loads' component arrays.
fn set_force<const D: usize>(loads: &mut FluidLoads, k: usize, f: [f64; D]) {
    loads.force_x[k] = f[0];
    loads.force_y[k] = f[1];
    if D == 3 {
        loads.force_z[k] = f[2];
    }
}

impl<const D: usize> cosim_proto::Solver for Fluid<D> {
    type Config = FluidConfig;
    type Configured = FluidConfigureResponse;
    type Partner = SolidKinematics;
    type Sent = FluidLoads;
    type Snapshot = FluidSnapshot;
    type DescribeRequest = FluidConfig;
    type Description = FluidDescription;
    const SUBSTEPPING: Substepping = Substepping::Adaptive;

    fn configure(cfg: FluidConfig) -> Result<Self, FluidError> {
        Fluid::new(cfg)
    }

    fn configured(&self) -> FluidConfigureResponse {
        FluidConfigureResponse {
            fluid_particles: self.parts.n_fluid as u64,
            wall_particles: self.parts.n_wall as u64,
            stable_dt: self.stable_dt(),
            sound_speed: self.c,
            kernel_support: self.kernel().support(),
        }
    }

    fn describe(cfg: &FluidConfig) -> Result<FluidDescription, FluidError> {
        setup::describe(cfg)
    }

    cosim_proto::solver_clock!();
    fn stable_dt(&self) -> f64 {
        Fluid::stable_dt(self)
    }

    /// The solid's coupling particles as dummies, held until the next
    /// Advance (and extrapolated within a multi-rate one).
    fn receive(&mut self, solid: &SolidKinematics) -> Result<(), FluidError> {
        if solid.is_empty() && self.parts.n_solid == 0 {
            return Ok(());
        }
        self.set_solid(solid, false)
    }

    /// A substep, after the solid's dummies are moved on to its time (from
    /// the second on: the first starts where the exchange left them), then
    /// the escaped particles out and the blow-up checks.
    fn substep(&mut self, h: f64, k: u64) -> Option<BlowUp> {
        if k > 0 {
            self.extrapolate_solid();
        }
        self.verlet_substep(h);
        if self.cfg.remove_escaped {
            if let Some((m, b)) = self.remove_escaped() {
                self.escaped.0 += m;
                self.escaped.1 = self.escaped.1.take().or(Some(b));
            }
        }
        self.check_blow_up()
    }

    /// Fluid inside the solid after the Advance: a blow-up, or with
    /// `penetration_warn_only` a warning in the statistics.
    fn substeps_done(&mut self, blow_up: Option<BlowUp>) -> Option<BlowUp> {
        if blow_up.is_some() {
            return blow_up;
        }
        match self.fluid_inside_solid() {
            Some(b) if self.cfg.penetration_warn_only => {
                self.penetration = Some(b);
                None
            }
            b => b,
        }
    }

    fn stats(&mut self) -> StepStats {
        Fluid::stats(self)
    }

    fn annotate(&mut self, stats: &mut StepStats) {
        let penetration = self.penetration.take();
        stats.penetrations = penetration.is_some() as u64;
        stats.first_penetration = penetration;
        let (escaped, first) = std::mem::take(&mut self.escaped);
        stats.escaped = escaped;
        stats.first_escape = first;
        stats.escaped_mass = self.escaped_mass;
    }

    fn sent(&self) -> FluidLoads {
        self.loads.clone()
    }
    fn probe_values(&self) -> Vec<f64> {
        Fluid::probe_values(self)
    }
    fn snapshot(&self, particles: bool) -> FluidSnapshot {
        Fluid::snapshot(self, particles)
    }
}
