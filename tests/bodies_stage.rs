//! The bodies stage's self-intersection check: sampled bodies never pass through themselves
//! (they are redrawn) and record it; an imported body whose legs cross is kept and flagged with
//! the regions ("warn"), or fails ("reject").

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::ledger::{Ledger, Status};
use garmentgen::runner::{Pipeline, RunOptions};
use garmentgen_core::table::{read_parquet, Value};
use std::collections::BTreeMap;
use std::path::Path;
use std::time::Duration;

fn pipeline(dir: &Path, size: usize, bodies: &str) -> Pipeline {
    let text =
        format!("[dataset]\nsize = {size}\nseed = 21\nout = \"ds\"\n[stages.bodies]\n{bodies}");
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    build_pipeline(
        &load_config(Some(&dir.join("pipeline.toml"))).unwrap(),
        None,
    )
    .unwrap()
}

fn run(p: &Pipeline) {
    p.run(&RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(300),
        ..RunOptions::for_targets(&["bodies"])
    })
    .unwrap();
}

#[test]
fn sampled_bodies_never_cross_themselves_and_a_crossing_import_is_flagged() {
    let dir = tempfile::tempdir().unwrap();
    let sampled = pipeline(dir.path(), 24, "");
    run(&sampled);
    let df = read_parquet(&sampled.root.join("bodies/bodies.parquet")).unwrap();
    let counts = df
        .column("self_intersections")
        .unwrap()
        .i64()
        .unwrap()
        .clone();
    assert_eq!(counts.len(), 25);
    assert!(
        (0..counts.len()).all(|i| counts.get(i) == Some(0)),
        "a sampled body crosses itself"
    );

    // the mean body with its left leg pushed 4 cm into the right one
    let mean = sampled.root.join("bodies/mean");
    let seg_text = std::fs::read_to_string(mean.join("segmentation_ggg.json")).unwrap();
    let seg: BTreeMap<String, Vec<u32>> = serde_json::from_str(&seg_text).unwrap();
    let mut mesh = garmentgen_mesh::mesh_file::read_mesh_file(&mean.join("body.ply")).unwrap();
    let centre = |ids: &[u32], m: &garmentgen_mesh::TriMesh| {
        ids.iter().map(|&i| m.positions[i as usize][0]).sum::<f64>() / ids.len() as f64
    };
    let (left, right) = (&seg["left_leg"], &seg["right_leg"]);
    let towards = (centre(right, &mesh) - centre(left, &mesh)).signum();
    for &i in left {
        let p = &mut mesh.positions[i as usize];
        // the thighs only (feet apart): above the knee
        if p[1] > 0.55 {
            p[0] += towards * 0.04;
        }
    }
    let crossed = dir.path().join("crossed.obj");
    garmentgen_core::artifact::write_atomic(
        &crossed,
        garmentgen_mesh::obj::write_obj(&mesh, &[]).as_bytes(),
    )
    .unwrap();
    std::fs::write(dir.path().join("crossed_seg.json"), &seg_text).unwrap();
    let import = "source = \"import\"\nimport = [{ obj = \"crossed.obj\", segmentation = \"crossed_seg.json\", id = \"crossed\" }]\n";
    for (policy, ok) in [("warn", true), ("reject", false)] {
        let dir_p = dir.path().join(policy);
        std::fs::create_dir_all(&dir_p).unwrap();
        for f in ["crossed.obj", "crossed_seg.json"] {
            std::fs::copy(dir.path().join(f), dir_p.join(f)).unwrap();
        }
        let p = pipeline(
            &dir_p,
            0,
            &format!("{import}on_self_intersection = \"{policy}\"\n"),
        );
        run(&p);
        let l = Ledger::load(&p.root, "bodies").unwrap();
        let e = &l.entries["crossed"];
        if ok {
            assert_eq!(e.status, Status::Ok);
            let n = match e.row.get("self_intersections") {
                Some(Value::I64(n)) => *n,
                other => panic!("{other:?}"),
            };
            let regions = match e.row.get("self_intersection_regions") {
                Some(Value::Str(s)) => s.clone(),
                other => panic!("{other:?}"),
            };
            assert!(
                n > 0 && regions.contains("left_leg/right_leg"),
                "{n}: {regions}"
            );
        } else {
            assert_eq!(e.status, Status::Failed);
            let reason = e.reason.clone().unwrap();
            assert!(
                reason.contains("left_leg/right_leg") && reason.contains("crossed.obj"),
                "{reason}"
            );
        }
    }
}

