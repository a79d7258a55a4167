//! `wcsph`: the weakly-compressible SPH fluid solver of the paper's section 2,
//! with dummy-particle walls (Adami et al. 2012) that may move and that may be
//! the solid solver's coupling particles, in two or three dimensions from
//! one source ([`Fluid`]`<D>`, its vectors `sph::math`'s). A plain library:
//! [`AnyFluid`] is configured from the contract's [`FluidConfig`] (which
//! names the dimension) and advanced in time; the `fluid-server` binary only
//! wraps it in gRPC.
//!
//! Equations (paper numbering) and where they are:
//! - Eq. 3 Tait equation of state, Eq. 9 its inverse: [`eos`]
//! - Eq. 4 continuity, Eq. 5 momentum, Eq. 6-7 artificial viscosity: [`forces`]
//! - Eq. 8 dummy-particle pressure: [`boundary`]
//! - Eq. 22-23 interface force, momentum-conserving option: [`coupling`]
//! - prescribed wall motion (section 5.1's cosine, a time series): [`motion`]
//! - Eq. 24 time step (fluid terms): [`solver::Fluid::stable_dt`]
//! - beyond the paper, the kernel-gradient correction (option): [`correction`]

pub mod boundary;
pub mod correction;
pub mod coupling;
pub mod eos;
pub mod forces;
pub mod motion;
pub mod particles;
pub mod probes;
pub mod solver;

pub use cosim_proto::{Checkpointed, Solver};
pub use cosim_proto::{FluidConfig, FluidLoads, SolidKinematics};
pub use solver::{AnyFluid, Fluid, FluidError, FluidSolver};
