//! Multi-rate option: the fluid takes k of its stable steps per exchange.
//! Between exchanges the fluid moves the solid's coupling particles as
//! extrapolated from the exchange (x + v tau + a tau^2 / 2) and the solid
//! takes the whole interval at its own step under the fluid's last loads.

use super::{CouplingScheme, Stable};

pub struct MultiRate {
    /// k, fluid steps per exchange (> 1).
    pub fluid_steps: u32,
    pub subcycle: bool,
}

/// The span is taken this much short of k fluid steps so that the fluid's
/// step, shrinking a little as the flow speeds up, still fits k times.
const SHORT: f64 = 0.995;

impl CouplingScheme for MultiRate {
    /// k fluid steps (fewer if the solid does not sub-cycle and its step is
    /// shorter), capped by the solid's step unless it sub-cycles.
    fn step_size(&self, s: Stable) -> f64 {
        let k = self.fluid_steps;
        let m = if self.subcycle { k } else { ((s.solid / s.fluid).floor() as u32).clamp(1, k) };
        let span = SHORT * s.fluid * m as f64;
        if self.subcycle {
            span
        } else {
            span.min(s.solid)
        }
    }
}
