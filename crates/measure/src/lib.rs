//! Automatic tailor's measurements of A-pose body meshes of any topology.
//!
//! Every landmark is found geometrically, from plane sections of the mesh: no template, no
//! vertex numbering, no segmentation. Circumferences are convex hulls of plane sections (the
//! path of a tape measure); girth planes start at a landmark and are shifted within +-2 cm to
//! the local extreme. Units: the mesh in metres, y up (it is turned about y to face +z); the
//! values in cm and degrees, as GarmentCode's body YAML.
#![warn(missing_docs)]

pub mod curve;
pub mod docs;
pub mod frame;
pub mod geodesic;
pub mod hull;
pub mod measure;
pub mod plausible;
pub mod section;
pub mod segment;

/// The version of the measurement code: bump it when a measurement or landmark of some body
/// changes. The stages that measure bodies (measurements, and drapes and qc, which measure the
/// body of each garment again for its attachments and its slide check) carry it in their
/// parameters' fingerprint, so that a change here remakes what depends on it.
pub const CODE_VERSION: &str = "measure-2";

pub use measure::{
    measure_body, measure_body_with, BodyMeasurements, LegCircRule, MeasureOptions, Unit,
    EXTRA_KEYS, GARMENTCODE_KEYS, LANDMARK_NAMES,
};

/// Why a body could not be measured.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    /// The mesh is no body: too few vertices or faces, or a non-finite coordinate.
    #[error("not a body mesh: {0}")]
    NotABody(String),
    /// The body is not in metres: its height along y is outside a human range.
    #[error("wrong units: {0}")]
    Units(String),
    /// The body is not y up (deeper along z than a body is).
    #[error("wrong orientation: {0}")]
    Orientation(String),
    /// The arms or legs are not where an A-pose has them.
    #[error("not in an A-pose: {0}")]
    Pose(String),
    /// A plane's cut through the body gave no usable loop.
    #[error("section: {0}")]
    Section(String),
    /// A landmark could not be found.
    #[error("landmark: {0}")]
    Landmark(String),
}
