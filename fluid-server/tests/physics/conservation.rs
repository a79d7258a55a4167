use crate::common;
use common::*;
use cosim_proto::PairSweep;
use wcsph::FluidSolver;
use wcsph::Solver as _;

/// A 0.4 x 0.4 m blob in a 4 x 4 m domain, no walls, no gravity.
fn free_blob() -> cosim_proto::FluidConfig {
    let mut cfg = paper_fluid(0.02, 0.5);
    cfg.gravity_y = 0.0;
    cfg.domain = Some(prect(-2.0, -2.0, 2.0, 2.0));
    cfg.fluid_blocks.push(prect(-0.2, -0.2, 0.2, 0.2));
    cfg
}

/// A free blob with no walls and no gravity, set moving with a shear and a
/// translation: mass is exact and linear momentum conserved to round-off,
/// also with the kernel-gradient correction (whose blend to the identity at
/// the blob's free surface is then exercised).
#[test]
fn free_blob_conserves_mass_and_momentum() {
    for correction in [false, true] {
        blob_momentum(correction);
    }
}

fn blob_momentum(correction: bool) {
    let mut cfg = free_blob();
    cfg.kernel_correction = correction;
    let mut s = FluidSolver::new(cfg).unwrap();
    // Give it a velocity field: uniform drift plus a vortex.
    let n = s.parts.n_fluid;
    for i in 0..n {
        let (x, y) = (s.parts.x[0][i], s.parts.x[1][i]);
        s.parts.v[0][i] = 0.3 - 2.0 * y;
        s.parts.v[1][i] = 0.1 + 2.0 * x;
    }
    let st0 = s.stats();
    for _ in 0..20 {
        let (_, _, st) = s.advance(s.t, 0.01, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
    }
    let st = s.stats();
    assert_eq!(st.mass, st0.mass, "mass is exact");
    let scale = st0.mass * 1.0;
    let (dx, dy) = ((st.momentum_x - st0.momentum_x).abs(), (st.momentum_y - st0.momentum_y).abs());
    println!("correction {correction}: momentum drift {dx:.3e} {dy:.3e} of {scale:.3e}, {} steps", s.step);
    assert!(dx < 1e-10 * scale && dy < 1e-10 * scale, "momentum drift {dx} {dy}");
}

/// Thread count does not change the bits, with either pair sweep and with
/// the kernel-gradient correction.
#[test]
fn results_do_not_depend_on_thread_count() {
    let run = |threads: usize, (sweep, correction): (PairSweep, bool)| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut cfg = with_tank(paper_fluid(0.04, 0.4), 0.8, 0.6);
            cfg.fluid_blocks.push(prect(0.0, 0.0, 0.3, 0.4));
            cfg.pair_sweep = sweep as i32;
            cfg.kernel_correction = correction;
            let mut s = FluidSolver::new(cfg).unwrap();
            s.advance(0.0, 0.05, None).unwrap();
            let snap = s.snapshot(true);
            (snap.x, snap.y, snap.pressure, s.stats().kinetic_energy)
        })
    };
    for sweep in [(PairSweep::Symmetric, false), (PairSweep::Gather, false), (PairSweep::Symmetric, true)] {
        let a = run(1, sweep);
        for threads in [2, 3] {
            let b = run(threads, sweep);
            assert!(a.0 == b.0 && a.1 == b.1 && a.2 == b.2 && a.3.to_bits() == b.3.to_bits(), "{sweep:?}, {threads} threads");
        }
    }
}

/// The symmetric sweep (each pair once) and the gather (each particle over
/// all its neighbours) give the same rates to round-off: accelerations and
/// density rates of a dam break in a tank, with delta-SPH and the no-attraction
/// floor on so that every pair term is exercised, after one step (the state
/// then differs by round-off only).
#[test]
fn symmetric_sweep_matches_the_gather() {
    let run = |sweep: PairSweep| {
        let mut cfg = with_tank(paper_fluid(0.02, 0.4), 0.8, 0.6);
        cfg.fluid_blocks.push(prect(0.0, 0.0, 0.3, 0.4));
        cfg.density_diffusion = 0.1;
        cfg.no_wall_attraction = true;
        cfg.pair_sweep = sweep as i32;
        let mut s = FluidSolver::new(cfg).unwrap();
        // A velocity field, so that the viscosity and continuity terms are not zero.
        for i in 0..s.parts.n_fluid {
            let (x, y) = (s.parts.x[0][i], s.parts.x[1][i]);
            s.parts.v[0][i] = 0.5 * y - 0.2 * x;
            s.parts.v[1][i] = 0.3 * x;
        }
        let dt = s.stable_dt();
        s.advance(0.0, dt, None).unwrap();
        let nf = s.parts.n_fluid;
        (s.parts.a[0][..nf].to_vec(), s.parts.a[1][..nf].to_vec(), s.parts.drho[..nf].to_vec())
    };
    let (a, b) = (run(PairSweep::Symmetric), run(PairSweep::Gather));
    let worst = |u: &[f64], v: &[f64]| {
        let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        u.iter().zip(v).fold(0.0f64, |m, (p, q)| m.max((p - q).abs())) / scale
    };
    let (ex, ey, ed) = (worst(&a.0, &b.0), worst(&a.1, &b.1), worst(&a.2, &b.2));
    println!("largest difference over the largest value: ax {ex:.2e}, ay {ey:.2e}, drho {ed:.2e}");
    assert!(a.0 != b.0, "the two sweeps should sum in different orders");
    assert!(ex < 1e-10 && ey < 1e-10 && ed < 1e-10, "{ex} {ey} {ed}");
}

