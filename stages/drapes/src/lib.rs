//! The drapes stage: every box mesh of the meshes stage is draped on the body it was made for
//! by the XPBD solver (crates/sim) until static equilibrium or its frame limit. Attachments come
//! from the body's measurements (taken here by crates/measure); the fabric is one of three
//! bending stiffnesses, drawn per garment in thirds.

use anyhow::{bail, Context};
use garmentgen_core::obj::read_obj_file;
use garmentgen_core::stage::{
    sample_seed, FileSpec, OutputFile, PlanContext, SampleContext, SampleOutput, SamplePlan,
    SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{
    dataframe_to_parquet, read_parquet, rows_to_dataframe, str_column, ColumnSpec, ColumnType as T,
    Row, Value,
};
use garmentgen_sim::gpu::GpuSolver;
use garmentgen_sim::selfcontact::{BODY_PARTS, NO_PART};
use garmentgen_sim::{
    Attachment, BodyBvh, ClothScene, Outcome, PartMeshes, SimParams, Solver, MATERIALS,
};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// `[stages.drapes]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct DrapesParams {
    /// "cpu" (rayon, all cores), "gpu" (wgpu: Vulkan, Metal, DX12, software adapters included;
    /// an error without one) or "auto" (a hardware GPU when there is one, else the CPU, said
    /// once per drape).
    pub backend: String,
    /// Frame limit (1/60 s each).
    pub max_frames: u32,
    /// Frames before gravity switches on.
    pub zero_gravity_frames: u32,
    /// Frame at which attachments are released.
    pub attachment_frames: u32,
    pub substeps: u32,
    /// Static when fewer than `static_fraction` of the vertices move more than
    /// `static_threshold_cm` in a frame.
    pub static_threshold_cm: f32,
    pub static_fraction: f32,
    /// Materials drawn in equal thirds: names from soft, mid_bending, minimal_bending.
    pub materials: Vec<String>,
    /// Garment–garment collisions (point–triangle, edge–edge), the intersection filter and the
    /// drag of tangled panels towards their body part.
    pub self_collision: bool,
    /// A region of the garment that crossing edges cut off from the rest (a fold pushed
    /// through a layer) is pushed back through it, when it holds at most this share of the
    /// garment's vertices (0: no untangling, as GarmentCodeData).
    pub untangle_share: f32,
    /// Speed limit of every particle (cm/s; GarmentCodeData: 25), the main stabiliser while
    /// seams close and the garment falls onto the body.
    pub max_velocity_cm_s: f32,
    /// A drape that fails GarmentCodeData's checks (not static at the frame limit, or more
    /// garment edges through the body or through the garment than the two limits below) is
    /// draped once more from the start under this lower speed limit (cm/s; 0: no second
    /// attempt), when the time left under `runner.sample_timeout_s` is at least what the first
    /// took. The second attempt is kept when it passes, else the first; drapes.parquet says
    /// which (`attempts`, `first_attempt`). GarmentCodeData re-simulates its failed
    /// drapes once too, with the same settings.
    pub retry_max_velocity_cm_s: f32,
    /// The limits of the retry test; keep them equal to the qc stage's.
    pub retry_max_body_intersections: u64,
    pub retry_max_self_intersections: u64,
}

impl Default for DrapesParams {
    fn default() -> Self {
        Self {
            backend: "auto".into(),
            max_frames: 2400,
            zero_gravity_frames: 10,
            attachment_frames: 400,
            substeps: 10,
            static_threshold_cm: 0.04,
            static_fraction: 0.015,
            materials: MATERIALS.iter().map(|m| m.0.to_string()).collect(),
            self_collision: true,
            untangle_share: SimParams::default().untangle_share,
            max_velocity_cm_s: SimParams::default().max_velocity,
            retry_max_velocity_cm_s: 15.0,
            retry_max_body_intersections: 35,
            retry_max_self_intersections: 300,
        }
    }
}

pub struct DrapesStage {
    params: DrapesParams,
}

