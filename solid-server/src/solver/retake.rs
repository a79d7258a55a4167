//! Retakes (contract 2.1): the solid's state at a step's start kept in
//! memory, and put back for the implicit coupling to take the step again.
//! The derived arrays (F, the stresses and their packed copies) are kept
//! too, so a rewind needs no evaluation.

use super::SolidSolver;
use crate::forces::V2;
use crate::stress::{StressState, M2};
use cosim_proto::BlowUp;

/// Everything an Advance changes (the rest is configuration).
#[derive(Default)]
pub(super) struct Kept {
    x: Vec<V2>,
    v: Vec<V2>,
    a: Vec<V2>,
    u: Vec<V2>,
    f: Vec<M2>,
    pk1: Vec<M2>,
    jfit: Vec<M2>,
    state: Vec<StressState>,
    fluid_acc: Vec<V2>,
    ghost_acc: Vec<V2>,
    t: f64,
    step: u64,
    blow_up: Option<BlowUp>,
}

cosim_proto::retake_by_copy!(SolidSolver; x, v, a, u, f, pk1, jfit, state, fluid_acc, ghost_acc, t, step, blow_up);
