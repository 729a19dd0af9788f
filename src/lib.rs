//! garmentgen: synthetic datasets of draped made-to-measure garments.
//!
//! The root package is the runner and the command line: [`config`] reads pipeline.toml,
//! [`registry`] builds the stages it names, [`runner`] brings their artifacts up to date.

pub mod bench;
pub mod bench_accuracy;
pub mod bench_browse;
pub mod bench_garments;
pub mod browse;
pub mod config;
pub mod docs;
pub mod export;
pub mod registry;
pub mod runner;
pub mod slurm;
pub mod stats;