impl DrapesStage {
    pub fn new(params: DrapesParams) -> anyhow::Result<Self> {
        if !["cpu", "gpu", "auto"].contains(&params.backend.as_str()) {
            bail!(
                "stages.drapes.backend: {:?} is not one of \"cpu\", \"gpu\", \"auto\"",
                params.backend
            );
        }
        if params.materials.is_empty() {
            bail!(
                "stages.drapes.materials: give at least one of soft, mid_bending, minimal_bending"
            );
        }
        for m in &params.materials {
            if !MATERIALS.iter().any(|x| x.0 == m) {
                bail!("stages.drapes.materials: unknown material {m:?} (soft, mid_bending, minimal_bending)");
            }
        }
        if params.substeps == 0 || params.max_frames == 0 {
            bail!("stages.drapes: substeps and max_frames must be positive");
        }
        if !(params.max_velocity_cm_s > 0.0 && params.max_velocity_cm_s <= 1000.0) {
            bail!(
                "stages.drapes.max_velocity_cm_s: {} is outside 0-1000 cm/s (0 excluded)",
                params.max_velocity_cm_s
            );
        }
        if !(0.0..=1000.0).contains(&params.retry_max_velocity_cm_s) {
            bail!(
                "stages.drapes.retry_max_velocity_cm_s: {} is outside 0-1000 cm/s (0: no second attempt)",
                params.retry_max_velocity_cm_s
            );
        }
        if !(0.0..=0.5).contains(&params.untangle_share) {
            bail!(
                "stages.drapes.untangle_share: {} is outside 0-0.5",
                params.untangle_share
            );
        }
        Ok(Self { params })
    }
}

/// The body a box mesh was made for, from its sample's body.json: the OBJ and, when there is
/// one, the segmentation.
pub fn body_files(
    ctx: &SampleContext,
    mesh: &SampleRef,
) -> anyhow::Result<(PathBuf, Option<PathBuf>)> {
    let path = ctx.input_file(mesh, "body.json");
    let info: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).with_context(|| path.display().to_string())?)
            .with_context(|| path.display().to_string())?;
    let resolve = |key: &str| -> Option<PathBuf> {
        let p = info[key].as_str()?;
        Some(if info["in_dataset"].as_bool() == Some(true) {
            ctx.root.join(p)
        } else {
            PathBuf::from(p)
        })
    };
    let obj = resolve("obj").with_context(|| format!("{}: no `obj`", path.display()))?;
    Ok((obj, resolve("segmentation")))
}

/// The edge labels a garment is attached by while it settles (GarmentCodeData's).
pub const ATTACHMENT_LABELS: [&str; 4] = [
    "lower_interface",
    "left_collar",
    "right_collar",
    "strapless_top",
];

/// The half-space a labelled edge is held in until the attachments are released (cm, the body's
/// frame): `point` on its plane, `normal` towards the allowed side, `kd` its damping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttachmentPlane {
    pub point: [f32; 3],
    pub normal: [f32; 3],
    pub kd: f32,
}

/// GarmentCodeData's attachment of `label` on a body with measurements `m` (cm) whose lowest
/// point is at `floor_cm`: waistbands (`lower_interface`) above the waist line, strapless tops
/// above the armscye depth, collars inside the neck width.
pub fn attachment_plane(
    label: &str,
    m: &garmentgen_measure::BodyMeasurements,
    floor_cm: f32,
) -> AttachmentPlane {
    let g = |k: &str| m.get(k).unwrap_or(0.0) as f32;
    let top = floor_cm + g("height") - g("head_l");
    match label {
        "lower_interface" => AttachmentPlane {
            point: [0.0, top - g("waist_line"), 0.0],
            normal: [0.0, 1.0, 0.0],
            kd: 10.0,
        },
        "right_collar" => AttachmentPlane {
            point: [-(g("neck_w") - 2.0) / 2.0, 0.0, 0.0],
            normal: [1.0, 0.0, 0.0],
            kd: 0.0,
        },
        "left_collar" => AttachmentPlane {
            point: [(g("neck_w") - 2.0) / 2.0, 0.0, 0.0],
            normal: [-1.0, 0.0, 0.0],
            kd: 0.0,
        },
        _ => AttachmentPlane {
            point: [0.0, top - g("armscye_depth"), 0.0],
            normal: [0.0, 1.0, 0.0],
            kd: 0.0,
        },
    }
}

