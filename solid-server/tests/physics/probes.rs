//! Probes at a material point (`Probe.interpolate`): a linear moving-least-
//! squares fit in the reference configuration reads a displacement field
//! linear in space exactly anywhere on the body, its corner and its faces
//! included, where the nearest particle lies dp / 2 inside.

use tlsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::{ProbeKind, SolidMaterial};
use tlsph::SolidSolver;

fn body(dp: f64, points: &[(f64, f64)]) -> SolidConfig {
    let mut c = paper_solid(dp);
    c.bodies.push(cosim_proto::SolidBody {
        rect: Some(prect(0.0, 0.0, 0.05, 0.02)),
        material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: 1e6, poisson_ratio: 0.3 }),
        plane_strain: true,
        thickness: 1.0,
        shape: None,
    });
    c.domain = Some(prect(-0.1, -0.1, 0.2, 0.2));
    for (k, &(x, y)) in points.iter().enumerate() {
        for kind in [ProbeKind::ProbeDisplacementX, ProbeKind::ProbeDisplacementY] {
            let mut p = probe(&format!("p{k}"), kind, x, y);
            p.interpolate = true;
            c.probes.push(p);
        }
    }
    c
}
use cosim_proto::SolidConfig;

#[test]
fn a_material_point_reads_a_linear_displacement_exactly() {
    let u = |x: f64, y: f64| (1e-3 + 0.01 * x - 0.02 * y, -2e-3 + 0.03 * x + 0.005 * y);
    // The corner, the middle of the top face, a point between rows, the middle of the left face.
    let points = [(0.05, 0.0), (0.025, 0.02), (0.0131, 0.0077), (0.0, 0.01)];
    for dp in [0.002, 0.0025] {
        let mut s = SolidSolver::new(body(dp, &points)).unwrap();
        for j in 0..s.x.len() {
            let (ux, uy) = u(s.x0[j].x, s.x0[j].y);
            s.x[j] = s.x0[j] + nalgebra::Vector2::new(ux, uy);
        }
        let v = s.probe_values();
        for (k, &(x, y)) in points.iter().enumerate() {
            let (ux, uy) = u(x, y);
            assert!((v[2 * k] - ux).abs() < 1e-14 && (v[2 * k + 1] - uy).abs() < 1e-14, "dp {dp} at ({x}, {y}): ({}, {}) vs ({ux}, {uy})", v[2 * k], v[2 * k + 1]);
        }
        // The nearest particle to the corner lies dp / 2 inside it on both axes.
        let mut nearest = body(dp, &points[..1]);
        nearest.probes.iter_mut().for_each(|p| p.interpolate = false);
        let mut n = SolidSolver::new(nearest).unwrap();
        n.x = s.x.clone();
        let (ux, _) = u(0.05, 0.0);
        let (ux_in, _) = u(0.05 - dp / 2.0, dp / 2.0);
        assert!((n.probe_values()[0] - ux_in).abs() < 1e-14 && (ux_in - ux).abs() > 1e-6);
    }
}

#[test]
fn a_material_point_off_the_body_is_refused() {
    let e = match SolidSolver::new(body(0.002, &[(0.15, 0.15)])) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("a probe far off the body was accepted"),
    };
    assert!(e.contains("probes[0]") && e.contains("interpolate"), "{e}");
}
