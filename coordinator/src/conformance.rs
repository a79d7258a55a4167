//! `cosim conformance solid|fluid`: a battery of checks that any
//! implementation of a side of the contract must pass, each told pass or
//! fail with its reason: health and reflection, Describe, Advance before
//! Configure, Configure and Advance refusals (INVALID_ARGUMENT naming the
//! field), lengths and finiteness of every answer, the coupling set
//! constant over a run, a body at rest under no load, a known static answer
//! (a cantilever under a tip load against Timoshenko's beam; for a fluid,
//! the hydrostatic pressure), determinism (two runs, the same bits), the
//! stream and unary Advance alike, Snapshot and Shutdown.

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
async fn call<Req, Resp>(ch: &SolverChannel, service: &str, method: &str, req: Req) -> Result<Resp, Status>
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
async fn stream<Req, Resp>(ch: &SolverChannel, service: &str, reqs: Vec<Req>) -> Result<Vec<Resp>, Status>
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
fn refused<T>(r: Result<T, Status>, codes: &[Code], field: &str) -> Result<String, String> {
    match r {
        Ok(_) => Err("accepted".into()),
        Err(s) if !codes.contains(&s.code()) => Err(format!("answered {:?} ({}), expected {codes:?}", s.code(), s.message())),
        Err(s) if !s.message().to_lowercase().contains(field) => Err(format!("{:?}, but the message does not name `{field}`: {}", s.code(), s.message())),
        Err(s) => Ok(format!("{:?}: {}", s.code(), s.message())),
    }
}

