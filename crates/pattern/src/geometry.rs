//! Edge geometry in a panel's 2-D frame (cm): straight lines, quadratic and cubic Béziers with
//! edge-relative control points, and circular arcs.

use crate::spec::{Curvature, Panel};
use crate::PatternError;

/// A point or vector in a panel's plane (cm).
pub type P2 = [f64; 2];

/// One edge as a curve, parameter t in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Curve {
    /// A line from the first point to the second.
    Line(P2, P2),
    /// A quadratic Bézier: start, control point, end.
    Quad(P2, P2, P2),
    /// A cubic Bézier: start, two control points, end.
    Cubic(P2, P2, P2, P2),
    /// Centre, radius, start angle, signed sweep (radians; positive = counter-clockwise).
    Arc {
        /// The circle's centre.
        centre: P2,
        /// Its radius (cm).
        radius: f64,
        /// The start's angle (radians).
        start: f64,
        /// The signed sweep to the end (radians).
        sweep: f64,
    },
}

/// a + b.
#[inline]
pub fn add(a: P2, b: P2) -> P2 {
    [a[0] + b[0], a[1] + b[1]]
}
/// a - b.
#[inline]
pub fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
/// a * s.
#[inline]
pub fn scale(a: P2, s: f64) -> P2 {
    [a[0] * s, a[1] * s]
}
/// The dot product.
#[inline]
pub fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
/// The z component of the cross product (positive: b is counter-clockwise of a).
#[inline]
pub fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
/// The Euclidean length.
#[inline]
pub fn norm(a: P2) -> f64 {
    dot(a, a).sqrt()
}
/// The point a fraction t of the way from a to b.
#[inline]
pub fn lerp(a: P2, b: P2, t: f64) -> P2 {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}
/// 90° counter-clockwise, same length.
#[inline]
pub fn rot90(a: P2) -> P2 {
    [-a[1], a[0]]
}

/// Absolute to edge-relative.
pub fn abs_to_rel(s: P2, e: P2, p: P2) -> P2 {
    let d = sub(e, s);
    let l2 = dot(d, d);
    let q = sub(p, s);
    [dot(q, d) / l2, cross(d, q) / l2]
}

/// The circular arc from `s` to `e` whose midpoint has edge-relative y `cy` (GarmentCode's
/// CircleEdge): cy > 0 bulges to the left of s -> e.
pub fn arc_from_cy(s: P2, e: P2, cy: f64) -> Curve {
    let d = sub(e, s);
    let len = norm(d);
    let rho = (0.25 + cy * cy) / (2.0 * cy.abs());
    // centre at relative (0.5, k), k = cy - sign(cy) rho
    let k = cy - cy.signum() * rho;
    let centre = rel_to_abs(s, e, [0.5, k]);
    let radius = rho * len;
    let theta = 2.0 * (1.0 / (2.0 * rho)).clamp(-1.0, 1.0).asin();
    let mag = if cy.abs() > rho {
        2.0 * std::f64::consts::PI - theta
    } else {
        theta
    };
    let a0 = (s[1] - centre[1]).atan2(s[0] - centre[0]);
    Curve::Arc {
        centre,
        radius,
        start: a0,
        sweep: if cy < 0.0 { mag } else { -mag },
    }
}

/// GarmentCode's arc serialisation: (radius, large_arc, right) of the arc through s, e with
/// relative midpoint height cy.
pub fn arc_flags(s: P2, e: P2, cy: f64) -> (f64, bool, bool) {
    let rho = (0.25 + cy * cy) / (2.0 * cy.abs());
    (rho * norm(sub(e, s)), cy.abs() > rho, cy < 0.0)
}

/// The relative midpoint height of the arc from s to e with radius `r` (GarmentCode's
/// `from_points_radius`; `right`: the arc bulges to the right of s -> e).
pub fn cy_from_radius(s: P2, e: P2, r: f64, large_arc: bool, right: bool) -> f64 {
    let d = norm(sub(e, s));
    let h2 = r * r - d * d / 4.0;
    let h = if h2.abs() < 1e-3 { 0.0 } else { h2.sqrt() };
    let sag = if large_arc { r + h } else { r - h };
    let cy = sag / d;
    if right {
        -cy
    } else {
        cy
    }
}

