//! The paper's scheme (section 4): one exchange per fluid step.

use super::{CouplingScheme, Stable};

pub struct Staggered {
    /// The solid sub-cycles inside the fluid's step instead of everyone
    /// taking the smaller stable step.
    pub subcycle: bool,
}

impl CouplingScheme for Staggered {
    /// Eq. 24: dt = min(dt_f, dt_s); with sub-cycling the fluid's alone.
    fn step_size(&self, s: Stable) -> f64 {
        if self.subcycle {
            s.fluid
        } else {
            s.fluid.min(s.solid)
        }
    }
}
