//! SaveState / RestoreState: a fluid restored into a fresh solver goes on
//! exactly as the one that saved it, bit for bit, across a re-sort into
//! cell order, with moving walls, with either pair sweep and with the
//! kernel-gradient correction; and a state is refused under another
//! configuration or format.
use wcsph::Checkpointed as _;
use wcsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::{FluidConfig, PairSweep, WallMotion};
use wcsph::{FluidError, FluidSolver};

/// A dam break in a tank at coarse spacing; `moving`: the walls oscillate.
fn scene(sweep: PairSweep, correction: bool, moving: bool) -> FluidConfig {
    let mut cfg = with_tank(paper_fluid(0.04, 0.4), 0.8, 0.6);
    cfg.fluid_blocks.push(prect(0.0, 0.0, 0.3, 0.4));
    cfg.pair_sweep = sweep as i32;
    cfg.kernel_correction = correction;
    cfg.density_diffusion = 0.1;
    if moving {
        cfg.wall_motion = Some(WallMotion { amplitude: 0.02, period: 0.3, axis: 0, ..Default::default() });
    }
    cfg
}

fn steps(s: &mut FluidSolver, n: usize) {
    for _ in 0..n {
        let dt = s.stable_dt();
        let (_, _, st) = s.advance(s.t, dt, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
    }
}

fn bits(s: &mut FluidSolver) -> Vec<u64> {
    let snap = s.snapshot(true);
    let st = s.stats();
    [snap.x, snap.y, snap.vx, snap.vy, snap.pressure, snap.density, vec![s.t, s.stable_dt(), st.kinetic_energy, st.momentum_x]].concat().iter().map(|v| v.to_bits()).collect()
}

#[test]
fn a_restored_fluid_goes_on_bit_for_bit() {
    for (sweep, correction, moving) in [(PairSweep::Symmetric, false, true), (PairSweep::Gather, false, false), (PairSweep::Symmetric, true, false)] {
        let cfg = scene(sweep, correction, moving);
        let mut a = FluidSolver::new(cfg.clone()).unwrap();
        // Saved at step 13: the re-sort of step 20 comes after the restore.
        steps(&mut a, 13);
        let saved = a.save_state();
        let mut b = FluidSolver::new(cfg).unwrap();
        b.restore_state(&saved).unwrap();
        assert_eq!(b.step, a.step);
        steps(&mut a, 30);
        steps(&mut b, 30);
        assert_eq!(bits(&mut a), bits(&mut b), "{sweep:?}, correction {correction}, moving walls {moving}: restored run differs");
        assert!(a.step > 40);
    }
}

#[test]
fn a_state_is_refused_under_another_configuration_or_format() {
    let cfg = scene(PairSweep::Symmetric, false, false);
    let mut a = FluidSolver::new(cfg.clone()).unwrap();
    steps(&mut a, 3);
    let saved = a.save_state();
    let mut other = cfg.clone();
    other.alpha = 0.2;
    let mut b = FluidSolver::new(other).unwrap();
    let e = b.restore_state(&saved).unwrap_err();
    assert!(matches!(&e, FluidError::State(m) if m.contains("another configuration")), "{e}");
    let mut wrong = saved.clone();
    wrong.format = "someone.else".into();
    let mut c = FluidSolver::new(cfg.clone()).unwrap();
    let e = c.restore_state(&wrong).unwrap_err();
    assert!(matches!(&e, FluidError::State(m) if m.contains("someone.else")), "{e}");
    let mut cut = saved.clone();
    cut.data.truncate(cut.data.len() / 2);
    let e = c.restore_state(&cut).unwrap_err();
    assert!(matches!(&e, FluidError::State(_)), "{e}");
    // The refused restores left the solver as Configure made it.
    steps(&mut c, 3);
    assert_eq!(bits(&mut c), bits(&mut a));
}

/// Retakes (contract 2.1): kept at step 13, taken 35 steps on (through the
/// re-sort of step 20), rewound and taken 30: bit for bit the run that was
/// never rewound, with either sweep, the correction and moving walls.
#[test]
fn a_rewound_fluid_retakes_bit_for_bit() {
    use cosim_proto::{Retake, Take};
    for (sweep, correction, moving) in [(PairSweep::Symmetric, false, true), (PairSweep::Gather, false, false), (PairSweep::Symmetric, true, false)] {
        let cfg = scene(sweep, correction, moving);
        let mut a = FluidSolver::new(cfg.clone()).unwrap();
        steps(&mut a, 43);
        let mut b = FluidSolver::new(cfg).unwrap();
        let e = b.take(Take::Retake as i32).unwrap_err();
        assert!(matches!(&e, FluidError::State(m) if m.contains("TAKE_TENTATIVE")), "{e}");
        steps(&mut b, 13);
        b.take(Take::Tentative as i32).unwrap();
        steps(&mut b, 35);
        b.take(Take::Retake as i32).unwrap();
        assert_eq!(b.step, 13);
        steps(&mut b, 30);
        assert_eq!(bits(&mut a), bits(&mut b), "{sweep:?}, correction {correction}, moving walls {moving}: retaken run differs");
    }
}

/// The lattice jitter: every fluid particle within jitter * dp of its
/// lattice point on each axis, the same seed the same lattice, another seed
/// another, and a jitter out of range refused by name.
#[test]
fn a_jittered_lattice_is_bounded_and_seeded() {
    let cfg = scene(PairSweep::Symmetric, false, false);
    let lattice = FluidSolver::new(cfg.clone()).unwrap().snapshot(true);
    let jittered = |seed: u64| {
        let mut c = cfg.clone();
        (c.jitter, c.seed) = (0.05, seed);
        FluidSolver::new(c).unwrap().snapshot(true)
    };
    let (a, b, c) = (jittered(7), jittered(7), jittered(8));
    let n = lattice.fluid_count as usize;
    let moved = |s: &cosim_proto::FluidSnapshot| (0..n).map(|i| (s.x[i] - lattice.x[i]).abs().max((s.y[i] - lattice.y[i]).abs())).fold(0.0, f64::max);
    assert!(moved(&a) <= 0.05 * cfg.dp && moved(&a) > 0.03 * cfg.dp, "moved {}", moved(&a));
    assert_eq!(a.x, b.x);
    assert_ne!(a.x, c.x);
    let mut bad = cfg.clone();
    bad.jitter = 0.3;
    assert!(matches!(FluidSolver::new(bad), Err(FluidError::Config(m)) if m.contains("jitter")));
}
