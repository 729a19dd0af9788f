//! Mesh files by their extension: `.obj` ([`crate::obj`]) or `.ply` ([`crate::ply_mesh`]), read
//! into the same [`TriMesh`], the same texture coordinates and the same positions check, so that
//! a reader does not care which of the two a stage wrote.

use crate::obj::{parse_obj, parse_obj_uvs, read_obj_positions, ObjError, ObjUvs};
use crate::ply::PlyError;
use crate::ply_mesh::read_ply_mesh;
use crate::TriMesh;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The file formats a mesh is written in (`"ply"`, `"obj"` in a settings file; PLY by default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MeshFormat {
    /// Wavefront OBJ text.
    Obj,
    /// Binary little-endian PLY.
    #[default]
    Ply,
}

impl MeshFormat {
    /// The format a path's extension names (case-insensitive), if it names one.
    pub fn of_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(Self::Obj),
            "ply" => Some(Self::Ply),
            _ => None,
        }
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Obj => "obj",
            Self::Ply => "ply",
        }
    }

    /// The file name `<stem>.<extension>`.
    pub fn file_name(self, stem: &str) -> String {
        format!("{stem}.{}", self.extension())
    }
}

/// Why a mesh file could not be read; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum MeshFileError {
    /// An OBJ that could not be read.
    #[error(transparent)]
    Obj(#[from] ObjError),
    /// A PLY that could not be read or is not a triangle mesh.
    #[error("{path}: {source}")]
    Ply {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        #[source]
        source: PlyError,
    },
    /// A PLY that could not be opened.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        #[source]
        source: std::io::Error,
    },
    /// A file whose extension is neither `.obj` nor `.ply`.
    #[error("{path}: not a mesh file garmentgen reads (.obj or .ply)")]
    Format {
        /// The file.
        path: PathBuf,
    },
    /// A file read for its texture coordinates that has none.
    #[error("{path}: no texture coordinates")]
    NoUvs {
        /// The file.
        path: PathBuf,
    },
    /// A file with a non-finite vertex coordinate where the mesh must be finite.
    #[error("{path}: vertex {vertex} has a coordinate that is not finite")]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// The vertex (0-based).
        vertex: usize,
    },
}

/// A mesh with its texture coordinates: `uvs` and, per face, the index into `uvs` of each corner
/// (for a PLY, the corners of a vertex with the same UV share one entry, as in an OBJ).
#[derive(Clone, Debug, PartialEq)]
pub struct TexturedMesh {
    /// The mesh.
    pub mesh: TriMesh,
    /// Texture coordinates (u, v).
    pub uvs: Vec<[f64; 2]>,
    /// Per face, the index into `uvs` of each corner.
    pub face_uvs: Vec<[u32; 3]>,
}

/// A mesh's vertex positions, non-finite ones allowed and counted: what a check of a finished
/// drape reads.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshPositions {
    /// The positions, in the file's vertex order.
    pub positions: Vec<[f64; 3]>,
    /// Vertices with a non-finite coordinate (`NaN`, `inf`).
    pub non_finite: usize,
}

