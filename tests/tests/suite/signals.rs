//! Signals and crashes around a running case: SIGTERM while the solid is
//! hung stops `cosim` at once with a closed log and the signal's exit code;
//! a SIGKILLed `cosim` leaves no server behind and a log that reads up to
//! its last whole chunk.

use cosim_tests::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const LOG: &str = "hydrostatic_elastic_plate.mcap";

fn start(name: &str) -> (Child, PathBuf) {
    let out = tmp(name);
    (spawn_long_plate(&out, 20), out)
}

/// The pid of `cosim`'s child server named `name`.
fn server(parent: u32, name: &str) -> u32 {
    let o = Command::new("pgrep").args(["-P", &parent.to_string(), "-f", name]).output().unwrap();
    String::from_utf8_lossy(&o.stdout).lines().next().unwrap_or_else(|| panic!("no {name} under {parent}")).trim().parse().unwrap()
}

fn signal(pid: u32, sig: &str) {
    assert!(Command::new("kill").args([sig, &pid.to_string()]).status().unwrap().success());
}

fn alive(pid: u32) -> bool {
    // A zombie has exited; only a live process has a state other than Z.
    std::fs::read_to_string(format!("/proc/{pid}/stat")).map(|s| s.split(' ').nth(2).is_some_and(|st| st != "Z")).unwrap_or(false)
}

fn wait_with_limit(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if let Some(s) = child.try_wait().unwrap() {
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// The solid server stopped (SIGSTOP) so its Advance hangs, then SIGTERM to
/// `cosim`: it stops within 2 s, exits 143, says SIGTERM in its summary, the
/// log is closed with its summary, and neither server is left running.
#[test]
fn sigterm_during_a_hung_solid_stops_the_run_at_once_with_a_closed_log() {
    let (mut child, out) = start("sigterm-hung");
    let (solid, fluid) = (server(child.id(), "solid-server"), server(child.id(), "fluid-server"));
    signal(solid, "-STOP");
    std::thread::sleep(Duration::from_millis(300));
    let t0 = Instant::now();
    signal(child.id(), "-TERM");
    let status = wait_with_limit(&mut child, Duration::from_secs(2));
    let took = t0.elapsed();
    let status = status.unwrap_or_else(|| {
        let _ = child.kill();
        panic!("cosim still running 2 s after SIGTERM")
    });
    println!("cosim exited {status} {took:?} after SIGTERM");
    assert_eq!(status.code(), Some(143));
    let sum = summary(&out);
    assert_eq!((sum.exit, sum.signal.as_deref()), (cosim::Exit::Interrupted, Some("SIGTERM")));
    let info = cosim::log::info::info(&out.join(LOG)).unwrap();
    assert!(info.complete && info.steps > 0, "{}", info.text);
    std::thread::sleep(Duration::from_millis(200));
    assert!(!alive(solid) && !alive(fluid), "servers left running");
}

/// SIGKILL of `cosim` mid-run: its servers see their stdin close and exit
/// within 2 s, even mid-step; the log, without its summary, reads up to its
/// last whole chunk and replays.
#[test]
fn sigkill_of_cosim_leaves_no_server_and_a_readable_log() {
    let (mut child, out) = start("sigkill");
    let (solid, fluid) = (server(child.id(), "solid-server"), server(child.id(), "fluid-server"));
    signal(child.id(), "-KILL");
    let _ = child.wait();
    let t0 = Instant::now();
    while (alive(solid) || alive(fluid)) && t0.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(20));
    }
    println!("servers gone {:?} after SIGKILL", t0.elapsed());
    assert!(!alive(solid) && !alive(fluid), "a server outlived its coordinator by 2 s");
    let log: &Path = &out.join(LOG);
    let info = cosim::log::info::info(log).unwrap();
    assert!(!info.complete && info.steps > 10, "{}", info.text);
    let r = cosim::runtime().block_on(cosim::replay::replay(log, cosim::replay::Which::Fluid, &Default::default())).unwrap();
    assert!(r.steps + 1 >= info.steps, "{} of {}", r.steps, info.steps);
}

