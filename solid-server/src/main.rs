//! `solid-server`: the TLSPH solver served as `cosim.v1.SolidSolver`.

use cosim_proto::{solid_solver_server::SolidSolverServer, MAX_MESSAGE_BYTES};

// One thread serves the RPCs (`cosim_serve::main`); the steps run in the
// solver's pool, so that this thread stays free to see a call cancelled.
#[tokio::main(flavor = "current_thread")]
async fn main() {
    cosim_serve::main("solid-server", "TLSPH solid solver, served over gRPC (cosim.v1.SolidSolver)", |host| {
        SolidSolverServer::new(cosim_serve::Server::<tlsph::AnySolid>::new(host, "solid")).max_decoding_message_size(MAX_MESSAGE_BYTES).max_encoding_message_size(MAX_MESSAGE_BYTES)
    })
    .await
}
