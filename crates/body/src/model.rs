//! The statistical body model: shape from PCA coefficients, arm landmarks, arm posing.

use crate::model_file::{self, ModelMeta};
use crate::part::BodyPart;
use crate::BodyError;
use garmentgen_mesh::TriMesh;
use garmentgen_mesh::{add, cross, dot, norm, scale, sub};

/// Left (+x) or right (−x) side of the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// +x.
    Left = 0,
    /// −x.
    Right = 1,
}

impl Side {
    /// Both sides, left first (their index order).
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
}

/// A body shape in the model's rest pose (MakeHuman's A-pose), before floor alignment.
#[derive(Clone, Debug)]
pub struct BodyShape {
    /// Vertex positions (m, y up), in the model's vertex order.
    pub vertices: Vec<[f64; 3]>,
    /// Shoulder, elbow and wrist joint per side (index `Side as usize`).
    pub joints: [[[f64; 3]; 3]; 2],
}

/// Vertices a landmark is the centroid of.
#[derive(Clone, Debug)]
pub struct Landmark {
    /// Indices into the model's vertices.
    pub vertices: Vec<u32>,
}

impl Landmark {
    /// The landmark on a body of the model: the centroid of its vertices in `vertices`.
    pub fn position(&self, vertices: &[[f64; 3]]) -> [f64; 3] {
        let mut p = [0.0; 3];
        for &v in &self.vertices {
            p = add(p, vertices[v as usize]);
        }
        scale(p, 1.0 / self.vertices.len() as f64)
    }
}

/// The statistical body model. Construct with [`BodyModel::from_bytes`].
pub struct BodyModel {
    /// Where the model comes from and how it was made.
    pub meta: ModelMeta,
    faces: Vec<[u32; 3]>,
    n_vertices: usize,
    mean: Vec<f32>,
    std: Vec<f32>,
    components: Vec<f32>,
    parts: Vec<BodyPart>,
    arm_weights: [Vec<f32>; 2],
    training: Vec<f32>,
    /// Per side: the top of the shoulder (the skin vertex right above the shoulder joint:
    /// GarmentCode's `shoulder_*`) and the wrist (centroid of the ring where arm meets hand).
    shoulder: [Landmark; 2],
    wrist: [Landmark; 2],
    default_arm_angle_deg: f64,
}

