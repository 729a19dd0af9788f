//! The drapes stage end to end on a short drape: a draped mesh in the box mesh's format and
//! order (PLY; OBJ with the box mesh's UVs for `mesh_format = "obj"`) and a row of
//! drapes.parquet with its numbers.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::RunOptions;
use garmentgen_core::table::read_parquet;
use std::path::Path;
use std::time::Duration;

/// 40 frames are too few to settle: the drape fails GarmentCodeData's checks and is draped
/// again under the lower speed limit; neither passes, so the first is kept and the second is on
/// record.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn a_shirt_is_draped_and_recorded() {
    drape_shirt("auto", true);
}

/// The same through the GPU backend (on a machine without a GPU: Mesa's lavapipe).
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn a_shirt_is_draped_on_the_gpu_backend() {
    drape_shirt("gpu", true);
}

/// With `retry_max_velocity_cm_s = 0` a failed drape is kept as it is; with OBJ box meshes
/// (`mesh_format = "obj"`) the drape is their OBJ with new positions.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn no_second_attempt_when_the_retry_is_off() {
    drape_shirt("cpu", false);
}

fn drape_shirt(backend: &str, retry: bool) {
    let dir = tempfile::tempdir().unwrap();
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/garmentcode");
    let specs = dir.path().join("specs");
    std::fs::create_dir(&specs).unwrap();
    std::fs::copy(
        shared.join("patterns/shirt_mean_specification.json"),
        specs.join("shirt_specification.json"),
    )
    .unwrap();
    // the retry-off run also covers the OBJ format
    let obj = !retry;
    let text = format!(
        "[dataset]\nsize = 0\nseed = 3\nout = \"ds\"\n[stages.meshes]\nsources = [{{ folder = \"specs\", body_obj = \"{}\", body_segmentation = \"{}\" }}]\n{}\
         [stages.drapes]\nmax_frames = 40\nmaterials = [\"mid_bending\"]\nbackend = \"{backend}\"\n{}",
        shared.join("bodies/mean_all.obj").display(),
        shared.join("bodies/ggg_body_segmentation.json").display(),
        if obj { "mesh_format = \"obj\"\n" } else { "" },
        if retry {
            ""
        } else {
            "retry_max_velocity_cm_s = 0\n"
        }
    );
    std::fs::write(dir.path().join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.path().join("pipeline.toml"))).unwrap();
    let p = build_pipeline(&cfg, None).unwrap();
    let opts = RunOptions {
        jobs: 1,
        sample_timeout: Duration::from_secs(300),
        compact_every: 4,
        ..RunOptions::for_targets(&["drapes"])
    };
    let s = p.run(&opts).unwrap();
    assert_eq!(s.iter().find(|x| x.stage == "drapes").unwrap().done, 1);
    let df = read_parquet(&p.root.join("drapes/drapes.parquet")).unwrap();
    assert_eq!(df.height(), 1);
    let f = |c: &str| df.column(c).unwrap().f64().unwrap().get(0).unwrap();
    let i = |c: &str| df.column(c).unwrap().i64().unwrap().get(0).unwrap();
    let st = |c: &str| {
        df.column(c)
            .unwrap()
            .str()
            .unwrap()
            .get(0)
            .unwrap()
            .to_string()
    };
    assert_eq!(i("frames"), 40);
    assert_eq!(
        st("status"),
        "not_static",
        "40 frames are too few to settle"
    );
    assert_eq!(st("material"), "mid_bending");
    // the kept drape is the first, under GarmentCodeData's speed limit
    assert_eq!(f("max_velocity_cm_s"), 25.0);
    let first = df.column("first_attempt").unwrap().str().unwrap().get(0);
    if retry {
        assert_eq!(i("attempts"), 2);
        let first = first.expect("the first attempt is on record");
        assert!(first.starts_with("not_static, 40 frames, body "), "{first}");
        assert!(first.contains("speed limit 25 cm/s"), "{first}");
    } else {
        assert_eq!(i("attempts"), 1);
        assert_eq!(first, None);
    }
    let used = st("backend");
    assert!(used == "cpu" || used.starts_with("gpu: "), "{used}");
    if backend == "gpu" {
        assert!(used.starts_with("gpu: "), "asked for the GPU, got {used}");
    }
    assert!(f("stretch_residual_rms").is_finite() && f("time_s") > 0.0);
    // mid-drape (the seams still closing) a few seam vertices may still cross the arms
    assert!(f("min_body_distance_cm").is_finite());
    assert!(i("vertices_inside_body") < 50, "a handful at most");
    // GarmentCodeData's intersection counts are recorded (40 frames in, the seams closing),
    // and the box mesh's own tangles at the first self-contact search (not null: self-collision
    // on): counts of garment edges, so none above the mesh's edge count
    let meshes = read_parquet(&p.root.join("meshes/meshes.parquet")).unwrap();
    let edges = meshes
        .column("edges")
        .unwrap()
        .i64()
        .unwrap()
        .get(0)
        .unwrap();
    for count in [
        "body_intersections",
        "self_intersections",
        "start_self_intersections",
    ] {
        assert!(
            (0..=edges).contains(&i(count)),
            "{count}: {} of {edges} edges",
            i(count)
        );
    }
    if obj {
        // the drape is the box mesh's OBJ: its UVs and faces kept; only positions change
        let boxm = std::fs::read_to_string(p.root.join("meshes/shirt/box_mesh.obj")).unwrap();
        let drape = std::fs::read_to_string(p.root.join("drapes/shirt/drape.obj")).unwrap();
        let lines = |t: &str, pre: &str| {
            t.lines()
                .filter(|l| l.starts_with(pre))
                .map(str::to_string)
                .collect::<Vec<_>>()
        };
        assert_eq!(lines(&boxm, "vt "), lines(&drape, "vt "));
        assert_eq!(lines(&boxm, "f "), lines(&drape, "f "));
        assert_eq!(lines(&boxm, "v ").len(), lines(&drape, "v ").len());
        assert_ne!(lines(&boxm, "v "), lines(&drape, "v "));
        assert!(!p.root.join("drapes/shirt/drape.ply").exists());
    } else {
        // the drape (PLY, as the box mesh) keeps the box mesh's vertex and face order; only
        // positions change, all finite
        let read = |rel: &str| {
            let bytes = std::fs::read(p.root.join(rel)).unwrap();
            garmentgen_mesh::ply_mesh::read_ply_mesh(&bytes).unwrap()
        };
        let (boxm, drape) = (
            read("meshes/shirt/box_mesh.ply"),
            read("drapes/shirt/drape.ply"),
        );
        assert_eq!(boxm.faces, drape.faces);
        assert_eq!(boxm.positions.len(), drape.positions.len());
        assert_ne!(boxm.positions, drape.positions);
        assert!(drape.positions.iter().flatten().all(|c| c.is_finite()));
        assert!(boxm.corner_uvs.is_some() && drape.corner_uvs.is_none());
        assert!(drape
            .comments
            .iter()
            .any(|c| c.contains("vertex and face order of the box mesh")));
        // `export-obj`: the drape as OBJ with its box mesh's UVs, positions to 5 decimals
        let out = dir.path().join("ds/export/obj");
        let s = garmentgen::export::export_obj(&p.root, &out, None).unwrap();
        assert_eq!((s.box_meshes, s.drapes, s.failures.len()), (1, 1, 0));
        let obj = |rel: &str| {
            garmentgen_mesh::mesh_file::read_textured_mesh_file(&out.join(rel)).unwrap()
        };
        let (drape_obj, box_obj) = (
            obj("drapes/shirt/drape.obj"),
            obj("meshes/shirt/box_mesh.obj"),
        );
        assert_eq!(drape_obj.mesh.faces, boxm.faces);
        assert_eq!(
            (&drape_obj.uvs, &drape_obj.face_uvs),
            (&box_obj.uvs, &box_obj.face_uvs)
        );
        for (a, b) in drape_obj.mesh.positions.iter().zip(&drape.positions) {
            assert!(
                (0..3).all(|k| (a[k] - b[k] as f64).abs() <= 5.1e-6),
                "{a:?} {b:?}"
            );
        }
    }
    let drape_path = read_parquet(&p.root.join("drapes/drapes.parquet"))
        .unwrap()
        .column("drape_path")
        .unwrap()
        .str()
        .unwrap()
        .get(0)
        .unwrap()
        .to_string();
    let ext = if obj { "obj" } else { "ply" };
    assert_eq!(drape_path, format!("drapes/shirt/drape.{ext}"));
    let frames = read_parquet(&p.root.join("drapes/shirt/frames.parquet")).unwrap();
    assert_eq!(frames.height(), 40);
}
