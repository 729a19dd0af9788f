//! Self-collision of the garment (GarmentCodeData's, §2.8 of ../shared/notes/sim-pipeline.md),
//! found once per frame on the CPU and resolved every substep by both backends:
//!
//! - a bounding-volume tree over the triangles, built once and refitted from the current
//!   positions whenever contacts are searched, with normal cones that leave out flat connected
//!   pieces (they cannot meet themselves);
//! - the global intersection filter: every garment edge that passes through a garment triangle
//!   not its own (ray–triangle test) marks its two vertices as *tangled*; tangled vertices get
//!   no new self contacts (they would hold the wrong side in place) and, where the edge and the
//!   triangle belong to panels of body parts that must not mix (a sleeve through the bodice), they
//!   are *dragged* towards their own body part;
//! - predictive contacts: point–triangle pairs and edge–edge pairs closer than the thickness
//!   plus a margin plus how far they can approach in one frame, each with the side it started
//!   on. With a slack added to the margin, a search serves the following frames as long as no
//!   pair it left out can have come within reach (the solver checks how far particles moved).
//!
//! Every contact is stored as one record per particle it moves, sorted by that particle, so
//! that a particle sums its own corrections (no scatter: the GPU gathers them the same way).
//! Units: cm, s.

use rayon::prelude::*;

use crate::bvh::{closest_on_triangle, closest_on_triangle_bary, segment_hits_triangle, Feature};
use crate::vec::*;

/// A body part label of a garment vertex: index into [`BODY_PARTS`]; `NO_PART`: none.
pub const NO_PART: u8 = u8::MAX;

/// The body parts a garment vertex can belong to (the meshes stage's `body_part`); legs are
/// one part for dragging (GarmentCodeData drags skirts towards both legs together).
pub const BODY_PARTS: [&str; 5] = ["body", "left_arm", "right_arm", "left_leg", "right_leg"];

/// Whether a garment edge of part `edge` tangled in a triangle of part `face` is pulled back
/// onto its own part: arms against the torso or the legs (GarmentCodeData's drag pairs; legs
/// against the torso is left out, it would fight the waist attachment, and left leg against
/// right leg too, since skirts span both).
pub fn drag_pair(edge: u8, face: u8) -> bool {
    let arm = |p: u8| p == 1 || p == 2;
    let other = |p: u8| p == 0 || p == 3 || p == 4;
    edge != face
        && edge != NO_PART
        && face != NO_PART
        && (arm(edge) && other(face) || arm(face) && other(edge))
}

/// One correction of one particle, 32 bytes (the GPU reads the same layout):
/// - `KIND_POINT_TRIANGLE`: `own` is kept off triangle (a, b, c) on the side `f[0]` (±1);
///   `f[1]` = 1: GarmentCodeData's contact (only the point moves; for garments that start tangled);
/// - `KIND_TRIANGLE_POINT`: the other end of such a contact: triangle (own, b, c) (a rotation
///   of the contact's triangle, so with its normal) is kept off point `a`; `f[0]` the side;
/// - `KIND_EDGE_EDGE`: edge (own, a) is kept off edge (b, c); `f` the direction from the first
///   edge to the second when the contact was found;
/// - `KIND_DRAG`: `own` is pulled to the point `f`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct SelfRecord {
    /// One of the `KIND_` constants.
    pub kind: u32,
    /// The particle the record moves.
    pub own: u32,
    /// The other particles, by kind (above).
    pub a: u32,
    /// See `a`.
    pub b: u32,
    /// See `a`.
    pub c: u32,
    /// A side, a direction or a point, by kind (above).
    pub f: [f32; 3],
}

/// A point kept off a triangle.
pub const KIND_POINT_TRIANGLE: u32 = 0;
/// An edge kept off an edge.
pub const KIND_EDGE_EDGE: u32 = 1;
/// A particle pulled onto its body part.
pub const KIND_DRAG: u32 = 2;
/// A triangle's corner kept off a point (the triangle's side of a point–triangle contact).
pub const KIND_TRIANGLE_POINT: u32 = 3;

/// Contacts act only while their pair is closer than this many thicknesses.
pub const REACH: f32 = 4.0;

/// The garment's fixed topology, as self-collision needs it.
pub struct SelfTopology {
    /// The garment's faces, in the tree's order.
    faces: Vec<[u32; 3]>,
    /// Every mesh edge once (i < j).
    pub edges: Vec<[u32; 2]>,
    /// Per face: the indices of its three edges (v0v1, v1v2, v2v0).
    face_edges: Vec<[u32; 3]>,
    /// The tree over the faces, on the box mesh's positions.
    tree: ClothTree,
    /// Per face: which of its corners (bits 0 to 2) and edges (bits 3 to 5) it owns (each
    /// vertex and edge is owned by its first face, and tested from there).
    owned: Vec<u8>,
}

impl SelfTopology {
    /// The topology of a garment mesh, its tree built on `positions`.
    pub fn new(positions: &[V3], faces: &[[u32; 3]]) -> Self {
        // the faces in the tree's order, so that the faces a search meets together lie together
        // in memory; the tree then indexes them directly
        let mut tree = ClothTree::new(positions, faces);
        let faces: Vec<[u32; 3]> = tree.order.iter().map(|&f| faces[f as usize]).collect();
        tree.order = (0..faces.len() as u32).collect();
        let mut index = std::collections::HashMap::new();
        let mut edges = Vec::new();
        let mut face_edges = Vec::with_capacity(faces.len());
        let mut edge_first_face = Vec::new();
        for (fi, f) in faces.iter().enumerate() {
            let mut fe = [0u32; 3];
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                let key = (a.min(b), a.max(b));
                fe[k] = *index.entry(key).or_insert_with(|| {
                    edges.push([key.0, key.1]);
                    edge_first_face.push(fi as u32);
                    (edges.len() - 1) as u32
                });
            }
            face_edges.push(fe);
        }
        let n = faces
            .iter()
            .flatten()
            .map(|&v| v as usize + 1)
            .max()
            .unwrap_or(0);
        let mut vertex_first_face = vec![u32::MAX; n];
        for (fi, f) in faces.iter().enumerate().rev() {
            for &v in f {
                vertex_first_face[v as usize] = fi as u32;
            }
        }
        let owned = (0..faces.len())
            .map(|t| {
                let mut m = 0u8;
                for k in 0..3 {
                    if vertex_first_face[faces[t][k] as usize] == t as u32 {
                        m |= 1 << k;
                    }
                    if edge_first_face[face_edges[t][k] as usize] == t as u32 {
                        m |= 8 << k;
                    }
                }
                m
            })
            .collect();
        Self {
            edges,
            face_edges,
            faces,
            tree,
            owned,
        }
    }
}

/// Settings of one frame's search.
#[derive(Clone, Copy, Debug)]
pub struct SelfSettings {
    /// Distance kept between garment layers (cm): GarmentCodeData's 2 × particle radius.
    pub thickness: f32,
    /// Pairs are kept when they may come closer than thickness + margin within the frame.
    pub margin: f32,
    /// Length of a frame (s): the prediction horizon.
    pub frame_dt: f32,
    /// Point–triangle contacts move the triangle's corners too (else only the point, as in
    /// GarmentCodeData).
    pub both_sides: bool,
    /// Regions of the garment that crossing edges cut off from the rest are pushed back
    /// through the triangles those edges cross ([`cut_off_regions`]); at most this share of the
    /// garment's vertices in one region (0: no untangling, as GarmentCodeData).
    pub untangle_share: f32,
    /// The finds keep the edge–edge pairs whose closest points are at an end of either edge
    /// (point–triangle contacts there, so no edge–edge contact is made of them while they stay
    /// so): a search around hot particles keeps the last search's finds among the others, and
    /// such a pair's edges can slide past the end without either becoming hot.
    pub keep_end_pairs: bool,
}

/// One self contact as the CPU backend applies it: its geometry once per projection, its
/// corrections added to every particle it moves (the GPU gathers the same corrections per
/// particle from the records).
/// - `KIND_POINT_TRIANGLE`: point `v[0]` kept off triangle (`v[1]`, `v[2]`, `v[3]`) on the side
///   `f[0]`, `f[1]` = 1 for GarmentCodeData's contact; bit k of `corners`: triangle corner k
///   moves too;
/// - `KIND_EDGE_EDGE`: edge (`v[0]`, `v[1]`) kept off edge (`v[2]`, `v[3]`), `f` the direction
///   from the first to the second when found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// `KIND_POINT_TRIANGLE` or `KIND_EDGE_EDGE`.
    pub kind: u32,
    /// Its particles (above).
    pub v: [u32; 4],
    /// Point–triangle: which triangle corners move too (bits 0 to 2).
    pub corners: u8,
    /// The side or the direction (above).
    pub f: [f32; 3],
}

/// One frame's self contacts: records sorted by the particle they move, with offsets.
#[derive(Default)]
pub struct SelfContacts {
    /// The contacts (point–triangle and edge–edge, drags aside), for the CPU backend.
    pub contacts: Vec<Contact>,
    /// `records[offsets[i]..offsets[i + 1]]` move particle i.
    pub offsets: Vec<u32>,
    /// Every record, sorted by the particle it moves.
    pub records: Vec<SelfRecord>,
    /// Particles with a record (for the CPU's sparse pass).
    pub owners: Vec<u32>,
    /// Garment edges through a garment triangle not their own.
    pub crossing_edges: usize,
    /// Vertices of those edges (no new contacts for them this frame).
    pub tangled: usize,
    /// Point–triangle contacts.
    pub point_triangle: usize,
    /// Edge–edge contacts.
    pub edge_edge: usize,
    /// Particles dragged onto their body part.
    pub dragged: usize,
    /// Vertices of regions cut off by crossing edges, pushed back through the garment.
    pub untangling: usize,
    /// Triangle pairs the tree left to test.
    pub candidate_pairs: usize,
}

