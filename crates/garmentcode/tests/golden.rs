//! Parity with GarmentCode: every case of ../shared/golden (design values on mean_all, made by
//! GarmentCode itself) that the ported programs cover gives the same panels, edge counts and
//! stitches, with every vertex within 5 mm of GarmentCode's, in the panel frame and in 3-D.

use garmentgen_design::{BodyParams, Design, Value};
use garmentgen_garmentcode::programs::meta_garment;
use garmentgen_pattern::geometry::place;
use garmentgen_pattern::Specification;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

fn design(values: &serde_json::Map<String, serde_json::Value>) -> Design {
    Design::new(
        values
            .iter()
            .map(|(k, v)| {
                let v = Value::try_from(v).unwrap_or_else(|e| panic!("{k}: {e}"));
                (k.clone(), v)
            })
            .collect(),
    )
}

/// Differences between two specifications, and the largest vertex distance (cm).
fn compare(ours: &Specification, theirs: &Specification) -> (Vec<String>, f64) {
    let mut problems = Vec::new();
    let names = |s: &Specification| s.pattern.panels.keys().cloned().collect::<BTreeSet<_>>();
    if names(ours) != names(theirs) {
        problems.push(format!("panels {:?} vs {:?}", names(ours), names(theirs)));
        return (problems, f64::INFINITY);
    }
    let mut worst = 0.0f64;
    for (name, t) in &theirs.pattern.panels {
        let o = &ours.pattern.panels[name];
        if o.edges.len() != t.edges.len() || o.vertices.len() != t.vertices.len() {
            problems.push(format!(
                "{name}: {} edges / {} vertices vs {} / {}",
                o.edges.len(),
                o.vertices.len(),
                t.edges.len(),
                t.vertices.len()
            ));
            continue;
        }
        for (k, (a, b)) in o.edges.iter().zip(&t.edges).enumerate() {
            // control points, in cm along the edge (edge-relative times the edge length)
            use garmentgen_pattern::spec::Curvature as C;
            let span = {
                let (p, q) = (t.vertices[b.endpoints[0]], t.vertices[b.endpoints[1]]);
                ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
            };
            let ctrl = |c: &Option<C>| -> Vec<[f64; 2]> {
                match c {
                    Some(C::Quadratic(p)) => vec![*p],
                    Some(C::Cubic(p, q)) => vec![*p, *q],
                    Some(C::Circle { radius, .. }) => vec![[*radius / span.max(1e-9), 0.0]],
                    _ => vec![],
                }
            };
            // sleeve openings come from GarmentCode's curve_match_tangents, a minimisation of
            // a non-smooth objective (the largest curvature over 70 samples) whose optimum
            // depends on L-BFGS-B's path: its control points are held to 2.5 cm (the vertices
            // to 5 mm as everywhere); every other curve to 5 mm
            let ctrl_tol = if name.contains("_sleeve_") { 2.5 } else { 0.5 };
            for (p, q) in ctrl(&a.curvature).iter().zip(ctrl(&b.curvature)) {
                let dcm = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt() * span;
                if name.contains("_sleeve_") {
                    SLEEVE_CTRL_WORST.with(|w| w.set(w.get().max(dcm)));
                }
                if dcm > ctrl_tol {
                    problems.push(format!(
                        "{name} edge {k}: curvature {:?} vs {:?} ({dcm:.3} cm)",
                        a.curvature, b.curvature
                    ));
                }
                if !name.contains("_sleeve_") {
                    CTRL_WORST.with(|w| w.set(w.get().max(dcm)));
                }
            }
            let kind = |e: &garmentgen_pattern::spec::Edge| {
                format!("{:?}", e.curvature)
                    .split('(')
                    .next()
                    .unwrap()
                    .split(' ')
                    .next()
                    .unwrap()
                    .to_string()
            };
            if a.endpoints != b.endpoints || kind(a) != kind(b) || a.label != b.label {
                problems.push(format!("{name} edge {k}: {a:?} vs {b:?}"));
            }
        }
        let mut panel_worst = 0.0f64;
        for (a, b) in o.vertices.iter().zip(&t.vertices) {
            panel_worst = panel_worst.max(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt());
            let (p, q) = (place(o, *a), place(t, *b));
            panel_worst =
                panel_worst.max((0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt());
        }
        if panel_worst > 0.5 {
            problems.push(format!(
                "{name}: vertices off by up to {panel_worst:.3} cm (ours {:?} at {:?}, theirs {:?} at {:?})",
                o.vertices, o.translation, t.vertices, t.translation
            ));
        }
        worst = worst.max(panel_worst);
        if o.label != t.label {
            problems.push(format!("{name}: label {:?} vs {:?}", o.label, t.label));
        }
    }
    let stitches = |s: &Specification| {
        s.pattern
            .stitches
            .iter()
            .map(|st| {
                let mut pair = [
                    (st.sides[0].panel.clone(), st.sides[0].edge),
                    (st.sides[1].panel.clone(), st.sides[1].edge),
                ];
                pair.sort();
                (pair, st.right_wrong)
            })
            .collect::<BTreeSet<_>>()
    };
    if stitches(ours) != stitches(theirs) {
        problems.push(format!(
            "stitches {:?} vs {:?}",
            stitches(ours),
            stitches(theirs)
        ));
    }
    if ours.pattern.panel_order != theirs.pattern.panel_order {
        problems.push(format!(
            "panel order {:?} vs {:?}",
            ours.pattern.panel_order, theirs.pattern.panel_order
        ));
    }
    (problems, worst)
}

thread_local! {
    static CTRL_WORST: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) };
    static SLEEVE_CTRL_WORST: std::cell::Cell<f64> = const { std::cell::Cell::new(0.0) };
}

