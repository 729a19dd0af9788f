//! A bounding-volume hierarchy over a static triangle mesh (the body) for closest-point queries,
//! with the sign from angle-weighted pseudo-normals (inside = negative).

use crate::vec::*;

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: V3,
    hi: V3,
    /// Leaf: first triangle index into `order`, count; inner: left child (right = left + 1... no: stored).
    start: u32,
    count: u32,
    left: u32,
    right: u32,
}

/// Where the closest point lies on its triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Feature {
    Face,
    Edge(u8),
    Vertex(u8),
}

/// The body as a collider.
pub struct BodyBvh {
    /// Vertex positions (cm).
    pub positions: Vec<V3>,
    /// Triangles (indices into `positions`).
    pub faces: Vec<[u32; 3]>,
    face_normals: Vec<V3>,
    vertex_normals: Vec<V3>,
    /// Per face, per edge (e, e+1): the sum of the two face normals along it.
    edge_normals: Vec<[V3; 3]>,
    nodes: Vec<Node>,
    order: Vec<u32>,
    /// In `order`: the corners of each face and its unit normal, contiguous for the leaves.
    leaf_faces: Vec<([V3; 3], V3)>,
    /// Per face: whether it lies within [`SHARP_REACH`] of a sharp convex feature (a vertex
    /// where the surface curves with a radius under [`SHARP_RADIUS`]: fingers, toes, the rims
    /// of the soles). Only there can a garment edge with both ends outside the body pass
    /// through it.
    near_sharp: Vec<bool>,
    /// Per face: kept by the filter.
    in_tree: Vec<bool>,
}

/// A convex feature curving with a radius under this is sharp (cm). A segment of length L whose
/// ends rest a distance h outside a surface of curvature radius R can cut through it only where
/// L² / (8 R) > h: with garment edges up to 1.5 cm and h at least the 0.25 cm thickness, R under
/// 1.2 cm; this keeps a margin over that.
pub const SHARP_RADIUS: f32 = 2.0;

/// Faces this close to a sharp vertex count as near it (cm): the closest body point of a garment
/// vertex on an edge through a sharp feature is on or next to the feature.
pub const SHARP_REACH: f32 = 2.0;

/// A closest-point answer.
#[derive(Clone, Copy, Debug)]
pub struct Closest {
    /// The closest point on the surface (cm).
    pub point: V3,
    /// Signed distance: negative inside the body.
    pub distance: f32,
    /// Outward unit normal at the query (from the surface towards the query point, flipped
    /// inside so that it always points out of the body).
    pub normal: V3,
    /// The face the closest point is on.
    pub face: u32,
}

const LEAF: usize = 4;

