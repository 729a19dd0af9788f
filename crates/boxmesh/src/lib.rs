//! Box meshes (GarmentCodeData's simulation mesh): every panel of a sewing pattern is sampled
//! along its edges, triangulated by a quality constrained Delaunay triangulation, placed in 3-D
//! around the body, and the two sides of every stitch are joined vertex to vertex into one mesh.
//! Units: centimetres. Nothing here touches files.

#![warn(missing_docs)]

pub mod embed;
pub mod layers;
pub mod parts;
mod triangulate;

use std::collections::HashMap;

use garmentgen_pattern::check::check;
use garmentgen_pattern::geometry::{outline, place, signed_area, Curve, P2};
use garmentgen_pattern::{PatternError, Specification};

pub use triangulate::{triangulate_panel, PanelTriangulation};

/// How finely to mesh.
#[derive(Clone, Copy, Debug)]
pub struct BoxMeshParams {
    /// Target edge length along panel edges (cm); interior triangles are about this size.
    pub resolution_cm: f64,
    /// Smallest interior angle the refinement aims for (degrees).
    pub min_angle_deg: f64,
    /// Refine the interior (false: the outline's constrained Delaunay triangulation alone, the
    /// floor any mesher pays; for benchmarks).
    pub refine: bool,
    /// Panels that GarmentCode places overlapping in one plane start this far apart (cm),
    /// the lower one outside ([`layers`]); 0 keeps GarmentCode's placement.
    pub layer_gap_cm: f64,
}

impl Default for BoxMeshParams {
    fn default() -> Self {
        Self {
            resolution_cm: 1.0,
            min_angle_deg: 25.0,
            refine: true,
            layer_gap_cm: 2.0,
        }
    }
}

/// Why a pattern could not be meshed.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// transparent: the pattern error is the message, said once in an error chain
    #[error(transparent)]
    Pattern(#[from] PatternError),
}

/// Per-panel summary.
#[derive(Clone, Debug)]
pub struct PanelMesh {
    /// The panel's name in the specification.
    pub name: String,
    /// GarmentCode's panel label (`body`, `arm`, `leg`, ...), where it set one.
    pub label: Option<String>,
    /// Area enclosed by the exact edge curves (cm²).
    pub flat_area: f64,
    /// Area of the panel's triangles in 2-D (cm²).
    pub mesh_area: f64,
    /// The vertices of its triangulation (the outline's samples included).
    pub vertices: usize,
    /// The panel's triangles.
    pub faces: usize,
    /// Smallest angle of the panel's triangles (degrees).
    pub min_angle_deg: f64,
}

/// The joined mesh of a garment.
#[derive(Clone, Debug, Default)]
pub struct BoxMesh {
    /// Vertex positions in 3-D (cm): seam vertices first, then each panel's own vertices.
    pub positions: Vec<[f64; 3]>,
    /// Triangles (indices into `positions`).
    pub faces: Vec<[u32; 3]>,
    /// Panel (index into `panels`) of every face.
    pub face_panel: Vec<u32>,
    /// Texture coordinates (one per panel-local vertex, so seams have one per panel), in [0, 1]².
    pub uvs: Vec<[f64; 2]>,
    /// Texture vertex of every face corner.
    pub face_uvs: Vec<[u32; 3]>,
    /// Panel of every vertex (a seam vertex: the first panel of the panel order it is on).
    pub vertex_panel: Vec<u32>,
    /// Whether the vertex joins panels (lies on a stitch).
    pub vertex_on_seam: Vec<bool>,
    /// Attachment and other edge labels (lower_interface, left_collar, ...): vertices per label.
    pub labels: Vec<(String, Vec<u32>)>,
    /// Every mesh edge (i < j) with its rest length from the flat pattern (cm).
    pub rest_lengths: Vec<(u32, u32, f64)>,
    /// Every panel's summary, in panel order.
    pub panels: Vec<PanelMesh>,
    /// Vertex ranges of the two sides of every stitch, in sewing order (global ids).
    pub stitch_sides: Vec<[Vec<u32>; 2]>,
    /// Lengths of the two sides of every stitch along the flat pattern (cm).
    pub stitch_lengths: Vec<[f64; 2]>,
    /// Every panel's triangulation in its own 2-D frame, in panel order; panel p's local
    /// vertex l is texture vertex `uv_offsets[p] + l`.
    pub triangulations: Vec<PanelTriangulation>,
    /// Per panel: its first texture vertex.
    pub uv_offsets: Vec<u32>,
    /// Panels moved out of the plane of a panel they overlapped ([`layers`]).
    pub layered: Vec<layers::Overlap>,
}

