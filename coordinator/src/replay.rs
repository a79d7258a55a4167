//! `cosim replay LOG.mcap --solver fluid|solid`: re-drive one solver alone from
//! a run log (its configuration, each step's t and dt and the partner's data it
//! received) and check that it reproduces the logged exchanges bit for bit:
//! the same bytes, as both are encoded by the solver from the same values.

use crate::participant::{Participant, Role};
use crate::sinks::mcap::Topic;
use crate::sinks::summary::BlowUp;
use crate::wire::AdvanceRequest;
use bytes::Bytes;
use cosim_proto as pb;
use prost::Message;
use std::path::Path;
use std::time::Duration;

#[derive(Default)]
struct Step {
    header: pb::StepHeader,
    /// The exchanged messages as logged (as the solver that sent them encoded them).
    kin: Option<Bytes>,
    loads: Option<Bytes>,
    fluid_stats: Option<pb::StepStats>,
    solid_stats: Option<pb::StepStats>,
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
    pub blow_up: Option<BlowUp>,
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
                t if t == Topic::SolidToFluid.name() => s.kin = Some(Bytes::from(d)),
                t if t == Topic::FluidToSolid.name() => s.loads = Some(Bytes::from(d)),
                t if t == Topic::FluidStats.name() => s.fluid_stats = Some(self.decode(t, &d)?),
                t if t == Topic::SolidStats.name() => s.solid_stats = Some(self.decode(t, &d)?),
                _ => {}
            }
        }
        Ok(Some(s))
    }
}

/// Which solver `cosim replay` re-drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    Fluid,
    Solid,
}

impl Which {
    pub fn role(self) -> Role {
        match self {
            Which::Fluid => Role::Fluid,
            Which::Solid => Role::Solid,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Which::Fluid => "fluid",
            Which::Solid => "solid",
        }
    }
}

/// Configures the replayed solver as the log says the run did.
async fn configure(p: &mut Participant, config: pb::RunConfig) -> Result<(), String> {
    let missing = |what: &str| format!("the log has no {what} configuration");
    match p.role {
        Role::Fluid => p.call::<_, pb::FluidConfigureResponse>("Configure", config.fluid.ok_or_else(|| missing("fluid"))?).await.map(|_| ()),
        Role::Solid => p.call::<_, pb::SolidConfigureResponse>("Configure", config.solid.ok_or_else(|| missing("solid"))?).await.map(|_| ()),
    }
}

/// Re-drives `which` from the log and checks every answer against it: what
/// it sent its partner (the fluid's loads at step n; the solid's kinematics,
/// which the fluid received at n + 1) and its statistics.
pub async fn replay(log: &Path, which: Which) -> Result<Replayed, String> {
    let role = which.role();
    let mut steps = LogSteps::open(log)?;
    let config = steps.config()?;
    let mut p = Participant::start(role, None, Duration::from_secs(600)).await?;
    let result = async {
        configure(&mut p, config).await?;
        let (mut checked, mut blow_up) = (0, None);
        let mut next = steps.next_step()?;
        while let Some(s) = next {
            next = steps.next_step()?;
            let (input, expected, logged) = match role {
                Role::Fluid => (s.kin, s.loads, s.fluid_stats),
                Role::Solid => (s.loads, next.as_ref().and_then(|n| n.kin.clone()), s.solid_stats),
            };
            // No statistics: the run did not drive this solver in this step (the fluid blew up).
            let Some(logged) = logged else { continue };
            let r = p.advance(AdvanceRequest { t: s.header.t, dt: s.header.dt, partner: input, probes: false }).await?;
            let differs = |what: &str| format!("step {} (t = {}): replayed {} {what} differ from the log", s.header.step, s.header.t, which.name());
            if expected.is_some_and(|e| Some(e) != r.partner) {
                return Err(differs(if role == Role::Fluid { "loads" } else { "kinematics" }));
            }
            if !stats_equal(&logged, &r.stats.unwrap_or_default()) {
                return Err(differs("statistics"));
            }
            blow_up = blow_up.or(logged.blow_up.as_ref().map(|b| BlowUp::new(p.name(), b)));
            checked += 1;
        }
        Ok(Replayed { steps: checked, blow_up })
    }
    .await;
    p.shutdown().await;
    result
}
