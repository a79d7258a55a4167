//! `cosim run`: start the solvers a scene needs, configure them, drive the
//! coupling loop of the paper's section 4, write the outputs, shut down.

use crate::case::{capabilities, contract, geometry, LoadedCase};
use crate::checkpoint::{self, Checkpoints};
use crate::interrupt::Interrupt;
use crate::participant::{Participant, Role};
use crate::schedule::{self, Schedule};
use crate::scheme::{timed_advance, Coupled, Scheme, Stable};
use crate::sinks::mcap::Topic;
use crate::sinks::summary::{BlowUp, Exit, Resumed, RunSummary};
use crate::sinks::{AnsweredProbes, Outputs};
use crate::wire::AdvanceRequest;
use bytes::Bytes;
use cosim_proto as pb;
use prost::Message;
use std::path::Path;
use std::time::{Duration, Instant};

/// The solvers of a run: only those its scene needs.
#[derive(Default)]
pub struct Solvers {
    pub fluid: Option<Participant>,
    pub solid: Option<Participant>,
}

impl Solvers {
    pub async fn start(lc: &LoadedCase) -> Result<Solvers, String> {
        let (case, deadline) = (&lc.case, Duration::from_secs_f64(lc.case.run.rpc_timeout));
        let mut s = Solvers::default();
        if let Some(solid) = &case.solid {
            s.solid = Some(Participant::start(Role::Solid, case.external.solid.as_ref(), solid.solver.binary(), deadline, lc.dir()).await?);
        }
        if case.fluid.is_some() {
            s.fluid = Some(Participant::start(Role::Fluid, case.external.fluid.as_ref(), Role::Fluid.builtin(), deadline, lc.dir()).await?);
        }
        Ok(s)
    }

    /// Fluid first, as the probe columns and the log have them.
    pub fn all(&mut self) -> Vec<&mut Participant> {
        self.fluid.iter_mut().chain(self.solid.iter_mut()).collect()
    }

    pub fn roles(&self) -> Vec<Role> {
        self.fluid.iter().chain(self.solid.iter()).map(|p| p.role).collect()
    }

    /// Shuts the servers down; `at_once`: killed without waiting (a signal).
    pub async fn shutdown(&mut self, at_once: bool) {
        for p in self.all() {
            p.shutdown(at_once).await;
        }
    }
}

/// What Configure set up: the configurations as sent (for the log), the
/// first stable steps and the solid's coupling particles.
pub struct Configured {
    pub config: pb::RunConfig,
    pub stable: Stable,
    pub kinematics: Bytes,
    pub warnings: Vec<String>,
}

