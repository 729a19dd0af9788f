//! The points stage: a point cloud per accepted drape, `points` points drawn uniformly by area on
//! the draped garment (crates/mesh `surface`), each with its face's normal, its panel (the
//! face's, an index into the box mesh's `panel_names`) and its body part (the nearest corner's,
//! an index into GarmentCode's body parts), as binary PLY (crates/mesh `ply`), in centimetres as
//! the drape. The draws come from the sample's seed: the same drape gives the same cloud.

use anyhow::{bail, Context};
use garmentgen_core::stage::{
    drapes_with_verdicts, sample_seed, FileSpec, OutputFile, PlanContext, SampleContext,
    SampleOutput, SamplePlan, SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{read_parquet, str_column, ColumnSpec, ColumnType as T, Row, Value};
use garmentgen_mesh::labels::GARMENTCODE_BODY_PARTS;
use garmentgen_mesh::obj::read_obj_file;
use garmentgen_mesh::ply::{write_point_cloud, PointLabels};
use garmentgen_mesh::surface::sample_surface;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use serde_json::json;

/// `[stages.points]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct PointsParams {
    /// Points per cloud (0: no clouds, only the stage's rows).
    pub points: usize,
    /// Clouds of the drapes qc rejected as well.
    pub rejected: bool,
}

impl Default for PointsParams {
    fn default() -> Self {
        Self {
            points: 16_384,
            rejected: false,
        }
    }
}

/// The stage.
pub struct PointsStage {
    params: PointsParams,
}

/// The cloud's file name in its sample folder.
pub const CLOUD_FILE: &str = "points.ply";

/// The most points a cloud may have (a 256 MiB file).
pub const MAX_POINTS: usize = 1 << 23;

impl PointsStage {
    /// The stage with its parameters checked.
    pub fn new(params: PointsParams) -> anyhow::Result<Self> {
        if params.points > MAX_POINTS {
            bail!(
                "stages.points.points: {} is more points than a cloud may have (0..={MAX_POINTS}; 0: no clouds)",
                params.points
            );
        }
        Ok(Self { params })
    }
}

/// A label per point as the PLY holds it: the index of `label` in `names` (-1: none or unknown).
fn index_in(names: &[&str], label: Option<&str>) -> i32 {
    label
        .and_then(|l| names.iter().position(|n| *n == l))
        .map_or(-1, |i| i as i32)
}

impl Stage for PointsStage {
    fn name(&self) -> &'static str {
        "points"
    }
    fn code_version(&self) -> &'static str {
        "points-1"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["meshes", "drapes", "qc"]
    }
    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("params serialise")
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "points.parquet",
            columns: vec![
                ColumnSpec::new(
                    "sample_id",
                    T::Str,
                    "",
                    "the garment's id in meshes, drapes and qc; its folder is points/<sample_id>/",
                ),
                ColumnSpec::new("accepted", T::Bool, "", "qc's verdict"),
                ColumnSpec::new(
                    "points",
                    T::I64,
                    "",
                    "points in the cloud (0: none drawn: a rejected drape, or `points = 0`)",
                ),
                ColumnSpec::new(
                    "area_cm2",
                    T::F64,
                    "cm2",
                    "the draped garment's surface area the points were drawn on",
                ),
                ColumnSpec::new("panels", T::I64, "", "panels with at least one point"),
                ColumnSpec::new(
                    "cloud_path",
                    T::Str,
                    "",
                    "points.ply, relative to the dataset root; null when none was drawn",
                ),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![FileSpec {
            name: CLOUD_FILE,
            doc: "binary little-endian PLY: float x y z (cm, the drape's frame) and nx ny nz (the face's unit normal), int panel (index into the comment `panels`, the box mesh's panel order) and int body_part (index into the comment `body_parts`; -1: none)",
        }]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        Ok(drapes_with_verdicts(ctx)
            .into_iter()
            .map(|(id, inputs)| SamplePlan {
                inputs,
                params: json!({"seed": sample_seed(ctx.seed, "points", &id)}),
                id,
            })
            .collect())
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let [mesh, drape, qc] = &sample.inputs[..] else {
            bail!(
                "points/{}: expected meshes, drapes and qc inputs",
                sample.id
            );
        };
        let accepted = ctx.input_bool(qc, "accepted")?;
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        row.insert("accepted".into(), Value::Bool(accepted));
        if (!accepted && !self.params.rejected) || self.params.points == 0 {
            for (k, v) in [
                ("points", Value::I64(0)),
                ("area_cm2", Value::Null),
                ("panels", Value::I64(0)),
                ("cloud_path", Value::Null),
            ] {
                row.insert(k.into(), v);
            }
            return Ok(SampleOutput {
                row,
                ..Default::default()
            });
        }
        let seed = sample.params["seed"]
            .as_u64()
            .context("the sample has no seed")?;
        let cloud = draw_cloud(ctx, mesh, drape, self.params.points, seed)?;
        row.insert("points".into(), Value::I64(self.params.points as i64));
        row.insert("area_cm2".into(), Value::F64(cloud.area_cm2));
        row.insert("panels".into(), Value::I64(cloud.panels_hit as i64));
        row.insert(
            "cloud_path".into(),
            Value::Str(format!("points/{}/{CLOUD_FILE}", sample.id)),
        );
        Ok(SampleOutput {
            files: vec![OutputFile {
                name: CLOUD_FILE.into(),
                bytes: cloud.ply,
            }],
            row,
            ..Default::default()
        })
    }
}

