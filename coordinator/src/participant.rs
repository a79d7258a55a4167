//! A coupling participant, as the coupled step drives it ([`Party`]): a
//! connected solver, fluid or solid alike ([`Participant`]: its name, its
//! channel, its Advance over the lockstep stream or unary calls, the
//! deadline of every call, and gRPC errors told as messages that name the
//! server), or a solver library in this process ([`InProcess`]).

use crate::case::ExternalSolver;
use crate::launch::{attach, builtin_command, command_name, launch, SolverProcess, Tls};
use crate::lockstep::{Called, Lockstep};
use crate::wire::{AdvanceAnswer, AdvanceRequest};
use cosim_proto as pb;
use http::uri::PathAndQuery;
use std::time::Duration;
use tonic::client::Grpc;
use tonic::{Request, Response, Status, Streaming};
use tonic_prost::ProstCodec;

/// Which side of the coupling a participant is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Fluid,
    Solid,
}

impl Role {
    /// The gRPC service it serves.
    pub fn service(self) -> &'static str {
        match self {
            Role::Fluid => "cosim.v1.FluidSolver",
            Role::Solid => "cosim.v1.SolidSolver",
        }
    }
    /// The built-in server's binary, and the name a run gives it.
    pub fn builtin(self) -> &'static str {
        match self {
            Role::Fluid => "fluid-server",
            Role::Solid => "solid-server",
        }
    }
    /// "fluid" or "solid", as file names and messages say it.
    pub fn side(self) -> &'static str {
        match self {
            Role::Fluid => "fluid",
            Role::Solid => "solid",
        }
    }
    /// The case section its configuration comes from.
    pub fn section(self) -> &'static str {
        match self {
            Role::Fluid => "[fluid]",
            Role::Solid => "[solid]",
        }
    }
}

/// What the coupled step asks of a participant: who it is, and one Advance
/// with the partner's data as encoded bytes (forwarded as they came), whose
/// answer carries its own data for the partner, encoded.
pub trait Party {
    fn role(&self) -> Role;
    fn name(&self) -> &str;
    fn advance(&mut self, req: AdvanceRequest) -> impl std::future::Future<Output = Result<AdvanceAnswer, String>> + Send;
}

impl Party for Participant {
    fn role(&self) -> Role {
        self.role
    }
    fn name(&self) -> &str {
        Participant::name(self)
    }
    fn advance(&mut self, req: AdvanceRequest) -> impl std::future::Future<Output = Result<AdvanceAnswer, String>> + Send {
        Participant::advance(self, req)
    }
}

/// A solver library driven in this process through the same coupled step
/// as a served one: each Advance decodes the partner's data, takes the
/// request's take, advances and encodes what it sends, as its server would
/// (without the server's probe switch: probes are answered when asked).
pub struct InProcess<S> {
    pub solver: S,
    role: Role,
    name: String,
}

impl<S: pb::Solver> InProcess<S> {
    pub fn new(role: Role, name: &str, solver: S) -> Self {
        InProcess { solver, role, name: name.to_string() }
    }

    fn answer(&mut self, req: AdvanceRequest) -> Result<AdvanceAnswer, String>
    where
        S::Partner: prost::Message + Default,
        S::Sent: prost::Message,
    {
        use prost::Message;
        let who = &self.name;
        let partner = req.partner.map(|b| S::Partner::decode(b)).transpose().map_err(|e| format!("{who}: the partner's data do not decode: {e}"))?;
        pb::Retake::take(&mut self.solver, req.take).map_err(|e| format!("{who}: Advance: {e}"))?;
        let (sent, stable_dt, stats) = self.solver.advance(req.t, req.dt, partner.as_ref()).map_err(|e| format!("{who}: Advance: {e}"))?;
        let probes = req.probes.then(|| pb::ProbeValues { values: self.solver.probe_values() });
        Ok(AdvanceAnswer { partner: Some(sent.encode_to_vec().into()), stable_dt, stats: Some(stats), probes })
    }
}

impl<S: pb::Solver> Party for InProcess<S>
where
    S::Partner: prost::Message + Default,
    S::Sent: prost::Message,
{
    fn role(&self) -> Role {
        self.role
    }
    fn name(&self) -> &str {
        &self.name
    }
    fn advance(&mut self, req: AdvanceRequest) -> impl std::future::Future<Output = Result<AdvanceAnswer, String>> + Send {
        std::future::ready(self.answer(req))
    }
}

