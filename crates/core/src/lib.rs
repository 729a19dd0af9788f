//! Shared types of garmentgen's runner and stages.
//!
//! - [`artifact`]: content hashes and atomic file writes;
//! - [`table`]: rows of stage tables and their Parquet files;
//! - [`params`]: range checks of configuration values;
//! - [`stage`]: the contract between a stage and the runner.
//!
//! Nothing here knows about a particular stage. Meshes, OBJ files and body-part labels are in
//! garmentgen-mesh, which the domain crates use without this crate's Parquet stack.
#![warn(missing_docs)]

pub mod artifact;
pub mod params;
pub mod stage;
pub mod table;
