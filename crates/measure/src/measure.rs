//! The measurement procedure: landmarks found geometrically on cross-section sweeps, then
//! every measurement GarmentCode's garment programs read.

use garmentgen_mesh::TriMesh;
use garmentgen_mesh::{norm, sub};

use crate::curve::{clip, crossings, horizontal_girth, parabola_vertex, partial_hull_length, xz};
use crate::frame::{body_frame, BodyFrame};
use crate::geodesic::{distances_from_point, vertex_faces};
use crate::hull::{area_centroid, contains, convex_hull};
use crate::section::{Loop, SectionIndex, Slabs};
use crate::MeasureError;

/// Step of the landmark sweeps (metres).
pub const SWEEP_STEP_M: f64 = 0.005;
/// Half-width of the window a girth plane is shifted within (metres).
pub const PLANE_SEARCH_M: f64 = 0.02;
/// The step of that shift (metres).
pub const PLANE_STEP_M: f64 = 0.005;
/// The bust level's front profile runs this many sweep steps above the underarms.
const BUST_PROFILE_ABOVE_UNDERARM: usize = 12;
/// The bust level reads the front profile within this distance of the midline (metres): the
/// breasts and the chest, never an arm joined to the trunk.
const BUST_BAND_M: f64 = 0.15;

/// GarmentCode's body keys, in the order of its YAML (sorted), with their unit.
pub const GARMENTCODE_KEYS: [(&str, Unit); 26] = [
    ("arm_length", Unit::Cm),
    ("arm_pose_angle", Unit::Deg),
    ("armscye_depth", Unit::Cm),
    ("back_width", Unit::Cm),
    ("bum_points", Unit::Cm),
    ("bust", Unit::Cm),
    ("bust_line", Unit::Cm),
    ("bust_points", Unit::Cm),
    ("crotch_hip_diff", Unit::Cm),
    ("head_l", Unit::Cm),
    ("height", Unit::Cm),
    ("hip_back_width", Unit::Cm),
    ("hip_inclination", Unit::Deg),
    ("hips", Unit::Cm),
    ("hips_line", Unit::Cm),
    ("leg_circ", Unit::Cm),
    ("neck_w", Unit::Cm),
    ("shoulder_incl", Unit::Deg),
    ("shoulder_w", Unit::Cm),
    ("underbust", Unit::Cm),
    ("vert_bust_line", Unit::Cm),
    ("waist", Unit::Cm),
    ("waist_back_width", Unit::Cm),
    ("waist_line", Unit::Cm),
    ("waist_over_bust_line", Unit::Cm),
    ("wrist", Unit::Cm),
];

/// Measurements we add to GarmentCode's set (not written to its YAML).
pub const EXTRA_KEYS: [(&str, Unit); 3] = [
    ("leg_circ_left", Unit::Cm),
    ("leg_circ_right", Unit::Cm),
    ("arm_pose_angle_left", Unit::Deg),
];

/// The unit of a measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Centimetres (lengths and girths).
    Cm,
    /// Degrees (the arms' pose angles).
    Deg,
}

impl Unit {
    /// The unit's name in tables and YAML ("cm", "deg").
    pub fn name(self) -> &'static str {
        match self {
            Unit::Cm => "cm",
            Unit::Deg => "deg",
        }
    }
}

/// The landmarks, in output order.
pub const LANDMARK_NAMES: [&str; 22] = [
    "crotch_point",
    "underarm_left",
    "underarm_right",
    "shoulder_left",
    "shoulder_right",
    "neck_left",
    "neck_right",
    "nape_of_neck",
    "bust_left",
    "bust_right",
    "bust_side_left",
    "bust_side_right",
    "waist_side_left",
    "waist_side_right",
    "mid_waist_back",
    "hips_side_left",
    "hips_side_right",
    "bum_left",
    "bum_right",
    "wrist_left",
    "wrist_right",
    "head_top",
];

/// Measurements of one body: values in cm and degrees, landmarks in the input mesh's frame
/// (metres).
#[derive(Clone, Debug)]
pub struct BodyMeasurements {
    /// Each measurement by its key (GARMENTCODE_KEYS, then EXTRA_KEYS), in cm or degrees.
    pub values: Vec<(&'static str, f64)>,
    /// Each landmark by its name (LANDMARK_NAMES), in the input mesh's frame (m).
    pub landmarks: Vec<(&'static str, [f64; 3])>,
    /// Heights (m, input frame) of the planes of the girths: waist, bust, underbust, hips, thigh.
    pub planes: Vec<(&'static str, f64)>,
    /// Yaw (degrees) that turned the body to face +z.
    pub yaw_deg: f64,
    /// The trunk's girth (height m, girth cm) at every sweep step from the underbust plane up
    /// to the top of the bust's search range (1 cm under the underarms): where the chest is
    /// widest, against the bust taken at the bust apex.
    pub chest_profile: Vec<(f64, f64)>,
}

impl BodyMeasurements {
    /// The measurement `key` (None: no such key).
    pub fn get(&self, key: &str) -> Option<f64> {
        self.values.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }
    /// The landmark `key` (None: no such landmark).
    pub fn landmark(&self, key: &str) -> Option<[f64; 3]> {
        self.landmarks
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| *v)
    }

    /// GarmentCode's body YAML: a `body:` map sorted by key, 6 significant digits.
    pub fn garmentcode_yaml(&self, comment: &str) -> String {
        let mut out = String::new();
        for line in comment.lines() {
            out.push_str(&format!("# {line}\n"));
        }
        out.push_str("body:\n");
        for (key, _) in GARMENTCODE_KEYS {
            let v = self.get(key).unwrap_or(-1.0);
            out.push_str(&format!("  {key}: {}\n", six_significant(v)));
        }
        out
    }
}

fn six_significant(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let digits = 6 - 1 - v.abs().log10().floor() as i32;
    let s = format!("{:.*}", digits.max(0) as usize, v);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The body in its canonical frame, with what the sweeps found so far.
struct Body<'a> {
    index: SectionIndex<'a>,
    /// Vertical axis of the trunk: (x, z) of the pelvis section's centroid.
    axis: [f64; 2],
    /// x-extent of the pelvis section.
    pelvis_x: (f64, f64),
}

impl Body<'_> {
    /// Closed loops at height y.
    fn loops(&self, y: f64) -> Vec<Loop> {
        self.index
            .horizontal(y)
            .into_iter()
            .filter(|l| l.closed && l.points.len() >= 3)
            .collect()
    }

    /// The trunk loop at height y: the largest closed loop around the trunk axis.
    fn trunk(&self, y: f64) -> Option<Loop> {
        trunk_of(self.loops(y), self.axis)
    }

    fn trunk_or_err(&self, y: f64, what: &str) -> Result<Loop, MeasureError> {
        let all = self.index.horizontal(y);
        if let Some(open) = all.iter().find(|l| !l.closed && l.points.len() > 2) {
            let c = open.centroid();
            if (c[0] - self.axis[0]).abs() < 0.3 {
                return Err(MeasureError::Section(format!(
                    "the {what} section at y = {y:.3} m is open: the mesh has a hole there"
                )));
            }
        }
        self.trunk(y).ok_or_else(|| {
            MeasureError::Section(format!(
                "no closed trunk section at the {what} (y = {y:.3} m)"
            ))
        })
    }

    /// An error when the section at y has an open loop over the trunk: a hole in the mesh.
    fn check_closed(&self, y: f64) -> Result<(), MeasureError> {
        let (a, b) = self.pelvis_x;
        let margin = 0.1 * (b - a);
        for l in self.index.horizontal(y) {
            let c = l.centroid();
            if !l.closed && l.points.len() > 2 && c[0] > a - margin && c[0] < b + margin {
                return Err(MeasureError::Section(format!(
                    "the section at y = {y:.3} m is open near (x {:.3}, z {:.3}): the mesh has a hole there",
                    c[0], c[2]
                )));
            }
        }
        Ok(())
    }

    /// Trunk-sized loops inside the pelvis span at y (the legs below the crotch).
    fn leg_loops(&self, y: f64) -> Vec<Loop> {
        let (a, b) = self.pelvis_x;
        let margin = 0.1 * (b - a);
        self.loops(y)
            .into_iter()
            .filter(|l| {
                let c = l.centroid();
                c[0] > a - margin && c[0] < b + margin && l.length() > 0.1
            })
            .collect()
    }
}

fn trunk_of(loops: Vec<Loop>, axis: [f64; 2]) -> Option<Loop> {
    loops
        .into_iter()
        .filter(|l| contains(&xz(l), axis))
        .max_by(|a, b| a.length().total_cmp(&b.length()))
}

fn x_extent(l: &Loop) -> (f64, f64) {
    l.points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[0]), b.max(p[0]))
        })
}

/// Bisection between `a` and `b` on a predicate that differs at the two ends, to 0.1 mm.
/// Returns (a point where the predicate holds, a point where it does not), 0.1 mm apart.
fn bisect(a: f64, b: f64, pred: impl Fn(f64) -> bool) -> (f64, f64) {
    let (mut t, mut f) = if pred(a) { (a, b) } else { (b, a) };
    for _ in 0..40 {
        if (t - f).abs() < 1e-4 {
            break;
        }
        let m = 0.5 * (t + f);
        if pred(m) {
            t = m;
        } else {
            f = m;
        }
    }
    (t, f)
}

