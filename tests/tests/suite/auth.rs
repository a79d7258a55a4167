//! A server launched with a run's secret (`COSIM_TOKEN` in its environment)
//! refuses every RPC, health included, that does not carry it as
//! `authorization: Bearer <token>`: no other local process can reconfigure,
//! read, step or stop a run's solvers.

use cosim_proto::fluid_solver_client::FluidSolverClient;
use cosim_proto::solid_solver_client::SolidSolverClient;
use cosim_proto::*;
use tonic::service::interceptor::InterceptedService;
use tonic::transport::Channel;

const SECRET: &str = "0123456789abcdef0123456789abcdef";

fn start(name: &str) -> (std::process::Child, String) {
    let (child, addr) = cosim_tests::start_server(name, &[], Some(SECRET));
    (child, format!("http://{addr}"))
}

/// Adds `authorization: Bearer <token>` to every call (None: no header).
#[derive(Clone)]
struct Bearer(Option<&'static str>);

impl tonic::service::Interceptor for Bearer {
    fn call(&mut self, mut r: tonic::Request<()>) -> Result<tonic::Request<()>, tonic::Status> {
        if let Some(t) = self.0 {
            r.metadata_mut().insert("authorization", format!("Bearer {t}").parse().unwrap());
        }
        Ok(r)
    }
}

async fn channel(addr: &str, token: Option<&'static str>) -> InterceptedService<Channel, Bearer> {
    let ch = tonic::transport::Endpoint::from_shared(addr.to_string()).unwrap().connect().await.unwrap();
    InterceptedService::new(ch, Bearer(token))
}

fn refused<T: std::fmt::Debug>(what: &str, r: Result<T, tonic::Status>) {
    match r {
        Err(e) => assert_eq!(e.code(), tonic::Code::Unauthenticated, "{what}: {e:?}"),
        Ok(v) => panic!("{what} answered without the token: {v:?}"),
    }
}

#[tokio::test]
async fn every_rpc_of_both_servers_needs_the_runs_token() {
    let (mut fluid, fa) = start("fluid-server");
    let (mut solid, sa) = start("solid-server");
    for token in [None, Some("wrong"), Some("0123456789abcdef0123456789abcdee")] {
        let (f, s) = (channel(&fa, token).await, channel(&sa, token).await);
        let mut c = FluidSolverClient::new(f.clone());
        refused("Fluid Describe", c.describe(FluidConfig::default()).await);
        refused("Fluid Configure", c.configure(FluidConfig::default()).await);
        refused("Fluid Advance", c.advance(FluidAdvanceRequest::default()).await);
        refused("Fluid AdvanceStream", c.advance_stream(tokio_stream::iter(vec![FluidAdvanceRequest::default()])).await);
        refused("Fluid Snapshot", c.snapshot(SnapshotRequest::default()).await);
        refused("Fluid SaveState", c.save_state(SaveStateRequest {}).await);
        refused("Fluid RestoreState", c.restore_state(SolverState::default()).await);
        refused("Fluid Shutdown", c.shutdown(ShutdownRequest {}).await);
        let mut c = SolidSolverClient::new(s.clone());
        refused("Solid Configure", c.configure(SolidConfig::default()).await);
        refused("Solid Advance", c.advance(SolidAdvanceRequest::default()).await);
        refused("Solid AdvanceStream", c.advance_stream(tokio_stream::iter(vec![SolidAdvanceRequest::default()])).await);
        refused("Solid Snapshot", c.snapshot(SnapshotRequest::default()).await);
        refused("Solid SaveState", c.save_state(SaveStateRequest {}).await);
        refused("Solid RestoreState", c.restore_state(SolverState::default()).await);
        refused("Solid Shutdown", c.shutdown(ShutdownRequest {}).await);
        for (ch, service) in [(f, "cosim.v1.FluidSolver"), (s, "cosim.v1.SolidSolver")] {
            let mut h = tonic_health::pb::health_client::HealthClient::new(ch);
            refused("Health Check", h.check(tonic_health::pb::HealthCheckRequest { service: service.into() }).await);
        }
    }
    // With the token: served (Advance before Configure is the contract's FAILED_PRECONDITION).
    let (f, s) = (channel(&fa, Some(SECRET)).await, channel(&sa, Some(SECRET)).await);
    let st = tonic_health::pb::health_client::HealthClient::new(f.clone()).check(tonic_health::pb::HealthCheckRequest { service: "cosim.v1.FluidSolver".into() }).await.unwrap();
    assert_eq!(st.into_inner().status, 1, "SERVING");
    let e = FluidSolverClient::new(f.clone()).advance(FluidAdvanceRequest { t: 0.0, dt: 1e-3, solid: None, probes: false, ..Default::default() }).await.unwrap_err();
    assert_eq!(e.code(), tonic::Code::FailedPrecondition);
    FluidSolverClient::new(f).shutdown(ShutdownRequest {}).await.unwrap();
    SolidSolverClient::new(s).shutdown(ShutdownRequest {}).await.unwrap();
    assert!(fluid.wait().unwrap().success() && solid.wait().unwrap().success());
}

/// The coordinator's own runs carry a fresh token to the servers it
/// launches: the shipped plate, coarse, runs to its end with tokens on
/// (the servers refuse a call without it, above).
#[test]
fn a_run_passes_its_token_to_the_servers_it_launches() {
    let out = cosim_tests::tmp("auth-run");
    let o = cosim_tests::small_coupled(&out, &[]);
    assert!(o.status.success(), "{}", cosim_tests::text(&o));
    // The token is never on a command line: the log records the commands
    // (a token is 32 hex digits).
    let st = cosim::log::read::LogSteps::open(&out.join("hydrostatic_elastic_plate.mcap")).unwrap();
    let c = st.config();
    let args = c.command_line.iter().chain(c.fluid_solver.iter().chain(&c.solid_solver).flat_map(|s| &s.command));
    for a in args {
        let hex_run = a.chars().fold((0, 0), |(run, best), ch| if ch.is_ascii_hexdigit() { (run + 1, best.max(run + 1)) } else { (0, best) }).1;
        assert!(!a.contains("COSIM_TOKEN") && hex_run < 32, "a command line holds a token: {a}");
    }
    assert!(c.fluid_solver.as_ref().is_some_and(|s| !s.command.is_empty()), "the log records the commands");
}
