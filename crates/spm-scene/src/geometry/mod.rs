//! The box, its particle lattice with boundary facets, the surface cells of its faces, the
//! neighbour search and the mirror images of symmetry faces.

mod axis_box;
mod boundary;
mod lattice;
mod neighbors;
pub mod surface;
pub mod symmetry;

pub use axis_box::{AxisBox, Face};
pub use boundary::{BoundarySection, FaceType};
pub use lattice::{Facet, LatticeSpec, Particles, LENGTH_RANGE, MAX_JITTER};
pub use neighbors::Neighbors;