/// Closest pair of points between two loops (by brute force over their points).
fn closest_pair(a: &Loop, b: &Loop) -> ([f64; 3], [f64; 3]) {
    let mut best = (f64::INFINITY, a.points[0], b.points[0]);
    for p in &a.points {
        for q in &b.points {
            let d = norm(sub(*p, *q));
            if d < best.0 {
                best = (d, *p, *q);
            }
        }
    }
    (best.1, best.2)
}

fn mid(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        (a[0] + b[0]) / 2.0,
        (a[1] + b[1]) / 2.0,
        (a[2] + b[2]) / 2.0,
    ]
}

/// asin(n . unit(v)) in degrees.
fn inclination_deg(n: [f64; 3], v: [f64; 3]) -> f64 {
    let l = norm(v);
    let d = (n[0] * v[0] + n[1] * v[1] + n[2] * v[2]) / l;
    d.clamp(-1.0, 1.0).asin().to_degrees()
}

/// Which side of the body: left is +x.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Side {
    Left,
    Right,
}

impl Side {
    fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

/// Result of a shifted-plane girth search.
struct Girth {
    y: f64,
    loop_: Loop,
    value: f64,
}

/// Shifts a horizontal plane from `start` within +-PLANE_SEARCH_M in PLANE_STEP_M steps and
/// keeps the position with the largest (maximum) or smallest girth; a position must be strictly
/// better to replace the best so far, starting from the unshifted plane. The plane stays within
/// `bounds` (so that a bust plane never reaches the arms).
fn search_girth(
    body: &Body,
    start: f64,
    bounds: (f64, f64),
    maximum: bool,
    what: &str,
) -> Result<Girth, MeasureError> {
    let start = start.clamp(bounds.0, bounds.1);
    let l = body.trunk_or_err(start, what)?;
    let mut best = Girth {
        y: start,
        value: horizontal_girth(&l),
        loop_: l,
    };
    let steps = (PLANE_SEARCH_M / PLANE_STEP_M).round() as i32;
    for k in -steps..=steps {
        if k == 0 {
            continue;
        }
        let y = start + k as f64 * PLANE_STEP_M;
        if y < bounds.0 || y > bounds.1 {
            continue;
        }
        let Some(l) = body.trunk(y) else { continue };
        let g = horizontal_girth(&l);
        if (maximum && g > best.value) || (!maximum && g < best.value) {
            best = Girth {
                y,
                value: g,
                loop_: l,
            };
        }
    }
    Ok(best)
}

/// Centre of the part of the convex hull of `points` (x, z) that comes within `delta` of its
/// extreme in the direction `dir`: a support point that stays put when the hull has a flat
/// stretch there.
fn hull_cap(points: &[[f64; 2]], dir: [f64; 2], delta: f64) -> Option<[f64; 2]> {
    let h = convex_hull(points);
    let k = h.len();
    if k == 0 {
        return None;
    }
    let f = |p: [f64; 2]| p[0] * dir[0] + p[1] * dir[1];
    let peak = h.iter().map(|p| f(*p)).fold(f64::NEG_INFINITY, f64::max);
    let cut = peak - delta;
    let (mut w, mut acc) = (0.0, [0.0, 0.0]);
    for i in 0..k {
        let (mut p, mut q) = (h[i], h[(i + 1) % k]);
        let (fp, fq) = (f(p), f(q));
        if fp < cut && fq < cut {
            continue;
        }
        // clip the edge to its part above the cut
        if fp < cut {
            let t = (cut - fp) / (fq - fp);
            p = [p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])];
        } else if fq < cut {
            let t = (cut - fq) / (fp - fq);
            q = [q[0] + t * (p[0] - q[0]), q[1] + t * (p[1] - q[1])];
        }
        let len = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
        w += len;
        acc[0] += len * 0.5 * (p[0] + q[0]);
        acc[1] += len * 0.5 * (p[1] + q[1]);
    }
    if w == 0.0 {
        return h.iter().copied().max_by(|a, b| f(*a).total_cmp(&f(*b)));
    }
    Some([acc[0] / w, acc[1] / w])
}

/// Side points of a horizontal trunk loop: its silhouette seen from the front, that is the
/// lateral-most points of its hull (the centre of the hull within 3 mm of the extreme x), put
/// back on the loop at that depth.
fn side_points(l: &Loop, what: &str) -> Result<([f64; 3], [f64; 3]), MeasureError> {
    let pts = xz(l);
    let side = |sign: f64| -> Option<[f64; 3]> {
        let c = hull_cap(&pts, [sign, 0.0], 0.003)?;
        crossings(l, 2, c[1])
            .into_iter()
            .max_by(|a, b| (sign * a[0]).total_cmp(&(sign * b[0])))
    };
    match (side(1.0), side(-1.0)) {
        (Some(a), Some(b)) if a[0] > b[0] => Ok((a, b)),
        _ => Err(MeasureError::Landmark(format!(
            "no side points on the {what} section"
        ))),
    }
}

/// Arm angles (below the horizontal) the procedure accepts as an A-pose.
pub const ARM_ANGLE_RANGE_DEG: (f64, f64) = (15.0, 75.0);

/// The smallest concave corner of the front profile that counts as the fold under the breasts
/// (metres: second difference over +-FOLD_CORNER_SAMPLES sweep steps).
pub const FOLD_CORNER_M: f64 = 0.005;
/// Samples either side of a level for the local minimum (2: +-1 cm) ...
const FOLD_WINDOW_SAMPLES: usize = 2;
/// ... and for the corner's second difference (3: +-1.5 cm).
const FOLD_CORNER_SAMPLES: usize = 3;

/// The fold under the breasts on a front profile `(y, z)` sampled downward from just under the
/// bust apex: the sharpest concave corner, where the breast's steep underside meets the
/// abdomen (whether that rises again below, a true fold, or goes on receding), when its second
/// difference reaches FOLD_CORNER_M; else the first local minimum from the top, refined by a
/// parabola over +-2 cm. None when the profile has neither (a flat chest). The lowest point of
/// the range is never the answer by itself: on an abdomen that recedes down to the waist it is
/// the waist's.
fn fold_under_bust(profile: &[(f64, f64)]) -> Option<f64> {
    let h = FOLD_CORNER_SAMPLES;
    // (height, second difference) of every level with samples either side
    let corners: Vec<(f64, f64)> = (h..profile.len().saturating_sub(h))
        .map(|i| {
            let c = profile[i - h].1 + profile[i + h].1 - 2.0 * profile[i].1;
            (profile[i].0, c)
        })
        .collect();
    let sharpest = (0..corners.len())
        .filter(|&k| corners[k].1 >= FOLD_CORNER_M)
        .max_by(|&a, &b| corners[a].1.total_cmp(&corners[b].1));
    if let Some(k) = sharpest {
        // the corner's own peak, refined over its neighbours
        let window = &corners[k.saturating_sub(2)..(k + 3).min(corners.len())];
        return Some(parabola_vertex(window, true).unwrap_or(corners[k].0));
    }
    let w = FOLD_WINDOW_SAMPLES;
    let i = (w..profile.len().saturating_sub(w))
        .find(|&i| (i - w..=i + w).all(|j| j == i || profile[j].1 > profile[i].1))?;
    let window: Vec<(f64, f64)> = profile
        .iter()
        .copied()
        .filter(|s| (s.0 - profile[i].0).abs() <= 0.02 + 1e-9)
        .collect();
    Some(parabola_vertex(&window, false).unwrap_or(profile[i].0))
}

/// Where the underbust lies between waist and bust when there is no fold under the breasts:
/// the ratio on GarmentCode's template (mean_all: underbust ring 1.1707 m between the waist
/// plane 1.1005 m and the bust plane 1.2453 m).
pub const UNDERBUST_FRACTION: f64 = 0.485;
/// A fold under the breasts counts when the bust stands this far in front of it (metres).
pub const FOLD_PROMINENCE_M: f64 = 0.01;

/// Breasts point this far outward from straight ahead, buttocks from straight back (degrees).
pub const BUST_OUTWARD_DEG: f64 = 12.5;
/// Buttocks point this far outward from straight back (degrees).
pub const BUM_OUTWARD_DEG: f64 = 15.0;
/// Depth of the cap whose centre is the apex (metres).
pub const APEX_CAP_M: f64 = 0.01;

/// The apex of a breast (front) or a buttock (back) on a horizontal trunk loop: the most
/// prominent point of that side's hull in the direction turned BUST_OUTWARD_DEG or BUM_OUTWARD_DEG
/// outward from straight front or back (the centre of the hull within 3 mm of the extreme), put back on the
/// loop.
fn apex(l: &Loop, x_mid: f64, side: Side, front: bool) -> Option<[f64; 3]> {
    let s = if front { 1.0 } else { -1.0 };
    let (sa, ca) = if front {
        BUST_OUTWARD_DEG
    } else {
        BUM_OUTWARD_DEG
    }
    .to_radians()
    .sin_cos();
    let pts: Vec<[f64; 2]> = l
        .points
        .iter()
        .filter(|p| (p[0] - x_mid) * side.sign() > 0.0)
        .map(|p| [p[0], p[2]])
        .collect();
    let c = hull_cap(&pts, [side.sign() * sa, s * ca], APEX_CAP_M)?;
    let y = l.points.first()?[1];
    // back onto the loop along the apex direction
    let d = [side.sign() * sa, s * ca];
    let normal = [-d[1], 0.0, d[0]];
    crate::curve::plane_crossings(l, [c[0], y, c[1]], normal)
        .into_iter()
        .max_by(|a, b| (a[0] * d[0] + a[2] * d[1]).total_cmp(&(b[0] * d[0] + b[2] * d[1])))
}