/// Describe both solvers, the solid against the case's needs; then
/// configure the solid (its coupling set sized by the fluid's kernel reach,
/// and sent to the fluid), then the fluid.
pub async fn configure(lc: &LoadedCase, s: &mut Solvers, sum: &mut RunSummary) -> Result<Configured, String> {
    let case = &lc.case;
    let refused = |role: Role| move |e: String| format!("{}: {}: {e}", lc.path.display(), role.section());
    let described = match (s.fluid.as_mut(), contract::fluid_config(case, None)) {
        (Some(p), Some(cfg)) => Some(p.call::<_, pb::FluidDescription>("Describe", cfg).await.map_err(refused(Role::Fluid))?),
        _ => None,
    };
    if let (Some(d), Some(p)) = (&described, s.fluid.as_ref()) {
        if !capabilities::serves(&d.dimensions, case.dim()) {
            sum.exit = Exit::Refused;
            let key = if case.external.fluid.is_some() { "external.fluid" } else { "domain" };
            return Err(format!("{}: {key}: {} serves {:?}-D only (its Describe lists the dimensions {:?}); this case is {}-D", lc.path.display(), p.name(), if d.dimensions.is_empty() { vec![2] } else { d.dimensions.clone() }, d.dimensions, case.dim()));
        }
        let takes = |o: &str| d.options.iter().any(|x| x == o);
        if case.coupling.implicit().is_some() && !takes("retake") {
            return Err(format!("{}: coupling.scheme: {} does not take retakes (Take), which the implicit scheme needs", lc.path.display(), p.name()));
        }
        // A fluid of contract 2.2 would run the case without its gate.
        let f = case.fluid.as_ref();
        let series = f.is_some_and(|f| f.motion.as_ref().is_some_and(|m| m.kind == crate::case::MotionKind::TimeSeries));
        if f.is_some_and(|f| !f.moving_walls.is_empty()) && !takes("moving_walls") {
            return Err(format!("{}: fluid.moving_walls: {} does not move walls of their own (its Describe lists the options [{}])", lc.path.display(), p.name(), d.options.join(", ")));
        }
        if !case.periodic.is_empty() && !takes("periodic") {
            sum.exit = Exit::Refused;
            return Err(format!("{}: periodic: {} takes no periodic axes (its Describe lists the options [{}])", lc.path.display(), p.name(), d.options.join(", ")));
        }
        if series && !takes("moving_walls") {
            return Err(format!("{}: fluid.motion.kind: {} does not take a time-series motion (its Describe lists the options [{}])", lc.path.display(), p.name(), d.options.join(", ")));
        }
    }
    let mut negotiated = capabilities::Negotiated::default();
    if let Some(p) = s.solid.as_mut() {
        let d: Option<pb::SolidDescription> = p.call_if_served("Describe", pb::DescribeRequest { contract_version: pb::CONTRACT_VERSION }).await.map_err(refused(Role::Solid))?;
        if let Some(d) = &d {
            p.adopt_name(&d.name);
            p.identity.version = d.version.clone();
        }
        negotiated = capabilities::negotiate(case, d.as_ref(), p.name()).map_err(|(key, reason)| {
            // The case asks what this solid does not do: a bad case for it (exit 2).
            sum.exit = Exit::Refused;
            format!("{}: {key}: {reason}", lc.path.display())
        })?;
    }
    let mut stable = Stable { fluid: f64::INFINITY, solid: f64::INFINITY };
    let solid_cfg = contract::solid_config(case, described.as_ref().map_or(0.0, |d| d.kernel_support), negotiated.tlsph).map(|mut c| {
        c.omit_acceleration &= negotiated.omit_acceleration;
        c
    });
    let mut solid_configured = None;
    if let (Some(p), Some(cfg)) = (s.solid.as_mut(), solid_cfg.clone()) {
        let r: pb::SolidConfigureResponse = p.configure(cfg).await.map_err(|(bad, e)| {
            sum.exit = if bad { Exit::Refused } else { sum.exit };
            refused(Role::Solid)(e)
        })?;
        (sum.solid.particles, stable.solid, sum.solid.sound_speed) = (r.solid_particles, r.stable_dt, r.sound_speed);
        sum.steps.coupling_particles = r.coupling.as_ref().map_or(0, |k| k.x.len() as u64);
        solid_configured = Some(r);
    }
    let kin = solid_configured.as_ref().and_then(|r| r.coupling.clone()).unwrap_or_default();
    let mut fluid_cfg = contract::fluid_config(case, described.as_ref());
    let mut fluid_configured = None;
    if let (Some(p), Some(cfg)) = (s.fluid.as_mut(), fluid_cfg.as_mut()) {
        cfg.solid = Some(kin.clone());
        let r: pb::FluidConfigureResponse = p.configure(cfg.clone()).await.map_err(|(bad, e)| {
            sum.exit = if bad { Exit::Refused } else { sum.exit };
            refused(Role::Fluid)(e)
        })?;
        (sum.fluid.particles, sum.fluid.walls, stable.fluid, sum.fluid.sound_speed) = (r.fluid_particles, r.wall_particles, r.stable_dt, r.sound_speed);
        fluid_configured = Some(r);
    }
    let config = pb::RunConfig {
        fluid: fluid_cfg,
        solid: solid_cfg,
        case_toml: lc.text.clone(),
        overrides: lc.overrides.clone(),
        solid_configured,
        coordinator_version: crate::VERSION.to_string(),
        command_line: std::env::args().collect(),
        fluid_solver: s.fluid.as_ref().map(|p| p.identity.clone()),
        solid_solver: s.solid.as_ref().map(|p| p.identity.clone()),
        exchange_encoding: crate::sinks::mcap::PACKED.to_string(),
        fluid_configured,
    };
    let mut warnings = described.map(|d| geometry::warnings(lc, &d)).unwrap_or_default();
    warnings.extend(negotiated.warnings);
    Ok(Configured { config, stable, kinematics: Bytes::from(kin.encode_to_vec()), warnings })
}

