//! How garments are draped: the settings of `[stages.drapes]` (GarmentCodeData's defaults).

use garmentgen_sim::SimParams;
use serde::{Deserialize, Serialize};

use crate::DrapeError;

/// Where garments drape: `[stages.drapes] backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// rayon, all cores.
    Cpu,
    /// wgpu: Vulkan, Metal, DX12, software adapters included; an error without one.
    Gpu,
    /// A hardware GPU when there is one, else the CPU, said once per drape.
    Auto,
}

impl Backend {
    /// The name in pipeline.toml.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
            Backend::Auto => "auto",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A fabric, by its bending stiffness: GarmentCodeData's three property files. The name is the
/// one in pipeline.toml and drapes.parquet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Material {
    /// Bending stiffness 1.
    Soft,
    /// Bending stiffness 100.
    MidBending,
    /// Bending stiffness 500.
    MinimalBending,
}

impl Material {
    /// The three, in GarmentCodeData's order.
    pub const ALL: [Material; 3] = [
        Material::Soft,
        Material::MidBending,
        Material::MinimalBending,
    ];

    /// The name in pipeline.toml and drapes.parquet.
    pub fn name(self) -> &'static str {
        match self {
            Material::Soft => "soft",
            Material::MidBending => "mid_bending",
            Material::MinimalBending => "minimal_bending",
        }
    }

    /// The solver's bending stiffness `bend_ke` (GarmentCodeData's values: the names are its
    /// own, "minimal_bending" the stiffest).
    pub fn bending_stiffness(self) -> f32 {
        match self {
            Material::Soft => 1.0,
            Material::MidBending => 100.0,
            Material::MinimalBending => 500.0,
        }
    }
}

