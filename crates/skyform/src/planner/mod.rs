//! Formation planning: the artificial potential field with the virtual force
//! (docs/model.md) and the uniform grid used to find neighbours.

pub mod apf;
pub mod cbf;
pub mod field;
pub mod grid;
pub mod keep_right;
pub mod obstacle;
pub mod shape;
pub mod spheres;

pub use apf::{Apf, ApfParams, Neighbours, Obstacle, VfMode, VirtualForce, VirtualForceRule};
pub use cbf::CbfParams;
pub use grid::NeighbourGrid;
pub use keep_right::{Gate, ObstacleSlide};
pub use spheres::SphereIndex;
