//! The implicit partitioned scheme (option, `coupling.scheme = "implicit"`):
//! each coupling step is taken again from its start until the interface
//! converges, as the co-simulation libraries' serial-implicit coupling does.
//!
//! Take k: the fluid advances over [t, t + dt] with x_k as the solid's
//! coupling particles (the paper's Eq. 8-9 dummies, with their velocity
//! and, in the paper's full Eq. 8, their acceleration), the solid advances
//! under the loads it answers (Eq. 22-23) and answers x~_k. The step is
//! accepted when the answer and the loads have stopped changing; otherwise
//! the accelerator (`acceleration.rs`) makes x_{k+1} and both solvers go
//! back to t (`Take::Retake`). x_0 extrapolates the last two steps.
//!
//! The iterate is the coupling particles' displacement (from their place at
//! t = 0) and velocity: two blocks of 2n values (the acceleration the fluid
//! gets follows from the velocity, `kinematics`). Converged: for each
//! block, the change of the take
//! (|x~_k - x_k|) at most `tolerance` of the largest the block has been in
//! the run (not of the take's value: a body that comes to rest still
//! converges on the changes that matter), and the change of the fluid's
//! force over the take before at most `tolerance` of its size (so a step
//! takes two takes at least).

use super::acceleration::{Accelerator, Aitken, IqnIls};
use super::exchange::{exchange, Coupled, StepAnswers};
use crate::participant::Party;
use crate::case::{Acceleration, Implicit as Settings};
use bytes::Bytes;
use cosim_proto as pb;
use prost::Message;

pub struct Implicit {
    pub settings: Settings,
    accelerator: Box<dyn Accelerator + Send>,
    /// The coupling particles at t = 0 (displacements are from them).
    reference: Option<(Vec<f64>, Vec<f64>)>,
    /// The largest norm each block (displacement, velocity) has had in the run.
    scale: [f64; 2],
    /// The accepted iterate at the last step's start (the predictor's first
    /// point, the second being the step's end) and the last step's length.
    before: Option<Vec<f64>>,
    last_dt: Option<f64>,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

impl Implicit {
    pub fn new(settings: Settings) -> Self {
        let accelerator: Box<dyn Accelerator + Send> = match settings.acceleration {
            Acceleration::IqnIls => Box::new(IqnIls::new(settings.initial_relaxation, settings.reuse_steps)),
            Acceleration::Aitken => Box::new(Aitken::new(settings.initial_relaxation)),
        };
        Implicit { settings, accelerator, reference: None, scale: [0.0; 2], before: None, last_dt: None }
    }

    /// The iterate of kinematics `k`: [ux, uy, vx, vy].
    fn iterate(&self, k: &pb::SolidKinematics) -> Vec<f64> {
        let (rx, ry) = self.reference.as_ref().expect("set at the first step");
        let mut v = Vec::with_capacity(4 * k.x.len());
        v.extend(k.x.iter().zip(rx).map(|(a, b)| a - b));
        v.extend(k.y.iter().zip(ry).map(|(a, b)| a - b));
        v.extend_from_slice(&k.vx);
        v.extend_from_slice(&k.vy);
        v
    }

    /// Kinematics `template` (its volumes, interface and normals) with the
    /// iterate `v`'s positions and velocities. When the solid sends
    /// accelerations (the paper's full Eq. 8), the fluid gets the step's
    /// mean, (v - v_start) / dt: the acceleration of the solid's momentum
    /// change over the step, which the converged step then balances with the
    /// added mass of the water it moves. (The instantaneous acceleration at
    /// the step's end carries the solid's grid-scale modes, which the
    /// step does not resolve: fed into Eq. 8 the converged steps grew
    /// 1.5-fold per step on the hydrostatic plate.)
    fn kinematics(&self, template: &pb::SolidKinematics, v: &[f64], start: &[f64], dt: f64) -> Bytes {
        let (rx, ry) = self.reference.as_ref().expect("set at the first step");
        let n = rx.len();
        let mut k = template.clone();
        let part = |b: usize| &v[b * n..(b + 1) * n];
        k.x = part(0).iter().zip(rx).map(|(u, r)| r + u).collect();
        k.y = part(1).iter().zip(ry).map(|(u, r)| r + u).collect();
        k.vx = part(2).to_vec();
        k.vy = part(3).to_vec();
        if !template.ax.is_empty() {
            let mean = |b: usize| part(b).iter().zip(&start[b * n..(b + 1) * n]).map(|(v1, v0)| (v1 - v0) / dt).collect();
            (k.ax, k.ay) = (mean(2), mean(3));
        }
        Bytes::from(k.encode_to_vec())
    }