struct Builder {
    /// Per panel: the local triangulation and the vertex range of every edge.
    tri: Vec<PanelTriangulation>,
    ranges: Vec<Vec<Vec<u32>>>,
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        parent[x as usize] = parent[parent[x as usize] as usize];
        x = parent[x as usize];
    }
    x
}

/// The most vertices a box mesh may have (a garment has 10^4-10^5): a pattern that would make
/// more is an error before anything is allocated, never an abort.
pub const MAX_VERTICES: f64 = 5.0e6;

/// Estimates the vertex count from the edge lengths and the panels' bounding boxes and refuses
/// a pattern beyond [`MAX_VERTICES`] (too fine a resolution, or panels metres wide).
fn check_size(spec: &Specification, curves: &[Vec<Curve>], res: f64) -> Result<(), MeshError> {
    if !(res.is_finite() && res > 0.0) {
        return Err(PatternError::general(format!("resolution {res} cm is not positive")).into());
    }
    let mut estimate = 0.0;
    for (name, cs) in spec.panel_order().iter().zip(curves) {
        let panel = &spec.pattern.panels[name];
        let boundary: f64 = cs.iter().map(|c| c.length() / res).sum();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for v in &panel.vertices {
            for k in 0..2 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        let area = ((hi[0] - lo[0]) * (hi[1] - lo[1])).max(0.0);
        // equilateral triangles of side res: one vertex per sqrt(3)/2 res² of area
        estimate += boundary + area / (0.866 * res * res);
    }
    if estimate.is_nan() || estimate > MAX_VERTICES {
        return Err(PatternError::general(format!(
            "at {res} cm the panels would make about {estimate:.3e} vertices, more than \
             {MAX_VERTICES:.0e}: the resolution is too fine or the panels too large"
        ))
        .into());
    }
    Ok(())
}

/// Meshes a pattern.
pub fn box_mesh(spec: &Specification, params: &BoxMeshParams) -> Result<BoxMesh, MeshError> {
    check(spec)?;
    let order = spec.panel_order();
    let pidx: HashMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, n)| (n.as_str(), i))
        .collect();
    let EdgeSamples { curves, counts } =
        edge_curves_and_counts(spec, &order, &pidx, params.resolution_cm)?;
    let b = triangulate_panels(&order, &curves, &counts, params)?;
    let welded = weld_stitches(spec, &pidx, &b)?;
    let placed = place_vertices(spec, &order, &b, &welded, params.layer_gap_cm);
    let faces = faces_and_rest_lengths(&b, &welded);
    let labels = edge_labels(spec, &order, &pidx, &b, &welded);
    let panels = panel_summaries(spec, &order, &b)?;
    let stitch_sides = welded
        .stitch_nodes
        .iter()
        .map(|[a, b2]| {
            [
                a.iter().map(|&n| welded.global[n as usize]).collect(),
                b2.iter().map(|&n| welded.global[n as usize]).collect(),
            ]
        })
        .collect();
    let stitch_lengths = spec
        .pattern
        .stitches
        .iter()
        .map(|st| {
            st.sides
                .clone()
                .map(|s| curves[pidx[s.panel.as_str()]][s.edge].length())
        })
        .collect();
    let vertex_on_seam: Vec<bool> = (0..welded.vertices)
        .map(|g| (g as u32) < welded.seams)
        .collect();
    // UV islands, one per panel, in columns
    let uvs = uv_layout(&b.tri);
    Ok(BoxMesh {
        positions: placed.positions,
        faces: faces.faces,
        face_panel: faces.face_panel,
        uvs,
        face_uvs: faces.face_uvs,
        vertex_panel: placed.vertex_panel,
        vertex_on_seam,
        labels,
        rest_lengths: faces.rest_lengths,
        panels,
        stitch_sides,
        stitch_lengths,
        triangulations: b.tri,
        uv_offsets: welded.offsets,
        layered: placed.layered,
    })
}

