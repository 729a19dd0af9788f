//! The real-garment benchmark's set and its batch: every garment of data/bench/garments rebuilds
//! into the box mesh the set recorded; a short batch of two builds (here the same binary twice)
//! gives identical drapes, and its table and summary say what each build measured.

use garmentgen::bench_garments::{garment_names, run_garment, DrapeOptions};
use garmentgen_drape::DrapeSettings;
use std::path::{Path, PathBuf};

fn set() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench/garments")
}

fn model() -> garmentgen_body::BodyModel {
    garmentgen_body::BodyModel::from_bytes(garmentgen_stage_bodies::EMBEDDED_MODEL).unwrap()
}

/// The set covers the five garment types, at least 30 garments, each with a body the model can
/// rebuild and a pattern that box-meshes into the recorded vertex and face counts (the mesher
/// has not drifted from the set).
#[test]
fn every_set_garment_rebuilds_its_box_mesh() {
    let names = garment_names(&set()).unwrap();
    assert!(names.len() >= 30, "{} garments", names.len());
    let mut types = std::collections::BTreeSet::new();
    for name in &names {
        let text = std::fs::read_to_string(set().join(format!("{name}.json"))).unwrap();
        let g: serde_json::Value = serde_json::from_str(&text).unwrap();
        types.insert(g["garment_type"].as_str().unwrap().to_string());
        let spec =
            garmentgen_pattern::Specification::from_json(&g["specification"].to_string()).unwrap();
        let mesh =
            garmentgen_boxmesh::box_mesh(&spec, &garmentgen_boxmesh::BoxMeshParams::default())
                .unwrap();
        assert_eq!(
            (mesh.positions.len() as u64, mesh.faces.len() as u64),
            (
                g["box_mesh"]["vertices"].as_u64().unwrap(),
                g["box_mesh"]["faces"].as_u64().unwrap()
            ),
            "{name}"
        );
    }
    let want: std::collections::BTreeSet<String> =
        ["dress", "jumpsuit", "pants", "skirt", "upper_garment"]
            .map(String::from)
            .into();
    assert_eq!(types, want);
}

fn short(frames: u32) -> DrapeOptions {
    DrapeOptions {
        threads: 1,
        time_limit_s: 600.0,
        drapes: DrapeSettings {
            backend: garmentgen_drape::Backend::Cpu,
            max_frames: frames,
            ..DrapeSettings::default()
        },
        meshes: garmentgen_boxmesh::BoxMeshParams::default(),
        qc: garmentgen_quality::Thresholds::default(),
    }
}

/// A drape cut off by its frame limit is recorded as not static (and so failing both
/// GarmentCodeData's checks and the qc), with its frames, and time shares that add up to its
/// wall time; its positions are finite and moved.
#[test]
fn a_short_drape_is_measured() {
    let (run, drape) = run_garment(&model(), &set(), "design_00252_random", &short(15)).unwrap();
    let x = drape.x;
    // not static: draped again under the retry's speed limit; a header and a line per frame
    // of both attempts
    assert_eq!(run.attempts, Some(2));
    assert_eq!(drape.frames_csv.lines().count(), 1 + 2 * 15);
    assert_eq!(run.outcome, "not_static");
    assert_eq!(run.frames, Some(15));
    assert!(run.box_mesh_as_recorded);
    assert!(!run.passes_garmentcodedata);
    assert_eq!(run.qc, "static_equilibrium");
    assert_eq!(x.len(), run.vertices);
    assert!(x.iter().flatten().all(|c| c.is_finite()));
    let parts = run.body_search_s + run.self_search_s + run.solver_s + run.rest_s;
    assert!(
        (parts - run.wall_s).abs() < 0.05 * run.wall_s + 1e-3,
        "{parts} against {}",
        run.wall_s
    );
    if let Some(cpu) = run.cpu_s {
        assert!(
            cpu > 0.0 && cpu < 4.0 * run.wall_s + 0.1,
            "cpu {cpu}, wall {}",
            run.wall_s
        );
    }
}