    /// Each entry's weight: one over its block's scale.
    fn weights(&self, len: usize, n: usize) -> Vec<f64> {
        (0..len).map(|i| 1.0 / self.scale[(i / (2 * n).max(1)).min(1)].max(f64::MIN_POSITIVE)).collect()
    }

    fn grow_scales(&mut self, v: &[f64], n: usize) {
        for (b, chunk) in v.chunks(2 * n).enumerate().take(2) {
            self.scale[b] = self.scale[b].max(norm(chunk));
        }
    }

    /// Every block's change within the tolerance of its scale.
    fn settled(&self, x: &[f64], xt: &[f64], n: usize) -> bool {
        let tol = self.settings.tolerance;
        x.chunks(2 * n).zip(xt.chunks(2 * n)).enumerate().all(|(b, (p, q))| {
            let d = p.iter().zip(q).map(|(a, c)| (a - c) * (a - c)).sum::<f64>().sqrt();
            d <= tol * self.scale[b]
        })
    }

    /// x_0: the last accepted iterate extrapolated linearly over dt (the
    /// last iterate itself at the first step).
    fn predict(&self, now: &[f64], dt: f64) -> Vec<f64> {
        match (&self.before, self.last_dt) {
            (Some(b), Some(dt_last)) if b.len() == now.len() && dt_last > 0.0 => {
                let f = dt / dt_last;
                now.iter().zip(b).map(|(a, c)| a + f * (a - c)).collect()
            }
            _ => now.to_vec(),
        }
    }

    /// One coupling step over [t, t + dt], taken until it converges (or
    /// `max_iterations` times). `c.kinematics` is the solid's last accepted
    /// answer, and becomes this step's.
    pub async fn step<F: Party, S: Party>(&mut self, c: &mut Coupled<'_, F, S>, step: u64, t: f64, dt: f64, probes: bool) -> Result<StepAnswers, String> {
        let start = pb::SolidKinematics::decode(c.kinematics.as_ref()).map_err(|e| format!("the solid's kinematics do not decode: {e}"))?;
        if self.reference.is_none() {
            self.reference = Some((start.x.clone(), start.y.clone()));
        }
        let n = start.x.len();
        let now = self.iterate(&start);
        self.grow_scales(&now, n);
        let mut x = self.predict(&now, dt);
        self.accelerator.new_step();
        let (mut template, mut loads_before, mut next) = (start, None::<Vec<f64>>, Vec::new());
        let max = self.settings.max_iterations;
        for k in 0..max {
            let take = if k == 0 { pb::Take::Tentative } else { pb::Take::Retake };
            let header = pb::StepHeader { step, t, dt, iteration: k, take: take as i32 };
            let e = exchange(c, &header, self.kinematics(&template, &x, &now, dt), probes).await?;
            let blown = e.answers.fluid.stats.blow_up.is_some() || e.answers.solid.as_ref().is_some_and(|s| s.stats.blow_up.is_some());
            let Some(answer) = e.kinematics.filter(|_| !blown) else {
                c.summary.steps.implicit.get_or_insert_with(Default::default).record(k + 1, false);
                return Ok(e.answers);
            };
            let solid = pb::SolidKinematics::decode(answer.as_ref()).map_err(|e| format!("the solid's kinematics do not decode: {e}"))?;
            let xt = self.iterate(&solid);
            self.grow_scales(&xt, n);
            let loads = pb::FluidLoads::decode(e.loads.as_ref()).map_err(|e| format!("the fluid's loads do not decode: {e}"))?;
            let force: Vec<f64> = loads.force_x.iter().chain(&loads.force_y).copied().collect();
            let loads_settled = loads_before.as_ref().is_some_and(|f: &Vec<f64>| {
                let d = f.iter().zip(&force).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
                d <= self.settings.tolerance * norm(&force)
            });
            let converged = loads_settled && self.settled(&x, &xt, n);
            if converged || k + 1 == max {
                c.summary.steps.implicit.get_or_insert_with(Default::default).record(k + 1, converged);
                c.kinematics = answer;
                self.before = Some(now);
                self.last_dt = Some(dt);
                return Ok(e.answers);
            }
            let w = self.weights(xt.len(), n);
            self.accelerator.next(&x, &xt, &w, &mut next);
            std::mem::swap(&mut x, &mut next);
            (template, loads_before) = (solid, Some(force));
        }
        unreachable!("max_iterations >= 1 (validated)")
    }
}
