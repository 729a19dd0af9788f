//! The qc stage: every garment of the meshes stage gets a verdict in qc.parquet, accepted or
//! rejected with its reason (crates/quality), and the values behind it. It reads failed
//! upstream samples too: a box mesh that could not be made or a drape that passed its time
//! limit is a rejected data point with its reason, not a missing one. Nothing is deleted:
//! rejected drapes stay in drapes/ for inspection.

use anyhow::{bail, Context};
use garmentgen_core::stage::box_mesh_body_files;
use garmentgen_core::stage::{
    FailureKind, FileSpec, InputRecord, PlanContext, SampleContext, SampleOutput, SamplePlan,
    SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{read_parquet, str_column, ColumnSpec, ColumnType as T, Row, Value};
use garmentgen_drape::{held_slide, labelled, HOLDING_LABELS};
use garmentgen_measure::BodyMeasurements;
use garmentgen_mesh::mesh_file::{read_mesh_file, read_mesh_positions};
use garmentgen_quality::{judge, DrapeMeasures, Reason, Thresholds};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// `[stages.qc]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct QcParams {
    /// Reject drapes that were not static at the frame limit (GarmentCodeData: yes).
    pub require_static: bool,
    /// Most garment edges through the body (GarmentCodeData: 35).
    pub max_body_intersections: u64,
    /// Most garment edges through the garment (GarmentCodeData: 300).
    pub max_self_intersections: u64,
    /// Most distance (cm) the attached edges (waistbands, strapless tops) may end below their
    /// attachment level; `inf`: no check (GarmentCodeData).
    pub max_slide_cm: f64,
}

impl Default for QcParams {
    fn default() -> Self {
        let t = Thresholds::default();
        Self {
            require_static: t.require_static,
            max_body_intersections: t.max_body_intersections,
            max_self_intersections: t.max_self_intersections,
            max_slide_cm: t.max_slide_cm,
        }
    }
}

impl QcParams {
    fn thresholds(&self) -> Thresholds {
        Thresholds {
            require_static: self.require_static,
            max_body_intersections: self.max_body_intersections,
            max_self_intersections: self.max_self_intersections,
            max_slide_cm: self.max_slide_cm,
        }
    }
}

pub struct QcStage {
    params: QcParams,
    /// Measurements per body file: many garments share a body (all on the mean body).
    measured: Mutex<HashMap<PathBuf, Arc<(BodyMeasurements, f32)>>>,
}

impl QcStage {
    pub fn new(params: QcParams) -> anyhow::Result<Self> {
        // a negative limit asks the attachment to rise: odd, but a limit
        if params.max_slide_cm.is_nan() || params.max_slide_cm < -1000.0 {
            bail!(
                "stages.qc.max_slide_cm: {} is not a limit (cm, at least -1000; inf turns the check off)",
                params.max_slide_cm
            );
        }
        Ok(Self {
            params,
            measured: Mutex::new(HashMap::new()),
        })
    }

    /// The body's measurements and its floor height (cm).
    fn body(
        &self,
        ctx: &SampleContext,
        mesh: &SampleRef,
    ) -> anyhow::Result<Arc<(BodyMeasurements, f32)>> {
        let (obj, _) = box_mesh_body_files(ctx, mesh)?;
        if let Some(m) = self.measured.lock().ok().and_then(|c| c.get(&obj).cloned()) {
            return Ok(m);
        }
        let body = read_mesh_file(&obj)?;
        let m = garmentgen_measure::measure_body(&body)
            .with_context(|| format!("measuring the body {}", obj.display()))?;
        let entry = Arc::new((m, body.bounds().0[1] as f32 * 100.0));
        if let Ok(mut c) = self.measured.lock() {
            c.insert(obj, entry.clone());
        }
        Ok(entry)
    }

