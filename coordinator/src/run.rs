//! `cosim run`: launch the servers a scene needs, configure them, run the
//! staggered loop of the paper's section 4, write the outputs, shut down.

use crate::case::{read_reference, LoadedCase};
use crate::launch::{attach, builtin_command, launch, SolverProcess};
use crate::lockstep::Lockstep;
use crate::log::{RunLog, Topic};
use crate::output::{band, compare, plot, write_vtu, BandCheck, Comparison, ProbeCsv, Pvd, VtkWriter};
use crate::wire::{self, AdvanceClient};
use bytes::Bytes;
use cosim_proto as pb;
use cosim_proto::fluid_solver_client::FluidSolverClient;
use cosim_proto::solid_solver_client::SolidSolverClient;
use prost::Message;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tonic::transport::Channel;

/// What a finished run reports.
#[derive(Debug, Default, Clone)]
pub struct RunSummary {
    pub fluid_particles: u64,
    pub wall_particles: u64,
    pub solid_particles: u64,
    /// Solid particles sent to the fluid each exchange (the coupling set:
    /// within the fluid kernel's reach of the body's surface).
    pub coupling_particles: u64,
    pub coupled_steps: u64,
    pub fluid_substeps: u64,
    pub solid_substeps: u64,
    pub wall_seconds: f64,
    /// Wall time of the stepping loop alone (no launch, configure, shutdown).
    pub loop_seconds: f64,
    pub fluid_compute: f64,
    pub solid_compute: f64,
    /// Wall time of the coupled loop's Advance round trips, as the
    /// coordinator sees them (compute plus transport, encoding and the
    /// server's hand-over to its thread pool), s.
    pub fluid_advance_rpc: f64,
    pub solid_advance_rpc: f64,
    pub log_bytes: u64,
    /// The MCAP writer thread's CPU time, s (off the loop, on the machine's cores).
    pub log_writer_cpu: Option<f64>,
    pub log_messages: u64,
    /// CPU time of `cosim` itself (the loop, the log's and the VTK writer's
    /// threads) from the loop's start to its log and files written, s.
    pub coordinator_cpu: Option<f64>,
    pub comparisons: Vec<Comparison>,
    /// Probes with a `band`: where they lie against their references' band.
    pub bands: Vec<BandCheck>,
    pub probe_csv: Option<PathBuf>,
    pub probe_names: Vec<String>,
    pub probe_series: Vec<Vec<f64>>,
    pub probe_times: Vec<f64>,
    pub blow_up: Option<String>,
    /// Coupled steps that ended with a fluid particle inside the solid (warn-only mode).
    pub penetration_steps: u64,
    /// Fluid particles removed for leaving the domain (`fluid.remove_escaped`), and their mass, kg/m.
    pub escaped: u64,
    pub escaped_mass: f64,
    /// Advance went over the solver's stream (`AdvanceStream`), not unary calls.
    pub fluid_streamed: bool,
    pub solid_streamed: bool,
    /// Snapshot calls at probe and output times (a probe time whose values
    /// came with the Advance answer needs none; VTK outputs always do).
    pub fluid_snapshots: u64,
    pub solid_snapshots: u64,
    /// The machine's CPU shares over the run (busy, stolen by the hypervisor).
    pub host: Option<crate::hostcpu::HostShare>,
}

impl RunSummary {
    /// Counts the particles a fluid step removed; warns on the first.
    fn note_escapes(&mut self, st: &pb::StepStats) {
        if let Some(b) = &st.first_escape {
            if self.escaped == 0 {
                eprintln!("warning: step {}, t = {:.6} s: {} (further removals counted)", b.step, b.time, b.reason);
            }
        }
        self.escaped += st.escaped;
        self.escaped_mass = st.escaped_mass;
    }

    /// Time of the stepping loop outside the solvers' own compute (RPCs,
    /// encoding, logging, probe snapshots and output files), s. The solvers
    /// run one after the other in the coupled loop, so their compute times add.
    pub fn coordination_seconds(&self) -> f64 {
        (self.loop_seconds - self.fluid_compute - self.solid_compute).max(0.0)
    }
}

