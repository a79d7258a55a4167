//! `cosim replay LOG.mcap --solver fluid|solid`: re-drive one solver alone from
//! a run log (its configuration, each step's t and dt and the partner's data it
//! received) and check that it reproduces the logged exchanges bit for bit.

use crate::launch::{builtin_command, launch};
use crate::log::Topic;
use crate::run::blow_up_message;
use cosim_proto as pb;
use prost::Message;
use std::path::Path;
use std::time::Duration;

#[derive(Default)]
struct Step {
    header: pb::StepHeader,
    kin: Option<pb::SolidKinematics>,
    loads: Option<pb::FluidLoads>,
    fluid_stats: Option<pb::StepStats>,
    solid_stats: Option<pb::StepStats>,
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn kin_equal(a: &pb::SolidKinematics, b: &pb::SolidKinematics) -> bool {
    same_bits(&a.x, &b.x)
        && same_bits(&a.y, &b.y)
        && same_bits(&a.vx, &b.vx)
        && same_bits(&a.vy, &b.vy)
        && same_bits(&a.ax, &b.ax)
        && same_bits(&a.ay, &b.ay)
        && same_bits(&a.volume, &b.volume)
        && same_bits(&a.segment_length, &b.segment_length)
}

fn loads_equal(a: &pb::FluidLoads, b: &pb::FluidLoads) -> bool {
    same_bits(&a.pressure, &b.pressure) && same_bits(&a.force_x, &b.force_x) && same_bits(&a.force_y, &b.force_y)
}

/// The logged statistics a replay must reproduce: energy, momentum, substeps
/// and the blow-up, penetration and escape reports (not the timings).
fn stats_equal(a: &pb::StepStats, b: &pb::StepStats) -> bool {
    a.kinetic_energy.to_bits() == b.kinetic_energy.to_bits()
        && a.momentum_x.to_bits() == b.momentum_x.to_bits()
        && a.momentum_y.to_bits() == b.momentum_y.to_bits()
        && a.substeps == b.substeps
        && a.blow_up == b.blow_up
        && a.first_penetration == b.first_penetration
        && a.first_escape == b.first_escape
}

/// What a replay found: the steps it re-drove and checked, and the blow-up
/// the log ends in (the replayed solver reported the same), if the run
/// stopped on one.
pub struct Replayed {
    pub steps: u64,
    pub blow_up: Option<String>,
}

/// The log read as its steps, one at a time: a step is complete when the next
/// step's header (or the end of the file) is read, so memory holds one step,
/// not the run (`mcap::io::MessageReader` reads the file chunk by chunk).
struct LogSteps<R: std::io::Read> {
    path: String,
    msgs: mcap::io::MessageReader<R>,
    config: Option<pb::RunConfig>,
    /// The header of the next step, read ahead.
    header: Option<pb::StepHeader>,
    last_step: Option<u64>,
}

impl LogSteps<std::io::BufReader<std::fs::File>> {
    fn open(log: &Path) -> Result<Self, String> {
        let f = std::fs::File::open(log).map_err(|e| format!("{}: {e}", log.display()))?;
        Ok(LogSteps { path: log.display().to_string(), msgs: mcap::io::MessageReader::new(std::io::BufReader::with_capacity(1 << 20, f)), config: None, header: None, last_step: None })
    }
}

impl<R: std::io::Read> LogSteps<R> {
    /// The next message as (topic, data), or None at the end of the file.
    fn next_message(&mut self) -> Result<Option<(String, Vec<u8>)>, String> {
        match self.msgs.next() {
            None => Ok(None),
            Some(m) => {
                let m = m.map_err(|e| format!("{}: {e}", self.path))?;
                Ok(Some((m.channel.topic.clone(), m.data.into_owned())))
            }
        }
    }

    fn decode<M: Message + Default>(&self, topic: &str, d: &[u8]) -> Result<M, String> {
        M::decode(d).map_err(|e| format!("{}: {topic}: {e}", self.path))
    }

    /// Reads the messages before the first step: the run's configuration.
    fn config(&mut self) -> Result<pb::RunConfig, String> {
        while self.header.is_none() {
            let Some((topic, d)) = self.next_message()? else { break };
            if topic == Topic::Config.name() {
                self.config = Some(self.decode(&topic, &d)?);
            } else if topic == Topic::Step.name() {
                self.header = Some(self.decode(&topic, &d)?);
            }
        }
        self.config.clone().ok_or_else(|| format!("{}: no /config message before the first step", self.path))
    }