impl BodyBvh {
    /// Builds the tree over the faces for which `keep(face)` holds.
    pub fn new(positions: Vec<V3>, faces: Vec<[u32; 3]>, keep: impl Fn(usize) -> bool) -> Self {
        let nf = faces.len();
        let mut face_normals = vec![[0.0; 3]; nf];
        let mut vertex_normals = vec![[0.0f32; 3]; positions.len()];
        for (i, f) in faces.iter().enumerate() {
            let [a, b, c] = f.map(|v| positions[v as usize]);
            let n = normalize(cross(sub(b, a), sub(c, a)));
            face_normals[i] = n;
            // angle-weighted vertex normals
            let corners = [(a, b, c), (b, c, a), (c, a, b)];
            for (k, (p, q, r)) in corners.iter().enumerate() {
                let u = normalize(sub(*q, *p));
                let v = normalize(sub(*r, *p));
                let ang = dot(u, v).clamp(-1.0, 1.0).acos();
                let vn = &mut vertex_normals[f[k] as usize];
                *vn = add(*vn, scale(n, ang));
            }
        }
        for n in vertex_normals.iter_mut() {
            *n = normalize(*n);
        }
        let mut edge_map: std::collections::HashMap<(u32, u32), V3> =
            std::collections::HashMap::new();
        for (i, f) in faces.iter().enumerate() {
            for e in 0..3 {
                let (a, b) = (f[e], f[(e + 1) % 3]);
                let s = edge_map.entry((a.min(b), a.max(b))).or_insert([0.0; 3]);
                *s = add(*s, face_normals[i]);
            }
        }
        let edge_normals = faces
            .iter()
            .map(|f| {
                let mut out = [[0.0; 3]; 3];
                for (e, slot) in out.iter_mut().enumerate() {
                    let (a, b) = (f[e], f[(e + 1) % 3]);
                    *slot = normalize(edge_map[&(a.min(b), a.max(b))]);
                }
                out
            })
            .collect();
        let mut order: Vec<u32> = (0..nf as u32).filter(|&i| keep(i as usize)).collect();
        let centroids: Vec<V3> = faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|v| positions[v as usize]);
                scale(add(add(a, b), c), 1.0 / 3.0)
            })
            .collect();
        let mut nodes = Vec::new();
        if !order.is_empty() {
            let n = order.len();
            build(&positions, &faces, &centroids, &mut order, 0, n, &mut nodes);
        }
        let leaf_faces = order
            .iter()
            .map(|&fi| {
                let f = faces[fi as usize];
                (f.map(|v| positions[v as usize]), face_normals[fi as usize])
            })
            .collect();
        let near_sharp = near_sharp_features(&positions, &faces, &face_normals);
        let mut in_tree = vec![false; nf];
        order.iter().for_each(|&f| in_tree[f as usize] = true);
        Self {
            positions,
            faces,
            face_normals,
            vertex_normals,
            edge_normals,
            nodes,
            order,
            leaf_faces,
            near_sharp,
            in_tree,
        }
    }

    /// Whether face `f` is one of the collider's (the filter of [`BodyBvh::new`] kept it).
    fn in_tree(&self, f: u32) -> bool {
        self.in_tree.get(f as usize).copied().unwrap_or(false)
    }

    /// Whether face `f` lies near a sharp convex feature of the surface (see [`SHARP_RADIUS`]).
    pub fn near_sharp(&self, f: u32) -> bool {
        self.near_sharp.get(f as usize).copied().unwrap_or(true)
    }

    /// How many faces the segment a -> b crosses (interior crossings; faces having a vertex in
    /// `skip` are left out, so that a mesh's own edges can be tested against it).
    pub fn segment_crossings(&self, a: V3, b: V3, skip: [u32; 2]) -> usize {
        self.crossed_faces(a, b, skip).len()
    }

    /// The faces the segment a -> b crosses, as [`BodyBvh::segment_crossings`] counts them.
    pub fn crossed_faces(&self, a: V3, b: V3, skip: [u32; 2]) -> Vec<u32> {
        let mut hits = Vec::new();
        if self.nodes.is_empty() {
            return hits;
        }
        let (lo, hi) = (
            [0, 1, 2].map(|k| a[k].min(b[k])),
            [0, 1, 2].map(|k| a[k].max(b[k])),
        );
        let mut stack = [0u32; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let node = &self.nodes[stack[top] as usize];
            if (0..3).any(|k| node.hi[k] < lo[k] || node.lo[k] > hi[k]) {
                continue;
            }
            if node.count > 0 {
                let range = node.start as usize..(node.start + node.count) as usize;
                for (&fi, &([p, q, r], _)) in self.order[range.clone()]
                    .iter()
                    .zip(&self.leaf_faces[range])
                {
                    let f = self.faces[fi as usize];
                    if f.iter().any(|v| skip.contains(v)) {
                        continue;
                    }
                    if segment_hits_triangle(a, b, p, q, r) {
                        hits.push(fi);
                    }
                }
            } else {
                stack[top] = node.left;
                stack[top + 1] = node.right;
                top += 2;
            }
        }
        hits
    }

    /// The closest point of the surface to `p` within `max_distance`, or None.
    pub fn closest(&self, p: V3, max_distance: f32) -> Option<Closest> {
        self.closest_near(p, max_distance, u32::MAX)
    }

    /// As [`BodyBvh::closest`], starting from face `hint` (a face near `p`, such as the last
    /// closest one of a particle that moved little; `u32::MAX`: none): its distance bounds the
    /// search, which then visits only the nodes nearer than it. The same answer (ties aside).
    pub fn closest_near(&self, p: V3, max_distance: f32, hint: u32) -> Option<Closest> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best_d2 = max_distance * max_distance;
        let mut best: Option<(u32, V3, Feature)> = None;
        if let Some(f) = self.faces.get(hint as usize).filter(|_| self.in_tree(hint)) {
            let [a, b, c] = f.map(|v| self.positions[v as usize]);
            let (q, feat) = closest_on_triangle(p, a, b, c);
            let d = sub(p, q);
            let d2 = dot(d, d);
            if d2 < best_d2 {
                best_d2 = d2;
                best = Some((hint, q, feat));
            }
        }
        // depth-first: at most one pending sibling per level of the median-split tree (depth
        // under 32 for any u32 face count), so 64 entries never overflow
        // (node, squared distance to its box), so that each box is measured once
        let mut stack = [(0u32, 0.0f32); 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (ni, box_d2) = stack[top];
            if box_d2 > best_d2 {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let range = node.start as usize..(node.start + node.count) as usize;
                for (&fi, &([a, b, c], n)) in self.order[range.clone()]
                    .iter()
                    .zip(&self.leaf_faces[range])
                {
                    // the distance to the face's plane bounds the distance to the face
                    let h = dot(n, sub(p, a));
                    if h * h >= best_d2 {
                        continue;
                    }
                    let (q, feat) = closest_on_triangle(p, a, b, c);
                    let d = sub(p, q);
                    let d2 = dot(d, d);
                    if d2 < best_d2 {
                        best_d2 = d2;
                        best = Some((fi, q, feat));
                    }
                }
            } else {
                // nearer child last, so it pops first
                let (l, r) = (node.left, node.right);
                let dl = box_distance2(p, self.nodes[l as usize].lo, self.nodes[l as usize].hi);
                let dr = box_distance2(p, self.nodes[r as usize].lo, self.nodes[r as usize].hi);
                let (near, far) = if dl < dr {
                    ((l, dl), (r, dr))
                } else {
                    ((r, dr), (l, dl))
                };
                stack[top] = far;
                stack[top + 1] = near;
                top += 2;
            }
        }
        let (fi, q, feat) = best?;
        let f = self.faces[fi as usize];
        let pseudo = match feat {
            Feature::Face => self.face_normals[fi as usize],
            Feature::Edge(e) => self.edge_normals[fi as usize][e as usize],
            Feature::Vertex(k) => self.vertex_normals[f[k as usize] as usize],
        };
        let d = sub(p, q);
        let dist = norm(d);
        let inside = dot(d, pseudo) < 0.0;
        let normal = if dist > 1e-7 {
            let n = scale(d, 1.0 / dist);
            if inside {
                scale(n, -1.0)
            } else {
                n
            }
        } else {
            pseudo
        };
        Some(Closest {
            point: q,
            distance: if inside { -dist } else { dist },
            normal,
            face: fi,
        })
    }
}

