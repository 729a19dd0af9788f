//! XPBD cloth simulation of box meshes draped on a body (GarmentCodeData's simulator, §2 of
//! ../shared/notes/sim-pipeline.md): stretch springs with the pattern's rest lengths, dihedral
//! bending, body contacts with thickness and friction, half-space attachments, damping and a
//! speed limit, gravity-free first frames, static-equilibrium detection, self-collision with the intersection filter and the drag of
//! tangled panels towards their body part. CPU backend (rayon).
//! Units: centimetres, seconds.

#![warn(missing_docs)]

pub mod bvh;
pub mod gpu;
mod kernels;
mod lanes;
pub mod scenes;
pub mod selfcontact;
pub mod solver;
pub mod vec;

pub use bvh::BodyBvh;
pub use solver::{Attachment, ClothScene, FrameStats, Outcome, PartMeshes, SimParams, Solver};