/// The kernel-gradient correction needs the symmetric sweep: with the
/// gather it is refused at Configure, naming both.
#[test]
fn kernel_correction_with_the_gather_is_refused() {
    let mut cfg = free_blob();
    cfg.kernel_correction = true;
    cfg.pair_sweep = PairSweep::Gather as i32;
    let e = FluidSolver::new(cfg).err().expect("refused").to_string();
    assert!(e.contains("kernel_correction") && e.contains("SYMMETRIC"), "{e}");
}

/// Both sweeps find every pair within the kernel's support, and only those:
/// their pair counts after a few steps of a dam break (particles off the
/// lattice) equal a brute-force count over all fluid-fluid and fluid-dummy
/// pairs at the same positions; on the initial lattice an interior particle
/// of the Gaussian (3h = 3.99 dp) has 44 neighbours.
#[test]
fn pair_counts_match_brute_force() {
    for sweep in [PairSweep::Symmetric, PairSweep::Gather] {
        let mut cfg = with_tank(paper_fluid(0.02, 0.4), 0.8, 0.6);
        cfg.fluid_blocks.push(prect(0.0, 0.0, 0.3, 0.4));
        cfg.pair_sweep = sweep as i32;
        let mut s = FluidSolver::new(cfg).unwrap();
        s.advance(0.0, 0.02, None).unwrap();
        let (nf, n) = (s.parts.n_fluid, s.parts.len());
        let r2max = s.kernel().support().powi(2);
        let (x, y) = (&s.parts.x[0], &s.parts.x[1]);
        let mut brute = [0u64; 2];
        for i in 0..nf {
            for j in i + 1..n {
                if (x[i] - x[j]).powi(2) + (y[i] - y[j]).powi(2) < r2max {
                    brute[usize::from(j >= nf)] += 1;
                }
            }
        }
        assert_eq!(s.pair_counts(), brute, "{sweep:?}");
        assert!(brute[1] > 0, "the fluid should meet the walls");
    }
    // The lattice: 44 neighbours (i^2 + j^2 <= 15) in the blob's interior.
    let s = FluidSolver::new(free_blob()).unwrap();
    let (x, y, nf) = (&s.parts.x[0], &s.parts.x[1], s.parts.n_fluid);
    let r2max = s.kernel().support().powi(2);
    let centre = (0..nf).min_by(|&a, &b| (x[a].powi(2) + y[a].powi(2)).total_cmp(&(x[b].powi(2) + y[b].powi(2)))).unwrap();
    let near = (0..nf).filter(|&j| j != centre && (x[centre] - x[j]).powi(2) + (y[centre] - y[j]).powi(2) < r2max).count();
    assert_eq!(near, 44);
}

/// Dam break (a column a wide, 2a high) at spacing 0.04 a with the given CFL
/// factor of Eq. 24: the surge front Z/a beside Martin & Moyce (1952), n^2 = 2,
/// at each experiment time T = t sqrt(2 g / a) in 1.5..3.5, as (T, ours, theirs).
fn dam_break_fronts(cfl: f64) -> Vec<(f64, f64, f64)> {
    let a = 1.0;
    let mut cfg = with_tank(paper_fluid(0.04, 2.0 * a), 4.0 * a, 3.0 * a);
    cfg.cfl = cfl;
    cfg.fluid_blocks.push(prect(0.0, 0.0, a, 2.0 * a));
    cfg.probes.push(probe("front", cosim_proto::ProbeKind::ProbeFrontX, 0.0, 0.0));
    let mut s = FluidSolver::new(cfg).unwrap();
    let exp: Vec<(f64, f64)> = include_str!("../../../cases/reference/martin_moyce1952_n2_2_a2.25in.tsv")
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect();
    let tscale = (2.0 * 9.8 / a).sqrt();
    let mut out = Vec::new();
    for &(tt, z) in exp.iter().filter(|(tt, _)| *tt >= 1.5 && *tt <= 3.5) {
        let (_, _, st) = s.advance(s.t, tt / tscale - s.t, None).unwrap();
        assert!(st.blow_up.is_none(), "cfl {cfl}: {:?}", st.blow_up);
        out.push((tt, s.probe_values()[0] / a, z));
    }
    out
}

