//! The coarse box mesh a garment drapes first: the same pattern meshed with edges
//! `coarse_resolution_factor` times longer, labelled like the garment's box mesh, and the
//! embedding of the garment's vertices in it.

use garmentgen_boxmesh::embed::{embed, Embedding};
use garmentgen_boxmesh::parts::{vertex_body_parts, LabelledBody, BODY_PARTS};
use garmentgen_boxmesh::{box_mesh, BoxMesh, BoxMeshParams};
use garmentgen_pattern::Specification;

use crate::{BoxMeshCloth, DrapeBody, DrapeError};

/// A box mesh as the drape needs it, with its vertices' labels and body parts (from the body's
/// segmentation, as the meshes stage labels them).
pub fn cloth_of(mesh: &BoxMesh, body: &LabelledBody) -> BoxMeshCloth {
    let parts = vertex_body_parts(mesh, Some(body));
    let mut labels: Vec<Vec<&str>> = vec![Vec::new(); mesh.positions.len()];
    for (label, ids) in &mesh.labels {
        for &v in ids {
            labels[v as usize].push(label);
        }
    }
    BoxMeshCloth {
        positions: mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect(),
        faces: mesh.faces.clone(),
        rest_lengths: mesh
            .rest_lengths
            .iter()
            .map(|&(a, b, l)| (a, b, l as f32))
            .collect(),
        labels: labels
            .iter()
            .map(|l| (!l.is_empty()).then(|| l.join(",")))
            .collect(),
        body_parts: parts
            .iter()
            .map(|&p| Some(BODY_PARTS[p as usize].to_string()))
            .collect(),
    }
}

/// The body with its segmentation as the box mesher labels against it.
pub fn labelled_body(body: &DrapeBody) -> Result<LabelledBody, DrapeError> {
    match body.segmentation {
        Some(text) => LabelledBody::from_segmentation_json(&body.mesh.positions, text)
            .map_err(|e| DrapeError::Input(format!("body segmentation: {e}"))),
        None => Ok(LabelledBody::from_segmentation(
            &body.mesh.positions,
            std::iter::empty(),
        )),
    }
}

/// The coarse cloth of `spec` and where the garment's box mesh (made with `fine`, with
/// `fine_vertices` vertices) lies on it: the pattern meshed again at `factor` times the edge
/// length (no refinement below the coarse size), labelled against `body`.
pub fn coarse_cloth(
    spec: &Specification,
    fine: &BoxMeshParams,
    fine_vertices: usize,
    factor: f64,
    body: &DrapeBody,
) -> Result<(BoxMeshCloth, Vec<Embedding>), DrapeError> {
    let mesh_err = |what: &str, e: garmentgen_boxmesh::MeshError| {
        DrapeError::Input(format!("{what} box mesh: {e}"))
    };
    let garment = box_mesh(spec, fine).map_err(|e| mesh_err("the garment's", e))?;
    if garment.positions.len() != fine_vertices {
        return Err(DrapeError::Input(format!(
            "the pattern meshes into {} vertices, the garment's box mesh has {fine_vertices} (made with other settings?)",
            garment.positions.len()
        )));
    }
    let params = BoxMeshParams {
        resolution_cm: fine.resolution_cm * factor,
        ..*fine
    };
    let coarse = box_mesh(spec, &params).map_err(|e| mesh_err("the coarse", e))?;
    let embedding =
        embed(&garment, &coarse).map_err(|e| DrapeError::Input(format!("coarse mesh: {e}")))?;
    Ok((cloth_of(&coarse, &labelled_body(body)?), embedding))
}
