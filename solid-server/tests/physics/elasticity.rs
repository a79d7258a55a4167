use tlsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::SolidMaterial;
use tlsph::SolidSolver;

fn block(correction: bool) -> SolidSolver {
    block_with(correction, false)
}

fn block_with(correction: bool, second_order: bool) -> SolidSolver {
    let mut c = paper_solid(0.01);
    c.tlsph_mut().kernel_correction = correction;
    c.tlsph_mut().second_order_gradient = second_order;
    c.bodies.push(cosim_proto::SolidBody {
        rect: Some(prect(0.0, 0.0, 0.2, 0.1)),
        material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: 1e6, poisson_ratio: 0.3 }),
        plane_strain: true,
        thickness: 1.0,
        shape: None,
    });
    c.domain = Some(prect(-1.0, -1.0, 1.0, 1.0));
    SolidSolver::new(c).unwrap()
}

/// A uniform stretch F = diag(1 + e, 1) gives the exact uniform stress at
/// every particle, boundaries included, with the kernel correction.
#[test]
fn uniform_stretch_gives_exact_uniform_stress() {
    let mut s = block(true);
    let e = 1e-3;
    for i in 0..s.len() {
        s.x[i].x = s.x0[i].x * (1.0 + e);
    }
    s.update_stress();
    // Paper model: sigma from the Euler-Almansi strain eps_xx = (F^2 - 1) / (2 F^2).
    let f = 1.0 + e;
    let eps = (f * f - 1.0) / (2.0 * f * f);
    let (nu, em) = (0.3, 1e6);
    let lam = em * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let mu = em / (2.0 * (1.0 + nu));
    let sxx = (lam + 2.0 * mu) * eps;
    let syy = lam * eps;
    for i in 0..s.len() {
        let sg = s.cauchy_stress(i);
        assert!((sg[(0, 0)] - sxx).abs() < 1e-9 * sxx, "particle {i}: {} vs {sxx}", sg[(0, 0)]);
        assert!((sg[(1, 1)] - syy).abs() < 1e-9 * sxx && sg[(0, 1)].abs() < 1e-9 * sxx);
    }
}

/// The second-order gradient is exact for every quadratic displacement field
/// at every particle, free surfaces and corners included (the first-order
/// correction is exact for linear fields only: at a surface it errs by O(h)).
#[test]
fn second_order_gradient_is_exact_for_quadratic_fields() {
    let mut s = block_with(false, true);
    let mut lin = block_with(true, false);
    let u = |x: f64, y: f64| (1e-3 * (0.3 * x * x - 2.0 * x * y + 0.7 * y * y + 0.1 * x), 1e-3 * (1.5 * x * x + 0.4 * x * y - y * y - 0.2 * y));
    let grad = |x: f64, y: f64| nalgebra::Matrix2::new(1e-3 * (0.6 * x - 2.0 * y + 0.1), 1e-3 * (-2.0 * x + 1.4 * y), 1e-3 * (3.0 * x + 0.4 * y), 1e-3 * (0.4 * x - 2.0 * y - 0.2));
    for b in [&mut s, &mut lin] {
        for i in 0..b.len() {
            let p = b.x0[i];
            let (ux, uy) = u(p.x, p.y);
            b.x[i] = p + tlsph::forces::V2::new(ux, uy);
        }
        b.update_stress();
    }
    let (mut worst2, mut worst1) = (0.0f64, 0.0f64);
    for i in 0..s.len() {
        let p = s.x0[i];
        let exact = nalgebra::Matrix2::identity() + grad(p.x, p.y);
        worst2 = worst2.max((s.deformation_gradient(i) - exact).abs().max());
        worst1 = worst1.max((lin.deformation_gradient(i) - exact).abs().max());
    }
    println!("largest |F - F_exact|: second order {worst2:.2e}, Bonet-Lok {worst1:.2e}");
    assert!(worst2 < 1e-12, "second order: {worst2}");
    assert!(worst1 > 1e-6, "the first-order correction should not be exact here: {worst1}");
}