fn ok_or<T>(r: Result<T, Status>) -> Result<T, String> {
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
async fn prologue(role: Role, target: Option<&Target>, checks: &mut Vec<Check>) -> (Option<SolverProcess>, String) {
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
async fn advance_first<Req: Message + Send + Sync + 'static, Resp: Message + Default + Send + Sync + 'static>(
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
async fn epilogue(mut p: SolverProcess, service: &str, target: Option<&Target>) -> Check {
    let outcome = if matches!(target, Some(Target::Address(_))) { Ok("skipped: an attached solver is left serving".into()) } else { shutdown(&mut p, service).await };
    p.stop(false).await;
    Check { name: "Shutdown".into(), outcome }
}

// ------------------------------------------------------------ the solid --

/// The battery's cantilever: L = 0.1 m free, 7 particles deep, clamped at
/// x < 0, E = 10 MPa, plane stress, every particle coupling.
const DP: f64 = 0.002;
const L: f64 = 0.1;
const ROWS: f64 = 7.0;
const E: f64 = 1e7;
const NU: f64 = 0.3;
const RHO: f64 = 1000.0;
/// Total tip load, N/m (a deflection of about L / 1000: linear).
const TIP_LOAD: f64 = -5.0;
/// Tolerance of the static answer against beam theory.
const STATIC_TOLERANCE: f64 = 0.05;

fn cantilever(takes_tlsph: bool) -> pb::SolidConfig {
    let hh = ROWS * DP;
    let rect = |x0, y0, x1, y1| Some(pb::Rect { x0, y0, x1, y1 });
    let body = pb::SolidBody {
        rect: rect(-4.0 * DP, -hh / 2.0, L, hh / 2.0),
        material: Some(pb::SolidMaterial { rho0: RHO, youngs_modulus: E, poisson_ratio: NU }),
        plane_strain: false,
        thickness: 1.0,
        shape: None,
    };
    pb::SolidConfig {
        contract_version: pb::CONTRACT_VERSION,
        dp: DP,
        cfl: pb::paper::CFL_SOLID,
        // The TLSPH options the shipped cantilevers run with.
        tlsph: takes_tlsph.then_some(pb::TlsphOptions { h_factor: pb::paper::H_FACTOR, alpha: pb::paper::ALPHA, second_order_gradient: true, mirror_clamp: true, ..Default::default() }),
        bodies: vec![body],
        clamps: vec![pb::Clamp { region: rect(-1.0, -1.0, 0.0, 1.0), shape: None }],
        coupling_reach: 4.0 * DP,
        probes: vec![pb::Probe { name: "tip".into(), kind: pb::ProbeKind::ProbeDisplacementY as i32, x: L - DP / 2.0, y: 0.0, interpolate: false }],
        domain: rect(-1.0, -1.0, 1.0, 1.0),
        ..Default::default()
    }
}

/// Timoshenko's cantilever: deflection at the load's station a, and the first bending period.
fn beam_theory() -> (f64, f64) {
    let hh = ROWS * DP;
    let (i, a) = (hh.powi(3) / 12.0, L - DP / 2.0);
    let g = E / (2.0 * (1.0 + NU));
    let w = TIP_LOAD * a.powi(3) / (3.0 * E * i) + TIP_LOAD * a / (5.0 / 6.0 * g * hh);
    let omega = 1.875f64.powi(2) * (E * i / (RHO * hh * L.powi(4))).sqrt();
    (w, std::f64::consts::TAU / omega)
}

/// The tip load on the last column's coupling particles.
fn tip_loads(k: &pb::SolidKinematics, scale: f64) -> pb::FluidLoads {
    let n = k.len();
    let tip: Vec<bool> = (0..n).map(|i| k.x[i] > L - DP).collect();
    let count = tip.iter().filter(|&&t| t).count().max(1) as f64;
    pb::FluidLoads { pressure: vec![0.0; n], force_x: vec![0.0; n], force_y: (0..n).map(|i| if tip[i] { scale * TIP_LOAD / count } else { 0.0 }).collect() }
}

fn advance_req(t: f64, dt: f64, loads: pb::FluidLoads) -> pb::SolidAdvanceRequest {
    pb::SolidAdvanceRequest { t, dt, loads: Some(loads), probes: true }
}

/// Every answer of an Advance: kinematics of the configured coupling set,
/// finite, with statistics and a positive stable step.
fn well_formed(r: &pb::SolidAdvanceResponse, configured: &pb::SolidKinematics) -> Result<(), String> {
    let k = r.kinematics.as_ref().ok_or("no kinematics")?;
    k.validate()?;
    if k.len() != configured.len() || k.interface_index != configured.interface_index {
        return Err(format!("the coupling set changed: {} particles, interface {:?}..., where Configure gave {}", k.len(), &k.interface_index[..k.interface_index.len().min(4)], configured.len()));
    }
    if r.stats.is_none() {
        return Err("no StepStats".into());
    }
    if !(r.stable_dt > 0.0) {
        return Err(format!("stable_dt = {}", r.stable_dt));
    }
    if r.probes.as_ref().is_none_or(|p| p.values.len() != 1 || !p.values[0].is_finite()) {
        return Err(format!("probe values {:?} for the one probe asked", r.probes.as_ref().map(|p| &p.values)));
    }
    Ok(())
}

pub async fn solid(target: Option<&Target>) -> Report {
    let service = Role::Solid.service();
    let mut checks = Vec::new();
    let (p, solver) = prologue(Role::Solid, target, &mut checks).await;
    let Some(p) = p else { return Report { solver, checks } };
    let mut check = |name: &str, outcome: Result<String, String>| checks.push(Check { name: name.into(), outcome });
    let ch = p.channel.clone();
    let described: Result<pb::SolidDescription, Status> = call(&ch, service, "Describe", pb::DescribeRequest { contract_version: pb::CONTRACT_VERSION }).await;
    let takes_tlsph = match &described {
        Ok(d) => {
            check("Describe", Ok(format!("{} {}: {}; options [{}]", d.name, d.version, d.method, d.options.join(", "))));
            d.options.iter().any(|o| o == "tlsph")
        }
        Err(s) if s.code() == Code::Unimplemented => {
            check("Describe", Ok("not served: the coordinator then sends every option, unchecked".into()));
            true
        }
        Err(s) => {
            check("Describe", Err(format!("{:?}: {}", s.code(), s.message())));
            true
        }
    };
    let good = cantilever(takes_tlsph);
    check("Advance before Configure", advance_first::<_, pb::SolidAdvanceResponse>(&ch, service, target, advance_req(0.0, 1e-6, pb::FluidLoads::default())).await);
    let bad_configs: [(&str, fn(&mut pb::SolidConfig), &[Code], &str); 8] = [
        ("Configure dp = 0", |c| c.dp = 0.0, &[Code::InvalidArgument], "dp"),
        ("Configure dp = NaN", |c| c.dp = f64::NAN, &[Code::InvalidArgument], "dp"),
        ("Configure no bodies", |c| c.bodies.clear(), &[Code::InvalidArgument], "bodies"),
        ("Configure E = -1", |c| c.bodies[0].material.as_mut().unwrap().youngs_modulus = -1.0, &[Code::InvalidArgument], "youngs_modulus"),
        ("Configure nu = 0.5", |c| c.bodies[0].material.as_mut().unwrap().poisson_ratio = 0.5, &[Code::InvalidArgument], "poisson_ratio"),
        ("Configure gravity NaN", |c| c.gravity_y = f64::NAN, &[Code::InvalidArgument], "gravity"),
        ("Configure no domain", |c| c.domain = None, &[Code::InvalidArgument], "domain"),
        ("Configure contract 99.0", |c| c.contract_version = 9900, &[Code::FailedPrecondition], "version"),
    ];
    for (name, spoil, codes, field) in bad_configs {
        let mut c = good.clone();
        spoil(&mut c);
        let r: Result<pb::SolidConfigureResponse, Status> = call(&ch, service, "Configure", c).await;
        check(name, refused(r, codes, field));
    }
    // Configure the cantilever: its answer well formed.
    let configured = match ok_or(call::<_, pb::SolidConfigureResponse>(&ch, service, "Configure", good.clone()).await) {
        Ok(c) => c,
        Err(e) => {
            check("Configure the cantilever", Err(e));
            return Report { solver, checks };
        }
    };
    let k0 = configured.coupling.clone().unwrap_or_default();
    let dt = configured.stable_dt;
    check(
        "Configure the cantilever",
        match k0.validate() {
            Err(e) => Err(e),
            Ok(()) if configured.coupling_particle_index.len() != k0.len() => Err(format!("{} coupling_particle_index for {} coupling particles", configured.coupling_particle_index.len(), k0.len())),
            Ok(()) if !(dt > 0.0 && dt.is_finite()) => Err(format!("stable_dt = {dt}")),
            Ok(()) if k0.is_empty() || k0.interface_index.is_empty() => Err("no coupling or no interface particles within coupling_reach".into()),
            Ok(()) => {
                Ok(format!("{} particles, {} clamped, {} coupling, {} interface; stable step {dt:.3e} s", configured.solid_particles, configured.clamped_particles, k0.len(), k0.interface_index.len()))
            }
        },
    );
    // Refusals of a configured solver, which leave it where it was.
    let n = k0.len();
    let wrong_t: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(1.0, dt, tip_loads(&k0, 0.0))).await;
    check("Advance at another t", refused(wrong_t, &[Code::InvalidArgument], ""));
    let zero_dt: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(0.0, 0.0, tip_loads(&k0, 0.0))).await;
    check("Advance dt = 0", refused(zero_dt, &[Code::InvalidArgument], "dt"));
    let mut short = tip_loads(&k0, 0.0);
    short.force_x.pop();
    let r: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(0.0, dt, short)).await;
    check("Advance loads of the wrong length", refused(r, &[Code::InvalidArgument], "force_x"));
    let mut nan = tip_loads(&k0, 0.0);
    if n > 0 {
        nan.force_y[n - 1] = f64::NAN;
    }
    let r: Result<pb::SolidAdvanceResponse, Status> = call(&ch, service, "Advance", advance_req(0.0, dt, nan)).await;
    check("Advance a NaN load", refused(r, &[Code::InvalidArgument], "force_y"));

    // At rest under no load: 20 steps.
    let mut t = 0.0;
    let mut rest = Ok(String::new());
    for _ in 0..20 {
        match ok_or(call::<_, pb::SolidAdvanceResponse>(&ch, service, "Advance", advance_req(t, dt, tip_loads(&k0, 0.0))).await).and_then(|r| well_formed(&r, &k0).map(|_| r)) {
            Ok(r) => {
                let k = r.kinematics.unwrap_or_default();
                let moved = (0..n).map(|i| (k.x[i] - k0.x[i]).hypot(k.y[i] - k0.y[i])).fold(0.0, f64::max);
                let speed = (0..n).map(|i| k.vx[i].hypot(k.vy[i])).fold(0.0, f64::max);
                if moved > 1e-12 || speed > 1e-12 {
                    rest = Err(format!("after {:.3e} s a particle moved {moved:.3e} m, speed {speed:.3e} m/s", t + dt));
                    break;
                }
                rest = Ok(format!("20 steps: no particle moved more than {moved:.1e} m"));
            }
            Err(e) => {
                rest = Err(e);
                break;
            }
        }
        t += dt;
    }
    check("no load: at rest", rest);

    // The static answer: a step tip load; the deflection's midpoint over
    // periods 1 to 4 of the first mode is the static deflection.
    let (w_beam, period) = beam_theory();
    let first = |c: &pb::SolidConfig| {
        let ch = ch.clone();
        let c = c.clone();
        async move {
            let conf: pb::SolidConfigureResponse = ok_or(call(&ch, service, "Configure", c).await)?;
            Ok::<_, String>((conf.coupling.unwrap_or_default(), conf.stable_dt))
        }
    };
    let steps = (4.0 * period / dt).ceil() as usize;
    let loaded = |k: &pb::SolidKinematics, t: f64| advance_req(t, dt, tip_loads(k, 1.0));
    let mut answers: Vec<pb::SolidAdvanceResponse> = Vec::new();
    let run = async {
        let (k, _) = first(&good).await?;
        for s in 0..steps {
            let r: pb::SolidAdvanceResponse = ok_or(call(&ch, service, "Advance", loaded(&k, s as f64 * dt)).await)?;
            well_formed(&r, &k).map_err(|e| format!("step {s}: {e}"))?;
            if let Some(b) = r.stats.as_ref().and_then(|s| s.blow_up.as_ref()) {
                return Err(format!("blow-up at step {s}: {}", b.reason));
            }
            answers.push(r);
        }
        Ok(k)
    }
    .await;
    check("every answer well formed", run.as_ref().map(|_| format!("{steps} loaded steps: lengths, finiteness, the coupling set, stats")).map_err(|e| e.clone()));
    if let Ok(k) = &run {
        let tip: Vec<f64> = answers.iter().enumerate().filter(|(s, _)| (*s as f64 + 1.0) * dt >= period).map(|(_, r)| r.probes.as_ref().map_or(f64::NAN, |p| p.values[0])).collect();
        let (lo, hi) = tip.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        let w = 0.5 * (lo + hi);
        let err = w / w_beam - 1.0;
        let detail = format!("tip {w:.4e} m, Timoshenko {w_beam:.4e} m: {:+.2} % (tolerance {:.0} %)", 100.0 * err, 100.0 * STATIC_TOLERANCE);
        check("cantilever under a tip load", if err.abs() <= STATIC_TOLERANCE { Ok(detail) } else { Err(detail) });
        // Determinism: the first 30 steps again, the same bits; then over the stream.
        let m = answers.len().min(30);
        let again = async {
            let (k2, _) = first(&good).await?;
            let mut out = Vec::new();
            for s in 0..m {
                let r: pb::SolidAdvanceResponse = ok_or(call(&ch, service, "Advance", loaded(&k2, s as f64 * dt)).await)?;
                out.push(r);
            }
            Ok::<_, String>(out)
        }
        .await;
        let same = |a: &[pb::SolidAdvanceResponse], b: &[pb::SolidAdvanceResponse]| a.iter().zip(b).position(|(x, y)| x.kinematics != y.kinematics || x.stable_dt.to_bits() != y.stable_dt.to_bits());
        check(
            "determinism",
            again.and_then(|b| match same(&answers[..m], &b) {
                None => Ok(format!("{m} steps run twice: the same kinematics, bit for bit")),
                Some(s) => Err(format!("step {s} differs between two runs of the same requests")),
            }),
        );
        let streamed = async {
            first(&good).await?;
            let reqs: Vec<pb::SolidAdvanceRequest> = (0..m).map(|s| loaded(k, s as f64 * dt)).collect();
            match stream::<_, pb::SolidAdvanceResponse>(&ch, service, reqs).await {
                Ok(b) if b.len() != m => Err(format!("{} answers to {m} requests", b.len())),
                Ok(b) => match same(&answers[..m], &b) {
                    None => Ok(format!("{m} steps over AdvanceStream: the unary answers, bit for bit")),
                    Some(s) => Err(format!("step {s} over the stream differs from the unary answer")),
                },
                Err(s) if s.code() == Code::Unimplemented => Ok("not served (optional): Advance is used".into()),
                Err(s) => Err(format!("{:?}: {}", s.code(), s.message())),
            }
        }
        .await;
        check("stream and unary alike", streamed);
    }
    let snap: Result<pb::SolidSnapshot, Status> = call(&ch, service, "Snapshot", pb::SnapshotRequest { particles: true }).await;
    check(
        "Snapshot",
        ok_or(snap).and_then(|s| {
            let np = configured.solid_particles as usize;
            let lens = [s.x.len(), s.y.len(), s.ux.len(), s.uy.len(), s.vx.len(), s.vy.len(), s.sigma_yy.len(), s.von_mises.len(), s.clamped.len()];
            if lens.iter().any(|&l| l != np) {
                Err(format!("per-particle arrays of lengths {lens:?} for {np} particles"))
            } else if s.probe_values.len() != 1 {
                Err(format!("{} probe values for one probe", s.probe_values.len()))
            } else if !s.x.iter().chain(&s.y).chain(&s.ux).chain(&s.uy).all(|v| v.is_finite()) {
                Err("a position or displacement is not finite".into())
            } else {
                Ok(format!("{np} particles at t = {:.4e} s", s.t))
            }
        }),
    );
    checks.push(epilogue(p, service, target).await);
    Report { solver, checks }
}

