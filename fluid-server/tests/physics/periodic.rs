//! Periodic axes: pairs across the faces at their nearest image, particles
//! wrapped back into the period, in 2-D and 3-D.
use crate::common::*;
use cosim_proto::{FluidConfig, PairSweep};
use wcsph::{Fluid, Solver as _};

/// A layer 0.2 m deep filling a period of 0.4 m along x (dp 0.02: 20 x 10
/// particles), no walls, no gravity, in a domain periodic along x.
fn periodic_layer(sweep: PairSweep) -> FluidConfig {
    let mut cfg = paper_fluid(0.02, 0.2);
    (cfg.gravity_x, cfg.gravity_y) = (0.0, 0.0);
    cfg.pair_sweep = sweep as i32;
    cfg.domain = Some(prect(0.0, -1.0, 0.4, 1.0));
    cfg.periodic_axes = vec![0];
    cfg.fluid_blocks.push(prect(0.0, 0.0, 0.4, 0.2));
    cfg
}

/// A uniform layer moving along the period, compressed by 1 % so that its
/// free surfaces spread (p > 0): every column of particles has
/// the same neighbours at the same distances, across the faces as inside,
/// so the rates of a row are one value (to 1e-12 of the largest), at the
/// faces as in the middle.
#[test]
fn a_periodic_layer_has_no_seam() {
    for sweep in [PairSweep::Symmetric, PairSweep::Gather] {
        let mut s = Fluid::<2>::new(periodic_layer(sweep)).unwrap();
        assert_eq!(s.parts.n_fluid, 200);
        for i in 0..s.parts.n_fluid {
            (s.parts.v[0][i], s.parts.rho[i]) = (0.5, 1010.0);
        }
        s.advance(0.0, s.stable_dt(), None).unwrap();
        let p = &s.parts;
        let scale = (0..p.n_fluid).fold(0.0f64, |m, i| m.max(p.a[1][i].abs()).max(p.drho[i].abs()));
        assert!(scale > 0.0, "the free surfaces must pull");
        for i in 0..p.n_fluid {
            // The first particle found at the same height.
            let j = (0..p.n_fluid).find(|&j| (p.x[1][j] - p.x[1][i]).abs() < 1e-9).unwrap();
            for (what, a, b) in [("a_y", p.a[1][i], p.a[1][j]), ("a_x", p.a[0][i], p.a[0][j]), ("drho", p.drho[i], p.drho[j])] {
                assert!((a - b).abs() <= 1e-12 * scale, "{sweep:?}: {what} of particle at {:?} is {a}, at {:?} {b}", p.pos(i), p.pos(j));
            }
        }
    }
}

/// A layer stirred across the faces (v_x = 1 + 0.1 sin(2 pi x / L),
/// v_y = 0.05 cos(2 pi x / L)) for 100 steps: every particle stays in the
/// period (those that cross a face come back at the other), momentum is
/// kept to round-off (pairs across the faces are equal and opposite) and
/// the symmetric sweep and the gather give the same rates but for round-off.
#[test]
fn a_stirred_periodic_layer_wraps_and_conserves_momentum() {
    let run = |sweep: PairSweep| {
        let mut s = Fluid::<2>::new(periodic_layer(sweep)).unwrap();
        let l = 0.4;
        for i in 0..s.parts.n_fluid {
            let ph = 2.0 * std::f64::consts::PI * s.parts.x[0][i] / l;
            (s.parts.v[0][i], s.parts.v[1][i]) = (1.0 + 0.1 * ph.sin(), 0.05 * ph.cos());
        }
        let p0: [f64; 2] = std::array::from_fn(|c| (0..s.parts.n_fluid).map(|i| s.parts.mass[i] * s.parts.v[c][i]).sum());
        let dt = s.stable_dt();
        let mut crossed = 0;
        let x0 = s.parts.x[0].clone();
        for _ in 0..100 {
            let (_, _, st) = s.advance(s.t, dt, None).unwrap();
            assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        }
        let p = &s.parts;
        assert!(p.x[0][..p.n_fluid].iter().all(|&x| (0.0..l).contains(&x)), "a particle outside the period");
        for i in 0..p.n_fluid {
            let id = p.id[i] as usize;
            crossed += (p.x[0][i] < x0[id] - 0.5 * l) as usize;
        }
        let p1: [f64; 2] = std::array::from_fn(|c| (0..p.n_fluid).map(|i| p.mass[i] * p.v[c][i]).sum());
        let m: f64 = p.mass.iter().sum();
        println!("{sweep:?}: {crossed} particles crossed the face; momentum {p0:?} -> {p1:?}");
        assert!(crossed >= 10, "only {crossed} particles crossed the face");
        if sweep == PairSweep::Symmetric {
            assert!((0..2).all(|c| (p1[c] - p0[c]).abs() < 1e-12 * m), "momentum {p0:?} -> {p1:?}");
        }
        (p.a.clone(), p.drho.clone(), p.id.clone())
    };
    let (a, b) = (run(PairSweep::Symmetric), run(PairSweep::Gather));
    // (The same particles in the same storage order: both re-sort alike.)
    assert_eq!(a.2, b.2);
    for c in 0..2 {
        let scale = b.0[c].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d = a.0[c].iter().zip(&b.0[c]).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(d < 1e-8 * scale, "axis {c}: sweeps differ by {d} of {scale}");
    }
}

