//! Curves in absolute panel coordinates: evaluation, arc length (adaptive Gauss–Legendre),
//! the parameter at a given length, and splitting.

use crate::P2;

pub fn add(a: P2, b: P2) -> P2 {
    [a[0] + b[0], a[1] + b[1]]
}
pub fn sub(a: P2, b: P2) -> P2 {
    [a[0] - b[0], a[1] - b[1]]
}
pub fn scale(a: P2, s: f64) -> P2 {
    [a[0] * s, a[1] * s]
}
pub fn dot(a: P2, b: P2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
pub fn cross(a: P2, b: P2) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
pub fn norm(a: P2) -> f64 {
    dot(a, a).sqrt()
}
pub fn lerp(a: P2, b: P2, t: f64) -> P2 {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}
/// 90° counter-clockwise, same length.
pub fn rot90(a: P2) -> P2 {
    [-a[1], a[0]]
}

/// Edge-relative to absolute: `S + x e + y rot90(e)` with `e = E - S`.
pub fn rel_to_abs(s: P2, e: P2, p: P2) -> P2 {
    let d = sub(e, s);
    add(s, add(scale(d, p[0]), scale(rot90(d), p[1])))
}

/// Absolute to edge-relative.
pub fn abs_to_rel(s: P2, e: P2, p: P2) -> P2 {
    let d = sub(e, s);
    let l2 = dot(d, d);
    let q = sub(p, s);
    [dot(q, d) / l2, cross(d, q) / l2]
}

/// One curve, parameter t in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Seg {
    Line(P2, P2),
    Quad(P2, P2, P2),
    Cubic(P2, P2, P2, P2),
    /// Centre, radius, start angle, signed sweep (radians, positive counter-clockwise);
    /// uniform in angle, hence in arc length.
    Arc {
        centre: P2,
        radius: f64,
        start: f64,
        sweep: f64,
    },
}

/// 10-point Gauss–Legendre nodes and weights on [-1, 1].
const GL: [(f64, f64); 5] = [
    (0.148_874_338_981_631_2, 0.295_524_224_714_752_9),
    (0.433_395_394_129_247_2, 0.269_266_719_309_996_4),
    (0.679_409_568_299_024_4, 0.219_086_362_515_982_04),
    (0.865_063_366_688_984_5, 0.149_451_349_150_580_6),
    (0.973_906_528_517_171_7, 0.066_671_344_308_688_14),
];

impl Seg {
    pub fn start(&self) -> P2 {
        self.point(0.0)
    }
    pub fn end(&self) -> P2 {
        self.point(1.0)
    }

