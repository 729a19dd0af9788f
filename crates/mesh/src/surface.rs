//! Points on a triangle mesh's surface, drawn uniformly by area: each lies on a face chosen with
//! probability proportional to its area, at barycentric coordinates uniform over the triangle
//! (`1 - √r₁, √r₁ (1 - r₂), √r₁ r₂`, Osada et al. 2002), with the face's unit normal.

use crate::{cross, norm, sub, TriMesh};

/// Points drawn on a surface, each with its face and where on it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfacePoints {
    /// The points, in the mesh's units.
    pub positions: Vec<[f64; 3]>,
    /// The unit normal of each point's face (counter-clockwise winding faces the normal).
    pub normals: Vec<[f64; 3]>,
    /// The face each point lies on.
    pub faces: Vec<u32>,
    /// Each point's barycentric coordinates on its face (non-negative, summing to 1).
    pub barycentric: Vec<[f64; 3]>,
    /// The mesh's area the points were drawn on (its faces of finite area), in its units².
    pub area: f64,
}

impl SurfacePoints {
    /// The vertex of its face each point is nearest to in barycentric terms (the corner of the
    /// largest coordinate): the vertex whose per-vertex labels the point takes.
    pub fn nearest_corners(&self, mesh: &TriMesh) -> Vec<u32> {
        nearest_corners(mesh, &self.faces, &self.barycentric)
    }
}

/// For points on `mesh` given by their faces and barycentric coordinates, the corner of each
/// one's face with the largest coordinate: the vertex whose per-vertex labels the point takes.
pub fn nearest_corners(mesh: &TriMesh, faces: &[u32], barycentric: &[[f64; 3]]) -> Vec<u32> {
    faces
        .iter()
        .zip(barycentric)
        .map(|(&f, b)| {
            let corner = (0..3).max_by(|&i, &j| b[i].total_cmp(&b[j])).unwrap_or(0);
            mesh.faces[f as usize][corner]
        })
        .collect()
}

/// Why no points could be drawn.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SurfaceError {
    /// The mesh has no face of positive, finite area.
    #[error("the mesh has no area to draw points on ({faces} faces, total area {area})")]
    NoArea {
        /// The mesh's faces.
        faces: usize,
        /// Their total area.
        area: f64,
    },
    /// A face names a vertex the mesh does not have.
    #[error("face {face} names vertex {vertex}, but the mesh has {vertices} vertices")]
    BadFace {
        /// The face's index.
        face: usize,
        /// The vertex it names.
        vertex: u32,
        /// The mesh's vertices.
        vertices: usize,
    },
}

/// Each face's area (a degenerate or non-finite face: 0).
pub fn face_areas(mesh: &TriMesh) -> Result<Vec<f64>, SurfaceError> {
    let n = mesh.positions.len();
    mesh.faces
        .iter()
        .enumerate()
        .map(|(fi, f)| {
            if let Some(&v) = f.iter().find(|&&v| v as usize >= n) {
                return Err(SurfaceError::BadFace {
                    face: fi,
                    vertex: v,
                    vertices: n,
                });
            }
            let [a, b, c] = f.map(|v| mesh.positions[v as usize]);
            let area = 0.5 * norm(cross(sub(b, a), sub(c, a)));
            Ok(if area.is_finite() { area } else { 0.0 })
        })
        .collect()
}

