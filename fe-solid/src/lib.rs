//! `fesolid`: a two-dimensional total-Lagrangian finite-element solid, the
//! second solid solver of the workspace. It takes the same `SolidConfig` as
//! the TLSPH solid (less the TLSPH options), so a case runs on either with
//! `solid.solver = "fe"`, and it checks the TLSPH solid with a discretisation
//! that shares none of its numerics.
//!
//! - [`element`]: the nine-node Lagrange quadrilateral (Q9), 3 x 3 Gauss
//!   points, on the square cell of every lattice particle;
//! - [`material`]: first Piola-Kirchhoff stress from F (the paper's Hooke on
//!   Euler-Almansi, St Venant-Kirchhoff, neo-Hookean; plane strain and
//!   plane stress);
//! - [`mesh`]: the nodes and elements of the bodies' rectangles, clamps,
//!   lumped masses;
//! - [`solver`]: explicit central differences, sub-cycled, and what the
//!   contract asks of a solid (coupling set, interface, probes, snapshots,
//!   checkpoints).
//!
//! Why Q9: a bending field is quadratic across a beam, which the Q9 element
//! holds exactly; the bilinear Q4 element locks in shear in bending (a
//! slender cantilever of a few elements through its depth is several times
//! too stiff) unless under-integrated and hourglass-stabilised with a tuned
//! coefficient. The cell's centre node is the lattice particle, so the
//! coupling particles the fluid sees are the TLSPH solid's, and only the
//! mechanics differ.

pub mod element;
pub mod material;
pub mod mesh;
pub mod solver;

pub use solver::{FeError, FeSolver};
pub use cosim_proto::{Checkpointed, Solver};
