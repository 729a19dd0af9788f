//! What a depth scanner sees of a garment: rays cast from virtual pinhole cameras through every
//! pixel, the nearest surface each ray meets (the garment, or the body, which hides what lies
//! behind it), and the scanner's artefacts on the points seen.
//!
//! The model, in the order it is applied:
//! 1. **Cameras** ([`ScanRig`]): `views` pinhole cameras on a ring around the vertical (y) axis
//!    through the centre of the garment's bounding box, the first in front (+z, where the body
//!    faces), the others turned by equal steps about y, each raised by `elevation_deg` and
//!    looking at the centre, at the distance where the garment's bounding sphere just fills
//!    the square field of view `fov_deg`; `resolution` × `resolution` pixels each.
//! 2. **Visibility** ([`cast`]): one ray through each pixel's centre; where the nearest face it
//!    meets (garment or body, either side) is a garment face, the point is seen. The points are
//!    exact: on their face, at barycentric coordinates, with the face's normal.
//! 3. **Artefacts** ([`corrupt`], [`ScanArtefacts`]): points seen at a grazing angle (more than
//!    `grazing_deg` between the ray and the surface's normal, either side) are lost, as a
//!    scanner loses them; each other point is lost with probability `dropout`; `holes` balls of
//!    radius `hole_radius_cm` around points drawn at random empty the cloud there (occlusion by
//!    hair, a hand, specular patches); each point that stays moves along its view ray by a
//!    Gaussian error ([`DepthNoise`]): of standard deviation `depth_noise_cm` everywhere, or as
//!    a structured-light sensor's grows with the depth and the angle of incidence (Nguyen,
//!    Izadi and Lovell's model of the Kinect's axial noise, 3DIMPVT 2012).
//!
//! Units are the meshes' (the stages use centimetres). The rays' nearest faces come from a
//! bounding-volume hierarchy (the `bvh` crate) and a two-sided Möller–Trumbore test.

use crate::{add, cross, dot, norm, scale, sub, TriMesh};
use bvh::aabb::{Aabb, Bounded};
use bvh::bounding_hierarchy::BHShape;
use bvh::bvh::Bvh;
use bvh::ray::Ray;
use nalgebra::{Point3, Vector3};

/// Where the virtual cameras stand and how many pixels they have.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanRig {
    /// Cameras on the ring (1..=255).
    pub views: usize,
    /// Each camera's height angle above the ring's centre (degrees, -80..=80).
    pub elevation_deg: f64,
    /// The square field of view (degrees, 5..=120).
    pub fov_deg: f64,
    /// Pixels along each side of a view (1..=4096).
    pub resolution: usize,
}

/// How the error along a view ray is spread.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepthNoise {
    /// The same standard deviation everywhere: `depth_noise_cm`.
    Constant,
    /// A structured-light sensor's (Nguyen, Izadi and Lovell 2012, the Kinect's axial noise):
    /// with z the depth along the camera's axis in metres and θ the angle between the ray and
    /// the surface's normal, σ = 0.0012 + 0.0019 (z − 0.4)² m, plus 0.0001 / √z · θ² / (π/2 − θ)²
    /// m past θ = 60°; `depth_noise_cm` is then unused. `units_per_metre`: the mesh's units in
    /// a metre (100 for centimetres).
    Kinect {
        /// Mesh units per metre.
        units_per_metre: f64,
    },
}

impl DepthNoise {
    /// The standard deviation (mesh units) for a point at `depth_along_axis` (mesh units) seen
    /// at `incidence` (radians) from its normal, the constant model's being `constant`.
    pub fn sigma(self, constant: f64, depth_along_axis: f64, incidence: f64) -> f64 {
        match self {
            DepthNoise::Constant => constant,
            DepthNoise::Kinect { units_per_metre } => {
                let z = (depth_along_axis / units_per_metre).max(1e-3);
                let mut sigma_m = 0.0012 + 0.0019 * (z - 0.4).powi(2);
                let theta = incidence.clamp(0.0, std::f64::consts::FRAC_PI_2 - 1e-3);
                if theta > 60f64.to_radians() {
                    let rest = std::f64::consts::FRAC_PI_2 - theta;
                    sigma_m += 0.0001 / z.sqrt() * theta * theta / (rest * rest);
                }
                sigma_m * units_per_metre
            }
        }
    }
}

