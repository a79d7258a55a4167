//! The checks a case must pass before any solver starts, each error naming
//! the file, the key and the reason. (The solvers check their own
//! discretisation at Configure: a body too thin for its gradient, a spacing
//! the domain cannot hold.)

use super::{err, CaseError, LoadedCase, PairSweep, R4};
use std::path::Path;

fn rect_ok(r: &R4) -> bool {
    r.iter().all(|v| v.is_finite()) && r[2] > r[0] && r[3] > r[1]
}

/// Two rectangles share an area (more than touching: `eps` of overlap in
/// each direction, the case's lengths being metres).
fn overlap(a: &R4, b: &R4) -> bool {
    let eps = 1e-9;
    a[0].max(b[0]) + eps < a[2].min(b[2]) && a[1].max(b[1]) + eps < a[3].min(b[3])
}

/// Fluid, walls and bodies may touch but not overlap: particles of two of
/// them on one place would double the mass or the wall there (a run would
/// go on "clean" with the wrong answer).
fn no_overlaps(ck: &Checks, lc: &LoadedCase) -> Result<(), CaseError> {
    let mut regions: Vec<(String, R4)> = Vec::new();
    if let Some(f) = &lc.case.fluid {
        regions.extend(f.rects().into_iter().enumerate().map(|(k, b)| (format!("fluid.blocks[{k}]"), b)));
        regions.extend(f.walls.iter().enumerate().filter_map(|(k, b)| Some((format!("fluid.walls[{k}]"), *b.rect()?))));
    }
    if let Some(s) = &lc.case.solid {
        regions.extend(s.bodies.iter().enumerate().filter_map(|(k, b)| Some((format!("solid.bodies[{k}].rect"), *b.region().rect()?))));
    }
    for (i, (key, r)) in regions.iter().enumerate() {
        if let Some((other, o)) = regions[..i].iter().find(|(_, o)| overlap(r, o)) {
            return Err(err(ck.file, key, format!("{r:?} overlaps {other} {o:?}: fluid, walls and bodies may touch but not overlap")));
        }
    }
    Ok(())
}

pub(crate) fn inside(r: &R4, d: &R4) -> bool {
    r[0] >= d[0] && r[1] >= d[1] && r[2] <= d[2] && r[3] <= d[3]
}

/// The checks' vocabulary, bound to the case file.
pub(super) struct Checks<'a> {
    pub(super) file: &'a Path,
}

impl Checks<'_> {
    pub(super) fn positive(&self, key: &str, v: f64) -> Result<(), CaseError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(err(self.file, key, format!("must be > 0, got {}", cosim_proto::bounds::shown(v))))
        }
    }
    /// Within the range the built-in solvers take (`cosim_proto::bounds`).
    pub(super) fn within(&self, key: &str, v: f64, r: cosim_proto::bounds::Range) -> Result<(), CaseError> {
        cosim_proto::bounds::check("it", v, r).map_err(|e| err(self.file, key, e.trim_start_matches("it ").to_string()))
    }
    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<(), CaseError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(err(self.file, key, format!("must be >= 0, got {}", cosim_proto::bounds::shown(v))))
        }
    }
    /// A name that is a file-name stem and a CSV field as it stands:
    /// letters, digits, `_`, `-` and `.`, not starting with `.`.
    pub(super) fn plain_name(&self, key: &str, v: &str, why: &str) -> Result<(), CaseError> {
        let ok = !v.is_empty() && !v.starts_with('.') && v.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
        if ok {
            Ok(())
        } else {
            Err(err(self.file, key, format!("{v:?} must be letters, digits, '_', '-' or '.' (not first): it {why}")))
        }
    }
    /// Text for a CSV header or a plot axis: no comma, quote or line break,
    /// so that a CSV reader never splits or joins a header field.
    pub(super) fn label(&self, key: &str, v: &str) -> Result<(), CaseError> {
        if v.trim().is_empty() || v.contains([',', '"', '\n', '\r']) {
            Err(err(self.file, key, format!("{v:?} must be non-empty text without a comma, a quote or a line break (it heads a CSV column)")))
        } else {
            Ok(())
        }
    }
    pub(super) fn rect(&self, key: &str, r: &R4) -> Result<(), CaseError> {
        if rect_ok(r) {
            Ok(())
        } else {
            Err(err(self.file, key, "must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0"))
        }
    }
    /// A rectangle as `rect`; a circle or polygon that is a region, its
    /// bounds inside the domain.
    pub(super) fn region(&self, key: &str, r: &super::Region, domain: Option<&R4>) -> Result<(), CaseError> {
        if let Some(r) = r.rect() {
            return self.rect(key, r);
        }
        if r.extent_z().is_some() {
            return Err(err(self.file, &format!("{key}.z"), "extrudes a shape along z, in a 2-D case (a 4-number domain)"));
        }
        let shape = r.shape();
        if let Some(why) = shape.invalid() {
            return Err(err(self.file, key, why));
        }
        let b = shape.bounds();
        match domain {
            Some(d) if !inside(&[b.x0, b.y0, b.x1, b.y1], d) => Err(err(self.file, key, format!("reaches outside the domain {d:?}"))),
            _ => Ok(()),
        }
    }
    fn rect_in_domain(&self, key: &str, r: &R4, domain: &R4) -> Result<(), CaseError> {
        self.rect(key, r)?;
        if inside(r, domain) {
            Ok(())
        } else {
            Err(err(self.file, key, format!("{r:?} lies outside the domain {domain:?}")))
        }
    }
}

