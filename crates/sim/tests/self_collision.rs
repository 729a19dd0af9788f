//! Self-collision and initial collisions: layers closer than the thickness separate, on both
//! backends; cloth started deep inside the body comes out; nothing turns NaN.

use garmentgen_sim::gpu::GpuSolver;
use garmentgen_sim::{BodyBvh, ClothScene, SimParams, Solver};

/// A square sheet of n x n vertices, `h` cm apart, in the plane y = `y`.
fn sheet(n: u32, h: f32, y: f32, offset: u32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let (p, f) = garmentgen_sim::bvh::grid_mesh(n, h, [0.0, y, 0.0]);
    (p, f.into_iter().map(|t| t.map(|v| v + offset)).collect())
}

fn scene(positions: Vec<[f32; 3]>, faces: Vec<[u32; 3]>) -> ClothScene {
    ClothScene::from_mesh(positions, faces)
}

/// Two 12 cm sheets lying 0.05 cm apart (a quarter of the thickness kept between layers).
fn two_sheets() -> (ClothScene, usize) {
    let n = 17;
    let (mut p, mut f) = sheet(n, 0.75, 0.0, 0);
    let (q, g) = sheet(n, 0.75, 0.05, n * n);
    p.extend(q);
    f.extend(g);
    (scene(p, f), (n * n) as usize)
}

/// A body far away (the sheets never meet it).
fn far_body() -> BodyBvh {
    BodyBvh::new(
        vec![
            [500.0, 500.0, 500.0],
            [501.0, 500.0, 500.0],
            [500.0, 501.0, 500.0],
            [500.0, 500.0, 501.0],
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        |_| true,
    )
}

fn weightless(self_collision: bool) -> SimParams {
    SimParams {
        zero_gravity_frames: u32::MAX,
        max_frames: 1000,
        self_collision,
        ..SimParams::default()
    }
}

/// The smallest gap between the lower sheet's highest vertex and the upper sheet's lowest.
fn gap(x: &[[f32; 3]], split: usize) -> f32 {
    let top_of_lower = x[..split].iter().map(|p| p[1]).fold(f32::MIN, f32::max);
    let bottom_of_upper = x[split..].iter().map(|p| p[1]).fold(f32::MAX, f32::min);
    bottom_of_upper - top_of_lower
}

/// Overlapping panels separate to the thickness within 20 frames (each particle moves at most
/// 0.42 cm a frame) and stay flat; without self-collision they stay where they were.
#[test]
fn overlapping_panels_separate() {
    let (s, split) = two_sheets();
    let body = far_body();
    let mut solver = Solver::new(&s, &body, None, weightless(true));
    let mut frames = 0;
    while gap(&solver.x, split) < 0.9 * solver.params.self_thickness {
        solver.step_frame();
        frames += 1;
        assert!(solver.all_finite(), "frame {frames}");
        assert!(frames <= 20, "still {} cm apart", gap(&solver.x, split));
    }
    println!("separated after {frames} frames");
    for _ in 0..30 {
        solver.step_frame();
    }
    let g = gap(&solver.x, split);
    assert!(g >= 0.9 * solver.params.self_thickness, "{g}");
    assert!(
        g < 2.0 * solver.params.self_thickness,
        "pushed apart too far: {g}"
    );
    assert_eq!(solver.intersection_counts().1, 0);
    let (rms, _) = solver.stretch_residual();
    assert!(rms < 1e-3, "the sheets were deformed: {rms}");

    let mut control = Solver::new(&s, &body, None, weightless(false));
    for _ in 0..frames {
        control.step_frame();
    }
    assert!(gap(&control.x, split) < 0.06);
}

/// The GPU backend resolves the same self contacts as the CPU backend.
#[test]
fn overlapping_panels_separate_on_the_gpu_as_on_the_cpu() {
    let (s, split) = two_sheets();
    let body = far_body();
    let mut cpu = Solver::new(&s, &body, None, weightless(true));
    let mut gpu = GpuSolver::new(Solver::new(&s, &body, None, weightless(true))).unwrap_or_else(|e| {
        panic!("{e}: install a Vulkan driver (Debian: mesa-vulkan-drivers) to test the GPU backend")
    });
    for _ in 0..15 {
        cpu.step_frame();
        gpu.step_frame();
    }
    let worst = cpu
        .x
        .iter()
        .zip(&gpu.host.x)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).abs()).fold(0.0, f32::max))
        .fold(0.0, f32::max);
    assert!(worst < 1e-3, "GPU - CPU {worst} cm");
    assert!(gap(&gpu.host.x, split) >= 0.9 * cpu.params.self_thickness);
}

