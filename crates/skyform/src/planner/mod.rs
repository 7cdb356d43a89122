//! Formation planning: the artificial potential field with the virtual force (spec §3)
//! and the uniform grid used to find neighbours.

pub mod apf;
pub mod grid;

pub use apf::{Apf, ApfParams, Obstacle, VfMode, VirtualForce, VirtualForceRule};
pub use grid::{NeighbourGrid, SphereIndex};
