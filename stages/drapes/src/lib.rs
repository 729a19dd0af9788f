//! The drapes stage: every box mesh of the meshes stage is draped on the body it was made for
//! (crates/drape, crates/sim) until static equilibrium or its frame limit. This stage reads the
//! box mesh and the body, measures the body (its attachments come from the measurements), and
//! writes the drape, its table row and its frames.

use anyhow::{bail, Context};
use garmentgen_core::stage::{
    box_mesh_body_files, sample_seed, FailureKind, FileSpec, OutputFile, PlanContext,
    SampleContext, SampleFailure, SampleOutput, SamplePlan, SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{
    dataframe_to_parquet, read_parquet, rows_to_dataframe, str_column, ColumnSpec, ColumnType as T,
    Row, Value,
};
use garmentgen_drape::{
    coarse_cloth, drape, prepare, BoxMeshCloth, Drape, DrapeBody, DrapeControl, DrapeError,
};
pub use garmentgen_drape::{DrapeSettings as DrapesParams, DrapeSetup};
use garmentgen_mesh::mesh_file::{read_mesh_file, MeshFormat};
use garmentgen_mesh::obj::{parse_obj, replace_obj_positions};
use garmentgen_mesh::ply_mesh::write_ply_mesh;
use garmentgen_sim::Outcome;
use serde_json::json;
use std::time::Duration;

pub struct DrapesStage {
    params: DrapesParams,
}

impl DrapesStage {
    pub fn new(params: DrapesParams) -> anyhow::Result<Self> {
        params.validate()?;
        Ok(Self { params })
    }
}

/// The runner's sample context as the drape's control: its cancellation and time limit.
struct RunnerControl<'a>(&'a SampleContext<'a>);

impl DrapeControl for RunnerControl<'_> {
    fn is_cancelled(&self) -> bool {
        self.0.is_cancelled()
    }
    fn time_left(&self) -> Option<Duration> {
        self.0.time_left()
    }
}

/// A drape ready to run, with the box mesh file its result is written like.
pub struct LoadedDrape {
    /// The box mesh's file (`box_mesh.ply` or `box_mesh.obj`).
    pub box_mesh_path: std::path::PathBuf,
    /// The box mesh's OBJ text, when it is an OBJ: the drape keeps its UVs and comments.
    pub box_mesh_obj_text: Option<String>,
    /// The box mesh's faces, which a PLY drape is written with.
    pub box_mesh_faces: Vec<[u32; 3]>,
    pub setup: DrapeSetup,
}

/// A drape's file: its name and bytes.
pub struct DrapeFile {
    /// `drape.ply` or `drape.obj`, as the box mesh.
    pub name: &'static str,
    pub bytes: Vec<u8>,
}

impl LoadedDrape {
    /// The drape at `x` (cm) in its box mesh's format: for an OBJ box mesh, its OBJ with the `v`
    /// records replaced after a comment line (`drape.obj`, with the box mesh's UVs); for a PLY
    /// one, a binary PLY of the positions and the box mesh's faces, in its vertex and face order
    /// (`drape.ply`: the UVs are the box mesh's, not repeated).
    pub fn drape_file(&self, x: &[[f32; 3]], comment: &str) -> anyhow::Result<DrapeFile> {
        Ok(match &self.box_mesh_obj_text {
            Some(text) => DrapeFile {
                name: "drape.obj",
                bytes: replace_obj_positions(text, x, comment, &self.box_mesh_path)?.into_bytes(),
            },
            None => {
                let faces = &self.box_mesh_faces;
                if faces.iter().flatten().any(|&v| v as usize >= x.len()) {
                    bail!(
                        "{}: {} positions for the box mesh's faces",
                        self.box_mesh_path.display(),
                        x.len()
                    );
                }
                let comments = [
                    comment,
                    "cm, y up; the vertex and face order of the box mesh (its UVs, segmentation and labels apply)",
                ];
                DrapeFile {
                    name: "drape.ply",
                    bytes: write_ply_mesh(x, faces, None, &comments)?,
                }
            }
        })
    }
}

