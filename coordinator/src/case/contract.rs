//! A case translated into the solvers' Configure messages.

use super::{Case, ProbeSpec, Side, R4};
use cosim_proto as pb;

fn rect(r: &R4) -> pb::Rect {
    pb::Rect { x0: r[0], y0: r[1], x1: r[2], y1: r[3], ..Default::default() }
}

/// A block or domain of 4 numbers (a rectangle) or 6 (a 3-D box, [x0, y0, z0, x1, y1, z1]).
fn block(b: &[f64]) -> pb::Rect {
    match b {
        [x0, y0, z0, x1, y1, z1] => pb::Rect { x0: *x0, y0: *y0, z0: *z0, x1: *x1, y1: *y1, z1: *z1 },
        _ => rect(&std::array::from_fn(|k| b.get(k).copied().unwrap_or(f64::NAN))),
    }
}

pub fn wall_motion(m: &super::Motion) -> pb::WallMotion {
    let axis = m.axis as u32;
    match m.kind {
        super::MotionKind::Cosine => pb::WallMotion { amplitude: m.amplitude.unwrap_or(0.0), period: m.period.unwrap_or(0.0), axis, ..Default::default() },
        super::MotionKind::TimeSeries => pb::WallMotion { axis, times: m.samples.iter().map(|s| s.0).collect(), displacements: m.samples.iter().map(|s| s.1).collect(), ..Default::default() },
    }
}

/// The probes one solver answers, in the case's order.
pub fn probes_of(case: &Case, side: Side) -> Vec<pb::Probe> {
    case.probes.iter().filter(|p| p.kind.side() == side).map(probe).collect()
}

fn probe(p: &ProbeSpec) -> pb::Probe {
    pb::Probe { name: p.name.clone(), kind: p.kind.pb() as i32, x: p.x, y: p.y, z: p.z, interpolate: p.interpolate }
}

/// The fluid's Configure. `described`: the fluid's own description of its
/// discretisation (Describe), which sizes a tank's walls; `None` for the
/// Describe request itself. The solid's coupling particles are added by the
/// run once the solid is configured.
pub fn fluid_config(case: &Case, described: Option<&pb::FluidDescription>) -> Option<pb::FluidConfig> {
    let f = case.fluid.as_ref()?;
    let mut walls: Vec<pb::Rect> = f.walls.iter().filter_map(|w| w.rect()).map(rect).collect();
    let wall_shapes: Vec<pb::Shape> = f.walls.iter().filter(|w| w.rect().is_none() && w.boxed().is_none()).map(|w| w.pb()).collect();
    walls.extend(f.walls.iter().filter_map(|w| w.boxed()).map(|b| block(b)));
    if let (Some(t), Some(d)) = (&f.tank, described) {
        let layers = t.layers.map_or(d.wall_layers, |l| l as u32);
        let periodic = case.is_periodic();
        if case.dim() == 3 {
            walls.extend(super::geometry::tank_walls_3d(t, f.dp, layers, [periodic[0], periodic[1]]));
        } else {
            walls.extend(super::geometry::tank_walls(t, f.dp, layers, periodic[0]));
        }
    }
    let g = case.gravity();
    let c = &case.coupling;
    Some(pb::FluidConfig {
        contract_version: pb::CONTRACT_VERSION,
        dp: f.dp,
        h_factor: f.h_factor,
        rho0: f.rho0,
        gravity_x: case.gravity()[0],
        gravity_y: case.gravity()[1],
        depth: f.depth,
        sound_speed_factor: f.sound_speed_factor,
        alpha: f.alpha,
        gamma: f.gamma,
        eos_reference: f.eos.pb() as i32,
        kernel: f.kernel.pb() as i32,
        density_diffusion: f.density_diffusion,
        wall_pressure_floor: f.wall.pressure_floor,
        remove_escaped: f.remove_escaped,
        no_wall_attraction: !f.wall.attraction,
        wall_no_penetration: f.wall.no_penetration,
        kernel_correction: f.kernel_correction,
        jitter: f.jitter,
        seed: f.seed,
        pair_sweep: f.pair_sweep.pb() as i32,
        cfl: f.cfl,
        fluid_blocks: f.blocks.iter().map(|b| block(b)).collect(),
        wall_blocks: walls,
        wall_shapes,
        wall_motion: f.motion.as_ref().map(wall_motion),
        moving_walls: f.moving_walls.iter().map(|w| pb::MovingWall { shape: Some(w.shape.pb()), motion: Some(wall_motion(&w.motion)) }).collect(),
        domain: Some(block(&case.domain)),
        probes: probes_of(case, Side::Fluid),
        solid: None,
        momentum_conserving_interface: c.interface_force.kind == super::InterfaceForceKind::MomentumConserving,
        still_water_level: f.still_water_level,
        ignore_solid_acceleration: c.interface_force.solid_acceleration == super::SolidAcceleration::None,
        normal_solid_acceleration: c.interface_force.solid_acceleration == super::SolidAcceleration::Normal,
        no_interface_suction: !c.interface_force.suction,
        penetration_warn_only: c.penetration_warn_only,
        dimension: case.dim() as u32,
        gravity_z: g[2],
        periodic_axes: case.periodic.iter().map(|&a| u32::from(a)).collect(),
    })
}

