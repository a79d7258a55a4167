//! The three real processes, coordinator, fluid-server and solid-server, on
//! the shipped cases: what a run starts, how it drives the solvers, what it
//! measures; refusals of bad cases.

use cosim_tests::*;

/// A case that fails its checks exits with 2 before any solver starts,
/// naming the file and the key (each check: `cosim::case::validate`'s tests).
#[test]
fn bad_case_file_exits_2_naming_the_file_and_the_key() {
    let out = tmp("bad");
    let bad = out.join("bad.toml");
    std::fs::write(&bad, std::fs::read_to_string(case("hydrostatic.toml")).unwrap().replace("dp = 0.02", "dp = -0.02")).unwrap();
    let out_dir = out.display().to_string();
    for args in [["run", "--quiet", "--out", &out_dir].as_slice(), &["check"]] {
        let (cmd, o) = (args[0], cosim().args(args).arg(&bad).output().unwrap());
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", text(&o));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with(&format!("error: {}: fluid.dp: ", bad.display())), "{cmd}: {err}");
    }
    assert!(!out.join("summary.json").exists(), "no run started");
}

/// A configuration that passes the case's checks but that a solver refuses
/// at Configure ends the run as a bad case (exit 2) with an error naming
/// the case file and the section, in summary.json; the solver refuses it,
/// it does not abort. A spacing whose lattice no solver could hold is
/// refused before any solver starts, with the count.
#[test]
fn a_configuration_a_solver_refuses_ends_the_run_with_its_section() {
    // 2 rows through 15 mm: too thin for the second-order gradient.
    let (name, out) = ("hydrostatic_elastic_plate.toml", tmp("refused-plate"));
    let o = run_case(name, &out, &["fluid.dp=0.0075", "solid.dp=0.0075"]);
    assert_eq!(o.status.code(), Some(2), "{name}: {}", text(&o));
    let sum = summary(&out);
    assert_eq!(sum.exit, cosim::Exit::Refused);
    let error = sum.error.unwrap_or_default();
    assert!(error.starts_with(&format!("{}: [solid]: ", case(name).display())), "{name}: {error}");
    assert!(error.contains("bodies[0]") && !error.contains("died"), "{name}: {error}");
    // 10^17 lattice sites: refused with the count, not an allocation that aborts a server.
    let o = run_case("dam_break.toml", &tmp("refused-dam"), &["fluid.dp=1e-9", "run.vtk=true"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("fluid.dp") && text(&o).contains("particle spacings"), "{}", text(&o));
}

#[test]
fn fluid_only_case_starts_no_solid_server() {
    let out = tmp("fluid-only");
    let o = run_case("hydrostatic.toml", &out, &["run.end_time=0.05"]);
    assert!(o.status.success(), "{}", text(&o));
    let sum = summary(&out);
    assert_eq!((sum.solid.particles, sum.solid.substeps), (0, 0));
    assert!(sum.fluid.substeps > 5, "{}", sum.fluid.substeps);
    // Strides: one Advance per output interval, not per step.
    assert_eq!(sum.steps.coupled, 5);
    assert!(out.join("hydrostatic_probes.csv").exists() && out.join("hydrostatic_fluid.pvd").exists());
    let csv = std::fs::read_to_string(out.join("hydrostatic_probes.csv")).unwrap();
    assert!(csv.starts_with("t [s],p_bed: pressure [Pa] at x=0.5 y=0.1\n"), "{csv}");
}

#[test]
fn solid_only_case_starts_no_fluid_server() {
    let out = tmp("solid-only");
    let o = run_case("oscillating_plate.toml", &out, &["run.end_time=0.01", "solid.dp=0.002", "run.probe_interval=0.002"]);
    assert!(o.status.success(), "{}", text(&o));
    let sum = summary(&out);
    assert_eq!((sum.fluid.particles, sum.fluid.walls, sum.fluid.substeps), (0, 0, 0));
    assert!(sum.solid.substeps > 0);
}

/// The run drives both solvers over their Advance streams; a solid solver that
/// does not serve one (`--no-advance-stream`, UNIMPLEMENTED) is driven with
/// unary calls, and so are both with `run.advance_stream = false`: the same
/// probes to the last bit either way.
#[test]
fn a_solver_without_the_advance_stream_is_driven_unary_to_the_same_result() {
    let probes = |name: &str, extra: &[&str], streamed: [bool; 2]| {
        let out = tmp(name);
        let o = small_coupled(&out, extra);
        assert!(o.status.success(), "{name}: {}", text(&o));
        let sum = summary(&out);
        assert_eq!([sum.fluid.streamed, sum.solid.streamed], streamed, "{name}");
        std::fs::read(out.join("hydrostatic_elastic_plate_probes.csv")).unwrap()
    };
    let streamed = probes("stream_both", &[], [true, true]);
    let solid = bin_dir().join("solid-server").display().to_string();
    let external = format!("external.solid.command=[{solid:?}, \"--port\", \"0\", \"--watch-stdin\", \"--no-advance-stream\"]");
    assert!(streamed.len() > 100);
    assert!(streamed == probes("stream_fluid_only", &[&external], [true, false]), "unary solid differs");
    assert!(streamed == probes("stream_off", &["run.advance_stream=false"], [false, false]), "unary both differs");
}

/// At a probe time the coordinator takes the probes from the Advance answers
/// (the request's `probes`) and calls Snapshot only for the VTK outputs; a
/// solver that ignores `probes` (`--no-advance-probes`) gets a Snapshot at
/// every probe row instead: the same probe CSV to the last bit either way.
#[test]
fn probes_come_with_the_advance_answers_or_from_snapshots_alike() {
    let run = |name: &str, extra: &[&str]| {
        let out = tmp(name);
        let mut args = vec!["run.probe_interval=0.001"];
        args.extend_from_slice(extra);
        let o = small_coupled(&out, &args);
        assert!(o.status.success(), "{name}: {}", text(&o));
        let sum = summary(&out);
        let csv = std::fs::read(out.join("hydrostatic_elastic_plate_probes.csv")).unwrap();
        assert_eq!(csv.iter().filter(|&&b| b == b'\n').count(), 1 + 11, "{name}: 11 probe rows to 0.01 s");
        (csv, [sum.fluid.snapshots, sum.solid.snapshots])
    };
    // To 0.01 s: 11 probe rows, VTK at 0, 0.005 and 0.01 s.
    let (csv, snapshots) = run("advance_probes", &[]);
    assert_eq!(snapshots, [3, 3]);
    let solid = bin_dir().join("solid-server").display().to_string();
    let external = format!("external.solid.command=[{solid:?}, \"--port\", \"0\", \"--watch-stdin\", \"--no-advance-probes\"]");
    let (csv_snap, snapshots) = run("snapshot_probes", &[&external]);
    assert_eq!(snapshots, [3, 11]);
    assert!(csv.len() > 100 && csv == csv_snap, "the probes differ between the Advance answers and Snapshot");
    // Without VTK a Snapshot only for the row at t = 0, before the first Advance.
    let (csv_novtk, snapshots) = run("advance_probes_novtk", &["run.vtk=false"]);
    assert_eq!(snapshots, [1, 1]);
    assert!(csv == csv_novtk);
}

/// The elastic gate (paper 5.4, the experiment's rubber, plane stress as the
/// published 2-D solutions) at the paper's coarsest spacing through the three
/// processes to t = 0.14 s, past its first peak (at t = 0.118 s): the free
/// end moves downstream and its peak horizontal displacement lies within the
/// spread of the two published numerical solutions of the same gate (Yang et
/// al., SPH-FEM: 35.5 mm; Antoci et al. 2007, SPH: 50.1 mm), and no fluid
/// particle enters the gate (the run would stop on it). Measured: 38.9 mm
/// (the experiment's 46.0 mm, reached at 0.16 s, is above every 2-D solution).
#[test]
fn coarse_elastic_gate_deflects_downstream_within_the_published_solutions() {
    let out = tmp("gate");
    let o = run_case("elastic_gate.toml", &out, &["run.end_time=0.14", "run.log_every=0", "run.vtk=false"]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("elastic_gate_probes.csv")).unwrap();
    let ux = csv_column(&csv, 1);
    let peak = ux.iter().cloned().fold(f64::MIN, f64::max);
    let min = ux.iter().cloned().fold(f64::MAX, f64::min);
    println!("gate peak ux {peak:.5} m (Yang et al. 0.03546, Antoci et al. SPH 0.05014), most negative {min:.5}");
    assert!(min > -0.002, "the gate moved upstream: {min}");
    assert!((0.03546..=0.05014).contains(&peak), "peak {peak} outside the published solutions' spread");
    assert!(out.join("elastic_gate_ux.png").exists());
}

/// The obstacle's spacing in CI (the shipped case is at the paper's 0.0012).
const AT_0_0024: [&str; 2] = ["fluid.dp=0.0024", "solid.dp=0.0024"];

/// The multi-rate option against the paper's one exchange per fluid step, on
/// the obstacle with the paper's fluid at dp 0.0024 to t = 0.2 s, where the wave has bent it
/// about 36 mm: with k = 3 fluid steps per exchange the top corner's
/// displacement stays within 5 % of the peak in RMS over the run (measured:
/// 2.5 %; the steep rising flank lags up to 2.5 ms, 2.8 mm at t = 0.192 s),
/// with a third of the exchanges.
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn multi_rate_exchange_matches_one_exchange_per_step() {
    let run = |k: u32| {
        let out = tmp(&format!("multirate{k}"));
        let o = cosim()
            .arg("run")
            .arg(case("dam_break_elastic_obstacle.toml"))
            .arg("--out")
            .arg(&out)
            .args(["--set", "run.end_time=0.2", "--set", "run.log_every=0", "--set", "run.vtk=false"])
            .args(AT_0_0024.iter().flat_map(|s| ["--set", s]))
            .args(["--set", "fluid.kernel=gaussian", "--set", "fluid.kernel_correction=false", "--set", "fluid.density_diffusion=0", "--set", "fluid.cfl=0.25"])
            .arg("--set")
            .arg(format!("coupling.fluid_substeps={k}"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", text(&o));
        let csv = std::fs::read_to_string(out.join("dam_break_elastic_obstacle_probes.csv")).unwrap();
        (csv_column(&csv, 1), summary(&out).steps.coupled)
    };
    let (u1, n1) = run(1);
    let (u3, n3) = run(3);
    assert_eq!(u1.len(), u3.len());
    let peak = u1.iter().cloned().fold(0.0, f64::max);
    let rms = (u1.iter().zip(&u3).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() / u1.len() as f64).sqrt();
    println!("k = 1: {n1} exchanges, peak {peak:.5} m; k = 3: {n3} exchanges; RMS difference {rms:.2e} m ({:.2} % of peak)", 100.0 * rms / peak);
    assert!(peak > 0.02, "the obstacle bent {peak} m by t = 0.2 s");
    assert!(rms < 0.05 * peak, "k = 3 departs from k = 1 by {rms} m RMS");
    assert!(n3 * 5 < n1 * 2, "exchanges {n3} vs {n1}");
}

/// Issue 5's goal for the obstacle, checked at dp 0.0024: the top
/// corner's displacement lies in the band of the two references (Meduri et
/// al. 2017, Ryzhakov et al. 2010; +-1 mm of digitisation) up to the first
/// peak of their mean, and ours peaks within 5 % of that mean. Run with the
/// fast options and delta-SPH (`fluid.density_diffusion = 0.1`); the count is
/// the coordinator's own (the probe's `band`, `sinks::compare::band`). Measured 42
/// of 43 in the band (the miss is a Meduri point 39 m/s from its
/// predecessor, faster than the solid's 20 m/s wave speed) and a peak 0.8 %
/// under the mean; the paper's scheme: 40 of 43 and 6.5 % under.
#[test]
fn obstacle_with_density_diffusion_stays_in_the_references_band() {
    let out = tmp("obstacle-band");
    let fast = ["fluid.kernel=wendland_c2", "coupling.fluid_substeps=3", "fluid.cfl=0.5", "fluid.density_diffusion=0.1", "fluid.kernel_correction=false"];
    let o = run_case("dam_break_elastic_obstacle.toml", &out, ["run.end_time=0.27", "run.log_every=0", "run.vtk=false"].iter().chain(&AT_0_0024).chain(&fast));
    assert!(o.status.success(), "{}", text(&o));
    // The coordinator's count (`band` on the case's probe, `sinks::compare::band`).
    let sum = summary(&out);
    let b = sum.probes.bands.iter().find(|b| b.probe == "ux_top_right").expect("the band check of ux_top_right");
    let (inside, of, peak_ref) = (b.inside, b.of, b.peak_ref);
    let csv = std::fs::read_to_string(out.join("dam_break_elastic_obstacle_probes.csv")).unwrap();
    let peak = csv_column(&csv, 1).into_iter().fold(f64::MIN, f64::max);
    println!("in the band at {inside} of {of} reference times, misses {:?}; our peak {:.2} mm, theirs {:.2} mm", b.misses, 1e3 * peak, 1e3 * peak_ref);
    assert_eq!(of, 43);
    assert!(inside >= 41, "in the band at {inside} of 43 times");
    assert!((peak - peak_ref).abs() < 0.05 * peak_ref, "peak {peak} against {peak_ref}");
}
