//! Plane sections of a closed triangle mesh: every loop where a plane cuts the surface.
//!
//! A section walks from face to face across the edges the plane crosses, so its loops follow
//! the mesh's connectivity: two limbs that touch without sharing edges stay two loops. A vertex
//! exactly on the plane counts as lying on its positive side, so every face is crossed by zero
//! or two of its edges.

use std::cell::RefCell;

use garmentgen_mesh::TriMesh;
use garmentgen_mesh::{dot, sub};

/// A polyline cut from the surface by a plane; `closed` when it returns to its start.
#[derive(Clone, Debug, Default)]
pub struct Loop {
    /// The cut's points in order along the surface (m).
    pub points: Vec<[f64; 3]>,
    /// Whether the last point joins the first.
    pub closed: bool,
}

impl Loop {
    /// Polyline length, with the closing segment when the loop is closed.
    pub fn length(&self) -> f64 {
        let n = self.points.len();
        if n < 2 {
            return 0.0;
        }
        let mut sum: f64 = self
            .points
            .windows(2)
            .map(|w| garmentgen_mesh::norm(sub(w[1], w[0])))
            .sum();
        if self.closed {
            sum += garmentgen_mesh::norm(sub(self.points[0], self.points[n - 1]));
        }
        sum
    }

    /// Mean of the points.
    pub fn centroid(&self) -> [f64; 3] {
        let n = self.points.len().max(1) as f64;
        let mut c = [0.0; 3];
        for p in &self.points {
            for k in 0..3 {
                c[k] += p[k] / n;
            }
        }
        c
    }
}

