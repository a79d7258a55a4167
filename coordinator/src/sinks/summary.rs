//! What a run reports, kept as it runs and written as `summary.json` beside
//! its outputs (also when it stops on a blow-up, an interruption or an
//! error): `cosim sweep` and the tests read it, not the printed text.

use super::compare::{BandCheck, Comparison};
use crate::hostcpu::HostShare;
use crate::participant::Role;
use cosim_proto as pb;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How a run ended.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Exit {
    /// Ran to `run.end_time`.
    #[default]
    Completed,
    /// A solver reported a blow-up (`blow_up`).
    BlowUp,
    /// Ctrl-C or SIGTERM.
    Interrupted,
    /// A solver failed, died or missed its deadline, or an output could not be written (`error`).
    Error,
    /// A solver refused the case at Configure (`error`, INVALID_ARGUMENT): a bad case.
    Refused,
}

/// A solver's blow-up report, as the run stopped on it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BlowUp {
    pub solver: String,
    pub step: u64,
    pub time: f64,
    pub particle: u64,
    pub reason: String,
}

impl BlowUp {
    pub fn new(solver: &str, b: &pb::BlowUp) -> Self {
        BlowUp { solver: solver.into(), step: b.step, time: b.time, particle: b.particle, reason: b.reason.clone() }
    }
}

/// How a run (and `cosim replay`) tells a blow-up: the server, its step and
/// time, and its reason.
impl std::fmt::Display for BlowUp {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(f, "blow-up in {} at step {}, t = {:.6} s: {}", self.solver, self.step, self.time, self.reason)
    }
}

/// One error measure of a probe against a reference or an analytical value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeError {
    /// e.g. "tip_uy period err vs 0.254", "ux rms/peak vs experiment".
    pub measure: String,
    /// Relative (a fraction, not per cent).
    pub value: f64,
}

/// What one solver did over a run.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct SolverReport {
    /// Its particles (the fluid's without its walls).
    pub particles: u64,
    /// The fluid's wall (dummy) particles.
    pub walls: u64,
    /// Its own steps (a solver may take several per coupling step).
    pub substeps: u64,
    /// The compute time it reported, s.
    pub compute_seconds: f64,
    /// Wall time of its Advance round trips as the coordinator sees them
    /// (compute plus transport, encoding and the server's hand-over), s.
    pub advance_rpc_seconds: f64,
    /// Advance went over its lockstep stream, not unary calls.
    pub streamed: bool,
    /// Snapshot calls at probe and output times (a probe time whose values
    /// came with the Advance answer needs none; VTK outputs always do).
    pub snapshots: u64,
    /// The largest particle speed any step ended with, m/s, and the sound
    /// speed its Configure answered (`cosim stress` holds one to the other).
    #[serde(default)]
    pub peak_speed: f64,
    #[serde(default)]
    pub sound_speed: f64,
}

/// The MCAP log's size and cost.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct LogReport {
    pub messages: u64,
    pub bytes: u64,
    /// The writer thread's CPU time, s (off the loop, on the machine's cores).
    pub writer_cpu_seconds: Option<f64>,
}

/// What the coupling steps did.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct Steps {
    /// Coupled steps (exchanges), or strides of a one-solver run.
    pub coupled: u64,
    /// Solid particles sent to the fluid each exchange (the coupling set:
    /// within the fluid kernel's reach of the body's surface).
    pub coupling_particles: u64,
    /// Steps that ended with a fluid particle inside the solid (warn-only mode).
    pub penetrations: u64,
    /// Fluid particles removed for leaving the domain (`fluid.remove_escaped`), and their mass, kg/m.
    pub escaped: u64,
    pub escaped_mass: f64,
    /// The implicit scheme's sub-iterations (`coupling.scheme = "implicit"`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub implicit: Option<Iterations>,
}

/// Takes per coupling step under the implicit scheme.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct Iterations {
    /// Takes of all steps (each one fluid and one solid Advance).
    pub takes: u64,
    /// Steps accepted.
    pub steps: u64,
    pub mean: f64,
    pub max: u32,
    /// Steps accepted at `max_iterations` without converging.
    pub not_converged: u64,
}

impl Iterations {
    pub fn record(&mut self, takes: u32, converged: bool) {
        self.takes += takes as u64;
        self.steps += 1;
        self.max = self.max.max(takes);
        self.not_converged += u64::from(!converged);
        self.mean = self.takes as f64 / self.steps as f64;
    }
}

/// Where the time went.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct Timing {
    pub wall_seconds: f64,
    /// Wall time of the stepping loop alone (no launch, configure, shutdown).
    pub loop_seconds: f64,
    /// The loop's time outside the solvers' own compute (RPCs, encoding,
    /// logging, probe snapshots and output files), s, and its share of the loop.
    pub coordination_seconds: f64,
    pub coordination_share: f64,
    /// CPU time of `cosim` itself (the loop, the log's and the VTK writer's
    /// threads) from the loop's start to its log and files written, s.
    pub coordinator_cpu: Option<f64>,
    /// The machine's CPU shares over the run (busy, stolen by the hypervisor).
    pub host: Option<HostShare>,
}

