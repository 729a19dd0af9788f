//! Layers of panels that GarmentCode places on top of each other.
//!
//! GarmentCode places every panel flat in 3-D, and a component below another (a skirt under a
//! bodice, the tiers of a tiered skirt) by the boxes of the interfaces they are sewn along.
//! Where the upper edge of the lower piece is concave (circle skirts, flounces), its panels end up
//! in the *same plane* as the piece above and overlap it over a large area: two coplanar sheets
//! pass through each other as soon as anything moves, and the drape starts with thousands of
//! garment edges through the garment that nothing can untangle (a tiered circle skirt on a top:
//! 5,500 crossing edges after the first frame).
//!
//! This module finds such pairs (panels of one body part label, parallel and facing the same
//! way, planes closer than
//! [`COPLANAR_CM`], overlapping over more than [`MIN_OVERLAP`] of the smaller panel) and
//! moves the lower panel of each pair out along its normal (the fabric's right side, away from
//! the body) by one layer gap, so that it starts outside the one it hangs from; chains stack
//! (the third tier goes two gaps out). The sewing pattern itself is unchanged: only the box mesh's
//! starting positions move, and the seam slivers bridge the gap as they bridge the gaps between
//! front and back. Units: cm.

use garmentgen_pattern::geometry::{place, rotation_matrix, signed_area, P2};
use garmentgen_pattern::spec::Panel;

use crate::PanelTriangulation;

/// Planes closer than this (cm) count as one plane.
pub const COPLANAR_CM: f64 = 1.0;
/// Normals within this angle (degrees) count as parallel.
pub const PARALLEL_DEG: f64 = 5.0;
/// Overlap (share of the smaller panel's area) from which two coplanar panels are layered.
pub const MIN_OVERLAP: f64 = 0.01;

/// One pair of panels found overlapping in one plane.
#[derive(Clone, Debug, PartialEq)]
pub struct Overlap {
    /// The upper panel (index in panel order).
    pub upper: usize,
    /// The lower panel, the one moved out (index in panel order).
    pub lower: usize,
    /// Overlapping area (cm²).
    pub area_cm2: f64,
}

struct Sheet {
    /// Unit normal of the panel's faces (the side its outline winds towards).
    normal: [f64; 3],
    /// A point of the plane (cm).
    origin: [f64; 3],
    /// Placed triangle centroids and their areas.
    centroids: Vec<([f64; 3], f64)>,
    area: f64,
    /// Mean height of the placed triangles (cm).
    height: f64,
    lo: [f64; 3],
    hi: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sheet(panel: &Panel, t: &PanelTriangulation) -> Sheet {
    let r = rotation_matrix(panel.rotation);
    let winding = signed_area(&t.points[..t.boundary]).signum();
    let normal = [r[0][2] * winding, r[1][2] * winding, r[2][2] * winding];
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let mut centroids = Vec::with_capacity(t.faces.len());
    let (mut area, mut height) = (0.0, 0.0);
    for f in &t.faces {
        let q: [P2; 3] = f.map(|i| t.points[i as usize]);
        let a = signed_area(&q).abs();
        let c = place(
            panel,
            [
                (q[0][0] + q[1][0] + q[2][0]) / 3.0,
                (q[0][1] + q[1][1] + q[2][1]) / 3.0,
            ],
        );
        for k in 0..3 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
        area += a;
        height += a * c[1];
        centroids.push((c, a));
    }
    Sheet {
        normal,
        origin: place(panel, [0.0, 0.0]),
        centroids,
        area,
        height: height / area.max(1e-12),
        lo,
        hi,
    }
}

/// Whether `p` lies inside the closed polygon `poly` (even–odd rule).
fn inside(poly: &[P2], p: P2) -> bool {
    let mut odd = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                odd = !odd;
            }
        }
        j = i;
    }
    odd
}

/// Area (cm²) of sheet `q` lying over panel `p` (by `q`'s triangle centroids in `p`'s outline).
fn overlap_area(p: &Panel, tp: &PanelTriangulation, q: &Sheet) -> f64 {
    let r = rotation_matrix(p.rotation);
    let outline = &tp.points[..tp.boundary];
    q.centroids
        .iter()
        .filter(|(c, _)| {
            let d = [0, 1, 2].map(|k| c[k] - p.translation[k]);
            // into p's own frame: Rᵀ·d
            let local = [
                r[0][0] * d[0] + r[1][0] * d[1] + r[2][0] * d[2],
                r[0][1] * d[0] + r[1][1] * d[1] + r[2][1] * d[2],
            ];
            inside(outline, local)
        })
        .map(|(_, a)| a)
        .sum()
}

type V3 = [f64; 3];

