//! The fluid in 3-D: the same source as 2-D (`Fluid<3>`), checked against
//! hydrostatics, conservation, and the 2-D fluid it reduces to.
use crate::common::*;
use cosim_proto::{Checkpointed as _, Kernel, ProbeKind, Retake as _};
use wcsph::{AnyFluid, Fluid, Solver as _};

/// A column 0.3 m deep in a 0.3 x 0.3 m box tank at dp = 0.02 (3 375
/// fluid particles), Wendland C2 with the kernel-gradient correction and
/// delta-SPH (0.1), 1 s: the pressure 0.05 m above the bed within 1 % of
/// rho g (H - z) over the last half second (measured -0.28 %), the
/// spurious speeds below 5 % of sqrt(gH) (2.6 %), no particle lost.
/// Without delta-SPH the free surface's particles keep moving at 0.5 m/s
/// (29 %) and the bed pressure is 1.2-1.6 % low, at either step.
#[test]
fn a_3d_column_settles_to_rho_g_h() {
    let (dp, depth) = (0.02, 0.3);
    let mut cfg = with_box_tank(paper_fluid(dp, depth), 0.3, 0.3, 0.4);
    cfg.kernel = Kernel::WendlandC2 as i32;
    cfg.kernel_correction = true;
    cfg.cfl = 0.8;
    cfg.density_diffusion = 0.1;
    cfg.fluid_blocks.push(pbox([0.0; 3], [0.3, 0.3, depth]));
    let z_probe = 0.05;
    cfg.probes.push(probe3("p", ProbeKind::ProbePressure, [0.15, 0.15, z_probe], true));
    let mut s = Fluid::<3>::new(cfg).unwrap();
    let n = s.parts.n_fluid;
    assert_eq!(n, 15 * 15 * 15);
    let (mut pmean, mut samples, mut vmax_late) = (0.0, 0, 0.0f64);
    for k in 0..20 {
        let (_, _, st) = s.advance(s.t, 0.05, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        if k >= 10 {
            pmean += s.probe_values()[0];
            samples += 1;
            vmax_late = vmax_late.max(st.v_max);
        }
    }
    let expect = 1000.0 * 9.8 * (depth - z_probe);
    let err = (pmean / samples as f64 - expect) / expect;
    println!("3-D column: bed pressure {:.1} Pa against {expect:.1} ({:+.2} %), late v_max {vmax_late:.4} m/s", pmean / samples as f64, 100.0 * err);
    assert!(err.abs() < 0.01, "bed pressure error {err}");
    assert!(vmax_late < 0.05 * (9.8 * depth).sqrt(), "spurious speed {vmax_late}");
    assert_eq!(s.parts.n_fluid, n);
}

/// A free cube of fluid, squeezed (hydrostatic-like pressure and a
/// swirl), no walls, no gravity: the pair forces are equal and opposite, so
/// momentum stays zero to round-off and mass is constant; the symmetric
/// sweep and the gather give the same rates but for round-off.
#[test]
fn a_free_3d_blob_conserves_momentum_and_both_sweeps_agree() {
    let dp = 0.02;
    let rates = |sweep: cosim_proto::PairSweep| {
        let mut cfg = paper_fluid(dp, 0.2);
        cfg.dimension = 3;
        (cfg.gravity_x, cfg.gravity_y, cfg.gravity_z) = (0.0, 0.0, 0.0);
        cfg.pair_sweep = sweep as i32;
        cfg.domain = Some(pbox([-1.0; 3], [1.0; 3]));
        cfg.fluid_blocks.push(pbox([-0.1; 3], [0.1; 3]));
        let mut s = Fluid::<3>::new(cfg).unwrap();
        for i in 0..s.parts.n_fluid {
            let x = s.parts.pos(i);
            (s.parts.v[0][i], s.parts.v[1][i], s.parts.v[2][i]) = (0.3 * x[1] - 0.2 * x[2], -0.3 * x[0], 0.5 * x[2]);
        }
        let dt = s.stable_dt();
        let mut worst: f64 = 0.0;
        for _ in 0..10 {
            let (_, _, st) = s.advance(s.t, dt, None).unwrap();
            assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
            worst = worst.max(st.momentum_x.abs()).max(st.momentum_y.abs()).max(st.momentum_z.abs());
        }
        let nf = s.parts.n_fluid;
        let force = s.total_fluid_force();
        let scale: f64 = (0..nf).map(|i| s.parts.mass[i] * s.parts.a[0][i].abs()).sum();
        println!("{sweep:?}: largest |momentum| {worst:.2e} kg m/s, net force {force:?} against {scale:.2e}");
        assert!(force.iter().all(|f| f.abs() < 1e-10 * scale), "net force {force:?}");
        (s.parts.a.clone(), s.parts.drho.clone())
    };
    let (a, b) = (rates(cosim_proto::PairSweep::Symmetric), rates(cosim_proto::PairSweep::Gather));
    for c in 0..3 {
        let scale = b.0[c].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = a.0[c].iter().zip(&b.0[c]).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(d < 1e-9 * scale, "axis {c}: sweeps differ by {d} of {scale}");
    }
}

/// A 3-D run taken again from a kept state (the implicit scheme's retake)
/// and resumed from a saved state (a checkpoint) gives the same bits as the
/// run that went straight on.
#[test]
fn a_3d_step_retaken_or_restored_gives_the_same_bits() {
    let dp = 0.025;
    let mut cfg = with_box_tank(paper_fluid(dp, 0.2), 0.2, 0.1, 0.3);
    cfg.kernel = Kernel::WendlandC2 as i32;
    cfg.fluid_blocks.push(pbox([0.0; 3], [0.1, 0.1, 0.2]));
    let mut a = AnyFluid::configure(cfg.clone()).unwrap();
    assert_eq!(a.dimension(), 3);
    let dt = a.stable_dt();
    let (l1, _, _) = a.advance(0.0, 5.0 * dt, None).unwrap();
    let saved = a.save_state();
    a.keep();
    let (first, _, _) = a.advance(5.0 * dt, 5.0 * dt, None).unwrap();
    assert!(a.rewind());
    let (again, _, _) = a.advance(5.0 * dt, 5.0 * dt, None).unwrap();
    assert_eq!(first, again);
    let snap = a.snapshot(true);
    let mut b = AnyFluid::configure(cfg).unwrap();
    b.restore_state(&saved).unwrap();
    let (resumed, _, _) = b.advance(5.0 * dt, 5.0 * dt, None).unwrap();
    assert_eq!(first, resumed);
    assert_eq!(snap, b.snapshot(true), "the restored run's particles, z included");
    assert_eq!(snap.z.len(), snap.x.len());
    let _ = l1;
}

/// A vertical cylinder as a 3-D wall (a circle extruded over [z0, z1]):
/// its dummies fill it, and a column released beside it runs round it for
/// 0.4 s without a fluid particle getting inside (dp 0.025, Wendland C2).
#[test]
fn a_3d_cylinder_holds_the_fluid_out() {
    let dp = 0.025;
    let mut cfg = with_box_tank(paper_fluid(dp, 0.2), 0.3, 0.3, 0.4);
    cfg.kernel = Kernel::WendlandC2 as i32;
    cfg.fluid_blocks.push(pbox([0.0; 3], [0.15, 0.3, 0.2]));
    let (cx, cy, r) = (0.225, 0.15, 0.05);
    cfg.wall_shapes.push(cosim_proto::Shape { kind: Some(cosim_proto::shape::Kind::Circle(cosim_proto::Circle { cx, cy, r })), z0: 0.0, z1: 0.3 });
    let mut s = Fluid::<3>::new(cfg).unwrap();
    let p = &s.parts;
    let in_cylinder = |x: [f64; 3]| (x[0] - cx).hypot(x[1] - cy) < r + dp && x[2] > 0.0;
    let cylinder: Vec<usize> = (p.n_fluid..p.n_fluid + p.n_wall).filter(|&k| in_cylinder(p.pos(k))).collect();
    let expect = std::f64::consts::PI * r * r * 0.3 / (dp * dp * dp);
    assert!((cylinder.len() as f64 - expect).abs() < 0.15 * expect, "{} dummies in the cylinder, its volume holds {expect:.0}", cylinder.len());
    for &k in &cylinder {
        let x = p.pos(k);
        assert!((x[0] - cx).hypot(x[1] - cy) < r && x[2] > 0.0 && x[2] < 0.3, "a dummy at {x:?} outside the cylinder");
    }
    for _ in 0..8 {
        let (_, _, st) = s.advance(s.t, 0.05, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
    }
    let p = &s.parts;
    let reach = (0..p.n_fluid).map(|i| p.pos(i)).filter(|x| x[2] < 0.3).map(|x| (x[0] - cx).hypot(x[1] - cy)).fold(f64::INFINITY, f64::min);
    println!("cylinder: {} dummies ({expect:.0} by volume); nearest fluid particle {reach:.4} m from its axis (r = {r})", cylinder.len());
    assert!(reach > r - 0.5 * dp, "a fluid particle {reach} m from the axis, inside the cylinder");
    assert!(reach < r + 2.0 * dp, "the fluid never reached the cylinder ({reach})");
}

/// Walls drawn thicker than the kernel reaches are trimmed to what the fluid
/// can reach, and the rates are those of walls drawn as thick as the reach
/// (to 1e-9 of the largest: the two floors' lattices differ by round-off, as
/// each is tiled from its own bottom): a tank whose floor is 8 layers deep
/// (dp 0.025) against the same tank with a floor of the kernel's 3 layers,
/// over 20 steps. A dummy within reach trimmed away would change the
/// rates near the floor by percent.
#[test]
fn a_thick_3d_wall_is_trimmed_without_changing_a_bit() {
    let dp = 0.025;
    let run = |floor_layers: f64| {
        let mut cfg = with_box_tank(paper_fluid(dp, 0.15), 0.2, 0.15, 0.25);
        cfg.kernel = Kernel::WendlandC2 as i32;
        cfg.fluid_blocks.push(pbox([0.0; 3], [0.1, 0.15, 0.15]));
        let t = 3.0 * dp;
        cfg.wall_blocks[0] = pbox([-t, -t, -floor_layers * dp], [0.2 + t, 0.15 + t, 0.0]);
        // (One domain for both: the cell grid, and so the order of the sums, follows it.)
        let m = cfg.domain.unwrap();
        cfg.domain = Some(pbox([m.x0, m.y0, -10.0 * dp], [m.x1, m.y1, m.z1]));
        let mut s = Fluid::<3>::new(cfg).unwrap();
        let n_wall = s.parts.n_wall;
        let dt = s.stable_dt();
        s.advance(0.0, 20.0 * dt, None).unwrap();
        (n_wall, s.parts.a.clone(), s.parts.drho.clone())
    };
    let (thin, thick) = (run(3.0), run(8.0));
    let drawn = 12 * 10 * 8;
    println!("floor of 8 layers: {} dummies kept in all, against {} with a floor of 3 ({} drawn in the floor alone)", thick.0, thin.0, drawn);
    assert!(thick.0 < thin.0 + drawn / 4, "{} dummies kept: the thick floor was not trimmed", thick.0);
    let worst = |a: &[f64], b: &[f64]| {
        let scale = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter().zip(b).fold(0.0f64, |m, (p, q)| m.max((p - q).abs())) / scale
    };
    for c in 0..3 {
        assert!(worst(&thin.1[c], &thick.1[c]) < 1e-9, "axis {c}: rates differ by {} of the largest", worst(&thin.1[c], &thick.1[c]));
    }
    assert!(worst(&thin.2, &thick.2) < 1e-9, "density rates differ by {}", worst(&thin.2, &thick.2));
}
