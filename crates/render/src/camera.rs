//! Perspective cameras, GarmentCode's among them. Metres, y up; a camera looks along its −z.

use nalgebra::{Matrix4, Point3, Rotation3, Vector3};

/// A pinhole camera: where it is, how it is turned (camera to world) and its vertical field of
/// view.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Where the camera is (m).
    pub eye: [f32; 3],
    /// Camera to world: the camera's axes in world coordinates.
    pub rotation: Rotation3<f32>,
    /// Vertical field of view (degrees).
    pub yfov_deg: f32,
    /// Near clipping distance (m).
    pub near: f32,
    /// Far clipping distance (m).
    pub far: f32,
}

/// Which side of the body a render shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// Facing the body's front (+z), GarmentCode's front camera.
    Front,
    /// Facing its back: the front camera turned 180° about the vertical axis.
    Back,
}

impl Side {
    /// The name in file names and tables ("front", "back").
    pub fn name(self) -> &'static str {
        match self {
            Side::Front => "front",
            Side::Back => "back",
        }
    }
}

impl Camera {
    /// GarmentCode's render camera (pythonrender.py): placed at `location` (m) looking along −z,
    /// then turned about the world origin by Rx(−`tilt_deg`) and Ry(`turn_deg`); the back view
    /// turns it a further Ry(180°). GarmentCode: location (0, 0.97, 4.15), tilt 15°, turn 20°,
    /// yfov 30°, which puts the front camera at about (1.285, 2.011, 3.531).
    pub fn garmentcode(
        location: [f32; 3],
        tilt_deg: f32,
        turn_deg: f32,
        yfov_deg: f32,
        side: Side,
    ) -> Self {
        let back = match side {
            Side::Front => 0.0,
            Side::Back => std::f32::consts::PI,
        };
        let turn = Rotation3::from_axis_angle(&Vector3::y_axis(), turn_deg.to_radians() + back)
            * Rotation3::from_axis_angle(&Vector3::x_axis(), -tilt_deg.to_radians());
        let eye = turn * Vector3::from(location);
        Self {
            eye: [eye.x, eye.y, eye.z],
            rotation: turn,
            yfov_deg,
            near: 0.05,
            far: 100.0,
        }
    }

    /// A camera looking horizontally along −z turned up by `elevation_deg` (it looks down from
    /// above) and then by `azimuth_deg` about the vertical axis (0: in front of the body, which
    /// faces +z; 90: at +x, the body's left), standing at the origin: place it with
    /// [`Camera::fitted`] or [`Camera::framing`].
    pub fn orbit(azimuth_deg: f32, elevation_deg: f32, yfov_deg: f32) -> Self {
        let rotation = Rotation3::from_axis_angle(&Vector3::y_axis(), azimuth_deg.to_radians())
            * Rotation3::from_axis_angle(&Vector3::x_axis(), -elevation_deg.to_radians());
        Self {
            eye: [0.0; 3],
            rotation,
            yfov_deg,
            near: 0.05,
            far: 100.0,
        }
    }

    /// [`Camera::fitted`], then `scale` times as far from `centre` (at least 1 keeps the whole
    /// sphere in view).
    pub fn framing(&self, centre: [f32; 3], radius: f32, aspect: f32, scale: f32) -> Self {
        let fit = self.fitted(centre, radius, aspect);
        let f = fit.forward();
        let distance = scale
            * (0..3)
                .map(|k| (centre[k] - fit.eye[k]).powi(2))
                .sum::<f32>()
                .sqrt();
        Self {
            eye: std::array::from_fn(|k| centre[k] - distance * f[k]),
            near: (distance - 1.5 * radius).max(0.01),
            far: distance + 2.0 * radius + 1.0,
            ..fit
        }
    }

    /// The same camera moved along its axis (its direction and field of view kept) to look at
    /// `centre` from the distance where a sphere of `radius` around it just fits the view of an
    /// image of aspect `aspect` (width / height), in both directions.
    pub fn fitted(&self, centre: [f32; 3], radius: f32, aspect: f32) -> Self {
        let half_y = 0.5 * self.yfov_deg.to_radians();
        let half_x = (half_y.tan() * aspect).atan();
        let distance = radius.max(1e-3) / half_y.min(half_x).sin();
        let f = self.forward();
        Self {
            eye: std::array::from_fn(|k| centre[k] - distance * f[k]),
            near: (distance - 1.5 * radius).max(0.01),
            far: distance + 2.0 * radius + 1.0,
            ..self.clone()
        }
    }

