//! A garment being built: the sketch, the panels and the stitches, and its assembly into
//! GarmentCode's specification JSON.

use garmentgen_pattern::spec::{Curvature, Edge as SpecEdge, EdgeRef, Panel as SpecPanel, Stitch};
use garmentgen_pattern::Specification;

use crate::curve::arc_flags;
use crate::interface::{match_interfaces, Interface};
use crate::panel::{euler_xyz_degrees, Panel};
use crate::sketch::{Shape, Sketch};
use crate::{BuildError, V3};

/// Which point of two boxes [`Garment::place_by_interface_aligned`] brings together.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    /// The boxes' centres.
    Center,
    /// The body's left: the largest x.
    Left,
    /// The body's right: the smallest x.
    Right,
    /// The largest y.
    Top,
    /// The smallest y.
    Bottom,
}

/// A garment under construction.
#[derive(Clone, Debug, Default)]
pub struct Garment {
    /// The vertex and edge arena of all its panels.
    pub sketch: Sketch,
    /// Its panels, in the order they were added.
    pub panels: Vec<Panel>,
    /// Matched interface pairs, in the order they were made.
    pub stitches: Vec<(Interface, Interface)>,
}

impl Garment {
    /// Adds a panel; returns its index.
    pub fn add_panel(&mut self, p: Panel) -> usize {
        self.panels.push(p);
        self.panels.len() - 1
    }

    /// The interface `name` of panel `p`.
    pub fn interface(&self, p: usize, name: &str) -> Result<Interface, BuildError> {
        self.panels[p].interfaces.get(name).cloned().ok_or_else(|| {
            BuildError::Geometry(format!(
                "panel {} has no interface {name}",
                self.panels[p].name
            ))
        })
    }

    /// Stitches two interfaces (matching them first, which may split edges); returns them as
    /// matched, for callers that keep them.
    pub fn stitch(
        &mut self,
        a: &Interface,
        b: &Interface,
    ) -> Result<(Interface, Interface), BuildError> {
        let (mut a, mut b) = (a.clone(), b.clone());
        match_interfaces(&mut self.sketch, &mut self.panels, &mut a, &mut b)?;
        self.stitches.push((a.clone(), b.clone()));
        Ok((a, b))
    }

    /// Labels every edge of the interface (GarmentCode's `propagate_label`).
    pub fn label_edges(&mut self, inter: &Interface, label: &str) {
        for &e in &inter.edges {
            self.sketch.e[e].label = Some(label.to_string());
        }
    }

    /// Sets the label of these panels (those without one, unless `overwrite`).
    pub fn set_panel_label(&mut self, panels: &[usize], label: &str, overwrite: bool) {
        for &p in panels {
            if overwrite || self.panels[p].label.is_none() {
                self.panels[p].label = Some(label.to_string());
            }
        }
    }

    /// A copy of panel `p` named `name`: its own edges and vertices, its placement and its
    /// interfaces (on the copy's edges).
    pub fn copy_panel(&mut self, p: usize, name: &str) -> usize {
        let src = self.panels[p].clone();
        let (edges, _) = self.sketch.copy_chain(&src.edges);
        let map: std::collections::HashMap<usize, usize> = src
            .edges
            .iter()
            .copied()
            .zip(edges.iter().copied())
            .collect();
        let id = self.panels.len();
        let mut copy = src.clone();
        copy.name = name.to_string();
        copy.edges = edges;
        for inter in copy.interfaces.values_mut() {
            for (e, panel) in inter.edges.iter_mut().zip(inter.panels.iter_mut()) {
                if *panel == p {
                    *e = map[e];
                    *panel = id;
                }
            }
        }
        self.add_panel(copy)
    }

    /// Puts `new` in place of edge `old` in panel `p`'s loop and in its interfaces.
    pub fn substitute_edge(
        &mut self,
        p: usize,
        old: usize,
        new: &[usize],
    ) -> Result<(), BuildError> {
        let panel = &mut self.panels[p];
        let at = panel.edges.iter().position(|&e| e == old).ok_or_else(|| {
            BuildError::Geometry(format!("edge {old} is not in panel {}", panel.name))
        })?;
        panel.edges.splice(at..=at, new.iter().copied());
        for inter in panel.interfaces.values_mut() {
            inter.substitute_edge(old, new);
        }
        Ok(())
    }

    /// Moves panels (each re-checks its orientation, as GarmentCode's translate_by does).
    pub fn translate_panels(&mut self, panels: &[usize], d: V3) {
        for &p in panels {
            self.panels[p].translate_by(&mut self.sketch, d);
        }
    }