pub fn validate(lc: &LoadedCase) -> Result<(), CaseError> {
    let c = &lc.case;
    let ck = Checks { file: &lc.path };
    if let Some(n) = &c.name {
        ck.plain_name("name", n, "names the output files")?;
    }
    match c.domain.len() {
        4 => {}
        6 => return super::validate_3d::validate(lc),
        n => return Err(err(&lc.path, "domain", format!("needs 4 numbers [x0, y0, x1, y1] or, for a 3-D case, 6 [x0, y0, z0, x1, y1, z1]; got {n}"))),
    }
    if let Some(g) = c.gravity.as_ref().filter(|g| g.len() != 2) {
        return Err(err(&lc.path, "gravity", format!("a 2-D case's gravity is [gx, gy], got {} numbers", g.len())));
    }
    let g = c.gravity();
    if !(g.iter().all(|g| g.is_finite()) && g[0].hypot(g[1]) <= 1e3) {
        return Err(err(&lc.path, "gravity", format!("must be finite with |g| <= 1e3 m/s^2, got {:?}", [g[0], g[1]])));
    }
    ck.rect("domain", &c.domain_rect())?;
    run(&ck, lc)?;
    if c.fluid.is_none() && c.solid.is_none() {
        return Err(err(&lc.path, "fluid/solid", "a case needs a [fluid] or a [solid] section"));
    }
    fluid(&ck, lc)?;
    periodic(&ck, lc)?;
    solid(&ck, lc)?;
    no_overlaps(&ck, lc)?;
    external(lc)?;
    probes(&ck, lc)
}

/// The periodic axes (2-D and 3-D): each once, the vertical only with the
/// gather sweep and no tank, in a case of fluid alone (the solids take
/// none), each a whole number of fluid.dp long; a tank spans the domain
/// along them (it has no sides there) and does not move along them. The fluid checks the extent against its
/// kernel's support.
pub(super) fn periodic(ck: &Checks, lc: &LoadedCase) -> Result<(), CaseError> {
    let c = &lc.case;
    if c.periodic.is_empty() {
        return Ok(());
    }
    let (dim, names) = (c.dim(), ["x", "y", "z"]);
    let mut seen = [false; 3];
    let gather = c.fluid.as_ref().is_some_and(|f| f.pair_sweep == super::PairSweep::Gather);
    for &a in &c.periodic {
        let a = a as usize;
        if a >= dim {
            return Err(err(ck.file, "periodic", format!("axis {a} ({}) is not an axis of a {dim}-D case", names[a])));
        }
        if a + 1 == dim && c.fluid.is_some() && !gather {
            return Err(err(ck.file, "periodic", format!("axis {a} ({}), the vertical, is periodic only with fluid.pair_sweep = \"gather\" (the symmetric sweep's bands run along it)", names[a])));
        }
        if a + 1 == dim && c.fluid.as_ref().is_some_and(|f| f.tank.is_some()) {
            return Err(err(ck.file, "fluid.tank", format!("a tank has a floor: the vertical {} cannot be periodic with one", names[a])));
        }
        if std::mem::replace(&mut seen[a], true) {
            return Err(err(ck.file, "periodic", format!("axis {a} ({}) is given twice", names[a])));
        }
    }
    if let Some(s) = &c.solid {
        // A body along a periodic axis spans the period (a slab) or keeps off its faces.
        let (lo, hi) = (&c.domain[..dim], &c.domain[dim..]);
        for (k, b) in s.bodies.iter().enumerate() {
            let Some(r) = b.rect.as_ref().filter(|r| r.len() == 2 * dim) else { continue };
            for &a in &c.periodic {
                let a = a as usize;
                let (b0, b1) = (r[a], r[a + dim]);
                let spans = (b0 - lo[a]).abs() <= 1e-9 && (b1 - hi[a]).abs() <= 1e-9;
                if !spans && !(b0 > lo[a] && b1 < hi[a]) {
                    return Err(err(ck.file, &format!("solid.bodies[{k}].rect"), format!("along the periodic {} the body spans [{b0}, {b1}]: a body spans the domain's [{}, {}] (a slab) or keeps inside it", names[a], lo[a], hi[a])));
                }
                let cells = (hi[a] - lo[a]) / s.dp;
                if spans && (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
                    return Err(err(ck.file, "periodic", format!("the domain's extent along {} is {}, not a whole number of solid.dp = {} ({cells:.4}): the body's lattice would not meet its image", names[a], hi[a] - lo[a], s.dp)));
                }
            }
        }
    }
    let Some(fl) = &c.fluid else { return Ok(()) };
    let (lo, hi): (Vec<f64>, Vec<f64>) = (c.domain[..dim].to_vec(), c.domain[dim..].to_vec());
    for &a in &c.periodic {
        let a = a as usize;
        let len = hi[a] - lo[a];
        let cells = len / fl.dp;
        if (cells - cells.round()).abs() > 1e-6 * cells.max(1.0) {
            return Err(err(ck.file, "periodic", format!("the domain's extent along {} is {len}, not a whole number of fluid.dp = {} ({cells:.4}): the lattice would not meet its image across the faces", names[a], fl.dp)));
        }
        if let Some(t) = &fl.tank {
            let (o, size) = (t.origin_at(dim)[a], if a == 0 { t.width } else { t.breadth.unwrap_or(0.0) });
            if (o - lo[a]).abs() > 1e-9 * len || (size - len).abs() > 1e-9 * len {
                let key = if a == 0 { "fluid.tank.width" } else { "fluid.tank.breadth" };
                return Err(err(ck.file, key, format!("along the periodic {} the tank spans [{o}, {}], not the domain's [{}, {}]: a periodic tank has no sides there and spans the period", names[a], o + size, lo[a], hi[a])));
            }
        }
        if fl.motion.as_ref().is_some_and(|m| m.axis as usize == a) {
            return Err(err(ck.file, "fluid.motion.axis", format!("{} is periodic: the tank cannot move along it", names[a])));
        }
    }
    Ok(())
}

