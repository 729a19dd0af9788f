//! The bodies stage: N bodies sampled from the statistical body model (or imported OBJ files) and
//! the mean body, each as an OBJ (metres, y up, feet on y = 0, facing +z) with its per-vertex
//! segmentation, and one row per body in bodies.parquet.

use anyhow::{bail, Context};
use garmentgen_body::import::import_body;
use garmentgen_body::intersect::{self_intersections, SelfIntersections};
use garmentgen_body::part::{garmentcode_segmentation_json, part_from_label, segmentation_json};
use garmentgen_body::sample::{
    mean_body, sample_body, SampledBody, SamplerConfig, ShapeDistribution, SELF_INTERSECTION_CELL_M,
};
use garmentgen_body::{BodyModel, BodyPart};
use garmentgen_core::artifact::hash_bytes;
use garmentgen_core::stage::{
    is_valid_sample_id, sample_seed, FileSpec, OutputFile, PlanContext, SampleContext,
    SampleOutput, SamplePlan, Stage, TableSpec,
};
use garmentgen_core::table::{ColumnSpec, ColumnType as T, Row, Value};
use garmentgen_mesh::mesh_file::{read_mesh_file, MeshFormat};
use garmentgen_mesh::obj::write_obj;
use garmentgen_mesh::ply_mesh::write_ply_mesh;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The model shipped in data/body_model (see data/body_model/README.md).
pub const EMBEDDED_MODEL: &[u8] = include_bytes!("../../../data/body_model/anny_adult_pca.ggbm");

/// The id of the mean (neutral) body.
pub const MEAN_ID: &str = "mean";

/// `[stages.bodies]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct BodiesParams {
    /// "embedded" (data/body_model/anny_adult_pca.ggbm, compiled in) or the path of a model file.
    pub model: String,
    /// "model": sample `dataset.size` bodies from the model; "import": use the OBJ files of `import`.
    pub source: String,
    /// "empirical" (Anny's calibrated phenotype distribution, kernel density) or "gaussian"
    /// (every coefficient ~ N(0, sigma²), GarmentCodeData's rule).
    pub distribution: String,
    /// Kernel width of the empirical distribution, in standard deviations per component.
    pub bandwidth: f64,
    /// Standard deviation of the Gaussian distribution, in standard deviations per component.
    pub sigma: f64,
    /// Arm angles are uniform within the model's default ± this (degrees).
    pub arm_angle_range_deg: f64,
    /// Bodies outside [min, max] height are redrawn (metres).
    pub height_range_m: [f64; 2],
    /// Draws per body before the sample fails.
    pub max_draws: u32,
    /// Bodies to import when `source = "import"`.
    pub import: Vec<ImportSpec>,
    /// A body that replaces the model's mean body.
    pub mean: Option<ImportSpec>,
    /// An imported body that passes through itself (a leg through the other, an arm through
    /// the trunk, a fold through itself): "warn" keeps it and records where in bodies.parquet
    /// (GarmentCode's own SMPL bodies cross slightly at the armpit and the groin); "reject"
    /// fails the sample. Sampled bodies are always redrawn instead.
    pub on_self_intersection: String,
    /// The body mesh's file format: binary PLY (`body.ply`, single precision: 0.12 µm at 2 m;
    /// about half the bytes) or OBJ text (`body.obj`, 7 decimals).
    pub mesh_format: MeshFormat,
}

impl Default for BodiesParams {
    fn default() -> Self {
        Self {
            model: "embedded".into(),
            source: "model".into(),
            distribution: "empirical".into(),
            bandwidth: 0.3,
            sigma: 0.7,
            arm_angle_range_deg: 15.0,
            height_range_m: [1.45, 2.05],
            max_draws: 50,
            import: Vec::new(),
            mean: None,
            on_self_intersection: "warn".into(),
            mesh_format: MeshFormat::Ply,
        }
    }
}

/// An OBJ body (metres, y up) with an optional segmentation in GarmentCode's JSON layout.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ImportSpec {
    pub obj: PathBuf,
    #[serde(default)]
    pub segmentation: Option<PathBuf>,
    /// Sample id; defaults to the OBJ file's stem.
    #[serde(default)]
    pub id: Option<String>,
}

struct ResolvedImport {
    id: String,
    obj: PathBuf,
    segmentation: Option<PathBuf>,
    content_hash: String,
}

