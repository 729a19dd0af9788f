//! `garmentgen bench garments`: the drape benchmark on real garments. A fixed set of garments
//! made by the pipeline (data/bench/garments: each a fitted sewing pattern, its body and its
//! material; tools/bench_garments/make_set.py made it from the 300-design study) is box-meshed
//! and draped with the pipeline's settings, each garment in a process of its own on `threads`
//! threads, `jobs` at a time. Per garment: vertices, frames, wall and CPU time, the shares of the
//! body-contact search, the self-contact search, the solver and the rest, and the outcome
//! (GarmentCodeData's checks and the qc verdict). With `--baseline BIN` the same set is draped by
//! another build of garmentgen in the same batch (each garment by both builds, one after the
//! other or side by side), so that every speed figure is a ratio from one run on one machine.

use anyhow::{bail, Context};
use garmentgen_body::part::garmentcode_segmentation_json;
use garmentgen_body::sample::{mean_body, posed_body};
use garmentgen_body::BodyModel;
use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
use garmentgen_core::table::{
    dataframe_to_parquet, rows_to_dataframe, ColumnSpec, ColumnType as T, Row, Value,
};
use garmentgen_drape::{
    drape, held_slide, prepare, DrapeBody, DrapeControl, DrapeError, DrapeSettings,
};
use garmentgen_mesh::obj::{parse_obj, write_obj};
use garmentgen_quality::{judge, DrapeMeasures, Thresholds};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// One garment of the set, as stored (see tools/bench_garments/make_set.py).
#[derive(Deserialize)]
pub struct SetGarment {
    pub name: String,
    pub why: String,
    pub garment_type: String,
    pub material: garmentgen_drape::Material,
    pub body: SetBody,
    pub box_mesh: SetCounts,
    pub specification: serde_json::Value,
}

/// The body a garment was fitted to: the model's mean body (`id` = "mean"), or a body of the
/// model by its shape coefficients and arm offset.
#[derive(Deserialize)]
pub struct SetBody {
    pub id: String,
    #[serde(default)]
    pub coefficients: Option<Vec<f64>>,
    #[serde(default)]
    pub arm_offset_deg: Option<f64>,
}

#[derive(Deserialize)]
pub struct SetCounts {
    pub vertices: usize,
    pub faces: usize,
}

