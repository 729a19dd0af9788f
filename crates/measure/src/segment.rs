//! A body's parts found from its geometry, for bodies that come without a segmentation: the
//! measurement's landmarks cut the surface into trunk, head, arms, hands, legs and feet.
//!
//! - **arms**: the surface connected to each wrist through points below the underarms (in an
//!   A-pose the arm hangs free of the trunk below the armpit), and above the armpit, up to the
//!   shoulder point, what lies beyond the armpit's vertical line;
//! - **hands**: the part of an arm beyond the plane through the wrist across the arm's line
//!   (from the underarm to the wrist);
//! - **legs**: the rest below the crotch, left and right of the crotch point;
//! - **feet**: a leg's surface below its ankle, the thinnest section of the leg between 2 % and
//!   15 % of the body's height;
//! - **head**: above the neck base (head and neck, as the model's own labels);
//! - **trunk**: the rest.

use crate::measure::{measure_body, BodyMeasurements};
use crate::section::SectionIndex;
use crate::MeasureError;
use garmentgen_mesh::TriMesh;
use garmentgen_mesh::{dot, norm, scale, sub};

/// The parts, named as the body crate's `BodyPart` names them.
pub const SEGMENT_NAMES: [&str; 10] = [
    "trunk",
    "head",
    "left_arm",
    "right_arm",
    "left_hand",
    "right_hand",
    "left_leg",
    "right_leg",
    "left_foot",
    "right_foot",
];

/// Per vertex of `mesh` (metres, y up, an A-pose, any facing about y): the index of its part in
/// [`SEGMENT_NAMES`]. Fails where the body cannot be measured.
pub fn segment_body(mesh: &TriMesh) -> Result<Vec<u8>, MeasureError> {
    let m = measure_body(mesh)?;
    segment_measured(mesh, &m)
}

/// [`segment_body`] with the body's measurements already taken.
pub fn segment_measured(mesh: &TriMesh, m: &BodyMeasurements) -> Result<Vec<u8>, MeasureError> {
    let landmark = |k: &str| {
        m.landmark(k)
            .ok_or_else(|| MeasureError::Landmark(format!("no {k} to segment the body by")))
    };
    let plane = |k: &str| {
        m.planes
            .iter()
            .find(|p| p.0 == k)
            .map(|p| p.1)
            .ok_or_else(|| MeasureError::Landmark(format!("no {k} plane to segment the body by")))
    };
    let (sin, cos) = m.yaw_deg.to_radians().sin_cos();
    // x in the body's own frame: its left at +x
    let lateral = |p: [f64; 3]| cos * p[0] + sin * p[2];
    let crotch = landmark("crotch_point")?;
    let neck_y = plane("neck_base")?;
    let underarm = [landmark("underarm_left")?, landmark("underarm_right")?];
    let wrist = [landmark("wrist_left")?, landmark("wrist_right")?];
    let (lo, hi) = mesh.bounds();
    let height = hi[1] - lo[1];
    let neighbours = mesh.vertex_neighbours();
    let n = mesh.positions.len();
    let mut part = vec![0u8; n];
    for (i, p) in mesh.positions.iter().enumerate() {
        if p[1] > neck_y {
            part[i] = 1;
        } else if p[1] < crotch[1] {
            part[i] = if lateral(*p) > lateral(crotch) { 6 } else { 7 };
        }
    }
    // feet below each leg's ankle
    let index = SectionIndex::new(mesh);
    for (k, side) in [(8u8, 1.0f64), (9, -1.0)] {
        let leg = k - 2;
        let ankle = ankle_height(
            &index,
            lo[1],
            height,
            |x| side * (x - lateral(crotch)) > 0.0,
            &lateral,
        );
        for (i, p) in mesh.positions.iter().enumerate() {
            if part[i] == leg && p[1] < ankle {
                part[i] = k;
            }
        }
    }
    // arms and hands last: an arm may reach below the crotch
    let shoulder = [landmark("shoulder_left")?, landmark("shoulder_right")?];
    for (k, side) in [1.0f64, -1.0].into_iter().enumerate() {
        let (u, w) = (underarm[k], wrist[k]);
        let region = arm_below(mesh, &neighbours, w, u[1], |p| {
            (lateral(p) - lateral(crotch)).abs() < MIDLINE_M
        })
        .ok_or_else(|| {
            MeasureError::Landmark(format!(
                "the {} arm cannot be told from the trunk below the armpit",
                if k == 0 { "left" } else { "right" }
            ))
        })?;
        let axis = scale(sub(w, u), 1.0 / norm(sub(w, u)).max(1e-12));
        let (arm, hand) = (2 + k as u8, 4 + k as u8);
        for (i, p) in mesh.positions.iter().enumerate() {
            // below the armpit: the free arm; above it, up to the shoulder point: what lies
            // beyond the armpit's vertical line
            let beyond_armpit = side * (lateral(*p) - lateral(u)) > 0.0
                && p[1] >= u[1] - 0.01
                && p[1] <= shoulder[k][1];
            if region[i] || (beyond_armpit && part[i] == 0) {
                part[i] = if dot(sub(*p, w), axis) > 0.0 {
                    hand
                } else {
                    arm
                };
            }
        }
    }
    Ok(part)
}

/// A flood from an arm's region reaching this close to the midline has spilled into the trunk.
const MIDLINE_M: f64 = 0.02;

/// The surface connected to the vertex nearest `wrist` through vertices below a cut, the cut
/// 1 cm under the armpit and lowered in 1 cm steps (at most 10) while the region reaches the
/// trunk (`spilled`): in an A-pose the arm hangs free below the armpit.
fn arm_below(
    mesh: &TriMesh,
    neighbours: &[Vec<u32>],
    wrist: [f64; 3],
    armpit_y: f64,
    spilled: impl Fn([f64; 3]) -> bool,
) -> Option<Vec<bool>> {
    let n = mesh.positions.len();
    for step in 1..=10 {
        let cut = armpit_y - 0.01 * step as f64;
        let start = (0..n)
            .filter(|&v| mesh.positions[v][1] < cut)
            .min_by(|&a, &b| {
                norm(sub(mesh.positions[a], wrist)).total_cmp(&norm(sub(mesh.positions[b], wrist)))
            })?;
        let mut inside = vec![false; n];
        let mut stack = vec![start];
        inside[start] = true;
        let mut clear = true;
        while let Some(v) = stack.pop() {
            if spilled(mesh.positions[v]) {
                clear = false;
                break;
            }
            for &q in &neighbours[v] {
                let q = q as usize;
                if !inside[q] && mesh.positions[q][1] < cut {
                    inside[q] = true;
                    stack.push(q);
                }
            }
        }
        if clear {
            return Some(inside);
        }
    }
    None
}

/// The height of the thinnest closed section of one leg (`on_side` of its centroid's lateral
/// coordinate) between 2 % and 15 % of the body's height; the 8 % mark where none is found.
fn ankle_height(
    index: &SectionIndex,
    floor: f64,
    height: f64,
    on_side: impl Fn(f64) -> bool,
    lateral: &impl Fn([f64; 3]) -> f64,
) -> f64 {
    let mut best: Option<(f64, f64)> = None;
    let mut y = floor + 0.02 * height;
    while y < floor + 0.15 * height {
        for l in index.horizontal(y) {
            if l.closed && l.points.len() >= 3 && on_side(lateral(l.centroid())) {
                let g = l.length();
                if best.is_none_or(|b| g < b.1) {
                    best = Some((y, g));
                }
            }
        }
        y += 0.005;
    }
    best.map_or(floor + 0.08 * height, |b| b.0)
}
