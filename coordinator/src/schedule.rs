//! The output schedule: the times at which probes are sampled and VTK files
//! written. Every such time ends a step, so a probe row holds the solvers'
//! state at that time exactly.

use crate::case::Run;

/// Times within this of a scheduled time count as at it.
const EPS: f64 = 1e-12;

pub struct Schedule {
    probe_dt: f64,
    vtk_dt: f64,
    end: f64,
    vtk: bool,
    next_probe: f64,
    next_vtk: f64,
}

/// What is due at a time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Due {
    /// A probe row (every output time has one).
    pub probes: bool,
    /// VTK files of every solver.
    pub vtk: bool,
}

impl Schedule {
    pub fn new(run: &Run) -> Self {
        Schedule { probe_dt: run.probe_interval.unwrap_or(run.output_interval), vtk_dt: run.output_interval, end: run.end_time, vtk: run.vtk, next_probe: 0.0, next_vtk: 0.0 }
    }

    /// The next probe and VTK times (a checkpoint keeps them).
    pub fn next_times(&self) -> (f64, f64) {
        (self.next_probe, self.next_vtk)
    }

    /// Goes on from a checkpoint's next probe and VTK times.
    pub fn resume_at(&mut self, next_probe: f64, next_vtk: f64) {
        (self.next_probe, self.next_vtk) = (next_probe, next_vtk);
    }

    pub fn finished(&self, t: f64) -> bool {
        t >= self.end - EPS
    }

    /// What is due at t (t = 0 and the end included).
    pub fn due(&self, t: f64) -> Due {
        let at_output = t >= self.next_vtk - EPS || self.finished(t);
        Due { probes: t >= self.next_probe - EPS || at_output, vtk: self.vtk && at_output }
    }

    /// Marks the outputs at t done: the next times lie after t.
    pub fn done(&mut self, t: f64) {
        while self.next_probe <= t + EPS {
            self.next_probe += self.probe_dt;
        }
        while self.next_vtk <= t + EPS {
            self.next_vtk += self.vtk_dt;
        }
    }

    /// The time the next step must end at or before.
    pub fn next_stop(&self) -> f64 {
        self.next_probe.min(self.next_vtk).min(self.end)
    }
}

/// Cuts a step of length `dt` from t so that it ends at `target` exactly
/// when it would pass it, and halves the last two steps before it when one
/// whole step would leave a sliver.
pub fn fit_step(t: f64, dt: f64, target: f64) -> f64 {
    if t + dt > target - EPS * target.max(1.0) {
        target - t
    } else if t + 2.0 * dt > target {
        0.5 * (target - t)
    } else {
        dt
    }
}

/// The step ends at `target` (its probes are asked for with the Advance).
pub fn ends_at(t: f64, dt: f64, target: f64) -> bool {
    t + dt >= target - EPS * target.max(1.0)
}

/// t after a step towards `target`: snapped onto it when within round-off.
pub fn after_step(t: f64, dt: f64, target: f64) -> f64 {
    let t = t + dt;
    if (target - t).abs() < EPS * target.max(1.0) {
        target
    } else {
        t
    }
}