/// Back part of a horizontal trunk loop behind the coronal line through its side points,
/// measured as a tape would: the convex hull of the back, without the chord.
fn back_width(l: &Loop, left: [f64; 3], right: [f64; 3]) -> f64 {
    // keep the half-space behind the line right->left (normal = unit(right-left) x Y ~ -Z)
    let d = sub(right, left);
    let normal = [-d[2], 0.0, d[0]]; // (d x y): (dy*0 - dz*1, dz*0 - dx*0, dx*1 - dy*0)
    let pieces = clip(&l.points, true, left, normal);
    let pts: Vec<[f64; 2]> = pieces.iter().flatten().map(|p| [p[0], p[2]]).collect();
    // in (x, z) the hull is counter-clockwise; keep edges whose outward normal faces back or
    // sideways (dropping the front chord)
    partial_hull_length(&pts, [0.0, -1.0], -0.4)
}

/// Which thigh `leg_circ` reports.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegCircRule {
    /// The right thigh, as in GarmentCodeData's shipped body files.
    #[default]
    Right,
    /// The thinner thigh (GarmentMeasurements' current rule).
    Min,
    /// The thicker thigh (a garment must fit the larger one).
    Max,
}

impl LegCircRule {
    /// The rule named `s` ("right", "min", "max"; None for any other name).
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "right" => Some(Self::Right),
            "min" => Some(Self::Min),
            "max" => Some(Self::Max),
            _ => None,
        }
    }
}

/// Options of the measurement procedure.
#[derive(Clone, Copy, Debug, Default)]
pub struct MeasureOptions {
    /// Which thigh `leg_circ` is taken on.
    pub leg_circ: LegCircRule,
}

/// The measurement procedure with default options. `mesh` in metres, y up; any topology;
/// A-pose.
pub fn measure_body(input: &TriMesh) -> Result<BodyMeasurements, MeasureError> {
    measure_body_with(input, &MeasureOptions::default())
}

/// The measurement procedure.
pub fn measure_body_with(
    input: &TriMesh,
    options: &MeasureOptions,
) -> Result<BodyMeasurements, MeasureError> {
    let input_index = SectionIndex::new(input);
    let frame = body_frame(&input_index)?;
    let mesh = TriMesh::new(
        input
            .positions
            .iter()
            .map(|p| frame.to_canonical(*p))
            .collect(),
        input.faces.clone(),
    );
    let (body, extent) = body_axis(&mesh, input_index.neighbours().to_vec())?;
    let joints = joints(&body, &extent)?;
    let neck = neck_base(&body, joints.shoulder_y(), extent.height)?;
    let trunk = trunk_girths(&body, &joints)?;
    let thighs = thighs(&body, joints.crotch_y)?;
    let lines = vertical_lines(&body, &joints, &neck, &trunk)?;
    let arms = arms(&body, &mesh, &joints, &extent)?;
    let found = Found {
        extent: &extent,
        joints: &joints,
        neck: &neck,
        trunk: &trunk,
        thighs: &thighs,
        lines: &lines,
        arms: &arms,
    };
    let values = found.values(options);
    check_values(&values)?;
    Ok(BodyMeasurements {
        values,
        landmarks: found.landmarks(&frame),
        planes: found.planes(),
        yaw_deg: frame.yaw.to_degrees(),
        chest_profile: trunk.chest_profile,
    })
}

/// The body's vertical extent in its canonical frame (m).
struct Extent {
    /// The lowest point's height.
    y0: f64,
    /// The highest point's height.
    top_y: f64,
    /// The highest vertex.
    head_top: [f64; 3],
    height: f64,
    /// The height of the reference section the trunk axis comes from (55 % of the height).
    y_ref: f64,
}

/// The body of `mesh` (canonical frame, `neighbours` its faces' neighbours) with its trunk axis,
/// from the largest closed section at 55 % of the height, and its extent.
fn body_axis(
    mesh: &TriMesh,
    neighbours: Vec<[u32; 3]>,
) -> Result<(Body<'_>, Extent), MeasureError> {
    let (lo, hi) = mesh.bounds();
    let height = hi[1] - lo[1];
    let y0 = lo[1];
    let index = SectionIndex::with_neighbours(mesh, neighbours);
    let y_ref = y0 + 0.55 * height;
    let reference = index
        .horizontal(y_ref)
        .into_iter()
        .filter(|l| l.closed)
        .max_by(|a, b| horizontal_girth(a).total_cmp(&horizontal_girth(b)))
        .ok_or_else(|| MeasureError::Section(format!("no closed section at y = {y_ref:.3} m")))?;
    let hull = convex_hull(&xz(&reference));
    let (_, c) = area_centroid(&hull);
    let body = Body {
        index,
        axis: c,
        pelvis_x: x_extent(&reference),
    };
    let head_top = mesh
        .positions
        .iter()
        .copied()
        .max_by(|a, b| a[1].total_cmp(&b[1]))
        .ok_or_else(|| MeasureError::NotABody("no vertices".into()))?;
    let extent = Extent {
        y0,
        top_y: hi[1],
        head_top,
        height,
        y_ref,
    };
    Ok((body, extent))
}

/// Where the legs and the arms join the trunk.
struct Joints {
    crotch_y: f64,
    crotch_point: [f64; 3],
    /// Left, right.
    underarm: [[f64; 3]; 2],
    /// A point on each arm just below the armpit, and the height of that cut.
    arm_seed: [([f64; 3], f64); 2],
    shoulder: [[f64; 3]; 2],
    /// The lower underarm.
    underarm_y: f64,
}

impl Joints {
    /// The higher shoulder point's height.
    fn shoulder_y(&self) -> f64 {
        self.shoulder[0][1].max(self.shoulder[1][1])
    }
}

/// The crotch (where the two leg loops merge into the trunk) and the underarms (where each arm
/// loop joins the trunk loop); an error when the arms join too low for an A-pose.
fn joints(body: &Body, e: &Extent) -> Result<Joints, MeasureError> {
    let step = SWEEP_STEP_M;
    let (crotch_y, crotch_point) = crotch(body, e.y_ref, e.y0, e.height, step)?;
    let joins = [
        arm_join(body, Side::Left, e.y_ref, e.y0, e.height, step)?,
        arm_join(body, Side::Right, e.y_ref, e.y0, e.height, step)?,
    ];
    let underarm = joins.map(|j| j.underarm);
    let underarm_y = underarm[0][1].min(underarm[1][1]);
    if underarm_y - crotch_y < 0.2 * e.height {
        return Err(MeasureError::Pose(format!(
            "the arms join the trunk {:.3} m above the crotch: arms down or touching the trunk, not an A-pose",
            underarm_y - crotch_y
        )));
    }
    Ok(Joints {
        crotch_y,
        crotch_point,
        underarm,
        arm_seed: joins.map(|j| j.seed),
        shoulder: joins.map(|j| j.shoulder),
        underarm_y,
    })
}

