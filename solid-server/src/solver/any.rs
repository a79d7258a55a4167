//! The solid whose dimension its configuration decides
//! (`SolidConfig.dimension`): what the server runs, one binary for 2-D and
//! 3-D cases. Every call goes to the 2-D or the 3-D `Tlsph`, the same source
//! compiled for each.

use super::Tlsph;
use cosim_proto::{Advancing, BlowUp, Checkpointed, FluidLoads, ProbeKind, Retake, Solid, SolidConfig, SolidDescription, SolidKinematics, SolidSnapshot, SolverError, SolverState, StepStats};

pub enum AnySolid {
    Two(Tlsph<2>),
    Three(Tlsph<3>),
}

/// `$body` with `$s` bound to the solid of either dimension.
macro_rules! each {
    ($self:expr, $s:ident => $body:expr) => {
        match $self {
            AnySolid::Two($s) => $body,
            AnySolid::Three($s) => $body,
        }
    };
}

impl AnySolid {
    /// 2 or 3.
    pub fn dimension(&self) -> usize {
        match self {
            AnySolid::Two(_) => 2,
            AnySolid::Three(_) => 3,
        }
    }

    /// Everything the contract's SolidConfig offers, in 2-D and 3-D (in 3-D
    /// bodies and clamps are boxes: Configure says so): this solver is the
    /// one it was written for.
    pub fn description() -> SolidDescription {
        let options = ["tlsph", "loads", "initial_velocity", "damping", "interface_corners", "omit_acceleration", "shapes", "interpolate", "save_state", "retake", "periodic"];
        let kinds = ProbeKind::SOLID.iter().chain(&ProbeKind::PAIR_STRETCH).chain(&ProbeKind::SOLID_3D).copied();
        SolidDescription { dimensions: vec![2, 3], ..SolidDescription::every_model("solid-server", env!("CARGO_PKG_VERSION"), "total-Lagrangian SPH (He et al., section 3)", &options, kinds) }
    }
}

impl Solid for AnySolid {
    fn configure(cfg: SolidConfig) -> Result<Self, SolverError> {
        match super::setup::dimension(&cfg)? {
            2 => Tlsph::<2>::new(cfg).map(AnySolid::Two),
            _ => Tlsph::<3>::new(cfg).map(AnySolid::Three),
        }
    }
    fn description() -> SolidDescription {
        AnySolid::description()
    }
    fn advancing(&mut self) -> &mut Advancing {
        each!(self, s => Solid::advancing(s))
    }
    fn blow_up(&mut self) -> &mut Option<BlowUp> {
        each!(self, s => Solid::blow_up(s))
    }
    fn time(&self) -> f64 {
        each!(self, s => Solid::time(s))
    }
    fn set_time(&mut self, t: f64) {
        each!(self, s => Solid::set_time(s, t))
    }
    fn particles(&self) -> usize {
        each!(self, s => Solid::particles(s))
    }
    fn clamped_particles(&self) -> usize {
        each!(self, s => Solid::clamped_particles(s))
    }
    fn coupling(&self) -> &[usize] {
        each!(self, s => Solid::coupling(s))
    }
    fn stable_dt(&self) -> f64 {
        each!(self, s => s.stable_dt())
    }
    fn sound_speed(&self) -> f64 {
        each!(self, s => s.sound_speed())
    }
    fn kinematics(&self) -> SolidKinematics {
        each!(self, s => s.kinematics())
    }
    fn set_loads(&mut self, loads: &FluidLoads) -> Result<(), SolverError> {
        each!(self, s => s.set_loads(loads))
    }
    fn integrate(&mut self, h: f64) -> Option<BlowUp> {
        each!(self, s => Solid::integrate(s, h))
    }
    fn stats(&self) -> StepStats {
        each!(self, s => s.stats())
    }
    fn probe(&self, k: usize) -> f64 {
        each!(self, s => s.probe(k))
    }
    fn probe_count(&self) -> usize {
        each!(self, s => Solid::probe_count(s))
    }
    fn snapshot(&self, particles: bool) -> SolidSnapshot {
        each!(self, s => s.snapshot(particles))
    }
}

impl Retake for AnySolid {
    fn keep(&mut self) {
        each!(self, s => s.keep())
    }
    fn rewind(&mut self) -> bool {
        each!(self, s => s.rewind())
    }
}

impl Checkpointed for AnySolid {
    fn save_state(&self) -> SolverState {
        each!(self, s => s.save_state())
    }
    fn restore_state(&mut self, state: &SolverState) -> Result<f64, SolverError> {
        each!(self, s => s.restore_state(state))
    }
}
