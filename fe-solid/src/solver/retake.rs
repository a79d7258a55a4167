//! Retakes (contract 2.1): the nodes' state at a step's start kept in
//! memory, with the element forces and stresses of the last evaluation, and
//! put back for the implicit coupling to take the step again.

use super::{FeSolver, Stress, M2, NODES, V2};
use cosim_proto::BlowUp;

/// Everything an Advance changes (the rest is configuration).
#[derive(Default)]
pub(super) struct Kept {
    x: Vec<V2>,
    v: Vec<V2>,
    a: Vec<V2>,
    fluid: Vec<V2>,
    elem_force: Vec<[V2; NODES]>,
    centre: Vec<(M2, Stress)>,
    energy: Vec<f64>,
    bad: Vec<bool>,
    px: Vec<V2>,
    t: f64,
    step: u64,
    blow_up: Option<BlowUp>,
}

cosim_proto::retake_by_copy!(FeSolver; x, v, a, fluid, elem_force, centre, energy, bad, px, t, step, blow_up);
