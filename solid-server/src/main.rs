//! `solid-server`: the TLSPH solver served as `cosim.v1.SolidSolver`.
use clap::Parser;
use cosim_proto::solid_solver_server::SolidSolverServer;
use std::sync::Arc;
use tonic::server::NamedService;

#[derive(Parser)]
#[command(about = "TLSPH solid solver, served over gRPC (cosim.v1.SolidSolver)")]
struct Args {
    #[command(flatten)]
    serve: cosim_serve::ServeArgs,
}

// One thread serves the RPCs and is also the solver pool's worker 0
// (`cosim_serve::solver_pool`): an Advance is read, computed and answered on
// the thread that parked on the socket, with no hand-off to another thread
// (the exchange's latency is most of the coordination cost; see BENCHMARKS.md).
#[tokio::main(flavor = "current_thread")]
async fn main() {
    let args = Args::parse();
    let shutdown = Arc::new(tokio::sync::Notify::new());
    let mut server = tlsph::server::SolidServer::new(shutdown.clone());
    server.advance_stream = !args.serve.no_advance_stream;
    server.advance_probes = !args.serve.no_advance_probes;
    let svc = SolidSolverServer::new(server).max_decoding_message_size(cosim_proto::MAX_MESSAGE_BYTES).max_encoding_message_size(cosim_proto::MAX_MESSAGE_BYTES);
    let name = <SolidSolverServer<tlsph::server::SolidServer> as NamedService>::NAME;
    if let Err(e) = cosim_serve::serve(args.serve, tonic::service::Routes::new(svc), name, shutdown).await {
        eprintln!("solid-server: {e}");
        std::process::exit(1);
    }
}
