//! The fuzzing harness of the wire messages, on the solver libraries (what
//! their servers run for each call): the coarse plate's Configure messages
//! with one field at a time set to a hostile value, then Advance with hostile
//! steps and partner data. Every call must answer Ok or an error, never
//! panic; an Advance that is refused leaves the solver usable.

use crate::common;

use common::scene;
use cosim_proto::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use tlsph::SolidSolver;
use wcsph::FluidSolver;

const BAD: [f64; 8] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -1.0, 1e300, -1e300, 1e-300];

fn plate() -> (FluidConfig, SolidConfig) {
    scene("hydrostatic_elastic_plate.toml", &cosim_tests::COARSE_PLATE)
}

fn fluid_fields() -> Vec<(&'static str, fn(&mut FluidConfig, f64))> {
    vec![
        ("dp", |c, v| c.dp = v),
        ("h_factor", |c, v| c.h_factor = v),
        ("rho0", |c, v| c.rho0 = v),
        ("gravity_y", |c, v| c.gravity_y = v),
        ("depth", |c, v| c.depth = v),
        ("sound_speed_factor", |c, v| c.sound_speed_factor = v),
        ("alpha", |c, v| c.alpha = v),
        ("gamma", |c, v| c.gamma = v),
        ("density_diffusion", |c, v| c.density_diffusion = v),
        ("cfl", |c, v| c.cfl = v),
        ("still_water_level", |c, v| c.still_water_level = v),
        ("fluid_blocks[0].x1", |c, v| c.fluid_blocks[0].x1 = v),
        ("wall_blocks[0].y0", |c, v| c.wall_blocks[0].y0 = v),
        ("domain.x1", |c, v| c.domain.as_mut().unwrap().x1 = v),
        ("probes[0].x", |c, v| c.probes.push(Probe { name: "p".into(), kind: ProbeKind::ProbePressure as i32, x: v, y: 0.05, interpolate: false, ..Default::default() })),
        ("solid.x[0]", |c, v| c.solid.as_mut().unwrap().x[0] = v),
        ("solid.volume[0]", |c, v| c.solid.as_mut().unwrap().volume[0] = v),
    ]
}

fn solid_fields() -> Vec<(&'static str, fn(&mut SolidConfig, f64))> {
    vec![
        ("dp", |c, v| c.dp = v),
        ("h_factor", |c, v| c.tlsph_mut().h_factor = v),
        ("gravity_y", |c, v| c.gravity_y = v),
        ("bodies[0].rect.x1", |c, v| c.bodies[0].rect.as_mut().unwrap().x1 = v),
        ("bodies[0].rho0", |c, v| c.bodies[0].material.as_mut().unwrap().rho0 = v),
        ("bodies[0].youngs_modulus", |c, v| c.bodies[0].material.as_mut().unwrap().youngs_modulus = v),
        ("bodies[0].poisson_ratio", |c, v| c.bodies[0].material.as_mut().unwrap().poisson_ratio = v),
        ("bodies[0].thickness", |c, v| c.bodies[0].thickness = v),
        ("clamps[0].x0", |c, v| c.clamps[0].region.as_mut().unwrap().x0 = v),
        ("alpha", |c, v| c.tlsph_mut().alpha = v),
        ("cfl", |c, v| c.cfl = v),
        ("hourglass", |c, v| c.tlsph_mut().hourglass = v),
        ("damping", |c, v| c.damping = v),
        ("coupling_reach", |c, v| c.coupling_reach = v),
        ("domain.y0", |c, v| c.domain.as_mut().unwrap().y0 = v),
        ("probes[0].y", |c, v| c.probes.push(Probe { name: "p".into(), kind: ProbeKind::ProbeDisplacementY as i32, x: 0.1, y: v, interpolate: false, ..Default::default() })),
    ]
}

/// The hostile values (of `BAD`) each field may take, in the order tried.
const LEGITIMATE: &[(&str, &[f64])] = &[
    ("fluid gravity_y", &[0.0, -1.0, 1e-300]),
    ("fluid alpha", &[0.0, 1e-300]),
    ("fluid density_diffusion", &[0.0, 1e-300]),
    ("fluid still_water_level", &[0.0, -1.0, 1e-300]),
    // (-1: a wall reaching out of the domain is refused, as the case's check refuses it.)
    ("fluid wall_blocks[0].y0", &[0.0, 1e-300]),
    ("fluid probes[0].x", &[0.0, 1e-300]),
    ("fluid solid.x[0]", &[0.0, 1e-300]),
    ("solid gravity_y", &[0.0, -1.0, 1e-300]),
    ("solid bodies[0].poisson_ratio", &[0.0, 1e-300]),
    ("solid bodies[0].thickness", &[0.0, 1e-300]),
    ("solid clamps[0].x0", &[-1.0]),
    ("solid alpha", &[0.0, 1e-300]),
    ("solid hourglass", &[0.0, 1e-300]),
    ("solid damping", &[0.0, 1e-300]),
    ("solid coupling_reach", &[0.0, 1e-300]),
    ("solid domain.y0", &[-1.0]),
    ("solid probes[0].y", &[0.0, 1e-300]),
];