impl DrapesStage {
    /// Loads what the drape of `sample` needs from its box mesh sample: the cloth, the body
    /// colliders and part meshes, the attachments from the body's measurements, the material.
    pub fn setup(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<DrapeSetup> {
        let input = sample.inputs.first().context("no box mesh")?;
        let obj_path = ctx.input_file(input, "box_mesh.obj");
        let obj_text =
            std::fs::read_to_string(&obj_path).with_context(|| obj_path.display().to_string())?;
        let mesh = read_obj_file(&obj_path)?;
        let edges = read_parquet(&ctx.input_file(input, "edges.parquet"))?;
        let v0 = edges.column("v0")?.i64()?.clone();
        let v1 = edges.column("v1")?.i64()?.clone();
        let rl = edges.column("rest_length_cm")?.f64()?.clone();
        let rest_lengths: Vec<(u32, u32, f32)> = (0..edges.height())
            .map(|i| {
                (
                    v0.get(i).unwrap_or(0) as u32,
                    v1.get(i).unwrap_or(0) as u32,
                    rl.get(i).unwrap_or(0.0) as f32,
                )
            })
            .collect();
        let verts = read_parquet(&ctx.input_file(input, "vertices.parquet"))?;
        let labels = str_column(&verts, "labels")?;
        let parts = str_column(&verts, "body_part")?;
        let (body_obj, body_segmentation) = body_files(ctx, input)?;
        let body_mesh = read_obj_file(&body_obj)?;
        let m = garmentgen_measure::measure_body(&body_mesh)
            .with_context(|| format!("measuring the body {}", body_obj.display()))?;
        // the body's floor: heights in the measurements are from the lowest point
        let floor_cm = body_mesh.bounds().0[1] as f32 * 100.0;
        let mut attachments = Vec::new();
        let mut used = Vec::new();
        for label in ATTACHMENT_LABELS {
            let ids: Vec<u32> = labels
                .iter()
                .enumerate()
                .filter(|(_, l)| {
                    l.as_deref()
                        .is_some_and(|l| l.split(',').any(|x| x == label))
                })
                .map(|(i, _)| i as u32)
                .collect();
            if ids.is_empty() {
                continue;
            }
            let AttachmentPlane { point, normal, kd } = attachment_plane(label, &m, floor_cm);
            attachments.push(Attachment {
                label: label.into(),
                vertices: ids,
                point,
                normal,
                ke: 1000.0,
                kd,
            });
            used.push(label);
        }
        // skirts and trousers do not collide with the arms: leave them out of their collider
        let ignore_arms: Vec<bool> = parts
            .iter()
            .map(|p| p.as_deref().is_some_and(|p| p.ends_with("_leg")))
            .collect();
        let body_cm: Vec<[f32; 3]> = body_mesh
            .positions
            .iter()
            .map(|p| p.map(|c| c as f32 * 100.0))
            .collect();
        let seg_text = match body_segmentation.as_deref().map(std::fs::read_to_string) {
            Some(Ok(t)) => Some(t),
            _ => None,
        };
        let need_no_arms = ignore_arms.iter().any(|&b| b);
        let vertex_parts: Vec<u8> = parts
            .iter()
            .map(|p| {
                p.as_deref()
                    .and_then(|p| BODY_PARTS.iter().position(|b| *b == p))
                    .map_or(NO_PART, |i| i as u8)
            })
            .collect();
        let meshes = part_meshes(
            &body_cm,
            &body_mesh.faces,
            seg_text.as_deref(),
            &vertex_parts,
        )?;
        let (body, no_arms) =
            colliders(body_cm, &body_mesh.faces, seg_text.as_deref(), need_no_arms)?;
        let seed = sample.params["seed"].as_u64().unwrap_or(0);
        let material = &self.params.materials[(seed % self.params.materials.len() as u64) as usize];
        let bend_ke = MATERIALS
            .iter()
            .find(|x| x.0 == material)
            .map(|x| x.1)
            .unwrap_or(1.0);
        let sim_params = SimParams {
            bend_ke,
            substeps: self.params.substeps,
            max_frames: self.params.max_frames,
            zero_gravity_frames: self.params.zero_gravity_frames,
            attachment_frames: self.params.attachment_frames,
            static_threshold: self.params.static_threshold_cm,
            static_fraction: self.params.static_fraction,
            self_collision: self.params.self_collision,
            untangle_share: self.params.untangle_share,
            max_velocity: self.params.max_velocity_cm_s,
            ..SimParams::default()
        };
        let scene = ClothScene {
            positions: mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect(),
            faces: mesh.faces.clone(),
            rest_lengths,
            attachments,
            ignore_arms,
        };
        Ok(DrapeSetup {
            obj_text,
            scene,
            body,
            no_arms,
            meshes,
            vertex_parts,
            sim: sim_params,
            material: material.clone(),
            attachments: used,
        })
    }
}

/// A drape ready to run (see [`DrapesStage::setup`]).
pub struct DrapeSetup {
    /// The box mesh's OBJ text (the drape is written with its records).
    pub obj_text: String,
    pub scene: ClothScene,
    pub body: BodyBvh,
    pub no_arms: Option<BodyBvh>,
    pub meshes: PartMeshes,
    pub vertex_parts: Vec<u8>,
    pub sim: SimParams,
    pub material: String,
    /// The attachment labels used.
    pub attachments: Vec<&'static str>,
}

impl DrapeSetup {
    /// The drape as OBJ: the box mesh's OBJ with its `v` records replaced by `x` (cm), after a
    /// comment line.
    pub fn drape_obj(&self, x: &[[f32; 3]], comment: &str) -> String {
        let mut out = String::with_capacity(self.obj_text.len());
        out.push_str(&format!("# {comment}\n"));
        let mut k = 0;
        for line in self.obj_text.lines() {
            if line.starts_with("v ") {
                let p = x[k];
                out.push_str(&format!("v {:.5} {:.5} {:.5}\n", p[0], p[1], p[2]));
                k += 1;
            } else {
                out.push_str(line);
                out.push('\n');
            }
        }
        out
    }

