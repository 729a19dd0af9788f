//! 2-D vector helpers, edge-relative coordinates and GarmentCode's circular-arc conventions.
//! The curves themselves are the pattern crate's [`Curve`].

pub use garmentgen_pattern::geometry::{rel_to_abs, Curve};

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
            if let Curve::Arc { radius, sweep, .. } = a {
                assert!((a.length() - radius * sweep.abs()).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bezier_lengths_and_inverse() {
        // a quadratic's closed-form length
        let q = Curve::Quad([0.0, 0.0], [1.0, 2.0], [2.0, 0.0]);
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
        let c = Curve::Cubic([0.0, 0.0], [1.0, 3.0], [3.0, -2.0], [4.0, 1.0]);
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
