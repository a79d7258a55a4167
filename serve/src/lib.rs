//! Hosting a solver service the way every cosim solver process does it:
//! bind to 127.0.0.1 (unless told otherwise) at the port given (0: any free
//! port), print `LISTENING <addr>` on stdout for the parent, serve the solver
//! with the standard gRPC health service and server reflection, and stop on the
//! solver's Shutdown RPC or on SIGINT/SIGTERM. Launched by a coordinator,
//! it takes the run's secret from the environment (`COSIM_TOKEN`) and
//! refuses every call that does not carry it.

mod service;

pub use service::{status, Server};

use std::net::SocketAddr;
use std::sync::{Arc, Mutex, MutexGuard};
use tokio::sync::Notify;
use tonic::service::Routes;
use tonic::transport::server::TcpIncoming;
use tonic::Status;

/// The pool a solver's steps and their parallel loops run in, threads of
/// its own: the thread that serves the RPCs stays free while a step
/// computes, so that it answers health and sees a call cancelled (which
/// then stops the step at its next substep). That costs two thread wake-ups
/// per Advance, which running the step on the serving thread saved, but a
/// step there made the server deaf to everything until it ended, and a
/// cancelled stream with a huge dt pinned it for good.
pub fn solver_pool(prefix: &'static str) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().thread_name(move |i: usize| format!("{prefix}-{i}")).build().expect("rayon thread pool")
}

/// Sets the flag when dropped unless disarmed: a call's future dropped
/// before its step ended (the client cancelled, or hung up).
struct CancelOnDrop(Option<Arc<std::sync::atomic::AtomicBool>>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(c) = self.0.take() {
            c.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

/// A solver behind its service: none until Configure, shared between the
/// unary handlers and the lockstep stream's step (no lock is held across an
/// await), and the pool its parallel loops run in ([`solver_pool`]).
pub struct Hosted<S> {
    solver: Arc<Mutex<Option<S>>>,
    pool: Arc<rayon::ThreadPool>,
}

impl<S> Clone for Hosted<S> {
    fn clone(&self) -> Self {
        Hosted { solver: self.solver.clone(), pool: self.pool.clone() }
    }
}

impl<S: Send + 'static> Hosted<S> {
    /// Runs an Advance `f` on the configured solver in its pool, off the
    /// serving thread, with when to stop: `deadline`, or this future dropped
    /// (the call or its stream cancelled), which sets the flag the solver
    /// checks between substeps. FailedPrecondition before Configure.
    pub async fn advance<R: Send + 'static>(&self, deadline: Option<std::time::Instant>, f: impl FnOnce(&mut S, cosim_proto::StopWhen) -> Result<R, Status> + Send + 'static) -> Result<R, Status> {
        let cancelled = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let mut guard = CancelOnDrop(Some(cancelled.clone()));
        let stop = cosim_proto::StopWhen { deadline, cancelled: Some(cancelled) };
        let (tx, rx) = tokio::sync::oneshot::channel();
        let solver = self.solver.clone();
        self.pool.spawn(move || {
            let run = std::panic::AssertUnwindSafe(|| {
                let mut guard = solver.lock().map_err(|_| Status::internal("the solver panicked in an earlier call"))?;
                let s = guard.as_mut().ok_or_else(not_configured)?;
                f(s, stop)
            });
            let r = std::panic::catch_unwind(run).unwrap_or_else(|_| Err(Status::internal("the solver panicked in this step")));
            let _ = tx.send(r);
        });
        let r = rx.await.unwrap_or_else(|_| Err(Status::internal("the solver's step ended without an answer")));
        guard.0 = None;
        r
    }
}

impl<S: Send> Hosted<S> {
    /// No solver yet; the pool's threads named `prefix-N`.
    pub fn new(prefix: &'static str) -> Self {
        Hosted { solver: Arc::new(Mutex::new(None)), pool: Arc::new(solver_pool(prefix)) }
    }

    fn lock(&self) -> Result<MutexGuard<'_, Option<S>>, Status> {
        self.solver.lock().map_err(|_| Status::internal("the solver panicked in an earlier call"))
    }

    /// Configure: the new solver replaces any earlier one.
    pub fn set(&self, s: S) -> Result<(), Status> {
        *self.lock()? = Some(s);
        Ok(())
    }

    /// Runs `f` on the configured solver inside its pool (an Advance);
    /// FailedPrecondition before Configure.
    pub fn step<R: Send>(&self, f: impl FnOnce(&mut S) -> Result<R, Status> + Send) -> Result<R, Status> {
        let mut guard = self.lock()?;
        let s = guard.as_mut().ok_or_else(not_configured)?;
        self.pool.install(|| f(s))
    }

    /// Reads the configured solver (a Snapshot); FailedPrecondition before Configure.
    pub fn read<R>(&self, f: impl FnOnce(&S) -> R) -> Result<R, Status> {
        let guard = self.lock()?;
        guard.as_ref().map(f).ok_or_else(not_configured)
    }
}

