//! 2-D vector helpers, edge-relative coordinates, GarmentCode's circular-arc conventions and
//! the curves themselves: the pattern crate's, re-exported here for the constructions.

pub use garmentgen_pattern::geometry::{
    abs_to_rel, add, arc_flags, arc_from_cy, cross, cy_from_radius, dot, lerp, norm, rel_to_abs,
    rot90, scale, sub, Curve,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::P2;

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
