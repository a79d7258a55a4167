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
