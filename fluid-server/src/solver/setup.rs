//! Setting up a [`Fluid`] from its configuration, in named stages.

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
    let dim = dimension(cfg)?;
    let support = Kernel::new(kernel_kind(cfg.kernel)?, cfg.h_factor * cfg.dp, dim).support();
    Ok(cosim_proto::FluidDescription { kernel_support: support, wall_layers: sph::wall_layers(support, cfg.dp) as u32, options: vec!["retake".into(), "moving_walls".into(), "periodic".into()], dimensions: vec![2, 3] })
}

/// The configuration's dimension: 2 (or unset) or 3.
pub fn dimension(cfg: &FluidConfig) -> Result<usize, FluidError> {
    match cfg.dimension {
        0 | 2 => Ok(2),
        3 => Ok(3),
        d => Err(FluidError::Config(format!("dimension must be 2 or 3, got {d}"))),
    }
}

/// A contract rectangle as a box of this dimension (z0, z1 in 3-D).
pub(super) fn aabb<const D: usize>(r: &cosim_proto::Rect) -> Aabb<D> {
    let (lo, hi) = ([r.x0, r.y0, r.z0], [r.x1, r.y1, r.z1]);
    Aabb { lo: std::array::from_fn(|k| lo[k]), hi: std::array::from_fn(|k| hi[k]) }
}

/// A contract point (x, y and, in 3-D, z).
pub(super) fn point_of<const D: usize>(x: f64, y: f64, z: f64) -> [f64; D] {
    let p = [x, y, z];
    std::array::from_fn(|k| p[k])
}

/// The moving wall's region: a shape in 2-D, a box (the shape's rectangle
/// with its z extent) in 3-D.
fn moving_wall_region<const D: usize>(k: usize, w: &cosim_proto::MovingWall) -> Result<Region<D>, FluidError> {
    if D == 3 {
        return match w.shape.as_ref().and_then(|s| s.kind.as_ref()) {
            Some(cosim_proto::shape::Kind::Rect(r)) => {
                let b = aabb::<D>(r);
                if b.is_solid() {
                    Ok(Region::Box(b))
                } else {
                    Err(FluidError::Config(format!("moving_walls[{k}]: a box needs finite x1 > x0, y1 > y0 and z1 > z0")))
                }
            }
            _ => Err(FluidError::Config(format!("moving_walls[{k}]: a 3-D moving wall is a box (a rect with z0, z1)"))),
        };
    }
    let shape = w.shape.as_ref().and_then(|s| s.kind.as_ref()).map(cosim_serve::shape).ok_or_else(|| FluidError::Config(format!("moving_walls[{k}] has no shape")))?;
    match shape.invalid() {
        Some(why) => Err(FluidError::Config(format!("moving_walls[{k}]: {why}"))),
        None => Ok(Region::Shape(shape)),
    }
}

/// A region filled with wall dummies: a 2-D shape, a box, or (3-D) a plane
/// shape extruded along z over [z0, z1] (a circle: a vertical cylinder).
enum Region<const D: usize> {
    Shape(sph::Shape),
    Box(Aabb<D>),
    Extruded(sph::Shape, f64, f64),
}

impl<const D: usize> Region<D> {
    fn bounds(&self) -> Aabb<D> {
        match self {
            Region::Shape(s) => {
                let b = s.bounds();
                aabb(&cosim_proto::Rect { x0: b.x0, y0: b.y0, x1: b.x1, y1: b.y1, ..Default::default() })
            }
            Region::Box(b) => *b,
            Region::Extruded(s, z0, z1) => {
                let b = s.bounds();
                aabb(&cosim_proto::Rect { x0: b.x0, y0: b.y0, x1: b.x1, y1: b.y1, z0: *z0, z1: *z1 })
            }
        }
    }
    /// Whether p lies in the region (boundary included).
    fn contains(&self, p: &[f64; D]) -> bool {
        match self {
            Region::Shape(s) => s.contains(p[0], p[1]),
            Region::Box(b) => b.contains(p),
            Region::Extruded(s, z0, z1) => p[D - 1] >= *z0 && p[D - 1] <= *z1 && s.contains(p[0], p[1]),
        }
    }
    /// Lattice points of spacing dp inside the region (an extrusion: the
    /// plane shape's points, layer by layer up z).
    fn fill(&self, dp: f64) -> Vec<[f64; D]> {
        match self {
            Region::Shape(s) => s.fill(dp).into_iter().map(|p| std::array::from_fn(|k| p[k])).collect(),
            Region::Box(b) => sph::lattice::fill_box(b, dp),
            Region::Extruded(s, z0, z1) => {
                let plane = s.fill(dp);
                (0..sph::lattice::cells_across(z1 - z0, dp)).flat_map(|k| plane.iter().map(move |p| point_of(p[0], p[1], z0 + (k as f64 + 0.5) * dp))).collect()
            }
        }
    }
}

