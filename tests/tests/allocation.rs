//! No allocation per step: once its buffers have grown, a solver's step
//! allocates nothing, so a call that takes many steps allocates exactly as
//! much as a call that takes one (the answer it returns: the loads or the
//! kinematics, the stats). Counted by a global allocator over the coupled
//! hydrostatic plate (fluid with walls and the solid's coupling particles,
//! the solid sub-cycling under the fluid's loads), run inside a solver pool
//! as the servers run it (`cosim_serve::solver_pool`: the calling thread is
//! the pool's worker 0; a call from outside a pool would hand each parallel
//! loop to the pool through its injection queue, which allocates a block
//! every 63 jobs). One test in this binary, so no other test's allocations
//! are counted.

use cosim_proto::*;
use cosim_tests::paper_fluid;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};
use tlsph::SolidSolver;
use wcsph::FluidSolver;

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations<R>(f: impl FnOnce() -> R) -> (R, u64) {
    let a0 = ALLOCATIONS.load(Ordering::SeqCst);
    let r = f();
    (r, ALLOCATIONS.load(Ordering::SeqCst) - a0)
}

fn r(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
    Rect { x0, y0, x1, y1 }
}

/// cases/hydrostatic_elastic_plate.toml (dp = 0.0025): water 0.1 m deep on a
/// clamped elastic floor plate, with the shipped solid options.
fn plate(dp: f64) -> (FluidConfig, SolidConfig) {
    let support = 3.0 * 1.33 * dp;
    let layers = sph::wall_layers(support, dp) as f64 * dp;
    let fluid = FluidConfig {
        fluid_blocks: vec![r(0.0, 0.0, 0.2, 0.1)],
        wall_blocks: vec![r(-layers, 0.0, 0.0, 0.15), r(0.2, 0.0, 0.2 + layers, 0.15)],
        domain: Some(r(-0.05, -0.1, 0.25, 0.3)),
        ignore_solid_acceleration: true,
        probes: vec![Probe { name: "p".into(), kind: ProbeKind::ProbePressure as i32, x: 0.1, y: 0.02 }],
        ..paper_fluid(dp, 0.1)
    };
    let solid = SolidConfig {
        contract_version: CONTRACT_VERSION,
        dp,
        h_factor: 1.33,
        gravity_y: -9.8,
        alpha: 0.1,
        cfl: 0.8,
        second_order_gradient: true,
        mirror_clamp: true,
        damping: 30.0,
        bodies: vec![SolidBody {
            rect: Some(r(-layers, -0.01, 0.2 + layers, 0.0)),
            material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: 1.0e7, poisson_ratio: 0.0 }),
            plane_strain: true,
            thickness: 1.0,
        }],
        clamps: vec![Clamp { region: Some(r(-1.0, -1.0, 0.0, 0.01)) }, Clamp { region: Some(r(0.2, -1.0, 1.0, 0.01)) }],
        coupling_reach: support,
        probes: vec![Probe { name: "w".into(), kind: ProbeKind::ProbeDisplacementY as i32, x: 0.1, y: -0.005 }],
        domain: Some(r(-0.05, -0.1, 0.25, 0.3)),
        ..Default::default()
    };
    (fluid, solid)
}

#[test]
fn a_step_allocates_nothing_once_its_buffers_have_grown() {
    cosim_serve::solver_pool("test").install(step_allocations);
}

fn step_allocations() {
    let (mut fc, sc) = plate(0.0025);
    let mut s = SolidSolver::new(sc).unwrap();
    let mut kin = s.kinematics();
    fc.solid = Some(kin.clone());
    let mut f = FluidSolver::new(fc).unwrap();
    // Warm up: the buffers grow to what the scene needs.
    for _ in 0..50 {
        let dt = f.stable_dt();
        let (loads, _, _) = f.advance(f.t, dt, Some(&kin)).unwrap();
        let (k, _, _) = s.advance(s.t, dt, Some(&loads)).unwrap();
        kin = k;
    }
    // One fluid step, then twenty in one call, with the same solid.
    for n in [1.0, 20.0, 1.0, 20.0, 40.0, 1.0, 80.0, 20.0] { let dt = f.stable_dt(); let ((_, _, st), a) = allocations(|| f.advance(f.t, n * 0.99 * dt, Some(&kin)).unwrap()); eprintln!("DBG {} substeps {a}", st.substeps); }
    let dt = f.stable_dt();
    let ((loads, _, one), a_one) = allocations(|| f.advance(f.t, dt, Some(&kin)).unwrap());
    let ((_, _, many), a_many) = allocations(|| f.advance(f.t, 20.0 * 0.99 * dt, Some(&kin)).unwrap());
    println!("fluid: {} substep(s) {a_one} allocations, {} substeps {a_many}", one.substeps, many.substeps);
    assert_eq!((one.substeps, many.substeps), (1, 20));
    assert!(one.blow_up.is_none() && many.blow_up.is_none());
    assert_eq!(a_many, a_one, "the fluid allocates per step");
    // The solid: one exchange interval of the fluid's against twenty, each
    // sub-cycled at the solid's own stable step.
    let ((_, _, one), a_one) = allocations(|| s.advance(s.t, dt, Some(&loads)).unwrap());
    let ((_, _, many), a_many) = allocations(|| s.advance(s.t, 20.0 * dt, Some(&loads)).unwrap());
    println!("solid: {} substep(s) {a_one} allocations, {} substeps {a_many}", one.substeps, many.substeps);
    assert!(many.substeps >= 10 * one.substeps && one.substeps >= 1, "{} / {}", one.substeps, many.substeps);
    assert!(one.blow_up.is_none() && many.blow_up.is_none());
    assert_eq!(a_many, a_one, "the solid allocates per substep");
    // And the probes read at the end of a step allocate only their answer.
    let (_, a_probe) = allocations(|| (f.probe_values(), s.probe_values()));
    assert!(a_probe <= 2, "probe values: {a_probe} allocations");
}
