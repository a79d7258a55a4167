//! Checkpoint and restart, end to end: a coupled run SIGKILLed at about half
//! its end time and resumed with `cosim run --resume` gives the probe CSV of
//! the run that was never stopped, byte for byte; its log holds the same
//! exchanges from the checkpoint on (`cosim log diff`), and replays bit for
//! bit from the checkpoint it records.
use cosim_tests::*;
use prost::Message;
use std::path::Path;
use std::time::{Duration, Instant};

const END: f64 = 0.3;

fn plate(out: &Path) -> std::process::Command {
    let mut c = cosim();
    c.arg("run").arg(case("hydrostatic_elastic_plate.toml")).arg("--out").arg(out).arg("--quiet");
    c.args(COARSE_PLATE.iter().flat_map(|s| ["--set", *s]));
    c.args(["--set", &format!("run.end_time={END}"), "--set", "run.checkpoint_interval=0.02", "--set", "run.output_interval=0.1"]);
    c
}

fn checkpoint_time(out: &Path) -> Option<f64> {
    let bytes = std::fs::read(out.join("hydrostatic_elastic_plate.checkpoint")).ok()?;
    cosim_proto::Checkpoint::decode(bytes.as_slice()).ok().map(|c| c.t)
}

#[test]
fn a_run_killed_at_half_and_resumed_gives_the_uninterrupted_probes_and_exchanges() {
    let full = tmp("checkpoint-full");
    let o = plate(&full).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(summary(&full).checkpoints.written, 14, "checkpoints every 0.02 s before the end at {END}");
    // Taking checkpoints changes nothing in the run.
    let plain = tmp("checkpoint-plain");
    let o = plate(&plain).args(["--set", "run.checkpoint_interval=1e9"]).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(summary(&plain).checkpoints.written, 0);

    let cut = tmp("checkpoint-cut");
    let mut child = plate(&cut).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::null()).spawn().unwrap();
    let t0 = Instant::now();
    while checkpoint_time(&cut).is_none_or(|t| t < 0.5 * END) {
        assert!(t0.elapsed() < Duration::from_secs(120), "no checkpoint past half the end time");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it was killed: make it longer");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at = checkpoint_time(&cut).unwrap();
    println!("killed with its last checkpoint at t = {at} s");
    assert!(at < END * 0.75, "killed at {at} s, not about half of {END}");

    let o = cosim().arg("run").arg("--resume").arg(&cut).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&cut);
    assert_eq!(s.resumed_from.as_ref().map(|r| r.t), Some(at));
    let csv = |d: &Path| std::fs::read(d.join("hydrostatic_elastic_plate_probes.csv")).unwrap();
    assert!(csv(&full) == csv(&cut), "the resumed run's probe CSV differs from the uninterrupted run's");
    assert!(csv(&full) == csv(&plain), "a run with checkpoints differs from one without");
    assert_eq!(s.steps.coupled, summary(&full).steps.coupled);

    let resumed = std::fs::read_dir(&cut).unwrap().map(|e| e.unwrap().path()).find(|p| p.to_string_lossy().contains(".from_step_")).expect("the resumed run's log");
    let o = cosim().args(["log", "diff"]).arg(full.join("hydrostatic_elastic_plate.mcap")).arg(&resumed).output().unwrap();
    let told = text(&o);
    assert!(o.status.success() && told.contains("no difference") && told.contains("skipped"), "{told}");
    let o = cosim().arg("replay").arg(&resumed).args(["--solver", "solid"]).output().unwrap();
    assert!(o.status.success() && text(&o).contains("identical to the log"), "{}", text(&o));
}

#[test]
fn resume_without_a_checkpoint_is_refused_by_name() {
    let out = tmp("checkpoint-none");
    let o = cosim().arg("run").arg("--resume").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("no checkpoint"), "{}", text(&o));
    let o = cosim().arg("run").arg(case("hydrostatic.toml")).arg("--resume").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "a case and --resume together: {}", text(&o));
    let o = cosim().args(["check"]).arg(case("hydrostatic.toml")).args(["--set", "run.checkpoint_interval=-1"]).output().unwrap();
    assert!(o.status.code() == Some(2) && text(&o).contains("run.checkpoint_interval"), "{}", text(&o));
}
