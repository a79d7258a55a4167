//! Issue 6's three hot-loop goals in one command, as medians of repeated runs:
//! the full fluid step against its floor (the bare pair loop of
//! `benches/floor`), two threads against one, and the cost per particle-step
//! from 10 thousand to 1 million particles, on the peers' dam break.
//!
//!     cargo run --release -p fluid-server --example fluid_scaling -- [--repeat 3] [--csv fluid_scaling.csv]
//!
//! Every setting runs `--repeat` times in rounds over the whole grid (so a
//! drift of the machine's speed spreads over all settings), each run in its
//! own rayon pool of the given size. Prints a table of medians with their
//! ranges and the three goals, and writes every run to the CSV. The state
//! after each timed step must be the same bits at every thread count and in
//! every round (the repeatability standard): if not, the example says which
//! setting and exits with 1.
#[path = "../benches/floor/mod.rs"]
mod floor;

mod common;

use clap::Parser;
use sph::{Kernel, KernelKind};
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;
use wcsph::Solver as _;

#[derive(Parser)]
struct Args {
    /// Runs of each setting (in rounds over the grid).
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Particle spacings, m (0.014 / 0.01 / 0.0045 / 0.00141: 10 k / 20 k / 99 k / 1 M particles).
    #[arg(long, value_delimiter = ',', default_value = "0.014,0.01,0.0045,0.00141")]
    dp: Vec<f64>,
    /// Kernels: gaussian (the paper's, support 3h), wendland (Wendland C2, support 2h).
    #[arg(long, value_delimiter = ',', default_value = "gaussian,wendland")]
    kernels: Vec<String>,
    /// Thread counts.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Particle-steps per timed run (at least 10 steps and 10 floor passes).
    #[arg(long, default_value_t = 4.0e6)]
    work: f64,
    /// Every run, one row each.
    #[arg(long, default_value = "fluid_scaling.csv")]
    csv: PathBuf,
}

#[derive(Clone, Copy, PartialEq)]
struct Setting {
    wendland: bool,
    dp: f64,
    threads: usize,
}

struct Run {
    particles: usize,
    steps: u64,
    step_rate: f64,
    floor_rate: f64,
    state: u64,
}

fn kernel_name(wendland: bool) -> &'static str {
    if wendland {
        "wendland_c2"
    } else {
        "gaussian"
    }
}

