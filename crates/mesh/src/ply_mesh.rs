//! Triangle meshes as binary PLY (little endian): one `vertex` element with float `x y z`, one
//! `face` element with `list uchar int vertex_indices` and, for a textured mesh, MeshLab's
//! per-corner `list uchar float texcoord` (u, v of each of the three corners), so that a seam
//! vertex keeps one vertex and a texture coordinate per side, in the vertex order of the OBJ the
//! same mesh would have (GarmentCodeData's PLY export through trimesh splits vertices at UV
//! seams instead: GarmentCode issue #36).
//!
//! The reader takes any binary little-endian PLY with float or double `x y z`, triangle faces
//! (`vertex_indices` or `vertex_index`, any integer types) and optional per-corner `texcoord`;
//! other properties and elements are skipped. Smaller than garmentgen's OBJ text of the same mesh
//! (3.1× for a drape without UVs, 1.4× for a box mesh with them: docs/garmentcodedata.md), and
//! exact in single precision (the precision the simulation works in).

use crate::ply::PlyError;
use crate::ply_format::{parse_header, read_record, Cursor};

/// A triangle mesh read from PLY by [`read_ply_mesh`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlyMesh {
    /// Vertex positions (non-finite values kept: a check of a finished drape counts them).
    pub positions: Vec<[f32; 3]>,
    /// Triangles as three 0-based indices into `positions`.
    pub faces: Vec<[u32; 3]>,
    /// Per face, the (u, v) of each corner, if the file has `texcoord`.
    pub corner_uvs: Option<Vec<[[f32; 2]; 3]>>,
    /// The header's comments.
    pub comments: Vec<String>,
}