// ------------------------------------------------------------ the fluid --

/// The shipped hydrostatic column (1 m x 0.6 m of water at dp 0.02), its
/// walls laid from the fluid's Describe as `cosim run` lays them.
fn hydrostatic(described: Option<&pb::FluidDescription>) -> Result<(pb::FluidConfig, f64), String> {
    let dir = std::env::temp_dir().join(format!("cosim-conformance-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let path = dir.join("hydrostatic.toml");
    std::fs::write(&path, include_str!("../../cases/hydrostatic.toml")).map_err(|e| e.to_string())?;
    let lc = crate::case::load(&path, &[]).map_err(|e| e.to_string())?;
    let expect = lc.case.probes.first().and_then(|p| p.expect).ok_or("the hydrostatic case has no expected pressure")?;
    let _ = std::fs::remove_dir_all(&dir);
    crate::case::contract::fluid_config(&lc.case, described).map(|c| (c, expect)).ok_or_else(|| "no fluid".into())
}

pub async fn fluid(target: Option<&Target>) -> Report {
    let service = Role::Fluid.service();
    let mut checks = Vec::new();
    let (p, solver) = prologue(Role::Fluid, target, &mut checks).await;
    let Some(p) = p else { return Report { solver, checks } };
    let mut check = |name: &str, outcome: Result<String, String>| checks.push(Check { name: name.into(), outcome });
    let ch = p.channel.clone();
    let bare = match hydrostatic(None) {
        Ok((c, _)) => c,
        Err(e) => {
            check("the hydrostatic column", Err(e));
            return Report { solver, checks };
        }
    };
    let described = ok_or(call::<_, pb::FluidDescription>(&ch, service, "Describe", bare).await);
    check("Describe", described.as_ref().map(|d| format!("kernel support {} m, {} wall layers", d.kernel_support, d.wall_layers)).map_err(|e| e.clone()));
    let Ok((good, expect)) = hydrostatic(described.as_ref().ok()) else { return Report { solver, checks } };
    let req = |t: f64, dt: f64| pb::FluidAdvanceRequest { t, dt, solid: None, probes: true };
    check("Advance before Configure", advance_first::<_, pb::FluidAdvanceResponse>(&ch, service, target, req(0.0, 1e-6)).await);
    let bad_configs: [(&str, fn(&mut pb::FluidConfig), &[Code], &str); 5] = [
        ("Configure dp = 0", |c| c.dp = 0.0, &[Code::InvalidArgument], "dp"),
        ("Configure rho0 = NaN", |c| c.rho0 = f64::NAN, &[Code::InvalidArgument], "rho0"),
        ("Configure gravity NaN", |c| c.gravity_y = f64::NAN, &[Code::InvalidArgument], "gravity"),
        ("Configure no domain", |c| c.domain = None, &[Code::InvalidArgument], "domain"),
        ("Configure contract 99.0", |c| c.contract_version = 9900, &[Code::FailedPrecondition, Code::InvalidArgument], "version"),
    ];
    for (name, spoil, codes, field) in bad_configs {
        let mut c = good.clone();
        spoil(&mut c);
        let r: Result<pb::FluidConfigureResponse, Status> = call(&ch, service, "Configure", c).await;
        check(name, refused(r, codes, field));
    }
    // The column at rest for 0.5 s: the bed pressure (the mean of the last
    // 0.1 s) within 2 % of rho g (H - y).
    let steps = async {
        let c: pb::FluidConfigureResponse = ok_or(call(&ch, service, "Configure", good.clone()).await)?;
        let mut t = 0.0;
        let mut dt = c.stable_dt;
        let mut out = Vec::new();
        while t < 0.5 {
            let r: pb::FluidAdvanceResponse = ok_or(call(&ch, service, "Advance", req(t, dt)).await)?;
            let v = r.probes.as_ref().map(|p| p.values.clone()).unwrap_or_default();
            if v.len() != 1 || !v[0].is_finite() || !(r.stable_dt > 0.0) || r.loads.as_ref().is_some_and(|l| !l.pressure.is_empty()) {
                return Err(format!("t = {t}: probes {v:?}, stable_dt {}, loads without a solid", r.stable_dt));
            }
            if let Some(b) = r.stats.as_ref().and_then(|s| s.blow_up.as_ref()) {
                return Err(format!("blow-up at t = {t}: {}", b.reason));
            }
            out.push((t, dt, r));
            t += dt;
            dt = out.last().map_or(dt, |(_, _, r)| r.stable_dt);
        }
        Ok((c, out))
    }
    .await;
    check("every answer well formed", steps.as_ref().map(|(_, o)| format!("{} steps to 0.5 s", o.len())).map_err(|e| e.clone()));
    if let Ok((_, answers)) = &steps {
        let late: Vec<f64> = answers.iter().filter(|(t, ..)| *t >= 0.4).map(|(.., r)| r.probes.as_ref().map_or(f64::NAN, |p| p.values[0])).collect();
        let mean = late.iter().sum::<f64>() / late.len().max(1) as f64;
        let err = mean / expect - 1.0;
        let detail = format!("bed pressure {mean:.1} Pa over 0.4-0.5 s, rho g (H - y) = {expect} Pa: {:+.2} % (tolerance 2 %)", 100.0 * err);
        check("hydrostatic pressure", if err.abs() <= 0.02 { Ok(detail) } else { Err(detail) });
        let m = answers.len().min(30);
        let same = |b: &[pb::FluidAdvanceResponse]| answers[..m].iter().zip(b).position(|((.., a), b)| a.probes != b.probes || a.stable_dt.to_bits() != b.stable_dt.to_bits());
        let again = async {
            ok_or(call::<_, pb::FluidConfigureResponse>(&ch, service, "Configure", good.clone()).await)?;
            let mut out = Vec::new();
            for (t, dt, _) in &answers[..m] {
                out.push(ok_or(call::<_, pb::FluidAdvanceResponse>(&ch, service, "Advance", req(*t, *dt)).await)?);
            }
            Ok::<_, String>(out)
        }
        .await;
        check(
            "determinism",
            again.and_then(|b| match same(&b) {
                None => Ok(format!("{m} steps run twice: the same probes and steps, bit for bit")),
                Some(s) => Err(format!("step {s} differs between two runs of the same requests")),
            }),
        );
        let streamed = async {
            ok_or(call::<_, pb::FluidConfigureResponse>(&ch, service, "Configure", good.clone()).await)?;
            let reqs: Vec<pb::FluidAdvanceRequest> = answers[..m].iter().map(|(t, dt, _)| req(*t, *dt)).collect();
            match stream::<_, pb::FluidAdvanceResponse>(&ch, service, reqs).await {
                Ok(b) => match same(&b) {
                    None if b.len() == m => Ok(format!("{m} steps over AdvanceStream: the unary answers, bit for bit")),
                    None => Err(format!("{} answers to {m} requests", b.len())),
                    Some(s) => Err(format!("step {s} over the stream differs from the unary answer")),
                },
                Err(s) if s.code() == Code::Unimplemented => Ok("not served (optional): Advance is used".into()),
                Err(s) => Err(format!("{:?}: {}", s.code(), s.message())),
            }
        }
        .await;
        check("stream and unary alike", streamed);
        let snap: Result<pb::FluidSnapshot, Status> = call(&ch, service, "Snapshot", pb::SnapshotRequest { particles: true }).await;
        let fluid_n = steps.as_ref().map_or(0, |(c, _)| c.fluid_particles as usize);
        check(
            "Snapshot",
            ok_or(snap).and_then(|s| {
                let lens = [s.x.len(), s.y.len(), s.vx.len(), s.vy.len(), s.pressure.len(), s.density.len()];
                if lens.iter().any(|&l| l < fluid_n) || (s.fluid_count as usize) != fluid_n {
                    Err(format!("arrays of lengths {lens:?}, fluid_count {}, for {fluid_n} fluid particles", s.fluid_count))
                } else if !s.x.iter().chain(&s.y).chain(&s.pressure).all(|v| v.is_finite()) {
                    Err("a position or pressure is not finite".into())
                } else {
                    Ok(format!("{fluid_n} fluid particles at t = {:.4e} s", s.t))
                }
            }),
        );
    }
    checks.push(epilogue(p, service, target).await);
    Report { solver, checks }
}
