//! Error against run time (`garmentgen bench accuracy`): the solver's settings measured where
//! the answer is unique. Two scenes with one equilibrium (crates/sim's `scenes`: a hanging
//! sheet and a hammock), each draped at several substep and iteration counts and compared with
//! its static equilibrium solved directly in f64, both where the drape ends and at the
//! setting's own rest state; the benchmark skirt over a short horizon (before the paths of its
//! folds part) against a fine run; the per-frame speed levers that change the numerics; and
//! stiff materials at large time steps, for NaN and blow-up (with a cloth dropped on a sphere).
//! Every run is on one thread, as the pipeline's drapes.

use crate::bench::{bench_scene_with, Settings};
use garmentgen_sim::scenes::{
    cloth_on_sphere, equilibrium_scenes, relax_to_rest, static_equilibrium, EquilibriumScene,
};
use garmentgen_sim::{SimParams, Solver};
use std::time::Instant;

/// The settings compared: substeps per frame x constraint projections per substep.
const SUBSTEPS: [u32; 5] = [2, 5, 10, 20, 40];
const ITERATIONS: [u32; 3] = [1, 2, 4];
/// The skirt's reference, and the coarser run that estimates how far the reference itself is
/// from converged (its distance to the reference bounds what the table can resolve). Finer is
/// not better in f32: at 160 substeps a substep's corrections come within a few units in the
/// last place of positions tens of cm from the origin.
const REFERENCE: (u32, u32) = (80, 4);
const REFERENCE_CHECK: (u32, u32) = (40, 4);

/// What `bench accuracy` measures and draws.
pub struct AccuracyOptions {
    /// The benchmark scene (../shared/scenes/scene.json) and its garment size.
    pub scene: std::path::PathBuf,
    pub size: String,
    /// Frames of the skirt's short horizon (10 without gravity, then falling).
    pub skirt_frames: u32,
}

/// The markdown report and the plot (PNG: one log-log panel of error against wall time per
/// scene).
pub struct AccuracyReport {
    pub markdown: String,
    pub png: Vec<u8>,
}

/// One drape of a scene at one setting: its frames as the pipeline runs them, then on to the
/// static state of the setting by kinetic damping.
struct Run {
    /// The drape's frames (not the relaxation's).
    wall_s: f64,
    /// After the scene's frames: the positions and the fastest particle over the last frame
    /// (cm/s).
    positions: Vec<[f32; 3]>,
    last_frame_speed: f64,
    stretch_rms: f32,
    stretch_max: f32,
    finite: bool,
    /// The setting's own static state (kinetic damping from the drape until no particle moves
    /// 1e-4 cm in 30 frames, or 1500 frames), and the frames that took (None: not reached).
    relaxed: Vec<[f32; 3]>,
    relax_frames: Option<u32>,
}

