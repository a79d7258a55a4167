//! The fuzzing harness of the case files: every key of every shipped case
//! set to hostile values (non-finite, negative, zero, huge, tiny, the wrong
//! type) through `--set`. `load` must never panic, and a non-finite number
//! must never be accepted where a number is read.

use super::keys::NOTES;
use super::load;
use super::testing::cases_dir;

/// The hostile values tried for each key.
const VALUES: [&str; 12] = ["nan", "inf", "-inf", "-1", "0", "1e300", "-1e300", "1e-300", "\"x\"", "[]", "true", "[nan, nan, nan, nan]"];

#[test]
fn hostile_values_of_every_key_never_panic_nor_pass_a_non_finite_number() {
    let mut cases: Vec<_> = std::fs::read_dir(cases_dir()).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect();
    cases.sort();
    let (mut tried, mut refused, mut accepted, mut silent) = (0, 0, 0, Vec::new());
    for case in &cases {
        for note in NOTES {
            let key = note.key.replace("[]", ".0");
            for v in VALUES {
                let set = format!("{key}={v}");
                tried += 1;
                let r = std::panic::catch_unwind(|| load(case, std::slice::from_ref(&set)));
                let r = r.unwrap_or_else(|_| panic!("{}: --set {set} panicked", case.display()));
                match r {
                    Err(e) => {
                        assert!(!e.key.is_empty() && !e.reason.is_empty(), "{}: --set {set}: an error without key or reason", case.display());
                        refused += 1;
                    }
                    Ok(_) => {
                        accepted += 1;
                        // TOML reads nan and inf as floats: accepted, a key took a non-finite number.
                        if v.contains("nan") || v.contains("inf") {
                            silent.push(format!("{}: --set {set}", case.file_name().unwrap().to_string_lossy()));
                        }
                    }
                }
            }
        }
    }
    println!(
        "{} case files x {} keys x {} values: {tried} loads, {refused} refused with a key and a reason, {accepted} accepted, {} non-finite accepted",
        cases.len(),
        NOTES.len(),
        VALUES.len(),
        silent.len()
    );
    assert!(silent.is_empty(), "non-finite numbers accepted: {silent:#?}");
}

/// Hostile shapes for every region of every shipped case (a wall, a body):
/// huge, far away, tiny, degenerate. `load` refuses each or accepts it
/// with a lattice a solver can lay, and never takes long: a shape is
/// counted by its bounds before any point of it is laid.
#[test]
fn hostile_shapes_are_counted_before_they_are_laid() {
    const SHAPES: [&str; 8] = [
        "{ circle = [2.0, 2.0, 1.95] }",
        "{ circle = [0.1, 0.1, 1e4] }",
        "{ circle = [1e15, 0.1, 0.05] }",
        "{ circle = [0.1, 0.1, 1e-300] }",
        "{ polygon = [[0.0, 0.0], [1e6, 0.0], [0.0, 1e6]] }",
        "{ polygon = [[1e15, 0.0], [1e15, 1.0], [2e15, 0.5]] }",
        "{ polygon = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]] }",
        "[0.0, 0.0, 1e300, 1e300]",
    ];
    let mut cases: Vec<_> = std::fs::read_dir(cases_dir()).unwrap().flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "toml")).collect();
    cases.sort();
    let (mut tried, mut refused) = (0, 0);
    for case in &cases {
        for key in ["fluid.walls", "solid.bodies.0.polygon", "solid.clamps"] {
            for shape in SHAPES {
                let set = if key == "solid.bodies.0.polygon" {
                    // A body is a table: its region is one of its keys.
                    match shape.strip_prefix("{ polygon = ").and_then(|s| s.strip_suffix(" }")) {
                        Some(p) => format!("{key}={p}"),
                        None => continue,
                    }
                } else {
                    format!("{key}=[{shape}]")
                };
                for dp in ["", "fluid.dp=0.00031", "solid.dp=0.00031"] {
                    let sets: Vec<String> = [set.clone(), dp.to_string()].into_iter().filter(|s| !s.is_empty()).collect();
                    tried += 1;
                    let t0 = std::time::Instant::now();
                    let r = std::panic::catch_unwind(|| load(case, &sets)).unwrap_or_else(|_| panic!("{}: --set {sets:?} panicked", case.display()));
                    let took = t0.elapsed();
                    assert!(took < std::time::Duration::from_secs(2), "{}: --set {sets:?} took {took:?}", case.display());
                    if r.is_err() {
                        refused += 1;
                    }
                }
            }
        }
    }
    println!("{tried} hostile shapes, {refused} refused, each in under 2 s");
    assert!(refused > tried / 2, "{refused} of {tried} refused");
}