/// An external solver is a command or an address, not both; TLS (`ca`,
/// `domain`) is for an address, and its CA file must be readable.
pub(super) fn external(lc: &LoadedCase) -> Result<(), CaseError> {
    for (side, e) in [("fluid", &lc.case.external.fluid), ("solid", &lc.case.external.solid)] {
        let Some(e) = e else { continue };
        let key = |k: &str| format!("external.{side}.{k}");
        match (&e.command, &e.address) {
            (Some(_), Some(_)) => return Err(err(&lc.path, &key("address"), "give a command to launch or an address to attach to, not both")),
            (None, None) => return Err(err(&lc.path, &key("command"), "give a command to launch or an address to attach to")),
            (Some(c), None) if c.first().is_none_or(|p| p.is_empty()) => return Err(err(&lc.path, &key("command"), "is empty: it needs the program to launch")),
            _ => {}
        }
        if let Some(program) = e.command.as_ref().and_then(|c| c.first()) {
            if crate::launch::resolve_program(program, lc.dir()).is_none() {
                return Err(err(&lc.path, &key("command"), format!("{program}: no such program (a path is taken from the case's directory, a bare name from the PATH)")));
            }
        }
        if side == "solid" && lc.case.solid.as_ref().is_some_and(|s| s.solver != super::SolidMethod::default()) {
            return Err(err(&lc.path, "solid.solver", "chooses a built-in solid solver, which [external.solid] replaces: give one or the other"));
        }
        if e.shutdown && e.address.is_none() {
            return Err(err(&lc.path, &key("shutdown"), "is for a solver attached by address (a launched one is always stopped)"));
        }
        if e.ca.is_some() && e.address.is_none() {
            return Err(err(&lc.path, &key("ca"), "TLS is for a solver attached by address (a launched one is on this host's loopback)"));
        }
        if e.domain.is_some() && e.ca.is_none() {
            return Err(err(&lc.path, &key("domain"), "names the certificate of a TLS connection: give its ca too"));
        }
        if let Some(ca) = &e.ca {
            let path = lc.dir().join(ca);
            let pem = std::fs::read_to_string(&path).map_err(|x| err(&lc.path, &key("ca"), format!("{}: {x}", path.display())))?;
            if !pem.contains("-----BEGIN CERTIFICATE-----") {
                return Err(err(&lc.path, &key("ca"), format!("{}: not a PEM certificate", path.display())));
            }
        }
    }
    Ok(())
}

pub(super) fn run(ck: &Checks, lc: &LoadedCase) -> Result<(), CaseError> {
    let r = &lc.case.run;
    ck.positive("run.end_time", r.end_time)?;
    ck.positive("run.output_interval", r.output_interval)?;
    if let Some(p) = r.probe_interval {
        ck.positive("run.probe_interval", p)?;
    }
    ck.positive("run.rpc_timeout", r.rpc_timeout)?;
    if let Some(c) = r.checkpoint_interval {
        ck.positive("run.checkpoint_interval", c)?;
    }
    if r.rpc_timeout > 1e6 {
        return Err(err(ck.file, "run.rpc_timeout", format!("must be at most 1e6 s, got {}", r.rpc_timeout)));
    }
    // Outputs and probe rows a run would write: bounded, so that a slip of
    // the exponent does not fill the disk (or run for ever) one file at a time.
    let count = |key: &str, interval: f64, most: f64, what: &str| {
        let n = r.end_time / interval;
        if n <= most {
            Ok(())
        } else {
            Err(err(ck.file, key, format!("{interval} s gives {n:.3e} {what} over run.end_time = {} s (at most {most:.0e})", r.end_time)))
        }
    };
    // (Each output time also ends a step, VTK or not.)
    count("run.output_interval", r.output_interval, if r.vtk { 1e5 } else { 1e7 }, if r.vtk { "VTK outputs" } else { "output times" })?;
    count("run.probe_interval", r.probe_interval.unwrap_or(r.output_interval), 1e7, "probe rows")?;
    let k = lc.case.coupling.fluid_substeps;
    if !(1..=1000).contains(&k) {
        return Err(err(ck.file, "coupling.fluid_substeps", format!("must be 1 to 1000, got {k}")));
    }
    let c = &lc.case.coupling;
    let f = &c.interface_force;
    if f.solid_acceleration == super::SolidAcceleration::Normal && f.kind == super::InterfaceForceKind::MomentumConserving {
        return Err(err(ck.file, "coupling.interface_force.solid_acceleration", "\"normal\" acts on Eq. 22's pressure, which kind = \"momentum_conserving\" replaces: \"whole\" or \"none\" with it"));
    }
    // What only Eq. 22's segments carry has no effect on the pairwise reaction.
    let coupled = lc.case.fluid.is_some() && lc.case.solid.is_some();
    if coupled && f.kind == super::InterfaceForceKind::MomentumConserving {
        if !f.suction {
            return Err(err(ck.file, "coupling.interface_force.suction", "false floors Eq. 22's pressure, which kind = \"momentum_conserving\" replaces: it would have no effect"));
        }
        if lc.case.solid.as_ref().is_some_and(|s| s.interface_corners) {
            return Err(err(ck.file, "solid.interface_corners", "gives the corners Eq. 22's segments, which kind = \"momentum_conserving\" does not use (its force acts on every coupling particle): it would have no effect"));
        }
    }
    implicit(ck, lc)
}

