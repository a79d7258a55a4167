//! The 3-D fluid's speed and memory on DualSPHysics's own 3-D dam break
//! (examples/main/01_DamBreak: a 0.4 x 0.67 x 0.3 m column in a 1.6 x 0.67
//! x 0.4 m open tank, here without its building), with the kernel the 3-D
//! cases ship (Wendland C2, h = 1.33 dp, the gradient correction and
//! delta-SPH), at spacings that give the fluid particle counts asked:
//!
//!     cargo run --release -p fluid-server --example fluid_scaling_3d -- [--particles 100000,300000,1000000] [--steps 20] [--csv fluid_scaling_3d.csv]
//!
//! Each size runs in a process of its own (this binary again, `--one N`),
//! so that its peak resident memory (VmHWM) is its own: one step untimed
//! (every buffer sized), then `--steps` steps timed. The floor beside it is
//! the bare 3-D pair loop (kernel gradient, continuity and momentum with
//! artificial viscosity, one gather pass per particle over the same cell
//! grid) on the fluid's positions after the run. Prints a table, writes the CSV.
use clap::Parser;
use cosim_proto::{FluidConfig, Kernel as PKernel, Rect};
use rayon::prelude::*;
use std::io::Write;
use std::time::Instant;
use wcsph::Solver as _;

#[derive(Parser)]
struct Args {
    /// Fluid particle counts to size the spacing for.
    #[arg(long, value_delimiter = ',', default_value = "100000,300000,1000000")]
    particles: Vec<f64>,
    /// Timed steps per size.
    #[arg(long, default_value_t = 20)]
    steps: u64,
    #[arg(long, default_value = "fluid_scaling_3d.csv")]
    csv: std::path::PathBuf,
    /// Run one size in this process and print its row (the driver's child).
    #[arg(long)]
    one: Option<f64>,
}

fn bx(lo: [f64; 3], hi: [f64; 3]) -> Rect {
    Rect { x0: lo[0], y0: lo[1], z0: lo[2], x1: hi[0], y1: hi[1], z1: hi[2] }
}

/// The dam break at spacing dp: its walls three layers thick (Wendland's
/// support 2.66 dp), as `cases/dam_break_3d_tall_structure.toml` has them.
fn config(dp: f64) -> FluidConfig {
    let t = sph::wall_layers(2.0 * 1.33 * dp, dp) as f64 * dp;
    let (w, b, h) = (1.6, 0.67, 0.4);
    FluidConfig {
        contract_version: cosim_proto::CONTRACT_VERSION,
        dimension: 3,
        dp,
        h_factor: 1.33,
        rho0: 1000.0,
        gravity_z: -9.81,
        depth: 0.3,
        sound_speed_factor: 20.0,
        alpha: 0.1,
        gamma: 7.0,
        cfl: 0.8,
        kernel: PKernel::WendlandC2 as i32,
        kernel_correction: true,
        density_diffusion: 0.1,
        fluid_blocks: vec![bx([0.0; 3], [0.4, 0.67, 0.3])],
        wall_blocks: vec![
            bx([-t, -t, -t], [w + t, b + t, 0.0]),
            bx([-t, -t, 0.0], [0.0, b + t, h]),
            bx([w, -t, 0.0], [w + t, b + t, h]),
            bx([0.0, -t, 0.0], [w, 0.0, h]),
            bx([0.0, b, 0.0], [w, b + t, h]),
        ],
        domain: Some(bx([-0.1, -0.1, -0.1], [1.7, 0.77, 1.0])),
        ..Default::default()
    }
}

/// Peak resident memory of this process, bytes (Linux's VmHWM).
fn peak_rss() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)).and_then(|k| k.parse::<u64>().ok()).map_or(0, |k| k * 1024)
}

