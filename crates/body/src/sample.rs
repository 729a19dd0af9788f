//! Sampling bodies: a shape from the model's distribution, an arm angle around the A-pose, and
//! the checks every sampled body passes (height range, no arm through the body).

use crate::intersect::{self_intersections, SelfIntersections};

/// The hash grid cell of the self-intersection check of sampled bodies (metres: about two edge
/// lengths of the model's mesh).
pub const SELF_INTERSECTION_CELL_M: f64 = 0.02;
use crate::model::{BodyModel, Side};
use crate::part::BodyPart;
use crate::BodyError;
use garmentgen_mesh::TriMesh;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Where shape coefficients come from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum ShapeDistribution {
    /// Anny's own phenotype distribution: a training body picked uniformly, plus Gaussian jitter
    /// of `bandwidth` standard deviations per component (a kernel density estimate). Keeps the
    /// two sexes and the height–weight correlation of the calibrated distribution.
    Empirical {
        /// The jitter (standard deviations of each component).
        bandwidth: f64,
    },
    /// GarmentCodeData's rule: every coefficient ~ N(0, sigma²) in standard deviations.
    Gaussian {
        /// The spread (standard deviations of each component).
        sigma: f64,
    },
}

/// How bodies are sampled.
#[derive(Clone, Debug)]
pub struct SamplerConfig {
    /// Where the shape coefficients come from.
    pub distribution: ShapeDistribution,
    /// Arm angles are uniform in default ± this, degrees.
    pub arm_angle_range_deg: f64,
    /// Bodies outside this height range are redrawn (metres).
    pub height_range_m: (f64, f64),
    /// Give up after this many draws.
    pub max_draws: u32,
}

/// A posed, floor-aligned sampled body.
#[derive(Clone, Debug)]
pub struct SampledBody {
    /// Its shape coefficients (standard deviations of each component).
    pub coefficients: Vec<f64>,
    /// GarmentCode `arm_pose_angle` of the posed mesh (right side), degrees.
    pub arm_angle_deg: f64,
    /// The same on the left side.
    pub arm_angle_left_deg: f64,
    /// The sampled offset from the model's default arm angle, degrees.
    pub arm_offset_deg: f64,
    /// Rotation applied at each shoulder (left, right), degrees.
    pub shoulder_rotation_deg: [f64; 2],
    /// The posed mesh (m, y up), standing on y = 0.
    pub mesh: TriMesh,
    /// Its height (m).
    pub height_m: f64,
    /// Draws rejected before this one, with their reasons.
    pub rejected: Vec<String>,
    /// Where the body passes through itself: none for a sampled body (the sampler redraws
    /// those), found for the mean body.
    pub self_intersections: SelfIntersections,
}

/// Shifts vertices so that the lowest one is at y = 0; returns the shift.
pub fn align_to_floor(vertices: &mut [[f64; 3]]) -> f64 {
    let min_y = vertices.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min);
    for p in vertices.iter_mut() {
        p[1] -= min_y;
    }
    -min_y
}

/// Number of face pairs where an arm (with its hand) passes through another part of the body.
pub fn arm_intersections(mesh: &TriMesh, parts: &[BodyPart]) -> usize {
    self_intersections(mesh, parts, SELF_INTERSECTION_CELL_M).arm_face_pairs()
}

/// The model's mean body at its default arm angle, floor-aligned.
pub fn mean_body(model: &BodyModel) -> SampledBody {
    let coefficients = vec![0.0; model.components()];
    let shape = model.shape(&coefficients);
    let mut vertices = shape.vertices;
    align_to_floor(&mut vertices);
    let (lo, hi) = bounds_y(&vertices);
    let mesh = model.mesh(vertices);
    SampledBody {
        arm_angle_deg: model.arm_angle_deg(&mesh.positions, Side::Right),
        arm_angle_left_deg: model.arm_angle_deg(&mesh.positions, Side::Left),
        arm_offset_deg: 0.0,
        shoulder_rotation_deg: [0.0; 2],
        height_m: hi - lo,
        self_intersections: self_intersections(&mesh, model.parts(), SELF_INTERSECTION_CELL_M),
        mesh,
        coefficients,
        rejected: Vec::new(),
    }
}

