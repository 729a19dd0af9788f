//! Geodesic distances on a triangle mesh by fast marching (Kimmel and Sethian's triangle update
//! with a Dijkstra fall-back where the update is not causal).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use garmentgen_mesh::TriMesh;
use garmentgen_mesh::{dot, norm, sub};

/// Rings of vertices around the source that start from their straight-line distance.
pub const SEED_RINGS: usize = 2;

#[derive(PartialEq)]
struct Entry(f64, u32);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // min-heap on distance, ties by vertex id
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// Geodesic distance from a surface point `source` lying on face `source_face` to every
/// vertex, stopping once every vertex of `stop_face` is final (pass `None` for all vertices).
/// Unreached vertices are infinite.
pub fn distances_from_point(
    mesh: &TriMesh,
    vertex_faces: &[Vec<u32>],
    source_face: u32,
    source: [f64; 3],
    stop_face: Option<u32>,
) -> Vec<f64> {
    let n = mesh.positions.len();
    let pos = &mesh.positions;
    let mut dist = vec![f64::INFINITY; n];
    let mut done = vec![false; n];
    let mut heap = BinaryHeap::new();
    // near the source the surface is nearly flat and the front strongly curved, which a
    // first-order march handles worst: start from straight-line distances over two face rings
    let mut ring: Vec<u32> = mesh.faces[source_face as usize].to_vec();
    for _ in 0..SEED_RINGS {
        let mut next = ring.clone();
        for &v in &ring {
            for &f in &vertex_faces[v as usize] {
                next.extend_from_slice(&mesh.faces[f as usize]);
            }
        }
        next.sort_unstable();
        next.dedup();
        ring = next;
    }
    for &v in &ring {
        let d = norm(sub(pos[v as usize], source));
        if d < dist[v as usize] {
            dist[v as usize] = d;
            heap.push(Entry(d, v));
        }
    }
    let mut remaining_stop: Vec<u32> = stop_face
        .map(|f| mesh.faces[f as usize].to_vec())
        .unwrap_or_default();
    while let Some(Entry(d, v)) = heap.pop() {
        if done[v as usize] || d > dist[v as usize] {
            continue;
        }
        done[v as usize] = true;
        if stop_face.is_some() {
            remaining_stop.retain(|&s| s != v);
            if remaining_stop.is_empty() {
                break;
            }
        }
        // update the unfinished vertices of every face around v that has two final vertices
        for &f in &vertex_faces[v as usize] {
            let fv = mesh.faces[f as usize];
            for k in 0..3 {
                let c = fv[k];
                if done[c as usize] {
                    continue;
                }
                let a = fv[(k + 1) % 3];
                let b = fv[(k + 2) % 3];
                let candidate = if done[a as usize] && done[b as usize] {
                    triangle_update(
                        pos[a as usize],
                        pos[b as usize],
                        pos[c as usize],
                        dist[a as usize],
                        dist[b as usize],
                    )
                } else if done[a as usize] {
                    dist[a as usize] + norm(sub(pos[c as usize], pos[a as usize]))
                } else if done[b as usize] {
                    dist[b as usize] + norm(sub(pos[c as usize], pos[b as usize]))
                } else {
                    continue;
                };
                if candidate < dist[c as usize] {
                    dist[c as usize] = candidate;
                    heap.push(Entry(candidate, c));
                }
            }
        }
    }
    dist
}

/// Arrival time at `c` from a planar front known at `a` and `b` (Kimmel and Sethian); where
/// the front would not reach `c` from inside the triangle, the best path through the edge ab.
fn triangle_update(a: [f64; 3], b: [f64; 3], c: [f64; 3], ta: f64, tb: f64) -> f64 {
    let e1 = sub(a, c);
    let e2 = sub(b, c);
    let fallback = || edge_update(a, b, c, ta, tb);
    let g11 = dot(e1, e1);
    let g12 = dot(e1, e2);
    let g22 = dot(e2, e2);
    let det = g11 * g22 - g12 * g12;
    if det <= 1e-30 {
        return fallback();
    }
    let (q11, q12, q22) = (g22 / det, -g12 / det, g11 / det);
    // (t - T 1)^T Q (t - T 1) = 1 with Q = (P^T P)^-1, P = [e1 e2]
    let a2 = q11 + 2.0 * q12 + q22;
    let b1 = (q11 + q12) * ta + (q12 + q22) * tb;
    let c0 = ta * (q11 * ta + q12 * tb) + tb * (q12 * ta + q22 * tb) - 1.0;
    let disc = b1 * b1 - a2 * c0;
    if disc < 0.0 || a2 <= 0.0 {
        return fallback();
    }
    let t = (b1 + disc.sqrt()) / a2;
    // causality: the gradient P Q (t - T 1) must point into c from inside the triangle
    let r = [ta - t, tb - t];
    let coeff = [q11 * r[0] + q12 * r[1], q12 * r[0] + q22 * r[1]];
    if t >= ta.max(tb) && coeff[0] <= 0.0 && coeff[1] <= 0.0 {
        t.min(fallback())
    } else {
        fallback()
    }
}

