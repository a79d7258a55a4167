use tlsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::{Load, ProbeKind, SolidMaterial};
use tlsph::SolidSolver;

/// The elastica of a cantilever under a dead tip load (Bisshopp and Drucker
/// 1945): theta'' = -alpha cos(theta), theta(0) = 0, theta'(1) = 0 with
/// alpha = P L^2 / (E I), solved by shooting on theta'(0) with RK4.
/// Returns the tip displacement (u_x / L, u_y / L), downward load.
pub fn elastica_tip(alpha: f64) -> (f64, f64) {
    let integrate = |k0: f64| {
        let n = 20_000;
        let h = 1.0 / n as f64;
        // state: theta, theta', x, y
        let f = |s: [f64; 4]| [s[1], -alpha * s[0].cos(), s[0].cos(), -s[0].sin()];
        let mut s = [0.0, k0, 0.0, 0.0];
        for _ in 0..n {
            let k1 = f(s);
            let a = |k: [f64; 4], c: f64| [s[0] + c * k[0], s[1] + c * k[1], s[2] + c * k[2], s[3] + c * k[3]];
            let k2 = f(a(k1, h / 2.0));
            let k3 = f(a(k2, h / 2.0));
            let k4 = f(a(k3, h));
            for m in 0..4 {
                s[m] += h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]);
            }
        }
        s
    };
    let (mut lo, mut hi) = (0.0, alpha);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if integrate(mid)[1] > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let s = integrate(0.5 * (lo + hi));
    (s[2] - 1.0, s[3])
}

#[test]
fn elastica_reference_values() {
    // Small load: the linear limit u_y/L = alpha / 3.
    let (_, uy) = elastica_tip(0.01);
    assert!((uy + 0.01 / 3.0).abs() < 1e-6, "{uy}");
    let (ux, uy) = elastica_tip(10.0);
    println!("elastica alpha = 10: u_x/L = {ux:.5}, u_y/L = {uy:.5}");
    // Mattiasson (1981), table of the elastica: u/L = 0.55500, w/L = 0.81061 at 10.
    assert!((ux + 0.55500).abs() < 1e-4 && (uy + 0.81061).abs() < 1e-4, "{ux} {uy}");
}

/// Runs a clamped beam (L = 0.1, H = 0.01, plane stress) to its static state
/// under a tip load ramped over `ramp` s with damping, returns the tip
/// displacement (u_x, u_y) over L.
fn static_tip(alpha: f64, dp: f64, correction: bool, second_order: bool, hourglass: f64) -> (f64, f64) {
    let (l, hh, b) = (0.1, 0.01, 0.001);
    let e = 1.0e6;
    let i = b * hh * hh * hh / 12.0;
    let p = alpha * e * i / (l * l);
    let mat = SolidMaterial { rho0: 1000.0, youngs_modulus: e, poisson_ratio: 0.3 };
    let mut c = paper_solid(dp);
    c.tlsph_mut().kernel_correction = correction;
    c.tlsph_mut().second_order_gradient = second_order;
    c.tlsph_mut().mirror_clamp = true;
    c.tlsph_mut().hourglass = hourglass;
    let layers = sph::wall_layers(3.0 * 1.33 * dp, dp);
    let mut c = beam(c, l, hh, layers, mat, false, b);
    // first bending period of this beam: 2 pi / (3.516 sqrt(E H^2 / (12 rho L^4)))
    let omega = 3.516 * (e * hh * hh / (12.0 * 1000.0 * l.powi(4))).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    c.damping = 2.0 * omega; // about critical for the first mode
    c.loads.push(Load { region: Some(prect(l - 0.6 * dp, -0.6 * dp, l, 0.6 * dp)), fx: 0.0, fy: -p, ramp_time: 3.0 * period, ..Default::default() });
    c.probes.push(probe("ux", ProbeKind::ProbeDisplacementX, l, 0.0));
    c.probes.push(probe("uy", ProbeKind::ProbeDisplacementY, l, 0.0));
    let mut s = SolidSolver::new(c).unwrap();
    let (_, _, st) = s.advance(0.0, 7.0 * period, None).unwrap();
    assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
    let v = s.probe_values();
    (v[0] / l, v[1] / l)
}

/// Linear cantilever: static tip deflection against P L^3 / (3 E I).
/// Measured at H/dp = 10: Bonet-Lok +17.9 % (the first-order gradient
/// under-reads the strain of the outer fibres, see
/// `tlsph::forces::quadratic_gradient_weights`); second-order gradient with
/// the paper's fixed-particle clamp +4.5 % (`cosim run cases/cantilever_large_deflection.toml --set solid.mirror_clamp=false`, at its own load), with the mirror
/// clamp +0.32 %. The 2-D continuum (Q9 finite elements,
/// `python3 tools/fe_reference.py cantilever`) deflects +0.60 % over
/// P L^3 / (3 E I) (shear, less the warping the clamp holds).
#[test]
fn linear_cantilever_static_deflection() {
    let alpha = 0.01;
    let dp = 0.001;
    let (_, uy) = static_tip(alpha, dp, false, true, 0.0);
    let expect = -alpha / 3.0;
    let err = (uy - expect) / expect;
    println!("linear cantilever H/dp = {}, second-order gradient: u_y/L = {uy:.6e} vs {expect:.6e} ({:+.2} %)", 0.01 / dp, err * 100.0);
    assert!(err.abs() < 0.03, "error {err} (goal 3 %)");
}

/// Large deflection F L^2 / (E I) = 10 (paper 5.3): the static tip
/// displacement against the elastica within 3 %, with the second-order
/// gradient, the mirror clamp and hourglass control 0.1 (the shipped case's
/// options). Measured at H/dp = 10 (u_x/L, u_y/L against -0.5550, -0.8106):
/// paper's law -0.5668 (+2.1 %), -0.8260 (+1.9 %); neo-Hookean (`--set solid.stress_model=neo_hookean` on cases/cantilever_large_deflection.toml)
/// -0.5632 (+1.5 %), -0.8209 (+1.3 %). Without hourglass control
/// (`--set solid.hourglass=0`) the beam settles 24 % too soft: -0.612 (+10.3 %), -0.853
/// (+5.2 %): under this load a zero-energy mode of the particle
/// integration opens, which the hourglass term (insensitive to its
/// coefficient from 0.05 to 0.2) holds down. The continuum (Q9 finite
/// elements, `python3 tools/fe_reference.py large-paper`) has -0.5632, -0.8313.
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn large_deflection_cantilever_against_elastica() {
    let alpha = 10.0;
    let (ex, ey) = elastica_tip(alpha);
    let dp = 0.001;
    let (ux, uy) = static_tip(alpha, dp, false, true, 0.1);
    println!("large deflection alpha = {alpha}, H/dp = {}: u_x/L = {ux:.4} vs {ex:.4} ({:+.2} %), u_y/L = {uy:.4} vs {ey:.4} ({:+.2} %)", 0.01 / dp, (ux / ex - 1.0) * 100.0, (uy / ey - 1.0) * 100.0);
    assert!(((ux - ex) / ex).abs() < 0.03 && ((uy - ey) / ey).abs() < 0.03, "goal 3 %");
}
