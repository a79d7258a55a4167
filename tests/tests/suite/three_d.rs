//! A 3-D case through every workflow a 2-D case has: `cosim run` against
//! its reference, `cosim log info`, `cosim replay` bit for bit, and a run
//! resumed from its checkpoint to the same probe CSV.
use cosim_tests::*;

/// `hydrostatic_3d` as shipped (dp 0.02, 6 000 fluid particles, 1 s): the
/// bed pressure within 1 % of rho g (H - z) (measured +0.09 %) and the
/// gauge's surface height within 1 % of H (0.03 %); the log says 3-D and
/// replays bit for bit.
#[test]
fn hydrostatic_3d_settles_and_its_log_replays_bit_for_bit() {
    let out = tmp("hydrostatic-3d");
    let o = run_case("hydrostatic_3d.toml", &out, &["run.vtk=false"]);
    assert!(o.status.success(), "{}", text(&o));
    let s = summary(&out);
    for name in ["p_bed", "h_gauge"] {
        let e = s.probes.errors.iter().find(|e| e.measure.starts_with(name)).unwrap_or_else(|| panic!("{name}: no error in the summary: {:?}", s.probes.errors));
        assert!(e.value.abs() < 0.01, "{}: {}", e.measure, e.value);
    }
    let log = out.join("hydrostatic_3d.mcap");
    let info = cosim().args(["log", "info"]).arg(&log).output().unwrap();
    assert!(text(&info).contains("fluid: 3-D, dp 0.02 m, 6000 fluid"), "{}", text(&info));
    let r = cosim().args(["replay", "--solver", "fluid"]).arg(&log).output().unwrap();
    assert!(r.status.success() && text(&r).contains("identical to the log, bit for bit"), "{}", text(&r));
}

