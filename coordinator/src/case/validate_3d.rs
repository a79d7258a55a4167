//! The checks of a 3-D case (a 6-number domain): boxes where a 2-D case
//! has rectangles, a z in every point, and a fluid or a solid the 3-D
//! solvers serve (a solid that does not serve 3-D is refused at the run by
//! its own Describe, by name).

use super::validate::{external, fluid_numbers, motion, probes, run, Checks};
use super::{err, CaseError, LoadedCase};

/// [x0, y0, z0, x1, y1, z1], finite, with x1 > x0, y1 > y0, z1 > z0.
fn a_box(ck: &Checks, key: &str, b: &[f64]) -> Result<[f64; 6], CaseError> {
    let Ok(b) = <[f64; 6]>::try_from(b) else {
        return Err(err(ck.file, key, format!("a 3-D case's box is [x0, y0, z0, x1, y1, z1], got {} numbers", b.len())));
    };
    if !(b.iter().all(|v| v.is_finite()) && b[3] > b[0] && b[4] > b[1] && b[5] > b[2]) {
        return Err(err(ck.file, key, format!("{b:?} needs finite x1 > x0, y1 > y0 and z1 > z0")));
    }
    Ok(b)
}

fn inside(b: &[f64; 6], d: &[f64; 6]) -> bool {
    (0..3).all(|k| b[k] >= d[k] && b[k + 3] <= d[k + 3])
}

fn box_in(ck: &Checks, key: &str, b: &[f64], d: &[f64; 6], what: &str) -> Result<[f64; 6], CaseError> {
    let b = a_box(ck, key, b)?;
    if inside(&b, d) {
        Ok(b)
    } else {
        Err(err(ck.file, key, format!("{b:?} lies outside the {what} {d:?}")))
    }
}

