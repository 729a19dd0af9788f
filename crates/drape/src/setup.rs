//! From a box mesh and its body to a drape ready to run: the cloth scene, the body colliders
//! and part meshes (from the body's segmentation), the attachments (from the body's
//! measurements), the material.

use garmentgen_measure::BodyMeasurements;
use garmentgen_mesh::TriMesh;
use garmentgen_sim::selfcontact::{BODY_PARTS, NO_PART};
use garmentgen_sim::{Attachment, BodyBvh, ClothScene, PartMeshes, SimParams, Solver};

use crate::{DrapeError, DrapeSettings, Material};

/// The edge labels a garment is attached by while it settles (GarmentCodeData's).
pub const ATTACHMENT_LABELS: [&str; 4] = [
    "lower_interface",
    "left_collar",
    "right_collar",
    "strapless_top",
];

/// A box mesh as the drape needs it (cm).
#[derive(Clone, Debug)]
pub struct BoxMeshCloth {
    /// Vertex positions (cm).
    pub positions: Vec<[f32; 3]>,
    /// Triangles (indices into `positions`).
    pub faces: Vec<[u32; 3]>,
    /// Every edge (i < j) with its rest length (cm).
    pub rest_lengths: Vec<(u32, u32, f32)>,
    /// Per vertex: its edge labels, comma-separated (lower_interface, left_collar, ...).
    pub labels: Vec<Option<String>>,
    /// Per vertex: its body part (body, left_arm, right_arm, left_leg, right_leg).
    pub body_parts: Vec<Option<String>>,
}

/// The body a garment drapes on: its mesh (metres, y up), its segmentation in GarmentCode's
/// JSON layout (`{part: [vertex, ...]}`, optional) and its measurements.
pub struct DrapeBody<'a> {
    /// The body mesh (metres, y up).
    pub mesh: &'a TriMesh,
    /// GarmentCode's segmentation JSON, where the body has one.
    pub segmentation: Option<&'a str>,
    /// The body's measurements (they place the attachments).
    pub measurements: &'a BodyMeasurements,
}

/// The half-space a labelled edge is held in until the attachments are released (cm, the body's
/// frame): `point` on its plane, `normal` towards the allowed side, `kd` its damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttachmentPlane {
    /// A point on the plane (cm).
    pub point: [f32; 3],
    /// The unit normal, towards the allowed side.
    pub normal: [f32; 3],
    /// The attachment's damping.
    pub kd: f32,
}

/// GarmentCodeData's attachment of `label` on a body with measurements `m` (cm) whose lowest
/// point is at `floor_cm`: waistbands (`lower_interface`) above the waist line, strapless tops
/// above the armscye depth, collars inside the neck width. An error names a measurement the
/// plane needs that `m` lacks (or that is not finite).
pub fn attachment_plane(
    label: &str,
    m: &BodyMeasurements,
    floor_cm: f32,
) -> Result<AttachmentPlane, DrapeError> {
    let g = |k: &str| match m.get(k) {
        Some(v) if v.is_finite() => Ok(v as f32),
        Some(v) => Err(DrapeError::Input(format!(
            "the body's measurement {k} is {v}: the {label} attachment needs it"
        ))),
        None => Err(DrapeError::Input(format!(
            "the body has no measurement {k}: the {label} attachment needs it"
        ))),
    };
    let top = || -> Result<f32, DrapeError> { Ok(floor_cm + g("height")? - g("head_l")?) };
    Ok(match label {
        "lower_interface" => AttachmentPlane {
            point: [0.0, top()? - g("waist_line")?, 0.0],
            normal: [0.0, 1.0, 0.0],
            kd: 10.0,
        },
        "right_collar" => AttachmentPlane {
            point: [-(g("neck_w")? - 2.0) / 2.0, 0.0, 0.0],
            normal: [1.0, 0.0, 0.0],
            kd: 0.0,
        },
        "left_collar" => AttachmentPlane {
            point: [(g("neck_w")? - 2.0) / 2.0, 0.0, 0.0],
            normal: [-1.0, 0.0, 0.0],
            kd: 0.0,
        },
        _ => AttachmentPlane {
            point: [0.0, top()? - g("armscye_depth")?, 0.0],
            normal: [0.0, 1.0, 0.0],
            kd: 0.0,
        },
    })
}

/// The vertices carrying `label` among per-vertex comma-separated labels.
pub fn labelled(labels: &[Option<String>], label: &str) -> Vec<u32> {
    labels
        .iter()
        .enumerate()
        .filter(|(_, l)| {
            l.as_deref()
                .is_some_and(|l| l.split(',').any(|x| x == label))
        })
        .map(|(i, _)| i as u32)
        .collect()
}

