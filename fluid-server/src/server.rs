//! The gRPC wrapper around [`FluidSolver`]: validation in, status codes out
//! (`cosim_serve::solver_service!`), and the fluid's Describe.

use crate::solver::{describe, FluidError, FluidSolver};
use cosim_proto::fluid_solver_server::FluidSolver as FluidService;
use cosim_proto::*;
use tonic::{Request, Response, Status};

fn configured(s: &FluidSolver) -> FluidConfigureResponse {
    FluidConfigureResponse { fluid_particles: s.parts.n_fluid as u64, wall_particles: s.parts.n_wall as u64, stable_dt: s.stable_dt(), sound_speed: s.c, kernel_support: s.kernel().support() }
}

cosim_serve::solver_service! {
    FluidServer: FluidService, FluidSolver, FluidError, pool "fluid",
    Configure(FluidConfig) -> FluidConfigureResponse = configured,
    Advance(FluidAdvanceRequest.solid) -> FluidAdvanceResponse.loads,
    Snapshot -> FluidSnapshot,
    {
        async fn describe(&self, req: Request<FluidConfig>) -> Result<Response<FluidDescription>, Status> {
            describe(&req.into_inner()).map(Response::new).map_err(status)
        }
    }
}
