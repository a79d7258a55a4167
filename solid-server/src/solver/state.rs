//! SaveState / RestoreState: the solid's state between two Advance calls,
//! for checkpoints: positions, velocities and accelerations, the fluid's
//! loads and the clocks. Everything else is the reference configuration
//! (Configure rebuilds it) or follows from the positions (the deformation
//! gradient and the stresses, recomputed on restore; the accelerations are
//! then put back, since they also depend on the velocities of the half
//! step, before the closing kick).

use super::{SolidError, Tlsph};
use crate::math::Vector;
use cosim_proto::{digest, SolverState, StateArrays};
use prost::Message;

pub const FORMAT: &str = "cosim.solid-server.state";
pub const VERSION: u32 = 1;

/// The components of each vector in turn (x, y[, z]).
fn flat<const D: usize>(v: &[Vector<D>]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flat_map(|p| p.iter().copied())
}

impl<const D: usize> Tlsph<D> {
    fn config_digest(&self) -> u64 {
        digest(&self.cfg.encode_to_vec())
    }

}

impl<const D: usize> cosim_proto::Checkpointed for Tlsph<D> {
    /// The state a later RestoreState continues from bit for bit.
    fn save_state(&self) -> SolverState {
        let mut a = StateArrays::default();
        a.put("x", flat(&self.x)).put("v", flat(&self.v)).put("a", flat(&self.a)).put("fluid_acc", flat(&self.fluid_acc)).put("t", [self.t]);
        a.put_integers("step", [self.step]);
        SolverState::of_arrays(FORMAT, VERSION, self.t, self.step, self.config_digest(), &a)
    }

    /// Takes a state SaveState gave under the same configuration; the stable
    /// step after it.
    fn restore_state(&mut self, s: &SolverState) -> Result<f64, SolidError> {
        let a = s.arrays(FORMAT, VERSION, self.config_digest()).map_err(SolidError::State)?;
        let n = self.len();
        let read = |name: &str| -> Result<Vec<Vector<D>>, SolidError> {
            let v = a.values(name, Some(D * n)).map_err(|e| SolidError::State(format!("state not restored: {e}")))?;
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(SolidError::State(format!("state not restored: `{name}`[{i}] is not finite"))),
                None => Ok(v.chunks_exact(D).map(Vector::<D>::from_column_slice).collect()),
            }
        };
        let (x, v, acc, fluid) = (read("x")?, read("v")?, read("a")?, read("fluid_acc")?);
        let t = a.scalar("t").ok().filter(|t| t.is_finite()).ok_or_else(|| SolidError::State("state not restored: `t` missing or not finite".into()))?;
        let step = a.integers("step", Some(1)).map_err(SolidError::State)?[0];
        (self.x, self.v, self.fluid_acc, self.t, self.step) = (x, v, fluid, t, step);
        // F, the stresses and their packed copies at the stored positions.
        self.accelerations();
        self.a = acc;
        self.blow_up = None;
        Ok(self.stable_dt())
    }
}
