//! A garment's drape on its body, between the box mesh and the solver: the cloth scene with
//! its attachments (GarmentCodeData's, from the body's measurements), the body colliders and
//! the part meshes tangled panels are dragged onto (from the body's segmentation), the material,
//! and the retry policy. Knows nothing of files or the runner: the drapes stage reads the box
//! mesh and the body and calls [`prepare`] and [`drape`]; `garmentgen bench garments` does the
//! same on its fixed set of garments.
//! Units: centimetres for the cloth, metres for body meshes (as their files).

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
    #[error("{0}")]
    Settings(String),
    #[error("{0}")]
    Input(String),
    #[error("{0}")]
    Backend(String),
    #[error("the drape was cancelled")]
    Cancelled,
    #[error("the simulation diverged (a position or velocity is not finite) at frame {frame} (speed limit {max_velocity_cm_s} cm/s)")]
    Diverged { frame: u32, max_velocity_cm_s: f32 },
}