impl std::fmt::Display for Material {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `[stages.drapes]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DrapeSettings {
    /// "cpu", "gpu" or "auto" (see [`Backend`]).
    pub backend: Backend,
    /// Frame limit (1/60 s each).
    pub max_frames: u32,
    /// Frames before gravity switches on.
    pub zero_gravity_frames: u32,
    /// Frame at which attachments are released at the latest.
    pub attachment_frames: u32,
    /// Attachments are released as soon as the garment is static under them (after the
    /// gravity-free frames) instead of at `attachment_frames` (GarmentCodeData's schedule:
    /// always there); the drape is then static no sooner than 5 frames after the release.
    pub release_attachments_when_static: bool,
    /// XPBD substeps per frame of 1/60 s.
    pub substeps: u32,
    /// Static when fewer than `static_fraction` of the vertices move more than
    /// `static_threshold_cm` in a frame.
    pub static_threshold_cm: f32,
    /// See `static_threshold_cm`.
    pub static_fraction: f32,
    /// Materials drawn in equal shares: names from soft, mid_bending, minimal_bending.
    pub materials: Vec<Material>,
    /// Garment–garment collisions (point–triangle, edge–edge), the intersection filter and the
    /// drag of tangled panels towards their body part.
    pub self_collision: bool,
    /// A region of the garment that crossing edges cut off from the rest (a fold pushed
    /// through a layer) is pushed back through it, when it holds at most this share of the
    /// garment's vertices (0: no untangling, as GarmentCodeData).
    pub untangle_share: f32,
    /// Speed limit of every particle (cm/s; GarmentCodeData: 25), the main stabiliser while
    /// seams close and the garment falls onto the body.
    pub max_velocity_cm_s: f32,
    /// A drape that fails GarmentCodeData's checks (not static at the frame limit, or more
    /// garment edges through the body or through the garment than the two limits below) is
    /// draped once more from the start under this lower speed limit (cm/s; 0: no second
    /// attempt), when the time left under the sample's time limit is at least what the first
    /// took. The second attempt is kept when it passes, else the first. GarmentCodeData
    /// re-simulates its failed drapes once too, with the same settings.
    pub retry_max_velocity_cm_s: f32,
    /// The limits of the retry test: the qc stage's (the pipeline's configuration sets them
    /// from `[stages.qc]`).
    pub retry_max_body_intersections: u64,
    /// See `retry_max_body_intersections`.
    pub retry_max_self_intersections: u64,
    /// Drape a box mesh of the same pattern this many times coarser first (edges this many
    /// times longer, about its square fewer vertices), then the garment itself from the coarse
    /// drape's shape (1: no coarse drape). The coarse drape closes the seams, falls onto the
    /// body and finds its place (see `coarse_max_frames` and `coarse_rest_window_frames`); the
    /// garment only has to settle its finer folds, released, within what is left of
    /// `max_frames`.
    pub coarse_resolution_factor: f64,
    /// The coarse drape ends after this many frames at the latest (within `max_frames`,
    /// leaving the garment's own drape a frame at least). Past `attachment_frames` it goes on
    /// released: a coarse frame costs a quarter to an eighth of a fine one, so a garment that
    /// slides or creeps into place for hundreds of frames after its release does so on the
    /// coarse mesh.
    pub coarse_max_frames: u32,
    /// Released, the coarse drape also ends at rest: when over a window of this many frames
    /// fewer than `static_fraction` of its vertices moved more than `coarse_rest_cm` from where
    /// they were at the window's start. A coarse mesh that jitters in place (never static by
    /// the per-frame test) is at rest; one that slides or creeps is not. The garment has found
    /// its place, and what is left (the finer folds) is the garment's own drape to settle.
    /// 0: only static or at `coarse_max_frames`.
    pub coarse_rest_window_frames: u32,
    /// The distance (largest coordinate change, cm) a vertex of the coarse drape may move over
    /// a rest window and still count as at rest.
    pub coarse_rest_cm: f32,
    /// XPBD substeps per frame of the coarse drape (0: `substeps`, as the garment's own). Fewer
    /// make the coarse mesh hang softer: XPBD with one projection per substep converges a column
    /// of springs the less the more springs it has, so the garment's own mesh, with about
    /// `coarse_resolution_factor` times as many along a column, stretches more under its weight
    /// than the coarse one at the same substeps, and sags on when it takes over
    /// (docs/drapes/speed.md). Left out of the parameters' hash at 0, so that drapes made
    /// before the option keep their fingerprints.
    #[serde(skip_serializing_if = "is_zero")]
    pub coarse_substeps: u32,
    /// The second attempt (see `retry_max_velocity_cm_s`) drapes the garment's own mesh from
    /// the start, without the coarse drape, where the first had one: a coarse mesh's tangles
    /// are inherited by the garment, and a retry through the same coarse mesh meets them again.
    /// Left out of the parameters' hash when false (the default), so that drapes made before
    /// the option keep their fingerprints.
    #[serde(skip_serializing_if = "is_false")]
    pub retry_without_coarse: bool,
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl Default for DrapeSettings {
    fn default() -> Self {
        Self {
            backend: Backend::Auto,
            max_frames: 2400,
            zero_gravity_frames: 10,
            attachment_frames: 400,
            release_attachments_when_static: true,
            substeps: 10,
            static_threshold_cm: 0.04,
            static_fraction: 0.015,
            materials: Material::ALL.to_vec(),
            self_collision: true,
            untangle_share: SimParams::default().untangle_share,
            max_velocity_cm_s: SimParams::default().max_velocity_cm_s,
            retry_max_velocity_cm_s: 15.0,
            retry_max_body_intersections: 35,
            retry_max_self_intersections: 300,
            coarse_resolution_factor: 2.0,
            coarse_max_frames: 1200,
            coarse_rest_window_frames: 0,
            coarse_rest_cm: 0.5,
            coarse_substeps: 0,
            retry_without_coarse: false,
        }
    }
}

impl DrapeSettings {
    /// Checks every field; the message names the key under `[stages.drapes]`.
    pub fn validate(&self) -> Result<(), DrapeError> {
        let bad = |m: String| Err(DrapeError::Settings(m));
        if self.materials.is_empty() {
            return bad(
                "stages.drapes.materials: give at least one of soft, mid_bending, minimal_bending"
                    .into(),
            );
        }
        // the wording of the configuration loader's range checks (garmentgen-core's params)
        let range = |key: &str, v: f64, r: std::ops::RangeInclusive<f64>, what: &str| {
            if v.is_nan() || !r.contains(&v) {
                return bad(format!(
                    "stages.drapes.{key}: {v} is outside {}-{} ({what})",
                    r.start(),
                    r.end()
                ));
            }
            Ok(())
        };
        range(
            "substeps",
            self.substeps as f64,
            1.0..=1000.0,
            "substeps per frame",
        )?;
        range(
            "max_frames",
            self.max_frames as f64,
            1.0..=1e6,
            "frames of 1/60 s",
        )?;
        range(
            "zero_gravity_frames",
            self.zero_gravity_frames as f64,
            0.0..=1e6,
            "frames",
        )?;
        range(
            "attachment_frames",
            self.attachment_frames as f64,
            0.0..=1e6,
            "frames",
        )?;
        range(
            "static_threshold_cm",
            self.static_threshold_cm as f64,
            1e-6..=10.0,
            "cm per frame",
        )?;
        range(
            "static_fraction",
            self.static_fraction as f64,
            0.0..=1.0,
            "a share of the vertices",
        )?;
        if !(self.max_velocity_cm_s > 0.0 && self.max_velocity_cm_s <= 1000.0) {
            return bad(format!(
                "stages.drapes.max_velocity_cm_s: {} is outside 0-1000 cm/s (0 excluded)",
                self.max_velocity_cm_s
            ));
        }
        if !(0.0..=1000.0).contains(&self.retry_max_velocity_cm_s) {
            return bad(format!(
                "stages.drapes.retry_max_velocity_cm_s: {} is outside 0-1000 cm/s (0: no second attempt)",
                self.retry_max_velocity_cm_s
            ));
        }
        if !(1.0..=8.0).contains(&self.coarse_resolution_factor) {
            return bad(format!(
                "stages.drapes.coarse_resolution_factor: {} is outside 1-8 (1: no coarse drape)",
                self.coarse_resolution_factor
            ));
        }
        range(
            "coarse_max_frames",
            self.coarse_max_frames as f64,
            1.0..=1e6,
            "frames of the coarse drape",
        )?;
        range(
            "coarse_rest_window_frames",
            self.coarse_rest_window_frames as f64,
            0.0..=1e6,
            "frames; 0: no rest test",
        )?;
        range(
            "coarse_substeps",
            self.coarse_substeps as f64,
            0.0..=1000.0,
            "substeps per frame of the coarse drape; 0: substeps",
        )?;
        range(
            "coarse_rest_cm",
            self.coarse_rest_cm as f64,
            1e-6..=100.0,
            "cm over a rest window",
        )?;
        if !(0.0..=0.5).contains(&self.untangle_share) {
            return bad(format!(
                "stages.drapes.untangle_share: {} is outside 0-0.5",
                self.untangle_share
            ));
        }
        Ok(())
    }

    /// Whether garments drape coarse first.
    pub fn coarse_first(&self) -> bool {
        self.coarse_resolution_factor > 1.0
    }

    /// The material a garment drapes in: drawn by its seed, in equal shares of `materials`.
    pub fn material_of(&self, seed: u64) -> Result<Material, DrapeError> {
        let n = self.materials.len() as u64;
        (n > 0)
            .then(|| self.materials[(seed % n) as usize])
            .ok_or_else(|| DrapeError::Settings("stages.drapes.materials: none given".into()))
    }

    /// The solver's parameters for a garment of bending stiffness `bend_ke`.
    pub fn sim_params(&self, bend_ke: f32) -> SimParams {
        SimParams {
            bend_ke,
            substeps: self.substeps,
            max_frames: self.max_frames,
            zero_gravity_frames: self.zero_gravity_frames,
            attachment_frames: self.attachment_frames,
            release_when_static: self.release_attachments_when_static,
            static_threshold: self.static_threshold_cm,
            static_fraction: self.static_fraction,
            self_collision: self.self_collision,
            untangle_share: self.untangle_share,
            max_velocity_cm_s: self.max_velocity_cm_s,
            ..SimParams::default()
        }
    }
}
