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

#[test]
fn plate_period_and_amplitude_paper_scheme() {
    let hdp: f64 = std::env::var("HDP").map(|v| v.parse().unwrap()).unwrap_or(10.0);
    let (p, a, steps) = run(oscillating_plate(hdp, paper_solid), 2.2);
    println!("H/dp = {hdp}: t c/L = {p:.2} ({:+.2} %), A/L = {a:.4} ({:+.2} %), {steps} steps", (p / 72.39 - 1.0) * 100.0, (a / 0.115 - 1.0) * 100.0);
}

#[test]
fn plate_variants() {
    let hdp: f64 = std::env::var("HDP").map(|v| v.parse().unwrap()).unwrap_or(10.0);
    for (name, corr, hg, svk) in [("corrected", true, 0.0, false), ("corrected+svk", true, 0.0, true), ("corrected+hg", true, 0.1, false)] {
        let (p, a, _) = run(oscillating_plate(hdp, |dp| {
            let mut c = paper_solid(dp);
            c.kernel_correction = corr;
            c.hourglass = hg;
            if svk { c.stress_model = 1; }
            c
        }), 2.2);
        println!("{name} H/dp = {hdp}: t c/L = {p:.2} ({:+.2} %), A/L = {a:.4} ({:+.2} %)", (p / 72.39 - 1.0) * 100.0, (a / 0.115 - 1.0) * 100.0);
    }
}