fn not_configured() -> Status {
    Status::failed_precondition("Configure must be called first")
}

/// The answers of a lockstep stream (`AdvanceStream`).
pub type LockstepStream<Resp> = std::pin::Pin<Box<dyn futures_util::Stream<Item = Result<Resp, tonic::Status>> + Send>>;

/// A step's answer to come.
pub type Answer<Resp> = std::pin::Pin<Box<dyn std::future::Future<Output = Result<Resp, Status>> + Send>>;

/// Serves a lockstep stream: each request in turn through `step`, its answer
/// sent before the next request is read; the first error (a malformed
/// message, a rejected step) is sent as the stream's status and ends it. A
/// stream dropped (cancelled by its client) drops the step in progress,
/// which stops it ([`Hosted::advance`]).
pub fn lockstep<Req, Resp, F>(inbound: tonic::Streaming<Req>, step: F) -> LockstepStream<Resp>
where
    Req: Send + 'static,
    Resp: Send + 'static,
    F: FnMut(Req) -> Answer<Resp> + Send + 'static,
{
    let answers = futures_util::stream::unfold(Some((inbound, step)), |state| async move {
        let (mut inbound, mut step) = state?;
        match inbound.message().await {
            Ok(Some(req)) => match step(req).await {
                Ok(resp) => Some((Ok(resp), Some((inbound, step)))),
                Err(e) => Some((Err(e), None)),
            },
            Ok(None) => None,
            Err(e) => Some((Err(e), None)),
        }
    });
    Box::pin(answers)
}

/// What a solver service keeps besides its solver: the Shutdown signal for
/// the binary, and the optional parts of the contract it serves.
pub struct Host {
    pub shutdown: Arc<Notify>,
    /// Serve AdvanceStream (the optional lockstep stream).
    pub advance_stream: bool,
    /// Answer the probes an Advance asks for (`probes`).
    pub advance_probes: bool,
    /// Send AdvanceStream's response headers only with its first answer.
    pub late_stream_headers: bool,
}

impl Host {
    /// AdvanceStream: each request through `advance(solver, request,
    /// answer_probes)`, or UNIMPLEMENTED with `--no-advance-stream`.
    /// With `--late-stream-headers` the first answer is computed before the
    /// response (and its headers) is returned, as Python's grpc does.
    pub async fn lockstep<S, Req, Resp>(
        &self,
        solver: &Hosted<S>,
        mut inbound: tonic::Streaming<Req>,
        advance: fn(&Hosted<S>, Req, bool) -> Answer<Resp>,
    ) -> Result<LockstepStream<Resp>, Status>
    where
        S: Send + 'static,
        Req: Send + 'static,
        Resp: Send + 'static,
    {
        if !self.advance_stream {
            return Err(Status::unimplemented("AdvanceStream is off (--no-advance-stream)"));
        }
        let (solver, answer_probes) = (solver.clone(), self.advance_probes);
        let step = move |r| advance(&solver, r, answer_probes);
        if self.late_stream_headers {
            use futures_util::StreamExt;
            let Some(first) = inbound.message().await? else { return Ok(Box::pin(futures_util::stream::empty())) };
            let first = step(first).await?;
            return Ok(Box::pin(futures_util::stream::once(async move { Ok(first) }).chain(lockstep(inbound, step))));
        }
        Ok(lockstep(inbound, step))
    }

    /// Shutdown: the binary stops serving.
    pub fn shutdown(&self) -> cosim_proto::ShutdownResponse {
        self.shutdown.notify_one();
        cosim_proto::ShutdownResponse {}
    }
}

