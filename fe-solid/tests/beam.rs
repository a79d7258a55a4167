//! The finite-element solid against elasticity: a uniform stretch (the
//! patch test), a cantilever under a tip load against Timoshenko beam
//! theory, energy conservation in free vibration, and runs that do not
//! depend on the thread count.

use cosim_proto::Retake;
use cosim_proto::*;
use fesolid::FeSolver;

fn r(x0: f64, y0: f64, x1: f64, y1: f64) -> Option<Rect> {
    Some(Rect { x0, y0, x1, y1, ..Default::default() })
}

/// A cantilever L x H clamped at x < 0 (its clamped part 2 dp long).
fn cantilever(dp: f64, l: f64, hh: f64, e: f64, plane_strain: bool) -> SolidConfig {
    let body =
        SolidBody { rect: r(-2.0 * dp, -hh / 2.0, l, hh / 2.0), material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: e, poisson_ratio: 0.3 }), plane_strain, thickness: 1.0, shape: None };
    SolidConfig {
        contract_version: CONTRACT_VERSION,
        dp,
        cfl: 0.8,
        bodies: vec![body],
        clamps: vec![Clamp { region: r(-1.0, -1.0, 0.0, 1.0), shape: None }],
        domain: r(-1.0, -1.0, 1.0, 1.0),
        ..Default::default()
    }
}

fn run(s: &mut FeSolver, until: f64, dt: f64) {
    let steps = (until / dt).round() as u64;
    for k in 0..steps {
        let (_, _, stats) = s.advance(k as f64 * dt, dt, None).unwrap();
        assert!(stats.blow_up.is_none(), "{:?}", stats.blow_up);
    }
}

#[test]
fn a_uniform_stretch_gives_a_uniform_stress_exactly() {
    // Free block, every node moved by F = diag(1.01, 0.995): each element's
    // stress at each Gauss point is that of F (the patch test).
    let mut c = cantilever(0.01, 0.1, 0.04, 1e6, true);
    c.clamps.clear();
    let mut s = FeSolver::new(c).unwrap();
    let f = |x: f64, y: f64| (1.01 * x, 0.995 * y + 0.002 * x);
    for i in 0..s.x.len() {
        let (x, y) = f(s.mesh.x0[i].x, s.mesh.x0[i].y);
        s.x[i] = nalgebra::Vector2::new(x, y);
    }
    s.advance(0.0, 1e-9, None).unwrap();
    let snap = s.snapshot(true);
    let first = snap.sigma_yy[0];
    assert!(first.abs() > 1.0);
    assert!(snap.sigma_yy.iter().all(|v| (v - first).abs() < 1e-6 * first.abs()), "sigma_yy spread {:?}", snap.sigma_yy.iter().fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(*v), b.max(*v))));
}

/// Tip deflection of a cantilever under a small tip load, settled by
/// damping, against Timoshenko's beam. The load sits on the last column of
/// particles, at a = L - dp / 2: w(L) = P a^2 (3 L - a) / (6 E I) + P a / (k G A).
#[test]
fn cantilever_tip_load_matches_beam_theory() {
    let (l, hh, e, p) = (0.1, 0.01, 1e7, -0.05);
    for (dp, tol) in [(0.005, 0.01), (0.0025, 0.005)] {
        let mut c = cantilever(dp, l, hh, e, false);
        c.loads = vec![Load { region: r(l - dp, -hh / 2.0, l, hh / 2.0), fx: 0.0, fy: p, ramp_time: 0.02, ..Default::default() }];
        // Near critical for the first mode (omega_1 = 3.516 sqrt(EI / (rho A L^4)) = 101 rad/s).
        c.damping = 200.0;
        c.probes = vec![Probe { name: "tip".into(), kind: ProbeKind::ProbeDisplacementY as i32, x: l, y: 0.0, interpolate: true, ..Default::default() }];
        let mut s = FeSolver::new(c).unwrap();
        run(&mut s, 0.15, 1e-3);
        let nu = 0.3;
        let (i, g, a) = (hh.powi(3) / 12.0, e / (2.0 * (1.0 + nu)), hh);
        let at = l - dp / 2.0;
        let beam = p * at * at * (3.0 * l - at) / (6.0 * e * i) + p * at / (5.0 / 6.0 * g * a);
        let tip = s.probe_values()[0];
        let err = tip / beam - 1.0;
        println!("dp {dp}: tip {tip:.6e} m, Timoshenko {beam:.6e} m, error {:+.2} %", 100.0 * err);
        assert!(err.abs() < tol, "dp {dp}: tip {tip} vs beam {beam}: {:.2} %", 100.0 * err);
    }
}

