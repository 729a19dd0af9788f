//! Where the vertices of one box mesh lie on another of the same pattern made at another
//! resolution: both triangulate the same flat panels, so every vertex of the fine mesh lies, in
//! its panel's flat layout, in a triangle of the coarse mesh's layout of that panel. A shape of
//! the coarse mesh (a drape) then carries over to the fine mesh by the barycentric weights.

use crate::BoxMesh;
use garmentgen_pattern::geometry::P2;

/// A fine vertex on the coarse mesh: a coarse face and the weights of its three corners (they
/// add up to 1, each in [0, 1]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Embedding {
    /// The coarse face (index into the coarse mesh's faces).
    pub face: u32,
    /// The weights of its three corners, in the face's corner order.
    pub weights: [f32; 3],
}

/// Why a mesh could not be embedded in another.
#[derive(Debug, thiserror::Error)]
pub enum EmbedError {
    /// The two meshes' panel counts differ (fine, coarse).
    #[error("the meshes have different panels ({0} and {1})")]
    Panels(usize, usize),
    /// A panel (by name) has no triangle in the coarse mesh.
    #[error("panel {0} has no triangle in the coarse mesh")]
    EmptyPanel(String),
    /// A fine vertex (by index) is on no face of its panel.
    #[error("vertex {0} is on no face")]
    Loose(usize),
}

/// The flat layout of a mesh's face: its panel and its corners in the panel's frame (cm).
fn flat_face(mesh: &BoxMesh, f: usize) -> (usize, [P2; 3]) {
    let p = mesh.face_panel[f] as usize;
    let tri = &mesh.triangulations[p];
    let offset = mesh.uv_offsets[p];
    let corners = mesh.face_uvs[f].map(|t| tri.points[(t - offset) as usize]);
    (p, corners)
}

/// Barycentric weights of `q` in triangle `t` (any sign).
fn barycentric(q: P2, t: &[P2; 3]) -> [f64; 3] {
    let [a, b, c] = *t;
    let det = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
    if det.abs() < 1e-18 {
        return [1.0 / 3.0; 3];
    }
    let l0 = ((b[1] - c[1]) * (q[0] - c[0]) + (c[0] - b[0]) * (q[1] - c[1])) / det;
    let l1 = ((c[1] - a[1]) * (q[0] - c[0]) + (a[0] - c[0]) * (q[1] - c[1])) / det;
    [l0, l1, 1.0 - l0 - l1]
}

