//! Growing a dataset computes only the new samples: 5 → 10 → 20 designs through the real stages
//! (bodies to drapes, on cheap settings) recompute no existing body, design, mesh or drape; and
//! bodies that fail move no other design off its body.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::{Pipeline, RunOptions, StageSummary};
use std::path::Path;
use std::time::Duration;

/// Coarse meshes and a few frames: the stages run for real, in seconds.
const CHEAP: &str = "[stages.patterns]\nmesh_check_resolution_cm = 4.0\n\
[stages.meshes]\nresolution_cm = 4.0\n\
[stages.drapes]\nbackend = \"cpu\"\nmax_frames = 6\nzero_gravity_frames = 2\nattachment_frames = 4\n\
coarse_resolution_factor = 1.0\nretry_max_velocity_cm_s = 0.0\n";

fn pipeline(dir: &Path, size: usize, extra: &str) -> Pipeline {
    let text = format!("[dataset]\nsize = {size}\nseed = 3\nout = \"ds\"\n{CHEAP}{extra}");
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.join("pipeline.toml"))).unwrap();
    build_pipeline(&cfg, None).unwrap()
}

fn run(p: &Pipeline) -> Vec<StageSummary> {
    p.run(&RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(300),
        ..RunOptions::for_targets(&["drapes"])
    })
    .unwrap()
}

/// (stage, done, skipped) per stage.
fn counts(s: &[StageSummary]) -> Vec<(String, usize, usize)> {
    s.iter()
        .map(|x| (x.stage.clone(), x.done, x.skipped))
        .collect()
}

fn random_body(root: &Path, design: &str) -> String {
    let text =
        std::fs::read_to_string(root.join("patterns").join(design).join("bodies.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["random"].as_str().unwrap().to_string()
}

#[test]
fn growing_5_10_20_computes_only_the_new_samples() {
    let dir = tempfile::tempdir().unwrap();
    let mut seen = Vec::new();
    let mut previous = 0;
    for size in [5usize, 10, 20] {
        let s = run(&pipeline(dir.path(), size, ""));
        let new = size - previous;
        // bodies and measurements: the new bodies (and the neutral one at the start)
        let mean = usize::from(previous == 0);
        let expect = vec![
            ("bodies".to_string(), new + mean, previous + 1 - mean),
            ("measurements".to_string(), new + mean, previous + 1 - mean),
            ("patterns".to_string(), new, previous),
            ("meshes".to_string(), 2 * new, 2 * previous),
            ("drapes".to_string(), 2 * new, 2 * previous),
        ];
        let got = counts(&s);
        for x in &s {
            assert_eq!(x.failed, 0, "{}: {x:?}", x.stage);
        }
        assert_eq!(got, expect, "growing {previous} -> {size}");
        seen.push((size, got));
        previous = size;
    }
    eprintln!("recomputed (stage, done, skipped) at each step: {seen:?}");
    // a run with nothing new computes nothing
    let s = run(&pipeline(dir.path(), 20, ""));
    assert!(s.iter().all(|x| x.done == 0), "{:?}", counts(&s));
}

#[test]
fn failed_bodies_move_no_other_design() {
    let dir = tempfile::tempdir().unwrap();
    // a narrow height range and one draw: some sampled bodies fail
    let narrow = "[stages.bodies]\nheight_range_m = [1.62, 1.74]\nmax_draws = 1\n";
    let p = pipeline(dir.path(), 12, narrow);
    let s = p
        .run(&RunOptions {
            jobs: 2,
            sample_timeout: Duration::from_secs(300),
            ..RunOptions::for_targets(&["patterns"])
        })
        .unwrap();
    let failed = s.iter().find(|x| x.stage == "bodies").unwrap().failed;
    assert!(
        (1..12).contains(&failed),
        "the test needs some failed bodies and some made: {failed} of 12 failed"
    );
    let root = dir.path().join("ds");
    let made = |b: &str| root.join("bodies").join(b).join("body.ply").exists();
    let mut moved = 0;
    for i in 0..12 {
        let design = format!("design_{i:05}");
        let own = format!("{i:05}");
        let body = random_body(&root, &design);
        if made(&own) {
            assert_eq!(body, own, "{design} left its body for {body}");
        } else {
            assert!(made(&body), "{design}: fitted to {body}, which failed");
            moved += 1;
        }
    }
    assert_eq!(moved, failed);
}
