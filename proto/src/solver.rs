//! What a solver library is to the contract, whichever side it serves: the
//! [`Solver`] trait that `wcsph`, `tlsph` and `fesolid` implement and that
//! `cosim_serve::Server` serves, and the one Advance of them all (its checks,
//! its substep loop, its deadline and its answer).

use crate::{BlowUp, Retake, SolverError, SolverState, StepStats, StopWhen};
use std::time::Instant;

/// How an Advance over [t, t + dt] is cut into substeps, none longer than
/// the solver's stable step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Substepping {
    /// n = ceil(dt / stable) equal substeps, n fixed when the Advance starts,
    /// from the solver's own clock: a solid's stable step does not change
    /// within an Advance (its sound speed and reference spacing are fixed).
    Equal,
    /// Each substep divides what is left of [t, t + dt] by the stable step
    /// of that moment (a fluid's changes with its velocities), and the
    /// Advance lands on the request's t + dt.
    Adaptive,
}

/// When the Advance in progress must stop, and why the solver stopped for
/// good if one did (a deadline passed mid-step: the step is half done).
#[derive(Debug, Clone, Default)]
pub struct Advancing {
    pub stop: StopWhen,
    pub halted: Option<String>,
}

/// A solver of either side, as its server drives it.
/// SaveState and RestoreState: a solver's whole state between two
/// Advances, for checkpoints (a state restored continues bit for bit).
pub trait Checkpointed {
    fn save_state(&self) -> SolverState;
    /// Puts a saved state back; the stable step of the restored solver.
    fn restore_state(&mut self, state: &SolverState) -> Result<f64, SolverError>;
}

pub trait Solver: Retake + Checkpointed + Send + Sized + 'static {
    /// Its Configure request and answer.
    type Config: Send + 'static;
    type Configured;
    /// What its partner sends it with each Advance, and what it answers.
    type Partner;
    type Sent;
    type Snapshot;
    /// Its Describe request and answer.
    type DescribeRequest;
    type Description;
    const SUBSTEPPING: Substepping;

    fn configure(cfg: Self::Config) -> Result<Self, SolverError>;
    /// The Configure answer of the solver as configured.
    fn configured(&self) -> Self::Configured;
    fn describe(req: &Self::DescribeRequest) -> Result<Self::Description, SolverError>;

    fn advancing(&mut self) -> &mut Advancing;
    /// The blow-up the solver reported (it then takes no further step); a
    /// retake goes back to before it.
    fn blow_up(&mut self) -> &mut Option<BlowUp>;
    /// The solver's own clock, s.
    fn time(&self) -> f64;
    fn set_time(&mut self, t: f64);
    fn stable_dt(&self) -> f64;
    /// Takes the partner's data of an Advance (checked against the solver's
    /// coupling particles).
    fn receive(&mut self, partner: &Self::Partner) -> Result<(), SolverError>;
    /// Substep `k` (from 0) of the Advance in progress, of length `h`; the
    /// blow-up it finds, if any.
    fn substep(&mut self, h: f64, k: u64) -> Option<BlowUp>;
    /// Once the substeps are done, with the blow-up they reported: the
    /// blow-up the Advance ends with (a check made once per Advance, such as
    /// the fluid's penetration check, adds its own).
    fn substeps_done(&mut self, blow_up: Option<BlowUp>) -> Option<BlowUp> {
        blow_up
    }
    fn stats(&mut self) -> StepStats;
    /// What the solver adds to an Advance's statistics (counts it kept
    /// during the Advance, then forgets).
    fn annotate(&mut self, _stats: &mut StepStats) {}
    /// Its data for the partner, as an Advance answers it.
    fn sent(&self) -> Self::Sent;

    fn probe_values(&self) -> Vec<f64>;
    fn snapshot(&self, particles: bool) -> Self::Snapshot;

    /// The Advance from t to t + dt, with the partner's data held fixed over
    /// it: the request checked, the substeps (stopped by `advancing().stop`
    /// between two of them), and the answer: the data for the partner, the
    /// stable step, the statistics.
    fn advance(&mut self, t: f64, dt: f64, partner: Option<&Self::Partner>) -> Result<(Self::Sent, f64, StepStats), SolverError> {
        if let Some(h) = &self.advancing().halted {
            return Err(SolverError::Deadline(h.clone()));
        }
        let blown_up = self.blow_up().clone();
        check_advance(t, dt, self.time(), blown_up.as_ref()).map_err(SolverError::Request)?;
        if let Some(p) = partner {
            self.receive(p)?;
        }
        let start = Instant::now();
        let stop = self.advancing().stop.clone();
        let (t_end, stepped) = match Self::SUBSTEPPING {
            Substepping::Equal => {
                let t0 = self.time();
                (t0 + dt, equal_substeps(self, t0, dt, &stop))
            }
            Substepping::Adaptive => (t + dt, adaptive_substeps(self, t + dt, dt, &stop)),
        };
        let (taken, blow_up) = stepped.map_err(|why| {
            self.advancing().halted = Some(why.clone());
            SolverError::Deadline(why)
        })?;
        let blow_up = self.substeps_done(blow_up);
        // Land exactly on t + dt, so that the coordinator's clock and the solver's agree.
        if blow_up.is_none() {
            self.set_time(t_end);
        }
        *self.blow_up() = blow_up.clone();
        let mut stats = self.stats();
        stats.substeps = taken;
        stats.compute_seconds = start.elapsed().as_secs_f64();
        stats.blow_up = blow_up;
        self.annotate(&mut stats);
        Ok((self.sent(), self.stable_dt(), stats))
    }
}