/// A bounding-volume tree over the garment's triangles: built once on the box mesh (each node a
/// compact piece of the garment, with whether its triangles form one piece joined at their
/// corners), refitted
/// every frame with the triangles' boxes and a cone of their normals. A connected piece whose
/// normals lie within 75 degrees of one direction is a height field over that direction's plane
/// (up to its outline): it cannot meet itself, and is not searched (Volino and Magnenat-Thalmann's
/// normal-cone culling). Only pieces that curve or fold, and pieces that come close, are.
pub struct ClothTree {
    /// Per node: its faces `order[start..end]`, and its children (`LEAF_NODE` for a leaf).
    nodes: Vec<[u32; 4]>,
    order: Vec<u32>,
    connected: Vec<bool>,
    /// Per node: its index among the leaves (`LEAF_NODE` for an inner node), where a search
    /// keeps the leaf's face boxes side by side ([`LeafBoxes`]).
    leaf_slot: Vec<u32>,
    /// The leaves' node ids, by slot.
    leaves: Vec<u32>,
}

/// The boxes of a leaf's faces (at most [`LEAF_FACES`]), one array per bound and axis, so that
/// one box is tested against all of them in a few vector instructions. Unused lanes hold an
/// empty box (lower bound +∞, upper −∞), which overlaps nothing.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
struct LeafBoxes {
    lo: [[f32; LEAF_FACES]; 3],
    hi: [[f32; LEAF_FACES]; 3],
}

impl LeafBoxes {
    const EMPTY: LeafBoxes = LeafBoxes {
        lo: [[f32::INFINITY; LEAF_FACES]; 3],
        hi: [[f32::NEG_INFINITY; LEAF_FACES]; 3],
    };

    fn of(faces: &[u32], boxes: &[(V3, V3)]) -> Self {
        let mut l = Self::EMPTY;
        for (lane, &f) in faces.iter().enumerate() {
            let (lo, hi) = boxes[f as usize];
            for k in 0..3 {
                l.lo[k][lane] = lo[k];
                l.hi[k][lane] = hi[k];
            }
        }
        l
    }

    /// Bit `lane` set where that face's box overlaps `(lo, hi)`, as [`overlap`] decides it
    /// (a NaN bound overlaps nothing).
    #[inline(always)]
    fn overlapping(&self, (lo, hi): (V3, V3)) -> u32 {
        #[cfg(target_arch = "x86_64")]
        {
            // SSE2, which every x86-64 CPU has: four lanes at a time
            use std::arch::x86_64::*;
            let mut mask = 0u32;
            for half in 0..LEAF_FACES / 4 {
                // SAFETY: SSE2 is part of x86-64; the loads read 4 of the 8 floats of a row
                unsafe {
                    let mut o = _mm_castsi128_ps(_mm_set1_epi32(-1));
                    for k in 0..3 {
                        let l = _mm_loadu_ps(self.lo[k].as_ptr().add(4 * half));
                        let h = _mm_loadu_ps(self.hi[k].as_ptr().add(4 * half));
                        o = _mm_and_ps(o, _mm_cmple_ps(l, _mm_set1_ps(hi[k])));
                        o = _mm_and_ps(o, _mm_cmple_ps(_mm_set1_ps(lo[k]), h));
                    }
                    mask |= (_mm_movemask_ps(o) as u32) << (4 * half);
                }
            }
            mask
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.overlapping_lane_by_lane((lo, hi))
        }
    }

    /// [`LeafBoxes::overlapping`] lane by lane, for CPUs other than x86-64 (and the test that
    /// holds the two to one answer).
    #[cfg_attr(target_arch = "x86_64", allow(dead_code))]
    fn overlapping_lane_by_lane(&self, (lo, hi): (V3, V3)) -> u32 {
        let mut mask = 0u32;
        for lane in 0..LEAF_FACES {
            let mut o = true;
            for k in 0..3 {
                o &= (self.lo[k][lane] <= hi[k]) & (lo[k] <= self.hi[k][lane]);
            }
            mask |= (o as u32) << lane;
        }
        mask
    }
}

const LEAF_NODE: u32 = u32::MAX;
const LEAF_FACES: usize = 8;
/// A node is flat when its normals lie within this angle of one direction (radians).
const FLAT_CONE: f32 = 75.0 * std::f32::consts::PI / 180.0;

impl ClothTree {
    /// The tree over `faces`, built on `positions`.
    pub fn new(positions: &[V3], faces: &[[u32; 3]]) -> Self {
        let centroid: Vec<V3> = faces
            .iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| positions[i as usize]);
                scale(add(add(a, b), c), 1.0 / 3.0)
            })
            .collect();
        let mut order: Vec<u32> = (0..faces.len() as u32).collect();
        let mut nodes = Vec::new();
        fn build(
            nodes: &mut Vec<[u32; 4]>,
            order: &mut [u32],
            offset: usize,
            centroid: &[V3],
        ) -> u32 {
            let id = nodes.len() as u32;
            nodes.push([
                offset as u32,
                (offset + order.len()) as u32,
                LEAF_NODE,
                LEAF_NODE,
            ]);
            if order.len() <= LEAF_FACES {
                return id;
            }
            let pts: Vec<V3> = order.iter().map(|&f| centroid[f as usize]).collect();
            let (lo, hi) = bounds(&pts);
            let axis = (0..3)
                .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
                .unwrap_or(0);
            let mid = order.len() / 2;
            order.select_nth_unstable_by(mid, |&a, &b| {
                centroid[a as usize][axis].total_cmp(&centroid[b as usize][axis])
            });
            let (l, r) = order.split_at_mut(mid);
            let left = build(nodes, l, offset, centroid);
            let right = build(nodes, r, offset + mid, centroid);
            nodes[id as usize][2] = left;
            nodes[id as usize][3] = right;
            id
        }
        if !faces.is_empty() {
            build(&mut nodes, &mut order, 0, &centroid);
        }
        // connectivity of each node's faces (through shared corners), by union–find
        let connected = nodes
            .par_iter()
            .map(|&[start, end, ..]| {
                let fs = &order[start as usize..end as usize];
                let mut corners: Vec<(u32, u32)> = fs
                    .iter()
                    .enumerate()
                    .flat_map(|(k, &f)| faces[f as usize].map(|v| (v, k as u32)))
                    .collect();
                corners.sort_unstable();
                let mut parent: Vec<u32> = (0..fs.len() as u32).collect();
                fn root(p: &mut [u32], mut i: u32) -> u32 {
                    while p[i as usize] != i {
                        p[i as usize] = p[p[i as usize] as usize];
                        i = p[i as usize];
                    }
                    i
                }
                let mut pieces = fs.len();
                for w in corners.windows(2) {
                    if w[0].0 == w[1].0 {
                        let (a, b) = (root(&mut parent, w[0].1), root(&mut parent, w[1].1));
                        if a != b {
                            parent[a as usize] = b;
                            pieces -= 1;
                        }
                    }
                }
                pieces == 1
            })
            .collect();
        let leaves: Vec<u32> = (0..nodes.len() as u32)
            .filter(|&id| nodes[id as usize][2] == LEAF_NODE)
            .collect();
        let mut leaf_slot = vec![LEAF_NODE; nodes.len()];
        for (slot, &id) in leaves.iter().enumerate() {
            leaf_slot[id as usize] = slot as u32;
        }
        Self {
            nodes,
            order,
            connected,
            leaf_slot,
            leaves,
        }
    }

    /// Pairs of faces without a common corner whose boxes overlap, leaving out pairs within flat
    /// connected nodes; `boxes` and `normals` (unit, or zero for a degenerate face) per face.
    fn candidate_pairs(
        &self,
        faces: &[[u32; 3]],
        boxes: &[(V3, V3)],
        normals: &[V3],
        hot: Option<&[bool]>,
    ) -> Vec<(u32, u32)> {
        if self.nodes.is_empty() {
            return Vec::new();
        }
        // refit, children before parents; a subtree is a contiguous run of `nodes`
        // (preorder), so big subtrees refit in parallel
        let mut nb = vec![([0.0f32; 3], [0.0f32; 3]); self.nodes.len()];
        let mut cone = vec![([0.0f32; 3], 0.0f32); self.nodes.len()];
        self.refit(0, &mut nb, &mut cone, boxes, normals);
        let flat: Vec<bool> = cone
            .iter()
            .zip(&self.connected)
            .map(|(c, &conn)| conn && c.1 < FLAT_CONE)
            .collect();
        // with hot faces: only pairs with one; a node is hot when one of its faces is (a node's
        // faces are a contiguous run of the tree's order, the faces' own order here)
        let all = vec![true; faces.len()];
        let hot_face = hot.unwrap_or(&all);
        let mut before = vec![0u32; faces.len() + 1];
        for (f, &h) in hot_face.iter().enumerate() {
            before[f + 1] = before[f] + h as u32;
        }
        let hot_node: Vec<bool> = self
            .nodes
            .iter()
            .map(|&[start, end, ..]| before[end as usize] > before[start as usize])
            .collect();
        let leaf_boxes: Vec<LeafBoxes> = self
            .leaves
            .par_iter()
            .with_min_len(256)
            .map(|&id| {
                let [start, end, ..] = self.nodes[id as usize];
                LeafBoxes::of(&self.order[start as usize..end as usize], boxes)
            })
            .collect();
        let t = Traversal {
            tree: self,
            faces_of: faces,
            boxes,
            leaf_boxes: &leaf_boxes,
            nb: &nb,
            flat: &flat,
            hot: hot_face,
            hot_node: &hot_node,
        };
        t.within(0)
    }
}

