//! The meshes stage end to end: GarmentCode's sample patterns on mean_all become box meshes with
//! UVs and labels; a broken specification fails alone, naming its panel and edge.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::ledger::{Ledger, Status};
use garmentgen::runner::{Pipeline, RunOptions};
use garmentgen_core::table::read_parquet;
use std::path::Path;
use std::time::Duration;

/// The pipeline of a pipeline.toml in `dir` with no sampled bodies or designs and these
/// `[stages.meshes]` sources (TOML inline tables, comma-separated).
fn meshes_pipeline(dir: &Path, sources: &str) -> Pipeline {
    meshes_pipeline_with(dir, sources, "")
}

/// [`meshes_pipeline`] with more `[stages.meshes]` lines.
fn meshes_pipeline_with(dir: &Path, sources: &str, more: &str) -> Pipeline {
    let text = format!(
        "[dataset]\nsize = 0\nseed = 1\nout = \"ds\"\n[stages.meshes]\nsources = [{sources}]\n{more}"
    );
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.join("pipeline.toml"))).unwrap();
    build_pipeline(&cfg, None).unwrap()
}

/// Running up to the meshes stage on two threads.
fn meshes_only() -> RunOptions {
    RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(120),
        ..RunOptions::for_targets(&["meshes"])
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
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
    let p = meshes_pipeline(
        dir.path(),
        &format!(
            "{{ folder = \"{}\", body_obj = \"{}\", body_segmentation = \"{}\" }}, \
             {{ folder = \"broken\", id_prefix = \"b_\" }}",
            shared.join("patterns").display(),
            shared.join("bodies/mean_all.obj").display(),
            shared.join("bodies/ggg_body_segmentation.json").display()
        ),
    );
    let opts = RunOptions {
        compact_every: 4,
        ..meshes_only()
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
    // the PLY (the default format): the counts of the table, a UV per face corner, and seam
    // vertices with a UV per side (more distinct vertex-UV pairs than vertices)
    let ply_path = p.root.join("meshes/shirt_mean/box_mesh.ply");
    let ply_file = std::fs::read(&ply_path).unwrap();
    let ply_bytes = ply_file.len();
    let ply = garmentgen_mesh::ply_mesh::read_ply_mesh(&ply_file).unwrap();
    assert_eq!(ply.positions.len() as i64, int("vertices"));
    assert_eq!(ply.faces.len() as i64, int("faces"));
    let corners = ply.corner_uvs.clone().expect("texcoord per face");
    let mut pairs = std::collections::HashSet::new();
    for (f, uv) in ply.faces.iter().zip(&corners) {
        for k in 0..3 {
            assert!(uv[k].iter().all(|c| (0.0..=1.0).contains(c)), "{uv:?}");
            pairs.insert((f[k], uv[k].map(f32::to_bits)));
        }
    }
    assert!(pairs.len() > ply.positions.len());
    let path_of = |df: &polars::prelude::DataFrame| {
        df.column("mesh_path")
            .unwrap()
            .str()
            .unwrap()
            .get(row)
            .unwrap()
            .to_string()
    };
    assert_eq!(path_of(&df), "meshes/shirt_mean/box_mesh.ply");
    let mesh = garmentgen_mesh::mesh_file::read_mesh_file(&ply_path).unwrap();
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

    // `export-obj` of the PLY dataset: the OBJ text the stage writes with mesh_format = "obj",
    // compared with that below
    let exported = dir.path().join("exported");
    let summary = garmentgen::export::export_obj(&p.root, &exported, None).unwrap();
    assert_eq!((summary.box_meshes, summary.failures.len()), (5, 0));
    let exported_obj = exported.join("meshes/shirt_mean/box_mesh.obj");
    let e = garmentgen::export::export_obj(&p.root, &p.root.join("meshes/x"), None).unwrap_err();
    assert!(e.to_string().contains("inside the dataset"), "{e}");

    // mesh_format = "obj": the same mesh as OBJ text (v, vt with more texture vertices than
    // vertices, f v/vt), the PLY removed as a stale output, the table naming the OBJ
    let sources = format!(
        "{{ folder = \"{}\", body_obj = \"{}\", body_segmentation = \"{}\" }}",
        shared.join("patterns").display(),
        shared.join("bodies/mean_all.obj").display(),
        shared.join("bodies/ggg_body_segmentation.json").display()
    );
    let p = meshes_pipeline_with(dir.path(), &sources, "mesh_format = \"obj\"\n");
    p.run(&meshes_only()).unwrap();
    let obj_path = p.root.join("meshes/shirt_mean/box_mesh.obj");
    assert!(!ply_path.exists(), "the PLY is left beside the OBJ");
    let obj = std::fs::read_to_string(&obj_path).unwrap();
    let count = |prefix: &str| obj.lines().filter(|l| l.starts_with(prefix)).count();
    assert!(count("vt ") > count("v "));
    assert!(obj
        .lines()
        .find(|l| l.starts_with("f "))
        .unwrap()
        .contains('/'));
    let df = read_parquet(&p.root.join("meshes/meshes.parquet")).unwrap();
    assert_eq!(path_of(&df), "meshes/shirt_mean/box_mesh.obj");
    let from_obj = garmentgen_mesh::mesh_file::read_textured_mesh_file(&obj_path).unwrap();
    assert_eq!(from_obj.mesh.faces, ply.faces);
    // OBJ keeps 5 decimals (cm, 5e-6 off at most), PLY single precision (half a step at 130 cm:
    // 7.6e-6): the same vertices within 2e-5 cm
    for (a, b) in from_obj.mesh.positions.iter().zip(&ply.positions) {
        assert!(
            (0..3).all(|k| (a[k] - b[k] as f64).abs() < 2e-5),
            "{a:?} {b:?}"
        );
    }
    for (t, uv) in from_obj.face_uvs.iter().zip(&corners) {
        for k in 0..3 {
            let o = from_obj.uvs[t[k] as usize];
            assert!((0..2).all(|j| (o[j] - uv[k][j] as f64).abs() < 1e-6));
        }
    }
    // the exported OBJ is the stage's OBJ: the same faces and texture vertices, positions within
    // the two roundings, corner UVs within the OBJ's 6 decimals
    let export = garmentgen_mesh::mesh_file::read_textured_mesh_file(&exported_obj).unwrap();
    assert_eq!(export.mesh.faces, from_obj.mesh.faces);
    assert_eq!(export.uvs.len(), from_obj.uvs.len());
    for (a, b) in export.mesh.positions.iter().zip(&from_obj.mesh.positions) {
        assert!((0..3).all(|k| (a[k] - b[k]).abs() < 2e-5), "{a:?} {b:?}");
    }
    for (s, o) in export.face_uvs.iter().zip(&from_obj.face_uvs) {
        for k in 0..3 {
            let (a, b) = (export.uvs[s[k] as usize], from_obj.uvs[o[k] as usize]);
            assert!((0..2).all(|j| (a[j] - b[j]).abs() < 2e-6), "{a:?} {b:?}");
        }
    }
    // the reason for the PLY: the OBJ text is larger (about 1.4x with the per-corner UVs)
    let obj_bytes = std::fs::metadata(&obj_path).unwrap().len() as f64;
    assert!(
        obj_bytes > 1.25 * ply_bytes as f64,
        "{obj_bytes} against {ply_bytes}"
    );
}

/// A folder in GarmentCodeData's published layout: one folder per data point (the same design
/// on the neutral body and on a random body, in default_body/ and random_body/), each with its
/// specification and body measurements, whose body_sample names the body mesh.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn a_garmentcodedata_folder_is_meshed_on_each_data_points_own_body() {
    let dir = tempfile::tempdir().unwrap();
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/garmentcode");
    let spec =
        std::fs::read_to_string(shared.join("patterns/shirt_mean_specification.json")).unwrap();
    let measurements = std::fs::read_to_string(shared.join("bodies/mean_all.yaml")).unwrap();
    let data_point = |group: &str, name: &str, body_sample: &str| {
        let folder = dir.path().join("gcd").join(group).join("data").join(name);
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join(format!("{name}_specification.json")), &spec).unwrap();
        std::fs::write(
            folder.join(format!("{name}_body_measurements.yaml")),
            format!(
                "{}\n  body_sample: {body_sample}\n",
                measurements.trim_end()
            ),
        )
        .unwrap();
        std::fs::write(
            folder.join(format!("{name}_design_params.yaml")),
            "design: {}\n",
        )
        .unwrap();
    };
    data_point("default_body", "rand_A", "mean_all");
    data_point("random_body", "rand_A", "rand_B_straight");
    data_point("random_body", "rand_C", "nowhere_straight");
    // the random body: the neutral one 4 % larger, in its own folder
    let meshes = dir.path().join("body_meshes");
    std::fs::create_dir(&meshes).unwrap();
    let mean_obj = std::fs::read_to_string(shared.join("bodies/mean_all.obj")).unwrap();
    let larger: String = mean_obj
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(xyz) => {
                let p: Vec<f64> = xyz.split_whitespace().map(|v| v.parse().unwrap()).collect();
                format!("v {} {} {}\n", 1.04 * p[0], 1.04 * p[1], 1.04 * p[2])
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(meshes.join("rand_B_straight.obj"), larger).unwrap();
    let sources = format!(
        "{{ folder = \"gcd\", layout = \"garmentcodedata\", body_meshes = [\"body_meshes\", \"{}\"], \
         body_segmentation = \"{}\" }}",
        shared.join("bodies").display(),
        shared.join("bodies/ggg_body_segmentation.json").display()
    );
    let p = meshes_pipeline(dir.path(), &sources);
    let opts = meshes_only();
    let s = p.run(&opts).unwrap();
    let m = s.iter().find(|x| x.stage == "meshes").unwrap();
    assert_eq!((m.done, m.failed), (2, 1));
    // the data point whose body mesh is nowhere fails alone, saying which and where it looked
    let ledger = Ledger::load(&p.root, "meshes").unwrap();
    let reason = ledger.entries["random_body.data.rand_C"]
        .reason
        .clone()
        .unwrap();
    assert!(
        reason.contains("nowhere_straight") && reason.contains("body_meshes"),
        "{reason}"
    );
    // each is meshed on its own body: the random one 4 % larger, labelled by the segmentation
    for (id, body) in [
        ("default_body.data.rand_A", "mean_all.obj"),
        ("random_body.data.rand_A", "rand_B_straight.obj"),
    ] {
        let body_json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(p.root.join("meshes").join(id).join("body.json")).unwrap(),
        )
        .unwrap();
        assert!(
            body_json["obj"].as_str().unwrap().ends_with(body),
            "{id}: {body_json}"
        );
        let vertices =
            read_parquet(&p.root.join("meshes").join(id).join("vertices.parquet")).unwrap();
        let parts = vertices.column("body_part").unwrap().str().unwrap();
        let arms = (0..parts.len())
            .filter(|&i| parts.get(i).is_some_and(|p| p.ends_with("_arm")))
            .count();
        assert!(arms > 100, "{id}: {arms} vertices on the arms");
    }
    // a second run has nothing to do; a changed body remakes only its data point
    let s = p.run(&opts).unwrap();
    let m = s.iter().find(|x| x.stage == "meshes").unwrap();
    assert_eq!(m.done, 0, "{m:?}");
    let obj = meshes.join("rand_B_straight.obj");
    let changed = std::fs::read_to_string(&obj).unwrap() + "# moved\n";
    std::fs::write(&obj, changed).unwrap();
    let p = meshes_pipeline(dir.path(), &sources);
    let s = p.run(&opts).unwrap();
    let m = s.iter().find(|x| x.stage == "meshes").unwrap();
    assert_eq!(m.done, 1, "{m:?}");
}