/// The binary PLY of a triangle mesh: `positions`, `faces` (0-based) and, if given, each face's
/// corner texture coordinates, with `comments` in the header.
pub fn write_ply_mesh(
    positions: &[[f32; 3]],
    faces: &[[u32; 3]],
    corner_uvs: Option<&[[[f32; 2]; 3]]>,
    comments: &[&str],
) -> Result<Vec<u8>, PlyError> {
    if let Some(uvs) = corner_uvs {
        if uvs.len() != faces.len() {
            return Err(PlyError::Length {
                what: "texcoord".into(),
                got: uvs.len(),
                points: faces.len(),
            });
        }
    }
    let n = positions.len();
    if let Some((i, f)) = faces
        .iter()
        .enumerate()
        .find(|(_, f)| f.iter().any(|&v| v as usize >= n || v > i32::MAX as u32))
    {
        return Err(PlyError::Format(format!(
            "face {i} {f:?} points past the {n} vertices"
        )));
    }
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    for c in comments {
        if c.contains(['\n', '\r']) {
            return Err(PlyError::BadName((*c).into()));
        }
        header += &format!("comment {c}\n");
    }
    header += &format!(
        "element vertex {n}\nproperty float x\nproperty float y\nproperty float z\n\
         element face {}\nproperty list uchar int vertex_indices\n",
        faces.len()
    );
    if corner_uvs.is_some() {
        header += "property list uchar float texcoord\n";
    }
    header += "end_header\n";
    let per_face = 13 + if corner_uvs.is_some() { 25 } else { 0 };
    let mut out = Vec::with_capacity(header.len() + 12 * n + per_face * faces.len());
    out.extend_from_slice(header.as_bytes());
    for p in positions {
        for x in p {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    for (i, f) in faces.iter().enumerate() {
        out.push(3);
        for v in f {
            // below i32::MAX: checked above
            out.extend_from_slice(&(*v as i32).to_le_bytes());
        }
        if let Some(uvs) = corner_uvs {
            out.push(6);
            for uv in &uvs[i] {
                for x in uv {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            }
        }
    }
    Ok(out)
}

/// Indexed texture coordinates (`uvs`, and per face the index into them of each corner, as an
/// OBJ's `vt` records) as the per-corner UVs [`write_ply_mesh`] writes, in single precision.
pub fn corner_uvs(uvs: &[[f64; 2]], face_uvs: &[[u32; 3]]) -> Vec<[[f32; 2]; 3]> {
    face_uvs
        .iter()
        .map(|t| t.map(|i| uvs[i as usize].map(|c| c as f32)))
        .collect()
}

/// Reads a binary little-endian PLY triangle mesh (see the module's text for what it takes).
pub fn read_ply_mesh(bytes: &[u8]) -> Result<PlyMesh, PlyError> {
    let bad = |why: String| PlyError::Format(why);
    let (elements, comments, body) = parse_header(bytes)?;
    let mut data = Cursor {
        data: &bytes[body..],
        at: 0,
    };
    let mut mesh = PlyMesh {
        comments,
        ..Default::default()
    };
    let (mut saw_vertices, mut saw_faces) = (false, false);
    for e in &elements {
        match e.name.as_str() {
            "vertex" => {
                saw_vertices = true;
                let slot = |axis: &str| {
                    e.properties
                        .iter()
                        .position(|p| p.name == axis && p.count.is_none())
                        .ok_or_else(|| bad(format!("vertex has no scalar property {axis}")))
                };
                let xyz = [slot("x")?, slot("y")?, slot("z")?];
                // a count from the header is not trusted with memory: at most one per byte left
                mesh.positions.reserve(e.count.min(data.data.len()));
                let mut values = vec![0.0f64; e.properties.len()];
                for _ in 0..e.count {
                    read_record(&mut data, e, &mut values, |_, _| Ok(()))?;
                    mesh.positions.push(xyz.map(|k| values[k] as f32));
                }
            }
            "face" => {
                saw_faces = true;
                let indices = e
                    .properties
                    .iter()
                    .position(|p| {
                        p.count.is_some()
                            && matches!(p.name.as_str(), "vertex_indices" | "vertex_index")
                    })
                    .ok_or_else(|| bad("face has no list vertex_indices".into()))?;
                let texcoord = e
                    .properties
                    .iter()
                    .position(|p| p.count.is_some() && p.name == "texcoord");
                mesh.faces.reserve(e.count.min(data.data.len()));
                let mut uvs = texcoord.map(|_| Vec::with_capacity(e.count.min(data.data.len())));
                let mut values = vec![0.0f64; e.properties.len()];
                for fi in 0..e.count {
                    let (mut face, mut corners) = (None, None);
                    read_record(&mut data, e, &mut values, |k, list| {
                        if k == indices {
                            if list.len() != 3 {
                                return Err(bad(format!(
                                    "face {fi} has {} vertices; only triangles are read",
                                    list.len()
                                )));
                            }
                            let mut f = [0u32; 3];
                            for (slot, &v) in f.iter_mut().zip(list) {
                                if v < 0.0 || v > u32::MAX as f64 {
                                    return Err(bad(format!("face {fi}: vertex index {v}")));
                                }
                                *slot = v as u32;
                            }
                            face = Some(f);
                        } else if Some(k) == texcoord {
                            if list.len() != 6 {
                                return Err(bad(format!(
                                    "face {fi}: texcoord has {} values, not 6",
                                    list.len()
                                )));
                            }
                            let c = |j: usize| [list[2 * j] as f32, list[2 * j + 1] as f32];
                            corners = Some([c(0), c(1), c(2)]);
                        }
                        Ok(())
                    })?;
                    mesh.faces.push(face.expect("the indices list was read"));
                    if let (Some(uvs), Some(c)) = (uvs.as_mut(), corners) {
                        uvs.push(c);
                    }
                }
                mesh.corner_uvs = uvs;
            }
            _ => {
                let mut values = vec![0.0f64; e.properties.len()];
                for _ in 0..e.count {
                    read_record(&mut data, e, &mut values, |_, _| Ok(()))?;
                }
            }
        }
    }
    if !saw_vertices || !saw_faces {
        return Err(bad("a mesh needs a vertex and a face element".into()));
    }
    let n = mesh.positions.len();
    if let Some((i, f)) = mesh
        .faces
        .iter()
        .enumerate()
        .find(|(_, f)| f.iter().any(|&v| v as usize >= n))
    {
        return Err(bad(format!("face {i} {f:?} points past the {n} vertices")));
    }
    if data.at != data.data.len() {
        return Err(bad(format!(
            "{} bytes after the last element",
            data.data.len() - data.at
        )));
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Positions, faces and each face's corner UVs.
    type CornerTextured = (Vec<[f32; 3]>, Vec<[u32; 3]>, Vec<[[f32; 2]; 3]>);

    fn square() -> CornerTextured {
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.5, 0.0, 0.0],
            [1.5, 2.25, -0.125],
            [0.0, 2.25, 1e-7],
        ];
        let f = vec![[0, 1, 2], [0, 2, 3]];
        let uv = vec![
            [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
            [[0.5, 0.5], [1.0, 1.0], [0.0, 1.0]],
        ];
        (p, f, uv)
    }

    #[test]
    fn a_mesh_reads_back_as_written_with_and_without_uvs() {
        let (p, f, uv) = square();
        let bytes = write_ply_mesh(&p, &f, Some(&uv), &["garmentgen test", "cm, y up"]).unwrap();
        let m = read_ply_mesh(&bytes).unwrap();
        assert_eq!(m.positions, p);
        assert_eq!(m.faces, f);
        assert_eq!(m.corner_uvs.as_deref(), Some(&uv[..]));
        assert_eq!(m.comments, vec!["garmentgen test", "cm, y up"]);
        let header_end = bytes
            .windows(11)
            .position(|w| w == b"end_header\n")
            .unwrap()
            + 11;
        // 4 vertices of 3 floats, 2 faces of 1 + 3 ints and 1 + 6 floats
        assert_eq!(bytes.len() - header_end, 4 * 12 + 2 * (13 + 25));
        let plain = read_ply_mesh(&write_ply_mesh(&p, &f, None, &[]).unwrap()).unwrap();
        assert_eq!(
            (plain.positions, plain.faces, plain.corner_uvs),
            (p, f, None)
        );
    }

    #[test]
    fn another_writers_types_and_extra_properties_are_read() {
        // doubles, a colour per vertex, uint indices with a ushort count, a comment element
        let mut b = b"ply\r\nformat binary_little_endian 1.0\r\nelement vertex 3\r\n\
            property double x\r\nproperty double y\r\nproperty double z\r\nproperty uchar red\r\n\
            element face 1\r\nproperty list ushort uint vertex_index\r\nproperty int flags\r\n\
            element extra 2\r\nproperty short a\r\nend_header\r\n"
            .to_vec();
        for (i, v) in [[0.0f64, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]]
            .iter()
            .enumerate()
        {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
            b.push(i as u8);
        }
        b.extend_from_slice(&3u16.to_le_bytes());
        for i in [2u32, 1, 0] {
            b.extend_from_slice(&i.to_le_bytes());
        }
        b.extend_from_slice(&7i32.to_le_bytes());
        b.extend_from_slice(&[1, 0, 2, 0]);
        let m = read_ply_mesh(&b).unwrap();
        assert_eq!(m.positions[2], [0.0, 1.0, 0.5]);
        assert_eq!(m.faces, vec![[2, 1, 0]]);
        assert_eq!(m.corner_uvs, None);
        // one byte short, one byte over
        assert!(read_ply_mesh(&b[..b.len() - 1]).is_err());
        let mut over = b.clone();
        over.push(0);
        assert!(read_ply_mesh(&over).is_err());
    }

    #[test]
    fn what_is_not_a_triangle_mesh_is_an_error_that_says_why() {
        let (p, f, _) = square();
        let ascii = b"ply\nformat ascii 1.0\nelement vertex 0\nend_header\n";
        let e = read_ply_mesh(ascii).unwrap_err().to_string();
        assert!(e.contains("ascii"), "{e}");
        let cloud = crate::ply::write_point_cloud(&p, None, &[], &[]).unwrap();
        let e = read_ply_mesh(&cloud).unwrap_err().to_string();
        assert!(e.contains("vertex and a face"), "{e}");
        let e = write_ply_mesh(&p[..2], &f, None, &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("face 0"), "{e}");
        let e = write_ply_mesh(&p, &f, Some(&[]), &[]).unwrap_err();
        assert!(matches!(e, PlyError::Length { got: 0, .. }));
        // a quad
        let mut quad = b"ply\nformat binary_little_endian 1.0\nelement vertex 4\n\
            property float x\nproperty float y\nproperty float z\nelement face 1\n\
            property list uchar int vertex_indices\nend_header\n"
            .to_vec();
        quad.extend(std::iter::repeat_n(0u8, 48));
        quad.push(4);
        for i in 0..4i32 {
            quad.extend_from_slice(&i.to_le_bytes());
        }
        let e = read_ply_mesh(&quad).unwrap_err().to_string();
        assert!(e.contains("4 vertices"), "{e}");
    }

    #[test]
    fn non_finite_positions_are_kept_for_the_caller_to_count() {
        let (mut p, f, _) = square();
        p[1][0] = f32::NAN;
        let m = read_ply_mesh(&write_ply_mesh(&p, &f, None, &[]).unwrap()).unwrap();
        assert!(m.positions[1][0].is_nan());
    }
}
