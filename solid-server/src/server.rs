//! The gRPC wrapper around [`SolidSolver`]: validation in, status codes out.

use crate::solver::{SolidError, SolidSolver};
use cosim_proto::solid_solver_server::SolidSolver as SolidService;
use cosim_proto::*;
use cosim_serve::Hosted;
use std::sync::Arc;
use tokio::sync::Notify;
use tonic::{Request, Response, Status, Streaming};

pub struct SolidServer {
    /// The solver once configured, and its pool (see the fluid server).
    solver: Hosted<SolidSolver>,
    pub shutdown: Arc<Notify>,
    /// Serve AdvanceStream (the optional lockstep stream).
    pub advance_stream: bool,
    /// Answer the probes an Advance asks for (`probes`).
    pub advance_probes: bool,
}

impl SolidServer {
    pub fn new(shutdown: Arc<Notify>) -> Self {
        SolidServer { solver: Hosted::new("solid"), shutdown, advance_stream: true, advance_probes: true }
    }
}

fn status(e: SolidError) -> Status {
    match e {
        SolidError::Config(m) | SolidError::Request(m) => Status::invalid_argument(m),
    }
}

/// One Advance, unary or streamed: the step inside the solver's pool.
fn advance(solver: &Hosted<SolidSolver>, r: SolidAdvanceRequest, answer_probes: bool) -> Result<SolidAdvanceResponse, Status> {
    solver.step(|s| {
        let (kinematics, stable_dt, stats) = s.advance(r.t, r.dt, r.loads.as_ref()).map_err(status)?;
        let probes = (r.probes && answer_probes).then(|| ProbeValues { values: s.probe_values() });
        Ok(SolidAdvanceResponse { kinematics: Some(kinematics), stable_dt, stats: Some(stats), probes })
    })
}

#[tonic::async_trait]
impl SolidService for SolidServer {
    async fn configure(&self, req: Request<SolidConfig>) -> Result<Response<SolidConfigureResponse>, Status> {
        let cfg = req.into_inner();
        let s = tokio::task::spawn_blocking(move || SolidSolver::new(cfg)).await.map_err(|e| Status::internal(e.to_string()))?.map_err(status)?;
        let resp = SolidConfigureResponse {
            solid_particles: s.len() as u64,
            clamped_particles: s.clamped_count() as u64,
            stable_dt: s.stable_dt(),
            sound_speed: s.sound_speed(),
            coupling: Some(s.kinematics()),
            coupling_particle_index: s.coupling.iter().map(|&i| i as u32).collect(),
        };
        self.solver.set(s)?;
        Ok(Response::new(resp))
    }

    async fn advance(&self, req: Request<SolidAdvanceRequest>) -> Result<Response<SolidAdvanceResponse>, Status> {
        advance(&self.solver, req.into_inner(), self.advance_probes).map(Response::new)
    }

    type AdvanceStreamStream = cosim_serve::LockstepStream<SolidAdvanceResponse>;

    async fn advance_stream(&self, req: Request<Streaming<SolidAdvanceRequest>>) -> Result<Response<Self::AdvanceStreamStream>, Status> {
        if !self.advance_stream {
            return Err(Status::unimplemented("AdvanceStream is off (--no-advance-stream)"));
        }
        let (solver, answer_probes) = (self.solver.clone(), self.advance_probes);
        Ok(Response::new(cosim_serve::lockstep(req.into_inner(), move |r| advance(&solver, r, answer_probes))))
    }

    async fn snapshot(&self, req: Request<SnapshotRequest>) -> Result<Response<SolidSnapshot>, Status> {
        let particles = req.into_inner().particles;
        self.solver.read(|s| s.snapshot(particles)).map(Response::new)
    }

    async fn shutdown(&self, _req: Request<ShutdownRequest>) -> Result<Response<ShutdownResponse>, Status> {
        self.shutdown.notify_one();
        Ok(Response::new(ShutdownResponse {}))
    }
}