/// Wall shape k of the configuration as a region of this dimension, checked:
/// in 3-D its z extent must be a positive interval.
fn wall_shape<const D: usize>(k: usize, s: &cosim_proto::Shape) -> Result<Region<D>, FluidError> {
    let shape = s.kind.as_ref().map(cosim_serve::shape).ok_or_else(|| FluidError::Config(format!("wall_shapes[{k}] has no shape")))?;
    if let Some(why) = shape.invalid() {
        return Err(FluidError::Config(format!("wall_shapes[{k}]: {why}")));
    }
    if D == 2 {
        return Ok(Region::Shape(shape));
    }
    if !(s.z0.is_finite() && s.z1.is_finite() && s.z1 > s.z0) {
        return Err(FluidError::Config(format!("wall_shapes[{k}]: a 3-D shape is extruded over [z0, z1] and needs finite z1 > z0, got [{}, {}]", s.z0, s.z1)));
    }
    Ok(Region::Extruded(shape, s.z0, s.z1))
}

/// The discretisation the configuration asks for, checked: domain, kernel,
/// sound speed (section 2.2), Tait's Eq. 3, the pair sweep.
struct Scheme<const D: usize> {
    domain: Aabb<D>,
    /// The periodic axes (`FluidConfig.periodic_axes`).
    periodic: [bool; D],
    kernel: Kernel,
    h: f64,
    c: f64,
    eos: Tait,
    g: [f64; D],
    gnorm: f64,
    symmetric: bool,
}

