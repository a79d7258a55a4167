use tlsph::Solver as _;
use crate::common;
use common::*;
use tlsph::SolidSolver;

/// Nearly incompressible rubber at the default step (Eq. 24 bounded by the
/// stiffness eigenvalue, whose dilatational wave at nu = 0.49 is 4 c_s and
/// at 0.499 13 c_s): in every gradient mode the plate (H/dp = 10) swings to
/// its first peak without blowing up, and with the shipped cases' scheme
/// (quadratic gradient, mirror clamp) its period, from its release through
/// zero (it starts there, moving up) to its next upward crossing, is
/// Euler-Bernoulli's for the plane-strain modulus E / (1 - nu^2) within 2 %.
#[test]
fn nearly_incompressible_plate_swings_at_its_beam_frequency() {
    let modes: [(&str, fn(&mut cosim_proto::SolidConfig)); 3] = [
        ("plain", |_| {}),
        ("bonet_lok", |c| c.tlsph_mut().kernel_correction = true),
        ("quadratic", |c| {
            c.tlsph_mut().second_order_gradient = true;
            c.tlsph_mut().mirror_clamp = true;
        }),
    ];
    for nu in [0.49, 0.499] {
        let t_eb = 72.39 * ((1.0 - nu * nu) / (1.0 - 0.3975f64 * 0.3975)).sqrt();
        for (name, set) in modes {
            let plate = oscillating_plate_nu(10.0, nu, |dp| {
                let mut c = paper_solid(dp);
                set(&mut c);
                c
            });
            let scale = plate.c0 / plate.l;
            let period = nu == 0.49 && name == "quadratic";
            let until = if period { 1.1 } else { 0.3 } * t_eb / scale;
            let mut s = SolidSolver::new(plate.cfg).unwrap();
            let (mut peak, mut last, mut down, mut up) = (0.0f64, 0.0, None, None);
            while s.t < until && up.is_none() {
                let t0 = s.t;
                let (_, _, st) = s.advance(t0, t_eb / scale / 200.0, None).unwrap();
                assert!(st.blow_up.is_none(), "nu {nu}, {name}: {:?}", st.blow_up);
                let y = s.probe_values()[0];
                peak = peak.max(y.abs());
                if last > 0.0 && y <= 0.0 {
                    down = Some(s.t);
                }
                if down.is_some() && last < 0.0 && y >= 0.0 {
                    up = Some(t0 + (s.t - t0) * -last / (y - last));
                }
                last = y;
            }
            let a = peak / plate.l;
            println!("nu {nu}, {name}: A/L = {a:.4}, {} steps{}", s.step, up.map_or(String::new(), |t| format!(", t c/L = {:.2} against {t_eb:.2} ({:+.2} %)", t * scale, (t * scale / t_eb - 1.0) * 100.0)));
            assert!(a > 0.08 && a < 0.15, "nu {nu}, {name}: amplitude {a}");
            if period {
                let p = up.expect("one full swing") * scale;
                assert!((p / t_eb - 1.0).abs() < 0.02, "nu {nu}, {name}: period {p} against {t_eb}");
            }
        }
    }
}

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

/// The analytical period of Eq. 27 is Euler-Bernoulli's; the same plate as a
/// Timoshenko beam (plane strain, kappa = 5/6) has t c/L = 73.14, +0.95 % over
/// Eq. 27 evaluated with these constants (72.45): that much of any period error
/// is beam theory's, not the solver's. (The 2-D continuum, whose clamp holds
/// the whole root face still, is in between: 72.78 by Q9 finite elements,
/// `python3 tools/fe_reference.py plate`.)
#[test]
fn timoshenko_period_of_the_plate() {
    let (l, hh, e, nu, rho) = (0.2f64, 0.02f64, 1.998e6f64, 0.3975f64, 1000.0f64);
    let c0 = (3.25e6f64 / rho).sqrt();
    let e_bend = e / (1.0 - nu * nu);
    let omega_eb = (1.875f64 / l).powi(2) * (e_bend * hh * hh / (12.0 * rho)).sqrt();
    let t_eb = std::f64::consts::TAU / omega_eb * c0 / l;
    // In the Euler-Bernoulli limit (shear rigid, no rotary inertia) the
    // shooting reproduces Eq. 27.
    let stiff = timoshenko_cantilever_omega(l, hh, e_bend, 1e6 * e, 5.0 / 6.0, rho, 0.8 * omega_eb, 1.2 * omega_eb);
    assert!((stiff / omega_eb - 1.0).abs() < 2e-3, "{stiff} vs {omega_eb}");
    let om = timoshenko_cantilever_omega(l, hh, e_bend, e / (2.0 * (1.0 + nu)), 5.0 / 6.0, rho, 0.8 * omega_eb, 1.05 * omega_eb);
    let t = std::f64::consts::TAU / om * c0 / l;
    println!("plate period t c/L: Euler-Bernoulli {t_eb:.2}, Timoshenko {t:.2} ({:+.2} %)", (t / t_eb - 1.0) * 100.0);
    assert!((t_eb - 72.39).abs() < 0.1 && t > t_eb && t < 1.02 * t_eb);
}