/// The coarse box mesh a garment drapes first, and where the garment's vertices lie on it.
pub struct CoarseCloth {
    /// The coarse box mesh as a cloth.
    pub scene: ClothScene,
    /// Per coarse vertex: its body part (`garmentgen_sim::selfcontact::NO_PART`: none).
    pub vertex_parts: Vec<u8>,
    /// Per vertex of the garment: a coarse face and weights (see garmentgen_boxmesh::embed).
    pub embedding: Vec<garmentgen_boxmesh::embed::Embedding>,
}

/// A drape ready to run (see [`prepare`]).
pub struct DrapeSetup {
    /// The garment's box mesh as a cloth, with its attachments.
    pub scene: ClothScene,
    /// The body to collide with (cm).
    pub body: BodyBvh,
    /// The body without its arms, for the vertices that collide with it alone (skirts' and
    /// trousers'); None when no vertex does.
    pub no_arms: Option<BodyBvh>,
    /// The body parts' meshes, which tangled vertices are dragged onto.
    pub meshes: PartMeshes,
    /// Per garment vertex: its body part (`garmentgen_sim::selfcontact::NO_PART`: none).
    pub vertex_parts: Vec<u8>,
    /// The solver's parameters.
    pub sim: SimParams,
    /// The fabric drawn for this garment.
    pub material: Material,
    /// The attachment labels used.
    pub attachments: Vec<&'static str>,
    /// The coarse cloth draped first, when the settings ask for one.
    pub coarse: Option<CoarseCloth>,
}

impl DrapeSetup {
    /// A CPU solver at the drape's start.
    pub fn solver(&self) -> Solver<'_> {
        Solver::new(
            &self.scene,
            &self.body,
            self.no_arms.as_ref(),
            self.sim.clone(),
        )
        .with_body_parts(self.vertex_parts.clone(), &self.meshes)
    }

    /// A CPU solver at the coarse drape's start (None without a coarse cloth).
    pub fn coarse_solver(&self) -> Option<Solver<'_>> {
        let c = self.coarse.as_ref()?;
        Some(
            Solver::new(
                &c.scene,
                &self.body,
                self.no_arms.as_ref(),
                self.sim.clone(),
            )
            .with_body_parts(c.vertex_parts.clone(), &self.meshes),
        )
    }
}

/// The attachments of a cloth with per-vertex `labels` on a body with measurements `m` whose
/// lowest point is at `floor_cm`, and the labels used.
fn attachments_of(
    labels: &[Option<String>],
    m: &BodyMeasurements,
    floor_cm: f32,
) -> Result<(Vec<Attachment>, Vec<&'static str>), DrapeError> {
    let mut attachments = Vec::new();
    let mut used = Vec::new();
    for label in ATTACHMENT_LABELS {
        let ids = labelled(labels, label);
        if ids.is_empty() {
            continue;
        }
        let AttachmentPlane { point, normal, kd } = attachment_plane(label, m, floor_cm)?;
        attachments.push(Attachment {
            label: label.into(),
            vertices: ids,
            point,
            normal,
            ke: 1000.0,
            kd,
        });
        used.push(label);
    }
    Ok((attachments, used))
}

/// Per vertex: its body part index (`NO_PART`: none) and whether it leaves the arms out of its
/// collider (skirts and trousers).
fn parts_of(body_parts: &[Option<String>]) -> (Vec<u8>, Vec<bool>) {
    let parts = body_parts
        .iter()
        .map(|p| {
            p.as_deref()
                .and_then(|p| BODY_PARTS.iter().position(|b| *b == p))
                .map_or(NO_PART, |i| i as u8)
        })
        .collect();
    let ignore_arms = body_parts
        .iter()
        .map(|p| p.as_deref().is_some_and(|p| p.ends_with("_leg")))
        .collect();
    (parts, ignore_arms)
}

fn check_counts(cloth: &BoxMeshCloth, what: &str) -> Result<(), DrapeError> {
    let n = cloth.positions.len();
    if cloth.labels.len() != n || cloth.body_parts.len() != n {
        return Err(DrapeError::Input(format!(
            "{what}: {n} vertices, but {} labels and {} body parts",
            cloth.labels.len(),
            cloth.body_parts.len()
        )));
    }
    Ok(())
}

