//! Edge geometry in a panel's 2-D frame (cm): straight lines, quadratic and cubic Béziers with
//! edge-relative control points, and circular arcs.

use crate::spec::{Curvature, Panel};
use crate::PatternError;

pub type P2 = [f64; 2];

/// One edge as a curve.
#[derive(Clone, Debug)]
pub enum Curve {
    Line(P2, P2),
    Quad(P2, P2, P2),
    Cubic(P2, P2, P2, P2),
    /// Centre, radius, start angle, signed sweep (radians; positive = counter-clockwise).
    Arc {
        centre: P2,
        radius: f64,
        start: f64,
        sweep: f64,
    },
}

fn lerp(a: P2, b: P2, t: f64) -> P2 {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

fn dist(a: P2, b: P2) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
}

/// Edge-relative to absolute: `S + x e + y rot90(e)`.
pub fn rel_to_abs(s: P2, e: P2, p: P2) -> P2 {
    let d = [e[0] - s[0], e[1] - s[1]];
    [
        s[0] + p[0] * d[0] - p[1] * d[1],
        s[1] + p[0] * d[1] + p[1] * d[0],
    ]
}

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
                let r = radius.abs().max(d / 2.0);
                let h2 = r * r - d * d / 4.0;
                let h = if h2.abs() < 1e-3 {
                    0.0
                } else {
                    h2.max(0.0).sqrt()
                };
                let n = [-(e[1] - s[1]) / d, (e[0] - s[0]) / d]; // left of s->e
                let m = lerp(s, e, 0.5);
                let sigma = if *right { -1.0 } else { 1.0 };
                let off = sigma * if *large_arc { h } else { -h };
                let centre = [m[0] + off * n[0], m[1] + off * n[1]];
                let a0 = (s[1] - centre[1]).atan2(s[0] - centre[0]);
                let a1 = (e[1] - centre[1]).atan2(e[0] - centre[0]);
                let tau = 2.0 * std::f64::consts::PI;
                let ccw = (a1 - a0).rem_euclid(tau);
                let sweep = if *right { ccw } else { ccw - tau };
                Curve::Arc {
                    centre,
                    radius: r,
                    start: a0,
                    sweep,
                }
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

    pub fn length(&self) -> f64 {
        match *self {
            Curve::Line(a, b) => dist(a, b),
            Curve::Arc { radius, sweep, .. } => radius * sweep.abs(),
            _ => *self.table().last().unwrap(),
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