/// Runs a loaded case with its outputs in `out`; `summary.json` is written
/// there whatever the run's end. `resume`: go on from this checkpoint (of
/// the same case, in the same `out`).
pub async fn run_case(lc: &LoadedCase, out: &Path, quiet: bool, resume: Option<pb::Checkpoint>) -> Result<RunSummary, String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let wall0 = Instant::now();
    let host0 = crate::hostcpu::read();
    let mut sum = RunSummary { case: lc.path.display().to_string(), ..Default::default() };
    let mut solvers = Solvers::default();
    let mut interrupt = Interrupt::new();
    // Each wait on a solver is raced against the signals (here its start,
    // in `drive` its Configure and every call of the loop).
    let result = match interrupt.guard(Solvers::start(lc)).await {
        Some(Ok(s)) => {
            solvers = s;
            drive(lc, out, quiet, &mut solvers, &mut sum, interrupt.clone(), resume).await
        }
        Some(Err(e)) => Err(e),
        None => Ok(()),
    };
    let caught = interrupt.caught();
    if let Some(sig) = caught {
        (sum.exit, sum.signal) = (Exit::Interrupted, Some(sig.name().to_string()));
    }
    // After a signal the servers are not waited on (one may be hung or stopped).
    solvers.shutdown(caught.is_some()).await;
    sum.timing.wall_seconds = wall0.elapsed().as_secs_f64();
    sum.timing.host = host0.zip(crate::hostcpu::read()).and_then(|(a, b)| crate::hostcpu::share(&a, &b));
    if let Err(e) = &result {
        sum.exit = if sum.exit == Exit::Refused { Exit::Refused } else { Exit::Error };
        sum.error = Some(e.clone());
    }
    // The run's own error first: a summary that cannot be written either
    // (a full disk) must not hide what failed before it.
    match (result, sum.write(out)) {
        (Err(e), Err(w)) => Err(format!("{e} (summary.json not written either: {w})")),
        (Err(e), Ok(())) if sum.exit == Exit::Refused => Ok(RunSummary { error: Some(e), ..sum }),
        (Err(e), Ok(())) => Err(e),
        (Ok(()), Err(w)) => Err(w),
        (Ok(()), Ok(())) => Ok(sum),
    }
}

