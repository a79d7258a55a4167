//! `cosim conformance solid|fluid`: a battery of checks that any
//! implementation of a side of the contract must pass, each told pass or
//! fail with its reason: health and reflection, Describe, Advance before
//! Configure, Configure and Advance refusals (INVALID_ARGUMENT naming the
//! field), lengths and finiteness of every answer, the coupling set
//! constant over a run, a body at rest under no load, a known static answer
//! (a cantilever under a tip load against Timoshenko's beam; for a fluid,
//! the hydrostatic pressure), determinism (two runs, the same bits), the
//! stream and unary Advance alike, Snapshot and Shutdown.

mod fluid;
mod solid;

pub use fluid::fluid;
pub use solid::solid;

use crate::launch::{attach, builtin_command, command_name, launch, SolverChannel, SolverProcess};
use crate::participant::Role;
use cosim_proto as pb;
use prost::Message;
use std::time::Duration;
use tonic::{Code, Status};

/// Which process to check.
pub enum Target {
    /// Launch this command (it prints `LISTENING host:port`).
    Command(Vec<String>),
    /// Attach to a running solver.
    Address(String),
}

/// One check's outcome: Ok(detail) or Err(reason).
pub struct Check {
    pub name: String,
    pub outcome: Result<String, String>,
}

pub struct Report {
    pub solver: String,
    pub checks: Vec<Check>,
}

impl Report {
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.outcome.is_ok())
    }

    /// The pass/fail table.
    pub fn table(&self) -> String {
        let w = self.checks.iter().map(|c| c.name.len()).max().unwrap_or(5).max(5);
        let mut s = format!("conformance of {}\n{:<w$}  result  detail or reason\n", self.solver, "check");
        for c in &self.checks {
            let (r, d) = match &c.outcome {
                Ok(d) => ("pass", d),
                Err(d) => ("FAIL", d),
            };
            s += &format!("{:<w$}  {r:<6}  {d}\n", c.name);
        }
        let failed = self.checks.iter().filter(|c| c.outcome.is_err()).count();
        s += &format!("{} checks, {} passed, {failed} failed\n", self.checks.len(), self.checks.len() - failed);
        s
    }
}

/// Starts the target for `role`, or the built-in server when there is none.
async fn start(role: Role, target: Option<&Target>) -> Result<SolverProcess, String> {
    match target {
        Some(Target::Command(cmd)) => launch(&command_name(cmd), cmd, role.service(), None).await,
        Some(Target::Address(a)) => attach(&format!("{} solver at {a}", role.side()), a, role.service(), None).await,
        None => launch(role.builtin(), &builtin_command(role.builtin()), role.service(), None).await,
    }
    .map_err(|e| e.to_string())
}

/// A call's deadline in the battery.
const DEADLINE: Duration = Duration::from_secs(60);

