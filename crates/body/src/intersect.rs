//! Triangle–triangle intersections between body parts (arms through the trunk, leg through leg).

use crate::part::BodyPart;
use garmentgen_core::mesh::{cross, dot, sub};
use garmentgen_core::TriMesh;
use std::collections::HashMap;

/// Counts pairs of faces, one from each group, that intersect. Faces sharing a vertex are never
/// counted (they meet by construction). A face belongs to the part most of its vertices have.
pub fn count_part_intersections(
    mesh: &TriMesh,
    parts: &[BodyPart],
    group_a: &dyn Fn(BodyPart) -> bool,
    group_b: &dyn Fn(BodyPart) -> bool,
) -> usize {
    let face_part = |f: &[u32; 3]| -> BodyPart {
        let [a, b, c] = f.map(|i| parts[i as usize]);
        if b == c {
            b
        } else {
            a
        }
    };
    let a_faces: Vec<usize> = (0..mesh.faces.len())
        .filter(|&i| group_a(face_part(&mesh.faces[i])))
        .collect();
    let b_faces: Vec<usize> = (0..mesh.faces.len())
        .filter(|&i| group_b(face_part(&mesh.faces[i])))
        .collect();
    if a_faces.is_empty() || b_faces.is_empty() {
        return 0;
    }
    // uniform grid over group B, cell = 2 cm
    let cell = 0.02;
    let key = |p: f64| (p / cell).floor() as i32;
    let mut grid: HashMap<(i32, i32, i32), Vec<usize>> = HashMap::new();
    let aabb = |f: usize| {
        let t = mesh.faces[f].map(|i| mesh.positions[i as usize]);
        let mut lo = t[0];
        let mut hi = t[0];
        for p in &t[1..] {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    };
    for &f in &b_faces {
        let (lo, hi) = aabb(f);
        for x in key(lo[0])..=key(hi[0]) {
            for y in key(lo[1])..=key(hi[1]) {
                for z in key(lo[2])..=key(hi[2]) {
                    grid.entry((x, y, z)).or_default().push(f);
                }
            }
        }
    }
    let mut count = 0;
    let mut candidates = Vec::new();
    for &fa in &a_faces {
        let (lo, hi) = aabb(fa);
        candidates.clear();
        for x in key(lo[0])..=key(hi[0]) {
            for y in key(lo[1])..=key(hi[1]) {
                for z in key(lo[2])..=key(hi[2]) {
                    if let Some(list) = grid.get(&(x, y, z)) {
                        candidates.extend_from_slice(list);
                    }
                }
            }
        }
        candidates.sort_unstable();
        candidates.dedup();
        let ta = mesh.faces[fa];
        for &fb in &candidates {
            if fb == fa {
                continue;
            }
            let tb = mesh.faces[fb];
            if ta.iter().any(|v| tb.contains(v)) {
                continue;
            }
            let pa = ta.map(|i| mesh.positions[i as usize]);
            let pb = tb.map(|i| mesh.positions[i as usize]);
            if triangles_intersect(&pa, &pb) {
                count += 1;
            }
        }
    }
    count
}

/// Whether two triangles cross: some edge of one passes through the other. Touching and coplanar
/// configurations are not counted.
pub fn triangles_intersect(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> bool {
    (0..3).any(|k| segment_hits_triangle(a[k], a[(k + 1) % 3], b))
        || (0..3).any(|k| segment_hits_triangle(b[k], b[(k + 1) % 3], a))
}

/// Möller–Trumbore for a segment p→q against triangle t (strict interior).
pub fn segment_hits_triangle(p: [f64; 3], q: [f64; 3], t: &[[f64; 3]; 3]) -> bool {
    let d = sub(q, p);
    let e1 = sub(t[1], t[0]);
    let e2 = sub(t[2], t[0]);
    let h = cross(d, e2);
    let det = dot(e1, h);
    if det.abs() < 1e-18 {
        return false;
    }
    let inv = 1.0 / det;
    let s = sub(p, t[0]);
    let u = inv * dot(s, h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = cross(s, e1);
    let v = inv * dot(d, qv);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let tt = inv * dot(e2, qv);
    tt > 0.0 && tt < 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_and_separate_triangles() {
        let a = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let through = [[0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.3, 0.9, 1.0]];
        let apart = [[0.2, 0.2, 0.5], [0.2, 0.2, 1.0], [0.3, 0.9, 1.0]];
        assert!(triangles_intersect(&a, &through));
        assert!(!triangles_intersect(&a, &apart));
    }
}