/// The run proper: configure (and restore a checkpoint's states), then from
/// output time to output time the outputs due, a checkpoint when due, and a
/// step (section 4), until the end, a blow-up or a signal.
async fn drive(lc: &LoadedCase, out: &Path, quiet: bool, s: &mut Solvers, sum: &mut RunSummary, mut interrupt: Interrupt, resume: Option<pb::Checkpoint>) -> Result<(), String> {
    let case = &lc.case;
    let Some(configured) = interrupt.guard(configure(lc, s, sum)).await else { return Ok(()) };
    let configured = configured?;
    configured.warnings.iter().for_each(|w| eprintln!("warning: {w}"));
    if let Some(ck) = &resume {
        checkpoint::same_configuration(&ck.config.clone().unwrap_or_default(), &configured.config)?;
        let Some(restored) = interrupt.guard(restore_states(s, ck)).await else { return Ok(()) };
        restored?;
        *sum = serde_json::from_str(&ck.summary_json).map_err(|e| format!("the checkpoint's summary: {e}"))?;
        sum.resumed_from = Some(Resumed { step: ck.step, t: ck.t });
    }
    if let Some(e) = log_estimate(lc, &configured).filter(|_| !quiet && resume.is_none()) {
        eprintln!("{e}");
    }
    if resume.is_none() {
        // A checkpoint left by an earlier run in `out` is not this run's.
        let _ = std::fs::remove_file(checkpoint::file(out, &lc.stem()));
    }
    let mut outputs = Outputs::open(lc, out, &configured.config, resume.as_ref())?;
    let config = configured.config.clone();
    let mut stepper = Stepper::new(lc, s, configured);
    if case.run.advance_stream && s.fluid.is_some() && s.solid.is_some() {
        s.all().into_iter().for_each(Participant::open_stream);
    }
    let (mut schedule, progress) = (Schedule::new(&case.run), Progress::new(case.run.end_time, quiet));
    let mut checkpoints = Checkpoints::new(&case.run);
    let (mut t, mut step, mut loop_before) = (0.0, 0u64, 0.0);
    if let Some(ck) = &resume {
        schedule.resume_at(ck.next_probe, ck.next_vtk);
        checkpoints.next = ck.next_checkpoint;
        stepper.stable = Stable { fluid: ck.stable_fluid, solid: ck.stable_solid };
        stepper.kinematics = Bytes::from(ck.kinematics.clone());
        (t, step, loop_before) = (ck.t, ck.step, sum.timing.loop_seconds);
    }
    let (loop0, cpu0) = (Instant::now(), crate::hostcpu::process_cpu_seconds());
    loop {
        let due = schedule.due(t);
        if due.probes {
            let Some(written) = interrupt.guard(outputs.write(t, due, &mut s.all(), &mut stepper.answered, sum)).await else {
                sum.exit = Exit::Interrupted;
                break;
            };
            written?;
            schedule.done(t);
            if checkpoints.due(t, case.run.end_time) && sum.exit == Exit::Completed {
                checkpoints.done(t);
                sum.checkpoints.written += 1;
                sum.timing.loop_seconds = loop_before + loop0.elapsed().as_secs_f64();
                let ck0 = Instant::now();
                let at = Saved { step, t, schedule: &schedule, next_checkpoint: checkpoints.next, stepper: &stepper, config: &config };
                let Some(saved) = interrupt.guard(save_checkpoint(lc, out, s, &mut outputs, sum, at)).await else {
                    sum.exit = Exit::Interrupted;
                    break;
                };
                sum.checkpoints.bytes = saved?;
                sum.checkpoints.seconds += ck0.elapsed().as_secs_f64();
            }
        }
        if schedule.finished(t) || sum.exit != Exit::Completed {
            break;
        }
        let target = schedule.next_stop();
        let Some(stepped) = interrupt.guard(stepper.step(s, &mut outputs, sum, step, t, target)).await else {
            sum.exit = Exit::Interrupted;
            break;
        };
        let (dt, blow_up) = stepped?;
        if let Some(b) = blow_up {
            (sum.exit, sum.blow_up) = (Exit::BlowUp, Some(b));
        }
        if dt > 0.0 {
            (t, step) = (schedule::after_step(t, dt, target), step + 1);
        }
        progress.show(t, sum, loop0);
    }
    progress.done();
    for p in s.all() {
        sum.solver_mut(p.role).streamed = p.streamed();
    }
    sum.steps.coupled = step;
    sum.set_loop_time(loop_before + loop0.elapsed().as_secs_f64());
    outputs.close(&s.roles(), sum)?;
    sum.timing.coordinator_cpu = cpu0.zip(crate::hostcpu::process_cpu_seconds()).map(|(a, b)| b - a);
    outputs.judge(lc, sum)
}

/// Where a checkpoint is taken: the coordinator's side of it.
struct Saved<'a> {
    step: u64,
    t: f64,
    schedule: &'a Schedule,
    next_checkpoint: f64,
    stepper: &'a Stepper,
    config: &'a pb::RunConfig,
}

