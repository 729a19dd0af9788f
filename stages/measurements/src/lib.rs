//! The measurements stage: GarmentCode's body measurements (cm, degrees) and the landmarks they
//! rest on, taken on every body of the bodies stage, with a GarmentCode-compatible body YAML
//! per body and one row per body in measurements.parquet.

use anyhow::{bail, Context};
use garmentgen_core::stage::{
    FileSpec, OutputFile, PlanContext, SampleContext, SampleOutput, SamplePlan, SampleRef, Stage,
    TableSpec,
};
use garmentgen_core::table::{ColumnSpec, ColumnType as T, Row, Value};
use garmentgen_measure::docs::{measurement_doc, LANDMARK_DOCS};
use garmentgen_measure::{
    measure_body_with, LegCircRule, MeasureOptions, EXTRA_KEYS, GARMENTCODE_KEYS,
};
use garmentgen_mesh::mesh_file::read_mesh_file;
use serde::{Deserialize, Serialize};
use serde_json::json;

/// `[stages.measurements]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MeasurementsParams {
    /// Which thigh `leg_circ` reports: "right" (GarmentCodeData's body files), "min"
    /// (GarmentMeasurements' current rule) or "max".
    pub leg_circ: String,
}

impl Default for MeasurementsParams {
    fn default() -> Self {
        Self {
            leg_circ: "right".into(),
        }
    }
}

pub struct MeasurementsStage {
    params: MeasurementsParams,
    options: MeasureOptions,
}

impl MeasurementsStage {
    pub fn new(params: MeasurementsParams) -> anyhow::Result<Self> {
        let Some(rule) = LegCircRule::parse(&params.leg_circ) else {
            bail!(
                "stages.measurements.leg_circ: {:?} is not one of \"right\", \"min\", \"max\"",
                params.leg_circ
            )
        };
        Ok(Self {
            params,
            options: MeasureOptions { leg_circ: rule },
        })
    }
}

/// The file names of a measured body, relative to its sample folder.
pub const YAML_FILE: &str = "measurements.yaml";
pub const LANDMARKS_FILE: &str = "landmarks.json";

impl Stage for MeasurementsStage {
    fn name(&self) -> &'static str {
        "measurements"
    }
    fn code_version(&self) -> &'static str {
        "measurements-2"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["bodies"]
    }
    fn params(&self) -> serde_json::Value {
        json!({
            "leg_circ": self.params.leg_circ,
            "measure_code": garmentgen_measure::CODE_VERSION,
        })
    }
    fn table(&self) -> TableSpec {
        let mut columns = vec![ColumnSpec::new(
            "sample_id",
            T::Str,
            "",
            "the body's id in bodies.parquet; its folder is measurements/<sample_id>/",
        )];
        for (key, unit) in GARMENTCODE_KEYS.iter().chain(EXTRA_KEYS.iter()) {
            columns.push(ColumnSpec::new(
                key,
                T::F64,
                unit.name(),
                measurement_doc(key),
            ));
        }
        columns.push(ColumnSpec::new("yaw_deg", T::F64, "deg", "rotation about y that turned the body to face +z before measuring (0 for bodies of the bodies stage)"));
        for (name, doc) in PLANE_COLUMNS {
            columns.push(ColumnSpec::new(name, T::F64, "m", doc));
        }
        columns.push(ColumnSpec::new(
            "yaml_path",
            T::Str,
            "",
            "measurements.yaml, relative to the dataset root",
        ));
        columns.push(ColumnSpec::new(
            "landmarks_path",
            T::Str,
            "",
            "landmarks.json, relative to the dataset root",
        ));
        TableSpec {
            file: "measurements.parquet",
            columns,
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec { name: YAML_FILE, doc: "GarmentCode's body YAML: a `body:` map of its 26 keys, cm and degrees, 6 significant digits" },
            FileSpec { name: LANDMARKS_FILE, doc: "`{landmark: [x, y, z]}` in metres in the body mesh's frame, and `{landmark: method}` under `methods`" },
        ]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        // every planned body, so that a failed body's measurements wait on it, in its place,
        // rather than vanish from the list the patterns stage assigns designs from
        Ok((ctx.upstream_planned)("bodies")
            .into_iter()
            .map(|id| SamplePlan {
                inputs: vec![SampleRef {
                    stage: "bodies".into(),
                    sample: id.clone(),
                }],
                id,
                params: json!({}),
            })
            .collect())
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let body = sample
            .inputs
            .first()
            .context("measurements sample without a body")?;
        let obj = ctx.input_mesh_file(body, "body")?;
        let mesh = read_mesh_file(&obj)?;
        let m = measure_body_with(&mesh, &self.options)
            .with_context(|| format!("body {}", obj.display()))?;
        let file = obj.file_name().unwrap_or_default().to_string_lossy();
        let yaml = m.garmentcode_yaml(&format!(
            "garmentgen measurements of bodies/{}/{file} (cm, degrees)\nleg_circ: {} thigh",
            body.sample, self.params.leg_circ
        ));
        let landmarks = json!({
            "unit": "m",
            "positions": m.landmarks.iter().map(|(k, p)| (k.to_string(), json!(p))).collect::<serde_json::Map<_, _>>(),
            "methods": LANDMARK_DOCS.iter().map(|(k, d)| (k.to_string(), json!(d))).collect::<serde_json::Map<_, _>>(),
        });
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        for (k, v) in &m.values {
            row.insert(k.to_string(), Value::F64(*v));
        }
        row.insert("yaw_deg".into(), Value::F64(m.yaw_deg));
        for (name, _) in PLANE_COLUMNS {
            let key = name.trim_end_matches("_plane_y_m");
            let y = m.planes.iter().find(|(k, _)| *k == key).map(|(_, y)| *y);
            row.insert(name.to_string(), y.map(Value::F64).unwrap_or(Value::Null));
        }
        row.insert(
            "yaml_path".into(),
            Value::Str(format!("measurements/{}/{YAML_FILE}", sample.id)),
        );
        row.insert(
            "landmarks_path".into(),
            Value::Str(format!("measurements/{}/{LANDMARKS_FILE}", sample.id)),
        );
        Ok(SampleOutput {
            files: vec![
                OutputFile {
                    name: YAML_FILE.into(),
                    bytes: yaml.into_bytes(),
                },
                OutputFile {
                    name: LANDMARKS_FILE.into(),
                    bytes: serde_json::to_vec_pretty(&landmarks)?,
                },
            ],
            row,
            ..Default::default()
        })
    }
}

/// Heights of the section planes (input frame, metres).
const PLANE_COLUMNS: [(&str, &str); 6] = [
    ("waist_plane_y_m", "height of the waist section"),
    ("bust_plane_y_m", "height of the bust section"),
    ("underbust_plane_y_m", "height of the underbust section"),
    ("hips_plane_y_m", "height of the hip section"),
    ("thigh_plane_y_m", "height of the thigh sections"),
    ("neck_base_plane_y_m", "height of the neck-base section"),
];