/// Paper 5.2 at H/dp = 10: the paper's scheme, the Bonet-Lok option, the
/// second-order gradient, and that with the mirror clamp. Measured here
/// (t c/L against 72.39, A/L against 0.115):
///   H/dp = 10: paper 86.21 (+19.1 %), 0.1356 | Bonet-Lok 79.59 (+9.9 %), 0.1240
///              | second order 75.20 (+3.9 %), 0.1171 (+1.8 %)
///              | + mirror clamp 73.43 (+1.4 %), 0.1150 (-0.0 %)
///              | + hourglass 0.1 73.39 (+1.4 %), 0.1149 (-0.1 %)
///   H/dp = 20 (`cosim sweep cases/oscillating_plate.toml --set solid.dp=0.001`): paper 79.58 (+9.9 %) | Bonet-Lok 74.94 (+3.5 %)
///              | second order 73.93 (+2.1 %), 0.1158 (+0.7 %)
///              | + mirror clamp 73.02 (+0.9 %), 0.1147 (-0.2 %)
/// 72.39 is Euler-Bernoulli; the 2-D continuum of this plate (Q9 finite
/// elements, `python3 tools/fe_reference.py plate`) has 72.78 (+0.54 %), so
/// against it the mirror-clamped scheme is +0.9 % (H/dp 10) and +0.3 % (20).
/// (Timoshenko's beam, test below, over-shoots the continuum: 73.14.)
/// The test holds these errors so that a regression fails.
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn plate_period_and_amplitude() {
    let hdp = 10.0;
    let (p, a, steps) = run(oscillating_plate(hdp, paper_solid), 2.2);
    let ep = (p / 72.39 - 1.0).abs();
    println!("paper H/dp = {hdp}: t c/L = {p:.2} ({:+.2} %), A/L = {a:.4} ({:+.2} %), {steps} steps", (p / 72.39 - 1.0) * 100.0, (a / 0.115 - 1.0) * 100.0);
    let (pc, ac, _) = run(
        oscillating_plate(hdp, |dp| {
            let mut c = paper_solid(dp);
            c.tlsph_mut().kernel_correction = true;
            c
        }),
        2.2,
    );
    let ec = (pc / 72.39 - 1.0).abs();
    println!("corrected H/dp = {hdp}: t c/L = {pc:.2} ({:+.2} %), A/L = {ac:.4} ({:+.2} %)", (pc / 72.39 - 1.0) * 100.0, (ac / 0.115 - 1.0) * 100.0);
    assert!(ec < ep, "correction should reduce the period error: {ec} vs {ep}");
    let (p2, a2, steps2) = run(
        oscillating_plate(hdp, |dp| {
            let mut c = paper_solid(dp);
            c.tlsph_mut().second_order_gradient = true;
            c
        }),
        2.2,
    );
    let e2 = (p2 / 72.39 - 1.0).abs();
    println!("second order H/dp = {hdp}: t c/L = {p2:.2} ({:+.2} %), A/L = {a2:.4} ({:+.2} %), {steps2} steps", (p2 / 72.39 - 1.0) * 100.0, (a2 / 0.115 - 1.0) * 100.0);
    assert!(e2 < ec, "the second-order gradient should reduce the period error: {e2} vs {ec}");
    let (pm, am, stepsm) = run(
        oscillating_plate(hdp, |dp| {
            let mut c = paper_solid(dp);
            c.tlsph_mut().second_order_gradient = true;
            c.tlsph_mut().mirror_clamp = true;
            c
        }),
        2.2,
    );
    let em = (pm / 72.39 - 1.0).abs();
    println!("second order + mirror clamp H/dp = {hdp}: t c/L = {pm:.2} ({:+.2} %), A/L = {am:.4} ({:+.2} %), {stepsm} steps", (pm / 72.39 - 1.0) * 100.0, (am / 0.115 - 1.0) * 100.0);
    assert!(em < e2, "the mirror clamp should reduce the period error: {em} vs {e2}");
    // Hourglass control (option) on top: it holds the large-deflection
    // cantilever's zero-energy modes down and must leave this small-amplitude
    // bending alone (its pair term vanishes for every quadratic field).
    let (ph, ah, _) = run(
        oscillating_plate(hdp, |dp| {
            let mut c = paper_solid(dp);
            c.tlsph_mut().second_order_gradient = true;
            c.tlsph_mut().mirror_clamp = true;
            c.tlsph_mut().hourglass = 0.1;
            c
        }),
        2.2,
    );
    println!("second order + mirror clamp + hourglass 0.1 H/dp = {hdp}: t c/L = {ph:.2} ({:+.2} %), A/L = {ah:.4} ({:+.2} %)", (ph / 72.39 - 1.0) * 100.0, (ah / 0.115 - 1.0) * 100.0);
    assert!((ph / pm - 1.0).abs() < 0.005 && (ah / am - 1.0).abs() < 0.005, "hourglass control changed the plate: {ph} {ah} vs {pm} {am}");
    if hdp == 10.0 {
        assert!(ep < 0.20 && ec < 0.105 && e2 < 0.045 && em < 0.02, "period errors {ep} {ec} {e2} {em}");
        assert!((ac / 0.115 - 1.0).abs() < 0.09 && (a2 / 0.115 - 1.0).abs() < 0.03 && (am / 0.115 - 1.0).abs() < 0.01, "amplitude {ac} {a2} {am}");
    }
    if hdp == 20.0 {
        assert!(em < 0.01 && (am / 0.115 - 1.0).abs() < 0.02, "the goal at H/dp = 20: period {em}, amplitude {am}");
    }
}

