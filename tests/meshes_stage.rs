//! The meshes stage end to end: GarmentCode's sample patterns on mean_all become box meshes with
//! UVs and labels; a broken specification fails alone, naming its panel and edge.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::ledger::{Ledger, Status};
use garmentgen::runner::RunOptions;
use garmentgen_core::table::read_parquet;
use std::path::Path;
use std::time::Duration;

#[test]
fn sample_patterns_become_labelled_box_meshes() {
    let dir = tempfile::tempdir().unwrap();
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/garmentcode");
    // a folder with one good and one broken specification
    let broken = dir.path().join("broken");
    std::fs::create_dir(&broken).unwrap();
    let shirt =
        std::fs::read_to_string(shared.join("patterns/shirt_mean_specification.json")).unwrap();
    std::fs::write(broken.join("shirt_specification.json"), &shirt).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&shirt).unwrap();
    v["pattern"]["stitches"][0][1]["edge"] = serde_json::json!(42);
    let panel = v["pattern"]["stitches"][0][1]["panel"]
        .as_str()
        .unwrap()
        .to_string();
    std::fs::write(broken.join("bad_specification.json"), v.to_string()).unwrap();
    let text = format!(
        "[dataset]\nsize = 0\nseed = 1\nout = \"ds\"\n[stages.meshes]\nsources = [\
         {{ folder = \"{}\", body_obj = \"{}\", body_segmentation = \"{}\" }}, {{ folder = \"broken\", id_prefix = \"b_\" }}]\n",
        shared.join("patterns").display(),
        shared.join("bodies/mean_all.obj").display(),
        shared.join("bodies/ggg_body_segmentation.json").display()
    );
    std::fs::write(dir.path().join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.path().join("pipeline.toml"))).unwrap();
    let p = build_pipeline(&cfg, None).unwrap();
    let opts = RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(120),
        compact_every: 4,
        ..RunOptions::for_targets(&["meshes"])
    };
    let s = p.run(&opts).unwrap();
    let m = s.iter().find(|x| x.stage == "meshes").unwrap();
    assert_eq!((m.done, m.failed), (5, 1));
    let ledger = Ledger::load(&p.root, "meshes").unwrap();
    assert_eq!(ledger.entries["b_bad"].status, Status::Failed);
    let reason = ledger.entries["b_bad"].reason.clone().unwrap();
    assert!(
        reason.contains(&format!("panel {panel:?}, edge 42"))
            && reason.contains("bad_specification.json"),
        "{reason}"
    );

    let df = read_parquet(&p.root.join("meshes/meshes.parquet")).unwrap();
    assert_eq!(df.height(), 5);
    let ids: Vec<String> = (0..5)
        .map(|i| {
            df.column("sample_id")
                .unwrap()
                .str()
                .unwrap()
                .get(i)
                .unwrap()
                .to_string()
        })
        .collect();
    let row = ids.iter().position(|i| i == "shirt_mean").unwrap();
    let int = |c: &str| df.column(c).unwrap().i64().unwrap().get(row).unwrap();
    assert_eq!(int("non_manifold_edges"), 0);
    assert_eq!(int("components"), 1);
    assert!(int("faces") > 10_000 && int("open_edges") > 100);
    // the OBJ: v, vt with more texture vertices than vertices (seams have one per panel), f v/vt
    let obj = std::fs::read_to_string(p.root.join("meshes/shirt_mean/box_mesh.obj")).unwrap();
    let count = |prefix: &str| obj.lines().filter(|l| l.starts_with(prefix)).count() as i64;
    assert_eq!(count("v "), int("vertices"));
    assert_eq!(count("f "), int("faces"));
    assert!(count("vt ") > count("v "));
    assert!(obj
        .lines()
        .find(|l| l.starts_with("f "))
        .unwrap()
        .contains('/'));
    let mesh = garmentgen_core::obj::read_obj_file(&p.root.join("meshes/shirt_mean/box_mesh.obj"))
        .unwrap();
    assert_eq!(mesh.topology().non_manifold_edges, 0);
    // per-vertex labels: one row per vertex; sleeves on the arms, the torso on the body
    let verts = read_parquet(&p.root.join("meshes/shirt_mean/vertices.parquet")).unwrap();
    assert_eq!(verts.height() as i64, int("vertices"));
    let parts = verts.column("body_part").unwrap().str().unwrap().clone();
    let panels = verts.column("panel").unwrap().str().unwrap().clone();
    let mut arm_sleeve = 0;
    let mut sleeve = 0;
    for i in 0..verts.height() {
        if panels.get(i).unwrap().contains("sleeve") {
            sleeve += 1;
            if parts.get(i).unwrap().ends_with("_arm") {
                arm_sleeve += 1;
            }
        }
    }
    assert!(
        arm_sleeve * 10 > sleeve * 8,
        "{arm_sleeve} of {sleeve} sleeve vertices on an arm"
    );
    let edges = read_parquet(&p.root.join("meshes/shirt_mean/edges.parquet")).unwrap();
    assert_eq!(edges.height() as i64, int("edges"));
    let rest = edges
        .column("rest_length_cm")
        .unwrap()
        .f64()
        .unwrap()
        .clone();
    assert!((0..rest.len()).all(|i| rest.get(i).is_some_and(|l| l > 0.0 && l < 5.0)));
    // the jumpsuit's pants are attached at the waist
    let js = ids.iter().position(|i| i == "js_mean_all").unwrap();
    assert!(
        df.column("lower_interface_vertices")
            .unwrap()
            .i64()
            .unwrap()
            .get(js)
            .unwrap()
            > 50
    );
    assert!(std::fs::read(p.root.join("meshes/shirt_mean/pattern.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
}
