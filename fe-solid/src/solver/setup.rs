//! Set-up stages of [`FeSolver::new`]: the coupling set and interface
//! entries, the cases' loads, the probes' material points.

use super::*;

/// The coupling set (particles within `coupling_reach` of their body
/// rectangle's nearest face, as the contract has it) and the interface
/// entries along the chains, corners left out unless `interface_corners`.
pub(super) fn coupling_set(cfg: &SolidConfig, mesh: &Mesh, px: &[V2], chains: &[Chain]) -> (Vec<usize>, Vec<(usize, usize, u32)>) {
    let mut coupling = Vec::new();
    if cfg.coupling_reach > 0.0 {
        for (p, x) in px.iter().enumerate() {
            let r = mesh.blocks[mesh.body_of[p] as usize].0;
            if (x.x - r.x0).min(r.x1 - x.x).min(x.y - r.y0).min(r.y1 - x.y) < cfg.coupling_reach {
                coupling.push(p);
            }
        }
    }
    let mut index = vec![u32::MAX; px.len()];
    for (k, &p) in coupling.iter().enumerate() {
        index[p] = k as u32;
    }
    let mut iface = Vec::new();
    if !coupling.is_empty() {
        for (c, ch) in chains.iter().enumerate() {
            for (k, &p) in ch.nodes.iter().enumerate() {
                if (cfg.interface_corners || !ch.corner[k]) && index[p] != u32::MAX {
                    iface.push((c, k, index[p]));
                }
            }
        }
    }
    (coupling, iface)
}

/// Each load spread evenly over the free particles in its region, on their centre nodes.
pub(super) fn case_loads(cfg: &SolidConfig, mesh: &Mesh, px: &[V2], clamped: &[bool]) -> Result<Vec<(usize, V2, f64)>, FeError> {
    let mut out = Vec::new();
    for (l, ld) in cfg.loads.iter().enumerate() {
        let r = rect(&ld.region).ok_or_else(|| FeError::Config(format!("loads[{l}].region missing")))?;
        if !(ld.fx.is_finite() && ld.fy.is_finite() && ld.ramp_time >= 0.0) {
            return Err(FeError::Config(format!("loads[{l}] needs finite fx, fy and ramp_time >= 0")));
        }
        let ids: Vec<usize> = (0..px.len()).filter(|&p| r.contains(px[p].x, px[p].y) && !clamped[p]).collect();
        if ids.is_empty() {
            return Err(FeError::Config(format!("loads[{l}] {r:?} holds no free solid particle")));
        }
        for &p in &ids {
            let b = &cfg.bodies[mesh.body_of[p] as usize];
            let thick = if b.plane_strain || b.thickness <= 0.0 { 1.0 } else { b.thickness };
            out.push((mesh.particle_node(p), V2::new(ld.fx, ld.fy) / (thick * ids.len() as f64), ld.ramp_time));
        }
    }
    Ok(out)
}

/// A probe with `interpolate` reads the finite-element field at its
/// material point: the element of the body holding it (or the nearest
/// body's nearest element) and its natural coordinates.
pub(super) fn probe_points(cfg: &SolidConfig, mesh: &Mesh, domain: &Rect) -> Result<Vec<Option<(usize, f64, f64)>>, FeError> {
    let mut out = Vec::with_capacity(cfg.probes.len());
    for (k, p) in cfg.probes.iter().enumerate() {
        if !domain.contains(p.x, p.y) {
            return Err(FeError::Config(format!("probes[{k}] ({}, {}) lies outside the domain", p.x, p.y)));
        }
        ProbeKind::answered(p.kind, &ProbeKind::SOLID, k).map_err(FeError::Config)?;
        let fitted = matches!(ProbeKind::try_from(p.kind), Ok(ProbeKind::ProbeDisplacementX | ProbeKind::ProbeDisplacementY | ProbeKind::ProbeStressYy | ProbeKind::ProbeVonMises));
        if !(p.interpolate && fitted) {
            out.push(None);
            continue;
        }
        let distance = |r: &Rect| (r.x0 - p.x).max(p.x - r.x1).max(0.0).hypot((r.y0 - p.y).max(p.y - r.y1).max(0.0));
        let b = (0..mesh.blocks.len()).min_by(|&a, &b| distance(&mesh.blocks[a].0).total_cmp(&distance(&mesh.blocks[b].0))).unwrap_or(0);
        out.push(Some(mesh.locate(b, p.x, p.y)));
    }
    Ok(out)
}
