//! The body frame: which way is up, front and left, and whether the mesh can be measured.

use crate::curve::xz;
use crate::hull::{area_centroid, convex_hull};
use crate::section::SectionIndex;
use crate::MeasureError;

/// Plausible standing heights in metres (up to the tallest recorded adult, 2.72 m); anything
/// else is taken for a unit mistake.
pub const HEIGHT_RANGE_M: (f64, f64) = (0.9, 2.75);

/// A rotation about the vertical axis that turns the body to face +z with its left at +x.
#[derive(Clone, Copy, Debug)]
pub struct BodyFrame {
    /// Rotation angle about +y, radians: canonical = R(yaw) * input.
    pub yaw: f64,
}

impl BodyFrame {
    /// A point of the input mesh in the canonical frame (facing +z).
    pub fn to_canonical(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.yaw.sin_cos();
        [c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]]
    }
    /// A point of the canonical frame back in the input mesh's frame.
    pub fn to_input(&self, p: [f64; 3]) -> [f64; 3] {
        let (s, c) = self.yaw.sin_cos();
        [c * p[0] - s * p[2], p[1], s * p[0] + c * p[2]]
    }
}

/// Checks units and orientation and finds the yaw that makes the pelvis section's long
/// principal axis the x axis and the feet point to +z.
pub fn body_frame(index: &SectionIndex) -> Result<BodyFrame, MeasureError> {
    let mesh = index.mesh();
    if mesh.positions.len() < 100 || mesh.faces.len() < 100 {
        return Err(MeasureError::NotABody(format!(
            "only {} vertices and {} faces",
            mesh.positions.len(),
            mesh.faces.len()
        )));
    }
    if let Some(p) = mesh
        .positions
        .iter()
        .find(|p| !p.iter().all(|c| c.is_finite()))
    {
        return Err(MeasureError::NotABody(format!(
            "vertex with a non-finite coordinate {p:?}"
        )));
    }
    let (lo, hi) = mesh.bounds();
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let height = ext[1];
    if height < HEIGHT_RANGE_M.0 || height > HEIGHT_RANGE_M.1 {
        let hint = if (HEIGHT_RANGE_M.0 * 100.0..=HEIGHT_RANGE_M.1 * 100.0).contains(&height) {
            " (centimetres? bodies must be in metres)"
        } else if (HEIGHT_RANGE_M.0 * 1000.0..=HEIGHT_RANGE_M.1 * 1000.0).contains(&height) {
            " (millimetres? bodies must be in metres)"
        } else {
            ""
        };
        return Err(MeasureError::Units(format!(
            "the body is {height:.4} units tall along y; expected metres, {:.1}-{:.1}{hint}",
            HEIGHT_RANGE_M.0, HEIGHT_RANGE_M.1
        )));
    }
    if ext[2] > height * 0.7 {
        return Err(MeasureError::Orientation(format!(
            "the body is {:.3} m deep along z for {height:.3} m along y: y must be up",
            ext[2]
        )));
    }
    // the pelvis section: the largest loop a little above the crotch
    let y = lo[1] + 0.52 * height;
    let pelvis = index
        .horizontal(y)
        .into_iter()
        .filter(|l| l.closed && l.points.len() >= 8)
        .max_by(|a, b| a.length().total_cmp(&b.length()))
        .ok_or_else(|| {
            MeasureError::Section(format!("no closed section at pelvis height y = {y:.3} m"))
        })?;
    let hull = convex_hull(&xz(&pelvis));
    let (_, c) = area_centroid(&hull);
    // second moments of the hull polygon about its centroid
    let (mut sxx, mut sxz, mut szz) = (0.0, 0.0, 0.0);
    let k = hull.len();
    for i in 0..k {
        let (p, q) = (hull[i], hull[(i + 1) % k]);
        let (x0, z0, x1, z1) = (p[0] - c[0], p[1] - c[1], q[0] - c[0], q[1] - c[1]);
        let w = x0 * z1 - x1 * z0;
        sxx += w * (x0 * x0 + x0 * x1 + x1 * x1);
        szz += w * (z0 * z0 + z0 * z1 + z1 * z1);
        sxz += w * (x0 * z1 + 2.0 * x0 * z0 + 2.0 * x1 * z1 + x1 * z0);
    }
    sxz *= 0.5;
    // angle of the major axis from +x (towards +z)
    let phi = 0.5 * (2.0 * sxz).atan2(sxx - szz);
    // rotate by -phi so the major axis becomes x
    let mut frame = BodyFrame { yaw: phi };
    // front: the toes reach further in front of the ankles than the heels behind them
    let feet_top = lo[1] + 0.04 * height;
    let ankles = (lo[1] + 0.07 * height, lo[1] + 0.09 * height);
    let (mut zsum, mut n) = (0.0, 0usize);
    let (mut zmin, mut zmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &mesh.positions {
        let q = frame.to_canonical(*p);
        if p[1] <= feet_top {
            zmin = zmin.min(q[2]);
            zmax = zmax.max(q[2]);
        } else if p[1] >= ankles.0 && p[1] <= ankles.1 {
            zsum += q[2];
            n += 1;
        }
    }
    if n > 0 && zmin <= zmax {
        let ankle = zsum / n as f64;
        if ankle - zmin > zmax - ankle {
            frame.yaw += std::f64::consts::PI;
        }
    }
    Ok(frame)
}
