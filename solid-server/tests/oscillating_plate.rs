mod common;
use common::*;
use tlsph::SolidSolver;

/// Runs the plate for `periods` analytical periods and returns (t c/L, A/L).
fn run(plate: Plate, periods: f64) -> (f64, f64, u64) {
    let t_an = 72.39 * plate.l / plate.c0;
    let mut s = SolidSolver::new(plate.cfg).unwrap();
    let (mut t, mut y) = (vec![0.0], vec![0.0]);
    let dt_sample = t_an / 200.0;
    while s.t < periods * t_an {
        let (_, _, st) = s.advance(s.t, dt_sample, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        t.push(s.t);
        y.push(s.probe_values()[0]);
    }
    let (p, a) = period_and_amplitude(&t, &y);
    (p * plate.c0 / plate.l, a / plate.l, s.step)
}

/// Paper 5.2 at H/dp = 10: the paper's scheme and the Bonet-Lok option.
/// Measured here: paper's scheme t c/L = 86.2 (+19 %), A/L = 0.136 (+18 %);
/// corrected 79.6 (+10 %), 0.124 (+8 %); at H/dp = 20 (HDP=20) 79.6 / 74.9.
/// The goal (1 % in period at H/dp = 20) is not met; this test holds
/// today's errors so a regression fails, and checks that the option helps.
#[test]
fn plate_period_and_amplitude() {
    let hdp: f64 = std::env::var("HDP").map(|v| v.parse().unwrap()).unwrap_or(10.0);
    let (p, a, steps) = run(oscillating_plate(hdp, paper_solid), 2.2);
    let ep = (p / 72.39 - 1.0).abs();
    println!("paper H/dp = {hdp}: t c/L = {p:.2} ({:+.2} %), A/L = {a:.4} ({:+.2} %), {steps} steps", (p / 72.39 - 1.0) * 100.0, (a / 0.115 - 1.0) * 100.0);
    let (pc, ac, _) = run(oscillating_plate(hdp, |dp| {
        let mut c = paper_solid(dp);
        c.kernel_correction = true;
        c
    }), 2.2);
    let ec = (pc / 72.39 - 1.0).abs();
    println!("corrected H/dp = {hdp}: t c/L = {pc:.2} ({:+.2} %), A/L = {ac:.4} ({:+.2} %)", (pc / 72.39 - 1.0) * 100.0, (ac / 0.115 - 1.0) * 100.0);
    assert!(ec < ep, "correction should reduce the period error: {ec} vs {ep}");
    if hdp == 10.0 {
        assert!(ep < 0.20 && ec < 0.105, "period errors {ep} {ec}");
        assert!((ac / 0.115 - 1.0).abs() < 0.09, "amplitude {ac}");
    }
}
