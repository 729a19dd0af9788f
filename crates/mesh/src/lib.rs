//! Triangle meshes as garmentgen's domain crates share them, with nothing else: no tables, no
//! stage contract, no hashing (those are in garmentgen-core).
//!
//! - [`TriMesh`] and its [`Topology`] checks, with small vector helpers on `[f64; 3]`;
//! - [`obj`]: Wavefront OBJ reading and writing (positions, faces, UVs);
//! - [`labels`]: label vocabularies shared by stages (GarmentCode's body parts);
//! - [`surface`]: points drawn on a surface uniformly by area;
//! - [`scan`]: what a depth scanner sees of a garment, with its artefacts;
//! - [`ply`]: point clouds as binary PLY.

#![warn(missing_docs)]

pub mod labels;
pub mod obj;
pub mod ply;
pub mod scan;
pub mod surface;
mod trimesh;

pub use trimesh::{add, cross, dot, norm, scale, sub, Topology, TriMesh};
