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

#[cfg(test)]
mod tests {
    use super::*;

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
