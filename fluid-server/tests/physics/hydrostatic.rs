use wcsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::{Kernel, ProbeKind};
use wcsph::FluidSolver;

/// A 0.6 m column at rest in a 1 m tank, 2 s: pressure near the bed within 1 %
/// of rho g (H - y) after settling (measured +0.54 % at dp = 0.02), spurious
/// speeds below 1 % of sqrt(gH), no particle lost.
#[test]
fn hydrostatic_column_settles_to_rho_g_h() {
    let err = settle_column(0.25, Kernel::Gaussian, false);
    assert!(err < 0.01, "bed pressure error {err}");
}

/// The same with option `cfl = 0.8` (a step 3.2 times the paper's): the
/// column settles to the same pressure (the test's bounds unchanged).
#[test]
fn hydrostatic_column_settles_at_cfl_0_8() {
    let err = settle_column(0.8, Kernel::Gaussian, false);
    assert!(err < 0.01, "bed pressure error {err}");
}

/// Wendland C2 at h = 1.33 dp: its lattice moment sum_j V_j (r_j - r_i) (x)
/// grad_i W_ij is 0.979 I, so the column's pressure gradient settles about
/// 2 % too steep, the pressure at 0.1 m 2.88 % high (measured here); the
/// kernel-gradient correction (option) brings it to 0.38 %, within the
/// Gaussian's 1 %.
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn kernel_correction_settles_a_wendland_column_to_rho_g_h() {
    let plain = settle_column(0.25, Kernel::WendlandC2, false);
    assert!(plain > 0.02, "uncorrected Wendland error {plain}: the case should need the correction");
    let corrected = settle_column(0.25, Kernel::WendlandC2, true);
    assert!(corrected < 0.01, "corrected Wendland error {corrected}");
}

/// The relative error of the settled pressure at 0.1 m above the bed (also
/// checks the spurious speeds and that no particle is lost).
fn settle_column(cfl: f64, kernel: Kernel, correction: bool) -> f64 {
    let dp = 0.02;
    let depth = 0.6;
    let mut cfg = with_tank(paper_fluid(dp, depth), 1.0, 0.8);
    cfg.cfl = cfl;
    cfg.kernel = kernel as i32;
    cfg.kernel_correction = correction;
    cfg.fluid_blocks.push(prect(0.0, 0.0, 1.0, depth));
    let y_probe = 0.1;
    cfg.probes.push(probe("p", ProbeKind::ProbePressure, 0.5, y_probe));
    let mut s = FluidSolver::new(cfg).unwrap();
    let n = s.parts.n_fluid;
    let (mut pmean, mut samples, mut vmax_late) = (0.0, 0, 0.0f64);
    for k in 0..40 {
        let (_, _, st) = s.advance(s.t, 0.05, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        if k >= 20 {
            pmean += s.probe_values()[0];
            samples += 1;
            vmax_late = vmax_late.max(st.v_max);
        }
    }
    pmean /= samples as f64;
    let expect = 1000.0 * 9.8 * (depth - y_probe);
    let err = (pmean - expect).abs() / expect;
    println!("cfl {cfl}, {kernel:?}, correction {correction}: p at y = {y_probe}: {pmean:.1} Pa vs {expect:.1} Pa ({:.3} %), v_max after 1 s {vmax_late:.2e} m/s", err * 100.0);
    assert!(vmax_late < 0.01 * (9.8f64 * depth).sqrt(), "spurious speed {vmax_late}");
    assert_eq!(s.parts.n_fluid, n);
    err
}
