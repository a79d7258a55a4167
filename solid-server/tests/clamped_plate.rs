mod common;
use common::*;
use cosim_proto::{Clamp, ProbeKind, SolidBody, SolidMaterial};
use tlsph::SolidSolver;

/// The solid half of the coupled hydrostatic-plate check: a clamped-clamped
/// plate (L = 0.2 m between the clamps, thickness t, nu = 0) sagging under its
/// own weight, run with damping to rest; mid-span deflection against
/// Timoshenko w = q L^4 / (384 E I) + q L^2 / (8 kappa G A).
fn sag(dp: f64, second_order: bool, mirror: bool) -> (f64, f64) {
    let (l, t, e, rho) = (0.2, 0.015, 3.3e6, 1000.0);
    let layers = sph::wall_layers(3.0 * 1.33 * dp, dp) as f64 * dp;
    let mut c = paper_solid(dp);
    c.kernel_correction = !second_order;
    c.second_order_gradient = second_order;
    c.mirror_clamp = mirror;
    c.gravity_y = -9.8;
    c.bodies.push(SolidBody {
        rect: Some(prect(-layers, -t, l + layers, 0.0)),
        material: Some(SolidMaterial { rho0: rho, youngs_modulus: e, poisson_ratio: 0.0 }),
        plane_strain: true,
        thickness: 1.0,
    });
    c.clamps.push(Clamp { region: Some(prect(-1.0, -1.0, 0.0, 1.0)) });
    c.clamps.push(Clamp { region: Some(prect(l, -1.0, 1.0, 1.0)) });
    c.domain = Some(prect(-0.1, -0.2, 0.3, 0.2));
    c.probes.push(probe("w", ProbeKind::ProbeDisplacementY, l / 2.0, -t / 2.0));
    // First mode of a clamped-clamped beam: omega = 22.37 sqrt(E I / (rho A L^4)).
    let omega = 22.37 * (e * t * t / (12.0 * rho * l.powi(4))).sqrt();
    c.damping = 2.0 * omega;
    let mut s = SolidSolver::new(c).unwrap();
    let (_, _, st) = s.advance(0.0, 12.0 * std::f64::consts::TAU / omega, None).unwrap();
    assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
    let w = -s.probe_values()[0];
    let q = rho * 9.8 * t;
    let expect = q * l.powi(4) / (384.0 * e * t.powi(3) / 12.0) + q * l * l / (8.0 * 5.0 / 6.0 * 0.5 * e * t);
    (w, expect)
}

/// Six rows through the thickness (as the coupled test). Measured:
///   dp = 0.0025 (6 rows):  Bonet-Lok +59.0 %, second order +17.7 %,
///                          second order + mirror clamp +4.0 %
///   dp = 0.00125 (12 rows; a knob of this test, now removed): Bonet-Lok +17.2 %, second order +8.0 %
/// The 2-D continuum (Q9 finite elements, `python3 tools/fe_reference.py sag`)
/// sags as Timoshenko's beam to 0.03 %, so all of the error is the scheme's;
/// with fixed particles most of it is the clamp, which acts about 1.5 dp
/// inside the wall (the free particles next to it read their strain from a
/// displacement field that is flat inside the wall); the mirror clamp puts
/// the root on the face.
#[test]
fn clamped_plate_sags_as_beam_theory() {
    let dp = 0.0025;
    let mut errs = Vec::new();
    for (second, mirror) in [(false, false), (true, false), (true, true)] {
        let (w, expect) = sag(dp, second, mirror);
        let err = (w - expect) / expect;
        println!("dp {dp}, second order {second}, mirror clamp {mirror}: mid-span sag {w:.6e} m vs Timoshenko {expect:.6e} m ({:+.2} %)", err * 100.0);
        errs.push(err);
    }
    assert!(errs[1] > 0.0 && errs[1] < 0.5 * errs[0], "second order should at least halve the error: {errs:?}");
    assert!(errs[2].abs() < 0.5 * errs[1], "the mirror clamp should at least halve the error: {errs:?}");
    if dp == 0.0025 {
        assert!(errs[1] < 0.19 && errs[2].abs() < 0.05, "{errs:?}");
    }
}