    /// A CPU solver at the drape's start.
    pub fn solver(&self) -> Solver<'_> {
        Solver::new(
            &self.scene,
            &self.body,
            self.no_arms.as_ref(),
            self.sim.clone(),
        )
        .with_body_parts(self.vertex_parts.clone(), &self.meshes)
    }
}

impl Stage for DrapesStage {
    fn name(&self) -> &'static str {
        "drapes"
    }
    fn code_version(&self) -> &'static str {
        "drapes-11"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["meshes"]
    }
    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("params serialise")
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
                ColumnSpec::new("drape_path", T::Str, "", "drape.obj, relative to the dataset root"),
                ColumnSpec::new("max_velocity_cm_s", T::F64, "cm/s", "the speed limit the kept drape ran under"),
                ColumnSpec::new("attempts", T::I64, "", "1, or 2 when the first drape failed GarmentCodeData's checks and was draped again under retry_max_velocity_cm_s"),
                ColumnSpec::new("first_attempt", T::Str, "", "the first drape of a retried garment: status, frames, body and self intersections, speed limit, time; null with one attempt"),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec { name: "drape.obj", doc: "the draped garment, centimetres, y up, with the box mesh's vertex order, UVs and faces" },
            FileSpec { name: "frames.parquet", doc: "per frame: frame, moving_fraction, contacts, searched, contact_search_ms, crossing_edges, point_triangle, edge_edge, dragged, untangling, self_search_ms" },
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
        let mut setup = self.setup(sample, ctx)?;
        let input = sample.inputs.first().context("no box mesh")?;
        let first = self.attempt(&setup, ctx)?;
        let retry = self.params.retry_max_velocity_cm_s;
        // a second attempt takes about as long as the first: one that could not finish before
        // the runner's time limit would lose the first drape too
        let time_for_retry = ctx
            .time_left()
            .is_none_or(|left| left.as_secs_f64() >= first.time_s);
        let (kept, first_attempt) = if retry > 0.0 && !self.passes(&first) && time_for_retry {
            setup.sim.max_velocity = retry;
            let second = self.attempt(&setup, ctx)?;
            let summary = first.summary();
            if self.passes(&second) {
                (second.with_time_of(&first), Some(summary))
            } else {
                (first.with_time_of(&second), Some(summary))
            }
        } else {
            (first, None)
        };
        let a = &kept;
        let (material, used) = (&setup.material, &setup.attachments);
        let bend_ke = setup.sim.bend_ke;
        let history = &a.history;
        // the drape: the box mesh's OBJ with its v records replaced
        let out = setup.drape_obj(
            &a.x,
            &format!(
                "garmentgen drape of {} ({material}, {} frames, {:?}, speed limit {} cm/s)",
                input.sample, a.frames, a.outcome, a.max_velocity
            ),
        );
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
                r
            })
            .collect();
        let mut fdf = rows_to_dataframe(&frame_cols, &frame_rows)?;
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        row.insert(
            "status".into(),
            Value::Str(
                if a.outcome == Outcome::Static {
                    "static"
                } else {
                    "not_static"
                }
                .into(),
            ),
        );
        row.insert("frames".into(), Value::I64(a.frames as i64));
        row.insert("substeps".into(), Value::I64(self.params.substeps as i64));
        row.insert("time_s".into(), Value::F64(a.time_s));
        row.insert("backend".into(), Value::Str(a.backend.clone()));
        row.insert("threads".into(), Value::I64(rayon_threads() as i64));
        row.insert("material".into(), Value::Str(material.clone()));
        row.insert("bend_ke".into(), Value::F64(bend_ke as f64));
        row.insert(
            "stretch_residual_rms".into(),
            Value::F64(a.stretch_residual.0 as f64),
        );
        row.insert(
            "stretch_residual_max".into(),
            Value::F64(a.stretch_residual.1 as f64),
        );
        row.insert(
            "min_body_distance_cm".into(),
            Value::F64(a.clearance as f64),
        );
        row.insert("vertices_inside_body".into(), Value::I64(a.inside as i64));
        row.insert(
            "body_intersections".into(),
            Value::I64(a.body_crossings as i64),
        );
        row.insert(
            "self_intersections".into(),
            Value::I64(a.self_crossings as i64),
        );
        row.insert(
            "start_self_intersections".into(),
            a.start_self_crossings
                .map_or(Value::Null, |n| Value::I64(n as i64)),
        );
        row.insert(
            "moving_fraction".into(),
            Value::F64(history.last().map_or(1.0, |h| h.moving_fraction) as f64),
        );
        row.insert(
            "attachments".into(),
            if used.is_empty() {
                Value::Null
            } else {
                Value::Str(used.join(","))
            },
        );
        row.insert(
            "drape_path".into(),
            Value::Str(format!("drapes/{}/drape.obj", sample.id)),
        );
        row.insert(
            "max_velocity_cm_s".into(),
            Value::F64(a.max_velocity as f64),
        );
        row.insert(
            "attempts".into(),
            Value::I64(1 + first_attempt.is_some() as i64),
        );
        row.insert(
            "first_attempt".into(),
            first_attempt.map_or(Value::Null, Value::Str),
        );
        Ok(SampleOutput {
            files: vec![
                OutputFile {
                    name: "drape.obj".into(),
                    bytes: out.into_bytes(),
                },
                OutputFile {
                    name: "frames.parquet".into(),
                    bytes: dataframe_to_parquet(&mut fdf)?,
                },
            ],
            row,
        })
    }
}

