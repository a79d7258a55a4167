//! An external solver as a third party would give one: attached by address
//! (left serving after a run, so that a second run can use it), launched
//! from the case's directory, named as its Describe or the case names it,
//! and a missing program refused by `cosim check`.
use cosim_tests::*;
use std::path::Path;

fn plate_with(dir: &Path, external: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(case("hydrostatic_elastic_plate.toml")).unwrap();
    let path = dir.join("plate.toml");
    std::fs::write(&path, format!("{text}\n[external]\nsolid = {external}\n")).unwrap();
    path
}

fn run(case: &Path, out: &Path) -> std::process::Output {
    let mut c = cosim();
    c.arg("run").arg(case).arg("--out").arg(out).arg("--quiet");
    c.args(COARSE_PLATE.iter().flat_map(|s| ["--set", *s])).args(["--set", "run.end_time=0.005", "--set", "run.vtk=false", "--set", "run.rpc_timeout=30"]);
    c.output().unwrap()
}

#[test]
fn an_attached_solver_serves_two_runs_and_is_named_as_it_names_itself() {
    let dir = tmp("attached");
    let (mut solid, addr) = start_server("solid-server", &[], None);
    let case = plate_with(&dir, &format!("{{ address = \"{addr}\" }}"));
    for k in 0..2 {
        let o = run(&case, &dir.join(format!("out{k}")));
        assert!(o.status.success(), "run {k} against the attached solver: {}", text(&o));
    }
    assert!(solid.try_wait().unwrap().is_none(), "the attached solver was shut down");
    let info = cosim().args(["log", "info"]).arg(dir.join("out1/hydrostatic_elastic_plate.mcap")).output().unwrap();
    // Named as its Describe names itself, with its version.
    assert!(text(&info).contains(&format!("solid solver: solid-server 0.1.0 (attached at {addr})")), "{}", text(&info));
    let _ = solid.kill();
    let _ = solid.wait();
}

#[test]
fn a_launched_solver_runs_in_its_cases_directory_under_the_name_it_gives() {
    let dir = tmp("launched");
    std::os::unix::fs::symlink(bin_dir().join("solid-server"), dir.join("my-beam")).unwrap();
    let case = plate_with(&dir, "{ command = [\"./my-beam\", \"--port\", \"0\", \"--watch-stdin\"] }");
    let o = run(&case, &dir.join("out"));
    assert!(o.status.success(), "{}", text(&o));
    let info = cosim().args(["log", "info"]).arg(dir.join("out/hydrostatic_elastic_plate.mcap")).output().unwrap();
    assert!(text(&info).contains("solid solver: solid-server 0.1.0 (launched as ./my-beam"), "{}", text(&info));
    // Its name in a blow-up: the solid stopped at once by a huge load.
    let named = plate_with(&dir, "{ command = [\"./my-beam\", \"--port\", \"0\", \"--watch-stdin\"], name = \"the beam\" }");
    let mut c = cosim();
    c.arg("run").arg(&named).arg("--out").arg(dir.join("blow")).arg("--quiet");
    c.args(COARSE_PLATE.iter().flat_map(|s| ["--set", *s])).args(["--set", "run.end_time=0.01", "--set", "run.vtk=false", "--set", "solid.bodies.0.youngs_modulus=1e-3"]);
    let o = c.output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(text(&o).contains("blow-up in the beam at step"), "{}", text(&o));

    let missing = plate_with(&dir, "{ command = [\"./no-such-solver\"] }");
    let o = cosim().arg("check").arg(&missing).output().unwrap();
    assert!(o.status.code() == Some(2) && text(&o).contains("external.solid.command") && text(&o).contains("no such program"), "{}", text(&o));
    let both = plate_with(&dir, "{ command = [\"./my-beam\"], address = \"127.0.0.1:1\" }");
    let o = cosim().arg("check").arg(&both).output().unwrap();
    assert!(o.status.code() == Some(2) && text(&o).contains("not both"), "{}", text(&o));
}

/// A solver that sends AdvanceStream's response headers only with its first
/// answer (as Python's grpc does) is driven over the stream: the coordinator
/// sends the first request without waiting for headers.
#[test]
fn a_stream_whose_headers_come_with_the_first_answer_is_driven() {
    let dir = tmp("late-headers");
    let solid = bin_dir().join("solid-server");
    let case = plate_with(&dir, &format!("{{ command = [{solid:?}, \"--port\", \"0\", \"--watch-stdin\", \"--late-stream-headers\"] }}"));
    let t0 = std::time::Instant::now();
    let o = run(&case, &dir.join("out"));
    assert!(o.status.success(), "{}", text(&o));
    assert!(t0.elapsed() < std::time::Duration::from_secs(20), "the run waited for headers");
    assert!(summary(&dir.join("out")).solid.streamed, "the solid was not driven over its stream");
}

/// A server whose health service does not report the solid's service (here a
/// fluid server given as the solid) is refused at once, saying what is missing.
#[test]
fn a_server_that_is_not_a_solid_solver_is_refused_with_the_reason() {
    let dir = tmp("not-a-solid");
    let (mut fluid, addr) = start_server("fluid-server", &[], None);
    let t0 = std::time::Instant::now();
    let o = run(&plate_with(&dir, &format!("{{ address = \"{addr}\" }}")), &dir.join("out"));
    let _ = fluid.kill();
    let _ = fluid.wait();
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("does not know `cosim.v1.SolidSolver`"), "{}", text(&o));
    assert!(t0.elapsed() < std::time::Duration::from_secs(5), "took {:?}", t0.elapsed());
}
