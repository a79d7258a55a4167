//! The case's solid swapped: the Python example solver (a linear beam,
//! written from the proto alone) and the finite-element solid, each run
//! coupled and held to the built-in TLSPH solid or to the reference; and
//! a case that needs what a solver lacks refused, naming the key.
use cosim_tests::*;

fn python_beam() -> String {
    let script = repo().join("examples/python-beam/beam_solver.py");
    format!("external.solid.command=[\"python3\", {:?}, \"--port\", \"0\", \"--watch-stdin\"]", script.to_str().unwrap())
}

fn ux(out: &std::path::Path) -> Vec<(f64, f64)> {
    let csv = std::fs::read_to_string(out.join("elastic_gate_probes.csv")).unwrap();
    csv_column(&csv, 0).into_iter().zip(csv_column(&csv, 1)).collect()
}

/// The gate's first 0.03 s, while it bends by under 10 mm on its 79 mm (a
/// linear beam's regime): the Python beam's tip follows the TLSPH solid's
/// to 5 % of the latter's deflection (measured: +1.1 % at 0.02 s, +3.3 %
/// at 0.04 s). The TLSPH options of the case are warned of, not sent.
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn the_python_beam_follows_the_built_in_solid_on_the_gate() {
    let short = ["run.end_time=0.03", "run.vtk=false", "run.log_every=0"];
    let (py, tl) = (tmp("gate-python"), tmp("gate-tlsph"));
    let beam = python_beam();
    let sets: Vec<&str> = short.iter().copied().chain([beam.as_str()]).collect();
    let o = run_case("elastic_gate.toml", &py, &sets);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("solid.mirror_clamp = true is a TLSPH option, which python-beam"), "{}", text(&o));
    let o = run_case("elastic_gate.toml", &tl, &short);
    assert!(o.status.success(), "{}", text(&o));
    let (a, b) = (ux(&py), ux(&tl));
    let scale = b.last().unwrap().1;
    let worst = a.iter().zip(&b).map(|(p, q)| (p.1 - q.1).abs()).fold(0.0, f64::max);
    println!("gate tip at {:.3} s: python-beam {:.5} m, TLSPH {scale:.5} m; largest difference {:.2} % of it", b.last().unwrap().0, a.last().unwrap().1, 100.0 * worst / scale);
    assert!(scale > 0.003 && worst < 0.05 * scale, "python-beam {a:?} vs TLSPH {b:?}");
}

#[test]
fn a_case_needing_what_the_solver_lacks_is_refused_by_key() {
    let out = tmp("gate-python-damped");
    let beam = python_beam();
    let o = run_case("elastic_gate.toml", &out, &["run.end_time=0.01", "solid.damping=1", beam.as_str()]);
    assert!(!o.status.success());
    assert!(text(&o).contains("elastic_gate.toml: solid.damping: python-beam does not take damping"), "{}", text(&o));
    assert_eq!(o.status.code(), Some(2), "a case the solver cannot run is refused as a bad case");
}

/// A 3-D case with a solid: a solid whose Describe does not list 3 among
/// its dimensions (the Python beam, the finite-element solid) is refused
/// with exit 2, by key, before anything is configured.
#[test]
fn a_2d_only_solid_is_refused_on_a_3d_case() {
    let dir = tmp("h3-solid");
    let case = dir.join("h3s.toml");
    let text3 = std::fs::read_to_string(repo().join("cases/hydrostatic_3d.toml")).unwrap().replace("name = \"hydrostatic_3d\"", "name = \"h3s\"");
    let solid = "\n[solid]\ndp = 0.02\nbodies = [{ rect = [0.1, 0.1, 0.3, 0.2, 0.2, 0.34], rho0 = 1100.0, youngs_modulus = 1.0e6, poisson_ratio = 0.4 }]\nclamps = [[0.09, 0.09, 0.3, 0.21, 0.21, 0.32]]\n";
    std::fs::write(&case, text3 + solid).unwrap();
    let beam = python_beam();
    for (extra, who, key) in [(Some("solid.solver=\"fe\""), "fe-solid", "solid.solver"), (Some(beam.as_str()), "python-beam", "external.solid")] {
        let mut args = vec!["run".to_string(), case.display().to_string(), "--out".into(), dir.join("out").display().to_string()];
        if let Some(e) = extra {
            args.extend(["--set".to_string(), e.to_string()]);
        }
        let o = cosim().args(&args).output().unwrap();
        let t = text(&o);
        assert_eq!(o.status.code(), Some(2), "{t}");
        assert!(t.contains(&format!("h3s.toml: {key}: {who} serves 2-D only")), "{t}");
    }
}

/// A run on the finite-element solid is replayed on it (the log names the
/// binary that made it), bit for bit.
#[test]
fn a_finite_element_run_replays_on_the_finite_element_solid() {
    let out = tmp("fe-replay");
    let o = small_coupled(&out, &["solid.solver=\"fe\""]);
    assert!(o.status.success(), "{}", text(&o));
    let log = out.join("hydrostatic_elastic_plate.mcap");
    let info = cosim().args(["log", "info"]).arg(&log).output().unwrap();
    assert!(text(&info).contains("solid solver: fe-solid 0.1.0 (launched as "), "{}", text(&info));
    let r = cosim().args(["replay"]).arg(&log).args(["--solver", "solid"]).output().unwrap();
    assert!(r.status.success(), "{}", text(&r));
}
