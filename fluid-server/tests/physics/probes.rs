//! The fluid's pressure probe at a point (`Probe.interpolate`): a linear
//! moving-least-squares fit over the fluid particles reads a pressure linear
//! in space exactly, at the bed and in the corner too, where the Shepard
//! average of the one-sided neighbourhood is off by about the pressure's
//! change over a smoothing length.

use crate::common;
use common::*;
use cosim_proto::ProbeKind;
use wcsph::FluidSolver;

#[test]
fn an_interpolated_pressure_reads_a_linear_field_exactly() {
    let (dp, depth) = (0.02, 0.6);
    let mut cfg = with_tank(paper_fluid(dp, depth), 1.0, 0.8);
    cfg.fluid_blocks.push(prect(0.0, 0.0, 1.0, depth));
    let points = [(0.5, 0.3), (0.5, 0.0), (0.0, 0.0), (0.137, 0.211)];
    for &(x, y) in &points {
        for interpolate in [true, false] {
            let mut p = probe("p", ProbeKind::ProbePressure, x, y);
            p.interpolate = interpolate;
            cfg.probes.push(p);
        }
    }
    let mut s = FluidSolver::new(cfg).unwrap();
    let f = |x: f64, y: f64| 1000.0 * 9.81 * (depth - y) + 50.0 * x;
    for j in 0..s.parts.n_fluid {
        s.parts.p[j] = f(s.parts.x[0][j], s.parts.x[1][j]);
    }
    let v = s.probe_values();
    for (k, &(x, y)) in points.iter().enumerate() {
        let (fitted, shepard, exact) = (v[2 * k], v[2 * k + 1], f(x, y));
        println!("({x}, {y}): fitted {fitted:.6}, Shepard {shepard:.3}, exact {exact:.6}");
        assert!((fitted - exact).abs() < 1e-9 * exact, "({x}, {y}): {fitted} vs {exact}");
    }
    // At the bed the Shepard average is biased low by the fluid above it.
    let (shepard_bed, exact_bed) = (v[3], f(0.5, 0.0));
    assert!(exact_bed - shepard_bed > 0.01 * exact_bed, "{shepard_bed} vs {exact_bed}");
}