impl BodyModel {
    /// Reads a model file (see `model_file` for the layout) and prepares landmarks and skinning.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, BodyError> {
        let raw = model_file::parse(bytes)?;
        if raw.n_joints != 6 {
            return Err(BodyError::Model(format!(
                "expected 6 arm joints, found {}",
                raw.n_joints
            )));
        }
        let parts: Vec<BodyPart> = raw
            .parts
            .iter()
            .map(|&p| {
                BodyPart::from_index(p).ok_or_else(|| BodyError::Model(format!("unknown part {p}")))
            })
            .collect::<Result<_, _>>()?;
        let mesh = TriMesh::new(vec![[0.0; 3]; raw.n_vertices], raw.faces.clone());
        let neighbours = mesh.vertex_neighbours();
        let arm_weights = raw
            .arm_weights
            .map(|w| smooth_blend_weights(&w, &neighbours, 3));
        let mut model = BodyModel {
            meta: raw.meta,
            faces: raw.faces,
            n_vertices: raw.n_vertices,
            mean: raw.mean,
            std: raw.std,
            components: raw.components,
            parts,
            arm_weights,
            training: raw.training,
            shoulder: [Landmark { vertices: vec![] }, Landmark { vertices: vec![] }],
            wrist: [Landmark { vertices: vec![] }, Landmark { vertices: vec![] }],
            default_arm_angle_deg: 0.0,
        };
        let mean_shape = model.shape(&vec![0.0; model.components()]);
        for side in Side::BOTH {
            let (arm, hand) = match side {
                Side::Left => (BodyPart::LeftArm, BodyPart::LeftHand),
                Side::Right => (BodyPart::RightArm, BodyPart::RightHand),
            };
            let ring = |a: BodyPart, b: BodyPart| -> Vec<u32> {
                let mut out: Vec<u32> = (0..model.n_vertices as u32)
                    .filter(|&v| {
                        model.parts[v as usize] == a
                            && neighbours[v as usize]
                                .iter()
                                .any(|&n| model.parts[n as usize] == b)
                    })
                    .collect();
                out.sort_unstable();
                out
            };
            let wrist = ring(arm, hand);
            let armscye = ring(BodyPart::Trunk, arm);
            if wrist.len() < 4 || armscye.len() < 4 {
                return Err(BodyError::Model(format!(
                    "{side:?} arm: no wrist or armscye ring"
                )));
            }
            // the acromion: the trunk or arm vertex closest to the vertical line through the
            // shoulder joint, above it
            let joint = mean_shape.joints[side as usize][0];
            let horizontal = |v: u32| {
                let p = mean_shape.vertices[v as usize];
                (p[0] - joint[0]).hypot(p[2] - joint[2])
            };
            let top = (0..model.n_vertices as u32)
                .filter(|&v| {
                    mean_shape.vertices[v as usize][1] > joint[1]
                        && matches!(model.parts[v as usize], p if p == BodyPart::Trunk || p == arm)
                })
                .min_by(|&a, &b| horizontal(a).total_cmp(&horizontal(b)))
                .ok_or_else(|| {
                    BodyError::Model(format!("{side:?} arm: no skin above the shoulder joint"))
                })?;
            model.shoulder[side as usize] = Landmark {
                vertices: vec![top],
            };
            model.wrist[side as usize] = Landmark { vertices: wrist };
        }
        model.default_arm_angle_deg = model.arm_angle_deg(&mean_shape.vertices, Side::Right);
        Ok(model)
    }

    /// The number of shape components (coefficients of a body).
    pub fn components(&self) -> usize {
        self.std.len()
    }
    /// The number of vertices of every body of the model.
    pub fn vertex_count(&self) -> usize {
        self.n_vertices
    }
    /// The triangles every body of the model shares.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }
    /// The body part of each vertex.
    pub fn parts(&self) -> &[BodyPart] {
        &self.parts
    }
    /// The training bodies' coefficients (in standard deviations), one slice per body.
    pub fn training_coefficients(&self) -> impl Iterator<Item = &[f32]> {
        self.training.chunks_exact(self.components())
    }
    /// The number of training bodies.
    pub fn training_count(&self) -> usize {
        self.training.len() / self.components().max(1)
    }
    /// The arm angle of the mean body: GarmentCode's `arm_pose_angle` (elevation of the line
    /// shoulder → wrist below the horizontal), in degrees.
    pub fn default_arm_angle_deg(&self) -> f64 {
        self.default_arm_angle_deg
    }
    /// The top of the shoulder on `side` (GarmentCode's `shoulder_*`).
    pub fn shoulder_landmark(&self, side: Side) -> &Landmark {
        &self.shoulder[side as usize]
    }
    /// The wrist on `side`: the ring where the arm meets the hand.
    pub fn wrist_landmark(&self, side: Side) -> &Landmark {
        &self.wrist[side as usize]
    }
    /// The arm-chain skinning weight of each vertex (1 on the forearm, blending over the shoulder).
    pub fn arm_weights(&self, side: Side) -> &[f32] {
        &self.arm_weights[side as usize]
    }

    /// The body for PCA coefficients `coeffs` (in standard deviations; missing ones are 0).
    pub fn shape(&self, coeffs: &[f64]) -> BodyShape {
        let m = self.mean.len();
        let mut x: Vec<f64> = self.mean.iter().map(|&v| v as f64).collect();
        for (k, &c) in coeffs.iter().enumerate().take(self.components()) {
            if c == 0.0 {
                continue;
            }
            let s = c * self.std[k] as f64;
            let row = &self.components[k * m..(k + 1) * m];
            for (xi, &ri) in x.iter_mut().zip(row) {
                *xi += s * ri as f64;
            }
        }
        let nv = self.n_vertices;
        let vertices = (0..nv)
            .map(|i| [x[3 * i], x[3 * i + 1], x[3 * i + 2]])
            .collect();
        let j = |i: usize| [x[3 * (nv + i)], x[3 * (nv + i) + 1], x[3 * (nv + i) + 2]];
        BodyShape {
            vertices,
            joints: [[j(0), j(1), j(2)], [j(3), j(4), j(5)]],
        }
    }

    /// GarmentCode's `arm_pose_angle` on one side: the elevation of the line from the shoulder
    /// landmark to the wrist landmark below the horizontal, in degrees.
    pub fn arm_angle_deg(&self, vertices: &[[f64; 3]], side: Side) -> f64 {
        arm_angle_from_points(
            self.shoulder[side as usize].position(vertices),
            self.wrist[side as usize].position(vertices),
        )
    }

    /// Poses both arms so that each side's arm angle is `target_deg`: rotates the arm about the
    /// shoulder joint, around the horizontal axis across the arm (abduction), blended by the
    /// skinning weights (linear-blend skinning with a smoothed shoulder). Returns the posed
    /// vertices and the rotation applied per side (degrees, positive lowers the arm).
    pub fn pose_arms(&self, shape: &BodyShape, target_deg: f64) -> (Vec<[f64; 3]>, [f64; 2]) {
        let mut vertices = shape.vertices.clone();
        let mut applied = [0.0; 2];
        for side in Side::BOTH {
            let s = side as usize;
            let rot = ArmRotation::new(shape.joints[s][0], shape.joints[s][2]);
            let weights = &self.arm_weights[s];
            let landmark_angle = |delta: f64| {
                let moved = |lm: &Landmark| {
                    let mut p = [0.0; 3];
                    for &v in &lm.vertices {
                        p = add(
                            p,
                            rot.apply(
                                shape.vertices[v as usize],
                                weights[v as usize] as f64,
                                delta,
                            ),
                        );
                    }
                    scale(p, 1.0 / lm.vertices.len() as f64)
                };
                arm_angle_from_points(moved(&self.shoulder[s]), moved(&self.wrist[s]))
            };
            // secant iterations on the landmark angle (smooth and monotone in the rotation)
            let mut d0 = 0.0;
            let mut f0 = landmark_angle(d0) - target_deg;
            let mut d1 = -f0;
            let mut f1 = landmark_angle(d1) - target_deg;
            for _ in 0..20 {
                if f1.abs() < 1e-6 || (f1 - f0).abs() < 1e-12 {
                    break;
                }
                let d2 = d1 - f1 * (d1 - d0) / (f1 - f0);
                d0 = d1;
                f0 = f1;
                d1 = d2;
                f1 = landmark_angle(d1) - target_deg;
            }
            applied[s] = d1;
            for (v, p) in vertices.iter_mut().enumerate() {
                let w = weights[v] as f64;
                if w > 0.0 {
                    *p = rot.apply(shape.vertices[v], w, d1);
                }
            }
        }
        (vertices, applied)
    }

    /// A triangle mesh of these vertices with the model's faces.
    pub fn mesh(&self, vertices: Vec<[f64; 3]>) -> TriMesh {
        TriMesh::new(vertices, self.faces.clone())
    }
}

