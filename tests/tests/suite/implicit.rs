//! The implicit scheme (`coupling.scheme = "implicit"`) on the coarse
//! hydrostatic plate over 0.2 s (its first swing down, back and down
//! again): it reaches the explicit scheme's deflection; with the paper's
//! full Eq. 8 (the solid's acceleration in the dummies' pressure) the
//! explicit scheme blows up within a hundred steps and the implicit one runs;
//! and its log, every take of every step, replays bit for bit.
use cosim_tests::*;

const IMPLICIT: &str = "coupling.scheme=\"implicit\"";
const FULL_EQ8: &str = "coupling.interface_force.solid_acceleration=whole";

fn plate(out: &std::path::Path, extra: &[&str]) -> (std::process::Output, Vec<f64>) {
    let sets: Vec<&str> = COARSE_PLATE.iter().copied().chain(["run.end_time=0.2", "run.vtk=false", "run.log_every=0"]).chain(extra.iter().copied()).collect();
    let o = run_case("hydrostatic_elastic_plate.toml", out, &sets);
    let csv = std::fs::read_to_string(out.join("hydrostatic_elastic_plate_probes.csv")).unwrap_or_default();
    (o, if csv.is_empty() { Vec::new() } else { csv_column(&csv, 1) })
}

/// (largest, RMS) difference of two probe curves over the first's peak.
fn apart(a: &[f64], b: &[f64]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d: Vec<f64> = a.iter().zip(b).map(|(p, q)| (p - q).abs()).collect();
    (d.iter().fold(0.0f64, |m, v| m.max(*v)) / peak, (d.iter().map(|v| v * v).sum::<f64>() / d.len() as f64).sqrt() / peak)
}

/// The same physics, both schemes: the curves within 3 % of the peak
/// (13.6 mm) at every probe time and 1 % in RMS (measured 1.33 % and
/// 0.60 %), in at most 3 takes per step (measured 2.14), every step
/// converged.
#[test]
fn the_implicit_scheme_reaches_the_explicit_deflection() {
    let (out_e, out_i) = (tmp("plate-explicit"), tmp("plate-implicit"));
    let (o, e) = plate(&out_e, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let (o, i) = plate(&out_i, &[IMPLICIT]);
    assert!(o.status.success(), "{}", text(&o));
    let (max, rms) = apart(&e, &i);
    let it = summary(&out_i).steps.implicit.expect("the implicit scheme's counts");
    println!("implicit vs explicit: largest {:.2} %, RMS {:.2} % of the peak; {:.2} takes per step (at most {})", 100.0 * max, 100.0 * rms, it.mean, it.max);
    assert!(max < 0.03 && rms < 0.01, "implicit {i:?} vs explicit {e:?}");
    assert!(it.mean <= 3.0 && it.not_converged == 0, "{it:?}");
}

/// Eq. 8 in full: the explicit step's added-mass feedback blows it up
/// (measured at step 10); the implicit scheme runs the 0.2 s, within 5 %
/// of the peak of the explicit scheme without a_s (measured 3.61 %; RMS
/// 1.74 %, under 3 %).
#[test]
fn the_full_eq8_blows_up_the_explicit_scheme_and_not_the_implicit() {
    let (out_x, out_i, out_e) = (tmp("plate-eq8-explicit"), tmp("plate-eq8-implicit"), tmp("plate-eq8-reference"));
    let (o, _) = plate(&out_x, &[FULL_EQ8]);
    assert!(!o.status.success(), "{}", text(&o));
    let s = summary(&out_x);
    let b = s.blow_up.expect("a blow-up");
    assert!(s.steps.coupled < 100 && b.reason.contains("above the sound speed"), "{b:?} at step {}", s.steps.coupled);
    let (o, i) = plate(&out_i, &[FULL_EQ8, IMPLICIT]);
    assert!(o.status.success(), "{}", text(&o));
    let (o, e) = plate(&out_e, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let (max, rms) = apart(&e, &i);
    println!("full Eq. 8, implicit, vs the explicit scheme without a_s: largest {:.2} %, RMS {:.2} % of the peak", 100.0 * max, 100.0 * rms);
    assert!(max < 0.05 && rms < 0.03, "implicit {i:?} vs explicit {e:?}");
}

/// The gate's full Eq. 8 under the implicit scheme on Eq. 24's common step,
/// coarse (dp 1.25 mm, 4 rows through the gate), over 5 ms: with a_s whole
/// in Eq. 22's pressure the bottom face's end particle runs away (measured:
/// solid particle 1 past the solid's sound speed at 1.34 ms, the shipped
/// dp 1 mm at 0.74 ms); with its normal part alone
/// (`coupling.interface_force.solid_acceleration = "normal"`) the run is clean, in at most 4
/// takes per step (measured 3.71).
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn the_gates_full_eq8_runs_with_the_normal_acceleration() {
    let gate = |out: &std::path::Path, normal: &str| {
        let sets = [IMPLICIT, FULL_EQ8, "coupling.subcycle=false", "fluid.dp=0.00125", "solid.dp=0.00125", "run.end_time=0.005", "run.vtk=false", "run.log_every=0", normal];
        run_case("elastic_gate.toml", out, &sets)
    };
    let (whole, normal) = (tmp("gate-eq8-whole"), tmp("gate-eq8-normal"));
    let o = gate(&whole, "coupling.interface_force.solid_acceleration=whole");
    assert!(!o.status.success(), "{}", text(&o));
    let b = summary(&whole).blow_up.expect("a blow-up");
    assert!(b.solver == "solid-server" && b.particle == 1 && b.time < 0.003, "{b:?}");
    let o = gate(&normal, "coupling.interface_force.solid_acceleration=normal");
    assert!(o.status.success(), "{}", text(&o));
    let it = summary(&normal).steps.implicit.expect("the implicit scheme's counts");
    println!("the gate's full Eq. 8, a_s along the normal: {:.2} takes per step (at most {})", it.mean, it.max);
    assert!(it.mean <= 4.0 && it.not_converged == 0, "{it:?}");
}

/// Every take is logged and replayed: each solver re-driven through the
/// tentative takes and the retakes gives the log's bits.
#[test]
fn an_implicit_run_replays_take_by_take() {
    let out = tmp("plate-implicit-replay");
    let o = small_coupled(&out, &[IMPLICIT, FULL_EQ8]);
    assert!(o.status.success(), "{}", text(&o));
    let it = summary(&out).steps.implicit.expect("the implicit scheme's counts");
    let log = out.join("hydrostatic_elastic_plate.mcap");
    for solver in ["fluid", "solid"] {
        let r = cosim().args(["replay"]).arg(&log).args(["--solver", solver]).output().unwrap();
        assert!(r.status.success(), "{}", text(&r));
        assert!(text(&r).contains(&format!("replayed {} steps", it.takes)) && text(&r).contains("bit for bit"), "{}", text(&r));
    }
}