fn check<const D: usize>(cfg: &FluidConfig) -> Result<Scheme<D>, FluidError> {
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
    if D == 2 {
        bounds::gravity(cfg.gravity_x, cfg.gravity_y).map_err(FluidError::Config)?;
    } else {
        bounds::gravity(cfg.gravity_x.hypot(cfg.gravity_y), cfg.gravity_z).map_err(FluidError::Config)?;
    }
    for (name, n) in [("fluid_blocks", cfg.fluid_blocks.len()), ("wall_blocks", cfg.wall_blocks.len()), ("wall_shapes", cfg.wall_shapes.len()), ("probes", cfg.probes.len())] {
        bounds::items(name, n).map_err(FluidError::Config)?;
    }
    bounds::length("still_water_level", cfg.still_water_level).map_err(FluidError::Config)?;
    let domain = cfg.domain.as_ref().map(aabb::<D>).ok_or_else(|| FluidError::Config("domain missing".into()))?;
    if !domain.is_solid() {
        return bad(if D == 2 { "domain must have positive width and height".into() } else { "domain must have a positive extent along x, y and z".into() });
    }
    for (k, p) in cfg.probes.iter().enumerate() {
        if !domain.contains(&point_of(p.x, p.y, p.z)) {
            let at = if D == 2 { format!("({}, {})", p.x, p.y) } else { format!("({}, {}, {})", p.x, p.y, p.z) };
            return bad(format!("probes[{k}] {at} lies outside the domain"));
        }
        cosim_proto::ProbeKind::answered(p.kind, &cosim_proto::ProbeKind::FLUID, k).map_err(FluidError::Config)?;
    }
    // Every block and wall shape is counted by its bounds (what `fill`
    // lays its lattice over) and must lie in the domain (the walls' reach
    // is flood-filled over their bounds), before anything is allocated.
    let mut filled: Vec<Aabb<D>> = cfg.fluid_blocks.iter().chain(&cfg.wall_blocks).map(aabb::<D>).collect();
    for (k, s) in cfg.wall_shapes.iter().enumerate() {
        filled.push(wall_shape::<D>(k, s)?.bounds());
    }
    let (nf, nw) = (cfg.fluid_blocks.len(), cfg.wall_blocks.len());
    for (k, r) in filled.iter().enumerate().skip(nf) {
        if !(domain.contains(&r.lo) && domain.contains(&r.hi)) {
            let which = if k < nf + nw { format!("wall_blocks[{}]", k - nf) } else { format!("wall_shapes[{}]", k - nf - nw) };
            return bad(format!("{which} {} lies outside the domain {}", show_box(r), show_box(&domain)));
        }
    }
    let g: [f64; D] = point_of(cfg.gravity_x, cfg.gravity_y, cfg.gravity_z);
    let gnorm = norm2(&g).sqrt();
    let h = cfg.h_factor * cfg.dp;
    let kernel = Kernel::new(kernel_kind(cfg.kernel)?, h, D);
    let symmetric = match PairSweep::try_from(cfg.pair_sweep) {
        Ok(PairSweep::Symmetric) => true,
        Ok(PairSweep::Gather) => false,
        Err(_) => return bad(format!("unknown pair_sweep {}", cfg.pair_sweep)),
    };
    let periodic = periodic_axes::<D>(cfg, &domain, kernel.support(), symmetric)?;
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
    for (k, m) in cfg.wall_motion.iter().chain(cfg.moving_walls.iter().filter_map(|w| w.motion.as_ref())).enumerate() {
        let which = if k == 0 && cfg.wall_motion.is_some() { "wall_motion".to_string() } else { "a moving wall's motion".to_string() };
        if m.axis as usize >= D {
            return bad(format!("{which}: axis {} is not an axis of a {D}-D configuration", m.axis));
        }
        if periodic[m.axis as usize] {
            return bad(format!("{which}: axis {} is periodic (walls moving along it would leave the domain's period)", m.axis));
        }
    }
    for (k, w) in cfg.moving_walls.iter().enumerate() {
        let region = moving_wall_region::<D>(k, w)?;
        let m = w.motion.as_ref().ok_or_else(|| FluidError::Config(format!("moving_walls[{k}] has no motion")))?;
        if let Some(why) = m.invalid() {
            return bad(format!("moving_walls[{k}].motion: {why}"));
        }
        // Over the whole of its motion, inside the domain.
        let (b, (lo, hi)) = (region.bounds(), crate::motion::reach(m));
        let (mut from, mut to) = (b.lo, b.hi);
        from[m.axis as usize] += lo;
        to[m.axis as usize] += hi;
        if !(domain.contains(&from) && domain.contains(&to)) {
            return bad(format!("moving_walls[{k}] {} leaves the domain {} as it moves (displacements {lo} to {hi} along axis {})", show_box(&b), show_box(&domain), m.axis));
        }
        filled.push(b);
    }
    sph::lattice::check_box_size(&domain, &filled, cfg.dp).map_err(FluidError::Config)?;
    Ok(Scheme { domain, periodic, kernel, h, c, eos, g, gnorm, symmetric })
}

