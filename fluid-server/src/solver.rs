//! The fluid solver: configure from a [`FluidConfig`], advance, snapshot.
//!
//! One step is Stormer-Verlet with the density as a position-like variable:
//!   v += dt/2 a(n);                          (kick)
//!   rho += dt drho(x(n), v(n+1/2));          (continuity pass, Eq. 4)
//!   x += dt v;  t += dt;                     (drift)
//!   a(n+1) = evaluate();  v += dt/2 a(n+1).  (force pass, Eq. 3, 5-9; kick)
//! Second order and symplectic for the acoustic (rho, v) system: it keeps the
//! amplitude of sound waves exactly for omega dt < 2. We measured the
//! one-evaluation kick-drift-kick that updates rho and v together at their half
//! step (and PySPH-style predict-evaluate-correct): both amplify acoustic modes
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
use crate::correction::{correction_matrix, gather_band_moments, moment_band, Corrected, Sym2};
use crate::coupling::{interface_pressure_force, pairwise_reaction_force};
use crate::eos::Tait;
use crate::forces::{continuity_band, continuity_rate, gather_band_sums, momentum_band, momentum_cached_band, momentum_rate, BandPairs, ChunkPairs, PairInputs, PairParams, Plain};
use crate::particles::Particles;
use cosim_proto::{BlowUp, EosReference, FluidConfig, FluidLoads, FluidSnapshot, Kernel as ProtoKernel, PairSweep, Probe, ProbeKind, SolidKinematics, StepStats, WallMotion};
use rayon::prelude::*;
use sph::reduce::{first_index, fixed_order_sum, max_of};
use sph::{fill_rect, tile_rect, walls_within_reach, CellGrid, Kernel, KernelKind, Rect};
use std::time::Instant;

