//! `cosim conformance`: the built-in servers, the finite-element solid and
//! the Python example solver pass the whole battery; a solver that breaks
//! the contract fails it, with the reason.
use cosim_tests::*;

fn conformance(args: &[&str]) -> std::process::Output {
    cosim().arg("conformance").args(args).output().unwrap()
}

fn passes(args: &[&str]) {
    let o = conformance(args);
    let t = text(&o);
    println!("{t}");
    assert!(o.status.success() && t.contains(" 0 failed") && !t.contains("FAIL"), "{args:?}: {t}");
}

#[test]
fn the_built_in_servers_pass() {
    passes(&["solid"]);
    passes(&["fluid"]);
}

#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn the_finite_element_solid_passes() {
    let fe = bin_dir().join("fe-solid-server");
    passes(&["solid", "--", fe.to_str().unwrap(), "--port", "0", "--watch-stdin"]);
}

#[test]
fn the_python_example_passes() {
    let script = repo().join("examples/python-beam/beam_solver.py");
    passes(&["solid", "--", "python3", script.to_str().unwrap(), "--port", "0", "--watch-stdin"]);
}

/// A solver that ignores Advance's `probes` (as one written before that
/// field would) fails "every answer well formed", which says why.
#[test]
fn a_solver_that_breaks_the_contract_fails_with_the_reason() {
    let solid = bin_dir().join("solid-server");
    let o = conformance(&["solid", "--", solid.to_str().unwrap(), "--port", "0", "--watch-stdin", "--no-advance-probes"]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    let line = t.lines().find(|l| l.starts_with("every answer well formed")).unwrap_or_default();
    assert!(line.contains("FAIL") && line.contains("probe values"), "{t}");
}
