//! Setting up a [`SolidSolver`] from its configuration, in named stages.

use super::mirror::mirror_ghosts;
use super::outline::{body_shape, clamp, clamp_shape, traced_ring};
use super::*;
use crate::interface::{open_chains, outer_ring};
use sph::Shape;

/// What the contract allows, checked; the domain and the kernel.
fn check(cfg: &SolidConfig) -> Result<(Rect, Kernel), SolidError> {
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
    bounds::gravity(cfg.gravity_x, cfg.gravity_y).map_err(SolidError::Config)?;
    for (k, c) in cfg.clamps.iter().enumerate() {
        let r = c.region.unwrap_or_default();
        for v in [r.x0, r.y0, r.x1, r.y1] {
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
    let domain = rect(&cfg.domain).ok_or_else(|| SolidError::Config("domain missing".into()))?;
    for (k, p) in cfg.probes.iter().enumerate() {
        if !domain.contains(p.x, p.y) {
            return bad(format!("probes[{k}] ({}, {}) lies outside the domain", p.x, p.y));
        }
        let kinds: Vec<ProbeKind> = ProbeKind::SOLID.iter().chain(&ProbeKind::PAIR_STRETCH).copied().collect();
        ProbeKind::answered(p.kind, &kinds, k).map_err(SolidError::Config)?;
    }
    let filled: Vec<Rect> = cfg.bodies.iter().filter_map(|b| body_shape(b).map(|s| s.bounds())).collect();
    sph::check_lattice_size(&domain, &filled, cfg.dp).map_err(SolidError::Config)?;
    let kind = match ProtoKernel::try_from(cfg.tlsph_options().kernel) {
        Ok(ProtoKernel::Gaussian) => KernelKind::Gaussian,
        Ok(ProtoKernel::WendlandC2) => KernelKind::WendlandC2,
        Err(_) => return bad(format!("unknown kernel {}", cfg.tlsph_options().kernel)),
    };
    Ok((domain, Kernel::new(kind, cfg.tlsph_options().h_factor * cfg.dp, 2)))
}

/// The bodies' particles on their lattices, and each body's outer layer.
struct Layout {
    bodies: Vec<Body>,
    x0: Vec<V2>,
    body_of: Vec<u16>,
    vol0: Vec<f64>,
    /// Per body: its outer layer counter-clockwise, and its four corners.
    rings: Vec<(Vec<usize>, Vec<usize>)>,
}

fn lay_bodies(cfg: &SolidConfig, domain: &Rect) -> Result<Layout, SolidError> {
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
        let shape = body_shape(sb).ok_or_else(|| SolidError::Config(format!("bodies[{b}]: rect or shape missing")))?;
        if let Some(why) = shape.invalid() {
            return bad(format!("bodies[{b}]: {why}"));
        }
        let r = shape.bounds();
        if !(domain.contains(r.x0, r.y0) && domain.contains(r.x1, r.y1)) {
            return bad(format!("bodies[{b}] {r:?} lies outside the domain {domain:?}"));
        }
        let hooke = Hooke2D::new(m.youngs_modulus, m.poisson_ratio, sb.plane_strain);
        lay.bodies.push(Body {
            rho0: m.rho0,
            youngs: m.youngs_modulus,
            nu: m.poisson_ratio,
            plane_strain: sb.plane_strain,
            c: (m.youngs_modulus / m.rho0).sqrt(),
            c_p: (hooke.p_modulus() / m.rho0).sqrt(),
            hooke,
        });
        let first = lay.x0.len();
        let pts = shape.fill(dp);
        if pts.is_empty() {
            return bad(format!("bodies[{b}] holds no particle at dp = {dp}"));
        }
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
        if cfg.tlsph_options().second_order_gradient && thick < 3 {
            return bad(format!("bodies[{b}] is {thick} particle rows thick at dp = {dp}: the second-order gradient needs at least 3 (use a smaller dp, or the Bonet-Lok gradient)"));
        }
        for p in pts {
            lay.x0.push(V2::new(p[0], p[1]));
            lay.body_of.push(b as u16);
            lay.vol0.push(dp * dp);
        }
        lay.rings.push(ring);
    }
    Ok(lay)
}

/// The reference neighbour lists (each sorted by neighbour) with kernel
/// values and gradients, and the grid they were found with.
struct Reference {
    start: Vec<usize>,
    pairs: Vec<RefPair>,
    grid: CellGrid<2>,
    xs: Vec<f64>,
    ys: Vec<f64>,
}

fn reference_pairs(kernel: &Kernel, x0: &[V2], body_of: &[u16], vol0: &[f64]) -> Reference {
    let (n, s) = (x0.len(), kernel.support());
    let (lo, hi) = x0.iter().fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), p| ([lo[0].min(p.x), lo[1].min(p.y)], [hi[0].max(p.x), hi[1].max(p.y)]));
    let mut grid = CellGrid::new(lo, hi, s);
    let xs: Vec<f64> = x0.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = x0.iter().map(|p| p.y).collect();
    grid.rebuild([&xs, &ys]);
    let mut start = vec![0usize; n + 1];
    let mut pairs = Vec::new();
    for i in 0..n {
        let mut list = Vec::new();
        grid.for_each_neighbour([xs[i], ys[i]], s * s, [&xs, &ys], |j, [dx, dy], r2| {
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
    Reference { start, pairs, grid, xs, ys }
}

/// Gradient weights g_ij of Eq. 14/19 (see RefPair): the paper's grad W, the
/// Bonet-Lok corrected B_i grad W, or the second-order ones; then
/// g_j = -g_ji from the reverse pair (lists are sorted by j).
fn gradient_weights(cfg: &SolidConfig, h: f64, r: &mut Reference) -> Result<(), SolidError> {
    let (start, pairs) = (&r.start, &mut r.pairs);
    let n = start.len() - 1;
    if cfg.tlsph_options().second_order_gradient {
        for i in 0..n {
            let list = &mut pairs[start[i]..start[i + 1]];
            let g = crate::forces::quadratic_gradient_weights(list, h).ok_or_else(|| SolidError::Config(format!("second-order gradient singular at particle {i} (too few neighbours)")))?;
            for (q, g) in list.iter_mut().zip(g) {
                q.gi = g;
            }
        }
    } else if cfg.tlsph_options().kernel_correction {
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
    if cfg.tlsph_options().second_order_gradient || cfg.tlsph_options().kernel_correction {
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
    Ok(())
}

/// Eq. 25-26's plate mode (option `initial_velocity`), or rest.
fn initial_velocity(cfg: &SolidConfig, x0: &[V2], clamped: &[bool]) -> Result<Vec<V2>, SolidError> {
    let mut v = vec![V2::zeros(); x0.len()];
    if let Some(pm) = &cfg.initial_velocity {
        if !(pm.length > 0.0 && pm.kl > 0.0 && pm.v_tip.is_finite()) {
            return Err(SolidError::Config("initial_velocity needs length > 0, kl > 0 and a finite v_tip".into()));
        }
        for i in 0..x0.len() {
            let sd = x0[i].x - pm.x_clamp;
            if sd > 0.0 && !clamped[i] {
                v[i].y = plate_mode_velocity(sd, pm.length, pm.kl, pm.v_tip);
            }
        }
    }
    Ok(v)
}

/// Each load spread over the free particles of its region: (particle,
/// acceleration, ramp time).
fn load_particles(cfg: &SolidConfig, lay: &Layout, clamped: &[bool]) -> Result<Vec<(usize, V2, f64)>, SolidError> {
    let (x0, n) = (&lay.x0, lay.x0.len());
    let mut out = Vec::new();
    for (l, ld) in cfg.loads.iter().enumerate() {
        let r = rect(&ld.region).ok_or_else(|| SolidError::Config(format!("loads[{l}].region missing")))?;
        let ids: Vec<usize> = (0..n).filter(|&i| r.contains(x0[i].x, x0[i].y) && !clamped[i]).collect();
        if ids.is_empty() {
            return Err(SolidError::Config(format!("loads[{l}] {r:?} holds no free solid particle")));
        }
        if !(ld.fx.is_finite() && ld.fy.is_finite() && ld.ramp_time >= 0.0) {
            return Err(SolidError::Config(format!("loads[{l}] needs finite fx, fy and ramp_time >= 0")));
        }
        for &i in &ids {
            let b = &cfg.bodies[lay.body_of[i] as usize];
            let thick = if b.plane_strain || b.thickness <= 0.0 { 1.0 } else { b.thickness };
            let m = lay.bodies[lay.body_of[i] as usize].rho0 * lay.vol0[i];
            out.push((i, V2::new(ld.fx, ld.fy) / (thick * ids.len() as f64 * m), ld.ramp_time));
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

pub(super) fn build(cfg: SolidConfig) -> Result<SolidSolver, SolidError> {
    let (domain, kernel) = check(&cfg)?;
    let (dp, h) = (cfg.dp, kernel.h);
    let mut lay = lay_bodies(&cfg, &domain)?;
    let n = lay.x0.len();
    let clamped = clamp(&cfg, &lay.x0)?;
    let chains = open_chains(std::mem::take(&mut lay.rings), &clamped);
    let mut reference = reference_pairs(&kernel, &lay.x0, &lay.body_of, &lay.vol0);
    gradient_weights(&cfg, h, &mut reference)?;
    let ghosts = if cfg.tlsph_options().mirror_clamp {
        let regions: Vec<Shape> = cfg.clamps.iter().filter_map(clamp_shape).collect();
        let r = &reference;
        mirror_ghosts(&regions, &lay.x0, &lay.body_of, &clamped, &r.grid, &r.xs, &r.ys, &kernel, dp)?
    } else {
        Vec::new()
    };
    let v = initial_velocity(&cfg, &lay.x0, &clamped)?;
    let load_particles = load_particles(&cfg, &lay, &clamped)?;
    let (coupling, iface) = coupling_set(&cfg, &lay.x0, &lay.body_of, &chains);
    let probe_points = material_points(&cfg, &kernel, &lay.x0, &lay.body_of)?;
    let mut solver = SolidSolver {
        bodies: lay.bodies,
        body_of: lay.body_of,
        x: lay.x0.clone(),
        u: vec![V2::zeros(); n],
        a: vec![V2::zeros(); n],
        v,
        x0: lay.x0,
        vol0: lay.vol0,
        clamped,
        bonds: Bonds::new(reference.start, &reference.pairs, cfg.tlsph_options().hourglass > 0.0),
        f: vec![M2::identity(); n],
        pk1: vec![M2::zeros(); n],
        jfit: vec![M2::identity(); n],
        state: vec![StressState::default(); n],
        load_particles,
        fluid_acc: vec![V2::zeros(); n],
        coupling,
        chains,
        iface,
        kernel,
        h,
        g: V2::new(cfg.gravity_x, cfg.gravity_y),
        t: 0.0,
        step: 0,
        domain,
        blow_up: None,
        advancing: Default::default(),
        kept: None,
        dt_eigen: None,
        ghost_acc: vec![V2::zeros(); ghosts.len()],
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
fn material_points(cfg: &SolidConfig, kernel: &Kernel, x0: &[V2], body_of: &[u16]) -> Result<Vec<Option<Vec<(usize, f64)>>>, SolidError> {
    let reach2 = kernel.support() * kernel.support();
    let mut out = Vec::with_capacity(cfg.probes.len());
    for (k, p) in cfg.probes.iter().enumerate() {
        let fitted = matches!(ProbeKind::try_from(p.kind), Ok(ProbeKind::ProbeDisplacementX | ProbeKind::ProbeDisplacementY | ProbeKind::ProbeStressYy | ProbeKind::ProbeVonMises));
        if !(p.interpolate && fitted) {
            out.push(None);
            continue;
        }
        let at = V2::new(p.x, p.y);
        let nearest = (0..x0.len()).min_by(|&a, &b| (x0[a] - at).norm_squared().total_cmp(&(x0[b] - at).norm_squared())).unwrap_or(0);
        let ids: Vec<usize> = (0..x0.len()).filter(|&j| body_of[j] == body_of[nearest] && (x0[j] - at).norm_squared() < reach2).collect();
        let count = ids.len();
        let Some(weights) = linear_fit_at(at, ids, x0, kernel) else {
            return Err(SolidError::Config(format!(
                "probes[{k}] ({}, {}): interpolate needs three particles of a body, not on one line, within the kernel's support {} m of the point; it has {}",
                p.x,
                p.y,
                kernel.support(),
                count
            )));
        };
        out.push(Some(weights));
    }
    Ok(out)
}

/// The weights, paired with the particles `ids` of the reference lattice
/// `x0`, of the linear moving-least-squares fit at `at` with kernel
/// weights (`sph::mls::linear_weights`), or None where they fix no plane:
/// the probes' material points and the mirror clamp's images.
pub(super) fn linear_fit_at(at: V2, ids: Vec<usize>, x0: &[V2], kernel: &Kernel) -> Option<Vec<(usize, f64)>> {
    let nb: Vec<([f64; 2], f64)> = ids.iter().map(|&j| ([x0[j].x - at.x, x0[j].y - at.y], kernel.w_r2((x0[j] - at).norm_squared()))).collect();
    let mut w = Vec::new();
    sph::mls::linear_weights(&nb, kernel.h, &mut w).then(|| ids.into_iter().zip(w).collect())
}