/// A time limit shorter than the drape stops it as a timeout, the qc's simulation_timeout.
#[test]
fn a_drape_past_its_time_limit_is_a_timeout() {
    let opts = DrapeOptions {
        time_limit_s: 0.01,
        ..short(2000)
    };
    let (run, drape) = run_garment(&model(), &set(), "design_00252_random", &opts).unwrap();
    assert_eq!(run.outcome, "timeout");
    assert_eq!(run.qc, "simulation_timeout");
    assert!(drape.x.is_empty());
}

/// The default configuration with `max_frames = frames`, written as `dir`/`name`.
fn config_with_max_frames(dir: &Path, name: &str, frames: u32) -> PathBuf {
    let path = dir.join(name);
    let text = garmentgen::config::DEFAULT_PIPELINE_TOML
        .replace("max_frames = 2400 ", &format!("max_frames = {frames:<5}"));
    assert!(text.contains(&format!("max_frames = {frames} ")));
    std::fs::write(&path, text).unwrap();
    path
}

/// `garmentgen --config CONFIG bench garments --set <the set> ARGS --out DIR/out`, which must
/// succeed; returns its output folder.
fn bench_garments(dir: &Path, config: &Path, args: &[&str]) -> PathBuf {
    let out = dir.join("out");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_garmentgen"))
        .arg("--config")
        .arg(config)
        .args(["bench", "garments"])
        .arg("--set")
        .arg(set())
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    out
}

/// The batch through the binary: the same build as current and as baseline drapes each garment
/// twice, identically (distance 0, the same frames), and writes the table and the summary with
/// the ratio line.
#[test]
fn a_batch_of_two_builds_compares_them() {
    let dir = tempfile::tempdir().unwrap();
    let config = config_with_max_frames(dir.path(), "pipeline.toml", 12);
    let out = bench_garments(
        dir.path(),
        &config,
        &[
            "--only",
            "design_00252_random,design_00299_random",
            "--baseline",
            env!("CARGO_BIN_EXE_garmentgen"),
        ],
    );
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains("current against baseline: median"),
        "{summary}"
    );
    let df = garmentgen_core::table::read_parquet(&out.join("garments.parquet")).unwrap();
    assert_eq!(df.height(), 4);
    let frames = df.column("frames").unwrap().i64().unwrap();
    assert!((0..4).all(|i| frames.get(i) == Some(12)));
    let d = df
        .column("distance_to_first_build_cm")
        .unwrap()
        .f64()
        .unwrap();
    assert!((0..4).all(|i| d.get(i) == Some(0.0)), "{d:?}");
    let outcome = df.column("outcome").unwrap().str().unwrap();
    assert!((0..4).all(|i| outcome.get(i) == Some("not_static")));
}

/// Two settings side by side with one build: `--baseline-config` alone drapes the set a second
/// time with the other configuration, and the rows and the summary say which ran what.
#[test]
fn a_baseline_configuration_alone_compares_two_settings() {
    let dir = tempfile::tempdir().unwrap();
    let twelve = config_with_max_frames(dir.path(), "twelve.toml", 12);
    let eight = config_with_max_frames(dir.path(), "eight.toml", 8);
    let out = bench_garments(
        dir.path(),
        &twelve,
        &[
            "--only",
            "design_00252_random",
            "--baseline-config",
            eight.to_str().unwrap(),
            "--label",
            "frames12",
            "--baseline-label",
            "frames8",
        ],
    );
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("frames12 against frames8"), "{summary}");
    assert!(
        summary.contains("twelve.toml") && summary.contains("eight.toml"),
        "{summary}"
    );
    let df = garmentgen_core::table::read_parquet(&out.join("garments.parquet")).unwrap();
    let build = df.column("build").unwrap().str().unwrap();
    let frames = df.column("frames").unwrap().i64().unwrap();
    let rows: std::collections::BTreeSet<(String, i64)> = (0..df.height())
        .map(|i| (build.get(i).unwrap().to_string(), frames.get(i).unwrap()))
        .collect();
    assert_eq!(
        rows,
        [("frames12".to_string(), 12), ("frames8".to_string(), 8)].into()
    );
}
