//! SaveState / RestoreState: node positions, velocities, accelerations,
//! the fluid's forces and the clocks; the rest follows from the
//! configuration (the mesh) or the positions (the stresses, recomputed).

use super::{FeError, FeSolver, V2};
use cosim_proto::{digest, SolverState, StateArrays};
use prost::Message;

pub const FORMAT: &str = "cosim.fe-solid.state";
pub const VERSION: u32 = 1;

fn xy(v: &[V2]) -> impl Iterator<Item = f64> + '_ {
    v.iter().flat_map(|p| [p.x, p.y])
}

impl FeSolver {
    fn config_digest(&self) -> u64 {
        digest(&self.cfg.encode_to_vec())
    }

}

impl cosim_proto::Checkpointed for FeSolver {
    fn save_state(&self) -> SolverState {
        let mut a = StateArrays::default();
        a.put("x", xy(&self.x)).put("v", xy(&self.v)).put("a", xy(&self.a)).put("fluid", xy(&self.fluid)).put("t", [self.t]);
        a.put_integers("step", [self.step]);
        SolverState::of_arrays(FORMAT, VERSION, self.t, self.step, self.config_digest(), &a)
    }

    fn restore_state(&mut self, s: &SolverState) -> Result<f64, FeError> {
        let a = s.arrays(FORMAT, VERSION, self.config_digest()).map_err(FeError::State)?;
        let n = self.x.len();
        let read = |name: &str| -> Result<Vec<V2>, FeError> {
            let v = a.values(name, Some(2 * n)).map_err(|e| FeError::State(format!("state not restored: {e}")))?;
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(FeError::State(format!("state not restored: `{name}`[{i}] is not finite"))),
                None => Ok(v.chunks_exact(2).map(|c| V2::new(c[0], c[1])).collect()),
            }
        };
        let (x, v, acc, fluid) = (read("x")?, read("v")?, read("a")?, read("fluid")?);
        let t = a.scalar("t").ok().filter(|t| t.is_finite()).ok_or_else(|| FeError::State("state not restored: `t` missing or not finite".into()))?;
        let step = a.integers("step", Some(1)).map_err(FeError::State)?[0];
        (self.x, self.v, self.fluid, self.t, self.step) = (x, v, fluid, t, step);
        self.accelerations();
        self.a = acc;
        self.update_particles();
        self.blow_up = None;
        Ok(self.stable_dt())
    }
}
