//! Triangle meshes as binary PLY (little endian): one `vertex` element with float `x y z`, one
//! `face` element with `list uchar int vertex_indices` and, for a textured mesh, MeshLab's
//! per-corner `list uchar float texcoord` (u, v of each of the three corners), so that a seam
//! vertex keeps one vertex and a texture coordinate per side, in the vertex order of the OBJ the
//! same mesh would have (GarmentCodeData's PLY export through trimesh splits vertices at UV
//! seams instead: GarmentCode issue #36).
//!
//! The reader takes any binary little-endian PLY with float or double `x y z`, triangle faces
//! (`vertex_indices` or `vertex_index`, any integer types) and optional per-corner `texcoord`;
//! other scalar properties and elements are skipped. About 3× smaller than garmentgen's OBJ text
//! of the same mesh, and exact in single precision (the precision the simulation works in).

use crate::ply::PlyError;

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

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

/// A property of an element: a scalar, or a list with its count and item types.
#[derive(Clone, Debug)]
struct Property {
    name: String,
    count: Option<Scalar>,
    item: Scalar,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// Bytes read in order, every read checked against the end.
struct Cursor<'a> {
    data: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], PlyError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let end = end.ok_or_else(|| {
            PlyError::Format(format!("data ends at byte {} of the body", self.data.len()))
        })?;
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn scalar(&mut self, t: Scalar) -> Result<f64, PlyError> {
        let b = self.take(t.size())?;
        Ok(match t {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(b.try_into().expect("8 bytes taken")),
        })
    }
}

/// The header's elements and comments, and where the body starts.
fn parse_header(bytes: &[u8]) -> Result<(Vec<Element>, Vec<String>, usize), PlyError> {
    let bad = |why: String| PlyError::Format(why);
    let end = b"end_header";
    let mut at = None;
    let mut line_start = 0;
    for (i, &b) in bytes.iter().enumerate() {
        if b == b'\n' {
            let line = &bytes[line_start..i];
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            if line == end {
                at = Some(i + 1);
                break;
            }
            line_start = i + 1;
        }
    }
    let body = at.ok_or_else(|| bad("no end_header line".into()))?;
    let header = std::str::from_utf8(&bytes[..body]).map_err(|_| bad("header not UTF-8".into()))?;
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(bad("does not start with \"ply\"".into()));
    }
    let (mut elements, mut comments) = (Vec::<Element>::new(), Vec::new());
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", "binary_little_endian", _] => {}
            ["format", other, _] => {
                return Err(bad(format!(
                    "format {other}: only binary_little_endian is read (convert it, e.g. with \
                     trimesh or MeshLab)"
                )))
            }
            ["comment", ..] | ["obj_info", ..] => comments.push(
                line.trim_start()
                    .split_once(' ')
                    .map_or("", |(_, rest)| rest)
                    .to_string(),
            ),
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count
                    .parse()
                    .map_err(|_| bad(format!("element {name}: count {count:?}")))?,
                properties: Vec::new(),
            }),
            ["property", "list", count, item, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| bad(format!("property {name} before any element")))?;
                let (c, i) = (Scalar::parse(count), Scalar::parse(item));
                let (Some(c), Some(i)) = (c, i) else {
                    return Err(bad(format!("property list {count} {item} {name}: types")));
                };
                e.properties.push(Property {
                    name: name.to_string(),
                    count: Some(c),
                    item: i,
                });
            }
            ["property", ty, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| bad(format!("property {name} before any element")))?;
                let t = Scalar::parse(ty).ok_or_else(|| bad(format!("property type {ty:?}")))?;
                e.properties.push(Property {
                    name: name.to_string(),
                    count: None,
                    item: t,
                });
            }
            ["end_header"] | [] => {}
            _ => return Err(bad(format!("header line {line:?}"))),
        }
    }
    if !header.lines().any(|l| l.starts_with("format ")) {
        return Err(bad("no format line".into()));
    }
    Ok((elements, comments, body))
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

/// Reads one record of `e`: scalars into `values`, each list handed to `list` with its
/// property's index.
fn read_record(
    data: &mut Cursor,
    e: &Element,
    values: &mut [f64],
    mut list: impl FnMut(usize, &[f64]) -> Result<(), PlyError>,
) -> Result<(), PlyError> {
    let mut items = Vec::new();
    for (k, p) in e.properties.iter().enumerate() {
        match p.count {
            None => values[k] = data.scalar(p.item)?,
            Some(count) => {
                let n = data.scalar(count)?;
                if !(0.0..=1e6).contains(&n) {
                    return Err(PlyError::Format(format!(
                        "{} {}: list of {n} items",
                        e.name, p.name
                    )));
                }
                items.clear();
                for _ in 0..n as usize {
                    items.push(data.scalar(p.item)?);
                }
                list(k, &items)?;
            }
        }
    }
    Ok(())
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
