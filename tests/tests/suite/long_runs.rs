//! Short, coarse versions of the long and perturbed runs of RESULTS.md
//! ("Long and perturbed runs"), each held to its stated bound: the resting
//! tank stays at rest, the sloshing tank keeps its particles and stays
//! weakly compressible, a jittered dam break's front stays with the
//! lattice's, and the strip in tension and compression follows its stress
//! model's uniaxial curve without clumping. (The oscillating plate's energy
//! is `tlsph`'s `the_oscillating_plate_never_gains_energy`.)
use cosim_tests::*;

/// The probe CSV a run wrote: its header and its rows.
fn probes(out: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let s = summary(out);
    let text = std::fs::read_to_string(s.probes.csv.expect("the run writes probes")).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    (head, lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect())
}

/// `cosim log steps LOG --csv FILE` once: the columns `names` of every step.
fn steps_columns<const N: usize>(out: &std::path::Path, case: &str, names: [&str; N]) -> [Vec<f64>; N] {
    let csv = out.join("steps.csv");
    let o = cosim().args(["log", "steps"]).arg(out.join(format!("{case}.mcap"))).arg("--csv").arg(&csv).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    names.map(|name| csv_column(&text, head.iter().position(|c| *c == name).unwrap_or_else(|| panic!("no column {name}"))))
}

fn run_ok(case: &str, out: &std::path::Path, sets: &[&str]) -> cosim::RunSummary {
    let o = run_case(&format!("{case}.toml"), out, sets);
    assert!(o.status.success(), "{case}: {}", text(&o));
    let s = summary(out);
    assert!(s.blow_up.is_none(), "{case}: {:?}", s.blow_up);
    assert_eq!((s.steps.escaped, s.steps.penetrations), (0, 0), "{case}: particles escaped or entered a wall");
    s
}

/// The resting tank at dp = 0.04 for 4 s: no particle leaves; after the
/// first second's settling no fluid particle is faster than 0.05 % of c_f
/// (the 20 s run at dp = 0.02: 2.8e-3 m/s late, 1.3e-4 c_f).
#[test]
fn the_resting_tank_stays_at_rest() {
    let out = tmp("long-tank");
    let s = run_ok("hydrostatic", &out, &["fluid.dp=0.04", "run.end_time=4", "run.vtk=false"]);
    let [t, v] = steps_columns(&out, "hydrostatic", ["t", "fluid_v_max"]);
    let late = t.iter().zip(&v).filter(|(t, _)| **t > 1.0).map(|(_, v)| *v).fold(0.0, f64::max);
    println!("largest fluid speed after 1 s: {late:.3e} m/s = {:.2e} c_f", late / s.fluid.sound_speed);
    assert!(late < 5e-4 * s.fluid.sound_speed, "a resting tank at {late} m/s (c_f {})", s.fluid.sound_speed);
}

/// The sloshing tank at dp = 0.04 for 5 s (four periods of the tank):
/// no particle leaves, the fluid stays under 0.1 c_f.
#[test]
fn the_sloshing_tank_keeps_its_particles() {
    let out = tmp("long-slosh");
    let s = run_ok("sloshing_tank", &out, &["fluid.dp=0.04", "run.end_time=5", "run.vtk=false", "run.log_every=0"]);
    let mach = s.fluid.peak_speed / s.fluid.sound_speed;
    println!("peak fluid speed {:.3} m/s = {mach:.3} c_f", s.fluid.peak_speed);
    assert!(mach < 0.1, "the sloshing fluid reached {mach} c_f");
}

/// The dam break at dp = 0.04 to 0.4 s from lattices jittered by 5 % of
/// dp (two seeds): the front within 1.5 % of the lattice's (at dp = 0.02
/// the four seeds spread over 0.7 %).
#[test]
fn a_jittered_dam_break_keeps_its_front() {
    let front = |jitter: &str, seed: &str| {
        let out = tmp(&format!("long-dam-{jitter}-{seed}"));
        let sets = ["fluid.dp=0.04", "run.end_time=0.4", "run.vtk=false", "run.log_every=0", jitter, seed];
        run_ok("dam_break", &out, &sets);
        *probes(&out).1.last().unwrap().last().unwrap()
    };
    let lattice = front("fluid.jitter=0", "fluid.seed=1");
    for seed in ["fluid.seed=1", "fluid.seed=2"] {
        let z = front("fluid.jitter=0.05", seed);
        println!("{seed}: front {z:.4} m against the lattice's {lattice:.4} m");
        assert!((z - lattice).abs() < 0.015 * lattice, "{seed}: front {z} against the lattice's {lattice}");
    }
}

