//! Which body part each garment vertex belongs to: from its panel's label where GarmentCode set
//! one (`body`, `arm`, `leg`), else from the nearest body vertex.

use crate::BoxMesh;

/// GarmentCode's coarse body parts (the indices the functions below return).
pub use garmentgen_mesh::labels::GARMENTCODE_BODY_PARTS as BODY_PARTS;

/// A body to label against: vertex positions in cm and their part (index into BODY_PARTS).
pub struct LabelledBody {
    /// Vertex positions (cm).
    pub positions: Vec<[f64; 3]>,
    /// Per vertex: its part (index into [`BODY_PARTS`]).
    pub parts: Vec<u8>,
}

impl LabelledBody {
    /// A body mesh in metres with its segmentation in GarmentCode's layout (`{part: [vertex,
    /// ...]}`, parts named as in BODY_PARTS; other names are ignored, their
    /// vertices count as the first part).
    pub fn from_segmentation<'a>(
        positions_m: &[[f64; 3]],
        segmentation: impl IntoIterator<Item = (&'a str, &'a [usize])>,
    ) -> Self {
        let positions: Vec<[f64; 3]> = positions_m
            .iter()
            .map(|p| [p[0] * 100.0, p[1] * 100.0, p[2] * 100.0])
            .collect();
        let mut parts = vec![0u8; positions.len()];
        for (label, ids) in segmentation {
            let Some(k) = BODY_PARTS.iter().position(|p| *p == label) else {
                continue;
            };
            for &i in ids {
                if let Some(slot) = parts.get_mut(i) {
                    *slot = k as u8;
                }
            }
        }
        Self { positions, parts }
    }

    /// The same from GarmentCode's segmentation file's text. The error says what is wrong: not
    /// a map of part names to vertex lists, or a vertex beyond the mesh (`positions_m.len()`).
    pub fn from_segmentation_json(positions_m: &[[f64; 3]], json: &str) -> Result<Self, String> {
        let map = parse_segmentation(json, positions_m.len())?;
        Ok(Self::from_segmentation(
            positions_m,
            map.iter().map(|(k, v)| (k.as_str(), v.as_slice())),
        ))
    }
}

/// Nearest-neighbour grid over the body's vertices.
struct Grid {
    cell: f64,
    lo: [f64; 3],
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
}

impl Grid {
    fn new(points: &[[f64; 3]], cell: f64) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in points {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let dims = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / cell).floor() as usize + 1).max(1));
        let mut cells = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        let g = Self {
            cell,
            lo,
            dims,
            cells: Vec::new(),
        };
        for (i, p) in points.iter().enumerate() {
            cells[g.index(g.coords(*p))].push(i as u32);
        }
        Self { cells, ..g }
    }
    fn coords(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            (((p[k] - self.lo[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1)
        })
    }
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
    fn nearest(&self, points: &[[f64; 3]], p: [f64; 3]) -> Option<u32> {
        let c = self.coords(p);
        let d2 =
            |q: [f64; 3]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
        let mut best: Option<(f64, u32)> = None;
        let max_ring = self.dims.iter().copied().max().unwrap_or(1);
        for ring in 0..=max_ring {
            // a ring r can only hold points farther than (r - 1) cells
            if let Some((d, _)) = best {
                let reach = (ring as f64 - 1.0).max(0.0) * self.cell;
                if reach * reach > d {
                    break;
                }
            }
            let r = ring as i64;
            for dz in -r..=r {
                for dy in -r..=r {
                    for dx in -r..=r {
                        if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                            continue;
                        }
                        let q = [c[0] as i64 + dx, c[1] as i64 + dy, c[2] as i64 + dz];
                        if q.iter()
                            .zip(&self.dims)
                            .any(|(&v, &d)| v < 0 || v >= d as i64)
                        {
                            continue;
                        }
                        for &i in
                            &self.cells[self.index([q[0] as usize, q[1] as usize, q[2] as usize])]
                        {
                            let d = d2(points[i as usize]);
                            if best.is_none_or(|b| d < b.0) {
                                best = Some((d, i));
                            }
                        }
                    }
                }
            }
        }
        best.map(|b| b.1)
    }
}

