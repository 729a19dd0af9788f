//! Inputs a user feeds that are wrong in size or unit fail as samples, with a reason, and never
//! abort the process: a source body in millimetres, a specification with a 1e30 translation.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::ledger::{Ledger, Status};
use garmentgen::runner::{Pipeline, RunOptions};
use std::path::Path;
use std::time::Duration;

fn pipeline(dir: &Path, extra: &str) -> Pipeline {
    let text = format!(
        "[dataset]\nsize = 1\nseed = 5\nout = \"ds\"\n[stages.patterns]\n\
         mesh_check_resolution_cm = 4.0\n[stages.meshes]\nresolution_cm = 4.0\n{extra}"
    );
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.join("pipeline.toml"))).unwrap();
    build_pipeline(&cfg, None).unwrap()
}

fn run(p: &Pipeline, target: &str) {
    p.run(&RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(120),
        ..RunOptions::for_targets(&[target])
    })
    .unwrap();
}

#[test]
fn a_millimetre_body_and_a_huge_translation_fail_as_samples() {
    let dir = tempfile::tempdir().unwrap();
    // a real specification and the mean body, made by the pipeline itself
    let made = pipeline(dir.path(), "");
    run(&made, "patterns");
    let spec_text = std::fs::read_to_string(
        made.root
            .join("patterns/design_00000/specification_mean.json"),
    )
    .unwrap();
    let mut body =
        garmentgen_mesh::mesh_file::read_mesh_file(&made.root.join("bodies/mean/body.ply"))
            .unwrap();
    for p in &mut body.positions {
        *p = p.map(|c| c * 1000.0);
    }
    let in_mm = garmentgen_mesh::obj::write_obj(&body, &[]);
    let src = dir.path().join("src");
    std::fs::create_dir_all(src.join("mm")).unwrap();
    std::fs::create_dir_all(src.join("far")).unwrap();
    std::fs::write(src.join("mm/body_mm.obj"), in_mm).unwrap();
    std::fs::write(src.join("mm/a_specification.json"), &spec_text).unwrap();
    let mut far: serde_json::Value = serde_json::from_str(&spec_text).unwrap();
    let first = far["pattern"]["panels"]
        .as_object()
        .unwrap()
        .keys()
        .next()
        .unwrap()
        .clone();
    far["pattern"]["panels"][&first]["translation"][0] = serde_json::json!(1e30);
    std::fs::write(src.join("far/b_specification.json"), far.to_string()).unwrap();
    let sources = format!(
        "sources = [{{ folder = \"{}\", body_obj = \"{}\", id_prefix = \"mm_\" }}, \
         {{ folder = \"{}\", id_prefix = \"far_\" }}]\n",
        src.join("mm").display(),
        src.join("mm/body_mm.obj").display(),
        src.join("far").display()
    );
    let p = pipeline(dir.path(), &sources);
    run(&p, "meshes"); // returns: no abort
    let l = Ledger::load(&p.root, "meshes").unwrap();
    let reason = |id: &str| {
        let e = &l.entries[id];
        assert_eq!(e.status, Status::Failed, "{id}");
        e.reason.clone().unwrap()
    };
    let mm = reason("mm_a");
    assert!(
        mm.contains("millimetres") && mm.contains("body_mm.obj"),
        "{mm}"
    );
    let far = reason("far_b");
    assert!(
        far.contains(&format!("panel {first:?}")) && far.contains("100 m"),
        "{far}"
    );
    // the designs of the patterns stage still mesh
    assert_eq!(l.entries["design_00000_mean"].status, Status::Ok);
}

#[test]
fn a_repeated_sample_id_stops_the_run_before_any_stage() {
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path().join("src");
    std::fs::create_dir_all(&src).unwrap();
    // named like the box mesh of the patterns stage's first design, fitted to the mean body
    std::fs::write(src.join("design_00000_mean_specification.json"), "{}").unwrap();
    let sources = format!("sources = [{{ folder = \"{}\" }}]\n", src.display());
    let p = pipeline(dir.path(), &sources);
    let e = p
        .run(&RunOptions::for_targets(&["meshes"]))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("design_00000_mean") && e.contains("meshes") && e.contains("Nothing was run"),
        "{e}"
    );
    assert!(!p.root.join("bodies").exists(), "a stage ran");
}