/// The solid's Configure; `coupling_reach`: the fluid kernel's support (0
/// without a fluid), how deep below its surface the solid's coupling set
/// goes; `tlsph`: the solver takes the TLSPH options (its Describe lists them).
pub fn solid_config(case: &Case, coupling_reach: f64, tlsph: bool) -> Option<pb::SolidConfig> {
    let s = case.solid.as_ref()?;
    let g = case.gravity();
    Some(pb::SolidConfig {
        contract_version: pb::CONTRACT_VERSION,
        dimension: case.dim() as u32,
        gravity_z: g[2],
        periodic_axes: case.periodic.iter().map(|&a| u32::from(a)).collect(),
        dp: s.dp,
        tlsph: tlsph.then(|| tlsph_options(s)),
        gravity_x: case.gravity()[0],
        gravity_y: case.gravity()[1],
        bodies: s
            .bodies
            .iter()
            .map(|b| pb::SolidBody {
                rect: b.region().rect().map(rect).or(b.region().boxed().map(|b| block(b))),
                shape: (b.region().rect().is_none() && b.region().boxed().is_none()).then(|| b.region().pb()),
                material: Some(pb::SolidMaterial { rho0: b.rho0, youngs_modulus: b.youngs_modulus, poisson_ratio: b.poisson_ratio }),
                plane_strain: b.plane_strain,
                thickness: b.thickness,
            })
            .collect(),
        clamps: s
            .clamps
            .iter()
            .map(|c| match (c.rect(), c.boxed()) {
                (Some(r), _) => pb::Clamp { region: Some(rect(r)), shape: None },
                (None, Some(b)) => pb::Clamp { region: Some(block(b)), shape: None },
                (None, None) => pb::Clamp { region: None, shape: Some(c.pb()) },
            })
            .collect(),
        loads: s.loads.iter().map(|l| pb::Load { region: Some(block(&l.rect)), fx: l.fx, fy: l.fy, fz: l.fz, ramp_time: l.ramp_time }).collect(),
        initial_velocity: s.initial_velocity.as_ref().map(|p| pb::PlateModeVelocity { x_clamp: p.x_clamp, length: p.length, kl: p.kl, v_tip: p.v_tip }),
        cfl: s.cfl,
        interface_corners: s.interface_corners,
        // The fluid without a_s (Eq. 8 as the shipped coupled cases run it).
        omit_acceleration: case.coupling.interface_force.solid_acceleration == super::SolidAcceleration::None && case.fluid.is_some(),
        stress_model: s.stress_model.pb() as i32,
        damping: s.damping,
        coupling_reach,
        probes: probes_of(case, Side::Solid),
        domain: Some(block(&case.domain)),
    })
}

/// The case's TLSPH numerics.
pub fn tlsph_options(s: &super::Solid) -> pb::TlsphOptions {
    pb::TlsphOptions {
        h_factor: s.h_factor,
        kernel: s.kernel.pb() as i32,
        alpha: s.alpha,
        kernel_correction: s.gradient == super::SolidGradient::BonetLok,
        hourglass: s.hourglass,
        second_order_gradient: s.gradient == super::SolidGradient::Quadratic,
        mirror_clamp: s.mirror_clamp,
    }
}