pub struct BodiesStage {
    params: BodiesParams,
    model: BodyModel,
    model_hash: String,
    sampler: SamplerConfig,
    imports: Vec<ResolvedImport>,
    mean_import: Option<ResolvedImport>,
}

fn resolve_import(
    spec: &ImportSpec,
    field: &str,
    base_dir: &Path,
) -> anyhow::Result<ResolvedImport> {
    let obj = base_dir.join(&spec.obj);
    let mut hasher = blake3::Hasher::new();
    let bytes = std::fs::read(&obj)
        .with_context(|| format!("{field}.obj: cannot read {}", obj.display()))?;
    hasher.update(&bytes);
    let segmentation = match &spec.segmentation {
        Some(s) => {
            let p = base_dir.join(s);
            let b = std::fs::read(&p)
                .with_context(|| format!("{field}.segmentation: cannot read {}", p.display()))?;
            hasher.update(&b);
            Some(p)
        }
        None => None,
    };
    let id = match &spec.id {
        Some(id) => id.clone(),
        None => obj
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    if !is_valid_sample_id(&id) {
        bail!(
            "{field}: {id:?} is not a usable sample id (letters, digits, '-', '_', '.'); set `id`"
        );
    }
    Ok(ResolvedImport {
        id,
        obj,
        segmentation,
        content_hash: hasher.finalize().to_hex().to_string(),
    })
}

impl BodiesStage {
    /// Checks the parameters and loads the model. Relative paths resolve against `base_dir`.
    pub fn new(params: BodiesParams, base_dir: &Path) -> anyhow::Result<Self> {
        let bytes: Vec<u8> = if params.model == "embedded" {
            EMBEDDED_MODEL.to_vec()
        } else {
            let p = base_dir.join(&params.model);
            std::fs::read(&p)
                .with_context(|| format!("stages.bodies.model: cannot read {}", p.display()))?
        };
        let model = BodyModel::from_bytes(&bytes).context("stages.bodies.model")?;
        let distribution = match params.distribution.as_str() {
            "empirical" => ShapeDistribution::Empirical {
                bandwidth: params.bandwidth,
            },
            "gaussian" => ShapeDistribution::Gaussian {
                sigma: params.sigma,
            },
            other => bail!(
                "stages.bodies.distribution: {other:?}; expected \"empirical\" or \"gaussian\""
            ),
        };
        use garmentgen_core::params::check_range;
        check_range(
            "stages.bodies.bandwidth",
            params.bandwidth,
            0.0..=5.0,
            "standard deviations",
        )?;
        check_range(
            "stages.bodies.sigma",
            params.sigma,
            0.0..=5.0,
            "standard deviations",
        )?;
        check_range(
            "stages.bodies.max_draws",
            params.max_draws as f64,
            1.0..=100_000.0,
            "draws per body",
        )?;
        if !(0.0..=45.0).contains(&params.arm_angle_range_deg) {
            bail!(
                "stages.bodies.arm_angle_range_deg: {} is outside [0, 45]",
                params.arm_angle_range_deg
            );
        }
        let [lo, hi] = params.height_range_m;
        if !(lo >= 0.5 && lo < hi && hi <= 3.0) {
            bail!("stages.bodies.height_range_m: [{lo}, {hi}] is not an increasing range of heights within 0.5-3 m");
        }
        if !matches!(params.on_self_intersection.as_str(), "warn" | "reject") {
            bail!(
                "stages.bodies.on_self_intersection: {:?}; expected \"warn\" or \"reject\"",
                params.on_self_intersection
            );
        }
        if !matches!(params.source.as_str(), "model" | "import") {
            bail!(
                "stages.bodies.source: {:?}; expected \"model\" or \"import\"",
                params.source
            );
        }
        if params.source == "import" && params.import.is_empty() {
            bail!("stages.bodies.source = \"import\" but stages.bodies.import lists no bodies");
        }
        let imports = params
            .import
            .iter()
            .enumerate()
            .map(|(i, s)| resolve_import(s, &format!("stages.bodies.import[{i}]"), base_dir))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let mut seen = std::collections::HashSet::new();
        for imp in &imports {
            if imp.id == MEAN_ID || !seen.insert(imp.id.clone()) {
                bail!(
                    "stages.bodies.import: sample id {:?} is used twice (or is reserved); set `id`",
                    imp.id
                );
            }
        }
        let mean_import = params
            .mean
            .as_ref()
            .map(|m| resolve_import(m, "stages.bodies.mean", base_dir))
            .transpose()?;
        let sampler = SamplerConfig {
            distribution,
            arm_angle_range_deg: params.arm_angle_range_deg,
            height_range_m: (lo, hi),
            max_draws: params.max_draws,
        };
        Ok(Self {
            model_hash: hash_bytes(&bytes),
            params,
            model,
            sampler,
            imports,
            mean_import,
        })
    }

    pub fn model(&self) -> &BodyModel {
        &self.model
    }

    fn outputs(
        &self,
        mesh: &garmentgen_mesh::TriMesh,
        parts: &[BodyPart],
        header: Vec<String>,
        meta: serde_json::Value,
    ) -> anyhow::Result<Vec<OutputFile>> {
        let body_file = match self.params.mesh_format {
            MeshFormat::Obj => write_obj(mesh, &header).into_bytes(),
            MeshFormat::Ply => {
                let positions: Vec<[f32; 3]> =
                    mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
                let comments: Vec<&str> = header.iter().map(String::as_str).collect();
                write_ply_mesh(&positions, &mesh.faces, None, &comments)?
            }
        };
        Ok(vec![
            OutputFile {
                name: self.params.mesh_format.file_name("body"),
                bytes: body_file,
            },
            OutputFile {
                name: "segmentation.json".into(),
                bytes: serde_json::to_vec(&segmentation_json(parts))?,
            },
            OutputFile {
                name: "segmentation_ggg.json".into(),
                bytes: serde_json::to_vec(&garmentcode_segmentation_json(parts))?,
            },
            OutputFile {
                name: "meta.json".into(),
                bytes: serde_json::to_vec_pretty(&meta)?,
            },
        ])
    }

    fn run_import(&self, imp: &ResolvedImport, kind: &str) -> anyhow::Result<SampleOutput> {
        let mesh = read_mesh_file(&imp.obj)?;
        let seg: Option<BTreeMap<String, Vec<u32>>> = match &imp.segmentation {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("cannot read {}", p.display()))?;
                Some(serde_json::from_str(&text).with_context(|| {
                    format!(
                        "{}: not a segmentation {{label: [vertex, ...]}}",
                        p.display()
                    )
                })?)
            }
            None => None,
        };
        let mut body = import_body(&imp.obj.display().to_string(), mesh, seg.as_ref())?;
        // without a segmentation: the parts cut at the measurement's landmarks, else all trunk
        let geometric = match &imp.segmentation {
            Some(_) => None,
            None => Some(geometric_parts(&body.mesh)),
        };
        if let Some(Ok(parts)) = &geometric {
            body.parts = parts.clone();
        }
        let crossings = self_intersections(&body.mesh, &body.parts, SELF_INTERSECTION_CELL_M);
        if crossings.face_pairs() > 0 && self.params.on_self_intersection == "reject" {
            bail!(
                "{}: the body passes through itself ({}); stages.bodies.on_self_intersection = \
                 \"warn\" keeps it",
                imp.obj.display(),
                crossings.describe()
            );
        }
        let header = vec![
            format!(
                "garmentgen body {} imported from {}",
                imp.id,
                imp.obj.display()
            ),
            "units: metres, y up, feet on y = 0, facing +z".into(),
        ];
        let meta = json!({
            "sample_id": imp.id, "kind": kind, "source_obj": imp.obj.display().to_string(),
            "height_m": body.height_m, "floor_shift_m": body.floor_shift_m,
            "boundary_edges": body.topology.boundary_edges, "unlabelled_vertices": body.unlabelled_vertices,
        });
        let files = self.outputs(&body.mesh, &body.parts, header, meta)?;
        let mut row = base_row(&imp.id, kind, self.params.mesh_format);
        row.insert("height_m".into(), Value::F64(body.height_m));
        row.insert(
            "vertices".into(),
            Value::I64(body.mesh.positions.len() as i64),
        );
        row.insert("faces".into(), Value::I64(body.mesh.faces.len() as i64));
        row.insert(
            "closed".into(),
            Value::Bool(body.topology.is_closed_manifold()),
        );
        row.insert(
            "source_obj".into(),
            Value::Str(imp.obj.display().to_string()),
        );
        row.insert("draws".into(), Value::I64(1));
        insert_crossings(&mut row, &crossings);
        let segmentation = match (&imp.segmentation, geometric) {
            (Some(p), _) => format!("file {}", p.display()),
            (None, Some(Ok(_))) => GEOMETRIC_SEGMENTATION.to_string(),
            // said in the table, where `show bodies` and stats see it
            (None, failed) => format!(
                "none: every vertex is labelled trunk (no arm, leg or head collisions or \
                 labels): the body could not be segmented from its geometry ({}); give the \
                 import a segmentation",
                failed
                    .and_then(|g| g.err())
                    .unwrap_or_else(|| "not tried".into())
            ),
        };
        row.insert("segmentation_source".into(), Value::Str(segmentation));
        Ok(SampleOutput {
            files,
            row,
            ..Default::default()
        })
    }

    fn run_sampled(
        &self,
        id: &str,
        kind: &str,
        seed: Option<u64>,
        body: SampledBody,
    ) -> anyhow::Result<SampleOutput> {
        let header = vec![
            format!(
                "garmentgen body {id} ({kind}) from {}",
                self.model.meta.source
            ),
            "units: metres, y up, feet on y = 0, facing +z".into(),
            format!("arm_pose_angle {:.4} deg", body.arm_angle_deg),
        ];
        let meta = json!({
            "sample_id": id, "kind": kind, "seed": seed,
            "pca_weights": body.coefficients, "arm_inclination": body.arm_angle_deg,
            "arm_angle_deg": body.arm_angle_deg, "arm_angle_left_deg": body.arm_angle_left_deg,
            "arm_offset_deg": body.arm_offset_deg, "shoulder_rotation_deg": body.shoulder_rotation_deg,
            "height_m": body.height_m, "rejected_draws": body.rejected,
        });
        let files = self.outputs(&body.mesh, self.model.parts(), header, meta)?;
        let mut row = base_row(id, kind, self.params.mesh_format);
        if let Some(s) = seed {
            row.insert("seed".into(), Value::I64(s as i64));
        }
        row.insert(
            "shape_coefficients".into(),
            Value::F64List(body.coefficients.clone()),
        );
        row.insert("arm_angle_deg".into(), Value::F64(body.arm_angle_deg));
        row.insert(
            "arm_angle_left_deg".into(),
            Value::F64(body.arm_angle_left_deg),
        );
        row.insert("arm_offset_deg".into(), Value::F64(body.arm_offset_deg));
        row.insert("height_m".into(), Value::F64(body.height_m));
        row.insert(
            "vertices".into(),
            Value::I64(body.mesh.positions.len() as i64),
        );
        row.insert("faces".into(), Value::I64(body.mesh.faces.len() as i64));
        row.insert("closed".into(), Value::Bool(true));
        row.insert("draws".into(), Value::I64(body.rejected.len() as i64 + 1));
        if !body.rejected.is_empty() {
            row.insert(
                "rejected_draws".into(),
                Value::Str(body.rejected.join("; ")),
            );
        }
        // none for a sampled body (the sampler redraws those); the mean body's as found
        insert_crossings(&mut row, &body.self_intersections);
        row.insert(
            "segmentation_source".into(),
            Value::Str("model: the body model's own parts".into()),
        );
        Ok(SampleOutput {
            files,
            row,
            ..Default::default()
        })
    }
}

