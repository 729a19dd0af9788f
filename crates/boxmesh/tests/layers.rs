//! Tiers of a tiered circle skirt, which GarmentCode places overlapping in one plane, start in
//! layers: the box mesh keeps the pattern and its seams, and moves only the lower tiers out.

use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_design::{BodyParams, Design, Value};
use garmentgen_garmentcode::programs::meta_garment;
use std::path::Path;

fn tiered_skirt() -> garmentgen_pattern::Specification {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared");
    let text =
        std::fs::read_to_string(shared.join("reference/garmentcode/bodies/mean_all.yaml")).unwrap();
    let body = BodyParams::from_yaml(&text, "mean_all.yaml").unwrap();
    // GarmentCode's default tiered skirt (golden bottom_SkirtLevels) with three full circle tiers
    // (as design 134 of the 300-design study)
    let golden: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(shared.join("golden/bottom_SkirtLevels.json")).unwrap(),
    )
    .unwrap();
    let mut values: Vec<(String, Value)> = golden["design_values"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| {
            let v = Value::try_from(v).unwrap_or_else(|e| panic!("{k}: {e}"));
            (k.clone(), v)
        })
        .collect();
    for (k, v) in [
        ("levels-skirt.base", Value::Str("SkirtCircle".into())),
        ("levels-skirt.level", Value::Str("SkirtCircle".into())),
        ("levels-skirt.num_levels", Value::Int(3)),
        ("levels-skirt.level_ruffle", Value::Float(1.69)),
        ("levels-skirt.length", Value::Float(0.685)),
        ("levels-skirt.base_length_frac", Value::Float(0.22)),
        ("flare-skirt.length", Value::Float(0.115)),
        ("flare-skirt.rise", Value::Float(0.525)),
        ("flare-skirt.suns", Value::Float(1.555)),
    ] {
        values.retain(|(key, _)| key != k);
        values.push((k.into(), v));
    }
    let (mut garment, _) = meta_garment(&body, &Design::new(values.into_iter().collect())).unwrap();
    garment.assemble().unwrap()
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn overlapping_tiers_start_in_layers_with_the_pattern_unchanged() {
    let spec = tiered_skirt();
    let flat = box_mesh(
        &spec,
        &BoxMeshParams {
            layer_gap_cm: 0.0,
            ..BoxMeshParams::default()
        },
    )
    .unwrap();
    let layered = box_mesh(&spec, &BoxMeshParams::default()).unwrap();
    let order = spec.panel_order();
    // GarmentCode's placement: every tier lies in the plane of the tier above, over it
    let found = garmentgen_boxmesh::layers::layer_offsets(
        &order
            .iter()
            .map(|n| &spec.pattern.panels[n])
            .collect::<Vec<_>>(),
        &flat.triangulations,
        2.0,
    )
    .1;
    assert!(flat.layered.is_empty());
    assert_eq!(layered.layered, found);
    let pairs: Vec<(String, String)> = found
        .iter()
        .map(|o| (order[o.upper].clone(), order[o.lower].clone()))
        .collect();
    for side in ["front", "back"] {
        for (upper, lower) in [("", "_0"), ("_0", "_1"), ("_1", "_2")] {
            let pair = (
                format!("skirt_{side}{upper}"),
                format!("skirt_{side}{lower}"),
            );
            assert!(pairs.contains(&pair), "{pair:?} not in {pairs:?}");
        }
    }
    // the same mesh: vertices, faces, rest lengths; only positions move
    assert_eq!(flat.faces, layered.faces);
    assert_eq!(flat.rest_lengths, layered.rest_lengths);
    assert_eq!(flat.positions.len(), layered.positions.len());
    // a vertex of a panel's own interior moves straight out along the panel's normal, by the
    // panel's layer: 0 for the top tier, then one gap per tier down; fronts to +z, backs to -z
    let mut by_panel: std::collections::BTreeMap<String, f64> = Default::default();
    for (v, (a, b)) in flat.positions.iter().zip(&layered.positions).enumerate() {
        let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        assert!(d.iter().all(|c| c.is_finite()));
        if flat.vertex_on_seam[v] {
            continue;
        }
        assert!(d[0].abs() < 1e-9 && d[1].abs() < 1e-9, "{d:?}");
        by_panel.insert(order[flat.vertex_panel[v] as usize].clone(), d[2]);
    }
    for (panel, dz) in &by_panel {
        let tier = match panel.rsplit('_').next().unwrap() {
            "front" | "back" => 0.0,
            k => k.parse::<f64>().unwrap() + 1.0,
        };
        let sign = if panel.contains("front") { 1.0 } else { -1.0 };
        assert!(
            (dz - sign * 2.0 * tier).abs() < 1e-6,
            "{panel}: moved {dz} cm"
        );
    }
}
