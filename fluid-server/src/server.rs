//! The gRPC wrapper around [`FluidSolver`]: validation in, status codes out.

use crate::solver::{describe, FluidError, FluidSolver};
use cosim_proto::fluid_solver_server::FluidSolver as FluidService;
use cosim_proto::*;
use cosim_serve::Hosted;
use std::sync::Arc;
use tokio::sync::Notify;
use tonic::{Request, Response, Status, Streaming};

pub struct FluidServer {
    /// The solver once configured, and the pool its parallel loops run in
    /// (`install`), so each loop starts on a pool worker instead of being
    /// handed over from the async runtime's thread and waited for (measured
    /// 6-20 % per step); see [`cosim_serve::solver_pool`].
    solver: Hosted<FluidSolver>,
    /// Notified by Shutdown so the binary can stop serving.
    pub shutdown: Arc<Notify>,
    /// Serve AdvanceStream (the optional lockstep stream).
    pub advance_stream: bool,
    /// Answer the probes an Advance asks for (`probes`).
    pub advance_probes: bool,
}

impl FluidServer {
    pub fn new(shutdown: Arc<Notify>) -> Self {
        FluidServer { solver: Hosted::new("fluid"), shutdown, advance_stream: true, advance_probes: true }
    }
}

fn status(e: FluidError) -> Status {
    match e {
        FluidError::Config(m) | FluidError::Request(m) => Status::invalid_argument(m),
    }
}

/// One Advance, unary or streamed: the step inside the solver's pool.
fn advance(solver: &Hosted<FluidSolver>, r: FluidAdvanceRequest, answer_probes: bool) -> Result<FluidAdvanceResponse, Status> {
    solver.step(|s| {
        let (loads, stable_dt, stats) = s.advance(r.t, r.dt, r.solid.as_ref()).map_err(status)?;
        let probes = (r.probes && answer_probes).then(|| ProbeValues { values: s.probe_values() });
        Ok(FluidAdvanceResponse { loads: Some(loads), stable_dt, stats: Some(stats), probes })
    })
}

#[tonic::async_trait]
impl FluidService for FluidServer {
    async fn describe(&self, req: Request<FluidConfig>) -> Result<Response<FluidDescription>, Status> {
        describe(&req.into_inner()).map(Response::new).map_err(status)
    }

    async fn configure(&self, req: Request<FluidConfig>) -> Result<Response<FluidConfigureResponse>, Status> {
        let cfg = req.into_inner();
        let s = tokio::task::spawn_blocking(move || FluidSolver::new(cfg)).await.map_err(|e| Status::internal(e.to_string()))?.map_err(status)?;
        let resp =
            FluidConfigureResponse { fluid_particles: s.parts.n_fluid as u64, wall_particles: s.parts.n_wall as u64, stable_dt: s.stable_dt(), sound_speed: s.c, kernel_support: s.kernel().support() };
        self.solver.set(s)?;
        Ok(Response::new(resp))
    }

    async fn advance(&self, req: Request<FluidAdvanceRequest>) -> Result<Response<FluidAdvanceResponse>, Status> {
        advance(&self.solver, req.into_inner(), self.advance_probes).map(Response::new)
    }

    type AdvanceStreamStream = cosim_serve::LockstepStream<FluidAdvanceResponse>;

    async fn advance_stream(&self, req: Request<Streaming<FluidAdvanceRequest>>) -> Result<Response<Self::AdvanceStreamStream>, Status> {
        if !self.advance_stream {
            return Err(Status::unimplemented("AdvanceStream is off (--no-advance-stream)"));
        }
        let (solver, answer_probes) = (self.solver.clone(), self.advance_probes);
        Ok(Response::new(cosim_serve::lockstep(req.into_inner(), move |r| advance(&solver, r, answer_probes))))
    }

    async fn snapshot(&self, req: Request<SnapshotRequest>) -> Result<Response<FluidSnapshot>, Status> {
        let particles = req.into_inner().particles;
        self.solver.read(|s| s.snapshot(particles)).map(Response::new)
    }

    async fn shutdown(&self, _req: Request<ShutdownRequest>) -> Result<Response<ShutdownResponse>, Status> {
        self.shutdown.notify_one();
        Ok(Response::new(ShutdownResponse {}))
    }
}
