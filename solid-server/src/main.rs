//! `solid-server`: the TLSPH solver served as `cosim.v1.SolidSolver`.

use cosim_proto::{solid_solver_server::SolidSolverServer, MAX_MESSAGE_BYTES};

// One thread (`cosim_serve::main`): the exchange's latency is most of the
// coordination cost, and a step handed to another thread adds two wake-ups.
#[tokio::main(flavor = "current_thread")]
async fn main() {
    cosim_serve::main("solid-server", "TLSPH solid solver, served over gRPC (cosim.v1.SolidSolver)", |host| {
        SolidSolverServer::new(tlsph::server::SolidServer::new(host)).max_decoding_message_size(MAX_MESSAGE_BYTES).max_encoding_message_size(MAX_MESSAGE_BYTES)
    })
    .await
}
