//! The vertex and edge arena of one garment build. Edges refer to vertices by id, so that
//! chained edges share their vertex as GarmentCode's mutable vertex lists do: moving a vertex
//! moves every edge that has it. Control points of Béziers are edge-relative (they follow
//! their edge).

use crate::curve::{self, arc_from_cy, cy_from_radius, rel_to_abs, Curve};
use crate::{BuildError, P2};

/// A vertex's id: its index in [`Sketch::v`].
pub type VId = usize;
/// An edge's id: its index in [`Sketch::e`].
pub type EId = usize;

/// An edge's curve.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A straight line.
    Line,
    /// A circular arc; `cy`: the edge-relative height of its midpoint (GarmentCode's CircleEdge).
    Circle {
        /// See above.
        cy: f64,
    },
    /// A quadratic (one) or cubic (two) Bézier; control points edge-relative.
    Bezier(Vec<P2>),
}

/// An edge between two vertices of the arena.
#[derive(Clone, Debug)]
pub struct Edge {
    /// Its start vertex.
    pub start: VId,
    /// Its end vertex.
    pub end: VId,
    /// Its curve.
    pub shape: Shape,
    /// GarmentCode's edge label.
    pub label: Option<String>,
}

/// The arena: every vertex and edge of a build.
#[derive(Clone, Debug, Default)]
pub struct Sketch {
    /// Vertex positions (cm).
    pub v: Vec<P2>,
    /// Edges.
    pub e: Vec<Edge>,
}

