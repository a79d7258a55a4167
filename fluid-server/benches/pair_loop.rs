//! The floor of a fluid step: the bare pair loop on the dam-break layout (a
//! 1 x 2 m column at dp = 0.01, 20 000 particles, cell-ordered): for each pair
//! the kernel gradient, continuity and momentum with artificial viscosity, in
//! one gather pass per particle. No neighbour build, no integration, no walls.
//! `cargo bench -p fluid-server --bench pair_loop` prints, per kernel, the
//! median of 30 timed passes (after 5 to warm up) in particle-steps per
//! second; `--example fluid_scaling` sets it against the full step.
mod floor;

use floor::{bare_pair_loop, layout};
use sph::{Kernel, KernelKind};

fn main() {
    let dp = 0.01;
    println!("| kernel | particles | median pass [ms] | M particle-steps/s |");
    println!("|---|---|---|---|");
    for (name, kind) in [("gaussian", KernelKind::Gaussian), ("wendland_c2", KernelKind::WendlandC2)] {
        let k = Kernel::new(kind, 1.33 * dp, 2);
        let l = layout(&k, dp);
        let mut out = vec![[0.0; 3]; l.x.len()];
        for _ in 0..5 {
            bare_pair_loop(&l, &k, &mut out);
        }
        let mut times: Vec<f64> = (0..30)
            .map(|_| {
                let t0 = std::time::Instant::now();
                bare_pair_loop(&l, &k, &mut out);
                std::hint::black_box(&out);
                t0.elapsed().as_secs_f64()
            })
            .collect();
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!("| {name} | {} | {:.3} | {:.3} |", l.x.len(), median * 1e3, l.x.len() as f64 / median / 1e6);
    }
}
