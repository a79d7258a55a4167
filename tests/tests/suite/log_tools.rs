//! `cosim log info|steps|diff` and `cosim replay --until --dump` on real
//! runs: a log against itself and against a thread count differs nowhere, an
//! option is found where it first acts, a blow-up is found and dumped the
//! step before, logs cut at any byte are read up to their last whole chunk,
//! and the stock Python MCAP reader decodes the Foxglove topic.

use cosim::log::{diff, info, read::LogSteps, steps};
use cosim::replay::{replay, Stop, Which};
use cosim_tests::*;
use std::path::PathBuf;

const LOG: &str = "hydrostatic_elastic_plate.mcap";

fn run(name: &str, extra: &[&str], env: &[(&str, &str)]) -> PathBuf {
    let out = tmp(name);
    let mut c = cosim();
    c.arg("run").arg(case("hydrostatic_elastic_plate.toml")).arg("--out").arg(&out).arg("--quiet");
    for s in COARSE_PLATE.iter().chain(&["run.end_time=0.01", "run.probe_interval=0.005", "run.vtk=false"]).chain(extra) {
        c.arg("--set").arg(s);
    }
    c.envs(env.iter().copied());
    let o = c.output().unwrap();
    assert!(o.status.code().is_some_and(|c| c == 0 || c == 3), "{}", text(&o));
    out.join(LOG)
}

