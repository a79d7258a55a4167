//! Setting up a [`FluidSolver`] from its configuration, in named stages.

use super::*;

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
    Ok(cosim_proto::FluidDescription { kernel_support: support, wall_layers: sph::wall_layers(support, cfg.dp) as u32, options: vec!["retake".into(), "moving_walls".into()] })
}

fn moving_wall_shape(k: usize, w: &cosim_proto::MovingWall) -> Result<sph::Shape, FluidError> {
    let shape = w.shape.as_ref().and_then(|s| s.kind.as_ref()).map(cosim_serve::shape).ok_or_else(|| FluidError::Config(format!("moving_walls[{k}] has no shape")))?;
    match shape.invalid() {
        Some(why) => Err(FluidError::Config(format!("moving_walls[{k}]: {why}"))),
        None => Ok(shape),
    }
}

fn rect(r: &Option<cosim_proto::Rect>) -> Option<Rect> {
    r.as_ref().map(|r| Rect::new(r.x0, r.y0, r.x1, r.y1))
}

/// The discretisation the configuration asks for, checked: domain, kernel,
/// sound speed (section 2.2), Tait's Eq. 3, the pair sweep.
struct Scheme {
    domain: Rect,
    kernel: Kernel,
    h: f64,
    c: f64,
    eos: Tait,
    g: [f64; 2],
    gnorm: f64,
    symmetric: bool,
}