fn bounds_y(v: &[[f64; 3]]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[1]), hi.max(p[1]))
        })
}

/// The body of `coefficients` with its arms turned `arm_offset_deg` from the model's default
/// angle, floor-aligned: the mesh a sampled body with these values has (bit for bit), without
/// the sampler's checks.
pub fn posed_body(model: &BodyModel, coefficients: &[f64], arm_offset_deg: f64) -> TriMesh {
    let shape = model.shape(coefficients);
    let target = model.default_arm_angle_deg() + arm_offset_deg;
    let (mut vertices, _) = model.pose_arms(&shape, target);
    align_to_floor(&mut vertices);
    model.mesh(vertices)
}

/// Draws one body from `seed`. The same seed and model give bit-identical output.
pub fn sample_body(
    model: &BodyModel,
    cfg: &SamplerConfig,
    seed: u64,
) -> Result<SampledBody, BodyError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = model.components();
    let mut rejected = Vec::new();
    for _ in 0..cfg.max_draws.max(1) {
        let coefficients: Vec<f64> = match cfg.distribution {
            ShapeDistribution::Gaussian { sigma } => {
                let n = Normal::new(0.0, sigma.max(0.0))
                    .map_err(|e| BodyError::Model(e.to_string()))?;
                (0..k).map(|_| n.sample(&mut rng)).collect()
            }
            ShapeDistribution::Empirical { bandwidth } => {
                let n = Normal::new(0.0, bandwidth.max(0.0))
                    .map_err(|e| BodyError::Model(e.to_string()))?;
                let count = model.training_count();
                if count == 0 {
                    return Err(BodyError::Model(
                        "the model has no training bodies for the empirical distribution".into(),
                    ));
                }
                let pick = rng.random_range(0..count);
                let base = model.training_coefficients().nth(pick).expect("in range");
                base.iter()
                    .map(|&c| c as f64 + n.sample(&mut rng))
                    .collect()
            }
        };
        let offset = if cfg.arm_angle_range_deg > 0.0 {
            rng.random_range(-cfg.arm_angle_range_deg..=cfg.arm_angle_range_deg)
        } else {
            0.0
        };
        let shape = model.shape(&coefficients);
        let target = model.default_arm_angle_deg() + offset;
        let (mut vertices, rotation) = model.pose_arms(&shape, target);
        align_to_floor(&mut vertices);
        let (lo, hi) = bounds_y(&vertices);
        let height = hi - lo;
        if !(cfg.height_range_m.0..=cfg.height_range_m.1).contains(&height) {
            rejected.push(format!(
                "height {height:.3} m outside [{}, {}]",
                cfg.height_range_m.0, cfg.height_range_m.1
            ));
            continue;
        }
        if vertices.iter().any(|p| !p.iter().all(|x| x.is_finite())) {
            rejected.push("non-finite vertex".into());
            continue;
        }
        let mesh = model.mesh(vertices);
        // an arm through the body, a leg through the other, a fold through itself: no garment
        // has a consistent inside on such a body
        let crossings = self_intersections(&mesh, model.parts(), SELF_INTERSECTION_CELL_M);
        if crossings.face_pairs() > 0 {
            rejected.push(format!("passes through itself ({})", crossings.describe()));
            continue;
        }
        return Ok(SampledBody {
            arm_angle_deg: model.arm_angle_deg(&mesh.positions, Side::Right),
            arm_angle_left_deg: model.arm_angle_deg(&mesh.positions, Side::Left),
            arm_offset_deg: offset,
            shoulder_rotation_deg: rotation,
            height_m: height,
            mesh,
            coefficients,
            rejected,
            self_intersections: crossings,
        });
    }
    Err(BodyError::Exhausted {
        attempts: cfg.max_draws,
        last_reason: rejected.pop().unwrap_or_default(),
    })
}
