//! SaveState / RestoreState: a solid restored into a fresh solver goes on
//! exactly as the one that saved it, bit for bit, under fluid loads and a
//! ramped tip load, with the paper's scheme and with the mirror clamp and
//! the second-order gradient; and a state is refused under another
//! configuration.
use crate::common;
use common::*;
use cosim_proto::{FluidLoads, Load, SolidConfig};
use tlsph::Checkpointed as _;
use tlsph::Solver as _;
use tlsph::{SolidError, SolidSolver};

fn plate(options: bool) -> SolidConfig {
    let mut c = oscillating_plate(4.0, paper_solid).cfg;
    let dp = c.dp;
    c.loads.push(Load { region: Some(prect(0.2 - 0.6 * dp, -0.6 * dp, 0.2, 0.6 * dp)), fx: 0.0, fy: -50.0, ramp_time: 0.05, ..Default::default() });
    c.tlsph_mut().mirror_clamp = options;
    c.tlsph_mut().second_order_gradient = options;
    c
}

/// `n` steps of dt 1e-4, each under loads that change with the step.
fn steps(s: &mut SolidSolver, n: usize) {
    for _ in 0..n {
        let m = s.coupling.len();
        let w = (s.t * 1e4).round();
        let loads = FluidLoads { pressure: vec![w; m], force_x: (0..m).map(|k| 1e-3 * w * k as f64).collect(), force_y: vec![-0.01 * w; m], ..Default::default() };
        let (_, _, st) = s.advance(s.t, 1e-4, Some(&loads)).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
    }
}

fn bits(s: &SolidSolver) -> Vec<u64> {
    let snap = s.snapshot(true);
    let st = s.stats();
    let k = s.kinematics();
    [snap.x, snap.y, snap.vx, snap.vy, snap.sigma_yy, k.normal_x, k.volume, vec![s.t, s.stable_dt(), st.kinetic_energy, st.strain_energy]].concat().iter().map(|v| v.to_bits()).collect()
}

#[test]
fn a_restored_solid_goes_on_bit_for_bit() {
    for options in [false, true] {
        let cfg = plate(options);
        let mut a = SolidSolver::new(cfg.clone()).unwrap();
        steps(&mut a, 20);
        let saved = a.save_state();
        let mut b = SolidSolver::new(cfg).unwrap();
        b.restore_state(&saved).unwrap();
        steps(&mut a, 40);
        steps(&mut b, 40);
        assert_eq!(bits(&a), bits(&b), "options {options}: restored run differs");
    }
}

#[test]
fn a_state_is_refused_under_another_configuration() {
    let cfg = plate(false);
    let mut a = SolidSolver::new(cfg.clone()).unwrap();
    steps(&mut a, 2);
    let mut other = cfg;
    other.damping = 1.0;
    let e = SolidSolver::new(other).unwrap().restore_state(&a.save_state()).unwrap_err();
    assert!(matches!(&e, SolidError::State(m) if m.contains("another configuration")), "{e}");
}

/// Retakes (contract 2.1): kept at step 20, taken 30 steps of another
/// length under other loads, rewound and taken again: bit for bit the run
/// that was never rewound, with the paper's scheme and with the options.
#[test]
fn a_rewound_solid_retakes_bit_for_bit() {
    use cosim_proto::{Retake, Take};
    for options in [false, true] {
        let cfg = plate(options);
        let mut a = SolidSolver::new(cfg.clone()).unwrap();
        steps(&mut a, 60);
        let mut b = SolidSolver::new(cfg).unwrap();
        steps(&mut b, 20);
        b.take(Take::Tentative as i32).unwrap();
        let m = b.coupling.len();
        let other = FluidLoads { pressure: vec![5.0; m], force_x: vec![0.3; m], force_y: vec![-0.2; m], ..Default::default() };
        for _ in 0..30 {
            b.advance(b.t, 1.5e-4, Some(&other)).unwrap();
        }
        assert_ne!(bits(&a), bits(&b));
        b.take(Take::Retake as i32).unwrap();
        steps(&mut b, 40);
        assert_eq!(bits(&a), bits(&b), "options {options}: retaken run differs");
    }
}
