//! Cost of a full fluid step on the peers' dam break (a 1 x 2 m column in a
//! 4 m tank): `cargo run --release -p fluid-server --example fluid_step -- DP STEPS [wendland] [gather] [corrected]`.
//! Prints particles, steps, wall time and particle-steps per second.
mod common;

use wcsph::Solver as _;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dp: f64 = args.get(1).map(|v| v.parse().unwrap()).unwrap_or(0.01);
    let steps: usize = args.get(2).map(|v| v.parse().unwrap()).unwrap_or(200);
    let wendland = args.iter().skip(3).any(|v| v == "wendland");
    // "gather": each particle over all its neighbours (default: the symmetric sweep).
    let gather = args.iter().skip(3).any(|v| v == "gather");
    let warm: f64 = args.iter().skip(3).find_map(|v| v.strip_prefix("warm=")).map(|v| v.parse().unwrap()).unwrap_or(0.0);
    // "corrected": option kernel_correction.
    let corrected = args.iter().skip(3).any(|v| v == "corrected");
    let mut cfg = common::dam_break_config(dp, wendland, gather);
    cfg.kernel_correction = corrected;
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
