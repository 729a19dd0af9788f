//! A body's self-intersection report: any region through any other, or through itself (an arm
//! through the trunk, the inner thighs of heavy bodies, a breast fold), from triangle–triangle
//! tests over a cell grid.

use crate::part::BodyPart;
use garmentgen_mesh::TriMesh;
use garmentgen_mesh::{cross, dot, sub};
use std::collections::HashMap;

/// The regions of a body that a self-intersection report names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Region {
    /// The trunk.
    Trunk,
    /// The head.
    Head,
    /// The left arm (+x).
    LeftArm,
    /// The right arm (−x).
    RightArm,
    /// The left hand.
    LeftHand,
    /// The right hand.
    RightHand,
    /// The left leg.
    LeftLeg,
    /// The right leg.
    RightLeg,
    /// The left foot.
    LeftFoot,
    /// The right foot.
    RightFoot,
}

impl Region {
    /// The region of a body part (hands with their arms, feet with their legs); cavities have
    /// none.
    pub fn of(part: BodyPart) -> Option<Self> {
        Some(match part {
            BodyPart::Trunk => Region::Trunk,
            BodyPart::Head => Region::Head,
            BodyPart::LeftArm => Region::LeftArm,
            BodyPart::RightArm => Region::RightArm,
            BodyPart::LeftHand => Region::LeftHand,
            BodyPart::RightHand => Region::RightHand,
            BodyPart::LeftLeg => Region::LeftLeg,
            BodyPart::RightLeg => Region::RightLeg,
            BodyPart::LeftFoot => Region::LeftFoot,
            BodyPart::RightFoot => Region::RightFoot,
            BodyPart::Internal => return None,
        })
    }

    /// Hands and feet: the template's fingers and toes touch one another by construction (the
    /// mean body's toes cross at about 1.6 cm above the floor), and no garment reaches them, so
    /// a hand or foot through itself is not counted; through another region it is.
    pub fn touches_itself(self) -> bool {
        matches!(
            self,
            Region::LeftHand | Region::RightHand | Region::LeftFoot | Region::RightFoot
        )
    }

    /// The arm a region belongs to (its hand with it): 0 left, 1 right.
    pub fn arm(self) -> Option<usize> {
        match self {
            Region::LeftArm | Region::LeftHand => Some(0),
            Region::RightArm | Region::RightHand => Some(1),
            _ => None,
        }
    }

    /// The name in bodies.parquet ("left_leg", ...).
    pub fn name(self) -> &'static str {
        match self {
            Region::Trunk => "trunk",
            Region::Head => "head",
            Region::LeftArm => "left_arm",
            Region::RightArm => "right_arm",
            Region::LeftHand => "left_hand",
            Region::RightHand => "right_hand",
            Region::LeftLeg => "left_leg",
            Region::RightLeg => "right_leg",
            Region::LeftFoot => "left_foot",
            Region::RightFoot => "right_foot",
        }
    }
}

/// Crossing faces between two regions (or within one: `a == b`).
#[derive(Clone, Debug, PartialEq)]
pub struct RegionCrossing {
    /// One region.
    pub a: Region,
    /// The other (the same for a crossing within one region).
    pub b: Region,
    /// Face pairs that cross.
    pub face_pairs: usize,
    /// Mean height of the crossing faces (the mesh's unit, y up).
    pub mean_y: f64,
}

/// Where a body passes through itself.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SelfIntersections {
    /// Per pair of regions with crossings, most first.
    pub crossings: Vec<RegionCrossing>,
}

impl SelfIntersections {
    /// Crossing face pairs in all.
    pub fn face_pairs(&self) -> usize {
        self.crossings.iter().map(|c| c.face_pairs).sum()
    }

    /// Crossing face pairs where an arm (with its hand) passes through another region.
    pub fn arm_face_pairs(&self) -> usize {
        self.crossings
            .iter()
            .filter(|c| (c.a.arm().is_some() || c.b.arm().is_some()) && c.a.arm() != c.b.arm())
            .map(|c| c.face_pairs)
            .sum()
    }