/// The `main` of a solver binary: parses its command line (`ServeArgs`,
/// with `about` as its help), builds its service from the [`Host`], and
/// serves it with [`serve`]; one thread serves the RPCs, the solver pool's
/// threads ([`solver_pool`]) compute the steps. A failure to serve is
/// printed under `program` and exits 1.
pub async fn main<Svc>(program: &'static str, about: &'static str, service: impl FnOnce(Host) -> Svc)
where
    Svc: tonic::codegen::Service<tonic::codegen::http::Request<tonic::body::Body>, Response = tonic::codegen::http::Response<tonic::body::Body>, Error = std::convert::Infallible>
        + tonic::server::NamedService
        + Clone
        + Send
        + Sync
        + 'static,
    Svc::Future: Send + 'static,
{
    use clap::{CommandFactory, FromArgMatches};
    let args = ServeArgs::from_arg_matches(&ServeArgs::command().name(program).about(about).get_matches()).unwrap_or_else(|e| e.exit());
    let shutdown = Arc::new(Notify::new());
    let host = Host { shutdown: shutdown.clone(), advance_stream: !args.no_advance_stream, advance_probes: !args.no_advance_probes, late_stream_headers: args.late_stream_headers };
    if let Err(e) = serve(args, Routes::new(service(host)), Svc::NAME, shutdown).await {
        eprintln!("{program}: {e}");
        std::process::exit(1);
    }
}

/// The environment variable that carries a run's secret to a server (never
/// its command line, which other users can read). Every RPC must then carry
/// it as `authorization: Bearer <token>`, or is refused UNAUTHENTICATED.
/// Unset (a server started by hand), calls are not checked.
pub const TOKEN_ENV: &str = "COSIM_TOKEN";

/// The check of every incoming call against the run's secret.
#[derive(Clone)]
struct RequireToken(Option<Arc<Vec<u8>>>);

impl tonic::service::Interceptor for RequireToken {
    fn call(&mut self, req: tonic::Request<()>) -> Result<tonic::Request<()>, Status> {
        let Some(token) = &self.0 else { return Ok(req) };
        let given = req.metadata().get("authorization").and_then(|v| v.as_bytes().strip_prefix(b"Bearer "));
        // Compared in time independent of where they differ.
        let ok = given.is_some_and(|g| g.len() == token.len() && g.iter().zip(token.iter()).fold(0u8, |acc, (a, b)| acc | (a ^ b)) == 0);
        if ok {
            Ok(req)
        } else {
            Err(Status::unauthenticated(format!("this server takes calls carrying its run's token only ({TOKEN_ENV}; metadata authorization: Bearer <token>)")))
        }
    }
}

/// The run's secret from the environment, removed from it so that no child
/// of the server inherits it.
fn take_token() -> Option<Arc<Vec<u8>>> {
    let t = std::env::var(TOKEN_ENV).ok().filter(|t| !t.is_empty())?;
    std::env::remove_var(TOKEN_ENV);
    Some(Arc::new(t.into_bytes()))
}

/// The largest HTTP/2 frame the protocol allows, bytes.
pub const MAX_FRAME: u32 = (1 << 24) - 1;

/// Command line every solver server takes.
#[derive(clap::Parser, Debug, Clone)]
pub struct ServeArgs {
    /// TCP port; 0 takes a free one and prints it.
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Address to bind (another than loopback for a coordinator on another
    /// host: then serve TLS, --tls-cert and --tls-key, and set COSIM_TOKEN).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: std::net::IpAddr,
    /// Serve TLS with this certificate chain (PEM), with --tls-key; the
    /// coordinator names the CA that signed it (`[external] ... ca`).
    #[arg(long, value_name = "PEM", requires = "tls_key")]
    pub tls_cert: Option<std::path::PathBuf>,
    /// The private key (PEM) of --tls-cert.
    #[arg(long, value_name = "PEM", requires = "tls_cert")]
    pub tls_key: Option<std::path::PathBuf>,
    /// Exit when standard input closes: a launching parent keeps a pipe open,
    /// so the server cannot outlive it even if the parent is killed.
    #[arg(long)]
    pub watch_stdin: bool,
    /// Answer AdvanceStream with UNIMPLEMENTED, as a solver without that
    /// optional RPC does (to exercise a coordinator's unary fallback).
    #[arg(long)]
    pub no_advance_stream: bool,
    /// Ignore the Advance request's `probes` and answer none, as a solver
    /// written before that field does (to exercise the coordinator's Snapshot
    /// fallback).
    #[arg(long)]
    pub no_advance_probes: bool,
    /// Send AdvanceStream's response headers with its first answer, not when
    /// the stream opens, as Python's grpc does (to exercise a coordinator
    /// that must send the first request before it sees any headers).
    #[arg(long)]
    pub late_stream_headers: bool,
}

/// `--watch-stdin`: a thread of its own blocks on standard input and ends
/// the process when it closes (the parent died), at once, even in the middle
/// of a step that holds the serving thread.
fn watch_parent() {
    std::thread::Builder::new()
        .name("watch-stdin".into())
        .spawn(|| {
            use std::io::Read;
            let mut buf = [0u8; 64];
            let mut stdin = std::io::stdin();
            while let Ok(n) = stdin.read(&mut buf) {
                if n == 0 {
                    break;
                }
            }
            // (Also the end of every run: waiting on a child closes its stdin.)
            std::process::exit(0);
        })
        .expect("the stdin watch thread");
}

/// Serves `svc` until `shutdown` is notified or a termination signal arrives.
/// `routes` holds the solver service (`Routes::new(SolverServer::new(..))`),
/// `service_name` its full gRPC name, reported SERVING by the health service.
pub async fn serve(args: ServeArgs, routes: Routes, service_name: &str, shutdown: Arc<Notify>) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let addr = SocketAddr::new(args.host, args.port);
    let token = RequireToken(take_token());
    if args.watch_stdin {
        watch_parent();
    }
    // nodelay on each accepted stream: without it small unary calls wait ~40 ms
    // for Nagle's algorithm.
    let incoming = TcpIncoming::bind(addr)?.with_nodelay(Some(true));
    let local = incoming.local_addr()?;
    println!("LISTENING {local}");
    use std::io::Write;
    std::io::stdout().flush()?;

