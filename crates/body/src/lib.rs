//! Human bodies for garmentgen: a statistical body model (a PCA of adult bodies drawn from the
//! Anny model's phenotype distribution), shape sampling, arm posing by linear-blend skinning,
//! body-part segmentation, imported meshes and the geometric checks a body must pass.
//!
//! Units: metres; y up, +z forward (the body faces +z), the body's left is +x.
//! Nothing here touches files: the model comes in as bytes, meshes go out as values.
#![warn(missing_docs)]

pub mod import;
pub mod intersect;
pub mod model;
mod model_file;
pub mod part;
pub mod sample;

pub use model::{BodyModel, BodyShape, Side};
pub use part::BodyPart;

/// Errors of the body domain.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    /// The body model's data is not what it should be.
    #[error("body model: {0}")]
    Model(String),
    /// An imported body was rejected (the message names it).
    #[error("{0}")]
    Import(String),
    /// The sampler drew no body that passed its checks within its limit.
    #[error("no valid body after {attempts} draws: {last_reason}")]
    Exhausted {
        /// The draws made.
        attempts: u32,
        /// Why the last one was rejected.
        last_reason: String,
    },
}