/// The scanner's artefacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanArtefacts {
    /// Standard deviation of the error along the view ray (mesh units, ≥ 0), with
    /// `DepthNoise::Constant`.
    pub depth_noise_cm: f64,
    /// How the error along the ray is spread.
    pub depth_noise: DepthNoise,
    /// Points seen at more than this angle from their surface's normal are lost (degrees,
    /// 0..=90; 90: none lost for the angle).
    pub grazing_deg: f64,
    /// The chance that each point is lost (0..1).
    pub dropout: f64,
    /// Holes per cloud.
    pub holes: usize,
    /// Each hole's radius (mesh units, ≥ 0).
    pub hole_radius_cm: f64,
}

/// Why a scan cannot be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScanError {
    /// A setting out of its range.
    #[error("{setting} = {value}: {range}")]
    Setting {
        /// The setting's name.
        setting: &'static str,
        /// Its value.
        value: f64,
        /// What it may be.
        range: &'static str,
    },
    /// A face names a vertex its mesh does not have.
    #[error("{mesh}: face {face} names vertex {vertex}, but the mesh has {vertices} vertices")]
    BadFace {
        /// "garment" or "occluder".
        mesh: &'static str,
        /// The face's index.
        face: usize,
        /// The vertex it names.
        vertex: u32,
        /// The mesh's vertices.
        vertices: usize,
    },
    /// The garment has no finite vertex to aim the cameras at.
    #[error("the garment has no finite vertex to aim the cameras at")]
    Empty,
}

/// A setting out of its range, as an error.
fn out_of_range<T>(setting: &'static str, value: f64, range: &'static str) -> Result<T, ScanError> {
    Err(ScanError::Setting {
        setting,
        value,
        range,
    })
}

impl ScanRig {
    /// The rig's settings checked against their ranges.
    pub fn checked(self) -> Result<Self, ScanError> {
        if !(1..=255).contains(&self.views) {
            return out_of_range("views", self.views as f64, "1..=255 cameras");
        }
        if !(-80.0..=80.0).contains(&self.elevation_deg) {
            return out_of_range("elevation_deg", self.elevation_deg, "-80..=80 degrees");
        }
        if !(5.0..=120.0).contains(&self.fov_deg) {
            return out_of_range("fov_deg", self.fov_deg, "5..=120 degrees");
        }
        if !(1..=4096).contains(&self.resolution) {
            return out_of_range("resolution", self.resolution as f64, "1..=4096 pixels");
        }
        Ok(self)
    }
}

impl ScanArtefacts {
    /// No artefacts: every point seen, where it is.
    pub const NONE: Self = Self {
        depth_noise_cm: 0.0,
        depth_noise: DepthNoise::Constant,
        grazing_deg: 90.0,
        dropout: 0.0,
        holes: 0,
        hole_radius_cm: 0.0,
    };

    /// The artefacts' settings checked against their ranges.
    pub fn checked(self) -> Result<Self, ScanError> {
        if !(self.depth_noise_cm >= 0.0 && self.depth_noise_cm.is_finite()) {
            return out_of_range("depth_noise_cm", self.depth_noise_cm, "finite, ≥ 0");
        }
        if let DepthNoise::Kinect { units_per_metre } = self.depth_noise {
            if !(units_per_metre > 0.0 && units_per_metre.is_finite()) {
                return out_of_range("units_per_metre", units_per_metre, "finite, > 0");
            }
        }
        if !(0.0..=90.0).contains(&self.grazing_deg) {
            return out_of_range("grazing_deg", self.grazing_deg, "0..=90 degrees");
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return out_of_range("dropout", self.dropout, "a chance in 0..1");
        }
        if !(self.hole_radius_cm >= 0.0 && self.hole_radius_cm.is_finite()) {
            return out_of_range("hole_radius_cm", self.hole_radius_cm, "finite, ≥ 0");
        }
        Ok(self)
    }
}

/// A pinhole camera of the rig: its centre and its axes (unit, right-handed: `right` × `up` =
/// −`forward`, as OpenGL's camera looks down its −z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanCamera {
    /// The camera's centre.
    pub eye: [f64; 3],
    /// Where it looks (unit).
    pub forward: [f64; 3],
    /// The image's +x (unit).
    pub right: [f64; 3],
    /// The image's +y, up (unit).
    pub up: [f64; 3],
    /// tan(fov / 2).
    pub tan_half_fov: f64,
    /// Pixels along each side.
    pub resolution: usize,
}

