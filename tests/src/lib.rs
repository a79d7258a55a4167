//! Helpers for the end-to-end tests: where the built binaries are, and how to
//! run the coordinator on a case.

use cosim_proto::FluidConfig;
use std::path::PathBuf;
use std::process::{Command, Output};

/// The directory holding `cosim`, `fluid-server` and `solid-server`
/// (target/<profile>), found from this test binary's own path.
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap(); // target/<profile>/deps
    let dir = if dir.ends_with("deps") { dir.parent().unwrap() } else { dir };
    for b in ["cosim", "fluid-server", "solid-server"] {
        assert!(dir.join(b).exists(), "{} missing: build the workspace first (cargo build --release --workspace)", dir.join(b).display());
    }
    dir.to_path_buf()
}

pub fn cosim() -> Command {
    Command::new(bin_dir().join("cosim"))
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

pub fn case(name: &str) -> PathBuf {
    repo().join("cases").join(name)
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cosim-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// The `summary.json` a run wrote in `out`.
pub fn summary(out: &std::path::Path) -> cosim::RunSummary {
    cosim::RunSummary::read(out).unwrap_or_else(|e| panic!("{e}"))
}

/// Column k (0: time) of a probe CSV's text, header skipped.
pub fn csv_column(csv: &str, k: usize) -> Vec<f64> {
    csv.lines().skip(1).map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

/// The paper's fluid scheme at spacing dp for water `depth` deep; the
/// caller adds blocks, walls and the domain.
pub fn paper_fluid(dp: f64, depth: f64) -> FluidConfig {
    FluidConfig::paper(dp, depth)
}

/// The plate case coarse and cheap: 3 rows through its 15 mm plate, with the
/// Bonet-Lok gradient (the second-order one needs more rows).
pub const COARSE_PLATE: [&str; 3] = ["fluid.dp=0.005", "solid.dp=0.005", "solid.gradient=bonet_lok"];

/// `cosim run CASE --out OUT --quiet` with each of `sets` as a `--set`.
pub fn run_case<'a>(name: &str, out: &std::path::Path, sets: impl IntoIterator<Item = &'a &'a str>) -> Output {
    let mut c = cosim();
    c.arg("run").arg(case(name)).arg("--out").arg(out).arg("--quiet");
    for s in sets {
        c.arg("--set").arg(s);
    }
    c.output().unwrap()
}

/// The plate case coarse to t = 0.01 s (a few dozen coupled steps), probes
/// and VTK every 5 ms, with each of `extra` as a `--set`.
pub fn small_coupled(out: &std::path::Path, extra: &[&str]) -> Output {
    run_case("hydrostatic_elastic_plate.toml", out, COARSE_PLATE.iter().chain(&["run.end_time=0.01", "run.output_interval=0.005", "run.probe_interval=0.005"]).chain(extra))
}

/// The plate case, coarse, for 100 s (far longer than any test waits),
/// started in the background with its output piped; returns once its log
/// holds `steps` whole steps (chunks closed: readable whatever happens next).
pub fn spawn_long_plate(out: &std::path::Path, steps: u64) -> std::process::Child {
    let child = cosim()
        .arg("run")
        .arg(case("hydrostatic_elastic_plate.toml"))
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(COARSE_PLATE.iter().flat_map(|s| ["--set", *s]))
        .args(["--set", "run.end_time=100", "--set", "run.vtk=false"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let (log, t0) = (out.join("hydrostatic_elastic_plate.mcap"), std::time::Instant::now());
    while cosim::log::info::info(&log).map(|i| i.steps).unwrap_or(0) < steps {
        assert!(t0.elapsed() < std::time::Duration::from_secs(60), "the log never held {steps} steps");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    child
}

/// Starts the built-in server `name` on a free port with `args` and, in its
/// environment, `token` (None: none, even if the test's has one); returns
/// the child and the `host:port` it announced.
pub fn start_server(name: &str, args: &[&std::ffi::OsStr], token: Option<&str>) -> (std::process::Child, String) {
    use std::io::BufRead;
    let mut c = Command::new(bin_dir().join(name));
    c.args(["--port", "0"]).args(args).stdout(std::process::Stdio::piped());
    match token {
        Some(t) => c.env("COSIM_TOKEN", t),
        None => c.env_remove("COSIM_TOKEN"),
    };
    let mut child = c.spawn().unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let addr = line.trim().strip_prefix("LISTENING ").unwrap_or_else(|| panic!("{name} announced no address: {line:?}")).to_string();
    (child, addr)
}
