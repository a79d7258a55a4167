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
pub mod server;
pub mod solver;
pub mod stress;

pub use cosim_proto::{FluidLoads, SolidConfig, SolidKinematics};
pub use solver::{SolidError, SolidSolver};

/// A contract shape as the lattice code's (a polygon's vertices paired up to
/// the shorter of its two coordinate lists).
pub fn shape(k: &cosim_proto::shape::Kind) -> sph::Shape {
    use cosim_proto::shape::Kind;
    match k {
        Kind::Rect(r) => sph::Shape::Rect(sph::Rect::new(r.x0, r.y0, r.x1, r.y1)),
        Kind::Circle(c) => sph::Shape::Circle { cx: c.cx, cy: c.cy, r: c.r },
        Kind::Polygon(p) => sph::Shape::Polygon(p.x.iter().zip(&p.y).map(|(&x, &y)| [x, y]).collect()),
    }
}
