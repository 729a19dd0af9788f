//! Triangle meshes as garmentgen's domain crates share them, with nothing else: no tables, no
//! stage contract, no hashing (those are in garmentgen-core).
//!
//! - [`TriMesh`] and its [`Topology`] checks, with small vector helpers on `[f64; 3]`;
//! - [`obj`]: Wavefront OBJ reading and writing (positions, faces, UVs);
//! - [`labels`]: label vocabularies shared by stages (GarmentCode's body parts);
//! - [`surface`]: points drawn on a surface uniformly by area;
//! - [`scan`]: what a depth scanner sees of a garment, with its artefacts;
//! - [`ply`]: point clouds as binary PLY;
//! - [`ply_mesh`]: triangle meshes (with per-corner UVs) as binary PLY;
//! - [`mesh_file`]: OBJ or PLY by the file's extension, read the same way.

#![warn(missing_docs)]

pub mod labels;
pub mod mesh_file;
pub mod obj;
pub mod ply;
mod ply_format;
pub mod ply_mesh;
pub mod scan;
pub mod surface;
mod trimesh;

pub use trimesh::{add, cross, dot, norm, scale, sub, Topology, TriMesh};

/// A small deterministic generator (SplitMix64) for the tests: numbers uniform in [0, 1).
#[cfg(test)]
pub(crate) fn splitmix(mut state: u64) -> impl FnMut() -> f64 {
    move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}
