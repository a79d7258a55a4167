//! A wall moved by a time series (`moving_walls`): a gate holds a column,
//! then is lifted out of it and the column runs out under it.
use crate::common::*;
use cosim_proto::{MovingWall, ProbeKind, Shape, WallMotion};
use wcsph::{FluidSolver, Solver as _};

#[test]
fn a_gate_holds_a_column_until_its_time_series_lifts_it() {
    let dp = 0.01;
    let mut cfg = with_tank(paper_fluid(dp, 0.3), 0.8, 0.5);
    cfg.domain = Some(prect(-0.1, -0.1, 0.9, 1.2));
    cfg.fluid_blocks.push(prect(0.0, 0.0, 0.2, 0.3));
    // At rest to 0.3 s, then up 0.5 m within 0.15 s.
    let (times, lift) = (vec![0.0, 0.3, 0.35, 0.4, 0.45], vec![0.0, 0.0, 0.05, 0.25, 0.5]);
    let gate = prect(0.2, 0.0, 0.24, 0.4);
    cfg.moving_walls.push(MovingWall {
        shape: Some(Shape { kind: Some(cosim_proto::shape::Kind::Rect(gate)), ..Default::default() }),
        motion: Some(WallMotion { axis: 1, times: times.clone(), displacements: lift.clone(), ..Default::default() }),
    });
    cfg.probes.push(probe("front", ProbeKind::ProbeFrontX, 0.0, 0.0));
    let mut s = FluidSolver::new(cfg).unwrap();
    let gate_particles = (0.04 / dp * (0.4 / dp)) as usize;
    let n_wall = s.parts.n_wall;
    let mut held = 0.0f64;
    while s.t < 0.6 - 1e-9 {
        let (_, _, st) = s.advance(s.t, 0.01, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        if s.t < 0.3 {
            held = held.max(s.probe_values()[0]);
        }
    }
    let front = s.probe_values()[0];
    // The gate's dummies (the last of the walls, all kept) where the series puts them.
    let p = &s.parts;
    let first_gate = p.n_fluid + n_wall - gate_particles;
    let shift = p.x[1][first_gate] - p.wall_x0[1][n_wall - gate_particles];
    println!("front held at {held:.4} m to 0.3 s, {front:.3} m at 0.6 s; gate raised {shift:.4} m");
    assert!((shift - 0.5).abs() < 1e-12, "gate raised {shift}");
    assert!(held < 0.2, "the gate let the column through while it was closed: front at {held}");
    assert!(front > 0.5, "the column did not run out under the lifted gate: front at {front}");
}
