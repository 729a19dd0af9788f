//! The hot paths as cargo benches, so that a regression shows as a number:
//! `cargo bench --bench hot_paths` (divan; `-- NAME` runs the benches whose name contains
//! NAME). Every input is the project's own: the embedded body model and a garment of the
//! real-garment set (data/bench/garments), box-meshed and prepared as the drapes stage does.
//! Speed claims between builds come from `garmentgen bench` run side by side, not from these.

use divan::Bencher;
use garmentgen::bench_garments::{prepare_garment, DrapeOptions, PreparedGarment};
use garmentgen_body::sample::mean_body;
use garmentgen_body::BodyModel;
use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_drape::{Backend, DrapeSettings};
use garmentgen_sim::Solver;
use std::path::Path;

fn main() {
    // one thread for the solver's own parallelism, as each drape of the benchmark has
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build_global()
        .expect("the global thread pool, once");
    divan::main();
}

/// A long-sleeved shirt of 12,149 vertices on the mean body, with the seams of a bodice and
/// sleeves to close (it settles in about 420 frames with the pipeline's settings).
const GARMENT: &str = "design_00113_mean";
/// Frames draped before the frame and search benches, so that the seams are closed and the
/// garment lies on the body.
const SETTLE_FRAMES: u32 = 60;

fn set() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/bench/garments"))
}

fn model() -> BodyModel {
    BodyModel::from_bytes(garmentgen_stage_bodies::EMBEDDED_MODEL).expect("the embedded model")
}

/// A long tiered skirt under a fitted top, 46,518 vertices on its random body: layers a few
/// centimetres apart, the tail's kind of self-contact search.
const TIERED: &str = "design_00141_random";

/// The shirt prepared with the pipeline's default settings on one thread.
fn prepared() -> PreparedGarment {
    prepared_garment(GARMENT)
}

/// A garment of the set prepared with the pipeline's default settings on one thread.
fn prepared_garment(name: &str) -> PreparedGarment {
    let opts = DrapeOptions {
        threads: 1,
        time_limit_s: 600.0,
        drapes: DrapeSettings {
            backend: Backend::Cpu,
            ..DrapeSettings::default()
        },
        meshes: BoxMeshParams::default(),
        qc: garmentgen_quality::Thresholds::default(),
    };
    prepare_garment(&model(), set(), name, &opts).expect("the bench garment")
}

/// Runs `f` on a solver of the shirt's own (fine) mesh that has draped `SETTLE_FRAMES` frames.
fn with_settled_solver(f: impl FnOnce(&mut Solver)) {
    with_settled_solver_of(GARMENT, f)
}

/// Runs `f` on a solver of the garment's own (fine) mesh that has draped `SETTLE_FRAMES`
/// frames.
fn with_settled_solver_of(name: &str, f: impl FnOnce(&mut Solver)) {
    let g = prepared_garment(name);
    let s = &g.setup;
    let mut solver = Solver::new(&s.scene, &s.body, s.no_arms.as_ref(), s.sim.clone());
    for _ in 0..SETTLE_FRAMES {
        solver.step_frame();
    }
    f(&mut solver)
}

/// Every measurement of the model's mean body (sections, landmarks, geodesics).
#[divan::bench(sample_count = 20)]
fn measure_the_mean_body(b: Bencher) {
    let mesh = mean_body(&model()).mesh;
    b.bench(|| garmentgen_measure::measure_body(&mesh).expect("measured"));
}

/// The garment's box mesh at the pipeline's 1 cm resolution.
#[divan::bench(sample_count = 10)]
fn box_mesh_the_shirt(b: Bencher) {
    let g = prepared();
    let spec = garmentgen_pattern::Specification::from_json(&g.garment.specification.to_string())
        .expect("the specification");
    let params = BoxMeshParams::default();
    b.bench(|| box_mesh(&spec, &params).expect("meshed"));
}

/// One frame of the drape (10 substeps, the body and self-contact searches): consecutive
/// frames after the first `SETTLE_FRAMES`.
#[divan::bench(sample_count = 30, sample_size = 1)]
fn one_frame_of_the_shirt(b: Bencher) {
    with_settled_solver(|solver| b.bench_local(|| solver.step_frame()));
}

/// The self-contact search of one frame, on the same positions every time.
#[divan::bench(sample_count = 30)]
fn self_contact_search_of_the_shirt(b: Bencher) {
    with_settled_solver(|solver| b.bench_local(|| solver.collide_self()));
}

/// The self-contact search of one frame of the tiered dress, on the same positions every time.
#[divan::bench(sample_count = 20)]
fn self_contact_search_of_a_tiered_dress(b: Bencher) {
    with_settled_solver_of(TIERED, |solver| b.bench_local(|| solver.collide_self()));
}

/// The body-contact search of one frame, on the same positions every time (a particle farther
/// from the body than it moved since its last search is skipped, as in a frame where little
/// moves).
#[divan::bench(sample_count = 30)]
fn body_contact_search_of_the_shirt(b: Bencher) {
    with_settled_solver(|solver| b.bench_local(|| solver.collide()));
}