/// The self-intersection columns of a body's row.
fn insert_crossings(row: &mut Row, crossings: &SelfIntersections) {
    row.insert(
        "self_intersections".into(),
        Value::I64(crossings.face_pairs() as i64),
    );
    if crossings.face_pairs() > 0 {
        row.insert(
            "self_intersection_regions".into(),
            Value::Str(crossings.describe()),
        );
    }
}

fn base_row(id: &str, kind: &str, format: MeshFormat) -> Row {
    let mut row = Row::new();
    row.insert("sample_id".into(), Value::Str(id.into()));
    row.insert("kind".into(), Value::Str(kind.into()));
    row.insert(
        "mesh_path".into(),
        Value::Str(format!("bodies/{id}/{}", format.file_name("body"))),
    );
    row.insert(
        "segmentation_path".into(),
        Value::Str(format!("bodies/{id}/segmentation.json")),
    );
    row
}

impl Stage for BodiesStage {
    fn name(&self) -> &'static str {
        "bodies"
    }
    fn code_version(&self) -> &'static str {
        "bodies-2"
    }
    /// The meshes and segmentations, when every body comes from the body model (it makes them
    /// again byte for byte from the sample's seed); none when a body is imported, whose file
    /// may be gone by the time a run would need it again.
    fn rebuildable_files(&self) -> &'static [&'static str] {
        if self.params.source == "model" && self.mean_import.is_none() {
            &[
                "body.ply",
                "body.obj",
                "segmentation.json",
                "segmentation_ggg.json",
            ]
        } else {
            &[]
        }
    }
    fn inputs(&self) -> &'static [&'static str] {
        &[]
    }
    fn params(&self) -> serde_json::Value {
        // imports enter per sample (with their content hash), not here
        let mut params = json!({
            "model_hash": self.model_hash,
            "distribution": self.params.distribution,
            "bandwidth": self.params.bandwidth,
            "sigma": self.params.sigma,
            "arm_angle_range_deg": self.params.arm_angle_range_deg,
            "height_range_m": self.params.height_range_m,
            "max_draws": self.params.max_draws,
        });
        // OBJ bodies are what this stage wrote before the format could be chosen: out of the
        // hash, so that such a dataset stays up to date with `mesh_format = "obj"`
        if self.params.mesh_format != MeshFormat::Obj {
            params["mesh_format"] = json!(self.params.mesh_format);
        }
        params
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "bodies.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", T::Str, "", "body id: `mean`, a 5-digit index, or an imported body's id; its folder is bodies/<sample_id>/"),
                ColumnSpec::new("kind", T::Str, "", "`mean` (the neutral body), `sampled` (from the body model) or `imported`"),
                ColumnSpec::new("seed", T::I64, "", "the sample's own seed (derived from dataset.seed and sample_id); null for mean and imported bodies"),
                ColumnSpec::new("shape_coefficients", T::F64List, "std. dev.", "PCA shape coefficients, in standard deviations of each component; null for imported bodies"),
                ColumnSpec::new("arm_angle_deg", T::F64, "deg", "GarmentCode's arm_pose_angle on the right arm: elevation of the shoulder→wrist line below the horizontal"),
                ColumnSpec::new("arm_angle_left_deg", T::F64, "deg", "the same on the left arm (the pose is symmetric)"),
                ColumnSpec::new("arm_offset_deg", T::F64, "deg", "sampled offset from the model's default arm angle, uniform in ±arm_angle_range_deg"),
                ColumnSpec::new("height_m", T::F64, "m", "bounding-box height (feet on y = 0)"),
                ColumnSpec::new("vertices", T::I64, "", "vertex count of the body mesh"),
                ColumnSpec::new("faces", T::I64, "", "triangle count of the body mesh"),
                ColumnSpec::new("closed", T::Bool, "", "whether the mesh is a closed, consistently oriented 2-manifold"),
                ColumnSpec::new("draws", T::I64, "", "shape draws needed (draws after the first were rejected: height range, the body through itself)"),
                ColumnSpec::new("rejected_draws", T::Str, "", "why earlier draws were rejected, `; `-separated; null when none"),
                ColumnSpec::new("self_intersections", T::I64, "", "face pairs where the body passes through itself (a region through another or a fold through itself; fingers and toes not counted); 0 for every sampled body (they are redrawn)"),
                ColumnSpec::new("self_intersection_regions", T::Str, "", "where: `left_leg/right_leg: 12 face pairs at y 0.712` per pair of regions, `, `-separated (y in metres); null when none"),
                ColumnSpec::new("segmentation_source", T::Str, "", "where the body parts come from: `model`, `file <path>` (an import's segmentation), `geometric: ...` (an import without one, cut at its measurement's landmarks: docs/measurements.md), or `none: ...` (an import that could not be cut so: all trunk, and why)"),
                ColumnSpec::new("source_obj", T::Str, "", "the imported OBJ file; null for model bodies"),
                ColumnSpec::new("mesh_path", T::Str, "", "body.ply (body.obj with mesh_format = \"obj\"), relative to the dataset root"),
                ColumnSpec::new("segmentation_path", T::Str, "", "segmentation.json, relative to the dataset root"),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec { name: "body.ply", doc: "triangle mesh (`mesh_format = \"ply\"`, the default), metres, y up, feet on y = 0, facing +z, body's left = +x: binary little-endian PLY, float `x y z`, faces `vertex_indices`" },
            FileSpec { name: "body.obj", doc: "the same mesh as OBJ text (`mesh_format = \"obj\"`), 7 decimals" },
            FileSpec { name: "segmentation.json", doc: "`{part: [vertex index, ...]}` with parts trunk, head, left/right_arm, left/right_hand, left/right_leg, left/right_foot, internal (0-based indices into the body mesh's vertices)" },
            FileSpec { name: "segmentation_ggg.json", doc: "the same with GarmentCode's labels (body, left_arm, right_arm, left_leg, right_leg, face_internal), the layout of GarmentCode's ggg_body_segmentation.json" },
            FileSpec { name: "meta.json", doc: "seed, pca_weights, arm_inclination (as GarmentCodeData's NNNNN_meta.json) and the draw history" },
        ]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        let mut plans = Vec::new();
        match &self.mean_import {
            Some(imp) => plans.push(SamplePlan {
                id: MEAN_ID.into(),
                inputs: vec![],
                params: import_params("mean", imp),
            }),
            None => plans.push(SamplePlan {
                id: MEAN_ID.into(),
                inputs: vec![],
                params: json!({"kind": "mean"}),
            }),
        }
        if self.params.source == "import" {
            for imp in &self.imports {
                plans.push(SamplePlan {
                    id: imp.id.clone(),
                    inputs: vec![],
                    params: import_params("imported", imp),
                });
            }
        } else {
            for i in 0..ctx.dataset_size {
                let id = format!("{i:05}");
                let seed = sample_seed(ctx.seed, "bodies", &id);
                plans.push(SamplePlan {
                    id,
                    inputs: vec![],
                    params: json!({"kind": "sampled", "seed": seed}),
                });
            }
        }
        Ok(plans)
    }
    fn run_sample(
        &self,
        sample: &SamplePlan,
        _ctx: &SampleContext,
    ) -> anyhow::Result<SampleOutput> {
        let kind = sample.params["kind"].as_str().unwrap_or_default();
        match kind {
            "mean" => match &self.mean_import {
                Some(imp) => self.run_import(imp, "mean"),
                None => self.run_sampled(&sample.id, "mean", None, mean_body(&self.model)),
            },
            "imported" => {
                let imp = self
                    .imports
                    .iter()
                    .find(|i| i.id == sample.id)
                    .context("import vanished from the plan")?;
                self.run_import(imp, "imported")
            }
            "sampled" => {
                let seed = sample.params["seed"]
                    .as_u64()
                    .context("sampled body without seed")?;
                let body = sample_body(&self.model, &self.sampler, seed)?;
                self.run_sampled(&sample.id, "sampled", Some(seed), body)
            }
            other => bail!("unknown body kind {other:?}"),
        }
    }
}