/// A run against itself and against the same run with one solver thread
/// each: no difference (the solvers' reductions are in a fixed order). The
/// same case with the solid's damping changed: the first difference is in
/// the solid's first answer, the kinematics the fluid receives at step 1
/// (step 0's are the Configure answer, and the fluid's step-0 loads do not
/// see the solid's damping).
#[test]
fn diff_finds_no_difference_across_thread_counts_and_an_option_where_it_first_acts() {
    let a = run("diff-a", &[], &[]);
    let b = run("diff-b", &[], &[("RAYON_NUM_THREADS", "1")]);
    let c = run("diff-c", &["solid.damping=31"], &[]);
    let itself = diff::diff(&a, &a).unwrap();
    assert!(itself.first.is_none() && itself.steps_compared > 50, "{:?} over {}", itself.first, itself.steps_compared);
    let threads = diff::diff(&a, &b).unwrap();
    assert!(threads.first.is_none(), "one thread against the default: {:?}", threads.first);
    assert_eq!(threads.extra, (0, 0));
    let d = diff::diff(&a, &c).unwrap();
    let first = d.first.expect("a damping change makes a difference");
    println!("{first}");
    assert_eq!((first.step, first.topic), (1, "/solid_to_fluid/kinematics"), "{first}");
    assert!(first.ulps > 0 && first.relative > 0.0 && first.relative < 1e-3, "{first}");
    assert_eq!(d.curve[0].kinematics, 0.0);
    assert_eq!(d.curve[0].loads, 0.0);
    // The CLI: exit 1 on a difference, the curve written.
    let out = tmp("diff-out");
    let o = cosim().args(["log", "diff"]).arg(&a).arg(&c).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("first difference: step 1 "), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("divergence.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, d.steps_compared + 1);
    assert!(std::fs::metadata(out.join("divergence.png")).unwrap().len() > 1000);
    let o = cosim().args(["log", "diff"]).arg(&a).arg(&b).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

/// The plate with Eq. 8's solid acceleration blows up (the added-mass
/// instability). `log steps --first blow-up` finds the step; `replay
/// --until` that step with `--dump` writes the state at its start, and the
/// VTK there holds the particle the blow-up names, at the blow-up's speed or
/// on its way to it.
#[test]
fn a_blow_up_is_found_with_log_steps_and_dumped_the_step_before() {
    let log = run("blow-up", &["coupling.interface_force.solid_acceleration=whole", "run.end_time=0.5"], &[]);
    let sum = summary(log.parent().unwrap());
    let b = sum.blow_up.expect("blew up");
    assert_eq!(b.solver, "fluid-server", "{b}");
    let mut st = LogSteps::open(&log).unwrap();
    let mut found = Vec::new();
    let sel = steps::Select { from: 0.0, to: f64::INFINITY, first: Some(steps::Condition::parse("blow-up", None).unwrap()) };
    steps::rows(&mut st, &sel, |r| {
        found.push(r.clone());
        Ok(())
    })
    .unwrap();
    let row = found.pop().expect("the blow-up's step");
    let step = row.values[0] as u64;
    assert!(row.blow_up.as_deref().unwrap().contains(&b.reason), "{:?} against {b}", row.blow_up);
    // The CLI finds the same step.
    let o = cosim().args(["log", "steps"]).arg(&log).args(["--first", "blow-up"]).output().unwrap();
    assert!(o.status.success() && text(&o).contains(&b.reason), "{}", text(&o));
    let dir = tmp("blow-up-dump");
    let stop = Stop { until: Some(step), dump: Some(dir.clone()), ..Default::default() };
    let r = cosim::runtime().block_on(replay(&log, Which::Fluid, &stop)).unwrap();
    assert_eq!(r.steps, step);
    assert_eq!(r.stopped.map(|s| s.0), Some(step));
    let vtu = std::fs::read_to_string(dir.join(format!("fluid_step{step:07}.vtu"))).unwrap();
    let ids = data_array(&vtu, "particle");
    let speeds: Vec<f64> = data_array(&vtu, "velocity").chunks(3).map(|v| v[0].hypot(v[1])).collect();
    let k = ids.iter().position(|&i| i == b.particle as f64).unwrap_or_else(|| panic!("particle {} not in the dump", b.particle));
    let fastest = speeds.iter().cloned().fold(0.0, f64::max);
    println!("{b}; in the dump at step {step}: its speed {} m/s, the fastest {fastest} m/s", speeds[k]);
    assert!(speeds[k] >= 0.5 * fastest, "the named particle is among the fastest the step before");
    assert!(std::fs::metadata(dir.join(format!("fluid_step{step:07}.png"))).unwrap().len() > 1000);
    let csv = std::fs::read_to_string(dir.join(format!("interface_step{step:07}.csv"))).unwrap();
    assert_eq!(csv.lines().count() as u64, sum.steps.coupling_particles + 1);
    assert!(csv.starts_with("t [s],"));
}

/// The values of a `<DataArray Name="name">` of an ASCII VTU.
fn data_array(vtu: &str, name: &str) -> Vec<f64> {
    let start = vtu.find(&format!("Name=\"{name}\"")).unwrap_or_else(|| panic!("{name} not in the VTU"));
    let body = &vtu[start..];
    let (open, close) = (body.find('>').unwrap() + 1, body.find("</DataArray>").unwrap());
    body[open..close].split_whitespace().map(|v| v.parse().unwrap()).collect()
}

/// A log cut off at any byte (a SIGKILLed coordinator) never makes `log
/// info` panic; from the first whole chunk on, it recovers steps, more the
/// later the cut, and `replay` drives a solver through them.
#[test]
fn logs_cut_at_any_byte_are_read_up_to_their_last_whole_chunk() {
    let log = run("cut", &["run.end_time=0.05"], &[]);
    let whole = info::info(&log).unwrap();
    assert!(whole.complete, "{}", whole.text);
    let bytes = std::fs::read(&log).unwrap();
    let mut last = 0;
    let mut recovered = Vec::new();
    for k in 1..=24 {
        let cut = bytes.len() * k / 25 + k % 3;
        let path = tmp(&format!("cut-{k}")).join(LOG);
        std::fs::write(&path, &bytes[..cut]).unwrap();
        match info::info(&path) {
            Ok(i) => {
                assert!(!i.complete && i.text.contains("cut off:"), "{}", i.text);
                assert!(i.steps >= last, "cut at {cut}: {} steps after {last}", i.steps);
                last = i.steps;
                recovered.push((cut, i.steps));
            }
            Err(e) => assert!(e.contains("no /config") && last == 0, "cut at {cut}: {e}"),
        }
    }
    println!("{} bytes, {} steps whole; (cut at byte, steps recovered): {recovered:?}", bytes.len(), whole.steps);
    assert!(last > whole.steps / 2, "the last cut keeps most of the run");
    // The solid replays what the half-file holds, bit for bit.
    let half = tmp("cut-half").join(LOG);
    std::fs::write(&half, &bytes[..bytes.len() / 2]).unwrap();
    let n = info::info(&half).unwrap().steps;
    let r = cosim::runtime().block_on(replay(&half, Which::Solid, &Stop::default())).unwrap();
    assert!(r.steps + 1 >= n && n > 0, "{} replayed of {n}", r.steps);
}

/// The stock Python MCAP reader (`mcap`, `mcap-protobuf-support`, installed
/// by the README's test command) decodes the Foxglove topic against the
/// published schema name, and `tools/cosim_log.py` unpacks the exchange
/// topics to the same positions, velocities and pressures, bit for bit
/// (tools/check_log.py).
#[test]
fn python_reads_the_foxglove_topic_and_unpacks_the_exchanges() {
    let log = run("python", &[], &[]);
    let n = summary(log.parent().unwrap()).steps.coupling_particles;
    let o = std::process::Command::new("python3").arg(repo().join("tools/check_log.py")).arg(&log).arg(n.to_string()).output().expect("python3");
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("point clouds 3,"), "{}", text(&o));
}