impl DrapesStage {
    /// Loads what the drape of `sample` needs from its box mesh sample and its body: the cloth,
    /// the body (measured here: the attachments come from its measurements) and its
    /// segmentation, the material drawn by the sample's seed.
    pub fn load(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<LoadedDrape> {
        let input = sample.inputs.first().context("no box mesh")?;
        let box_mesh_path = ctx.input_mesh_file(input, "box_mesh")?;
        let (mesh, box_mesh_obj_text) = match MeshFormat::of_path(&box_mesh_path) {
            Some(MeshFormat::Obj) => {
                let text = std::fs::read_to_string(&box_mesh_path)
                    .with_context(|| box_mesh_path.display().to_string())?;
                (parse_obj(&text, &box_mesh_path)?, Some(text))
            }
            _ => (read_mesh_file(&box_mesh_path)?, None),
        };
        let edges_path = ctx.input_file(input, "edges.parquet");
        let edges = read_parquet(&edges_path)?;
        let column = |name: &str| {
            edges
                .column(name)
                .with_context(|| format!("{}: column {name}", edges_path.display()))
        };
        let v0 = column("v0")?.i64()?.clone();
        let v1 = column("v1")?.i64()?.clone();
        let rl = column("rest_length_cm")?.f64()?.clone();
        let rest_lengths = (0..edges.height())
            .map(|i| match (v0.get(i), v1.get(i), rl.get(i)) {
                (Some(a), Some(b), Some(l)) => Ok((a as u32, b as u32, l as f32)),
                _ => bail!("{}: row {i} has a null", edges_path.display()),
            })
            .collect::<anyhow::Result<Vec<_>>>()?;
        let verts = read_parquet(&ctx.input_file(input, "vertices.parquet"))?;
        let (body_obj, body_segmentation) = box_mesh_body_files(ctx, input)?;
        let body_mesh = read_mesh_file(&body_obj)?;
        let measurements = garmentgen_measure::measure_body(&body_mesh)
            .with_context(|| format!("measuring the body {}", body_obj.display()))?;
        let segmentation = match &body_segmentation {
            Some(p) => Some(std::fs::read_to_string(p).with_context(|| p.display().to_string())?),
            None => None,
        };
        let cloth = BoxMeshCloth {
            positions: mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect(),
            faces: mesh.faces.clone(),
            rest_lengths,
            labels: str_column(&verts, "labels")?,
            body_parts: str_column(&verts, "body_part")?,
        };
        let body = DrapeBody {
            mesh: &body_mesh,
            segmentation: segmentation.as_deref(),
            measurements: &measurements,
        };
        let seed = sample.params["seed"]
            .as_u64()
            .context("the sample has no seed")?;
        let material = self.params.material_of(seed)?;
        let coarse = if self.params.coarse_first() {
            let spec_path = ctx.input_file(input, "specification.json");
            let text = std::fs::read_to_string(&spec_path)
                .with_context(|| spec_path.display().to_string())?;
            let spec = garmentgen_pattern::Specification::from_json(&text)
                .with_context(|| spec_path.display().to_string())?;
            let params = mesh_params(ctx, input)?;
            Some(
                coarse_cloth(
                    &spec,
                    &params,
                    cloth.positions.len(),
                    self.params.coarse_resolution_factor,
                    &body,
                )
                .with_context(|| format!("the coarse drape of {}", spec_path.display()))?,
            )
        } else {
            None
        };
        let setup = prepare(&self.params, cloth, &body, material, coarse)
            .with_context(|| format!("{}", box_mesh_path.display()))?;
        Ok(LoadedDrape {
            box_mesh_path,
            box_mesh_obj_text,
            box_mesh_faces: mesh.faces,
            setup,
        })
    }
}

impl Stage for DrapesStage {
    fn name(&self) -> &'static str {
        "drapes"
    }
    fn code_version(&self) -> &'static str {
        "drapes-14"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["meshes"]
    }
    fn params(&self) -> serde_json::Value {
        let mut params = serde_json::to_value(&self.params).expect("params serialise");
        // the attachments come from the body's measurements, made here: a change of the
        // measurement code remakes the drapes
        params["measure_code"] = json!(garmentgen_measure::CODE_VERSION);
        params
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "drapes.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", T::Str, "", "the garment's id in meshes.parquet; its folder is drapes/<sample_id>/"),
                ColumnSpec::new("status", T::Str, "", "`static` (reached equilibrium) or `not_static` (frame limit); failures are in the ledger"),
                ColumnSpec::new("frames", T::I64, "", "frames simulated (1/60 s each)"),
                ColumnSpec::new("substeps", T::I64, "", "substeps per frame"),
                ColumnSpec::new("time_s", T::F64, "s", "wall time of the simulation (not of loading); both attempts of a retried drape"),
                ColumnSpec::new("backend", T::Str, "", "`cpu`, or `gpu: <adapter> (<API>)`"),
                ColumnSpec::new("threads", T::I64, "", "threads of the CPU (the CPU backend's solver, the GPU backend's contact search)"),
                ColumnSpec::new("material", T::Str, "", "soft, mid_bending or minimal_bending (bending stiffness 1, 100, 500)"),
                ColumnSpec::new("bend_ke", T::F64, "", "bending stiffness"),
                ColumnSpec::new("stretch_residual_rms", T::F64, "", "final constraint residual: rms of (length - rest) / rest over all springs"),
                ColumnSpec::new("stretch_residual_max", T::F64, "", "largest relative spring error"),
                ColumnSpec::new("min_body_distance_cm", T::F64, "cm", "smallest signed distance of a garment vertex to the body surface (negative: inside)"),
                ColumnSpec::new("vertices_inside_body", T::I64, "", "garment vertices inside the body"),
                ColumnSpec::new("body_intersections", T::I64, "", "garment edges that cross the body surface (GarmentCodeData's QC: at most 35)"),
                ColumnSpec::new("self_intersections", T::I64, "", "garment edges that cross a garment triangle not their own (GarmentCodeData's QC: at most 300)"),
                ColumnSpec::new("start_self_intersections", T::I64, "", "garment edges through the garment at the first self-contact search: the box mesh's own tangles (more than 50: GarmentCodeData's self contacts); null without self-collision"),
                ColumnSpec::new("moving_fraction", T::F64, "", "fraction of vertices that moved more than the static threshold in the last frame"),
                ColumnSpec::new("attachments", T::Str, "", "attachment labels used, comma-separated; null when none"),
                ColumnSpec::new("drape_path", T::Str, "", "drape.ply (drape.obj for an OBJ box mesh), relative to the dataset root"),
                ColumnSpec::new("max_velocity_cm_s", T::F64, "cm/s", "the speed limit the kept drape ran under"),
                ColumnSpec::new("coarse_frames", T::I64, "", "frames of the coarse drape the garment started from, among `frames` (null without one: coarse_resolution_factor = 1)"),
                ColumnSpec::new("attachments_released_frame", T::I64, "", "the frame the attachments were released at because the garment was static under them; null when they held to attachment_frames, or there are none"),
                ColumnSpec::new("attempts", T::I64, "", "1, or 2 when the first drape failed GarmentCodeData's checks and was draped again under retry_max_velocity_cm_s"),
                ColumnSpec::new("first_attempt", T::Str, "", "the first drape of a retried garment: status, frames, body and self intersections, speed limit, time; null with one attempt"),
                ColumnSpec::new("retry_error", T::Str, "", "why a retry gave no drape (it ran into the time kept to write the first attempt, or diverged), the first attempt then being kept; null otherwise"),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec { name: "drape.ply", doc: "the draped garment (for a box_mesh.ply), centimetres, y up: binary little-endian PLY, float `x y z`, faces `vertex_indices`, in the box mesh's vertex and face order (its UVs, segmentation and labels apply; not repeated here)" },
            FileSpec { name: "drape.obj", doc: "the draped garment as OBJ (for a box_mesh.obj): the box mesh's OBJ with final positions, its vertex order, UVs and faces" },
            FileSpec { name: "frames.parquet", doc: "per frame: frame, moving_fraction, contacts, searched, contact_search_ms, crossing_edges, point_triangle, edge_edge, dragged, untangling, self_search_ms, frame_ms" },
        ]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        Ok((ctx.upstream_samples)("meshes")
            .into_iter()
            .map(|id| {
                let seed = sample_seed(ctx.seed, "drapes", &id);
                SamplePlan {
                    inputs: vec![SampleRef {
                        stage: "meshes".into(),
                        sample: id.clone(),
                    }],
                    params: json!({"seed": seed}),
                    id,
                }
            })
            .collect())
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let mut loaded = self.load(sample, ctx)?;
        let input = sample.inputs.first().context("no box mesh")?;
        let control = RunnerControl(ctx);
        let drape = match drape(&self.params, &mut loaded.setup, &control) {
            Err(DrapeError::Cancelled) => {
                ctx.check_cancelled()?;
                bail!("the drape was cancelled")
            }
            // qc tells a drape that diverged from one that crashed by the failure's kind
            Err(e @ DrapeError::Diverged { .. }) => {
                return Err(SampleFailure {
                    kind: FailureKind::NonFinite,
                    message: e.to_string(),
                }
                .into())
            }
            other => other?,
        };
        let a = &drape.kept;
        // the drape, in the box mesh's format
        let drape_file = loaded.drape_file(
            &a.x,
            &format!(
                "garmentgen drape of {} ({}, {} frames, {:?}, speed limit {} cm/s)",
                input.sample, loaded.setup.material, a.frames, a.outcome, a.max_velocity_cm_s
            ),
        )?;
        let frames = frames_parquet(&a.history)?;
        let row = DrapeRow::of(&sample.id, self.params.substeps, &loaded.setup, drape)
            .into_row(drape_file.name);
        Ok(SampleOutput {
            files: vec![
                OutputFile {
                    name: drape_file.name.into(),
                    bytes: drape_file.bytes,
                },
                OutputFile {
                    name: "frames.parquet".into(),
                    bytes: frames,
                },
            ],
            row,
            ..Default::default()
        })
    }
}