/// Every panel's edge curves (in panel order) and how many samples each edge takes: both
/// sides of a stitch take the count of the longer.
struct EdgeSamples {
    curves: Vec<Vec<Curve>>,
    counts: Vec<Vec<usize>>,
}

/// The edge samples of the panels in `order` at `res` cm.
fn edge_curves_and_counts(
    spec: &Specification,
    order: &[String],
    pidx: &HashMap<&str, usize>,
    res: f64,
) -> Result<EdgeSamples, MeshError> {
    let mut curves: Vec<Vec<Curve>> = Vec::new();
    for name in order {
        let panel = &spec.pattern.panels[name];
        curves.push(
            (0..panel.edges.len())
                .map(|k| Curve::of_edge(name, panel, k))
                .collect::<Result<_, _>>()?,
        );
    }
    check_size(spec, &curves, res)?;
    let mut counts: Vec<Vec<usize>> = curves
        .iter()
        .map(|cs| {
            cs.iter()
                .map(|c| (c.length() / res).ceil() as usize + 1)
                .collect()
        })
        .collect();
    for st in &spec.pattern.stitches {
        let [a, b] = &st.sides;
        let (pa, pb) = (pidx[a.panel.as_str()], pidx[b.panel.as_str()]);
        let n = counts[pa][a.edge].max(counts[pb][b.edge]);
        counts[pa][a.edge] = n;
        counts[pb][b.edge] = n;
    }
    Ok(EdgeSamples { curves, counts })
}

/// Each panel's boundary samples, the vertex range of every edge, and its triangulation.
fn triangulate_panels(
    order: &[String],
    curves: &[Vec<Curve>],
    counts: &[Vec<usize>],
    params: &BoxMeshParams,
) -> Result<Builder, MeshError> {
    let mut b = Builder {
        tri: Vec::new(),
        ranges: Vec::new(),
    };
    for (i, name) in order.iter().enumerate() {
        let mut boundary: Vec<P2> = Vec::new();
        let mut starts = Vec::new();
        for (k, c) in curves[i].iter().enumerate() {
            starts.push(boundary.len() as u32);
            let pts = c.sample(counts[i][k]);
            boundary.extend_from_slice(&pts[..pts.len() - 1]);
        }
        let nb = boundary.len() as u32;
        let ranges: Vec<Vec<u32>> = (0..curves[i].len())
            .map(|k| {
                let s = starts[k];
                let mut r: Vec<u32> = (s..s + counts[i][k] as u32 - 1).collect();
                r.push(if k + 1 < curves[i].len() {
                    starts[k + 1]
                } else {
                    0
                });
                r.iter_mut().for_each(|v| *v %= nb);
                r
            })
            .collect();
        let t = triangulate_panel(
            name,
            &boundary,
            params.resolution_cm,
            params.min_angle_deg,
            params.refine,
        )?;
        b.tri.push(t);
        b.ranges.push(ranges);
    }
    Ok(b)
}

/// The panels' vertices welded along the stitches: where each panel's vertices start in the
/// panels' joint numbering (`offsets`), the stitches' two sides in it, and every panel vertex's
/// global vertex: seam groups first, in order of first appearance (`seams` of them), then each
/// panel's own vertices (`vertices` in all).
struct Welded {
    offsets: Vec<u32>,
    stitch_nodes: Vec<[Vec<u32>; 2]>,
    global: Vec<u32>,
    seams: u32,
    vertices: usize,
}

