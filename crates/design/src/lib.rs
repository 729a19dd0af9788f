//! GarmentCode's design space (../shared/notes/design-space.md §4): parameter files in
//! GarmentCode's YAML format, a seeded sampler with GarmentCodeData's rule (the default with
//! probability `default_prob`, otherwise a uniform draw that excludes it), the rules that reject
//! parameter combinations before anything is built, and the body parameters the garment
//! programs read (GarmentCode's body YAML plus its derived quantities). Lengths in centimetres,
//! angles in degrees.
#![warn(missing_docs)]

pub mod body;
pub mod design;
pub mod rules;
pub mod sampler;
pub mod space;
pub mod value;

pub use body::BodyParams;
pub use design::Design;
pub use rules::{check_combination, Rejection};
pub use sampler::sample;
pub use space::{DesignSpace, Kind, Leaf, SpaceError};
pub use value::Value;
