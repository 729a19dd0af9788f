//! Small helpers on section loops and planar curves.

use crate::hull::convex_hull;
use crate::section::Loop;

/// The loop's points projected on the horizontal (x, z) plane.
pub fn xz(l: &Loop) -> Vec<[f64; 2]> {
    l.points.iter().map(|p| [p[0], p[2]]).collect()
}

/// Tape-measure girth of a horizontal loop: the perimeter of its convex hull in (x, z).
pub fn horizontal_girth(l: &Loop) -> f64 {
    crate::hull::perimeter(&convex_hull(&xz(l)))
}

/// Where the loop's segments cross the plane `p[axis] = value` (including the closing segment
/// of a closed loop).
pub fn crossings(l: &Loop, axis: usize, value: f64) -> Vec<[f64; 3]> {
    let mut origin = [0.0; 3];
    let mut normal = [0.0; 3];
    origin[axis] = value;
    normal[axis] = 1.0;
    plane_crossings(l, origin, normal)
}

/// Where the loop's segments cross the plane through `origin` with normal `normal`.
pub fn plane_crossings(l: &Loop, origin: [f64; 3], normal: [f64; 3]) -> Vec<[f64; 3]> {
    let n = l.points.len();
    let m = if l.closed { n } else { n.saturating_sub(1) };
    let side = |p: [f64; 3]| {
        (p[0] - origin[0]) * normal[0]
            + (p[1] - origin[1]) * normal[1]
            + (p[2] - origin[2]) * normal[2]
    };
    let mut out = Vec::new();
    for i in 0..m {
        let a = l.points[i];
        let b = l.points[(i + 1) % n];
        let (da, db) = (side(a), side(b));
        if (da >= 0.0) != (db >= 0.0) {
            let t = da / (da - db);
            out.push([
                a[0] + t * (b[0] - a[0]),
                a[1] + t * (b[1] - a[1]),
                a[2] + t * (b[2] - a[2]),
            ]);
        }
    }
    out
}

/// The point of the loop nearest to `p`.
pub fn nearest_point(l: &Loop, p: [f64; 3]) -> [f64; 3] {
    let d2 = |q: &[f64; 3]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2);
    *l.points
        .iter()
        .min_by(|a, b| d2(a).total_cmp(&d2(b)))
        .expect("non-empty loop")
}

/// Clips a polyline (closed or not) to the half-space `dot(p - origin, normal) >= 0`, returning
/// the pieces that remain (each an open polyline).
pub fn clip(
    points: &[[f64; 3]],
    closed: bool,
    origin: [f64; 3],
    normal: [f64; 3],
) -> Vec<Vec<[f64; 3]>> {
    let side = |p: &[f64; 3]| {
        (p[0] - origin[0]) * normal[0]
            + (p[1] - origin[1]) * normal[1]
            + (p[2] - origin[2]) * normal[2]
    };
    let n = points.len();
    if n == 0 {
        return Vec::new();
    }
    let m = if closed { n } else { n - 1 };
    let mut pieces: Vec<Vec<[f64; 3]>> = Vec::new();
    let mut current: Vec<[f64; 3]> = Vec::new();
    if side(&points[0]) >= 0.0 {
        current.push(points[0]);
    }
    for i in 0..m {
        let a = points[i];
        let b = points[(i + 1) % n];
        let (da, db) = (side(&a), side(&b));
        let cut = |t: f64| {
            [
                a[0] + t * (b[0] - a[0]),
                a[1] + t * (b[1] - a[1]),
                a[2] + t * (b[2] - a[2]),
            ]
        };
        match (da >= 0.0, db >= 0.0) {
            (true, true) => current.push(b),
            (true, false) => {
                current.push(cut(da / (da - db)));
                pieces.push(std::mem::take(&mut current));
            }
            (false, true) => {
                current.push(cut(da / (da - db)));
                current.push(b);
            }
            (false, false) => {}
        }
    }
    if !current.is_empty() {
        pieces.push(current);
    }
    // a closed loop that starts inside: join the last piece with the first
    if closed && pieces.len() > 1 && side(&points[0]) >= 0.0 {
        let mut last = pieces.pop().unwrap();
        last.pop(); // repeats points[0]
        last.extend(pieces[0].iter().copied());
        pieces[0] = last;
    }
    pieces.retain(|p| p.len() >= 2);
    pieces
}

