//! Scene builders shared by the solid tests.
#![allow(dead_code)]
use cosim_proto::{Clamp, Probe, ProbeKind, Rect, SolidBody, SolidConfig, SolidMaterial};

pub fn prect(x0: f64, y0: f64, x1: f64, y1: f64) -> Rect {
    Rect { x0, y0, x1, y1, ..Default::default() }
}

pub fn probe(name: &str, kind: ProbeKind, x: f64, y: f64) -> Probe {
    Probe { name: name.into(), kind: kind as i32, x, y, interpolate: false, ..Default::default() }
}

/// The paper's solid scheme (`cosim_proto::paper`).
pub fn paper_solid(dp: f64) -> SolidConfig {
    SolidConfig::paper(dp)
}

/// A clamped-free beam of free length `l`, height `hh`, centred on y = 0, with
/// a clamp of `clamp_layers` particle rows extending into the wall at x < 0.
pub fn beam(mut c: SolidConfig, l: f64, hh: f64, clamp_layers: usize, mat: SolidMaterial, plane_strain: bool, thickness: f64) -> SolidConfig {
    let cl = clamp_layers as f64 * c.dp;
    c.bodies.push(SolidBody { rect: Some(prect(-cl, -hh / 2.0, l, hh / 2.0)), material: Some(mat), plane_strain, thickness, shape: None });
    c.clamps.push(Clamp { region: Some(prect(-cl - 1.0, -1.0, 0.0, 1.0)), shape: None });
    c.domain = Some(prect(-cl - l, -2.0 * l, 2.0 * l, 2.0 * l));
    c
}

pub struct Plate {
    pub l: f64,
    pub c0: f64,
    pub cfg: SolidConfig,
}

/// Paper 5.2: L = 0.2, H = 0.02, rho = 1000, K = 3.25e6, nu = 0.3975,
/// E = 1.998e6, plane strain, v_tip = 0.01 c0 in the first mode.
pub fn oscillating_plate(h_over_dp: f64, base: impl Fn(f64) -> SolidConfig) -> Plate {
    oscillating_plate_nu(h_over_dp, 0.3975, base)
}

/// The same plate (E, rho, c0 and v_tip kept) with Poisson's ratio `nu`.
pub fn oscillating_plate_nu(h_over_dp: f64, nu: f64, base: impl Fn(f64) -> SolidConfig) -> Plate {
    let (l, hh) = (0.2, 0.02);
    let dp = hh / h_over_dp;
    let c0 = (3.25e6f64 / 1000.0).sqrt();
    let mat = SolidMaterial { rho0: 1000.0, youngs_modulus: 1.998e6, poisson_ratio: nu };
    let layers = sph::wall_layers(3.0 * 1.33 * dp, dp);
    let mut cfg = beam(base(dp), l, hh, layers, mat, true, 1.0);
    cfg.initial_velocity = Some(cosim_proto::PlateModeVelocity { x_clamp: 0.0, length: l, kl: 1.875, v_tip: 0.01 * c0 });
    cfg.probes.push(probe("tip_uy", ProbeKind::ProbeDisplacementY, l, 0.0));
    Plate { l, c0, cfg }
}

/// Period (from successive upward zero crossings, interpolated) and the first
/// peak amplitude of a sampled signal.
pub fn period_and_amplitude(t: &[f64], y: &[f64]) -> (f64, f64) {
    let mut ups = Vec::new();
    for k in 1..y.len() {
        if y[k - 1] < 0.0 && y[k] >= 0.0 {
            ups.push(t[k - 1] + (t[k] - t[k - 1]) * (-y[k - 1]) / (y[k] - y[k - 1]));
        }
    }
    let mut downs = Vec::new();
    for k in 1..y.len() {
        if y[k - 1] > 0.0 && y[k] <= 0.0 {
            downs.push(t[k - 1] + (t[k] - t[k - 1]) * (y[k - 1]) / (y[k - 1] - y[k]));
        }
    }
    let period = if ups.len() >= 2 {
        (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64
    } else if downs.len() >= 2 {
        (downs[downs.len() - 1] - downs[0]) / (downs.len() - 1) as f64
    } else {
        f64::NAN
    };
    let amp = y.iter().take_while(|_| true).fold(0.0f64, |m, v| m.max(v.abs()));
    (period, amp)
}

/// First bending frequency (rad/s) of a clamped-free Timoshenko beam (shear
/// and rotary inertia, which Euler-Bernoulli's Eq. 27 leaves out), per unit
/// width: E' (E/(1-nu^2) in plane strain), shear modulus g, shear factor kappa,
/// by shooting on the linear system
///   E'I psi'' + kappa g A (w' - psi) + rho I w^2 psi = 0,
///   kappa g A (w'' - psi') + rho A w^2 w = 0,
/// w(0) = psi(0) = 0, psi'(L) = 0, w'(L) = psi(L); bisection on the sign of the
/// 2x2 end determinant from `omega_lo`, `omega_hi` that bracket the root.
pub fn timoshenko_cantilever_omega(l: f64, hh: f64, e_bend: f64, g: f64, kappa: f64, rho: f64, omega_lo: f64, omega_hi: f64) -> f64 {
    let (a, i) = (hh, hh.powi(3) / 12.0);
    let det = |om: f64| {
        // state: w, w', psi, psi'
        let rhs = |s: [f64; 4]| {
            let (w, dw, psi, dpsi) = (s[0], s[1], s[2], s[3]);
            let ddpsi = -(kappa * g * a * (dw - psi) + rho * i * om * om * psi) / (e_bend * i);
            let ddw = dpsi - rho * a * om * om * w / (kappa * g * a);
            [dw, ddw, dpsi, ddpsi]
        };
        let shoot = |s0: [f64; 4]| {
            let n = 4000;
            let h = l / n as f64;
            let mut s = s0;
            for _ in 0..n {
                let k1 = rhs(s);
                let k2 = rhs(std::array::from_fn(|m| s[m] + 0.5 * h * k1[m]));
                let k3 = rhs(std::array::from_fn(|m| s[m] + 0.5 * h * k2[m]));
                let k4 = rhs(std::array::from_fn(|m| s[m] + h * k3[m]));
                for m in 0..4 {
                    s[m] += h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m]);
                }
            }
            [s[3], s[1] - s[2]]
        };
        let (p, q) = (shoot([0.0, 1.0, 0.0, 0.0]), shoot([0.0, 0.0, 0.0, 1.0 / l]));
        p[0] * q[1] - p[1] * q[0]
    };
    let (mut lo, mut hi) = (omega_lo, omega_hi);
    let dlo = det(lo);
    assert!(dlo * det(hi) < 0.0, "omega not bracketed");
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if det(mid) * dlo > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