/// The settings a box mesh was made with, from its row in meshes.parquet (the runner's record,
/// or the table itself for a drape run by hand).
fn mesh_params(
    ctx: &SampleContext,
    input: &SampleRef,
) -> anyhow::Result<garmentgen_boxmesh::BoxMeshParams> {
    let value = |row: &Row, k: &str| match row.get(k) {
        Some(Value::F64(v)) => Ok(*v),
        other => bail!(
            "meshes/{}: column {k} is {other:?}, not a number (made by an older meshes stage?)",
            input.sample
        ),
    };
    let from_table;
    // the runner passes the upstream row; a caller outside it (the redrape example, the
    // benchmark) has none, and the meshes table stands in. A failed mesh is an error, never
    // read around.
    let row = match ctx.input_record(input) {
        Some(garmentgen_core::stage::InputRecord::Ok(r)) => r,
        Some(garmentgen_core::stage::InputRecord::Failed(reason)) => {
            bail!("meshes/{} failed: {reason}", input.sample)
        }
        None => {
            let path = ctx.root.join("meshes").join("meshes.parquet");
            let df = read_parquet(&path)?;
            let ids = str_column(&df, "sample_id")?;
            let i = ids
                .iter()
                .position(|id| id.as_deref() == Some(input.sample.as_str()))
                .with_context(|| format!("{}: no row {}", path.display(), input.sample))?;
            let mut row = Row::new();
            for k in ["resolution_cm", "target_min_angle_deg", "layer_gap_cm"] {
                let c = df
                    .column(k)
                    .with_context(|| format!("{}: column {k}", path.display()))?
                    .f64()?;
                row.insert(k.into(), c.get(i).map_or(Value::Null, Value::F64));
            }
            from_table = row;
            &from_table
        }
    };
    Ok(garmentgen_boxmesh::BoxMeshParams {
        resolution_cm: value(row, "resolution_cm")?,
        min_angle_deg: value(row, "target_min_angle_deg")?,
        refine: true,
        layer_gap_cm: value(row, "layer_gap_cm")?,
    })
}