/// Configure `build` with `base` and each field set to each of `BAD` in
/// turn; fails the test on a panic. Returns the "side field = value" taken.
fn configure_with_each<C: Clone, E: std::fmt::Display>(base: &C, side: &str, fields: Vec<(&'static str, fn(&mut C, f64))>, build: impl Fn(C) -> Result<(), E>) -> Vec<String> {
    let mut accepted = Vec::new();
    for (name, set) in fields {
        for v in BAD {
            let mut c = base.clone();
            set(&mut c, v);
            if survives(&format!("{side} Configure with {name} = {v}"), || build(c)) {
                accepted.push(format!("{side} {name} = {v:e}"));
            }
        }
    }
    accepted
}

/// Runs `f` and fails the test if it panics; returns whether it answered Ok.
fn survives<T, E: std::fmt::Display>(what: &str, f: impl FnOnce() -> Result<T, E>) -> bool {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.is_ok(),
        Err(_) => panic!("{what} panicked"),
    }
}

#[test]
fn hostile_configure_and_advance_calls_never_panic() {
    let (mut fc0, sc0) = plate();
    fc0.solid = Some(SolidSolver::new(sc0.clone()).unwrap().kinematics());
    let mut accepted = configure_with_each(&fc0, "fluid", fluid_fields(), |c| FluidSolver::new(c).map(|_| ()));
    accepted.extend(configure_with_each(&sc0, "solid", solid_fields(), |c| SolidSolver::new(c).map(|_| ())));
    let mut calls = BAD.len() * (fluid_fields().len() + solid_fields().len());
    let mut refused = calls - accepted.len();
    // The hostile values a solver takes are legitimate ones (no gravity, no
    // viscosity, a wall or clamp further out, a probe at 0 inside the
    // domain); every other is refused.
    let legitimate: Vec<String> = LEGITIMATE.iter().flat_map(|(field, values)| values.iter().map(move |v| format!("{field} = {v:e}"))).collect();
    assert_eq!(accepted, legitimate, "Configure values taken (left) against those that are legitimate (right)");
    // Advance: hostile t and dt, then partner data of the wrong length or not finite.
    let (mut f, mut s, kin) = common::solvers(plate());
    let loads = FluidLoads { pressure: vec![0.0; kin.len()], force_x: vec![0.0; kin.len()], force_y: vec![0.0; kin.len()], ..Default::default() };
    for (t, dt) in [(0.0, f64::NAN), (0.0, 0.0), (0.0, -1e-4), (f64::NAN, 1e-4), (1.0, 1e-4), (0.0, f64::INFINITY)] {
        calls += 2;
        refused += usize::from(!survives(&format!("fluid Advance t = {t}, dt = {dt}"), || f.advance(t, dt, Some(&kin))));
        refused += usize::from(!survives(&format!("solid Advance t = {t}, dt = {dt}"), || s.advance(t, dt, Some(&loads))));
    }
    let mut bad_kin = Vec::new();
    for v in BAD.iter().take(3) {
        let mut k = kin.clone();
        k.vx[0] = *v;
        bad_kin.push(k);
    }
    let mut short = kin.clone();
    short.y.pop();
    bad_kin.push(short);
    let mut wrong = kin.clone();
    wrong.interface_index[0] = u32::MAX;
    bad_kin.push(wrong);
    for k in &bad_kin {
        calls += 1;
        refused += usize::from(!survives("fluid Advance with hostile kinematics", || f.advance(0.0, 1e-5, Some(k))));
    }
    let mut bad_loads = Vec::new();
    for v in BAD.iter().take(3) {
        let mut l = loads.clone();
        l.force_y[0] = *v;
        bad_loads.push(l);
    }
    bad_loads.push(FluidLoads { pressure: vec![0.0; 3], ..loads.clone() });
    for l in &bad_loads {
        calls += 1;
        refused += usize::from(!survives("solid Advance with hostile loads", || s.advance(0.0, 1e-5, Some(l))));
    }
    // After every refusal both still step.
    assert!(f.advance(0.0, 1e-5, Some(&kin)).is_ok(), "the fluid steps after the refused calls");
    assert!(s.advance(0.0, 1e-5, Some(&loads)).is_ok(), "the solid steps after the refused calls");
    println!("{calls} hostile calls: {refused} refused, {} answered, none panicked", calls - refused);
}