/// Free vibration in the first mode: the energy never grows (the scheme is
/// symplectic and the grid-scale damping only takes), and over about a period
/// it loses under 1 %: what the damping takes from the bending mode, and from
/// the higher modes in the beam-theory mode shape the plate starts from.
#[test]
fn free_vibration_loses_little_energy_and_gains_none() {
    let mut c = cantilever(0.0025, 0.1, 0.01, 1e7, true);
    c.initial_velocity = Some(PlateModeVelocity { x_clamp: 0.0, length: 0.1, kl: 1.875, v_tip: 0.05 });
    let mut s = FeSolver::new(c).unwrap();
    let e0 = s.stats().kinetic_energy;
    let (mut last, mut rise): (f64, f64) = (e0, 0.0);
    let dt = 1e-3;
    for k in 0..60 {
        let (_, _, st) = s.advance(k as f64 * dt, dt, None).unwrap();
        let e = st.kinetic_energy + st.strain_energy;
        rise = rise.max(e / last - 1.0);
        last = e;
    }
    let lost = 1.0 - last / e0;
    println!("energy lost over 60 ms (about one period): {:.3e}; largest rise between steps {rise:.2e}", lost);
    assert!(rise < 1e-6, "the energy grew by {rise:.2e} in a step");
    assert!((0.0..0.01).contains(&lost), "energy lost {lost:.3e}");
}

#[test]
fn the_run_does_not_depend_on_the_thread_count() {
    let go = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut c = cantilever(0.0025, 0.1, 0.01, 1e7, false);
            c.initial_velocity = Some(PlateModeVelocity { x_clamp: 0.0, length: 0.1, kl: 1.875, v_tip: 0.5 });
            let mut s = FeSolver::new(c).unwrap();
            run(&mut s, 0.01, 1e-3);
            s.snapshot(true)
        })
    };
    let (a, b) = (go(1), go(2));
    assert!(a.x.iter().zip(&b.x).chain(a.y.iter().zip(&b.y)).all(|(p, q)| p.to_bits() == q.to_bits()));
}

/// Retakes (contract 2.1): kept at 4 ms, taken on under a fluid force,
/// rewound and taken again without it: bit for bit the run never rewound.
#[test]
fn a_rewound_solid_retakes_bit_for_bit() {
    let mut c = cantilever(0.0025, 0.1, 0.01, 1e7, false);
    c.initial_velocity = Some(PlateModeVelocity { x_clamp: 0.0, length: 0.1, kl: 1.875, v_tip: 0.5 });
    let dt = 1e-3;
    let mut a = FeSolver::new(c.clone()).unwrap();
    run(&mut a, 0.01, dt);
    let mut b = FeSolver::new(c).unwrap();
    run(&mut b, 0.004, dt);
    b.take(Take::Tentative as i32).unwrap();
    let m = b.coupling.len();
    let push = FluidLoads { pressure: vec![1e3; m], force_x: vec![2.0; m], force_y: vec![-1.0; m], ..Default::default() };
    for k in 4..8 {
        b.advance(k as f64 * dt, dt, Some(&push)).unwrap();
    }
    b.take(Take::Retake as i32).unwrap();
    for k in 4..10 {
        b.advance(k as f64 * dt, dt, None).unwrap();
    }
    let (sa, sb) = (a.snapshot(true), b.snapshot(true));
    let same = |p: &[f64], q: &[f64]| p.len() == q.len() && p.iter().zip(q).all(|(u, v)| u.to_bits() == v.to_bits());
    assert!(same(&sa.x, &sb.x) && same(&sa.vy, &sb.vy) && same(&sa.von_mises, &sb.von_mises), "retaken run differs");
}