struct Solvers {
    fluid: Option<(SolverProcess, FluidSolverClient<Channel>)>,
    solid: Option<(SolverProcess, SolidSolverClient<Channel>)>,
}

impl Solvers {
    async fn shutdown(&mut self) {
        if let Some((p, c)) = self.fluid.as_mut() {
            let _ = tokio::time::timeout(Duration::from_secs(2), c.shutdown(pb::ShutdownRequest {})).await;
            p.stop().await;
        }
        if let Some((p, c)) = self.solid.as_mut() {
            let _ = tokio::time::timeout(Duration::from_secs(2), c.shutdown(pb::ShutdownRequest {})).await;
            p.stop().await;
        }
    }
}

const FLUID_SERVICE: &str = "cosim.v1.FluidSolver";
const SOLID_SERVICE: &str = "cosim.v1.SolidSolver";

async fn start(name: &str, ext: Option<&crate::case::ExternalSolver>, service: &str) -> Result<SolverProcess, String> {
    match ext {
        Some(e) if e.address.is_some() => attach(name, e.address.as_ref().unwrap(), service).await.map_err(|e| e.to_string()),
        Some(e) if e.command.is_some() => {
            let cmd = e.command.clone().unwrap();
            if cmd.is_empty() {
                return Err(format!("external {name}: empty command"));
            }
            launch(&cmd[0].clone(), &cmd, service).await.map_err(|e| e.to_string())
        }
        _ => launch(name, &builtin_command(name), service).await.map_err(|e| e.to_string()),
    }
}

/// Runs an RPC with a deadline; errors name the server.
macro_rules! rpc {
    ($proc:expr, $what:expr, $timeout:expr, $call:expr) => {{
        match tokio::time::timeout($timeout, $call).await {
            Ok(Ok(r)) => Ok(r.into_inner()),
            Ok(Err(status)) => Err($proc.explain($what, &status)),
            Err(_) => Err(format!("{}: {} exceeded its deadline of {:?}", $proc.name, $what, $timeout)),
        }
    }};
}

/// Opens a solver's Advance stream within the deadline (`None`: not served).
macro_rules! rpc_open {
    ($proc:expr, $timeout:expr, $open:expr) => {{
        match tokio::time::timeout($timeout, $open).await {
            Ok(Ok(l)) => Ok(l),
            Ok(Err(status)) => Err($proc.explain("AdvanceStream", &status)),
            Err(_) => Err(format!("{}: AdvanceStream exceeded its deadline of {:?}", $proc.name, $timeout)),
        }
    }};
}

pub async fn run_case(lc: &LoadedCase, out: &Path, quiet: bool) -> Result<RunSummary, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let case = &lc.case;
    let deadline = Duration::from_secs_f64(case.run.rpc_timeout);
    let fluid_cfg = case.fluid_config();
    let solid_cfg = case.solid_config();
    let mut solvers = Solvers { fluid: None, solid: None };

    // Start only what the scene needs.
    let result = async {
        if solid_cfg.is_some() {
            let p = start("solid-server", case.external.solid.as_ref(), SOLID_SERVICE).await?;
            let c = SolidSolverClient::new(p.channel.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
            solvers.solid = Some((p, c));
        }
        if fluid_cfg.is_some() {
            let p = start("fluid-server", case.external.fluid.as_ref(), FLUID_SERVICE).await?;
            let c = FluidSolverClient::new(p.channel.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
            solvers.fluid = Some((p, c));
        }
        drive(lc, out, quiet, &mut solvers, fluid_cfg.clone(), solid_cfg.clone(), deadline).await
    }
    .await;
    solvers.shutdown().await;
    result
}

/// How a run reports the blow-up a solver found (and `cosim replay` the one a
/// log ends in): the server, its step and time, and its reason.
pub fn blow_up_message(who: &str, b: &pb::BlowUp) -> String {
    format!("blow-up in {who} at step {}, t = {:.6} s: {}", b.step, b.time, b.reason)
}

fn stem(lc: &LoadedCase) -> String {
    lc.case.name.clone().unwrap_or_else(|| lc.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "case".into()))
}

