//! A garment's drape on its body, between the box mesh and the solver: the cloth scene with
//! its attachments (GarmentCodeData's, from the body's measurements), the body colliders and
//! the part meshes tangled panels are dragged onto (from the body's segmentation), the material,
//! and the retry policy. Knows nothing of files or the runner: the drapes stage reads the box
//! mesh and the body and calls [`prepare`] and [`drape`]; `garmentgen bench garments` does the
//! same on its fixed set of garments.
//! Units: centimetres for the cloth, metres for body meshes (as their files).

#![warn(missing_docs)]

mod coarse;
mod held;
mod run;
mod settings;
mod setup;

pub use coarse::{cloth_of, coarse_cloth, labelled_body};
pub use held::{held_slide, HOLDING_LABELS};
pub use run::{attempt, drape, passes, Attempt, Drape, DrapeControl, Unlimited};
pub use settings::{Backend, DrapeSettings, Material};
pub use setup::{
    attachment_plane, colliders, labelled, part_meshes, prepare, AttachmentPlane, BoxMeshCloth,
    CoarseCloth, DrapeBody, DrapeSetup, ATTACHMENT_LABELS,
};

/// Why a drape could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DrapeError {
    /// A setting of `[stages.drapes]` out of its range (the message names the key).
    #[error("{0}")]
    Settings(String),
    /// The box mesh or the body cannot be draped (the message says which and why).
    #[error("{0}")]
    Input(String),
    /// The backend asked for is not there (no GPU adapter) or failed.
    #[error("{0}")]
    Backend(String),
    /// Its control asked it to stop.
    #[error("the drape was cancelled")]
    Cancelled,
    /// A position or velocity became non-finite.
    #[error("the simulation diverged (a position or velocity is not finite) at frame {frame} (speed limit {max_velocity_cm_s} cm/s)")]
    Diverged {
        /// The frame it diverged at.
        frame: u32,
        /// The speed limit it ran under (cm/s).
        max_velocity_cm_s: f32,
    },
}