pub struct Participant {
    pub role: Role,
    process: SolverProcess,
    grpc: Grpc<crate::launch::SolverChannel>,
    stream: Option<Lockstep<AdvanceRequest, AdvanceAnswer>>,
    deadline: Duration,
    /// What the run log records of it.
    pub identity: pb::SolverIdentity,
    /// Shutdown is sent at the end (not to an attached solver, unless its case asks).
    send_shutdown: bool,
    /// The case gave its name (`external.*.name`), which the solver's own does not replace.
    named_by_case: bool,
}

impl Participant {
    /// Starts the built-in server, launches the case's external command, or
    /// attaches to the external address; waits until it is healthy.
    /// `case_dir`: where an external solver's `ca` file is read from.
    /// `builtin`: the binary run when there is no external solver.
    pub async fn start(role: Role, external: Option<&ExternalSolver>, builtin: &'static str, deadline: Duration, case_dir: &std::path::Path) -> Result<Participant, String> {
        let name = builtin;
        let side = role.side();
        // The name every message gives it: the case's, else the program's
        // (or, attached, its address).
        let given = external.and_then(|e| e.name.clone());
        let shown = match external {
            Some(ExternalSolver { address: Some(a), .. }) => given.clone().unwrap_or_else(|| format!("{side} solver at {a}")),
            Some(ExternalSolver { command: Some(cmd), .. }) => given.clone().unwrap_or_else(|| command_name(cmd)),
            _ => name.to_string(),
        };
        let mut identity = pb::SolverIdentity::default();
        let mut send_shutdown = true;
        let process = match external {
            Some(ExternalSolver { address: Some(a), ca, domain, shutdown, .. }) => {
                send_shutdown = *shutdown;
                identity.address = a.clone();
                let tls = match ca {
                    Some(ca) => {
                        let path = case_dir.join(ca);
                        let ca_pem = std::fs::read(&path).map_err(|e| format!("external {name}: ca {}: {e}", path.display()))?;
                        Some(Tls { ca_pem, domain: domain.clone() })
                    }
                    None => None,
                };
                attach(&shown, a, role.service(), tls.as_ref()).await
            }
            Some(ExternalSolver { command: Some(cmd), .. }) => {
                if cmd.is_empty() {
                    return Err(format!("external {name}: empty command"));
                }
                identity.command = cmd.clone();
                launch(&shown, cmd, role.service(), Some(case_dir)).await
            }
            _ => {
                identity.command = builtin_command(name);
                launch(name, &identity.command, role.service(), None).await
            }
        }
        .map_err(|e| e.to_string())?;
        let mut p = Self::over(role, process, deadline);
        p.send_shutdown = send_shutdown;
        p.named_by_case = given.is_some();
        identity.name = p.name().to_string();
        p.identity = identity;
        Ok(p)
    }

