//! Bodies given as meshes (a scan, an SMPL export, GarmentCode's mean_all): checked, put on the
//! floor and segmented from an optional GarmentCode-format segmentation.

use crate::part::{part_from_label, BodyPart};
use crate::sample::align_to_floor;
use crate::BodyError;
use garmentgen_mesh::Topology;
use garmentgen_mesh::TriMesh;
use std::collections::BTreeMap;

/// An imported body, floor-aligned, with its segmentation.
#[derive(Clone, Debug)]
pub struct ImportedBody {
    /// The mesh (m, y up), standing on y = 0.
    pub mesh: TriMesh,
    /// The body part of each vertex.
    pub parts: Vec<BodyPart>,
    /// Its height (m).
    pub height_m: f64,
    /// How far the mesh was moved up to stand on y = 0 (metres).
    pub floor_shift_m: f64,
    /// Its edge and component counts.
    pub topology: Topology,
    /// Vertices the segmentation did not label, labelled from their neighbours.
    pub unlabelled_vertices: usize,
}

/// Checks that a body mesh is in metres with y up, with finite coordinates: a body in
/// millimetres or centimetres, lying down, or with a NaN or huge coordinate is an error naming
/// `name`, before anything sizes a grid or an image from its extent.
pub fn check_body_units(name: &str, mesh: &TriMesh) -> Result<(), BodyError> {
    let err = |m: String| BodyError::Import(format!("{name}: {m}"));
    if mesh.positions.is_empty() {
        return Err(err("the mesh has no vertices".into()));
    }
    if let Some(v) = mesh
        .positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(err(format!(
            "vertex {} has a coordinate that is not a finite number",
            v + 1
        )));
    }
    let (lo, hi) = mesh.bounds();
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let height = ext[1];
    if height > 3.0 {
        let unit = if height > 300.0 {
            "millimetres"
        } else if height > 30.0 {
            "centimetres"
        } else {
            "an unknown unit"
        };
        return Err(err(format!(
            "the body is {height:.1} units tall: it looks like {unit}; bodies must be in metres (y up)"
        )));
    }
    if height < 0.5 {
        return Err(err(format!(
            "the body is only {height:.3} units tall; bodies must be in metres with y up"
        )));
    }
    if ext[2] > height || ext[0] > height * 1.2 {
        return Err(err(format!(
            "extent (x {:.2}, y {:.2}, z {:.2}) m: y is not the tallest axis; bodies must have y up",
            ext[0], ext[1], ext[2]
        )));
    }
    if let Some(v) = mesh
        .positions
        .iter()
        .position(|p| p.iter().any(|c| c.abs() > 100.0))
    {
        return Err(err(format!(
            "vertex {} lies more than 100 m from the origin; bodies must be in metres near it",
            v + 1
        )));
    }
    Ok(())
}

/// How a body mesh stands, from its surface alone (no segmentation needed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orientation {
    /// Separate clusters of the surface (gaps wider than 3 cm along x) in a slab 2–6 % of the
    /// height above the lowest point: 2 for a person standing on two feet.
    pub clusters_at_bottom: usize,
    /// The same in a slab 2–6 % of the height below the highest point: 1 (the head).
    pub clusters_at_top: usize,
    /// How far the soles (the lowest 2 % of the height) lie in front of the ankles (6–9 %)
    /// along +z, in the mesh's unit: several centimetres when the toes point to +z.
    pub feet_forward: f64,
}

/// The surface's standing measures (see [`Orientation`]).
pub fn orientation(mesh: &TriMesh) -> Orientation {
    let (lo, hi) = mesh.bounds();
    let height = (hi[1] - lo[1]).max(1e-12);
    let slab = |a: f64, b: f64| -> Vec<[f64; 3]> {
        mesh.positions
            .iter()
            .filter(|p| p[1] >= a && p[1] <= b)
            .copied()
            .collect()
    };
    let clusters = |points: &[[f64; 3]]| -> usize {
        let mut x: Vec<f64> = points.iter().map(|p| p[0]).collect();
        x.sort_by(f64::total_cmp);
        if x.is_empty() {
            return 0;
        }
        1 + x
            .windows(2)
            .filter(|w| w[1] - w[0] > 0.03 * height / 1.7)
            .count()
    };
    let mean_z = |points: &[[f64; 3]]| -> f64 {
        points.iter().map(|p| p[2]).sum::<f64>() / points.len().max(1) as f64
    };
    let bottom = slab(lo[1] + 0.02 * height, lo[1] + 0.06 * height);
    let top = slab(hi[1] - 0.06 * height, hi[1] - 0.02 * height);
    let soles = slab(lo[1], lo[1] + 0.02 * height);
    let ankles = slab(lo[1] + 0.06 * height, lo[1] + 0.09 * height);
    Orientation {
        clusters_at_bottom: clusters(&bottom),
        clusters_at_top: clusters(&top),
        feet_forward: if soles.is_empty() || ankles.is_empty() {
            0.0
        } else {
            mean_z(&soles) - mean_z(&ankles)
        },
    }
}