    /// The measures of a finished drape: its row in drapes.parquet and its drape (PLY or OBJ).
    fn measure(
        &self,
        ctx: &SampleContext,
        mesh: &SampleRef,
        drape: &SampleRef,
        row: &Row,
    ) -> anyhow::Result<(DrapeMeasures, Option<&'static str>)> {
        let int = |k: &str| match row.get(k) {
            Some(Value::I64(v)) => Ok(*v),
            other => bail!(
                "drapes/{}: column {k} is {other:?}, not an integer",
                drape.sample
            ),
        };
        let is_static = match row.get("status") {
            Some(Value::Str(s)) => s == "static",
            other => bail!("drapes/{}: status is {other:?}", drape.sample),
        };
        let path = ctx.input_mesh_file(drape, "drape")?;
        let (heights, non_finite) = vertex_heights(&path)?;
        let start_path = ctx.input_mesh_file(mesh, "box_mesh")?;
        let (start, _) = vertex_heights(&start_path)?;
        let labels = str_column(
            &read_parquet(&ctx.input_file(mesh, "vertices.parquet"))?,
            "labels",
        )?;
        if labels.len() != heights.len() || start.len() != heights.len() {
            bail!(
                "{}: {} vertices, the box mesh has {} ({} labelled)",
                path.display(),
                heights.len(),
                start.len(),
                labels.len()
            );
        }
        // the body is measured only for a garment with a held edge
        let held = HOLDING_LABELS
            .iter()
            .any(|l| !labelled(&labels, l).is_empty());
        let slide = if held {
            let body = self.body(ctx, mesh)?;
            held_slide(&labels, &start, &heights, &body.0, body.1)
                .with_context(|| format!("meshes/{}: the held edges' slide", mesh.sample))?
        } else {
            None
        };
        Ok((
            DrapeMeasures {
                is_static,
                body_intersections: int("body_intersections")?.max(0) as u64,
                self_intersections: int("self_intersections")?.max(0) as u64,
                slide_cm: slide.map(|s| s.0),
                non_finite_vertices: non_finite,
            },
            slide.map(|s| s.1),
        ))
    }
}

/// The reason of a drape that failed, in GarmentCodeData's terms, from its kind.
fn reason_of_drape_failure(kind: FailureKind) -> Reason {
    match kind {
        FailureKind::TimeLimit => Reason::SimulationTimeout,
        FailureKind::NonFinite => Reason::NonFinite,
        FailureKind::Error | FailureKind::Panic => Reason::Crashes,
    }
}

/// The heights (y, cm) of an OBJ's vertices and how many have a non-finite coordinate.
fn vertex_heights(path: &std::path::Path) -> anyhow::Result<(Vec<f64>, usize)> {
    let v = read_mesh_positions(path)?;
    Ok((v.positions.iter().map(|p| p[1]).collect(), v.non_finite))
}