impl ScanCamera {
    /// The unit ray through the centre of pixel (`column`, `row`), rows from the top.
    pub fn ray(&self, column: usize, row: usize) -> [f64; 3] {
        let n = self.resolution as f64;
        let u = (2.0 * (column as f64 + 0.5) / n - 1.0) * self.tan_half_fov;
        let v = (1.0 - 2.0 * (row as f64 + 0.5) / n) * self.tan_half_fov;
        let d = add(self.forward, add(scale(self.right, u), scale(self.up, v)));
        scale(d, 1.0 / norm(d))
    }
}

/// The rig's cameras around `garment`.
pub fn scanner_views(garment: &TriMesh, rig: ScanRig) -> Result<Vec<ScanCamera>, ScanError> {
    let rig = rig.checked()?;
    let finite: Vec<[f64; 3]> = garment
        .positions
        .iter()
        .copied()
        .filter(|p| p.iter().all(|x| x.is_finite()))
        .collect();
    let Some(&first) = finite.first() else {
        return Err(ScanError::Empty);
    };
    let (mut lo, mut hi) = (first, first);
    for p in &finite {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let centre = scale(add(lo, hi), 0.5);
    // the bounding sphere fills the field of view; a point-sized garment gets a unit sphere
    let radius = (0.5 * norm(sub(hi, lo))).max(1e-6);
    let half = (0.5 * rig.fov_deg).to_radians();
    let distance = radius / half.sin();
    let elevation = rig.elevation_deg.to_radians();
    Ok((0..rig.views)
        .map(|k| {
            let azimuth = std::f64::consts::TAU * k as f64 / rig.views as f64;
            let out = [
                elevation.cos() * azimuth.sin(),
                elevation.sin(),
                elevation.cos() * azimuth.cos(),
            ];
            let forward = scale(out, -1.0);
            let right = normalized(cross(forward, [0.0, 1.0, 0.0]));
            let up = cross(right, forward);
            ScanCamera {
                eye: add(centre, scale(out, distance)),
                forward,
                right,
                up,
                tan_half_fov: half.tan(),
                resolution: rig.resolution,
            }
        })
        .collect())
}

fn normalized(a: [f64; 3]) -> [f64; 3] {
    scale(a, 1.0 / norm(a))
}

/// The garment's points the cameras see, exact (before any artefact).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScanPoints {
    /// The points.
    pub positions: Vec<[f64; 3]>,
    /// Their faces' unit normals (the winding's side).
    pub normals: Vec<[f64; 3]>,
    /// The garment face each lies on.
    pub faces: Vec<u32>,
    /// Where on it (barycentric, non-negative, summing to 1).
    pub barycentric: Vec<[f64; 3]>,
    /// The camera that saw it (an index into the views).
    pub views: Vec<u8>,
    /// Its distance from that camera along the ray.
    pub depths: Vec<f64>,
}

fn retain_by<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut i = 0;
    v.retain(|_| {
        i += 1;
        keep[i - 1]
    });
}

impl ScanPoints {
    fn keep(&mut self, keep: &[bool]) {
        retain_by(&mut self.positions, keep);
        retain_by(&mut self.normals, keep);
        retain_by(&mut self.faces, keep);
        retain_by(&mut self.barycentric, keep);
        retain_by(&mut self.views, keep);
        retain_by(&mut self.depths, keep);
    }

    /// The vertex of its face each point is nearest to in barycentric terms: the vertex whose
    /// per-vertex labels the point takes.
    pub fn nearest_corners(&self, garment: &TriMesh) -> Vec<u32> {
        crate::surface::nearest_corners(garment, &self.faces, &self.barycentric)
    }
}

/// A face in the hierarchy: its box, which mesh it is from, its index there, and its corners'
/// index in the cast's list.
struct Shape {
    aabb: Aabb<f64, 3>,
    node: usize,
    garment: bool,
    face: u32,
    corners: usize,
}

impl Bounded<f64, 3> for Shape {
    fn aabb(&self) -> Aabb<f64, 3> {
        self.aabb
    }
}

impl BHShape<f64, 3> for Shape {
    fn set_bh_node_index(&mut self, index: usize) {
        self.node = index;
    }
    fn bh_node_index(&self) -> usize {
        self.node
    }
}

