//! The gRPC service of a solver, written once for every [`Solver`]:
//! [`Server<S>`] serves `cosim.v1.FluidSolver` for a solver whose partner is
//! the solid and `cosim.v1.SolidSolver` for one whose partner is the fluid.
//! Each RPC is one call of the trait; the status codes are
//! [`SolverError`]'s (Config and Request INVALID_ARGUMENT, Deadline
//! DEADLINE_EXCEEDED, State and Unsupported FAILED_PRECONDITION).

use crate::{Answer, Host, Hosted, LockstepStream};
use cosim_proto as pb;
use cosim_proto::{Solver, SolverError};
use tonic::{Request, Response, Status, Streaming};

/// A solver behind its service.
pub struct Server<S> {
    /// The solver once configured, and the pool its parallel loops run in
    /// ([`crate::solver_pool`]).
    solver: Hosted<S>,
    host: Host,
}

impl<S: Solver> Server<S> {
    /// The service of `host`, its solver's pool threads named `pool-N`.
    pub fn new(host: Host, pool: &'static str) -> Self {
        Server { solver: Hosted::new(pool), host }
    }
}

pub fn status(e: SolverError) -> Status {
    match e {
        SolverError::Config(m) | SolverError::Request(m) => Status::invalid_argument(m),
        SolverError::Deadline(m) => Status::deadline_exceeded(m),
        SolverError::State(m) | SolverError::Unsupported(m) => Status::failed_precondition(m),
    }
}

/// One Advance in the solver's pool, off the serving thread: the request's
/// take, then the step, its deadline (a unary call's `grpc-timeout`) and its
/// cancellation checked between the substeps. `answer` builds the response
/// from what was sent, the stable step, the statistics and the probes.
fn advance_in_pool<S: Solver, R: Send + 'static>(
    solver: &Hosted<S>,
    take: i32,
    t: f64,
    dt: f64,
    partner: Option<S::Partner>,
    probes: bool,
    deadline: Option<std::time::Instant>,
    answer: fn(S::Sent, f64, pb::StepStats, Option<pb::ProbeValues>) -> R,
) -> Answer<R>
where
    S::Partner: Send + 'static,
{
    let solver = solver.clone();
    Box::pin(async move {
        solver
            .advance(deadline, move |s, stop| {
                s.advancing().stop = stop;
                pb::Retake::take(s, take).map_err(status)?;
                let (sent, stable_dt, stats) = s.advance(t, dt, partner.as_ref()).map_err(status)?;
                let probes = probes.then(|| pb::ProbeValues { values: s.probe_values() });
                Ok(answer(sent, stable_dt, stats, probes))
            })
            .await
    })
}

/// The service trait `$service` for every solver whose associated types are
/// that side's messages (`$partner`: the request's field with the partner's
/// data).
macro_rules! side {
    ($service:path, $config:ty, $configured:ty, $describe:ty, $description:ty, $request:ident . $partner:ident : $partner_ty:ty, $response:ident : $sent_ty:ty, $snapshot:ty) => {
        #[tonic::async_trait]
        impl<S> $service for Server<S>
        where
            S: Solver<Config = $config, Configured = $configured, DescribeRequest = $describe, Description = $description, Partner = $partner_ty, Sent = $sent_ty, Snapshot = $snapshot>,
        {
            async fn describe(&self, req: Request<$describe>) -> Result<Response<$description>, Status> {
                S::describe(&req.into_inner()).map(Response::new).map_err(status)
            }

            async fn configure(&self, req: Request<$config>) -> Result<Response<$configured>, Status> {
                let cfg = req.into_inner();
                let built = tokio::task::spawn_blocking(move || S::configure(cfg)).await;
                let s = built.map_err(|e| Status::internal(e.to_string()))?.map_err(status)?;
                let resp = s.configured();
                self.solver.set(s)?;
                Ok(Response::new(resp))
            }

            async fn advance(&self, req: Request<pb::$request>) -> Result<Response<pb::$response>, Status> {
                let deadline = pb::grpc_deadline(req.metadata().get("grpc-timeout").and_then(|v| v.to_str().ok()));
                let r = req.into_inner();
                let probes = r.probes && self.host.advance_probes;
                advance_in_pool(&self.solver, r.take, r.t, r.dt, r.$partner, probes, deadline, answer).await.map(Response::new)
            }

            type AdvanceStreamStream = LockstepStream<pb::$response>;

            async fn advance_stream(&self, req: Request<Streaming<pb::$request>>) -> Result<Response<Self::AdvanceStreamStream>, Status> {
                fn streamed<S>(solver: &Hosted<S>, r: pb::$request, answer_probes: bool) -> Answer<pb::$response>
                where
                    S: Solver<Partner = $partner_ty, Sent = $sent_ty>,
                {
                    advance_in_pool(solver, r.take, r.t, r.dt, r.$partner, r.probes && answer_probes, None, answer)
                }
                self.host.lockstep(&self.solver, req.into_inner(), streamed::<S>).await.map(Response::new)
            }

            async fn snapshot(&self, req: Request<pb::SnapshotRequest>) -> Result<Response<$snapshot>, Status> {
                let particles = req.into_inner().particles;
                self.solver.read(|s| s.snapshot(particles)).map(Response::new)
            }

            async fn save_state(&self, _req: Request<pb::SaveStateRequest>) -> Result<Response<pb::SolverState>, Status> {
                self.solver.read(|s| s.save_state()).map(Response::new)
            }

            async fn restore_state(&self, req: Request<pb::SolverState>) -> Result<Response<pb::RestoreStateResponse>, Status> {
                let state = req.into_inner();
                let stable_dt = self.solver.step(|s| s.restore_state(&state).map_err(status))?;
                Ok(Response::new(pb::RestoreStateResponse { stable_dt }))
            }

            async fn shutdown(&self, _req: Request<pb::ShutdownRequest>) -> Result<Response<pb::ShutdownResponse>, Status> {
                Ok(Response::new(self.host.shutdown()))
            }
        }
    };
}

mod fluid {
    use super::*;
    fn answer(loads: pb::FluidLoads, stable_dt: f64, stats: pb::StepStats, probes: Option<pb::ProbeValues>) -> pb::FluidAdvanceResponse {
        pb::FluidAdvanceResponse { loads: Some(loads), stable_dt, stats: Some(stats), probes }
    }
    side!(pb::fluid_solver_server::FluidSolver, pb::FluidConfig, pb::FluidConfigureResponse, pb::FluidConfig, pb::FluidDescription, FluidAdvanceRequest.solid: pb::SolidKinematics, FluidAdvanceResponse: pb::FluidLoads, pb::FluidSnapshot);
}

mod solid {
    use super::*;
    fn answer(kinematics: pb::SolidKinematics, stable_dt: f64, stats: pb::StepStats, probes: Option<pb::ProbeValues>) -> pb::SolidAdvanceResponse {
        pb::SolidAdvanceResponse { kinematics: Some(kinematics), stable_dt, stats: Some(stats), probes }
    }
    side!(pb::solid_solver_server::SolidSolver, pb::SolidConfig, pb::SolidConfigureResponse, pb::DescribeRequest, pb::SolidDescription, SolidAdvanceRequest.loads: pb::FluidLoads, SolidAdvanceResponse: pb::SolidKinematics, pb::SolidSnapshot);
}