impl Stage for QcStage {
    fn name(&self) -> &'static str {
        "qc"
    }
    fn code_version(&self) -> &'static str {
        "qc-1"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["meshes", "drapes"]
    }
    fn params(&self) -> serde_json::Value {
        // serde_json writes an infinite limit as null: keep it apart from a finite one
        json!({
            "require_static": self.params.require_static,
            "max_body_intersections": self.params.max_body_intersections,
            "max_self_intersections": self.params.max_self_intersections,
            "max_slide_cm": if self.params.max_slide_cm.is_finite() { json!(self.params.max_slide_cm) } else { json!("inf") },
            // the slide check measures the body: a change of the measurement code remakes it
            "measure_code": garmentgen_measure::CODE_VERSION,
        })
    }
    fn reads_failed_inputs(&self) -> bool {
        true
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "qc.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", T::Str, "", "the garment's id in meshes.parquet and drapes.parquet"),
                ColumnSpec::new("accepted", T::Bool, "", "whether the data point passed every check (accepted points make the dataset index)"),
                ColumnSpec::new("reason", T::Str, "", "the first failed check: mesh_generation, simulation_timeout, non_finite, crashes, static_equilibrium, slid_down, cloth_body_intersection, cloth_self_intersection; null when accepted"),
                ColumnSpec::new("reasons", T::Str, "", "every failed check, comma-separated, in that order; null when accepted"),
                ColumnSpec::new("detail", T::Str, "", "the upstream failure message (meshes or drapes ledger); null when both finished"),
                ColumnSpec::new("drape_status", T::Str, "", "`static` or `not_static` (drapes.parquet); null without a drape"),
                ColumnSpec::new("frames", T::I64, "", "frames simulated; null without a drape"),
                ColumnSpec::new("drape_time_s", T::F64, "s", "wall time of the simulation; null without a drape"),
                ColumnSpec::new("body_intersections", T::I64, "", "garment edges through the body (limit max_body_intersections)"),
                ColumnSpec::new("self_intersections", T::I64, "", "garment edges through the garment (limit max_self_intersections)"),
                ColumnSpec::new("slide_cm", T::F64, "cm", "how far the attached vertices ended below where they were held: the attachment level, or their start in the box mesh when lower (a low waist), minus their mean final height; the larger over waistband and strapless top (limit max_slide_cm); null without such an attachment"),
                ColumnSpec::new("slide_label", T::Str, "", "the attachment slide_cm is of: lower_interface or strapless_top"),
                ColumnSpec::new("non_finite_vertices", T::I64, "", "drape vertices with a NaN or infinite coordinate"),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        let r = |stage: &str, id: &str| SampleRef {
            stage: stage.into(),
            sample: id.to_string(),
        };
        let mut plans: Vec<SamplePlan> = (ctx.upstream_samples)("meshes")
            .into_iter()
            .map(|id| SamplePlan {
                inputs: vec![r("meshes", &id), r("drapes", &id)],
                id,
                params: json!({}),
            })
            .collect();
        // a box mesh that failed has no drape: its verdict reads the failure alone
        plans.extend(
            (ctx.upstream_failed)("meshes")
                .into_iter()
                .map(|(id, _)| SamplePlan {
                    inputs: vec![r("meshes", &id)],
                    id,
                    params: json!({}),
                }),
        );
        plans.sort_by(|a, b| a.id.cmp(&b.id));
        Ok(plans)
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let mesh = sample
            .inputs
            .first()
            .context("qc sample without a box mesh")?;
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        let mut reasons: Vec<Reason> = Vec::new();
        let mut detail = None;
        match ctx.input_record(mesh) {
            Some(InputRecord::Failed(why)) => {
                reasons.push(Reason::MeshGeneration);
                detail = Some(why.reason.clone());
            }
            Some(InputRecord::Ok(_)) => {
                let drape = sample.inputs.get(1).context("qc sample without a drape")?;
                match ctx.input_record(drape) {
                    Some(InputRecord::Failed(why)) => {
                        reasons.push(reason_of_drape_failure(why.kind));
                        detail = Some(why.reason.clone());
                    }
                    Some(InputRecord::Ok(drow)) => {
                        let (m, label) = self.measure(ctx, mesh, drape, drow)?;
                        reasons = judge(&m, &self.params.thresholds());
                        // (qc column, drapes column)
                        for (k, from) in [
                            ("drape_status", "status"),
                            ("frames", "frames"),
                            ("drape_time_s", "time_s"),
                        ] {
                            row.insert(k.into(), drow.get(from).cloned().unwrap_or(Value::Null));
                        }
                        row.insert(
                            "body_intersections".into(),
                            Value::I64(m.body_intersections as i64),
                        );
                        row.insert(
                            "self_intersections".into(),
                            Value::I64(m.self_intersections as i64),
                        );
                        row.insert(
                            "slide_cm".into(),
                            m.slide_cm.map_or(Value::Null, Value::F64),
                        );
                        row.insert(
                            "slide_label".into(),
                            label.map_or(Value::Null, |l| Value::Str(l.into())),
                        );
                        row.insert(
                            "non_finite_vertices".into(),
                            Value::I64(m.non_finite_vertices as i64),
                        );
                    }
                    None => bail!("no record of drapes/{}", drape.sample),
                }
            }
            None => bail!("no record of meshes/{}", mesh.sample),
        }
        row.insert("accepted".into(), Value::Bool(reasons.is_empty()));
        let keys: Vec<&str> = reasons.iter().map(|r| r.key()).collect();
        row.insert(
            "reason".into(),
            keys.first()
                .map_or(Value::Null, |k| Value::Str(k.to_string())),
        );
        row.insert(
            "reasons".into(),
            if keys.is_empty() {
                Value::Null
            } else {
                Value::Str(keys.join(","))
            },
        );
        row.insert("detail".into(), detail.map_or(Value::Null, Value::Str));
        Ok(SampleOutput {
            row,
            ..Default::default()
        })
    }
}
