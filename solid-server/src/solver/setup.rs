//! Setting up a [`Tlsph`] from its configuration, in named stages. The
//! dimension's own parts: in 2-D the bodies, clamps and loads may be shapes
//! and the interface runs along the bodies' outer layers (chains); in 3-D
//! they are boxes and a body has no coupling set yet.

use super::mirror::{mirror_ghosts, ClampRegion};
use super::reference::{gradient_weights, image_shifts, reference_pairs};
use super::outline::{body_shape, clamp, clamp_shape, traced_ring};
use super::*;
use crate::interface::{open_chains, outer_ring};
use sph::Shape;
use std::any::Any;

/// The dimension a configuration asks for (0, unset, is 2).
pub fn dimension(cfg: &SolidConfig) -> Result<usize, SolidError> {
    match cfg.dimension {
        0 | 2 => Ok(2),
        3 => Ok(3),
        d => Err(SolidError::Config(format!("dimension must be 2 or 3, got {d}"))),
    }
}

/// A contract box (Rect with z0, z1 in 3-D) as an Aabb.
pub(super) fn aabb<const D: usize>(r: &cosim_proto::Rect) -> Aabb<D> {
    let (lo, hi) = ([r.x0, r.y0, r.z0], [r.x1, r.y1, r.z1]);
    Aabb { lo: std::array::from_fn(|k| lo[k]), hi: std::array::from_fn(|k| hi[k]) }
}

/// The 2-D view of a slice of D-vectors (D = 2), for the parts only 2-D has.
fn two<const D: usize>(v: &Vec<Vector<D>>) -> Option<&Vec<V2>> {
    (v as &dyn Any).downcast_ref::<Vec<V2>>()
}