/// [`Substepping::Equal`]: n substeps of dt / n from `t0`, each ending at
/// t0 + (k + 1) dt / n (no drift; the last at t0 + dt exactly). The substeps
/// taken and the blow-up that ended them; Err: stopped before a substep.
fn equal_substeps<S: Solver>(s: &mut S, t0: f64, dt: f64, stop: &StopWhen) -> Result<(u64, Option<BlowUp>), String> {
    let n = (dt / s.stable_dt() * (1.0 - 1e-12)).ceil().max(1.0) as u64;
    let h = dt / n as f64;
    for k in 0..n {
        if let Some(why) = past_deadline(stop, k, n, t0 + k as f64 * h) {
            return Err(why);
        }
        let t = if k + 1 == n { t0 + dt } else { t0 + (k + 1) as f64 * h };
        if let Some(b) = s.substep(h, k) {
            return Ok((k + 1, Some(b)));
        }
        s.set_time(t);
    }
    Ok((n, None))
}

/// [`Substepping::Adaptive`]: substeps until `t_end`, each of what is left
/// divided equally by the stable step of the moment (one substep of all of
/// it when that is within the stable step, the paper's).
fn adaptive_substeps<S: Solver>(s: &mut S, t_end: f64, dt: f64, stop: &StopWhen) -> Result<(u64, Option<BlowUp>), String> {
    let mut k = 0;
    // What is left after the last substep is rounding of t (an ulp of t can
    // exceed 1e-12 dt late in a fine run, and a sliver substep then cost a
    // whole evaluation: 12 % more fluid steps on the gate at dp 0.0005);
    // 1e-6 also because t_end - t carries the rounding of t + dt.
    while t_end - s.time() > 1e-6 * dt {
        let left = t_end - s.time();
        let n = (left / s.stable_dt() * (1.0 - 1e-6)).ceil().max(1.0);
        let h = if n == 1.0 { left } else { left / n };
        if let Some(why) = past_deadline(stop, k, k + n as u64, s.time()) {
            return Err(why);
        }
        let blow_up = s.substep(h, k);
        k += 1;
        if blow_up.is_some() {
            return Ok((k, blow_up));
        }
    }
    Ok((k, None))
}

/// The clock accessors of [`Solver`] (`advancing`, `blow_up`, `time`,
/// `set_time`) for a solver that keeps them in fields of those names (`t`
/// for the time), inside its `impl Solver`.
#[macro_export]
macro_rules! solver_clock {
    () => {
        fn advancing(&mut self) -> &mut $crate::Advancing {
            &mut self.advancing
        }
        fn blow_up(&mut self) -> &mut Option<$crate::BlowUp> {
            &mut self.blow_up
        }
        fn time(&self) -> f64 {
            self.t
        }
        fn set_time(&mut self, t: f64) {
            self.t = t;
        }
    };
}

/// The checks every solver makes of an Advance request before it steps: a
/// finite t and dt > 0, t at the solver's own time `now`, and no blow-up
/// already reported (a solver that blew up takes no further step).
pub fn check_advance(t: f64, dt: f64, now: f64, blown_up: Option<&BlowUp>) -> Result<(), String> {
    if !(t.is_finite() && dt.is_finite() && dt > 0.0) {
        return Err(format!("t = {t} and dt = {dt} must be finite with dt > 0"));
    }
    if (t - now).abs() > 1e-9 * (1.0 + t.abs()) {
        return Err(format!("t = {t} does not match the solver's time {now}"));
    }
    match blown_up {
        Some(b) => Err(format!("solver stopped after a blow-up: {}", b.reason)),
        None => Ok(()),
    }
}

/// Why an Advance stops before substep `k` of `n` at time `t` (None: go
/// on). A solver checks between substeps.
pub fn past_deadline(stop: &StopWhen, k: u64, n: u64, t: f64) -> Option<String> {
    let abandoned = "the step is abandoned and the solver takes no further one";
    if stop.cancelled.as_ref().is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed)) {
        return Some(format!("the call was cancelled after {k} of {n} substeps, at t = {t}: {abandoned}"));
    }
    let d = stop.deadline?;
    (std::time::Instant::now() > d).then(|| format!("the call's deadline passed after {k} of {n} substeps, at t = {t}: {abandoned}"))
}