/// Asks each solver for its state and writes the checkpoint (see `checkpoint`).
/// Returns its size in bytes.
async fn save_checkpoint(lc: &LoadedCase, out: &Path, s: &mut Solvers, outputs: &mut Outputs, sum: &RunSummary, at: Saved<'_>) -> Result<u64, String> {
    let (next_probe, next_vtk) = at.schedule.next_times();
    let mut ck = pb::Checkpoint {
        version: checkpoint::VERSION,
        case_path: lc.path.display().to_string(),
        case_toml: lc.text.clone(),
        overrides: lc.overrides.clone(),
        step: at.step,
        t: at.t,
        next_probe,
        next_vtk,
        next_checkpoint: at.next_checkpoint,
        stable_fluid: at.stepper.stable.fluid,
        stable_solid: at.stepper.stable.solid,
        kinematics: at.stepper.kinematics.to_vec(),
        summary_json: serde_json::to_string(sum).map_err(|e| e.to_string())?,
        config: Some(at.config.clone()),
        ..Default::default()
    };
    for p in s.all() {
        let state: pb::SolverState = p.call("SaveState", pb::SaveStateRequest {}).await.map_err(|e| format!("checkpoint at t = {} s: {e}", at.t))?;
        if (state.t - at.t).abs() > 1e-9 * (1.0 + at.t.abs()) {
            return Err(format!("checkpoint at t = {} s: {} saved its state at t = {}", at.t, p.name(), state.t));
        }
        match p.role {
            Role::Fluid => ck.fluid = Some(state),
            Role::Solid => ck.solid = Some(state),
        }
    }
    outputs.save_into(&mut ck)?;
    checkpoint::write(&checkpoint::file(out, &lc.stem()), &ck)
}

/// Sends each solver the state its side of the checkpoint holds.
async fn restore_states(s: &mut Solvers, ck: &pb::Checkpoint) -> Result<(), String> {
    for p in s.all() {
        let state = match p.role {
            Role::Fluid => ck.fluid.clone(),
            Role::Solid => ck.solid.clone(),
        };
        let state = state.ok_or_else(|| format!("the checkpoint holds no state for {}", p.name()))?;
        let _: pb::RestoreStateResponse = p.call("RestoreState", state).await.map_err(|e| format!("resuming at t = {} s: {e}", ck.t))?;
    }
    Ok(())
}

/// The log's expected size, said before a long run starts: the first
/// step's exchanges (kinematics as the solid will send them, loads of the
/// same length) times the steps the first stable step implies. On disk the
/// packed, compressed log is about 0.4 of it (the shipped plate: 681 MB
/// estimated, 280 MB under lz4, 259 MB under zstd).
fn log_estimate(lc: &LoadedCase, c: &Configured) -> Option<String> {
    let run = &lc.case.run;
    let coupled = lc.case.fluid.is_some() && lc.case.solid.is_some();
    if run.log_every == 0 || !coupled {
        return None;
    }
    let dt = Scheme::from_case(&lc.case.coupling).step_size(c.stable);
    let n = pb::SolidKinematics::decode(c.kinematics.as_ref()).map_or(0, |k| k.len()) as f64;
    // Kinematics (less the omitted accelerations), loads, the header and both statistics.
    let per_step = c.kinematics.len() as f64 + 3.0 * 8.0 * n + 200.0;
    let steps = (run.end_time / dt / run.log_every as f64).ceil();
    let mb = per_step * steps / 1e6;
    (mb > 100.0).then(|| format!("log: about {mb:.0} MB before compression ({:.1} kB per step x {steps:.0} steps at the first stable step), about 0.4 of that on disk; run.log_every = N keeps every N-th step (replay needs every step)", per_step / 1e3))
}

/// What the loop carries from step to step: the scheme, the solvers' last
/// stable steps, the solid's last kinematics, the probes last answered.
struct Stepper {
    scheme: Scheme,
    stable: Stable,
    kinematics: Bytes,
    answered: AnsweredProbes,
    names: Vec<String>,
    log_every: u64,
}