/// The bare pair loop over the fluid's cell grid: per particle, sum over
/// its neighbours of the kernel gradient's continuity and momentum terms
/// with artificial viscosity. Returns passes' particle-steps per second.
fn floor_rate(x: &[Vec<f64>; 3], v: &[Vec<f64>; 3], rho: &[f64], p: &[f64], dp: f64, passes: usize) -> f64 {
    let n = rho.len();
    let k = sph::Kernel::new(sph::KernelKind::WendlandC2, 1.33 * dp, 3);
    let s = k.support();
    let pos: [&[f64]; 3] = [&x[0], &x[1], &x[2]];
    let mut grid = sph::CellGrid::<3>::with_span([-0.1 - s; 3], [1.7 + s, 0.77 + s, 1.0 + s], s, 2);
    grid.rebuild(pos);
    let (m, h, c, alpha) = (1000.0 * dp * dp * dp, k.h, 34.3, 0.1);
    let r2max = s * s;
    let mut out = vec![[0.0f64; 4]; n];
    let pass = |out: &mut Vec<[f64; 4]>| {
        out.par_iter_mut().enumerate().with_min_len(512).for_each(|(i, o)| {
            let xi = [x[0][i], x[1][i], x[2][i]];
            let vi = [v[0][i], v[1][i], v[2][i]];
            let pi = p[i] / (rho[i] * rho[i]);
            let mut acc = [0.0; 4];
            grid.for_each_neighbour(xi, r2max, pos, |j, d, r2| {
                if j == i {
                    return;
                }
                let gf = k.grad_factor_r2(r2);
                let vr = (vi[0] - v[0][j]) * d[0] + (vi[1] - v[1][j]) * d[1] + (vi[2] - v[2][j]) * d[2];
                acc[0] += m / rho[j] * gf * vr;
                let pij = -alpha * h * c * vr.min(0.0) / ((r2 + 0.01 * h * h) * 0.5 * (rho[i] + rho[j]));
                let s = m * (pi + p[j] / (rho[j] * rho[j]) + pij) * gf;
                for a in 0..3 {
                    acc[a + 1] -= s * d[a];
                }
            });
            *o = acc;
        });
    };
    pass(&mut out);
    let t0 = Instant::now();
    for _ in 0..passes {
        pass(&mut out);
    }
    std::hint::black_box(&out);
    (n * passes) as f64 / t0.elapsed().as_secs_f64()
}

fn one(target: f64, steps: u64) -> Result<String, String> {
    let dp = (0.4 * 0.67 * 0.3 / target).cbrt();
    let mut s = wcsph::Fluid::<3>::new(config(dp)).map_err(|e| e.to_string())?;
    let (nf, nw) = (s.parts.n_fluid, s.parts.n_wall);
    let dt0 = s.stable_dt();
    s.advance(0.0, dt0, None).map_err(|e| e.to_string())?;
    let mut t = dt0;
    let t0 = Instant::now();
    for _ in 0..steps {
        let dt = s.stable_dt();
        let (_, _, st) = s.advance(t, dt, None).map_err(|e| e.to_string())?;
        if let Some(b) = st.blow_up {
            return Err(b.reason);
        }
        t += dt;
    }
    let wall = t0.elapsed().as_secs_f64();
    let rss = peak_rss();
    let p = &s.parts;
    let floor = floor_rate(&p.x.clone().map(|c| c[..nf].to_vec()), &p.v.clone().map(|c| c[..nf].to_vec()), &p.rho[..nf], &p.p[..nf], dp, 5);
    let rate = nf as f64 * steps as f64 / wall;
    let [ff, fd] = s.pair_counts();
    Ok(format!("{dp:.5},{nf},{nw},{:.1},{:.3},{:.4e},{:.4e},{:.3},{rss},{:.1}", 2.0 * ff as f64 / nf as f64 + fd as f64 / nf as f64, wall / steps as f64, rate, floor, rate / floor, rss as f64 / nf as f64))
}

fn main() {
    let a = Args::parse();
    if let Some(n) = a.one {
        match one(n, a.steps) {
            Ok(row) => println!("{row}"),
            Err(e) => {
                eprintln!("error: {e}");
                std::process::exit(1);
            }
        }
        return;
    }
    let header = "dp,fluid,wall,neighbours,s_per_step,particle_steps_per_s,floor_per_s,share_of_floor,peak_rss_bytes,bytes_per_fluid_particle";
    let mut csv = vec![header.to_string()];
    println!("| dp [m] | fluid | wall | neighbours | s/step | M particle-steps/s | bare pair loop [M/s] | of the floor | peak RSS [MB] | B / fluid particle |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    let me = std::env::current_exe().expect("this example's path");
    for &n in &a.particles {
        let o = std::process::Command::new(&me).args(["--one", &n.to_string(), "--steps", &a.steps.to_string()]).output().expect("the example runs");
        let row = String::from_utf8_lossy(&o.stdout).trim().to_string();
        if !o.status.success() || row.is_empty() {
            eprintln!("{n} particles: {}", String::from_utf8_lossy(&o.stderr));
            std::process::exit(1);
        }
        let c: Vec<&str> = row.split(',').collect();
        let f = |k: usize| c[k].parse::<f64>().unwrap_or(f64::NAN);
        println!("| {} | {} | {} | {} | {:.3} | {:.3} | {:.3} | {:.0} % | {:.0} | {:.0} |", c[0], c[1], c[2], c[3], f(4), f(5) / 1e6, f(6) / 1e6, 100.0 * f(7), f(8) / 1e6, f(9));
        csv.push(row);
    }
    let mut file = std::fs::File::create(&a.csv).expect("the CSV can be written");
    writeln!(file, "{}", csv.join("\n")).expect("the CSV is written");
    println!("CSV: {}", a.csv.display());
}
