//! `fluid-server`: the WCSPH solver served as `cosim.v1.FluidSolver`.

use cosim_proto::{fluid_solver_server::FluidSolverServer, MAX_MESSAGE_BYTES};

// One thread serves the RPCs (`cosim_serve::main`); the steps run in the
// solver's pool, so that this thread stays free to see a call cancelled.
#[tokio::main(flavor = "current_thread")]
async fn main() {
    cosim_serve::main("fluid-server", "WCSPH fluid solver, served over gRPC (cosim.v1.FluidSolver)", |host| {
        FluidSolverServer::new(cosim_serve::Server::<wcsph::AnyFluid>::new(host, "fluid")).max_decoding_message_size(MAX_MESSAGE_BYTES).max_encoding_message_size(MAX_MESSAGE_BYTES)
    })
    .await
}