fn check(cfg: &FluidConfig) -> Result<Scheme, FluidError> {
    let bad = |s: String| Err(FluidError::Config(s));
    if cfg.contract_version / 100 != cosim_proto::CONTRACT_VERSION / 100 {
        return Err(FluidError::Unsupported(format!("contract version {} not spoken (this solver speaks {})", cfg.contract_version, cosim_proto::CONTRACT_VERSION)));
    }
    if !(cfg.dp.is_finite() && cfg.dp > 0.0) {
        return bad(format!("dp must be positive and finite, got {}", cfg.dp));
    }
    use cosim_proto::bounds;
    for (name, v, r) in cfg.ranges() {
        bounds::check(name, v, r).map_err(FluidError::Config)?;
    }
    bounds::gravity(cfg.gravity_x, cfg.gravity_y).map_err(FluidError::Config)?;
    for (name, n) in [("fluid_blocks", cfg.fluid_blocks.len()), ("wall_blocks", cfg.wall_blocks.len()), ("wall_shapes", cfg.wall_shapes.len()), ("probes", cfg.probes.len())] {
        bounds::items(name, n).map_err(FluidError::Config)?;
    }
    bounds::length("still_water_level", cfg.still_water_level).map_err(FluidError::Config)?;
    let domain = rect(&cfg.domain).ok_or_else(|| FluidError::Config("domain missing".into()))?;
    if !(domain.width() > 0.0 && domain.height() > 0.0) {
        return bad("domain must have positive width and height".into());
    }
    for (k, p) in cfg.probes.iter().enumerate() {
        if !domain.contains(p.x, p.y) {
            return bad(format!("probes[{k}] ({}, {}) lies outside the domain", p.x, p.y));
        }
        cosim_proto::ProbeKind::answered(p.kind, &cosim_proto::ProbeKind::FLUID, k).map_err(FluidError::Config)?;
    }
    // Every block and wall shape is counted by its bounds (what `fill`
    // lays its lattice over) and must lie in the domain (the walls' reach
    // is flood-filled over their bounds), before anything is allocated.
    let mut filled: Vec<Rect> = cfg.fluid_blocks.iter().chain(&cfg.wall_blocks).map(|b| Rect::new(b.x0, b.y0, b.x1, b.y1)).collect();
    for (k, s) in cfg.wall_shapes.iter().enumerate() {
        let shape = s.kind.as_ref().map(cosim_serve::shape).ok_or_else(|| FluidError::Config(format!("wall_shapes[{k}] has no shape")))?;
        if let Some(why) = shape.invalid() {
            return bad(format!("wall_shapes[{k}]: {why}"));
        }
        filled.push(shape.bounds());
    }
    let (nf, nw) = (cfg.fluid_blocks.len(), cfg.wall_blocks.len());
    for (k, r) in filled.iter().enumerate().skip(nf) {
        if !(domain.contains(r.x0, r.y0) && domain.contains(r.x1, r.y1)) {
            let which = if k < nf + nw { format!("wall_blocks[{}]", k - nf) } else { format!("wall_shapes[{}]", k - nf - nw) };
            return bad(format!("{which} {r:?} lies outside the domain {domain:?}"));
        }
    }
    let g = [cfg.gravity_x, cfg.gravity_y];
    let gnorm = (g[0] * g[0] + g[1] * g[1]).sqrt();
    let h = cfg.h_factor * cfg.dp;
    let kernel = Kernel::new(kernel_kind(cfg.kernel)?, h);
    let symmetric = match PairSweep::try_from(cfg.pair_sweep) {
        Ok(PairSweep::Symmetric) => true,
        Ok(PairSweep::Gather) => false,
        Err(_) => return bad(format!("unknown pair_sweep {}", cfg.pair_sweep)),
    };
    if cfg.kernel_correction && !symmetric {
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
    if let Some(why) = cfg.wall_motion.as_ref().and_then(cosim_proto::WallMotion::invalid) {
        return bad(format!("wall_motion: {why}"));
    }
    bounds::items("moving_walls", cfg.moving_walls.len()).map_err(FluidError::Config)?;
    for (k, w) in cfg.moving_walls.iter().enumerate() {
        let shape = moving_wall_shape(k, w)?;
        let m = w.motion.as_ref().ok_or_else(|| FluidError::Config(format!("moving_walls[{k}] has no motion")))?;
        if let Some(why) = m.invalid() {
            return bad(format!("moving_walls[{k}].motion: {why}"));
        }
        // Over the whole of its motion, inside the domain.
        let (b, (lo, hi)) = (shape.bounds(), crate::motion::reach(m));
        let (dx, dy) = if m.axis == 0 { ([lo, hi], [0.0; 2]) } else { ([0.0; 2], [lo, hi]) };
        if !(domain.contains(b.x0 + dx[0], b.y0 + dy[0]) && domain.contains(b.x1 + dx[1], b.y1 + dy[1])) {
            return bad(format!("moving_walls[{k}] {b:?} leaves the domain {domain:?} as it moves (displacements {lo} to {hi} along axis {})", m.axis));
        }
        filled.push(b);
    }
    sph::check_lattice_size(&domain, &filled, cfg.dp).map_err(FluidError::Config)?;
    Ok(Scheme { domain, kernel, h, c, eos, g, gnorm, symmetric })
}

/// Fluid, initialised hydrostatically: p = rho0 |g| (surface - y), rho from
/// Eq. 9, and mass rho dp^2 so that every particle's volume m / rho is its
/// lattice cell. (A uniform mass rho0 dp^2 on the uniform lattice makes the
/// SPH pressure gradient rho0 / rho too weak at depth: a resting column then
/// holds a bed pressure 1.7 % above rho g H at c_f = 10 sqrt(gH), at every
/// resolution; with consistent masses it is the weight of the column.)
fn fluid_particles(cfg: &FluidConfig, sc: &Scheme, parts: &mut Particles) -> Result<(), FluidError> {
    use rand::{RngExt, SeedableRng};
    let dp = cfg.dp;
    if !cosim_proto::bounds::JITTER.contains(&cfg.jitter) {
        return Err(FluidError::Config(format!("jitter must be 0 to 0.25 (of dp), got {}", cfg.jitter)));
    }
    // (Drawn even at zero jitter, which then adds exact zeros: one path.)
    let mut jitter = rand_xorshift::XorShiftRng::seed_from_u64(cfg.seed);
    for b in &cfg.fluid_blocks {
        let r = Rect::new(b.x0, b.y0, b.x1, b.y1);
        if !(r.width() > 0.0 && r.height() > 0.0) {
            return Err(FluidError::Config(format!("fluid block {r:?} is empty")));
        }
        if !(sc.domain.contains(r.x0, r.y0) && sc.domain.contains(r.x1, r.y1)) {
            return Err(FluidError::Config(format!("fluid block {r:?} lies outside the domain {:?}", sc.domain)));
        }
        let surface = if cfg.still_water_level > 0.0 { cfg.still_water_level } else { r.y1 };
        for [x, y] in fill_rect(&r, dp) {
            let (x, y) = (x + cfg.jitter * dp * jitter.random_range(-1.0..1.0), y + cfg.jitter * dp * jitter.random_range(-1.0..1.0));
            let ph = cfg.rho0 * sc.gnorm * (surface - y).max(0.0);
            parts.x.push(x);
            parts.y.push(y);
            let rho = sc.eos.density(ph);
            parts.rho.push(rho);
            parts.p.push(ph);
            parts.mass.push(rho * dp * dp);
        }
    }
    parts.n_fluid = parts.x.len();
    if parts.n_fluid == 0 {
        return Err(FluidError::Config("no fluid particles".into()));
    }
    Ok(())
}

/// Wall dummies (Eq. 8-9's): each block tiled exactly (spacing stretched to
/// fit), so that blocks meeting at a corner leave no seam; then all of them
/// trimmed at once to the layers within the kernel's reach of where the
/// fluid can be.
fn wall_particles(cfg: &FluidConfig, kernel: &Kernel, parts: &mut Particles) -> Result<Vec<u16>, FluidError> {
    let dp = cfg.dp;
    let blocks: Vec<Rect> = cfg.wall_blocks.iter().map(|b| Rect::new(b.x0, b.y0, b.x1, b.y1)).collect();
    let (mut wall_at, mut wall_area) = (Vec::new(), Vec::new());
    for &r in &blocks {
        if !(r.width() > 0.0 && r.height() > 0.0 && r.width().is_finite() && r.height().is_finite()) {
            return Err(FluidError::Config(format!("wall block {r:?} is empty")));
        }
        let (pts, area) = tile_rect(&r, dp);
        wall_area.extend(std::iter::repeat_n(area, pts.len()));
        wall_at.extend(pts);
    }
    let mut shapes: Vec<sph::Shape> = blocks.iter().map(|&r| sph::Shape::Rect(r)).collect();
    for (k, s) in cfg.wall_shapes.iter().enumerate() {
        let shape = s.kind.as_ref().map(cosim_serve::shape).ok_or_else(|| FluidError::Config(format!("wall_shapes[{k}] has no shape")))?;
        if let Some(why) = shape.invalid() {
            return Err(FluidError::Config(format!("wall_shapes[{k}]: {why}")));
        }
        let pts = shape.fill(dp);
        if pts.is_empty() {
            return Err(FluidError::Config(format!("wall_shapes[{k}] holds no lattice point at dp = {dp}")));
        }
        wall_area.extend(std::iter::repeat_n(dp * dp, pts.len()));
        wall_at.extend(pts);
        shapes.push(shape);
    }
    let fluid_at: Vec<[f64; 2]> = parts.x.iter().zip(&parts.y).map(|(&x, &y)| [x, y]).collect();
    let keep = walls_within_reach(&fluid_at, &shapes, &wall_at, kernel.support(), dp);
    let tank = if cfg.wall_motion.is_some() { 0 } else { FIXED };
    let mut mover = Vec::new();
    for (([x, y], area), _) in wall_at.into_iter().zip(wall_area).zip(keep).filter(|(_, k)| *k) {
        parts.x.push(x);
        parts.y.push(y);
        parts.wall_x0.push(x);
        parts.wall_y0.push(y);
        parts.dummy_volume.push(area);
        mover.push(tank);
    }
    // Moving walls whole: the fluid may meet any part of them.
    let first = u16::from(cfg.wall_motion.is_some());
    for (k, w) in cfg.moving_walls.iter().enumerate() {
        let pts = moving_wall_shape(k, w)?.fill(dp);
        if pts.is_empty() {
            return Err(FluidError::Config(format!("moving_walls[{k}] holds no lattice point at dp = {dp}")));
        }
        for [x, y] in pts {
            parts.x.push(x);
            parts.y.push(y);
            parts.wall_x0.push(x);
            parts.wall_y0.push(y);
            parts.dummy_volume.push(dp * dp);
            mover.push(first + k as u16);
        }
    }
    parts.n_wall = parts.x.len() - parts.n_fluid;
    Ok(mover)
}

/// Every per-particle array at its length, at rest.
fn size_arrays(parts: &mut Particles, rho0: f64) {
    let n = parts.x.len();
    parts.vx = vec![0.0; n];
    parts.vy = vec![0.0; n];
    parts.rho.resize(n, rho0);
    parts.p.resize(n, 0.0);
    parts.dummy_ax = vec![0.0; parts.n_wall];
    parts.dummy_ay = vec![0.0; parts.n_wall];
    parts.drho = vec![0.0; parts.n_fluid];
    parts.ax = vec![0.0; parts.n_fluid];
    parts.ay = vec![0.0; parts.n_fluid];
    parts.id = (0..parts.n_fluid as u32).collect();
}

pub(super) fn build(cfg: FluidConfig) -> Result<FluidSolver, FluidError> {
    let sc = check(&cfg)?;
    let mut parts = Particles::default();
    fluid_particles(&cfg, &sc, &mut parts)?;
    let mover = wall_particles(&cfg, &sc.kernel, &mut parts)?;
    size_arrays(&mut parts, cfg.rho0);
    let mass_by_id = vec![0.0; parts.n_fluid];
    // The grid covers the domain plus one cell; a moving tank moves inside it.
    let (domain, kernel, s) = (sc.domain, sc.kernel, sc.kernel.support());
    let grid = CellGrid::with_span([domain.x0 - s, domain.y0 - s], [domain.x1 + s, domain.y1 + s], s, 2);
    let pair = PairParams::new(kernel, sc.c, cfg.alpha, sc.g, cfg.rho0, cfg.density_diffusion);
    let motions: Vec<cosim_proto::WallMotion> = cfg.wall_motion.iter().chain(cfg.moving_walls.iter().filter_map(|w| w.motion.as_ref())).cloned().collect();
    let mut solver = FluidSolver {
        parts,
        kernel,
        eos: sc.eos,
        pair,
        grid,
        domain,
        c: sc.c,
        h: sc.h,
        t: 0.0,
        step: 0,
        g: sc.g,
        tank_moves: cfg.wall_motion.is_some(),
        moved: vec![(0.0, 0.0, 0.0); motions.len()],
        motions,
        mover,
        iface: Vec::new(),
        iface_normal: Vec::new(),
        loads: FluidLoads::default(),
        scratch: Vec::new(),
        id_scratch: Vec::new(),
        pairs: Vec::new(),
        bands: Vec::new(),
        symmetric: sc.symmetric,
        correction: Vec::new(),
        wall_reaction: [0.0; 2],
        reaction: Vec::new(),
        blow_up: None,
        advancing: Default::default(),
        escaped: (0, None),
        penetration: None,
        solid_exchange: (0.0, Vec::new()),
        mass_by_id,
        escaped_mass: 0.0,
        kept: None,
        cfg,
    };
    let solid = solver.cfg.solid.clone().unwrap_or_default();
    solver.set_solid(&solid, true)?;
    solver.evaluate();
    Ok(solver)
}