/// The nominal stress P = fx / H of the uniaxial strip in plane stress as
/// a function of the axial stretch l, and the lateral stretch, for the
/// paper's law (Hooke on the Euler-Almansi strain, P = J sigma / l) and St
/// Venant-Kirchhoff (P = l S).
fn uniaxial(model: &str, e: f64, nu: f64, l: f64) -> (f64, f64) {
    match model {
        "paper" => {
            let s = 1.0 - 1.0 / (l * l); // 2 e_11
            (0.5 * e * s / (1.0 + nu * s).sqrt(), 1.0 / (1.0 + nu * s).sqrt())
        }
        _ => {
            let g = 0.5 * (l * l - 1.0); // E_11
            (e * l * g, (1.0 - 2.0 * nu * g).sqrt())
        }
    }
}

/// The stretch of the uniaxial curve at nominal stress p (bisection; both
/// curves rise monotonically over the bracket).
fn stretch_at(model: &str, e: f64, nu: f64, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.7, 1.6);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if uniaxial(model, e, nu, mid).0 < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The strip of `cases/elastic_strip.toml` as shipped (Bonet-Lok gradient,
/// no hourglass control), pulled to 2 % and 33 % strain with the paper's
/// law, to 2 % with St Venant-Kirchhoff, and pushed below Euler's load
/// (0.1 %): the strain between x = 0.05 and 0.15 m within 1 % (of the
/// strain) of the law's uniaxial curve and the strip straight. Pulled to
/// 2 % without hourglass control its lattice pairs up (a zero-energy mode
/// the ends' load and clamp drive): the pair stretches spread more than
/// five times the strain beyond the principal stretches; with the control
/// at 0.1 less than twice.
#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn the_strip_follows_its_law_and_pairs_up_without_hourglass_control() {
    let (e, nu, h) = (1.0e6, 0.4, 0.02);
    for (fx, model, hourglass) in [(400.0, "paper", 0.0), (400.0, "paper", 0.1), (4000.0, "paper", 0.0), (400.0, "svk", 0.0), (-20.0, "paper", 0.0)] {
        let out = tmp(&format!("long-strip-{fx}-{model}-{hourglass}"));
        let (load, law, hg) = (format!("solid.loads.0.fx={fx}"), format!("solid.stress_model=\"{model}\""), format!("solid.hourglass={hourglass}"));
        run_ok("elastic_strip", &out, &[load.as_str(), law.as_str(), hg.as_str(), "run.vtk=false", "run.log_every=0"]);
        let (head, rows) = probes(&out);
        let col = |name: &str| head.iter().position(|c| c.starts_with(&format!("{name}:"))).unwrap_or_else(|| panic!("no probe column {name} in {head:?}"));
        let last = rows.last().unwrap();
        let strain = (last[col("ux_x0.15")] - last[col("ux_x0.05")]) / 0.1;
        let l1 = stretch_at(model, e, nu, fx / h);
        let (_, l2) = uniaxial(model, e, nu, l1);
        let (smin, smax, uy) = (last[col("stretch_min")], last[col("stretch_max")], last[col("uy_tip")]);
        let spread = (l1.min(l2) - smin).max(smax - l1.max(l2)) / (l1 - 1.0).abs();
        println!("fx {fx} N/m, {model}, hourglass {hourglass}: strain {strain:.5} against {:.5}; pair stretches {smin:.5} .. {smax:.5} against {:.5} .. {:.5} ({spread:.2} strains beyond); tip uy {uy:.2e} m", l1 - 1.0, l1.min(l2), l1.max(l2));
        assert!((strain - (l1 - 1.0)).abs() < 0.01 * (l1 - 1.0).abs(), "fx {fx}, {model}: strain {strain} against {}", l1 - 1.0);
        assert!(uy.abs() < 1e-9, "fx {fx}, {model}: the strip bent, tip uy {uy}");
        if fx == 400.0 && model == "paper" {
            if hourglass > 0.0 {
                assert!(spread < 2.0, "hourglass {hourglass}: the pairs spread {spread} strains beyond the uniform field's");
            } else {
                assert!(spread > 5.0, "no hourglass control: the pairs spread only {spread} strains beyond the uniform field's");
            }
        }
    }
}