#[test]
fn ported_programs_match_garmentcode() {
    let body_text =
        std::fs::read_to_string(shared().join("reference/garmentcode/bodies/mean_all.yaml"))
            .unwrap();
    let body = BodyParams::from_yaml(&body_text, "mean_all.yaml").unwrap();
    let mut matched = Vec::new();
    let mut not_ported = Vec::new();
    let mut failures = Vec::new();
    let mut paths: Vec<PathBuf> = std::fs::read_dir(shared().join("golden"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for path in paths {
        let case = path.file_stem().unwrap().to_string_lossy().to_string();
        let g: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let d = design(g["design_values"].as_object().unwrap());
        let theirs = Specification::from_json(&g["spec"].to_string()).unwrap();
        match meta_garment(&body, &d) {
            Err(e) if e.to_string().contains("not ported yet") => not_ported.push(case),
            Err(e) => failures.push(format!("{case}: {e}")),
            Ok((mut garment, length)) => {
                let ours = garment.assemble().unwrap();
                // GarmentCode's own verdict on self-intersection
                let crossing =
                    !garmentgen_garmentcode::checks::self_intersecting_panels(&ours).is_empty();
                if crossing != g["self_intersecting"].as_bool().unwrap() {
                    failures.push(format!(
                        "{case}: self-intersecting {crossing}, GarmentCode says {}",
                        g["self_intersecting"]
                    ));
                }
                let (problems, worst) = compare(&ours, &theirs);
                let want_len = g["total_length"].as_f64().unwrap();
                if !problems.is_empty() || worst > 0.5 || (length - want_len).abs() > 0.5 {
                    failures.push(format!("{case}: worst vertex {worst:.4} cm, length {length:.3} vs {want_len:.3}; {problems:?}"));
                } else {
                    matched.push((case, worst));
                }
            }
        }
    }
    println!("matched {} cases: {matched:?}", matched.len());
    println!(
        "worst control point / arc radius difference: {:.2e} cm",
        CTRL_WORST.with(|w| w.get())
    );
    println!("not ported yet ({}): {not_ported:?}", not_ported.len());
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(
        matched.iter().any(|(c, _)| c == "bottom_SkirtCircle"),
        "{matched:?}"
    );
}