/// A 3-D run resumed from its checkpoint at 0.2 s writes the probe CSV of
/// the run that went straight to 0.3 s, byte for byte.
#[test]
fn a_3d_run_resumed_from_its_checkpoint_writes_the_same_probes() {
    let out = tmp("hydrostatic-3d-checkpoint");
    let o = run_case("hydrostatic_3d.toml", &out, &["run.vtk=false", "run.end_time=0.3", "run.checkpoint_interval=0.2"]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = out.join("hydrostatic_3d_probes.csv");
    let straight = std::fs::read(&csv).unwrap();
    let r = cosim().args(["run", "--resume"]).arg(&out).output().unwrap();
    assert!(r.status.success() && text(&r).contains("resumed from the checkpoint at step 20"), "{}", text(&r));
    assert_eq!(std::fs::read(&csv).unwrap(), straight);
}

/// `dam_break_slab` at dp 0.05 (a slab 0.5 m = 10 particles thick,
/// periodic along y, 8 000 fluid particles, as its log says) to t = 0.2 s against the 2-D
/// dam break at the same spacing: the surge front within 1 % at every probe
/// row (measured: at most 0.39 %, the slab ahead; its front is the most
/// advanced of ten copies of each 2-D particle). The tank is cut to 2.1 m
/// high in both, which the water does not reach by then.
#[test]
fn the_dam_break_slab_runs_as_the_2d_dam_break() {
    let end = ["run.end_time=0.2", "run.vtk=false", "fluid.dp=0.05", "fluid.tank.height=2.1"];
    let (slab, flat) = (tmp("slab"), tmp("slab-2d"));
    let thick = ["domain=[-0.2, 0.0, -0.2, 4.2, 0.5, 4.0]", "fluid.blocks=[[0.0, 0.0, 0.0, 1.0, 0.5, 2.0]]", "fluid.tank.breadth=0.5"];
    let o = run_case("dam_break_slab.toml", &slab, end.iter().chain(&thick));
    assert!(o.status.success(), "{}", text(&o));
    let info = cosim().args(["log", "info"]).arg(slab.join("dam_break_slab.mcap")).output().unwrap();
    assert!(text(&info).contains("fluid: 3-D periodic along y, dp 0.05 m, 8000 fluid"), "{}", text(&info));
    let o = run_case("dam_break.toml", &flat, &end);
    assert!(o.status.success(), "{}", text(&o));
    let front = |dir: &std::path::Path, name: &str| csv_column(&std::fs::read_to_string(dir.join(format!("{name}_probes.csv"))).unwrap(), 1);
    let (a, b) = (front(&slab, "dam_break_slab"), front(&flat, "dam_break"));
    assert_eq!(a.len(), b.len());
    assert_eq!(a.len(), 21);
    let worst = a.iter().zip(&b).map(|(s, f)| ((s - f) / f).abs()).fold(0.0, f64::max);
    println!("slab against 2-D: largest front difference {:.3} %", 100.0 * worst);
    assert!(worst < 0.01, "the slab's front is {worst} off the 2-D one");
    assert_eq!(summary(&slab).fluid.particles, 8000);
}

/// `hydrostatic_elastic_plate_3d` (the hydrostatic plate as a 3-D slab
/// between side walls, dp 0.005: 3 200 fluid and 828 solid particles) to
/// 0.2 s: the fluid's load on the plate, the 3-D interface's p dA n summed
/// over the pushed-forward face areas, within 5 % of rho g H A over
/// 0.1-0.2 s (measured +1.5 %: the plate still swings, and the load with
/// it; settled, 4.2 % short); the log says 3-D and
/// replays bit for bit for the solid (the 3-D fluid's replay: above).
#[test]
fn the_3d_plate_carries_the_water_and_its_log_replays() {
    let out = tmp("hydrostatic-plate-3d");
    let o = run_case("hydrostatic_elastic_plate_3d.toml", &out, &["run.vtk=false", "run.end_time=0.2"]);
    assert!(o.status.success(), "{}", text(&o));
    let csv = std::fs::read_to_string(out.join("hydrostatic_elastic_plate_3d_probes.csv")).unwrap();
    let (t, f) = (csv_column(&csv, 0), csv_column(&csv, 2));
    let late: Vec<f64> = t.iter().zip(&f).filter(|(t, _)| **t >= 0.1).map(|(_, f)| *f).collect();
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    let expect = -1000.0 * 9.81 * 0.1 * 0.2 * 0.02;
    assert!(late.len() > 20 && (mean / expect - 1.0).abs() < 0.05, "load {mean} N against {expect} N");
    let log = out.join("hydrostatic_elastic_plate_3d.mcap");
    let info = cosim().args(["log", "info"]).arg(&log).output().unwrap();
    assert!(text(&info).contains("fluid: 3-D"), "{}", text(&info));
    for side in ["solid"] {
        let r = cosim().args(["replay", "--solver", side]).arg(&log).output().unwrap();
        assert!(r.status.success() && text(&r).contains("identical to the log, bit for bit"), "{side}: {}", text(&r));
    }
}

/// `oscillating_plate_3d` coarse (H/dp = 5, a slab 8 particles deep,
/// periodic along z: 2 160 solid particles) to one period against the 2-D
/// plate at the same spacing and kernel: the tip's curve within 1 % of the
/// peak at every probe row (measured 0.17 %; as shipped, H/dp = 10 over two
/// periods, 0.19 %).
#[test]
fn the_oscillating_plate_slab_runs_as_the_2d_plate() {
    let common = ["run.vtk=false", "run.end_time=0.26", "solid.dp=0.004"];
    let (slab, flat) = (tmp("plate-slab"), tmp("plate-slab-2d"));
    let deep = ["domain=[-0.3, -0.4, 0.0, 0.5, 0.4, 0.032]", "solid.bodies.0.rect=[-0.016, -0.01, 0.0, 0.2, 0.01, 0.032]", "probes.0.z=0.016"];
    let o = run_case("oscillating_plate_3d.toml", &slab, common.iter().chain(&deep));
    assert!(o.status.success(), "{}", text(&o));
    let plane = ["solid.kernel=\"wendland_c2\"", "solid.bodies.0.rect=[-0.016, -0.01, 0.2, 0.01]"];
    let o = run_case("oscillating_plate.toml", &flat, common.iter().chain(&plane));
    assert!(o.status.success(), "{}", text(&o));
    let tip = |dir: &std::path::Path, name: &str| csv_column(&std::fs::read_to_string(dir.join(format!("{name}_probes.csv"))).unwrap(), 1);
    let (a, b) = (tip(&slab, "oscillating_plate_3d"), tip(&flat, "oscillating_plate"));
    assert_eq!(a.len(), b.len());
    let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let worst = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(peak > 0.1 && worst < 0.01 * peak, "the slab's tip {worst} off the 2-D plate's (peak {peak})");
}