/// The periodic axes, checked: axes of this dimension, each once, the last
/// (the vertical) only with the gather sweep (the symmetric sweep's bands
/// run along it), with an extent that is a whole number of dp (so that the
/// lattice meets its image across the face at dp) and at least 2.5
/// supports (the cell grid's 5 half-support cells, so that a pair has one
/// nearest image).
fn periodic_axes<const D: usize>(cfg: &FluidConfig, domain: &Aabb<D>, support: f64, symmetric: bool) -> Result<[bool; D], FluidError> {
    let bad = |s: String| Err(FluidError::Config(s));
    let mut periodic = [false; D];
    for &a in &cfg.periodic_axes {
        let a = a as usize;
        if a >= D {
            return bad(format!("periodic_axes: axis {a} is not an axis of a {D}-D configuration"));
        }
        if a == D - 1 && symmetric {
            return bad(format!("periodic_axes: axis {a}, the vertical, is periodic only with pair_sweep GATHER (the symmetric sweep's bands run along it)"));
        }
        if std::mem::replace(&mut periodic[a], true) {
            return bad(format!("periodic_axes: axis {a} given twice"));
        }
        let len = domain.size()[a];
        let cells = len / cfg.dp;
        if (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
            return bad(format!("periodic_axes: axis {a}: the domain's extent {len} is not a whole number of dp = {} ({cells:.4}): the lattice would not meet its image", cfg.dp));
        }
        if ((2.0 * len / support).floor() as usize) < 5 {
            return bad(format!("periodic_axes: axis {a}: the domain's extent {len} is under 2.5 kernel supports ({:.4}): a pair would meet two images", 2.5 * support));
        }
    }
    Ok(periodic)
}

/// A box as the messages print it: the 2-D contract's `Rect { .. }` (as
/// they have always read), or its corners in 3-D.
fn show_box<const D: usize>(b: &Aabb<D>) -> String {
    if D == 2 {
        format!("{:?}", sph::Rect::new(b.lo[0], b.lo[1], b.hi[0], b.hi[1]))
    } else {
        format!("[{}, {}]", super::point(&b.lo), super::point(&b.hi))
    }
}

/// The volume of a lattice cell of side dp (an area in 2-D).
fn cell_volume<const D: usize>(dp: f64) -> f64 {
    if D == 2 {
        dp * dp
    } else {
        dp * dp * dp
    }
}

/// Fluid, initialised hydrostatically: p = rho0 |g| (surface - y), rho from
/// Eq. 9, and mass rho dp^D so that every particle's volume m / rho is its
/// lattice cell (the height is y in 2-D, z in 3-D). (A uniform mass rho0
/// dp^2 on the uniform lattice makes the SPH pressure gradient rho0 / rho
/// too weak at depth: a resting column then holds a bed pressure 1.7 %
/// above rho g H at c_f = 10 sqrt(gH), at every resolution; with consistent
/// masses it is the weight of the column.)
fn fluid_particles<const D: usize>(cfg: &FluidConfig, sc: &Scheme<D>, parts: &mut Particles<D>) -> Result<(), FluidError> {
    use rand::{RngExt, SeedableRng};
    let dp = cfg.dp;
    if !cosim_proto::bounds::JITTER.contains(&cfg.jitter) {
        return Err(FluidError::Config(format!("jitter must be 0 to 0.25 (of dp), got {}", cfg.jitter)));
    }
    // (Drawn even at zero jitter, which then adds exact zeros: one path.)
    let mut jitter = rand_xorshift::XorShiftRng::seed_from_u64(cfg.seed);
    let up = D - 1;
    for b in &cfg.fluid_blocks {
        let r = aabb::<D>(b);
        if !(r.size().iter().all(|&w| w > 0.0)) {
            return Err(FluidError::Config(format!("fluid block {} is empty", show_box(&r))));
        }
        if !(sc.domain.contains(&r.lo) && sc.domain.contains(&r.hi)) {
            return Err(FluidError::Config(format!("fluid block {} lies outside the domain {}", show_box(&r), show_box(&sc.domain))));
        }
        let surface = if cfg.still_water_level > 0.0 { cfg.still_water_level } else { r.hi[up] };
        for q in sph::lattice::fill_box(&r, dp) {
            let mut x = q;
            for k in 0..D {
                x[k] = q[k] + cfg.jitter * dp * jitter.random_range(-1.0..1.0);
            }
            let ph = cfg.rho0 * sc.gnorm * (surface - x[up]).max(0.0);
            for k in 0..D {
                parts.x[k].push(x[k]);
            }
            let rho = sc.eos.density(ph);
            parts.rho.push(rho);
            parts.p.push(ph);
            // (rho dp) dp, as the 2-D mass has always been rounded.
            parts.mass.push(if D == 2 { rho * dp * dp } else { rho * dp * dp * dp });
        }
    }
    parts.n_fluid = parts.len();
    if parts.n_fluid == 0 {
        return Err(FluidError::Config("no fluid particles".into()));
    }
    Ok(())
}

