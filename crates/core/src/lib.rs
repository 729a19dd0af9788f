//! Shared types of garmentgen.
//!
//! - [`mesh`]: indexed triangle meshes and their topology checks;
//! - [`obj`]: Wavefront OBJ reading and writing;
//! - [`artifact`]: content hashes and atomic file writes;
//! - [`labels`]: label vocabularies shared by stages (GarmentCode's body parts);
//! - [`table`]: rows of stage tables and their Parquet files;
//! - [`params`]: range checks of configuration values;
//! - [`stage`]: the contract between a stage and the runner.
//!
//! Nothing here knows about a particular stage.

pub mod artifact;
pub mod labels;
pub mod mesh;
pub mod obj;
pub mod params;
pub mod stage;
pub mod table;

pub use mesh::TriMesh;