pub fn validate(lc: &LoadedCase) -> Result<(), CaseError> {
    let c = &lc.case;
    let ck = Checks { file: &lc.path };
    if let Some(n) = &c.name {
        ck.plain_name("name", n, "names the output files")?;
    }
    if let Some(g) = c.gravity.as_ref().filter(|g| g.len() != 3) {
        return Err(err(&lc.path, "gravity", format!("a 3-D case's gravity is [gx, gy, gz], got {} numbers", g.len())));
    }
    let g = c.gravity();
    if !(g.iter().all(|g| g.is_finite()) && (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt() <= 1e3) {
        return Err(err(&lc.path, "gravity", format!("must be finite with |g| <= 1e3 m/s^2, got {g:?}")));
    }
    let domain = a_box(&ck, "domain", &c.domain)?;
    run(&ck, lc)?;
    let Some(fl) = &c.fluid else {
        let Some(s) = &c.solid else {
            return Err(err(&lc.path, "fluid/solid", "a case needs a [fluid] or a [solid] section"));
        };
        solid(&ck, lc, s, &domain)?;
        super::validate::periodic(&ck, lc)?;
        external(lc)?;
        return probes(&ck, lc);
    };
    if let Some(s) = &c.solid {
        solid(&ck, lc, s, &domain)?;
    }
    fluid_numbers(&ck, lc, fl)?;
    if fl.blocks.is_empty() {
        return Err(err(ck.file, "fluid.blocks", "needs at least one fluid box"));
    }
    let tank = match &fl.tank {
        Some(t) => {
            ck.positive("fluid.tank.width", t.width)?;
            ck.positive("fluid.tank.breadth", t.breadth.ok_or_else(|| err(ck.file, "fluid.tank.breadth", "a 3-D tank needs its breadth (along y)"))?)?;
            ck.positive("fluid.tank.height", t.height)?;
            if t.layers == Some(0) {
                return Err(err(ck.file, "fluid.tank.layers", "must be at least 1"));
            }
            if !t.origin.is_empty() && t.origin.len() != 3 {
                return Err(err(ck.file, "fluid.tank.origin", format!("a 3-D tank's origin is [x, y, z], got {} numbers", t.origin.len())));
            }
            let o = t.origin_at(3);
            Some([o[0], o[1], o[2], o[0] + t.width, o[1] + t.breadth.unwrap_or(0.0), o[2] + t.height])
        }
        None => None,
    };
    let mut laid = Vec::new();
    for (k, b) in fl.blocks.iter().enumerate() {
        let key = format!("fluid.blocks[{k}]");
        let b = box_in(&ck, &key, b, &domain, "domain")?;
        let across: Vec<usize> = (0..3).map(|a| sph::lattice::cells_across(b[a + 3] - b[a], fl.dp)).collect();
        if across.iter().any(|&n| n < 2) {
            return Err(err(ck.file, "fluid.dp", format!("{} puts {} x {} x {} particles in {key} {b:?}: a block needs at least 2 across each way (use a smaller dp)", cosim_proto::bounds::shown(fl.dp), across[0], across[1], across[2])));
        }
        if let Some(t) = &tank {
            if !inside(&b, t) {
                return Err(err(ck.file, &key, format!("{b:?} lies outside the tank {t:?}")));
            }
        }
        laid.push(b);
    }
    for (k, w) in fl.walls.iter().enumerate() {
        let key = format!("fluid.walls[{k}]");
        if let Some(b) = w.boxed() {
            laid.push(box_in(&ck, &key, b, &domain, "domain")?);
            continue;
        }
        let Some([z0, z1]) = w.extent_z() else {
            return Err(err(ck.file, &key, "a 3-D case's wall is a box [x0, y0, z0, x1, y1, z1], or a circle or polygon with z = [z0, z1]"));
        };
        let shape = w.shape();
        if let Some(why) = shape.invalid() {
            return Err(err(ck.file, &key, why));
        }
        if !(z0.is_finite() && z1.is_finite() && z1 > z0) {
            return Err(err(ck.file, &format!("{key}.z"), format!("must be [z0, z1] with z1 > z0, got [{z0}, {z1}]")));
        }
        let b = shape.bounds();
        let bounds = box_in(&ck, &key, &[b.x0, b.y0, z0, b.x1, b.y1, z1], &domain, "domain")?;
        // Fluid, walls and bodies may touch but not overlap: no fluid
        // lattice point of a block inside the shape.
        for (f, blk) in laid.iter().take(fl.blocks.len()).enumerate() {
            let cube = sph::lattice::Aabb { lo: [blk[0], blk[1], blk[2]], hi: [blk[3], blk[4], blk[5]] };
            if sph::lattice::fill_box(&cube, fl.dp).iter().any(|p| p[2] > z0 && p[2] < z1 && shape.contains(p[0], p[1])) {
                return Err(err(ck.file, &key, format!("covers fluid of fluid.blocks[{f}] {blk:?}: fluid, walls and bodies may touch but not overlap")));
            }
        }
        laid.push(bounds);
    }
    if let Some(m) = &fl.motion {
        motion(&ck, "fluid.motion", m)?;
    }
    for (k, w) in fl.moving_walls.iter().enumerate() {
        let key = format!("fluid.moving_walls[{k}]");
        let Some(b) = w.shape.boxed() else {
            return Err(err(ck.file, &format!("{key}.shape"), "a 3-D case's moving wall is a box [x0, y0, z0, x1, y1, z1]"));
        };
        laid.push(box_in(&ck, &format!("{key}.shape"), b, &domain, "domain")?);
        motion(&ck, &format!("{key}.motion"), &w.motion)?;
    }
    // Bodies may touch fluid and walls but not overlap the fluid.
    for (k, b) in c.solid.iter().flat_map(|s| s.bodies.iter()).enumerate() {
        let Some(bx) = b.rect.as_ref().and_then(|r| <[f64; 6]>::try_from(r.as_slice()).ok()) else { continue };
        for (f, blk) in laid.iter().take(fl.blocks.len()).enumerate() {
            if (0..3).all(|a| bx[a] < blk[a + 3] && blk[a] < bx[a + 3]) {
                return Err(err(ck.file, &format!("solid.bodies[{k}].rect"), format!("{bx:?} overlaps fluid.blocks[{f}] {blk:?}: fluid, walls and bodies may touch but not overlap")));
            }
        }
    }
    let aabb = |b: &[f64; 6]| sph::lattice::Aabb { lo: [b[0], b[1], b[2]], hi: [b[3], b[4], b[5]] };
    let laid: Vec<_> = laid.iter().map(aabb).collect();
    sph::lattice::check_box_size(&aabb(&domain), &laid, fl.dp).map_err(|e| err(ck.file, "fluid.dp", e))?;
    super::validate::periodic(&ck, lc)?;
    external(lc)?;
    probes(&ck, lc)
}

/// A 3-D solid: boxes for its bodies, clamps and loads, the numbers the
/// solid bounds, and none of the 2-D notions (plane strain, thickness).
fn solid(ck: &Checks, lc: &LoadedCase, s: &super::Solid, domain: &[f64; 6]) -> Result<(), CaseError> {
    use cosim_proto::bounds::*;
    super::validate::solid_numbers(ck, lc, s)?;
    let mut laid = Vec::new();
    for (k, b) in s.bodies.iter().enumerate() {
        let key = |n: &str| format!("solid.bodies[{k}].{n}");
        if b.circle.is_some() || b.polygon.is_some() {
            return Err(err(ck.file, &format!("solid.bodies[{k}]"), "a 3-D body is a box: rect = [x0, y0, z0, x1, y1, z1]"));
        }
        let Some(r) = &b.rect else {
            return Err(err(ck.file, &key("rect"), "a 3-D body needs its box [x0, y0, z0, x1, y1, z1]"));
        };
        let bx = box_in(ck, &key("rect"), r, domain, "domain")?;
        let across: Vec<usize> = (0..3).map(|a| sph::lattice::cells_across(bx[a + 3] - bx[a], s.dp)).collect();
        if across.iter().any(|&n| n < 2) {
            return Err(err(ck.file, "solid.dp", format!("{} puts {} x {} x {} particles in {} {bx:?}: a body needs at least 2 across each way (use a smaller dp)", shown(s.dp), across[0], across[1], across[2], key("rect"))));
        }
        ck.within(&key("rho0"), b.rho0, DENSITY)?;
        ck.within(&key("youngs_modulus"), b.youngs_modulus, YOUNGS_MODULUS)?;
        if !(b.poisson_ratio > -1.0 && b.poisson_ratio < 0.5) {
            return Err(err(ck.file, &key("poisson_ratio"), format!("must lie in (-1, 0.5), got {}", b.poisson_ratio)));
        }
        if b.plane_strain || b.thickness != 0.0 {
            return Err(err(ck.file, &key(if b.plane_strain { "plane_strain" } else { "thickness" }), "is a 2-D notion: a 3-D body is the 3-D law over its box"));
        }
        laid.push(sph::lattice::Aabb { lo: [bx[0], bx[1], bx[2]], hi: [bx[3], bx[4], bx[5]] });
    }
    let d = sph::lattice::Aabb { lo: [domain[0], domain[1], domain[2]], hi: [domain[3], domain[4], domain[5]] };
    sph::lattice::check_box_size(&d, &laid, s.dp).map_err(|e| err(ck.file, "solid.dp", e))?;
    for (k, c) in s.clamps.iter().enumerate() {
        let key = format!("solid.clamps[{k}]");
        // A clamp may reach past the domain: it only selects particles.
        let Some(b) = c.boxed() else {
            return Err(err(ck.file, &key, "a 3-D clamp is a box [x0, y0, z0, x1, y1, z1]"));
        };
        a_box(ck, &key, b)?;
    }
    for (k, l) in s.loads.iter().enumerate() {
        a_box(ck, &format!("solid.loads[{k}].rect"), &l.rect)?;
        if !(l.fx.is_finite() && l.fy.is_finite() && l.fz.is_finite()) {
            return Err(err(ck.file, &format!("solid.loads[{k}]"), "needs finite fx, fy, fz"));
        }
        ck.non_negative(&format!("solid.loads[{k}].ramp_time"), l.ramp_time)?;
    }
    if let Some(m) = &s.initial_velocity {
        ck.positive("solid.initial_velocity.length", m.length)?;
        let (a, b) = (m.x_clamp, m.x_clamp + m.length);
        if !laid.iter().any(|r| r.hi[0] > a && r.lo[0] < b) {
            return Err(err(ck.file, "solid.initial_velocity.x_clamp", format!("the mode's span x = {} to {} meets no body: no particle would be given a velocity", shown(a), shown(b))));
        }
    }
    Ok(())
}
