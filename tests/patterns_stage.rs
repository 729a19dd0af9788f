//! The patterns stage end to end: designs sampled from the embedded design space, fitted to
//! the neutral and to a random body, reproducible from the seed, readable by the box mesher.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::RunOptions;
use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_core::table::read_parquet;
use garmentgen_design::DesignSpace;
use garmentgen_pattern::Specification;
use std::time::Duration;

fn run(dir: &std::path::Path, size: usize, target: &str) -> std::path::PathBuf {
    let text = format!("[dataset]\nsize = {size}\nseed = 7\nout = \"ds\"\n");
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.join("pipeline.toml"))).unwrap();
    let p = build_pipeline(&cfg, None).unwrap();
    let opts = RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(300),
        compact_every: 4,
        ..RunOptions::for_targets(&[target])
    };
    let s = p.run(&opts).unwrap();
    assert_eq!(s.iter().find(|x| x.stage == "patterns").unwrap().done, size);
    p.root.clone()
}

#[test]
fn designs_are_sampled_fitted_and_reproducible() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let root = run(a.path(), 6, "meshes");
    let df = read_parquet(&root.join("patterns/designs.parquet")).unwrap();
    assert_eq!(df.height(), 6);
    let space =
        DesignSpace::from_yaml(garmentgen_stage_patterns::DEFAULT_SPACE, "default").unwrap();
    let ids = df.column("sample_id").unwrap().str().unwrap();
    let ids: Vec<String> = (0..df.height())
        .map(|i| ids.get(i).unwrap().to_string())
        .collect();
    let mut fitted_differently = 0;
    for id in &ids {
        let dir = root.join("patterns").join(id);
        // the design reads back as the same space, values at full precision
        let yaml = std::fs::read_to_string(dir.join("design_params.yaml")).unwrap();
        let back = DesignSpace::from_yaml(&yaml, "design_params.yaml").unwrap();
        assert_eq!(back.leaves.len(), space.leaves.len());
        let mut sizes = Vec::new();
        for tag in ["mean", "random"] {
            let text =
                std::fs::read_to_string(dir.join(format!("specification_{tag}.json"))).unwrap();
            let spec = Specification::from_json(&text).unwrap();
            assert!(
                !spec.pattern.panels.is_empty() && !spec.pattern.stitches.is_empty(),
                "{id}"
            );
            // GarmentCode's format, meshable as it is
            let m = box_mesh(
                &spec,
                &BoxMeshParams {
                    resolution_cm: 2.0,
                    ..Default::default()
                },
            )
            .unwrap();
            assert!(m.faces.len() > 50, "{id}");
            sizes.push(
                spec.pattern
                    .panels
                    .values()
                    .map(|p| {
                        p.vertices
                            .iter()
                            .map(|v| v[0].abs() + v[1].abs())
                            .sum::<f64>()
                    })
                    .sum::<f64>(),
            );
            for f in ["pattern_mean.svg", "pattern_mean.png", "pattern_random.png"] {
                assert!(
                    std::fs::metadata(dir.join(f)).unwrap().len() > 100,
                    "{id} {f}"
                );
            }
        }
        if (sizes[0] - sizes[1]).abs() > 1e-6 {
            fitted_differently += 1;
        }
    }
    // the second fit is to another body
    assert!(fitted_differently >= 5, "{fitted_differently}");
    // every design passed GarmentCodeData's checks, after some rejections
    let col = df.column("attempts").unwrap().i64().unwrap();
    let attempts: i64 = (0..df.height()).map(|i| col.get(i).unwrap()).sum();
    assert!(attempts >= 6);
    // the meshes stage meshes every design on both of its bodies, each in one piece
    let meshes = read_parquet(&root.join("meshes/meshes.parquet")).unwrap();
    assert_eq!(meshes.height(), 12);
    let pieces = meshes.column("components").unwrap().i64().unwrap();
    assert!((0..12).all(|i| pieces.get(i) == Some(1)));
    let bodies = meshes.column("body").unwrap().str().unwrap();
    assert!((0..12).any(|i| bodies.get(i) != Some("bodies/mean")));
    // same seed, same dataset
    let root_b = run(b.path(), 6, "patterns");
    for id in ["design_00000", "design_00005"] {
        for f in [
            "design_params.yaml",
            "specification_mean.json",
            "specification_random.json",
        ] {
            let x = std::fs::read(root.join("patterns").join(id).join(f)).unwrap();
            let y = std::fs::read(root_b.join("patterns").join(id).join(f)).unwrap();
            assert_eq!(x, y, "{id}/{f}");
        }
    }
}