/// The neck width: the back of the neck-base loop from side to side.
fn neck_width(neck: &NeckBase) -> f64 {
    let d = sub(neck.right, neck.left);
    let normal = [-d[2], 0.0, d[0]];
    clip(&neck.loop_.points, true, neck.left, normal)
        .iter()
        .map(|piece| piece.windows(2).map(|w| norm(sub(w[1], w[0]))).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The three girth planes of the trunk, from the apexes of the bust and the buttocks.
struct GirthPlanes {
    hips: Girth,
    bust: Girth,
    waist: Girth,
    /// The right bust apex (the cap's centroid), where the underbust search starts.
    bust_apex_right: [f64; 3],
}

/// Hips and bust: the largest girth searched from the buttock and bust apexes (the centroid of
/// the cap within 5 mm of the most prominent point); the waist: the smallest, searched from
/// the hollow of the back. `levels` are the trunk's sections from the crotch to the underarms.
fn girth_planes(
    body: &Body,
    j: &Joints,
    levels: &[(f64, Loop)],
) -> Result<GirthPlanes, MeasureError> {
    let (crotch_y, underarm_y) = (j.crotch_y, j.underarm_y);
    let span = underarm_y - crotch_y;
    let cap =
        |range: (f64, f64), side: Side, front: bool| apex_cap(body, levels, range, side, front);
    // the bust level: the first local maximum of the front profile below the underarms
    let bust_level = bust_level(body, levels, crotch_y, underarm_y, span, SWEEP_STEP_M);
    let bust_range = (bust_level - 0.03, bust_level + 0.03);
    let bum_range = (crotch_y + 0.02, crotch_y + 0.45 * span);
    let apexes = (
        cap(bust_range, Side::Left, true),
        cap(bust_range, Side::Right, true),
        cap(bum_range, Side::Left, false),
        cap(bum_range, Side::Right, false),
    );
    let (Some(bust_l), Some(bust_r), Some(bum_l), Some(bum_r)) = apexes else {
        return Err(MeasureError::Landmark(
            "no bust or buttock apex found".into(),
        ));
    };
    let hips = search_girth(
        body,
        0.5 * (bum_l[1] + bum_r[1]),
        (crotch_y + 0.02, underarm_y - 0.1 * span),
        true,
        "hips",
    )?;
    let bust = search_girth(
        body,
        0.5 * (bust_l[1] + bust_r[1]),
        (hips.y + 0.1 * span, underarm_y - 0.01),
        true,
        "bust",
    )?;
    // back midline profile: z of the back where the trunk crosses the midline
    let back_z = |l: &Loop| -> Option<f64> {
        crossings(l, 0, body.axis[0])
            .into_iter()
            .map(|p| p[2])
            .min_by(|a, b| a.total_cmp(b))
    };
    let lumbar = profile_extremum(levels, (hips.y + 0.05, bust.y - 0.03), &back_z, true)
        .ok_or_else(|| {
            MeasureError::Landmark("no hollow of the back between hips and bust".into())
        })?;
    let waist = search_girth(body, lumbar, (hips.y + 0.03, bust.y - 0.03), false, "waist")?;
    Ok(GirthPlanes {
        hips,
        bust,
        waist,
        bust_apex_right: bust_r,
    })
}

/// What the trunk's sections give: its girths with their points and side points, the
/// underbust, and the chest's girths between the underbust and the underarms.
struct TrunkGirths {
    hips: Girth,
    bust: Girth,
    waist: Girth,
    underbust_y: f64,
    /// m.
    underbust: f64,
    /// Left, right.
    bust_points: [[f64; 3]; 2],
    bum_points: [[f64; 3]; 2],
    hip_sides: ([f64; 3], [f64; 3]),
    waist_sides: ([f64; 3], [f64; 3]),
    bust_sides: ([f64; 3], [f64; 3]),
    mid_waist_back: [f64; 3],
    /// (height m, girth cm) every sweep step from the underbust to 1 cm under the underarms.
    chest_profile: Vec<(f64, f64)>,
}

/// The trunk's girths between the crotch and the underarms, their landmarks, and the underbust
/// (where the front profile under the bust stops falling: the fold under the breasts; flat
/// chests fall back to the midpoint of bust and waist).
fn trunk_girths(body: &Body, j: &Joints) -> Result<TrunkGirths, MeasureError> {
    let levels = trunk_levels(body, j.crotch_y, j.underarm_y, SWEEP_STEP_M)?;
    let span = j.underarm_y - j.crotch_y;
    let GirthPlanes {
        hips,
        bust,
        waist,
        bust_apex_right,
    } = girth_planes(body, j, &levels)?;
    // side points: the silhouette seen from the front
    let hip_sides = side_points(&hips.loop_, "hips")?;
    // the side seam (balance line) runs straight from each underarm point to the hip's side point
    let seam = |l: &Loop, y: f64, what: &str| side_seam(l, y, j.underarm, hip_sides, what);
    let waist_sides = seam(&waist.loop_, waist.y, "waist")?;
    let bust_sides = seam(&bust.loop_, bust.y, "bust")?;
    let mid_waist_back = crossings(&waist.loop_, 0, body.axis[0])
        .into_iter()
        .min_by(|a, b| a[2].total_cmp(&b[2]))
        .ok_or_else(|| MeasureError::Landmark("the waist does not cross the midline".into()))?;
    let x_mid = body.axis[0];
    let points = (
        apex(&bust.loop_, x_mid, Side::Left, true),
        apex(&bust.loop_, x_mid, Side::Right, true),
        apex(&hips.loop_, x_mid, Side::Left, false),
        apex(&hips.loop_, x_mid, Side::Right, false),
    );
    let (Some(bl), Some(br), Some(ml), Some(mr)) = points else {
        return Err(MeasureError::Landmark(
            "no bust or buttock point on the bust or hip section".into(),
        ));
    };
    let (bust_points, bum_points) = ([bl, br], [ml, mr]);
    let underbust_y = underbust_level(
        body,
        &levels,
        bust_points[1][0],
        waist.y,
        bust.y,
        bust_apex_right[1],
        span,
    );
    let chest_profile: Vec<(f64, f64)> = levels
        .iter()
        .filter(|(y, _)| *y >= underbust_y && *y <= j.underarm_y - 0.01)
        .map(|(y, l)| (*y, 100.0 * horizontal_girth(l)))
        .collect();
    let underbust = horizontal_girth(&body.trunk_or_err(underbust_y, "underbust")?);
    // a chest that stands out less than the trunk widens below it (a heavy soft body whose
    // belly begins at the fold under a soft chest): the girth at the apex is below the girth at
    // the fold, which no bust is. Its fullest part lies elsewhere between the fold and the
    // underarms: the bust is the largest girth there (the plane, its points and side points
    // with it; the waist and the underbust stay where they were found)
    let (bust, bust_points, bust_sides) = match fullest_chest(
        body,
        &chest_profile,
        bust.value,
        underbust,
        underbust_y,
        j.underarm,
        hip_sides,
    )? {
        Some(c) => (c.girth, c.points, c.sides),
        None => (bust, bust_points, bust_sides),
    };
    Ok(TrunkGirths {
        hips,
        bust,
        waist,
        underbust_y,
        underbust,
        bust_points,
        bum_points,
        hip_sides,
        waist_sides,
        bust_sides,
        mid_waist_back,
        chest_profile,
    })
}

/// The thighs: the right and left leg loops' girths (m) and their height.
struct Thighs {
    y: f64,
    left: f64,
    right: f64,
}

/// The leg loops 1 cm below the crotch, lower while they touch; an error when they do not
/// separate within 10 cm.
fn thighs(body: &Body, crotch_y: f64) -> Result<Thighs, MeasureError> {
    let mut y = crotch_y - 0.01;
    loop {
        let legs = body.leg_loops(y);
        let by_x = |a: &&Loop, b: &&Loop| a.centroid()[0].total_cmp(&b.centroid()[0]);
        if let (Some(left), Some(right), true) = (
            legs.iter().max_by(by_x),
            legs.iter().min_by(by_x),
            legs.len() >= 2,
        ) {
            return Ok(Thighs {
                y,
                left: horizontal_girth(left),
                right: horizontal_girth(right),
            });
        }
        y -= SWEEP_STEP_M;
        if y < crotch_y - 0.1 {
            return Err(MeasureError::Landmark(
                "the thighs do not separate within 10 cm below the crotch".into(),
            ));
        }
    }
}

/// The vertical curves over the body (m).
struct VerticalLines {
    /// From the nape down the back to the waist.
    waist_line: f64,
    /// From the right shoulder over the right bust point to the bust plane.
    bust_line: f64,
    /// The same, on to the waist plane.
    waist_over_bust_line: f64,
}

fn vertical_lines(
    body: &Body,
    j: &Joints,
    neck: &NeckBase,
    t: &TrunkGirths,
) -> Result<VerticalLines, MeasureError> {
    let waist_line = waist_line_length(body, neck.nape, t.mid_waist_back, t.waist_sides.1[2])?;
    // bust_line and waist_over_bust_line: the sagittal plane through the right bust point
    let over_bust = |y_bottom: f64, dominant: [f64; 2], min_cos: f64| {
        over_bust_length(
            body,
            t.bust_points[1],
            j.shoulder[1],
            neck.y,
            y_bottom,
            dominant,
            min_cos,
        )
    };
    Ok(VerticalLines {
        waist_line,
        bust_line: over_bust(t.bust.y, [1.0, 1.0], 0.0)?,
        waist_over_bust_line: over_bust(t.waist.y, [1.0, 0.5], -0.4)?,
    })
}

/// The wrists (the thinnest section across each forearm, before the hand widens) and the arm
/// length (m): the surface geodesic from the right shoulder to the right wrist.
struct Arms {
    left: Wrist,
    right: Wrist,
    length: f64,
}

fn arms(body: &Body, mesh: &TriMesh, j: &Joints, e: &Extent) -> Result<Arms, MeasureError> {
    let vf = vertex_faces(mesh);
    let neighbours = mesh.vertex_neighbours();
    let arm_start = |k: usize, side: Side| ArmStart {
        shoulder: j.shoulder[k],
        seed: j.arm_seed[k],
        side,
        lowest_y: j.crotch_y - 0.15 * e.height,
    };
    let wrist_of = |k: usize, side: Side| {
        wrist(
            body,
            mesh,
            &neighbours,
            &vf,
            arm_start(k, side),
            SWEEP_STEP_M,
        )
    };
    let (left, right) = (wrist_of(0, Side::Left)?, wrist_of(1, Side::Right)?);
    let length = geodesic_arm_length(mesh, &vf, j.shoulder[1], right.landmark, right.face)?;
    Ok(Arms {
        left,
        right,
        length,
    })
}

/// Everything the measurement procedure found on a body, in its canonical frame.
struct Found<'a> {
    extent: &'a Extent,
    joints: &'a Joints,
    neck: &'a NeckBase,
    trunk: &'a TrunkGirths,
    thighs: &'a Thighs,
    lines: &'a VerticalLines,
    arms: &'a Arms,
}

impl Found<'_> {
    /// The measurements (cm and degrees), GarmentCode's in its order, then the extras.
    fn values(&self, options: &MeasureOptions) -> Vec<(&'static str, f64)> {
        let (j, t, n) = (self.joints, self.trunk, self.neck);
        let (shoulder, underarm) = (j.shoulder, j.underarm);
        let (wrist_l, wrist_r) = (self.arms.left.landmark, self.arms.right.landmark);
        let (leg_circ_l, leg_circ_r) = (self.thighs.left, self.thighs.right);
        let cm = 100.0;
        vec![
            ("arm_length", self.arms.length * cm),
            (
                "arm_pose_angle",
                inclination_deg([0.0, -1.0, 0.0], sub(wrist_r, shoulder[1])),
            ),
            ("armscye_depth", norm(sub(shoulder[1], underarm[1])) * cm),
            (
                "back_width",
                back_width(&t.bust.loop_, t.bust_sides.0, t.bust_sides.1) * cm,
            ),
            (
                "bum_points",
                norm(sub(t.bum_points[0], t.bum_points[1])) * cm,
            ),
            ("bust", t.bust.value * cm),
            ("bust_line", self.lines.bust_line * cm),
            (
                "bust_points",
                norm(sub(t.bust_points[0], t.bust_points[1])) * cm,
            ),
            ("crotch_hip_diff", (t.hips.y - j.crotch_y).abs() * cm),
            ("head_l", (self.extent.top_y - n.nape[1]) * cm),
            ("height", self.extent.height * cm),
            (
                "hip_back_width",
                back_width(&t.hips.loop_, t.hip_sides.0, t.hip_sides.1) * cm,
            ),
            (
                "hip_inclination",
                inclination_deg([1.0, 0.0, 0.0], sub(t.waist_sides.1, t.hip_sides.1)),
            ),
            ("hips", t.hips.value * cm),
            ("hips_line", (t.waist.y - t.hips.y).abs() * cm),
            (
                "leg_circ",
                match options.leg_circ {
                    LegCircRule::Right => leg_circ_r,
                    LegCircRule::Min => leg_circ_r.min(leg_circ_l),
                    LegCircRule::Max => leg_circ_r.max(leg_circ_l),
                } * cm,
            ),
            ("neck_w", neck_width(n) * cm),
            (
                "shoulder_incl",
                inclination_deg([0.0, -1.0, 0.0], sub(shoulder[1], n.right)),
            ),
            ("shoulder_w", norm(sub(shoulder[0], shoulder[1])) * cm),
            ("underbust", t.underbust * cm),
            ("vert_bust_line", (n.nape[1] - t.bust.y).abs() * cm),
            ("waist", t.waist.value * cm),
            (
                "waist_back_width",
                back_width(&t.waist.loop_, t.waist_sides.0, t.waist_sides.1) * cm,
            ),
            ("waist_line", self.lines.waist_line * cm),
            ("waist_over_bust_line", self.lines.waist_over_bust_line * cm),
            ("wrist", self.arms.right.girth * cm),
            ("leg_circ_left", leg_circ_l * cm),
            ("leg_circ_right", leg_circ_r * cm),
            (
                "arm_pose_angle_left",
                inclination_deg([0.0, -1.0, 0.0], sub(wrist_l, shoulder[0])),
            ),
        ]
    }

    /// The landmarks, in the input's frame (`frame` turns them back).
    fn landmarks(&self, frame: &BodyFrame) -> Vec<(&'static str, [f64; 3])> {
        let (j, t, n) = (self.joints, self.trunk, self.neck);
        let back = |p: [f64; 3]| frame.to_input(p);
        vec![
            ("crotch_point", back(j.crotch_point)),
            ("underarm_left", back(j.underarm[0])),
            ("underarm_right", back(j.underarm[1])),
            ("shoulder_left", back(j.shoulder[0])),
            ("shoulder_right", back(j.shoulder[1])),
            ("neck_left", back(n.left)),
            ("neck_right", back(n.right)),
            ("nape_of_neck", back(n.nape)),
            ("bust_left", back(t.bust_points[0])),
            ("bust_right", back(t.bust_points[1])),
            ("bust_side_left", back(t.bust_sides.0)),
            ("bust_side_right", back(t.bust_sides.1)),
            ("waist_side_left", back(t.waist_sides.0)),
            ("waist_side_right", back(t.waist_sides.1)),
            ("mid_waist_back", back(t.mid_waist_back)),
            ("hips_side_left", back(t.hip_sides.0)),
            ("hips_side_right", back(t.hip_sides.1)),
            ("bum_left", back(t.bum_points[0])),
            ("bum_right", back(t.bum_points[1])),
            ("wrist_left", back(self.arms.left.landmark)),
            ("wrist_right", back(self.arms.right.landmark)),
            ("head_top", back(self.extent.head_top)),
        ]
    }

    /// The heights (m, canonical frame) of the girths' planes.
    fn planes(&self) -> Vec<(&'static str, f64)> {
        let t = self.trunk;
        vec![
            ("waist", t.waist.y),
            ("bust", t.bust.y),
            ("underbust", t.underbust_y),
            ("hips", t.hips.y),
            ("thigh", self.thighs.y),
            ("neck_base", self.neck.y),
        ]
    }
}