    /// Where the camera looks (unit vector, world).
    pub fn forward(&self) -> [f32; 3] {
        let f = self.rotation * -Vector3::z();
        [f.x, f.y, f.z]
    }

    /// The world-to-clip matrix for wgpu (depth in 0..1), column-major.
    pub fn view_proj(&self, aspect: f32) -> [[f32; 4]; 4] {
        let m = self.projection(aspect) * self.view();
        let mut out = [[0.0; 4]; 4];
        for (c, col) in out.iter_mut().enumerate() {
            for (r, v) in col.iter_mut().enumerate() {
                *v = m[(r, c)];
            }
        }
        out
    }

    fn view(&self) -> Matrix4<f32> {
        let r = self.rotation.inverse();
        let t = -(r * Vector3::from(self.eye));
        let mut m = r.to_homogeneous();
        m[(0, 3)] = t.x;
        m[(1, 3)] = t.y;
        m[(2, 3)] = t.z;
        m
    }

    fn projection(&self, aspect: f32) -> Matrix4<f32> {
        let f = 1.0 / (self.yfov_deg.to_radians() / 2.0).tan();
        let (n, fa) = (self.near, self.far);
        // right-handed, looking along −z, depth 0 at near and 1 at far
        Matrix4::new(
            f / aspect,
            0.0,
            0.0,
            0.0,
            0.0,
            f,
            0.0,
            0.0,
            0.0,
            0.0,
            fa / (n - fa),
            n * fa / (n - fa),
            0.0,
            0.0,
            -1.0,
            0.0,
        )
    }

    /// Where a world point lands in a `width`×`height` image: (column, row from the top,
    /// depth 0..1), or None behind the camera.
    pub fn project(&self, p: [f32; 3], width: u32, height: u32) -> Option<[f32; 3]> {
        let m = self.projection(width as f32 / height as f32) * self.view();
        let q = m * Point3::from(p).to_homogeneous();
        if q.w <= 0.0 {
            return None;
        }
        let (x, y, z) = (q.x / q.w, q.y / q.w, q.z / q.w);
        Some([
            (x + 1.0) / 2.0 * width as f32,
            (1.0 - y) / 2.0 * height as f32,
            z,
        ])
    }
}

/// A camera as a data point's `cameras.json` states it, for an image of `width` × `height`
/// pixels, world coordinates in metres (the body's frame, y up):
/// - OpenCV: a world point `X` is at `x = R X + t` in the camera's frame (x right, y down, z
///   forward) and at pixel `K x / x_z`, with (0, 0) the centre of the top-left pixel;
/// - OpenGL: `projection · view` maps `X` (homogeneous) to clip space (the camera looks down
///   its −z, y up; depth 0 at `near`, 1 at `far`, as wgpu), rows of the matrices as given.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraConventions {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Intrinsics (px): [[fx, 0, cx], [0, fy, cy], [0, 0, 1]].
    pub k: [[f64; 3]; 3],
    /// World to camera rotation (OpenCV's axes), rows.
    pub r: [[f64; 3]; 3],
    /// World to camera translation (m).
    pub t: [f64; 3],
    /// The camera's centre (m).
    pub eye: [f64; 3],
    /// OpenGL's view matrix (world to camera), rows.
    pub view: [[f64; 4]; 4],
    /// OpenGL's projection matrix for the image's aspect, rows.
    pub projection: [[f64; 4]; 4],
}

impl Camera {
    /// The camera in OpenCV's and OpenGL's conventions, for a `width` × `height` image.
    pub fn conventions(&self, width: u32, height: u32) -> CameraConventions {
        let rows4 = |m: Matrix4<f32>| {
            let mut out = [[0.0f64; 4]; 4];
            for (r, row) in out.iter_mut().enumerate() {
                for (c, v) in row.iter_mut().enumerate() {
                    *v = m[(r, c)] as f64;
                }
            }
            out
        };
        let view = self.view();
        // OpenGL's camera axes (x right, y up, z back) to OpenCV's (x right, y down, z forward)
        let mut r = [[0.0f64; 3]; 3];
        let mut t = [0.0f64; 3];
        for (i, flip) in [1.0, -1.0, -1.0].into_iter().enumerate() {
            for (j, v) in r[i].iter_mut().enumerate() {
                *v = flip * view[(i, j)] as f64;
            }
            t[i] = flip * view[(i, 3)] as f64;
        }
        // square pixels: the projection scales x by f / aspect, so fx = fy
        let f = 0.5 * height as f64 / (0.5 * (self.yfov_deg as f64).to_radians()).tan();
        let (cx, cy) = (0.5 * width as f64 - 0.5, 0.5 * height as f64 - 0.5);
        CameraConventions {
            width,
            height,
            k: [[f, 0.0, cx], [0.0, f, cy], [0.0, 0.0, 1.0]],
            r,
            t,
            eye: self.eye.map(f64::from),
            view: rows4(view),
            projection: rows4(self.projection(width as f32 / height as f32)),
        }
    }
}

