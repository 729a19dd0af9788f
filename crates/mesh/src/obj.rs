//! Wavefront OBJ: triangle meshes in and out.
//!
//! Reading accepts `v` and `f` records (with `v/vt/vn` index forms and negative indices) and skips
//! the rest (`vt`, `vn`, `o`, `g`, `s`, `usemtl`, comments). A face with more than three vertices
//! is an error that names the line: garmentgen's bodies and garments are triangle meshes.

use crate::TriMesh;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why an OBJ could not be read or written; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum ObjError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A record that does not parse, or a face that is not a triangle or points past the
    /// vertices.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The line (1-based).
        line: usize,
        /// What is wrong with it.
        message: String,
    },
    /// A mesh without faces.
    #[error("{path}: no triangles")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// Positions to write into an OBJ that has a different number of vertices.
    #[error("{path}: {vertices} vertices, but {positions} positions to write into them")]
    VertexCount {
        /// The OBJ written into.
        path: PathBuf,
        /// Its `v` records.
        vertices: usize,
        /// The positions given.
        positions: usize,
    },
}

/// Reads an OBJ file into a triangle mesh.
pub fn read_obj_file(path: &Path) -> Result<TriMesh, ObjError> {
    let text = std::fs::read_to_string(path).map_err(|source| ObjError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_obj(&text, path)
}

/// Parses OBJ text; `path` only names the source in errors.
pub fn parse_obj(text: &str, path: &Path) -> Result<TriMesh, ObjError> {
    let err = |line: usize, message: String| ObjError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut positions = Vec::new();
    let mut faces = Vec::new();
    for (ln, raw) in text.lines().enumerate() {
        let line_no = ln + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut it = line.split_ascii_whitespace();
        match it.next() {
            Some("v") => {
                let p = parse_vertex(&mut it).map_err(|m| err(line_no, m))?;
                if let Some(c) = p.iter().find(|c| !c.is_finite()) {
                    return Err(err(line_no, format!("vertex coordinate {c} is not finite")));
                }
                positions.push(p);
            }
            Some("f") => {
                let idx: Vec<&str> = it.collect();
                if idx.len() != 3 {
                    return Err(err(
                        line_no,
                        format!("face with {} vertices; only triangles are accepted (triangulate the mesh first)", idx.len()),
                    ));
                }
                let mut f = [0u32; 3];
                for (k, tok) in idx.iter().enumerate() {
                    let first = tok.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|_| err(line_no, format!("bad face index {tok:?}")))?;
                    let n = positions.len() as i64;
                    let resolved = if i > 0 { i - 1 } else { n + i };
                    if i == 0 || resolved < 0 || resolved >= n {
                        return Err(err(
                            line_no,
                            format!("face index {i} out of range (1..={n} vertices so far)"),
                        ));
                    }
                    f[k] = resolved as u32;
                }
                faces.push(f);
            }
            _ => {}
        }
    }
    if faces.is_empty() {
        return Err(ObjError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(TriMesh::new(positions, faces))
}

/// The three coordinates of a `v` record (after the `v`); non-finite values are the caller's
/// to judge.
fn parse_vertex<'a>(tokens: &mut impl Iterator<Item = &'a str>) -> Result<[f64; 3], String> {
    let mut p = [0.0f64; 3];
    for (k, slot) in p.iter_mut().enumerate() {
        let tok = tokens
            .next()
            .ok_or_else(|| format!("vertex has {k} coordinates, expected 3"))?;
        *slot = tok
            .parse()
            .map_err(|_| format!("bad vertex coordinate {tok:?}"))?;
    }
    Ok(p)
}

/// The `v` records of an OBJ, non-finite coordinates allowed: what a check of a finished drape
/// reads (faces are not read).
#[derive(Clone, Debug)]
pub struct ObjPositions {
    /// The `v` records' coordinates, in order.
    pub positions: Vec<[f64; 3]>,
    /// Vertices with a non-finite coordinate (`NaN`, `inf`).
    pub non_finite: usize,
}

/// Reads the [`ObjPositions`] of an OBJ file. A coordinate that is not a number is an error that
/// names the line; one that is NaN or infinite is counted.
pub fn read_obj_positions(path: &Path) -> Result<ObjPositions, ObjError> {
    let text = std::fs::read_to_string(path).map_err(|source| ObjError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut out = ObjPositions {
        positions: Vec::new(),
        non_finite: 0,
    };
    for (ln, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut it = line.split_ascii_whitespace();
        if it.next() == Some("v") {
            let p = parse_vertex(&mut it).map_err(|message| ObjError::Parse {
                path: path.to_path_buf(),
                line: ln + 1,
                message,
            })?;
            out.non_finite += usize::from(p.iter().any(|c| !c.is_finite()));
            out.positions.push(p);
        }
    }
    Ok(out)
}

/// OBJ text with its `v` records replaced by `positions`, in order, and a comment line first;
/// every other record (texture coordinates, faces, comments) is kept as it is. Coordinates keep
/// 5 digits after the point (0.1 µm at the centimetre scale of garments). The positions must be
/// as many as the `v` records; `path` only names the source in errors.
pub fn replace_obj_positions(
    text: &str,
    positions: &[[f32; 3]],
    comment: &str,
    path: &Path,
) -> Result<String, ObjError> {
    let is_vertex = |line: &str| line.starts_with("v ");
    let vertices = text.lines().filter(|l| is_vertex(l)).count();
    if vertices != positions.len() {
        return Err(ObjError::VertexCount {
            path: path.to_path_buf(),
            vertices,
            positions: positions.len(),
        });
    }
    let mut out = String::with_capacity(text.len() + comment.len() + 3);
    let _ = writeln!(out, "# {comment}");
    let mut next = positions.iter();
    for line in text.lines() {
        if !is_vertex(line) {
            out.push_str(line);
            out.push('\n');
        } else if let Some(p) = next.next() {
            // as many positions as vertices: checked above
            let _ = writeln!(out, "v {:.5} {:.5} {:.5}", p[0], p[1], p[2]);
        }
    }
    Ok(out)
}

/// The texture coordinates of an OBJ: its `vt` records (u, v) and, per face, the `vt` index of
/// each corner (0-based).
pub struct ObjUvs {
    /// The `vt` records (u, v), in order.
    pub uvs: Vec<[f64; 2]>,
    /// Per face, the index into `uvs` of each corner.
    pub face_uvs: Vec<[u32; 3]>,
}

/// Reads the [`ObjUvs`] of OBJ text. Faces without texture indices are an error: the caller
/// asked for UVs.
pub fn parse_obj_uvs(text: &str, path: &Path) -> Result<ObjUvs, ObjError> {
    let err = |line: usize, message: String| ObjError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let (mut uvs, mut face_uvs) = (Vec::new(), Vec::new());
    for (ln, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut it = line.split_ascii_whitespace();
        match it.next() {
            Some("vt") => {
                let mut t = [0.0f64; 2];
                for slot in &mut t {
                    let tok = it.next().ok_or_else(|| {
                        err(
                            ln + 1,
                            "texture vertex with fewer than 2 coordinates".into(),
                        )
                    })?;
                    *slot = tok
                        .parse()
                        .ok()
                        .filter(|x: &f64| x.is_finite())
                        .ok_or_else(|| err(ln + 1, format!("bad texture coordinate {tok:?}")))?;
                }
                uvs.push(t);
            }
            Some("f") => {
                let mut f = [0u32; 3];
                for (k, tok) in it.enumerate() {
                    let t = tok
                        .split('/')
                        .nth(1)
                        .and_then(|t| t.parse::<i64>().ok())
                        .ok_or_else(|| {
                            err(ln + 1, format!("face corner {tok:?} has no texture index"))
                        })?;
                    let n = uvs.len() as i64;
                    let resolved = if t > 0 { t - 1 } else { n + t };
                    if k >= 3 || t == 0 || resolved < 0 || resolved >= n {
                        return Err(err(
                            ln + 1,
                            format!("texture index {t} out of range (1..={n}) or not a triangle"),
                        ));
                    }
                    f[k] = resolved as u32;
                }
                face_uvs.push(f);
            }
            _ => {}
        }
    }
    Ok(ObjUvs { uvs, face_uvs })
}

/// Writes a mesh as OBJ text, with `header` lines as comments. Coordinates keep 7 significant
/// digits after the point for metre-scale data (0.1 µm).
pub fn write_obj(mesh: &TriMesh, header: &[String]) -> String {
    let mut s = String::with_capacity(mesh.positions.len() * 36 + mesh.faces.len() * 24);
    for h in header {
        let _ = writeln!(s, "# {h}");
    }
    for p in &mesh.positions {
        let _ = writeln!(s, "v {:.7} {:.7} {:.7}", p[0], p[1], p[2]);
    }
    for f in &mesh.faces {
        let _ = writeln!(s, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    s
}

/// Writes a textured mesh: `v` records, one `vt` per texture vertex and `f v/vt` corners, so
/// that a seam keeps one vertex with a texture coordinate per side. 1-based indices.
pub fn write_obj_with_uvs(
    positions: &[[f64; 3]],
    uvs: &[[f64; 2]],
    faces: &[[u32; 3]],
    face_uvs: &[[u32; 3]],
    header: &[String],
) -> String {
    let mut s = String::with_capacity(positions.len() * 36 + uvs.len() * 24 + faces.len() * 40);
    for h in header {
        let _ = writeln!(s, "# {h}");
    }
    for p in positions {
        let _ = writeln!(s, "v {:.5} {:.5} {:.5}", p[0], p[1], p[2]);
    }
    for t in uvs {
        let _ = writeln!(s, "vt {:.6} {:.6}", t[0], t[1]);
    }
    for (f, t) in faces.iter().zip(face_uvs) {
        let _ = writeln!(
            s,
            "f {}/{} {}/{} {}/{}",
            f[0] + 1,
            t[0] + 1,
            f[1] + 1,
            t[1] + 1,
            f[2] + 1,
            t[2] + 1
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_coordinates_are_read_per_corner() {
        let text = write_obj_with_uvs(
            &[[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[[0.0, 0.0], [0.5, 0.0], [0.0, 0.5], [0.25, 0.25]],
            &[[0, 1, 2]],
            &[[3, 1, 2]],
            &[],
        );
        let t = parse_obj_uvs(&text, Path::new("t.obj")).unwrap();
        assert_eq!(t.uvs.len(), 4);
        assert_eq!(t.face_uvs, vec![[3, 1, 2]]);
        assert!(parse_obj_uvs("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", Path::new("t.obj")).is_err());
    }

    #[test]
    fn round_trip_and_index_forms() {
        let text = "# c\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/1 2//1 -1\n";
        let m = parse_obj(text, Path::new("t.obj")).unwrap();
        assert_eq!(m.faces, vec![[0, 1, 2]]);
        let again = parse_obj(&write_obj(&m, &["hello".into()]), Path::new("t.obj")).unwrap();
        assert_eq!(again, m);
    }

    #[test]
    fn positions_are_replaced_in_place_and_counted() {
        let text = "# box\nv 0 0 0\nvt 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n";
        let x = [[1.0f32, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.5]];
        let out = replace_obj_positions(text, &x, "drape", Path::new("d.obj")).unwrap();
        assert_eq!(
            out,
            "# drape\n# box\nv 1.00000 2.00000 3.00000\nvt 0 0\nv 4.00000 5.00000 6.00000\n\
             v 7.00000 8.00000 9.50000\nf 1/1 2/1 3/1\n"
        );
        let e = replace_obj_positions(text, &x[..2], "drape", Path::new("d.obj"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("d.obj: 3 vertices, but 2 positions"), "{e}");
    }

    #[test]
    fn positions_count_non_finite_vertices_and_reject_garbage() {
        let dir = std::env::temp_dir().join(format!("garmentgen-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.obj");
        std::fs::write(&path, "v 0 1 2\nv NaN 0 0\nv 0 inf 0\nf 1 2 3\n").unwrap();
        let p = read_obj_positions(&path).unwrap();
        assert_eq!(p.positions.len(), 3);
        assert_eq!(p.positions[0], [0.0, 1.0, 2.0]);
        assert_eq!(p.non_finite, 2);
        std::fs::write(&path, "v 0 1 2\nv 0 x 0\n").unwrap();
        let e = read_obj_positions(&path).unwrap_err().to_string();
        assert!(e.contains("p.obj:2") && e.contains("\"x\""), "{e}");
        std::fs::write(&path, "v 0 1\n").unwrap();
        let e = read_obj_positions(&path).unwrap_err().to_string();
        assert!(e.contains("p.obj:1") && e.contains("2 coordinates"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn quad_is_rejected_with_line() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 4 3\n";
        let e = parse_obj(text, Path::new("q.obj")).unwrap_err().to_string();
        assert!(e.contains("q.obj:5") && e.contains("only triangles"), "{e}");
    }

    #[test]
    fn bad_numbers_and_ranges_are_rejected() {
        assert!(parse_obj("v 0 x 0\n", Path::new("a"))
            .unwrap_err()
            .to_string()
            .contains("a:1"));
        assert!(parse_obj("v 0 0 0\nf 1 2 3\n", Path::new("a"))
            .unwrap_err()
            .to_string()
            .contains("out of range"));
        assert!(matches!(
            parse_obj("v 0 0 0\n", Path::new("a")),
            Err(ObjError::Empty { .. })
        ));
    }
}
