//! Starting solver processes (or attaching to running ones), waiting for their
//! health, and noticing when one dies. Every call to a solver carries the
//! run's secret ([`Token`]): a launched server gets a fresh one in its
//! environment, an attached one shares the coordinator's `COSIM_TOKEN`.

use std::process::Stdio;
use std::time::Duration;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};
use tonic::service::interceptor::InterceptedService;
use tonic::transport::{Certificate, Channel, ClientTlsConfig, Endpoint};

/// The environment variable of a run's secret (`cosim_serve::TOKEN_ENV`).
pub const TOKEN_ENV: &str = "COSIM_TOKEN";

/// A run's secret, sent with every call as `authorization: Bearer <token>`.
#[derive(Clone, Default)]
pub struct Token(Option<tonic::metadata::MetadataValue<tonic::metadata::Ascii>>);

impl Token {
    /// 128 random bits from the system's generator, as hex.
    pub fn fresh() -> Result<Token, String> {
        use std::io::Read;
        let mut b = [0u8; 16];
        std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut b)).map_err(|e| format!("/dev/urandom: {e}"))?;
        Ok(Token::of(&b.iter().map(|x| format!("{x:02x}")).collect::<String>()))
    }
    /// The coordinator's own `COSIM_TOKEN` (for a solver it attaches to), if set.
    pub fn from_env() -> Token {
        std::env::var(TOKEN_ENV).ok().filter(|t| !t.is_empty()).map_or_else(Token::default, |t| Token::of(&t))
    }
    fn of(t: &str) -> Token {
        Token(format!("Bearer {t}").parse().ok())
    }
    /// The secret itself, for a launched server's environment.
    fn secret(&self) -> Option<String> {
        self.0.as_ref().and_then(|v| v.to_str().ok()).and_then(|v| v.strip_prefix("Bearer ")).map(str::to_string)
    }
}

impl tonic::service::Interceptor for Token {
    fn call(&mut self, mut req: tonic::Request<()>) -> Result<tonic::Request<()>, tonic::Status> {
        if let Some(v) = &self.0 {
            req.metadata_mut().insert("authorization", v.clone());
        }
        Ok(req)
    }
}

/// A connection to a solver whose every call carries the run's token.
pub type SolverChannel = InterceptedService<Channel, Token>;

/// A solver the coordinator talks to.
pub struct SolverProcess {
    /// "fluid-server", "solid-server" or the external command's name.
    pub name: String,
    pub addr: String,
    pub child: Option<Child>,
    pub channel: SolverChannel,
}

#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error("{0}: cannot start: {1}")]
    Spawn(String, String),
    #[error("{0}: exited before announcing its address ({1})")]
    Died(String, String),
    #[error("{0}: no address announced within {1} s")]
    Timeout(String, u64),
    #[error("{0}: not healthy at {1}: {2}")]
    Unhealthy(String, String, String),
}

/// The built-in server binary `name`, looked up beside the running `cosim`
/// (or, for a test or an example using the library, in the directory above
/// its own, where cargo puts the workspace's binaries), else on the PATH.
pub fn builtin_command(name: &str) -> Vec<String> {
    let exe = std::env::current_exe().ok();
    let dirs = exe.as_ref().and_then(|e| e.parent()).map(|d| [Some(d), d.parent()]).unwrap_or_default();
    let path = dirs.into_iter().flatten().map(|d| d.join(name)).find(|p| p.exists()).map(|p| p.display().to_string()).unwrap_or_else(|| name.to_string());
    vec![path, "--port".into(), "0".into(), "--watch-stdin".into()]
}

/// Where `program` is: a path (with a `/`) taken from `dir`, a bare name
/// looked up on the PATH; None if there is no such file.
pub fn resolve_program(program: &str, dir: &std::path::Path) -> Option<std::path::PathBuf> {
    if program.contains('/') {
        let p = dir.join(program);
        return p.is_file().then_some(p);
    }
    std::env::var_os("PATH").and_then(|paths| std::env::split_paths(&paths).map(|d| d.join(program)).find(|p| p.is_file()))
}

/// The name a launched command goes by: its program's file name, or after
/// an interpreter (python3 solver.py) its script's.
pub fn command_name(cmd: &[String]) -> String {
    let stem = |s: &str| std::path::Path::new(s).file_name().map_or(s.to_string(), |f| f.to_string_lossy().into_owned());
    let first = cmd.first().map_or(String::new(), |c| stem(c));
    let interpreter = ["python", "python3", "sh", "bash", "node", "ruby", "perl", "env", "julia", "uv"]
        .iter()
        .any(|i| first == *i || first.strip_prefix(i).is_some_and(|v| v.chars().all(|c| c.is_ascii_digit() || c == '.')));
    match cmd.iter().skip(1).find(|a| !a.starts_with('-')) {
        Some(script) if interpreter => stem(script),
        _ => first,
    }
}

