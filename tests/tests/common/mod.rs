//! The coupled hydrostatic plate, shared by the tests that drive the two
//! libraries directly (`coupled.rs`, `allocation.rs`).
#![allow(dead_code)]

use cosim_proto::*;
use cosim_tests::paper_fluid;
use tlsph::SolidSolver;
use wcsph::FluidSolver;

/// The two solvers of a scene, the fluid configured with the solid's
/// coupling particles at t = 0, and those kinematics.
pub fn solvers(mut fc: FluidConfig, sc: SolidConfig) -> (FluidSolver, SolidSolver, SolidKinematics) {
    let s = SolidSolver::new(sc).unwrap();
    let kin = s.kinematics();
    fc.solid = Some(kin.clone());
    (FluidSolver::new(fc).unwrap(), s, kin)
}

fn r(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
    Rect { x0, y0, x1, y1 }
}

/// Water 0.1 m deep on an elastic floor plate, as cases/hydrostatic_elastic_plate.toml
/// at spacing dp: returns (fluid, solid) configs.
pub fn plate_scene(dp: f64, thickness: f64, e: f64, momentum_conserving: bool) -> (FluidConfig, SolidConfig) {
    plate_scene_with(dp, thickness, e, momentum_conserving, false, false)
}

pub fn plate_scene_with(dp: f64, thickness: f64, e: f64, momentum_conserving: bool, second_order: bool, mirror_clamp: bool) -> (FluidConfig, SolidConfig) {
    let support = 3.0 * 1.33 * dp;
    let layers = sph::wall_layers(support, dp) as f64 * dp;
    let fluid = FluidConfig {
        fluid_blocks: vec![r(0.0, 0.0, 0.2, 0.1)],
        wall_blocks: vec![r(-layers, 0.0, 0.0, 0.15), r(0.2, 0.0, 0.2 + layers, 0.15)],
        domain: Some(r(-0.05, -0.1, 0.25, 0.3)),
        momentum_conserving_interface: momentum_conserving,
        ignore_solid_acceleration: true,
        ..paper_fluid(dp, 0.1)
    };
    let solid = SolidConfig {
        contract_version: CONTRACT_VERSION,
        dp,
        h_factor: 1.33,
        gravity_y: -9.8,
        alpha: 0.1,
        cfl: 0.8,
        kernel_correction: !second_order,
        second_order_gradient: second_order,
        mirror_clamp,
        damping: 30.0,
        bodies: vec![SolidBody {
            rect: Some(r(-layers, -thickness, 0.2 + layers, 0.0)),
            material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: e, poisson_ratio: 0.0 }),
            plane_strain: true,
            thickness: 1.0,
        }],
        clamps: vec![Clamp { region: Some(r(-1.0, -1.0, 0.0, 1.0)) }, Clamp { region: Some(r(0.2, -1.0, 1.0, 1.0)) }],
        coupling_reach: support,
        probes: vec![Probe { name: "w".into(), kind: ProbeKind::ProbeDisplacementY as i32, x: 0.1, y: -thickness / 2.0 }],
        domain: Some(r(-0.05, -0.1, 0.25, 0.3)),
        ..Default::default()
    };
    (fluid, solid)
}