/// The threads the solver's data parallelism runs on (the runner gives each sample its share).
/// A drape's frames.parquet: per frame what moved, the contacts and the time of each part.
fn frames_parquet(history: &[garmentgen_sim::FrameStats]) -> anyhow::Result<Vec<u8>> {
    let frame_cols = vec![
        ColumnSpec::new("frame", T::I64, "", "frame number"),
        ColumnSpec::new(
            "moving_fraction",
            T::F64,
            "",
            "fraction of vertices that moved more than the static threshold",
        ),
        ColumnSpec::new(
            "contacts",
            T::I64,
            "",
            "garment vertices in contact with the body",
        ),
        ColumnSpec::new(
            "searched",
            T::I64,
            "",
            "garment vertices the contact search looked at (the others were provably out of reach)",
        ),
        ColumnSpec::new(
            "contact_search_ms",
            T::F64,
            "ms",
            "wall time of the frame's contact search",
        ),
        ColumnSpec::new(
            "crossing_edges",
            T::I64,
            "",
            "garment edges through a garment triangle at the frame's start (the intersection filter; their vertices get no new self contacts)",
        ),
        ColumnSpec::new("point_triangle", T::I64, "", "point–triangle self contacts"),
        ColumnSpec::new("edge_edge", T::I64, "", "edge–edge self contacts"),
        ColumnSpec::new(
            "dragged",
            T::I64,
            "",
            "tangled vertices pulled towards their own body part",
        ),
        ColumnSpec::new(
            "untangling",
            T::I64,
            "",
            "vertices of regions that crossing edges cut off from the rest of the garment, pushed back through the triangles those edges cross",
        ),
        ColumnSpec::new(
            "self_search_ms",
            T::F64,
            "ms",
            "wall time of the frame's self-contact search (near zero when the last search still serves)",
        ),
        ColumnSpec::new(
            "frame_ms",
            T::F64,
            "ms",
            "wall time of the whole frame, both searches included",
        ),
    ];
    let frame_rows: Vec<Row> = history
        .iter()
        .map(|h| {
            let mut r = Row::new();
            r.insert("frame".into(), Value::I64(h.frame as i64));
            r.insert(
                "moving_fraction".into(),
                Value::F64(h.moving_fraction as f64),
            );
            r.insert("contacts".into(), Value::I64(h.contacts as i64));
            r.insert("searched".into(), Value::I64(h.searched as i64));
            r.insert(
                "contact_search_ms".into(),
                Value::F64(h.contact_search_s as f64 * 1e3),
            );
            r.insert("crossing_edges".into(), Value::I64(h.crossing_edges as i64));
            r.insert("point_triangle".into(), Value::I64(h.point_triangle as i64));
            r.insert("edge_edge".into(), Value::I64(h.edge_edge as i64));
            r.insert("dragged".into(), Value::I64(h.dragged as i64));
            r.insert("untangling".into(), Value::I64(h.untangling as i64));
            r.insert(
                "self_search_ms".into(),
                Value::F64(h.self_search_s as f64 * 1e3),
            );
            r.insert("frame_ms".into(), Value::F64(h.frame_s as f64 * 1e3));
            r
        })
        .collect();
    let mut fdf = rows_to_dataframe(&frame_cols, &frame_rows)?;
    Ok(dataframe_to_parquet(&mut fdf)?)
}