/// For every face and each of its edges (vertices e, e+1), the other face on that edge, or
/// `u32::MAX` on a boundary (on a non-manifold edge, one of the others).
pub fn face_neighbours(mesh: &TriMesh) -> Vec<[u32; 3]> {
    let nv = mesh.positions.len();
    // faces around each vertex, compressed rows
    let mut start = vec![0u32; nv + 1];
    for f in &mesh.faces {
        for &v in f {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![0u32; start[nv] as usize];
    for (fi, f) in mesh.faces.iter().enumerate() {
        for &v in f {
            around[fill[v as usize] as usize] = fi as u32;
            fill[v as usize] += 1;
        }
    }
    mesh.faces
        .iter()
        .enumerate()
        .map(|(fi, f)| {
            let mut n = [NONE; 3];
            for (e, slot) in n.iter_mut().enumerate() {
                let (a, b) = (f[e], f[(e + 1) % 3]);
                let faces_a = &around[start[a as usize] as usize..start[a as usize + 1] as usize];
                *slot = faces_a
                    .iter()
                    .copied()
                    .find(|&g| g as usize != fi && mesh.faces[g as usize].contains(&b))
                    .unwrap_or(NONE);
            }
            n
        })
        .collect()
}

/// Faces binned by their extent along a direction, so that a plane with that normal only
/// looks at the faces it can cut.
pub struct Slabs {
    dir: [f64; 3],
    t_min: f64,
    width: f64,
    bins: Vec<Vec<u32>>,
}

impl Slabs {
    /// Bins `faces` of `mesh` along the unit direction `dir` in bins of `width` (metres).
    pub fn new(
        mesh: &TriMesh,
        faces: impl Iterator<Item = u32>,
        dir: [f64; 3],
        width: f64,
    ) -> Self {
        let faces: Vec<u32> = faces.collect();
        let range = |f: u32| {
            let t = mesh.faces[f as usize].map(|v| dot(mesh.positions[v as usize], dir));
            (t[0].min(t[1]).min(t[2]), t[0].max(t[1]).max(t[2]))
        };
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &f in &faces {
            let (a, b) = range(f);
            lo = lo.min(a);
            hi = hi.max(b);
        }
        if faces.is_empty() {
            return Self {
                dir,
                t_min: 0.0,
                width,
                bins: Vec::new(),
            };
        }
        let width = width.max((hi - lo) / 100_000.0);
        let nbins = ((hi - lo) / width).floor() as usize + 1;
        let mut bins = vec![Vec::new(); nbins];
        for &f in &faces {
            let (a, b) = range(f);
            let i0 = (((a - lo) / width).floor() as usize).min(nbins - 1);
            let i1 = (((b - lo) / width).floor() as usize).min(nbins - 1);
            for bin in &mut bins[i0..=i1] {
                bin.push(f);
            }
        }
        Self {
            dir,
            t_min: lo,
            width,
            bins,
        }
    }

    fn candidates(&self, t: f64) -> &[u32] {
        let i = ((t - self.t_min) / self.width).floor();
        if i < 0.0 || i as usize >= self.bins.len() {
            return &[];
        }
        &self.bins[i as usize]
    }
}

/// Face adjacency and a height index of a mesh, built once and shared by every section.
pub struct SectionIndex<'a> {
    mesh: &'a TriMesh,
    /// `neighbours[f][e]`: the face across edge e (vertices e, e+1) of face f.
    neighbours: Vec<[u32; 3]>,
    heights: Slabs,
    /// Generation stamps marking the faces a section has walked through.
    visited: RefCell<(u32, Vec<u32>)>,
}

const NONE: u32 = u32::MAX;

impl<'a> SectionIndex<'a> {
    /// An index over `mesh`: its face adjacency and its faces by height.
    pub fn new(mesh: &'a TriMesh) -> Self {
        Self::with_neighbours(mesh, face_neighbours(mesh))
    }

    /// An index over `mesh` reusing face adjacency computed for a mesh of the same faces.
    pub fn with_neighbours(mesh: &'a TriMesh, neighbours: Vec<[u32; 3]>) -> Self {
        let heights = Slabs::new(mesh, 0..mesh.faces.len() as u32, [0.0, 1.0, 0.0], 0.01);
        Self {
            mesh,
            neighbours,
            heights,
            visited: RefCell::new((0, vec![0; mesh.faces.len()])),
        }
    }

    /// The face adjacency this index walks on.
    pub fn neighbours(&self) -> &[[u32; 3]] {
        &self.neighbours
    }

    /// The mesh it indexes.
    pub fn mesh(&self) -> &TriMesh {
        self.mesh
    }

    /// Loops of the horizontal plane at height `y`.
    pub fn horizontal(&self, y: f64) -> Vec<Loop> {
        self.trace(
            self.heights.candidates(y).iter().copied(),
            [0.0, y, 0.0],
            [0.0, 1.0, 0.0],
        )
    }

    /// Loops of the plane through `point` with normal `normal` (need not be unit length).
    pub fn plane(&self, point: [f64; 3], normal: [f64; 3]) -> Vec<Loop> {
        self.trace(0..self.mesh.faces.len() as u32, point, normal)
    }

    /// Loops of the plane through `point` with the slabs' direction as normal, among the
    /// slabs' faces only (the walk may leave them).
    pub fn plane_in(&self, slabs: &Slabs, point: [f64; 3]) -> Vec<Loop> {
        let t = dot(point, slabs.dir);
        self.trace(slabs.candidates(t).iter().copied(), point, slabs.dir)
    }

    fn trace(
        &self,
        candidates: impl Iterator<Item = u32>,
        point: [f64; 3],
        normal: [f64; 3],
    ) -> Vec<Loop> {
        let pos = &self.mesh.positions;
        let faces = &self.mesh.faces;
        let dist = |v: u32| dot(sub(pos[v as usize], point), normal);
        // Crossing edges of a face: (edge index, point) for each edge whose ends differ in side.
        let crossings = |f: u32| -> Option<[(usize, [f64; 3]); 2]> {
            let fv = faces[f as usize];
            let d = fv.map(dist);
            let s = d.map(|x| x >= 0.0);
            if s[0] == s[1] && s[1] == s[2] {
                return None;
            }
            let mut out = [(0usize, [0.0; 3]); 2];
            let mut k = 0;
            for e in 0..3 {
                let (i, j) = (e, (e + 1) % 3);
                if s[i] != s[j] {
                    // parametrise from the lower vertex index so both faces agree exactly
                    let (a, b, da, db) = if fv[i] < fv[j] {
                        (fv[i], fv[j], d[i], d[j])
                    } else {
                        (fv[j], fv[i], d[j], d[i])
                    };
                    let t = da / (da - db);
                    let pa = pos[a as usize];
                    let pb = pos[b as usize];
                    out[k] = (
                        e,
                        [
                            pa[0] + t * (pb[0] - pa[0]),
                            pa[1] + t * (pb[1] - pa[1]),
                            pa[2] + t * (pb[2] - pa[2]),
                        ],
                    );
                    k += 1;
                }
            }
            Some(out)
        };
        let mut guard = self.visited.borrow_mut();
        let (generation, stamps) = &mut *guard;
        *generation = generation.wrapping_add(1);
        if *generation == 0 {
            stamps.iter_mut().for_each(|s| *s = 0);
            *generation = 1;
        }
        let gen = *generation;
        let mut visited = Visited { stamps, gen };
        let mut loops = Vec::new();
        for start in candidates {
            if visited.contains_key(&start) {
                continue;
            }
            let Some(c0) = crossings(start) else { continue };
            visited.insert(start, ());
            // forward walk leaving through c0[1]
            let mut fwd = vec![c0[0].1, c0[1].1];
            let mut closed = false;
            let mut face = start;
            let mut exit = c0[1].0;
            loop {
                let next = self.neighbours[face as usize][exit];
                if next == NONE {
                    break;
                }
                if next == start {
                    closed = true;
                    break;
                }
                if visited.contains_key(&next) {
                    break;
                }
                visited.insert(next, ());
                let Some(c) = crossings(next) else { break };
                let entry_edge = self.shared_edge(next, face);
                let (out_edge, out_point) = if c[0].0 == entry_edge { c[1] } else { c[0] };
                fwd.push(out_point);
                face = next;
                exit = out_edge;
            }
            if closed {
                fwd.pop(); // the last point repeats the first
                loops.push(Loop {
                    points: fwd,
                    closed: true,
                });
                continue;
            }
            // open: walk backward from the start through c0[0]
            let mut back = Vec::new();
            let mut face = start;
            let mut exit = c0[0].0;
            loop {
                let next = self.neighbours[face as usize][exit];
                if next == NONE || visited.contains_key(&next) {
                    break;
                }
                visited.insert(next, ());
                let Some(c) = crossings(next) else { break };
                let entry_edge = self.shared_edge(next, face);
                let (out_edge, out_point) = if c[0].0 == entry_edge { c[1] } else { c[0] };
                back.push(out_point);
                face = next;
                exit = out_edge;
            }
            back.reverse();
            back.extend(fwd);
            loops.push(Loop {
                points: back,
                closed: false,
            });
        }
        loops
    }

    fn shared_edge(&self, face: u32, other: u32) -> usize {
        let n = &self.neighbours[face as usize];
        (0..3).find(|&e| n[e] == other).unwrap_or(0)
    }
}

struct Visited<'s> {
    stamps: &'s mut [u32],
    gen: u32,
}

impl Visited<'_> {
    fn contains_key(&self, f: &u32) -> bool {
        self.stamps[*f as usize] == self.gen
    }
    fn insert(&mut self, f: u32, _: ()) {
        self.stamps[f as usize] = self.gen;
    }
}