/// A closed ball of radius 10 cm (a subdivided octahedron).
fn ball() -> BodyBvh {
    let (p, f) = garmentgen_sim::bvh::sphere_mesh(10.0, 4);
    BodyBvh::new(p, f, |_| true)
}

/// A cloth whose middle starts 4 cm deep inside the ball (beyond the contact band, where only
/// the inside test finds it) ends outside it, the particle radius off its surface.
#[test]
fn cloth_started_deep_inside_the_body_ends_outside() {
    let body = ball();
    let (mut p, f) = sheet(41, 0.75, 6.0, 0);
    for q in &mut p {
        q[0] -= 15.0;
        q[2] -= 15.0;
    }
    let s = scene(p, f);
    let inside = |x: &[[f32; 3]]| {
        x.iter()
            .filter(|&&q| body.closest(q, 100.0).is_some_and(|c| c.distance < 0.0))
            .count()
    };
    assert!(inside(&s.positions) > 100);
    let mut solver = Solver::new(&s, &body, None, SimParams::default());
    for frame in 0..60 {
        solver.step_frame();
        assert!(solver.all_finite(), "frame {frame}");
    }
    let (clear, n_inside) = solver.body_clearance();
    assert_eq!(inside(&solver.x), 0);
    assert_eq!(n_inside, 0);
    assert!(clear > 0.05, "{clear}");
}

/// A sheet folded through a flat one (a V whose arms cross it along x = `at` + 2.55 and
/// `at` + 10.05 cm, between vertex columns): one tangle.
fn tangle(n: u32, at: f32, offset: u32) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let (mut p, mut f) = sheet(n, 0.75, 0.0, offset);
    let (mut q, g) = sheet(n, 0.75, 0.0, offset + n * n);
    for v in &mut q {
        v[1] = 0.4 * (v[0] - 6.3).abs() - 1.5;
        v[2] += 0.3; // its edges cross the other sheet's triangles inside, not on their edges
    }
    p.extend(q);
    f.extend(g);
    for v in &mut p {
        v[0] += at;
    }
    (p, f)
}

/// A garment that starts tangled (more than `tangled_start_edges` crossing edges) keeps only
/// those tangles exempt from contacts: a crossing that appears later, away from them, is not
/// exempt (GarmentCodeData exempts every crossing, and in gathered folds they spread).
#[test]
fn a_tangled_start_exempts_only_its_own_tangles() {
    let n = 17;
    let (mut p, mut f) = tangle(n, 0.0, 0);
    // two flat sheets 1 cm apart, 100 cm away: no contacts, no crossings
    let far = p.len();
    let (q, g) = sheet(n, 0.75, 0.0, far as u32);
    let (r, h) = sheet(n, 0.75, 1.0, far as u32 + n * n);
    for (v, t) in [(q, g), (r, h)] {
        p.extend(v.into_iter().map(|[x, y, z]| [x + 100.0, y, z]));
        f.extend(t);
    }
    let s = scene(p, f);
    let body = far_body();
    let mut solver = Solver::new(&s, &body, None, weightless(true));
    solver.step_frame();
    assert!(
        solver.tangled_start(),
        "{:?}",
        solver.start_self_crossings()
    );
    let at_start = solver.self_contacts().tangled;
    assert!(at_start > 0);
    // the far upper sheet is moved through the lower one, folded as in the tangle
    let upper = far + (n * n) as usize;
    for v in &mut solver.x[upper..] {
        v[1] = 0.4 * (v[0] - 106.3).abs() - 1.5;
        v[2] += 0.3;
    }
    solver.step_frame();
    let c = solver.self_contacts();
    assert!(c.crossing_edges > solver.start_self_crossings().unwrap() / 2);
    assert!(
        c.tangled <= at_start,
        "{} exempt vertices, {at_start} at the start: the new crossing is exempt",
        c.tangled
    );
    assert!(solver.all_finite());
}