/// Wall dummies (Eq. 8-9's): each block tiled exactly (spacing stretched to
/// fit), so that blocks meeting at a corner leave no seam; then all of them
/// trimmed at once to the layers within the kernel's reach of where the
/// fluid can be (no dummy beyond it ever enters a sum).
fn wall_particles<const D: usize>(cfg: &FluidConfig, kernel: &Kernel, parts: &mut Particles<D>) -> Result<Vec<u16>, FluidError> {
    let dp = cfg.dp;
    let blocks: Vec<Aabb<D>> = cfg.wall_blocks.iter().map(aabb::<D>).collect();
    let (mut wall_at, mut wall_area): (Vec<[f64; D]>, Vec<f64>) = (Vec::new(), Vec::new());
    for r in &blocks {
        if !r.is_solid() {
            return Err(FluidError::Config(format!("wall block {} is empty", show_box(r))));
        }
        let (pts, area) = sph::lattice::tile_box(r, dp);
        wall_area.extend(std::iter::repeat_n(area, pts.len()));
        wall_at.extend(pts);
    }
    let mut regions: Vec<Region<D>> = blocks.iter().map(|b| Region::Box(*b)).collect();
    for (k, s) in cfg.wall_shapes.iter().enumerate() {
        let region = wall_shape::<D>(k, s)?;
        let pts = region.fill(dp);
        if pts.is_empty() {
            return Err(FluidError::Config(format!("wall_shapes[{k}] holds no lattice point at dp = {dp}")));
        }
        wall_area.extend(std::iter::repeat_n(cell_volume::<D>(dp), pts.len()));
        wall_at.extend(pts);
        regions.push(region);
    }
    // (Trimmed only where the distance to the fluid is the plain one.)
    let keep = if !cfg.periodic_axes.is_empty() || regions.is_empty() {
        vec![true; wall_at.len()]
    } else if D == 2 {
        let plane = |p: &[f64; D]| [p[0], p[1]];
        let shapes: Vec<sph::Shape> = regions
            .iter()
            .map(|r| match r {
                Region::Box(b) => sph::Shape::Rect(sph::Rect::new(b.lo[0], b.lo[1], b.hi[0], b.hi[1])),
                Region::Shape(s) | Region::Extruded(s, ..) => s.clone(),
            })
            .collect();
        let fluid_at: Vec<[f64; 2]> = (0..parts.n_fluid).map(|i| plane(&parts.pos(i))).collect();
        let wall_2d: Vec<[f64; 2]> = wall_at.iter().map(plane).collect();
        sph::walls_within_reach(&fluid_at, &shapes, &wall_2d, kernel.support(), dp)
    } else {
        let space = |p: &[f64; D]| [p[0], p[1], p[2]];
        let mut bounds = sph::lattice::Aabb { lo: [f64::MAX; 3], hi: [f64::MIN; 3] };
        for b in regions.iter().map(Region::bounds) {
            for a in 0..3 {
                (bounds.lo[a], bounds.hi[a]) = (bounds.lo[a].min(b.lo[a]), bounds.hi[a].max(b.hi[a]));
            }
        }
        let blocked = |x: [f64; 3]| regions.iter().any(|r| r.contains(&point_of(x[0], x[1], x[2])));
        let fluid_at: Vec<[f64; 3]> = (0..parts.n_fluid).map(|i| space(&parts.pos(i))).collect();
        let wall_3d: Vec<[f64; 3]> = wall_at.iter().map(space).collect();
        sph::lattice::walls_within_reach_3d(&fluid_at, &bounds, blocked, &wall_3d, kernel.support(), dp)
    };
    let tank = if cfg.wall_motion.is_some() { 0 } else { FIXED };
    let mut mover = Vec::new();
    for ((x, area), _) in wall_at.into_iter().zip(wall_area).zip(keep).filter(|(_, k)| *k) {
        for k in 0..D {
            parts.x[k].push(x[k]);
            parts.wall_x0[k].push(x[k]);
        }
        parts.dummy_volume.push(area);
        mover.push(tank);
    }
    // Moving walls whole: the fluid may meet any part of them.
    let first = u16::from(cfg.wall_motion.is_some());
    for (k, w) in cfg.moving_walls.iter().enumerate() {
        let pts = moving_wall_region::<D>(k, w)?.fill(dp);
        if pts.is_empty() {
            return Err(FluidError::Config(format!("moving_walls[{k}] holds no lattice point at dp = {dp}")));
        }
        for x in pts {
            for c in 0..D {
                parts.x[c].push(x[c]);
                parts.wall_x0[c].push(x[c]);
            }
            parts.dummy_volume.push(cell_volume::<D>(dp));
            mover.push(first + k as u16);
        }
    }
    parts.n_wall = parts.len() - parts.n_fluid;
    Ok(mover)
}

