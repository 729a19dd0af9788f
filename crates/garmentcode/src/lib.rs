//! GarmentCode's pattern construction (../shared/notes/design-space.md §2, §3), ported to Rust:
//! the geometry of edges (lines, circular arcs, quadratic and cubic Béziers with edge-relative
//! control points), a vertex and edge arena in which edges share vertices as GarmentCode's
//! mutable vertex lists do, panels with their 3-D placement, interfaces and the stitch
//! matching that splits edges so that seams meet vertex to vertex, and the garment programs
//! built on them. Everything is in centimetres and the panel's 2-D frame (x right, y up).

#![warn(missing_docs)]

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
    /// The geometry cannot be built (the message says where and why).
    #[error("{0}")]
    Geometry(String),
    /// A design parameter is missing or of the wrong kind.
    #[error(transparent)]
    Design(#[from] garmentgen_design::design::DesignError),
    /// The body's measurements are missing or invalid.
    #[error(transparent)]
    Body(#[from] garmentgen_design::body::BodyError),
}

/// A point or vector in a panel's plane (cm).
pub type P2 = [f64; 2];
/// A point or vector in 3-D (cm).
pub type V3 = [f64; 3];
