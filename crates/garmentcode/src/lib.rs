//! GarmentCode's pattern construction (../shared/notes/design-space.md §2, §3), ported to Rust:
//! the geometry of edges (lines, circular arcs, quadratic and cubic Béziers with edge-relative
//! control points), a vertex and edge arena in which edges share vertices as GarmentCode's
//! mutable vertex lists do, panels with their 3-D placement, interfaces and the stitch
//! matching that splits edges so that seams meet vertex to vertex, and the garment programs
//! built on them. Everything is in centimetres and the panel's 2-D frame (x right, y up).

pub mod checks;
pub mod curve;
pub mod garment;
pub mod interface;
pub mod operators;
pub mod optimize;
pub mod panel;
pub mod programs;
pub mod sampling;
pub mod sketch;

pub use garment::Garment;
pub use sketch::Sketch;

/// A construction failed (GarmentCode raises: the design is rejected and resampled).
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("{0}")]
    Geometry(String),
    #[error(transparent)]
    Design(#[from] garmentgen_design::design::DesignError),
    #[error(transparent)]
    Body(#[from] garmentgen_design::body::BodyError),
}

pub type P2 = [f64; 2];
pub type V3 = [f64; 3];