/// One drape from the start, with what the table reports of it.
struct Attempt {
    x: Vec<[f32; 3]>,
    outcome: Outcome,
    history: Vec<garmentgen_sim::FrameStats>,
    frames: u32,
    /// Wall time of the simulations (both attempts, for a kept drape that had two).
    time_s: f64,
    backend: String,
    max_velocity: f32,
    stretch_residual: (f32, f32),
    clearance: f32,
    inside: usize,
    body_crossings: usize,
    self_crossings: usize,
    start_self_crossings: Option<usize>,
}

impl Attempt {
    /// This attempt, reporting the simulation time of `other` too.
    fn with_time_of(mut self, other: &Attempt) -> Self {
        self.time_s += other.time_s;
        self
    }
    /// One line for `first_attempt`.
    fn summary(&self) -> String {
        format!(
            "{}, {} frames, body {}, self {}, speed limit {} cm/s, {:.1} s",
            if self.outcome == Outcome::Static {
                "static"
            } else {
                "not_static"
            },
            self.frames,
            self.body_crossings,
            self.self_crossings,
            self.max_velocity,
            self.time_s
        )
    }
}

impl DrapesStage {
    /// Whether a drape passes the retry test (GarmentCodeData's checks).
    fn passes(&self, a: &Attempt) -> bool {
        a.outcome == Outcome::Static
            && a.body_crossings as u64 <= self.params.retry_max_body_intersections
            && a.self_crossings as u64 <= self.params.retry_max_self_intersections
    }