/// The garments of the set folder, by name.
pub fn garment_names(set: &Path) -> anyhow::Result<Vec<String>> {
    let mut names: Vec<String> = std::fs::read_dir(set)
        .with_context(|| format!("the garment set {}", set.display()))?
        .flatten()
        .filter_map(|e| {
            let p = e.path();
            if p.extension()? != "json" {
                return None;
            }
            Some(p.file_stem()?.to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    if names.is_empty() {
        bail!("{}: no garment (*.json) in the set", set.display());
    }
    Ok(names)
}

fn read_garment(set: &Path, name: &str) -> anyhow::Result<SetGarment> {
    let path = set.join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a set garment", path.display()))
}

/// How the garments are draped.
#[derive(Clone, Debug)]
pub struct DrapeOptions {
    pub threads: usize,
    /// A drape still running after this long counts as a timeout (the runner's
    /// sample_timeout_s; GarmentCodeData's study: 400 s).
    pub time_limit_s: f64,
    /// The drape settings (the pipeline's `[stages.drapes]`, backend included).
    pub drapes: DrapeSettings,
    pub meshes: BoxMeshParams,
    pub qc: Thresholds,
}

/// What one build measured of one garment (the worker's JSON).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GarmentRun {
    pub name: String,
    pub garment_type: String,
    pub material: String,
    pub vertices: usize,
    pub faces: usize,
    /// Whether the rebuilt box mesh has the vertex and face counts the set recorded.
    pub box_mesh_as_recorded: bool,
    /// static, not_static, timeout, diverged, or error.
    pub outcome: String,
    pub error: Option<String>,
    pub frames: Option<u32>,
    /// Frames of the coarse drape among them.
    #[serde(default)]
    pub coarse_frames: Option<u32>,
    /// The frame the attachments were released at, when the garment was static under them.
    #[serde(default)]
    pub released_at: Option<u32>,
    pub attempts: Option<u32>,
    /// Wall and CPU time of the drape (all attempts), s.
    pub wall_s: f64,
    pub cpu_s: Option<f64>,
    /// Box meshing, measuring the body and building the colliders, s.
    pub setup_s: f64,
    /// Wall time of the frames' body-contact searches, self-contact searches, the rest of the
    /// frames (the solver), and of the drape outside its frames (final counts), s.
    pub body_search_s: f64,
    pub self_search_s: f64,
    pub solver_s: f64,
    pub rest_s: f64,
    pub body_intersections: Option<u64>,
    pub self_intersections: Option<u64>,
    pub start_self_intersections: Option<u64>,
    /// Static, body ≤ 35, self ≤ 300 (GarmentCodeData's checks) and within the time limit.
    pub passes_garmentcodedata: bool,
    /// "accepted", or the qc stage's first reason.
    pub qc: String,
    pub qc_reasons: Vec<String>,
    pub slide_cm: Option<f64>,
    pub threads: usize,
}

/// CPU time of this process so far (s): the sum over its threads (Linux: /proc/self/task/*/schedstat,
/// nanoseconds); None elsewhere.
fn process_cpu_s() -> Option<f64> {
    let mut total = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()?.flatten() {
        let text = std::fs::read_to_string(task.path().join("schedstat")).ok()?;
        total += text.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total as f64 * 1e-9)
}

/// The benchmark's control: a deadline, and every frame kept (so that a drape cut off by the
/// deadline still says where its time went).
struct Deadline {
    /// `None`: no limit.
    at: Option<Instant>,
    frames: std::sync::Mutex<Vec<(u32, garmentgen_sim::FrameStats)>>,
}

impl DrapeControl for Deadline {
    fn is_cancelled(&self) -> bool {
        self.at.is_some_and(|at| Instant::now() >= at)
    }
    fn time_left(&self) -> Option<Duration> {
        self.at
            .map(|at| at.saturating_duration_since(Instant::now()))
    }
    fn frame(&self, attempt: u32, stats: &garmentgen_sim::FrameStats) {
        if let Ok(mut f) = self.frames.lock() {
            f.push((attempt, *stats));
        }
    }
}

/// A value as written to a file with `digits` decimals and read back (the pipeline's drapes
/// read their box mesh and body from OBJ files: the benchmark drapes the same numbers).
fn through_text(x: f64, digits: usize) -> f64 {
    format!("{x:.digits$}").parse().unwrap_or(x)
}

/// The body of a set garment as the pipeline's files hold it: the mesh (metres, through the
/// bodies stage's OBJ precision) and its segmentation in GarmentCode's layout.
fn set_body(
    model: &BodyModel,
    body: &SetBody,
) -> anyhow::Result<(garmentgen_mesh::TriMesh, String)> {
    let mesh = if body.id == "mean" {
        mean_body(model).mesh
    } else {
        let c = body
            .coefficients
            .as_ref()
            .with_context(|| format!("body {}: no coefficients", body.id))?;
        if c.len() != model.components() {
            bail!(
                "body {}: {} coefficients, the model has {}",
                body.id,
                c.len(),
                model.components()
            );
        }
        posed_body(model, c, body.arm_offset_deg.unwrap_or(0.0))
    };
    let mesh = parse_obj(&write_obj(&mesh, &[]), Path::new("body.obj"))?;
    let seg = serde_json::to_string(&garmentcode_segmentation_json(model.parts()))?;
    Ok((mesh, seg))
}

/// What a worker keeps of a drape besides its [`GarmentRun`]: the final positions (empty when
/// the drape did not finish) and its frames as CSV (attempt, frame and the solver's per-frame
/// numbers), for looking into where the time went.
pub struct GarmentDrape {
    pub x: Vec<[f32; 3]>,
    pub frames_csv: String,
}

fn frames_csv(frames: &[(u32, garmentgen_sim::FrameStats)]) -> String {
    let mut s = String::from("attempt,frame,moving_fraction,contacts,searched,contact_search_ms,self_search_ms,self_searched,frame_ms,crossing_edges,point_triangle,edge_edge,dragged,untangling,window_moving_fraction\n");
    {
        for (a, f) in frames {
            // empty but at a rest window's end
            let window = f
                .window_moving_fraction
                .map_or(String::new(), |w| w.to_string());
            s.push_str(&format!(
                "{a},{},{},{},{},{:.3},{:.3},{},{:.3},{},{},{},{},{},{window}\n",
                f.frame,
                f.moving_fraction,
                f.contacts,
                f.searched,
                f.contact_search_s * 1e3,
                f.self_search_s * 1e3,
                f.self_searched,
                f.frame_s * 1e3,
                f.crossing_edges,
                f.point_triangle,
                f.edge_edge,
                f.dragged,
                f.untangling
            ));
        }
    }
    s
}

/// Solver settings changed for an experiment: GARMENTGEN_SIM_OVERRIDES="name=value,..." with
/// SimParams' field names (substeps, iterations, self_slack, search_around_hot, ...), and
/// spring_ke_scale and bend_ke_scale (the material's stiffness times the value).
fn apply_overrides(p: &mut garmentgen_sim::SimParams) -> anyhow::Result<()> {
    let Ok(text) = std::env::var("GARMENTGEN_SIM_OVERRIDES") else {
        return Ok(());
    };
    for kv in text.split(',').filter(|s| !s.is_empty()) {
        let (k, v) = kv
            .split_once('=')
            .with_context(|| format!("GARMENTGEN_SIM_OVERRIDES: {kv:?} is not name=value"))?;
        let f = || -> anyhow::Result<f32> { Ok(v.parse()?) };
        match k {
            "substeps" => p.substeps = v.parse()?,
            "iterations" => p.iterations = v.parse()?,
            "max_frames" => p.max_frames = v.parse()?,
            "self_slack" => p.self_slack = f()?,
            "self_margin" => p.self_margin = f()?,
            "self_thickness" => p.self_thickness = f()?,
            "max_velocity" | "max_velocity_cm_s" => p.max_velocity_cm_s = f()?,
            "linear_damping" => p.linear_damping = f()?,
            // stiffer materials: the stretch and bending stiffness times this
            "spring_ke_scale" => p.spring_ke *= f()?,
            "bend_ke_scale" => p.bend_ke *= f()?,
            "search_around_hot" => p.search_around_hot = v.parse()?,
            "lift_near_sharp_only" => p.lift_near_sharp_only = v.parse()?,
            "scatter_self_contacts" => p.scatter_self_contacts = v.parse()?,
            "release_when_static" => p.release_when_static = v.parse()?,
            _ => bail!("GARMENTGEN_SIM_OVERRIDES: unknown solver setting {k}"),
        }
    }
    Ok(())
}

/// A garment of the set ready to drape: its box mesh, body and drape setup, and what the
/// verdicts need of them.
pub struct PreparedGarment {
    pub garment: SetGarment,
    pub setup: garmentgen_drape::DrapeSetup,
    pub vertices: usize,
    pub faces: usize,
    pub body_mesh: garmentgen_mesh::TriMesh,
    pub measurements: garmentgen_measure::BodyMeasurements,
    /// The box mesh's vertex heights and labels, for the slide check.
    pub start_heights: Vec<f64>,
    pub vertex_labels: Vec<Option<String>>,
    /// Box meshing, measuring the body and building the colliders, s.
    pub setup_s: f64,
}

/// Box-meshes one garment of the set and sets up its drape as the drapes stage would.
pub fn prepare_garment(
    model: &BodyModel,
    set: &Path,
    name: &str,
    opts: &DrapeOptions,
) -> anyhow::Result<PreparedGarment> {
    let g = read_garment(set, name)?;
    let t_setup = Instant::now();
    let (body_mesh, seg_text) = set_body(model, &g.body)?;
    let measurements = garmentgen_measure::measure_body(&body_mesh)
        .with_context(|| format!("{name}: measuring body {}", g.body.id))?;
    let spec = garmentgen_pattern::Specification::from_json(&g.specification.to_string())
        .with_context(|| format!("{name}: the specification"))?;
    let mesh = box_mesh(&spec, &opts.meshes).with_context(|| format!("{name}: box mesh"))?;
    let body = DrapeBody {
        mesh: &body_mesh,
        segmentation: Some(&seg_text),
        measurements: &measurements,
    };
    // labelled as the meshes stage labels; positions as its OBJ holds them (5 decimals)
    let mut cloth = garmentgen_drape::cloth_of(&mesh, &garmentgen_drape::labelled_body(&body)?);
    cloth.positions = mesh
        .positions
        .iter()
        .map(|p| p.map(|c| through_text(c, 5) as f32))
        .collect();
    let start_heights: Vec<f64> = cloth.positions.iter().map(|p| p[1] as f64).collect();
    let vertex_labels = cloth.labels.clone();
    let coarse = if opts.drapes.coarse_first() {
        Some(garmentgen_drape::coarse_cloth(
            &spec,
            &opts.meshes,
            mesh.positions.len(),
            opts.drapes.coarse_resolution_factor,
            &body,
        )?)
    } else {
        None
    };
    let mut setup = prepare(&opts.drapes, cloth, &body, g.material, coarse)?;
    apply_overrides(&mut setup.sim)?;
    Ok(PreparedGarment {
        vertices: mesh.positions.len(),
        faces: mesh.faces.len(),
        setup,
        garment: g,
        body_mesh,
        measurements,
        start_heights,
        vertex_labels,
        setup_s: t_setup.elapsed().as_secs_f64(),
    })
}

/// Box-meshes and drapes one garment of the set (the worker's job).
pub fn run_garment(
    model: &BodyModel,
    set: &Path,
    name: &str,
    opts: &DrapeOptions,
) -> anyhow::Result<(GarmentRun, GarmentDrape)> {
    let PreparedGarment {
        garment: g,
        mut setup,
        vertices,
        faces,
        body_mesh,
        measurements,
        start_heights,
        vertex_labels,
        setup_s,
    } = prepare_garment(model, set, name, opts)?;
    let mut run = GarmentRun {
        name: g.name.clone(),
        garment_type: g.garment_type.clone(),
        material: g.material.name().to_string(),
        vertices,
        faces,
        box_mesh_as_recorded: vertices == g.box_mesh.vertices && faces == g.box_mesh.faces,
        outcome: String::new(),
        error: None,
        frames: None,
        coarse_frames: None,
        released_at: None,
        attempts: None,
        wall_s: 0.0,
        cpu_s: None,
        setup_s,
        body_search_s: 0.0,
        self_search_s: 0.0,
        solver_s: 0.0,
        rest_s: 0.0,
        body_intersections: None,
        self_intersections: None,
        start_self_intersections: None,
        passes_garmentcodedata: false,
        qc: String::new(),
        qc_reasons: Vec::new(),
        slide_cm: None,
        threads: rayon::current_num_threads(),
    };
    let control = Deadline {
        at: Duration::try_from_secs_f64(opts.time_limit_s)
            .ok()
            .and_then(|limit| Instant::now().checked_add(limit)),
        frames: Default::default(),
    };
    let (t, cpu0) = (Instant::now(), process_cpu_s());
    let result = drape(&opts.drapes, &mut setup, &control);
    run.wall_s = t.elapsed().as_secs_f64();
    run.cpu_s = cpu0.zip(process_cpu_s()).map(|(a, b)| b - a);
    let frames = control.frames.into_inner().unwrap_or_default();
    let mut in_frames = 0.0;
    for (_, f) in &frames {
        run.body_search_s += f.contact_search_s as f64;
        run.self_search_s += f.self_search_s as f64;
        in_frames += f.frame_s as f64;
    }
    run.solver_s = (in_frames - run.body_search_s - run.self_search_s).max(0.0);
    run.rest_s = (run.wall_s - in_frames).max(0.0);
    let frames_csv = frames_csv(&frames);
    let drape = match result {
        Ok(d) => d,
        Err(e) => {
            let (outcome, reason) = match e {
                DrapeError::Cancelled => ("timeout", "simulation_timeout"),
                DrapeError::Diverged { .. } => ("diverged", "non_finite"),
                _ => ("error", "crashes"),
            };
            run.outcome = outcome.into();
            run.qc = reason.into();
            run.qc_reasons = vec![reason.into()];
            run.error = Some(e.to_string());
            run.frames = frames.last().map(|(_, f)| f.frame);
            let none = GarmentDrape {
                x: Vec::new(),
                frames_csv,
            };
            return Ok((run, none));
        }
    };
    let kept = &drape.kept;
    run.outcome = if kept.outcome == garmentgen_sim::Outcome::Static {
        "static"
    } else {
        "not_static"
    }
    .into();
    run.frames = Some(kept.frames);
    run.released_at = kept.released_at;
    run.coarse_frames = kept.coarse_frames;
    run.attempts = Some(drape.attempts());
    run.body_intersections = Some(kept.body_crossings as u64);
    run.self_intersections = Some(kept.self_crossings as u64);
    run.start_self_intersections = kept.start_self_crossings.map(|n| n as u64);
    let final_heights: Vec<f64> = kept.x.iter().map(|p| p[1] as f64).collect();
    let floor_cm = body_mesh.bounds().0[1] as f32 * 100.0;
    let slide = held_slide(
        &vertex_labels,
        &start_heights,
        &final_heights,
        &measurements,
        floor_cm,
    )?;
    run.slide_cm = slide.map(|s| s.0);
    let measures = DrapeMeasures {
        is_static: kept.outcome == garmentgen_sim::Outcome::Static,
        body_intersections: kept.body_crossings as u64,
        self_intersections: kept.self_crossings as u64,
        slide_cm: run.slide_cm,
        non_finite_vertices: 0,
    };
    let gcd = Thresholds {
        max_slide_cm: f64::INFINITY,
        ..opts.qc
    };
    run.passes_garmentcodedata = judge(&measures, &gcd).is_empty();
    let reasons = judge(&measures, &opts.qc);
    run.qc = reasons
        .first()
        .map_or("accepted".to_string(), |r| r.key().to_string());
    run.qc_reasons = reasons.iter().map(|r| r.key().to_string()).collect();
    Ok((
        run,
        GarmentDrape {
            x: kept.x.clone(),
            frames_csv,
        },
    ))
}

/// The worker: drapes `name` on `opts.threads` threads and writes `<out>/<name>.json` (the
/// [`GarmentRun`]), `<out>/<name>.f32` (the final positions, little-endian f32 x y z) and
/// `<out>/<name>.frames.csv`.
pub fn worker(
    model: &BodyModel,
    set: &Path,
    name: &str,
    opts: &DrapeOptions,
    out: &Path,
) -> anyhow::Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.max(1))
        .build()?;
    let (run, drape) = pool.install(|| run_garment(model, set, name, opts))?;
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    garmentgen_core::artifact::write_atomic(
        &out.join(format!("{name}.frames.csv")),
        drape.frames_csv.as_bytes(),
    )?;
    let bytes: Vec<u8> = drape
        .x
        .iter()
        .flatten()
        .flat_map(|c| c.to_le_bytes())
        .collect();
    garmentgen_core::artifact::write_atomic(&out.join(format!("{name}.f32")), &bytes)?;
    garmentgen_core::artifact::write_atomic(
        &out.join(format!("{name}.json")),
        serde_json::to_string_pretty(&run)?.as_bytes(),
    )?;
    Ok(())
}