/// Welds the stitched edges of the panels of `b`; a stitch that would join an edge's start and
/// end into one point is an error naming the panel and edge.
fn weld_stitches(
    spec: &Specification,
    pidx: &HashMap<&str, usize>,
    b: &Builder,
) -> Result<Welded, MeshError> {
    let offsets: Vec<u32> = b
        .tri
        .iter()
        .scan(0u32, |acc, t| {
            let o = *acc;
            *acc += t.points.len() as u32;
            Some(o)
        })
        .collect();
    let total =
        offsets.last().copied().unwrap_or(0) + b.tri.last().map_or(0, |t| t.points.len() as u32);
    let mut parent: Vec<u32> = (0..total).collect();
    let mut stitch_nodes: Vec<[Vec<u32>; 2]> = Vec::new();
    for st in &spec.pattern.stitches {
        let [sa, sb] = &st.sides;
        let (pa, pb) = (pidx[sa.panel.as_str()], pidx[sb.panel.as_str()]);
        let mut ra: Vec<u32> = b.ranges[pa][sa.edge]
            .iter()
            .map(|&v| v + offsets[pa])
            .collect();
        let rb: Vec<u32> = b.ranges[pb][sb.edge]
            .iter()
            .map(|&v| v + offsets[pb])
            .collect();
        if !st.right_wrong {
            ra.reverse();
        }
        for (&x, &y) in ra.iter().zip(&rb) {
            let (fx, fy) = (find(&mut parent, x), find(&mut parent, y));
            if fx != fy {
                parent[fx.max(fy) as usize] = fx.min(fy);
            }
        }
        stitch_nodes.push([ra, rb]);
    }
    // an edge must not collapse onto itself
    for (i, st) in spec.pattern.stitches.iter().enumerate() {
        for side in &st.sides {
            let p = pidx[side.panel.as_str()];
            let r = &b.ranges[p][side.edge];
            let (s, e) = (r[0] + offsets[p], r[r.len() - 1] + offsets[p]);
            if find(&mut parent, s) == find(&mut parent, e) {
                return Err(PatternError::at(
                    &side.panel,
                    Some(side.edge),
                    format!("stitch {i} joins the start and the end of this edge into one point"),
                )
                .into());
            }
        }
    }
    // global ids: seam groups in order of first appearance, then each panel's own vertices
    let mut global: Vec<u32> = vec![u32::MAX; total as usize];
    let mut group_id: HashMap<u32, u32> = HashMap::new();
    let mut next = 0u32;
    for sides in &stitch_nodes {
        for side in sides {
            for &node in side {
                let root = find(&mut parent, node);
                let id = *group_id.entry(root).or_insert_with(|| {
                    next += 1;
                    next - 1
                });
                global[node as usize] = id;
            }
        }
    }
    let seams = next;
    for node in 0..total {
        if global[node as usize] == u32::MAX {
            let root = find(&mut parent, node);
            if let Some(&id) = group_id.get(&root) {
                global[node as usize] = id;
            }
        }
    }
    for node in 0..total {
        if global[node as usize] == u32::MAX {
            global[node as usize] = next;
            next += 1;
        }
    }
    Ok(Welded {
        offsets,
        stitch_nodes,
        global,
        seams,
        vertices: next as usize,
    })
}

/// The global vertices in 3-D: the mean of their panel vertices placed by their panels, with
/// the panels GarmentCode overlaps in one plane a layer apart; and the first panel of each.
struct PlacedVertices {
    positions: Vec<[f64; 3]>,
    vertex_panel: Vec<u32>,
    layered: Vec<layers::Overlap>,
}

fn place_vertices(
    spec: &Specification,
    order: &[String],
    b: &Builder,
    welded: &Welded,
    layer_gap_cm: f64,
) -> PlacedVertices {
    let nv = welded.vertices;
    // panels GarmentCode overlaps in one plane start one layer apart
    let (layer_offset, layered) = if layer_gap_cm > 0.0 {
        let placed: Vec<_> = order.iter().map(|n| &spec.pattern.panels[n]).collect();
        layers::layer_offsets(&placed, &b.tri, layer_gap_cm)
    } else {
        (vec![[0.0; 3]; order.len()], Vec::new())
    };
    let mut positions = vec![[0.0; 3]; nv];
    let mut weight = vec![0.0f64; nv];
    let mut vertex_panel = vec![u32::MAX; nv];
    for (p, name) in order.iter().enumerate() {
        let panel = &spec.pattern.panels[name];
        for (l, q) in b.tri[p].points.iter().enumerate() {
            let g = welded.global[(welded.offsets[p] + l as u32) as usize] as usize;
            let x = place(panel, *q);
            for k in 0..3 {
                positions[g][k] += x[k] + layer_offset[p][k];
            }
            weight[g] += 1.0;
            if vertex_panel[g] == u32::MAX {
                vertex_panel[g] = p as u32;
            }
        }
    }
    for (p, w) in positions.iter_mut().zip(&weight) {
        for c in p.iter_mut() {
            *c /= w;
        }
    }
    PlacedVertices {
        positions,
        vertex_panel,
        layered,
    }
}

