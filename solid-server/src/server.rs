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
    {
        async fn describe(&self, _req: ::tonic::Request<DescribeRequest>) -> Result<::tonic::Response<SolidDescription>, ::tonic::Status> {
            Ok(::tonic::Response::new(description()))
        }
    }
}

/// Everything the contract's SolidConfig offers: this solver is the one it was written for.
pub fn description() -> SolidDescription {
    let options = ["tlsph", "loads", "initial_velocity", "damping", "interface_corners", "omit_acceleration", "shapes", "interpolate", "save_state", "retake"];
    SolidDescription {
        name: "solid-server".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        method: "total-Lagrangian SPH (He et al., section 3)".into(),
        options: options.map(String::from).to_vec(),
        probe_kinds: ProbeKind::SOLID.iter().chain(&ProbeKind::PAIR_STRETCH).map(|&k| k as i32).collect(),
        stress_models: [StressModel::PaperHookeAlmansi, StressModel::StVenantKirchhoff, StressModel::NeoHookean].map(|m| m as i32).to_vec(),
        plane_stress: true,
        plane_strain: true,
    }
}
