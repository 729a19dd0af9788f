//! Checks that a specification can be meshed, with errors naming the panel and edge.

use std::collections::HashMap;

use crate::geometry::{outline, Curve, P2};
use crate::spec::Specification;
use crate::PatternError;

/// Every problem that makes a specification unusable, first found first.
pub fn check(spec: &Specification) -> Result<(), PatternError> {
    if spec.pattern.panels.is_empty() {
        return Err(PatternError::general("the pattern has no panels"));
    }
    if spec.properties.curvature_coords != "relative" {
        return Err(PatternError::general(format!(
            "properties.curvature_coords is {:?}; only \"relative\" is supported",
            spec.properties.curvature_coords
        )));
    }
    for (name, panel) in &spec.pattern.panels {
        if panel.edges.len() < 2 {
            return Err(PatternError::at(
                name,
                None,
                format!("{} edges: a panel needs a closed loop", panel.edges.len()),
            ));
        }
        for (k, edge) in panel.edges.iter().enumerate() {
            Curve::of_edge(name, panel, k)?;
            let next = &panel.edges[(k + 1) % panel.edges.len()];
            if edge.endpoints[1] != next.endpoints[0] {
                return Err(PatternError::at(
                    name,
                    Some(k),
                    format!("the edge ends at vertex {} but the next edge starts at {}: the edges must form one closed loop", edge.endpoints[1], next.endpoints[0]),
                ));
            }
        }
        self_intersection(name, &outline(name, panel, 24)?, panel.edges.len(), 24)?;
    }
    if let Some(order) = &spec.pattern.panel_order {
        for p in order {
            if !spec.pattern.panels.contains_key(p) {
                return Err(PatternError::at(
                    p,
                    None,
                    "named in panel_order but not a panel",
                ));
            }
        }
    }
    let mut used: HashMap<(String, usize), usize> = HashMap::new();
    for (i, st) in spec.pattern.stitches.iter().enumerate() {
        for side in &st.sides {
            let Some(panel) = spec.pattern.panels.get(&side.panel) else {
                return Err(PatternError::at(
                    &side.panel,
                    Some(side.edge),
                    format!("stitch {i} names a panel that does not exist"),
                ));
            };
            if side.edge >= panel.edges.len() {
                return Err(PatternError::at(
                    &side.panel,
                    Some(side.edge),
                    format!(
                        "stitch {i} names an edge that does not exist (the panel has {} edges)",
                        panel.edges.len()
                    ),
                ));
            }
            if let Some(j) = used.insert((side.panel.clone(), side.edge), i) {
                return Err(PatternError::at(
                    &side.panel,
                    Some(side.edge),
                    format!("the edge is in stitches {j} and {i}; an edge takes one stitch"),
                ));
            }
        }
        let labels: Vec<&String> = st
            .sides
            .iter()
            .filter_map(|s| spec.pattern.panels[&s.panel].edges[s.edge].label.as_ref())
            .collect();
        if labels.len() == 2 && labels[0] != labels[1] {
            return Err(PatternError::at(
                &st.sides[0].panel,
                Some(st.sides[0].edge),
                format!(
                    "stitch {i} joins edges labelled {:?} and {:?}",
                    labels[0], labels[1]
                ),
            ));
        }
    }
    Ok(())
}

fn segments_cross(a: P2, b: P2, c: P2, d: P2) -> bool {
    let orient =
        |p: P2, q: P2, r: P2| (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
    let (o1, o2, o3, o4) = (
        orient(a, b, c),
        orient(a, b, d),
        orient(c, d, a),
        orient(c, d, b),
    );
    o1 * o2 < 0.0 && o3 * o4 < 0.0
}

/// Whether the closed polyline crosses itself; names the two edges.
fn self_intersection(
    name: &str,
    poly: &[P2],
    edges: usize,
    per_edge: usize,
) -> Result<(), PatternError> {
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue; // neighbours through the closing point
            }
            let (c, d) = (poly[j], poly[(j + 1) % n]);
            if segments_cross(a, b, c, d) {
                let (ei, ej) = ((i / per_edge).min(edges - 1), (j / per_edge).min(edges - 1));
                return Err(PatternError::at(
                    name,
                    Some(ei),
                    format!("the panel outline intersects itself: edge {ei} crosses edge {ej}"),
                ));
            }
        }
    }
    Ok(())
}