/// A plot that cannot be written (a directory stands where the PNG goes)
/// fails the run with exit 1 naming the file, after the other outputs.
#[test]
fn a_plot_that_cannot_be_written_fails_the_run() {
    let out = tmp("plot-fails");
    let png = out.join("hydrostatic_elastic_plate_w_mid.png");
    std::fs::create_dir_all(&png).unwrap();
    let o = small_coupled(&out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let e = summary(&out).error.unwrap_or_default();
    assert!(e.starts_with("plot not written: ") && e.contains("w_mid.png"), "{e}");
    assert!(out.join("hydrostatic_elastic_plate_probes.csv").exists());
}

/// A disk that fills (the run's files capped at 64 kB by RLIMIT_FSIZE, with
/// SIGXFSZ ignored, so that a write past it fails as on a full disk; an
/// output that is a link to /dev/full is refused as a link): the run stops
/// with exit 1 and an error that names the log and the system's reason, not
/// a generic I/O error nor the summary written after it.
#[test]
fn a_full_disk_is_named_as_such() {
    use std::os::unix::process::CommandExt;
    let out = tmp("full-disk");
    let mut c = cosim();
    c.arg("run").arg(case("hydrostatic_elastic_plate.toml")).arg("--out").arg(&out).arg("--quiet");
    for s in COARSE_PLATE.iter().chain(&["run.end_time=0.05", "run.vtk=false"]) {
        c.arg("--set").arg(s);
    }
    unsafe {
        c.pre_exec(|| {
            let cap = libc::rlimit { rlim_cur: 64 << 10, rlim_max: 64 << 10 };
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
            if libc::setrlimit(libc::RLIMIT_FSIZE, &cap) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let o = c.output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let e = summary(&out).error.unwrap_or_default();
    assert!(e.contains(LOG) && e.contains("File too large"), "{e}");
}

/// An external solver launched through a wrapper whose launch fails (it
/// announces an address where nothing serves, and leaves a child of its own
/// running): the run fails naming the solver, and the wrapper's whole
/// process group is ended with it, its child too.
#[test]
fn a_failed_wrapped_launch_leaves_no_process_behind() {
    let out = tmp("wrapped");
    std::fs::create_dir_all(&out).unwrap();
    let pid_file = out.join("child.pid");
    let script = format!("sleep 600 & echo $! > {}; echo LISTENING 127.0.0.1:9; wait", pid_file.display());
    let external = format!("external.solid.command=[\"sh\", \"-c\", {script:?}]");
    // Output to files: a pipe would be held open by the leftover child and
    // make the wait hang instead of the test fail.
    let err = out.join("stderr.txt");
    let mut c = cosim();
    c.arg("run").arg(case("hydrostatic_elastic_plate.toml")).arg("--out").arg(&out).arg("--quiet");
    for s in COARSE_PLATE.iter().chain(&["run.end_time=0.01", external.as_str()]) {
        c.arg("--set").arg(s);
    }
    let mut child = c.stdout(Stdio::null()).stderr(std::fs::File::create(&err).unwrap()).spawn().unwrap();
    let status = wait_with_limit(&mut child, Duration::from_secs(60)).expect("cosim ends");
    assert_eq!(status.code(), Some(1));
    let stderr = std::fs::read_to_string(&err).unwrap();
    assert!(stderr.contains("not healthy at 127.0.0.1:9"), "{stderr}");
    let sleeper: u32 = std::fs::read_to_string(&pid_file).unwrap().trim().parse().unwrap();
    std::thread::sleep(Duration::from_millis(200));
    let left = alive(sleeper);
    if left {
        signal(sleeper, "-KILL");
    }
    assert!(!left, "the wrapper's child {sleeper} outlived the failed launch");
}
