//! What both solvers share: smoothing kernels, the cell-linked-list neighbour
//! search and particle lattices. Plain data, no I/O.

pub mod kernel;
pub mod lattice;
pub mod math;
pub mod mls;
pub mod neighbours;
pub mod periodic;
pub mod reduce;
pub mod shape;
pub mod viscosity;

pub use kernel::{Kernel, KernelKind};
pub use lattice::{check_lattice_size, fill_rect, tank_walls, tile_rect, wall_layers, walls_within_reach, Rect};
pub use neighbours::{CellGrid, PairVisitor};
pub use periodic::Periods;
pub use shape::Shape;
pub use viscosity::{ArtificialViscosity, ConstantDensityViscosity};
