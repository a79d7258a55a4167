//! The interface the solid sends the fluid (Eq. 22-23): what a hydrostatic
//! pressure integrates to over a body's interface particles, with the paper's
//! corners left out and with the `interface_corners` option; and the total
//! fluid load `fluid_force_x/_y` and `fluid_moment` probes read back.
use crate::common;
use common::*;
use cosim_proto::{FluidLoads, ProbeKind, SolidBody, SolidMaterial};
use tlsph::SolidSolver;
use tlsph::Solver as _;

const DP: f64 = 0.01;
const NX: usize = 6;
const NY: usize = 10;
const RHO_G: f64 = 1000.0 * 9.8;
/// Free surface of the hydrostatic field p = rho g (H - y).
const H: f64 = 1.0;

/// A free NX x NY block of cells [0, NX dp] x [0, NY dp], every particle a
/// coupling particle.
fn block(interface_corners: bool) -> SolidSolver {
    let mut c = paper_solid(DP);
    let mat = SolidMaterial { rho0: 1000.0, youngs_modulus: 1e6, poisson_ratio: 0.3 };
    c.bodies.push(SolidBody { rect: Some(prect(0.0, 0.0, NX as f64 * DP, NY as f64 * DP)), material: Some(mat), plane_strain: true, thickness: 1.0, shape: None });
    c.domain = Some(prect(-1.0, -1.0, 1.0, 1.0));
    c.coupling_reach = 1.0;
    c.interface_corners = interface_corners;
    c.probes.push(probe("fx", ProbeKind::ProbeFluidForceX, 0.0, 0.0));
    c.probes.push(probe("fy", ProbeKind::ProbeFluidForceY, 0.0, 0.0));
    c.probes.push(probe("m", ProbeKind::ProbeFluidMoment, 0.0, 0.0));
    SolidSolver::new(c).unwrap()
}

/// Eq. 22, f = -p dS n, summed over the interface particles under p = rho g (H - y).
fn hydrostatic_force(s: &SolidSolver) -> (f64, f64) {
    let k = s.kinematics();
    let mut f = (0.0, 0.0);
    for (m, &i) in k.interface_index.iter().enumerate() {
        let p = RHO_G * (H - k.y[i as usize]);
        f.0 -= p * k.segment_length[m] * k.normal_x[m];
        f.1 -= p * k.segment_length[m] * k.normal_y[m];
    }
    f
}

#[test]
fn corners_complete_the_buoyancy_of_a_block() {
    // Buoyancy on the body's cells: rho g NX NY dp^2. The pressure is sampled
    // at the outer particles, dp/2 inside the faces, so both schemes lose
    // 1/NY of it between the top and bottom rows; the paper's also leaves out
    // the 2 corner particles of each face's NX (2 / NX more).
    let exact = RHO_G * (NX * NY) as f64 * DP * DP;
    let paper = hydrostatic_force(&block(false));
    let option = hydrostatic_force(&block(true));
    let rel = |f: (f64, f64)| f.1 / exact - 1.0;
    println!("buoyancy / exact - 1: paper {:+.4}, interface_corners {:+.4}", rel(paper), rel(option));
    let sampled = -1.0 / NY as f64;
    assert!((rel(paper) - (sampled - 2.0 / NX as f64 * (1.0 - 1.0 / NY as f64))).abs() < 1e-12, "paper: {}", rel(paper));
    assert!((rel(option) - sampled).abs() < 1e-12, "option: {}", rel(option));
    // Both sides of the block: no net horizontal force.
    assert!(paper.0.abs() < 1e-9 * exact && option.0.abs() < 1e-9 * exact, "{paper:?} {option:?}");
    // Each corner particle is sent as one, so the fluid's penetration check
    // can tell it from a face.
    let k = block(true).kinematics();
    assert_eq!(k.corner_index.len(), 4);
    assert!(block(false).kinematics().corner_index.is_empty());
    assert_eq!(k.interface_index.len(), block(false).kinematics().interface_index.len() + 4);
}

#[test]
fn fluid_force_probes_read_the_total_load_on_the_body() {
    let mut s = block(false);
    let n = s.kinematics().len();
    let loads = FluidLoads { pressure: vec![0.0; n], force_x: (0..n).map(|i| 0.25 * i as f64).collect(), force_y: (0..n).map(|i| -1.0 - (i % 3) as f64).collect(), ..Default::default() };
    s.set_loads(&loads).unwrap();
    let want = (loads.force_x.iter().sum::<f64>(), loads.force_y.iter().sum::<f64>());
    let k = s.kinematics();
    let moment: f64 = (0..n).map(|i| k.x[i] * loads.force_y[i] - k.y[i] * loads.force_x[i]).sum();
    let got = s.probe_values();
    assert!((got[0] - want.0).abs() < 1e-12 * want.0.abs() && (got[1] - want.1).abs() < 1e-12 * want.1.abs(), "{got:?} vs {want:?}");
    assert!((got[2] - moment).abs() < 1e-12 * moment.abs(), "moment about the origin {} vs {moment}", got[2]);
}

/// Only what the fluid can reach is exchanged: in a 20 x 20 block with the
/// fluid kernel's reach at 4 dp, the coupling set is the frame of the outer
/// 4 rows (particles at dp/2 + k dp from each face, k < 4), 400 - 12 x 12 =
/// 256 particles, and every interface particle is in it.
#[test]
fn coupling_set_is_the_particles_within_reach_of_the_surface() {
    let mut c = paper_solid(DP);
    let mat = SolidMaterial { rho0: 1000.0, youngs_modulus: 1e6, poisson_ratio: 0.3 };
    c.bodies.push(SolidBody { rect: Some(prect(0.0, 0.0, 20.0 * DP, 20.0 * DP)), material: Some(mat), plane_strain: true, thickness: 1.0, shape: None });
    c.domain = Some(prect(-1.0, -1.0, 1.0, 1.0));
    c.coupling_reach = 4.0 * DP;
    let s = SolidSolver::new(c).unwrap();
    assert_eq!(s.len(), 400);
    let k = s.kinematics();
    assert_eq!(k.x.len(), 256, "coupling set");
    assert_eq!(s.coupling.len(), 256);
    for (&i, (&x, &y)) in s.coupling.iter().zip(k.x.iter().zip(&k.y)) {
        let d = x.min(20.0 * DP - x).min(y).min(20.0 * DP - y);
        assert!(d < 4.0 * DP, "particle {i} at ({x}, {y}) is {d} m from the surface");
    }
    // The 76 surface particles less the 4 corners (Eq. 23 leaves them out).
    assert_eq!(k.interface_index.len(), 72);
    assert!(k.interface_index.iter().all(|&m| (m as usize) < k.x.len()));
}
