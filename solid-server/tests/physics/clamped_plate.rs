use tlsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::{Clamp, ProbeKind, SolidBody, SolidMaterial};
use tlsph::SolidSolver;

/// The solid half of the coupled hydrostatic-plate check: a clamped-clamped
/// plate (L = 0.2 m between the clamps, thickness t, nu = 0) sagging under its
/// own weight, run with damping to rest; mid-span deflection against
/// Timoshenko w = q L^4 / (384 E I) + q L^2 / (8 kappa G A).
fn sag(dp: f64, second_order: bool, mirror: bool) -> (f64, f64) {
    sag_between(dp, second_order, mirror, 0.0, |x, left| Clamp { region: Some(if left { prect(-1.0, -1.0, x, 1.0) } else { prect(x, -1.0, 1.0, 1.0) }), shape: None })
}

/// As `sag`, with the clamp faces at x = a and x = 0.2 - a (the span between
/// them 0.2 - 2 a) and the clamps made by `clamp(face, left)`.
fn sag_between(dp: f64, second_order: bool, mirror: bool, a: f64, clamp: impl Fn(f64, bool) -> Clamp) -> (f64, f64) {
    let (l0, t, e, rho) = (0.2, 0.015, 3.3e6, 1000.0);
    let l = l0 - 2.0 * a;
    let layers = sph::wall_layers(3.0 * 1.33 * dp, dp) as f64 * dp;
    let mut c = paper_solid(dp);
    c.tlsph_mut().kernel_correction = !second_order;
    c.tlsph_mut().second_order_gradient = second_order;
    c.tlsph_mut().mirror_clamp = mirror;
    c.gravity_y = -9.8;
    c.bodies.push(SolidBody {
        rect: Some(prect(-layers, -t, l0 + layers, 0.0)),
        material: Some(SolidMaterial { rho0: rho, youngs_modulus: e, poisson_ratio: 0.0 }),
        plane_strain: true,
        thickness: 1.0,
        shape: None,
    });
    c.clamps.push(clamp(a, true));
    c.clamps.push(clamp(l0 - a, false));
    c.domain = Some(prect(-0.1, -0.2, 0.3, 0.2));
    let mut w_mid = probe("w", ProbeKind::ProbeDisplacementY, l0 / 2.0, -t / 2.0);
    w_mid.interpolate = true;
    c.probes.push(w_mid);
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

/// The mirror clamp with faces that are not midway between particle rows
/// (0.3 dp past the row), and with faces that are arcs (circle clamps of
/// radius 10 L whose boundary crosses the plate 0.3 dp past the row, bowed
/// by t^2 / 8 R = 1.4e-5 m over the thickness): the ghosts' images are read
/// by the linear fit. Against beam theory over the span between the faces,
/// the fitted mirror clamp has under half the error of fixed particles with
/// the same faces, and the arc acts as the straight face to 1 %. Measured:
/// fixed particles +21.1 %, mirror (rectangles) +8.6 %, mirror (circles)
/// +8.6 %; faces midway +3.9 % (the fit cannot move the particles' own
/// volumes, which still end at the cell boundary 0.3 dp inside the wall).
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn mirror_clamp_faces_may_lie_anywhere_and_be_arcs() {
    let dp = 0.0025;
    let a = 0.3 * dp;
    let rel = |(w, e): (f64, f64)| (w - e) / e;
    let rect = |x: f64, left: bool| Clamp { region: Some(if left { prect(-1.0, -1.0, x, 1.0) } else { prect(x, -1.0, 1.0, 1.0) }), shape: None };
    let r = 10.0 * 0.2;
    let circle = move |x: f64, left: bool| {
        let cx = if left { x - r } else { x + r };
        Clamp { region: None, shape: Some(cosim_proto::Shape { kind: Some(cosim_proto::shape::Kind::Circle(cosim_proto::Circle { cx, cy: -0.0075, r })), ..Default::default() }) }
    };
    let fixed = rel(sag_between(dp, true, false, a, rect));
    let mirror = rel(sag_between(dp, true, true, a, rect));
    let arc = rel(sag_between(dp, true, true, a, circle));
    println!(
        "faces 0.3 dp past the rows, sag against beam theory over the span between them: fixed particles {:+.2} %, mirror {:+.2} %, mirror with arcs {:+.2} %",
        fixed * 100.0,
        mirror * 100.0,
        arc * 100.0
    );
    assert!(mirror > 0.0 && mirror < 0.5 * fixed, "{mirror} vs fixed {fixed}");
    assert!((arc - mirror).abs() < 0.01, "arc {arc} vs straight {mirror}");
}