fn shapes_of(
    mesh: &TriMesh,
    garment: bool,
    out: &mut Vec<Shape>,
    corners: &mut Vec<[[f64; 3]; 3]>,
) -> Result<(), ScanError> {
    let n = mesh.positions.len();
    for (fi, f) in mesh.faces.iter().enumerate() {
        if let Some(&v) = f.iter().find(|&&v| v as usize >= n) {
            return Err(ScanError::BadFace {
                mesh: if garment { "garment" } else { "occluder" },
                face: fi,
                vertex: v,
                vertices: n,
            });
        }
        let c = f.map(|v| mesh.positions[v as usize]);
        if c.iter().flatten().any(|x| !x.is_finite()) {
            continue;
        }
        let mut lo = c[0];
        let mut hi = c[0];
        for p in &c[1..] {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        out.push(Shape {
            aabb: Aabb::with_bounds(Point3::from(lo), Point3::from(hi)),
            node: 0,
            garment,
            face: fi as u32,
            corners: corners.len(),
        });
        corners.push(c);
    }
    Ok(())
}

/// Where a ray from `origin` along `dir` meets triangle `c`, from either side: the distance and
/// the barycentric coordinates (Möller and Trumbore, 1997).
pub fn ray_hits_triangle(
    origin: [f64; 3],
    dir: [f64; 3],
    c: &[[f64; 3]; 3],
) -> Option<(f64, [f64; 3])> {
    let (e1, e2) = (sub(c[1], c[0]), sub(c[2], c[0]));
    let p = cross(dir, e2);
    let det = dot(e1, p);
    let scale_of = norm(e1) * norm(e2) * norm(dir);
    if det.abs() <= 1e-12 * scale_of {
        return None;
    }
    let to = sub(origin, c[0]);
    let u = dot(to, p) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(to, e1);
    let v = dot(dir, q) / det;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(e2, q) / det;
    (t > 0.0).then_some((t, [1.0 - u - v, u, v]))
}

/// The garment's points seen by `cameras`, the `occluders` (the body) hiding what lies behind
/// them; in the order of the views, then of the pixels (rows from the top).
pub fn cast(
    garment: &TriMesh,
    occluders: &TriMesh,
    cameras: &[ScanCamera],
) -> Result<ScanPoints, ScanError> {
    if cameras.len() > 255 {
        return Err(ScanError::Setting {
            setting: "views",
            value: cameras.len() as f64,
            range: "1..=255 cameras",
        });
    }
    let mut shapes = Vec::with_capacity(garment.faces.len() + occluders.faces.len());
    let mut corners = Vec::with_capacity(shapes.capacity());
    shapes_of(garment, true, &mut shapes, &mut corners)?;
    shapes_of(occluders, false, &mut shapes, &mut corners)?;
    let mut out = ScanPoints::default();
    if shapes.is_empty() {
        return Ok(out);
    }
    let tree = Bvh::build(&mut shapes);
    for (view, cam) in cameras.iter().enumerate() {
        for row in 0..cam.resolution {
            for column in 0..cam.resolution {
                let dir = cam.ray(column, row);
                let ray = Ray::new(Point3::from(cam.eye), Vector3::from(dir));
                let mut nearest: Option<(f64, [f64; 3], &Shape)> = None;
                for s in tree.traverse(&ray, &shapes) {
                    if let Some((t, bary)) = ray_hits_triangle(cam.eye, dir, &corners[s.corners]) {
                        if nearest.is_none_or(|(best, ..)| t < best) {
                            nearest = Some((t, bary, s));
                        }
                    }
                }
                let Some((t, bary, s)) = nearest else {
                    continue;
                };
                if !s.garment {
                    continue;
                }
                let c = &corners[s.corners];
                let p =
                    [0, 1, 2].map(|k| bary[0] * c[0][k] + bary[1] * c[1][k] + bary[2] * c[2][k]);
                out.positions.push(p);
                out.normals
                    .push(normalized(cross(sub(c[1], c[0]), sub(c[2], c[0]))));
                out.faces.push(s.face);
                out.barycentric.push(bary);
                out.views.push(view as u8);
                out.depths.push(t);
            }
        }
    }
    Ok(out)
}

/// What [`corrupt`] did besides the points it left.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScanLosses {
    /// Points lost at a grazing angle.
    pub grazing: usize,
    /// Points lost at random.
    pub dropout: usize,
    /// Points lost in the holes.
    pub holes: usize,
    /// The holes' centres.
    pub hole_centres: Vec<[f64; 3]>,
}

