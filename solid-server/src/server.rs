//! The gRPC wrapper around [`SolidSolver`]: validation in, status codes out
//! (`cosim_serve::solver_service!`).

use crate::solver::{SolidError, SolidSolver};
use cosim_proto::solid_solver_server::SolidSolver as SolidService;
use cosim_proto::*;

fn configured(s: &SolidSolver) -> SolidConfigureResponse {
    SolidConfigureResponse {
        solid_particles: s.len() as u64,
        clamped_particles: s.clamped_count() as u64,
        stable_dt: s.stable_dt(),
        sound_speed: s.sound_speed(),
        coupling: Some(s.kinematics()),
        coupling_particle_index: s.coupling.iter().map(|&i| i as u32).collect(),
    }
}

cosim_serve::solver_service! {
    SolidServer: SolidService, SolidSolver, SolidError, pool "solid",
    Configure(SolidConfig) -> SolidConfigureResponse = configured,
    Advance(SolidAdvanceRequest.loads) -> SolidAdvanceResponse.kinematics,
    Snapshot -> SolidSnapshot,
    {}
}