fn implicit(ck: &Checks, lc: &LoadedCase) -> Result<(), CaseError> {
    let c = &lc.case.coupling;
    let Some(i) = c.implicit() else {
        return match c.implicit {
            Some(_) => Err(err(ck.file, "coupling.implicit", "is read only with coupling.scheme = \"implicit\"")),
            None => Ok(()),
        };
    };
    if !(lc.case.fluid.is_some() && lc.case.solid.is_some()) {
        return Err(err(ck.file, "coupling.scheme", "\"implicit\" needs a fluid and a solid"));
    }
    if c.fluid_substeps > 1 {
        return Err(err(
            ck.file,
            "coupling.fluid_substeps",
            "the implicit scheme sends the fluid the solid's particles at the step's end, which the fluid's extrapolation between exchanges would carry past it: one fluid step per exchange (1)",
        ));
    }
    if lc.case.run.checkpoint_interval.is_some() {
        return Err(err(
            ck.file,
            "run.checkpoint_interval",
            "the implicit scheme's history (its last steps' iterations) is not in a checkpoint, so a resumed run would not be the same run: checkpoints are for the explicit scheme",
        ));
    }
    if !(1e-12..=0.5).contains(&i.tolerance) {
        return Err(err(ck.file, "coupling.implicit.tolerance", format!("must be 1e-12 to 0.5, got {}", i.tolerance)));
    }
    if !(1..=1000).contains(&i.max_iterations) {
        return Err(err(ck.file, "coupling.implicit.max_iterations", format!("must be 1 to 1000, got {}", i.max_iterations)));
    }
    if !(i.initial_relaxation > 0.0 && i.initial_relaxation <= 1.0) {
        return Err(err(ck.file, "coupling.implicit.initial_relaxation", format!("must be above 0 and at most 1, got {}", i.initial_relaxation)));
    }
    if i.reuse_steps > 100 {
        return Err(err(ck.file, "coupling.implicit.reuse_steps", format!("must be 0 to 100, got {}", i.reuse_steps)));
    }
    Ok(())
}

fn fluid(ck: &Checks, lc: &LoadedCase) -> Result<(), CaseError> {
    let Some(fl) = &lc.case.fluid else { return Ok(()) };
    fluid_numbers(ck, lc, fl)?;
    if fl.blocks.is_empty() {
        return Err(err(ck.file, "fluid.blocks", "needs at least one fluid rectangle"));
    }
    if let Some(k) = fl.blocks.iter().position(|b| b.len() != 4) {
        return Err(err(ck.file, &format!("fluid.blocks[{k}]"), format!("a 2-D case's block is a rectangle [x0, y0, x1, y1], got {} numbers", fl.blocks[k].len())));
    }
    if let Some(k) = fl.walls.iter().position(|w| w.boxed().is_some()) {
        return Err(err(ck.file, &format!("fluid.walls[{k}]"), "is a 3-D box, in a 2-D case (a 4-number domain)"));
    }
    let domain = lc.case.domain_rect();
    for (k, b) in fl.rects().iter().enumerate() {
        let key = format!("fluid.blocks[{k}]");
        ck.rect_in_domain(&key, b, &domain)?;
        let across = [b[2] - b[0], b[3] - b[1]].map(|l| sph::lattice::cells_across(l, fl.dp));
        if across.iter().any(|&n| n < 2) {
            return Err(err(ck.file, "fluid.dp", format!("{} puts {} x {} particles in fluid.blocks[{k}] {b:?}: a block needs at least 2 across each way (use a smaller dp)", cosim_proto::bounds::shown(fl.dp), across[0], across[1])));
        }
        if let Some(t) = &fl.tank {
            let o = t.origin_at(2);
            let tr = [o[0], o[1], o[0] + t.width, o[1] + t.height];
            if !inside(b, &tr) {
                return Err(err(ck.file, &key, format!("{b:?} lies outside the tank {tr:?}")));
            }
        }
    }
    for (k, b) in fl.walls.iter().enumerate() {
        ck.region(&format!("fluid.walls[{k}]"), b, Some(&domain))?;
    }
    // The lattices the fluid will lay, counted by their bounds as the
    // solver counts them at Configure, before any is laid here.
    let mut laid: Vec<sph::Rect> = fl.rects().iter().map(|r| sph::Rect::new(r[0], r[1], r[2], r[3])).collect();
    laid.extend(fl.walls.iter().map(|w| w.shape().bounds()));
    lattice_size(ck, "fluid.dp", &domain, &laid, fl.dp)?;
    // A wall or body that is not a rectangle may not cover fluid: no fluid
    // lattice point of a block inside it.
    let bodies: Vec<(String, super::Region)> = lc.case.solid.iter().flat_map(|s| s.bodies.iter().enumerate().map(|(k, b)| (format!("solid.bodies[{k}]"), b.region()))).collect();
    let walls = fl.walls.iter().enumerate().map(|(k, w)| (format!("fluid.walls[{k}]"), w.clone()));
    for (key, w) in walls.chain(bodies).filter(|(_, w)| w.rect().is_none()) {
        let shape = w.shape();
        for (b, r) in fl.rects().iter().enumerate() {
            if sph::fill_rect(&sph::Rect::new(r[0], r[1], r[2], r[3]), fl.dp).iter().any(|p| shape.contains(p[0], p[1])) {
                return Err(err(ck.file, &key, format!("covers fluid of fluid.blocks[{b}] {r:?}: fluid, walls and bodies may touch but not overlap")));
            }
        }
    }
    if let Some(t) = &fl.tank {
        ck.positive("fluid.tank.width", t.width)?;
        ck.positive("fluid.tank.height", t.height)?;
        if t.layers == Some(0) {
            return Err(err(ck.file, "fluid.tank.layers", "must be at least 1"));
        }
    }
    if let Some(m) = &fl.motion {
        if m.axis == super::Axis::Z {
            return Err(err(ck.file, "fluid.motion.axis", "2 (z) is an axis of a 3-D case only"));
        }
        motion(ck, "fluid.motion", m)?;
    }
    for (k, w) in fl.moving_walls.iter().enumerate() {
        let key = format!("fluid.moving_walls[{k}]");
        if w.shape.boxed().is_some() {
            return Err(err(ck.file, &format!("{key}.shape"), "is a 3-D box, in a 2-D case (a 4-number domain)"));
        }
        if w.motion.axis == super::Axis::Z {
            return Err(err(ck.file, &format!("{key}.motion.axis"), "2 (z) is an axis of a 3-D case only"));
        }
        ck.region(&format!("{key}.shape"), &w.shape, Some(&domain))?;
        motion(ck, &format!("{key}.motion"), &w.motion)?;
    }
    Ok(())
}

