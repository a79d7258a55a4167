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
//! The iterate is declared as data ([`ITERATE`]): the coupling particles'
//! displacement (from their place at t = 0) and velocity, a block of n
//! values per component (the acceleration the fluid gets follows from the
//! velocity, `kinematics`). Converged: for each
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

/// A field of the coupling particles' kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    X,
    Y,
    Vx,
    Vy,
    Ax,
    Ay,
}

impl Component {
    fn of(self, k: &pb::SolidKinematics) -> &[f64] {
        match self {
            Component::X => &k.x,
            Component::Y => &k.y,
            Component::Vx => &k.vx,
            Component::Vy => &k.vy,
            Component::Ax => &k.ax,
            Component::Ay => &k.ay,
        }
    }

    fn of_mut(self, k: &mut pb::SolidKinematics) -> &mut Vec<f64> {
        match self {
            Component::X => &mut k.x,
            Component::Y => &mut k.y,
            Component::Vx => &mut k.vx,
            Component::Vy => &mut k.vy,
            Component::Ax => &mut k.ax,
            Component::Ay => &mut k.ay,
        }
    }
}

/// A block of the iterate: components that converge together (their
/// joint change against the largest norm the block has had in the run).
#[derive(Debug, Clone, Copy)]
pub struct Block {
    pub components: &'static [Component],
    /// Iterated as the change from the coupling particles at t = 0 (a
    /// displacement), not as the value itself.
    pub from_start: bool,
    /// The components the fluid gets as this block's mean rate over the
    /// step, when the solid sends them (the paper's full Eq. 8).
    pub rate: &'static [Component],
}

/// What the implicit scheme iterates, declared as data (as preCICE declares
/// a coupling scheme's exchanged data): the coupling particles'
/// displacement, then their velocity, whose rate is the acceleration.
pub const ITERATE: [Block; 2] = [
    Block { components: &[Component::X, Component::Y], from_start: true, rate: &[] },
    Block { components: &[Component::Vx, Component::Vy], from_start: false, rate: &[Component::Ax, Component::Ay] },
];

pub struct Implicit {
    pub settings: Settings,
    accelerator: Box<dyn Accelerator + Send>,
    /// The coupling particles at t = 0 (displacements are from them).
    reference: Option<pb::SolidKinematics>,
    /// The largest norm each block of `ITERATE` has had in the run.
    scale: [f64; ITERATE.len()],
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
        Implicit { settings, accelerator, reference: None, scale: [0.0; ITERATE.len()], before: None, last_dt: None }
    }

    /// The iterate of kinematics `k`: each block's components in turn, n
    /// values each.
    fn iterate(&self, k: &pb::SolidKinematics) -> Vec<f64> {
        let reference = self.reference.as_ref().expect("set at the first step");
        let mut v = Vec::with_capacity(ITERATE.iter().map(|b| b.components.len()).sum::<usize>() * k.x.len());
        for block in &ITERATE {
            for &c in block.components {
                if block.from_start {
                    v.extend(c.of(k).iter().zip(c.of(reference)).map(|(a, b)| a - b));
                } else {
                    v.extend_from_slice(c.of(k));
                }
            }
        }
        v
    }

    /// Kinematics `template` (its volumes, interface and normals) with the
    /// iterate `v`'s values. When the solid sends accelerations (the
    /// paper's full Eq. 8), the fluid gets the velocity's mean rate over the
    /// step, (v - v_start) / dt: the acceleration of the solid's momentum
    /// change over the step, which the converged step then balances with the
    /// added mass of the water it moves. (The instantaneous acceleration at
    /// the step's end carries the solid's grid-scale modes, which the
    /// step does not resolve: fed into Eq. 8 the converged steps grew
    /// 1.5-fold per step on the hydrostatic plate.)
    fn kinematics(&self, template: &pb::SolidKinematics, v: &[f64], start: &[f64], dt: f64) -> Bytes {
        let reference = self.reference.as_ref().expect("set at the first step");
        let n = reference.x.len();
        let mut k = template.clone();
        let mut at = 0;
        for block in &ITERATE {
            for (j, &c) in block.components.iter().enumerate() {
                let (part, part0) = (&v[at..at + n], &start[at..at + n]);
                *c.of_mut(&mut k) = if block.from_start { part.iter().zip(c.of(reference)).map(|(u, r)| r + u).collect() } else { part.to_vec() };
                if let Some(&rate) = block.rate.get(j).filter(|r| !r.of(template).is_empty()) {
                    *rate.of_mut(&mut k) = part.iter().zip(part0).map(|(v1, v0)| (v1 - v0) / dt).collect();
                }
                at += n;
            }
        }
        Bytes::from(k.encode_to_vec())
    }

    /// Each block's range in the iterate of n particles.
    fn blocks(n: usize) -> impl Iterator<Item = (usize, std::ops::Range<usize>)> {
        let mut at = 0;
        ITERATE.iter().enumerate().map(move |(b, block)| {
            let len = block.components.len() * n;
            at += len;
            (b, at - len..at)
        })
    }

    /// Each entry's weight: one over its block's scale.
    fn weights(&self, len: usize, n: usize) -> Vec<f64> {
        let mut w = vec![0.0; len];
        for (b, r) in Self::blocks(n) {
            w[r].fill(1.0 / self.scale[b].max(f64::MIN_POSITIVE));
        }
        w
    }

    fn grow_scales(&mut self, v: &[f64], n: usize) {
        for (b, r) in Self::blocks(n) {
            self.scale[b] = self.scale[b].max(norm(&v[r]));
        }
    }

    /// Every block's change within the tolerance of its scale.
    fn settled(&self, x: &[f64], xt: &[f64], n: usize) -> bool {
        let tol = self.settings.tolerance;
        Self::blocks(n).all(|(b, r)| {
            let d = x[r.clone()].iter().zip(&xt[r]).map(|(a, c)| (a - c) * (a - c)).sum::<f64>().sqrt();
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
            self.reference = Some(start.clone());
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
