//! `cosim`: the command line of the coordinator library.

use clap::{Parser, Subcommand};
use cosim::{case, replay, report, run, sweep, Exit};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "cosim",
    version,
    about = "Partitioned WC-TL SPH fluid-structure co-simulation",
    long_about = "Partitioned WC-TL SPH fluid-structure co-simulation (He, Tofighi, Yildiz, Lei, Suleman).\n\
                  `cosim run CASE.toml` launches the fluid and solid servers a case needs (found beside this binary),\n\
                  drives the coupled steps and writes the outputs under --out. The case keys: `cosim keys` (docs/cases.md).",
    after_help = "Exit codes: 0 done, 1 an error (a server died, an output failed), 2 a bad case or command line, 3 a blow-up, 129/130/143 stopped by SIGHUP/SIGINT/SIGTERM."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a case.
    ///
    /// Starts the servers the case needs, drives them step by step, and writes
    /// under OUT the exchange log NAME.mcap, the probes NAME_probes.csv, VTK
    /// files, plots against the references and summary.json (how the run
    /// ended, its figures).
    Run {
        /// The case file (TOML; see `cosim keys`).
        #[arg(required_unless_present = "resume")]
        case: Option<PathBuf>,
        /// Go on from the checkpoint in DIR (the OUT of a run with
        /// run.checkpoint_interval that was stopped or killed), with the
        /// case and overrides it recorded.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["case", "out", "set"])]
        resume: Option<PathBuf>,
        /// Output directory (default: runs/<case file's stem>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a case key, e.g. --set fluid.dp=0.01 --set run.end_time=1
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a case over a grid of key values and tabulate error against wall time.
    ///
    /// Each --set KEY=V1,V2,... is an axis (several make a grid), KEY=V holds
    /// a key fixed. Prints particles, steps, wall time, particle-steps/s and
    /// each probe's error against its references per run; writes OUT/sweep.csv
    /// and OUT/sweep.png (error against wall time).
    Sweep {
        /// The case file.
        case: PathBuf,
        /// Output directory (default: runs/<case file's stem>_sweep; run k in run_NNN/).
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
    /// Run a case over a grid of one or two keys and map where it stays stable.
    ///
    /// Each run is classed as clean, blew up (its step, time, particle and
    /// solver), penetrated (fluid inside the solid), drifted (the fluid past
    /// --drift-mach of its sound speed, or 0.1 % of it removed as escaped) or
    /// failed; prints a table and writes OUT/stress.csv and the map
    /// OUT/stress_map.png.
    Stress {
        /// The case file.
        case: PathBuf,
        /// Output directory (default: runs/<case file's stem>_stress; run k in run_NNN/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// KEY=V1,V2,... (an axis: one or two) or KEY=V (fixed)
        #[arg(long = "set", value_name = "KEY=V1,V2,...")]
        set: Vec<String>,
        /// A run whose fluid passed this fraction of its sound speed drifted
        /// (raise it for a case fast by its physics, as the obstacle's impact).
        #[arg(long, default_value_t = cosim::stress::DRIFT_MACH)]
        drift_mach: f64,
    },
    /// Re-drive one solver from a run's log and check it reproduces the log.
    ///
    /// Starts a fresh server of the solver, feeds it its partner's logged
    /// data and checks every answer against the log bit for bit; names the
    /// first step that differs (needs a log of every step, run.log_every = 1).
    Replay {
        /// The run's NAME.mcap.
        log: PathBuf,
        /// Which solver to start and re-drive.
        #[arg(long, value_enum)]
        solver: replay::Which,
        /// Stop at the start of this coupled step (the state the step before
        /// left; `cosim log steps` numbers them).
        #[arg(long, value_name = "STEP", conflicts_with = "at_time")]
        until: Option<u64>,
        /// Stop at the start of the first step at or after this time, s.
        #[arg(long, value_name = "T")]
        at_time: Option<f64>,
        /// Write the solver's state where it stops (VTK, every particle and
        /// field) and the interface data of that step (CSV) into DIR.
        #[arg(long, value_name = "DIR")]
        dump: Option<PathBuf>,
        /// With --dump, also write every N-th step on the way.
        #[arg(long, value_name = "N", requires = "dump")]
        dump_every: Option<u64>,
    },
    /// Inspect a run log: what made it, its steps, where two logs part.
    #[command(subcommand)]
    Log(LogCmd),
    /// Validate a case without starting a solver.
    ///
    /// Checks every key's type and range, the geometry inside the domain and
    /// the reference files; exits 2 naming the file, the key and the reason.
    Check {
        case: PathBuf,
        /// Override a case key, as for `run`.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Print the reference of every case key (docs/cases.md).
    ///
    /// Each key's type, default, unit, range, place in the paper and role,
    /// as Markdown.
    Keys,
    /// Check a solver against the contract: a pass/fail table.
    ///
    /// Health and reflection, Describe, Advance before Configure, refusals
    /// (INVALID_ARGUMENT naming the field), lengths and finiteness of every
    /// answer, a constant coupling set, rest under no load, a known answer (a
    /// cantilever under a tip load against beam theory; the fluid's
    /// hydrostatic pressure), determinism, stream and unary alike, Snapshot,
    /// Shutdown. `cosim conformance solid -- python3 my_solver.py --port 0`;
    /// with no command, the built-in server. Exits 1 if a check fails.
    Conformance {
        /// The side of the contract the solver serves.
        side: ConformanceSide,
        /// Attach to a running solver at host:port instead of launching one.
        #[arg(long, conflicts_with = "command")]
        address: Option<String>,
        /// The command that launches the solver (after `--`); it must print
        /// `LISTENING host:port`.
        #[arg(last = true)]
        command: Vec<String>,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ConformanceSide {
    Solid,
    Fluid,
}

#[derive(Subcommand)]
enum LogCmd {
    /// What made the log (case, configuration, code version, command line,
    /// solvers), its steps and time span, its topics, and whether it is
    /// complete or cut off (a killed run: what is readable is recovered).
    Info { log: PathBuf },
    /// A row per step: t, dt, substeps, kinetic energy, momentum, largest
    /// speeds, interface pressure and load, penetrations, escapes, NaNs.
    Steps {
        log: PathBuf,
        /// From this simulated time, s.
        #[arg(long, default_value_t = 0.0)]
        from: f64,
        /// Up to this simulated time, s.
        #[arg(long, default_value_t = f64::INFINITY)]
        to: f64,
        /// Only the first step where COND holds: nan, penetration, escape,
        /// blow-up, or COLUMN>VALUE / COLUMN<VALUE (a column of --csv; VALUE
        /// a number or a multiple of the fluid's sound speed, e.g.
        /// 'fluid_v_max>0.1c_f').
        #[arg(long, value_name = "COND")]
        first: Option<String>,
        /// Write the rows as CSV to FILE instead of a table.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
    },
    /// The first step where two runs' exchanges differ (topic, field,
    /// particle, by how much in ULPs and relative), and the per-step
    /// divergence as CSV and PNG.
    Diff {
        a: PathBuf,
        b: PathBuf,
        /// Directory for divergence.csv and divergence.png.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() {
    let code = match Cli::parse().cmd {
        Cmd::Check { case, set } => check(&case, &set),
        Cmd::Log(cmd) => log_cmd(cmd),
        Cmd::Conformance { side, address, command } => {
            use cosim::conformance::{self, Target};
            let target = match (address, command.is_empty()) {
                (Some(a), _) => Some(Target::Address(a)),
                (None, false) => Some(Target::Command(command)),
                (None, true) => None,
            };
            let report = cosim::runtime().block_on(async {
                match side {
                    ConformanceSide::Solid => conformance::solid(target.as_ref()).await,
                    ConformanceSide::Fluid => conformance::fluid(target.as_ref()).await,
                }
            });
            print!("{}", report.table());
            if report.passed() {
                0
            } else {
                1
            }
        }
        Cmd::Keys => {
            print!("{}", case::keys::markdown());
            0
        }
        Cmd::Replay { log, solver, until, at_time, dump, dump_every } => match cosim::runtime().block_on(replay::replay(&log, solver, &replay::Stop { until, at_time, dump, dump_every })) {
            Ok(r) => {
                println!("replayed {} steps of the {} solver from {}: identical to the log, bit for bit", r.steps, solver.name(), log.display());
                if let Some((step, t)) = r.stopped {
                    println!("stopped at the start of step {step} (t = {t} s)");
                }
                for f in &r.dumped {
                    println!("wrote {}", f.display());
                }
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
        Cmd::Stress { case, out, set, drift_mach } => {
            let (axes, fixed): (Vec<String>, Vec<String>) = set.into_iter().partition(|s| sweep::parse_axis(s).map(|(_, v)| v.len() > 1).unwrap_or(false));
            let out = out.unwrap_or_else(|| PathBuf::from("runs").join(format!("{}_stress", case.file_stem().unwrap_or_default().to_string_lossy())));
            match cosim::runtime().block_on(cosim::stress::stress(&case, &fixed, &axes, &out, drift_mach)) {
                Ok(cells) => {
                    println!("{}", cosim::stress::table(&cells));
                    println!("wrote {} and {}", out.join("stress.csv").display(), out.join("stress_map.png").display());
                    0
                }
                Err(e) => fail(2, e),
            }
        }
        Cmd::Run { case, out, set, quiet, resume } => run_cmd(case.as_deref(), out, &set, quiet, resume),
    };
    std::process::exit(code);
}

/// Exit codes: 0 done (`diff`: no difference; `steps --first`: found), 1
/// otherwise, 2 an unreadable log or bad option.
fn log_cmd(cmd: LogCmd) -> i32 {
    use cosim::log::{diff, info, read::LogSteps, steps};
    match cmd {
        LogCmd::Info { log } => match info::info(&log) {
            Ok(i) => {
                print!("{}", i.text);
                i32::from(!i.complete)
            }
            Err(e) => fail(2, e),
        },
        LogCmd::Steps { log, from, to, first, csv } => {
            let run = || -> Result<i32, String> {
                let mut st = LogSteps::open(&log)?;
                let first = first.as_deref().map(|c| steps::Condition::parse(c, steps::sound_speed(&st))).transpose()?;
                let looking = first.is_some();
                let sel = steps::Select { from, to, first };
                let (shown, read) = match &csv {
                    Some(path) => {
                        let err = |e: std::io::Error| format!("{}: {e}", path.display());
                        let mut f = std::io::BufWriter::new(cosim::files::create(path)?);
                        use std::io::Write;
                        writeln!(f, "{}", steps::COLUMNS.join(",")).map_err(err)?;
                        let r = steps::rows(&mut st, &sel, |r| writeln!(f, "{}", r.csv()).map_err(err))?;
                        f.flush().map_err(err)?;
                        r
                    }
                    None => {
                        println!("{}", steps::text_header());
                        steps::rows(&mut st, &sel, |r| {
                            println!("{}", r.text());
                            Ok(())
                        })?
                    }
                };
                if let cosim::log::read::End::Cut(e) = &st.end {
                    eprintln!("note: the log is cut off after {read} whole steps ({e})");
                }
                if looking && shown == 0 {
                    eprintln!("no step of the {read} read meets the condition");
                    return Ok(1);
                }
                Ok(0)
            };
            run().unwrap_or_else(|e| fail(2, e))
        }
        LogCmd::Diff { a, b, out } => match diff::diff(&a, &b) {
            Ok(d) => {
                println!("compared {} steps", d.steps_compared);
                if d.skipped > 0 {
                    println!("skipped {} steps before the later log's first (a resumed run's)", d.skipped);
                }
                if d.extra != (0, 0) {
                    println!("steps past the other's end: {} in {}, {} in {}", d.extra.0, a.display(), d.extra.1, b.display());
                }
                match &d.first {
                    None => println!("no difference: every exchanged value is the same to the bit"),
                    Some(f) => {
                        println!("first difference: {f}");
                        let worst = d.curve.iter().fold(0.0f64, |m, c| m.max(c.kinematics).max(c.loads));
                        println!("largest relative difference over the run: {worst:.3e}");
                    }
                }
                if let Some(out) = out {
                    let r = std::fs::create_dir_all(&out)
                        .map_err(|e| format!("{}: {e}", out.display()))
                        .and_then(|_| diff::write_csv(&out.join("divergence.csv"), &d.curve))
                        .and_then(|_| diff::plot(&out.join("divergence.png"), &format!("{} against {}", a.display(), b.display()), &d.curve));
                    if let Err(e) = r {
                        return fail(2, e);
                    }
                    println!("divergence curve: {}/divergence.csv, {}/divergence.png", out.display(), out.display());
                }
                i32::from(d.first.is_some() || d.extra != (0, 0))
            }
            Err(e) => fail(2, e),
        },
    }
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

/// Exit codes: 0 ran to its end, 1 an error, 2 a bad case, 3 a blow-up, 128 + the signal that stopped it.
fn run_cmd(path: Option<&std::path::Path>, out: Option<PathBuf>, set: &[String], quiet: bool, resume: Option<PathBuf>) -> i32 {
    let (lc, out, checkpoint) = match (path, resume) {
        (_, Some(dir)) => match cosim::checkpoint::read(&dir) {
            Ok((ck, lc)) => (lc, dir, Some(ck)),
            Err(e) => return fail(2, e),
        },
        (Some(path), None) => match case::load(path, set) {
            Ok(lc) => {
                let out = out.unwrap_or_else(|| PathBuf::from("runs").join(lc.path.file_stem().unwrap_or_default()));
                (lc, out, None)
            }
            Err(e) => return fail(2, e),
        },
        (None, None) => return fail(2, "a case file or --resume DIR"),
    };
    match cosim::runtime().block_on(run::run_case(&lc, &out, quiet, checkpoint)) {
        Ok(sum) => {
            report::run(&sum, &out);
            match sum.exit {
                Exit::Completed => 0,
                Exit::BlowUp => 3,
                Exit::Interrupted => match sum.signal.as_deref() {
                    Some("SIGHUP") => 129,
                    Some("SIGTERM") => 143,
                    _ => 130,
                },
                Exit::Error => 1,
                Exit::Refused => 2,
            }
        }
        Err(e) => fail(1, e),
    }
}