/// The fluid's numbers, in either dimension: dp, the ranges the fluid
/// bounds (by the case keys of the same names), the correction's sweep.
pub(super) fn fluid_numbers(ck: &Checks, lc: &LoadedCase, fl: &super::Fluid) -> Result<(), CaseError> {
    ck.positive("fluid.dp", fl.dp)?;
    if let Some(cfg) = super::contract::fluid_config(&lc.case, None) {
        for (key, v, r) in cfg.ranges() {
            ck.within(&format!("fluid.{key}"), v, r)?;
        }
    }
    if fl.kernel_correction && fl.pair_sweep != PairSweep::Symmetric {
        return Err(err(ck.file, "fluid.kernel_correction", "needs fluid.pair_sweep = \"symmetric\" (the gather has no pass for the correction matrices)"));
    }
    Ok(())
}

/// A motion's keys are those of its kind, its samples (read at load) a
/// series the fluid can run: from (0, 0), times increasing.
pub(super) fn motion(ck: &Checks, key: &str, m: &super::Motion) -> Result<(), CaseError> {
    use super::MotionKind;
    let (cosine, series) = (m.amplitude.is_some() || m.period.is_some(), m.file.is_some());
    match m.kind {
        MotionKind::Cosine => {
            if series {
                return Err(err(ck.file, &format!("{key}.file"), "belongs to kind = \"time_series\"; a cosine takes amplitude and period"));
            }
            let (Some(a), Some(p)) = (m.amplitude, m.period) else {
                return Err(err(ck.file, &format!("{key}.{}", if m.amplitude.is_none() { "amplitude" } else { "period" }), "a cosine motion needs amplitude and period"));
            };
            ck.positive(&format!("{key}.period"), p)?;
            let _ = a;
        }
        MotionKind::TimeSeries => {
            if cosine {
                return Err(err(ck.file, &format!("{key}.{}", if m.amplitude.is_some() { "amplitude" } else { "period" }), "belongs to kind = \"cosine\"; a time series takes file (and column)"));
            }
            if !series {
                return Err(err(ck.file, &format!("{key}.file"), "a time series needs its file"));
            }
            if let Some(why) = super::contract::wall_motion(m).invalid() {
                return Err(err(ck.file, &format!("{key}.file"), why));
            }
        }
    }
    Ok(())
}

/// The particle count and cell grid a spacing gives, within what a solver
/// takes (`sph::check_lattice_size`, which the built-in solvers apply at
/// Configure).
fn lattice_size(ck: &Checks, key: &str, domain: &R4, laid: &[sph::Rect], dp: f64) -> Result<(), CaseError> {
    let d = sph::Rect::new(domain[0], domain[1], domain[2], domain[3]);
    sph::check_lattice_size(&d, laid, dp).map_err(|e| err(ck.file, key, e))
}

/// What a solid section needs in either dimension: its spacing, the numbers
/// the solid bounds (by the case keys of the same names; its coupling reach
/// comes from the fluid, not the case), a body.
pub(super) fn solid_numbers(ck: &Checks, lc: &LoadedCase, s: &super::Solid) -> Result<(), CaseError> {
    ck.positive("solid.dp", s.dp)?;
    if let Some(cfg) = super::contract::solid_config(&lc.case, 0.0, true) {
        for (key, v, r) in cfg.ranges().into_iter().filter(|(k, ..)| *k != "coupling_reach").chain(cfg.tlsph_options().ranges()) {
            ck.within(&format!("solid.{key}"), v, r)?;
        }
    }
    if s.bodies.is_empty() {
        return Err(err(ck.file, "solid.bodies", "needs at least one body"));
    }
    Ok(())
}