fn dist(a: P2, b: P2) -> f64 {
    norm(sub(b, a))
}

/// Edge-relative to absolute: `S + x e + y rot90(e)`.
pub fn rel_to_abs(s: P2, e: P2, p: P2) -> P2 {
    let d = [e[0] - s[0], e[1] - s[1]];
    [
        s[0] + p[0] * d[0] - p[1] * d[1],
        s[1] + p[0] * d[1] + p[1] * d[0],
    ]
}

/// 10-point Gauss–Legendre nodes and weights on [-1, 1].
const GL: [(f64, f64); 5] = [
    (0.148_874_338_981_631_2, 0.295_524_224_714_752_9),
    (0.433_395_394_129_247_2, 0.269_266_719_309_996_4),
    (0.679_409_568_299_024_4, 0.219_086_362_515_982_04),
    (0.865_063_366_688_984_5, 0.149_451_349_150_580_6),
    (0.973_906_528_517_171_7, 0.066_671_344_308_688_14),
];

/// Samples used to tabulate arc length of Béziers.
const TABLE: usize = 1024;

impl Curve {
    /// The curve of edge `k` of `panel` (`panel_name` for messages).
    pub fn of_edge(panel_name: &str, panel: &Panel, k: usize) -> Result<Curve, PatternError> {
        let edge = &panel.edges[k];
        let at = |i: usize| {
            panel.vertices.get(i).copied().ok_or_else(|| {
                PatternError::at(
                    panel_name,
                    Some(k),
                    format!(
                        "endpoint {i} is not a vertex (the panel has {})",
                        panel.vertices.len()
                    ),
                )
            })
        };
        let (s, e) = (at(edge.endpoints[0])?, at(edge.endpoints[1])?);
        let d = dist(s, e);
        if d < 1e-6 {
            return Err(PatternError::at(
                panel_name,
                Some(k),
                format!(
                    "zero-length edge ({} -> {} at {:?})",
                    edge.endpoints[0], edge.endpoints[1], s
                ),
            ));
        }
        Ok(match &edge.curvature {
            None => Curve::Line(s, e),
            Some(Curvature::Quadratic(c)) | Some(Curvature::LegacyQuadratic(c)) => {
                Curve::Quad(s, rel_to_abs(s, e, *c), e)
            }
            Some(Curvature::Cubic(a, b)) => {
                Curve::Cubic(s, rel_to_abs(s, e, *a), rel_to_abs(s, e, *b), e)
            }
            Some(Curvature::Circle {
                radius,
                large_arc,
                right,
            }) => {
                // a radius shorter than half the chord reads as the half circle
                let r = radius.abs().max(d / 2.0);
                arc_from_cy(s, e, cy_from_radius(s, e, r, *large_arc, *right))
            }
            Some(Curvature::Other(v)) => {
                return Err(PatternError::at(
                    panel_name,
                    Some(k),
                    format!("unknown curvature {v}"),
                ));
            }
        })
    }

