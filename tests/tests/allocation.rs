//! No allocation per step: once its buffers have grown, a solver's step
//! allocates nothing, so a call that takes many steps allocates exactly as
//! much as a call that takes one (the answer it returns: the loads or the
//! kinematics, the stats). Counted by a global allocator over the coupled
//! hydrostatic plate (fluid with walls and the solid's coupling particles,
//! the solid sub-cycling under the fluid's loads), run inside a solver pool
//! as the servers run it (`cosim_serve::solver_pool`, the step on one of its
//! workers; a call from outside a pool would hand each parallel
//! loop to the pool through its injection queue, which allocates a block
//! every 63 jobs). One test in this binary, so no other test's allocations
//! are counted.

mod common;

use cosim_proto::*;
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

#[test]
fn a_step_allocates_nothing_once_its_buffers_have_grown() {
    cosim_serve::solver_pool("test").install(step_allocations);
}

fn step_allocations() {
    let (mut f, mut s, kin) = warmed_plate(false);
    let dt = f.stable_dt();
    let (loads, _, _) = fluid_step_allocations(&mut f, &kin, "the paper's fluid");
    // The kernel-gradient correction's extra pass and matrices, likewise.
    let (mut fk, _, kin_k) = warmed_plate(true);
    fluid_step_allocations(&mut fk, &kin_k, "the corrected fluid");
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

/// The coupled plate of cases/hydrostatic_elastic_plate.toml (water 0.1 m
/// deep on a 15 mm plate, second-order gradient and mirror clamp, and a
/// probe in each solver), coupled for 50 steps so that the buffers grow to
/// what the scene needs.
fn warmed_plate(kernel_correction: bool) -> (FluidSolver, SolidSolver, SolidKinematics) {
    let (mut fc, sc) = common::scene("hydrostatic_elastic_plate.toml", &[&format!("fluid.kernel_correction={kernel_correction}")]);
    fc.probes.push(Probe { name: "p".into(), kind: ProbeKind::ProbePressure as i32, x: 0.1, y: 0.02, interpolate: false, ..Default::default() });
    let mut run = common::Coupling::over(common::solvers((fc, sc)), common::scheme("hydrostatic_elastic_plate.toml", &[]));
    for _ in 0..50 {
        run.step(run.step_size());
    }
    let kin = run.kinematics();
    (run.fluid.solver, run.solid.solver, kin)
}

/// One fluid step, then twenty in one call, with the same solid: the same
/// allocations (those of the call's answer), so none per step.
fn fluid_step_allocations(f: &mut FluidSolver, kin: &SolidKinematics, what: &str) -> (FluidLoads, f64, StepStats) {
    let dt = f.stable_dt();
    let (one, a_one) = allocations(|| f.advance(f.t, dt, Some(kin)).unwrap());
    let ((_, _, many), a_many) = allocations(|| f.advance(f.t, 20.0 * 0.99 * dt, Some(kin)).unwrap());
    println!("{what}: {} substep(s) {a_one} allocations, {} substeps {a_many}", one.2.substeps, many.substeps);
    assert_eq!((one.2.substeps, many.substeps), (1, 20), "{what}");
    assert!(one.2.blow_up.is_none() && many.blow_up.is_none(), "{what}");
    assert_eq!(a_many, a_one, "{what} allocates per step");
    one
}
