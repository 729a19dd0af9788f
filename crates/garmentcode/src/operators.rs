//! GarmentCode's operators that change panel outlines (`operators.py`).

use crate::curve::{self, Curve};
use crate::sketch::{EId, Sketch};
use crate::{BuildError, P2};

/// GarmentCode's `EdgeSeqFactory.dart_shape`: (0, 0) -> (w/2, -depth) -> (w, 0), as a new
/// chain. With `side_len` instead of a depth, the depth makes sides of that length.
pub fn dart_shape(
    sk: &mut Sketch,
    width: f64,
    depth: Option<f64>,
    side_len: Option<f64>,
) -> Result<Vec<EId>, BuildError> {
    let depth = match (depth, side_len) {
        (Some(d), _) => d,
        (None, Some(s)) => {
            if width / 2.0 > s {
                return Err(BuildError::Geometry(format!(
                    "dart sides of {s} cm cannot span {width} cm"
                )));
            }
            (s * s - width * width / 4.0).sqrt()
        }
        (None, None) => {
            return Err(BuildError::Geometry(
                "a dart needs a depth or a side length".into(),
            ))
        }
    };
    sk.polyline(&[[0.0, 0.0], [width / 2.0, -depth], [width, 0.0]], false)
}

/// What [`cut_into_edge`] made.
#[derive(Clone, Debug)]
pub struct Cut {
    /// What replaces the base edge, in order: the base before the cut, the shape, the base after.
    pub all: Vec<EId>,
    /// The inserted shape (a copy of the one given).
    pub shape: Vec<EId>,
    /// The remaining pieces of the base edge.
    pub leftovers: Vec<EId>,
}