/// Per face, whether it is within [`SHARP_REACH`] of a vertex where the surface turns convexly
/// with a radius under [`SHARP_RADIUS`]: at each edge between two faces, the turn of the normals
/// over the distance between the faces' centroids (a cylinder of radius R turns by s / R over
/// s); boundary edges and degenerate faces count as sharp.
fn near_sharp_features(positions: &[V3], faces: &[[u32; 3]], normals: &[V3]) -> Vec<bool> {
    let centroid = |f: usize| {
        let [a, b, c] = faces[f].map(|v| positions[v as usize]);
        scale(add(add(a, b), c), 1.0 / 3.0)
    };
    let mut edge_faces: std::collections::HashMap<(u32, u32), Vec<u32>> =
        std::collections::HashMap::new();
    for (i, f) in faces.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (f[e], f[(e + 1) % 3]);
            edge_faces
                .entry((a.min(b), a.max(b)))
                .or_default()
                .push(i as u32);
        }
    }
    let mut sharp = vec![false; positions.len()];
    for (&(a, b), fs) in &edge_faces {
        let is_sharp = match fs.as_slice() {
            [f, g] => {
                let (f, g) = (*f as usize, *g as usize);
                let (nf, ng) = (normals[f], normals[g]);
                let degenerate = dot(nf, nf) < 0.5 || dot(ng, ng) < 0.5;
                let d = sub(centroid(g), centroid(f));
                // convex: the other face lies behind this one's plane
                let convex = dot(d, nf) < 0.0 || dot(scale(d, -1.0), ng) < 0.0;
                let turn = dot(nf, ng).clamp(-1.0, 1.0).acos();
                degenerate || (convex && turn > 1e-6 && norm(d) / turn < SHARP_RADIUS)
            }
            _ => true,
        };
        if is_sharp {
            sharp[a as usize] = true;
            sharp[b as usize] = true;
        }
    }
    // faces near a sharp vertex, through a grid of cells of the reach
    let cell = SHARP_REACH;
    let key = |p: V3| p.map(|c| (c / cell).floor() as i32);
    let mut grid: std::collections::HashMap<[i32; 3], Vec<u32>> = std::collections::HashMap::new();
    for (i, p) in positions.iter().enumerate().filter(|(i, _)| sharp[*i]) {
        grid.entry(key(*p)).or_default().push(i as u32);
    }
    (0..faces.len())
        .map(|f| {
            if faces[f].iter().any(|&v| sharp[v as usize]) {
                return true;
            }
            let c = centroid(f);
            // the face's own size adds to the reach
            let size = faces[f]
                .iter()
                .map(|&v| norm(sub(positions[v as usize], c)))
                .fold(0.0, f32::max);
            let reach = SHARP_REACH + size;
            let k = key(c);
            let span = (reach / cell).ceil() as i32;
            for dx in -span..=span {
                for dy in -span..=span {
                    for dz in -span..=span {
                        let Some(vs) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                            continue;
                        };
                        if vs
                            .iter()
                            .any(|&v| norm(sub(positions[v as usize], c)) <= reach)
                        {
                            return true;
                        }
                    }
                }
            }
            false
        })
        .collect()
}