/// Launches `cmd`, reads `LISTENING host:port` from its stdout, connects and
/// waits for the gRPC health service to report `service` SERVING. `dir`:
/// its working directory (an external command runs in its case's).
pub async fn launch(name: &str, cmd: &[String], service: &str, dir: Option<&std::path::Path>) -> Result<SolverProcess, LaunchError> {
    let token = Token::fresh().map_err(|e| LaunchError::Spawn(name.into(), e))?;
    let mut command = Command::new(&cmd[0]);
    if let Some(d) = dir {
        command.current_dir(d);
    }
    let mut child = command
        .args(&cmd[1..])
        // The secret in the environment, not on the command line (which `ps` shows).
        .env(TOKEN_ENV, token.secret().unwrap_or_default())
        // A pipe the child watches: if we die, it sees EOF and exits.
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        // A group of its own: a wrapper's children (`sh -c ...`) are ended
        // with it (`kill_group`), and the terminal's Ctrl-C
        // reaches only `cosim`, which then stops the run and its servers.
        .process_group(0)
        .kill_on_drop(true)
        .spawn()
        .map_err(|e| LaunchError::Spawn(name.into(), format!("{}: {e}", cmd[0])))?;
    // Until it is a SolverProcess (whose drop does the same), a failed
    // launch ends the whole group (a wrapper's children too).
    let mut group = Group(child.id());
    let stdout = child.stdout.take().unwrap();
    let mut lines = BufReader::new(stdout).lines();
    let wait = Duration::from_secs(30);
    let addr = tokio::time::timeout(wait, async {
        while let Ok(Some(line)) = lines.next_line().await {
            if let Some(a) = line.strip_prefix("LISTENING ") {
                return Some(a.trim().to_string());
            }
        }
        None
    })
    .await
    .map_err(|_| LaunchError::Timeout(name.into(), wait.as_secs()))?;
    let Some(addr) = addr else {
        let st = child.try_wait().ok().flatten().map(|s| s.to_string()).unwrap_or_else(|| "closed stdout".into());
        return Err(LaunchError::Died(name.into(), st));
    };
    // Keep draining stdout so the child never blocks on a full pipe.
    tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
    let channel = connect(name, &addr, service, token, None).await?;
    group.0 = None;
    Ok(SolverProcess { name: name.into(), addr, child: Some(child), channel })
}

/// TLS to an attached solver (on another host): the CA certificate that
/// signed its certificate, and the name that certificate is for.
pub struct Tls {
    pub ca_pem: Vec<u8>,
    pub domain: Option<String>,
}

/// Connects to a solver already running at `addr`, over TLS if given.
pub async fn attach(name: &str, addr: &str, service: &str, tls: Option<&Tls>) -> Result<SolverProcess, LaunchError> {
    let channel = connect(name, addr, service, Token::from_env(), tls).await?;
    Ok(SolverProcess { name: name.into(), addr: addr.into(), child: None, channel })
}

