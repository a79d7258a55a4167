//! Retakes (contract 2.1): the solid's state at a step's start kept in
//! memory, and put back for the implicit coupling to take the step again.
//! The derived arrays (F, the stresses and their packed copies) are kept
//! too, so a rewind needs no evaluation.

use super::Tlsph;
use crate::math::{Matrix, Vector};
use crate::stress::StressState;
use cosim_proto::BlowUp;

/// Everything an Advance changes (the rest is configuration).
#[derive(Default)]
pub(super) struct Kept<const D: usize> {
    x: Vec<Vector<D>>,
    v: Vec<Vector<D>>,
    a: Vec<Vector<D>>,
    u: Vec<Vector<D>>,
    f: Vec<Matrix<D>>,
    pk1: Vec<Matrix<D>>,
    jfit: Vec<Matrix<D>>,
    state: Vec<StressState<D>>,
    fluid_acc: Vec<Vector<D>>,
    ghost_acc: Vec<Vector<D>>,
    t: f64,
    step: u64,
    blow_up: Option<BlowUp>,
}

cosim_proto::retake_by_copy!(const D; Tlsph<D>; x, v, a, u, f, pk1, jfit, state, fluid_acc, ghost_acc, t, step, blow_up);
