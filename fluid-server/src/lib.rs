//! `wcsph`: the weakly-compressible SPH fluid solver of the paper's section 2,
//! with dummy-particle walls (Adami et al. 2012) that may move and that may be
//! the solid solver's coupling particles. A plain library: [`FluidSolver`] is
//! configured from the contract's [`FluidConfig`] and advanced in time; the
//! `fluid-server` binary only wraps it in gRPC.
//!
//! Equations (paper numbering) and where they are:
//! - Eq. 3 Tait equation of state, Eq. 9 its inverse: [`eos`]
//! - Eq. 4 continuity, Eq. 5 momentum, Eq. 6-7 artificial viscosity: [`forces`]
//! - Eq. 8 dummy-particle pressure: [`boundary`]
//! - Eq. 22-23 interface force, momentum-conserving option: [`coupling`]
//! - Eq. 24 time step (fluid terms): [`solver::FluidSolver::stable_dt`]
//! - beyond the paper, the kernel-gradient correction (option): [`correction`]

pub mod boundary;
pub mod correction;
pub mod coupling;
pub mod eos;
pub mod forces;
pub mod particles;
pub mod probes;
pub mod server;
pub mod solver;

pub use cosim_proto::{FluidConfig, FluidLoads, SolidKinematics};
pub use solver::{FluidError, FluidSolver};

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