/// What the contract allows, checked; the domain, the kernel and the periodic axes.
fn check<const D: usize>(cfg: &SolidConfig) -> Result<(Aabb<D>, Kernel, [bool; D]), SolidError> {
    let bad = |s: String| Err(SolidError::Config(s));
    if cfg.contract_version / 100 != cosim_proto::CONTRACT_VERSION / 100 {
        return Err(SolidError::Unsupported(format!("contract version {} not spoken (this solver speaks {})", cfg.contract_version, cosim_proto::CONTRACT_VERSION)));
    }
    if !(cfg.dp.is_finite() && cfg.dp > 0.0) {
        return bad(format!("dp must be positive and finite, got {}", cfg.dp));
    }
    use cosim_proto::bounds;
    let Some(tlsph) = cfg.tlsph else {
        return bad("tlsph (the TLSPH options) missing: this solver lists \"tlsph\" in its Describe".into());
    };
    for (name, v, r) in cfg.ranges().into_iter().chain(tlsph.ranges()) {
        bounds::check(name, v, r).map_err(SolidError::Config)?;
    }
    if D == 3 {
        let g = [cfg.gravity_x, cfg.gravity_y, cfg.gravity_z];
        if !(g.iter().all(|g| g.is_finite()) && g.iter().map(|g| g * g).sum::<f64>().sqrt() <= 1e3) {
            return bad(format!("gravity must be finite with |g| <= 1e3 m/s^2, got {g:?}"));
        }
        // What only the 2-D solid has so far.
        if let Some(b) = cfg.bodies.iter().position(|b| b.shape.is_some()) {
            return bad(format!("bodies[{b}]: a 3-D body is a box (rect with z0, z1), not a shape"));
        }
        if let Some(c) = cfg.clamps.iter().position(|c| c.shape.is_some()) {
            return bad(format!("clamps[{c}]: a 3-D clamp is a box (region with z0, z1), not a shape"));
        }
    } else {
        bounds::gravity(cfg.gravity_x, cfg.gravity_y).map_err(SolidError::Config)?;
    }
    for (k, c) in cfg.clamps.iter().enumerate() {
        let r = c.region.unwrap_or_default();
        for v in [r.x0, r.y0, r.x1, r.y1, r.z0, r.z1] {
            bounds::length(&format!("clamps[{k}]"), v).map_err(SolidError::Config)?;
        }
    }
    if cfg.bodies.is_empty() {
        return bad("no solid bodies".into());
    }
    for (name, n) in [("bodies", cfg.bodies.len()), ("clamps", cfg.clamps.len()), ("loads", cfg.loads.len()), ("probes", cfg.probes.len())] {
        bounds::items(name, n).map_err(SolidError::Config)?;
    }
    if StressModel::try_from(cfg.stress_model).is_err() {
        return bad(format!("unknown stress_model {}", cfg.stress_model));
    }
    let domain: Aabb<D> = cfg.domain.as_ref().map(aabb).ok_or_else(|| SolidError::Config("domain missing".into()))?;
    for (k, p) in cfg.probes.iter().enumerate() {
        let at = [p.x, p.y, p.z];
        if !domain.contains(&std::array::from_fn(|c| at[c])) {
            return bad(if D == 2 { format!("probes[{k}] ({}, {}) lies outside the domain", p.x, p.y) } else { format!("probes[{k}] ({}, {}, {}) lies outside the domain", p.x, p.y, p.z) });
        }
        let threes: &[ProbeKind] = if D == 3 { &ProbeKind::SOLID_3D } else { &[] };
        let kinds: Vec<ProbeKind> = ProbeKind::SOLID.iter().chain(&ProbeKind::PAIR_STRETCH).chain(threes).copied().collect();
        ProbeKind::answered(p.kind, &kinds, k).map_err(SolidError::Config)?;
    }
    if D == 2 {
        let filled: Vec<Rect> = cfg.bodies.iter().filter_map(|b| body_shape(b).map(|s| s.bounds())).collect();
        sph::check_lattice_size(&rect(&cfg.domain).unwrap_or(Rect::new(0.0, 0.0, 0.0, 0.0)), &filled, cfg.dp).map_err(SolidError::Config)?;
    } else {
        let filled: Vec<Aabb<D>> = cfg.bodies.iter().filter_map(|b| b.rect.as_ref().map(aabb)).collect();
        sph::lattice::check_box_size(&domain, &filled, cfg.dp).map_err(SolidError::Config)?;
    }
    let kind = match ProtoKernel::try_from(cfg.tlsph_options().kernel) {
        Ok(ProtoKernel::Gaussian) => KernelKind::Gaussian,
        Ok(ProtoKernel::WendlandC2) => KernelKind::WendlandC2,
        Err(_) => return bad(format!("unknown kernel {}", cfg.tlsph_options().kernel)),
    };
    let kernel = Kernel::new(kind, cfg.tlsph_options().h_factor * cfg.dp, D);
    let mut periodic = [false; D];
    for &a in &cfg.periodic_axes {
        let a = a as usize;
        if a >= D || std::mem::replace(&mut periodic[a], true) {
            return bad(format!("periodic_axes: axis {a} is not an axis of a {D}-D configuration, or is given twice"));
        }
        let len = domain.size()[a];
        let cells = len / cfg.dp;
        if (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
            return bad(format!("periodic_axes: axis {a}: the domain's extent {len} is not a whole number of dp = {} ({cells:.4}): the lattice would not meet its image", cfg.dp));
        }
        if len < 2.5 * kernel.support() {
            return bad(format!("periodic_axes: axis {a}: the domain's extent {len} is under 2.5 kernel supports ({:.4}): a pair would meet two images", 2.5 * kernel.support()));
        }
    }
    Ok((domain, kernel, periodic))
}

/// The bodies' particles on their lattices, and each body's outer layer (2-D).
struct Layout<const D: usize> {
    bodies: Vec<Body>,
    x0: Vec<Vector<D>>,
    body_of: Vec<u16>,
    vol0: Vec<f64>,
    /// Per body: its outer layer counter-clockwise, and its four corners.
    rings: Vec<(Vec<usize>, Vec<usize>)>,
}