/// FNV-1a over the bits of the fluid's state, in storage order.
fn state_hash(s: &wcsph::FluidSolver) -> u64 {
    let p = &s.parts;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in [&p.x[0], &p.x[1], &p.v[0], &p.v[1], &p.rho] {
        for x in v.iter() {
            h = (h ^ x.to_bits()).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// One timed run: a step untimed (buffers sized), then `work` particle-steps
/// of the full step, then as many of the bare pair loop on the same column.
fn run(set: Setting, work: f64) -> Result<Run, String> {
    let mut s = wcsph::FluidSolver::new(common::dam_break_config(set.dp, set.wendland, false)).map_err(|e| e.to_string())?;
    let n = s.parts.n_fluid;
    let dt0 = s.stable_dt();
    s.advance(0.0, dt0, None).map_err(|e| e.to_string())?;
    let steps = (work / n as f64).ceil().max(10.0);
    let span = s.stable_dt() * steps;
    let t0 = Instant::now();
    let (_, _, st) = s.advance(dt0, span, None).map_err(|e| e.to_string())?;
    let step_wall = t0.elapsed().as_secs_f64();

    let k = Kernel::new(if set.wendland { KernelKind::WendlandC2 } else { KernelKind::Gaussian }, 1.33 * set.dp, 2);
    let l = floor::layout(&k, set.dp);
    let mut out = vec![[0.0; 3]; l.x.len()];
    floor::bare_pair_loop(&l, &k, &mut out);
    let passes = (work / l.x.len() as f64).ceil().max(10.0) as usize;
    let t0 = Instant::now();
    for _ in 0..passes {
        floor::bare_pair_loop(&l, &k, &mut out);
    }
    let floor_wall = t0.elapsed().as_secs_f64();
    std::hint::black_box(&out);
    Ok(Run { particles: n, steps: st.substeps, step_rate: n as f64 * st.substeps as f64 / step_wall, floor_rate: (l.x.len() * passes) as f64 / floor_wall, state: state_hash(&s) })
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    }
}

fn range(v: &[f64]) -> (f64, f64) {
    (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

fn main() {
    let a = Args::parse();
    if let Err(e) = main_inner(&a) {
        eprintln!("fluid_scaling: {e}");
        std::process::exit(1);
    }
}

fn main_inner(a: &Args) -> Result<(), String> {
    if a.repeat == 0 || a.dp.is_empty() || a.threads.is_empty() || a.threads.contains(&0) {
        return Err("--repeat, --dp and --threads need at least one value, and thread counts and --repeat must be at least 1".into());
    }
    if let Some(d) = a.dp.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
        return Err(format!("--dp: {d} is not a positive spacing"));
    }
    let mut kernels = Vec::new();
    for k in &a.kernels {
        kernels.push(match k.as_str() {
            "gaussian" => false,
            "wendland" | "wendland_c2" => true,
            other => return Err(format!("--kernels: unknown kernel {other:?} (gaussian, wendland)")),
        });
    }
    let pools: Vec<rayon::ThreadPool> = a.threads.iter().map(|&t| rayon::ThreadPoolBuilder::new().num_threads(t).build().map_err(|e| e.to_string())).collect::<Result<_, _>>()?;
    let settings: Vec<Setting> = kernels.iter().flat_map(|&w| a.dp.iter().flat_map(move |&dp| a.threads.iter().map(move |&threads| Setting { wendland: w, dp, threads }))).collect();
    let mut runs: Vec<Vec<Run>> = settings.iter().map(|_| Vec::new()).collect();
    let mut csv = std::fs::File::create(&a.csv).map_err(|e| format!("{}: {e}", a.csv.display()))?;
    let write_err = |e: std::io::Error| format!("{}: {e}", a.csv.display());
    writeln!(csv, "kernel,dp,particles,threads,round,steps,step_particle_steps_per_s,floor_particle_steps_per_s,state_hash").map_err(write_err)?;
    for round in 0..a.repeat {
        for (i, set) in settings.iter().enumerate() {
            let pool = &pools[a.threads.iter().position(|&t| t == set.threads).unwrap()];
            let r = pool.install(|| run(*set, a.work))?;
            eprintln!(
                "round {}/{}: {} dp {} on {} thread(s): step {:.3} M/s, floor {:.3} M/s",
                round + 1,
                a.repeat,
                kernel_name(set.wendland),
                set.dp,
                set.threads,
                r.step_rate * 1e-6,
                r.floor_rate * 1e-6
            );
            writeln!(csv, "{},{},{},{},{},{},{:.6e},{:.6e},{:016x}", kernel_name(set.wendland), set.dp, r.particles, set.threads, round + 1, r.steps, r.step_rate, r.floor_rate, r.state)
                .map_err(write_err)?;
            runs[i].push(r);
        }
    }

    println!("| kernel | dp | particles | threads | full step, M p-steps/s | floor, M p-steps/s | step cost / floor cost |");
    println!("|---|---|---|---|---|---|---|");
    let med = |i: usize, f: fn(&Run) -> f64| median(&runs[i].iter().map(f).collect::<Vec<_>>());
    for (i, set) in settings.iter().enumerate() {
        let (s_lo, s_hi) = range(&runs[i].iter().map(|r| r.step_rate).collect::<Vec<_>>());
        let (f_lo, f_hi) = range(&runs[i].iter().map(|r| r.floor_rate).collect::<Vec<_>>());
        let (s, f) = (med(i, |r| r.step_rate), med(i, |r| r.floor_rate));
        println!(
            "| {} | {} | {} | {} | {:.3} ({:.3}-{:.3}) | {:.3} ({:.3}-{:.3}) | {:.2} |",
            kernel_name(set.wendland),
            set.dp,
            runs[i][0].particles,
            set.threads,
            s * 1e-6,
            s_lo * 1e-6,
            s_hi * 1e-6,
            f * 1e-6,
            f_lo * 1e-6,
            f_hi * 1e-6,
            f / s
        );
    }
    let index = |w: bool, dp: f64, t: usize| settings.iter().position(|s| *s == Setting { wendland: w, dp, threads: t }).unwrap();
    let (t_lo, t_hi) = (*a.threads.iter().min().unwrap(), *a.threads.iter().max().unwrap());
    println!();
    let mut worst_ratio: f64 = 0.0;
    let mut worst_scaling = f64::INFINITY;
    let mut worst_spread: f64 = 0.0;
    for &w in &kernels {
        let ratios: Vec<f64> =
            a.dp.iter()
                .map(|&dp| {
                    let i = index(w, dp, t_hi);
                    med(i, |r| r.floor_rate) / med(i, |r| r.step_rate)
                })
                .collect();
        worst_ratio = ratios.iter().copied().fold(worst_ratio, f64::max);
        println!("{}: full step / floor on {t_hi} thread(s): {:.2}-{:.2} (goal <= 2)", kernel_name(w), range(&ratios).0, range(&ratios).1);
        if t_hi > t_lo {
            let sc: Vec<f64> = a.dp.iter().map(|&dp| med(index(w, dp, t_hi), |r| r.step_rate) / med(index(w, dp, t_lo), |r| r.step_rate)).collect();
            worst_scaling = sc.iter().copied().fold(worst_scaling, f64::min);
            println!("{}: full step on {t_hi} threads / on {t_lo}: {} (goal >= 1.8 for 2 / 1)", kernel_name(w), sc.iter().map(|v| format!("{v:.2}")).collect::<Vec<_>>().join(", "));
        }
        for &t in &a.threads {
            let cost: Vec<f64> = a.dp.iter().map(|&dp| 1.0 / med(index(w, dp, t), |r| r.step_rate)).collect();
            let (lo, hi) = range(&cost);
            worst_spread = worst_spread.max(hi / lo - 1.0);
            println!(
                "{}: cost per particle-step on {t} thread(s) from {} to {} particles: spread {:.1} % (goal <= 20 %)",
                kernel_name(w),
                runs[index(w, a.dp[0], t)][0].particles,
                runs[index(w, *a.dp.last().unwrap(), t)][0].particles,
                100.0 * (hi / lo - 1.0)
            );
        }
    }
    println!(
        "goals: step / floor <= 2: {}; 2 threads >= 1.8 x 1: {}; flat within 20 %: {}",
        if worst_ratio <= 2.0 { "met" } else { "not met" },
        if t_hi == t_lo {
            "not measured"
        } else if worst_scaling >= 1.8 {
            "met"
        } else {
            "not met"
        },
        if worst_spread <= 0.2 { "met" } else { "not met" }
    );
    println!("every run: {}", a.csv.display());

    // The same bits at every thread count and in every round.
    for &w in &kernels {
        for &dp in &a.dp {
            let hashes: Vec<u64> = a.threads.iter().flat_map(|&t| runs[index(w, dp, t)].iter().map(|r| r.state)).collect();
            if hashes.iter().any(|&h| h != hashes[0]) {
                return Err(format!("{} dp {dp}: the state after the timed steps differs between thread counts or rounds (not repeatable)", kernel_name(w)));
            }
        }
    }
    println!("repeatable: the same state, to the bit, at every thread count and in every round");
    Ok(())
}