    /// The point at parameter t in [0, 1].
    #[inline]
    pub fn point(&self, t: f64) -> P2 {
        match *self {
            Curve::Line(a, b) => lerp(a, b, t),
            Curve::Quad(a, c, b) => lerp(lerp(a, c, t), lerp(c, b, t), t),
            Curve::Cubic(a, c1, c2, b) => {
                let (p, q, r) = (lerp(a, c1, t), lerp(c1, c2, t), lerp(c2, b, t));
                lerp(lerp(p, q, t), lerp(q, r, t), t)
            }
            Curve::Arc {
                centre,
                radius,
                start,
                sweep,
            } => {
                let a = start + t * sweep;
                [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
            }
        }
    }

    /// Cumulative arc length at TABLE+1 uniform parameter values (Béziers).
    fn table(&self) -> Vec<f64> {
        let mut acc = vec![0.0; TABLE + 1];
        let mut prev = self.point(0.0);
        for (i, slot) in acc.iter_mut().enumerate().skip(1) {
            let p = self.point(i as f64 / TABLE as f64);
            *slot = dist(prev, p);
            prev = p;
        }
        for i in 1..=TABLE {
            acc[i] += acc[i - 1];
        }
        acc
    }

    /// Arc length (adaptive Gauss–Legendre for Béziers, to about 1e-12 relative).
    #[inline]
    pub fn length(&self) -> f64 {
        self.length_between(0.0, 1.0)
    }

    /// The curve's start.
    pub fn start(&self) -> P2 {
        self.point(0.0)
    }
    /// The curve's end.
    pub fn end(&self) -> P2 {
        self.point(1.0)
    }

    /// The derivative with respect to t at t.
    #[inline]
    pub fn derivative(&self, t: f64) -> P2 {
        match *self {
            Curve::Line(a, b) => sub(b, a),
            Curve::Quad(a, c, b) => {
                add(scale(sub(c, a), 2.0 * (1.0 - t)), scale(sub(b, c), 2.0 * t))
            }
            Curve::Cubic(a, c1, c2, b) => {
                let u = 1.0 - t;
                add(
                    add(
                        scale(sub(c1, a), 3.0 * u * u),
                        scale(sub(c2, c1), 6.0 * u * t),
                    ),
                    scale(sub(b, c2), 3.0 * t * t),
                )
            }
            Curve::Arc {
                radius,
                start,
                sweep,
                ..
            } => {
                let a = start + t * sweep;
                [-radius * sweep * a.sin(), radius * sweep * a.cos()]
            }
        }
    }

    #[inline]
    fn speed_integral(&self, t0: f64, t1: f64) -> f64 {
        let (m, h) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
        GL.iter()
            .map(|&(x, w)| {
                w * (norm(self.derivative(m - h * x)) + norm(self.derivative(m + h * x)))
            })
            .sum::<f64>()
            * h
    }

    fn adaptive(&self, t0: f64, t1: f64, whole: f64, depth: u32) -> f64 {
        let m = 0.5 * (t0 + t1);
        let (a, b) = (self.speed_integral(t0, m), self.speed_integral(m, t1));
        if depth == 0 || (a + b - whole).abs() <= 1e-12 * (1.0 + whole.abs()) {
            a + b
        } else {
            self.adaptive(t0, m, a, depth - 1) + self.adaptive(m, t1, b, depth - 1)
        }
    }

    /// Arc length from t0 to t1 (to about 1e-12 relative for Béziers).
    #[inline]
    pub fn length_between(&self, t0: f64, t1: f64) -> f64 {
        match *self {
            Curve::Line(a, b) => norm(sub(b, a)) * (t1 - t0),
            Curve::Arc { radius, sweep, .. } => radius * sweep.abs() * (t1 - t0),
            _ => {
                let whole = self.speed_integral(t0, t1);
                self.adaptive(t0, t1, whole, 20)
            }
        }
    }

    /// The parameter at arc length `s` from the start (bisection to |s(t) - s| < 1e-10, as
    /// GarmentCode's `ilength(s, s_tol=1e-10)`; exact for lines and arcs).
    pub fn t_at_length(&self, s: f64) -> f64 {
        let total = self.length();
        if total <= 0.0 {
            return 0.0;
        }
        match self {
            Curve::Line(..) | Curve::Arc { .. } => (s / total).clamp(0.0, 1.0),
            _ => {
                // Newton steps on s(t) (its derivative is the speed), kept inside a shrinking
                // bracket; bisection where a step would leave it
                let (mut lo, mut hi) = (0.0, 1.0);
                let mut t = (s / total).clamp(0.0, 1.0);
                for _ in 0..100 {
                    let l = self.length_between(0.0, t);
                    if (l - s).abs() < 1e-10 {
                        break;
                    }
                    if l < s {
                        lo = t;
                    } else {
                        hi = t;
                    }
                    let speed = norm(self.derivative(t));
                    let next = t - (l - s) / speed;
                    t = if speed > 0.0 && next > lo && next < hi {
                        next
                    } else {
                        0.5 * (lo + hi)
                    };
                }
                t
            }
        }
    }

    /// The pieces [0, t] and [t, 1].
    pub fn split(&self, t: f64) -> (Curve, Curve) {
        match *self {
            Curve::Line(a, b) => {
                let m = lerp(a, b, t);
                (Curve::Line(a, m), Curve::Line(m, b))
            }
            Curve::Quad(a, c, b) => {
                let (p, q) = (lerp(a, c, t), lerp(c, b, t));
                let m = lerp(p, q, t);
                (Curve::Quad(a, p, m), Curve::Quad(m, q, b))
            }
            Curve::Cubic(a, c1, c2, b) => {
                let (p, q, r) = (lerp(a, c1, t), lerp(c1, c2, t), lerp(c2, b, t));
                let (u, v) = (lerp(p, q, t), lerp(q, r, t));
                let m = lerp(u, v, t);
                (Curve::Cubic(a, p, u, m), Curve::Cubic(m, v, r, b))
            }
            Curve::Arc {
                centre,
                radius,
                start,
                sweep,
            } => (
                Curve::Arc {
                    centre,
                    radius,
                    start,
                    sweep: sweep * t,
                },
                Curve::Arc {
                    centre,
                    radius,
                    start: start + sweep * t,
                    sweep: sweep * (1.0 - t),
                },
            ),
        }
    }

    /// Signed curvature at t.
    #[inline]
    pub fn curvature(&self, t: f64) -> f64 {
        let d1 = self.derivative(t);
        let d2 = match *self {
            Curve::Line(..) => [0.0, 0.0],
            Curve::Quad(a, c, b) => scale(add(sub(b, scale(c, 2.0)), a), 2.0),
            Curve::Cubic(a, c1, c2, b) => add(
                scale(add(sub(c2, scale(c1, 2.0)), a), 6.0 * (1.0 - t)),
                scale(add(sub(b, scale(c2, 2.0)), c1), 6.0 * t),
            ),
            Curve::Arc {
                radius,
                start,
                sweep,
                ..
            } => {
                let a = start + t * sweep;
                [
                    -radius * sweep * sweep * a.cos(),
                    -radius * sweep * sweep * a.sin(),
                ]
            }
        };
        let s = norm(d1);
        if s == 0.0 {
            0.0
        } else {
            cross(d1, d2) / (s * s * s)
        }
    }

    /// `n` points uniformly spaced in arc length, both ends included (n >= 2).
    pub fn sample(&self, n: usize) -> Vec<P2> {
        let n = n.max(2);
        match self {
            Curve::Line(..) | Curve::Arc { .. } => (0..n)
                .map(|i| self.point(i as f64 / (n - 1) as f64))
                .collect(),
            _ => {
                let table = self.table();
                let total = table[TABLE];
                (0..n)
                    .map(|i| {
                        if i == 0 {
                            return self.point(0.0);
                        }
                        if i == n - 1 {
                            return self.point(1.0);
                        }
                        let target = total * i as f64 / (n - 1) as f64;
                        let k = table.partition_point(|&l| l < target).clamp(1, TABLE);
                        let (l0, l1) = (table[k - 1], table[k]);
                        let f = if l1 > l0 {
                            (target - l0) / (l1 - l0)
                        } else {
                            0.0
                        };
                        self.point((k as f64 - 1.0 + f) / TABLE as f64)
                    })
                    .collect()
            }
        }
    }

    /// Signed area between the curve and its chord, by the shoelace formula over a fine
    /// polyline (for panel areas).
    pub fn polyline(&self, segments: usize) -> Vec<P2> {
        (0..=segments)
            .map(|i| self.point(i as f64 / segments as f64))
            .collect()
    }
}

/// Signed area of a closed polygon (positive counter-clockwise).
pub fn signed_area(poly: &[P2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (p, q) = (poly[i], poly[(i + 1) % n]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum::<f64>()
        / 2.0
}

/// The panel's outline as a closed polyline (each edge with `per_edge` segments, the closing
/// point left out).
pub fn outline(name: &str, panel: &Panel, per_edge: usize) -> Result<Vec<P2>, PatternError> {
    let mut out = Vec::new();
    for k in 0..panel.edges.len() {
        let c = Curve::of_edge(name, panel, k)?;
        let pts = c.polyline(per_edge);
        out.extend_from_slice(&pts[..pts.len() - 1]);
    }
    Ok(out)
}

/// Rotation `Rz Ry Rx` of Euler angles in degrees (the reader convention of GarmentCode).
pub fn rotation_matrix(deg: [f64; 3]) -> [[f64; 3]; 3] {
    let (sx, cx) = deg[0].to_radians().sin_cos();
    let (sy, cy) = deg[1].to_radians().sin_cos();
    let (sz, cz) = deg[2].to_radians().sin_cos();
    // Rz * Ry * Rx
    [
        [cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx],
        [sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx],
        [-sy, cy * sx, cy * cx],
    ]
}

/// A panel-local point placed in 3-D (cm).
pub fn place(panel: &Panel, p: P2) -> [f64; 3] {
    let r = rotation_matrix(panel.rotation);
    let t = panel.translation;
    [
        r[0][0] * p[0] + r[0][1] * p[1] + t[0],
        r[1][0] * p[0] + r[1][1] * p[1] + t[1],
        r[2][0] * p[0] + r[2][1] * p[1] + t[2],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{Edge, Panel};

    fn panel(curv: Option<Curvature>) -> Panel {
        Panel {
            translation: [0.0; 3],
            rotation: [0.0; 3],
            vertices: vec![[0.0, 0.0], [10.0, 0.0]],
            edges: vec![Edge {
                endpoints: [0, 1],
                curvature: curv,
                label: None,
                extra: Default::default(),
            }],
            label: None,
            extra: Default::default(),
        }
    }

    #[test]
    fn arcs_bulge_the_documented_way_and_have_exact_lengths() {
        // a half circle of radius 5 bulging right of (0,0)->(10,0): through (5,-5)
        let c = Curve::of_edge(
            "p",
            &panel(Some(Curvature::Circle {
                radius: 5.0,
                large_arc: false,
                right: true,
            })),
            0,
        )
        .unwrap();
        let m = c.point(0.5);
        assert!(
            (m[0] - 5.0).abs() < 1e-9 && (m[1] + 5.0).abs() < 1e-9,
            "{m:?}"
        );
        assert!((c.length() - 5.0 * std::f64::consts::PI).abs() < 1e-9);
        // a small arc bulging left: radius 10, sagitta 10 - sqrt(75)
        let c = Curve::of_edge(
            "p",
            &panel(Some(Curvature::Circle {
                radius: 10.0,
                large_arc: false,
                right: false,
            })),
            0,
        )
        .unwrap();
        let m = c.point(0.5);
        assert!((m[1] - (10.0 - 75f64.sqrt())).abs() < 1e-9, "{m:?}");
        let end = c.point(1.0);
        assert!((end[0] - 10.0).abs() < 1e-9 && end[1].abs() < 1e-9);
        // large arc: the long way round
        let c = Curve::of_edge(
            "p",
            &panel(Some(Curvature::Circle {
                radius: 10.0,
                large_arc: true,
                right: false,
            })),
            0,
        )
        .unwrap();
        assert!(c.length() > 10.0 * std::f64::consts::PI);
    }

    #[test]
    fn bezier_samples_are_uniform_in_arc_length() {
        let c = Curve::of_edge(
            "p",
            &panel(Some(Curvature::Cubic([0.2, 0.6], [0.7, -0.4]))),
            0,
        )
        .unwrap();
        let pts = c.sample(21);
        let seg: Vec<f64> = pts.windows(2).map(|w| dist(w[0], w[1])).collect();
        let mean = seg.iter().sum::<f64>() / seg.len() as f64;
        assert!(
            seg.iter().all(|s| (s - mean).abs() < 0.01 * mean),
            "{seg:?}"
        );
        // 20 chords of the curve are a little shorter than the curve
        let chords = seg.iter().sum::<f64>();
        assert!(
            chords < c.length() && chords > 0.995 * c.length(),
            "{chords} vs {}",
            c.length()
        );
    }
}
