//! `cosim sweep` and the `time` example: grids of runs, their table and repeats;
//! a command timed.

use cosim_tests::*;

/// `cosim sweep` over the fluid's spacing: one row per value in the printed
/// table and in sweep.csv, with the probe's error against its expected value,
/// and the error-time plot; the finer spacing has four times the particles.
/// A key no case has is refused before any run starts.
#[test]
fn sweep_writes_a_row_per_value_with_the_probe_error() {
    let out = tmp("sweep");
    let o = cosim().arg("sweep").arg(case("hydrostatic.toml")).arg("--out").arg(&out).args(["--set", "run.end_time=0.4", "--set", "run.vtk=false", "--set", "fluid.dp=0.04,0.02"]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let head: Vec<&str> = lines[0].split(',').collect();
    let col = head.iter().position(|h| h.starts_with("p_bed vs expected")).expect("p_bed error column");
    let status = head.iter().position(|h| *h == "status").expect("status column");
    let steal = head.iter().position(|h| *h == "host_steal_percent").expect("steal column");
    let fluid: Vec<u64> = lines[1..].iter().map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    assert_eq!(fluid[1], 4 * fluid[0], "{csv}");
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f[status], "ok", "{l}");
        // The machine's steal over the run, a share (empty where /proc/stat is not).
        assert!(f[steal].is_empty() || (0.0..=100.0).contains(&f[steal].parse::<f64>().unwrap()), "{l}");
        // The bed pressure within 2 % of rho g (H - y) at both spacings
        // (0.5 % measured).
        let e: f64 = f[col].parse().unwrap();
        assert!(e.is_finite() && e < 0.02, "{l}");
    }
    assert!(std::fs::metadata(out.join("sweep.png")).unwrap().len() > 1000);
}

/// A sweep with no axis is one run, its row named by the case's fixed settings.
#[test]
fn a_sweep_of_fixed_settings_is_one_row_named_by_them() {
    let one = tmp("sweep-one");
    let o = cosim().arg("sweep").arg(case("hydrostatic.toml")).arg("--out").arg(&one).args(["--set", "run.end_time=0.1", "--set", "run.vtk=false"]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(one.join("sweep.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().starts_with("\"run.end_time=0.1 run.vtk=false\""), "{csv}");
}

/// `--repeat N`: N rounds over the grid, the median wall time within the
/// repeats' range, every run listed, and the repeats the same run to the bit.
#[test]
fn sweep_repeats_are_rounds_of_the_same_runs() {
    let rep = tmp("sweep-repeat");
    let grid = ["--repeat", "3", "--set", "run.end_time=0.1", "--set", "run.vtk=false", "--set", "fluid.dp=0.04,0.03"];
    let o = cosim().arg("sweep").arg(case("hydrostatic.toml")).arg("--out").arg(&rep).args(grid).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(rep.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let head: Vec<&str> = lines[0].split(',').collect();
    let at = |name: &str| head.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name} column: {csv}"));
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        let w: f64 = f[at("wall_s")].parse().unwrap();
        let (lo, hi): (f64, f64) = (f[at("wall_min_s")].parse().unwrap(), f[at("wall_max_s")].parse().unwrap());
        assert!(lo <= w && w <= hi && lo > 0.0, "{l}");
        assert_eq!(f[at("runs")], "3", "{l}");
        assert_eq!(f[at("repeatable")], "yes", "{l}");
        assert_eq!(f[at("status")], "ok", "{l}");
    }
    let runs = std::fs::read_to_string(rep.join("sweep_runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 2 * 3, "{runs}");
    // Round by round: the second line is the first setting's first repeat, the third the second setting's.
    assert!(runs.lines().nth(1).unwrap().starts_with("\"fluid.dp=0.04\",1,") && runs.lines().nth(2).unwrap().starts_with("\"fluid.dp=0.03\",1,"), "{runs}");
    assert!(rep.join("run_001_3").is_dir());
}

/// A sweep with a key no case has, or no repeat, exits 2 before any run starts.
#[test]
fn a_bad_sweep_is_refused_before_any_run() {
    let o = cosim().arg("sweep").arg(case("hydrostatic.toml")).arg("--out").arg(tmp("sweep-repeat0")).args(["--repeat", "0"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let bad = tmp("sweep-bad");
    let o = cosim().arg("sweep").arg(case("hydrostatic.toml")).arg("--out").arg(&bad).args(["--set", "fluid.nope=1,2"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(String::from_utf8_lossy(&o.stderr).contains(": fluid.nope: "), "{}", text(&o));
    assert!(!bad.join("run_000").exists());
}

/// The `time` example (`cargo test` builds it): the command's own exit
/// code, its wall time and (on Linux) the machine's CPU shares over it; a
/// command that cannot start is named, with exit code 2.
#[test]
fn time_reports_a_command_and_passes_on_its_exit_code() {
    let time = || std::process::Command::new(bin_dir().join("examples/time"));
    // Long enough for the counters (100 ticks a second) to move.
    let o = time().args(["sh", "-c", "sleep 0.1; exit 3"]).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("wall time: "), "{t}");
    if cfg!(target_os = "linux") {
        assert!(t.contains("host: ") && t.contains("% stolen by the hypervisor"), "{t}");
    }
    let o = time().arg("/no/such/solver").output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("cannot run /no/such/solver"), "{}", text(&o));
}