/// The mirror clamp keeps the scheme the derivative of an energy: the plate
/// (H/dp = 10, second order, artificial viscosity off) swings for two periods
/// with kinetic plus strain energy of the free material constant within 0.1 %,
/// with its clamp face midway between particle rows (each ghost mirrors a
/// particle) and 0.3 dp past a row (each ghost mirrors the linear fit at its
/// image, and its force goes back to the fit's particles by the fit's
/// weights, the chain rule of the constraint).
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn mirror_clamp_conserves_energy_with_its_face_anywhere() {
    let plate = oscillating_plate(10.0, |dp| {
        let mut c = paper_solid(dp);
        c.tlsph_mut().second_order_gradient = true;
        c.tlsph_mut().mirror_clamp = true;
        c.tlsph_mut().alpha = 0.0;
        c
    });
    let t_an = 72.39 * plate.l / plate.c0;
    let mut off_row = plate.cfg.clone();
    off_row.clamps[0].region.as_mut().unwrap().x1 = 0.3 * off_row.dp;
    for (name, cfg) in [("midway", plate.cfg.clone()), ("0.3 dp past a row", off_row)] {
        let mut s = SolidSolver::new(cfg).unwrap();
        let e0 = s.stats().kinetic_energy + s.stats().strain_energy;
        let mut worst: f64 = 0.0;
        while s.t < 2.0 * t_an {
            let (_, _, st) = s.advance(s.t, t_an / 50.0, None).unwrap();
            assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
            worst = worst.max(((st.kinetic_energy + st.strain_energy) / e0 - 1.0).abs());
        }
        println!("mirror clamp, face {name}, alpha 0: worst energy error over two periods {:.4} %", worst * 100.0);
        assert!(worst < 1e-3, "face {name}: energy error {worst}");
    }
}
