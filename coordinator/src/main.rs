//! `cosim`: the command line of the coordinator library.

use clap::{Parser, Subcommand};
use cosim::{case, hostcpu, replay, report, run, sweep, Exit};
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "cosim", version, about = "Partitioned WC-TL SPH fluid-structure co-simulation")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a case: start the servers it needs, drive them, write outputs
    /// (OUT/summary.json among them).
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
        #[arg(long, value_enum)]
        solver: replay::Which,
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
    let code = match Cli::parse().cmd {
        Cmd::Check { case, set } => check(&case, &set),
        Cmd::Time { cmd } => time(&cmd),
        Cmd::Replay { log, solver } => match cosim::runtime().block_on(replay::replay(&log, solver)) {
            Ok(r) => {
                println!("replayed {} steps of the {} solver from {}: identical to the log, bit for bit", r.steps, solver.name(), log.display());
                if let Some(b) = r.blow_up {
                    println!("the run stopped on a {b}; the replayed solver reported the same");
                }
                0
            }
            Err(e) => fail(1, e),
        },
        Cmd::Sweep { case, out, set, repeat } => {
            let (axes, fixed): (Vec<String>, Vec<String>) = set.into_iter().partition(|s| sweep::parse_axis(s).map(|(_, v)| v.len() > 1).unwrap_or(false));
            let out = out.unwrap_or_else(|| PathBuf::from("runs").join(format!("{}_sweep", case.file_stem().unwrap_or_default().to_string_lossy())));
            match cosim::runtime().block_on(sweep::sweep(&case, &fixed, &axes, &out, repeat)) {
                Ok(rows) => i32::from(!sweep::all_ok(&rows)),
                Err(e) => fail(2, e),
            }
        }
        Cmd::Run { case, out, set, quiet } => run_cmd(&case, out, &set, quiet),
    };
    std::process::exit(code);
}

fn fail(code: i32, e: impl std::fmt::Display) -> i32 {
    eprintln!("error: {e}");
    code
}

fn check(path: &std::path::Path, set: &[String]) -> i32 {
    match case::load(path, set) {
        Ok(_) => {
            println!("{}: ok", path.display());
            0
        }
        Err(e) => fail(2, e),
    }
}

/// Exit codes: 0 ran to its end, 1 an error, 2 a bad case, 3 a blow-up, 130 interrupted.
fn run_cmd(path: &std::path::Path, out: Option<PathBuf>, set: &[String], quiet: bool) -> i32 {
    let lc = match case::load(path, set) {
        Ok(lc) => lc,
        Err(e) => return fail(2, e),
    };
    let out = out.unwrap_or_else(|| PathBuf::from("runs").join(lc.path.file_stem().unwrap_or_default()));
    match cosim::runtime().block_on(run::run_case(&lc, &out, quiet)) {
        Ok(sum) => {
            report::run(&sum, &out);
            match sum.exit {
                Exit::Completed => 0,
                Exit::BlowUp => 3,
                Exit::Interrupted => 130,
                Exit::Error => 1,
            }
        }
        Err(e) => fail(1, e),
    }
}

fn time(cmd: &[String]) -> i32 {
    let (t0, h0) = (std::time::Instant::now(), hostcpu::read());
    match std::process::Command::new(&cmd[0]).args(&cmd[1..]).status() {
        Ok(st) => {
            eprintln!("wall time: {:.3} s", t0.elapsed().as_secs_f64());
            if let Some(h) = h0.zip(hostcpu::read()).and_then(|(a, b)| hostcpu::share(&a, &b)) {
                eprintln!("{}", report::host_line(&h));
            }
            st.code().unwrap_or(1)
        }
        Err(e) => fail(2, format!("cannot run {}: {e}", cmd[0])),
    }
}