/// The mesh's faces (per panel in panel order; faces a weld collapsed left out), their panels
/// and texture corners, and every edge's rest length.
struct MeshFaces {
    faces: Vec<[u32; 3]>,
    face_panel: Vec<u32>,
    face_uvs: Vec<[u32; 3]>,
    rest_lengths: Vec<(u32, u32, f64)>,
}

fn faces_and_rest_lengths(b: &Builder, welded: &Welded) -> MeshFaces {
    let (global, offsets) = (&welded.global, &welded.offsets);
    let mut faces = Vec::new();
    let mut face_panel = Vec::new();
    let mut face_uvs = Vec::new();
    let mut candidates: HashMap<(u32, u32), Vec<(f64, f64)>> = HashMap::new(); // edge -> (length, other-two bound info)
    let mut bounds: HashMap<(u32, u32), (f64, f64)> = HashMap::new();
    for (p, t) in b.tri.iter().enumerate() {
        for f in &t.faces {
            let g = f.map(|l| global[(offsets[p] + l) as usize]);
            if g[0] == g[1] || g[1] == g[2] || g[0] == g[2] {
                continue;
            }
            faces.push(g);
            face_panel.push(p as u32);
            face_uvs.push(f.map(|l| offsets[p] + l));
            let q = f.map(|l| t.points[l as usize]);
            let len = |a: P2, c: P2| ((c[0] - a[0]).powi(2) + (c[1] - a[1]).powi(2)).sqrt();
            let sides = [len(q[0], q[1]), len(q[1], q[2]), len(q[2], q[0])];
            for e in 0..3 {
                let (i, j) = (g[e], g[(e + 1) % 3]);
                let key = (i.min(j), i.max(j));
                let (o1, o2) = (sides[(e + 1) % 3], sides[(e + 2) % 3]);
                candidates.entry(key).or_default().push((sides[e], 0.0));
                let bnd = bounds.entry(key).or_insert((0.0, f64::INFINITY));
                bnd.0 = bnd.0.max((o1 - o2).abs());
                bnd.1 = bnd.1.min(o1 + o2);
            }
        }
    }
    // rest length of every edge: its flat length; an edge sewn from two panels takes the
    // shorter, kept inside what the triangle inequality of its faces allows
    let mut rest_lengths: Vec<(u32, u32, f64)> = candidates
        .iter()
        .map(|(&(i, j), c)| {
            let mut l = c.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
            if c.len() > 1 {
                let (lo, up) = bounds[&(i, j)];
                if up > lo && (l <= lo || l >= up) {
                    l = l.clamp(lo + 0.02 * (up - lo), up - 0.02 * (up - lo));
                }
            }
            (i, j, l)
        })
        .collect();
    rest_lengths.sort_by_key(|e| (e.0, e.1));
    MeshFaces {
        faces,
        face_panel,
        face_uvs,
        rest_lengths,
    }
}

/// The global vertices of every edge label: a stitch's both sides under the label of either
/// side's edge, an unstitched labelled edge's inner vertices; each label once, its vertices
/// sorted.
fn edge_labels(
    spec: &Specification,
    order: &[String],
    pidx: &HashMap<&str, usize>,
    b: &Builder,
    welded: &Welded,
) -> Vec<(String, Vec<u32>)> {
    let mut labels: Vec<(String, Vec<u32>)> = Vec::new();
    let mut add_label = |name: &str, ids: Vec<u32>| match labels.iter_mut().find(|(l, _)| l == name)
    {
        Some((_, v)) => v.extend(ids),
        None => labels.push((name.to_string(), ids)),
    };
    let mut stitched: HashMap<(usize, usize), usize> = HashMap::new();
    for (i, st) in spec.pattern.stitches.iter().enumerate() {
        for s in &st.sides {
            stitched.insert((pidx[s.panel.as_str()], s.edge), i);
        }
    }
    for (i, st) in spec.pattern.stitches.iter().enumerate() {
        let label = st
            .sides
            .iter()
            .find_map(|s| spec.pattern.panels[&s.panel].edges[s.edge].label.clone());
        if let Some(label) = label {
            let ids: Vec<u32> = welded.stitch_nodes[i]
                .iter()
                .flatten()
                .map(|&n| welded.global[n as usize])
                .collect();
            add_label(&label, ids);
        }
    }
    for (p, name) in order.iter().enumerate() {
        for (k, edge) in spec.pattern.panels[name].edges.iter().enumerate() {
            if let (Some(label), None) = (&edge.label, stitched.get(&(p, k))) {
                let r = &b.ranges[p][k];
                let ids: Vec<u32> = r[1..r.len() - 1]
                    .iter()
                    .map(|&l| welded.global[(welded.offsets[p] + l) as usize])
                    .collect();
                add_label(label, ids);
            }
        }
    }
    for (_, v) in labels.iter_mut() {
        v.sort_unstable();
        v.dedup();
    }
    labels
}