/// Every per-particle array at its length, at rest.
fn size_arrays<const D: usize>(parts: &mut Particles<D>, rho0: f64) {
    let n = parts.len();
    parts.v = std::array::from_fn(|_| vec![0.0; n]);
    parts.rho.resize(n, rho0);
    parts.p.resize(n, 0.0);
    parts.dummy_a = std::array::from_fn(|_| vec![0.0; parts.n_wall]);
    parts.drho = vec![0.0; parts.n_fluid];
    parts.a = std::array::from_fn(|_| vec![0.0; parts.n_fluid]);
    parts.id = (0..parts.n_fluid as u32).collect();
}

pub(super) fn build<const D: usize>(cfg: FluidConfig) -> Result<Fluid<D>, FluidError> {
    if dimension(&cfg)? != D {
        return Err(FluidError::Config(format!("a {D}-D fluid configured with dimension {}", cfg.dimension)));
    }
    let sc = check::<D>(&cfg)?;
    let mut parts = Particles::default();
    fluid_particles(&cfg, &sc, &mut parts)?;
    let mover = wall_particles(&cfg, &sc.kernel, &mut parts)?;
    let outside = (0..parts.len()).find(|&i| {
        let x = parts.pos(i);
        (0..D).any(|a| sc.periodic[a] && !(x[a] >= sc.domain.lo[a] && x[a] < sc.domain.hi[a]))
    });
    if let Some(i) = outside {
        return Err(FluidError::Config(format!("a particle at {} lies on or past a periodic face of the domain {}", super::point(&parts.pos(i)), show_box(&sc.domain))));
    }
    size_arrays(&mut parts, cfg.rho0);
    let mass_by_id = vec![0.0; parts.n_fluid];
    // The grid covers the domain plus one cell (a moving tank moves inside
    // it), and a periodic axis's period exactly.
    let (domain, kernel, s) = (sc.domain, sc.kernel, sc.kernel.support());
    let margin = |a: usize| if sc.periodic[a] { 0.0 } else { s };
    let (lo, hi) = (std::array::from_fn(|a| domain.lo[a] - margin(a)), std::array::from_fn(|a| domain.hi[a] + margin(a)));
    let grid = CellGrid::with_periods(lo, hi, s, 2, sc.periodic);
    let mut pair = PairParams::new(kernel, sc.c, cfg.alpha, sc.g, cfg.rho0, cfg.density_diffusion);
    pair.periods = *grid.periods();
    let motions: Vec<cosim_proto::WallMotion> = cfg.wall_motion.iter().chain(cfg.moving_walls.iter().filter_map(|w| w.motion.as_ref())).cloned().collect();
    let mut solver = Fluid {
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
        rows: Vec::new(),
        scratch: Vec::new(),
        id_scratch: Vec::new(),
        pairs: Vec::new(),
        bands: Vec::new(),
        symmetric: sc.symmetric,
        correction: Vec::new(),
        wall_reaction: [0.0; D],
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