    /// The 3-D box of an interface's default-linearised edges, each on its own panel.
    pub fn interface_bbox(&self, inter: &Interface) -> (V3, V3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (i, &e) in inter.edges.iter().enumerate() {
            let panel = &self.panels[inter.panels[i]];
            for p in self.sketch.linearized(&[e]) {
                let q = panel.point_3d(p);
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
        }
        (lo, hi)
    }

    /// GarmentCode's `place_by_interface` (centre alignment): moves `panels` so that their
    /// interface `own` sits `gap` behind `target`, on the side of the moved panels' centre.
    pub fn place_by_interface(
        &mut self,
        panels: &[usize],
        own: &Interface,
        target: &Interface,
        gap: f64,
    ) {
        self.place_by_interface_aligned(panels, own, target, gap, Align::Center);
    }

    /// As [`Garment::place_by_interface`], aligning the boxes' centres, or their left (+x) or
    /// right (-x) sides, or their tops or bottoms; the gap runs from the centre of the own
    /// interface's box away from the centre of the moved panels.
    pub fn place_by_interface_aligned(
        &mut self,
        panels: &[usize],
        own: &Interface,
        target: &Interface,
        gap: f64,
        align: Align,
    ) {
        let centre = |b: (V3, V3)| [0, 1, 2].map(|k| 0.5 * (b.0[k] + b.1[k]));
        let point = |b: (V3, V3)| {
            let mut c = centre(b);
            match align {
                Align::Center => {}
                Align::Left => c[0] = b.1[0],
                Align::Right => c[0] = b.0[0],
                Align::Top => c[1] = b.1[1],
                Align::Bottom => c[1] = b.0[1],
            }
            c
        };
        let out = point(self.interface_bbox(target));
        let own_box = self.interface_bbox(own);
        let me = point(own_box);
        let me_centre = centre(own_box);
        let whole = centre(self.bbox_3d(panels));
        let dir = [0, 1, 2].map(|k| me_centre[k] - whole[k]);
        let n = (dir.iter().map(|x| x * x).sum::<f64>()).sqrt();
        let d = [0, 1, 2].map(|k| out[k] - (me[k] + gap * dir[k] / n));
        self.translate_panels(panels, d);
    }

    /// GarmentCode's `Component.rotate_by`: every panel turns by `r` about its own pivot and
    /// moves with the turn about the group's pivot (the top centre of their box).
    pub fn rotate_panels(&mut self, panels: &[usize], r: &crate::panel::M3) {
        let (lo, hi) = self.bbox_3d(panels);
        let c = [0.5 * (lo[0] + hi[0]), hi[1], 0.5 * (lo[2] + hi[2])];
        for &p in panels {
            let t = self.panels[p].translation;
            let rel = [t[0] - c[0], t[1] - c[1], t[2] - c[2]];
            let turned = crate::panel::mat_vec(r, rel);
            self.panels[p].rotate_by(&mut self.sketch, r);
            self.panels[p].translate_by(&mut self.sketch, [0, 1, 2].map(|k| turned[k] - rel[k]));
        }
    }

    /// GarmentCode's `place_below`: moves `panels` straight down until their top is `gap` below
    /// the bottom of `above`.
    pub fn place_below(&mut self, panels: &[usize], above: &[usize], gap: f64) {
        let (a, b) = (self.bbox_3d(above), self.bbox_3d(panels));
        self.translate_panels(panels, [0.0, a.0[1] - b.1[1] - gap, 0.0]);
    }

    /// The 3-D box of some panels.
    pub fn bbox_3d(&self, panels: &[usize]) -> (V3, V3) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for &p in panels {
            let (a, b) = self.panels[p].bbox_3d(&self.sketch);
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
            }
        }
        (lo, hi)
    }

    /// The specification GarmentCode's `serialize()` writes: every panel assembled (its pivot
    /// moved to its first vertex, GarmentCode's integer shift included), the stitches by edge
    /// index, and the panel order.
    pub fn assemble(&mut self) -> Result<Specification, BuildError> {
        let mut spec = Specification::from_json(
            r#"{"pattern": {"panels": {}, "stitches": []}, "parameters": {}, "parameter_order": [],
                "properties": {"curvature_coords": "relative", "normalize_panel_translation": false,
                "normalized_edge_loops": true, "units_in_meter": 100}}"#,
        )
        .expect("a valid skeleton");
        for p in 0..self.panels.len() {
            let sp = self.assemble_panel(p)?;
            let name = self.panels[p].name.clone();
            if spec.pattern.panels.insert(name.clone(), sp).is_some() {
                return Err(BuildError::Geometry(format!("two panels are named {name}")));
            }
        }
        let mut stitches = Vec::new();
        for (a, b) in &self.stitches {
            for i in 0..a.edges.len().min(b.edges.len()) {
                let side = |inter: &Interface| -> Result<EdgeRef, BuildError> {
                    let panel = &self.panels[inter.panels[i]];
                    let edge = panel
                        .edges
                        .iter()
                        .position(|&e| e == inter.edges[i])
                        .ok_or_else(|| {
                            BuildError::Geometry(format!(
                                "a stitched edge of {} was split after its stitch was made",
                                panel.name
                            ))
                        })?;
                    Ok(EdgeRef {
                        panel: panel.name.clone(),
                        edge,
                    })
                };
                stitches.push(Stitch {
                    sides: [side(a)?, side(b)?],
                    right_wrong: a.right_wrong[i] || b.right_wrong[i],
                });
            }
        }
        spec.pattern.stitches = stitches;
        spec.pattern.panel_order = Some(panel_order(&spec));
        Ok(spec)
    }

    fn assemble_panel(&mut self, p: usize) -> Result<SpecPanel, BuildError> {
        let first = self.panels[p].edges[0];
        let v0 = self.sketch.v[self.sketch.e[first].start];
        let panel = &mut self.panels[p];
        panel.set_pivot(&mut self.sketch, v0, true);
        let sk = &self.sketch;
        let mut vertices = vec![sk.v[sk.e[first].start]];
        let mut edges = Vec::new();
        for &e in &panel.edges {
            let edge = &sk.e[e];
            let (s, t) = (sk.v[edge.start], sk.v[edge.end]);
            let i0 = if *vertices.last().unwrap() == s {
                vertices.len() - 1
            } else {
                vertices.push(s);
                vertices.len() - 1
            };
            vertices.push(t);
            let curvature = match &edge.shape {
                Shape::Line => None,
                Shape::Circle { cy } => {
                    let (radius, large_arc, right) = arc_flags(s, t, *cy);
                    Some(Curvature::Circle {
                        radius,
                        large_arc,
                        right,
                    })
                }
                Shape::Bezier(c) if c.len() == 1 => Some(Curvature::Quadratic(c[0])),
                Shape::Bezier(c) => Some(Curvature::Cubic(c[0], c[1])),
            };
            edges.push(SpecEdge {
                endpoints: [i0, vertices.len() - 1],
                curvature,
                label: edge.label.clone(),
                extra: Default::default(),
            });
        }
        if vertices.len() > 1 && vertices.last() == vertices.first() {
            vertices.pop();
            edges.last_mut().unwrap().endpoints[1] = 0;
        }
        Ok(SpecPanel {
            translation: panel.translation,
            rotation: euler_xyz_degrees(&panel.rotation),
            vertices,
            edges,
            label: panel.label.clone(),
            extra: Default::default(),
        })
    }
}