    /// Drapes `setup` once, on the configured backend.
    fn attempt(&self, setup: &DrapeSetup, ctx: &SampleContext) -> anyhow::Result<Attempt> {
        let solver = setup.solver();
        let (solver, outcome, history, time_s, backend) = match self.params.backend.as_str() {
            "cpu" => run_cpu(solver, ctx),
            want => match GpuSolver::with_adapter_choice(solver, want == "gpu") {
                Ok(mut gpu) => {
                    let t = Instant::now();
                    let (outcome, history) = gpu.run(|_| ctx.is_cancelled());
                    let backend = format!("gpu: {}", gpu.adapter);
                    (
                        gpu.host,
                        outcome,
                        history,
                        t.elapsed().as_secs_f64(),
                        backend,
                    )
                }
                Err(e) if want == "auto" => {
                    static SAID: std::sync::Once = std::sync::Once::new();
                    SAID.call_once(|| eprintln!("drapes: {e}; using the CPU backend"));
                    run_cpu(setup.solver(), ctx)
                }
                Err(e) => bail!("stages.drapes.backend = \"gpu\": {e}"),
            },
        };
        ctx.check_cancelled()?;
        if !solver.all_finite() {
            bail!(
                "the simulation diverged (a position or velocity is not finite) at frame {} (speed limit {} cm/s)",
                solver.frame,
                setup.sim.max_velocity
            );
        }
        let (clearance, inside) = solver.body_clearance();
        let (body_crossings, self_crossings) = solver.intersection_counts();
        Ok(Attempt {
            outcome,
            history,
            frames: solver.frame,
            time_s,
            backend,
            max_velocity: setup.sim.max_velocity,
            stretch_residual: solver.stretch_residual(),
            clearance,
            inside,
            body_crossings,
            self_crossings,
            start_self_crossings: solver.start_self_crossings(),
            x: solver.x.clone(),
        })
    }
}

type Drape<'a> = (
    Solver<'a>,
    Outcome,
    Vec<garmentgen_sim::FrameStats>,
    f64,
    String,
);

fn run_cpu<'a>(mut solver: Solver<'a>, ctx: &SampleContext) -> Drape<'a> {
    let t = Instant::now();
    let (outcome, history) = solver.run(|_| ctx.is_cancelled());
    (
        solver,
        outcome,
        history,
        t.elapsed().as_secs_f64(),
        "cpu".into(),
    )
}

/// The threads the solver's data parallelism runs on (the runner gives each sample its share).
fn rayon_threads() -> usize {
    rayon::current_num_threads()
}

/// The body as a collider, by GarmentCodeData's collision filters from the segmentation
/// (GarmentCode's layout, `{part: [vertex, ...]}`): every garment ignores the faces of the
/// internal mouth and eye geometry (`face_internal`); with `no_arms`, a second collider without
/// the arms, for skirts and trousers. A face belongs to a part when two of its vertices do.
pub fn colliders(
    positions: Vec<[f32; 3]>,
    faces: &[[u32; 3]],
    segmentation: Option<&str>,
    no_arms: bool,
) -> anyhow::Result<(BodyBvh, Option<BodyBvh>)> {
    let (mut arm, mut internal) = (vec![false; positions.len()], vec![false; positions.len()]);
    if let Some(text) = segmentation {
        let map: std::collections::BTreeMap<String, Vec<usize>> = serde_json::from_str(text)?;
        for (k, ids) in map {
            let flags = if k.ends_with("_arm") {
                &mut arm
            } else if k == "face_internal" {
                &mut internal
            } else {
                continue;
            };
            let n = flags.len();
            ids.into_iter()
                .filter(|&i| i < n)
                .for_each(|i| flags[i] = true);
        }
    }
    let majority =
        |flags: &[bool], f: usize| faces[f].iter().filter(|&&v| flags[v as usize]).count() >= 2;
    let body = BodyBvh::new(positions.clone(), faces.to_vec(), |f| {
        !majority(&internal, f)
    });
    let without_arms =
        no_arms.then(|| BodyBvh::new(positions, faces.to_vec(), |f| !majority(&arm, f)));
    Ok((body, without_arms))
}