/// The closest point of segment ab to q, and its parameter along ab.
fn closest_on_segment(q: P2, a: P2, b: P2) -> (P2, f64) {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let t = if l2 > 0.0 {
        (((q[0] - a[0]) * d[0] + (q[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ([a[0] + t * d[0], a[1] + t * d[1]], t)
}

/// The weights of the point of triangle `t` closest to `q` (q inside: its own weights), and
/// the squared distance.
fn clamped(q: P2, t: &[P2; 3]) -> ([f64; 3], f64) {
    let w = barycentric(q, t);
    if w.iter().all(|&x| x >= 0.0) {
        return (w, 0.0);
    }
    let mut best = ([1.0, 0.0, 0.0], f64::INFINITY);
    for e in 0..3 {
        let (p, s) = closest_on_segment(q, t[e], t[(e + 1) % 3]);
        let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
        if d2 < best.1 {
            let mut w = [0.0; 3];
            w[e] = 1.0 - s;
            w[(e + 1) % 3] = s;
            best = (w, d2);
        }
    }
    best
}

/// Every vertex of `fine` on `coarse`: both box meshes of one pattern. A vertex is located in
/// the flat layout of the panel of the first face it is a corner of; a vertex on a curved panel
/// edge, just outside the coarse outline's chords, takes the nearest point of the coarse panel.
pub fn embed(fine: &BoxMesh, coarse: &BoxMesh) -> Result<Vec<Embedding>, EmbedError> {
    if fine.panels.len() != coarse.panels.len() {
        return Err(EmbedError::Panels(fine.panels.len(), coarse.panels.len()));
    }
    // the coarse faces of each panel, in a grid over the panel's flat layout
    let panels = fine.panels.len();
    let mut flat: Vec<Vec<(u32, [P2; 3])>> = vec![Vec::new(); panels];
    for f in 0..coarse.faces.len() {
        let (p, corners) = flat_face(coarse, f);
        flat[p].push((f as u32, corners));
    }
    let grids: Vec<PanelGrid> = flat
        .iter()
        .enumerate()
        .map(|(p, faces)| {
            if faces.is_empty() {
                Err(EmbedError::EmptyPanel(coarse.panels[p].name.clone()))
            } else {
                Ok(PanelGrid::new(faces))
            }
        })
        .collect::<Result<_, _>>()?;
    // each fine vertex in its first face's panel
    let mut seat: Vec<Option<(usize, P2)>> = vec![None; fine.positions.len()];
    for f in 0..fine.faces.len() {
        let (p, corners) = flat_face(fine, f);
        for (k, &v) in fine.faces[f].iter().enumerate() {
            if seat[v as usize].is_none() {
                seat[v as usize] = Some((p, corners[k]));
            }
        }
    }
    seat.iter()
        .enumerate()
        .map(|(v, s)| {
            let (p, q) = s.ok_or(EmbedError::Loose(v))?;
            let (face, w) = grids[p].locate(q, &flat[p]);
            Ok(Embedding {
                face,
                weights: w.map(|x| x as f32),
            })
        })
        .collect()
}

/// The coarse faces of a panel binned in a grid over its flat layout.
struct PanelGrid {
    lo: P2,
    cell: f64,
    dims: [usize; 2],
    cells: Vec<Vec<u32>>,
}

impl PanelGrid {
    fn new(faces: &[(u32, [P2; 3])]) -> Self {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let mut size = 0.0f64;
        for (_, t) in faces {
            for p in t {
                for k in 0..2 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            size += ((t[1][0] - t[0][0]).powi(2) + (t[1][1] - t[0][1]).powi(2)).sqrt();
        }
        // cells about twice a triangle's edge
        let cell = (2.0 * size / faces.len() as f64).max(1e-3);
        let dims = [0, 1].map(|k| (((hi[k] - lo[k]) / cell).floor() as usize + 1).min(4096));
        let mut cells = vec![Vec::new(); dims[0] * dims[1]];
        let grid = Self {
            lo,
            cell,
            dims,
            cells: Vec::new(),
        };
        for (i, (_, t)) in faces.iter().enumerate() {
            let (a, b) = (
                grid.key(
                    t.iter()
                        .fold([f64::INFINITY; 2], |m, p| [m[0].min(p[0]), m[1].min(p[1])]),
                ),
                grid.key(t.iter().fold([f64::NEG_INFINITY; 2], |m, p| {
                    [m[0].max(p[0]), m[1].max(p[1])]
                })),
            );
            for x in a[0]..=b[0] {
                for y in a[1]..=b[1] {
                    cells[y * dims[0] + x].push(i as u32);
                }
            }
        }
        Self { cells, ..grid }
    }

    fn key(&self, p: P2) -> [usize; 2] {
        [0, 1].map(|k| {
            (((p[k] - self.lo[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1)
        })
    }

    /// The face containing `q` (or nearest to it) and the weights of its closest point.
    fn locate(&self, q: P2, faces: &[(u32, [P2; 3])]) -> (u32, [f64; 3]) {
        let k = self.key(q);
        let mut best: Option<(u32, [f64; 3], f64)> = None;
        // rings of cells outwards until a face is found and no nearer one can lie farther out
        for ring in 0..(self.dims[0].max(self.dims[1])) {
            let r = ring as isize;
            for dx in -r..=r {
                for dy in -r..=r {
                    if dx.abs() != r && dy.abs() != r {
                        continue;
                    }
                    let (x, y) = (k[0] as isize + dx, k[1] as isize + dy);
                    if x < 0 || y < 0 || x >= self.dims[0] as isize || y >= self.dims[1] as isize {
                        continue;
                    }
                    for &i in &self.cells[y as usize * self.dims[0] + x as usize] {
                        let (f, t) = &faces[i as usize];
                        let (w, d2) = clamped(q, t);
                        if best.is_none_or(|b| d2 < b.2) {
                            best = Some((*f, w, d2));
                        }
                    }
                }
            }
            if let Some((f, w, d2)) = best {
                // every face within the next ring is at least `ring` cells away
                if d2 == 0.0 || d2.sqrt() <= ring as f64 * self.cell {
                    return (f, w);
                }
            }
        }
        let (f, w, _) = best.expect("a panel with faces");
        (f, w)
    }
}

/// Positions of `fine`'s vertices carried over from a shape `coarse_x` of the coarse mesh.
pub fn carry_over(
    embedding: &[Embedding],
    coarse_faces: &[[u32; 3]],
    coarse_x: &[[f32; 3]],
) -> Vec<[f32; 3]> {
    embedding
        .iter()
        .map(|e| {
            let f = coarse_faces[e.face as usize];
            let mut p = [0.0f32; 3];
            for k in 0..3 {
                let c = coarse_x[f[k] as usize];
                for d in 0..3 {
                    p[d] += e.weights[k] * c[d];
                }
            }
            p
        })
        .collect()
}
