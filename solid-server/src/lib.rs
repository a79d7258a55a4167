//! `tlsph`: the total-Lagrangian SPH solid solver of the paper's section 3.
//! A plain library: [`SolidSolver`] is configured from the contract's
//! [`SolidConfig`] and advanced in time; the `solid-server` binary only wraps it.
//!
//! Equations (paper numbering) and where they are:
//! - Eq. 13 first Piola-Kirchhoff stress, Eq. 15-16 Hooke's law, Eq. 17
//!   Euler-Almansi strain, Eq. 18 Green-Lagrange strain: [`stress`]
//! - Eq. 14/19 deformation and displacement gradients, Eq. 20 momentum,
//!   Eq. 21 artificial viscosity: [`forces`]
//! - Eq. 23 interface segment lengths and normals: [`interface`]
//! - Eq. 25-26 initial plate-mode velocity: [`solver::plate_mode_velocity`]
//! - Eq. 24 time step (solid term): [`solver::SolidSolver::stable_dt`]

pub mod forces;
pub mod interface;
pub mod math;
pub mod solver;
pub mod stress;
pub mod verlet;

pub use cosim_proto::{FluidLoads, SolidConfig, SolidKinematics};
pub use solver::{AnySolid, SolidError, SolidSolver, Tlsph};
pub use cosim_proto::{Checkpointed, Solver};
