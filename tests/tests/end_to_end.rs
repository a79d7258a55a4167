//! The three real processes: coordinator, fluid-server, solid-server.

use cosim::replay::{Replayed, Which};
use cosim_tests::*;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// The shipped plate at dp = 0.005 is two rows thick: too thin for the
/// second-order gradient, so the small runs use the Bonet-Lok correction.
/// The plate case coarse and cheap: 3 rows through its 15 mm plate, Bonet-Lok gradient.
const COARSE_PLATE: [&str; 4] = ["fluid.dp=0.005", "solid.dp=0.005", "solid.second_order_gradient=false", "solid.kernel_correction=true"];

/// `cosim replay LOG --solver WHICH` through the library.
fn replay(log: &std::path::Path, which: Which) -> Result<Replayed, String> {
    cosim::runtime().block_on(cosim::replay::replay(log, which))
}

/// `cosim run CASE --out OUT --quiet` with each of `sets` as a `--set`.
fn run_case<'a>(name: &str, out: &std::path::Path, sets: impl IntoIterator<Item = &'a &'a str>) -> std::process::Output {
    let mut c = cosim();
    c.arg("run").arg(case(name)).arg("--out").arg(out).arg("--quiet");
    for s in sets {
        c.arg("--set").arg(s);
    }
    c.output().unwrap()
}

/// A small coupled case: water on an elastic floor, a few steps.
fn small_coupled(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    run_case("hydrostatic_elastic_plate.toml", out, COARSE_PLATE.iter().chain(&["run.end_time=0.01", "run.output_interval=0.005", "run.probe_interval=0.005"]).chain(extra))
}