impl ClothTree {
    /// Refits the subtree at `id`, whose nodes are `nb` and `cone` (from index `id` on).
    fn refit(
        &self,
        id: u32,
        nb: &mut [(V3, V3)],
        cone: &mut [(V3, f32)],
        boxes: &[(V3, V3)],
        normals: &[V3],
    ) -> ((V3, V3), (V3, f32)) {
        let [start, end, l, r] = self.nodes[id as usize];
        let out = if l == LEAF_NODE {
            let fs = &self.order[start as usize..end as usize];
            let mut b = boxes[fs[0] as usize];
            let mut sum = [0.0f32; 3];
            for &f in fs {
                b = union(b, boxes[f as usize]);
                sum = add(sum, normals[f as usize]);
            }
            // the cone around the mean normal; a degenerate face (zero normal) makes it everything
            let axis = normalize(sum);
            let mut angle = 0.0f32;
            for &f in fs {
                let n = normals[f as usize];
                angle = if dot(n, n) < 0.5 || dot(axis, axis) < 0.5 {
                    std::f32::consts::PI
                } else {
                    angle.max(acos(dot(axis, n)) * 1.0001)
                };
            }
            (b, (axis, angle))
        } else {
            // this node is at 0, its left subtree from 1, its right from r - id
            let split = (r - id) as usize;
            let (nb_here, nb_right) = nb.split_at_mut(split);
            let (cone_here, cone_right) = cone.split_at_mut(split);
            let (nl, cl) = (&mut nb_here[1..], &mut cone_here[1..]);
            let ((bl, ccl), (br, ccr)) = if end - start > 4096 {
                rayon::join(
                    || self.refit(l, nl, cl, boxes, normals),
                    || self.refit(r, nb_right, cone_right, boxes, normals),
                )
            } else {
                (
                    self.refit(l, nl, cl, boxes, normals),
                    self.refit(r, nb_right, cone_right, boxes, normals),
                )
            };
            (union(bl, br), merge_cones(ccl, ccr))
        };
        nb[0] = out.0;
        cone[0] = out.1;
        out
    }
}

struct Traversal<'t> {
    tree: &'t ClothTree,
    faces_of: &'t [[u32; 3]],
    boxes: &'t [(V3, V3)],
    /// Per leaf slot: its faces' boxes side by side.
    leaf_boxes: &'t [LeafBoxes],
    nb: &'t [(V3, V3)],
    flat: &'t [bool],
    /// Per face, per node: whether it (one of its faces) is hot; only pairs with a hot face.
    hot: &'t [bool],
    hot_node: &'t [bool],
}

impl Traversal<'_> {
    /// Faces with a common corner: springs and bending hold them.
    fn neighbours(&self, a: u32, b: u32) -> bool {
        let (fa, fb) = (self.faces_of[a as usize], self.faces_of[b as usize]);
        fa.iter().any(|k| fb.contains(k))
    }

    fn faces(&self, id: u32) -> &[u32] {
        let [start, end, ..] = self.tree.nodes[id as usize];
        &self.tree.order[start as usize..end as usize]
    }

    /// Pairs within node `id` (its two halves in parallel near the root).
    fn within(&self, id: u32) -> Vec<(u32, u32)> {
        let [start, end, l, r] = self.tree.nodes[id as usize];
        if !self.hot_node[id as usize] {
            return Vec::new();
        }
        if end - start <= 4096 || l == LEAF_NODE || self.flat[id as usize] {
            let mut out = Vec::new();
            self.within_into(id, &mut out);
            return out;
        }
        let (mut a, (b, c)) = rayon::join(
            || self.within(l),
            || rayon::join(|| self.within(r), || self.between(l, r)),
        );
        a.extend(b);
        a.extend(c);
        a
    }

    fn within_into(&self, id: u32, out: &mut Vec<(u32, u32)>) {
        if self.flat[id as usize] || !self.hot_node[id as usize] {
            return;
        }
        let [_, _, l, r] = self.tree.nodes[id as usize];
        if l == LEAF_NODE {
            let fs = self.faces(id);
            let leaf = &self.leaf_boxes[self.tree.leaf_slot[id as usize] as usize];
            for (i, &a) in fs.iter().enumerate() {
                // the faces after a whose boxes meet a's, in order
                let mut later = leaf.overlapping(self.boxes[a as usize]) & !((2u32 << i) - 1);
                while later != 0 {
                    let b = fs[later.trailing_zeros() as usize];
                    later &= later - 1;
                    if (self.hot[a as usize] || self.hot[b as usize]) && !self.neighbours(a, b) {
                        out.push((a, b));
                    }
                }
            }
            return;
        }
        self.within_into(l, out);
        self.within_into(r, out);
        self.between_into(l, r, out);
    }

    /// Pairs with one face in node `a` and one in node `b`.
    fn between(&self, a: u32, b: u32) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        self.between_into(a, b, &mut out);
        out
    }

    fn between_into(&self, a: u32, b: u32, out: &mut Vec<(u32, u32)>) {
        if !(self.hot_node[a as usize] || self.hot_node[b as usize])
            || !overlap(self.nb[a as usize], self.nb[b as usize])
        {
            return;
        }
        let na = self.tree.nodes[a as usize];
        let nb = self.tree.nodes[b as usize];
        match (na[2] == LEAF_NODE, nb[2] == LEAF_NODE) {
            (true, true) => {
                // the faces of a whose boxes meet b's, each against b's faces, in the order of
                // the two leaves' faces (so the pairs come out in one order)
                let slot = |id: u32| self.tree.leaf_slot[id as usize] as usize;
                let (la, lb) = (&self.leaf_boxes[slot(a)], &self.leaf_boxes[slot(b)]);
                let (faces_a, faces_b) = (self.faces(a), self.faces(b));
                let mut in_a = la.overlapping(self.nb[b as usize]);
                while in_a != 0 {
                    let fa = faces_a[in_a.trailing_zeros() as usize];
                    in_a &= in_a - 1;
                    let hot_a = self.hot[fa as usize];
                    let mut in_b = lb.overlapping(self.boxes[fa as usize]);
                    while in_b != 0 {
                        let fb = faces_b[in_b.trailing_zeros() as usize];
                        in_b &= in_b - 1;
                        if (hot_a || self.hot[fb as usize]) && !self.neighbours(fa, fb) {
                            out.push((fa, fb));
                        }
                    }
                }
            }
            // split the larger node
            (false, true) => {
                self.between_into(na[2], b, out);
                self.between_into(na[3], b, out);
            }
            (true, false) => {
                self.between_into(a, nb[2], out);
                self.between_into(a, nb[3], out);
            }
            (false, false) => {
                if na[1] - na[0] >= nb[1] - nb[0] {
                    self.between_into(na[2], b, out);
                    self.between_into(na[3], b, out);
                } else {
                    self.between_into(a, nb[2], out);
                    self.between_into(a, nb[3], out);
                }
            }
        }
    }
}

fn overlap(a: (V3, V3), b: (V3, V3)) -> bool {
    (0..3).all(|k| a.0[k] <= b.1[k] && b.0[k] <= a.1[k])
}

fn union(a: (V3, V3), b: (V3, V3)) -> (V3, V3) {
    (
        [0, 1, 2].map(|k| a.0[k].min(b.0[k])),
        [0, 1, 2].map(|k| a.1[k].max(b.1[k])),
    )
}

/// A cone (axis, half-angle) holding two cones: its axis between theirs (in proportion to how far
/// each must reach), its angle the larger of the two reaches from it (at least the smallest such
/// cone, never smaller than needed).
fn merge_cones(a: (V3, f32), b: (V3, f32)) -> (V3, f32) {
    use std::f32::consts::PI;
    if a.1 >= PI || b.1 >= PI {
        return (a.0, PI);
    }
    let phi = acos(dot(a.0, b.0));
    if phi + b.1 <= a.1 {
        return a;
    }
    if phi + a.1 <= b.1 {
        return b;
    }
    // past flat, only "not flat" matters (cones only grow towards the root)
    let theta = 0.5 * (phi + a.1 + b.1);
    if theta >= FLAT_CONE || phi < 1e-6 {
        return (a.0, if theta >= FLAT_CONE { PI } else { theta });
    }
    let t = (theta - a.1) / phi;
    let axis = normalize(add(scale(a.0, 1.0 - t), scale(b.0, t)));
    let reach = (acos(dot(axis, a.0)) + a.1).max(acos(dot(axis, b.0)) + b.1);
    (axis, reach * 1.0001)
}