/// GarmentCode's panel order: by the x of each panel's highest side midpoint, groups within
/// 10 cm re-sorted by y, then z (names break ties).
pub fn panel_order(spec: &Specification) -> Vec<String> {
    let refs: Vec<(String, V3)> = spec
        .pattern
        .panels
        .iter()
        .map(|(name, p)| {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for v in &p.vertices {
                for k in 0..2 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            let (mx, my) = ((lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0);
            let best = [[mx, hi[1]], [mx, lo[1]], [hi[0], my], [lo[0], my]]
                .iter()
                .map(|&q| garmentgen_pattern::geometry::place(p, q))
                .fold([f64::NAN, f64::NEG_INFINITY, f64::NAN], |a, b| {
                    if b[1] > a[1] {
                        b
                    } else {
                        a
                    }
                });
            (name.clone(), best)
        })
        .collect();
    fuzzy_sort(refs, 0).into_iter().map(|(n, _)| n).collect()
}

fn fuzzy_sort(mut items: Vec<(String, V3)>, dim: usize) -> Vec<(String, V3)> {
    items.sort_by(|a, b| a.1[dim].total_cmp(&b.1[dim]).then_with(|| a.0.cmp(&b.0)));
    if dim == 2 || items.len() < 2 {
        return items;
    }
    let mut out = Vec::new();
    let mut start = 0;
    for j in 1..=items.len() {
        if j == items.len() || items[j].1[dim] - items[start].1[dim] >= 10.0 {
            let group: Vec<_> = items[start..j].to_vec();
            if group.len() > 1 {
                out.extend(fuzzy_sort(group, dim + 1));
            } else {
                out.extend(group);
            }
            start = j;
        }
    }
    out
}