/// A unary call of `method` on `service`: the answer or the status.
pub(super) async fn call<Req, Resp>(ch: &SolverChannel, service: &str, method: &str, req: Req) -> Result<Resp, Status>
where
    Req: Message + Send + Sync + 'static,
    Resp: Message + Default + Send + Sync + 'static,
{
    let mut g = tonic::client::Grpc::new(ch.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
    let path = http::uri::PathAndQuery::try_from(format!("/{service}/{method}")).expect("a valid path");
    let mut r = tonic::Request::new(req);
    r.set_timeout(DEADLINE);
    let fut = async move {
        g.ready().await.map_err(|e| Status::unavailable(e.to_string()))?;
        g.unary(r, path, tonic_prost::ProstCodec::default()).await
    };
    match tokio::time::timeout(DEADLINE, fut).await {
        Ok(r) => r.map(|r| r.into_inner()),
        Err(_) => Err(Status::deadline_exceeded(format!("{method}: no answer within {DEADLINE:?}"))),
    }
}

/// Advance over the stream: each request answered in order.
pub(super) async fn stream<Req, Resp>(ch: &SolverChannel, service: &str, reqs: Vec<Req>) -> Result<Vec<Resp>, Status>
where
    Req: Message + Send + Sync + 'static,
    Resp: Message + Default + Send + Sync + 'static,
{
    let mut g = tonic::client::Grpc::new(ch.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
    let path = http::uri::PathAndQuery::try_from(format!("/{service}/AdvanceStream")).expect("a valid path");
    let n = reqs.len();
    let fut = async move {
        g.ready().await.map_err(|e| Status::unavailable(e.to_string()))?;
        let r = g.streaming(tonic::Request::new(tokio_stream::iter(reqs)), path, tonic_prost::ProstCodec::default()).await?;
        let mut s: tonic::Streaming<Resp> = r.into_inner();
        let mut out = Vec::with_capacity(n);
        while let Some(m) = s.message().await? {
            out.push(m);
        }
        Ok(out)
    };
    tokio::time::timeout(DEADLINE, fut).await.unwrap_or_else(|_| Err(Status::deadline_exceeded("AdvanceStream: no end within the deadline")))
}

/// A refusal as the contract has it: an error status of one of `codes`
/// whose message names `field`.
pub(super) fn refused<T>(r: Result<T, Status>, codes: &[Code], field: &str) -> Result<String, String> {
    match r {
        Ok(_) => Err("accepted".into()),
        Err(s) if !codes.contains(&s.code()) => Err(format!("answered {:?} ({}), expected {codes:?}", s.code(), s.message())),
        Err(s) if !s.message().to_lowercase().contains(field) => Err(format!("{:?}, but the message does not name `{field}`: {}", s.code(), s.message())),
        Err(s) => Ok(format!("{:?}: {}", s.code(), s.message())),
    }
}

pub(super) fn ok_or<T>(r: Result<T, Status>) -> Result<T, String> {
    r.map_err(|s| format!("{:?}: {}", s.code(), s.message()))
}

async fn reflection(ch: &SolverChannel, service: &str) -> Result<String, String> {
    use tonic_reflection::pb::v1::{server_reflection_client::ServerReflectionClient, server_reflection_request::MessageRequest, server_reflection_response::MessageResponse, ServerReflectionRequest};
    let mut c = ServerReflectionClient::new(ch.clone());
    let req = ServerReflectionRequest { host: String::new(), message_request: Some(MessageRequest::ListServices(String::new())) };
    let listed = async {
        let mut s = c.server_reflection_info(tokio_stream::iter([req])).await?.into_inner();
        let mut names = Vec::new();
        while let Some(m) = s.message().await? {
            if let Some(MessageResponse::ListServicesResponse(l)) = m.message_response {
                names.extend(l.service.into_iter().map(|s| s.name));
            }
        }
        Ok::<_, Status>(names)
    };
    match tokio::time::timeout(Duration::from_secs(10), listed).await {
        Ok(Ok(names)) if names.iter().any(|n| n == service) => Ok(format!("lists {service}")),
        Ok(Ok(names)) => Err(format!("reflection lists {names:?}, not {service}")),
        Ok(Err(s)) if s.code() == Code::Unimplemented => Ok("not served (optional)".into()),
        Ok(Err(s)) => Err(format!("{:?}: {}", s.code(), s.message())),
        Err(_) => Err("no answer within 10 s".into()),
    }
}

/// Shutdown answered, and a launched process gone within 5 s.
async fn shutdown(p: &mut SolverProcess, service: &str) -> Result<String, String> {
    let r: Result<pb::ShutdownResponse, Status> = call(&p.channel, service, "Shutdown", pb::ShutdownRequest {}).await;
    ok_or(r)?;
    let Some(child) = p.child.as_mut() else { return Ok("answered (attached: left to its owner)".into()) };
    match tokio::time::timeout(Duration::from_secs(5), child.wait()).await {
        Ok(Ok(st)) => Ok(format!("answered; the process exited ({st})")),
        _ => Err("answered, but the process was still running 5 s later".into()),
    }
}

/// Start, health and reflection: the process (None: it did not start) and
/// the name the report gives it.
pub(super) async fn prologue(role: Role, target: Option<&Target>, checks: &mut Vec<Check>) -> (Option<SolverProcess>, String) {
    let service = role.service();
    match start(role, target).await {
        Ok(p) => {
            checks.push(Check { name: "health".into(), outcome: Ok(format!("SERVING {service} at {}", p.addr)) });
            checks.push(Check { name: "reflection".into(), outcome: reflection(&p.channel, service).await });
            let name = p.name.clone();
            (Some(p), name)
        }
        Err(e) => {
            checks.push(Check { name: "health".into(), outcome: Err(e) });
            (None, format!("the {} solver", role.side()))
        }
    }
}

/// Advance before any Configure must be refused (not checkable on an attached solver).
pub(super) async fn advance_first<Req: Message + Send + Sync + 'static, Resp: Message + Default + Send + Sync + 'static>(
    ch: &SolverChannel,
    service: &str,
    target: Option<&Target>,
    req: Req,
) -> Result<String, String> {
    if matches!(target, Some(Target::Address(_))) {
        return Ok("skipped: an attached solver may have been configured".into());
    }
    let r: Result<Resp, Status> = call(ch, service, "Advance", req).await;
    refused(r, &[Code::FailedPrecondition, Code::InvalidArgument], "")
}

/// Shutdown (an attached solver is left serving), then the process stopped.
pub(super) async fn epilogue(mut p: SolverProcess, service: &str, target: Option<&Target>) -> Check {
    let outcome = if matches!(target, Some(Target::Address(_))) { Ok("skipped: an attached solver is left serving".into()) } else { shutdown(&mut p, service).await };
    p.stop(false).await;
    Check { name: "Shutdown".into(), outcome }
}