/// The trunk's sections every `step` from the crotch to the underarms, with their heights; an
/// error when there are fewer than ten.
fn trunk_levels(
    body: &Body,
    crotch_y: f64,
    underarm_y: f64,
    step: f64,
) -> Result<Vec<(f64, Loop)>, MeasureError> {
    let mut levels: Vec<(f64, Loop)> = Vec::new();
    let mut y = crotch_y + step;
    while y < underarm_y - 1e-3 {
        if let Some(l) = body.trunk(y) {
            levels.push((y, l));
        }
        y += step;
    }
    if levels.len() < 10 {
        return Err(MeasureError::Landmark(
            "too little trunk between crotch and underarms".into(),
        ));
    }
    Ok(levels)
}

/// The height of a profile's extremum over a height range of the trunk's `levels`, `f` the
/// profile's value of a section (its maximum, or its minimum), refined by a parabola over +-2
/// cm.
fn profile_extremum(
    levels: &[(f64, Loop)],
    range: (f64, f64),
    f: &dyn Fn(&Loop) -> Option<f64>,
    maximum: bool,
) -> Option<f64> {
    let samples: Vec<(f64, f64)> = levels
        .iter()
        .filter(|(y, _)| *y >= range.0 && *y <= range.1)
        .filter_map(|(y, l)| f(l).map(|v| (*y, v)))
        .collect();
    let best = samples.iter().copied().max_by(|a, b| {
        if maximum {
            a.1.total_cmp(&b.1)
        } else {
            b.1.total_cmp(&a.1)
        }
    })?;
    let window: Vec<(f64, f64)> = samples
        .iter()
        .copied()
        .filter(|s| (s.0 - best.0).abs() <= 0.02 + 1e-9)
        .collect();
    Some(parabola_vertex(&window, maximum).unwrap_or(best.0))
}

/// A bust (`front`) or buttock apex on `side`: the centroid of the cap of the trunk's `levels`
/// within the height `range` that lies within 5 mm of the most prominent point.
fn apex_cap(
    body: &Body,
    levels: &[(f64, Loop)],
    range: (f64, f64),
    side: Side,
    front: bool,
) -> Option<[f64; 3]> {
    let s = if front { 1.0 } else { -1.0 };
    let on_side = |p: &[f64; 3]| (p[0] - body.axis[0]) * side.sign() > 0.0;
    let sel: Vec<&(f64, Loop)> = levels
        .iter()
        .filter(|(y, _)| *y >= range.0 && *y <= range.1)
        .collect();
    let peak = sel
        .iter()
        .flat_map(|(_, l)| l.points.iter())
        .filter(|p| on_side(p))
        .map(|p| s * p[2])
        .fold(f64::NEG_INFINITY, f64::max);
    let (mut w, mut acc) = (0.0, [0.0; 3]);
    for (_, l) in sel {
        let n = l.points.len();
        for i in 0..n {
            let (p, q) = (l.points[i], l.points[(i + 1) % n]);
            let m = mid(p, q);
            if on_side(&m) && s * m[2] >= peak - 0.005 {
                let len = norm(sub(q, p));
                w += len;
                for k in 0..3 {
                    acc[k] += len * m[k];
                }
            }
        }
    }
    (w > 0.0).then(|| [acc[0] / w, acc[1] / w, acc[2] / w])
}