/// Draws `n` points on `mesh` uniformly by area. `uniform` gives numbers uniform in [0, 1) (the
/// caller's seeded generator: the same sequence gives the same points); it is called three
/// times a point.
pub fn sample_surface(
    mesh: &TriMesh,
    n: usize,
    mut uniform: impl FnMut() -> f64,
) -> Result<SurfacePoints, SurfaceError> {
    let areas = face_areas(mesh)?;
    let mut cumulative = Vec::with_capacity(areas.len());
    let mut total = 0.0;
    for a in &areas {
        total += a;
        cumulative.push(total);
    }
    if !(total > 0.0 && total.is_finite()) {
        return Err(SurfaceError::NoArea {
            faces: areas.len(),
            area: total,
        });
    }
    let mut out = SurfacePoints {
        positions: Vec::with_capacity(n),
        normals: Vec::with_capacity(n),
        faces: Vec::with_capacity(n),
        barycentric: Vec::with_capacity(n),
        area: total,
    };
    for _ in 0..n {
        // the first face whose cumulative area passes the draw: a face of no area is never chosen
        let target = uniform().clamp(0.0, 1.0) * total;
        let fi = cumulative
            .partition_point(|&c| c <= target)
            .min(areas.len() - 1);
        let fi = if areas[fi] > 0.0 {
            fi
        } else {
            // the draw fell on the very end: the last face with area
            areas.iter().rposition(|&a| a > 0.0).unwrap_or(fi)
        };
        let (r1, r2) = (uniform().clamp(0.0, 1.0).sqrt(), uniform().clamp(0.0, 1.0));
        let bary = [1.0 - r1, r1 * (1.0 - r2), r1 * r2];
        let [a, b, c] = mesh.faces[fi].map(|v| mesh.positions[v as usize]);
        let p = [0, 1, 2].map(|k| bary[0] * a[k] + bary[1] * b[k] + bary[2] * c[k]);
        let nrm = cross(sub(b, a), sub(c, a));
        let len = norm(nrm);
        out.positions.push(p);
        out.normals.push(nrm.map(|x| x / len));
        out.faces.push(fi as u32);
        out.barycentric.push(bary);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::splitmix;

    /// Four triangles of areas 0.5, 2, 4.5 and 0 (degenerate), in a strip.
    fn strip() -> TriMesh {
        TriMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [2.0, 0.0, 1.0],
                [0.0, 2.0, 1.0],
                [3.0, 0.0, 2.0],
                [0.0, 3.0, 2.0],
                [6.0, 0.0, 2.0],
            ],
            faces: vec![[0, 1, 2], [3, 4, 5], [5, 6, 4], [5, 7, 5]],
        }
    }

    #[test]
    fn faces_are_drawn_in_proportion_to_their_area() {
        let mesh = TriMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [3.0, 0.0, 0.0],
                [0.0, 3.0, 0.0],
                [0.0, 0.0, 2.0],
            ],
            faces: vec![[0, 1, 2], [0, 3, 4], [0, 1, 5], [1, 1, 2]],
        };
        let areas = face_areas(&mesh).unwrap();
        assert_eq!(areas, vec![0.5, 4.5, 1.0, 0.0]);
        let n = 60_000;
        let pts = sample_surface(&mesh, n, splitmix(7)).unwrap();
        let mut counts = [0usize; 4];
        for &f in &pts.faces {
            counts[f as usize] += 1;
        }
        assert_eq!(counts[3], 0, "a face of no area is never drawn");
        // Pearson's chi-square over the three faces with area: 2 degrees of freedom, 13.8 is
        // the 0.1 % critical value
        let total: f64 = areas.iter().sum();
        let chi2: f64 = (0..3)
            .map(|i| {
                let expected = n as f64 * areas[i] / total;
                (counts[i] as f64 - expected).powi(2) / expected
            })
            .sum();
        assert!(chi2 < 13.8, "chi2 {chi2}, counts {counts:?}");
    }

    #[test]
    fn points_are_uniform_within_their_triangle() {
        // the unit right triangle: points uniform over it have their mean at the centroid
        // (1/3, 1/3), and half of them where x + y < √½ (that corner holds half the area)
        let mesh = TriMesh {
            positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            faces: vec![[0, 1, 2]],
        };
        let n = 40_000;
        let pts = sample_surface(&mesh, n, splitmix(3)).unwrap();
        let mean = |k: usize| pts.positions.iter().map(|p| p[k]).sum::<f64>() / n as f64;
        assert!((mean(0) - 1.0 / 3.0).abs() < 0.01, "{}", mean(0));
        assert!((mean(1) - 1.0 / 3.0).abs() < 0.01, "{}", mean(1));
        let inner = pts
            .positions
            .iter()
            .filter(|p| p[0] + p[1] < 0.5f64.sqrt())
            .count() as f64
            / n as f64;
        assert!((inner - 0.5).abs() < 0.01, "{inner}");
        for (p, b) in pts.positions.iter().zip(&pts.barycentric) {
            assert!(b.iter().all(|&x| (0.0..=1.0).contains(&x)));
            assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            assert!(p[0] >= 0.0 && p[1] >= 0.0 && p[0] + p[1] <= 1.0 + 1e-12);
            assert_eq!(p[2], 0.0);
        }
        assert!(pts.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]));
    }

    #[test]
    fn a_point_near_a_corner_takes_that_corner() {
        let mesh = strip();
        let pts = sample_surface(&mesh, 4000, splitmix(11)).unwrap();
        let corners = pts.nearest_corners(&mesh);
        let mut near = 0;
        for (i, &v) in corners.iter().enumerate() {
            let face = mesh.faces[pts.faces[i] as usize];
            assert!(face.contains(&v));
            // well inside a corner's region (its coordinate at least 0.9) the corner is also
            // the nearest in space, on these well-shaped triangles
            if pts.barycentric[i].iter().any(|&b| b >= 0.9) {
                near += 1;
                let d = |u: u32| norm(sub(pts.positions[i], mesh.positions[u as usize]));
                assert!(face.iter().all(|&u| d(v) <= d(u)), "point {i}");
            }
        }
        assert!(near > 100, "{near} points near a corner");
    }

    #[test]
    fn the_same_draws_give_the_same_points_and_bad_meshes_are_named() {
        let mesh = strip();
        assert_eq!(
            sample_surface(&mesh, 100, splitmix(5)).unwrap(),
            sample_surface(&mesh, 100, splitmix(5)).unwrap()
        );
        let flat = TriMesh {
            positions: vec![[0.0; 3]; 3],
            faces: vec![[0, 1, 2]],
        };
        assert!(matches!(
            sample_surface(&flat, 10, splitmix(1)),
            Err(SurfaceError::NoArea { faces: 1, .. })
        ));
        let bad = TriMesh {
            positions: vec![[0.0; 3]; 3],
            faces: vec![[0, 1, 9]],
        };
        assert_eq!(
            sample_surface(&bad, 10, splitmix(1)),
            Err(SurfaceError::BadFace {
                face: 0,
                vertex: 9,
                vertices: 3
            })
        );
    }
}