async fn connect(name: &str, addr: &str, service: &str, token: Token, tls: Option<&Tls>) -> Result<SolverChannel, LaunchError> {
    let scheme = if tls.is_some() { "https" } else { "http" };
    let uri = if addr.contains("://") { addr.to_string() } else { format!("{scheme}://{addr}") };
    let unhealthy = |e: String| LaunchError::Unhealthy(name.into(), addr.into(), e);
    let mut ep = Endpoint::from_shared(uri)
        .map_err(|e| unhealthy(e.to_string()))?
        .tcp_nodelay(true)
        .connect_timeout(Duration::from_secs(10))
        // Large HTTP/2 windows: an exchange of a few hundred kB then needs no
        // window-update round trips.
        .initial_stream_window_size(Some(32 << 20))
        .initial_connection_window_size(Some(64 << 20))
        // One DATA frame per message (as the servers take them, cosim_serve).
        .max_frame_size(Some((1 << 24) - 1));
    if let Some(t) = tls {
        let mut cfg = ClientTlsConfig::new().ca_certificate(Certificate::from_pem(&t.ca_pem));
        if let Some(d) = &t.domain {
            cfg = cfg.domain_name(d.clone());
        }
        ep = ep.tls_config(cfg).map_err(|e| unhealthy(format!("TLS: {e}")))?;
    }
    // The transport's error alone is "transport error": its source says why.
    let channel = ep.connect().await.map_err(|e| unhealthy(error_chain(&e)))?;
    let channel = InterceptedService::new(channel, token);
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel.clone());
    let (started, deadline) = (std::time::Instant::now(), std::time::Instant::now() + Duration::from_secs(20));
    loop {
        let req = tonic_health::pb::HealthCheckRequest { service: service.into() };
        match tokio::time::timeout(Duration::from_secs(5), health.check(req)).await {
            Ok(Ok(r)) if r.get_ref().status == tonic_health::pb::health_check_response::ServingStatus::Serving as i32 => return Ok(channel),
            Ok(Ok(r)) => {
                if std::time::Instant::now() > deadline {
                    return Err(unhealthy(format!("health status {}", r.get_ref().status)));
                }
            }
            Ok(Err(e)) if e.code() == tonic::Code::NotFound => {
                return Err(unhealthy(format!("its health service does not know `{service}`: a solver must report that service SERVING (grpc.health.v1.Health)")));
            }
            // A wrong or missing token does not mend itself either: final at once.
            Ok(Err(e)) if e.code() == tonic::Code::Unauthenticated => {
                return Err(unhealthy(format!("it refused the run's token: {} (the server must be started with the token the case's [external] entry gives it)", e.message())));
            }
            Ok(Err(e)) if e.code() == tonic::Code::Unimplemented => {
                return Err(unhealthy(format!("it serves no health service (grpc.health.v1.Health, which must report `{service}` SERVING)")));
            }
            Ok(Err(e)) => {
                // A transport failure (TLS against plain text, say) does not
                // mend itself: 2 s of it is enough.
                let transport = e.message().starts_with("transport error");
                if std::time::Instant::now() > deadline || (transport && started.elapsed() > Duration::from_secs(2)) {
                    let hint = if transport && tls.is_none() { " (a solver serving TLS needs `ca` in its [external] entry)" } else { "" };
                    let why = std::error::Error::source(&e).map(error_chain).filter(|w| w != e.message());
                    let why = why.map(|w| w.strip_prefix(e.message()).map_or(format!(": {w}"), str::to_string)).unwrap_or_default();
                    return Err(unhealthy(format!("{}{why}{hint}", e.message())));
                }
            }
            Err(_) => return Err(unhealthy("health check timed out".into())),
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

impl SolverProcess {
    /// Why an RPC failed: if the process has exited, say so by name.
    pub fn explain(&mut self, what: &str, status: &tonic::Status) -> String {
        if let Some(c) = self.child.as_mut() {
            // A broken connection may come before the exit is seen: give a
            // dying process 0.3 s to be reaped, so that it is told as died.
            let broken = matches!(status.code(), tonic::Code::Unavailable | tonic::Code::Unknown | tonic::Code::Cancelled | tonic::Code::Internal);
            for _ in 0..if broken { 30 } else { 1 } {
                if let Ok(Some(st)) = c.try_wait() {
                    return format!("{} died during {what} ({st})", self.name);
                }
                if broken {
                    std::thread::sleep(Duration::from_millis(10));
                }
            }
        }
        match status.code() {
            tonic::Code::Unavailable | tonic::Code::Unknown | tonic::Code::Cancelled => format!("{} ({}) unreachable during {what}: {}", self.name, self.addr, status.message()),
            _ => format!("{} rejected {what}: {} ({:?})", self.name, status.message(), status.code()),
        }
    }

    /// Stops the process: it has been asked to shut down; wait briefly
    /// (not at all with `at_once`), then kill it and what is left of its
    /// process group (a wrapper's children).
    pub async fn stop(&mut self, at_once: bool) {
        if let Some(mut c) = self.child.take() {
            let group = c.id();
            let wait = if at_once { Duration::ZERO } else { Duration::from_secs(3) };
            if tokio::time::timeout(wait, c.wait()).await.is_err() {
                let _ = c.kill().await;
            }
            kill_group(group);
        }
    }
}

/// A launched process group, ended when dropped (unless disarmed, None).
struct Group(Option<u32>);

impl Drop for Group {
    fn drop(&mut self) {
        kill_group(self.0);
    }
}

/// SIGKILL to every process of a launched solver's group (its pid: the
/// group was made at launch, `process_group(0)`); none left is no error.
fn kill_group(group: Option<u32>) {
    if let Some(g) = group.and_then(|g| libc::pid_t::try_from(g).ok()).filter(|&g| g > 1) {
        // SAFETY: kill(2) with a negative pid signals that process group and
        // touches no memory of ours.
        unsafe { libc::kill(-g, libc::SIGKILL) };
    }
}

impl Drop for SolverProcess {
    /// On every path out (an error too): the rest of the group goes with the
    /// solver (whose own kill is `kill_on_drop`).
    fn drop(&mut self) {
        kill_group(self.child.as_ref().and_then(|c| c.id()));
    }
}

/// An error and its sources, "a: b: c" (a source that repeats the one
/// before it said once).
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut parts = vec![e.to_string()];
    let mut cur = e.source();
    while let Some(c) = cur {
        let p = c.to_string();
        if parts.last() != Some(&p) {
            parts.push(p);
        }
        cur = c.source();
    }
    parts.join(": ")
}
