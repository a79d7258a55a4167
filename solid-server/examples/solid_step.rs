//! Cost of a solid step on the oscillating plate of paper 5.2:
//! `cargo run --release -p solid-server --example solid_step -- H_OVER_DP STEPS [corrected]`.
use cosim_proto::*;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let hdp: f64 = a.get(1).map(|v| v.parse().unwrap()).unwrap_or(20.0);
    let steps: f64 = a.get(2).map(|v| v.parse().unwrap()).unwrap_or(2000.0);
    let corrected = a.get(3).map(|v| v == "corrected").unwrap_or(false);
    let dp = 0.02 / hdp;
    let cl = 4.0 * dp;
    let cfg = SolidConfig {
        contract_version: CONTRACT_VERSION,
        dp,
        tlsph: Some(cosim_proto::TlsphOptions { h_factor: 1.33, alpha: 0.1, kernel_correction: corrected, ..Default::default() }),
        cfl: 0.8,
        bodies: vec![SolidBody {
            rect: Some(Rect { x0: -cl, y0: -0.01, x1: 0.2, y1: 0.01, ..Default::default() }),
            material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: 1.998e6, poisson_ratio: 0.3975 }),
            plane_strain: true,
            thickness: 1.0,
            shape: None,
        }],
        clamps: vec![Clamp { region: Some(Rect { x0: -1.0, y0: -1.0, x1: 0.0, y1: 1.0, ..Default::default() }), shape: None }],
        initial_velocity: Some(PlateModeVelocity { x_clamp: 0.0, length: 0.2, kl: 1.875, v_tip: 0.57 }),
        domain: Some(Rect { x0: -1.0, y0: -1.0, x1: 1.0, y1: 1.0, ..Default::default() }),
        ..Default::default()
    };
    let mut s = tlsph::SolidSolver::new(cfg).unwrap();
    let dt = s.stable_dt();
    let t0 = std::time::Instant::now();
    // POOL=1: inside a pool's install, as the server runs it.
    let (_, _, st) = if std::env::var("POOL").is_ok() {
        let pool = rayon::ThreadPoolBuilder::new().build().unwrap();
        pool.install(|| s.advance(0.0, dt * steps, None)).unwrap()
    } else {
        s.advance(0.0, dt * steps, None).unwrap()
    };
    let wall = t0.elapsed().as_secs_f64();
    println!("particles {}, steps {}, wall {wall:.3} s, {:.3e} particle-steps/s", s.len(), st.substeps, s.len() as f64 * st.substeps as f64 / wall);
}