impl CameraConventions {
    /// Where world point `p` (m) lands by OpenCV's K, R, t: (column, row) with (0, 0) the centre
    /// of the top-left pixel, and the depth along the camera's axis (m).
    pub fn project(&self, p: [f64; 3]) -> ([f64; 2], f64) {
        let x: [f64; 3] =
            std::array::from_fn(|i| (0..3).map(|j| self.r[i][j] * p[j]).sum::<f64>() + self.t[i]);
        let (k, z) = (&self.k, x[2]);
        (
            [k[0][0] * x[0] / z + k[0][2], k[1][1] * x[1] / z + k[1][2]],
            z,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fitted_camera_sees_the_whole_sphere_from_the_same_direction() {
        let cam = Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, Side::Front);
        let (centre, radius) = ([0.1f32, 1.1, -0.05], 1.05f32);
        for (w, h) in [(800, 800), (1200, 600), (400, 900)] {
            let fit = cam.fitted(centre, radius, w as f32 / h as f32);
            assert_eq!((fit.rotation, fit.yfov_deg), (cam.rotation, cam.yfov_deg));
            let c = fit.project(centre, w, h).unwrap();
            assert!((c[0] - w as f32 / 2.0).abs() < 0.01 && (c[1] - h as f32 / 2.0).abs() < 0.01);
            // points on the sphere land inside the image, and some touch its border
            let mut touches = false;
            for i in 0..40 {
                for j in 0..20 {
                    let (a, b) = (i as f32 * 0.157, j as f32 * 0.157 - 1.57);
                    let p = [
                        centre[0] + radius * b.cos() * a.cos(),
                        centre[1] + radius * b.sin(),
                        centre[2] + radius * b.cos() * a.sin(),
                    ];
                    let q = fit.project(p, w, h).unwrap();
                    assert!(q[0] >= -0.01 && q[0] <= w as f32 + 0.01, "{q:?}");
                    assert!(q[1] >= -0.01 && q[1] <= h as f32 + 0.01, "{q:?}");
                    assert!((0.0..=1.0).contains(&q[2]), "clipped: {q:?}");
                    touches |=
                        q[0].min(w as f32 - q[0]).min(q[1]).min(h as f32 - q[1]) < 0.05 * h as f32;
                }
            }
            assert!(touches, "the sphere fills the view");
        }
    }

    #[test]
    fn opencv_and_opengl_conventions_project_as_the_renderer() {
        for side in [Side::Front, Side::Back] {
            let cam = Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, side);
            let (w, h) = (640, 480);
            let c = cam.conventions(w, h);
            // R is a rotation
            for i in 0..3 {
                for j in 0..3 {
                    let d: f64 = (0..3).map(|k| c.r[i][k] * c.r[j][k]).sum();
                    assert!((d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-6);
                }
            }
            let det = c.r[0][0] * (c.r[1][1] * c.r[2][2] - c.r[1][2] * c.r[2][1])
                - c.r[0][1] * (c.r[1][0] * c.r[2][2] - c.r[1][2] * c.r[2][0])
                + c.r[0][2] * (c.r[1][0] * c.r[2][1] - c.r[1][1] * c.r[2][0]);
            assert!((det - 1.0).abs() < 1e-6);
            // the eye maps to the camera's origin
            let (_, z) = c.project(c.eye);
            assert!(z.abs() < 1e-5);
            for p in [[0.0, 1.0, 0.0], [0.3, 0.2, -0.1], [-0.4, 1.7, 0.25]] {
                let q = cam.project(p.map(|x| x as f32), w, h).unwrap();
                let (px, depth) = c.project(p);
                // the renderer's coordinates have (0, 0) at the top-left corner
                assert!((px[0] - (q[0] as f64 - 0.5)).abs() < 1e-2, "{px:?} {q:?}");
                assert!((px[1] - (q[1] as f64 - 0.5)).abs() < 1e-2, "{px:?} {q:?}");
                assert!(depth > 0.0);
                // OpenGL's matrices give the same pixel
                let x4 = [p[0], p[1], p[2], 1.0];
                let v: [f64; 4] =
                    std::array::from_fn(|i| (0..4).map(|j| c.view[i][j] * x4[j]).sum());
                let clip: [f64; 4] =
                    std::array::from_fn(|i| (0..4).map(|j| c.projection[i][j] * v[j]).sum());
                let col = (clip[0] / clip[3] + 1.0) / 2.0 * w as f64 - 0.5;
                let row = (1.0 - clip[1] / clip[3]) / 2.0 * h as f64 - 0.5;
                assert!((col - px[0]).abs() < 1e-2 && (row - px[1]).abs() < 1e-2);
            }
        }
    }

    #[test]
    fn orbit_cameras_look_at_the_centre_from_their_azimuth_and_elevation() {
        let (centre, radius) = ([0.05f32, 0.9, -0.02], 0.95f32);
        for (az, el) in [
            (0.0f32, 0.0f32),
            (90.0, 15.0),
            (200.0, -10.0),
            (315.0, 40.0),
        ] {
            for scale in [1.0f32, 1.4] {
                let c = Camera::orbit(az, el, 30.0).framing(centre, radius, 1.0, scale);
                // the centre in the middle of the image
                let q = c.project(centre, 400, 400).unwrap();
                assert!((q[0] - 200.0).abs() < 0.01 && (q[1] - 200.0).abs() < 0.01);
                // seen from above by the elevation, from the azimuth's side
                let d: [f32; 3] = std::array::from_fn(|k| c.eye[k] - centre[k]);
                let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                assert!(
                    ((d[1] / len).asin().to_degrees() - el).abs() < 1e-3,
                    "{d:?}"
                );
                let a = d[0].atan2(d[2]).to_degrees().rem_euclid(360.0);
                assert!((a - az).abs() < 1e-2 || el.abs() > 89.0, "azimuth {a}");
                // the framing distance, scaled
                let fit = c.fitted(centre, radius, 1.0);
                let fit_d: f32 = (0..3)
                    .map(|k| (fit.eye[k] - centre[k]).powi(2))
                    .sum::<f32>()
                    .sqrt();
                assert!((len / fit_d - scale).abs() < 1e-4);
            }
        }
        // 90° is at +x (the body's left arm): the eye is there
        let right = Camera::orbit(90.0, 0.0, 30.0).framing(centre, radius, 1.0, 1.0);
        assert!(right.eye[0] > centre[0] + 1.0);
    }

    #[test]
    fn garmentcodes_front_camera_is_where_its_notes_put_it() {
        let c = Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, Side::Front);
        for (a, b) in c.eye.iter().zip([1.285, 2.011, 3.531]) {
            assert!((a - b).abs() < 2e-3, "{:?}", c.eye);
        }
        // it looks down and towards the body
        let f = c.forward();
        assert!(f[1] < 0.0 && f[2] < 0.0 && f[0] < 0.0, "{f:?}");
        let back = Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, Side::Back);
        assert!((back.eye[0] + c.eye[0]).abs() < 1e-4 && (back.eye[2] + c.eye[2]).abs() < 1e-4);
        assert!((back.eye[1] - c.eye[1]).abs() < 1e-5);
    }

    #[test]
    fn the_point_looked_at_projects_to_the_centre() {
        let c = Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, Side::Front);
        let f = c.forward();
        let p = [
            c.eye[0] + 3.0 * f[0],
            c.eye[1] + 3.0 * f[1],
            c.eye[2] + 3.0 * f[2],
        ];
        let q = c.project(p, 800, 600).unwrap();
        assert!(
            (q[0] - 400.0).abs() < 0.01 && (q[1] - 300.0).abs() < 0.01,
            "{q:?}"
        );
        assert!(q[2] > 0.0 && q[2] < 1.0);
        // up in the world is up in the image
        let up = c.project([p[0], p[1] + 0.1, p[2]], 800, 600).unwrap();
        assert!(up[1] < q[1]);
        // nothing behind the camera
        assert!(c
            .project(
                [c.eye[0] - f[0], c.eye[1] - f[1], c.eye[2] - f[2]],
                800,
                600
            )
            .is_none());
    }
}
