//! One panel: a quality constrained Delaunay triangulation of its sampled outline (spade), with
//! no point added on the outline, so that the two sides of a stitch keep their vertex counts.

use garmentgen_pattern::geometry::{signed_area, P2};
use garmentgen_pattern::PatternError;
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};

/// A panel's triangles in its own 2-D frame (cm).
#[derive(Clone, Debug)]
pub struct PanelTriangulation {
    /// The outline's samples first (in loop order), then interior points.
    pub points: Vec<P2>,
    /// Triangles, wound like the outline (counter-clockwise outline: counter-clockwise faces).
    pub faces: Vec<[u32; 3]>,
    /// How many of `points` are the outline's samples (the first ones).
    pub boundary: usize,
}

impl PanelTriangulation {
    /// The triangles' area (cm²).
    pub fn area(&self) -> f64 {
        self.faces
            .iter()
            .map(|f| signed_area(&f.map(|i| self.points[i as usize])).abs())
            .sum()
    }
    /// The points' bounding box: lower and upper corner (cm).
    pub fn bounds(&self) -> (P2, P2) {
        self.points.iter().fold(
            ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
            |(lo, hi), p| {
                (
                    [lo[0].min(p[0]), lo[1].min(p[1])],
                    [hi[0].max(p[0]), hi[1].max(p[1])],
                )
            },
        )
    }
    /// Smallest interior angle over all triangles (degrees).
    pub fn min_angle_deg(&self) -> f64 {
        let mut m = 180.0f64;
        for f in &self.faces {
            let q = f.map(|i| self.points[i as usize]);
            for k in 0..3 {
                let (a, b, c) = (q[k], q[(k + 1) % 3], q[(k + 2) % 3]);
                let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
                let cos = (u[0] * v[0] + u[1] * v[1]) / ((u[0].hypot(u[1])) * (v[0].hypot(v[1])));
                m = m.min(cos.clamp(-1.0, 1.0).acos().to_degrees());
            }
        }
        m
    }
}

/// Triangulates the closed outline `boundary` (samples in loop order, cm) with interior
/// triangles of about `resolution` cm and angles of at least `min_angle_deg` where the outline
/// allows it.
pub fn triangulate_panel(
    name: &str,
    boundary: &[P2],
    resolution: f64,
    min_angle_deg: f64,
    refine: bool,
) -> Result<PanelTriangulation, PatternError> {
    let n = boundary.len();
    if n < 3 {
        return Err(PatternError::at(
            name,
            None,
            format!("the outline has only {n} samples"),
        ));
    }
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(n);
    for (i, p) in boundary.iter().enumerate() {
        let h = cdt.insert(Point2::new(p[0], p[1])).map_err(|e| {
            PatternError::at(name, None, format!("outline sample {i} at {p:?}: {e:?}"))
        })?;
        handles.push(h);
    }
    if cdt.num_vertices() != n {
        return Err(PatternError::at(
            name,
            None,
            "two outline samples coincide: the outline touches itself",
        ));
    }
    for i in 0..n {
        let (a, b) = (handles[i], handles[(i + 1) % n]);
        if cdt.can_add_constraint(a, b) {
            cdt.add_constraint(a, b);
        } else {
            return Err(PatternError::at(
                name,
                None,
                format!(
                    "the outline crosses itself near sample {i} ({:?})",
                    boundary[i]
                ),
            ));
        }
    }
    // interior triangles near equilateral with edges of about `resolution`
    let max_area = 0.62 * resolution * resolution;
    let params = RefinementParameters::<f64>::new()
        .with_angle_limit(AngleLimit::from_deg(min_angle_deg))
        .with_max_allowed_area(max_area)
        .with_min_required_area(0.02 * max_area)
        .with_max_additional_vertices(
            20 * n + (signed_area(boundary).abs() / max_area * 4.0) as usize,
        )
        .keep_constraint_edges()
        .exclude_outer_faces(true);
    let params = if refine {
        params
    } else {
        params.with_max_additional_vertices(0)
    };
    let result = cdt.refine(params);
    let excluded: std::collections::HashSet<usize> =
        result.excluded_faces.iter().map(|f| f.index()).collect();
    // vertices: the outline's in their order, then the interior ones in spade's order
    let mut index = vec![u32::MAX; cdt.num_vertices()];
    for (i, h) in handles.iter().enumerate() {
        index[h.index()] = i as u32;
    }
    let mut points: Vec<P2> = boundary.to_vec();
    let ccw = signed_area(boundary) > 0.0;
    let mut faces = Vec::new();
    for f in cdt.inner_faces() {
        if excluded.contains(&f.fix().index()) {
            continue;
        }
        let mut tri = [0u32; 3];
        for (k, v) in f.vertices().iter().enumerate() {
            let vi = v.fix().index();
            if index[vi] == u32::MAX {
                let p = v.position();
                index[vi] = points.len() as u32;
                points.push([p.x, p.y]);
            }
            tri[k] = index[vi];
        }
        // spade's faces are counter-clockwise; follow the outline's winding
        if !ccw {
            tri.swap(1, 2);
        }
        faces.push(tri);
    }
    if faces.is_empty() {
        return Err(PatternError::at(name, None, "the outline encloses no area"));
    }
    Ok(PanelTriangulation {
        points,
        faces,
        boundary: n,
    })
}