/// One row of drapes.parquet: the kept attempt and how it was made (the table's columns, one
/// field each; `None` is null).
struct DrapeRow {
    sample_id: String,
    is_static: bool,
    frames: u32,
    substeps: u32,
    time_s: f64,
    backend: String,
    threads: usize,
    material: String,
    bend_ke: f32,
    stretch_residual_rms: f32,
    stretch_residual_max: f32,
    min_body_distance_cm: f32,
    vertices_inside_body: usize,
    body_intersections: usize,
    self_intersections: usize,
    start_self_intersections: Option<usize>,
    moving_fraction: f32,
    attachments: Option<String>,
    max_velocity_cm_s: f32,
    coarse_frames: Option<u32>,
    attachments_released_frame: Option<u32>,
    attempts: u32,
    first_attempt: Option<String>,
    retry_error: Option<String>,
}

impl DrapeRow {
    /// The row of sample `sample_id`'s drape, made from `setup` with `substeps` substeps.
    fn of(sample_id: &str, substeps: u32, setup: &DrapeSetup, drape: Drape) -> Self {
        let attempts = drape.attempts();
        let Drape {
            kept: a,
            first_attempt,
            retry_error,
            ..
        } = drape;
        Self {
            sample_id: sample_id.to_string(),
            is_static: a.outcome == Outcome::Static,
            frames: a.frames,
            substeps,
            time_s: a.time_s,
            backend: a.backend.clone(),
            threads: rayon_threads(),
            material: setup.material.name().to_string(),
            bend_ke: setup.sim.bend_ke,
            stretch_residual_rms: a.stretch_residual.0,
            stretch_residual_max: a.stretch_residual.1,
            min_body_distance_cm: a.clearance,
            vertices_inside_body: a.inside,
            body_intersections: a.body_crossings,
            self_intersections: a.self_crossings,
            start_self_intersections: a.start_self_crossings,
            moving_fraction: a.history.last().map_or(1.0, |h| h.moving_fraction),
            attachments: (!setup.attachments.is_empty()).then(|| setup.attachments.join(",")),
            max_velocity_cm_s: a.max_velocity_cm_s,
            coarse_frames: a.coarse_frames,
            attachments_released_frame: a.released_at,
            attempts,
            first_attempt,
            retry_error,
        }
    }