/// Per panel: its flat and meshed areas, vertices, faces and smallest angle.
fn panel_summaries(
    spec: &Specification,
    order: &[String],
    b: &Builder,
) -> Result<Vec<PanelMesh>, MeshError> {
    let mut panels = Vec::new();
    for (p, name) in order.iter().enumerate() {
        let panel = &spec.pattern.panels[name];
        let t = &b.tri[p];
        let flat_area = signed_area(&outline(name, panel, 256)?).abs();
        panels.push(PanelMesh {
            name: name.clone(),
            label: panel.label.clone(),
            flat_area,
            mesh_area: t.area(),
            vertices: t.points.len(),
            faces: t.faces.len(),
            min_angle_deg: t.min_angle_deg(),
        });
    }
    Ok(panels)
}

/// Islands per panel: local coordinates shifted to start at 0, stacked in columns of
/// floor(sqrt(n)) islands with 3 cm gaps, scaled into [0, 1]² keeping the aspect ratio.
fn uv_layout(tri: &[PanelTriangulation]) -> Vec<[f64; 2]> {
    const PAD: f64 = 3.0;
    let per_column = ((tri.len() as f64).sqrt().floor() as usize).max(1);
    let mut uvs = Vec::new();
    let (mut x, mut y, mut col_w, mut max_u, mut max_v) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (i, t) in tri.iter().enumerate() {
        if i > 0 && i % per_column == 0 {
            x += col_w + PAD;
            y = 0.0;
            col_w = 0.0;
        }
        let (lo, hi) = t.bounds();
        for p in &t.points {
            let uv = [x + p[0] - lo[0], y + p[1] - lo[1]];
            max_u = max_u.max(uv[0]);
            max_v = max_v.max(uv[1]);
            uvs.push(uv);
        }
        col_w = col_w.max(hi[0] - lo[0]);
        y += hi[1] - lo[1] + PAD;
    }
    let w = (max_u + PAD).max(max_v + PAD);
    uvs.iter().map(|p| [p[0] / w, p[1] / w]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(side_cm: f64) -> Specification {
        Specification::from_json(&format!(
            r#"{{"pattern": {{"panels": {{"p": {{"translation": [0, 100, 15],
            "rotation": [0, 0, 0], "vertices": [[0, 0], [{side_cm}, 0], [{side_cm}, {side_cm}], [0, {side_cm}]],
            "edges": [{{"endpoints": [0, 1]}}, {{"endpoints": [1, 2]}},
                      {{"endpoints": [2, 3]}}, {{"endpoints": [3, 0]}}]}}}}, "stitches": []}},
            "properties": {{"curvature_coords": "relative", "units_in_meter": 100}}}}"#
        ))
        .unwrap()
    }

    #[test]
    fn a_pattern_too_large_to_mesh_is_an_error_before_allocating() {
        let params = |res| BoxMeshParams {
            resolution_cm: res,
            refine: false,
            ..BoxMeshParams::default()
        };
        assert!(box_mesh(&square(40.0), &params(2.0)).is_ok());
        // 90 m a side at 1 cm: about 10^8 vertices
        let e = box_mesh(&square(9000.0), &params(1.0))
            .unwrap_err()
            .to_string();
        assert!(e.contains("vertices") && e.contains("too fine"), "{e}");
        let e = box_mesh(&square(40.0), &params(1e-4))
            .unwrap_err()
            .to_string();
        assert!(e.contains("vertices"), "{e}");
    }
}