/// A solver of the contract's solid side: what differs from one solid to
/// another (TLSPH, finite elements, ...). The rest of its [`Solver`] is
/// written once, for every solid, below: its Configure answer, its Describe,
/// the loads it takes, the kinematics it sends, its probes.
pub trait Solid: Retake + Checkpointed + Send + Sized + 'static {
    fn configure(cfg: crate::SolidConfig) -> Result<Self, SolverError>;
    /// What it serves of the contract (`Describe`).
    fn description() -> crate::SolidDescription;
    fn advancing(&mut self) -> &mut Advancing;
    fn blow_up(&mut self) -> &mut Option<BlowUp>;
    fn time(&self) -> f64;
    fn set_time(&mut self, t: f64);
    /// Its particles, and how many of them are clamped.
    fn particles(&self) -> usize;
    fn clamped_particles(&self) -> usize;
    /// The particles it couples through, in the order of its kinematics.
    fn coupling(&self) -> &[usize];
    fn stable_dt(&self) -> f64;
    /// Its largest sound speed, m/s.
    fn sound_speed(&self) -> f64;
    /// The coupling particles' state (solid to fluid).
    fn kinematics(&self) -> crate::SolidKinematics;
    /// The fluid's force on each coupling particle, held until the next call.
    fn set_loads(&mut self, loads: &crate::FluidLoads) -> Result<(), SolverError>;
    /// One time-integration substep of `h`; the blow-up it finds.
    fn integrate(&mut self, h: f64) -> Option<BlowUp>;
    /// After an Advance's substeps (derived data brought up to date).
    fn integrated(&mut self) {}
    fn stats(&self) -> StepStats;
    /// Probe `k` of its configuration, now.
    fn probe(&self, k: usize) -> f64;
    fn probe_count(&self) -> usize;
    fn snapshot(&self, particles: bool) -> crate::SolidSnapshot;
}

impl<T: Solid> Solver for T {
    type Config = crate::SolidConfig;
    type Configured = crate::SolidConfigureResponse;
    type Partner = crate::FluidLoads;
    type Sent = crate::SolidKinematics;
    type Snapshot = crate::SolidSnapshot;
    type DescribeRequest = crate::DescribeRequest;
    type Description = crate::SolidDescription;
    const SUBSTEPPING: Substepping = Substepping::Equal;

    fn configure(cfg: crate::SolidConfig) -> Result<Self, SolverError> {
        <T as Solid>::configure(cfg)
    }

    fn configured(&self) -> crate::SolidConfigureResponse {
        crate::SolidConfigureResponse {
            solid_particles: self.particles() as u64,
            clamped_particles: self.clamped_particles() as u64,
            stable_dt: Solid::stable_dt(self),
            sound_speed: self.sound_speed(),
            coupling: Some(self.kinematics()),
            coupling_particle_index: self.coupling().iter().map(|&i| i as u32).collect(),
        }
    }

    fn describe(_: &crate::DescribeRequest) -> Result<crate::SolidDescription, SolverError> {
        Ok(T::description())
    }

    fn advancing(&mut self) -> &mut Advancing {
        Solid::advancing(self)
    }
    fn blow_up(&mut self) -> &mut Option<BlowUp> {
        Solid::blow_up(self)
    }
    fn time(&self) -> f64 {
        Solid::time(self)
    }
    fn set_time(&mut self, t: f64) {
        Solid::set_time(self, t)
    }
    fn stable_dt(&self) -> f64 {
        Solid::stable_dt(self)
    }

    /// The loads (an empty message for a solid without coupling particles).
    fn receive(&mut self, loads: &crate::FluidLoads) -> Result<(), SolverError> {
        if loads.pressure.is_empty() && loads.force_x.is_empty() && self.coupling().is_empty() {
            return Ok(());
        }
        self.set_loads(loads)
    }

    fn substep(&mut self, h: f64, _k: u64) -> Option<BlowUp> {
        self.integrate(h)
    }

    fn substeps_done(&mut self, blow_up: Option<BlowUp>) -> Option<BlowUp> {
        self.integrated();
        blow_up
    }

    fn stats(&mut self) -> StepStats {
        Solid::stats(self)
    }
    fn sent(&self) -> crate::SolidKinematics {
        self.kinematics()
    }
    fn probe_values(&self) -> Vec<f64> {
        (0..self.probe_count()).map(|k| self.probe(k)).collect()
    }
    fn snapshot(&self, particles: bool) -> crate::SolidSnapshot {
        Solid::snapshot(self, particles)
    }
}