/// The bust level: the first local maximum of the front profile below the underarms, in the
/// upper quarter of the trunk (a flat chest has none there: then 11 % of the underarm-crotch
/// `span` below the underarms). The profile runs on above the underarms (a peak close under
/// them, where a heavy body's arms join its trunk, still has samples on both sides) and reads
/// the chest only: within BUST_BAND_M of the midline, where an arm never is.
fn bust_level(
    body: &Body,
    levels: &[(f64, Loop)],
    crotch_y: f64,
    underarm_y: f64,
    span: f64,
    step: f64,
) -> f64 {
    let above: Vec<(f64, Loop)> = (1..=BUST_PROFILE_ABOVE_UNDERARM)
        .rev()
        .filter_map(|k| {
            let y = underarm_y + k as f64 * step;
            body.trunk(y).map(|l| (y, l))
        })
        .collect();
    let front: Vec<(f64, f64)> = above
        .iter()
        .chain(levels.iter().rev())
        .filter(|(y, _)| *y > crotch_y + 0.75 * span)
        .map(|(y, l)| {
            (
                *y,
                l.points
                    .iter()
                    .filter(|p| p[0] < body.axis[0] && p[0] > body.axis[0] - BUST_BAND_M)
                    .map(|p| p[2])
                    .fold(f64::NEG_INFINITY, f64::max),
            )
        })
        .collect();
    let w = 3;
    (w..front.len().saturating_sub(w))
        .filter(|&i| front[i].0 < underarm_y && front[i].1.is_finite())
        .find(|&i| (i - w..=i + w).all(|j| j == i || front[j].1 < front[i].1))
        .map(|i| front[i].0)
        .unwrap_or(underarm_y - 0.11 * span)
}

/// The side points of section `l` at height `y` on the side seam (the balance line), which
/// runs straight from each `underarm` point to the hips' side point (`hip_sides`, left then
/// right); an error naming `what` when the section does not reach it.
fn side_seam(
    l: &Loop,
    y: f64,
    underarm: [[f64; 3]; 2],
    hip_sides: ([f64; 3], [f64; 3]),
    what: &str,
) -> Result<([f64; 3], [f64; 3]), MeasureError> {
    let at = |u: [f64; 3], h: [f64; 3], sign: f64| -> Option<[f64; 3]> {
        let t = ((y - h[1]) / (u[1] - h[1])).clamp(0.0, 1.0);
        let z = h[2] + t * (u[2] - h[2]);
        crossings(l, 2, z)
            .into_iter()
            .max_by(|a, b| (sign * a[0]).total_cmp(&(sign * b[0])))
    };
    match (
        at(underarm[0], hip_sides.0, 1.0),
        at(underarm[1], hip_sides.1, -1.0),
    ) {
        (Some(a), Some(b)) if a[0] > b[0] => Ok((a, b)),
        _ => Err(MeasureError::Landmark(format!(
            "the {what} section does not reach the side seam"
        ))),
    }
}

/// The bust of a chest that stands out less than the trunk widens below it: its girth plane,
/// its bust points and its side points.
struct FullestChest {
    girth: Girth,
    points: [[f64; 3]; 2],
    sides: ([f64; 3], [f64; 3]),
}

/// A heavy soft body whose belly begins at the fold under a soft chest has a girth at the bust
/// apex (`bust_girth`) below the girth at the fold (`underbust`), which no bust has. Its
/// fullest part lies elsewhere between the fold (`underbust_y`) and the underarms: the largest
/// girth there, searched from the widest section of the `chest_profile` (height m, girth cm).
/// None when the bust is not below the underbust.
fn fullest_chest(
    body: &Body,
    chest_profile: &[(f64, f64)],
    bust_girth: f64,
    underbust: f64,
    underbust_y: f64,
    underarm: [[f64; 3]; 2],
    hip_sides: ([f64; 3], [f64; 3]),
) -> Result<Option<FullestChest>, MeasureError> {
    let underarm_y = underarm[0][1].min(underarm[1][1]);
    let Some(&(widest_y, _)) = chest_profile
        .iter()
        .filter(|_| bust_girth < underbust)
        .max_by(|a, b| a.1.total_cmp(&b.1))
    else {
        return Ok(None);
    };
    let fullest = search_girth(
        body,
        widest_y,
        (underbust_y + PLANE_STEP_M, underarm_y - 0.01),
        true,
        "bust",
    )?;
    let points = [
        apex(&fullest.loop_, body.axis[0], Side::Left, true),
        apex(&fullest.loop_, body.axis[0], Side::Right, true),
    ];
    let [Some(left), Some(right)] = points else {
        return Err(MeasureError::Landmark(
            "no bust point on the fullest chest section".into(),
        ));
    };
    let sides = side_seam(&fullest.loop_, fullest.y, underarm, hip_sides, "bust")?;
    Ok(Some(FullestChest {
        girth: fullest,
        points: [left, right],
        sides,
    }))
}

/// The crotch: where the two leg loops merge into the trunk, searched down from `y_ref` in
/// `step` steps (no lower than a quarter of the `height` above `y0`); its height and point.
fn crotch(
    body: &Body,
    y_ref: f64,
    y0: f64,
    height: f64,
    step: f64,
) -> Result<(f64, [f64; 3]), MeasureError> {
    let mut y = y_ref;
    let crotch_y = loop {
        if y < y0 + 0.25 * height {
            return Err(MeasureError::Landmark(
                "the legs never separate below the pelvis: no crotch (legs touching?)".into(),
            ));
        }
        body.check_closed(y)?;
        if body.leg_loops(y).len() >= 2 {
            break bisect(y, y + step, |h| body.leg_loops(h).len() >= 2);
        }
        y -= step;
    };
    let (legs_apart, legs_joined) = crotch_y;
    let crotch_y = 0.5 * (legs_apart + legs_joined);
    let legs = body.leg_loops(legs_apart);
    let (a, b) = closest_pair(&legs[0], &legs[1]);
    let m = mid(a, b);
    Ok((crotch_y, [m[0], crotch_y, m[2]]))
}

/// The neck base: its height, its loop, its side points and the nape (its back midline
/// point).
struct NeckBase {
    y: f64,
    loop_: Loop,
    left: [f64; 3],
    right: [f64; 3],
    nape: [f64; 3],
}

/// The neck base: where the narrowing of the trunk above the shoulders (`shoulder_y`) turns
/// into the neck, the knee of the width profile over the tenth of the `height` above them.
fn neck_base(body: &Body, shoulder_y: f64, height: f64) -> Result<NeckBase, MeasureError> {
    let mut widths: Vec<(f64, f64, Loop)> = Vec::new();
    let mut y = shoulder_y;
    while y < shoulder_y + 0.1 * height {
        if let Some(l) = body.trunk(y) {
            let (a, b) = x_extent(&l);
            widths.push((y, b - a, l));
        }
        y += 0.002;
    }
    let narrowest = widths
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .map(|(i, _)| i)
        .ok_or_else(|| MeasureError::Landmark("no neck above the shoulders".into()))?;
    // knee of the width profile: the point farthest from the chord shoulder -> narrowest
    let (ya, wa) = (widths[0].0, widths[0].1);
    let (yb, wb) = (widths[narrowest].0, widths[narrowest].1);
    let chord = ((yb - ya).powi(2) + (wb - wa).powi(2)).sqrt().max(1e-9);
    let dist =
        |k: usize| ((widths[k].0 - ya) * (wb - wa) - (widths[k].1 - wa) * (yb - ya)).abs() / chord;
    let knee = (0..=narrowest)
        .max_by(|&i, &j| dist(i).total_cmp(&dist(j)))
        .unwrap_or(0);
    // between the samples: the vertex of a parabola through the distances within +-6 mm
    let window: Vec<(f64, f64)> = (0..=narrowest)
        .filter(|&k| (widths[k].0 - widths[knee].0).abs() <= 0.006 + 1e-9)
        .map(|k| (widths[k].0, dist(k)))
        .collect();
    let neck_y = parabola_vertex(&window, true).unwrap_or(widths[knee].0);
    let neck_loop = body.trunk(neck_y).unwrap_or_else(|| widths[knee].2.clone());
    let (neck_left, neck_right) = side_points(&neck_loop, "neck base")?;
    let nape = crossings(&neck_loop, 0, body.axis[0])
        .into_iter()
        .min_by(|a, b| a[2].total_cmp(&b[2]))
        .ok_or_else(|| {
            MeasureError::Landmark("the neck section does not cross the midline".into())
        })?;
    Ok(NeckBase {
        y: neck_y,
        loop_: neck_loop,
        left: neck_left,
        right: neck_right,
        nape,
    })
}

/// The arm's length: the surface geodesic from the `shoulder` point to the `wrist` landmark on
/// face `wrist_face`; an error when the surface does not connect them.
fn geodesic_arm_length(
    mesh: &TriMesh,
    vf: &[Vec<u32>],
    shoulder: [f64; 3],
    wrist: [f64; 3],
    wrist_face: u32,
) -> Result<f64, MeasureError> {
    let sf = nearest_face(mesh, vf, shoulder);
    let d = distances_from_point(mesh, vf, sf, shoulder, Some(wrist_face));
    let length = mesh.faces[wrist_face as usize]
        .iter()
        .map(|&v| d[v as usize] + norm(sub(mesh.positions[v as usize], wrist)))
        .fold(f64::INFINITY, f64::min);
    if !length.is_finite() {
        return Err(MeasureError::Landmark(
            "the wrist is not connected to the shoulder on the surface".into(),
        ));
    }
    Ok(length)
}

