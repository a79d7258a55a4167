//! Scenes of the shipped case files, loaded through the coordinator library
//! and handed to the two solver libraries directly (`coupled.rs`,
//! `allocation.rs`): no network, the Configure messages `cosim run` sends.
#![allow(dead_code)]

use cosim::case::contract;
use cosim_proto::*;
use cosim_tests::case;
use tlsph::SolidSolver;
use wcsph::FluidSolver;

/// The fluid's and the solid's Configure for `cases/NAME` with `--set`-style
/// overrides; the fluid describes its own kernel reach, as it does to `cosim`.
pub fn scene(name: &str, sets: &[&str]) -> (FluidConfig, SolidConfig) {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let lc = cosim::load(&case(name), &sets).unwrap_or_else(|e| panic!("{e}"));
    let described = wcsph::solver::describe(&contract::fluid_config(&lc.case, None).expect("a [fluid] section")).unwrap();
    let fluid = contract::fluid_config(&lc.case, Some(&described)).unwrap();
    let solid = contract::solid_config(&lc.case, described.kernel_support, true).expect("a [solid] section");
    (fluid, solid)
}

/// The two solvers of a scene, the fluid configured with the solid's
/// coupling particles at t = 0, and those kinematics.
pub fn solvers((mut fc, sc): (FluidConfig, SolidConfig)) -> (FluidSolver, SolidSolver, SolidKinematics) {
    let s = SolidSolver::new(sc).unwrap();
    let kin = s.kinematics();
    fc.solid = Some(kin.clone());
    (FluidSolver::new(fc).unwrap(), s, kin)
}