/// A build to run the set with: a label and its binary.
pub struct Build {
    pub label: String,
    pub binary: PathBuf,
    /// The configuration its workers get (an absolute path; None: the build's embedded
    /// default, as the workers run where there is no pipeline.toml).
    pub config: Option<PathBuf>,
}

/// How the parent runs the set.
pub struct BatchOptions {
    pub set: PathBuf,
    pub names: Vec<String>,
    pub builds: Vec<Build>,
    /// Processes at once.
    pub jobs: usize,
    pub out: PathBuf,
    /// Arguments every worker gets after `bench garments` (threads, time limit, backend).
    pub worker_args: Vec<String>,
}

/// Runs every garment with every build, `jobs` worker processes at once, in the order garment
/// by garment with the builds' order alternating (A B, B A, ...), so that each garment is
/// draped by both builds under the same load. Returns each build's runs, by garment.
pub fn run_batch(opts: &BatchOptions) -> anyhow::Result<Vec<Vec<Option<GarmentRun>>>> {
    let mut tasks: Vec<(usize, usize)> = Vec::new();
    for g in 0..opts.names.len() {
        let mut order: Vec<usize> = (0..opts.builds.len()).collect();
        if g % 2 == 1 {
            order.reverse();
        }
        tasks.extend(order.into_iter().map(|b| (g, b)));
    }
    let mut running: Vec<(std::process::Child, usize, usize, Instant)> = Vec::new();
    let mut next = 0;
    let total = tasks.len();
    let mut done = 0;
    while next < total || !running.is_empty() {
        while running.len() < opts.jobs.max(1) && next < total {
            let (g, b) = tasks[next];
            next += 1;
            let build = &opts.builds[b];
            let dir = opts.out.join(&build.label);
            std::fs::create_dir_all(&dir).with_context(|| dir.display().to_string())?;
            let name = &opts.names[g];
            let log = std::fs::File::create(dir.join(format!("{name}.log")))?;
            let _ = std::fs::remove_file(dir.join(format!("{name}.json")));
            let mut command = std::process::Command::new(&build.binary);
            command.current_dir(&dir);
            if let Some(config) = &build.config {
                command.arg("--config").arg(config);
            }
            let child = command
                .args(["bench", "garments", "--worker"])
                .args(&opts.worker_args)
                .arg("--set")
                .arg(&opts.set)
                .arg("--only")
                .arg(name)
                .arg("--out")
                .arg(&dir)
                .stdout(log.try_clone()?)
                .stderr(log)
                .spawn()
                .with_context(|| format!("starting {}", build.binary.display()))?;
            running.push((child, g, b, Instant::now()));
        }
        std::thread::sleep(Duration::from_millis(50));
        let mut k = 0;
        while k < running.len() {
            if let Some(status) = running[k].0.try_wait()? {
                let (_, g, b, t) = running.swap_remove(k);
                done += 1;
                eprintln!(
                    "[{done}/{total}] {} {}: {} in {:.1} s",
                    opts.builds[b].label,
                    opts.names[g],
                    if status.success() { "done" } else { "failed" },
                    t.elapsed().as_secs_f64()
                );
            } else {
                k += 1;
            }
        }
    }
    let mut out = Vec::new();
    for build in &opts.builds {
        let dir = opts.out.join(&build.label);
        out.push(
            opts.names
                .iter()
                .map(|n| {
                    let p = dir.join(format!("{n}.json"));
                    std::fs::read_to_string(&p)
                        .ok()
                        .and_then(|t| serde_json::from_str(&t).ok())
                })
                .collect(),
        );
    }
    Ok(out)
}