fn bounds(points: &[V3]) -> (V3, V3) {
    let mut lo = points[0];
    let mut hi = points[0];
    for p in &points[1..] {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn grow((lo, hi): (V3, V3), d: f32) -> (V3, V3) {
    (
        [lo[0] - d, lo[1] - d, lo[2] - d],
        [hi[0] + d, hi[1] + d, hi[2] + d],
    )
}

/// Closest points of segments p0p1 and q0q1 (Ericson 5.1.9): parameters (s, t) in [0, 1].
pub(crate) fn closest_segments(p0: V3, p1: V3, q0: V3, q1: V3) -> (f32, f32) {
    let (d1, d2, r) = (sub(p1, p0), sub(q1, q0), sub(p0, q0));
    let (a, e, f) = (dot(d1, d1), dot(d2, d2), dot(d2, r));
    const EPS: f32 = 1e-12;
    if a <= EPS && e <= EPS {
        return (0.0, 0.0);
    }
    if a <= EPS {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = dot(d1, r);
    if e <= EPS {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = dot(d1, d2);
    let denom = a * e - b * b;
    let mut s = if denom > EPS * a * e {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

fn lerp(a: V3, b: V3, s: f32) -> V3 {
    add(a, scale(sub(b, a), s))
}

/// Finds this frame's self contacts. `x`, `v`: positions and velocities at the frame start;
/// `parts`: per particle its body part (`NO_PART`: none). Returns the contacts and, per
/// particle, whether it is to be dragged onto its own body part and whether it is on a garment
/// edge through the garment.
///
/// One pass over the triangles: each triangle's box is grown by half the contact distance plus
/// how far its corners can move in the frame apart from the garment's mean motion (a common
/// motion does not bring two pieces closer), and each triangle meets every other whose grown
/// box overlaps its own (a pair farther apart cannot come within reach). A triangle tests the
/// vertices and edges it owns (every vertex and edge is owned by its first face) against the
/// other: point–triangle, edge through triangle, and edge–edge (each pair once); a pair is kept
/// when its distance, less how fast its ends approach each other at most over the frame, is
/// within reach.
pub fn find(
    topo: &SelfTopology,
    x: &[V3],
    v: &[V3],
    parts: &[u8],
    exempt: Option<&[bool]>,
    s: SelfSettings,
) -> SelfSearch {
    find_around(topo, x, v, parts, exempt, s, None)
}

/// What one search gives: its contacts; per particle, whether it is to be dragged onto its own
/// body part and whether it is on a garment edge through the garment; and its finds, which the
/// next search around hot particles keeps for the others.
pub struct SelfSearch {
    /// The contacts.
    pub contacts: SelfContacts,
    /// Per particle: dragged onto its own body part.
    pub dragged: Vec<bool>,
    /// Per particle: on a garment edge through the garment.
    pub crossed: Vec<bool>,
    /// The finds, for the next search around hot particles.
    pub finds: RawFinds,
}

/// What one search found before it became contacts: garment edges through triangles (edge,
/// triangle), edge–edge pairs (edge, edge, direction) and point–triangle records. A search
/// around the hot particles keeps the last search's finds among the others.
#[derive(Clone, Default)]
pub struct RawFinds {
    crossing: Vec<(u32, u32)>,
    pairs: Vec<(u32, u32, V3)>,
    points: Vec<SelfRecord>,
}

/// A search around some particles only: `hot` per particle, and the last search's finds, which
/// stand for every pair of particles that are not hot.
#[derive(Clone, Copy)]
pub struct Around<'a> {
    /// Per particle: hot.
    pub hot: &'a [bool],
    /// The last search's finds.
    pub last: &'a RawFinds,
}

/// As [`find`]; with `around`, only the pairs of triangles with a hot corner are searched, and
/// the last search's finds are kept where none of their particles is hot (they cannot have
/// changed: see the solver's `collide_self`).
pub fn find_around(
    topo: &SelfTopology,
    x: &[V3],
    v: &[V3],
    parts: &[u8],
    exempt: Option<&[bool]>,
    s: SelfSettings,
    around: Option<Around>,
) -> SelfSearch {
    let n = x.len();
    let faces = &topo.faces[..];
    let motion = FrameMotion::of(faces, x, v, s);
    let hot_faces: Option<Vec<bool>> = around.map(|a| {
        faces
            .iter()
            .map(|f| f.iter().any(|&k| a.hot[k as usize]))
            .collect()
    });
    let pairs =
        topo.tree
            .candidate_pairs(faces, &motion.boxes, &motion.normals, hot_faces.as_deref());
    let narrow = NarrowPhase {
        topo,
        x,
        m: &motion,
        s,
        keep: s.thickness + s.margin,
    };
    let finds = merge_finds(topo, narrow.finds(&pairs), around);
    let marks = CrossingMarks::of(topo, n, &finds, parts, exempt);
    let mut made = contacts_of(topo, x, &finds, &marks.tangled, s);
    let untangling = untangle(topo, x, &finds, &marks.crossing, s, &mut made);
    let contacts = SelfContacts {
        contacts: made.contacts,
        untangling,
        crossing_edges: marks.crossing.iter().filter(|&&c| c).count(),
        tangled: marks.tangled.iter().filter(|&&t| t).count(),
        point_triangle: made.point_triangle,
        edge_edge: made.edge_edge,
        candidate_pairs: pairs.len(),
        ..SelfContacts::default()
    };
    SelfSearch {
        contacts: sorted(contacts, made.records, n),
        dragged: marks.dragged,
        crossed: marks.crossed,
        finds,
    }
}

/// How the garment may move in the coming frame, as the search bounds it: per particle how far
/// it moves apart from the garment's mean motion, per face the most its corners do, each face's
/// box over the frame (its corners moving at their velocities less the mean) grown by half the
/// contact distance, and each face's normal.
struct FrameMotion<'a> {
    v: &'a [V3],
    frame_dt: f32,
    deviation: Vec<f32>,
    face_speed: Vec<f32>,
    boxes: Vec<(V3, V3)>,
    normals: Vec<V3>,
}

impl<'a> FrameMotion<'a> {
    fn of(faces: &[[u32; 3]], x: &[V3], v: &'a [V3], s: SelfSettings) -> Self {
        let mean_v = scale(
            v.iter().fold([0.0f32; 3], |a, b| add(a, *b)),
            1.0 / x.len().max(1) as f32,
        );
        let deviation: Vec<f32> = v
            .iter()
            .map(|v| norm(sub(*v, mean_v)) * s.frame_dt)
            .collect();
        let keep = s.thickness + s.margin;
        let face_speed: Vec<f32> = faces
            .iter()
            .map(|f| f.iter().map(|&k| deviation[k as usize]).fold(0.0, f32::max))
            .collect();
        let boxes: Vec<(V3, V3)> = faces
            .par_iter()
            .map(|f| {
                let ends = f.map(|i| {
                    let i = i as usize;
                    add(x[i], scale(sub(v[i], mean_v), s.frame_dt))
                });
                let start = bounds(&f.map(|i| x[i as usize]));
                grow(union(start, bounds(&ends)), 0.5 * keep)
            })
            .collect();
        let normals: Vec<V3> = faces
            .par_iter()
            .map(|f| {
                let [a, b, c] = f.map(|i| x[i as usize]);
                normalize(cross(sub(b, a), sub(c, a)))
            })
            .collect();
        Self {
            v,
            frame_dt: s.frame_dt,
            deviation,
            face_speed,
            boxes,
            normals,
        }
    }

    /// The most particles `i` and `j` approach each other in the frame.
    fn approach(&self, i: u32, j: u32) -> f32 {
        norm(sub(self.v[i as usize], self.v[j as usize])) * self.frame_dt
    }
}

/// Contacts at an end of either edge are point–triangle contacts, not edge–edge ones.
const EDGE_END: f32 = 1e-3;

fn at_edge_end(s: f32) -> bool {
    !(EDGE_END..=1.0 - EDGE_END).contains(&s)
}

impl SelfTopology {
    /// The vertices face `t` owns.
    fn own_vertices(&self, t: usize) -> impl Iterator<Item = u32> + '_ {
        let m = self.owned[t];
        (0..3)
            .filter(move |k| m & (1 << k) != 0)
            .map(move |k| self.faces[t][k])
    }

    /// The edges face `t` owns.
    fn own_edges(&self, t: usize) -> impl Iterator<Item = u32> + '_ {
        let m = self.owned[t];
        (0..3)
            .filter(move |k| m & (8 << k) != 0)
            .map(move |k| self.face_edges[t][k])
    }
}

/// The narrow phase of a search: the finds among the candidate pairs of faces at positions
/// `x`, with the frame's motion bounds and the search's settings.
struct NarrowPhase<'a> {
    topo: &'a SelfTopology,
    x: &'a [V3],
    m: &'a FrameMotion<'a>,
    s: SelfSettings,
    /// Pairs are kept when they may come within this (thickness + margin).
    keep: f32,
}

impl NarrowPhase<'_> {
    /// The finds of `pairs`, in the parts rayon's fold made: for each pair not wholly apart,
    /// each face's own vertices and edges against the other and their own edges against each
    /// other.
    fn finds(&self, pairs: &[(u32, u32)]) -> Vec<RawFinds> {
        let (x, m, faces) = (self.x, self.m, &self.topo.faces);
        pairs
            .par_iter()
            .with_min_len(1024)
            .fold(RawFinds::default, |mut acc, &(t, u)| {
                let (t, u) = (t as usize, u as usize);
                // one triangle wholly on one side of the other's plane, beyond reach: nothing
                // to find (boxes of long slivers, as the box mesh's seams start, overlap far
                // too much)
                let reach = self.keep + m.face_speed[t] + m.face_speed[u];
                let apart = |a: usize, b: usize| {
                    let n = m.normals[a];
                    let o = x[faces[a][0] as usize];
                    let d = faces[b].map(|k| dot(n, sub(x[k as usize], o)));
                    d.iter().all(|&d| d > reach) || d.iter().all(|&d| d < -reach)
                };
                if apart(t, u) || apart(u, t) {
                    return acc;
                }
                self.one_way(&mut acc, t, u);
                self.one_way(&mut acc, u, t);
                self.edge_pairs(&mut acc, t, u);
                acc
            })
            .collect()
    }
    /// Face `t`'s own vertices and edges against face `u`: point–triangle pairs and edges through
    /// the triangle.
    fn one_way(&self, acc: &mut RawFinds, t: usize, u: usize) {
        let (topo, x, m, keep) = (self.topo, self.x, self.m, self.keep);
        let fu = topo.faces[u];
        let [pa, pb, pc] = fu.map(|k| x[k as usize]);
        let (ulo, uhi) = m.boxes[u];
        for e in topo.own_edges(t) {
            let [a, b] = topo.edges[e as usize];
            if fu.contains(&a) || fu.contains(&b) {
                continue;
            }
            let (xa, xb) = (x[a as usize], x[b as usize]);
            let (elo, ehi) = bounds(&[xa, xb]);
            if (0..3).any(|k| elo[k] > uhi[k] || ehi[k] < ulo[k]) {
                continue;
            }
            if segment_hits_triangle(xa, xb, pa, pb, pc) {
                acc.crossing.push((e, u as u32));
            }
        }
        for i in topo.own_vertices(t) {
            let p = x[i as usize];
            let reach = 0.5 * keep + m.deviation[i as usize];
            if (0..3).any(|k| p[k] < ulo[k] - reach || p[k] > uhi[k] + reach) {
                continue;
            }
            let (q, _) = closest_on_triangle(p, pa, pb, pc);
            let closing = fu.iter().map(|&k| m.approach(i, k)).fold(0.0, f32::max);
            if norm(sub(p, q)) - closing >= keep {
                continue;
            }
            let nrm = cross(sub(pb, pa), sub(pc, pa));
            if dot(nrm, nrm) < 1e-12 {
                continue;
            }
            let side = side_of(nrm, pa, p);
            acc.points.push(SelfRecord {
                kind: KIND_POINT_TRIANGLE,
                own: i,
                a: fu[0],
                b: fu[1],
                c: fu[2],
                f: [side, if self.s.both_sides { 0.0 } else { 1.0 }, 0.0],
            });
        }
    }

    /// The edges face `t` owns against those face `u` owns (each pair once): edge–edge pairs.
    fn edge_pairs(&self, acc: &mut RawFinds, t: usize, u: usize) {
        let (topo, x, m, keep) = (self.topo, self.x, self.m, self.keep);
        for e in topo.own_edges(t) {
            let [a, b] = topo.edges[e as usize];
            let (xa, xb) = (x[a as usize], x[b as usize]);
            let reach = keep + m.deviation[a as usize].max(m.deviation[b as usize]);
            let (elo, ehi) = grow(bounds(&[xa, xb]), reach);
            for g in topo.own_edges(u) {
                let [c, d] = topo.edges[g as usize];
                let (xc, xd) = (x[c as usize], x[d as usize]);
                let dev = m.deviation[c as usize].max(m.deviation[d as usize]);
                let (glo, ghi) = grow(bounds(&[xc, xd]), dev);
                if (0..3).any(|k| glo[k] > ehi[k] || ghi[k] < elo[k]) {
                    continue;
                }
                let (s_ab, t_cd) = closest_segments(xa, xb, xc, xd);
                if !self.s.keep_end_pairs && (at_edge_end(s_ab) || at_edge_end(t_cd)) {
                    continue;
                }
                let l = sub(lerp(xc, xd, t_cd), lerp(xa, xb, s_ab));
                let dist = norm(l);
                let closing = m
                    .approach(a, c)
                    .max(m.approach(a, d))
                    .max(m.approach(b, c))
                    .max(m.approach(b, d));
                if dist > 1e-6 && dist - closing < keep {
                    let (e, g, l) = if e < g {
                        (e, g, l)
                    } else {
                        (g, e, scale(l, -1.0))
                    };
                    acc.pairs.push((e, g, scale(l, 1.0 / dist)));
                }
            }
        }
    }
}

