//! Interfaces (the edges through which panels connect) and GarmentCode's stitch matching:
//! before two interfaces are stitched, their edges are split until the two sides have vertices
//! at the same fractions of their (ruffle-scaled) lengths, so that seams meet vertex to vertex.

use crate::panel::Panel;
use crate::sketch::{EId, Sketch};
use crate::BuildError;

/// Per edge: the panel (index into the garment's panels), whether the edge runs against the
/// interface's direction, and whether its stitch joins the fabric right side to wrong side.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Interface {
    /// The edges, in the interface's order.
    pub edges: Vec<EId>,
    /// Per edge: its panel.
    pub panels: Vec<usize>,
    /// Per edge: it runs against the interface's direction.
    pub flipped: Vec<bool>,
    /// Per edge: its stitch joins right side to wrong side.
    pub right_wrong: Vec<bool>,
    /// Ruffle sections: (coefficient, first edge, one past the last edge).
    pub ruffle: Vec<(f64, usize, usize)>,
}

impl Interface {
    /// The edges of one panel with one ruffle coefficient (1: none).
    pub fn new(panel: usize, edges: Vec<EId>, ruffle: f64) -> Self {
        let n = edges.len();
        Self {
            panels: vec![panel; n],
            flipped: vec![false; n],
            right_wrong: vec![false; n],
            ruffle: vec![(ruffle, 0, n)],
            edges,
        }
    }

    /// The interfaces one after the other (GarmentCode's `Interface.from_multiple`).
    pub fn concat(parts: &[&Interface]) -> Self {
        let mut out = Interface::default();
        for p in parts {
            let off = out.edges.len();
            out.edges.extend(&p.edges);
            out.panels.extend(&p.panels);
            out.flipped.extend(&p.flipped);
            out.right_wrong.extend(&p.right_wrong);
            out.ruffle
                .extend(p.ruffle.iter().map(|&(c, a, b)| (c, a + off, b + off)));
        }
        out
    }

    /// Reverses the order of the edges; with `flip_edges`, also toggles every flipped flag.
    pub fn reverse(mut self, flip_edges: bool) -> Self {
        let n = self.edges.len();
        self.edges.reverse();
        self.panels.reverse();
        self.flipped.reverse();
        self.right_wrong.reverse();
        if flip_edges {
            for f in &mut self.flipped {
                *f = !*f;
            }
        }
        self.ruffle = self
            .ruffle
            .iter()
            .rev()
            .map(|&(c, a, b)| (c, n - b, n - a))
            .collect();
        self
    }

    /// Toggles every flipped flag (GarmentCode's `flip_edges`).
    pub fn flip_edges(mut self) -> Self {
        for f in &mut self.flipped {
            *f = !*f;
        }
        self
    }

    /// Per-edge ruffle coefficients, merged into runs of equal value.
    pub fn with_ruffles(panel: usize, edges: Vec<EId>, ruffles: &[f64]) -> Self {
        let mut inter = Interface::new(panel, edges, 1.0);
        inter.ruffle.clear();
        for (i, &c) in ruffles.iter().enumerate() {
            match inter.ruffle.last_mut() {
                Some(r) if r.0 == c => r.2 = i + 1,
                _ => inter.ruffle.push((c, i, i + 1)),
            }
        }
        inter
    }

    fn coefficient(&self, i: usize) -> f64 {
        self.ruffle
            .iter()
            .find(|&&(_, a, b)| i >= a && i < b)
            .map_or(1.0, |r| r.0)
    }

    /// Per edge: its length divided by its ruffle coefficient (ignored within 1e-3 of 1).
    pub fn projecting_lengths(&self, sk: &Sketch) -> Vec<f64> {
        (0..self.edges.len())
            .map(|i| {
                let c = self.coefficient(i);
                let l = sk.length(self.edges[i]);
                if (c - 1.0).abs() >= 1e-3 {
                    l / c
                } else {
                    l
                }
            })
            .collect()
    }

    /// Per edge: its share of the summed [`Interface::projecting_lengths`].
    pub fn projecting_fractions(&self, sk: &Sketch) -> Vec<f64> {
        let l = self.projecting_lengths(sk);
        let total: f64 = l.iter().sum();
        l.iter().map(|x| x / total).collect()
    }

