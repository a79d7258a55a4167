//! Cost of a full fluid step on the peers' dam break (a 1 x 2 m column in a
//! 4 m tank): `cargo run --release -p fluid-server --example fluid_step -- DP STEPS [wendland] [gather]`.
//! Prints particles, steps, wall time and particle-steps per second.
use cosim_proto::{FluidConfig, Rect};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dp: f64 = args.get(1).map(|v| v.parse().unwrap()).unwrap_or(0.01);
    let steps: usize = args.get(2).map(|v| v.parse().unwrap()).unwrap_or(200);
    let wendland = args.iter().skip(3).any(|v| v == "wendland");
    // "gather": each particle over all its neighbours (default: the symmetric sweep).
    let gather = args.iter().skip(3).any(|v| v == "gather");
    let warm: f64 = args.iter().skip(3).find_map(|v| v.strip_prefix("warm=")).map(|v| v.parse().unwrap()).unwrap_or(0.0);
    let h = 1.33 * dp;
    let support = if wendland { 2.0 * h } else { 3.0 * h };
    let layers = sph::wall_layers(support, dp);
    let walls = sph::tank_walls([0.0, 0.0], 4.0, 3.0, dp, layers).into_iter().map(|r| Rect { x0: r.x0, y0: r.y0, x1: r.x1, y1: r.y1 }).collect();
    let cfg = FluidConfig {
        contract_version: cosim_proto::CONTRACT_VERSION,
        dp,
        h_factor: 1.33,
        rho0: 1000.0,
        gravity_y: -9.8,
        depth: 2.0,
        sound_speed_factor: 10.0,
        alpha: 0.1,
        gamma: 7.0,
        cfl: 0.25,
        kernel: wendland as i32,
        pair_sweep: gather as i32,
        fluid_blocks: vec![Rect { x0: 0.0, y0: 0.0, x1: 1.0, y1: 2.0 }],
        wall_blocks: walls,
        domain: Some(Rect { x0: -0.2, y0: -0.2, x1: 4.2, y1: 4.0 }),
        ..Default::default()
    };
    let mut s = wcsph::FluidSolver::new(cfg).unwrap();
    if warm > 0.0 {
        s.advance(0.0, warm, None).unwrap();
    }
    let dt = s.stable_dt();
    let t0 = std::time::Instant::now();
    let (_, _, st) = s.advance(warm, dt * steps as f64, None).unwrap();
    let wall = t0.elapsed().as_secs_f64();
    let n = s.parts.n_fluid;
    let [ff, fd] = s.pair_counts();
    println!(
        "particles {n} (+{} wall), steps {}, wall {wall:.3} s, {:.3e} fluid particle-steps/s, {:.1} us/step; pairs {ff} fluid-fluid + {fd} fluid-wall ({:.2} neighbours per fluid particle)",
        s.parts.n_wall,
        st.substeps,
        n as f64 * st.substeps as f64 / wall,
        wall / st.substeps as f64 * 1e6,
        (2 * ff + fd) as f64 / n as f64
    );
}