#[test]
fn coupled_run_logs_every_exchange_decodable_with_the_stored_schema() {
    let out = tmp("coupled");
    let o = small_coupled(&out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let log = std::fs::read(out.join("hydrostatic_elastic_plate.mcap")).unwrap();
    let summary = mcap::Summary::read(&log).unwrap().expect("finished file has a summary");
    let topics: BTreeMap<u16, String> = summary.channels.iter().map(|(id, c)| (*id, c.topic.clone())).collect();
    for t in ["/config", "/coupling/step", "/solid_to_fluid/kinematics", "/fluid_to_solid/loads", "/fluid/stats", "/solid/stats"] {
        assert!(topics.values().any(|v| v == t), "channel {t} missing: {topics:?}");
    }
    let mut count: BTreeMap<String, usize> = BTreeMap::new();
    let mut decoded = 0;
    for m in mcap::MessageStream::new(&log).unwrap() {
        let m = m.unwrap();
        *count.entry(m.channel.topic.clone()).or_default() += 1;
        // Decode with the schema in the file, not with our generated types.
        let schema = m.channel.schema.as_ref().expect("schema");
        assert_eq!(schema.encoding, "protobuf");
        let pool = prost_reflect::DescriptorPool::decode(schema.data.as_ref()).unwrap();
        let desc = pool.get_message_by_name(&schema.name).unwrap();
        let msg = prost_reflect::DynamicMessage::decode(desc, m.data.as_ref()).unwrap();
        if m.channel.topic == "/solid_to_fluid/kinematics" {
            let x = msg.get_field_by_name("x").unwrap();
            assert!(!x.as_list().unwrap().is_empty());
            decoded += 1;
        }
    }
    let steps = count["/coupling/step"];
    assert!(steps >= 2, "{count:?}");
    for t in ["/solid_to_fluid/kinematics", "/fluid_to_solid/loads", "/fluid/stats", "/solid/stats"] {
        assert_eq!(count[t], steps, "one {t} per step: {count:?}");
    }
    assert_eq!(count["/config"], 1);
    assert_eq!(decoded, steps);
    // The case file is stored in the log.
    let meta = summary.metadata_indexes.iter().any(|m| m.name == "case");
    assert!(meta, "case metadata missing");
}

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
/// at Configure ends the run with an error naming the case file and the
/// section, in summary.json; the solver refuses it, it does not abort.
#[test]
fn a_configuration_a_solver_refuses_ends_the_run_with_its_section() {
    for (name, set, section, key) in [
        // 2 rows through 15 mm: too thin for the second-order gradient.
        ("hydrostatic_elastic_plate.toml", ["fluid.dp=0.0075", "solid.dp=0.0075"], "[solid]", "bodies[0]"),
        // 10^17 lattice sites: refused with the count, not an allocation that aborts the server.
        ("dam_break.toml", ["fluid.dp=1e-9", "run.vtk=true"], "[fluid]", "dp"),
    ] {
        let out = tmp(&format!("refused-{name}"));
        let o = run_case(name, &out, &set);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", text(&o));
        let sum = summary(&out);
        assert_eq!(sum.exit, cosim::Exit::Error);
        let error = sum.error.unwrap_or_default();
        assert!(error.starts_with(&format!("{}: {section}: ", case(name).display())), "{name}: {error}");
        assert!(error.contains(key) && !error.contains("died"), "{name}: {error}");
    }
}

#[test]
fn killed_server_is_named_and_the_log_stays_readable() {
    let out = tmp("kill");
    let child = cosim()
        .arg("run")
        .arg(case("hydrostatic_elastic_plate.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .args(COARSE_PLATE.iter().flat_map(|s| ["--set", *s]))
        .args(["--set", "run.end_time=100"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the solid server runs and the log has data, then kill it.
    let log = out.join("hydrostatic_elastic_plate.mcap");
    let t0 = Instant::now();
    while std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0) < 200_000 {
        assert!(t0.elapsed() < Duration::from_secs(60), "log never grew");
        std::thread::sleep(Duration::from_millis(100));
    }
    // Only this run's solid server (other tests run servers in parallel).
    let st = std::process::Command::new("pkill").args(["-9", "-P", &child.id().to_string(), "-f", "solid-server"]).status().unwrap();
    assert!(st.success());
    let killed = Instant::now();
    let o = child.wait_with_output().unwrap();
    assert!(killed.elapsed() < Duration::from_secs(10), "cosim took {:?} to notice", killed.elapsed());
    assert!(!o.status.success());
    let sum = summary(&out);
    assert_eq!(sum.exit, cosim::Exit::Error);
    let error = sum.error.unwrap_or_default();
    assert!(error.starts_with("solid-server"), "the error should name the server: {error}");
    // The file was finished on the error path: it has its summary.
    let bytes = std::fs::read(&log).unwrap();
    let n = mcap::MessageStream::new(&bytes).unwrap().filter(|m| m.is_ok()).count();
    assert!(n > 10, "{n} messages readable");
    assert!(mcap::Summary::read(&bytes).unwrap().is_some());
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
    assert!(csv.starts_with("t [s],p_bed pressure at (0.5,0.1) [Pa]"), "{csv}");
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

/// Each of the log's chunk compressions (`run.log_compression`, lz4 by
/// default) is written as asked, and the file is finished with its index.
#[test]
fn the_log_is_compressed_as_asked() {
    for (setting, chunk_compression) in [(None, "lz4"), (Some("zstd"), "zstd"), (Some("none"), "")] {
        let out = tmp(&format!("log-{chunk_compression}"));
        let set = setting.map(|c| format!("run.log_compression={c}"));
        let o = small_coupled(&out, set.as_deref().as_slice());
        assert!(o.status.success(), "{}", text(&o));
        let bytes = std::fs::read(out.join("hydrostatic_elastic_plate.mcap")).unwrap();
        let index = mcap::Summary::read(&bytes).unwrap().expect("finished file has a summary");
        let compressions: Vec<&String> = index.chunk_indexes.iter().map(|c| &c.compression).collect();
        assert!(!compressions.is_empty() && compressions.iter().all(|c| *c == chunk_compression), "{setting:?}: {compressions:?}");
    }
}

/// Each solver re-driven alone from the log answers every step as it did in
/// the run, to the bit. The run's Advance calls go over the lockstep
/// streams, the replay's are unary: this also checks that the two give the
/// same steps.
#[test]
fn replay_reproduces_each_solver_bit_for_bit() {
    let out = tmp("replay");
    let o = small_coupled(&out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let (log, steps) = (out.join("hydrostatic_elastic_plate.mcap"), summary(&out).steps.coupled);
    for which in [Which::Solid, Which::Fluid] {
        let r = replay(&log, which).unwrap_or_else(|e| panic!("{which:?}: {e}"));
        // The solid's last answer is checked by its statistics alone (no step after it).
        assert_eq!(r.steps, steps, "{which:?}");
    }
}

/// A run that blows up stops with its log closed, and the replay of that log
/// drives the solver that blew up to the same blow-up, bit for bit: the plate
/// with Eq. 8's solid acceleration in the fluid's wall condition, the
/// added-mass instability the shipped case turns off.
#[test]
fn replay_of_a_blown_up_run_reaches_the_same_blow_up() {
    let out = tmp("replay-blow-up");
    let o = small_coupled(&out, &["coupling.ignore_solid_acceleration=false", "run.end_time=0.5"]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let sum = summary(&out);
    assert_eq!(sum.exit, cosim::Exit::BlowUp);
    let stopped = sum.blow_up.expect("the blow-up in the summary");
    let log = out.join("hydrostatic_elastic_plate.mcap");
    let which = if stopped.solver == "fluid-server" { Which::Fluid } else { Which::Solid };
    let r = replay(&log, which).unwrap_or_else(|e| panic!("{e}"));
    println!("run: {stopped}\nreplay: {:?}", r.blow_up);
    assert_eq!(r.blow_up.as_ref(), Some(&stopped));
    // The other solver replays to the end of the log, bit for bit, and reports no blow-up.
    let other = if which == Which::Fluid { Which::Solid } else { Which::Fluid };
    assert_eq!(replay(&log, other).unwrap_or_else(|e| panic!("{e}")).blow_up, None);
}

/// The elastic gate (paper 5.4, the experiment's rubber) at the paper's coarsest
/// spacing through the three processes to t = 0.14 s, past its first peak
/// (at t = 0.116 s): the free end moves
/// downstream and its peak horizontal displacement is within 25 % of the
/// experiment's (Antoci et al. 2007: 46.0 mm at t = 0.16 s), and no fluid
/// particle enters the gate (the run would stop on it). Measured: 36.4 mm at
/// t = 0.116 s, -20.8 % (the 12 MPa gate opens less than the experiment at
/// every dp, BENCHMARKS.md).
#[test]
fn coarse_elastic_gate_deflects_downstream_like_the_experiment() {
    let out = tmp("gate");
    let o = run_case("elastic_gate.toml", &out, &["run.end_time=0.14", "run.log_every=0", "run.vtk=false"]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("elastic_gate_probes.csv")).unwrap();
    let ux = csv_column(&csv, 1);
    let peak = ux.iter().cloned().fold(f64::MIN, f64::max);
    let min = ux.iter().cloned().fold(f64::MAX, f64::min);
    println!("gate peak ux {peak:.5} m (experiment 0.04602), most negative {min:.5}");
    assert!(min > -0.002, "the gate moved upstream: {min}");
    assert!((peak - 0.04602).abs() < 0.25 * 0.04602, "peak {peak}");
    assert!(out.join("elastic_gate_ux.png").exists());
}

/// The multi-rate option against the paper's one exchange per fluid step, on
/// the shipped obstacle (dp 0.0024) to t = 0.2 s, where the wave has bent it
/// about 36 mm: with k = 3 fluid steps per exchange the top corner's
/// displacement stays within 5 % of the peak in RMS over the run (measured:
/// 2.5 %; the steep rising flank lags up to 2.5 ms, 2.8 mm at t = 0.192 s),
/// with a third of the exchanges. (Over the full 0.5 s the peaks differ by
/// 0.7 %, BENCHMARKS.md.)
#[test]
fn multi_rate_exchange_matches_one_exchange_per_step() {
    let run = |k: u32| {
        let out = tmp(&format!("multirate{k}"));
        let o = cosim()
            .arg("run")
            .arg(case("dam_break_elastic_obstacle.toml"))
            .arg("--out")
            .arg(&out)
            .args(["--set", "run.end_time=0.2", "--set", "run.log_every=0", "--set", "run.vtk=false"])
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

/// Issue 5's goal for the obstacle, checked at the shipped dp 0.0024: the top
/// corner's displacement lies in the band of the two references (Meduri et
/// al. 2017, Ryzhakov et al. 2010; +-1 mm of digitisation) up to the first
/// peak of their mean, and ours peaks within 5 % of that mean. Run with the
/// fast options and delta-SPH (`fluid.density_diffusion = 0.1`); the count is
/// the coordinator's own (the probe's `band`, `sinks::compare::band`). Measured 42
/// of 43 in the band (the miss is a Meduri point 39 m/s from its
/// predecessor, faster than the solid's 20 m/s wave speed) and a peak 0.8 %
/// under the mean; the paper's scheme: 40 of 43 and 6.5 % under
/// (BENCHMARKS.md, "Density diffusion on the obstacle").
#[test]
fn obstacle_with_density_diffusion_stays_in_the_references_band() {
    let out = tmp("obstacle-band");
    let fast = ["fluid.kernel=wendland_c2", "coupling.fluid_substeps=3", "fluid.cfl=0.5", "fluid.density_diffusion=0.1"];
    let o = run_case("dam_break_elastic_obstacle.toml", &out, ["run.end_time=0.27", "run.log_every=0", "run.vtk=false"].iter().chain(&fast));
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
    let o = cosim()
        .arg("sweep")
        .arg(case("hydrostatic.toml"))
        .arg("--out")
        .arg(&rep)
        .args(["--repeat", "3", "--set", "run.end_time=0.1", "--set", "run.vtk=false", "--set", "fluid.dp=0.04,0.03"])
        .output()
        .unwrap();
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

/// `cosim time -- CMD`: the command's own exit code, its wall time and (on
/// Linux) the machine's CPU shares over it; a command that cannot start is
/// named, with exit code 2.
#[test]
fn time_reports_a_command_and_passes_on_its_exit_code() {
    // Long enough for the counters (100 ticks a second) to move.
    let o = cosim().args(["time", "--", "sh", "-c", "sleep 0.1; exit 3"]).output().unwrap();
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    let t = text(&o);
    assert!(t.contains("wall time: "), "{t}");
    if cfg!(target_os = "linux") {
        assert!(t.contains("host: ") && t.contains("% stolen by the hypervisor"), "{t}");
    }
    let o = cosim().args(["time", "--", "/no/such/solver"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("cannot run /no/such/solver"), "{}", text(&o));
}
