//! `fluid-server`: the WCSPH solver served as `cosim.v1.FluidSolver`.

use cosim_proto::{fluid_solver_server::FluidSolverServer, MAX_MESSAGE_BYTES};

// One thread (`cosim_serve::main`): the exchange's latency is most of the
// coordination cost, and a step handed to another thread adds two wake-ups.
#[tokio::main(flavor = "current_thread")]
async fn main() {
    cosim_serve::main("fluid-server", "WCSPH fluid solver, served over gRPC (cosim.v1.FluidSolver)", |host| {
        FluidSolverServer::new(wcsph::server::FluidServer::new(host)).max_decoding_message_size(MAX_MESSAGE_BYTES).max_encoding_message_size(MAX_MESSAGE_BYTES)
    })
    .await
}
