//! The measurements stage end to end: every body measured, a GarmentCode YAML and landmarks per
//! body, a body that cannot be measured recorded as failed while the rest go on.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::ledger::{Ledger, Status};
use garmentgen::runner::RunOptions;
use garmentgen_core::table::read_parquet;
use std::path::Path;
use std::time::Duration;

fn opts() -> RunOptions {
    RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(120),
        compact_every: 4,
        ..RunOptions::for_targets(&["measurements"])
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn every_body_is_measured_and_a_t_pose_fails_alone() {
    let dir = tempfile::tempdir().unwrap();
    // a body in a T-pose: valid for the bodies stage, not measurable
    let model =
        garmentgen_body::BodyModel::from_bytes(garmentgen_stage_bodies::EMBEDDED_MODEL).unwrap();
    let shape = model.shape(&vec![0.0; model.components()]);
    let (mut vertices, _) = model.pose_arms(&shape, 1.0);
    garmentgen_body::sample::align_to_floor(&mut vertices);
    let tpose = dir.path().join("tpose.obj");
    std::fs::write(
        &tpose,
        garmentgen_mesh::obj::write_obj(&model.mesh(vertices), &[]),
    )
    .unwrap();
    let gc = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/garmentcode/bodies");
    let text = format!(
        "[dataset]\nsize = 3\nseed = 5\nout = \"ds\"\n[stages.bodies]\nsource = \"import\"\n\
         import = [{{ obj = \"{}\", id = \"tpose\" }}, {{ obj = \"{}\", id = \"gc_female\" }}]\n\
         [stages.measurements]\nleg_circ = \"min\"\n",
        tpose.display(),
        gc.join("mean_female.obj").display()
    );
    std::fs::write(dir.path().join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.path().join("pipeline.toml"))).unwrap();
    let p = build_pipeline(&cfg, None).unwrap();
    let s = p.run(&opts()).unwrap();
    let m = s.iter().find(|x| x.stage == "measurements").unwrap();
    assert_eq!(
        (m.done, m.failed),
        (2, 1),
        "mean and gc_female measured, tpose failed"
    );
    let ledger = Ledger::load(&p.root, "measurements").unwrap();
    assert_eq!(ledger.entries["tpose"].status, Status::Failed);
    let reason = ledger.entries["tpose"].reason.clone().unwrap_or_default();
    assert!(
        reason.contains("A-pose") && reason.contains("bodies/tpose/body.ply"),
        "{reason}"
    );

    let df = read_parquet(&p.root.join("measurements/measurements.parquet")).unwrap();
    assert_eq!(df.height(), 2);
    // plan order, as docs/dataset.md says: the neutral body first, then the bodies stage's order
    let ids = df.column("sample_id").unwrap().str().unwrap().clone();
    assert_eq!((ids.get(0), ids.get(1)), (Some("mean"), Some("gc_female")));
    for (key, _) in garmentgen_measure::GARMENTCODE_KEYS {
        let col = df.column(key).unwrap().f64().unwrap().clone();
        assert_eq!(col.null_count(), 0, "{key}");
        assert!(
            (0..col.len()).all(|i| col.get(i).is_some_and(|v| v.is_finite() && v > 0.0)),
            "{key}"
        );
    }
    // leg_circ follows the configured rule
    let col = |k: &str| df.column(k).unwrap().f64().unwrap().get(1).unwrap();
    assert_eq!(
        col("leg_circ"),
        col("leg_circ_left").min(col("leg_circ_right"))
    );
    // the YAML is GarmentCode's: a body map of its 26 keys
    let yaml =
        std::fs::read_to_string(p.root.join("measurements/gc_female/measurements.yaml")).unwrap();
    let keys: Vec<&str> = yaml
        .lines()
        .filter_map(|l| l.strip_prefix("  ")?.split(':').next())
        .collect();
    assert!(yaml.contains("\nbody:\n"));
    assert_eq!(keys, garmentgen_measure::GARMENTCODE_KEYS.map(|(k, _)| k));
    let bust: f64 = yaml
        .lines()
        .find_map(|l| l.trim().strip_prefix("bust: ")?.parse().ok())
        .unwrap();
    assert!((bust - 97.4076).abs() < 1.5, "{bust}");
    let lm: serde_json::Value = serde_json::from_slice(
        &std::fs::read(p.root.join("measurements/gc_female/landmarks.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(
        lm["positions"].as_object().unwrap().len(),
        garmentgen_measure::LANDMARK_NAMES.len()
    );
    assert!(lm["methods"]["crotch_point"]
        .as_str()
        .unwrap()
        .contains("sweep"));
    // a second run does nothing
    let s = p.run(&opts()).unwrap();
    let m = s.iter().find(|x| x.stage == "measurements").unwrap();
    assert_eq!((m.done, m.skipped), (0, 2));
}