    /// The drapes.parquet row, the drape written as `drape_file`.
    fn into_row(self, drape_file: &str) -> Row {
        let int = |n: i64| Value::I64(n);
        let opt_int = |n: Option<i64>| n.map_or(Value::Null, Value::I64);
        let opt_str = |s: Option<String>| s.map_or(Value::Null, Value::Str);
        let status = if self.is_static {
            "static"
        } else {
            "not_static"
        };
        let drape_path = format!("drapes/{}/{drape_file}", self.sample_id);
        Row::from([
            ("sample_id".into(), Value::Str(self.sample_id)),
            ("status".into(), Value::Str(status.into())),
            ("frames".into(), int(self.frames as i64)),
            ("substeps".into(), int(self.substeps as i64)),
            ("time_s".into(), Value::F64(self.time_s)),
            ("backend".into(), Value::Str(self.backend)),
            ("threads".into(), int(self.threads as i64)),
            ("material".into(), Value::Str(self.material)),
            ("bend_ke".into(), Value::F64(self.bend_ke as f64)),
            (
                "stretch_residual_rms".into(),
                Value::F64(self.stretch_residual_rms as f64),
            ),
            (
                "stretch_residual_max".into(),
                Value::F64(self.stretch_residual_max as f64),
            ),
            (
                "min_body_distance_cm".into(),
                Value::F64(self.min_body_distance_cm as f64),
            ),
            (
                "vertices_inside_body".into(),
                int(self.vertices_inside_body as i64),
            ),
            (
                "body_intersections".into(),
                int(self.body_intersections as i64),
            ),
            (
                "self_intersections".into(),
                int(self.self_intersections as i64),
            ),
            (
                "start_self_intersections".into(),
                opt_int(self.start_self_intersections.map(|n| n as i64)),
            ),
            (
                "moving_fraction".into(),
                Value::F64(self.moving_fraction as f64),
            ),
            ("attachments".into(), opt_str(self.attachments)),
            ("drape_path".into(), Value::Str(drape_path)),
            (
                "max_velocity_cm_s".into(),
                Value::F64(self.max_velocity_cm_s as f64),
            ),
            (
                "coarse_frames".into(),
                opt_int(self.coarse_frames.map(|f| f as i64)),
            ),
            (
                "attachments_released_frame".into(),
                opt_int(self.attachments_released_frame.map(|f| f as i64)),
            ),
            ("attempts".into(), int(self.attempts as i64)),
            ("first_attempt".into(), opt_str(self.first_attempt)),
            ("retry_error".into(), opt_str(self.retry_error)),
        ])
    }
}