/// The side of the plane through `on_plane` with normal `normal` that `p` is on: -1 or 1 (1 on
/// the plane).
fn side_of(normal: V3, on_plane: V3, p: V3) -> f32 {
    if dot(normal, sub(p, on_plane)) < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// What the garment edges through the garment mark: per edge whether it crosses; per particle
/// whether it is on a crossing edge (`crossed`), exempt from contacts for it (`tangled`: those
/// `exempt` allows, all without `exempt`) and to be dragged onto its own body part (an edge of
/// one part through a triangle of a part it must not mix with, [`drag_pair`]).
struct CrossingMarks {
    crossing: Vec<bool>,
    crossed: Vec<bool>,
    tangled: Vec<bool>,
    dragged: Vec<bool>,
}

impl CrossingMarks {
    /// The marks of `finds` on a garment of `n` particles.
    fn of(
        topo: &SelfTopology,
        n: usize,
        finds: &RawFinds,
        parts: &[u8],
        exempt: Option<&[bool]>,
    ) -> Self {
        let part_of = |f: &[u32]| {
            f.iter()
                .map(|&i| parts.get(i as usize).copied().unwrap_or(NO_PART))
                .find(|&p| p != NO_PART)
                .unwrap_or(NO_PART)
        };
        let mut marks = CrossingMarks {
            crossing: vec![false; topo.edges.len()],
            crossed: vec![false; n],
            tangled: vec![false; n],
            dragged: vec![false; n],
        };
        let may_exempt = |i: u32| exempt.is_none_or(|e| e[i as usize]);
        for &(e, u) in &finds.crossing {
            marks.crossing[e as usize] = true;
            let [a, b] = topo.edges[e as usize];
            for i in [a, b] {
                marks.crossed[i as usize] = true;
                if may_exempt(i) {
                    marks.tangled[i as usize] = true;
                }
            }
            if drag_pair(part_of(&[a, b]), part_of(&topo.faces[u as usize])) {
                marks.dragged[a as usize] = true;
                marks.dragged[b as usize] = true;
            }
        }
        marks
    }
}

/// The contacts a search makes of its finds and their records, one per particle moved, with
/// how many of each kind.
struct ContactsMade {
    contacts: Vec<Contact>,
    records: Vec<SelfRecord>,
    point_triangle: usize,
    edge_edge: usize,
}

/// The contacts of `finds` at positions `x`, leaving out every pair with a tangled particle:
/// edge–edge pairs whose closest points are inside both edges, and point–triangle pairs, which
/// move the triangle's corners too when `s.both_sides`.
fn contacts_of(
    topo: &SelfTopology,
    x: &[V3],
    finds: &RawFinds,
    tangled: &[bool],
    s: SelfSettings,
) -> ContactsMade {
    let mut made = ContactsMade {
        contacts: Vec::new(),
        records: Vec::new(),
        point_triangle: 0,
        edge_edge: 0,
    };
    for &(e, g, l) in &finds.pairs {
        let [a, b] = topo.edges[e as usize];
        let [c, d] = topo.edges[g as usize];
        if [a, b, c, d].iter().any(|&i| tangled[i as usize]) {
            continue;
        }
        if s.keep_end_pairs {
            let [pa, pb, pc, pd] = [a, b, c, d].map(|k| x[k as usize]);
            let (s_ab, t_cd) = closest_segments(pa, pb, pc, pd);
            if at_edge_end(s_ab) || at_edge_end(t_cd) {
                continue;
            }
        }
        made.edge_edge += 1;
        made.contacts.push(Contact {
            kind: KIND_EDGE_EDGE,
            v: [a, b, c, d],
            corners: 0,
            f: l,
        });
        let neg = scale(l, -1.0);
        for (own, other, p, q, dir) in [
            (a, b, c, d, l),
            (b, a, c, d, l),
            (c, d, a, b, neg),
            (d, c, a, b, neg),
        ] {
            made.records.push(SelfRecord {
                kind: KIND_EDGE_EDGE,
                own,
                a: other,
                b: p,
                c: q,
                f: dir,
            });
        }
    }
    // each point–triangle contact moves the point and the triangle's corners
    for r in finds
        .points
        .iter()
        .copied()
        .filter(|r| !tangled[r.own as usize])
    {
        made.point_triangle += 1;
        let t = [r.a, r.b, r.c];
        let mut corners = 0u8;
        for k in (0..3).filter(|_| s.both_sides) {
            let own = t[k];
            if !tangled[own as usize] {
                corners |= 1 << k;
                made.records.push(SelfRecord {
                    kind: KIND_TRIANGLE_POINT,
                    own,
                    a: r.own,
                    b: t[(k + 1) % 3],
                    c: t[(k + 2) % 3],
                    f: r.f,
                });
            }
        }
        made.contacts.push(Contact {
            kind: KIND_POINT_TRIANGLE,
            v: [r.own, r.a, r.b, r.c],
            corners,
            f: r.f,
        });
        made.records.push(r);
    }
    made
}

/// Pushes back the regions that crossing edges cut off from the rest ([`cut_off_regions`], up to
/// `s.untangle_share` of the vertices each): the end of a crossing edge inside such a region gets
/// a contact that keeps it on its other end's side of the triangle the edge crosses. Adds them to
/// `made`; returns how many particles are pushed.
fn untangle(
    topo: &SelfTopology,
    x: &[V3],
    finds: &RawFinds,
    crossing: &[bool],
    s: SelfSettings,
    made: &mut ContactsMade,
) -> usize {
    if s.untangle_share <= 0.0 || !crossing.iter().any(|&c| c) {
        return 0;
    }
    let n = x.len();
    let limit = (s.untangle_share * n as f32) as u32;
    let cut = cut_off_regions(n, &topo.edges, crossing, limit);
    let mut pushed = vec![false; n];
    let mut untangling = 0;
    for &(e, u) in &finds.crossing {
        let [a, b] = topo.edges[e as usize];
        // the end in the cut-off region goes back to the other end's side
        let (v, w) = match (cut[a as usize], cut[b as usize]) {
            (true, false) => (a, b),
            (false, true) => (b, a),
            _ => continue,
        };
        let fu = topo.faces[u as usize];
        let [pa, pb, pc] = fu.map(|k| x[k as usize]);
        let nrm = cross(sub(pb, pa), sub(pc, pa));
        if dot(nrm, nrm) < 1e-12 {
            continue;
        }
        let side = side_of(nrm, pa, x[w as usize]);
        made.records.push(SelfRecord {
            kind: KIND_POINT_TRIANGLE,
            own: v,
            a: fu[0],
            b: fu[1],
            c: fu[2],
            f: [side, 0.0, 0.0],
        });
        made.contacts.push(Contact {
            kind: KIND_POINT_TRIANGLE,
            v: [v, fu[0], fu[1], fu[2]],
            corners: 0,
            f: [side, 0.0, 0.0],
        });
        untangling += !pushed[v as usize] as usize;
        pushed[v as usize] = true;
    }
    untangling
}

/// This search's finds in one: with `around`, those with a hot particle, and the last search's
/// among the others.
fn merge_finds(topo: &SelfTopology, parts: Vec<RawFinds>, around: Option<Around>) -> RawFinds {
    let faces = &topo.faces;
    let edge = |e: u32| topo.edges[e as usize];
    let crossing_of = |&(e, u): &(u32, u32)| {
        let [a, b] = edge(e);
        let [c, d, g] = faces[u as usize];
        [a, b, c, d, g]
    };
    let pair_of = |&(e, g, _): &(u32, u32, V3)| {
        let ([a, b], [c, d]) = (edge(e), edge(g));
        [a, b, c, d]
    };
    let point_of = |r: &SelfRecord| [r.own, r.a, r.b, r.c];
    let mut out = RawFinds::default();
    for p in parts {
        out.crossing.extend(p.crossing);
        out.pairs.extend(p.pairs);
        out.points.extend(p.points);
    }
    if let Some(a) = around {
        let hot = |vs: &[u32]| vs.iter().any(|&k| a.hot[k as usize]);
        out.crossing.retain(|c| hot(&crossing_of(c)));
        out.pairs.retain(|p| hot(&pair_of(p)));
        out.points.retain(|r| hot(&point_of(r)));
        let last = a.last;
        out.crossing
            .extend(last.crossing.iter().filter(|c| !hot(&crossing_of(c))));
        out.pairs
            .extend(last.pairs.iter().filter(|p| !hot(&pair_of(p))));
        out.points
            .extend(last.points.iter().filter(|r| !hot(&point_of(r))));
    }
    // one order whatever the chunks the parallel search made (they depend on the threads'
    // timing): the contacts' corrections are summed in this order, and a drape must be a
    // function of its inputs
    out.crossing.sort_unstable();
    out.pairs.sort_unstable_by_key(|x| (x.0, x.1));
    out.points.sort_unstable_by_key(|r| (r.own, r.a, r.b, r.c));
    out
}

/// The vertices of the regions that crossing edges cut off from the rest of the garment
/// (Baraff, Witkin and Kass's global intersection analysis, "Untangling cloth", 2003): where a
/// piece of the garment has passed through another, the edges crossing the other piece ring the
/// piece that went through, and without them it is a component of its own. Each component of
/// the garment's edges less the crossing ones that has at most `limit` vertices and is not the
/// largest is cut off (the smaller side of an intersection is the side that went through).
pub fn cut_off_regions(n: usize, edges: &[[u32; 2]], crossing: &[bool], limit: u32) -> Vec<bool> {
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            parent[x as usize] = parent[parent[x as usize] as usize];
            x = parent[x as usize];
        }
        x
    }
    for (e, &[a, b]) in edges.iter().enumerate() {
        if !crossing[e] {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        }
    }
    let roots: Vec<u32> = (0..n as u32).map(|i| root(&mut parent, i)).collect();
    let mut size = vec![0u32; n];
    roots.iter().for_each(|&r| size[r as usize] += 1);
    let largest = (0..n).max_by_key(|&r| size[r]).unwrap_or(0) as u32;
    roots
        .iter()
        .map(|&r| r != largest && size[r as usize] <= limit)
        .collect()
}