/// The measurements are an A-pose's (the arm angles within ARM_ANGLE_RANGE_DEG) and finite.
fn check_values(values: &[(&'static str, f64)]) -> Result<(), MeasureError> {
    for (k, v) in values {
        if k.starts_with("arm_pose_angle")
            && !(ARM_ANGLE_RANGE_DEG.0..=ARM_ANGLE_RANGE_DEG.1).contains(v)
        {
            return Err(MeasureError::Pose(format!(
                "{k} is {v:.1} degrees; an A-pose has the arms {:.0}-{:.0} degrees below the horizontal",
                ARM_ANGLE_RANGE_DEG.0, ARM_ANGLE_RANGE_DEG.1
            )));
        }
    }
    if let Some((k, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
        return Err(MeasureError::Landmark(format!("{k} came out as {v}")));
    }
    Ok(())
}

/// The body's section in the sagittal plane at `x`.
fn sagittal(body: &Body, x: f64) -> Vec<Loop> {
    body.index.plane([x, 0.0, 0.0], [1.0, 0.0, 0.0])
}

/// waist_line: from the nape to the back waist (`mid_waist_back`) down the back midline,
/// bridging the hollow, behind the side line at z = `side_z` (m).
fn waist_line_length(
    body: &Body,
    nape: [f64; 3],
    mid_waist_back: [f64; 3],
    side_z: f64,
) -> Result<f64, MeasureError> {
    let loops = sagittal(body, body.axis[0]);
    let l = loops
        .iter()
        .filter(|l| l.closed)
        .max_by(|a, b| a.length().total_cmp(&b.length()))
        .ok_or_else(|| MeasureError::Section("no closed midline section".into()))?;
    let mut pts: Vec<[f64; 3]> = Vec::new();
    for piece in clip(&l.points, true, nape, [0.0, -1.0, 0.0]) {
        for p2 in clip(&piece, false, mid_waist_back, [0.0, 1.0, 0.0]) {
            // the back only: behind the side line
            for p3 in clip(&p2, false, [0.0, 0.0, side_z], [0.0, 0.0, -1.0]) {
                pts.extend(p3);
            }
        }
    }
    // (z, y) plane: counter-clockwise hull; keep edges facing back (-z)
    let q: Vec<[f64; 2]> = pts.iter().map(|p| [p[2], p[1]]).collect();
    Ok(partial_hull_length(&q, [-1.0, 0.0], 0.0))
}

/// A curve over the bust (bust_line, waist_over_bust_line): the sagittal section through the
/// right bust point, in front of the right shoulder point, from the neck base (`neck_y`) down
/// to `y_bottom`, its convex hull's edges facing `dominant` within `min_cos`.
fn over_bust_length(
    body: &Body,
    bust_point: [f64; 3],
    shoulder: [f64; 3],
    neck_y: f64,
    y_bottom: f64,
    dominant: [f64; 2],
    min_cos: f64,
) -> Result<f64, MeasureError> {
    let loops = sagittal(body, bust_point[0]);
    let l = loops
        .iter()
        .filter(|l| {
            l.closed
                && contains(
                    &l.points.iter().map(|p| [p[2], p[1]]).collect::<Vec<_>>(),
                    [bust_point[2] - 0.02, bust_point[1]],
                )
        })
        .max_by(|a, b| a.length().total_cmp(&b.length()))
        .ok_or_else(|| MeasureError::Section("no closed section through the bust point".into()))?;
    let mut pts: Vec<[f64; 3]> = Vec::new();
    for piece in clip(&l.points, true, [0.0, y_bottom, 0.0], [0.0, 1.0, 0.0]) {
        // in front of the shoulder point, below the neck base
        for p2 in clip(&piece, false, shoulder, [0.0, 0.0, 1.0]) {
            for p3 in clip(&p2, false, [0.0, neck_y, 0.0], [0.0, -1.0, 0.0]) {
                pts.extend(p3);
            }
        }
    }
    let q: Vec<[f64; 2]> = pts.iter().map(|p| [p[2], p[1]]).collect();
    Ok(partial_hull_length(&q, dominant, min_cos))
}

/// The underbust level: where the front profile under the bust stops falling (the fold under
/// the breasts), read through the bust point's x (`bust_x`) over the trunk's `levels` between
/// the waist (`waist_y`) and the right bust apex (`apex_y`); a chest whose fold stands out less
/// than FOLD_PROMINENCE_M (a flat chest) falls back to UNDERBUST_FRACTION of the way from the
/// waist to the bust plane (`bust_y`). `span`: underarm height less crotch height.
fn underbust_level(
    body: &Body,
    levels: &[(f64, Loop)],
    bust_x: f64,
    waist_y: f64,
    bust_y: f64,
    apex_y: f64,
    span: f64,
) -> f64 {
    // front profile through the right bust point
    let front_z = |l: &Loop| -> Option<f64> {
        crossings(l, 0, bust_x)
            .into_iter()
            .map(|p| p[2])
            .max_by(|a, b| a.total_cmp(b))
    };
    let proportional = waist_y + UNDERBUST_FRACTION * (bust_y - waist_y);
    // the profile downward from under the bust apex: the fold is where the breast's
    // underside ends, a local minimum or, when the abdomen goes on receding below it, the
    // sharpest concave corner (the lowest point of the range would be the waist's)
    let range = ((waist_y + 0.01).max(bust_y - 0.25 * span), apex_y - 0.01);
    let profile: Vec<(f64, f64)> = levels
        .iter()
        .rev()
        .filter(|(y, _)| *y >= range.0 && *y <= range.1)
        .filter_map(|(y, l)| front_z(l).map(|z| (*y, z)))
        .collect();
    let fold = fold_under_bust(&profile);
    // how far the breast stands in front of the fold: the profile's highest point above it
    // (the bust point's own height can lie above the profile's apex)
    let prominence = fold.and_then(|y| {
        let at_fold = body.trunk(y).as_ref().and_then(front_z)?;
        let at_apex = body
            .trunk(apex_y)
            .as_ref()
            .and_then(front_z)
            .into_iter()
            .chain(
                levels
                    .iter()
                    .filter(|(ly, _)| *ly > y && *ly <= bust_y + 0.02)
                    .filter_map(|(_, l)| front_z(l)),
            )
            .fold(f64::NEG_INFINITY, f64::max);
        Some(at_apex - at_fold)
    });
    match (fold, prominence) {
        (Some(y), Some(p)) if p >= FOLD_PROMINENCE_M => y,
        _ => proportional,
    }
}

/// The loop of arm `side` at height `y`: the longest loop beside the trunk on that side.
fn arm_loop(body: &Body, y: f64, side: Side) -> Option<Loop> {
    let loops = body.loops(y);
    let trunk = trunk_of(loops.clone(), body.axis)?;
    let (tx0, tx1) = x_extent(&trunk);
    loops
        .into_iter()
        .filter(|l| {
            let cx = l.centroid()[0];
            match side {
                Side::Left => cx > tx1,
                Side::Right => cx < tx0,
            }
        })
        .max_by(|a, b| a.length().total_cmp(&b.length()))
}

/// Where an arm joins the trunk: the underarm point (the vault of the armpit), a point on the
/// arm just below the armpit with the height of that cut, and the shoulder point above the
/// side of the chest wall.
#[derive(Clone, Copy)]
struct ArmJoin {
    underarm: [f64; 3],
    seed: ([f64; 3], f64),
    shoulder: [f64; 3],
}

/// Where arm `side` joins the trunk, searched upwards from `y_ref` in `step` steps on a body of
/// `height` whose lowest point is at `y0`; an error when no arm is separate from the trunk
/// below the shoulder (not an A-pose) or the arm is raised to the shoulder.
fn arm_join(
    body: &Body,
    side: Side,
    y_ref: f64,
    y0: f64,
    height: f64,
    step: f64,
) -> Result<ArmJoin, MeasureError> {
    let mut y = y_ref;
    let mut seen = false;
    let found = loop {
        if y > y0 + 0.92 * height {
            break None;
        }
        body.check_closed(y)?;
        let present = arm_loop(body, y, side).is_some();
        if present {
            seen = true;
        } else if seen {
            break Some(bisect(y - step, y, |h| arm_loop(body, h, side).is_some()));
        }
        y += step;
    };
    let Some(yu) = found else {
        return Err(MeasureError::Pose(format!(
            "no {} arm separate from the trunk below the shoulder: not an A-pose",
            if side == Side::Left { "left" } else { "right" }
        )));
    };
    let (below, above) = yu;
    let yu = 0.5 * (below + above);
    let arm = arm_loop(body, below, side)
        .ok_or_else(|| MeasureError::Landmark("the arm vanished below the armpit".into()))?;
    let seed = (arm.points[0], below);
    let trunk = body
        .trunk(below)
        .ok_or_else(|| MeasureError::Landmark("no trunk section below the armpit".into()))?;
    let (a, b) = closest_pair(&trunk, &arm);
    let x_u = 0.5 * (a[0] + b[0]);
    // the coronal plane through the arm's axis
    let z_arm = arm.centroid()[2];
    let coronal = body.index.plane([0.0, 0.0, z_arm], [0.0, 0.0, 1.0]);
    let mut up: Vec<[f64; 3]> = coronal
        .iter()
        .flat_map(|l| crossings(l, 0, x_u))
        .filter(|p| p[1] > yu - 0.005)
        .collect();
    up.sort_by(|p, q| p[1].total_cmp(&q[1]));
    let vault = up
        .first()
        .copied()
        .filter(|p| p[1] < yu + 0.05)
        .unwrap_or([x_u, yu, z_arm]);
    // the shoulder point: the top of the shoulder above the side of the chest wall just
    // below the armpit (not above the gap, whose width follows the arm's angle)
    let (tx0, tx1) = x_extent(&trunk);
    let x_side = if side == Side::Left { tx1 } else { tx0 };
    let top = coronal
        .iter()
        .flat_map(|l| crossings(l, 0, x_side))
        .filter(|p| p[1] > vault[1] + 0.01 && p[1] < yu + 0.25 * height)
        .max_by(|a, b| a[1].total_cmp(&b[1]));
    let shoulder = top.ok_or_else(|| {
        MeasureError::Pose(
            "no shoulder surface above the underarm: the arm is raised to the shoulder (T-pose?)"
                .into(),
        )
    })?;
    Ok(ArmJoin {
        underarm: vault,
        seed,
        shoulder,
    })
}

/// The girth of a section `l` across direction `dir`: the perimeter of its convex hull in the
/// section plane.
fn girth_across(l: &Loop, dir: [f64; 3]) -> f64 {
    let u = if dir[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let e1 = garmentgen_mesh::cross(dir, u);
    let e1 = garmentgen_mesh::scale(e1, 1.0 / norm(e1));
    let e2 = garmentgen_mesh::cross(dir, e1);
    let pts: Vec<[f64; 2]> = l
        .points
        .iter()
        .map(|p| [garmentgen_mesh::dot(*p, e1), garmentgen_mesh::dot(*p, e2)])
        .collect();
    crate::hull::perimeter(&convex_hull(&pts))
}

/// One arm as the wrist search needs it: its shoulder point, a point on it just below the armpit
/// with the height of that cut, its side, and the height below which an arm region that reaches
/// there touches the rest of the body (a hand on the thigh).
struct ArmStart {
    shoulder: [f64; 3],
    seed: ([f64; 3], f64),
    side: Side,
    lowest_y: f64,
}

/// A wrist: its girth (m), its landmark (the highest point of the wrist loop), and the face
/// under the landmark (for the arm's geodesic).
struct Wrist {
    girth: f64,
    landmark: [f64; 3],
    face: u32,
}

/// The wrist of `arm`: the thinnest section across the forearm, before the hand widens, first
/// along the shoulder-to-fingertip line in `step` steps, then across the forearm's own axis.
fn wrist(
    body: &Body,
    mesh: &TriMesh,
    neighbours: &[Vec<u32>],
    vf: &[Vec<u32>],
    arm: ArmStart,
    step: f64,
) -> Result<Wrist, MeasureError> {
    let s = arm.shoulder;
    // the arm: the part of the surface below the armpit cut that holds the arm's loop
    let (seed_point, cut) = arm.seed;
    let in_arm = arm_region(mesh, neighbours, seed_point, cut);
    if in_arm
        .iter()
        .zip(&mesh.positions)
        .any(|(&a, p)| a && p[1] < arm.lowest_y)
    {
        return Err(MeasureError::Pose(format!(
            "the {} arm touches the rest of the body below the armpit (hand on the thigh?)",
            if arm.side == Side::Left {
                "left"
            } else {
                "right"
            }
        )));
    }
    let tip = *mesh
        .positions
        .iter()
        .zip(&in_arm)
        .filter(|(_, &a)| a)
        .map(|(p, _)| p)
        .max_by(|a, b| norm(sub(**a, s)).total_cmp(&norm(sub(**b, s))))
        .ok_or_else(|| MeasureError::Landmark("no arm".into()))?;
    let reach = norm(sub(tip, s));
    let mut dir = sub(tip, s);
    dir = [dir[0] / reach, dir[1] / reach, dir[2] / reach];
    // the arm's faces binned along the arm, for each direction the sections take
    let arm_faces: Vec<u32> = (0..mesh.faces.len() as u32)
        .filter(|&f| mesh.faces[f as usize].iter().any(|&v| in_arm[v as usize]))
        .collect();
    let slabs_along = |d: [f64; 3]| Slabs::new(mesh, arm_faces.iter().copied(), d, 0.005);
    let along_dir = slabs_along(dir);
    let section_at = |t: f64, slabs: &Slabs, dir: [f64; 3], origin: [f64; 3]| -> Option<Loop> {
        let c = [
            origin[0] + t * dir[0],
            origin[1] + t * dir[1],
            origin[2] + t * dir[2],
        ];
        body.index
            .plane_in(slabs, c)
            .into_iter()
            .filter(|l| l.closed)
            .min_by(|a, b| norm(sub(a.centroid(), c)).total_cmp(&norm(sub(b.centroid(), c))))
            .filter(|l| norm(sub(l.centroid(), c)) < 0.06)
    };
    // coarse: along the shoulder-fingertip line; the wrist is the thinnest section between
    // the forearm and the widest section of the hand
    let mut profile: Vec<(f64, f64)> = Vec::new();
    let mut t = 0.4 * reach;
    while t < 0.97 * reach {
        if let Some(l) = section_at(t, &along_dir, dir, s) {
            profile.push((t, girth_across(&l, dir)));
        }
        t += step;
    }
    let hand = profile
        .iter()
        .filter(|p| p.0 > 0.7 * reach)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|p| p.0)
        .ok_or_else(|| MeasureError::Landmark("no hand sections".into()))?;
    let (t0, _) = profile
        .iter()
        .filter(|p| p.0 > 0.45 * reach && p.0 < hand)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .copied()
        .ok_or_else(|| MeasureError::Landmark("no forearm sections".into()))?;
    // refine the axis with the forearm's section centroids 4-10 cm above the wrist
    let a = section_at(t0 - 0.10, &along_dir, dir, s).map(|l| l.centroid());
    let b = section_at(t0 - 0.04, &along_dir, dir, s).map(|l| l.centroid());
    let (origin, dir2) = match (a, b) {
        (Some(a), Some(b)) => {
            let d = sub(b, a);
            let l = norm(d);
            (b, [d[0] / l, d[1] / l, d[2] / l])
        }
        _ => (
            [
                s[0] + (t0 - 0.04) * dir[0],
                s[1] + (t0 - 0.04) * dir[1],
                s[2] + (t0 - 0.04) * dir[2],
            ],
            dir,
        ),
    };
    let along_dir2 = slabs_along(dir2);
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let mut t = 0.0;
    while t < 0.09 {
        if let Some(l) = section_at(t, &along_dir2, dir2, origin) {
            samples.push((t, girth_across(&l, dir2)));
        }
        t += 0.0025;
    }
    let &(t_min, _) = samples
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .ok_or_else(|| MeasureError::Landmark("no wrist section".into()))?;
    // the thinnest place between the samples: vertex of a parabola through +-1 cm
    let window: Vec<(f64, f64)> = samples
        .iter()
        .copied()
        .filter(|s| (s.0 - t_min).abs() <= 0.01 + 1e-9)
        .collect();
    let t_wrist = parabola_vertex(&window, false).unwrap_or(t_min);
    let l = section_at(t_wrist, &along_dir2, dir2, origin)
        .ok_or_else(|| MeasureError::Landmark("no wrist section".into()))?;
    let g = girth_across(&l, dir2);
    // the wrist landmark: the point of the wrist loop on the back of the hand side, highest
    let top = *l
        .points
        .iter()
        .max_by(|a, b| a[1].total_cmp(&b[1]))
        .unwrap();
    // face under the landmark for the geodesic
    let face = nearest_face(mesh, vf, top);
    Ok(Wrist {
        girth: g,
        landmark: top,
        face,
    })
}

/// Vertices connected to the vertex nearest `seed` through vertices below the height `cut`.
fn arm_region(mesh: &TriMesh, neighbours: &[Vec<u32>], seed: [f64; 3], cut: f64) -> Vec<bool> {
    let n = mesh.positions.len();
    let start = (0..n)
        .filter(|&v| mesh.positions[v][1] < cut)
        .min_by(|&a, &b| {
            norm(sub(mesh.positions[a], seed)).total_cmp(&norm(sub(mesh.positions[b], seed)))
        });
    let mut inside = vec![false; n];
    let Some(start) = start else { return inside };
    let mut stack = vec![start as u32];
    inside[start] = true;
    while let Some(v) = stack.pop() {
        for &u in &neighbours[v as usize] {
            if !inside[u as usize] && mesh.positions[u as usize][1] < cut {
                inside[u as usize] = true;
                stack.push(u);
            }
        }
    }
    inside
}

/// The face nearest to a point (by its closest vertex's faces).
fn nearest_face(mesh: &TriMesh, vf: &[Vec<u32>], p: [f64; 3]) -> u32 {
    let v = (0..mesh.positions.len())
        .min_by(|&a, &b| {
            norm(sub(mesh.positions[a], p)).total_cmp(&norm(sub(mesh.positions[b], p)))
        })
        .unwrap_or(0);
    vf[v].first().copied().unwrap_or(0)
}