/// The body parts that tangled garment panels are dragged onto (GarmentCodeData's reference
/// meshes): for each part some garment vertex belongs to, the body faces whose three vertices
/// are all in it (the segmentation's `{part: [vertex, ...]}`); both legs as one mesh. None
/// without a segmentation.
pub fn part_meshes(
    positions: &[[f32; 3]],
    faces: &[[u32; 3]],
    segmentation: Option<&str>,
    garment_parts: &[u8],
) -> anyhow::Result<PartMeshes> {
    let mut meshes = PartMeshes {
        body: None,
        left_arm: None,
        right_arm: None,
        legs: None,
    };
    let Some(text) = segmentation else {
        return Ok(meshes);
    };
    let map: std::collections::BTreeMap<String, Vec<usize>> = serde_json::from_str(text)?;
    let mesh_of = |names: &[&str]| -> Option<BodyBvh> {
        let mut member = vec![false; positions.len()];
        for name in names {
            for &i in map.get(*name).into_iter().flatten() {
                if i < member.len() {
                    member[i] = true;
                }
            }
        }
        let keep: Vec<bool> = faces
            .iter()
            .map(|f| f.iter().all(|&v| member[v as usize]))
            .collect();
        keep.iter()
            .any(|&k| k)
            .then(|| BodyBvh::new(positions.to_vec(), faces.to_vec(), |f| keep[f]))
    };
    let used = |p: u8| garment_parts.contains(&p);
    if used(0) {
        meshes.body = mesh_of(&["body"]);
    }
    if used(1) {
        meshes.left_arm = mesh_of(&["left_arm"]);
    }
    if used(2) {
        meshes.right_arm = mesh_of(&["right_arm"]);
    }
    if used(3) || used(4) {
        meshes.legs = mesh_of(&["left_leg", "right_leg"]);
    }
    Ok(meshes)
}

#[cfg(test)]
mod tests {
    /// A triangle labelled face_internal inside a closed body is no collider; the same
    /// triangle labelled as an arm goes only from the collider without arms.
    #[test]
    fn collision_filters_leave_out_internal_faces_and_arms() {
        // a tetrahedron around the origin, and a small triangle inside it
        let mut p = vec![
            [0.0, 10.0, 0.0],
            [-10.0, -5.0, -5.0],
            [10.0, -5.0, -5.0],
            [0.0, -5.0, 10.0],
        ];
        let mut f = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        p.extend([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]);
        f.push([4, 5, 6]);
        let query = [0.0, 0.2, 0.3];
        let near_inner = |b: &garmentgen_sim::BodyBvh| b.closest(query, 50.0).map(|c| c.face);
        let (all, _) = super::colliders(p.clone(), &f, None, false).unwrap();
        assert_eq!(near_inner(&all), Some(4));
        let seg = r#"{"body": [0, 1, 2, 3], "face_internal": [4, 5, 6]}"#;
        let (body, none) = super::colliders(p.clone(), &f, Some(seg), false).unwrap();
        assert_ne!(near_inner(&body), Some(4));
        assert!(none.is_none());
        let seg = r#"{"body": [0, 1, 2, 3], "left_arm": [4, 5, 6]}"#;
        let (body, no_arms) = super::colliders(p, &f, Some(seg), true).unwrap();
        assert_eq!(near_inner(&body), Some(4));
        assert_ne!(near_inner(&no_arms.unwrap()), Some(4));
    }
}