fn build(
    pos: &[V3],
    faces: &[[u32; 3]],
    cent: &[V3],
    order: &mut [u32],
    start: usize,
    end: usize,
    nodes: &mut Vec<Node>,
) -> u32 {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for &fi in &order[start..end] {
        for &v in &faces[fi as usize] {
            let p = pos[v as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    let id = nodes.len() as u32;
    nodes.push(Node {
        lo,
        hi,
        start: start as u32,
        count: (end - start) as u32,
        left: 0,
        right: 0,
    });
    if end - start <= LEAF {
        return id;
    }
    let ext = sub(hi, lo);
    let axis = if ext[0] >= ext[1] && ext[0] >= ext[2] {
        0
    } else if ext[1] >= ext[2] {
        1
    } else {
        2
    };
    let mid = (start + end) / 2;
    order[start..end].select_nth_unstable_by(mid - start, |a, b| {
        cent[*a as usize][axis].total_cmp(&cent[*b as usize][axis])
    });
    let l = build(pos, faces, cent, order, start, mid, nodes);
    let r = build(pos, faces, cent, order, mid, end, nodes);
    nodes[id as usize].count = 0;
    nodes[id as usize].left = l;
    nodes[id as usize].right = r;
    id
}

/// Whether the segment a -> b passes through the interior of triangle pqr (Möller–Trumbore;
/// grazing the triangle's edges or lying in its plane does not count).
pub(crate) fn segment_hits_triangle(a: V3, b: V3, p: V3, q: V3, r: V3) -> bool {
    let d = sub(b, a);
    let (e1, e2) = (sub(q, p), sub(r, p));
    let h = cross(d, e2);
    let det = dot(e1, h);
    if det.abs() < 1e-12 {
        return false;
    }
    let inv = 1.0 / det;
    let s = sub(a, p);
    let u = dot(s, h) * inv;
    if u <= 0.0 || u >= 1.0 {
        return false;
    }
    let qv = cross(s, e1);
    let v = dot(d, qv) * inv;
    if v <= 0.0 || u + v >= 1.0 {
        return false;
    }
    let t = dot(e2, qv) * inv;
    t > 0.0 && t < 1.0
}

/// Squared distance from `p` to the box (0 inside), without branches.
fn box_distance2(p: V3, lo: V3, hi: V3) -> f32 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let d = (lo[k] - p[k]).max(p[k] - hi[k]).max(0.0);
        d2 += d * d;
    }
    d2
}

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection 5.1.5), with the
/// feature it lies on.
pub(crate) fn closest_on_triangle(p: V3, a: V3, b: V3, c: V3) -> (V3, Feature) {
    let (q, _, f) = closest_on_triangle_bary(p, a, b, c);
    (q, f)
}

/// The closest point of triangle (a, b, c) to p (Ericson's regions), with its barycentric
/// coordinates and the feature it lies on.
pub(crate) fn closest_on_triangle_bary(p: V3, a: V3, b: V3, c: V3) -> (V3, [f32; 3], Feature) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, [1.0, 0.0, 0.0], Feature::Vertex(0));
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, [0.0, 1.0, 0.0], Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (add(a, scale(ab, v)), [1.0 - v, v, 0.0], Feature::Edge(0));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, [0.0, 0.0, 1.0], Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (add(a, scale(ac, w)), [1.0 - w, 0.0, w], Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (
            add(b, scale(sub(c, b), w)),
            [0.0, 1.0 - w, w],
            Feature::Edge(1),
        );
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (
        add(a, add(scale(ab, v), scale(ac, w))),
        [1.0 - v - w, v, w],
        Feature::Face,
    )
}

