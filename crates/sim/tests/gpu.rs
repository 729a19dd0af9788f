//! The GPU backend (wgpu; on a machine without a GPU, Mesa's lavapipe, which .ci/run installs)
//! agrees with the CPU backend.

use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_pattern::Specification;
use garmentgen_sim::gpu::GpuSolver;
use garmentgen_sim::{BodyBvh, ClothScene, SimParams, Solver};
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/garmentcode")
}

#[test]
fn gpu_and_cpu_backends_agree() {
    let m = garmentgen_core::obj::read_obj_file(&shared().join("bodies/mean_all.obj")).unwrap();
    let body = BodyBvh::new(
        m.positions
            .iter()
            .map(|p| p.map(|c| c as f32 * 100.0))
            .collect(),
        m.faces.clone(),
        |_| true,
    );
    let text =
        std::fs::read_to_string(shared().join("patterns/shirt_mean_specification.json")).unwrap();
    let mesh = box_mesh(
        &Specification::from_json(&text).unwrap(),
        &BoxMeshParams::default(),
    )
    .unwrap();
    let scene = ClothScene {
        positions: mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect(),
        faces: mesh.faces.clone(),
        rest_lengths: mesh
            .rest_lengths
            .iter()
            .map(|&(i, j, l)| (i, j, l as f32))
            .collect(),
        attachments: vec![],
        ignore_arms: vec![false; mesh.positions.len()],
    };
    let params = SimParams {
        bend_ke: 100.0,
        ..SimParams::default()
    };
    let mut cpu = Solver::new(&scene, &body, None, params.clone());
    let mut gpu = GpuSolver::new(Solver::new(&scene, &body, None, params)).unwrap_or_else(|e| {
        panic!("{e}: install a Vulkan driver (Debian: mesa-vulkan-drivers) to test the GPU backend")
    });
    println!("adapter: {}", gpu.adapter);
    let mut worst = 0.0f32;
    for frame in 0..30 {
        let a = cpu.step_frame();
        let b = gpu.step_frame();
        let d = cpu
            .x
            .iter()
            .zip(&gpu.host.x)
            .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f32::max))
            .fold(0.0, f32::max);
        worst = worst.max(d);
        assert!(
            gpu.host.x.iter().all(|p| p.iter().all(|c| c.is_finite())),
            "frame {frame}"
        );
        assert_eq!(a.frame, b.frame);
        if frame % 10 == 9 {
            println!(
                "frame {}: largest difference {d:.2e} cm, moving {} vs {}",
                frame + 1,
                a.moving_fraction,
                b.moving_fraction
            );
        }
    }
    // the seams travel up to 0.42 cm a frame; the backends differ by float rounding only
    assert!(worst < 1e-2, "largest difference {worst} cm");
}
