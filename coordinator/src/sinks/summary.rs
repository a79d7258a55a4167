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

#[derive(Debug, Default, Clone, Serialize, Deserialize)]
pub struct RunSummary {
    pub case: String,
    pub exit: Exit,
    pub blow_up: Option<BlowUp>,
    pub error: Option<String>,
    pub fluid_particles: u64,
    pub wall_particles: u64,
    pub solid_particles: u64,
    /// Solid particles sent to the fluid each exchange (the coupling set:
    /// within the fluid kernel's reach of the body's surface).
    pub coupling_particles: u64,
    /// Coupled steps (exchanges), or strides of a one-solver run.
    pub coupled_steps: u64,
    pub fluid_substeps: u64,
    pub solid_substeps: u64,
    pub wall_seconds: f64,
    /// Wall time of the stepping loop alone (no launch, configure, shutdown).
    pub loop_seconds: f64,
    pub fluid_compute: f64,
    pub solid_compute: f64,
    /// Wall time of the loop's Advance round trips as the coordinator sees
    /// them (compute plus transport, encoding and the server's hand-over), s.
    pub fluid_advance_rpc: f64,
    pub solid_advance_rpc: f64,
    pub fluid_streamed: bool,
    pub solid_streamed: bool,
    /// Snapshot calls at probe and output times (a probe time whose values
    /// came with the Advance answer needs none; VTK outputs always do).
    pub fluid_snapshots: u64,
    pub solid_snapshots: u64,
    pub log_bytes: u64,
    pub log_messages: u64,
    /// The MCAP writer thread's CPU time, s (off the loop, on the machine's cores).
    pub log_writer_cpu: Option<f64>,
    /// CPU time of `cosim` itself (the loop, the log's and the VTK writer's
    /// threads) from the loop's start to its log and files written, s.
    pub coordinator_cpu: Option<f64>,
    /// The machine's CPU shares over the run (busy, stolen by the hypervisor).
    pub host: Option<HostShare>,
    /// Coupled steps that ended with a fluid particle inside the solid (warn-only mode).
    pub penetration_steps: u64,
    /// Fluid particles removed for leaving the domain (`fluid.remove_escaped`), and their mass, kg/m.
    pub escaped: u64,
    pub escaped_mass: f64,
    pub comparisons: Vec<Comparison>,
    /// Probes with a `band`: where they lie against their references' band.
    pub bands: Vec<BandCheck>,
    /// Every probe's errors against its references and its analytical targets.
    pub probe_errors: Vec<ProbeError>,
    pub probe_csv: Option<PathBuf>,
    pub probe_names: Vec<String>,
    /// The probe rows (also in the probe CSV; not in summary.json).
    #[serde(skip)]
    pub probe_times: Vec<f64>,
    #[serde(skip)]
    pub probe_series: Vec<Vec<f64>>,
}

impl RunSummary {
    /// Time of the stepping loop outside the solvers' own compute (RPCs,
    /// encoding, logging, probe snapshots and output files), s. The solvers
    /// run one after the other in the coupled loop, so their compute times add.
    pub fn coordination_seconds(&self) -> f64 {
        (self.loop_seconds - self.fluid_compute - self.solid_compute).max(0.0)
    }

    /// Share of the stepping loop that is coordination.
    pub fn coordination_share(&self) -> f64 {
        self.coordination_seconds() / self.loop_seconds.max(1e-9)
    }

    /// Particle-steps per second of wall time, both solvers.
    pub fn particle_steps_per_second(&self) -> f64 {
        (self.fluid_particles as f64 * self.fluid_substeps as f64 + self.solid_particles as f64 * self.solid_substeps as f64) / self.wall_seconds.max(1e-9)
    }

    /// Adds one Advance answer of `role` (its substeps, compute and round
    /// trip); the fluid's escapes are counted, the first one warned of.
    pub fn record(&mut self, role: Role, st: &pb::StepStats, rpc_seconds: f64) {
        match role {
            Role::Fluid => {
                self.fluid_substeps += st.substeps;
                self.fluid_compute += st.compute_seconds;
                self.fluid_advance_rpc += rpc_seconds;
                if let (Some(b), 0) = (&st.first_escape, self.escaped) {
                    eprintln!("warning: step {}, t = {:.6} s: {} (further removals counted)", b.step, b.time, b.reason);
                }
                self.escaped += st.escaped;
                self.escaped_mass = st.escaped_mass;
            }
            Role::Solid => {
                self.solid_substeps += st.substeps;
                self.solid_compute += st.compute_seconds;
                self.solid_advance_rpc += rpc_seconds;
            }
        }
    }

    /// Counts a step that ended with fluid inside the solid (warn-only
    /// mode); warns of the first.
    pub fn note_penetration(&mut self, step: u64, st: &pb::StepStats) {
        if let Some(b) = &st.first_penetration {
            if self.penetration_steps == 0 {
                eprintln!("warning: step {step}, t = {:.6} s: {} (counted, not stopped: coupling.penetration_warn_only)", b.time, b.reason);
            }
            self.penetration_steps += 1;
        }
    }

    /// A probe's column by name (in a summary kept by the run, not one read
    /// from summary.json, which leaves the rows to the probe CSV).
    pub fn probe(&self, name: &str) -> Option<&[f64]> {
        self.probe_names.iter().position(|n| n == name).and_then(|k| self.probe_series.get(k)).map(Vec::as_slice)
    }

    /// One error measure by its name.
    pub fn probe_error(&self, measure: &str) -> Option<f64> {
        self.probe_errors.iter().find(|e| e.measure == measure).map(|e| e.value)
    }

    pub fn write(&self, out: &Path) -> Result<(), String> {
        let path = out.join("summary.json");
        let text = serde_json::to_string_pretty(self).map_err(|e| format!("{}: {e}", path.display()))?;
        std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))
    }

    pub fn read(out: &Path) -> Result<RunSummary, String> {
        let path = out.join("summary.json");
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}
