//! The coupled scheme through the two libraries (no network): the
//! coordinator's own coupled step (`cosim::scheme::Scheme::step`) over
//! solvers in this process (`common::Coupling`).

use crate::common::Coupling;
use cosim_proto::Solver as _;

/// The plate of cases/hydrostatic_elastic_plate.toml, geometrically
/// nonlinear (its clamped ends make it stretch as it sags), under its own
/// weight and the water's pressure on its deformed face: mid-span sag at
/// mid-thickness by 2-D total-Lagrangian finite elements with the solver's
/// law, `python3 tools/fe_reference.py water_plate` (converged to 0.01 %).
/// Linear beam theory (Timoshenko) gives 5.333 mm, 6.6 % more.
const NONLINEAR_SAG: f64 = 5.0016e-3;

#[test]
#[ignore = "long validation: the ignored tier, cargo test --release --workspace -- --ignored"]
fn hydrostatic_plate_deflection_against_the_nonlinear_plate() {
    // The shipped case: six particle rows through the plate, the paper's
    // Gaussian with the second-order gradient and the mirror clamp.
    let dp = 0.0025;
    let mut run = Coupling::of("hydrostatic_elastic_plate.toml", &[]);
    let m0 = run.fluid.solver.stats().mass;
    let mut sum = (0.0, 0);
    while run.t < 1.5 {
        run.step(run.step_size());
        if run.t > 1.0 {
            sum.0 += run.solid.solver.probe_values()[0];
            sum.1 += 1;
        }
    }
    let (f, s) = (&mut run.fluid.solver, &run.solid.solver);
    let w = -sum.0 / sum.1 as f64;
    // The load the plate took at the end against the water's weight over its
    // free span (0.1 m deep, 0.2 m long), N/m, with the pressure read at the
    // interface particles, dp/2 below the plate's face (Eq. 22): 1 + dp/(2 h).
    let load = s.fluid_force_on_body(0).y;
    let weight = -1000.0 * 9.8 * (0.1 + dp / 2.0) * 0.2;
    println!("fluid load on the plate {load:.2} N/m vs rho g (h + dp/2) L = {weight:.2} N/m ({:+.2} %)", 100.0 * (load / weight - 1.0));
    let err = (w - NONLINEAR_SAG) / NONLINEAR_SAG;
    println!("plate mid deflection {w:.5} m vs the nonlinear plate {NONLINEAR_SAG:.5} m ({:+.1} %)", err * 100.0);
    assert_eq!(f.stats().mass, m0, "fluid mass is exact");
    // Measured: +5.0 %, the solid's discretisation at six rows (the same
    // plate ten times stiffer, where the nonlinearity is nil, sags 5.8 %
    // more than the finite elements; the solid alone under its own weight
    // 3.9 %, tests/clamped_plate.rs) and the load read dp / 2 under the face.
    assert!(err > 0.0 && err < 0.07, "deflection error {err} against the nonlinear plate");
    // Measured +1.5 %.
    assert!((load / weight - 1.0).abs() < 0.03, "fluid load {load} N/m vs rho g (h + dp/2) L = {weight} N/m");
}

/// With the momentum-conserving interface, the fluid's total force balances
/// its weight and the reactions on every dummy (walls and solid) to round-off,
/// with the paper's kernel gradient and with the corrected one.
#[test]
fn momentum_conserving_interface_balances_to_round_off() {
    for correction in [false, true] {
        interface_balance(correction);
    }
}

fn interface_balance(correction: bool) {
    // The shipped plate coarse (4 rows through 20 mm), softer, Bonet-Lok.
    let correction = format!("fluid.kernel_correction={correction}");
    let sets = [
        "fluid.dp=0.005",
        "solid.dp=0.005",
        "solid.bodies.0.rect=[-0.02, -0.02, 0.22, 0.0]",
        "solid.bodies.0.youngs_modulus=1.25e6",
        "solid.gradient=bonet_lok",
        "solid.mirror_clamp=false",
        "coupling.interface_force.kind=momentum_conserving",
        &correction,
    ];
    let mut run = Coupling::of("hydrostatic_elastic_plate.toml", &sets);
    for _ in 0..200 {
        run.step(run.step_size());
    }
    let f = &mut run.fluid.solver;
    let ff = f.total_fluid_force();
    let walls = f.total_wall_reaction();
    let solid: (f64, f64) = (f.loads.force_x.iter().sum(), f.loads.force_y.iter().sum());
    let weight = f.stats().mass * -9.8;
    let bal = [ff[0] + walls[0] + solid.0, ff[1] + walls[1] + solid.1 - weight];
    println!("correction {correction}: fluid force {ff:?}, wall reaction {walls:?}, solid reaction {solid:?}, weight {weight:.3}: imbalance {bal:?}");
    assert!(bal[0].abs() < 1e-9 * weight.abs() && bal[1].abs() < 1e-9 * weight.abs(), "{bal:?}");
    // The paper's interface force does not balance: it is not the reaction.
    assert!(solid.1.abs() > 0.0);
}
