//! `cosim`: the coordinator of the partitioned WCSPH/TLSPH co-simulation.

mod case;
mod hostcpu;
mod launch;
mod lockstep;
mod log;
mod output;
mod replay;
mod run;
mod sweep;
mod wire;

use clap::{Parser, Subcommand};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "cosim", version, about = "Partitioned WC-TL SPH fluid-structure co-simulation")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a case: start the servers it needs, drive them, write outputs.
    Run {
        case: PathBuf,
        /// Output directory (default: runs/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case key, e.g. --set fluid.dp=0.01 --set run.end_time=1
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a case over values of keys: --set KEY=V1,V2,... (several --set make a grid).
    /// Prints a table, writes OUT/sweep.csv and OUT/sweep.png (error against wall time).
    Sweep {
        case: PathBuf,
        #[arg(long)]
        out: Option<PathBuf>,
        /// KEY=V1,V2,... (an axis) or KEY=V (fixed)
        #[arg(long = "set", value_name = "KEY=V1,V2,...")]
        set: Vec<String>,
        /// Run every setting N times (N rounds over the grid): the table gives
        /// the median wall time and its range, and checks the repeats are the
        /// same run to the bit (OUT/sweep_runs.csv lists every run).
        #[arg(long, default_value_t = 1, value_name = "N")]
        repeat: usize,
    },
    /// Re-drive one solver alone from a run log and check it reproduces the
    /// logged exchanges bit for bit (needs run.log_every = 1).
    Replay {
        log: PathBuf,
        /// fluid or solid
        #[arg(long)]
        solver: String,
    },
    /// Run any command (a benchmark, another solver) and print its wall time
    /// and the machine's CPU shares over it, busy and stolen by the
    /// hypervisor, as `cosim run` does for a case: cosim time -- CMD ARGS...
    Time {
        #[arg(required = true, trailing_var_arg = true, allow_hyphen_values = true, value_name = "CMD")]
        cmd: Vec<String>,
    },
    /// Parse and validate a case without running it.
    Check {
        case: PathBuf,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

fn main() {
    let cli = Cli::parse();
    let code = match cli.cmd {
        Cmd::Check { case, set } => match case::load(&case, &set) {
            Ok(lc) => {
                for w in case::warnings(&lc) {
                    eprintln!("warning: {w}");
                }
                println!("{}: ok", case.display());
                0
            }
            Err(e) => {
                eprintln!("error: {e}");
                2
            }
        },
        Cmd::Time { cmd } => {
            let (t0, h0) = (std::time::Instant::now(), hostcpu::read());
            match std::process::Command::new(&cmd[0]).args(&cmd[1..]).status() {
                Ok(st) => {
                    let wall = t0.elapsed().as_secs_f64();
                    let host = h0.zip(hostcpu::read()).and_then(|(a, b)| hostcpu::share(&a, &b));
                    eprintln!("wall time: {wall:.3} s");
                    if let Some(h) = host {
                        eprintln!("{}", host_line(&h));
                    }
                    st.code().unwrap_or(1)
                }
                Err(e) => {
                    eprintln!("error: cannot run {}: {e}", cmd[0]);
                    2
                }
            }
        }
        Cmd::Replay { log, solver } => {
            let rt = runtime();
            match rt.block_on(replay::replay(&log, &solver)) {
                Ok(r) => {
                    println!("replayed {} steps of the {solver} solver from {}: identical to the log, bit for bit", r.steps, log.display());
                    if let Some(b) = r.blow_up {
                        println!("the run stopped on a {b}; the replayed solver reported the same");
                    }
                    0
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    1
                }
            }
        }
        Cmd::Sweep { case, out, set, repeat } => {
            let (axes, fixed): (Vec<String>, Vec<String>) = set.into_iter().partition(|s| sweep::parse_axis(s).map(|(_, v)| v.len() > 1).unwrap_or(false));
            let out = out.unwrap_or_else(|| PathBuf::from("runs").join(format!("{}_sweep", case.file_stem().unwrap_or_default().to_string_lossy())));
            let rt = runtime();
            match rt.block_on(sweep::sweep(&case, &fixed, &axes, &out, repeat)) {
                Ok(rows) => {
                    for r in rows.iter().filter(|r| r.repeatable == Some(false)) {
                        eprintln!("error: {}: the {} repeats are not the same run (steps or probe values differ)", r.settings.join(" "), r.walls.len());
                    }
                    if rows.iter().all(|r| r.summary.is_ok() && r.repeatable != Some(false)) {
                        0
                    } else {
                        1
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    2
                }
            }
        }
        Cmd::Run { case, out, set, quiet } => {
            let lc = match case::load(&case, &set) {
                Ok(lc) => lc,
                Err(e) => {
                    eprintln!("error: {e}");
                    std::process::exit(2);
                }
            };
            for w in case::warnings(&lc) {
                eprintln!("warning: {w}");
            }
            let out = out.unwrap_or_else(|| PathBuf::from("runs").join(lc.path.file_stem().unwrap_or_default()));
            let rt = runtime();
            match rt.block_on(run::run_case(&lc, &out, quiet)) {
                Ok(sum) => {
                    report(&sum, &out);
                    // The probes' own targets (expect, expect_period, expect_amplitude).
                    for (what, err) in sweep::target_errors(&lc, &sum) {
                        println!("probe {what}: error {:.2} %", 100.0 * err);
                    }
                    if sum.blow_up.is_some() {
                        3
                    } else {
                        0
                    }
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    1
                }
            }
        }
    };
    std::process::exit(code);
}

/// The `host:` line of `cosim run` and `cosim time`.
fn host_line(h: &hostcpu::HostShare) -> String {
    format!(
        "host: {:.1} % of the machine's CPU time busy, {:.1} % stolen by the hypervisor over the run (/proc/stat){}",
        100.0 * h.busy,
        100.0 * h.steal,
        if h.steal > 0.02 { ": the wall time overstates the run's cost" } else { "" }
    )
}

fn report(s: &run::RunSummary, out: &std::path::Path) {
    let steps = s.fluid_substeps.max(s.solid_substeps);
    let ps = (s.fluid_particles as f64 * s.fluid_substeps as f64 + s.solid_particles as f64 * s.solid_substeps as f64) / s.wall_seconds.max(1e-9);
    println!("particles: fluid {} + wall {} + solid {}", s.fluid_particles, s.wall_particles, s.solid_particles);
    if s.fluid_particles > 0 && s.solid_particles > 0 {
        println!("coupling set: {} of the {} solid particles exchanged each step (those within the fluid kernel's reach of the surface)", s.coupling_particles, s.solid_particles);
    }
    println!("steps: {} coupled, {} fluid substeps, {} solid substeps", s.coupled_steps, s.fluid_substeps, s.solid_substeps);
    println!("wall time: {:.3} s ({:.0} steps/s, {:.3e} particle-steps/s)", s.wall_seconds, steps as f64 / s.wall_seconds.max(1e-9), ps);
    println!(
        "solver compute: fluid {:.3} s, solid {:.3} s; coordination {:.3} s ({:.2} % of the {:.3} s stepping loop, {:.0} us per step)",
        s.fluid_compute,
        s.solid_compute,
        s.coordination_seconds(),
        100.0 * s.coordination_seconds() / s.loop_seconds.max(1e-9),
        s.loop_seconds,
        1e6 * s.coordination_seconds() / s.coupled_steps.max(1) as f64
    );
    if s.fluid_advance_rpc > 0.0 && s.solid_advance_rpc > 0.0 {
        let n = s.coupled_steps as f64;
        println!(
            "advance round trips beyond compute: fluid {:.0} us ({}), solid {:.0} us ({}) per step; the rest of the loop (kinematics copies, logging, probes, outputs) {:.0} us",
            1e6 * (s.fluid_advance_rpc - s.fluid_compute).max(0.0) / n,
            if s.fluid_streamed { "stream" } else { "unary" },
            1e6 * (s.solid_advance_rpc - s.solid_compute).max(0.0) / n,
            if s.solid_streamed { "stream" } else { "unary" },
            1e6 * (s.loop_seconds - s.fluid_advance_rpc - s.solid_advance_rpc).max(0.0) / n
        );
    }
    if s.probe_times.len() > 1 {
        println!("probe rows: {}; Snapshot calls: fluid {}, solid {} (the other probe rows came with the Advance answers)", s.probe_times.len(), s.fluid_snapshots, s.solid_snapshots);
    }
    if let Some(h) = s.host {
        println!("{}", host_line(&h));
    }
    if let Some(c) = s.coordinator_cpu {
        println!("cosim's own CPU over the loop: {c:.2} s ({:.1} % of its wall time; the loop, the log's and the VTK files' threads)", 100.0 * c / s.loop_seconds.max(1e-9));
    }
    if s.coupled_steps > 0 && s.log_bytes > 0 {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
        let cpu =
            s.log_writer_cpu.map(|c| format!("; writer thread CPU {c:.3} s, {:.2} % of the machine's {cores} cores over the loop", 100.0 * c / (cores * s.loop_seconds.max(1e-9)))).unwrap_or_default();
        println!("log: {} messages, {} bytes queued ({:.1} bytes/step){cpu}", s.log_messages, s.log_bytes, s.log_bytes as f64 / s.coupled_steps as f64);
    }
    for c in &s.comparisons {
        println!(
            "probe {} vs {}: peak {:.5} at t = {:.4} (reference {:.5} at {:.4}, {:+.2} %), RMS difference {:.5} ({:.1} % of reference peak)",
            c.probe,
            c.reference,
            c.peak,
            c.t_peak,
            c.peak_ref,
            c.t_peak_ref,
            100.0 * (c.peak - c.peak_ref) / c.peak_ref.abs().max(1e-300),
            c.rms,
            100.0 * c.rms / c.peak_ref.abs().max(1e-300)
        );
    }
    for b in &s.bands {
        let misses: Vec<String> = b
            .misses
            .iter()
            .map(|(t, lag)| match lag {
                Some(d) => format!("{t:.4} (ours {:.1} ms {})", 1e3 * d.abs(), if *d > 0.0 { "later" } else { "earlier" }),
                None => format!("{t:.4} (ours not within 20 ms)"),
            })
            .collect();
        let misses = if misses.is_empty() { String::new() } else { format!("; misses at {}", misses.join(", ")) };
        println!(
            "probe {} in the band of its {} references (+-{}) at {} of {} reference times to t = {:.4} (the peak of their mean, {:.5}){misses}",
            b.probe, b.references, b.tolerance, b.inside, b.of, b.t_peak_ref, b.peak_ref
        );
    }
    if s.escaped > 0 {
        println!("fluid particles removed for leaving the domain: {} ({:.6e} kg/m)", s.escaped, s.escaped_mass);
    }
    if s.penetration_steps > 0 {
        println!("fluid inside the solid at the end of {} of {} coupled steps", s.penetration_steps, s.coupled_steps);
    }
    println!("outputs in {}", out.display());
    if let Some(b) = &s.blow_up {
        eprintln!("error: run stopped: {b}");
    }
}

/// The coordinator's runtime: one thread. Its loop is sequential (one RPC at a
/// time, then the log), so a reply wakes the thread that waits for it directly
/// instead of a runtime worker handing it over.
fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread().enable_all().build().expect("tokio runtime")
}
