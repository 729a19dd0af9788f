//! Indexed triangle meshes (positions in the unit of their source; bodies use metres).

use std::collections::HashMap;

/// An indexed triangle mesh.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Triangles as three indices into `positions`, counter-clockwise seen from outside.
    pub faces: Vec<[u32; 3]>,
}

/// Edge and component counts of a triangle mesh.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Topology {
    /// Vertices, referenced or not.
    pub vertices: usize,
    /// Distinct undirected edges of the faces.
    pub edges: usize,
    /// Faces, degenerate ones included.
    pub faces: usize,
    /// Edges with exactly one incident face.
    pub boundary_edges: usize,
    /// Edges with more than two incident faces.
    pub non_manifold_edges: usize,
    /// Edges whose two faces traverse them in the same direction (inconsistent orientation).
    pub misoriented_edges: usize,
    /// Vertices whose incident faces do not form a single fan.
    pub non_manifold_vertices: usize,
    /// Vertices referenced by no face.
    pub unreferenced_vertices: usize,
    /// Connected components (over faces).
    pub components: usize,
    /// Faces with a repeated vertex index.
    pub degenerate_faces: usize,
}

impl Topology {
    /// V - E + F.
    pub fn euler_characteristic(&self) -> i64 {
        self.vertices as i64 - self.edges as i64 + self.faces as i64
    }

    /// A closed, consistently oriented 2-manifold (every edge has exactly two faces, every
    /// vertex a single fan, no unreferenced vertex).
    pub fn is_closed_manifold(&self) -> bool {
        self.boundary_edges == 0
            && self.non_manifold_edges == 0
            && self.misoriented_edges == 0
            && self.non_manifold_vertices == 0
            && self.unreferenced_vertices == 0
            && self.degenerate_faces == 0
    }
}

impl TriMesh {
    /// A mesh of these positions and faces (not checked: see [`TriMesh::topology`]).
    pub fn new(positions: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Self {
        Self { positions, faces }
    }

    /// Axis-aligned bounding box (min, max); zeros for an empty mesh.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        if self.positions.is_empty() {
            return ([0.0; 3], [0.0; 3]);
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in &self.positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }

    /// One step of Loop subdivision (Loop 1987): every triangle becomes four, new edge points
    /// are 3/8 of the edge's ends plus 1/8 of the two opposite vertices, old vertices move to
    /// Warren's weights. Vertices and edges on a boundary keep midpoints and positions.
    pub fn loop_subdivide(&self) -> TriMesh {
        let nv = self.positions.len();
        let mut edge_index: HashMap<(u32, u32), u32> = HashMap::new();
        let mut opposite: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
        for f in &self.faces {
            for e in 0..3 {
                let (a, b, c) = (f[e], f[(e + 1) % 3], f[(e + 2) % 3]);
                opposite.entry((a.min(b), a.max(b))).or_default().push(c);
            }
        }
        let mut positions = self.positions.clone();
        let neighbours = self.vertex_neighbours();
        let mut on_boundary = vec![false; nv];
        for (&(a, b), opp) in &opposite {
            if opp.len() != 2 {
                on_boundary[a as usize] = true;
                on_boundary[b as usize] = true;
            }
        }
        for v in 0..nv {
            let ring = &neighbours[v];
            let n = ring.len();
            if n < 3 || on_boundary[v] {
                continue;
            }
            let nf = n as f64;
            let t = 3.0 / 8.0 + 0.25 * (2.0 * std::f64::consts::PI / nf).cos();
            let beta = (5.0 / 8.0 - t * t) / nf;
            let mut p = scale(self.positions[v], 1.0 - nf * beta);
            for &u in ring {
                p = add(p, scale(self.positions[u as usize], beta));
            }
            positions[v] = p;
        }
        let mut keys: Vec<&(u32, u32)> = opposite.keys().collect();
        keys.sort();
        for &&(a, b) in &keys {
            let pa = self.positions[a as usize];
            let pb = self.positions[b as usize];
            let opp = &opposite[&(a, b)];
            let p = if opp.len() == 2 {
                let pc = self.positions[opp[0] as usize];
                let pd = self.positions[opp[1] as usize];
                add(scale(add(pa, pb), 3.0 / 8.0), scale(add(pc, pd), 1.0 / 8.0))
            } else {
                scale(add(pa, pb), 0.5)
            };
            edge_index.insert((a, b), positions.len() as u32);
            positions.push(p);
        }
        let mid = |a: u32, b: u32| edge_index[&(a.min(b), a.max(b))];
        let mut faces = Vec::with_capacity(self.faces.len() * 4);
        for &[a, b, c] in &self.faces {
            let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
            faces.push([a, ab, ca]);
            faces.push([ab, b, bc]);
            faces.push([ca, bc, c]);
            faces.push([ab, bc, ca]);
        }
        TriMesh { positions, faces }
    }