    let (reporter, health) = tonic_health::server::health_reporter();
    reporter.set_service_status(service_name, tonic_health::ServingStatus::Serving).await;
    let reflection = tonic_reflection::server::Builder::configure()
        .register_encoded_file_descriptor_set(cosim_proto::FILE_DESCRIPTOR_SET)
        .register_encoded_file_descriptor_set(tonic_health::pb::FILE_DESCRIPTOR_SET)
        .build_v1()?;
    // Stop signal, then at most 2 s of graceful shutdown: a client that keeps
    // its connection open must not keep the server alive.
    let (stopped_tx, stopped_rx) = tokio::sync::oneshot::channel::<()>();
    let stop = async move {
        let term = async {
            #[cfg(unix)]
            {
                let mut s = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
                s.recv().await;
            }
        };
        tokio::select! {
            _ = shutdown.notified() => {},
            _ = tokio::signal::ctrl_c() => {},
            _ = term => {},
        }
        let _ = stopped_tx.send(());
    };
    let routes = routes.add_service(health).add_service(reflection);
    let mut builder = tonic::transport::Server::builder();
    if let (Some(cert), Some(key)) = (&args.tls_cert, &args.tls_key) {
        let read = |p: &std::path::Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
        let identity = tonic::transport::Identity::from_pem(read(cert)?, read(key)?);
        builder = builder.tls_config(tonic::transport::ServerTlsConfig::new().identity(identity)).map_err(|e| format!("--tls-cert {} / --tls-key {}: {e}", cert.display(), key.display()))?;
    }
    let server = builder
        .layer(tonic::service::InterceptorLayer::new(token))
        .initial_stream_window_size(Some(32 << 20))
        .initial_connection_window_size(Some(64 << 20))
        // HTTP/2's largest frame (2^24 - 1 bytes) instead of its 16 kB default:
        // an exchange of tens of kB is then one DATA frame and one socket
        // write, not one per 16 kB.
        .max_frame_size(Some(MAX_FRAME))
        .add_routes(routes)
        .serve_with_incoming_shutdown(incoming, stop);
    tokio::pin!(server);
    tokio::select! {
        r = &mut server => r?,
        _ = async {
            let _ = stopped_rx.await;
            tokio::time::sleep(std::time::Duration::from_secs(2)).await;
        } => {}
    }
    Ok(())
}

/// A contract shape as the lattice code's (a polygon's vertices paired up to
/// the shorter of its two coordinate lists).
pub fn shape(k: &cosim_proto::shape::Kind) -> sph::Shape {
    use cosim_proto::shape::Kind;
    match k {
        Kind::Rect(r) => sph::Shape::Rect(sph::Rect::new(r.x0, r.y0, r.x1, r.y1)),
        Kind::Circle(c) => sph::Shape::Circle { cx: c.cx, cy: c.cy, r: c.r },
        Kind::Polygon(p) => sph::Shape::Polygon(p.x.iter().zip(&p.y).map(|(&x, &y)| [x, y]).collect()),
    }
}
