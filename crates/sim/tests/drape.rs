//! Drapes of GarmentCode's sample patterns on mean_all, and numerical stability.

use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_pattern::Specification;
use garmentgen_sim::{Attachment, BodyBvh, ClothScene, Outcome, SimParams, Solver};
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/garmentcode")
}

fn body() -> BodyBvh {
    let m = garmentgen_mesh::obj::read_obj_file(&shared().join("bodies/mean_all.obj")).unwrap();
    BodyBvh::new(
        m.positions
            .iter()
            .map(|p| {
                [
                    p[0] as f32 * 100.0,
                    p[1] as f32 * 100.0,
                    p[2] as f32 * 100.0,
                ]
            })
            .collect(),
        m.faces.clone(),
        |_| true,
    )
}

/// mean_all's YAML: waist level 171.99 - 26.33 - 36.89, neck half width (18.93 - 2) / 2.
fn scene(name: &str) -> ClothScene {
    let text =
        std::fs::read_to_string(shared().join(format!("patterns/{name}_specification.json")))
            .unwrap();
    let spec = Specification::from_json(&text).unwrap();
    let m = box_mesh(&spec, &BoxMeshParams::default()).unwrap();
    let mut attachments = Vec::new();
    for (label, ids) in &m.labels {
        let (point, normal) = match label.as_str() {
            "lower_interface" => ([0.0, 171.99 - 26.3262 - 36.8913, 0.0], [0.0, 1.0, 0.0]),
            "right_collar" => ([-(18.9328 - 2.0) / 2.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
            "left_collar" => ([(18.9328 - 2.0) / 2.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
            _ => continue,
        };
        attachments.push(Attachment {
            label: label.clone(),
            vertices: ids.clone(),
            point,
            normal,
            ke: 1000.0,
            kd: if label == "lower_interface" {
                10.0
            } else {
                0.0
            },
        });
    }
    ClothScene {
        positions: m.positions.iter().map(|p| p.map(|c| c as f32)).collect(),
        faces: m.faces.clone(),
        rest_lengths: m
            .rest_lengths
            .iter()
            .map(|&(i, j, l)| (i, j, l as f32))
            .collect(),
        attachments,
        ignore_arms: vec![false; m.positions.len()],
        pinned: vec![],
    }
}

/// All four sample patterns reach static equilibrium on mean_all with every vertex outside the
/// body, at least 0.1 cm off it (the jumpsuit starts with 33 vertices inside the hands).
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn sample_patterns_drape_to_static_equilibrium() {
    let body = body();
    for name in ["shirt_mean", "dress_pencil", "hoody_mean", "js_mean_all"] {
        let s = scene(name);
        let mut solver = Solver::new(&s, &body, None, SimParams::default());
        let (outcome, history) = solver.run(|_| false);
        let (rms, max) = solver.stretch_residual();
        let (clear, inside) = solver.body_clearance();
        println!("{name}: {outcome:?} after {} frames; stretch rms {rms:.4} max {max:.3}; clearance {clear:.3} cm, {inside} inside", history.len());
        assert!(solver.all_finite(), "{name}");
        assert_eq!(outcome, Outcome::Static, "{name}");
        assert!(rms < 0.05, "{name}: stretch residual {rms}");
        assert_eq!(inside, 0, "{name}");
        assert!(clear > 0.1, "{name}: {clear}");
        // GarmentCodeData's QC thresholds: edges through the body 35, through the garment 300
        // (without self-collision the dress had 1962)
        let (body_x, self_x) = solver.intersection_counts();
        println!("{name}: {body_x} edges cross the body, {self_x} the garment");
        assert!(body_x <= 35, "{name}: {body_x}");
        assert!(self_x <= 300, "{name}: {self_x}");
    }
}

/// A short drape (frames) of the shirt under changed settings: finite everywhere, the
/// residual bounded.
fn short_drape(params: SimParams, frames: u32) -> (bool, f32) {
    let body = body();
    let s = scene("shirt_mean");
    let mut solver = Solver::new(
        &s,
        &body,
        None,
        SimParams {
            max_frames: frames,
            ..params
        },
    );
    let _ = solver.run(|_| false);
    (solver.all_finite(), solver.stretch_residual().0)
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn stiff_fabric_large_steps_and_extreme_bodies_stay_finite() {
    let base = SimParams::default();
    // stretch stiffness x100
    let (ok, rms) = short_drape(
        SimParams {
            spring_ke: base.spring_ke * 100.0,
            ..base.clone()
        },
        60,
    );
    assert!(ok && rms < 0.5, "stiff: {rms}");
    // bending x1000 (stiffer than any material)
    let (ok, rms) = short_drape(
        SimParams {
            bend_ke: 1000.0,
            ..base.clone()
        },
        60,
    );
    assert!(ok && rms < 0.5, "stiff bending: {rms}");
    // time step x4 (15 frames per second, 10 substeps): pure Jacobi at this stiffness stalls
    // with the seams part open (rms about 0.67), but stays finite and does not grow
    let (ok, early) = short_drape(
        SimParams {
            fps: 15.0,
            ..base.clone()
        },
        60,
    );
    let (ok2, late) = short_drape(
        SimParams {
            fps: 15.0,
            ..base.clone()
        },
        120,
    );
    assert!(
        ok && ok2 && late < 1.0 && late <= early * 1.05,
        "large steps: {early} then {late}"
    );
    // an extreme body: mean_all widened by 30 % and flattened front to back, so that the
    // shirt starts deep inside it
    let m = garmentgen_mesh::obj::read_obj_file(&shared().join("bodies/mean_all.obj")).unwrap();
    let wide = BodyBvh::new(
        m.positions
            .iter()
            .map(|p| [p[0] as f32 * 130.0, p[1] as f32 * 100.0, p[2] as f32 * 70.0])
            .collect(),
        m.faces.clone(),
        |_| true,
    );
    let s = scene("shirt_mean");
    let mut solver = Solver::new(
        &s,
        &wide,
        None,
        SimParams {
            max_frames: 60,
            ..base
        },
    );
    let _ = solver.run(|_| false);
    assert!(solver.all_finite());
    assert!(solver.stretch_residual().0 < 1.0);
}