/// Elevation of `wrist - shoulder` below the horizontal, degrees.
pub fn arm_angle_from_points(shoulder: [f64; 3], wrist: [f64; 3]) -> f64 {
    let v = sub(wrist, shoulder);
    (-v[1] / norm(v)).clamp(-1.0, 1.0).asin().to_degrees()
}

/// A rotation of an arm about its shoulder joint, lowering it by a signed angle.
#[derive(Clone, Copy, Debug)]
pub struct ArmRotation {
    pivot: [f64; 3],
    axis: [f64; 3],
}

impl ArmRotation {
    /// The horizontal axis through the shoulder joint, across the arm's horizontal direction
    /// (shoulder joint → wrist joint): turning about it changes the arm's elevation, not its
    /// direction seen from above.
    pub fn new(shoulder_joint: [f64; 3], wrist_joint: [f64; 3]) -> Self {
        let v = sub(wrist_joint, shoulder_joint);
        let h = [v[0], 0.0, v[2]];
        let d = scale(h, 1.0 / norm(h));
        let axis = cross([0.0, 1.0, 0.0], d);
        Self {
            pivot: shoulder_joint,
            axis: scale(axis, 1.0 / norm(axis)),
        }
    }

    /// `p` moved by `weight` times the rotation of `delta_deg` (LBS with two transforms).
    pub fn apply(&self, p: [f64; 3], weight: f64, delta_deg: f64) -> [f64; 3] {
        let (s, c) = delta_deg.to_radians().sin_cos();
        let r = sub(p, self.pivot);
        let k = self.axis;
        // Rodrigues
        let rotated = add(
            add(scale(r, c), scale(cross(k, r), s)),
            scale(k, dot(k, r) * (1.0 - c)),
        );
        let q = add(rotated, self.pivot);
        add(p, scale(sub(q, p), weight))
    }
}

/// Smooths skinning weights over the blend zone (vertices with 0 < w < 1 and their 1-ring) by
/// `iterations` of Jacobi averaging, which removes the creases of hand-painted weights at the
/// shoulder. Vertices fully inside (w = 1 with all neighbours 1) or outside stay fixed.
fn smooth_blend_weights(w: &[f32], neighbours: &[Vec<u32>], iterations: usize) -> Vec<f32> {
    let n = w.len();
    let mut zone = vec![false; n];
    for v in 0..n {
        let wv = w[v];
        if (wv > 0.0 && wv < 1.0) || neighbours[v].iter().any(|&u| w[u as usize] != wv) {
            zone[v] = true;
        }
    }
    let mut cur: Vec<f32> = w.to_vec();
    for _ in 0..iterations {
        let prev = cur.clone();
        for v in 0..n {
            if zone[v] && !neighbours[v].is_empty() {
                let avg: f32 = neighbours[v].iter().map(|&u| prev[u as usize]).sum::<f32>()
                    / neighbours[v].len() as f32;
                cur[v] = 0.5 * prev[v] + 0.5 * avg;
            }
        }
    }
    cur
}