#[test]
fn an_upside_down_import_fails_at_import_and_one_without_segmentation_is_segmented() {
    let dir = tempfile::tempdir().unwrap();
    let made = pipeline(dir.path(), 0, "");
    run(&made);
    let mesh = garmentgen_mesh::mesh_file::read_mesh_file(&made.root.join("bodies/mean/body.ply"))
        .unwrap();
    let write = |name: &str, m: &garmentgen_mesh::TriMesh| {
        std::fs::write(
            dir.path().join(name),
            garmentgen_mesh::obj::write_obj(m, &[]),
        )
        .unwrap();
    };
    write("plain.obj", &mesh);
    let mut flipped = mesh.clone();
    flipped.positions.iter_mut().for_each(|p| p[1] = -p[1]);
    write("flipped.obj", &flipped);
    // a closed box of a body's size: no crotch, no arms, nothing to cut it at
    let corners: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { -0.2 } else { 0.2 },
                if i & 2 == 0 { 0.0 } else { 1.7 },
                if i & 4 == 0 { -0.15 } else { 0.15 },
            ]
        })
        .collect();
    let faces = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    write("box.obj", &garmentgen_mesh::TriMesh::new(corners, faces));
    let p = pipeline(
        dir.path(),
        0,
        "source = \"import\"\nimport = [{ obj = \"plain.obj\", id = \"plain\" }, { obj = \"flipped.obj\", id = \"flipped\" }, { obj = \"box.obj\", id = \"box\" }]\n",
    );
    run(&p);
    let l = Ledger::load(&p.root, "bodies").unwrap();
    let e = &l.entries["flipped"];
    assert_eq!(e.status, Status::Failed);
    let reason = e.reason.clone().unwrap();
    assert!(
        reason.contains("upside down") && reason.contains("flipped.obj"),
        "{reason}"
    );
    // the mean body without its labels: segmented from its geometry, mostly as the model
    // labels it (crates/measure/tests/segmentation.rs compares part by part)
    let e = &l.entries["plain"];
    assert_eq!(e.status, Status::Ok);
    match e.row.get("segmentation_source") {
        Some(Value::Str(s)) => assert!(s.starts_with("geometric"), "{s}"),
        other => panic!("{other:?}"),
    }
    let labels = |path: std::path::PathBuf| -> Vec<String> {
        let seg: std::collections::BTreeMap<String, Vec<usize>> =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let mut of = vec![String::new(); mesh.positions.len()];
        for (part, vs) in seg {
            for v in vs {
                of[v] = part.clone();
            }
        }
        of
    };
    let model = labels(made.root.join("bodies/mean/segmentation.json"));
    let geometric = labels(p.root.join("bodies/plain/segmentation.json"));
    let outside = model.iter().filter(|l| *l != "internal").count();
    let same = model
        .iter()
        .zip(&geometric)
        .filter(|(m, g)| *m != "internal" && m == g)
        .count();
    assert!(
        same as f64 > 0.9 * outside as f64,
        "{same} of {outside} vertices labelled as the model labels them"
    );
    for part in ["left_arm", "right_arm", "left_leg", "right_leg", "head"] {
        assert!(geometric.iter().any(|g| g == part), "no {part}");
    }
    // a box: not a body to cut, all trunk, and the table says why
    let e = &l.entries["box"];
    assert_eq!(e.status, Status::Ok, "{:?}", e.reason);
    match e.row.get("segmentation_source") {
        Some(Value::Str(s)) => assert!(
            s.starts_with("none") && s.contains("could not be segmented"),
            "{s}"
        ),
        other => panic!("{other:?}"),
    }
}

/// `mesh_format = "obj"` writes the same bodies as OBJ text: the same faces, the same vertices
/// within the PLY's single precision (0.12 µm at 2 m) and the OBJ's 7 decimals, the table naming
/// the file, the PLY gone; the PLY is about half the OBJ's bytes.
#[test]
fn a_body_is_the_same_in_ply_and_in_obj() {
    let dir = tempfile::tempdir().unwrap();
    let p = pipeline(dir.path(), 1, "");
    run(&p);
    let ply_path = p.root.join("bodies/00000/body.ply");
    let ply = garmentgen_mesh::mesh_file::read_mesh_file(&ply_path).unwrap();
    let ply_bytes = std::fs::metadata(&ply_path).unwrap().len();
    let p = pipeline(dir.path(), 1, "mesh_format = \"obj\"\n");
    run(&p);
    let obj_path = p.root.join("bodies/00000/body.obj");
    let obj = garmentgen_mesh::mesh_file::read_mesh_file(&obj_path).unwrap();
    assert!(!ply_path.exists(), "the PLY is left beside the OBJ");
    assert_eq!(obj.faces, ply.faces);
    for (a, b) in obj.positions.iter().zip(&ply.positions) {
        assert!((0..3).all(|k| (a[k] - b[k]).abs() < 2e-7), "{a:?} {b:?}");
    }
    let df = read_parquet(&p.root.join("bodies/bodies.parquet")).unwrap();
    let paths = df.column("mesh_path").unwrap().str().unwrap().clone();
    assert!((0..paths.len()).all(|i| paths.get(i).is_some_and(|s| s.ends_with("/body.obj"))));
    let obj_bytes = std::fs::metadata(&obj_path).unwrap().len();
    assert!(
        obj_bytes as f64 > 1.5 * ply_bytes as f64,
        "{obj_bytes} against {ply_bytes}"
    );
}