    /// The participant over a started process.
    pub fn over(role: Role, process: SolverProcess, deadline: Duration) -> Participant {
        let grpc = Grpc::new(process.channel.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
        let identity = pb::SolverIdentity { name: process.name.clone(), address: process.addr.clone(), command: Vec::new(), version: String::new() };
        Participant { role, process, grpc, stream: None, deadline, identity, send_shutdown: true, named_by_case: false }
    }

    pub fn name(&self) -> &str {
        &self.process.name
    }

    /// The name the solver gives itself (its Describe), unless the case named it.
    pub fn adopt_name(&mut self, name: &str) {
        if !self.named_by_case && !name.trim().is_empty() {
            self.process.name = name.trim().to_string();
            self.identity.name = self.process.name.clone();
        }
    }

    /// Advance goes over the lockstep stream (not unary calls).
    pub fn streamed(&self) -> bool {
        self.stream.is_some()
    }

    /// `what` failed with `status`: a message naming the server (and saying
    /// so if its process has died).
    fn explain(&mut self, what: &str, status: &Status) -> String {
        self.process.explain(what, status)
    }

    fn path(&self, method: &str) -> PathAndQuery {
        PathAndQuery::try_from(format!("/{}/{method}", self.role.service())).expect("a valid gRPC path")
    }

    /// One unary call of `method` with the call's deadline (`grpc-timeout`:
    /// a solver stops a long Advance between substeps once it has passed);
    /// None if no answer came within it.
    async fn unary<Req, Resp>(&mut self, method: &str, req: Req) -> Option<Result<Resp, Status>>
    where
        Req: prost::Message + Send + Sync + 'static,
        Resp: prost::Message + Default + Send + Sync + 'static,
    {
        let path = self.path(method);
        let mut grpc = self.grpc.clone();
        let mut req = Request::new(req);
        req.set_timeout(self.deadline);
        let call = async move {
            grpc.ready().await.map_err(|e| Status::unavailable(format!("connection not ready: {e}")))?;
            grpc.unary(req, path, ProstCodec::default()).await
        };
        tokio::time::timeout(self.deadline, call).await.ok().map(|r| r.map(Response::into_inner))
    }

    fn late(&self, method: &str) -> String {
        format!("{}: {method} exceeded its deadline of {:?}", self.name(), self.deadline)
    }

    /// One unary call of `method`; its error names the server.
    /// Configure: as [`Self::call`], and whether the solver refused the
    /// configuration itself (INVALID_ARGUMENT: a bad case, not a failure).
    pub async fn configure<Req, Resp>(&mut self, req: Req) -> Result<Resp, (bool, String)>
    where
        Req: prost::Message + Send + Sync + 'static,
        Resp: prost::Message + Default + Send + Sync + 'static,
    {
        match self.unary("Configure", req).await {
            Some(Ok(r)) => Ok(r),
            Some(Err(status)) => Err((status.code() == tonic::Code::InvalidArgument, self.explain("Configure", &status))),
            None => Err((false, self.late("Configure"))),
        }
    }

    pub async fn call<Req, Resp>(&mut self, method: &str, req: Req) -> Result<Resp, String>
    where
        Req: prost::Message + Send + Sync + 'static,
        Resp: prost::Message + Default + Send + Sync + 'static,
    {
        match self.unary(method, req).await {
            Some(Ok(r)) => Ok(r),
            Some(Err(status)) => Err(self.explain(method, &status)),
            None => Err(self.late(method)),
        }
    }

    /// One unary call of an optional method: None if the solver answers UNIMPLEMENTED.
    pub async fn call_if_served<Req, Resp>(&mut self, method: &str, req: Req) -> Result<Option<Resp>, String>
    where
        Req: prost::Message + Send + Sync + 'static,
        Resp: prost::Message + Default + Send + Sync + 'static,
    {
        match self.unary(method, req).await {
            Some(Ok(r)) => Ok(Some(r)),
            Some(Err(status)) if status.code() == tonic::Code::Unimplemented => Ok(None),
            Some(Err(status)) => Err(self.explain(method, &status)),
            None => Err(self.late(method)),
        }
    }

    /// Starts the lockstep Advance stream; it opens with the first Advance,
    /// and a solver that does not serve it (UNIMPLEMENTED) is then driven
    /// with unary calls.
    pub fn open_stream(&mut self) {
        let path = self.path("AdvanceStream");
        let mut grpc = self.grpc.clone();
        self.stream = Some(Lockstep::open(|rx| async move {
            grpc.ready().await.map_err(|e| Status::unavailable(format!("connection not ready: {e}")))?;
            let r: Result<Response<Streaming<AdvanceAnswer>>, Status> = grpc.streaming(Request::new(rx), path, ProstCodec::default()).await;
            r
        }));
    }

    /// One Advance, over the stream if open.
    pub async fn advance(&mut self, req: AdvanceRequest) -> Result<AdvanceAnswer, String> {
        match self.stream.take() {
            Some(mut l) => {
                let called = self.within_stream(l.call(req.clone())).await?;
                match called {
                    Called::Answer(a) => {
                        self.stream = Some(l);
                        Ok(a.into_inner())
                    }
                    Called::Unimplemented => self.call("Advance", req).await,
                }
            }
            None => self.call("Advance", req).await,
        }
    }

    /// Awaits a stream call within the deadline; its error names the server.
    async fn within_stream<T>(&mut self, call: impl std::future::Future<Output = Result<T, Status>>) -> Result<T, String> {
        match tokio::time::timeout(self.deadline, call).await {
            Ok(Ok(r)) => Ok(r),
            Ok(Err(status)) => Err(self.explain("Advance", &status)),
            Err(_) => Err(format!("{}: Advance exceeded its deadline of {:?}", self.name(), self.deadline)),
        }
    }

    /// Asks the server to stop (briefly), then ends its process.
    /// Asks the server to shut down and stops its process; `at_once` (after a
    /// signal) gives it 0.2 s instead of 2 s to answer and kills it without
    /// waiting for it to exit.
    pub async fn shutdown(&mut self, at_once: bool) {
        self.stream = None;
        if !self.send_shutdown {
            return;
        }
        let path = self.path("Shutdown");
        let mut grpc = self.grpc.clone();
        let wait = Duration::from_millis(if at_once { 200 } else { 2000 });
        let _ = tokio::time::timeout(wait, async move {
            grpc.ready().await.map_err(|e| Status::unavailable(e.to_string()))?;
            grpc.unary::<_, pb::ShutdownResponse, _>(Request::new(pb::ShutdownRequest {}), path, ProstCodec::default()).await
        })
        .await;
        self.process.stop(at_once).await;
    }
}