impl Stepper {
    fn new(lc: &LoadedCase, s: &mut Solvers, configured: Configured) -> Self {
        let names = s.all().iter().map(|p| p.name().to_string()).collect();
        let (stable, kinematics) = (configured.stable, configured.kinematics);
        Stepper { scheme: Scheme::from_case(&lc.case.coupling), stable, kinematics, answered: AnsweredProbes::default(), names, log_every: lc.case.run.log_every.max(1) }
    }

    /// One step from t towards `target`: the length it took (0 when the
    /// fluid blew up, which leaves the solid at t), and a blow-up.
    async fn step(&mut self, s: &mut Solvers, outputs: &mut Outputs, sum: &mut RunSummary, step: u64, t: f64, target: f64) -> Result<(f64, Option<BlowUp>), String> {
        let (Some(fluid), Some(solid)) = (s.fluid.as_mut(), s.solid.as_mut()) else {
            let p = s.all().pop().expect("a case has a solver");
            let (probes, blow_up) = stride(p, outputs, sum, step, t, target - t).await?;
            self.answered.set(p.role, target, probes);
            return Ok((target - t, blow_up));
        };
        // Eq. 24 (or the scheme's multiple of it), cut to end at the next output time.
        let dt = schedule::fit_step(t, self.scheme.step_size(self.stable), target);
        let probes = schedule::ends_at(t, dt, target);
        let n_coupling = sum.steps.coupling_particles as usize;
        let mut c = Coupled { fluid, solid, kinematics: self.kinematics.clone(), log: outputs.log.as_mut(), log_every: self.log_every, summary: sum, n_coupling };
        let answers = self.scheme.step(&mut c, step, t, dt, probes).await?;
        self.kinematics = c.kinematics;
        self.stable.fluid = answers.fluid.stable_dt;
        self.answered.set(Role::Fluid, t + dt, answers.fluid.probes.clone().filter(|_| probes));
        if let Some(a) = &answers.solid {
            self.stable.solid = a.stable_dt;
            self.answered.set(Role::Solid, t + dt, a.probes.clone().filter(|_| probes));
        }
        let dt = if answers.solid.is_some() { dt } else { 0.0 };
        Ok((dt, answers.blow_up(&self.names[0], &self.names[1])))
    }
}

/// One solver alone: a stride to the next output time in one Advance (the
/// solver sub-steps inside it at its own stable step).
async fn stride(p: &mut Participant, outputs: &mut Outputs, sum: &mut RunSummary, step: u64, t: f64, dt: f64) -> Result<(Option<Vec<f64>>, Option<BlowUp>), String> {
    if let Some(l) = outputs.log.as_mut() {
        l.write(Topic::Step, t, &pb::StepHeader { step, t, dt, ..Default::default() });
    }
    let (_, a) = timed_advance(p, sum, AdvanceRequest { t, dt, partner: None, probes: true, take: 0 }).await?;
    if let Some(l) = outputs.log.as_mut() {
        l.write(Topic::stats(p.role), t + dt, &a.stats);
    }
    let blow_up = a.stats.blow_up.as_ref().map(|b| BlowUp::new(p.name(), b));
    Ok((a.probes, blow_up))
}

/// The progress bar (hidden with --quiet).
struct Progress {
    bar: indicatif::ProgressBar,
}

impl Progress {
    fn new(end: f64, quiet: bool) -> Self {
        let bar = if quiet { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new((end * 1e6) as u64) };
        bar.set_style(indicatif::ProgressStyle::with_template("{spinner} t = {msg} [{bar:30}] {percent}% elapsed {elapsed_precise} eta {eta}").unwrap().progress_chars("=> "));
        Progress { bar }
    }

    fn show(&self, t: f64, sum: &RunSummary, loop0: Instant) {
        self.bar.set_position((t * 1e6) as u64);
        let steps = sum.fluid.substeps.max(sum.solid.substeps) as f64;
        self.bar.set_message(format!("{t:.4} s, {:.0} steps/s", steps / loop0.elapsed().as_secs_f64().max(1e-9)));
    }

    fn done(&self) {
        self.bar.finish_and_clear();
    }
}