pub(super) fn solid(ck: &Checks, lc: &LoadedCase) -> Result<(), CaseError> {
    let Some(s) = &lc.case.solid else { return Ok(()) };
    use cosim_proto::bounds::*;
    solid_numbers(ck, lc, s)?;
    for (k, b) in s.bodies.iter().enumerate() {
        let key = |n: &str| format!("solid.bodies[{k}].{n}");
        let given = [b.rect.is_some(), b.circle.is_some(), b.polygon.is_some()].iter().filter(|&&g| g).count();
        if given != 1 {
            return Err(err(ck.file, &format!("solid.bodies[{k}]"), format!("needs exactly one of rect, circle, polygon (got {given})")));
        }
        if b.rect.as_ref().is_some_and(|r| r.len() != 4) {
            return Err(err(ck.file, &key("rect"), format!("a 2-D body's rect is [x0, y0, x1, y1], got {} numbers", b.rect.as_ref().map_or(0, |r| r.len()))));
        }
        match b.region().rect() {
            Some(r) => ck.rect_in_domain(&key("rect"), r, &lc.case.domain_rect())?,
            None => ck.region(&format!("solid.bodies[{k}]"), &b.region(), Some(&lc.case.domain_rect()))?,
        }
        ck.within(&key("rho0"), b.rho0, DENSITY)?;
        ck.within(&key("youngs_modulus"), b.youngs_modulus, YOUNGS_MODULUS)?;
        if !(b.poisson_ratio > -1.0 && b.poisson_ratio < 0.5) {
            return Err(err(ck.file, &key("poisson_ratio"), format!("must lie in (-1, 0.5), got {}", b.poisson_ratio)));
        }
        if !b.plane_strain {
            ck.positive(&key("thickness"), b.thickness).map_err(|e| CaseError { reason: format!("{} (plane stress needs the thickness)", e.reason), ..e })?;
        }
    }
    let laid: Vec<sph::Rect> = s.bodies.iter().map(|b| b.region().shape().bounds()).collect();
    if let Some(m) = &s.initial_velocity {
        ck.positive("solid.initial_velocity.length", m.length)?;
        let (a, b) = (m.x_clamp, m.x_clamp + m.length);
        if !laid.iter().any(|r| r.x1 > a && r.x0 < b) {
            return Err(err(ck.file, "solid.initial_velocity.x_clamp", format!("the mode's span x = {} to {} meets no body: no particle would be given a velocity", cosim_proto::bounds::shown(a), cosim_proto::bounds::shown(b))));
        }
    }
    lattice_size(ck, "solid.dp", &lc.case.domain_rect(), &laid, s.dp)?;
    for (k, r) in s.clamps.iter().enumerate() {
        // A clamp may reach past the domain: it only selects particles.
        ck.region(&format!("solid.clamps[{k}]"), r, None)?;
    }
    for (k, l) in s.loads.iter().enumerate() {
        let Ok(r) = <R4>::try_from(l.rect.as_slice()) else {
            return Err(err(ck.file, &format!("solid.loads[{k}].rect"), format!("a 2-D load's region is [x0, y0, x1, y1], got {} numbers", l.rect.len())));
        };
        ck.rect(&format!("solid.loads[{k}].rect"), &r)?;
        if l.fz != 0.0 {
            return Err(err(ck.file, &format!("solid.loads[{k}].fz"), "belongs to a 3-D case (a 6-number domain)"));
        }
        ck.non_negative(&format!("solid.loads[{k}].ramp_time"), l.ramp_time)?;
    }
    Ok(())
}