fn lay_bodies<const D: usize>(cfg: &SolidConfig, domain: &Aabb<D>) -> Result<Layout<D>, SolidError> {
    let bad = |s: String| Err(SolidError::Config(s));
    let dp = cfg.dp;
    let mut lay = Layout { bodies: Vec::new(), x0: Vec::new(), body_of: Vec::new(), vol0: Vec::new(), rings: Vec::new() };
    for (b, sb) in cfg.bodies.iter().enumerate() {
        let m = sb.material.unwrap_or_default();
        use cosim_proto::bounds;
        bounds::check(&format!("bodies[{b}].youngs_modulus"), m.youngs_modulus, bounds::YOUNGS_MODULUS).map_err(SolidError::Config)?;
        bounds::check(&format!("bodies[{b}].rho0"), m.rho0, bounds::DENSITY).map_err(SolidError::Config)?;
        // 0 (unset) is a unit thickness.
        bounds::check(&format!("bodies[{b}].thickness"), sb.thickness, 0.0..=bounds::LENGTH).map_err(SolidError::Config)?;
        if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
            return bad(format!("bodies[{b}].poisson_ratio must lie in (-1, 0.5), got {}", m.poisson_ratio));
        }
        if D == 3 {
            let r = sb.rect.as_ref().map(aabb::<D>).ok_or_else(|| SolidError::Config(format!("bodies[{b}]: rect (a box) missing")))?;
            if !(r.is_solid() && domain.contains(&r.lo) && domain.contains(&r.hi)) {
                return bad(format!("bodies[{b}] {r:?} is empty or lies outside the domain {domain:?}"));
            }
        }
        let hooke = Hooke::new(m.youngs_modulus, m.poisson_ratio, sb.plane_strain || D == 3);
        lay.bodies.push(Body {
            rho0: m.rho0,
            youngs: m.youngs_modulus,
            nu: m.poisson_ratio,
            plane_strain: sb.plane_strain,
            c: (m.youngs_modulus / m.rho0).sqrt(),
            c_p: (hooke.p_modulus() / m.rho0).sqrt(),
            hooke,
        });
        let (pts, ring, thick) = if D == 2 { body_2d(cfg, b, sb, &lay, domain)? } else { body_3d(sb, dp) };
        if pts.is_empty() {
            return bad(format!("bodies[{b}] holds no particle at dp = {dp}"));
        }
        if cfg.tlsph_options().second_order_gradient && thick < 3 {
            return bad(format!("bodies[{b}] is {thick} particle rows thick at dp = {dp}: the second-order gradient needs at least 3 (use a smaller dp, or the Bonet-Lok gradient)"));
        }
        for p in pts {
            lay.x0.push(p);
            lay.body_of.push(b as u16);
            lay.vol0.push(if D == 2 { dp * dp } else { dp * dp * dp });
        }
        lay.rings.push(ring);
    }
    Ok(lay)
}

/// A body's lattice points in 2-D, its outer ring with its corners, and how
/// many rows thick it is.
type Laid<const D: usize> = (Vec<Vector<D>>, (Vec<usize>, Vec<usize>), usize);