/// Where on `seg` two points at equal distance from P(t0) are `w` apart: returns (s0, s1) with
/// |P(t0 + s0) - P(t0 - s1)| = w and |P(t0 + s0) - P(t0)| = |P(t0 - s1) - P(t0)|, the
/// solution GarmentCode's minimisation looks for (exact for straight edges).
fn symmetric_span(seg: &Curve, t0: f64, w: f64) -> Option<(f64, f64)> {
    if let Curve::Line(a, b) = seg {
        let s = w / (2.0 * curve::norm(curve::sub(*b, *a)));
        return Some((s, s));
    }
    let p0 = seg.point(t0);
    let dist = |t: f64| curve::norm(curve::sub(seg.point(t), p0));
    // the parameter offset in direction `dir` at distance rho from P(t0)
    let reach = |rho: f64, dir: f64| -> Option<f64> {
        let (mut lo, mut hi) = (0.0, 1.0);
        if dist(t0 + dir * hi) < rho {
            return None;
        }
        // 60 halvings: below 1e-18, past f64 resolution on [0, 1]
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if dist(t0 + dir * m) < rho {
                lo = m;
            } else {
                hi = m;
            }
        }
        Some(0.5 * (lo + hi))
    };
    let chord = |rho: f64| -> Option<(f64, f64, f64)> {
        let (s0, s1) = (reach(rho, 1.0)?, reach(rho, -1.0)?);
        Some((
            curve::norm(curve::sub(seg.point(t0 + s0), seg.point(t0 - s1))),
            s0,
            s1,
        ))
    };
    let (mut lo, mut hi) = (0.0, w);
    let mut best = None;
    for _ in 0..60 {
        let m = 0.5 * (lo + hi);
        match chord(m) {
            Some((c, s0, s1)) => {
                best = Some((s0, s1));
                if c < w {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            None => hi = m,
        }
    }
    best
}

/// GarmentCode's `cut_into_edge` (single shape): inserts a copy of the chain `shape` into edge
/// `base`, its ends on the edge, centred `offset` cm from the edge's start, on the edge's right
/// (`right`) or left side. Leaves the base edge unused; the caller substitutes `all` for it.
pub fn cut_into_edge(
    sk: &mut Sketch,
    shape: &[EId],
    base: EId,
    offset: f64,
    right: bool,
) -> Result<Cut, BuildError> {
    const TOL: f64 = 1e-2;
    let (new, _) = sk.copy_chain(shape);
    let first = sk.e[new[0]].start;
    let last = sk.e[*new.last().unwrap()].end;
    let origin = sk.v[first];
    sk.translate_seq(&new, curve::scale(origin, -1.0));
    let shortcut = curve::sub(sk.v[last], sk.v[first]);
    let w = curve::norm(shortcut);
    let seg = sk.seg(base);
    let len = seg.length();
    if offset < w / 2.0 - TOL || offset > len - w / 2.0 + TOL {
        return Err(BuildError::Geometry(format!(
            "a cut {w:.3} cm wide does not fit {offset:.3} cm along an edge of {len:.3} cm"
        )));
    }
    let t0 = seg.t_at_length(offset);
    let (s0, s1) = symmetric_span(&seg, t0, w)
        .ok_or_else(|| BuildError::Geometry("the cut does not fit on its curved edge".into()))?;
    if t0 + s0 > 1.0 + TOL || t0 - s1 < -TOL {
        return Err(BuildError::Geometry(
            "the cut runs past the end of its edge".into(),
        ));
    }
    let (t_in, t_fin) = (t0 - s1, t0 + s0);
    let (base_start, base_end) = (sk.e[base].start, sk.e[base].end);
    let ins: P2 = if t_in <= TOL {
        sk.v[base_start]
    } else {
        seg.point(t_in)
    };
    let fin: P2 = if t_fin >= 1.0 - TOL {
        sk.v[base_end]
    } else {
        seg.point(t_fin)
    };
    // turn the shape onto the chord and move it there
    let target = curve::sub(fin, ins);
    let angle = curve::cross(shortcut, target).atan2(curve::dot(shortcut, target));
    sk.rotate_seq(&new, [0.0, 0.0], angle);
    sk.translate_seq(&new, ins);
    let verts = sk.chain_vertices(&new);
    let n = verts.len() as f64;
    let avg = [
        verts.iter().map(|&v| sk.v[v][0]).sum::<f64>() / n,
        verts.iter().map(|&v| sk.v[v][1]).sum::<f64>() / n,
    ];
    let on_right = curve::cross(target, curve::sub(avg, sk.v[first])) < 0.0;
    if on_right != right {
        let (a, b) = (sk.v[first], sk.v[last]);
        sk.reflect_seq(&new, a, b);
    }
    let mut all = Vec::new();
    let mut leftovers = Vec::new();
    let (new_first, new_last) = (new[0], *new.last().unwrap());
    if t_in <= TOL {
        sk.e[new_first].start = base_start;
    } else {
        let before = sk.subdivide(base, &[t_in, 1.0 - t_in], false)?[0];
        sk.e[before].end = sk.e[new_first].start;
        all.push(before);
        leftovers.push(before);
    }
    all.extend(&new);
    if t_fin >= 1.0 - TOL {
        sk.e[new_last].end = base_end;
    } else {
        let after = *sk
            .subdivide(base, &[t_fin, 1.0 - t_fin], false)?
            .last()
            .unwrap();
        sk.e[after].start = sk.e[new_last].end;
        all.push(after);
        leftovers.push(after);
    }
    Ok(Cut {
        all,
        shape: new,
        leftovers,
    })
}

/// GarmentCode's `CurveEdgeFactory.curve_from_tangents`: the quadratic Bézier from vertex
/// `start` to vertex `end` whose end tangents point along `tan0` / `tan1` (absolute
/// directions; either may be absent), found as GarmentCode finds it: BFGS from the
/// edge-relative control point `guess`.
pub fn curve_from_tangents(
    sk: &mut Sketch,
    start: crate::sketch::VId,
    end: crate::sketch::VId,
    tan0: Option<P2>,
    tan1: Option<P2>,
    guess: P2,
) -> Result<EId, BuildError> {
    let (s, e) = (sk.v[start], sk.v[end]);
    let d = curve::sub(e, s);
    let l2 = curve::dot(d, d);
    let rel = |v: P2| {
        let r = [curve::dot(v, d) / l2, curve::cross(d, v) / l2];
        curve::scale(r, 1.0 / curve::norm(r))
    };
    let (t0, t1) = (tan0.map(rel), tan1.map(rel));
    let unit = |v: P2| curve::scale(v, 1.0 / curve::norm(v));
    let objective = |c: &[f64]| -> f64 {
        let mut f = 0.0;
        if let Some(t) = t0 {
            let u = unit([c[0], c[1]]);
            f += (u[0] - t[0]).powi(2) + (u[1] - t[1]).powi(2);
        }
        if let Some(t) = t1 {
            let u = unit([1.0 - c[0], -c[1]]);
            f += (u[0] - t[0]).powi(2) + (u[1] - t[1]).powi(2);
        }
        f
    };
    let c = crate::optimize::bfgs(&objective, &guess);
    if !c.iter().all(|x| x.is_finite()) {
        return Err(BuildError::Geometry(
            "no curve with the given tangents".into(),
        ));
    }
    sk.edge(start, end, crate::sketch::Shape::Bezier(vec![[c[0], c[1]]]))
}

/// GarmentCode's `cut_corner`: replaces the corner between the chained straight edges
/// `corner[0]` -> `corner[1]` of panel `p` by a copy of the chain `shape`, its ends placed on
/// the two edges. The corner's edges are replaced in the panel's loop and in its interfaces.
/// Returns the inserted shape's edges.
pub fn cut_corner(
    g: &mut crate::Garment,
    p: usize,
    shape: &[EId],
    corner: [EId; 2],
) -> Result<Vec<EId>, BuildError> {
    let sk = &mut g.sketch;
    let (mut e1, mut e2) = (corner[0], corner[1]);
    if sk.e[e1].start == sk.e[e2].end {
        std::mem::swap(&mut e1, &mut e2);
    }
    let (mut new, _) = sk.copy_chain(shape);
    if sk.e[new[0]].start == sk.e[*new.last().unwrap()].end {
        new.reverse();
    }
    let first_y = sk.v[sk.e[new[0]].start][1];
    let last_y = sk.v[sk.e[*new.last().unwrap()].end][1];
    if first_y > last_y {
        sk.reverse_seq(&mut new);
        let o = sk.v[sk.e[new[0]].start];
        sk.translate_seq(&new, curve::scale(o, -1.0));
    }
    let s = curve::sub(
        sk.v[sk.e[*new.last().unwrap()].end],
        sk.v[sk.e[new[0]].start],
    );
    let (c1, c2) = (sk.seg(e1), sk.seg(e2));
    let swapped = sk.v[sk.e[e1].start][1] > sk.v[sk.e[e2].end][1];
    let (lower, upper) = if swapped { (c2, c1) } else { (c1, c2) };
    let (Curve::Line(a0, a1), Curve::Line(b0, b1)) = (lower, upper) else {
        return Err(BuildError::Geometry(
            "cut_corner needs two straight edges".into(),
        ));
    };
    // minimise |b0 + t2 v - a0 - t1 u - s|^2 over [0, 1]^2 (GarmentCode's L-BFGS-B problem,
    // solved exactly: a bounded linear least-squares problem in two unknowns)
    let (u, v) = (curve::sub(a1, a0), curve::sub(b1, b0));
    let r0 = curve::sub(curve::sub(b0, a0), s);
    let cost = |t1: f64, t2: f64| {
        let r = curve::add(r0, curve::sub(curve::scale(v, t2), curve::scale(u, t1)));
        curve::dot(r, r)
    };
    let clamp = |t: f64| t.clamp(0.0, 1.0);
    let mut candidates = Vec::new();
    // the free minimum: [u.u, -u.v; -u.v, v.v] (t1, t2) = (u.r0, -v.r0)
    let (uu, vv, uv) = (curve::dot(u, u), curve::dot(v, v), curve::dot(u, v));
    let det = uu * vv - uv * uv;
    if det.abs() > 1e-12 {
        let (b1v, b2v) = (curve::dot(u, r0), -curve::dot(v, r0));
        candidates.push(((b1v * vv + uv * b2v) / det, (uu * b2v + uv * b1v) / det));
    }
    // on each side of the box: one unknown fixed, the other at its own minimum
    for fixed in [0.0, 1.0] {
        candidates.push((fixed, clamp((uv * fixed - curve::dot(v, r0)) / vv)));
        candidates.push((clamp((curve::dot(u, r0) + uv * fixed) / uu), fixed));
    }
    let (mut t1, mut t2) = candidates
        .into_iter()
        .filter(|&(a, b)| (0.0..=1.0).contains(&a) && (0.0..=1.0).contains(&b))
        .min_by(|x, y| cost(x.0, x.1).total_cmp(&cost(y.0, y.1)))
        .ok_or_else(|| BuildError::Geometry("no place for the corner cut".into()))?;
    let at = curve::lerp(a0, a1, t1);
    let o = sk.v[sk.e[new[0]].start];
    sk.translate_seq(&new, curve::sub(at, o));
    if swapped {
        sk.reverse_seq(&mut new);
        std::mem::swap(&mut t1, &mut t2);
    }
    let cut1 = sk.subdivide(e1, &[t1, 1.0 - t1], false)?[0];
    let cut2 = sk.subdivide(e2, &[t2, 1.0 - t2], false)?[1];
    sk.e[cut1].end = sk.e[new[0]].start;
    sk.e[cut2].start = sk.e[*new.last().unwrap()].end;
    let mut chain = vec![cut1];
    chain.extend(&new);
    chain.push(cut2);
    let panel = &mut g.panels[p];
    let i1 = panel
        .edges
        .iter()
        .position(|&e| e == e1)
        .ok_or_else(|| BuildError::Geometry("corner edge not in the panel".into()))?;
    panel.edges.remove(i1);
    let i2 = panel
        .edges
        .iter()
        .position(|&e| e == e2)
        .ok_or_else(|| BuildError::Geometry("corner edge not in the panel".into()))?;
    panel.edges.splice(i2..=i2, chain.iter().copied());
    for inter in panel.interfaces.values_mut() {
        inter.substitute_edge(e1, &[cut1]);
        inter.substitute_edge(e2, &[cut2]);
    }
    Ok(new)
}

/// GarmentCode's `curve_match_tangents` (cubic only): the cubic from `p[0]` with end tangents
/// along `tan0` and `tan1`, of length `target_len`, with as little curvature as it can: the
/// inner control points move freely and the end moves along the chord, as L-BFGS-B moves them
/// from the given curve. Returns the new control points (absolute).
///
/// The objective is non-smooth and flat near its minima, and where L-BFGS-B stops depends on
/// every rounding on its way (GarmentCode's own answer moves by centimetres when its
/// objective is scaled by one rounding step), so the answer cannot follow GarmentCode's to the
/// millimetre; it is made at least as good instead: L-BFGS-B starts again from where it
/// stopped, with fresh memory, while that lowers the objective (at most
/// [`TANGENT_MATCH_RESTARTS`] times).
pub fn curve_match_tangents(p: [P2; 4], tan0: P2, tan1: P2, target_len: f64) -> [P2; 4] {
    let problem = TangentMatch::new(p, tan0, tan1, target_len);
    problem.curve(&problem.minimise())
}

/// How often [`curve_match_tangents`] starts L-BFGS-B again from where it stopped.
pub const TANGENT_MATCH_RESTARTS: usize = 3;

/// The minimisation behind [`curve_match_tangents`]: the curve for a shift of its free
/// coordinates (the two inner control points, x and y, and the end along the chord, cm) and
/// GarmentCode's `_bend_extend_2_tangent` objective for it.
pub struct TangentMatch {
    p: [P2; 4],
    tan0: P2,
    tan1: P2,
    chord_dir: P2,
    target_len: f64,
}

impl TangentMatch {
    /// The problem for the cubic `p` (cm), its end tangents `tan0`, `tan1` and the length
    /// it is to have (cm).
    pub fn new(p: [P2; 4], tan0: P2, tan1: P2, target_len: f64) -> Self {
        let unit = |v: P2| curve::scale(v, 1.0 / curve::norm(v));
        Self {
            p,
            tan0: unit(tan0),
            tan1: unit(tan1),
            chord_dir: unit(curve::sub(p[3], p[0])),
            target_len,
        }
    }

    /// The shift [`curve_match_tangents`] settles on: L-BFGS-B from no shift, started again
    /// from where it stops while that lowers the objective.
    pub fn minimise(&self) -> Vec<f64> {
        let f = |s: &[f64]| self.objective(s);
        let mut x = crate::optimize::lbfgs(&f, &[0.0; 5]);
        let mut fx = f(&x);
        for _ in 0..TANGENT_MATCH_RESTARTS {
            let y = crate::optimize::lbfgs(&f, &x);
            let fy = f(&y);
            if fy >= fx {
                break;
            }
            (x, fx) = (y, fy);
        }
        x
    }

    /// The control points (absolute) for `shift` = [dx1, dy1, dx2, dy2, end along the chord].
    pub fn curve(&self, shift: &[f64]) -> [P2; 4] {
        let p = &self.p;
        [
            p[0],
            [p[1][0] + shift[0], p[1][1] + shift[1]],
            [p[2][0] + shift[2], p[2][1] + shift[3]],
            curve::add(p[3], curve::scale(self.chord_dir, shift[4])),
        ]
    }

    /// GarmentCode's objective: squared length error, squared end tangent errors, the squared
    /// largest curvature over 70 samples, and 0.001 times the squared end shift.
    pub fn objective(&self, shift: &[f64]) -> f64 {
        let unit = |v: P2| curve::scale(v, 1.0 / curve::norm(v));
        let c = self.curve(shift);
        let cv = Curve::Cubic(c[0], c[1], c[2], c[3]);
        let len = cv.length();
        let u0 = unit(cv.derivative(0.0));
        let u1 = unit(cv.derivative(1.0));
        let max_curv = (0..70)
            .map(|k| cv.curvature(k as f64 / 69.0).abs())
            .fold(0.0f64, f64::max);
        (len - self.target_len).powi(2)
            + (u0[0] - self.tan0[0]).powi(2)
            + (u0[1] - self.tan0[1]).powi(2)
            + (u1[0] - self.tan1[0]).powi(2)
            + (u1[1] - self.tan1[1]).powi(2)
            + max_curv * max_curv
            + 0.001 * shift[4] * shift[4]
    }
}