/// Everything the drape of `cloth` on `body` needs, in `material`, with the solver settings of
/// `settings`.
pub fn prepare(
    settings: &DrapeSettings,
    cloth: BoxMeshCloth,
    body: &DrapeBody,
    material: Material,
    coarse: Option<(BoxMeshCloth, Vec<garmentgen_boxmesh::embed::Embedding>)>,
) -> Result<DrapeSetup, DrapeError> {
    check_counts(&cloth, "the box mesh")?;
    // the body's floor: heights in the measurements are from the lowest point
    let floor_cm = body.mesh.bounds().0[1] as f32 * 100.0;
    let (attachments, used) = attachments_of(&cloth.labels, body.measurements, floor_cm)?;
    let (vertex_parts, ignore_arms) = parts_of(&cloth.body_parts);
    let coarse = match coarse {
        Some((c, embedding)) => {
            check_counts(&c, "the coarse box mesh")?;
            if embedding.len() != cloth.positions.len() {
                return Err(DrapeError::Input(format!(
                    "the coarse box mesh embeds {} vertices, the garment has {}",
                    embedding.len(),
                    cloth.positions.len()
                )));
            }
            let (attachments, _) = attachments_of(&c.labels, body.measurements, floor_cm)?;
            let (vertex_parts, ignore_arms) = parts_of(&c.body_parts);
            Some(CoarseCloth {
                scene: ClothScene {
                    positions: c.positions,
                    faces: c.faces,
                    rest_lengths: c.rest_lengths,
                    attachments,
                    ignore_arms,
                    pinned: Vec::new(),
                },
                vertex_parts,
                embedding,
            })
        }
        None => None,
    };
    let body_cm: Vec<[f32; 3]> = body
        .mesh
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32 * 100.0))
        .collect();
    let mut all_parts = vertex_parts.clone();
    let mut need_no_arms = ignore_arms.iter().any(|&b| b);
    if let Some(c) = &coarse {
        all_parts.extend(&c.vertex_parts);
        need_no_arms |= c.scene.ignore_arms.iter().any(|&b| b);
    }
    let meshes = part_meshes(&body_cm, &body.mesh.faces, body.segmentation, &all_parts)?;
    let (body_bvh, no_arms) =
        colliders(body_cm, &body.mesh.faces, body.segmentation, need_no_arms)?;

    let scene = ClothScene {
        positions: cloth.positions,
        faces: cloth.faces,
        rest_lengths: cloth.rest_lengths,
        attachments,
        ignore_arms,
        pinned: Vec::new(),
    };
    Ok(DrapeSetup {
        scene,
        body: body_bvh,
        no_arms,
        meshes,
        vertex_parts,
        sim: settings.sim_params(material.bending_stiffness()),
        material,
        attachments: used,
        coarse,
    })
}

type Segmentation = std::collections::BTreeMap<String, Vec<usize>>;

/// The segmentation's parts, each vertex checked against the body mesh's `vertices`.
fn parse_segmentation(text: &str, vertices: usize) -> Result<Segmentation, DrapeError> {
    garmentgen_boxmesh::parts::parse_segmentation(text, vertices)
        .map_err(|e| DrapeError::Input(format!("body segmentation: {e}")))
}

/// The body as a collider, by GarmentCodeData's collision filters from the segmentation
/// (GarmentCode's layout, `{part: [vertex, ...]}`): every garment ignores the faces of the
/// internal mouth and eye geometry (`face_internal`); with `no_arms`, a second collider without
/// the arms, for skirts and trousers. A face belongs to a part when two of its vertices do.
pub fn colliders(
    positions: Vec<[f32; 3]>,
    faces: &[[u32; 3]],
    segmentation: Option<&str>,
    no_arms: bool,
) -> Result<(BodyBvh, Option<BodyBvh>), DrapeError> {
    let (mut arm, mut internal) = (vec![false; positions.len()], vec![false; positions.len()]);
    if let Some(text) = segmentation {
        for (k, ids) in parse_segmentation(text, positions.len())? {
            let flags = if k.ends_with("_arm") {
                &mut arm
            } else if k == "face_internal" {
                &mut internal
            } else {
                continue;
            };
            ids.into_iter().for_each(|i| flags[i] = true);
        }
    }
    let majority =
        |flags: &[bool], f: usize| faces[f].iter().filter(|&&v| flags[v as usize]).count() >= 2;
    let body = BodyBvh::new(positions.clone(), faces.to_vec(), |f| {
        !majority(&internal, f)
    });
    let without_arms =
        no_arms.then(|| BodyBvh::new(positions, faces.to_vec(), |f| !majority(&arm, f)));
    Ok((body, without_arms))
}