fn body_2d<const D: usize>(cfg: &SolidConfig, b: usize, sb: &cosim_proto::SolidBody, lay: &Layout<D>, domain: &Aabb<D>) -> Result<Laid<D>, SolidError> {
    let bad = |s: String| Err(SolidError::Config(s));
    let dp = cfg.dp;
    let shape = body_shape(sb).ok_or_else(|| SolidError::Config(format!("bodies[{b}]: rect or shape missing")))?;
    if let Some(why) = shape.invalid() {
        return bad(format!("bodies[{b}]: {why}"));
    }
    let r = shape.bounds();
    let inside = |x: f64, y: f64| domain.contains(&std::array::from_fn(|k| [x, y][k]));
    if !(inside(r.x0, r.y0) && inside(r.x1, r.y1)) {
        let d = Rect::new(domain.lo[0], domain.lo[1], domain.hi[0], domain.hi[1]);
        return bad(format!("bodies[{b}] {r:?} lies outside the domain {d:?}"));
    }
    let first = lay.x0.len();
    let pts = shape.fill(dp);
    {
        let (ring, thick) = match &shape {
            Shape::Rect(_) => {
                let nx = sph::lattice::cells_across(r.width(), dp);
                let ny = sph::lattice::cells_across(r.height(), dp);
                let (ring, corners) = outer_ring(first, nx, ny);
                ((ring, corners.to_vec()), nx.min(ny))
            }
            // A thin part of a shape shows as a singular second-order gradient there.
            _ => (traced_ring(&shape, &pts, first, dp), usize::MAX),
        };
        Ok((pts.iter().map(|p| Vector::<D>::from_fn(|k, _| p[k])).collect(), ring, thick))
    }
}

/// A 3-D body: the box's lattice (x fastest, then y, then z), no ring.
fn body_3d<const D: usize>(sb: &cosim_proto::SolidBody, dp: f64) -> Laid<D> {
    let r = sb.rect.as_ref().map(aabb::<D>).unwrap_or(Aabb { lo: [0.0; D], hi: [0.0; D] });
    let thick = (0..D).map(|k| sph::lattice::cells_across(r.hi[k] - r.lo[k], dp)).min().unwrap_or(0);
    (sph::lattice::fill_box(&r, dp).iter().map(|p| Vector::<D>::from(*p)).collect(), (Vec::new(), Vec::new()), thick)
}

/// Eq. 25-26's plate mode (option `initial_velocity`), or rest.
fn initial_velocity<const D: usize>(cfg: &SolidConfig, x0: &[Vector<D>], clamped: &[bool]) -> Result<Vec<Vector<D>>, SolidError> {
    let mut v = vec![Vector::<D>::zeros(); x0.len()];
    if let Some(pm) = &cfg.initial_velocity {
        if !(pm.length > 0.0 && pm.kl > 0.0 && pm.v_tip.is_finite()) {
            return Err(SolidError::Config("initial_velocity needs length > 0, kl > 0 and a finite v_tip".into()));
        }
        for i in 0..x0.len() {
            let sd = x0[i][0] - pm.x_clamp;
            if sd > 0.0 && !clamped[i] {
                v[i][1] = plate_mode_velocity(sd, pm.length, pm.kl, pm.v_tip);
            }
        }
    }
    Ok(v)
}

/// Each load spread over the free particles of its region: (particle,
/// acceleration, ramp time).
fn load_particles<const D: usize>(cfg: &SolidConfig, lay: &Layout<D>, clamped: &[bool]) -> Result<Vec<(usize, Vector<D>, f64)>, SolidError> {
    let (x0, n) = (&lay.x0, lay.x0.len());
    let mut out = Vec::new();
    for (l, ld) in cfg.loads.iter().enumerate() {
        let r: Aabb<D> = ld.region.as_ref().map(aabb).ok_or_else(|| SolidError::Config(format!("loads[{l}].region missing")))?;
        let ids: Vec<usize> = (0..n).filter(|&i| r.contains(&crate::math::array(&x0[i])) && !clamped[i]).collect();
        if ids.is_empty() {
            return Err(match D {
                2 => SolidError::Config(format!("loads[{l}] {:?} holds no free solid particle", Rect::new(r.lo[0], r.lo[1], r.hi[0], r.hi[1]))),
                _ => SolidError::Config(format!("loads[{l}] {r:?} holds no free solid particle")),
            });
        }
        if !(ld.fx.is_finite() && ld.fy.is_finite() && ld.fz.is_finite() && ld.ramp_time >= 0.0) {
            return Err(SolidError::Config(format!("loads[{l}] needs finite fx, fy{} and ramp_time >= 0", if D == 3 { ", fz" } else { "" })));
        }
        let f = Vector::<D>::from_fn(|k, _| [ld.fx, ld.fy, ld.fz][k]);
        for &i in &ids {
            let b = &cfg.bodies[lay.body_of[i] as usize];
            let thick = if D == 3 || b.plane_strain || b.thickness <= 0.0 { 1.0 } else { b.thickness };
            let m = lay.bodies[lay.body_of[i] as usize].rho0 * lay.vol0[i];
            out.push((i, f / (thick * ids.len() as f64 * m), ld.ramp_time));
        }
    }
    Ok(out)
}

