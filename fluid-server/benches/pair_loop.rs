//! The floor of a fluid step: the bare pair loop on the dam-break layout (a
//! 1 x 2 m column at dp = 0.01, 20 000 particles, cell-ordered): for each pair
//! the kernel gradient, continuity and momentum with artificial viscosity, in
//! one gather pass per particle. No neighbour build, no integration, no walls.
//! `cargo bench -p fluid-server --bench pair_loop`; compare its time per
//! particle with the full step of `--example fluid_step`.
mod floor;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use floor::{bare_pair_loop, layout};
use sph::{Kernel, KernelKind};

fn bench(c: &mut Criterion) {
    let dp = 0.01;
    for (name, kind) in [("gaussian", KernelKind::Gaussian), ("wendland_c2", KernelKind::WendlandC2)] {
        let k = Kernel::new(kind, 1.33 * dp);
        let l = layout(&k, dp);
        let mut out = vec![[0.0; 3]; l.x.len()];
        let mut g = c.benchmark_group("bare_pair_loop");
        g.throughput(Throughput::Elements(l.x.len() as u64));
        g.bench_function(name, |b| b.iter(|| bare_pair_loop(&l, &k, &mut out)));
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
