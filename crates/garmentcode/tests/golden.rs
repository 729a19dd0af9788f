//! Parity with GarmentCode: every case of ../shared/golden (design values on mean_all, made by
//! GarmentCode itself) that the ported programs cover gives the same panels, edge counts and
//! stitches, with every vertex within 5 mm of GarmentCode's, in the panel frame and in 3-D.

mod common;

use common::{compare, curve_kind, design};
use garmentgen_design::BodyParams;
use garmentgen_garmentcode::programs::meta_garment;
use garmentgen_pattern::Specification;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

#[test]
fn curve_kinds_tell_curves_apart() {
    use garmentgen_pattern::spec::Curvature as C;
    let circle = |large_arc, right| {
        Some(C::Circle {
            radius: 10.0,
            large_arc,
            right,
        })
    };
    let kinds = [
        curve_kind(&None),
        curve_kind(&Some(C::Quadratic([0.5, 0.1]))),
        curve_kind(&Some(C::Cubic([0.3, 0.1], [0.6, 0.1]))),
        curve_kind(&circle(false, false)),
        curve_kind(&circle(true, false)),
        curve_kind(&circle(false, true)),
    ];
    let distinct: BTreeSet<&String> = kinds.iter().collect();
    assert_eq!(distinct.len(), kinds.len(), "{kinds:?}");
    assert_eq!(
        curve_kind(&Some(C::LegacyQuadratic([0.5, 0.1]))),
        curve_kind(&Some(C::Quadratic([0.2, 0.3])))
    );
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn ported_programs_match_garmentcode() {
    let body_text =
        std::fs::read_to_string(shared().join("reference/garmentcode/bodies/mean_all.yaml"))
            .unwrap();
    let body = BodyParams::from_yaml(&body_text, "mean_all.yaml").unwrap();
    let mut matched = Vec::new();
    let mut not_ported = Vec::new();
    let mut failures = Vec::new();
    let (mut worst_control, mut worst_sleeve_control) = (0.0f64, 0.0f64);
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
                // sleeve openings held to 2.5 cm: GarmentCode's own answer there moves by
                // centimetres under one rounding step (tests/golden_wide.rs)
                let c = compare(&ours, &theirs, 2.5);
                worst_control = worst_control.max(c.worst_control_cm);
                worst_sleeve_control = worst_sleeve_control.max(c.worst_sleeve_control_cm);
                let (problems, worst) = (c.problems, c.worst_vertex_cm);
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
        "worst control point / arc radius difference: {worst_control:.2e} cm \
         (sleeve panels {worst_sleeve_control:.2e} cm)"
    );
    println!("not ported yet ({}): {not_ported:?}", not_ported.len());
    assert!(failures.is_empty(), "{failures:#?}");
    assert!(
        matched.iter().any(|(c, _)| c == "bottom_SkirtCircle"),
        "{matched:?}"
    );
}