/// The coupling set: particles within the fluid kernel's reach of their
/// body's surface; and the interface entries (chain, node, coupling index)
/// along the chains, Eq. 23 leaving the corners out (option: their faces' share).
fn coupling_set(cfg: &SolidConfig, x0: &[V2], body_of: &[u16], chains: &[Chain]) -> (Vec<usize>, Vec<(usize, usize, u32)>) {
    let n = x0.len();
    let mut coupling = Vec::new();
    if cfg.coupling_reach > 0.0 {
        for i in 0..n {
            let d = match body_shape(&cfg.bodies[body_of[i] as usize]) {
                Some(Shape::Rect(r)) => (x0[i].x - r.x0).min(r.x1 - x0[i].x).min(x0[i].y - r.y0).min(r.y1 - x0[i].y),
                Some(s) => s.nearest_boundary(x0[i].x, x0[i].y).1,
                None => f64::INFINITY,
            };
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
        for (c, ch) in chains.iter().enumerate() {
            for (k, &i) in ch.nodes.iter().enumerate() {
                if (cfg.interface_corners || !ch.corner[k]) && cidx[i] != u32::MAX {
                    iface.push((c, k, cidx[i]));
                }
            }
        }
    }
    (coupling, iface)
}

/// Which particles the clamps hold: in 2-D by their shapes (`outline`), in
/// 3-D by their boxes; a clamp that holds none is refused.
fn clamps<const D: usize>(cfg: &SolidConfig, x0: &Vec<Vector<D>>) -> Result<Vec<bool>, SolidError> {
    if let Some(x0) = two(x0) {
        return clamp(cfg, x0);
    }
    let mut clamped = vec![false; x0.len()];
    for (c, cl) in cfg.clamps.iter().enumerate() {
        let r: Aabb<D> = cl.region.as_ref().map(aabb).ok_or_else(|| SolidError::Config(format!("clamps[{c}]: region missing")))?;
        let mut any = false;
        for (i, p) in x0.iter().enumerate() {
            if r.contains(&crate::math::array(p)) {
                clamped[i] = true;
                any = true;
            }
        }
        if !any {
            return Err(SolidError::Config(format!("clamps[{c}] {r:?} holds no solid particle")));
        }
    }
    Ok(clamped)
}

/// A 3-D box body's coupling set (within the reach of its faces, as in
/// 2-D) and its interface: its outer layer of free particles, each with
/// the reference area vector it carries, dp^2 along its face's outward
/// normal; an edge or corner particle (on two or three faces) is left out,
/// as Eq. 23 leaves out a corner, or with `interface_corners` carries the
/// sum of its faces' (so the closed surface's vectors sum to zero).
type Surface<const D: usize> = Vec<(u32, Vector<D>, bool)>;

fn coupling_surface<const D: usize>(cfg: &SolidConfig, x0: &[Vector<D>], body_of: &[u16], clamped: &[bool], periodic: [bool; D]) -> (Vec<usize>, Surface<D>) {
    let (mut coupling, mut surface) = (Vec::new(), Vec::new());
    if !(cfg.coupling_reach > 0.0) {
        return (coupling, surface);
    }
    let dp = cfg.dp;
    for (i, p) in x0.iter().enumerate() {
        let Some(r) = cfg.bodies[body_of[i] as usize].rect.as_ref().map(aabb::<D>) else { continue };
        // A periodic axis has no faces: the body continues across the domain's.
        let d = (0..D).filter(|&a| !periodic[a]).map(|a| (p[a] - r.lo[a]).min(r.hi[a] - p[a])).fold(f64::INFINITY, f64::min);
        if !(d < cfg.coupling_reach) {
            continue;
        }
        let ci = coupling.len() as u32;
        coupling.push(i);
        if clamped[i] || !(d < dp) {
            continue;
        }
        let mut nda = Vector::<D>::zeros();
        let mut faces = 0;
        for a in (0..D).filter(|&a| !periodic[a]) {
            for (gap, sign) in [(p[a] - r.lo[a], -1.0), (r.hi[a] - p[a], 1.0)] {
                if gap < dp {
                    nda[a] += sign * dp * dp;
                    faces += 1;
                }
            }
        }
        let corner = faces > 1;
        if !corner || cfg.interface_corners {
            surface.push((ci, nda, corner));
        }
    }
    (coupling, surface)
}

pub(super) fn build<const D: usize>(cfg: SolidConfig) -> Result<Tlsph<D>, SolidError> {
    let (domain, kernel, periodic) = check::<D>(&cfg)?;
    let (dp, h) = (cfg.dp, kernel.h);
    let mut lay = lay_bodies(&cfg, &domain)?;
    let n = lay.x0.len();
    let clamped = clamps(&cfg, &lay.x0)?;
    let chains = if D == 2 { open_chains(std::mem::take(&mut lay.rings), &clamped) } else { Vec::new() };
    let mut reference = reference_pairs(&kernel, &lay.x0, &lay.body_of, &lay.vol0, periodic, &domain);
    gradient_weights(&cfg, h, &mut reference)?;
    let ghosts = if cfg.tlsph_options().mirror_clamp {
        let regions: Vec<ClampRegion<D>> = cfg
            .clamps
            .iter()
            .filter_map(|c| match (D, clamp_shape(c)) {
                (2, Some(Shape::Rect(r))) => Some(ClampRegion::Box(aabb(&cosim_proto::Rect { x0: r.x0, y0: r.y0, x1: r.x1, y1: r.y1, ..Default::default() }))),
                (2, Some(s)) => Some(ClampRegion::Shape(s)),
                _ => c.region.as_ref().map(|r| ClampRegion::Box(aabb(r))),
            })
            .collect();
        let r = &reference;
        mirror_ghosts(&regions, &lay.x0, &lay.body_of, &clamped, &r.grid, sph::math::slices(&r.xs), &kernel, dp)?
    } else {
        Vec::new()
    };
    let v = initial_velocity(&cfg, &lay.x0, &clamped)?;
    let load_particles = load_particles(&cfg, &lay, &clamped)?;
    let (coupling, iface, surface) = match two(&lay.x0) {
        Some(x0) => {
            let (c, i) = coupling_set(&cfg, x0, &lay.body_of, &chains);
            (c, i, Vec::new())
        }
        None => {
            let (c, surface) = coupling_surface(&cfg, &lay.x0, &lay.body_of, &clamped, periodic);
            (c, Vec::new(), surface)
        }
    };
    let probe_points = material_points(&cfg, &kernel, &lay.x0, &lay.body_of)?;
    let shifts = periodic.iter().any(|&p| p).then(|| image_shifts(&reference, &lay.x0, &domain, periodic));
    let bonds = Bonds::new(reference.start, &reference.pairs, cfg.tlsph_options().hourglass > 0.0).with_shifts(shifts);
    let mut solver = Tlsph {
        bodies: lay.bodies,
        body_of: lay.body_of,
        x: lay.x0.clone(),
        u: vec![Vector::<D>::zeros(); n],
        a: vec![Vector::<D>::zeros(); n],
        v,
        x0: lay.x0,
        vol0: lay.vol0,
        clamped,
        bonds,
        f: vec![Matrix::<D>::identity(); n],
        pk1: vec![Matrix::<D>::zeros(); n],
        jfit: vec![Matrix::<D>::identity(); n],
        state: vec![StressState::default(); n],
        load_particles,
        fluid_acc: vec![Vector::<D>::zeros(); n],
        coupling,
        chains,
        iface,
        surface,
        kernel,
        h,
        g: Vector::<D>::from_fn(|k, _| [cfg.gravity_x, cfg.gravity_y, cfg.gravity_z][k]),
        t: 0.0,
        step: 0,
        domain,
        blow_up: None,
        advancing: Default::default(),
        kept: None,
        dt_eigen: None,
        ghost_acc: vec![Vector::<D>::zeros(); ghosts.len()],
        ghosts,
        probe_points,
        cfg,
    };
    if let Some(i) = solver.accelerations() {
        return Err(SolidError::Config(format!("deformation gradient singular at particle {i} in the reference state")));
    }
    let w2 = solver.largest_stiffness_eigenvalue(200);
    // No free particle (or no stiffness): the cfl bound stands alone.
    solver.dt_eigen = (w2.is_finite() && w2 > 0.0).then(|| solver.cfg.cfl * 2.0 / w2.sqrt());
    Ok(solver)
}

/// The interpolation weights of each probe at a material point
/// (`Probe.interpolate`): a linear moving-least-squares fit over the
/// particles of the nearest particle's body within the kernel's support of
/// the point, in the reference configuration, so they are fixed for the run.
fn material_points<const D: usize>(cfg: &SolidConfig, kernel: &Kernel, x0: &[Vector<D>], body_of: &[u16]) -> Result<Vec<Option<Vec<(usize, f64)>>>, SolidError> {
    let reach2 = kernel.support() * kernel.support();
    let mut out = Vec::with_capacity(cfg.probes.len());
    for (k, p) in cfg.probes.iter().enumerate() {
        let fitted = matches!(ProbeKind::try_from(p.kind), Ok(ProbeKind::ProbeDisplacementX | ProbeKind::ProbeDisplacementY | ProbeKind::ProbeDisplacementZ | ProbeKind::ProbeStressYy | ProbeKind::ProbeVonMises));
        if !(p.interpolate && fitted) {
            out.push(None);
            continue;
        }
        let at = Vector::<D>::from_fn(|k, _| [p.x, p.y, p.z][k]);
        let nearest = (0..x0.len()).min_by(|&a, &b| (x0[a] - at).norm_squared().total_cmp(&(x0[b] - at).norm_squared())).unwrap_or(0);
        let ids: Vec<usize> = (0..x0.len()).filter(|&j| body_of[j] == body_of[nearest] && (x0[j] - at).norm_squared() < reach2).collect();
        let count = ids.len();
        let Some(weights) = linear_fit_at(at, ids, x0, kernel) else {
            let (point, needs) = if D == 2 { (format!("({}, {})", p.x, p.y), "three particles of a body, not on one line") } else { (format!("({}, {}, {})", p.x, p.y, p.z), "four particles of a body, not on one plane") };
            return Err(SolidError::Config(format!("probes[{k}] {point}: interpolate needs {needs}, within the kernel's support {} m of the point; it has {count}", kernel.support())));
        };
        out.push(Some(weights));
    }
    Ok(out)
}

/// The weights, paired with the particles `ids` of the reference lattice
/// `x0`, of the linear moving-least-squares fit at `at` with kernel
/// weights (`sph::mls::linear_weights`), or None where they fix no plane:
/// the probes' material points and the mirror clamp's images.
pub(super) fn linear_fit_at<const D: usize>(at: Vector<D>, ids: Vec<usize>, x0: &[Vector<D>], kernel: &Kernel) -> Option<Vec<(usize, f64)>> {
    let nb: Vec<([f64; D], f64)> = ids.iter().map(|&j| (std::array::from_fn(|k| x0[j][k] - at[k]), kernel.w_r2((x0[j] - at).norm_squared()))).collect();
    let mut w = Vec::new();
    sph::mls::linear_weights(&nb, kernel.h, &mut w).then(|| ids.into_iter().zip(w).collect())
}