    /// `left_leg/right_leg: 12 face pairs at y 0.712, trunk: 3 face pairs at y 1.205`, or
    /// "none".
    pub fn describe(&self) -> String {
        if self.crossings.is_empty() {
            return "none".into();
        }
        self.crossings
            .iter()
            .map(|c| {
                let regions = if c.a == c.b {
                    c.a.name().to_string()
                } else {
                    format!("{}/{}", c.a.name(), c.b.name())
                };
                format!(
                    "{regions}: {} face pairs at y {:.3}",
                    c.face_pairs, c.mean_y
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Every pair of faces that cross, without a shared vertex, over the whole body (cavities
/// left out; a hand or foot through itself is not counted, see [`Region::touches_itself`]), by
/// the regions they belong to. A closed body that does not pass through itself has
/// none; a leg through the other leg, an arm through the trunk or a fold of the trunk through
/// itself each show as their regions. `cell` is the hash grid's cell (about two edge lengths).
pub fn self_intersections(mesh: &TriMesh, parts: &[BodyPart], cell: f64) -> SelfIntersections {
    let region = |f: &[u32; 3]| -> Option<Region> {
        let [a, b, c] = f.map(|i| parts.get(i as usize).copied().unwrap_or(BodyPart::Internal));
        Region::of(if b == c { b } else { a })
    };
    let faces: Vec<(usize, Region)> = mesh
        .faces
        .iter()
        .enumerate()
        .filter_map(|(i, f)| region(f).map(|r| (i, r)))
        .collect();
    if faces.is_empty() || cell.is_nan() || cell <= 0.0 {
        return SelfIntersections::default();
    }
    let boxes: Vec<([f64; 3], [f64; 3])> = faces
        .iter()
        .map(|&(f, _)| {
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
        })
        .collect();
    let grid = CellGrid::new(&boxes, cell);
    let mut found: HashMap<(Region, Region), (usize, f64)> = HashMap::new();
    for (c, members) in grid.cells() {
        for (i, &ka) in members.iter().enumerate() {
            let (fa, ra) = faces[ka as usize];
            let (alo, ahi) = boxes[ka as usize];
            let ta = mesh.faces[fa];
            for &kb in &members[i + 1..] {
                let (fb, rb) = faces[kb as usize];
                if ra == rb && ra.touches_itself() {
                    continue;
                }
                let (blo, bhi) = boxes[kb as usize];
                if (0..3).any(|k| blo[k] > ahi[k] || bhi[k] < alo[k]) {
                    continue;
                }
                // a pair shares several cells: it is tested in the first one only
                let first =
                    grid.cell_of([alo[0].max(blo[0]), alo[1].max(blo[1]), alo[2].max(blo[2])]);
                if first != c {
                    continue;
                }
                let tb = mesh.faces[fb];
                if ta.iter().any(|v| tb.contains(v)) {
                    continue;
                }
                let pa = ta.map(|i| mesh.positions[i as usize]);
                let pb = tb.map(|i| mesh.positions[i as usize]);
                if triangles_intersect(&pa, &pb) {
                    let y = pa.iter().chain(pb.iter()).map(|p| p[1]).sum::<f64>() / 6.0;
                    let e = found.entry((ra.min(rb), ra.max(rb))).or_insert((0, 0.0));
                    e.0 += 1;
                    e.1 += y;
                }
            }
        }
    }
    let mut crossings: Vec<RegionCrossing> = found
        .into_iter()
        .map(|((a, b), (n, sum_y))| RegionCrossing {
            a,
            b,
            face_pairs: n,
            mean_y: sum_y / n as f64,
        })
        .collect();
    crossings.sort_by(|x, y| {
        y.face_pairs
            .cmp(&x.face_pairs)
            .then((x.a, x.b).cmp(&(y.a, y.b)))
    });
    SelfIntersections { crossings }
}

/// A uniform grid of cells over boxes, stored compactly: the members of every cell, in one
/// array (cell `c` holds `members[start[c]..start[c + 1]]`).
struct CellGrid {
    origin: [f64; 3],
    cell: f64,
    dims: [usize; 3],
    start: Vec<u32>,
    members: Vec<u32>,
}

impl CellGrid {
    fn new(boxes: &[([f64; 3], [f64; 3])], cell: f64) -> Self {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (a, b) in boxes {
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        let dims = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / cell).floor() as usize + 1).max(1));
        let mut grid = Self {
            origin: lo,
            cell,
            dims,
            start: Vec::new(),
            members: Vec::new(),
        };
        let n = dims[0] * dims[1] * dims[2];
        let mut counts = vec![0u32; n + 1];
        for b in boxes {
            grid.each_cell(b, |c| counts[c] += 1);
        }
        let mut start = vec![0u32; n + 1];
        for c in 0..n {
            start[c + 1] = start[c] + counts[c];
        }
        let mut fill = start.clone();
        let mut members = vec![0u32; start[n] as usize];
        for (k, b) in boxes.iter().enumerate() {
            grid.each_cell(b, |c| {
                members[fill[c] as usize] = k as u32;
                fill[c] += 1;
            });
        }
        grid.start = start;
        grid.members = members;
        grid
    }

    fn coords(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|k| {
            (((p[k] - self.origin[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1)
        })
    }

    fn cell_of(&self, p: [f64; 3]) -> usize {
        let [x, y, z] = self.coords(p);
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    fn each_cell(&self, b: &([f64; 3], [f64; 3]), mut f: impl FnMut(usize)) {
        let (lo, hi) = (self.coords(b.0), self.coords(b.1));
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                for x in lo[0]..=hi[0] {
                    f((z * self.dims[1] + y) * self.dims[0] + x);
                }
            }
        }
    }

    /// The non-empty cells: index and members.
    fn cells(&self) -> impl Iterator<Item = (usize, &[u32])> {
        (0..self.start.len() - 1)
            .map(|c| {
                (
                    c,
                    &self.members[self.start[c] as usize..self.start[c + 1] as usize],
                )
            })
            .filter(|(_, m)| m.len() > 1)
    }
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

    /// A closed box (12 triangles) spanning `lo`..`hi`, its vertices numbered from `first`.
    fn cube(lo: [f64; 3], hi: [f64; 3], first: u32) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let m = garmentgen_mesh::TriMesh::cuboid(lo, hi);
        let faces = m.faces.iter().map(|t| t.map(|i| i + first)).collect();
        (m.positions, faces)
    }

    #[test]
    fn overlapping_legs_are_found_and_separate_ones_are_not() {
        let build = |gap: f64| {
            let (mut v, mut f) = cube([0.0, 0.0, 0.0], [0.1, 0.8, 0.1], 0);
            let (v2, f2) = cube([0.1 + gap, 0.0, 0.0], [0.2 + gap, 0.8, 0.1], 8);
            v.extend(v2);
            f.extend(f2);
            let mut parts = vec![BodyPart::LeftLeg; 8];
            parts.extend(vec![BodyPart::RightLeg; 8]);
            (TriMesh::new(v, f), parts)
        };
        let (apart, parts) = build(0.02);
        assert_eq!(
            self_intersections(&apart, &parts, 0.05),
            SelfIntersections::default()
        );
        let (through, parts) = build(-0.03);
        let r = self_intersections(&through, &parts, 0.05);
        assert_eq!(r.crossings.len(), 1, "{}", r.describe());
        let c = &r.crossings[0];
        assert_eq!((c.a, c.b), (Region::LeftLeg, Region::RightLeg));
        assert!(c.face_pairs > 0 && (0.0..0.8).contains(&c.mean_y));
        assert!(
            r.describe().starts_with("left_leg/right_leg: "),
            "{}",
            r.describe()
        );
        // the same boxes as one region: a fold of that region through itself
        let r = self_intersections(&through, &[BodyPart::Trunk; 16], 0.05);
        assert_eq!(
            (r.crossings[0].a, r.crossings[0].b),
            (Region::Trunk, Region::Trunk)
        );
    }
}