    /// Replaces edge `old`, wherever the interface has it, by `pieces`.
    pub fn substitute_edge(&mut self, old: EId, pieces: &[EId]) {
        if let Some(i) = self.edges.iter().position(|&e| e == old) {
            self.substitute(i, pieces);
        }
    }

    /// Replaces edge `i` by `pieces` (in interface order), which inherit its flags.
    fn substitute(&mut self, i: usize, pieces: &[EId]) {
        let k = pieces.len();
        let (p, f, rw) = (self.panels[i], self.flipped[i], self.right_wrong[i]);
        self.edges.splice(i..=i, pieces.iter().copied());
        self.panels.splice(i..=i, std::iter::repeat_n(p, k));
        self.flipped.splice(i..=i, std::iter::repeat_n(f, k));
        self.right_wrong.splice(i..=i, std::iter::repeat_n(rw, k));
        for r in &mut self.ruffle {
            if r.1 > i {
                r.1 += k - 1;
            }
            if r.2 > i {
                r.2 += k - 1;
            }
        }
    }
}

/// Splits the edges of `inter` so that its projecting fractions include the cumulative
/// `targets` (GarmentCode's `_match_to_fractions`); a split edge is replaced in its panel's loop
/// too.
fn match_to_fractions(
    sk: &mut Sketch,
    panels: &mut [Panel],
    inter: &mut Interface,
    targets: &[f64],
    tol: f64,
) -> Result<(), BuildError> {
    let mut cur = inter.projecting_fractions(sk);
    let (mut in_id, mut add_id) = (0, 0);
    let (mut covered_init, mut covered_added) = (0.0, 0.0);
    while in_id < cur.len() && add_id < targets.len() {
        let next_init = (covered_init + cur[in_id]).min(1.0);
        let next_added = (covered_added + targets[add_id]).min(1.0);
        if (next_init - next_added).abs() < tol {
            covered_init = next_init;
            covered_added = next_added;
            in_id += 1;
            add_id += 1;
        } else if next_init < next_added {
            covered_init = next_init;
            in_id += 1;
        } else {
            let e = inter.edges[in_id];
            let mut split = (cur[in_id] - (next_init - next_added)) / cur[in_id];
            if inter.flipped[in_id] {
                split = 1.0 - split;
            }
            let mut pieces = sk.subdivide(e, &[split, 1.0 - split], true)?;
            let loop_edges = &mut panels[inter.panels[in_id]].edges;
            let at = loop_edges.iter().position(|&x| x == e).ok_or_else(|| {
                BuildError::Geometry("an interface edge is not in its panel".into())
            })?;
            loop_edges.splice(at..=at, pieces.iter().copied());
            if inter.flipped[in_id] {
                pieces.reverse();
            }
            inter.substitute(in_id, &pieces);
            cur = inter.projecting_fractions(sk);
            covered_init += cur[in_id];
            covered_added = next_added;
            in_id += 1;
            add_id += 1;
        }
    }
    if add_id != targets.len() {
        return Err(BuildError::Geometry(
            "projection of the interface fractions failed".into(),
        ));
    }
    Ok(())
}

/// Matches two interfaces for stitching (GarmentCode's `StitchingRule`): nothing when they have
/// the same number of edges at fractions within 0.05, else each side is split at the other's
/// fractions.
pub fn match_interfaces(
    sk: &mut Sketch,
    panels: &mut [Panel],
    a: &mut Interface,
    b: &mut Interface,
) -> Result<(), BuildError> {
    let (fa, fb) = (a.projecting_fractions(sk), b.projecting_fractions(sk));
    if fa.len() == fb.len() && fa.iter().zip(&fb).all(|(x, y)| (x - y).abs() <= 0.05) {
        return Ok(());
    }
    let min_frac = fa.iter().chain(&fb).cloned().fold(f64::INFINITY, f64::min);
    let tol = 1e-2f64.min(min_frac / 2.0);
    match_to_fractions(sk, panels, a, &fb, tol)?;
    match_to_fractions(sk, panels, b, &fa, tol)?;
    Ok(())
}
