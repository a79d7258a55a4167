//! Scenes of the shipped case files, loaded through the coordinator library
//! and handed to the two solver libraries directly (`coupled.rs`,
//! `allocation.rs`): no network, the Configure messages `cosim run` sends,
//! coupled by the coordinator's own coupled step ([`Coupling`]).
#![allow(dead_code)]

use cosim::case::contract;
use cosim::participant::{InProcess, Role};
use cosim::scheme::{Coupled, Scheme, Stable};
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

/// The coupling scheme `cases/NAME` declares.
pub fn scheme(name: &str, sets: &[&str]) -> Scheme {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Scheme::from_case(&cosim::load(&case(name), &sets).unwrap_or_else(|e| panic!("{e}")).case.coupling)
}

/// A scene's two solvers coupled in this process by the step `cosim run`
/// takes ([`Scheme::step`], the scheme the case declares: its exchange, its
/// checks, its takes), over [`InProcess`] participants instead of served ones.
pub struct Coupling {
    pub fluid: InProcess<FluidSolver>,
    pub solid: InProcess<SolidSolver>,
    scheme: Scheme,
    kinematics: bytes::Bytes,
    summary: cosim::RunSummary,
    /// The coupled time, s, and the steps taken.
    pub t: f64,
    pub steps: u64,
    /// Drives the step's futures (an in-process Advance is ready at once).
    runtime: tokio::runtime::Runtime,
}

impl Coupling {
    /// `cases/NAME` with `--set`-style overrides, at t = 0.
    pub fn of(name: &str, sets: &[&str]) -> Coupling {
        Coupling::over(solvers(scene(name, sets)), scheme(name, sets))
    }

    /// Two configured solvers and the solid's kinematics they start from.
    pub fn over((f, s, kin): (FluidSolver, SolidSolver, SolidKinematics), scheme: Scheme) -> Coupling {
        use prost::Message;
        let summary = cosim::RunSummary { steps: cosim::sinks::summary::Steps { coupling_particles: kin.len() as u64, ..Default::default() }, ..Default::default() };
        Coupling {
            fluid: InProcess::new(Role::Fluid, "fluid", f),
            solid: InProcess::new(Role::Solid, "solid", s),
            scheme,
            kinematics: kin.encode_to_vec().into(),
            summary,
            t: 0.0,
            steps: 0,
            runtime: tokio::runtime::Builder::new_current_thread().build().expect("a runtime"),
        }
    }

    /// The scheme's step length from the solvers' stable steps (Eq. 24).
    pub fn step_size(&self) -> f64 {
        self.scheme.step_size(Stable { fluid: self.fluid.solver.stable_dt(), solid: self.solid.solver.stable_dt() })
    }

    /// One coupled step over [t, t + dt]; a blow-up fails the test.
    pub fn step(&mut self, dt: f64) {
        let n_coupling = self.summary.steps.coupling_particles as usize;
        let mut c = Coupled { fluid: &mut self.fluid, solid: &mut self.solid, kinematics: self.kinematics.clone(), log: None, log_every: 1, summary: &mut self.summary, n_coupling };
        let answers = self.runtime.block_on(self.scheme.step(&mut c, self.steps, self.t, dt, false)).unwrap_or_else(|e| panic!("step {}: {e}", self.steps));
        self.kinematics = c.kinematics;
        if let Some(b) = answers.blow_up("fluid", "solid") {
            panic!("step {}, t = {} s: {b:?}", self.steps, self.t);
        }
        self.t += dt;
        self.steps += 1;
    }

    /// The solid's coupling particles as last exchanged.
    pub fn kinematics(&self) -> SolidKinematics {
        use prost::Message;
        SolidKinematics::decode(self.kinematics.as_ref()).expect("kinematics the solid encoded")
    }
}