fn read_positions(path: &Path) -> Option<Vec<[f32; 3]>> {
    let bytes = std::fs::read(path).ok()?;
    let f: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    Some(f.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Mean distance (cm) between the final drapes of a garment by two builds.
pub fn mean_distance(a: &Path, b: &Path) -> Option<f64> {
    let (x, y) = (read_positions(a)?, read_positions(b)?);
    if x.len() != y.len() || x.is_empty() {
        return None;
    }
    let sum: f64 = x
        .iter()
        .zip(&y)
        .map(|(p, q)| {
            (0..3)
                .map(|k| ((p[k] - q[k]) as f64).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    Some(sum / x.len() as f64)
}

/// The value at quantile `q` (nearest rank) of `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() {
        return f64::NAN;
    }
    s[((s.len() as f64 - 1.0) * q).round() as usize]
}

/// A run's time for the statistics: CPU time where known, else wall time; a garment that did
/// not finish counts with the time it took until it was stopped.
fn cost(r: &GarmentRun) -> f64 {
    r.cpu_s.unwrap_or(r.wall_s)
}

/// The table of all runs (one row per garment and build) and the markdown summary.
pub fn report(
    opts: &BatchOptions,
    runs: &[Vec<Option<GarmentRun>>],
    header: &str,
) -> anyhow::Result<(Vec<u8>, String)> {
    let columns = vec![
        ColumnSpec::new("build", T::Str, "", "the build's label"),
        ColumnSpec::new("garment", T::Str, "", "the garment's name in the set"),
        ColumnSpec::new("garment_type", T::Str, "", "GarmentCodeData's type"),
        ColumnSpec::new(
            "material",
            T::Str,
            "",
            "soft, mid_bending or minimal_bending",
        ),
        ColumnSpec::new("vertices", T::I64, "", "box mesh vertices"),
        ColumnSpec::new(
            "box_mesh_as_recorded",
            T::Bool,
            "",
            "the box mesh has the set's counts",
        ),
        ColumnSpec::new(
            "outcome",
            T::Str,
            "",
            "static, not_static, timeout, diverged, error, or missing",
        ),
        ColumnSpec::new("frames", T::I64, "", "frames of the kept attempt"),
        ColumnSpec::new("attempts", T::I64, "", "1, or 2 with the retry"),
        ColumnSpec::new(
            "wall_s",
            T::F64,
            "s",
            "wall time of the drape, all attempts",
        ),
        ColumnSpec::new("cpu_s", T::F64, "s", "CPU time of the drape, all attempts"),
        ColumnSpec::new(
            "setup_s",
            T::F64,
            "s",
            "box mesh, body measurements, colliders",
        ),
        ColumnSpec::new("body_search_s", T::F64, "s", "body-contact searches"),
        ColumnSpec::new("self_search_s", T::F64, "s", "self-contact searches"),
        ColumnSpec::new("solver_s", T::F64, "s", "the frames less their searches"),
        ColumnSpec::new(
            "rest_s",
            T::F64,
            "s",
            "the drape outside its frames (final counts)",
        ),
        ColumnSpec::new(
            "body_intersections",
            T::I64,
            "",
            "garment edges through the body",
        ),
        ColumnSpec::new(
            "self_intersections",
            T::I64,
            "",
            "garment edges through the garment",
        ),
        ColumnSpec::new(
            "passes_garmentcodedata",
            T::Bool,
            "",
            "static, body <= 35, self <= 300, in time",
        ),
        ColumnSpec::new("qc", T::Str, "", "accepted, or the qc stage's first reason"),
        ColumnSpec::new("slide_cm", T::F64, "cm", "the held edges' slide"),
        ColumnSpec::new(
            "distance_to_first_build_cm",
            T::F64,
            "cm",
            "mean vertex distance to the first build's drape of the garment",
        ),
    ];
    let first = &opts.builds[0];
    let mut rows = Vec::new();
    for (b, build) in opts.builds.iter().enumerate() {
        for (g, name) in opts.names.iter().enumerate() {
            let mut r = Row::new();
            r.insert("build".into(), Value::Str(build.label.clone()));
            r.insert("garment".into(), Value::Str(name.clone()));
            let Some(run) = &runs[b][g] else {
                r.insert("outcome".into(), Value::Str("missing".into()));
                rows.push(r);
                continue;
            };
            let opt_i = |v: Option<u64>| v.map_or(Value::Null, |v| Value::I64(v as i64));
            r.insert("garment_type".into(), Value::Str(run.garment_type.clone()));
            r.insert("material".into(), Value::Str(run.material.clone()));
            r.insert("vertices".into(), Value::I64(run.vertices as i64));
            r.insert(
                "box_mesh_as_recorded".into(),
                Value::Bool(run.box_mesh_as_recorded),
            );
            r.insert("outcome".into(), Value::Str(run.outcome.clone()));
            r.insert("frames".into(), opt_i(run.frames.map(u64::from)));
            r.insert("attempts".into(), opt_i(run.attempts.map(u64::from)));
            r.insert("wall_s".into(), Value::F64(run.wall_s));
            r.insert("cpu_s".into(), run.cpu_s.map_or(Value::Null, Value::F64));
            r.insert("setup_s".into(), Value::F64(run.setup_s));
            r.insert("body_search_s".into(), Value::F64(run.body_search_s));
            r.insert("self_search_s".into(), Value::F64(run.self_search_s));
            r.insert("solver_s".into(), Value::F64(run.solver_s));
            r.insert("rest_s".into(), Value::F64(run.rest_s));
            r.insert("body_intersections".into(), opt_i(run.body_intersections));
            r.insert("self_intersections".into(), opt_i(run.self_intersections));
            r.insert(
                "passes_garmentcodedata".into(),
                Value::Bool(run.passes_garmentcodedata),
            );
            r.insert("qc".into(), Value::Str(run.qc.clone()));
            r.insert(
                "slide_cm".into(),
                run.slide_cm.map_or(Value::Null, Value::F64),
            );
            let d = mean_distance(
                &opts.out.join(&first.label).join(format!("{name}.f32")),
                &opts.out.join(&build.label).join(format!("{name}.f32")),
            );
            r.insert(
                "distance_to_first_build_cm".into(),
                d.map_or(Value::Null, Value::F64),
            );
            rows.push(r);
        }
    }
    let mut df = rows_to_dataframe(&columns, &rows)?;
    let parquet = dataframe_to_parquet(&mut df)?;
    Ok((parquet, summary(opts, runs, header)))
}

struct BuildStats {
    finished: usize,
    median: f64,
    p95: f64,
    max: f64,
    total: f64,
    gcd: usize,
    accepted: usize,
    timeouts: usize,
    shares: [f64; 4],
    frames_median: f64,
}

fn build_stats(runs: &[Option<GarmentRun>]) -> BuildStats {
    let done: Vec<&GarmentRun> = runs.iter().flatten().collect();
    let costs: Vec<f64> = done.iter().map(|r| cost(r)).collect();
    let wall: f64 = done.iter().map(|r| r.wall_s).sum::<f64>().max(1e-12);
    let part = |f: &dyn Fn(&GarmentRun) -> f64| done.iter().map(|r| f(r)).sum::<f64>() / wall;
    let frames: Vec<f64> = done
        .iter()
        .filter_map(|r| r.frames.map(f64::from))
        .collect();
    BuildStats {
        finished: done.len(),
        median: quantile(&costs, 0.5),
        p95: quantile(&costs, 0.95),
        max: costs.iter().cloned().fold(f64::NAN, f64::max),
        total: costs.iter().sum(),
        gcd: done.iter().filter(|r| r.passes_garmentcodedata).count(),
        accepted: done.iter().filter(|r| r.qc == "accepted").count(),
        timeouts: done.iter().filter(|r| r.outcome == "timeout").count(),
        shares: [
            part(&|r| r.body_search_s),
            part(&|r| r.self_search_s),
            part(&|r| r.solver_s),
            part(&|r| r.rest_s),
        ],
        frames_median: quantile(&frames, 0.5),
    }
}

fn summary(opts: &BatchOptions, runs: &[Vec<Option<GarmentRun>>], header: &str) -> String {
    let n = opts.names.len();
    let mut s = format!("{header}\n\n| build | garments | median CPU s | p95 | max | total | median frames | GarmentCodeData's checks | qc accepted | timeouts | body search | self search | solver | rest |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    let stats: Vec<BuildStats> = runs.iter().map(|r| build_stats(r)).collect();
    for (b, st) in opts.builds.iter().zip(&stats) {
        s.push_str(&format!(
            "| {} | {}/{n} | {:.1} | {:.1} | {:.1} | {:.0} | {:.0} | {}/{n} | {}/{n} | {} | {:.0} % | {:.0} % | {:.0} % | {:.0} % |\n",
            b.label, st.finished, st.median, st.p95, st.max, st.total, st.frames_median, st.gcd, st.accepted, st.timeouts,
            st.shares[0] * 100.0, st.shares[1] * 100.0, st.shares[2] * 100.0, st.shares[3] * 100.0
        ));
    }
    if stats.len() > 1 {
        let (base, cur) = (&stats[1], &stats[0]);
        let ratios: Vec<f64> = (0..n)
            .filter_map(|g| Some(cost(runs[1][g].as_ref()?) / cost(runs[0][g].as_ref()?)))
            .collect();
        s.push_str(&format!(
            "\n{} against {}: median {:.2}x, p95 {:.2}x, max {:.2}x, total {:.2}x lower; per garment the ratio has median {:.2}x (min {:.2}x, max {:.2}x)\n",
            opts.builds[0].label,
            opts.builds[1].label,
            base.median / cur.median,
            base.p95 / cur.p95,
            base.max / cur.max,
            base.total / cur.total,
            quantile(&ratios, 0.5),
            ratios.iter().cloned().fold(f64::NAN, f64::min),
            ratios.iter().cloned().fold(f64::NAN, f64::max),
        ));
    }
    s.push_str("\n| garment | type | vertices |");
    for b in &opts.builds {
        s.push_str(&format!(
            " {} outcome | frames | CPU s | body / self | qc |",
            b.label
        ));
    }
    if opts.builds.len() > 1 {
        s.push_str(" distance cm |");
    }
    s.push_str("\n|---|---|---:|");
    for _ in &opts.builds {
        s.push_str("---|---:|---:|---:|---|");
    }
    if opts.builds.len() > 1 {
        s.push_str("---:|");
    }
    s.push('\n');
    for (g, name) in opts.names.iter().enumerate() {
        let any = runs.iter().find_map(|r| r[g].as_ref());
        s.push_str(&format!(
            "| {name} | {} | {} |",
            any.map_or("?", |r| r.garment_type.as_str()),
            any.map_or(0, |r| r.vertices)
        ));
        for r in runs {
            match &r[g] {
                Some(r) => s.push_str(&format!(
                    " {}{} | {} | {:.1} | {} / {} | {} |",
                    r.outcome,
                    if r.attempts == Some(2) { " (2)" } else { "" },
                    r.frames.map_or("-".into(), |f| f.to_string()),
                    cost(r),
                    r.body_intersections.map_or("-".into(), |v| v.to_string()),
                    r.self_intersections.map_or("-".into(), |v| v.to_string()),
                    r.qc
                )),
                None => s.push_str(" missing | | | | |"),
            }
        }
        if opts.builds.len() > 1 {
            let d = mean_distance(
                &opts
                    .out
                    .join(&opts.builds[0].label)
                    .join(format!("{name}.f32")),
                &opts
                    .out
                    .join(&opts.builds[1].label)
                    .join(format!("{name}.f32")),
            );
            s.push_str(&d.map_or(" - |".into(), |d| format!(" {d:.2} |")));
        }
        s.push('\n');
    }
    s
}