/// Checks that a body stands head up and faces +z (y up): an upside-down or turned-round
/// import is an error saying so, before the measurements fail on it in a less telling way.
pub fn check_body_orientation(name: &str, mesh: &TriMesh) -> Result<(), BodyError> {
    let err = |m: String| BodyError::Import(format!("{name}: {m}"));
    let o = orientation(mesh);
    // only a clear reading is an error: feet together or a scan's stand leave it unsaid
    if o.clusters_at_top >= 2 && o.clusters_at_bottom == 1 {
        return Err(err(format!(
            "the body seems upside down: {} separate parts near its top (feet?) and one near \
             its bottom (the head?); bodies must have y up",
            o.clusters_at_top
        )));
    }
    let height = mesh.bounds().1[1] - mesh.bounds().0[1];
    if o.clusters_at_bottom == 2 && o.feet_forward < -0.01 * height {
        return Err(err(format!(
            "the body seems to face -z: its soles lie {:.1} cm behind its ankles; bodies must \
             face +z (turn it 180 degrees about y)",
            -100.0 * o.feet_forward
        )));
    }
    Ok(())
}

/// Checks units, up axis and manifoldness, aligns to the floor and segments. `name` names the
/// source in errors; `segmentation` is `{label: [vertex, ...]}` (GarmentCode's layout, its labels
/// or ours).
pub fn import_body(
    name: &str,
    mut mesh: TriMesh,
    segmentation: Option<&BTreeMap<String, Vec<u32>>>,
) -> Result<ImportedBody, BodyError> {
    let err = |m: String| BodyError::Import(format!("{name}: {m}"));
    check_body_units(name, &mesh)?;
    check_body_orientation(name, &mesh)?;
    let (lo, hi) = mesh.bounds();
    let height = hi[1] - lo[1];
    let topology = mesh.topology();
    if topology.non_manifold_edges > 0 || topology.non_manifold_vertices > 0 {
        return Err(err(format!(
            "not a 2-manifold: {} edges with more than two faces, {} vertices where surfaces touch",
            topology.non_manifold_edges, topology.non_manifold_vertices
        )));
    }
    if topology.degenerate_faces > 0 {
        return Err(err(format!(
            "{} faces repeat a vertex",
            topology.degenerate_faces
        )));
    }
    let nv = mesh.positions.len();
    let mut parts: Vec<Option<BodyPart>> = vec![None; nv];
    if let Some(seg) = segmentation {
        for (label, vertices) in seg {
            let part = part_from_label(label)
                .ok_or_else(|| err(format!("segmentation: unknown label {label:?}")))?;
            for &v in vertices {
                if v as usize >= nv {
                    return Err(err(format!(
                        "segmentation: label {label:?} names vertex {v}, the mesh has {nv} (was it made for another topology?)"
                    )));
                }
                parts[v as usize] = Some(part);
            }
        }
    } else {
        parts.iter_mut().for_each(|p| *p = Some(BodyPart::Trunk));
    }
    let unlabelled = parts.iter().filter(|p| p.is_none()).count();
    // fill gaps from labelled neighbours, breadth first
    if unlabelled > 0 {
        let nb = mesh.vertex_neighbours();
        let mut frontier: Vec<usize> = (0..nv).filter(|&v| parts[v].is_some()).collect();
        while !frontier.is_empty() {
            let mut next = Vec::new();
            for v in frontier {
                let p = parts[v];
                for &u in &nb[v] {
                    if parts[u as usize].is_none() {
                        parts[u as usize] = p;
                        next.push(u as usize);
                    }
                }
            }
            frontier = next;
        }
    }
    let parts: Vec<BodyPart> = parts
        .into_iter()
        .map(|p| p.unwrap_or(BodyPart::Trunk))
        .collect();
    let floor_shift = align_to_floor(&mut mesh.positions);
    Ok(ImportedBody {
        mesh,
        parts,
        height_m: height,
        floor_shift_m: floor_shift,
        topology,
        unlabelled_vertices: unlabelled,
    })
}
