//! The solver servers as a stock gRPC client sees them: health, and malformed
//! requests answered with status codes and messages, never a crash.

use cosim_proto::fluid_solver_client::FluidSolverClient;
use cosim_proto::solid_solver_client::SolidSolverClient;
use cosim_proto::*;
use cosim_tests::paper_fluid;
use tokio_stream::StreamExt;

/// Starts a server binary on a free port; returns the child and its address.
fn start(name: &str) -> (std::process::Child, String) {
    start_with(name, &[])
}

fn start_with(name: &str, flags: &[&str]) -> (std::process::Child, String) {
    let flags: Vec<&std::ffi::OsStr> = flags.iter().map(|f| f.as_ref()).collect();
    let (child, addr) = cosim_tests::start_server(name, &flags, None);
    assert!(addr.starts_with("127.0.0.1:"), "binds loopback: {addr}");
    (child, format!("http://{addr}"))
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Option<Rect> {
    Some(Rect { x0, y0, x1, y1, ..Default::default() })
}

#[tokio::test]
async fn fluid_server_rejects_malformed_requests_with_status_codes() {
    let (mut child, addr) = start("fluid-server");
    let mut c = FluidSolverClient::connect(addr.clone()).await.unwrap();
    // Health, as any stock client asks it.
    let mut h = tonic_health_client(addr.clone()).await;
    let st = h.check(tonic_health_req("cosim.v1.FluidSolver")).await.unwrap().into_inner().status;
    assert_eq!(st, 1, "SERVING");
    // Advance before Configure.
    let e = c.advance(FluidAdvanceRequest { t: 0.0, dt: 1e-3, solid: None, probes: false, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::FailedPrecondition, "{e:?}");
    // Impossible configuration.
    let mut cfg = FluidConfig { fluid_blocks: vec![Rect { x0: 0.0, y0: 0.0, x1: 0.1, y1: 0.1, ..Default::default() }], domain: rect(-0.1, -0.1, 0.3, 0.3), ..paper_fluid(-0.01, 0.2) };
    let e = c.configure(cfg.clone()).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::InvalidArgument);
    assert!(e.message().contains("dp"), "{}", e.message());
    // A valid one, then solid arrays whose lengths disagree, then NaN.
    cfg.dp = 0.01;
    c.configure(cfg).await.unwrap();
    let bad = SolidKinematics { x: vec![0.0, 0.1], y: vec![0.0], ..Default::default() };
    let e = c.advance(FluidAdvanceRequest { t: 0.0, dt: 1e-4, solid: Some(bad), probes: false, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::InvalidArgument);
    assert!(e.message().contains("entries"), "{}", e.message());
    let e = c.advance(FluidAdvanceRequest { t: 0.0, dt: f64::NAN, solid: None, probes: false, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::InvalidArgument);
    // Still alive and working after all that.
    c.advance(FluidAdvanceRequest { t: 0.0, dt: 1e-4, solid: None, probes: false, ..Default::default() }).await.unwrap();
    c.shutdown(ShutdownRequest {}).await.unwrap();
    let status = child.wait().unwrap();
    assert!(status.success());
}

/// A huge step (Advance with dt = 1e3 s) under a 0.3 s deadline: the
/// server stops between substeps once the deadline has passed, so it
/// answers health checks again within a second, and refuses any further
/// step with DEADLINE_EXCEEDED saying why.
#[tokio::test]
async fn a_huge_advance_stops_at_its_deadline_and_the_server_stays_responsive() {
    let (mut child, addr) = start("solid-server");
    let mut c = SolidSolverClient::connect(addr.clone()).await.unwrap();
    let body = SolidBody { rect: rect(0.0, 0.0, 0.1, 0.01), material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: 1e6, poisson_ratio: 0.3 }), plane_strain: true, thickness: 1.0, shape: None };
    let cfg = SolidConfig {
        contract_version: CONTRACT_VERSION,
        dp: 0.002,
        tlsph: Some(TlsphOptions { h_factor: 1.33, ..Default::default() }),
        cfl: 0.8,
        bodies: vec![body],
        domain: rect(-1.0, -1.0, 1.0, 1.0),
        ..Default::default()
    };
    c.configure(cfg).await.unwrap();
    let mut req = tonic::Request::new(SolidAdvanceRequest { t: 0.0, dt: 1e3, loads: None, probes: false, ..Default::default() });
    req.set_timeout(std::time::Duration::from_millis(300));
    let t0 = std::time::Instant::now();
    // The client's own timer ends the call (tonic: CANCELLED, "Timeout expired").
    let e = c.advance(req).await.unwrap_err();
    assert!(matches!(e.code(), tonic::Code::Cancelled | tonic::Code::DeadlineExceeded), "{e:?}");
    let mut h = tonic_health_client(addr).await;
    let st = h.check(tonic_health_req("cosim.v1.SolidSolver")).await.unwrap().into_inner().status;
    let answered = t0.elapsed();
    println!("health answered {answered:?} after the huge Advance began");
    assert!(st == 1 && answered < std::time::Duration::from_millis(1300), "{answered:?}");
    let e = c.advance(SolidAdvanceRequest { t: 0.0, dt: 1e-5, loads: None, probes: false, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::DeadlineExceeded, "{e:?}");
    assert!(e.message().contains("deadline passed after"), "{}", e.message());
    c.shutdown(ShutdownRequest {}).await.unwrap();
    assert!(child.wait().unwrap().success());
}

#[tokio::test]
async fn solid_server_rejects_malformed_requests_with_status_codes() {
    let (mut child, addr) = start("solid-server");
    let mut c = SolidSolverClient::connect(addr).await.unwrap();
    let e = c.snapshot(SnapshotRequest { particles: true }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::FailedPrecondition);
    let body = SolidBody { rect: rect(0.0, 0.0, 0.1, 0.01), material: Some(SolidMaterial { rho0: 1000.0, youngs_modulus: 0.0, poisson_ratio: 0.3 }), plane_strain: true, thickness: 1.0, shape: None };
    let mut cfg = SolidConfig {
        contract_version: CONTRACT_VERSION,
        dp: 0.002,
        tlsph: Some(TlsphOptions { h_factor: 1.33, alpha: 0.1, ..Default::default() }),
        cfl: 0.8,
        bodies: vec![body],
        domain: rect(-1.0, -1.0, 1.0, 1.0),
        coupling_reach: 0.008,
        ..Default::default()
    };
    let e = c.configure(cfg.clone()).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::InvalidArgument);
    assert!(e.message().contains("youngs_modulus"), "{}", e.message());
    cfg.bodies[0].material.as_mut().unwrap().youngs_modulus = 1e6;
    let r = c.configure(cfg).await.unwrap().into_inner();
    let n = r.coupling.unwrap().x.len();
    assert!(n > 0);
    let loads = FluidLoads { pressure: vec![0.0; n + 1], force_x: vec![0.0; n], force_y: vec![0.0; n], ..Default::default() };
    let e = c.advance(SolidAdvanceRequest { t: 0.0, dt: 1e-5, loads: Some(loads), probes: false, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::InvalidArgument);
    assert!(e.message().contains("pressure"), "{}", e.message());
    let loads = FluidLoads { pressure: vec![f64::NAN; n], force_x: vec![0.0; n], force_y: vec![0.0; n], ..Default::default() };
    let e = c.advance(SolidAdvanceRequest { t: 0.0, dt: 1e-5, loads: Some(loads), probes: false, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::InvalidArgument);
    c.shutdown(ShutdownRequest {}).await.unwrap();
    assert!(child.wait().unwrap().success());
}

async fn tonic_health_client(addr: String) -> tonic_health::pb::health_client::HealthClient<tonic::transport::Channel> {
    let ch = tonic::transport::Endpoint::from_shared(addr).unwrap().connect().await.unwrap();
    tonic_health::pb::health_client::HealthClient::new(ch)
}

fn tonic_health_req(service: &str) -> tonic_health::pb::HealthCheckRequest {
    tonic_health::pb::HealthCheckRequest { service: service.into() }
}

/// AdvanceStream: each message is one Advance, answered in order with what
/// the unary Advance answers (bit for bit, but for the compute time); a
/// malformed message ends the stream with INVALID_ARGUMENT; a server started
/// with `--no-advance-stream` answers UNIMPLEMENTED (the coordinator's cue to
/// fall back to unary calls).
#[tokio::test]
async fn advance_stream_answers_each_step_as_unary_advance_does() {
    let probe = Probe { kind: ProbeKind::ProbePressure as i32, x: 0.05, y: 0.02, ..Default::default() };
    let cfg = FluidConfig { fluid_blocks: vec![Rect { x0: 0.0, y0: 0.0, x1: 0.1, y1: 0.1, ..Default::default() }], domain: rect(-0.1, -0.1, 0.3, 0.3), probes: vec![probe], ..paper_fluid(0.01, 0.1) };
    let (mut ca, aa) = start("fluid-server");
    let (mut cb, ab) = start("fluid-server");
    let mut a = FluidSolverClient::connect(aa).await.unwrap();
    let mut b = FluidSolverClient::connect(ab).await.unwrap();
    let dt = a.configure(cfg.clone()).await.unwrap().into_inner().stable_dt;
    b.configure(cfg.clone()).await.unwrap();
    let (tx, rx) = tokio::sync::mpsc::channel(1);
    let mut answers = b.advance_stream(tokio_stream::wrappers::ReceiverStream::new(rx)).await.unwrap().into_inner();
    let steps = 5;
    for k in 0..steps {
        // Every other step asks for the probes at its end, as the coordinator does at a probe time.
        let req = FluidAdvanceRequest { t: k as f64 * dt, dt, solid: None, probes: k % 2 == 1, ..Default::default() };
        let mut unary = a.advance(req.clone()).await.unwrap().into_inner();
        tx.send(req.clone()).await.unwrap();
        let mut streamed = answers.next().await.expect("one answer per request").unwrap();
        for r in [&mut unary, &mut streamed] {
            r.stats.as_mut().unwrap().compute_seconds = 0.0;
        }
        assert_eq!(unary, streamed, "step {k}");
        let snap = b.snapshot(SnapshotRequest { particles: false }).await.unwrap().into_inner();
        match streamed.probes {
            Some(p) => {
                assert!(req.probes, "step {k}: probes answered unasked");
                assert_eq!(p.values, snap.probe_values, "step {k}: Advance's probes against Snapshot's");
                assert!(p.values[0].is_finite() && p.values[0] > 0.0, "step {k}: the pressure in the water: {:?}", p.values);
            }
            None => assert!(!req.probes, "step {k}: probes asked for, none answered"),
        }
    }
    // A Snapshot on the same connection while the stream is open.
    assert!(b.snapshot(SnapshotRequest { particles: true }).await.unwrap().into_inner().x.len() >= 100);
    tx.send(FluidAdvanceRequest { t: steps as f64 * dt, dt: f64::NAN, solid: None, probes: false, ..Default::default() }).await.unwrap();
    let e = answers.next().await.expect("the error is the stream's status").unwrap_err();
    assert_eq!(e.code(), tonic::Code::InvalidArgument, "{e:?}");
    assert!(answers.next().await.is_none(), "the stream ends after its error");
    // The solver itself is unharmed: unary Advance goes on from where it was.
    b.advance(FluidAdvanceRequest { t: steps as f64 * dt, dt, solid: None, probes: false, ..Default::default() }).await.unwrap();

    let (mut cc, ac) = start_with("fluid-server", &["--no-advance-stream"]);
    let mut c = FluidSolverClient::connect(ac).await.unwrap();
    let e = c.advance_stream(tokio_stream::iter(Vec::<FluidAdvanceRequest>::new())).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::Unimplemented, "{e:?}");
    for (cl, ch) in [(&mut a, &mut ca), (&mut b, &mut cb), (&mut c, &mut cc)] {
        cl.shutdown(ShutdownRequest {}).await.unwrap();
        assert!(ch.wait().unwrap().success());
    }
}
