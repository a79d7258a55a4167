//! Coupling schemes: how long a coupling step is, and what one step
//! exchanges. The run's loop asks its scheme for a step and nothing else, so
//! a scheme is added as a file here, a variant of [`Scheme`], and the case
//! key that selects it (`case/schema.rs`).
//!
//! - [`Staggered`]: the paper's section 4, one exchange per fluid step at
//!   Eq. 24's dt (optionally the solid sub-cycling inside it).
//! - [`MultiRate`]: k fluid steps per exchange (option).
//! - [`Implicit`]: either step length, each step sub-iterated until the
//!   interface converges (option).

mod acceleration;
mod exchange;
mod implicit;
mod multi_rate;
mod staggered;

pub use exchange::{exchange, staggered_exchange, timed_advance, Answer, Coupled, Exchanged, StepAnswers};
pub use implicit::Implicit;
pub use multi_rate::MultiRate;
pub use staggered::Staggered;

use crate::case::Coupling;
use crate::participant::Party;

/// The solvers' stable steps as last reported (Eq. 24's two terms), s.
#[derive(Debug, Clone, Copy)]
pub struct Stable {
    pub fluid: f64,
    pub solid: f64,
}

/// A coupling scheme.
pub trait CouplingScheme {
    /// The length of the next coupling step from the solvers' stable steps
    /// (before it is cut to end at an output time).
    fn step_size(&self, stable: Stable) -> f64;
}

/// The schemes a case can declare (`[coupling]`).
pub enum Scheme {
    Staggered(Staggered),
    MultiRate(MultiRate),
    /// Its step length is the explicit scheme's of the same case.
    Implicit(Box<Scheme>, Box<Implicit>),
}

impl Scheme {
    pub fn from_case(c: &Coupling) -> Scheme {
        let explicit = if c.fluid_substeps == 1 { Scheme::Staggered(Staggered { subcycle: c.subcycle }) } else { Scheme::MultiRate(MultiRate { fluid_steps: c.fluid_substeps, subcycle: c.subcycle }) };
        match c.implicit() {
            Some(settings) => Scheme::Implicit(Box::new(explicit), Box::new(Implicit::new(settings))),
            None => explicit,
        }
    }

    fn scheme(&self) -> &dyn CouplingScheme {
        match self {
            Scheme::Staggered(s) => s,
            Scheme::MultiRate(s) => s,
            Scheme::Implicit(s, _) => s.scheme(),
        }
    }

    pub fn step_size(&self, stable: Stable) -> f64 {
        self.scheme().step_size(stable)
    }

    /// One coupling step over [t, t + dt] (the explicit schemes exchange
    /// once per coupling step and differ in its length).
    pub async fn step<F: Party, S: Party>(&mut self, c: &mut Coupled<'_, F, S>, step: u64, t: f64, dt: f64, probes: bool) -> Result<StepAnswers, String> {
        match self {
            Scheme::Staggered(_) | Scheme::MultiRate(_) => staggered_exchange(c, step, t, dt, probes).await,
            Scheme::Implicit(_, i) => i.step(c, step, t, dt, probes).await,
        }
    }
}