/// Arrival time at `c` through the edge ab, the arrival times along ab interpolated linearly
/// between `ta` and `tb`: the minimum over points x on ab of t(x) + |c - x|. Where the front is
/// planar and reaches c from inside the triangle this is the exact planar-wave update; it never
/// exceeds the two edge (Dijkstra) paths, so it stays monotone on obtuse triangles too.
fn edge_update(a: [f64; 3], b: [f64; 3], c: [f64; 3], ta: f64, tb: f64) -> f64 {
    let u = sub(a, b);
    let w = sub(c, b);
    let len = norm(u);
    let edges = (ta + norm(sub(c, a))).min(tb + norm(w));
    if len <= 1e-15 {
        return edges;
    }
    let dt = ta - tb;
    let alpha = dot(w, u) / len; // position of c's foot along b->a
    let h2 = (dot(w, w) - alpha * alpha).max(0.0);
    let r = dt / len;
    if r.abs() >= 1.0 {
        return edges;
    }
    // stationary point of f(s) = tb + dt (alpha - s) / len + sqrt(s^2 + h^2), s = alpha - lambda len
    let s_opt = h2.sqrt() * r / (1.0 - r * r).sqrt();
    let lambda = ((alpha - s_opt) / len).clamp(0.0, 1.0);
    let x = [
        b[0] + lambda * u[0],
        b[1] + lambda * u[1],
        b[2] + lambda * u[2],
    ];
    let t = tb + lambda * dt + norm(sub(c, x));
    t.min(edges)
}

/// Faces around each vertex.
pub fn vertex_faces(mesh: &TriMesh) -> Vec<Vec<u32>> {
    let mut vf = vec![Vec::new(); mesh.positions.len()];
    for (fi, f) in mesh.faces.iter().enumerate() {
        for &v in f {
            vf[v as usize].push(fi as u32);
        }
    }
    vf
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_grid_distances_are_euclidean_within_two_percent() {
        let n = 30;
        let mut positions = Vec::new();
        for j in 0..=n {
            for i in 0..=n {
                positions.push([i as f64 / n as f64, j as f64 / n as f64, 0.0]);
            }
        }
        let mut faces = Vec::new();
        let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
        for j in 0..n {
            for i in 0..n {
                faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        let mesh = TriMesh::new(positions, faces);
        let vf = vertex_faces(&mesh);
        let d = distances_from_point(&mesh, &vf, 0, [0.02, 0.01, 0.0], None);
        let (mut worst, mut dijkstra_worst) = (0.0f64, 0.0f64);
        for (v, p) in mesh.positions.iter().enumerate() {
            let exact = ((p[0] - 0.02).powi(2) + (p[1] - 0.01).powi(2)).sqrt();
            if exact > 0.2 {
                worst = worst.max((d[v] - exact).abs() / exact);
                // an edge path on this grid: straight and diagonal steps
                let (dx, dy) = ((p[0] - 0.02).abs(), (p[1] - 0.01).abs());
                let grid = (dx - dy).abs() + dx.min(dy) * 2f64.sqrt();
                dijkstra_worst = dijkstra_worst.max((grid - exact) / exact);
            }
        }
        // fast marching is an order of magnitude better than walking along edges
        assert!(worst < 0.02, "worst relative error {worst}");
        assert!(dijkstra_worst > 0.05, "{dijkstra_worst}");
    }
}
#[cfg(test)]
mod update_tests {
    #[test]
    fn planar_wave() {
        let t = super::triangle_update([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1.0, 0.0], 1.0, 1.0);
        assert!((t - 2.0).abs() < 1e-9, "{t}");
        let g = [0.28, 0.96]; // arrives at c through the edge ab
        let f = |p: [f64; 3]| p[0] * g[0] + p[1] * g[1] + 3.0;
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.3, 0.9, 0.0]);
        let t = super::triangle_update(a, b, c, f(a), f(b));
        assert!((t - f(c)).abs() < 1e-9, "{t} vs {}", f(c));
    }
}