/// A drawn cloud: its PLY, the area it was drawn on, how many panels it touches.
struct Cloud {
    ply: Vec<u8>,
    area_cm2: f64,
    panels_hit: usize,
}

/// Draws the cloud of one drape: the draped mesh's faces by area, the panels of the box mesh's
/// faces, the body parts of its vertices.
fn draw_cloud(
    ctx: &SampleContext,
    mesh: &SampleRef,
    drape: &SampleRef,
    n: usize,
    seed: u64,
) -> anyhow::Result<Cloud> {
    let drape_path = ctx.input_file(drape, "drape.obj");
    let draped = read_obj_file(&drape_path)?;
    let faces_path = ctx.input_file(mesh, "faces.parquet");
    let face_panels = str_column(&read_parquet(&faces_path)?, "panel")
        .with_context(|| faces_path.display().to_string())?;
    let verts_path = ctx.input_file(mesh, "vertices.parquet");
    let vertex_parts = str_column(&read_parquet(&verts_path)?, "body_part")
        .with_context(|| verts_path.display().to_string())?;
    if face_panels.len() != draped.faces.len() || vertex_parts.len() != draped.positions.len() {
        bail!(
            "{}: {} vertices and {} faces, but {} has {} faces and {} has {} vertices",
            drape_path.display(),
            draped.positions.len(),
            draped.faces.len(),
            faces_path.display(),
            face_panels.len(),
            verts_path.display(),
            vertex_parts.len()
        );
    }
    let panel_names = match ctx.input_value(mesh, "panel_names")? {
        Value::Str(s) => s,
        other => bail!("meshes/{}: panel_names is {other:?}", mesh.sample),
    };
    let panels: Vec<&str> = panel_names.split(',').collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let drawn = sample_surface(&draped, n, || rng.random::<f64>())
        .with_context(|| drape_path.display().to_string())?;
    let corners = drawn.nearest_corners(&draped);
    let panel: Vec<i32> = drawn
        .faces
        .iter()
        .map(|&f| index_in(&panels, face_panels[f as usize].as_deref()))
        .collect();
    let body_part: Vec<i32> = corners
        .iter()
        .map(|&v| index_in(&GARMENTCODE_BODY_PARTS, vertex_parts[v as usize].as_deref()))
        .collect();
    let mut hit = vec![false; panels.len()];
    for &p in &panel {
        if p >= 0 {
            hit[p as usize] = true;
        }
    }
    let f32s =
        |v: &[[f64; 3]]| -> Vec<[f32; 3]> { v.iter().map(|p| p.map(|x| x as f32)).collect() };
    let comments = [
        format!(
            "garmentgen points of drapes/{}/drape.obj (cm), seed {seed}",
            drape.sample
        ),
        format!("panels {}", panels.join(" ")),
        format!("body_parts {}", GARMENTCODE_BODY_PARTS.join(" ")),
    ];
    let comment_refs: Vec<&str> = comments.iter().map(String::as_str).collect();
    let ply = write_point_cloud(
        &f32s(&drawn.positions),
        Some(&f32s(&drawn.normals)),
        &[
            PointLabels {
                name: "panel",
                values: &panel,
            },
            PointLabels {
                name: "body_part",
                values: &body_part,
            },
        ],
        &comment_refs,
    )?;
    let area_cm2 = garmentgen_mesh::surface::face_areas(&draped)?.iter().sum();
    Ok(Cloud {
        ply,
        area_cm2,
        panels_hit: hit.iter().filter(|h| **h).count(),
    })
}