async fn drive(lc: &LoadedCase, out: &Path, quiet: bool, s: &mut Solvers, fluid_cfg: Option<pb::FluidConfig>, solid_cfg: Option<pb::SolidConfig>, deadline: Duration) -> Result<RunSummary, String> {
    let case = &lc.case;
    let name = stem(lc);
    let wall0 = Instant::now();
    let host0 = crate::hostcpu::read();
    let mut sum = RunSummary::default();

    // Configure: solid first (its coupling set goes to the fluid).
    let mut kin_configured = pb::SolidKinematics::default();
    let mut solid_conf_resp = None;
    let (mut solid_dt, mut fluid_dt) = (f64::INFINITY, f64::INFINITY);
    if let (Some((p, c)), Some(cfg)) = (s.solid.as_mut(), solid_cfg.clone()) {
        // A solver's refusal names the case file and section it came from.
        let r = rpc!(p, "Configure", deadline, c.configure(cfg)).map_err(|e| format!("{}: [solid]: {e}", lc.path.display()))?;
        sum.solid_particles = r.solid_particles;
        solid_dt = r.stable_dt;
        kin_configured = r.coupling.clone().unwrap_or_default();
        sum.coupling_particles = kin_configured.x.len() as u64;
        solid_conf_resp = Some(r);
    }
    let mut fluid_cfg = fluid_cfg;
    if let (Some((p, c)), Some(cfg)) = (s.fluid.as_mut(), fluid_cfg.as_mut()) {
        cfg.solid = Some(kin_configured.clone());
        let r = rpc!(p, "Configure", deadline, c.configure(cfg.clone())).map_err(|e| format!("{}: [fluid]: {e}", lc.path.display()))?;
        sum.fluid_particles = r.fluid_particles;
        sum.wall_particles = r.wall_particles;
        fluid_dt = r.stable_dt;
    }
    let coupled = s.fluid.is_some() && s.solid.is_some();

    // The log.
    let mut log = if case.run.log_every > 0 { Some(RunLog::create(&out.join(format!("{name}.mcap")), crate::case::log_compression(&case.run.log_compression)?)?) } else { None };
    if let Some(l) = log.as_mut() {
        l.metadata("case", BTreeMap::from([("path".to_string(), lc.path.display().to_string()), ("toml".to_string(), lc.text.clone()), ("overrides".to_string(), lc.overrides.join(" "))]));
        l.attach("case.toml", "application/toml", lc.text.clone().into_bytes());
        let rc = pb::RunConfig { fluid: fluid_cfg.clone(), solid: solid_cfg.clone(), case_toml: lc.text.clone(), overrides: lc.overrides.clone(), solid_configured: solid_conf_resp.clone() };
        l.write(Topic::Config, 0.0, &rc);
    }

    // Probes and outputs.
    let probes = &case.probes;
    let fluid_probe_idx: Vec<usize> = (0..probes.len()).filter(|&k| crate::case::is_fluid_probe(&probes[k])).collect();
    let solid_probe_idx: Vec<usize> = (0..probes.len()).filter(|&k| !crate::case::is_fluid_probe(&probes[k])).collect();
    let headers: Vec<String> = probes.iter().map(|p| format!("{} {} at ({},{}) [{}]", p.name, p.kind, p.x, p.y, unit(&p.kind))).collect();
    let mut csv = if probes.is_empty() { None } else { Some(ProbeCsv::create(&out.join(format!("{name}_probes.csv")), &headers).map_err(|e| e.to_string())?) };
    let (mut pvd_f, mut pvd_s) = (Pvd::default(), Pvd::default());
    let mut vtk = if case.run.vtk { Some(VtkWriter::new()?) } else { None };
    let vtk_format = crate::case::vtk_format(&case.run.vtk_format)?;
    let probe_dt = case.run.probe_interval.unwrap_or(case.run.output_interval);
    let out_dt = case.run.output_interval;
    let end = case.run.end_time;
    let mut series: Vec<Vec<f64>> = vec![Vec::new(); probes.len()];
    let mut times = Vec::new();

    let pb_bar = if quiet { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new((end * 1e6) as u64) };
    pb_bar.set_style(indicatif::ProgressStyle::with_template("{spinner} t = {msg} [{bar:30}] {percent}% elapsed {elapsed_precise} eta {eta}").unwrap().progress_chars("=> "));

    let mut t = 0.0;
    let mut step: u64 = 0;
    let mut next_probe = 0.0;
    let mut next_out = 0.0;
    let mut n_out = 0;
    let log_every = case.run.log_every.max(1);
    let mut stopped: Option<String> = None;
    // Ctrl-C and SIGTERM alike stop the run cleanly (log finished, servers shut down).
    let mut ctrl_c = Box::pin(async {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).expect("SIGTERM handler");
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {},
            _ = term.recv() => {},
        }
    });
    // The coupled loop's Advance calls go over one stream per solver
    // (`AdvanceStream`), unary for a solver that does not serve it.
    // What each solver answers is forwarded as the bytes it came in (`wire`):
    // the solid's coupling kinematics, encoded.
    let mut kin = Bytes::from(kin_configured.encode_to_vec());
    let (mut fluid_stream, mut solid_stream) = (None, None);
    let (mut fluid_adv, mut solid_adv) = (None, None);
    if coupled {
        let (p, _) = s.fluid.as_mut().unwrap();
        let mut c = AdvanceClient::fluid(p.channel.clone());
        if case.run.advance_stream {
            fluid_stream = rpc_open!(p, deadline, Lockstep::open(|rx| c.advance_stream(rx)))?;
        }
        fluid_adv = Some(c);
        let (p, _) = s.solid.as_mut().unwrap();
        let mut c = AdvanceClient::solid(p.channel.clone());
        if case.run.advance_stream {
            solid_stream = rpc_open!(p, deadline, Lockstep::open(|rx| c.advance_stream(rx)))?;
        }
        solid_adv = Some(c);
    }
    (sum.fluid_streamed, sum.solid_streamed) = (fluid_stream.is_some(), solid_stream.is_some());
    // Probe values a solver answered with its last Advance (asked for when the
    // step ends at a probe time), with the time they hold at: the output block
    // uses them instead of a Snapshot call, unless it writes VTK or the solver
    // did not answer them (a solver may ignore the request's `probes`).
    let (mut fluid_probed, mut solid_probed): (Option<(f64, Vec<f64>)>, Option<(f64, Vec<f64>)>) = (None, None);
    let probed_at = |p: &mut Option<(f64, Vec<f64>)>, t: f64, n: usize| p.take().filter(|(pt, v)| (pt - t).abs() < 1e-12 * t.abs().max(1.0) && v.len() == n).map(|(_, v)| v);
    let step_wall0 = Instant::now();
    let own_cpu0 = crate::hostcpu::process_cpu_seconds();

    loop {
        // Outputs at their times (t = 0 included).
        if t >= next_probe - 1e-12 || t >= next_out - 1e-12 || t >= end - 1e-12 {
            let write_vtk = case.run.vtk && (t >= next_out - 1e-12 || t >= end - 1e-12);
            let mut row = vec![f64::NAN; probes.len()];
            let fluid_values = probed_at(&mut fluid_probed, t, fluid_probe_idx.len()).filter(|_| !write_vtk);
            if let Some(v) = &fluid_values {
                for (k, &i) in fluid_probe_idx.iter().enumerate() {
                    row[i] = v[k];
                }
            } else if let Some((p, c)) = s.fluid.as_mut() {
                let snap = rpc!(p, "Snapshot", deadline, c.snapshot(pb::SnapshotRequest { particles: write_vtk }))?;
                sum.fluid_snapshots += 1;
                for (k, &i) in fluid_probe_idx.iter().enumerate() {
                    row[i] = snap.probe_values.get(k).copied().unwrap_or(f64::NAN);
                }
                if let Some(vtk) = vtk.as_mut().filter(|_| write_vtk) {
                    let f = format!("{name}_fluid_{n_out:05}.vtu");
                    let path = out.join(&f);
                    vtk.write(move || {
                        let nf = snap.fluid_count as usize;
                        let kind: Vec<f64> = (0..snap.x.len()).map(|i| if i < nf { 0.0 } else { 1.0 }).collect();
                        write_vtu(&path, vtk_format, &snap.x, &snap.y, &[("pressure", &snap.pressure), ("density", &snap.density), ("wall", &kind)], &[("velocity", &snap.vx, &snap.vy)])
                            .map_err(|e| format!("{}: {e}", path.display()))
                    })?;
                    pvd_f.push(t, &f);
                }
            }
            let solid_values = probed_at(&mut solid_probed, t, solid_probe_idx.len()).filter(|_| !write_vtk);
            if let Some(v) = &solid_values {
                for (k, &i) in solid_probe_idx.iter().enumerate() {
                    row[i] = v[k];
                }
            } else if let Some((p, c)) = s.solid.as_mut() {
                let snap = rpc!(p, "Snapshot", deadline, c.snapshot(pb::SnapshotRequest { particles: write_vtk }))?;
                sum.solid_snapshots += 1;
                for (k, &i) in solid_probe_idx.iter().enumerate() {
                    row[i] = snap.probe_values.get(k).copied().unwrap_or(f64::NAN);
                }
                if let Some(vtk) = vtk.as_mut().filter(|_| write_vtk) {
                    let f = format!("{name}_solid_{n_out:05}.vtu");
                    let path = out.join(&f);
                    vtk.write(move || {
                        let cl: Vec<f64> = snap.clamped.iter().map(|&c| c as f64).collect();
                        write_vtu(
                            &path,
                            vtk_format,
                            &snap.x,
                            &snap.y,
                            &[("sigma_yy", &snap.sigma_yy), ("von_mises", &snap.von_mises), ("clamped", &cl)],
                            &[("displacement", &snap.ux, &snap.uy), ("velocity", &snap.vx, &snap.vy)],
                        )
                        .map_err(|e| format!("{}: {e}", path.display()))
                    })?;
                    pvd_s.push(t, &f);
                }
            }
            if write_vtk {
                n_out += 1;
                next_out += out_dt;
            }
            for (k, p) in probes.iter().enumerate() {
                row[k] = (row[k] - p.offset) * p.scale;
                series[k].push(row[k]);
            }
            times.push(t);
            if let Some(c) = csv.as_mut() {
                c.row(t, &row).map_err(|e| e.to_string())?;
            }
            while next_probe <= t + 1e-12 {
                next_probe += probe_dt;
            }
            while next_out <= t + 1e-12 {
                next_out += out_dt;
            }
        }
        if t >= end - 1e-12 || stopped.is_some() {
            break;
        }
        let target = next_probe.min(next_out).min(end);

        if coupled {
            // Eq. 24: dt = min of the stable steps (or the fluid's, when the solid
            // sub-cycles). Multi-rate option: k fluid steps per exchange (fewer
            // if the solid does not sub-cycle and its step is shorter), taken
            // 0.5 % short so that the fluid's step, shrinking a little as it
            // speeds up, still fits k times.
            let k = case.coupling.fluid_substeps;
            let mut dt = if k == 1 {
                if case.coupling.subcycle {
                    fluid_dt
                } else {
                    fluid_dt.min(solid_dt)
                }
            } else {
                let m = if case.coupling.subcycle { k } else { ((solid_dt / fluid_dt).floor() as u32).clamp(1, k) };
                let span = 0.995 * fluid_dt * m as f64;
                if case.coupling.subcycle {
                    span
                } else {
                    span.min(solid_dt)
                }
            };
            if t + dt > target - 1e-12 * target.max(1.0) {
                dt = target - t;
            } else if t + 2.0 * dt > target {
                dt = 0.5 * (target - t);
            }
            // The step ends at the next probe or output time: ask for the probes there.
            let probes_at_end = t + dt >= target - 1e-12 * target.max(1.0);
            let logging = step.is_multiple_of(log_every);
            if let Some(l) = log.as_mut().filter(|_| logging) {
                l.write(Topic::Step, t, &pb::StepHeader { step, t, dt });
                l.write_encoded(Topic::SolidToFluid, t, kin.clone());
            }
            let (fp, _) = s.fluid.as_mut().unwrap();
            let fc = fluid_adv.as_mut().unwrap();
            let req = wire::FluidAdvanceRequest { t, dt, solid: Some(kin.clone()), probes: probes_at_end };
            let rpc0 = Instant::now();
            let adv: wire::FluidAdvanceResponse = tokio::select! {
                r = async { match fluid_stream.as_mut() {
                    Some(l) => rpc!(fp, "Advance", deadline, l.call(req)),
                    None => rpc!(fp, "Advance", deadline, fc.advance(req)),
                } } => r?,
                _ = &mut ctrl_c => { stopped = Some("interrupted (Ctrl-C)".into()); break; }
            };
            sum.fluid_advance_rpc += rpc0.elapsed().as_secs_f64();
            fluid_probed = adv.probes.filter(|_| probes_at_end).map(|p| (t + dt, p.values));
            let loads = adv.loads.unwrap_or_default();
            fluid_dt = adv.stable_dt;
            let fst = adv.stats.unwrap_or_default();
            sum.fluid_substeps += fst.substeps;
            sum.fluid_compute += fst.compute_seconds;
            sum.note_escapes(&fst);
            if let Some(l) = log.as_mut().filter(|_| logging) {
                l.write_encoded(Topic::FluidToSolid, t + dt, loads.clone());
                l.write(Topic::FluidStats, t + dt, &fst);
            }
            if let Some(b) = &fst.first_penetration {
                if sum.penetration_steps == 0 {
                    eprintln!("warning: step {step}, t = {:.6} s: {} (counted, not stopped: coupling.penetration_warn_only)", b.time, b.reason);
                }
                sum.penetration_steps += 1;
            }
            if let Some(b) = fst.blow_up {
                stopped = Some(blow_up_message("fluid-server", &b));
                continue;
            }
            let (sp, _) = s.solid.as_mut().unwrap();
            let sc = solid_adv.as_mut().unwrap();
            let req = wire::SolidAdvanceRequest { t, dt, loads: Some(loads), probes: probes_at_end };
            let rpc0 = Instant::now();
            let adv: wire::SolidAdvanceResponse = match solid_stream.as_mut() {
                Some(l) => rpc!(sp, "Advance", deadline, l.call(req)),
                None => rpc!(sp, "Advance", deadline, sc.advance(req)),
            }?;
            sum.solid_advance_rpc += rpc0.elapsed().as_secs_f64();
            solid_probed = adv.probes.filter(|_| probes_at_end).map(|p| (t + dt, p.values));
            kin = adv.kinematics.unwrap_or_default();
            solid_dt = adv.stable_dt;
            let sst = adv.stats.unwrap_or_default();
            sum.solid_substeps += sst.substeps;
            sum.solid_compute += sst.compute_seconds;
            if let Some(l) = log.as_mut().filter(|_| logging) {
                l.write(Topic::SolidStats, t + dt, &sst);
            }
            if let Some(b) = sst.blow_up {
                stopped = Some(blow_up_message("solid-server", &b));
            }
            t += dt;
            if (target - t).abs() < 1e-12 * target.max(1.0) {
                t = target;
            }
            step += 1;
        } else {
            // One solver: stride to the next output time in one call.
            let dt = target - t;
            if let Some(l) = log.as_mut() {
                l.write(Topic::Step, t, &pb::StepHeader { step, t, dt });
            }
            let stats = if let Some((p, c)) = s.fluid.as_mut() {
                let req = pb::FluidAdvanceRequest { t, dt, solid: None, probes: true };
                let adv = tokio::select! {
                    r = async { rpc!(p, "Advance", deadline, c.advance(req)) } => r?,
                    _ = &mut ctrl_c => { stopped = Some("interrupted (Ctrl-C)".into()); break; }
                };
                fluid_probed = adv.probes.map(|p| (target, p.values));
                let st = adv.stats.unwrap_or_default();
                sum.fluid_substeps += st.substeps;
                sum.fluid_compute += st.compute_seconds;
                sum.note_escapes(&st);
                if let Some(l) = log.as_mut() {
                    l.write(Topic::FluidStats, t + dt, &st);
                }
                st
            } else {
                let (p, c) = s.solid.as_mut().unwrap();
                let req = pb::SolidAdvanceRequest { t, dt, loads: None, probes: true };
                let adv = tokio::select! {
                    r = async { rpc!(p, "Advance", deadline, c.advance(req)) } => r?,
                    _ = &mut ctrl_c => { stopped = Some("interrupted (Ctrl-C)".into()); break; }
                };
                solid_probed = adv.probes.map(|p| (target, p.values));
                let st = adv.stats.unwrap_or_default();
                sum.solid_substeps += st.substeps;
                sum.solid_compute += st.compute_seconds;
                if let Some(l) = log.as_mut() {
                    l.write(Topic::SolidStats, t + dt, &st);
                }
                st
            };
            if let Some(b) = stats.blow_up {
                let who = if s.fluid.is_some() { "fluid-server" } else { "solid-server" };
                stopped = Some(blow_up_message(who, &b));
            }
            t = target;
            step += 1;
        }
        pb_bar.set_position((t * 1e6) as u64);
        let el = step_wall0.elapsed().as_secs_f64().max(1e-9);
        pb_bar.set_message(format!("{t:.4} s, {:.0} steps/s", (sum.fluid_substeps.max(sum.solid_substeps)) as f64 / el));
    }
    pb_bar.finish_and_clear();
    sum.loop_seconds = step_wall0.elapsed().as_secs_f64();
    sum.coupled_steps = step;
    if let Some(mut l) = log.take() {
        sum.log_bytes = l.bytes_queued;
        let w = l.finish()?;
        (sum.log_messages, sum.log_writer_cpu) = (w.messages, w.writer_cpu_seconds);
    }
    if let Some(mut vtk) = vtk.take() {
        vtk.finish()?;
        if s.fluid.is_some() {
            pvd_f.write(&out.join(format!("{name}_fluid.pvd"))).map_err(|e| e.to_string())?;
        }
        if s.solid.is_some() {
            pvd_s.write(&out.join(format!("{name}_solid.pvd"))).map_err(|e| e.to_string())?;
        }
    }
    sum.coordinator_cpu = own_cpu0.zip(crate::hostcpu::process_cpu_seconds()).map(|(a, b)| b - a);
    // Comparisons and plots against the references (and analytical values) the case names.
    for (k, p) in probes.iter().enumerate() {
        let ts: Vec<f64> = times.iter().map(|t| t * p.time_scale).collect();
        let mut refs = Vec::new();
        for r in &p.reference {
            let pts = read_reference(lc.dir(), r)?;
            let label = r.label.clone().unwrap_or_else(|| r.file.clone());
            if let Some(c) = compare(&p.name, &label, &ts, &series[k], &pts) {
                sum.comparisons.push(c);
            }
            refs.push((label, pts));
        }
        let checked = p.band.and_then(|tol| {
            let curves: Vec<&[(f64, f64)]> = refs.iter().map(|(_, pts)| pts.as_slice()).collect();
            band(&p.name, &ts, &series[k], &curves, tol)
        });
        if !refs.is_empty() || p.expect.is_some() {
            if let Err(e) =
                plot(&out.join(format!("{name}_{}.png", p.name)), &format!("{name}: {}", p.name), &format!("{} [{}]", p.kind, unit(&p.kind)), &ts, &series[k], &refs, checked.as_ref(), p.expect)
            {
                eprintln!("warning: plot of {} skipped: {e}", p.name);
            }
        }
        sum.bands.extend(checked);
    }
    sum.probe_csv = csv.map(|c| c.path);
    sum.probe_names = probes.iter().map(|p| p.name.clone()).collect();
    sum.probe_series = series;
    sum.probe_times = times;
    sum.wall_seconds = wall0.elapsed().as_secs_f64();
    sum.host = host0.zip(crate::hostcpu::read()).and_then(|(a, b)| crate::hostcpu::share(&a, &b));
    sum.blow_up = stopped;
    Ok(sum)
}

fn unit(kind: &str) -> &'static str {
    match kind {
        "pressure" | "stress_yy" | "von_mises" => "Pa",
        "fluid_force_x" | "fluid_force_y" => "N/m",
        "fluid_moment" => "N m/m",
        _ => "m",
    }
}