fn rayon_threads() -> usize {
    rayon::current_num_threads()
}

#[cfg(test)]
mod tests {
    use super::*;
    use garmentgen_core::stage::{Failure, FailureKind, InputRecord, InputRecords};
    use std::collections::BTreeMap;
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    #[test]
    fn a_failed_mesh_is_an_error_and_without_records_the_table_stands_in() {
        // a dataset root with nothing in it
        let root = std::path::Path::new("/nonexistent/garmentgen-dataset");
        let cancel = AtomicBool::new(false);
        let input = SampleRef {
            stage: "meshes".into(),
            sample: "m1".into(),
        };
        let mut records = InputRecords::new();
        records.insert(
            "meshes".into(),
            Arc::new(BTreeMap::from([(
                "m1".to_string(),
                InputRecord::Failed(Failure {
                    kind: FailureKind::Error,
                    reason: "no box mesh".into(),
                }),
            )])),
        );
        let ctx = SampleContext::new(root, &cancel).with_records(&records);
        let e = mesh_params(&ctx, &input).unwrap_err().to_string();
        assert!(e.contains("meshes/m1 failed: no box mesh"), "{e}");
        // outside the runner: the meshes table, and an error naming it when it is not there
        let ctx = SampleContext::new(root, &cancel);
        let e = format!("{:#}", mesh_params(&ctx, &input).unwrap_err());
        assert!(e.contains("meshes.parquet"), "{e}");
    }

    /// A drape's row has exactly the columns drapes.parquet declares, each of its declared type
    /// (null where optional).
    #[test]
    fn a_drape_row_has_the_tables_columns() {
        let row = DrapeRow {
            sample_id: "design_00001_mean".into(),
            is_static: true,
            frames: 412,
            substeps: 10,
            time_s: 3.5,
            backend: "cpu".into(),
            threads: 1,
            material: "soft".into(),
            bend_ke: 1.0,
            stretch_residual_rms: 0.01,
            stretch_residual_max: 0.05,
            min_body_distance_cm: 0.1,
            vertices_inside_body: 0,
            body_intersections: 0,
            self_intersections: 3,
            start_self_intersections: None,
            moving_fraction: 0.01,
            attachments: None,
            max_velocity_cm_s: 25.0,
            coarse_frames: Some(120),
            attachments_released_frame: None,
            attempts: 1,
            first_attempt: None,
            retry_error: None,
        }
        .into_row("drape.ply");
        let stage = DrapesStage::new(DrapesParams::default()).unwrap();
        let table = stage.table();
        let declared: Vec<&str> = table.columns.iter().map(|c| c.name).collect();
        let made: Vec<&str> = row.keys().map(String::as_str).collect();
        let mut sorted = declared.clone();
        sorted.sort_unstable();
        assert_eq!(made, sorted, "the row's columns against the table's");
        // the row makes a table of the declared types
        let df = rows_to_dataframe(&table.columns, &[row]).unwrap();
        assert_eq!(df.height(), 1);
        assert_eq!(
            row_value(&df, "drape_path"),
            "drapes/design_00001_mean/drape.ply"
        );
        assert_eq!(row_value(&df, "status"), "static");
    }

    fn row_value(df: &polars::prelude::DataFrame, column: &str) -> String {
        str_column(df, column).unwrap()[0].clone().unwrap()
    }
}