/// GarmentCode's Edge constructor rejects edges whose ends coincide (within 1e-4 per axis).
fn check_ends(a: P2, b: P2) -> Result<(), BuildError> {
    if (a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4 {
        return Err(BuildError::Geometry(format!("zero-length edge at {a:?}")));
    }
    Ok(())
}

impl Sketch {
    /// A new vertex at `p`.
    pub fn vertex(&mut self, p: P2) -> VId {
        self.v.push(p);
        self.v.len() - 1
    }

    /// A new edge; an error where its ends coincide (GarmentCode's check).
    pub fn edge(&mut self, start: VId, end: VId, shape: Shape) -> Result<EId, BuildError> {
        check_ends(self.v[start], self.v[end])?;
        self.e.push(Edge {
            start,
            end,
            shape,
            label: None,
        });
        Ok(self.e.len() - 1)
    }

    /// A new straight edge (as [`Sketch::edge`]).
    pub fn line(&mut self, start: VId, end: VId) -> Result<EId, BuildError> {
        self.edge(start, end, Shape::Line)
    }

    /// GarmentCode's `CircleEdgeFactory.from_points_radius` (right: bulging to the right of
    /// start -> end).
    pub fn arc_radius(
        &mut self,
        start: VId,
        end: VId,
        radius: f64,
        large_arc: bool,
        right: bool,
    ) -> Result<EId, BuildError> {
        let cy = cy_from_radius(self.v[start], self.v[end], radius, large_arc, right);
        if !cy.is_finite() {
            return Err(BuildError::Geometry(format!(
                "no arc of radius {radius} between {:?} and {:?}",
                self.v[start], self.v[end]
            )));
        }
        self.edge(start, end, Shape::Circle { cy })
    }

    /// GarmentCode's `CircleEdgeFactory.from_three_points`: the arc from `start` to `end`
    /// through the point `through` (panel coordinates).
    pub fn arc_three_points(
        &mut self,
        start: VId,
        end: VId,
        through: P2,
    ) -> Result<EId, BuildError> {
        let (a, b, c) = (self.v[start], through, self.v[end]);
        let d = 2.0 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
        if d.abs() < 1e-12 {
            return Err(BuildError::Geometry(format!(
                "arc through collinear points {a:?} {b:?} {c:?}"
            )));
        }
        let sq = |p: P2| p[0] * p[0] + p[1] * p[1];
        let centre = [
            (sq(a) * (b[1] - c[1]) + sq(b) * (c[1] - a[1]) + sq(c) * (a[1] - b[1])) / d,
            (sq(a) * (c[0] - b[0]) + sq(b) * (a[0] - c[0]) + sq(c) * (b[0] - a[0])) / d,
        ];
        let r = curve::norm(curve::sub(a, centre));
        let mid = curve::lerp(a, c, 0.5);
        let large = curve::norm(curve::sub(b, mid)) > r;
        // GarmentCode: right when the angle from (P - S) to (E - S) is positive
        let right = curve::cross(curve::sub(b, a), curve::sub(c, a)) > 0.0;
        self.arc_radius(start, end, r, large, right)
    }

    /// A copy of a chain of edges with its own vertices (shared where the original shares
    /// them). Returns the new edges and the vertex map (old -> new).
    pub fn copy_chain(&mut self, seq: &[EId]) -> (Vec<EId>, std::collections::HashMap<VId, VId>) {
        let mut map = std::collections::HashMap::new();
        for v in self.chain_vertices(seq) {
            let p = self.v[v];
            map.insert(v, self.vertex(p));
        }
        let edges = seq
            .iter()
            .map(|&e| {
                let mut ed = self.e[e].clone();
                ed.start = map[&ed.start];
                ed.end = map[&ed.end];
                self.e.push(ed);
                self.e.len() - 1
            })
            .collect();
        (edges, map)
    }

    /// Straight edges through the points, each new vertex shared by its two edges
    /// (GarmentCode's `EdgeSeqFactory.from_verts`); with `close`, back to the first.
    pub fn polyline(&mut self, pts: &[P2], close: bool) -> Result<Vec<EId>, BuildError> {
        let ids: Vec<VId> = pts.iter().map(|&p| self.vertex(p)).collect();
        let mut out = Vec::new();
        for w in ids.windows(2) {
            out.push(self.line(w[0], w[1])?);
        }
        if close && ids.len() > 2 {
            out.push(self.line(*ids.last().unwrap(), ids[0])?);
        }
        Ok(out)
    }

    /// GarmentCode's `EdgeSeqFactory.side_with_cut`: straight edges from vertex `s` to vertex
    /// `e`, with a vertex `start_cut` of the way from s and one `end_cut` of the way back from e
    /// (each only when positive).
    pub fn side_with_cut(
        &mut self,
        s: VId,
        e: VId,
        start_cut: f64,
        end_cut: f64,
    ) -> Result<Vec<EId>, BuildError> {
        let (ps, pe) = (self.v[s], self.v[e]);
        let d = curve::sub(pe, ps);
        let mut ids = vec![s];
        if start_cut > 0.0 {
            ids.push(self.vertex(curve::add(ps, curve::scale(d, start_cut))));
        }
        if end_cut > 0.0 {
            ids.push(self.vertex(curve::sub(pe, curve::scale(d, end_cut))));
        }
        ids.push(e);
        ids.windows(2).map(|w| self.line(w[0], w[1])).collect()
    }

    /// The edge as a curve in the panel frame.
    pub fn seg(&self, e: EId) -> Curve {
        let edge = &self.e[e];
        let (s, t) = (self.v[edge.start], self.v[edge.end]);
        match &edge.shape {
            Shape::Line => Curve::Line(s, t),
            Shape::Circle { cy } => arc_from_cy(s, t, *cy),
            Shape::Bezier(c) if c.len() == 1 => Curve::Quad(s, rel_to_abs(s, t, c[0]), t),
            Shape::Bezier(c) => Curve::Cubic(s, rel_to_abs(s, t, c[0]), rel_to_abs(s, t, c[1]), t),
        }
    }

    /// The edge's arc length (cm).
    pub fn length(&self, e: EId) -> f64 {
        self.seg(e).length()
    }

    /// Points inside the edge where GarmentCode linearises it by default (none for lines, t =
    /// k/10 for arcs, equal arc length steps for Béziers), without the ends.
    pub fn inner_points(&self, e: EId) -> Vec<P2> {
        let s = self.seg(e);
        match self.e[e].shape {
            Shape::Line => Vec::new(),
            Shape::Circle { .. } => (1..10).map(|k| s.point(k as f64 / 10.0)).collect(),
            Shape::Bezier(_) => {
                let l = s.length();
                (1..10)
                    .map(|k| s.point(s.t_at_length(l * k as f64 / 10.0)))
                    .collect()
            }
        }
    }

    /// Start -> end swapped; features follow (arcs: cy -> -cy; Béziers: control points
    /// reversed in order and (x, y) -> (1 - x, -y)).
    pub fn reverse_edge(&mut self, e: EId) {
        let edge = &mut self.e[e];
        std::mem::swap(&mut edge.start, &mut edge.end);
        match &mut edge.shape {
            Shape::Line => {}
            Shape::Circle { cy } => *cy = -*cy,
            Shape::Bezier(c) => {
                c.reverse();
                for p in c.iter_mut() {
                    *p = [1.0 - p[0], -p[1]];
                }
            }
        }
    }

    /// Mirrored features (after the vertices were mirrored): arcs and control points flip sides.
    pub fn reflect_features(&mut self, e: EId) {
        match &mut self.e[e].shape {
            Shape::Line => {}
            Shape::Circle { cy } => *cy = -*cy,
            Shape::Bezier(c) => {
                for p in c.iter_mut() {
                    p[1] = -p[1];
                }
            }
        }
    }

    /// Splits edge `e` at cumulative fractions of its length (`by_length`) or of its parameter;
    /// the pieces share the original ends and their new inner vertices. Returns the pieces in
    /// order (the original edge is left unused).
    pub fn subdivide(
        &mut self,
        e: EId,
        fractions: &[f64],
        by_length: bool,
    ) -> Result<Vec<EId>, BuildError> {
        let total: f64 = fractions.iter().map(|f| f.abs()).sum();
        if (total - 1.0).abs() > 1e-4 {
            return Err(BuildError::Geometry(format!(
                "subdivision fractions sum to {total}, not 1"
            )));
        }
        let seg = self.seg(e);
        let len = seg.length();
        let (start, end, label) = (self.e[e].start, self.e[e].end, self.e[e].label.clone());
        let mut ts = Vec::new();
        let mut acc = 0.0;
        for f in &fractions[..fractions.len() - 1] {
            acc += f;
            ts.push(if by_length {
                seg.t_at_length(acc * len)
            } else {
                acc
            });
        }
        let mut out = Vec::new();
        let mut prev_v = start;
        let mut prev_t = 0.0;
        let mut rest = seg;
        for (k, &t) in ts.iter().chain(std::iter::once(&1.0)).enumerate() {
            let last = k == ts.len();
            let (piece, after) = if last {
                (rest, rest)
            } else {
                // split what is left at the parameter of t within it
                let local = (t - prev_t) / (1.0 - prev_t);
                rest.split(local)
            };
            let v_end = if last { end } else { self.vertex(piece.end()) };
            let shape = match (&self.e[e].shape, piece) {
                (Shape::Line, _) => Shape::Line,
                (Shape::Circle { .. }, Curve::Arc { .. }) => {
                    // the piece's midpoint height relative to its own chord
                    let (a, b) = (piece.start(), piece.end());
                    let m = piece.point(0.5);
                    Shape::Circle {
                        cy: curve::abs_to_rel(a, b, m)[1],
                    }
                }
                (_, Curve::Quad(a, c, b)) => Shape::Bezier(vec![curve::abs_to_rel(a, b, c)]),
                (_, Curve::Cubic(a, c1, c2, b)) => Shape::Bezier(vec![
                    curve::abs_to_rel(a, b, c1),
                    curve::abs_to_rel(a, b, c2),
                ]),
                (s, _) => s.clone(),
            };
            let id = self.edge(prev_v, v_end, shape)?;
            self.e[id].label = label.clone();
            out.push(id);
            prev_v = v_end;
            prev_t = t;
            rest = after;
        }
        Ok(out)
    }

    /// Unique vertices of a chain of edges in order (the loop's closing vertex once).
    pub fn chain_vertices(&self, seq: &[EId]) -> Vec<VId> {
        let mut out: Vec<VId> = Vec::new();
        for &e in seq {
            for v in [self.e[e].start, self.e[e].end] {
                if !out.contains(&v) {
                    out.push(v);
                }
            }
        }
        out
    }

    /// Reverses a sequence: the list order and every edge.
    pub fn reverse_seq(&mut self, seq: &mut [EId]) {
        seq.reverse();
        for &e in seq.iter() {
            self.reverse_edge(e);
        }
    }

    /// Moves every vertex of a chain of edges by `d`.
    pub fn translate_seq(&mut self, seq: &[EId], d: P2) {
        for v in self.chain_vertices(seq) {
            self.v[v] = curve::add(self.v[v], d);
        }
    }

    /// Rotates the sequence's vertices by `angle` (radians, counter-clockwise) about `pivot`.
    pub fn rotate_seq(&mut self, seq: &[EId], pivot: P2, angle: f64) {
        let (c, s) = (angle.cos(), angle.sin());
        for v in self.chain_vertices(seq) {
            let d = curve::sub(self.v[v], pivot);
            self.v[v] = [
                pivot[0] + c * d[0] - s * d[1],
                pivot[1] + s * d[0] + c * d[1],
            ];
        }
    }

    /// Mirrors the sequence across the line through v0 and v1 (vertices and features).
    pub fn reflect_seq(&mut self, seq: &[EId], v0: P2, v1: P2) {
        let d = curve::sub(v1, v0);
        let u = curve::scale(d, 1.0 / curve::norm(d));
        let m = [
            [1.0 - 2.0 * u[1] * u[1], 2.0 * u[0] * u[1]],
            [2.0 * u[0] * u[1], -1.0 + 2.0 * u[1] * u[1]],
        ];
        for v in self.chain_vertices(seq) {
            let p = curve::sub(self.v[v], v0);
            self.v[v] = [
                v0[0] + m[0][0] * p[0] + m[0][1] * p[1],
                v0[1] + m[1][0] * p[0] + m[1][1] * p[1],
            ];
        }
        for &e in seq {
            self.reflect_features(e);
        }
    }

    /// The summed arc length of a chain of edges (cm).
    pub fn seq_length(&self, seq: &[EId]) -> f64 {
        seq.iter().map(|&e| self.length(e)).sum()
    }

    /// The default linearisation of a sequence (vertices and inner points, in order).
    pub fn linearized(&self, seq: &[EId]) -> Vec<P2> {
        let mut out = Vec::new();
        for &e in seq {
            out.push(self.v[self.e[e].start]);
            out.extend(self.inner_points(e));
        }
        if let Some(&last) = seq.last() {
            out.push(self.v[self.e[last].end]);
        }
        out
    }
}