/// Applies the scanner's artefacts to `seen` (from [`cast`] with `cameras`): grazing losses,
/// random dropout, holes, then depth noise along each point's ray. `uniform` gives numbers
/// uniform in [0, 1) (the caller's seeded generator).
pub fn corrupt(
    mut seen: ScanPoints,
    cameras: &[ScanCamera],
    artefacts: ScanArtefacts,
    mut uniform: impl FnMut() -> f64,
) -> Result<(ScanPoints, ScanLosses), ScanError> {
    let a = artefacts.checked()?;
    let mut losses = ScanLosses::default();
    let min_cos = a.grazing_deg.to_radians().cos();
    let ray_of = |i: usize, seen: &ScanPoints| -> Result<[f64; 3], ScanError> {
        let cam = cameras
            .get(seen.views[i] as usize)
            .ok_or(ScanError::Setting {
                setting: "views",
                value: seen.views[i] as f64,
                range: "a point's view must be one of the cameras",
            })?;
        Ok(normalized(sub(seen.positions[i], cam.eye)))
    };
    let mut keep = vec![true; seen.positions.len()];
    for (i, k) in keep.iter_mut().enumerate() {
        let ray = ray_of(i, &seen)?;
        // at 90 degrees nothing is lost for its angle, not even a point seen edge-on
        if a.grazing_deg < 90.0 && dot(ray, seen.normals[i]).abs() < min_cos {
            *k = false;
            losses.grazing += 1;
        } else if a.dropout > 0.0 && uniform() < a.dropout {
            *k = false;
            losses.dropout += 1;
        }
    }
    seen.keep(&keep);
    if a.hole_radius_cm > 0.0 {
        for _ in 0..a.holes {
            if seen.positions.is_empty() {
                break;
            }
            let pick =
                ((uniform() * seen.positions.len() as f64) as usize).min(seen.positions.len() - 1);
            let centre = seen.positions[pick];
            let r2 = a.hole_radius_cm * a.hole_radius_cm;
            let keep: Vec<bool> = seen
                .positions
                .iter()
                .map(|p| {
                    let d = sub(*p, centre);
                    dot(d, d) > r2
                })
                .collect();
            losses.holes += keep.iter().filter(|k| !**k).count();
            losses.hole_centres.push(centre);
            seen.keep(&keep);
        }
    }
    if a.depth_noise_cm > 0.0 || a.depth_noise != DepthNoise::Constant {
        for i in 0..seen.positions.len() {
            let ray = ray_of(i, &seen)?;
            let cam = &cameras[seen.views[i] as usize];
            let along_axis = dot(sub(seen.positions[i], cam.eye), cam.forward);
            let incidence = dot(ray, seen.normals[i]).abs().min(1.0).acos();
            let sigma = a.depth_noise.sigma(a.depth_noise_cm, along_axis, incidence);
            // Box–Muller: a standard normal from two uniforms
            let (u1, u2) = (1.0 - uniform(), uniform());
            let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            let e = sigma * z;
            seen.positions[i] = add(seen.positions[i], scale(ray, e));
            seen.depths[i] += e;
        }
    }
    Ok((seen, losses))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::splitmix;

    /// An open tube about the y axis: `around` × `along` quads, two triangles each.
    fn tube(radius: f64, height: f64, around: u32, along: u32) -> TriMesh {
        let mut positions = Vec::new();
        for j in 0..=along {
            for i in 0..around {
                let a = std::f64::consts::TAU * i as f64 / around as f64;
                let y = height * (j as f64 / along as f64 - 0.5);
                positions.push([radius * a.sin(), y, radius * a.cos()]);
            }
        }
        let mut faces = Vec::new();
        for j in 0..along {
            for i in 0..around {
                let v = |i: u32, j: u32| j * around + i % around;
                faces.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                faces.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        TriMesh { positions, faces }
    }

    const RIG: ScanRig = ScanRig {
        views: 4,
        elevation_deg: 10.0,
        fov_deg: 40.0,
        resolution: 96,
    };

    /// Where segment p→q meets the plane of triangle `c` inside it (an edge-side test, not
    /// Möller–Trumbore): the fraction along the segment.
    fn crossing(p: [f64; 3], q: [f64; 3], c: &[[f64; 3]; 3]) -> Option<f64> {
        let n = cross(sub(c[1], c[0]), sub(c[2], c[0]));
        let (dp, dq) = (dot(n, sub(p, c[0])), dot(n, sub(q, c[0])));
        if dp == dq || (dp > 0.0) == (dq > 0.0) && dp != 0.0 && dq != 0.0 {
            return None;
        }
        let s = dp / (dp - dq);
        let x = add(p, scale(sub(q, p), s));
        let inside = (0..3).all(|k| {
            let (a, b) = (c[k], c[(k + 1) % 3]);
            dot(cross(sub(b, a), sub(x, a)), n) >= -1e-9 * dot(n, n)
        });
        inside.then_some(s)
    }

    fn triangles(m: &TriMesh) -> Vec<[[f64; 3]; 3]> {
        m.faces
            .iter()
            .map(|f| f.map(|v| m.positions[v as usize]))
            .collect()
    }

    #[test]
    fn the_cameras_frame_the_whole_garment() {
        let garment = tube(20.0, 60.0, 24, 6);
        for rig in [
            RIG,
            ScanRig {
                views: 7,
                elevation_deg: -35.0,
                fov_deg: 70.0,
                ..RIG
            },
        ] {
            let cams = scanner_views(&garment, rig).unwrap();
            assert_eq!(cams.len(), rig.views);
            // the first looks at the front (from +z)
            assert!(cams[0].eye[2] > 0.0 && cams[0].forward[2] < 0.0);
            for c in &cams {
                assert!((norm(c.forward) - 1.0).abs() < 1e-12);
                assert!(dot(c.forward, c.up).abs() < 1e-12 && dot(c.right, c.up).abs() < 1e-12);
                for p in &garment.positions {
                    let d = sub(*p, c.eye);
                    let z = dot(d, c.forward);
                    let (u, v) = (dot(d, c.right) / z, dot(d, c.up) / z);
                    assert!(z > 0.0 && u.abs() <= c.tan_half_fov && v.abs() <= c.tan_half_fov);
                }
            }
        }
    }

    #[test]
    fn every_point_is_seen_and_lies_on_its_face() {
        let garment = tube(20.0, 60.0, 32, 8);
        let body = TriMesh::cuboid([-8.0, -40.0, -8.0], [8.0, 40.0, 8.0]);
        let cams = scanner_views(&garment, RIG).unwrap();
        let seen = cast(&garment, &body, &cams).unwrap();
        assert!(
            seen.positions.len() > 1000,
            "{} points",
            seen.positions.len()
        );
        let mut all = triangles(&garment);
        let garment_faces = all.len();
        all.extend(triangles(&body));
        for i in 0..seen.positions.len() {
            let (p, f) = (seen.positions[i], seen.faces[i] as usize);
            let eye = cams[seen.views[i] as usize].eye;
            assert!((norm(sub(p, eye)) - seen.depths[i]).abs() < 1e-9);
            let b = seen.barycentric[i];
            assert!(b.iter().all(|&x| x >= -1e-12) && (b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let c = &all[f];
            let n = seen.normals[i];
            assert!(dot(n, sub(p, c[0])).abs() < 1e-9, "point {i} off its face");
            // nothing between the camera and the point: no other face crosses the segment
            for (g, t) in all.iter().enumerate() {
                if g == f {
                    continue;
                }
                if let Some(s) = crossing(eye, p, t) {
                    assert!(
                        s > 1.0 - 1e-9,
                        "point {i} (face {f}) hidden by face {g} at {s}"
                    );
                }
            }
        }
        assert!(seen.faces.iter().all(|&f| (f as usize) < garment_faces));
    }

    #[test]
    fn the_tree_finds_what_every_face_tried_in_turn_finds() {
        // a tube around a box body, partly inside it: per pixel the nearest face by brute force
        let garment = tube(12.0, 50.0, 20, 5);
        let body = TriMesh::cuboid([-10.0, -10.0, -10.0], [10.0, 35.0, 10.0]);
        let cams = scanner_views(
            &garment,
            ScanRig {
                resolution: 40,
                ..RIG
            },
        )
        .unwrap();
        let seen = cast(&garment, &body, &cams).unwrap();
        let (g, o) = (triangles(&garment), triangles(&body));
        let mut expected = Vec::new();
        for (view, cam) in cams.iter().enumerate() {
            for row in 0..cam.resolution {
                for column in 0..cam.resolution {
                    let far = add(cam.eye, scale(cam.ray(column, row), 1e4));
                    let nearest = |ts: &[[[f64; 3]; 3]]| {
                        ts.iter()
                            .filter_map(|t| crossing(cam.eye, far, t))
                            .fold(f64::INFINITY, f64::min)
                    };
                    let (sg, so) = (nearest(&g), nearest(&o));
                    if sg.is_finite() && sg < so {
                        expected.push((view as u8, sg * 1e4));
                    }
                }
            }
        }
        assert_eq!(seen.positions.len(), expected.len());
        for (i, (view, depth)) in expected.iter().enumerate() {
            assert_eq!(seen.views[i], *view);
            assert!(
                (seen.depths[i] - depth).abs() < 1e-6,
                "{} against {depth}",
                seen.depths[i]
            );
        }
    }

    #[test]
    fn depth_noise_moves_points_along_their_rays_only() {
        let garment = tube(20.0, 60.0, 32, 8);
        let cams = scanner_views(&garment, RIG).unwrap();
        let exact = cast(&garment, &TriMesh::default(), &cams).unwrap();
        let sigma = 0.3;
        let a = ScanArtefacts {
            depth_noise_cm: sigma,
            ..ScanArtefacts::NONE
        };
        let (noisy, losses) = corrupt(exact.clone(), &cams, a, splitmix(3)).unwrap();
        assert_eq!(losses, ScanLosses::default());
        assert_eq!(noisy.positions.len(), exact.positions.len());
        let n = exact.positions.len() as f64;
        let (mut sum, mut sum2) = (0.0, 0.0);
        for i in 0..exact.positions.len() {
            let ray = normalized(sub(exact.positions[i], cams[exact.views[i] as usize].eye));
            let d = sub(noisy.positions[i], exact.positions[i]);
            let along = dot(d, ray);
            assert!(norm(sub(d, scale(ray, along))) < 1e-9, "moved off its ray");
            assert!((noisy.depths[i] - exact.depths[i] - along).abs() < 1e-9);
            sum += along;
            sum2 += along * along;
        }
        let mean = sum / n;
        let sd = (sum2 / n - mean * mean).sqrt();
        // the mean within 4 standard errors, the deviation within 5 %
        assert!(mean.abs() < 4.0 * sigma / n.sqrt(), "mean {mean}");
        assert!((sd / sigma - 1.0).abs() < 0.05, "standard deviation {sd}");
    }

    /// The Kinect model's spread at two distances and past 60° of incidence, against its
    /// formula evaluated here by hand, over many points of a wall facing one camera.
    #[test]
    fn structured_light_noise_grows_with_depth_and_incidence() {
        // Nguyen et al.'s σ (m) at z = 1 and 2 m, head-on: 0.0012 + 0.0019 (z − 0.4)²
        let by_hand = [
            (100.0, 0.0012 + 0.0019 * 0.36),
            (200.0, 0.0012 + 0.0019 * 2.56),
        ];
        let noise = DepthNoise::Kinect {
            units_per_metre: 100.0,
        };
        for (depth_cm, sigma_m) in by_hand {
            assert!((noise.sigma(0.0, depth_cm, 0.0) - 100.0 * sigma_m).abs() < 1e-9);
        }
        // past 60°, the angle's term: at 70° and 2 m
        let t = 70f64.to_radians();
        let extra = 0.0001 / 2f64.sqrt() * t * t / (std::f64::consts::FRAC_PI_2 - t).powi(2);
        let want = 100.0 * (0.0012 + 0.0019 * 2.56 + extra);
        assert!((noise.sigma(0.0, 200.0, t) - want).abs() < 1e-9);
        assert_eq!(
            noise.sigma(0.0, 200.0, 50f64.to_radians()),
            noise.sigma(0.0, 200.0, 0.0)
        );
        // sampled: points of a wall 1 and 2 m in front of a camera, seen head-on
        let cam = ScanCamera {
            eye: [0.0, 0.0, 0.0],
            forward: [0.0, 0.0, -1.0],
            right: [1.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            tan_half_fov: 0.01,
            resolution: 1,
        };
        for (depth_cm, sigma_m) in by_hand {
            let n = 20_000;
            let seen = ScanPoints {
                positions: vec![[0.0, 0.0, -depth_cm]; n],
                normals: vec![[0.0, 0.0, 1.0]; n],
                faces: vec![0; n],
                barycentric: vec![[1.0, 0.0, 0.0]; n],
                views: vec![0; n],
                depths: vec![depth_cm; n],
            };
            let a = ScanArtefacts {
                depth_noise: noise,
                ..ScanArtefacts::NONE
            };
            let (noisy, _) = corrupt(seen, &[cam], a, splitmix(11)).unwrap();
            let e: Vec<f64> = noisy.depths.iter().map(|d| d - depth_cm).collect();
            let sd = (e.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
            assert!(
                (sd / (100.0 * sigma_m) - 1.0).abs() < 0.03,
                "{depth_cm} cm: {sd}"
            );
        }
    }

    #[test]
    fn grazing_points_dropout_and_holes_are_lost() {
        let garment = tube(20.0, 60.0, 32, 8);
        let cams = scanner_views(&garment, RIG).unwrap();
        let exact = cast(&garment, &TriMesh::default(), &cams).unwrap();
        let total = exact.positions.len();
        // grazing: what stays is seen within the angle; a tube seen from the side has points
        // seen at every angle, so some are lost
        let a = ScanArtefacts {
            grazing_deg: 60.0,
            ..ScanArtefacts::NONE
        };
        let (kept, losses) = corrupt(exact.clone(), &cams, a, splitmix(5)).unwrap();
        assert!(losses.grazing > total / 20 && kept.positions.len() + losses.grazing == total);
        for i in 0..kept.positions.len() {
            let ray = normalized(sub(kept.positions[i], cams[kept.views[i] as usize].eye));
            assert!(dot(ray, kept.normals[i]).abs() >= 60f64.to_radians().cos() - 1e-12);
        }
        // dropout: binomial, within 4 standard deviations
        let p = 0.2;
        let a = ScanArtefacts {
            dropout: p,
            ..ScanArtefacts::NONE
        };
        let (kept, losses) = corrupt(exact.clone(), &cams, a, splitmix(6)).unwrap();
        let sd = (total as f64 * p * (1.0 - p)).sqrt();
        assert!((losses.dropout as f64 - p * total as f64).abs() < 4.0 * sd);
        assert_eq!(kept.positions.len() + losses.dropout, total);
        // holes: nothing within a hole's radius of its centre
        let a = ScanArtefacts {
            holes: 3,
            hole_radius_cm: 5.0,
            ..ScanArtefacts::NONE
        };
        let (kept, losses) = corrupt(exact.clone(), &cams, a, splitmix(7)).unwrap();
        assert_eq!(losses.hole_centres.len(), 3);
        assert!(losses.holes > 0 && kept.positions.len() + losses.holes == total);
        for c in &losses.hole_centres {
            assert!(kept.positions.iter().all(|p| norm(sub(*p, *c)) > 5.0));
        }
        // the columns stay together: each kept point still lies on its face
        let tris = triangles(&garment);
        for i in 0..kept.positions.len() {
            let c = &tris[kept.faces[i] as usize];
            let b = kept.barycentric[i];
            let q = [0, 1, 2].map(|k| b[0] * c[0][k] + b[1] * c[1][k] + b[2] * c[2][k]);
            assert!(norm(sub(q, kept.positions[i])) < 1e-9);
        }
    }

    #[test]
    fn settings_out_of_range_are_refused() {
        let garment = tube(20.0, 60.0, 8, 2);
        for rig in [
            ScanRig { views: 0, ..RIG },
            ScanRig {
                fov_deg: 180.0,
                ..RIG
            },
            ScanRig {
                elevation_deg: 90.0,
                ..RIG
            },
            ScanRig {
                resolution: 0,
                ..RIG
            },
        ] {
            assert!(matches!(
                scanner_views(&garment, rig),
                Err(ScanError::Setting { .. })
            ));
        }
        let cams = scanner_views(&garment, RIG).unwrap();
        for a in [
            ScanArtefacts {
                dropout: 1.0,
                ..ScanArtefacts::NONE
            },
            ScanArtefacts {
                depth_noise_cm: f64::NAN,
                ..ScanArtefacts::NONE
            },
            ScanArtefacts {
                grazing_deg: 95.0,
                ..ScanArtefacts::NONE
            },
        ] {
            let r = corrupt(ScanPoints::default(), &cams, a, splitmix(1));
            assert!(matches!(r, Err(ScanError::Setting { .. })));
        }
        let bad = TriMesh {
            positions: vec![[0.0; 3]],
            faces: vec![[0, 0, 3]],
        };
        assert!(matches!(
            cast(&bad, &TriMesh::default(), &cams),
            Err(ScanError::BadFace { .. })
        ));
        assert_eq!(
            scanner_views(&TriMesh::default(), RIG),
            Err(ScanError::Empty)
        );
    }
}