/// The probes against their references and targets.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct ProbeReport {
    pub csv: Option<PathBuf>,
    pub names: Vec<String>,
    pub comparisons: Vec<Comparison>,
    /// Probes with a `band`: where they lie against their references' band.
    pub bands: Vec<BandCheck>,
    /// Every probe's errors against its references and its analytical targets.
    pub errors: Vec<ProbeError>,
    /// The probe rows (also in the probe CSV; not in summary.json).
    #[serde(skip)]
    pub times: Vec<f64>,
    #[serde(skip)]
    pub series: Vec<Vec<f64>>,
}

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct RunSummary {
    pub case: String,
    pub exit: Exit,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blow_up: Option<BlowUp>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The signal that stopped the run (SIGINT, SIGTERM or SIGHUP).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub signal: Option<String>,
    pub fluid: SolverReport,
    pub solid: SolverReport,
    pub steps: Steps,
    pub timing: Timing,
    pub log: LogReport,
    pub probes: ProbeReport,
    /// Checkpoints written (`run.checkpoint_interval`).
    #[serde(default)]
    pub checkpoints: CheckpointReport,
    /// The checkpoint a resumed run went on from (`cosim run --resume`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resumed_from: Option<Resumed>,
}

/// The checkpoints a run wrote and what they cost.
#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct CheckpointReport {
    pub written: u64,
    /// Wall time of all of them (SaveState calls and the file), s.
    pub seconds: f64,
    /// The last one's size.
    pub bytes: u64,
}

/// Where a resumed run took over.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resumed {
    pub step: u64,
    pub t: f64,
}

impl RunSummary {
    /// Sets the loop's time and its coordination share. The solvers run one
    /// after the other in the coupled loop, so their compute times add.
    pub fn set_loop_time(&mut self, loop_seconds: f64) {
        let t = &mut self.timing;
        t.loop_seconds = loop_seconds;
        t.coordination_seconds = (loop_seconds - self.fluid.compute_seconds - self.solid.compute_seconds).max(0.0);
        t.coordination_share = t.coordination_seconds / loop_seconds.max(1e-9);
    }

    /// Particle-steps per second of wall time, both solvers.
    pub fn particle_steps_per_second(&self) -> f64 {
        [&self.fluid, &self.solid].iter().map(|s| s.particles as f64 * s.substeps as f64).sum::<f64>() / self.timing.wall_seconds.max(1e-9)
    }

    /// Adds one Advance answer of `role` (its substeps, compute and round
    /// trip); the fluid's escapes are counted, the first one warned of.
    pub fn record(&mut self, role: Role, st: &pb::StepStats, rpc_seconds: f64) {
        let s = self.solver_mut(role);
        s.substeps += st.substeps;
        s.compute_seconds += st.compute_seconds;
        s.advance_rpc_seconds += rpc_seconds;
        s.peak_speed = s.peak_speed.max(st.v_max);
        if role == Role::Fluid {
            if let (Some(b), 0) = (&st.first_escape, self.steps.escaped) {
                eprintln!("warning: step {}, t = {:.6} s: {} (further removals counted)", b.step, b.time, b.reason);
            }
            self.steps.escaped += st.escaped;
            self.steps.escaped_mass = st.escaped_mass;
        }
    }

    pub fn solver_mut(&mut self, role: Role) -> &mut SolverReport {
        match role {
            Role::Fluid => &mut self.fluid,
            Role::Solid => &mut self.solid,
        }
    }

    /// Counts a step that ended with fluid inside the solid (warn-only
    /// mode); warns of the first.
    pub fn note_penetration(&mut self, step: u64, st: &pb::StepStats) {
        if let Some(b) = &st.first_penetration {
            if self.steps.penetrations == 0 {
                eprintln!("warning: step {step}, t = {:.6} s: {} (counted, not stopped: coupling.penetration_warn_only)", b.time, b.reason);
            }
            self.steps.penetrations += 1;
        }
    }

    /// A probe's column by name (in a summary kept by the run, not one read
    /// from summary.json, which leaves the rows to the probe CSV).
    pub fn probe(&self, name: &str) -> Option<&[f64]> {
        self.probes.names.iter().position(|n| n == name).and_then(|k| self.probes.series.get(k)).map(Vec::as_slice)
    }

    /// One error measure by its name.
    pub fn probe_error(&self, measure: &str) -> Option<f64> {
        self.probes.errors.iter().find(|e| e.measure == measure).map(|e| e.value)
    }

    pub fn write(&self, out: &Path) -> Result<(), String> {
        let path = out.join("summary.json");
        let text = serde_json::to_string_pretty(self).map_err(|e| format!("{}: {e}", path.display()))?;
        crate::files::write(&path, text)
    }

    pub fn read(out: &Path) -> Result<RunSummary, String> {
        let path = out.join("summary.json");
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}