/// The unit octahedron (vertices, outward-wound faces), a closed test body.
pub fn octahedron_mesh() -> (Vec<V3>, Vec<[u32; 3]>) {
    let p = vec![
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let f = vec![
        [0, 2, 4],
        [2, 1, 4],
        [1, 3, 4],
        [3, 0, 4],
        [2, 0, 5],
        [1, 2, 5],
        [3, 1, 5],
        [0, 3, 5],
    ];
    (p, f)
}

/// A closed ball of `radius` around the origin: the octahedron subdivided `levels` times
/// (8 * 4^levels outward-wound faces), its vertices on the sphere. A test and benchmark body.
pub fn sphere_mesh(radius: f32, levels: u32) -> (Vec<V3>, Vec<[u32; 3]>) {
    let (mut p, mut f) = octahedron_mesh();
    for _ in 0..levels {
        let mut mid = std::collections::HashMap::new();
        let mut nf = Vec::with_capacity(4 * f.len());
        for t in &f {
            let m = [0, 1, 2].map(|e| {
                let (a, b) = (t[e].min(t[(e + 1) % 3]), t[e].max(t[(e + 1) % 3]));
                *mid.entry((a, b)).or_insert_with(|| {
                    p.push(normalize(add(p[a as usize], p[b as usize])));
                    p.len() as u32 - 1
                })
            });
            nf.extend([
                [t[0], m[0], m[2]],
                [m[0], t[1], m[1]],
                [m[2], m[1], t[2]],
                m,
            ]);
        }
        f = nf;
    }
    (p.into_iter().map(|q| scale(q, radius)).collect(), f)
}

/// A level square sheet of n x n vertices `spacing` cm apart from `origin` along x and z, two
/// triangles per square (normals up). A test and benchmark cloth.
pub fn grid_mesh(n: u32, spacing: f32, origin: V3) -> (Vec<V3>, Vec<[u32; 3]>) {
    let mut p = Vec::with_capacity((n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            p.push(add(origin, [i as f32 * spacing, 0.0, j as f32 * spacing]));
        }
    }
    let mut f = Vec::new();
    for j in 0..n.saturating_sub(1) {
        for i in 0..n - 1 {
            let a = i + n * j;
            f.push([a, a + n, a + 1]);
            f.push([a + 1, a + n, a + n + 1]);
        }
    }
    (p, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed octahedron of radius 1.
    fn octahedron() -> BodyBvh {
        let (p, f) = super::octahedron_mesh();
        BodyBvh::new(p, f, |_| true)
    }

    #[test]
    fn segments_crossing_the_surface_are_counted() {
        let b = octahedron();
        // through the middle: in one face, out of the opposite one
        assert_eq!(
            b.segment_crossings([-2.0, 0.1, 0.2], [2.0, 0.1, 0.2], [u32::MAX; 2]),
            2
        );
        // ending inside: one crossing
        assert_eq!(
            b.segment_crossings([-2.0, 0.1, 0.2], [0.0, 0.1, 0.2], [u32::MAX; 2]),
            1
        );
        // outside, and inside: none
        assert_eq!(
            b.segment_crossings([2.0, 2.0, 2.0], [3.0, 2.0, 2.0], [u32::MAX; 2]),
            0
        );
        assert_eq!(
            b.segment_crossings([0.1, 0.1, 0.1], [-0.1, 0.0, 0.1], [u32::MAX; 2]),
            0
        );
        // faces around vertex 0 (+x) skipped: the exit through the +x side is not counted
        assert_eq!(
            b.segment_crossings([-2.0, 0.1, 0.2], [2.0, 0.1, 0.2], [0, u32::MAX]),
            1
        );
    }

    #[test]
    fn signed_distances_of_an_octahedron() {
        let b = octahedron();
        let face_d = 1.0 / 3f32.sqrt();
        let c = b.closest([0.0, 0.0, 0.0], 10.0).unwrap();
        assert!((c.distance + face_d).abs() < 1e-5, "{c:?}");
        let c = b.closest([2.0, 2.0, 2.0], 10.0).unwrap();
        assert!(c.distance > 0.0 && (c.distance - (2.0 * 3f32.sqrt() - face_d)).abs() < 1e-4);
        // near a vertex and an edge, outside and inside
        assert!(b.closest([1.5, 0.0, 0.0], 10.0).unwrap().distance > 0.0);
        assert!(b.closest([0.9, 0.0, 0.0], 10.0).unwrap().distance < 0.0);
        assert!(b.closest([0.6, 0.6, 0.0], 10.0).unwrap().distance > 0.0);
        assert!(b.closest([0.4, 0.4, 0.0], 10.0).unwrap().distance < 0.0);
        assert!(b.closest([5.0, 0.0, 0.0], 1.0).is_none());
    }
}
