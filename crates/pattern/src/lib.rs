//! GarmentCode sewing patterns: the specification JSON ([`spec`]), edge geometry
//! ([`geometry`]), the checks a pattern must pass before meshing ([`check`]) and flat drawings
//! ([`draw`]). Units: centimetres, panel frames y up.

#![warn(missing_docs)]

pub mod check;
pub mod draw;
pub mod geometry;
pub mod spec;

pub use spec::{Curvature, Edge, EdgeRef, Panel, Pattern, Specification, Stitch};

/// A problem with a pattern, naming the panel and edge where it lies.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{}{message}", location(panel, edge))]
pub struct PatternError {
    /// The panel, where the problem lies in one.
    pub panel: Option<String>,
    /// The edge of that panel, where the problem lies in one.
    pub edge: Option<usize>,
    /// What is wrong.
    pub message: String,
}

fn location(panel: &Option<String>, edge: &Option<usize>) -> String {
    match (panel, edge) {
        (Some(p), Some(e)) => format!("panel {p:?}, edge {e}: "),
        (Some(p), None) => format!("panel {p:?}: "),
        _ => String::new(),
    }
}

impl PatternError {
    /// A problem at a panel (and an edge of it).
    pub fn at(panel: &str, edge: Option<usize>, message: impl Into<String>) -> Self {
        Self {
            panel: Some(panel.to_string()),
            edge,
            message: message.into(),
        }
    }
    /// A problem of the whole pattern.
    pub fn general(message: impl Into<String>) -> Self {
        Self {
            panel: None,
            edge: None,
            message: message.into(),
        }
    }
}
