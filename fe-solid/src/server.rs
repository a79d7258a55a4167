//! The gRPC wrapper around [`FeSolver`] (`cosim_serve::solver_service!`).

use crate::solver::{FeError, FeSolver};
use cosim_proto::solid_solver_server::SolidSolver as SolidService;
use cosim_proto::*;

fn configured(s: &FeSolver) -> SolidConfigureResponse {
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
    FeServer: SolidService, FeSolver, FeError, pool "fe-solid",
    Configure(SolidConfig) -> SolidConfigureResponse = configured,
    Advance(SolidAdvanceRequest.loads) -> SolidAdvanceResponse.kinematics,
    Snapshot -> SolidSnapshot,
    {
        async fn describe(&self, _req: ::tonic::Request<DescribeRequest>) -> Result<::tonic::Response<SolidDescription>, ::tonic::Status> {
            Ok(::tonic::Response::new(description()))
        }
    }
}

/// The core, every probe kind, the three stress models in plane stress and
/// plane strain; not the TLSPH numerics, nor shaped bodies.
pub fn description() -> SolidDescription {
    let options = ["loads", "initial_velocity", "damping", "interface_corners", "omit_acceleration", "interpolate", "save_state", "retake"];
    SolidDescription {
        name: "fe-solid".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        method: "total-Lagrangian Q9 finite elements, explicit central differences".into(),
        options: options.map(String::from).to_vec(),
        probe_kinds: ProbeKind::SOLID.iter().map(|&k| k as i32).collect(),
        stress_models: [StressModel::PaperHookeAlmansi, StressModel::StVenantKirchhoff, StressModel::NeoHookean].map(|m| m as i32).to_vec(),
        plane_stress: true,
        plane_strain: true,
    }
}