/// The plan parameters of an import: its file and content, and for one without a segmentation
/// the method that segments it (so that a change of the method remakes those imports only).
fn import_params(kind: &str, imp: &ResolvedImport) -> serde_json::Value {
    let mut params = json!({"kind": kind, "import": imp.obj.display().to_string(), "content_hash": imp.content_hash});
    if imp.segmentation.is_none() {
        params["segmentation"] = json!(GEOMETRIC_SEGMENTATION_VERSION);
    }
    params
}

/// The version of the geometric segmentation of imports without one.
const GEOMETRIC_SEGMENTATION_VERSION: &str = "geometric-1";

/// `segmentation_source` of an import segmented from its geometry.
pub const GEOMETRIC_SEGMENTATION: &str =
    "geometric: trunk, head, arms, hands, legs and feet cut at the measurement's landmarks";

/// The body parts of a body without a segmentation, cut at its measurement's landmarks; why
/// not, where the body cannot be measured.
fn geometric_parts(mesh: &garmentgen_mesh::TriMesh) -> Result<Vec<BodyPart>, String> {
    use garmentgen_measure::segment::{segment_body, SEGMENT_NAMES};
    let labels = segment_body(mesh).map_err(|e| e.to_string())?;
    labels
        .iter()
        .map(|&k| {
            let name = SEGMENT_NAMES[k as usize];
            part_from_label(name).ok_or_else(|| format!("no body part named {name}"))
        })
        .collect()
}
