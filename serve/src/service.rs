//! The gRPC service of a solver, written once for the fluid and the solid:
//! [`solver_service!`] makes the server type and its tonic trait impl from
//! the solver's plain API (`new`, `advance`, `probe_values`, `snapshot`).

/// Defines `$server`, the service `$service` (a `cosim.v1` solver service)
/// over the solver library type `$solver`:
/// - Configure builds `$solver::new(config)` off the serving thread and
///   answers `$configured(&solver)`;
/// - Advance and AdvanceStream step it inside its pool with the request's
///   `$partner` field and answer `$sent` (and the probes when asked),
///   after the request's `take` ([`cosim_proto::Retake`], which `$solver`
///   implements);
/// - Snapshot, SaveState, RestoreState and Shutdown.
///
/// `$error` is the solver's error type (`Config(String) | Request(String)`,
/// both INVALID_ARGUMENT, `Deadline(String)`, DEADLINE_EXCEEDED, and
/// `State(String) | Unsupported(String)` (a state RestoreState cannot take, a
/// contract version not spoken), FAILED_PRECONDITION). Further methods of the service (the
/// fluid's Describe) follow in `{ ... }`.
#[macro_export]
macro_rules! solver_service {
    (
        $server:ident: $service:path, $solver:ty, $error:ident, pool $pool:literal,
        Configure($config:ty) -> $configure_response:ty = $configured:path,
        Advance($request:ident . $partner:ident) -> $response:ident . $sent:ident,
        Snapshot -> $snapshot:ty,
        { $($extra:item)* }
    ) => {
        pub struct $server {
            /// The solver once configured, and the pool its parallel loops
            /// run in ([`cosim_serve::solver_pool`]).
            solver: $crate::Hosted<$solver>,
            host: $crate::Host,
        }

        impl $server {
            pub fn new(host: $crate::Host) -> Self {
                $server { solver: $crate::Hosted::new($pool), host }
            }
        }

        fn status(e: $error) -> ::tonic::Status {
            match e {
                $error::Config(m) | $error::Request(m) => ::tonic::Status::invalid_argument(m),
                $error::Deadline(m) => ::tonic::Status::deadline_exceeded(m),
                $error::State(m) | $error::Unsupported(m) => ::tonic::Status::failed_precondition(m),
            }
        }

        /// One Advance streamed: the step inside the solver's pool.
        fn advance(solver: &$crate::Hosted<$solver>, r: $request, answer_probes: bool) -> $crate::Answer<$response> {
            advance_by(solver, r, answer_probes, None)
        }

        /// One Advance in the solver's pool; a unary call's deadline
        /// (`grpc-timeout`) and its cancellation are checked between the
        /// substeps.
        fn advance_by(solver: &$crate::Hosted<$solver>, r: $request, answer_probes: bool, deadline: Option<::std::time::Instant>) -> $crate::Answer<$response> {
            let solver = solver.clone();
            Box::pin(async move { solver.advance(deadline, move |s, stop| {
                s.set_deadline(stop);
                ::cosim_proto::Retake::take(s, r.take).map_err(status)?;
                let (sent, stable_dt, stats) = s.advance(r.t, r.dt, r.$partner.as_ref()).map_err(status)?;
                let probes = (r.probes && answer_probes).then(|| cosim_proto::ProbeValues { values: s.probe_values() });
                Ok($response { $sent: Some(sent), stable_dt, stats: Some(stats), probes })
            }).await })
        }

        #[::tonic::async_trait]
        impl $service for $server {
            async fn configure(&self, req: ::tonic::Request<$config>) -> Result<::tonic::Response<$configure_response>, ::tonic::Status> {
                let cfg = req.into_inner();
                let built = ::tokio::task::spawn_blocking(move || <$solver>::new(cfg)).await;
                let s = built.map_err(|e| ::tonic::Status::internal(e.to_string()))?.map_err(status)?;
                let resp = $configured(&s);
                self.solver.set(s)?;
                Ok(::tonic::Response::new(resp))
            }

            async fn advance(&self, req: ::tonic::Request<$request>) -> Result<::tonic::Response<$response>, ::tonic::Status> {
                let deadline = cosim_proto::grpc_deadline(req.metadata().get("grpc-timeout").and_then(|v| v.to_str().ok()));
                advance_by(&self.solver, req.into_inner(), self.host.advance_probes, deadline).await.map(::tonic::Response::new)
            }

            type AdvanceStreamStream = $crate::LockstepStream<$response>;

            async fn advance_stream(&self, req: ::tonic::Request<::tonic::Streaming<$request>>) -> Result<::tonic::Response<Self::AdvanceStreamStream>, ::tonic::Status> {
                self.host.lockstep(&self.solver, req.into_inner(), advance).await.map(::tonic::Response::new)
            }

            async fn snapshot(&self, req: ::tonic::Request<cosim_proto::SnapshotRequest>) -> Result<::tonic::Response<$snapshot>, ::tonic::Status> {
                let particles = req.into_inner().particles;
                self.solver.read(|s| s.snapshot(particles)).map(::tonic::Response::new)
            }

            async fn save_state(&self, _req: ::tonic::Request<cosim_proto::SaveStateRequest>) -> Result<::tonic::Response<cosim_proto::SolverState>, ::tonic::Status> {
                self.solver.read(|s| s.save_state()).map(::tonic::Response::new)
            }

            async fn restore_state(&self, req: ::tonic::Request<cosim_proto::SolverState>) -> Result<::tonic::Response<cosim_proto::RestoreStateResponse>, ::tonic::Status> {
                let state = req.into_inner();
                let stable_dt = self.solver.step(|s| s.restore_state(&state).map_err(status))?;
                Ok(::tonic::Response::new(cosim_proto::RestoreStateResponse { stable_dt }))
            }

            async fn shutdown(&self, _req: ::tonic::Request<cosim_proto::ShutdownRequest>) -> Result<::tonic::Response<cosim_proto::ShutdownResponse>, ::tonic::Status> {
                Ok(::tonic::Response::new(self.host.shutdown()))
            }

            $($extra)*
        }
    };
}