/// The pairs of panels that overlap in one plane.
fn overlaps(panels: &[&Panel], tri: &[PanelTriangulation], sheets: &[Sheet]) -> Vec<Overlap> {
    let parallel = PARALLEL_DEG.to_radians().cos();
    let mut found = Vec::new();
    for i in 0..sheets.len() {
        for j in i + 1..sheets.len() {
            let (a, b) = (&sheets[i], &sheets[j]);
            // a sleeve over a skirt is no layer: the skirt must fall past the arm (the drape's
            // collision filters and drag see to that)
            if panels[i].label != panels[j].label || dot(a.normal, b.normal) < parallel {
                continue;
            }
            let apart = [0, 1, 2].map(|k| b.origin[k] - a.origin[k]);
            if dot(a.normal, apart).abs() > COPLANAR_CM {
                continue;
            }
            let slack = COPLANAR_CM;
            if (0..3).any(|k| a.lo[k] > b.hi[k] + slack || b.lo[k] > a.hi[k] + slack) {
                continue;
            }
            let area = overlap_area(panels[i], &tri[i], b);
            if area <= MIN_OVERLAP * a.area.min(b.area) {
                continue;
            }
            let (upper, lower) = if b.height <= a.height { (i, j) } else { (j, i) };
            found.push(Overlap {
                upper,
                lower,
                area_cm2: area,
            });
        }
    }
    found
}

/// The coplanar overlaps of a garment's panels (`panels[i]` triangulated as `tri[i]`), and the
/// 3-D offset (cm) of every panel that separates them: `gap_cm` out per layer.
pub fn layer_offsets(
    panels: &[&Panel],
    tri: &[PanelTriangulation],
    gap_cm: f64,
) -> (Vec<V3>, Vec<Overlap>) {
    let sheets: Vec<Sheet> = panels.iter().zip(tri).map(|(p, t)| sheet(p, t)).collect();
    let found = overlaps(panels, tri, &sheets);
    // layers, top down: a panel goes one gap outside the outermost panel it hangs under
    let mut order: Vec<usize> = (0..sheets.len()).collect();
    order.sort_by(|&x, &y| sheets[y].height.total_cmp(&sheets[x].height));
    let mut depth = vec![0u32; sheets.len()];
    for &q in &order {
        for o in found.iter().filter(|o| o.lower == q) {
            depth[q] = depth[q].max(depth[o.upper] + 1);
        }
    }
    let offsets = sheets
        .iter()
        .zip(&depth)
        .map(|(s, &d)| s.normal.map(|n| n * gap_cm * d as f64))
        .collect();
    (offsets, found)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::triangulate_panel;

    fn square(t: [f64; 3], size: f64) -> (Panel, PanelTriangulation) {
        let v = vec![[0.0, 0.0], [size, 0.0], [size, size], [0.0, size]];
        let panel: Panel = serde_json::from_value(serde_json::json!({
            "translation": t, "rotation": [0.0, 0.0, 0.0], "vertices": v,
            "edges": [{"endpoints": [0, 1]}, {"endpoints": [1, 2]}, {"endpoints": [2, 3]}, {"endpoints": [3, 0]}]
        }))
        .unwrap();
        let mut boundary = Vec::new();
        for k in 0..4 {
            let (a, b) = (v[k], v[(k + 1) % 4]);
            for s in 0..10 {
                let f = s as f64 / 10.0;
                boundary.push([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]);
            }
        }
        let t = triangulate_panel("square", &boundary, size / 10.0, 25.0, true).unwrap();
        (panel, t)
    }

    #[test]
    fn an_overlapping_lower_panel_moves_out_and_a_chain_stacks() {
        // three 20 cm squares in the plane z = 10, each 10 cm lower than the one before
        let (p0, t0) = square([0.0, 100.0, 10.0], 20.0);
        let (p1, t1) = square([0.0, 90.0, 10.0], 20.0);
        let (p2, t2) = square([0.0, 80.0, 10.0], 20.0);
        let (off, ov) = layer_offsets(&[&p1, &p0, &p2], &[t1, t0, t2], 2.0);
        assert_eq!(ov.len(), 2, "{ov:?}"); // 0–1 and 1–2 overlap by half; 0–2 touch only
        for o in &ov {
            assert!((o.area_cm2 - 200.0).abs() < 20.0, "{o:?}");
        }
        assert_eq!(off[1], [0.0, 0.0, 0.0]); // the top square stays
        assert!((off[0][2] - 2.0).abs() < 1e-9 && off[0][0] == 0.0);
        assert!((off[2][2] - 4.0).abs() < 1e-9);
    }

    #[test]
    fn panels_in_other_planes_or_facing_away_stay() {
        let (p0, t0) = square([0.0, 100.0, 10.0], 20.0);
        let (p1, t1) = square([0.0, 95.0, 14.0], 20.0); // 4 cm in front
        let (p2, t2) = square([40.0, 95.0, 10.0], 20.0); // beside, no overlap
        let (off, ov) = layer_offsets(&[&p0, &p1, &p2], &[t0, t1, t2], 2.0);
        assert!(ov.is_empty(), "{ov:?}");
        assert!(off.iter().all(|o| *o == [0.0; 3]));
    }
}
