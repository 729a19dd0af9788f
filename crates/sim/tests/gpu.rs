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

/// The largest coordinate difference between two drapes (cm).
fn largest_difference(a: &[[f32; 3]], b: &[[f32; 3]]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f32::max))
        .fold(0.0, f32::max)
}

/// With GarmentCodeData's one projection per substep and with three (the XPBD multipliers
/// accumulating over the iterations), the first 10 frames of the shirt on mean_all, while its
/// seams close. "Agree to rounding" is measured: the CPU backend on one thread and on two
/// (which sums the corrections in another order) differ by rounding only, and the GPU backend
/// must stay as close to the one-thread CPU drape as that, or within 0.01 cm. (Later, as folds
/// form and layers meet, the drape is chaotic: self contacts switch on and off at a distance
/// and keep their sides, and by frame 30 the two CPU drapes differ by a centimetre.)
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn gpu_and_cpu_backends_agree() {
    for iterations in [1, 3] {
        backends_agree(iterations);
    }
}

fn backends_agree(iterations: u32) {
    let m = garmentgen_mesh::obj::read_obj_file(&shared().join("bodies/mean_all.obj")).unwrap();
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
        pinned: vec![],
    };
    let params = SimParams {
        bend_ke: 100.0,
        iterations,
        ..SimParams::default()
    };
    let pool = |t| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
    };
    let (one, two) = (pool(1), pool(2));
    let mut cpu = Solver::new(&scene, &body, None, params.clone());
    let mut cpu2 = Solver::new(&scene, &body, None, params.clone());
    let mut gpu = GpuSolver::new(Solver::new(&scene, &body, None, params)).unwrap_or_else(|e| {
        panic!("{e}: install a Vulkan driver (Debian: mesa-vulkan-drivers) to test the GPU backend")
    });
    println!("adapter: {}", gpu.adapter);
    let (mut worst, mut rounding) = (0.0f32, 0.0f32);
    for frame in 0..10 {
        let a = one.install(|| cpu.step_frame());
        two.install(|| cpu2.step_frame());
        let b = gpu.step_frame();
        let d = largest_difference(&cpu.x, &gpu.host.x);
        let r = largest_difference(&cpu.x, &cpu2.x);
        worst = worst.max(d);
        rounding = rounding.max(r);
        assert!(
            gpu.host.x.iter().all(|p| p.iter().all(|c| c.is_finite())),
            "frame {frame}"
        );
        assert_eq!(a.frame, b.frame);
        if frame % 5 == 4 {
            println!(
                "{iterations} iterations, frame {}: GPU - CPU {d:.2e} cm, CPU 2 threads - 1 thread {r:.2e} cm, moving {} vs {}",
                frame + 1,
                a.moving_fraction,
                b.moving_fraction
            );
        }
    }
    let bound = (3.0 * rounding).max(1e-2);
    assert!(
        worst <= bound,
        "{iterations} iterations: GPU - CPU up to {worst} cm, beyond rounding ({rounding} cm)"
    );
}