    /// The next step with the data logged for it, or None after the last.
    fn next_step(&mut self) -> Result<Option<Step>, String> {
        let Some(header) = self.header.take() else { return Ok(None) };
        if let Some(last) = self.last_step {
            if header.step != last + 1 {
                return Err(format!("{}: steps {last} -> {}: the run logged every N-th step; replay needs run.log_every = 1", self.path, header.step));
            }
        }
        self.last_step = Some(header.step);
        let mut s = Step { header, ..Default::default() };
        while let Some((topic, d)) = self.next_message()? {
            match topic.as_str() {
                t if t == Topic::Step.name() => {
                    self.header = Some(self.decode(t, &d)?);
                    break;
                }
                t if t == Topic::SolidToFluid.name() => s.kin = Some(self.decode(t, &d)?),
                t if t == Topic::FluidToSolid.name() => s.loads = Some(self.decode(t, &d)?),
                t if t == Topic::FluidStats.name() => s.fluid_stats = Some(self.decode(t, &d)?),
                t if t == Topic::SolidStats.name() => s.solid_stats = Some(self.decode(t, &d)?),
                _ => {}
            }
        }
        Ok(Some(s))
    }
}

/// The blow-up a logged step reports, as `cosim run` printed it.
fn blow_up_of(who: &str, st: &pb::StepStats) -> Option<String> {
    st.blow_up.as_ref().map(|b| blow_up_message(who, b))
}

/// Re-drives `solver` from the log and checks every answer against it.
pub async fn replay(log: &Path, solver: &str) -> Result<Replayed, String> {
    if solver != "fluid" && solver != "solid" {
        return Err(format!("--solver must be fluid or solid, not {solver:?}"));
    }
    let mut steps = LogSteps::open(log)?;
    let config = steps.config()?;
    let deadline = Duration::from_secs(600);
    let mut checked = 0;
    let mut blow_up = None;
    match solver {
        "fluid" => {
            let cfg = config.fluid.ok_or("the log has no fluid configuration")?;
            let mut p = launch("fluid-server", &builtin_command("fluid-server"), "cosim.v1.FluidSolver").await.map_err(|e| e.to_string())?;
            let mut c = pb::fluid_solver_client::FluidSolverClient::new(p.channel.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
            c.configure(cfg).await.map_err(|e| p.explain("Configure", &e))?;
            while let Some(s) = steps.next_step()? {
                let req = pb::FluidAdvanceRequest { t: s.header.t, dt: s.header.dt, solid: s.kin, probes: false };
                let r = tokio::time::timeout(deadline, c.advance(req)).await.map_err(|_| "Advance deadline".to_string())?.map_err(|e| p.explain("Advance", &e))?.into_inner();
                if let Some(l) = &s.loads {
                    if !loads_equal(l, &r.loads.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed fluid loads differ from the log", s.header.step, s.header.t));
                    }
                }
                if let Some(st) = &s.fluid_stats {
                    if !stats_equal(st, &r.stats.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed fluid statistics differ from the log", s.header.step, s.header.t));
                    }
                    blow_up = blow_up.or(blow_up_of("fluid-server", st));
                }
                checked += 1;
            }
            let _ = c.shutdown(pb::ShutdownRequest {}).await;
            p.stop().await;
        }
        _ => {
            let cfg = config.solid.ok_or("the log has no solid configuration")?;
            let mut p = launch("solid-server", &builtin_command("solid-server"), "cosim.v1.SolidSolver").await.map_err(|e| e.to_string())?;
            let mut c = pb::solid_solver_client::SolidSolverClient::new(p.channel.clone()).max_decoding_message_size(pb::MAX_MESSAGE_BYTES).max_encoding_message_size(pb::MAX_MESSAGE_BYTES);
            c.configure(cfg).await.map_err(|e| p.explain("Configure", &e))?;
            let mut next = steps.next_step()?;
            while let Some(s) = next {
                // What the solid returns at step n is what the fluid received at n + 1.
                next = steps.next_step()?;
                let (Some(loads), true) = (s.loads, s.solid_stats.is_some()) else {
                    // The fluid blew up in this step: the run did not drive the solid.
                    continue;
                };
                let req = pb::SolidAdvanceRequest { t: s.header.t, dt: s.header.dt, loads: Some(loads), probes: false };
                let r = tokio::time::timeout(deadline, c.advance(req)).await.map_err(|_| "Advance deadline".to_string())?.map_err(|e| p.explain("Advance", &e))?.into_inner();
                if let Some(kin) = next.as_ref().and_then(|n| n.kin.as_ref()) {
                    if !kin_equal(kin, &r.kinematics.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed solid kinematics differ from the log", s.header.step, s.header.t));
                    }
                }
                if let Some(st) = &s.solid_stats {
                    if !stats_equal(st, &r.stats.clone().unwrap_or_default()) {
                        return Err(format!("step {} (t = {}): replayed solid statistics differ from the log", s.header.step, s.header.t));
                    }
                    blow_up = blow_up.or(blow_up_of("solid-server", st));
                }
                checked += 1;
            }
            let _ = c.shutdown(pb::ShutdownRequest {}).await;
            p.stop().await;
        }
    }
    Ok(Replayed { steps: checked, blow_up })
}
