//! What each measurement and landmark means and how it is found (for tables and docs).

/// (key, meaning and method) for every measurement, GarmentCode's keys first.
pub const MEASUREMENT_DOCS: [(&str, &str); 29] = [
    ("arm_length", "shoulder point to wrist point (right arm), surface geodesic by fast marching"),
    ("arm_pose_angle", "elevation of the right shoulder→wrist line below the horizontal"),
    ("armscye_depth", "right shoulder point to the right underarm point, straight line"),
    ("back_width", "back of the bust section behind the side seam, as a tape bridges it (convex hull, chord dropped)"),
    ("bum_points", "distance between the buttock apexes on the hip section"),
    ("bust", "convex-hull girth of the horizontal section through the bust, shifted within ±2 cm of the bust apexes' height to the largest girth"),
    ("bust_line", "right shoulder (in front of the shoulder point, below the neck base) down to the bust plane, along the sagittal section through the right bust point, convex (tape) path"),
    ("bust_points", "distance between the bust apexes on the bust section"),
    ("crotch_hip_diff", "height of the hip plane above the crotch"),
    ("head_l", "top of the head above the nape"),
    ("height", "bounding-box extent along y"),
    ("hip_back_width", "back of the hip section behind its side points, convex path, chord dropped"),
    ("hip_inclination", "angle of the right hip-side → waist-side line from the vertical (positive when the waist is inward)"),
    ("hips", "convex-hull girth of the horizontal section through the buttocks, shifted within ±2 cm of the buttock apexes' height to the largest girth"),
    ("hips_line", "height of the waist plane above the hip plane"),
    ("leg_circ", "thigh girth 1 cm below the crotch (lower while the thighs touch); the right leg by default (`leg_circ` rule)"),
    ("neck_w", "back half of the neck-base section from side to side, along the skin"),
    ("shoulder_incl", "slope of the right neck-side → shoulder-point line below the horizontal"),
    ("shoulder_w", "straight line between the two shoulder points"),
    ("underbust", "convex-hull girth at the fold under the breasts (the lowest point of the front profile under the bust, where the bust stands ≥ 1.5 cm in front of it), else 48.5 % of the way from waist to bust"),
    ("vert_bust_line", "height of the nape above the bust plane"),
    ("waist", "convex-hull girth of the horizontal section at the waist, shifted within ±2 cm of the hollow of the back to the smallest girth"),
    ("waist_back_width", "back of the waist section behind the side seam, convex path, chord dropped"),
    ("waist_line", "nape down the back midline to the waist plane, convex (tape) path over the hollow of the back"),
    ("waist_over_bust_line", "right shoulder over the bust down to the waist plane, sagittal section through the right bust point, convex path"),
    ("wrist", "thinnest section across the right forearm before the hand, planes across the local arm axis, convex-hull girth"),
    ("leg_circ_left", "left thigh girth, as leg_circ"),
    ("leg_circ_right", "right thigh girth, as leg_circ"),
    ("arm_pose_angle_left", "arm_pose_angle on the left arm"),
];

/// (landmark, how it is found). Every landmark is geometric: found on plane sections of the
/// mesh itself, none is transferred from a template.
pub const LANDMARK_DOCS: [(&str, &str); 22] = [
    ("crotch_point", "sweep down from the pelvis: the height where the trunk section splits into two leg loops (bisection to 0.1 mm); the point midway between the two legs there"),
    ("underarm_left", "sweep up from the pelvis: the height where the left arm's loop joins the trunk loop (bisection); the lowest surface point of the armpit on the vertical line through the gap, in the coronal plane through the arm's centre"),
    ("underarm_right", "as underarm_left"),
    ("shoulder_left", "the highest surface point on the vertical line through the left underarm point, in the same coronal plane"),
    ("shoulder_right", "as shoulder_left"),
    ("neck_left", "neck base: the knee of the trunk's width profile between the shoulders and the narrowest neck section (the point farthest from the chord, refined by a parabola); the side point is its silhouette (lateral-most) point"),
    ("neck_right", "as neck_left"),
    ("nape_of_neck", "the back midline point of the neck-base section"),
    ("bust_left", "bust section: the most prominent point of the left breast in the direction turned 12.5° outward from straight ahead (centre of the convex hull within 1 cm of the extreme)"),
    ("bust_right", "as bust_left"),
    ("bust_side_left", "where the bust section meets the side seam: the straight line from the underarm point to the hip side point"),
    ("bust_side_right", "as bust_side_left"),
    ("waist_side_left", "where the waist section meets the side seam"),
    ("waist_side_right", "as waist_side_left"),
    ("mid_waist_back", "back midline point of the waist section"),
    ("hips_side_left", "silhouette (lateral-most point of the convex hull) of the hip section"),
    ("hips_side_right", "as hips_side_left"),
    ("bum_left", "hip section: the most prominent point of the left buttock, 15° outward from straight back"),
    ("bum_right", "as bum_left"),
    ("wrist_left", "the highest point of the left wrist section"),
    ("wrist_right", "the highest point of the right wrist section"),
    ("head_top", "the highest vertex"),
];

/// What measurement or landmark `key` is and where it is taken, in a line (the empty string
/// for a key that is neither).
pub fn measurement_doc(key: &str) -> &'static str {
    MEASUREMENT_DOCS
        .iter()
        .find(|(k, _)| *k == key)
        .map(|(_, d)| *d)
        .unwrap_or("")
}