/// The body part (index into BODY_PARTS) of every vertex of `mesh`. `panel_labels` per panel
/// (panel order); arms and legs split by the side of the body (left = +x).
pub fn vertex_body_parts(mesh: &BoxMesh, body: Option<&LabelledBody>) -> Vec<u8> {
    let grid = body.map(|b| Grid::new(&b.positions, 3.0));
    mesh.positions
        .iter()
        .zip(&mesh.vertex_panel)
        .map(|(p, &panel)| {
            let side = |left: u8, right: u8| if p[0] >= 0.0 { left } else { right };
            match mesh.panels[panel as usize].label.as_deref() {
                Some("body") => 0,
                Some("arm") => side(1, 2),
                Some("leg") => side(3, 4),
                _ => match (body, &grid) {
                    (Some(b), Some(g)) => g
                        .nearest(&b.positions, *p)
                        .map(|i| b.parts[i as usize])
                        .unwrap_or(0),
                    _ => 0,
                },
            }
        })
        .collect()
}

/// The body part of every face: the part most of its vertices have (the first vertex's on a tie).
pub fn face_body_parts(mesh: &BoxMesh, vertex_parts: &[u8]) -> Vec<u8> {
    face_majority(&mesh.faces, vertex_parts)
}

/// Per face, the value most of its corners have in `vertex_values` (the first corner's on a
/// tie); every corner must index `vertex_values`.
pub fn face_majority(faces: &[[u32; 3]], vertex_values: &[u8]) -> Vec<u8> {
    faces
        .iter()
        .map(|f| {
            let p = f.map(|v| vertex_values[v as usize]);
            if p[1] == p[2] {
                p[1]
            } else {
                p[0]
            }
        })
        .collect()
}

/// GarmentCode's segmentation file's text as `{part: [vertex, ...]}`, every vertex checked
/// against the body mesh's `vertices`; the error says what is wrong.
pub fn parse_segmentation(
    json: &str,
    vertices: usize,
) -> Result<std::collections::BTreeMap<String, Vec<usize>>, String> {
    let map: std::collections::BTreeMap<String, Vec<usize>> =
        serde_json::from_str(json).map_err(|e| format!("expected {{part: [vertex, ...]}}: {e}"))?;
    for (part, ids) in &map {
        if let Some(&i) = ids.iter().find(|&&i| i >= vertices) {
            return Err(format!(
                "part {part:?} lists vertex {i}, beyond the body mesh's {vertices} vertices"
            ));
        }
    }
    Ok(map)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segmentation_json_labels_parts_and_rejects_bad_input() {
        let positions = [[0.0, 1.0, 0.0], [0.3, 1.4, 0.0], [-0.3, 1.4, 0.0]];
        let body = LabelledBody::from_segmentation_json(
            &positions,
            r#"{"body": [0], "left_arm": [1], "right_arm": [2], "hat": [0]}"#,
        )
        .unwrap();
        let part = |name: &str| BODY_PARTS.iter().position(|p| *p == name).unwrap() as u8;
        assert_eq!(
            body.parts,
            vec![part("body"), part("left_arm"), part("right_arm")]
        );
        assert_eq!(
            body.positions[1],
            [30.0, 140.0, 0.0],
            "metres become centimetres"
        );
        let beyond = LabelledBody::from_segmentation_json(&positions, r#"{"left_arm": [1, 3]}"#)
            .err()
            .unwrap();
        assert!(
            beyond.contains("left_arm") && beyond.contains("vertex 3"),
            "{beyond}"
        );
        let not_a_map = LabelledBody::from_segmentation_json(&positions, r#"[1, 2]"#)
            .err()
            .unwrap();
        assert!(
            not_a_map.contains("expected {part: [vertex, ...]}"),
            "{not_a_map}"
        );
    }
}
