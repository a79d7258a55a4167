//! One exchange of the paper's section 4 over [t, t + dt]:
//! the fluid advances with the solid's coupling particles at step n as
//! dummies (Eq. 8-9) and answers the pressure and force on the interface
//! (Eq. 22-23); the solid advances under those loads and answers its
//! coupling particles at n + 1. Each message is logged as it passes.

use crate::participant::{Participant, Party, Role};
use crate::sinks::mcap::{RunLog, Topic};
use crate::sinks::summary::RunSummary;
use crate::wire::{check_partner_data, AdvanceAnswer, AdvanceRequest};
use bytes::Bytes;
use cosim_proto as pb;
use std::time::Instant;

/// The two participants of a coupled run and what passes between them:
/// served solvers in a run, solver libraries in this process in tests.
pub struct Coupled<'a, F = Participant, S = Participant> {
    pub fluid: &'a mut F,
    pub solid: &'a mut S,
    /// The solid's coupling particles as it last answered them, encoded
    /// (forwarded as they came: `wire`).
    pub kinematics: Bytes,
    pub log: Option<&'a mut RunLog>,
    pub log_every: u64,
    pub summary: &'a mut RunSummary,
    /// The coupling particles (the solid's Configure answer).
    pub n_coupling: usize,
}

/// A solver's answer to one Advance.
pub struct Answer {
    pub stable_dt: f64,
    pub stats: pb::StepStats,
    pub probes: Option<Vec<f64>>,
}

/// What a coupling step brought back; no solid answer when the fluid blew up
/// (the run then does not drive the solid).
pub struct StepAnswers {
    pub fluid: Answer,
    pub solid: Option<Answer>,
}

impl StepAnswers {
    /// The first blow-up of the step, named after its solver.
    pub fn blow_up(&self, fluid: &str, solid: &str) -> Option<crate::sinks::summary::BlowUp> {
        let of = |a: &Answer, who: &str| a.stats.blow_up.as_ref().map(|b| crate::sinks::summary::BlowUp::new(who, b));
        of(&self.fluid, fluid).or_else(|| self.solid.as_ref().and_then(|s| of(s, solid)))
    }
}

/// One Advance of `p`, timed and counted in the summary; the partner's data
/// it answered, and the rest of its answer.
pub async fn timed_advance(p: &mut impl Party, summary: &mut RunSummary, req: AdvanceRequest) -> Result<(Bytes, Answer), String> {
    let rpc0 = Instant::now();
    let a: AdvanceAnswer = p.advance(req).await?;
    let stats = a.stats.unwrap_or_default();
    summary.record(p.role(), &stats, rpc0.elapsed().as_secs_f64());
    Ok((a.partner.unwrap_or_default(), Answer { stable_dt: a.stable_dt, stats, probes: a.probes.map(|p| p.values) }))
}

/// What one take of an exchange brought back: the answers, the loads the
/// fluid sent, and the kinematics the solid answered (None when the fluid
/// blew up and the solid was not driven).
pub struct Exchanged {
    pub answers: StepAnswers,
    pub loads: Bytes,
    pub kinematics: Option<Bytes>,
}

/// The paper's exchange: one final take with the solid's last kinematics,
/// whose answer is the next step's.
pub async fn staggered_exchange<F: Party, S: Party>(c: &mut Coupled<'_, F, S>, step: u64, t: f64, dt: f64, probes: bool) -> Result<StepAnswers, String> {
    let header = pb::StepHeader { step, t, dt, ..Default::default() };
    let e = exchange(c, &header, c.kinematics.clone(), probes).await?;
    if let Some(k) = e.kinematics {
        c.kinematics = k;
    }
    Ok(e.answers)
}

/// One take over [t, t + dt] as `header` says (its step, times and `take`):
/// the fluid with `kinematics` as the solid's coupling particles, the solid
/// with the loads the fluid answered. Both answers are checked before they
/// go on, and every message is logged as it passes (under a retake, the
/// solid's answer too: `Topic::SolidAnswer`).
pub async fn exchange<F: Party, S: Party>(c: &mut Coupled<'_, F, S>, header: &pb::StepHeader, kinematics: Bytes, probes: bool) -> Result<Exchanged, String> {
    let (step, t, dt, take) = (header.step, header.t, header.dt, header.take);
    let mut log = c.log.as_deref_mut().filter(|_| step.is_multiple_of(c.log_every));
    if let Some(l) = log.as_mut() {
        l.write(Topic::Step, t, header);
        l.write_encoded(Topic::SolidToFluid, t, kinematics.clone());
    }
    let req = AdvanceRequest { t, dt, partner: Some(kinematics), probes, take };
    let (loads, fluid) = timed_advance(c.fluid, c.summary, req).await?;
    if fluid.stats.blow_up.is_none() {
        check_partner_data(false, &loads, c.n_coupling).map_err(|e| format!("{} sent bad loads at step {step}, t = {t} s: {e}", c.fluid.name()))?;
    }
    if let Some(l) = log.as_mut() {
        l.write_encoded(Topic::FluidToSolid, t + dt, loads.clone());
        l.write(Topic::stats(Role::Fluid), t + dt, &fluid.stats);
    }
    c.summary.note_penetration(step, &fluid.stats);
    if fluid.stats.blow_up.is_some() {
        return Ok(Exchanged { answers: StepAnswers { fluid, solid: None }, loads, kinematics: None });
    }
    let req = AdvanceRequest { t, dt, partner: Some(loads.clone()), probes, take };
    let (kinematics, solid) = timed_advance(c.solid, c.summary, req).await?;
    if solid.stats.blow_up.is_none() {
        check_partner_data(true, &kinematics, c.n_coupling).map_err(|e| format!("{} sent bad kinematics at step {step}, t = {} s: {e}", c.solid.name(), t + dt))?;
    }
    if let Some(l) = log.as_mut() {
        l.write(Topic::stats(Role::Solid), t + dt, &solid.stats);
        if take != pb::Take::Final as i32 {
            l.write_encoded(Topic::SolidAnswer, t + dt, kinematics.clone());
        }
    }
    Ok(Exchanged { answers: StepAnswers { fluid, solid: Some(solid) }, loads, kinematics: Some(kinematics) })
}