/// The body parts that tangled garment panels are dragged onto (GarmentCodeData's reference
/// meshes): for each part some garment vertex belongs to, the body faces whose three vertices
/// are all in it (the segmentation's `{part: [vertex, ...]}`); both legs as one mesh. None
/// without a segmentation.
pub fn part_meshes(
    positions: &[[f32; 3]],
    faces: &[[u32; 3]],
    segmentation: Option<&str>,
    garment_parts: &[u8],
) -> Result<PartMeshes, DrapeError> {
    let mut meshes = PartMeshes {
        body: None,
        left_arm: None,
        right_arm: None,
        legs: None,
    };
    let Some(text) = segmentation else {
        return Ok(meshes);
    };
    let map = parse_segmentation(text, positions.len())?;
    let mesh_of = |names: &[&str]| -> Option<BodyBvh> {
        let mut member = vec![false; positions.len()];
        for name in names {
            for &i in map.get(*name).into_iter().flatten() {
                member[i] = true;
            }
        }
        let keep: Vec<bool> = faces
            .iter()
            .map(|f| f.iter().all(|&v| member[v as usize]))
            .collect();
        keep.iter()
            .any(|&k| k)
            .then(|| BodyBvh::new(positions.to_vec(), faces.to_vec(), |f| keep[f]))
    };
    let used = |p: u8| garment_parts.contains(&p);
    if used(0) {
        meshes.body = mesh_of(&["body"]);
    }
    if used(1) {
        meshes.left_arm = mesh_of(&["left_arm"]);
    }
    if used(2) {
        meshes.right_arm = mesh_of(&["right_arm"]);
    }
    if used(3) || used(4) {
        meshes.legs = mesh_of(&["left_leg", "right_leg"]);
    }
    Ok(meshes)
}

#[cfg(test)]
mod tests {
    /// A triangle labelled face_internal inside a closed body is no collider; the same
    /// triangle labelled as an arm goes only from the collider without arms.
    #[test]
    fn collision_filters_leave_out_internal_faces_and_arms() {
        // a tetrahedron around the origin, and a small triangle inside it
        let mut p = vec![
            [0.0, 10.0, 0.0],
            [-10.0, -5.0, -5.0],
            [10.0, -5.0, -5.0],
            [0.0, -5.0, 10.0],
        ];
        let mut f = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        p.extend([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
        f.push([4, 5, 6]);
        let query = [0.0, 0.2, 0.3];
        let near_inner = |b: &garmentgen_sim::BodyBvh| b.closest(query, 50.0).map(|c| c.face);
        let (all, _) = super::colliders(p.clone(), &f, None, false).unwrap();
        assert_eq!(near_inner(&all), Some(4));
        let seg = r#"{"body": [0, 1, 2, 3], "face_internal": [4, 5, 6]}"#;
        let (body, none) = super::colliders(p.clone(), &f, Some(seg), false).unwrap();
        assert_ne!(near_inner(&body), Some(4));
        assert!(none.is_none());
        let seg = r#"{"body": [0, 1, 2, 3], "left_arm": [4, 5, 6]}"#;
        let (body, no_arms) = super::colliders(p, &f, Some(seg), true).unwrap();
        assert_eq!(near_inner(&body), Some(4));
        assert_ne!(near_inner(&no_arms.unwrap()), Some(4));
    }

    fn measurements(values: Vec<(&'static str, f64)>) -> garmentgen_measure::BodyMeasurements {
        garmentgen_measure::BodyMeasurements {
            values,
            landmarks: Vec::new(),
            planes: Vec::new(),
            yaw_deg: 0.0,
            chest_profile: Vec::new(),
        }
    }

    /// The attachment planes from the measurements (GarmentCodeData's levels), and a body that
    /// lacks one a plane needs is an error naming it, not a plane at 0 cm.
    #[test]
    fn attachment_planes_need_their_measurements() {
        let full = measurements(vec![
            ("height", 170.0),
            ("head_l", 22.0),
            ("waist_line", 40.0),
            ("neck_w", 12.0),
            ("armscye_depth", 20.0),
        ]);
        let waist = super::attachment_plane("lower_interface", &full, -1.0).unwrap();
        assert_eq!(waist.point, [0.0, -1.0 + 170.0 - 22.0 - 40.0, 0.0]);
        let collar = super::attachment_plane("left_collar", &full, -1.0).unwrap();
        assert_eq!(collar.point, [5.0, 0.0, 0.0]);
        let no_waist = measurements(vec![("height", 170.0), ("head_l", 22.0), ("neck_w", 12.0)]);
        let e = super::attachment_plane("lower_interface", &no_waist, 0.0).unwrap_err();
        assert!(e.to_string().contains("no measurement waist_line"), "{e}");
        // a collar needs only the neck width
        assert!(super::attachment_plane("right_collar", &no_waist, 0.0).is_ok());
        let nan_height = measurements(vec![
            ("height", f64::NAN),
            ("head_l", 22.0),
            ("armscye_depth", 20.0),
        ]);
        let e = super::attachment_plane("strapless_top", &nan_height, 0.0).unwrap_err();
        assert!(e.to_string().contains("height is NaN"), "{e}");
    }

    /// A segmentation that is not GarmentCode's layout is an error that says what was expected.
    #[test]
    fn a_bad_segmentation_is_an_error() {
        let p = vec![[0.0; 3]; 3];
        let f = vec![[0, 1, 2]];
        let e = super::colliders(p, &f, Some("[1, 2]"), false)
            .err()
            .expect("an error");
        assert!(e.to_string().contains("part: [vertex"), "{e}");
    }
}