/// A rigid rotation by 90 degrees gives zero stress (objectivity): everywhere
/// with the correction; without it only where the kernel support is full
/// (at a free surface the uncorrected sum of Eq. 19 is not I - R, which is the
/// uncorrected scheme's known boundary error), and there to 0.5 % of E: the
/// lattice sum of the uncorrected Gaussian gradient moment is 1 - 2e-3, not 1.
#[test]
fn rigid_rotation_gives_zero_stress() {
    for corr in [true, false] {
        let mut s = block(corr);
        for i in 0..s.len() {
            let p = s.x0[i];
            s.x[i] = tlsph::forces::V2::new(-p.y, p.x);
        }
        s.update_stress();
        let reach = 3.0 * 1.33 * 0.01;
        for i in 0..s.len() {
            let p = s.x0[i];
            let interior = p.x > reach && p.x < 0.2 - reach && p.y > reach && p.y < 0.1 - reach;
            if !corr && !interior {
                continue;
            }
            let tol = if corr { 1e-6 } else { 5e-3 * 1e6 };
            assert!(s.cauchy_stress(i).norm() < tol, "correction {corr}, particle {i}: {:?}", s.cauchy_stress(i));
        }
    }
}

/// Free vibration with artificial viscosity off: total energy within 1 % over
/// 10 periods (the plate of 5.2 at H/dp = 8, a small amplitude).
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn free_vibration_keeps_its_energy() {
    for (hg, second) in [(0.0, false), (0.05, false), (0.0, true)] {
        let mut plate = oscillating_plate(8.0, |dp| {
            let mut c = paper_solid(dp);
            c.tlsph_mut().alpha = 0.0;
            c.tlsph_mut().kernel_correction = !second;
            c.tlsph_mut().second_order_gradient = second;
            c.tlsph_mut().hourglass = hg;
            c
        });
        plate.cfg.initial_velocity.as_mut().unwrap().v_tip *= 0.2;
        let period = 72.39 * plate.l / plate.c0;
        let mut s = SolidSolver::new(plate.cfg).unwrap();
        let e0 = s.stats().kinetic_energy + s.stats().strain_energy;
        let mut worst: f64 = 0.0;
        while s.t < 10.0 * period {
            let (_, _, st) = s.advance(s.t, period / 20.0, None).unwrap();
            assert!(st.blow_up.is_none());
            let e = st.kinetic_energy + st.strain_energy;
            worst = worst.max((e - e0).abs() / e0);
        }
        println!("hourglass {hg}, second order {second}: worst energy error over 10 periods {:.3} %", worst * 100.0);
        assert!(worst < 0.01, "hourglass {hg}, second order {second}: energy error {worst}");
    }
}

/// The oscillating plate as shipped (second-order gradient, mirror clamp,
/// the paper's artificial viscosity) at H/dp = 5 for 10 periods, with the
/// hourglass control off and at 0.1: the total energy averaged over each
/// period never grows (RESULTS.md runs the same for 50 periods at H/dp = 10).
#[test]
fn the_oscillating_plate_never_gains_energy() {
    for hg in [0.0, 0.1] {
        let plate = oscillating_plate(5.0, |dp| {
            let mut c = paper_solid(dp);
            c.tlsph_mut().second_order_gradient = true;
            c.tlsph_mut().kernel_correction = false;
            c.tlsph_mut().mirror_clamp = true;
            c.tlsph_mut().hourglass = hg;
            c
        });
        let period = 72.39 * plate.l / plate.c0;
        let mut s = SolidSolver::new(plate.cfg).unwrap();
        let samples = 40;
        let mut means = Vec::new();
        for _ in 0..10 {
            let mut sum = 0.0;
            for _ in 0..samples {
                let (_, _, st) = s.advance(s.t, period / samples as f64, None).unwrap();
                assert!(st.blow_up.is_none(), "hourglass {hg}: {:?}", st.blow_up);
                sum += st.kinetic_energy + st.strain_energy;
            }
            means.push(sum / samples as f64);
        }
        let loss = 1.0 - means[9] / means[0];
        println!("hourglass {hg}: per-period mean energy {:?}, lost {:.3} % over 10 periods", means, 100.0 * loss);
        for k in 1..means.len() {
            assert!(means[k] <= means[k - 1] * (1.0 + 1e-6), "hourglass {hg}: period {k} gained energy: {means:?}");
        }
        assert!(loss < 0.01, "hourglass {hg}: lost {loss} of the energy in 10 periods");
    }
}