/// A flat sheet, and 1 cm above it a second one with a patch of its middle pushed through the
/// first (0.6 cm below it), as a fold pushed through a layer: the patch's rest shape is its
/// pushed shape, so only the untangling can bring it back.
fn poke() -> (ClothScene, usize) {
    let n = 17;
    let (mut p, mut f) = sheet(n, 0.75, 0.0, 0);
    let (mut q, g) = sheet(n, 0.75, 1.0, n * n);
    for v in &mut q {
        // off the lower sheet's grid, so that edges cross its triangles inside
        v[0] += 0.3;
        v[2] += 0.2;
        if ((v[0] - 6.3).powi(2) + (v[2] - 6.2).powi(2)).sqrt() < 1.6 {
            v[1] = -0.6;
        }
    }
    p.extend(q);
    f.extend(g);
    (scene(p, f), (n * n) as usize)
}

/// The patch is cut off from its sheet by the edges that cross the lower one, and is pushed back
/// through it: no crossing is left and the patch ends above the lower sheet. Without the
/// untangling it stays through.
#[test]
fn a_patch_pushed_through_a_layer_comes_back() {
    let (s, split) = poke();
    let body = far_body();
    let run = |untangle_share: f32| {
        let mut solver = Solver::new(
            &s,
            &body,
            None,
            SimParams {
                untangle_share,
                ..weightless(true)
            },
        );
        for frame in 0..60 {
            solver.step_frame();
            assert!(solver.all_finite(), "frame {frame}");
        }
        let (_, crossing) = solver.intersection_counts();
        let lowest_of_upper = solver.x[split..]
            .iter()
            .map(|p| p[1])
            .fold(f32::MAX, f32::min);
        let highest_of_lower = solver.x[..split]
            .iter()
            .map(|p| p[1])
            .fold(f32::MIN, f32::max);
        (crossing, lowest_of_upper - highest_of_lower)
    };
    let start = Solver::new(&s, &body, None, weightless(true))
        .intersection_counts()
        .1;
    assert!(start >= 8, "{start} crossing edges at the start");
    let (crossing, gap) = run(SimParams::default().untangle_share);
    assert_eq!(crossing, 0, "{crossing} crossing edges left of {start}");
    assert!(
        gap > 0.0,
        "the patch is still {gap} cm below the lower sheet"
    );
    let (crossing, _) = run(0.0);
    assert!(
        crossing > 0,
        "without untangling the patch came back by itself"
    );
}

/// The GPU backend applies the untangling as it applies the contacts (the records are the
/// same): the patch comes back there too.
#[test]
fn a_patch_pushed_through_a_layer_comes_back_on_the_gpu() {
    let (s, _) = poke();
    let body = far_body();
    let mut gpu = GpuSolver::new(Solver::new(&s, &body, None, weightless(true))).unwrap_or_else(|e| {
        panic!("{e}: install a Vulkan driver (Debian: mesa-vulkan-drivers) to test the GPU backend")
    });
    for _ in 0..60 {
        gpu.step_frame();
    }
    assert!(gpu.host.all_finite());
    assert_eq!(gpu.host.intersection_counts().1, 0);
}