    pub fn point(&self, t: f64) -> P2 {
        match *self {
            Seg::Line(a, b) => lerp(a, b, t),
            Seg::Quad(a, c, b) => lerp(lerp(a, c, t), lerp(c, b, t), t),
            Seg::Cubic(a, c1, c2, b) => {
                let (p, q, r) = (lerp(a, c1, t), lerp(c1, c2, t), lerp(c2, b, t));
                lerp(lerp(p, q, t), lerp(q, r, t), t)
            }
            Seg::Arc {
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

    pub fn derivative(&self, t: f64) -> P2 {
        match *self {
            Seg::Line(a, b) => sub(b, a),
            Seg::Quad(a, c, b) => add(scale(sub(c, a), 2.0 * (1.0 - t)), scale(sub(b, c), 2.0 * t)),
            Seg::Cubic(a, c1, c2, b) => {
                let u = 1.0 - t;
                add(
                    add(
                        scale(sub(c1, a), 3.0 * u * u),
                        scale(sub(c2, c1), 6.0 * u * t),
                    ),
                    scale(sub(b, c2), 3.0 * t * t),
                )
            }
            Seg::Arc {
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
    pub fn length_between(&self, t0: f64, t1: f64) -> f64 {
        match *self {
            Seg::Line(a, b) => norm(sub(b, a)) * (t1 - t0),
            Seg::Arc { radius, sweep, .. } => radius * sweep.abs() * (t1 - t0),
            _ => {
                let whole = self.speed_integral(t0, t1);
                self.adaptive(t0, t1, whole, 20)
            }
        }
    }

    pub fn length(&self) -> f64 {
        self.length_between(0.0, 1.0)
    }

    /// The parameter at arc length `s` from the start (bisection to |s(t) - s| < 1e-10, as
    /// GarmentCode's `ilength(s, s_tol=1e-10)`; exact for lines and arcs).
    pub fn t_at_length(&self, s: f64) -> f64 {
        let total = self.length();
        if total <= 0.0 {
            return 0.0;
        }
        match self {
            Seg::Line(..) | Seg::Arc { .. } => (s / total).clamp(0.0, 1.0),
            _ => {
                let (mut lo, mut hi) = (0.0, 1.0);
                let mut t = (s / total).clamp(0.0, 1.0);
                for _ in 0..200 {
                    let l = self.length_between(0.0, t);
                    if (l - s).abs() < 1e-10 {
                        break;
                    }
                    if l < s {
                        lo = t;
                    } else {
                        hi = t;
                    }
                    t = 0.5 * (lo + hi);
                }
                t
            }
        }
    }

    /// The pieces [0, t] and [t, 1].
    pub fn split(&self, t: f64) -> (Seg, Seg) {
        match *self {
            Seg::Line(a, b) => {
                let m = lerp(a, b, t);
                (Seg::Line(a, m), Seg::Line(m, b))
            }
            Seg::Quad(a, c, b) => {
                let (p, q) = (lerp(a, c, t), lerp(c, b, t));
                let m = lerp(p, q, t);
                (Seg::Quad(a, p, m), Seg::Quad(m, q, b))
            }
            Seg::Cubic(a, c1, c2, b) => {
                let (p, q, r) = (lerp(a, c1, t), lerp(c1, c2, t), lerp(c2, b, t));
                let (u, v) = (lerp(p, q, t), lerp(q, r, t));
                let m = lerp(u, v, t);
                (Seg::Cubic(a, p, u, m), Seg::Cubic(m, v, r, b))
            }
            Seg::Arc {
                centre,
                radius,
                start,
                sweep,
            } => (
                Seg::Arc {
                    centre,
                    radius,
                    start,
                    sweep: sweep * t,
                },
                Seg::Arc {
                    centre,
                    radius,
                    start: start + sweep * t,
                    sweep: sweep * (1.0 - t),
                },
            ),
        }
    }

    /// Signed curvature at t.
    pub fn curvature(&self, t: f64) -> f64 {
        let d1 = self.derivative(t);
        let d2 = match *self {
            Seg::Line(..) => [0.0, 0.0],
            Seg::Quad(a, c, b) => scale(add(sub(b, scale(c, 2.0)), a), 2.0),
            Seg::Cubic(a, c1, c2, b) => add(
                scale(add(sub(c2, scale(c1, 2.0)), a), 6.0 * (1.0 - t)),
                scale(add(sub(b, scale(c2, 2.0)), c1), 6.0 * t),
            ),
            Seg::Arc {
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
}

/// The circular arc from `s` to `e` whose midpoint has edge-relative y `cy` (GarmentCode's
/// CircleEdge): cy > 0 bulges to the left of s -> e.
pub fn arc_from_cy(s: P2, e: P2, cy: f64) -> Seg {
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
    Seg::Arc {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_from_cy_passes_through_its_ends_and_midpoint() {
        for cy in [0.1, 0.45, 0.5, 0.8, -0.2, -1.3] {
            let (s, e) = ([1.0, 2.0], [4.0, 6.0]);
            let a = arc_from_cy(s, e, cy);
            let near = |p: P2, q: P2| norm(sub(p, q)) < 1e-9;
            assert!(near(a.start(), s) && near(a.end(), e), "{cy}");
            assert!(near(a.point(0.5), rel_to_abs(s, e, [0.5, cy])), "{cy}");
            let (r, large, right) = arc_flags(s, e, cy);
            assert!(
                (cy_from_radius(s, e, r, large, right) - cy).abs() < 1e-9,
                "{cy}"
            );
            assert_eq!(right, cy < 0.0);
            // length = radius x angle
            if let Seg::Arc { radius, sweep, .. } = a {
                assert!((a.length() - radius * sweep.abs()).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bezier_lengths_and_inverse() {
        // a quadratic's closed-form length
        let q = Seg::Quad([0.0, 0.0], [1.0, 2.0], [2.0, 0.0]);
        let want = {
            // |B'(t)| = 2 |(1-2t, 2 - 4t)| ... integrate numerically at high resolution
            let n = 200_000;
            (0..n)
                .map(|i| {
                    norm(sub(
                        q.point((i + 1) as f64 / n as f64),
                        q.point(i as f64 / n as f64),
                    ))
                })
                .sum::<f64>()
        };
        assert!((q.length() - want).abs() < 1e-8, "{} {want}", q.length());
        let c = Seg::Cubic([0.0, 0.0], [1.0, 3.0], [3.0, -2.0], [4.0, 1.0]);
        let l = c.length();
        for f in [0.1, 0.37, 0.5, 0.93] {
            let t = c.t_at_length(f * l);
            assert!((c.length_between(0.0, t) - f * l).abs() < 1e-9);
            let (a, b) = c.split(t);
            assert!((a.length() + b.length() - l).abs() < 1e-9);
            assert!(norm(sub(a.end(), c.point(t))) < 1e-12);
        }
    }
}
