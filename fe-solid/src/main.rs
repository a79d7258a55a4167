//! `fe-solid-server`: the Q9 finite-element solid served as `cosim.v1.SolidSolver`.

use cosim_proto::{solid_solver_server::SolidSolverServer, MAX_MESSAGE_BYTES};

#[tokio::main(flavor = "current_thread")]
async fn main() {
    cosim_serve::main("fe-solid-server", "Total-Lagrangian Q9 finite-element solid solver, served over gRPC (cosim.v1.SolidSolver)", |host| {
        SolidSolverServer::new(cosim_serve::Server::<fesolid::FeSolver>::new(host, "fe-solid")).max_decoding_message_size(MAX_MESSAGE_BYTES).max_encoding_message_size(MAX_MESSAGE_BYTES)
    })
    .await
}