/// The paper's step (CFL 0.25): the front within 10 % of the experiment over
/// T = 1.5..3.5. The experiment's first points (T < 1.5) lag every simulation
/// while its gate is still being lifted; at T = 1.2 we are +10.3 % at this spacing.
#[test]
fn dam_break_front_within_ten_percent_of_experiment() {
    let mut worst: f64 = 0.0;
    for (tt, front, z) in dam_break_fronts(0.25) {
        println!("T = {tt:.3}: Z/a = {front:.3} vs {z:.3} ({:+.1} %)", 100.0 * (front - z) / z);
        worst = worst.max((front - z).abs() / z);
    }
    assert!(worst < 0.10, "worst front error {worst}");
}

/// Option `cfl` (Eq. 24's 0.25 raised to 0.8, a step 3.2 times longer): the
/// Stormer-Verlet step stays stable and the front stays within 1 % of a of the
/// paper's step at every experiment time (measured: 0.0058 a at most), so the
/// larger step changes the answer much less than the model's error does.
#[test]
fn dam_break_front_at_cfl_0_8_matches_the_papers_step() {
    let (paper, large) = (dam_break_fronts(0.25), dam_break_fronts(0.8));
    let mut worst: f64 = 0.0;
    for ((tt, zp, z), (_, zl, _)) in paper.iter().zip(&large) {
        println!("T = {tt:.3}: Z/a = {zl:.4} at CFL 0.8 vs {zp:.4} at 0.25 (experiment {z:.3})");
        worst = worst.max((zl - zp).abs());
        assert!((zl - z).abs() / z < 0.10, "cfl 0.8 front off the experiment at T = {tt}");
    }
    assert!(worst < 0.01, "largest front difference {worst} a");
}

/// A blob falling through the bottom of the domain: by default the first
/// particle out stops the run as a blow-up; with `remove_escaped` the particles
/// that leave are removed, the rest go on, and the mass left plus the mass
/// removed is the initial mass.
#[test]
fn escaped_particles_stop_the_run_or_are_removed() {
    let mut cfg = paper_fluid(0.02, 0.2);
    cfg.domain = Some(prect(-1.0, -0.25, 1.0, 1.0));
    cfg.fluid_blocks.push(prect(-0.1, -0.1, 0.1, 0.1));
    let mut stop = FluidSolver::new(cfg.clone()).unwrap();
    let (_, _, st) = stop.advance(0.0, 0.22, None).unwrap();
    let b = st.blow_up.expect("the first particle out stops the run");
    assert!(b.reason.contains("left the domain"), "{}", b.reason);
    assert!(b.time > 0.15 && b.time < 0.2, "first out at {} s (free fall: 0.175 s)", b.time);

    cfg.remove_escaped = true;
    let mut s = FluidSolver::new(cfg).unwrap();
    let (n0, m0) = (s.parts.n_fluid, s.total_mass());
    let mut removed = 0;
    let mut t = 0.0;
    while t < 0.22 - 1e-12 {
        let (_, _, st) = s.advance(t, 0.01, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        removed += st.escaped;
        if st.escaped > 0 {
            assert!(st.first_escape.as_ref().unwrap().reason.contains("removed"));
        }
        t += 0.01;
    }
    let n = s.parts.n_fluid;
    println!("removed {removed} of {n0}; mass left {:.12e} + removed {:.12e} vs {m0:.12e}", s.total_mass(), s.escaped_mass());
    assert!(removed > 0 && n > 0, "some but not all removed: {removed} of {n0}");
    assert_eq!(n as u64 + removed, n0 as u64);
    assert!((s.total_mass() + s.escaped_mass() - m0).abs() <= 1e-12 * m0, "mass balance");
    assert!((0..n).all(|i| s.parts.x[1][i] >= -0.25), "no particle left outside");
    let snap = s.snapshot(true);
    assert_eq!(snap.fluid_count as usize, n);
}

/// An interval within the stable step is one substep, also late in a run,
/// where an ulp of t is larger than 1e-12 of the step (the loop once took a
/// second, sliver substep for the rounding of t + dt).
#[test]
fn one_substep_per_stable_interval_at_large_t() {
    let mut s = FluidSolver::new(free_blob()).unwrap();
    s.t = 1000.0;
    for _ in 0..50 {
        let dt = s.stable_dt();
        let (_, _, st) = s.advance(s.t, dt, None).unwrap();
        assert_eq!(st.substeps, 1, "at t = {}", s.t);
    }
}