/// Mean and max distance between two drapes of one mesh (cm).
fn distance_cm(a: &[[f32; 3]], b: &[[f64; 3]]) -> (f64, f64) {
    let d: Vec<f64> = a
        .iter()
        .zip(b)
        .map(|(p, q)| {
            (0..3)
                .map(|k| (p[k] as f64 - q[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
    (mean, d.iter().copied().fold(0.0, f64::max))
}

fn widen(x: &[[f32; 3]]) -> Vec<[f64; 3]> {
    x.iter().map(|p| p.map(|c| c as f64)).collect()
}

fn largest_move_cm(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    distance_cm(a, &widen(b)).1
}

fn one_thread<T: Send>(f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
    Ok(rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()?
        .install(f))
}

/// Drapes `scene` for its frames with `params` (GarmentCodeData's defaults but the steps and
/// stiffness under test), timing it; with `relax`, then takes it on to its static state.
fn drape_scene(scene: &EquilibriumScene, params: SimParams, relax: bool) -> anyhow::Result<Run> {
    one_thread(|| {
        let fps = params.fps as f64;
        let mut solver = Solver::new(&scene.cloth, &scene.body, None, params);
        let t = Instant::now();
        for _ in 1..scene.frames {
            solver.step_frame();
        }
        let before = solver.x.clone();
        solver.step_frame();
        let wall_s = t.elapsed().as_secs_f64();
        let (stretch_rms, stretch_max) = solver.stretch_residual();
        let last_frame_speed = largest_move_cm(&solver.x, &before) * fps;
        let positions = solver.x.clone();
        let relax_frames = if relax && solver.all_finite() {
            relax_to_rest(&mut solver, 1500, 1e-4)
        } else {
            None
        };
        Run {
            wall_s,
            last_frame_speed,
            finite: solver.all_finite() && positions.iter().flatten().all(|c| c.is_finite()),
            stretch_rms,
            stretch_max,
            positions,
            relaxed: solver.x,
            relax_frames,
        }
    })
}

fn params_at(substeps: u32, iterations: u32, frames: u32) -> SimParams {
    SimParams {
        substeps,
        iterations,
        max_frames: frames,
        ..SimParams::default()
    }
}

const COLOURS: [[u8; 3]; 5] = [
    [230, 150, 30],
    [220, 60, 40],
    [40, 120, 220],
    [40, 170, 80],
    [150, 60, 200],
];

fn point(x: f64, y: f64, substeps: u32, iterations: u32) -> garmentgen_render::PlotPoint {
    let ci = SUBSTEPS.iter().position(|&s| s == substeps).unwrap_or(0);
    let ii = ITERATIONS
        .iter()
        .position(|&i| i == iterations)
        .unwrap_or(0);
    garmentgen_render::PlotPoint {
        x,
        y: y.max(1e-5),
        colour: COLOURS[ci],
        radius: 3.0 + 2.0 * ii as f64,
    }
}

/// One scene's table (markdown) and its plot points.
struct SceneSection {
    markdown: String,
    points: Vec<garmentgen_render::PlotPoint>,
}

/// The equilibrium scene at every setting against its static solve.
fn equilibrium_section(scene: &EquilibriumScene) -> anyhow::Result<SceneSection> {
    let frames = scene.frames;
    let start = if scene.solve_from_rest {
        scene.cloth.positions.clone()
    } else {
        drape_scene(scene, params_at(10, 1, frames), true)?.relaxed
    };
    let reference = static_equilibrium(&scene.cloth, &SimParams::default(), &start);
    let mut md = format!(
        "### {} ({} frames)\n\n{}. Reference: its static equilibrium solved directly in f64 \
         (Newton, {} steps; the largest net force left on a particle is {:.1e} of its weight).\n\n\
         | substeps | iterations | wall s | speed at the end, cm/s | stretch rms | max strain | distance to the equilibrium, mean cm | max cm | static state of the setting: frames to reach it | mean cm | max cm |\n\
         |---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        scene.name, frames, scene.description, reference.newton_steps, reference.residual,
    );
    let mut points = Vec::new();
    for substeps in SUBSTEPS {
        for iterations in ITERATIONS {
            let r = drape_scene(scene, params_at(substeps, iterations, frames), true)?;
            let (mean, max) = distance_cm(&r.positions, &reference.positions);
            let (rmean, rmax) = distance_cm(&r.relaxed, &reference.positions);
            md.push_str(&format!(
                "| {substeps} | {iterations} | {:.3} | {} | {:.3} % | {:.2} % | {} | {} | {} | {} | {} |\n",
                r.wall_s,
                finite_text(r.finite, r.last_frame_speed, 3),
                r.stretch_rms * 100.0,
                r.stretch_max * 100.0,
                finite_text(r.finite, mean, 4),
                finite_text(r.finite, max, 4),
                r.relax_frames.map_or("not within 1500".to_string(), |f| f.to_string()),
                finite_text(r.finite, rmean, 4),
                finite_text(r.finite, rmax, 4),
            ));
            if r.finite {
                points.push(point(r.wall_s, mean, substeps, iterations));
            }
        }
    }
    Ok(SceneSection {
        markdown: md,
        points,
    })
}

fn finite_text(finite: bool, value: f64, digits: usize) -> String {
    if finite {
        format!("{value:.digits$}")
    } else {
        "NaN".to_string()
    }
}

/// The benchmark skirt over `frames` frames at every setting against its reference, and the
/// per-frame levers switched off at the pipeline's setting.
fn skirt_section(options: &AccuracyOptions) -> anyhow::Result<SceneSection> {
    let frames = options.skirt_frames;
    let run = |substeps, iterations, lift_near_sharp_only, scatter_self_contacts| {
        let t = Instant::now();
        let r = bench_scene_with(
            &options.scene,
            &options.size,
            frames,
            Settings {
                threads: 1,
                substeps,
                iterations,
                lift_near_sharp_only,
                scatter_self_contacts,
                ..Settings::default()
            },
        )?;
        anyhow::Ok((t.elapsed().as_secs_f64(), r))
    };
    let (_, reference) = run(REFERENCE.0, REFERENCE.1, true, true)?;
    let (_, check) = run(REFERENCE_CHECK.0, REFERENCE_CHECK.1, true, true)?;
    let reference_positions = widen(&reference.final_positions);
    let (floor_mean, floor_max) = distance_cm(&check.final_positions, &reference_positions);
    let mut md = format!(
        "### skirt, first {frames} frames\n\nThe {} skirt of the benchmark scene under its attachment, \
         {} frames without gravity, then falling. Reference: {} x {}; {} x {} is {floor_mean:.4} cm from it on \
         average ({floor_max:.4} cm at most).\n\n\
         | substeps | iterations | levers | wall s | stretch rms | max strain | mean distance to reference, cm | max, cm |\n\
         |---:|---:|---|---:|---:|---:|---:|---:|\n",
        options.size,
        SimParams::default().zero_gravity_frames,
        REFERENCE.0,
        REFERENCE.1,
        REFERENCE_CHECK.0,
        REFERENCE_CHECK.1,
    );
    let mut points = Vec::new();
    let mut settings: Vec<(u32, u32, bool, bool)> = SUBSTEPS
        .iter()
        .flat_map(|&s| ITERATIONS.iter().map(move |&i| (s, i, true, true)))
        .collect();
    settings.extend([(10, 1, false, true), (10, 1, true, false)]);
    for (substeps, iterations, lift, scatter) in settings {
        let (wall, r) = run(substeps, iterations, lift, scatter)?;
        let finite = r.final_positions.iter().flatten().all(|c| c.is_finite());
        let (mean, max) = distance_cm(&r.final_positions, &reference_positions);
        let levers = match (lift, scatter) {
            (true, true) => "pipeline's",
            (false, _) => "lift at every body edge",
            (_, false) => "self contacts gathered",
        };
        md.push_str(&format!(
            "| {substeps} | {iterations} | {levers} | {wall:.3} | {:.3} % | {:.2} % | {} | {} |\n",
            r.stretch_rms * 100.0,
            r.stretch_max * 100.0,
            finite_text(finite, mean, 4),
            finite_text(finite, max, 4),
        ));
        if finite && lift && scatter {
            points.push(point(wall, mean, substeps, iterations));
        }
    }
    Ok(SceneSection {
        markdown: md,
        points,
    })
}

/// Stretch and bending stiffness x100 at large time steps (1, 2 and 5 substeps per frame of
/// 1/60 s) on the equilibrium scenes and the cloth on a sphere: finite, strain, motion left.
fn stiff_section(scenes: &[EquilibriumScene]) -> anyhow::Result<String> {
    let mut md = String::from(
        "### stiff materials at large time steps\n\nStretch and bending stiffness x100 (spring_ke 5e6, bend_ke 100), one projection per substep.\n\n\
         | scene | substeps | finite | stretch rms | max strain | speed at the end, cm/s |\n|---|---:|---|---:|---:|---:|\n",
    );
    for scene in scenes {
        for substeps in [1u32, 2, 5] {
            let defaults = SimParams::default();
            let params = SimParams {
                spring_ke: defaults.spring_ke * 100.0,
                bend_ke: defaults.bend_ke * 100.0,
                ..params_at(substeps, 1, scene.frames)
            };
            let r = drape_scene(scene, params, false)?;
            md.push_str(&format!(
                "| {} | {substeps} | {} | {} % | {} % | {} |\n",
                scene.name,
                if r.finite { "yes" } else { "no" },
                finite_text(r.finite, r.stretch_rms as f64 * 100.0, 3),
                finite_text(r.finite, r.stretch_max as f64 * 100.0, 2),
                finite_text(r.finite, r.last_frame_speed, 3),
            ));
        }
    }
    Ok(md)
}

/// The whole report: the equilibrium scenes, the skirt's short horizon, the stiff runs, and
/// the plot.
pub fn bench_accuracy(options: &AccuracyOptions) -> anyhow::Result<AccuracyReport> {
    let scenes = equilibrium_scenes();
    let mut markdown = format!(
        "Settings: substeps {SUBSTEPS:?} x iterations {ITERATIONS:?} (GarmentCodeData: 10 x 1), \
         GarmentCodeData's material and damping otherwise, one thread per run.\n\n"
    );
    let mut panels = Vec::new();
    let (w, h) = (400, 320);
    for scene in &scenes {
        let section = equilibrium_section(scene)?;
        markdown.push_str(&section.markdown);
        markdown.push('\n');
        panels.push((w, h, garmentgen_render::log_scatter(&section.points, w, h)));
    }
    let skirt = skirt_section(options)?;
    markdown.push_str(&skirt.markdown);
    markdown.push('\n');
    panels.push((w, h, garmentgen_render::log_scatter(&skirt.points, w, h)));
    let mut stiff_scenes = equilibrium_scenes();
    stiff_scenes.push(cloth_on_sphere(20.0, 1.0, 30.0));
    markdown.push_str(&stiff_section(&stiff_scenes)?);
    markdown.push_str(&format!(
        "\nplot, one panel per scene ({}, skirt), log-log, grid at 1-2-5 of each decade: x = wall time (s), \
         y = mean distance to the reference (cm); colour = substeps (orange 2, red 5, blue 10, green 20, purple 40), \
         size = iterations (1, 2, 4)\n",
        scenes.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
    ));
    let (tw, th, img) = garmentgen_render::side_by_side(&panels);
    let png = garmentgen_render::png_bytes(tw, th, &img).map_err(anyhow::Error::msg)?;
    Ok(AccuracyReport { markdown, png })
}