fn format_of(path: &Path) -> Result<MeshFormat, MeshFileError> {
    MeshFormat::of_path(path).ok_or_else(|| MeshFileError::Format {
        path: path.to_path_buf(),
    })
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, MeshFileError> {
    std::fs::read(path).map_err(|source| MeshFileError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn read_text(path: &Path) -> Result<String, MeshFileError> {
    std::fs::read_to_string(path).map_err(|source| {
        MeshFileError::Obj(ObjError::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

fn read_ply(path: &Path) -> Result<crate::ply_mesh::PlyMesh, MeshFileError> {
    read_ply_mesh(&read_bytes(path)?).map_err(|source| MeshFileError::Ply {
        path: path.to_path_buf(),
        source,
    })
}

fn finite_trimesh(
    path: &Path,
    positions: &[[f32; 3]],
    faces: Vec<[u32; 3]>,
) -> Result<TriMesh, MeshFileError> {
    if let Some(vertex) = positions
        .iter()
        .position(|p| p.iter().any(|c| !c.is_finite()))
    {
        return Err(MeshFileError::NonFinite {
            path: path.to_path_buf(),
            vertex,
        });
    }
    if faces.is_empty() {
        return Err(MeshFileError::Obj(ObjError::Empty {
            path: path.to_path_buf(),
        }));
    }
    Ok(TriMesh::new(
        positions.iter().map(|p| p.map(f64::from)).collect(),
        faces,
    ))
}

/// Reads an OBJ or PLY file (by its extension) into a triangle mesh; a non-finite coordinate or
/// a mesh without faces is an error.
pub fn read_mesh_file(path: &Path) -> Result<TriMesh, MeshFileError> {
    match format_of(path)? {
        MeshFormat::Obj => Ok(parse_obj(&read_text(path)?, path)?),
        MeshFormat::Ply => {
            let m = read_ply(path)?;
            finite_trimesh(path, &m.positions, m.faces)
        }
    }
}

/// Reads an OBJ or PLY file with its texture coordinates (OBJ `vt` records, PLY per-corner
/// `texcoord`); a file without them is an error.
pub fn read_textured_mesh_file(path: &Path) -> Result<TexturedMesh, MeshFileError> {
    let no_uvs = || MeshFileError::NoUvs {
        path: path.to_path_buf(),
    };
    match format_of(path)? {
        MeshFormat::Obj => {
            let text = read_text(path)?;
            let mesh = parse_obj(&text, path)?;
            let ObjUvs { uvs, face_uvs } = parse_obj_uvs(&text, path)?;
            if face_uvs.len() != mesh.faces.len() {
                return Err(no_uvs());
            }
            Ok(TexturedMesh {
                mesh,
                uvs,
                face_uvs,
            })
        }
        MeshFormat::Ply => {
            let m = read_ply(path)?;
            let corners = m.corner_uvs.ok_or_else(no_uvs)?;
            let (uvs, face_uvs) = shared_uvs(&m.faces, &corners);
            let mesh = finite_trimesh(path, &m.positions, m.faces)?;
            Ok(TexturedMesh {
                mesh,
                uvs,
                face_uvs,
            })
        }
    }
}

/// Per-corner UVs as shared texture vertices, as an OBJ's `vt` records are: the corners of one
/// vertex with the same (u, v) are one texture vertex, so faces of one UV island share their
/// corners' texture vertices and only a seam (a vertex with a UV per side) has two. Numbered in
/// the order of first use.
fn shared_uvs(faces: &[[u32; 3]], corners: &[[[f32; 2]; 3]]) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let mut index: HashMap<(u32, [u32; 2]), u32> = HashMap::new();
    let mut uvs = Vec::new();
    let face_uvs = faces
        .iter()
        .zip(corners)
        .map(|(f, c)| {
            [0, 1, 2].map(|k| {
                *index
                    .entry((f[k], c[k].map(f32::to_bits)))
                    .or_insert_with(|| {
                        uvs.push(c[k].map(f64::from));
                        uvs.len() as u32 - 1
                    })
            })
        })
        .collect();
    (uvs, face_uvs)
}

/// Reads the vertex positions of an OBJ or PLY file, counting the non-finite ones.
pub fn read_mesh_positions(path: &Path) -> Result<MeshPositions, MeshFileError> {
    match format_of(path)? {
        MeshFormat::Obj => {
            let p = read_obj_positions(path)?;
            Ok(MeshPositions {
                positions: p.positions,
                non_finite: p.non_finite,
            })
        }
        MeshFormat::Ply => {
            let m = read_ply(path)?;
            let non_finite = m
                .positions
                .iter()
                .filter(|p| p.iter().any(|c| !c.is_finite()))
                .count();
            Ok(MeshPositions {
                positions: m.positions.iter().map(|p| p.map(f64::from)).collect(),
                non_finite,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::obj::write_obj_with_uvs;
    use crate::ply_mesh::{corner_uvs, write_ply_mesh};

    /// Positions, texture coordinates, faces and the faces' texture indices.
    type Textured = (Vec<[f64; 3]>, Vec<[f64; 2]>, Vec<[u32; 3]>, Vec<[u32; 3]>);

    /// A textured strip with a seam vertex that has two texture coordinates.
    fn strip() -> Textured {
        let p = vec![
            [0.0, 0.0, 0.0],
            [10.0, 0.0, 0.0],
            [10.0, 20.0, 0.0],
            [0.0, 20.0, 5.0],
        ];
        let uv = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.25, 0.75]];
        let f = vec![[0, 1, 2], [0, 2, 3]];
        let fuv = vec![[0, 1, 2], [4, 2, 3]];
        (p, uv, f, fuv)
    }

    #[test]
    fn obj_and_ply_of_one_mesh_read_the_same() {
        let dir = std::env::temp_dir().join(format!("gg-meshfile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (p, uv, f, fuv) = strip();
        let obj = dir.join("m.obj");
        std::fs::write(&obj, write_obj_with_uvs(&p, &uv, &f, &fuv, &[])).unwrap();
        let ply = dir.join("m.PLY");
        let p32: Vec<[f32; 3]> = p.iter().map(|v| v.map(|c| c as f32)).collect();
        let corners = corner_uvs(&uv, &fuv);
        std::fs::write(&ply, write_ply_mesh(&p32, &f, Some(&corners), &[]).unwrap()).unwrap();
        assert_eq!(read_mesh_file(&obj).unwrap(), read_mesh_file(&ply).unwrap());
        let (a, b) = (
            read_textured_mesh_file(&obj).unwrap(),
            read_textured_mesh_file(&ply).unwrap(),
        );
        for (fa, fb) in a.face_uvs.iter().zip(&b.face_uvs) {
            for k in 0..3 {
                assert_eq!(a.uvs[fa[k] as usize], b.uvs[fb[k] as usize]);
            }
        }
        // the PLY's corners share texture vertices as the OBJ's do: the seam vertex 0 has two,
        // the corners of vertex 2 (one UV on both faces) one
        assert_eq!(b.uvs.len(), a.uvs.len());
        assert_eq!(b.face_uvs, vec![[0, 1, 2], [3, 2, 4]]);
        assert_eq!(read_mesh_positions(&ply).unwrap().positions, p);
        let plain = dir.join("plain.ply");
        std::fs::write(&plain, write_ply_mesh(&p32, &f, None, &[]).unwrap()).unwrap();
        let e = read_textured_mesh_file(&plain).unwrap_err().to_string();
        assert!(e.contains("plain.ply") && e.contains("no texture"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn errors_name_the_file() {
        let dir = std::env::temp_dir().join(format!("gg-meshfile-e-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let e = read_mesh_file(&dir.join("absent.ply"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("absent.ply"), "{e}");
        let e = read_mesh_file(Path::new("mesh.stl"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("mesh.stl") && e.contains(".ply"), "{e}");
        let bad = dir.join("bad.ply");
        std::fs::write(&bad, b"ply\nformat ascii 1.0\nend_header\n").unwrap();
        let e = read_mesh_file(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.ply") && e.contains("ascii"), "{e}");
        let nan = dir.join("nan.ply");
        let (p, _, f, _) = strip();
        let mut p32: Vec<[f32; 3]> = p.iter().map(|v| v.map(|c| c as f32)).collect();
        p32[2][1] = f32::INFINITY;
        std::fs::write(&nan, write_ply_mesh(&p32, &f, None, &[]).unwrap()).unwrap();
        let e = read_mesh_file(&nan).unwrap_err().to_string();
        assert!(e.contains("vertex 2"), "{e}");
        assert_eq!(read_mesh_positions(&nan).unwrap().non_finite, 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