pub(super) fn probes(ck: &Checks, lc: &LoadedCase) -> Result<(), CaseError> {
    let (f, c) = (&lc.path, &lc.case);
    for (k, p) in c.probes.iter().enumerate() {
        let key = |n: &str| format!("probes[{k}].{n}");
        ck.plain_name(&key("name"), &p.name, "heads the probe's CSV column and names its plot")?;
        if c.dim() == 3 {
            let d = &c.domain;
            for (n, v, lo, hi) in [("x", p.x, d[0], d[3]), ("y", p.y, d[1], d[4]), ("z", p.z, d[2], d[5])] {
                if !(v.is_finite() && v >= lo && v <= hi) {
                    return Err(err(f, &key(n), format!("({}, {}, {}) must be a finite point inside the domain {d:?}", p.x, p.y, p.z)));
                }
            }
        } else {
            let d = &c.domain_rect();
            for (n, v, lo, hi) in [("x", p.x, d[0], d[2]), ("y", p.y, d[1], d[3])] {
                if !(v.is_finite() && v >= lo && v <= hi) {
                    return Err(err(f, &key(n), format!("({}, {}) must be a finite point inside the domain {d:?}", p.x, p.y)));
                }
            }
            if p.z != 0.0 {
                return Err(err(f, &key("z"), "belongs to a 3-D case (a 6-number domain)"));
            }
        }
        for (n, v) in [("scale", p.scale), ("time_scale", p.time_scale)] {
            if !(v.is_finite() && v != 0.0) {
                return Err(err(f, &key(n), format!("must be a finite non-zero factor, got {} (0 writes a column of zeros)", cosim_proto::bounds::shown(v))));
            }
        }
        // A scaled value or time is no longer the kind's quantity in the kind's unit.
        for (name, label, scale, scale_key, what) in [("label", &p.label, p.scale, "scale", "the written value"), ("time_label", &p.time_label, p.time_scale, "time_scale", "the plot's time")] {
            match label {
                Some(l) => ck.label(&key(name), l)?,
                None if scale != 1.0 => return Err(err(f, &key(name), format!("is needed with {scale_key} = {scale}: say what {what} is, with its unit"))),
                None => {}
            }
        }
        use super::ProbeKind as K;
        if matches!(p.kind, K::DisplacementZ | K::FluidForceZ) && c.dim() == 2 {
            return Err(err(f, &key("kind"), format!("{} is a probe of a 3-D case (a 6-number domain)", p.kind.name())));
        }
        if p.interpolate && !matches!(p.kind, K::Pressure | K::DisplacementX | K::DisplacementY | K::DisplacementZ | K::StressYy | K::VonMises) {
            return Err(err(f, &key("interpolate"), format!("a {} probe does not interpolate (only pressure, displacement and stress probes read the field at their point)", p.kind.name())));
        }
        if let Some(first) = c.probes[..k].iter().position(|q| q.name == p.name) {
            return Err(err(f, &key("name"), format!("{:?} is already the name of probes[{first}] (names head the CSV columns and name the plots)", p.name)));
        }
        let has_solver = match p.kind.side() {
            super::Side::Fluid => c.fluid.is_some(),
            super::Side::Solid => c.solid.is_some(),
        };
        if !has_solver {
            let section = if p.kind.side() == super::Side::Fluid { "[fluid]" } else { "[solid]" };
            return Err(err(f, &key("kind"), format!("{} needs a {section} section", p.kind.name())));
        }
        if let Some(b) = p.band {
            if !(b.is_finite() && b >= 0.0) {
                return Err(err(f, &key("band"), format!("must be a finite tolerance >= 0, not {b}")));
            }
            if p.reference.len() < 2 {
                return Err(err(f, &key("band"), format!("needs two or more references to make a band; the probe has {}", p.reference.len())));
            }
        }
        for (r, rf) in p.reference.iter().enumerate() {
            if rf.column == 0 {
                return Err(err(f, &format!("probes[{k}].reference[{r}].column"), "must be at least 1 (column 0 is the time)"));
            }
            if let Err(e) = super::read_reference(lc.dir(), rf) {
                return Err(err(f, &format!("probes[{k}].reference[{r}]"), e));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::case::load;
    use crate::case::testing::{cases_dir, refused};

    /// A case on the paper's preset that names no choice gets the paper's
    /// for each, whether the key is missing or its table empty: the
    /// contract's old booleans all off, as they were without the keys.
    #[test]
    fn a_missing_choice_is_the_papers() {
        let plate = ["preset=\"paper\"", "fluid.wall={}", "coupling.interface_force={}", "solid.gradient=plain"];
        for (name, sets) in [("hydrostatic.toml", &[][..]), ("hydrostatic_elastic_plate.toml", &plate[..])] {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            let lc = crate::case::load(&cases_dir().join(name), &sets).unwrap();
            let f = crate::case::contract::fluid_config(&lc.case, None).unwrap();
            let flags = [f.wall_pressure_floor, f.no_wall_attraction, f.momentum_conserving_interface, f.ignore_solid_acceleration, f.normal_solid_acceleration, f.no_interface_suction];
            assert_eq!(flags, [false; 6], "{name} {sets:?}");
            if let Some(s) = crate::case::contract::solid_config(&lc.case, 0.0, true) {
                assert!(!s.tlsph_options().kernel_correction && !s.tlsph_options().second_order_gradient, "{name}");
            }
        }
    }

    /// A key that a choice replaced is refused, in the file or in --set,
    /// with the key and value that now make that choice.
    #[test]
    fn a_replaced_key_is_refused_with_its_new_spelling() {
        for (old, new) in crate::case::REPLACED {
            let e = refused("hydrostatic_elastic_plate.toml", &[&format!("{old}=true")]);
            assert_eq!(e.key, *old);
            let choice = new.split(" (").next().unwrap();
            assert!(e.reason.contains(choice), "{}", e.reason);
        }
    }

    /// Each check names its key (and, where it says why, the other key or entry).
    #[test]
    fn a_value_out_of_range_is_named_by_its_key() {
        for (name, sets, key) in [
            ("hydrostatic.toml", ["fluid.dp=-0.02"].as_slice(), "fluid.dp"),
            ("oscillating_plate.toml", &["solid.bodies.0.youngs_modulus=0"], "solid.bodies[0].youngs_modulus"),
            ("oscillating_plate.toml", &["domain=[0.0, 0.0, 0.1, 0.1]"], "solid.bodies[0].rect"),
            ("dam_break.toml", &["run.output_interval=1e-9"], "run.output_interval"),
            ("hydrostatic.toml", &["fluid.viscosity=1"], "fluid.viscosity"),
            ("sloshing_tank.toml", &["fluid.motion.axis=2"], "fluid.motion.axis"),
            ("hydrostatic.toml", &["fluid.kernel_correction=true", "fluid.pair_sweep=\"gather\""], "fluid.kernel_correction"),
            ("dam_break_elastic_obstacle.toml", &["probes.1.name=\"ux_top_right\""], "probes[1].name"),
            // A band needs two references and a tolerance >= 0.
            ("dam_break_elastic_obstacle.toml", &["probes.1.band=0.001"], "probes[1].band"),
            ("dam_break_elastic_obstacle.toml", &["probes.0.band=-1"], "probes[0].band"),
            // Bounds against a slip of the exponent, counts that cannot be 0.
            ("hydrostatic.toml", &["gravity=[0.0, -1e6]"], "gravity"),
            ("hydrostatic.toml", &["run.rpc_timeout=1e30"], "run.rpc_timeout"),
            ("hydrostatic.toml", &["fluid.tank.layers=0"], "fluid.tank.layers"),
            ("dam_break.toml", &["probes.0.reference.0.column=0"], "probes[0].reference[0].column"),
            // Names are file-name stems and CSV fields; labels have no comma.
            ("hydrostatic.toml", &["name=\"../x\""], "name"),
            ("hydrostatic.toml", &["name=\"/tmp/x\""], "name"),
            ("hydrostatic.toml", &["probes.0.name=\"p,bed\""], "probes[0].name"),
            ("dam_break.toml", &["probes.0.interpolate=true"], "probes[0].interpolate"),
            ("dam_break_elastic_obstacle.toml", &["solid.clamps=[{circle=[0.298, -0.5, 0]}]"], "solid.clamps[0]"),
            ("dam_break_elastic_obstacle.toml", &["fluid.walls=[{polygon=[[0.05, 0.1], [0.1, 0.1], [0.07, 0.2]]}]"], "fluid.walls[0]"),
            ("dam_break_elastic_obstacle.toml", &["fluid.walls=[{polygon=[[0.4, 0.1], [0.5, 0.1]]}]"], "fluid.walls[0]"),
            ("dam_break.toml", &["probes.0.label=\"Z, x / a\""], "probes[0].label"),
            ("hydrostatic.toml", &["probes.0.scale=2"], "probes[0].label"),
            ("hydrostatic.toml", &["probes.0.time_scale=2"], "probes[0].time_label"),
            // An option that would do nothing in the case.
            ("elastic_gate_full_eq8.toml", &["coupling.interface_force.kind=momentum_conserving"], "coupling.interface_force.solid_acceleration"),
            ("dam_break_elastic_obstacle.toml", &["solid.interface_corners=true"], "solid.interface_corners"),
            ("dam_break_elastic_obstacle.toml", &["coupling.interface_force.suction=false"], "coupling.interface_force.suction"),
            ("dam_break_elastic_plate.toml", &["fluid.moving_walls.0.motion.amplitude=0.1"], "fluid.moving_walls[0].motion.amplitude"),
            ("sloshing_tank.toml", &["fluid.motion.file=\"x.tsv\""], "fluid.motion.file"),
            // Extruded shapes: 3-D only, with z1 > z0, not over the fluid.
            ("hydrostatic.toml", &["fluid.walls=[{circle=[0.5, 0.5, 0.05], z=[0.0, 1.0]}]"], "fluid.walls[0].z"),
            ("hydrostatic_3d.toml", &["fluid.walls=[{circle=[0.2, 0.2, 0.05], z=[0.35, 0.32]}]"], "fluid.walls[0].z"),
            ("hydrostatic_3d.toml", &["fluid.walls=[{circle=[0.2, 0.2, 0.05], z=[0.0, 0.2]}]"], "fluid.walls[0]"),
            ("hydrostatic_3d.toml", &["fluid.walls=[{circle=[0.2, 0.2, 0.05]}]"], "fluid.walls[0]"),
            // Periodic axes: horizontal, a whole number of dp, a tank across the period.
            ("dam_break_slab.toml", &["periodic=[2]"], "periodic"),
            ("dam_break_slab.toml", &["periodic=[2]", "fluid.pair_sweep=\"gather\""], "fluid.tank"),
            ("dam_break.toml", &["periodic=[1]"], "periodic"),
            ("dam_break_slab.toml", &["domain=[-0.2, 0.0, -0.2, 4.2, 0.41, 4.0]"], "periodic"),
            ("dam_break_slab.toml", &["fluid.tank.breadth=0.3", "fluid.blocks=[[0.0, 0.0, 0.0, 1.0, 0.3, 2.0]]"], "fluid.tank.breadth"),
            ("oscillating_plate.toml", &["periodic=[0]", "domain=[-0.008, -0.4, 0.5, 0.4]"], "solid.bodies[0].rect"),
        ] {
            assert_eq!(refused(name, sets).key, key, "{name} {sets:?}");
        }
        assert!(refused("dam_break_elastic_obstacle.toml", &["probes.1.name=\"ux_top_right\""]).reason.contains("probes[0]"));
        // Overlapping geometry, probes off the domain.
        for (name, set, key) in [
            ("dam_break.toml", "fluid.blocks=[[0.0, 0.0, 0.1143, 0.1143], [0.05, 0.05, 0.1, 0.1]]", "fluid.blocks[1]"),
            ("hydrostatic_elastic_plate.toml", "fluid.walls=[[-0.01, 0.0, 0.0, 0.15], [0.19, 0.0, 0.21, 0.15]]", "fluid.walls[1]"),
            ("hydrostatic_elastic_plate.toml", "solid.bodies.0.rect=[-0.01, -0.015, 0.21, 0.005]", "solid.bodies[0].rect"),
            ("hydrostatic.toml", "probes.0.x=nan", "probes[0].x"),
            ("hydrostatic.toml", "probes.0.y=1e9", "probes[0].y"),
        ] {
            let e = refused(name, &[set]);
            assert_eq!(e.key, key, "{name} {set}: {e}");
        }
        // References: inside the case's tree, a regular file, numbers through the column.
        for (set, why) in [
            ("probes.0.reference.0.file=\"../../../etc/passwd\"", "outside the case's directory"),
            ("probes.0.reference.0.file=\"/etc/hostname\"", "outside the case's directory"),
            ("probes.0.reference.0.file=\"reference\"", "not a regular file"),
            ("probes.0.reference.0.file=\"reference/README.md\"", "not a finite number"),
            ("probes.0.reference.0.column=7", "no column 7"),
            ("probes.0.reference.0.file=\"reference/missing.tsv\"", "No such file"),
        ] {
            let e = refused("dam_break.toml", &[set]);
            assert_eq!(e.key, "probes[0].reference[0]", "{set}");
            assert!(e.reason.contains(why), "{set}: {}", e.reason);
        }
        assert_eq!(load(&cases_dir().join("dam_break_elastic_obstacle.toml"), &[]).unwrap().case.probes[0].band, Some(0.001));
    }
}