/// Sorts the records by the particle they move and sets the offsets and owners.
pub fn sorted(mut c: SelfContacts, mut records: Vec<SelfRecord>, n: usize) -> SelfContacts {
    records.par_sort_unstable_by_key(|r| (r.own, r.kind, r.a, r.b, r.c));
    let mut offsets = vec![0u32; n + 1];
    for r in &records {
        offsets[r.own as usize + 1] += 1;
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    c.owners = (0..n as u32)
        .filter(|&i| offsets[i as usize + 1] > offsets[i as usize])
        .collect();
    c.dragged = records.iter().filter(|r| r.kind == KIND_DRAG).count();
    c.offsets = offsets;
    c.records = records;
    c
}

/// The point–triangle constraint of point `q` kept off triangle (`a`, `b`, `c`) on the side
/// `f[0]` (`f[1]` = 1: GarmentCodeData's contact) when violated: its direction, its value
/// (negative: closer than the thickness) and the closest point's barycentric weights. None when
/// the point is at least the thickness off the triangle's plane on its side (the distance to the
/// triangle is at least that to its plane, and on that side every case measures at least it),
/// beyond a frame's reach (the sides may have changed around the triangle's edge), or satisfied.
/// Over the face the direction is the normal on the contact's side; beside it, the line from the
/// closest edge point or corner, unless that line points to the other side (the point has
/// passed the triangle's plane).
#[inline]
fn point_triangle_violation(
    q: V3,
    a: V3,
    b: V3,
    c: V3,
    f: V3,
    thickness: f32,
) -> Option<(V3, f32, [f32; 3])> {
    let n = cross(sub(b, a), sub(c, a));
    let l2 = dot(n, n);
    if l2 < 1e-12 || dot(n, sub(q, a)) * f[0] >= thickness * l2.sqrt() {
        return None;
    }
    let (pc, bary, feature) = closest_on_triangle_bary(q, a, b, c);
    let d = sub(q, pc);
    let dl = norm(d);
    let legacy = f[1] > 0.5;
    if dl > REACH * thickness && !legacy {
        return None;
    }
    let side = scale(n, f[0] / l2.sqrt());
    let dir = if feature == Feature::Face || dl < 1e-6 || (dot(d, side) < 0.0 && !legacy) {
        side
    } else {
        scale(d, 1.0 / dl)
    };
    let cval = dot(dir, d) - thickness;
    (cval < 0.0).then_some((dir, cval, bary))
}

/// The edge–edge constraint of edges (`p`, `q`) and (`r`, `s`), found apart along `f`, when
/// violated: the direction from the first edge's closest point to the second's, its value
/// (negative: closer than the thickness) and the closest points' parameters along the edges.
#[inline]
fn edge_edge_violation(
    p: V3,
    q: V3,
    r: V3,
    s: V3,
    f: V3,
    thickness: f32,
) -> Option<(V3, f32, f32, f32)> {
    let (s_ab, t_cd) = closest_segments(p, q, r, s);
    let l = sub(lerp(r, s, t_cd), lerp(p, q, s_ab));
    let dist = norm(l);
    if dist > REACH * thickness {
        return None;
    }
    let mut dir = if dist > 1e-7 { scale(l, 1.0 / dist) } else { f };
    if dot(dir, f) < 0.0 {
        dir = scale(dir, -1.0);
    }
    let cval = dot(dir, l) - thickness;
    (cval < 0.0).then_some((dir, cval, s_ab, t_cd))
}

/// The correction one record asks of its particle, from the predicted positions `x` and inverse
/// masses `w`, or `None` when it is not active. Point–triangle: the particle moves out to the
/// thickness on its side, by its share w_p / (w_p + w_a) (GarmentCodeData's; where the closest
/// point is on the triangle's boundary, away from it, so that a triangle's plane does not reach
/// beyond the triangle); edge–edge: the
/// XPBD step of the distance of the closest points, the particle's share; drag: all the way.
#[inline]
pub fn correction(
    r: &SelfRecord,
    x: impl Fn(u32) -> V3,
    w: impl Fn(u32) -> f32,
    thickness: f32,
) -> Option<(V3, f32)> {
    let p = x(r.own);
    match r.kind {
        KIND_POINT_TRIANGLE | KIND_TRIANGLE_POINT => {
            // the point and the triangle's corners in the contact's order
            let (q, a, b, c) = if r.kind == KIND_POINT_TRIANGLE {
                (p, x(r.a), x(r.b), x(r.c))
            } else {
                (x(r.a), p, x(r.b), x(r.c))
            };
            let legacy = r.f[1] > 0.5;
            let (n, cval, bary) = point_triangle_violation(q, a, b, c, r.f, thickness)?;
            // XPBD: C = n . (q - sum b_i t_i) - h, grad_q = n, grad_t_i = -b_i n
            let (wq, wt) = if r.kind == KIND_POINT_TRIANGLE {
                (w(r.own), [w(r.a), w(r.b), w(r.c)])
            } else {
                (w(r.a), [w(r.own), w(r.b), w(r.c)])
            };
            if legacy {
                // GarmentCodeData's: only the point moves, by its share w_p / (w_p + w_a)
                return Some((scale(n, -cval * wq / (wq + wt[0])), 1.0));
            }
            let den = wq + (0..3).map(|k| bary[k] * bary[k] * wt[k]).sum::<f32>();
            if den <= 1e-9 {
                return None;
            }
            let dl = -cval / den;
            // a triangle corner takes part by its barycentric weight
            Some(if r.kind == KIND_POINT_TRIANGLE {
                (scale(n, dl * wq), 1.0)
            } else {
                (scale(n, -dl * bary[0] * wt[0]), bary[0])
            })
        }
        KIND_EDGE_EDGE => {
            let (q, c, d) = (x(r.a), x(r.b), x(r.c));
            let (dir, cval, s, t) = edge_edge_violation(p, q, c, d, r.f, thickness)?;
            let den = w(r.own) * (1.0 - s) * (1.0 - s)
                + w(r.a) * s * s
                + w(r.b) * (1.0 - t) * (1.0 - t)
                + w(r.c) * t * t;
            if den <= 1e-5 {
                return None;
            }
            // dC/dp = -(1 - s) dir
            Some((scale(dir, cval / den * w(r.own) * (1.0 - s)), 1.0))
        }
        _ => Some((sub(r.f, p), 1.0)),
    }
}

/// A particle's self contact correction: its contacts' corrections averaged over the active ones
/// (several triangles of one layer would otherwise each push the whole way), a triangle corner's
/// counting by its barycentric weight. Drags are not
/// contacts: the solver adds them with the other corrections.
#[inline]
pub fn particle_correction(
    records: &[SelfRecord],
    x: impl Fn(u32) -> V3 + Copy,
    w: impl Fn(u32) -> f32 + Copy,
    thickness: f32,
) -> V3 {
    let (mut sum, mut count) = ([0.0f32; 3], 0.0f32);
    for r in records.iter().filter(|r| r.kind != KIND_DRAG) {
        if let Some((d, weight)) = correction(r, x, w, thickness) {
            sum = add(sum, d);
            count += weight;
        }
    }
    if count > 1.0 {
        sum = scale(sum, 1.0 / count);
    }
    sum
}

/// Every contact's corrections, added to the particles it moves: `acc[i]` sums particle i's
/// corrections and their weights, as [`particle_correction`] sums its records (the same
/// corrections, each contact's geometry computed once instead of once per particle it moves).
/// `acc` is cleared first.
pub fn scatter_corrections(
    contacts: &[Contact],
    x: impl Fn(u32) -> V3 + Copy,
    w: impl Fn(u32) -> f32 + Copy,
    thickness: f32,
    acc: &mut [(V3, f32)],
) {
    acc.iter_mut().for_each(|a| *a = ([0.0; 3], 0.0));
    let mut add_to = |i: u32, d: V3, weight: f32| {
        let a = &mut acc[i as usize];
        a.0 = add(a.0, d);
        a.1 += weight;
    };
    for c in contacts {
        let [v0, v1, v2, v3] = c.v;
        if c.kind == KIND_EDGE_EDGE {
            let (p, q, r, s) = (x(v0), x(v1), x(v2), x(v3));
            let Some((dir, cval, s_ab, t_cd)) = edge_edge_violation(p, q, r, s, c.f, thickness)
            else {
                continue;
            };
            let ws = [w(v0), w(v1), w(v2), w(v3)];
            let shares = [1.0 - s_ab, s_ab, 1.0 - t_cd, t_cd];
            let den: f32 = (0..4).map(|k| ws[k] * shares[k] * shares[k]).sum();
            if den <= 1e-5 {
                continue;
            }
            let g = cval / den;
            add_to(v0, scale(dir, g * ws[0] * shares[0]), 1.0);
            add_to(v1, scale(dir, g * ws[1] * shares[1]), 1.0);
            add_to(v2, scale(dir, -g * ws[2] * shares[2]), 1.0);
            add_to(v3, scale(dir, -g * ws[3] * shares[3]), 1.0);
            continue;
        }
        let (q, a, b, cc) = (x(v0), x(v1), x(v2), x(v3));
        let legacy = c.f[1] > 0.5;
        let Some((nn, cval, bary)) = point_triangle_violation(q, a, b, cc, c.f, thickness) else {
            continue;
        };
        let (wq, wt) = (w(v0), [w(v1), w(v2), w(v3)]);
        if legacy {
            add_to(v0, scale(nn, -cval * wq / (wq + wt[0])), 1.0);
            continue;
        }
        let den = wq + (0..3).map(|k| bary[k] * bary[k] * wt[k]).sum::<f32>();
        if den <= 1e-9 {
            continue;
        }
        let dlam = -cval / den;
        add_to(v0, scale(nn, dlam * wq), 1.0);
        for k in 0..3 {
            if c.corners & (1 << k) != 0 {
                add_to(c.v[k + 1], scale(nn, -dlam * bary[k] * wt[k]), bary[k]);
            }
        }
    }
}

/// A particle's move from its summed corrections (see [`particle_correction`]): averaged over
/// their weights when these add up to more than one.
#[inline]
pub fn averaged((sum, count): (V3, f32)) -> V3 {
    if count > 1.0 {
        scale(sum, 1.0 / count)
    } else {
        sum
    }
}

/// Contacts do not throw particles apart: after a substep whose self contact moved a particle by
/// `contact`, its velocity `v` along that move keeps at most the speed it had along it before
/// (none if it was moving in: the contact is inelastic). Without this, layers started closer
/// than the thickness fly apart at the speed limit, as the whole overlap is resolved in one
/// substep and would turn into velocity.
#[inline]
pub fn inelastic(v: V3, contact: V3, dt: f32) -> V3 {
    let l = norm(contact);
    if l < 1e-9 {
        return v;
    }
    let n = scale(contact, 1.0 / l);
    let vn = dot(v, n);
    let before = vn - l / dt;
    let cap = before.max(0.0);
    if vn > cap {
        sub(v, scale(n, vn - cap))
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    /// The leaf's vector box test (and its lane-by-lane form for other CPUs) says what the
    /// scalar [`overlap`] says, lane by lane, for boxes that touch, miss on one axis, contain
    /// NaN, and for the empty lanes of a short leaf.
    #[test]
    fn leaf_box_masks_agree_with_the_scalar_test() {
        use super::*;
        // a small deterministic generator (xorshift), values on a coarse grid so that boxes
        // often touch exactly
        let mut state = 0x2545_f491_u32;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            (state % 9) as f32 * 0.5
        };
        let mut random_box = |nan: bool| {
            let mut lo = [next(), next(), next()];
            let hi = [lo[0] + next(), lo[1] + next(), lo[2] + next()];
            if nan {
                lo[(next() as usize) % 3] = f32::NAN;
            }
            (lo, hi)
        };
        let mut checked = 0;
        for round in 0..400 {
            let count = 1 + round % LEAF_FACES;
            let boxes: Vec<(V3, V3)> = (0..count).map(|i| random_box(i == 3)).collect();
            let faces: Vec<u32> = (0..count as u32).rev().collect();
            let leaf = LeafBoxes::of(&faces, &boxes);
            let other = random_box(round % 50 == 7);
            let mask = leaf.overlapping(other);
            assert_eq!(mask, leaf.overlapping_lane_by_lane(other), "round {round}");
            for lane in 0..LEAF_FACES {
                let expected = lane < count && overlap(boxes[faces[lane] as usize], other);
                assert_eq!(mask >> lane & 1 == 1, expected, "round {round} lane {lane}");
                checked += expected as usize;
            }
        }
        assert!(
            checked > 200,
            "too few overlapping pairs to test: {checked}"
        );
    }

    #[test]
    fn regions_ringed_by_crossing_edges_are_cut_off() {
        // a path 0-1-...-19 and a triangle 20-21-22 hanging from vertex 15 by edge 15-20
        let mut edges: Vec<[u32; 2]> = (0..19).map(|i| [i, i + 1]).collect();
        edges.extend([[20, 21], [21, 22], [22, 20], [15, 20]]);
        let mut crossing = vec![false; edges.len()];
        let cut = |crossing: &[bool], limit| super::cut_off_regions(23, &edges, crossing, limit);
        // nothing crosses: one piece, nothing cut off
        assert!(cut(&crossing, 5).iter().all(|&c| !c));
        // the hanging edge crosses: the triangle is cut off, unless larger than the limit
        crossing[22] = true;
        let expect: Vec<bool> = (0..23).map(|v| v >= 20).collect();
        assert_eq!(cut(&crossing, 5), expect);
        assert!(cut(&crossing, 2).iter().all(|&c| !c));
        // edges 8-9 and 11-12 cross: 9, 10, 11 are cut off from both ends; the short end
        // 0..=8 is over the limit, the long one (with the triangle) is the largest piece
        crossing[22] = false;
        crossing[8] = true;
        crossing[11] = true;
        let expect: Vec<bool> = (0..23).map(|v| (9..=11).contains(&v)).collect();
        assert_eq!(cut(&crossing, 3), expect);
    }

    use super::*;

    /// Two parallel square sheets 0.15 cm apart, each of two triangles.
    fn two_sheets(gap: f32) -> (Vec<V3>, Vec<[u32; 3]>) {
        let mut x = Vec::new();
        for y in [0.0, gap] {
            x.extend([[0.0, y, 0.0], [1.0, y, 0.0], [1.0, y, 1.0], [0.0, y, 1.0]]);
        }
        let faces = vec![[0, 2, 1], [0, 3, 2], [4, 6, 5], [4, 7, 6]];
        (x, faces)
    }

    const S: SelfSettings = SelfSettings {
        thickness: 0.2,
        margin: 0.05,
        frame_dt: 1.0 / 60.0,
        both_sides: true,
        untangle_share: 0.0,
        keep_end_pairs: false,
    };

    /// An edge of one triangle held above the end of another's edge, 0.1 cm up, across it:
    /// `over` cm beyond the end (negative: over the edge, short of its end).
    fn edge_over_an_edge_end(over: f32) -> Vec<V3> {
        let x0 = 1.0 + over;
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [x0, 0.1, -0.5],
            [x0, 0.1, 0.5],
            [x0 + 1.0, 0.1, 0.0],
        ]
    }

    /// A search around hot particles keeps the last search's finds for the particles that are
    /// not hot. Two edges whose closest points were at an end of one (a point–triangle contact
    /// there) and that slide past it, no particle moving more than 0.1 cm, need an edge–edge
    /// contact: the last search must have kept their pair (it left such pairs out, and the
    /// search around hot particles missed contacts a whole search makes).
    #[test]
    fn a_search_around_hot_particles_keeps_edge_pairs_that_slide_past_an_end() {
        let faces = vec![[0, 1, 2], [3, 4, 5]];
        let before = edge_over_an_edge_end(0.05);
        let after = edge_over_an_edge_end(-0.05);
        let topo = SelfTopology::new(&before, &faces);
        let v = vec![[0.0; 3]; 6];
        let s = SelfSettings {
            keep_end_pairs: true,
            ..S
        };
        let whole = |x: &[V3]| find_around(&topo, x, &v, &[NO_PART; 6], None, s, None);
        let SelfSearch {
            contacts: at_end,
            finds: last,
            ..
        } = whole(&before);
        assert_eq!(at_end.edge_edge, 0, "closest points at an edge's end");
        let slid = whole(&after).contacts;
        // over both edges at the corner (1, 0, 0), 0.1 cm up
        assert_eq!(slid.edge_edge, 2, "closest points inside the edges");
        let around = Around {
            hot: &[false; 6],
            last: &last,
        };
        let kept = find_around(&topo, &after, &v, &[NO_PART; 6], None, s, Some(around)).contacts;
        assert_eq!(kept.edge_edge, 2);
        // the same contacts; an edge–edge pair's direction is the one it was found along,
        // which gives the same side
        assert_eq!(kept.records.len(), slid.records.len());
        for (k, w) in kept.records.iter().zip(&slid.records) {
            assert_eq!(
                (k.kind, k.own, k.a, k.b, k.c),
                (w.kind, w.own, w.a, w.b, w.c)
            );
            assert!(dot(k.f, w.f) > 0.0, "{k:?} against {w:?}");
        }
    }

    #[test]
    fn close_layers_get_contacts_that_push_them_apart() {
        let (x, faces) = two_sheets(0.15);
        let topo = SelfTopology::new(&x, &faces);
        let v = vec![[0.0; 3]; x.len()];
        let SelfSearch {
            contacts: c,
            dragged,
            ..
        } = find(&topo, &x, &v, &[NO_PART; 8], None, S);
        assert!(dragged.iter().all(|d| !d));
        assert_eq!(c.crossing_edges, 0);
        // the corners on the shared diagonal see both triangles of the other sheet, the other
        // two corners one (the second is 0.7 cm away)
        assert_eq!(c.point_triangle, 12);
        for i in 0..8u32 {
            let r = &c.records[c.offsets[i as usize] as usize..c.offsets[i as usize + 1] as usize];
            let d = particle_correction(r, |k| x[k as usize], |_| 1.0, 0.2);
            // lower sheet goes down, upper goes up, by half the missing 0.05 cm
            let want = if i < 4 { -0.025 } else { 0.025 };
            assert!(
                (d[1] - want).abs() < 1e-6 && d[0].abs() < 1e-6,
                "{i}: {d:?}"
            );
        }
        // GarmentCodeData's contacts (a garment that starts tangled): only the points' records,
        // which move each point by its half share, the same here
        let legacy = SelfSettings {
            both_sides: false,
            untangle_share: 0.0,
            ..S
        };
        let c = find(&topo, &x, &v, &[NO_PART; 8], None, legacy).contacts;
        assert_eq!(c.records.len(), 12);
        assert!(c
            .records
            .iter()
            .all(|r| r.kind == KIND_POINT_TRIANGLE && r.f[1] == 1.0));
        for i in 0..8u32 {
            let r = &c.records[c.offsets[i as usize] as usize..c.offsets[i as usize + 1] as usize];
            let d = particle_correction(r, |k| x[k as usize], |_| 1.0, 0.2);
            let want = if i < 4 { -0.025 } else { 0.025 };
            assert!((d[1] - want).abs() < 1e-6, "{i}: {d:?}");
        }
        // far apart: nothing
        let (x, ..) = two_sheets(1.0);
        let c = find(&topo, &x, &v, &[NO_PART; 8], None, S).contacts;
        assert_eq!(c.records.len(), 0);
    }

    #[test]
    fn an_edge_through_a_triangle_is_tangled_and_dragged_between_parts() {
        // a sheet (body part 0), and a vertical triangle (arm, part 1) poking through it
        let x = vec![
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 0.0, 2.0],
            [0.5, -0.5, 0.5],
            [0.5, 0.5, 0.5],
            [0.5, 0.5, 1.5],
        ];
        let faces = vec![[0, 2, 1], [3, 4, 5]];
        let topo = SelfTopology::new(&x, &faces);
        let v = vec![[0.0; 3]; 6];
        let parts = [0, 0, 0, 1, 1, 1];
        let SelfSearch {
            contacts: c,
            dragged,
            ..
        } = find(&topo, &x, &v, &parts, None, S);
        assert_eq!(c.crossing_edges, 2, "3-4 and 3-5 pass through the sheet");
        assert_eq!(c.tangled, 3);
        assert_eq!(dragged, vec![false, false, false, true, true, true]);
        // tangled vertices get no new point–triangle contacts
        assert!(c.records.iter().all(|r| ![3, 4, 5].contains(&r.own)));
        // the same garment part: tangled, not dragged
        let SelfSearch {
            contacts: c,
            dragged,
            ..
        } = find(&topo, &x, &v, &[0; 6], None, S);
        assert_eq!(c.crossing_edges, 2);
        assert!(dragged.iter().all(|d| !d));
    }

    #[test]
    fn crossing_edges_are_held_apart() {
        // edge 0-1 along x at y = 0, edge 2-3 along z at y = 0.1: closer than the thickness
        let x = vec![
            [-1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 0.1, -1.0],
            [0.0, 0.1, 1.0],
            [-1.0, 0.0, -3.0],
            [0.0, 1.0, -4.0],
        ];
        // two faces far apart in the middle that carry the two edges
        let faces = vec![[0, 1, 4], [2, 3, 5]];
        let topo = SelfTopology::new(&x, &faces);
        let c = find(&topo, &x, &[[0.0; 3]; 6], &[NO_PART; 6], None, S).contacts;
        assert!(c.edge_edge >= 1);
        let sum: V3 = (0..4u32)
            .map(|i| {
                let r =
                    &c.records[c.offsets[i as usize] as usize..c.offsets[i as usize + 1] as usize];
                let ee: Vec<SelfRecord> = r
                    .iter()
                    .filter(|r| r.kind == KIND_EDGE_EDGE)
                    .copied()
                    .collect();
                particle_correction(&ee, |k| x[k as usize], |_| 1.0, 0.2)
            })
            .fold([0.0; 3], add);
        // momentum: the four moves cancel; the lower edge moves down
        assert!(norm(sum) < 1e-6, "{sum:?}");
        let r0 = &c.records[c.offsets[0] as usize..c.offsets[1] as usize];
        let ee: Vec<SelfRecord> = r0
            .iter()
            .filter(|r| r.kind == KIND_EDGE_EDGE)
            .copied()
            .collect();
        let d0 = particle_correction(&ee, |k| x[k as usize], |_| 1.0, 0.2);
        assert!(d0[1] < 0.0, "{d0:?}");
    }

    /// The CPU's per-contact corrections give every particle what the GPU's per-particle
    /// records give it: a cloth folded over itself into a stack of close layers, jittered, with
    /// both-sided and GarmentCodeData's contacts.
    #[test]
    fn scattered_contacts_match_the_gathered_records() {
        let (mut x, faces) = crate::bvh::grid_mesh(24, 0.5, [0.0, 0.0, 0.0]);
        let mut seed = 12345u32;
        let mut jitter = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1u32 << 24) as f32 - 0.5
        };
        // fold along x = 6: the right half lies 0.1 to 0.3 cm above the left, mirrored
        for p in x.iter_mut() {
            if p[0] > 6.0 {
                p[0] = 12.0 - p[0];
                p[1] = 0.2 + 0.1 * jitter();
            } else {
                p[1] = 0.05 * jitter();
            }
            p[2] += 0.05 * jitter();
        }
        let topo = SelfTopology::new(&x, &faces);
        let v = vec![[0.0; 3]; x.len()];
        let w: Vec<f32> = (0..x.len()).map(|i| 0.5 + (i % 7) as f32 * 0.2).collect();
        for both_sides in [true, false] {
            let settings = SelfSettings { both_sides, ..S };
            let c = find(&topo, &x, &v, &[NO_PART; 576], None, settings).contacts;
            assert!(
                c.point_triangle > 100 && c.edge_edge > 10,
                "{} {}",
                c.point_triangle,
                c.edge_edge
            );
            let mut acc = vec![([0.0; 3], 0.0); x.len()];
            // the positions the corrections are taken at: moved a little since the search
            let y: Vec<V3> = x.iter().map(|p| [p[0], p[1] * 0.7, p[2]]).collect();
            scatter_corrections(
                &c.contacts,
                |k| y[k as usize],
                |k| w[k as usize],
                0.2,
                &mut acc,
            );
            let mut moved = 0;
            for (i, &a) in acc.iter().enumerate().take(x.len()) {
                let r = &c.records[c.offsets[i] as usize..c.offsets[i + 1] as usize];
                let want = particle_correction(r, |k| y[k as usize], |k| w[k as usize], 0.2);
                let got = averaged(a);
                moved += (norm(want) > 1e-4) as usize;
                assert!(
                    norm(sub(want, got)) < 1e-5 * (1.0 + norm(want)),
                    "{i}: {want:?} {got:?}"
                );
            }
            assert!(moved > 50, "{moved}");
        }
    }

    #[test]
    fn segment_closest_points() {
        let (s, t) = closest_segments(
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [1.0, 1.0, -1.0],
            [1.0, 1.0, 1.0],
        );
        assert!((s - 0.5).abs() < 1e-6 && (t - 0.5).abs() < 1e-6);
        let (s, t) = closest_segments(
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [3.0, 0.0, 1.0],
            [3.0, 0.0, 2.0],
        );
        assert!((s - 1.0).abs() < 1e-6 && t.abs() < 1e-6);
    }
}
