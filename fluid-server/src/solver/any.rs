//! The fluid whose dimension its configuration decides (`FluidConfig.dimension`):
//! what the server runs, one binary for 2-D and 3-D cases. Every call goes
//! to the 2-D or the 3-D `Fluid`, the same source compiled for each.

use super::{Fluid, FluidError};
use cosim_proto::{BlowUp, Checkpointed, FluidConfig, FluidConfigureResponse, FluidDescription, FluidLoads, FluidSnapshot, Retake, SolidKinematics, Solver, SolverState, StepStats, Substepping};

pub enum AnyFluid {
    Two(Fluid<2>),
    Three(Fluid<3>),
}

/// `$body` with `$s` bound to the fluid of either dimension.
macro_rules! each {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            AnyFluid::Two($s) => $body,
            AnyFluid::Three($s) => $body,
        }
    };
}

impl AnyFluid {
    /// 2 or 3.
    pub fn dimension(&self) -> usize {
        match self {
            AnyFluid::Two(_) => 2,
            AnyFluid::Three(_) => 3,
        }
    }
}

impl Solver for AnyFluid {
    type Config = FluidConfig;
    type Configured = FluidConfigureResponse;
    type Partner = SolidKinematics;
    type Sent = FluidLoads;
    type Snapshot = FluidSnapshot;
    type DescribeRequest = FluidConfig;
    type Description = FluidDescription;
    const SUBSTEPPING: Substepping = Substepping::Adaptive;

    fn configure(cfg: FluidConfig) -> Result<Self, FluidError> {
        match super::setup::dimension(&cfg)? {
            2 => Fluid::<2>::new(cfg).map(AnyFluid::Two),
            _ => Fluid::<3>::new(cfg).map(AnyFluid::Three),
        }
    }
    fn configured(&self) -> FluidConfigureResponse {
        each!(self, s => s.configured())
    }
    fn describe(cfg: &FluidConfig) -> Result<FluidDescription, FluidError> {
        super::setup::describe(cfg)
    }
    fn advancing(&mut self) -> &mut cosim_proto::Advancing {
        each!(self, s => Solver::advancing(s))
    }
    fn blow_up(&mut self) -> &mut Option<BlowUp> {
        each!(self, s => Solver::blow_up(s))
    }
    fn time(&self) -> f64 {
        each!(self, s => Solver::time(s))
    }
    fn set_time(&mut self, t: f64) {
        each!(self, s => Solver::set_time(s, t))
    }
    fn stable_dt(&self) -> f64 {
        each!(self, s => s.stable_dt())
    }
    fn receive(&mut self, solid: &SolidKinematics) -> Result<(), FluidError> {
        each!(self, s => Solver::receive(s, solid))
    }
    fn substep(&mut self, h: f64, k: u64) -> Option<BlowUp> {
        each!(self, s => Solver::substep(s, h, k))
    }
    fn substeps_done(&mut self, blow_up: Option<BlowUp>) -> Option<BlowUp> {
        each!(self, s => Solver::substeps_done(s, blow_up))
    }
    fn stats(&mut self) -> StepStats {
        each!(self, s => s.stats())
    }
    fn annotate(&mut self, stats: &mut StepStats) {
        each!(self, s => Solver::annotate(s, stats))
    }
    fn sent(&self) -> FluidLoads {
        each!(self, s => Solver::sent(s))
    }
    fn probe_values(&self) -> Vec<f64> {
        each!(self, s => s.probe_values())
    }
    fn snapshot(&self, particles: bool) -> FluidSnapshot {
        each!(self, s => s.snapshot(particles))
    }
}

impl Retake for AnyFluid {
    fn keep(&mut self) {
        each!(self, s => s.keep())
    }
    fn rewind(&mut self) -> bool {
        each!(self, s => s.rewind())
    }
}

impl Checkpointed for AnyFluid {
    fn save_state(&self) -> SolverState {
        each!(self, s => s.save_state())
    }
    fn restore_state(&mut self, state: &SolverState) -> Result<f64, FluidError> {
        each!(self, s => s.restore_state(state))
    }
}