    /// Total surface area.
    pub fn area(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| self.positions[i as usize]);
                0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    /// Enclosed volume (positive for outward-facing triangles of a closed mesh).
    pub fn signed_volume(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| self.positions[i as usize]);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Vertex neighbours (1-ring), sorted and without duplicates.
    pub fn vertex_neighbours(&self) -> Vec<Vec<u32>> {
        let mut nb = vec![Vec::new(); self.positions.len()];
        for f in &self.faces {
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                nb[a as usize].push(b);
                nb[b as usize].push(a);
            }
        }
        for n in &mut nb {
            n.sort_unstable();
            n.dedup();
        }
        nb
    }

    /// Counts edges, boundaries, non-manifold elements and components.
    pub fn topology(&self) -> Topology {
        let nv = self.positions.len();
        // directed edge -> count; undirected edge -> faces
        let mut undirected: HashMap<(u32, u32), (u32, u32)> =
            HashMap::with_capacity(self.faces.len() * 2);
        let mut degenerate = 0;
        let mut referenced = vec![false; nv];
        for f in &self.faces {
            if f[0] == f[1] || f[1] == f[2] || f[0] == f[2] {
                degenerate += 1;
            }
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                referenced[a as usize] = true;
                let key = (a.min(b), a.max(b));
                let e = undirected.entry(key).or_insert((0, 0));
                if a < b {
                    e.0 += 1;
                } else {
                    e.1 += 1;
                }
            }
        }
        let mut boundary = 0;
        let mut non_manifold = 0;
        let mut misoriented = 0;
        for &(fwd, bwd) in undirected.values() {
            match fwd + bwd {
                1 => boundary += 1,
                2 => {
                    if fwd != 1 {
                        misoriented += 1
                    }
                }
                _ => non_manifold += 1,
            }
        }
        // components over faces via union-find on vertices
        let mut parent: Vec<u32> = (0..nv as u32).collect();
        fn find(p: &mut [u32], mut x: u32) -> u32 {
            while p[x as usize] != x {
                p[x as usize] = p[p[x as usize] as usize];
                x = p[x as usize];
            }
            x
        }
        for f in &self.faces {
            for k in 1..3 {
                let (ra, rb) = (find(&mut parent, f[0]), find(&mut parent, f[k]));
                if ra != rb {
                    parent[ra as usize] = rb;
                }
            }
        }
        let mut roots = std::collections::HashSet::new();
        for v in 0..nv as u32 {
            if referenced[v as usize] {
                roots.insert(find(&mut parent, v));
            }
        }
        // vertex fans: faces around a vertex must form one connected fan through shared edges
        let mut incident: Vec<Vec<u32>> = vec![Vec::new(); nv];
        for (fi, f) in self.faces.iter().enumerate() {
            for &v in f {
                incident[v as usize].push(fi as u32);
            }
        }
        let mut non_manifold_vertices = 0;
        for (v, faces) in incident.iter().enumerate() {
            if faces.len() < 2 {
                continue;
            }
            // link: for each incident face, the two other vertices; connect faces sharing one
            let others: Vec<[u32; 2]> = faces
                .iter()
                .map(|&fi| {
                    let f = self.faces[fi as usize];
                    let k = f.iter().position(|&x| x as usize == v).unwrap_or(0);
                    [f[(k + 1) % 3], f[(k + 2) % 3]]
                })
                .collect();
            let n = others.len();
            let mut seen = vec![false; n];
            let mut stack = vec![0usize];
            seen[0] = true;
            let mut count = 1;
            while let Some(i) = stack.pop() {
                for j in 0..n {
                    if !seen[j] && others[i].iter().any(|x| others[j].contains(x)) {
                        seen[j] = true;
                        count += 1;
                        stack.push(j);
                    }
                }
            }
            if count != n {
                non_manifold_vertices += 1;
            }
        }
        Topology {
            vertices: nv,
            edges: undirected.len(),
            faces: self.faces.len(),
            boundary_edges: boundary,
            non_manifold_edges: non_manifold,
            misoriented_edges: misoriented,
            non_manifold_vertices,
            unreferenced_vertices: referenced.iter().filter(|r| !**r).count(),
            components: roots.len(),
            degenerate_faces: degenerate,
        }
    }
}

impl TriMesh {
    /// A closed axis-aligned box from `lo` to `hi`: 8 corners, 12 triangles wound outwards.
    pub fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> Self {
        let positions = (0..8)
            .map(|i| {
                [
                    if i & 1 == 0 { lo[0] } else { hi[0] },
                    if i & 2 == 0 { lo[1] } else { hi[1] },
                    if i & 4 == 0 { lo[2] } else { hi[2] },
                ]
            })
            .collect();
        let quads: [[u32; 4]; 6] = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let faces = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Self { positions, faces }
    }
}

/// a − b.
#[inline]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// a + b.
#[inline]
pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// a · s.
#[inline]
pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// The dot product a · b.
#[inline]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// The cross product a × b.
#[inline]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// The Euclidean length of a.
#[inline]
pub fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetra() -> TriMesh {
        TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
    }

    #[test]
    fn tetrahedron_is_closed_genus_zero() {
        let t = tetra().topology();
        assert!(t.is_closed_manifold(), "{t:?}");
        assert_eq!(t.euler_characteristic(), 2);
        assert_eq!(t.components, 1);
        assert!((tetra().signed_volume() - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn open_and_flipped_meshes_are_detected() {
        let mut m = tetra();
        m.faces.pop();
        let t = m.topology();
        assert_eq!(t.boundary_edges, 3);
        assert!(!t.is_closed_manifold());
        let mut m = tetra();
        m.faces[0] = [0, 1, 2];
        assert!(m.topology().misoriented_edges > 0);
    }

    #[test]
    fn two_tetrahedra_sharing_a_vertex_make_a_non_manifold_vertex() {
        let mut m = tetra();
        let off = m.positions.len() as u32;
        for p in tetra().positions.iter().skip(1) {
            m.positions.push([-p[0], -p[1], -p[2]]);
        }
        // second tetra: vertex 0 shared, others 4,5,6 (mirrored, so flip orientation)
        let map = |i: u32| if i == 0 { 0 } else { off + i - 1 };
        for f in tetra().faces {
            m.faces.push([map(f[0]), map(f[2]), map(f[1])]);
        }
        let t = m.topology();
        assert_eq!(t.non_manifold_vertices, 1, "{t:?}");
        assert!(!t.is_closed_manifold());
    }
}
