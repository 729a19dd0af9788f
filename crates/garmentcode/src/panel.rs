//! A panel: a closed loop of edges in its 2-D frame, placed in 3-D by a rotation and a
//! translation (`P = R (x, y, 0) + t`), with named interfaces.

use indexmap::IndexMap;

use crate::curve;
use crate::interface::Interface;
use crate::sketch::{EId, Sketch};
use crate::{P2, V3};

/// A 3 × 3 matrix, rows first.
pub type M3 = [[f64; 3]; 3];

/// The identity matrix.
pub const IDENTITY: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The product a b.
pub fn mat_mul(a: &M3, b: &M3) -> M3 {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

/// The product a v.
pub fn mat_vec(a: &M3, v: V3) -> V3 {
    [0, 1, 2].map(|i| a[i][0] * v[0] + a[i][1] * v[1] + a[i][2] * v[2])
}

/// Rotation about the y axis (degrees).
pub fn rot_y(deg: f64) -> M3 {
    let (s, c) = deg.to_radians().sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// Rotation about the x axis (degrees).
pub fn rot_x(deg: f64) -> M3 {
    let (s, c) = deg.to_radians().sin_cos();
    [[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]
}

/// Rotation about the z axis (degrees).
pub fn rot_z(deg: f64) -> M3 {
    let (s, c) = deg.to_radians().sin_cos();
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// The rotation turning unit vector `a` onto unit vector `b` (about their cross product;
/// GarmentCode's `vector_align_3D`).
pub fn align(a: V3, b: V3) -> M3 {
    let axis = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let s = axis.iter().map(|x| x * x).sum::<f64>().sqrt();
    let c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]).clamp(-1.0, 1.0);
    if s < 1e-12 {
        return IDENTITY;
    }
    let k = axis.map(|x| x / s);
    let angle = c.acos();
    let (sa, ca) = angle.sin_cos();
    let t = 1.0 - ca;
    [
        [
            ca + k[0] * k[0] * t,
            k[0] * k[1] * t - k[2] * sa,
            k[0] * k[2] * t + k[1] * sa,
        ],
        [
            k[1] * k[0] * t + k[2] * sa,
            ca + k[1] * k[1] * t,
            k[1] * k[2] * t - k[0] * sa,
        ],
        [
            k[2] * k[0] * t - k[1] * sa,
            k[2] * k[1] * t + k[0] * sa,
            ca + k[2] * k[2] * t,
        ],
    ]
}

/// Intrinsic XYZ Euler angles in degrees (`R = Rx(a) Ry(b) Rz(c)`), as scipy's
/// `as_euler('XYZ', degrees=True)` writes them (0 in the third angle at gimbal lock).
pub fn euler_xyz_degrees(r: &M3) -> V3 {
    let sb = r[0][2].clamp(-1.0, 1.0);
    let b = sb.asin();
    if (1.0 - sb.abs()) < 1e-12 {
        // gimbal lock: c = 0
        let a = r[2][1].atan2(r[1][1]);
        return [a.to_degrees(), b.to_degrees(), 0.0];
    }
    let a = (-r[1][2]).atan2(r[2][2]);
    let c = (-r[0][1]).atan2(r[0][0]);
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

/// A panel under construction: its outline in the arena, its placement and interfaces.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Its name in the specification.
    pub name: String,
    /// GarmentCodeData's panel label: body, arm or leg.
    pub label: Option<String>,
    /// Its placement: `P = rotation (x, y, 0) + translation` (cm).
    pub translation: V3,
    /// See `translation`.
    pub rotation: M3,
    /// The loop, in order.
    pub edges: Vec<EId>,
    /// Its interfaces by name (GarmentCode's `panel.interfaces`).
    pub interfaces: IndexMap<String, Interface>,
}

impl Panel {
    /// A panel of these edges, unplaced and unlabelled.
    pub fn new(name: &str, edges: Vec<EId>) -> Self {
        Self {
            name: name.to_string(),
            label: None,
            translation: [0.0; 3],
            rotation: IDENTITY,
            edges,
            interfaces: IndexMap::new(),
        }
    }

    /// A point of the panel's plane in 3-D (cm).
    pub fn point_3d(&self, p: P2) -> V3 {
        let q = mat_vec(&self.rotation, [p[0], p[1], 0.0]);
        [
            q[0] + self.translation[0],
            q[1] + self.translation[1],
            q[2] + self.translation[2],
        ]
    }

    /// The world normal of the panel's front (local +z for a counter-clockwise loop).
    pub fn normal(&self, sk: &Sketch) -> V3 {
        let poly = sk.linearized(&self.edges);
        let area: f64 = poly
            .windows(2)
            .map(|w| curve::cross(w[0], w[1]))
            .sum::<f64>();
        let z = mat_vec(&self.rotation, [0.0, 0.0, 1.0]);
        let s = if area >= 0.0 { 1.0 } else { -1.0 };
        z.map(|c| c * s)
    }

    /// GarmentCode's autonorm: the loop is reversed when the panel's front faces the world
    /// origin (`normal . translation < 0`).
    pub fn autonorm(&mut self, sk: &mut Sketch) {
        let n = self.normal(sk);
        let d: f64 = (0..3).map(|k| n[k] * self.translation[k]).sum();
        if d < 0.0 {
            sk.reverse_seq(&mut self.edges);
        }
    }

    /// Moves the panel by `d` (then [`Panel::autonorm`]).
    pub fn translate_by(&mut self, sk: &mut Sketch, d: V3) {
        for (t, dk) in self.translation.iter_mut().zip(d) {
            *t += dk;
        }
        self.autonorm(sk);
    }

    /// Moves the panel to `t` (then [`Panel::autonorm`]).
    pub fn translate_to(&mut self, sk: &mut Sketch, t: V3) {
        self.translation = t;
        self.autonorm(sk);
    }

    /// Rotates the panel by `r` (then [`Panel::autonorm`]).
    pub fn rotate_by(&mut self, sk: &mut Sketch, r: &M3) {
        self.rotation = mat_mul(r, &self.rotation);
        self.autonorm(sk);
    }

    /// Mirrors the panel across the world plane x = 0 (GarmentCode's `mirror`): the outline
    /// x -> -x (features flip), translation x negated, the 2nd and 3rd XYZ Euler angles negated.
    pub fn mirror(&mut self, sk: &mut Sketch) {
        sk.reflect_seq(&self.edges, [0.0, 0.0], [0.0, 1.0]);
        self.translation[0] = -self.translation[0];
        let [a, b, c] = euler_xyz_degrees(&self.rotation);
        self.rotation = mat_mul(&mat_mul(&rot_x(a), &rot_y(-b)), &rot_z(-c));
        self.autonorm(sk);
    }

    /// Moves the local origin to `p` (GarmentCode's `set_pivot`): the vertices shift by
    /// `trunc(p)` only (Python's int()), while with `replicate` the translation moves by the
    /// exact image of p: the panel moves by the fractional part, as GarmentCode's does.
    pub fn set_pivot(&mut self, sk: &mut Sketch, p: P2, replicate: bool) {
        if replicate {
            self.translation = self.point_3d(p);
        }
        let shift = [p[0].trunc(), p[1].trunc()];
        for v in sk.chain_vertices(&self.edges) {
            sk.v[v] = curve::sub(sk.v[v], shift);
        }
    }

    /// GarmentCode's `top_center_pivot`: the pivot moves (by whole centimetres, see
    /// [`Panel::set_pivot`]) to the side midpoint of the vertex box that is highest in 3-D.
    pub fn top_center_pivot(&mut self, sk: &mut Sketch) {
        let pts: Vec<P2> = sk
            .chain_vertices(&self.edges)
            .iter()
            .map(|&v| sk.v[v])
            .collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &pts {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let (mx, my) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
        let mut best = [mx, hi[1]];
        let mut best_y = f64::NEG_INFINITY;
        for q in [[mx, hi[1]], [mx, lo[1]], [hi[0], my], [lo[0], my]] {
            let y = self.point_3d(q)[1];
            if y > best_y {
                best_y = y;
                best = q;
            }
        }
        self.set_pivot(sk, best, false);
    }

    /// GarmentCode's `center_x`: shifts the translation so that the mean of the outline points
    /// (vertices and three inner points per curve) sits at world x = 0.
    pub fn center_x(&mut self, sk: &Sketch) {
        let mut pts = Vec::new();
        for &e in &self.edges {
            pts.push(sk.v[sk.e[e].start]);
            if !matches!(sk.e[e].shape, crate::sketch::Shape::Line) {
                let seg = sk.seg(e);
                match sk.e[e].shape {
                    crate::sketch::Shape::Bezier(_) => {
                        let l = seg.length();
                        pts.extend((1..4).map(|k| seg.point(seg.t_at_length(l * k as f64 / 4.0))));
                    }
                    _ => pts.extend((1..4).map(|k| seg.point(k as f64 / 4.0))),
                }
            }
        }
        let n = pts.len() as f64;
        let mean = [
            pts.iter().map(|p| p[0]).sum::<f64>() / n,
            pts.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
        self.translation[0] -= self.point_3d(mean)[0];
    }

    /// Height of the default-linearised outline (GarmentCode's Panel.length()).
    pub fn length(&self, sk: &Sketch) -> f64 {
        let ys: Vec<f64> = sk.linearized(&self.edges).iter().map(|p| p[1]).collect();
        ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - ys.iter().cloned().fold(f64::INFINITY, f64::min)
    }

    /// The 3-D box of the default-linearised outline.
    pub fn bbox_3d(&self, sk: &Sketch) -> (V3, V3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in sk.linearized(&self.edges) {
            let q = self.point_3d(p);
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        (lo, hi)
    }
}
