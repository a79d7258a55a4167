//! `fluid-server`: the WCSPH solver served as `cosim.v1.FluidSolver`.
use clap::Parser;
use cosim_proto::fluid_solver_server::FluidSolverServer;
use std::sync::Arc;
use tonic::server::NamedService;

#[derive(Parser)]
#[command(about = "WCSPH fluid solver, served over gRPC (cosim.v1.FluidSolver)")]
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
    let mut server = wcsph::server::FluidServer::new(shutdown.clone());
    server.advance_stream = !args.serve.no_advance_stream;
    server.advance_probes = !args.serve.no_advance_probes;
    let svc = FluidSolverServer::new(server).max_decoding_message_size(cosim_proto::MAX_MESSAGE_BYTES).max_encoding_message_size(cosim_proto::MAX_MESSAGE_BYTES);
    let name = <FluidSolverServer<wcsph::server::FluidServer> as NamedService>::NAME;
    if let Err(e) = cosim_serve::serve(args.serve, tonic::service::Routes::new(svc), name, shutdown).await {
        eprintln!("fluid-server: {e}");
        std::process::exit(1);
    }
}