/// Partial convex hull: the hull of the points in the plane of coordinates (u, v), keeping
/// only the hull edges whose outward unit normal `n` has `dot(n, dominant) > min_cos`; returns
/// their total length.
pub fn partial_hull_length(points: &[[f64; 2]], dominant: [f64; 2], min_cos: f64) -> f64 {
    let h = convex_hull(points);
    let k = h.len();
    if k < 2 {
        return 0.0;
    }
    let dl = (dominant[0].powi(2) + dominant[1].powi(2)).sqrt();
    let dom = [dominant[0] / dl, dominant[1] / dl];
    let mut total = 0.0;
    for i in 0..k {
        let a = h[i];
        let b = h[(i + 1) % k];
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        if len == 0.0 {
            continue;
        }
        // counter-clockwise hull: the outward normal is the edge direction turned clockwise
        let nrm = [dy / len, -dx / len];
        if nrm[0] * dom[0] + nrm[1] * dom[1] > min_cos {
            total += len;
        }
    }
    total
}

/// Least-squares parabola through (x, y) samples; returns the abscissa of its vertex when the
/// parabola opens the way `maximum` asks for and the vertex lies within the samples' range.
pub fn parabola_vertex(samples: &[(f64, f64)], maximum: bool) -> Option<f64> {
    if samples.len() < 3 {
        return None;
    }
    let x0 = samples.iter().map(|s| s.0).sum::<f64>() / samples.len() as f64;
    // normal equations for y = a + b t + c t^2, t = x - x0
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    for &(x, y) in samples {
        let t = x - x0;
        let basis = [1.0, t, t * t];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += basis[i] * basis[j];
            }
            r[i] += basis[i] * y;
        }
    }
    let sol = solve3(m, r)?;
    let c = sol[2];
    if (maximum && c >= 0.0) || (!maximum && c <= 0.0) {
        return None;
    }
    let v = x0 - sol[1] / (2.0 * c);
    let lo = samples.iter().map(|s| s.0).fold(f64::INFINITY, f64::min);
    let hi = samples
        .iter()
        .map(|s| s.0)
        .fold(f64::NEG_INFINITY, f64::max);
    (v >= lo && v <= hi).then_some(v)
}

fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: [[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(m);
    if d.abs() < 1e-300 {
        return None;
    }
    let mut out = [0.0; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut a = m;
        for i in 0..3 {
            a[i][k] = r[i];
        }
        *o = det(a) / d;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_vertex_of_exact_samples() {
        let s: Vec<(f64, f64)> = (0..7)
            .map(|i| {
                let x = i as f64 * 0.1;
                (x, -(x - 0.27).powi(2) + 3.0)
            })
            .collect();
        let v = parabola_vertex(&s, true).unwrap();
        assert!((v - 0.27).abs() < 1e-9);
        assert!(parabola_vertex(&s, false).is_none());
    }

    #[test]
    fn clipping_a_closed_square_keeps_one_piece() {
        let sq = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let pieces = clip(&sq, true, [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]);
        assert_eq!(pieces.len(), 1);
        let len: f64 = pieces[0]
            .windows(2)
            .map(|w| garmentgen_mesh::norm(garmentgen_mesh::sub(w[1], w[0])))
            .sum();
        assert!((len - 2.0).abs() < 1e-12, "{len}");
        // starting outside
        let pieces = clip(&sq, true, [0.5, 0.0, 0.0], [-1.0, 0.0, 0.0]);
        assert_eq!(pieces.len(), 1);
    }
}