/// The pair loop's view of the particle arrays (`no_wall_attraction`: no
/// fluid-dummy pair attracts). A macro, not a function: it borrows the fields
/// one by one, so the loop can write the others (drho, ax, ay).
macro_rules! pair_inputs {
    ($p:expr, $no_wall_attraction:expr) => {
        PairInputs {
            x: &$p.x,
            y: &$p.y,
            vx: &$p.vx,
            vy: &$p.vy,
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

#[derive(Debug, thiserror::Error)]
pub enum FluidError {
    #[error("invalid configuration: {0}")]
    Config(String),
    #[error("invalid request: {0}")]
    Request(String),
}

/// Re-sort fluid storage into cell order every this many steps.
const RESORT_EVERY: u64 = 20;
/// Fluid particles per task of the pair loops (fixed: results do not depend on threads).
const CHUNK: usize = 512;

pub struct FluidSolver {
    pub cfg: FluidConfig,
    pub parts: Particles,
    kernel: Kernel,
    eos: Tait,
    pair: PairParams,
    grid: CellGrid,
    domain: Rect,
    pub c: f64,
    pub h: f64,
    pub t: f64,
    pub step: u64,
    g: [f64; 2],
    motion: Option<WallMotion>,
    /// Interface of the solid: coupling index, outward normal, segment length.
    iface: Vec<(usize, [f64; 2], f64)>,
    /// The outward normal of each coupling particle that has one (interface
    /// particles but corners), for the penetration check.
    iface_normal: Vec<Option<[f64; 2]>>,
    /// Loads of the last evaluation (length n_solid).
    pub loads: FluidLoads,
    /// The re-sort's buffers (`Particles::permute_fluid`).
    scratch: Vec<f64>,
    id_scratch: Vec<u32>,
    pairs: Vec<ChunkPairs>,
    /// The symmetric sweep's bands (option `pair_sweep`).
    bands: Vec<BandPairs>,
    symmetric: bool,
    /// Option `kernel_correction`: each fluid particle's L of the last
    /// evaluation (`correction.rs`); empty when off.
    correction: Vec<Sym2>,
    wall_reaction: [f64; 2],
    /// Momentum-conserving option: the pairwise reaction on each wall or
    /// solid dummy of the last evaluation (kept to spare an allocation per step).
    reaction: Vec<[f64; 2]>,
    blow_up: Option<BlowUp>,
    /// The solid's coupling particles as last exchanged: time, and per
    /// particle x, y, vx, vy, ax, ay (for the extrapolation between exchanges).
    solid_exchange: (f64, Vec<[f64; 6]>),
    /// `total_mass`'s buffer: the stored particles' masses by id (ids run
    /// 0..n at set-up), kept between calls; and the mass removed so far with
    /// `remove_escaped`.
    mass_by_id: Vec<f64>,
    escaped_mass: f64,
}

fn kernel_kind(k: i32) -> Result<KernelKind, FluidError> {
    match ProtoKernel::try_from(k) {
        Ok(ProtoKernel::Gaussian) => Ok(KernelKind::Gaussian),
        Ok(ProtoKernel::WendlandC2) => Ok(KernelKind::WendlandC2),
        Err(_) => Err(FluidError::Config(format!("unknown kernel {k}"))),
    }
}

/// What the coordinator must know of this discretisation (`Describe`): the
/// kernel's support at h = h_factor dp, and the wall layers that fill it.
pub fn describe(cfg: &FluidConfig) -> Result<cosim_proto::FluidDescription, FluidError> {
    for (name, v) in [("dp", cfg.dp), ("h_factor", cfg.h_factor)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(FluidError::Config(format!("{name} must be positive and finite, got {v}")));
        }
    }
    let support = Kernel::new(kernel_kind(cfg.kernel)?, cfg.h_factor * cfg.dp).support();
    Ok(cosim_proto::FluidDescription { kernel_support: support, wall_layers: sph::wall_layers(support, cfg.dp) as u32 })
}

fn rect(r: &Option<cosim_proto::Rect>) -> Option<Rect> {
    r.as_ref().map(|r| Rect::new(r.x0, r.y0, r.x1, r.y1))
}

/// Prescribed wall displacement S(t) - S(0) = A cos(2 pi t / T) - A, with its
/// exact velocity and acceleration (section 5.1).
pub fn wall_motion(m: &WallMotion, t: f64) -> (f64, f64, f64) {
    let w = 2.0 * std::f64::consts::PI / m.period;
    let (s, c) = (w * t).sin_cos();
    (m.amplitude * (c - 1.0), -m.amplitude * w * s, -m.amplitude * w * w * c)
}

impl FluidSolver {
    pub fn new(cfg: FluidConfig) -> Result<Self, FluidError> {
        let bad = |s: String| Err(FluidError::Config(s));
        if cfg.contract_version / 100 != cosim_proto::CONTRACT_VERSION / 100 {
            return bad(format!("contract version {} not spoken (this solver speaks {})", cfg.contract_version, cosim_proto::CONTRACT_VERSION));
        }
        for (name, v) in [("dp", cfg.dp), ("h_factor", cfg.h_factor), ("rho0", cfg.rho0), ("depth", cfg.depth), ("sound_speed_factor", cfg.sound_speed_factor), ("gamma", cfg.gamma), ("cfl", cfg.cfl)]
        {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be positive and finite, got {v}"));
            }
        }
        if !(cfg.alpha.is_finite() && cfg.alpha >= 0.0) || !(cfg.density_diffusion.is_finite() && cfg.density_diffusion >= 0.0) {
            return bad("alpha and density_diffusion must be >= 0".into());
        }
        let domain = rect(&cfg.domain).ok_or_else(|| FluidError::Config("domain missing".into()))?;
        if !(domain.width() > 0.0 && domain.height() > 0.0) {
            return bad("domain must have positive width and height".into());
        }
        let filled: Vec<Rect> = cfg.fluid_blocks.iter().chain(&cfg.wall_blocks).map(|b| Rect::new(b.x0, b.y0, b.x1, b.y1)).collect();
        sph::check_lattice_size(&domain, &filled, cfg.dp).map_err(FluidError::Config)?;
        let g = [cfg.gravity_x, cfg.gravity_y];
        let gnorm = (g[0] * g[0] + g[1] * g[1]).sqrt();
        let dp = cfg.dp;
        let h = cfg.h_factor * dp;
        let kernel = Kernel::new(kernel_kind(cfg.kernel)?, h);
        let pair_sweep = match PairSweep::try_from(cfg.pair_sweep) {
            Ok(PairSweep::Symmetric) => true,
            Ok(PairSweep::Gather) => false,
            Err(_) => return bad(format!("unknown pair_sweep {}", cfg.pair_sweep)),
        };
        if cfg.kernel_correction && !pair_sweep {
            return bad("kernel_correction needs pair_sweep SYMMETRIC (the gather has no pass for L)".into());
        }
        // c_f = 10 sqrt(g H) (section 2.2); with no gravity, H is a velocity scale^2/g with g = 9.8.
        let c = cfg.sound_speed_factor * (gnorm.max(9.8) * cfg.depth).sqrt();
        let p0 = match EosReference::try_from(cfg.eos_reference) {
            Ok(EosReference::SoundSpeed) => cfg.rho0 * c * c / cfg.gamma,
            Ok(EosReference::PaperRhoGH) => cfg.rho0 * gnorm.max(9.8) * cfg.depth,
            Err(_) => return bad(format!("unknown eos_reference {}", cfg.eos_reference)),
        };
        let eos = Tait { rho0: cfg.rho0, p0, gamma: cfg.gamma };
        if let Some(m) = &cfg.wall_motion {
            if !(m.period > 0.0 && m.amplitude.is_finite() && m.axis <= 1) {
                return bad("wall_motion needs period > 0, finite amplitude, axis 0 or 1".into());
            }
        }

        let mut parts = Particles::default();
        // Fluid, initialised hydrostatically: p = rho0 |g| (surface - y), rho from
        // Eq. 9, and mass rho dp^2 so that every particle's volume m / rho is its
        // lattice cell. (A uniform mass rho0 dp^2 on the uniform lattice makes the
        // SPH pressure gradient rho0 / rho too weak at depth: a resting column then
        // holds a bed pressure 1.7 % above rho g H at c_f = 10 sqrt(gH), at every
        // resolution; with consistent masses it is the weight of the column.)
        for b in &cfg.fluid_blocks {
            let r = Rect::new(b.x0, b.y0, b.x1, b.y1);
            if !(r.width() > 0.0 && r.height() > 0.0) {
                return bad(format!("fluid block {r:?} is empty"));
            }
            if !(domain.contains(r.x0, r.y0) && domain.contains(r.x1, r.y1)) {
                return bad(format!("fluid block {r:?} lies outside the domain {domain:?}"));
            }
            let surface = if cfg.still_water_level > 0.0 { cfg.still_water_level } else { r.y1 };
            for [x, y] in fill_rect(&r, dp) {
                let ph = cfg.rho0 * gnorm * (surface - y).max(0.0);
                parts.x.push(x);
                parts.y.push(y);
                let rho = eos.density(ph);
                parts.rho.push(rho);
                parts.p.push(ph);
                parts.mass.push(rho * dp * dp);
            }
        }
        parts.n_fluid = parts.x.len();
        if parts.n_fluid == 0 {
            return bad("no fluid particles".into());
        }
        let blocks: Vec<Rect> = cfg.wall_blocks.iter().map(|b| Rect::new(b.x0, b.y0, b.x1, b.y1)).collect();
        // Each block tiled exactly (spacing stretched to fit), so that blocks
        // meeting at a corner leave no seam; then all of them trimmed at once
        // to the layers within the kernel's reach of where the fluid can be.
        let (mut wall_at, mut wall_area) = (Vec::new(), Vec::new());
        for &r in &blocks {
            if !(r.width() > 0.0 && r.height() > 0.0 && r.width().is_finite() && r.height().is_finite()) {
                return bad(format!("wall block {r:?} is empty"));
            }
            let (pts, area) = tile_rect(&r, dp);
            wall_area.extend(std::iter::repeat_n(area, pts.len()));
            wall_at.extend(pts);
        }
        let fluid_at: Vec<[f64; 2]> = parts.x.iter().zip(&parts.y).map(|(&x, &y)| [x, y]).collect();
        let keep = walls_within_reach(&fluid_at, &blocks, &wall_at, kernel.support(), dp);
        for (([x, y], area), _) in wall_at.into_iter().zip(wall_area).zip(keep).filter(|(_, k)| *k) {
            parts.x.push(x);
            parts.y.push(y);
            parts.wall_x0.push(x);
            parts.wall_y0.push(y);
            parts.dummy_volume.push(area);
        }
        parts.n_wall = parts.x.len() - parts.n_fluid;
        let n = parts.x.len();
        parts.vx = vec![0.0; n];
        parts.vy = vec![0.0; n];
        parts.rho.resize(n, cfg.rho0);
        parts.p.resize(n, 0.0);
        parts.dummy_ax = vec![0.0; parts.n_wall];
        parts.dummy_ay = vec![0.0; parts.n_wall];
        parts.drho = vec![0.0; parts.n_fluid];
        parts.ax = vec![0.0; parts.n_fluid];
        parts.ay = vec![0.0; parts.n_fluid];
        parts.id = (0..parts.n_fluid as u32).collect();
        let mass_by_id = vec![0.0; parts.n_fluid];

        // The grid covers the domain plus one cell; a moving tank moves inside it.
        let s = kernel.support();
        let grid = CellGrid::with_span([domain.x0 - s, domain.y0 - s], [domain.x1 + s, domain.y1 + s], s, 2);
        let pair = PairParams::new(kernel, c, cfg.alpha, g, cfg.rho0, cfg.density_diffusion);
        let motion = cfg.wall_motion;
        let mut solver = FluidSolver {
            parts,
            kernel,
            eos,
            pair,
            grid,
            domain,
            c,
            h,
            t: 0.0,
            step: 0,
            g,
            motion,
            iface: Vec::new(),
            iface_normal: Vec::new(),
            loads: FluidLoads::default(),
            scratch: Vec::new(),
            id_scratch: Vec::new(),
            pairs: Vec::new(),
            bands: Vec::new(),
            symmetric: pair_sweep,
            correction: Vec::new(),
            wall_reaction: [0.0; 2],
            reaction: Vec::new(),
            blow_up: None,
            solid_exchange: (0.0, Vec::new()),
            mass_by_id,
            escaped_mass: 0.0,
            cfg,
        };
        let solid = solver.cfg.solid.clone().unwrap_or_default();
        solver.set_solid(&solid, true)?;
        solver.evaluate();
        Ok(solver)
    }

    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }
    pub fn p0(&self) -> f64 {
        self.eos.p0
    }

    /// Takes the solid's coupling particles (the solid at step n) as dummies.
    pub fn set_solid(&mut self, s: &SolidKinematics, initial: bool) -> Result<(), FluidError> {
        s.validate().map_err(FluidError::Request)?;
        let p = &mut self.parts;
        if initial {
            let base = p.n_fluid + p.n_wall;
            p.n_solid = s.len();
            for v in [&mut p.x, &mut p.y, &mut p.vx, &mut p.vy, &mut p.p] {
                v.truncate(base);
                v.resize(base + s.len(), 0.0);
            }
            p.rho.truncate(base);
            p.rho.resize(base + s.len(), self.cfg.rho0);
            for v in [&mut p.dummy_ax, &mut p.dummy_ay, &mut p.dummy_volume] {
                v.truncate(p.n_wall);
                v.resize(p.n_wall + s.len(), 0.0);
            }
            self.loads = FluidLoads { pressure: vec![0.0; s.len()], force_x: vec![0.0; s.len()], force_y: vec![0.0; s.len()] };
        } else if s.len() != p.n_solid {
            return Err(FluidError::Request(format!("solid kinematics has {} coupling particles, Configure had {}", s.len(), p.n_solid)));
        }
        let base = p.first_solid();
        for k in 0..s.len() {
            p.x[base + k] = s.x[k];
            p.y[base + k] = s.y[k];
            p.vx[base + k] = s.vx[k];
            p.vy[base + k] = s.vy[k];
            let use_a = !self.cfg.ignore_solid_acceleration;
            p.dummy_ax[p.n_wall + k] = if use_a { s.ax[k] } else { 0.0 };
            p.dummy_ay[p.n_wall + k] = if use_a { s.ay[k] } else { 0.0 };
            p.dummy_volume[p.n_wall + k] = s.volume[k];
        }
        self.solid_exchange.0 = self.t;
        self.solid_exchange.1.clear();
        // The acceleration only where Eq. 8 uses it (`ignore_solid_acceleration`:
        // the particle-scale accelerations of a light structure are noise).
        let use_a = if self.cfg.ignore_solid_acceleration { 0.0 } else { 1.0 };
        self.solid_exchange.1.extend((0..s.len()).map(|k| [s.x[k], s.y[k], s.vx[k], s.vy[k], use_a * s.ax[k], use_a * s.ay[k]]));
        self.iface.clear();
        self.iface_normal.clear();
        self.iface_normal.resize(s.len(), None);
        for (k, &i) in s.interface_index.iter().enumerate() {
            self.iface.push((i as usize, [s.normal_x[k], s.normal_y[k]], s.segment_length[k]));
            self.iface_normal[i as usize] = Some([s.normal_x[k], s.normal_y[k]]);
        }
        // Corners (option `interface_corners`) carry a force, not a face.
        for &i in &s.corner_index {
            self.iface_normal[i as usize] = None;
        }
        Ok(())
    }

    /// Multi-rate option (several fluid substeps per exchange): the solid's
    /// coupling particles at the current time, extrapolated from the exchange
    /// with its velocity and acceleration (the latter left out with
    /// `ignore_solid_acceleration`). Unused in the paper's scheme (one
    /// substep per exchange, the solid held at step n).
    fn extrapolate_solid(&mut self) {
        let p = &mut self.parts;
        let base = p.first_solid();
        let tau = self.t - self.solid_exchange.0;
        for (k, e) in self.solid_exchange.1.iter().enumerate() {
            p.x[base + k] = e[0] + tau * (e[2] + 0.5 * tau * e[4]);
            p.y[base + k] = e[1] + tau * (e[3] + 0.5 * tau * e[5]);
            p.vx[base + k] = e[2] + tau * e[4];
            p.vy[base + k] = e[3] + tau * e[5];
        }
    }

    /// Moves the wall dummies to their prescribed position at time t.
    fn move_walls(&mut self, t: f64) {
        let Some(m) = self.motion else { return };
        let (s, v, a) = wall_motion(&m, t);
        let p = &mut self.parts;
        let (nf, nw) = (p.n_fluid, p.n_wall);
        for k in 0..nw {
            let (ox, oy) = if m.axis == 0 { (s, 0.0) } else { (0.0, s) };
            p.x[nf + k] = p.wall_x0[k] + ox;
            p.y[nf + k] = p.wall_y0[k] + oy;
            p.vx[nf + k] = if m.axis == 0 { v } else { 0.0 };
            p.vy[nf + k] = if m.axis == 0 { 0.0 } else { v };
            p.dummy_ax[k] = if m.axis == 0 { a } else { 0.0 };
            p.dummy_ay[k] = if m.axis == 0 { 0.0 } else { a };
        }
    }

    /// The evaluation pipeline at the current state (see the module docs).
    fn evaluate(&mut self) {
        self.move_walls(self.t);
        if self.step.is_multiple_of(RESORT_EVERY) {
            self.resort();
        }
        let p = &mut self.parts;
        let (nf, nd) = (p.n_fluid, p.n_dummy());
        // Fluid first in each cell: the dummies' sums walk the fluid alone.
        self.grid.rebuild_split(&p.x, &p.y, nf);
        let eos = self.eos;
        // Equation of state (Eq. 3).
        p.p[..nf].par_iter_mut().zip(p.rho[..nf].par_iter()).with_min_len(1024).for_each(|(pp, &r)| *pp = eos.pressure(r));
        // Dummy pressure and density (Eq. 8-9).
        {
            let (x, y, grid, kernel, g) = (&p.x, &p.y, &self.grid, &self.kernel, self.g);
            let (fp, frho) = p.p.split_at_mut(nf);
            let (fr, drh) = p.rho.split_at_mut(nf);
            let (fp, fr): (&[f64], &[f64]) = (fp, fr);
            let (dax, day) = (&p.dummy_ax, &p.dummy_ay);
            let floor = self.cfg.wall_pressure_floor;
            frho[..nd].par_iter_mut().zip(drh[..nd].par_iter_mut()).enumerate().with_min_len(256).for_each(|(k, (pd, rd))| {
                let (pp, rr) = adami_wall_pressure(x[nf + k], y[nf + k], [dax[k], day[k]], g, kernel, grid, x, y, fp, fr, nf, &eos, None);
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
        if self.symmetric {
            self.bands.resize_with(grid.n_bands(), BandPairs::default);
            if corrected {
                // Kernel-gradient correction: the moments and the pairs, each
                // particle's L, then the momentum over the cached pairs.
                self.bands.par_iter_mut().enumerate().with_max_len(1).for_each(|(k, band)| moment_band(k, grid, &inp, pair, band));
                let bands = &self.bands;
                self.correction.resize(nf, [1.0, 0.0, 1.0]);
                self.correction.par_iter_mut().enumerate().with_min_len(1024).for_each(|(i, l)| *l = correction_matrix(gather_band_moments(i, grid, bands)));
                let grad = Corrected { l: &self.correction, n_fluid: nf };
                self.bands.par_iter_mut().with_max_len(1).for_each(|band| momentum_cached_band(&inp, pair, &grad, band));
            } else {
                self.bands.par_iter_mut().enumerate().with_max_len(1).for_each(|(k, band)| momentum_band(k, grid, &inp, pair, band));
            }
            let (bands, g) = (&self.bands, self.g);
            p.ax[..nf].par_iter_mut().zip(p.ay[..nf].par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, (ax, ay))| {
                let [a, b] = gather_band_sums(i, grid, bands);
                *ax = a + g[0];
                *ay = b + g[1];
            });
        } else {
            self.pairs.resize_with(nf.div_ceil(CHUNK), ChunkPairs::default);
            p.ax.par_chunks_mut(CHUNK).zip(p.ay.par_chunks_mut(CHUNK)).zip(self.pairs.par_iter_mut()).enumerate().for_each(|(c, ((ax, ay), cache))| {
                cache.clear();
                for k in 0..ax.len() {
                    cache.start.push(cache.j.len() as u32);
                    let (a, b) = momentum_rate(c * CHUNK + k, grid, &inp, pair, cache);
                    ax[k] = a;
                    ay[k] = b;
                }
                cache.start.push(cache.j.len() as u32);
            });
        }
        if self.cfg.momentum_conserving_interface {
            // Walls and solid dummies in one pass; the walls' total in index order.
            let f = &mut self.reaction;
            f.resize(nd, [0.0; 2]);
            if corrected {
                let grad = Corrected { l: &self.correction, n_fluid: nf };
                f.par_iter_mut().enumerate().with_min_len(64).for_each(|(k, f)| *f = pairwise_reaction_force(nf + k, grid, &inp, pair, &grad));
            } else {
                f.par_iter_mut().enumerate().with_min_len(64).for_each(|(k, f)| *f = pairwise_reaction_force(nf + k, grid, &inp, pair, &Plain));
            }
            self.wall_reaction = [f[..p.n_wall].iter().map(|v| v[0]).sum(), f[..p.n_wall].iter().map(|v| v[1]).sum()];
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
                    loads.force_x[k] = f[k][0];
                    loads.force_y[k] = f[k][1];
                }
            } else {
                loads.force_x.iter_mut().for_each(|v| *v = 0.0);
                loads.force_y.iter_mut().for_each(|v| *v = 0.0);
                let (x, y, kernel, g, eos) = (&p.x, &p.y, &self.kernel, self.g, &self.eos);
                let (dax, day, nw) = (&p.dummy_ax, &p.dummy_ay, p.n_wall);
                for &(k, n, ds) in &self.iface {
                    let d = base + k;
                    let (pk, _) = adami_wall_pressure(x[d], y[d], [dax[nw + k], day[nw + k]], g, kernel, grid, x, y, &p.p, &p.rho, nf, eos, Some(n));
                    let pk = if self.cfg.no_interface_suction { pk.max(0.0) } else { pk };
                    let f = interface_pressure_force(pk, ds, n);
                    loads.force_x[k] = f[0];
                    loads.force_y[k] = f[1];
                }
            }
        }
    }

    /// Re-orders fluid storage by cell for cache locality (the grid of the last
    /// rebuild gives the order).
    fn resort(&mut self) {
        let nf = self.parts.n_fluid;
        self.grid.rebuild(&self.parts.x[..nf], &self.parts.y[..nf]);
        self.parts.permute_fluid(self.grid.sorted_indices(), &mut self.scratch, &mut self.id_scratch);
    }

    /// Eq. 24, fluid terms: min(cfl h / (c_f + v_max), 0.25 sqrt(h / |g|)).
    pub fn stable_dt(&self) -> f64 {
        let vmax = self.v_max();
        let acoustic = self.cfg.cfl * self.h / (self.c + vmax);
        let gn = (self.g[0] * self.g[0] + self.g[1] * self.g[1]).sqrt();
        if gn > 0.0 {
            acoustic.min(0.25 * (self.h / gn).sqrt())
        } else {
            acoustic
        }
    }

    pub fn v_max(&self) -> f64 {
        let p = &self.parts;
        max_of(p.n_fluid, |i| (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]).sqrt())
    }

    /// One Stormer-Verlet step of size dt (see the module docs).
    fn substep(&mut self, dt: f64) {
        let nf = self.parts.n_fluid;
        let half = 0.5 * dt;
        self.kick(half);
        // Walls at mid-step velocity for the continuity pass (positions stay
        // those of the last grid; the pass shifts everything by dt/2 v).
        if let Some(m) = self.motion {
            let (_, v, _) = wall_motion(&m, self.t + half);
            let p = &mut self.parts;
            for k in 0..p.n_wall {
                if m.axis == 0 {
                    p.vx[nf + k] = v
                } else {
                    p.vy[nf + k] = v
                }
            }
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
                    let [div, diff] = gather_band_sums(i, grid, bands);
                    *dr = rho[i] * div + coef * diff;
                });
            } else {
                p.drho.par_chunks_mut(CHUNK).zip(self.pairs.par_iter()).enumerate().for_each(|(c, (dr, cache))| {
                    for k in 0..dr.len() {
                        let (a, b) = (cache.start[k] as usize, cache.start[k + 1] as usize);
                        dr[k] = continuity_rate(c * CHUNK + k, &cache.j[a..b], &cache.gf[a..b], &inp, pair);
                    }
                });
            }
            let (x, y, rho) = (&mut p.x[..nf], &mut p.y[..nf], &mut p.rho[..nf]);
            let (vx, vy, dr) = (&p.vx, &p.vy, &p.drho);
            x.par_iter_mut().zip(y.par_iter_mut()).zip(rho.par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, ((x, y), r))| {
                *r += dt * dr[i];
                *x += dt * vx[i];
                *y += dt * vy[i];
            });
        }
        self.t += dt;
        self.step += 1;
        self.evaluate();
        self.kick(half);
    }

    fn kick(&mut self, h: f64) {
        let p = &mut self.parts;
        let nf = p.n_fluid;
        let (ax, ay) = (&p.ax, &p.ay);
        p.vx[..nf].par_iter_mut().zip(p.vy[..nf].par_iter_mut()).enumerate().with_min_len(1024).for_each(|(i, (vx, vy))| {
            *vx += h * ax[i];
            *vy += h * ay[i];
        });
    }

    /// Option `remove_escaped`: removes the fluid particles outside the domain
    /// (with a finite state: NaN stays a blow-up) and re-evaluates the rates
    /// without them. Returns how many, and the first (lowest id) as a record.
    fn remove_escaped(&mut self) -> Option<(u64, BlowUp)> {
        let (p, d) = (&self.parts, &self.domain);
        let out = |i: usize| p.x[i].is_finite() && p.y[i].is_finite() && !d.contains(p.x[i], p.y[i]);
        first_index(p.n_fluid, out)?;
        let nf = p.n_fluid;
        let (gone, kept): (Vec<u32>, Vec<u32>) = (0..nf as u32).partition(|&i| out(i as usize));
        let k = *gone.iter().min_by_key(|&&i| p.id[i as usize]).unwrap() as usize;
        let first = BlowUp {
            step: self.step,
            time: self.t,
            particle: p.id[k] as u64,
            reason: format!("fluid particle {} left the domain at ({:.6}, {:.6}): removed (fluid.remove_escaped)", p.id[k], p.x[k], p.y[k]),
        };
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
        let bad = |i: usize| {
            let v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
            !(p.x[i].is_finite() && p.y[i].is_finite() && v2.is_finite() && p.rho[i].is_finite()) || !d.contains(p.x[i], p.y[i]) || v2 > c * c
        };
        let i = first_index(p.n_fluid, bad)?;
        let v = (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]).sqrt();
        let reason = if !(p.x[i].is_finite() && p.y[i].is_finite() && v.is_finite() && p.rho[i].is_finite()) {
            "NaN or infinite state".to_string()
        } else if !d.contains(p.x[i], p.y[i]) {
            format!("left the domain at ({:.6}, {:.6})", p.x[i], p.y[i])
        } else {
            format!("speed {v:.4} m/s above the sound speed {c:.4} m/s")
        };
        Some(BlowUp { step: self.step, time: self.t, particle: p.id[i] as u64, reason: format!("fluid particle {}: {reason}", p.id[i]) })
    }

    /// A fluid particle inside the solid: behind the surface of its nearest
    /// interface particle (within dp) by more than dp / 4, or, with no
    /// interface particle within dp, closer than dp / 4 to any solid particle
    /// (deep in the body's lattice). Corner particles (no normal, or the
    /// chord's with `interface_corners`) do not decide: flow squeezing past a
    /// sharp corner comes close to it without crossing either face. Only
    /// fluid in the solid's bounding box is tested.
    pub fn fluid_inside_solid(&self) -> Option<BlowUp> {
        let p = &self.parts;
        if p.n_solid == 0 {
            return None;
        }
        let base = p.first_solid();
        let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
        for k in base..base + p.n_solid {
            lo = [lo[0].min(p.x[k]), lo[1].min(p.y[k])];
            hi = [hi[0].max(p.x[k]), hi[1].max(p.y[k])];
        }
        let dp = self.cfg.dp;
        let normal = &self.iface_normal;
        // What decides for fluid particle i: the nearest interface particle
        // within dp (index, offset, normal) or, with none, a solid particle
        // within dp / 4 (deep).
        let verdict = |i: usize| -> Option<(usize, [f64; 2], Option<[f64; 2]>)> {
            if p.x[i] < lo[0] - dp || p.x[i] > hi[0] + dp || p.y[i] < lo[1] - dp || p.y[i] > hi[1] + dp {
                return None;
            }
            let (mut face, mut deep): (Option<(usize, f64, f64, f64, [f64; 2])>, Option<(usize, f64, f64)>) = (None, None);
            self.grid.for_each_neighbour(p.x[i], p.y[i], dp * dp, &p.x, &p.y, |j, dx, dy, r2| {
                if j < base {
                    return;
                }
                match normal[j - base] {
                    Some(n) if face.is_none_or(|f| r2 < f.3) => face = Some((j - base, dx, dy, r2, n)),
                    Some(_) => {}
                    None if r2 < 0.0625 * dp * dp && deep.is_none() => deep = Some((j - base, dx, dy)),
                    None => {}
                }
            });
            match face {
                Some((k, dx, dy, _, n)) => (dx * n[0] + dy * n[1] < -0.25 * dp).then_some((k, [dx, dy], Some(n))),
                None => deep.map(|(k, dx, dy)| (k, [dx, dy], None)),
            }
        };
        let hit = first_index(p.n_fluid, |i| verdict(i).is_some())?;
        let (k, d, n) = verdict(hit)?;
        let (sx, sy) = (p.x[base + k], p.y[base + k]);
        let why = match n {
            Some(n) => format!("{:.3} dp behind the face of coupling particle {k} at ({sx:.6}, {sy:.6}), normal ({:.3}, {:.3})", -(d[0] * n[0] + d[1] * n[1]) / dp, n[0], n[1]),
            None => format!("{:.3} dp from coupling particle {k} at ({sx:.6}, {sy:.6}), no interface particle within dp", d[0].hypot(d[1]) / dp),
        };
        Some(BlowUp { step: self.step, time: self.t, particle: p.id[hit] as u64, reason: format!("fluid particle {} entered the solid at ({:.6}, {:.6}): {why}", p.id[hit], p.x[hit], p.y[hit]) })
    }

    /// Advances from `t` to `t + dt` in substeps no larger than the stable step,
    /// with the solid's coupling particles (step n) as dummies.
    pub fn advance(&mut self, t: f64, dt: f64, solid: Option<&SolidKinematics>) -> Result<(FluidLoads, f64, StepStats), FluidError> {
        if !(t.is_finite() && dt.is_finite() && dt > 0.0) {
            return Err(FluidError::Request(format!("t = {t} and dt = {dt} must be finite with dt > 0")));
        }
        if (t - self.t).abs() > 1e-9 * (1.0 + t.abs()) {
            return Err(FluidError::Request(format!("t = {t} does not match the solver's time {}", self.t)));
        }
        if let Some(b) = &self.blow_up {
            return Err(FluidError::Request(format!("solver stopped after a blow-up: {}", b.reason)));
        }
        if let Some(s) = solid {
            if !(s.is_empty() && self.parts.n_solid == 0) {
                self.set_solid(s, false)?;
            }
        }
        let start = Instant::now();
        let t_end = t + dt;
        let mut substeps = 0;
        let (mut escaped, mut first_escape) = (0u64, None);
        // What is left after the last substep is rounding of t (an ulp of t can
        // exceed 1e-12 dt late in a fine run, and a sliver substep then cost a
        // whole evaluation: 12 % more fluid steps on the gate at dp 0.0005).
        while t_end - self.t > 1e-6 * dt {
            // Equal substeps over what is left, none above the stable step
            // (one substep of t_end - t when dt is within it, the paper's).
            let left = t_end - self.t;
            // (1e-6: t_end - t carries the rounding of t + dt, which late in
            // a run exceeds 1e-12 of the step.)
            let n = (left / self.stable_dt() * (1.0 - 1e-6)).ceil().max(1.0);
            let h = if n == 1.0 { left } else { left / n };
            if substeps > 0 {
                self.extrapolate_solid();
            }
            self.substep(h);
            substeps += 1;
            if self.cfg.remove_escaped {
                if let Some((m, b)) = self.remove_escaped() {
                    escaped += m;
                    first_escape = first_escape.or(Some(b));
                }
            }
            if let Some(b) = self.check_blow_up() {
                self.blow_up = Some(b);
                break;
            }
        }
        let mut penetration = None;
        if self.blow_up.is_none() {
            match self.fluid_inside_solid() {
                Some(b) if self.cfg.penetration_warn_only => penetration = Some(b),
                b => self.blow_up = b,
            }
        }
        // Land exactly on t_end so coordinator and solver clocks agree.
        if self.blow_up.is_none() {
            self.t = t_end;
        }
        let mut stats = self.stats();
        stats.substeps = substeps;
        stats.compute_seconds = start.elapsed().as_secs_f64();
        stats.blow_up = self.blow_up.clone();
        stats.penetrations = penetration.is_some() as u64;
        stats.first_penetration = penetration;
        stats.escaped = escaped;
        stats.first_escape = first_escape;
        stats.escaped_mass = self.escaped_mass;
        Ok((self.loads.clone(), self.stable_dt(), stats))
    }

    pub fn stats(&mut self) -> StepStats {
        let mass = self.total_mass();
        let p = &self.parts;
        let m = &p.mass;
        let n = p.n_fluid;
        StepStats {
            v_max: self.v_max(),
            kinetic_energy: fixed_order_sum(n, |i| 0.5 * m[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i])),
            momentum_x: fixed_order_sum(n, |i| m[i] * p.vx[i]),
            momentum_y: fixed_order_sum(n, |i| m[i] * p.vy[i]),
            mass,
            ..Default::default()
        }
    }

    /// Total fluid mass, summed in creation order (so the bits do not depend on
    /// the cell re-sorting of storage): each particle's mass never changes.
    /// Removed particles (`remove_escaped`) count zero.
    pub fn total_mass(&mut self) -> f64 {
        let (p, by_id) = (&self.parts, &mut self.mass_by_id);
        by_id.fill(0.0);
        for (k, &id) in p.id.iter().enumerate() {
            by_id[id as usize] = p.mass[k];
        }
        by_id.iter().sum()
    }

    /// Pairs of the last momentum pass within the kernel's support:
    /// [fluid-fluid (each once), fluid-dummy]. A particle's neighbour count
    /// is what the pair loop's cost follows: on the initial lattice the
    /// Gaussian's 3h = 3.99 dp holds 44 neighbours, in a developed flow about
    /// pi (3.99)^2 - 1 = 49 (the fluid_step example prints both).
    pub fn pair_counts(&self) -> [u64; 2] {
        let nf = self.parts.n_fluid as u32;
        let mut n = [0u64; 2];
        if self.symmetric {
            for band in &self.bands {
                let mut start = 0usize;
                for &[a, _, end] in &band.heads {
                    for &[b, _] in &band.idx[start..end as usize] {
                        n[usize::from(a >= nf || b >= nf)] += 1;
                    }
                    start = end as usize;
                }
            }
        } else {
            for c in &self.pairs {
                for &j in &c.j {
                    n[usize::from(j >= nf)] += 1;
                }
            }
            n[0] /= 2;
        }
        n
    }

    /// Mass removed with `remove_escaped` since the start, kg/m.
    pub fn escaped_mass(&self) -> f64 {
        self.escaped_mass
    }

    /// Fluid mass times acceleration summed (N/m): with the force balance of
    /// the momentum-conserving interface this equals M g plus the reactions.
    pub fn total_fluid_force(&self) -> [f64; 2] {
        let p = &self.parts;
        let m = &p.mass;
        [fixed_order_sum(p.n_fluid, |i| m[i] * p.ax[i]), fixed_order_sum(p.n_fluid, |i| m[i] * p.ay[i])]
    }

    /// Reaction of every wall dummy at the last evaluation (N/m), the same
    /// pairwise form as the solid's; computed only with the momentum-conserving
    /// interface (otherwise zero).
    pub fn total_wall_reaction(&self) -> [f64; 2] {
        self.wall_reaction
    }

    /// Probe values in configured order.
    pub fn probe_values(&self) -> Vec<f64> {
        self.cfg.probes.iter().map(|pr| self.probe(pr)).collect()
    }

    fn probe(&self, pr: &Probe) -> f64 {
        let shift = match &self.motion {
            Some(m) => {
                let s = wall_motion(m, self.t).0;
                if m.axis == 0 {
                    [s, 0.0]
                } else {
                    [0.0, s]
                }
            }
            None => [0.0, 0.0],
        };
        // Probe positions are in the tank's frame: they move with the walls.
        let (px, py) = (pr.x + shift[0], pr.y + shift[1]);
        match ProbeKind::try_from(pr.kind) {
            Ok(ProbeKind::ProbeSurfaceElevation) => crate::probes::surface_elevation(px, &self.parts, self.grid_fluid(), &self.kernel, self.domain) - shift[1],
            Ok(ProbeKind::ProbePressure) => crate::probes::pressure_at(px, py, &self.parts, self.grid_fluid(), &self.kernel),
            Ok(ProbeKind::ProbeFrontX) => {
                let p = &self.parts;
                (0..p.n_fluid).map(|i| p.x[i]).fold(f64::NEG_INFINITY, f64::max) - shift[0]
            }
            _ => f64::NAN,
        }
    }

    /// The current grid (rebuilt at the last evaluation; positions have not moved since).
    fn grid_fluid(&self) -> &CellGrid {
        &self.grid
    }

    pub fn snapshot(&self, particles: bool) -> FluidSnapshot {
        let mut s = FluidSnapshot { t: self.t, probe_values: self.probe_values(), ..Default::default() };
        if particles {
            let p = &self.parts;
            let nf = p.n_fluid;
            let n = nf + p.n_wall;
            // Fluid in creation order, then walls.
            let mut order: Vec<usize> = (0..nf).collect();
            order.sort_unstable_by_key(|&k| p.id[k]);
            order.extend(nf..n);
            s.x = order.iter().map(|&i| p.x[i]).collect();
            s.y = order.iter().map(|&i| p.y[i]).collect();
            s.vx = order.iter().map(|&i| p.vx[i]).collect();
            s.vy = order.iter().map(|&i| p.vy[i]).collect();
            s.pressure = order.iter().map(|&i| p.p[i]).collect();
            s.density = order.iter().map(|&i| p.rho[i]).collect();
            s.fluid_count = nf as u64;
        }
        s
    }
}