/// A periodic axis is refused where it cannot hold: the vertical, an extent
/// that is not a whole number of dp, or under 2.5 kernel supports.
#[test]
fn periodic_axes_that_cannot_hold_are_refused() {
    for (axes, x1, want) in [(vec![1], 0.4, "the vertical, is periodic only with pair_sweep GATHER"), (vec![0], 0.41, "not a whole number of dp"), (vec![0], 0.18, "under 2.5 kernel supports")] {
        let mut cfg = periodic_layer(PairSweep::Symmetric);
        cfg.periodic_axes = axes;
        cfg.domain = Some(prect(0.0, -1.0, x1, 1.0));
        cfg.fluid_blocks = vec![prect(0.0, 0.0, x1.min(0.4), 0.2)];
        let e = Fluid::<2>::new(cfg).err().expect("refused").to_string();
        assert!(e.contains(want), "{e}");
    }
}

/// A 2-D box periodic along both axes (the vertical too, with the gather
/// sweep), no walls, no gravity, in a shear wave v_x = 0.2 sin(2 pi y / L):
/// every particle of a row has the rates of the others (no seam along x),
/// the rows mirror about the middle as the wave does (v_x(L - y) =
/// -v_x(y), across the y faces as inside), and after 50 steps momentum is
/// kept to round-off with every particle in the period.
#[test]
fn a_box_periodic_along_both_axes_has_no_seam() {
    let l = 0.4;
    let mut cfg = paper_fluid(0.02, 0.2);
    (cfg.gravity_x, cfg.gravity_y) = (0.0, 0.0);
    cfg.pair_sweep = PairSweep::Gather as i32;
    cfg.domain = Some(prect(0.0, 0.0, l, l));
    cfg.periodic_axes = vec![0, 1];
    cfg.fluid_blocks.push(prect(0.0, 0.0, l, l));
    let mut s = Fluid::<2>::new(cfg).unwrap();
    assert_eq!(s.parts.n_fluid, 400);
    for i in 0..s.parts.n_fluid {
        s.parts.v[0][i] = 0.2 * (2.0 * std::f64::consts::PI * s.parts.x[1][i] / l).sin();
    }
    let m: f64 = s.parts.mass.iter().sum();
    // Each particle by id: where it started, to find its row and its mirror.
    let start: Vec<[f64; 2]> = {
        let mut v = vec![[0.0; 2]; s.parts.n_fluid];
        for i in 0..s.parts.n_fluid {
            v[s.parts.id[i] as usize] = s.parts.pos(i);
        }
        v
    };
    let dt = s.stable_dt();
    s.advance(0.0, dt, None).unwrap();
    let p = &s.parts;
    let scale = (0..p.n_fluid).fold(0.0f64, |m, i| m.max(p.a[0][i].abs()));
    assert!(scale > 0.0, "the shear must act");
    let at = |i: usize| start[p.id[i] as usize];
    for i in 0..p.n_fluid {
        let [x, y] = at(i);
        let same_row = (0..p.n_fluid).find(|&j| (at(j)[1] - y).abs() < 1e-6).unwrap();
        let mirror = (0..p.n_fluid).find(|&j| (at(j)[1] - (l - y)).abs() < 1e-6 && (at(j)[0] - x).abs() < 1e-6).unwrap();
        assert!((p.a[0][i] - p.a[0][same_row]).abs() <= 1e-9 * scale, "a_x at {:?}: {} against {}", at(i), p.a[0][i], p.a[0][same_row]);
        assert!((p.a[0][i] + p.a[0][mirror]).abs() <= 1e-9 * scale, "a_x at {:?}: {} against the mirror's {}", at(i), p.a[0][i], p.a[0][mirror]);
    }
    for _ in 0..50 {
        let (_, _, st) = s.advance(s.t, dt, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        assert!(st.momentum_x.abs() < 1e-12 * m && st.momentum_y.abs() < 1e-12 * m, "momentum ({}, {})", st.momentum_x, st.momentum_y);
    }
    let p = &s.parts;
    assert!((0..p.n_fluid).all(|i| (0.0..l).contains(&p.x[0][i]) && (0.0..l).contains(&p.x[1][i])));
}
