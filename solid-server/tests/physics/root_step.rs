use tlsph::Solver as _;
use crate::common;
use common::*;
use cosim_proto::{Clamp, Load, ProbeKind, SolidBody, SolidMaterial};
use tlsph::SolidSolver;

/// The 2-D continuum's answer (Q9 finite elements, `python3 tools/fe_reference.py
/// root_step`, 12 x 80 elements, Newmark dt = 1e-5 s): t and the top right
/// corner's u_x.
fn fe_curve() -> Vec<(f64, f64)> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/reference/fe_q9_obstacle_root_step_ux.tsv");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            (v[0], v[1])
        })
        .collect()
}

fn interp(c: &[(f64, f64)], t: f64) -> f64 {
    let k = c.partition_point(|p| p.0 < t).clamp(1, c.len() - 1);
    let ((t0, u0), (t1, u1)) = (c[k - 1], c[k]);
    u0 + (u1 - u0) * (t - t0) / (t1 - t0)
}

/// cases/elastic_obstacle_root_load.toml at spacing dp: paper 5.5's obstacle
/// alone (0.012 x 0.08 m, plane strain, nu = 0, E = 1 MPa, rho 2500, mirror
/// clamp in the floor, second-order gradient), 300 N/m applied at once on the
/// lower 12 mm of its left face. Returns (t, u_x of the top right corner)
/// every 0.5 ms to 0.04 s.
fn root_step(dp: f64) -> Vec<(f64, f64)> {
    let mut c = paper_solid(dp);
    c.tlsph_mut().second_order_gradient = true;
    c.tlsph_mut().mirror_clamp = true;
    c.bodies.push(SolidBody {
        rect: Some(prect(0.292, -0.0096, 0.304, 0.08)),
        material: Some(SolidMaterial { rho0: 2500.0, youngs_modulus: 1.0e6, poisson_ratio: 0.0 }),
        plane_strain: true,
        thickness: 1.0,
        shape: None,
    });
    c.clamps.push(Clamp { region: Some(prect(0.28, -0.02, 0.31, 0.0)), shape: None });
    c.loads.push(Load { region: Some(prect(0.2915, 0.0, 0.2945, 0.012)), fx: 300.0, fy: 0.0, ramp_time: 0.0, ..Default::default() });
    c.domain = Some(prect(0.2, -0.02, 0.4, 0.2));
    c.probes.push(probe("ux_top_right", ProbeKind::ProbeDisplacementX, 0.304, 0.08));
    let mut s = SolidSolver::new(c).unwrap();
    let mut out = vec![(0.0, 0.0)];
    for k in 0..80 {
        let (_, _, st) = s.advance(k as f64 * 0.0005, 0.0005, None).unwrap();
        assert!(st.blow_up.is_none(), "{:?}", st.blow_up);
        out.push(((k + 1) as f64 * 0.0005, s.probe_values()[0]));
    }
    out
}

/// A load struck at the obstacle's root sends its top upstream before it bends
/// downstream (the flexural waves run up from the load), as every coupled run
/// shows at the wave's impact. The 2-D continuum does the same: against the FE
/// curve:
///   dp 0.0024 (5 particles across):  swing back -1.381 mm at 10.5 ms, max |diff| 0.96 mm
///   dp 0.0012 (10 across):           swing back -1.165 mm at 10.5 ms, max |diff| 0.29 mm
///   dp 0.0008 (15 across):           swing back -1.167 mm at 10.5 ms, max |diff| 0.31 mm
///   FE (Q9):                         swing back -1.167 mm at 10.9 ms; 3.607 mm at 0.04 s
/// (the FE's extreme is read every 0.01 ms, ours every 0.5 ms).
#[test]
fn obstacle_swings_back_as_the_continuum() {
    let fe = fe_curve();
    let (fe_min, fe_tmin) = fe.iter().fold((0.0, 0.0), |m, &(t, u)| if u < m.0 { (u, t) } else { m });
    let fe_end = interp(&fe, 0.04);
    let mut diffs = Vec::new();
    for dp in [0.0024, 0.0012] {
        let ours = root_step(dp);
        let (min, tmin) = ours.iter().fold((0.0, 0.0), |m, &(t, u)| if u < m.0 { (u, t) } else { m });
        let diff = ours.iter().map(|&(t, u)| (u - interp(&fe, t)).abs()).fold(0.0, f64::max);
        println!(
            "dp {dp}: swing back {:.3} mm at {:.4} s (FE {:.3} mm at {:.4} s), max |ours - FE| over 0-0.04 s {:.3} mm ({:.1} % of the FE's {:.3} mm at 0.04 s)",
            min * 1e3,
            tmin,
            fe_min * 1e3,
            fe_tmin,
            diff * 1e3,
            100.0 * diff / fe_end,
            fe_end * 1e3
        );
        diffs.push(diff);
        if dp == 0.0012 {
            // Ten particles across: the swing back within 3 % and 1 ms of the
            // continuum's, the whole curve within 12 % of its value at 0.04 s.
            assert!((min - fe_min).abs() < 0.03 * fe_min.abs(), "swing back {min:.4e} m against the FE's {fe_min:.4e} m");
            assert!((tmin - fe_tmin).abs() < 1e-3, "swing back at {tmin} s against the FE's {fe_tmin} s");
            assert!(diff < 0.12 * fe_end, "max |ours - FE| {diff:.3e} m against 12 % of {fe_end:.3e} m");
        }
    }
    assert!(diffs[1] < 0.5 * diffs[0], "halving dp should at least halve the largest difference: {diffs:?}");
}
