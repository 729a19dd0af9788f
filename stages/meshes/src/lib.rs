//! The meshes stage: every GarmentCode specification of the configured folders and every
//! design of the patterns stage (fitted to the neutral and to its random body) becomes a box mesh: an OBJ in centimetres with UVs, per-vertex
//! and per-face labels, the rest length of every edge, and flat drawings of the pattern.

use anyhow::{bail, Context};
use garmentgen_boxmesh::parts::{face_body_parts, vertex_body_parts, LabelledBody, BODY_PARTS};
use garmentgen_boxmesh::{box_mesh, BoxMesh, BoxMeshParams};
use garmentgen_core::artifact::hash_bytes;
use garmentgen_core::stage::{
    is_valid_sample_id, FileSpec, OutputFile, PlanContext, SampleContext, SampleOutput, SamplePlan,
    SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{
    dataframe_to_parquet, rows_to_dataframe, ColumnSpec, ColumnType as T, Row, Value,
};
use garmentgen_design::BodyParams;
use garmentgen_mesh::mesh_file::{read_mesh_file, MeshFormat};
use garmentgen_mesh::obj::write_obj_with_uvs;
use garmentgen_mesh::ply_mesh::{corner_uvs, write_ply_mesh};
use garmentgen_pattern::Specification;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// `[stages.meshes]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct MeshesParams {
    /// Target edge length (cm) along panel edges and of interior triangles.
    pub resolution_cm: f64,
    /// Smallest triangle angle the refinement aims for (degrees).
    pub min_angle_deg: f64,
    /// Resolution of pattern.png.
    pub png_px_per_cm: f64,
    /// Panels that GarmentCode places overlapping in one plane (tiers, flounces) start this
    /// far apart, the lower one outside (cm; 0: GarmentCode's placement).
    pub layer_gap_cm: f64,
    /// Folders of specification JSON files to mesh.
    pub sources: Vec<SpecSource>,
    /// The box mesh's file format, which the drapes stage keeps for the drape: binary PLY
    /// (`box_mesh.ply`, per-corner UVs; 1.4× smaller than the OBJ, the drape 3.1×) or OBJ text
    /// (`box_mesh.obj`).
    pub mesh_format: MeshFormat,
}

impl Default for MeshesParams {
    fn default() -> Self {
        Self {
            resolution_cm: 1.0,
            min_angle_deg: 25.0,
            png_px_per_cm: 3.0,
            layer_gap_cm: 2.0,
            sources: Vec::new(),
            mesh_format: MeshFormat::Ply,
        }
    }
}

/// A folder of GarmentCode specifications and the bodies they were made for.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpecSource {
    pub folder: PathBuf,
    /// How the folder holds its specifications.
    #[serde(default)]
    pub layout: SourceLayout,
    /// The body (OBJ, metres) of a `files` folder; default: the bodies stage's mean body.
    #[serde(default)]
    pub body_obj: Option<PathBuf>,
    /// The bodies' segmentation in GarmentCode's layout (`{part: [vertex, ...]}`).
    #[serde(default)]
    pub body_segmentation: Option<PathBuf>,
    /// `garmentcodedata`: the folders that hold the bodies' OBJ files, `<body_sample>.obj`
    /// (GarmentCodeData's body meshes, and GarmentCode's assets/bodies for the neutral body).
    #[serde(default)]
    pub body_meshes: Vec<PathBuf>,
    /// Prefix of the sample ids of this folder.
    #[serde(default)]
    pub id_prefix: String,
}

/// How a source folder holds its specifications.
#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SourceLayout {
    /// `*.json` files in the folder itself (`<name>_specification.json`, or
    /// GarmentCodeData's `{name, body, spec}` layout), all made for the source's body; the
    /// sample id is the file name without `_specification.json`.
    #[default]
    Files,
    /// GarmentCodeData's published layout: one folder per data point anywhere below, holding
    /// `<name>_specification.json` and `<name>_body_measurements.yaml`, whose `body_sample`
    /// names the body's OBJ (in `body_meshes`). The sample id is the data point's folder
    /// relative to the source folder, with `.` for `/` (`default_body.data.rand_0XB7NZQ2LJ`).
    Garmentcodedata,
}

/// The body a data point of a `garmentcodedata` source was made for.
#[derive(Clone, Debug)]
struct DataPointBody {
    obj: PathBuf,
    hash: String,
}

struct SpecFile {
    id: String,
    path: PathBuf,
    hash: String,
    source: usize,
    /// `garmentcodedata` sources: the data point's own body, or why it has none (the sample
    /// fails with that reason; the others go on).
    body: Option<Result<DataPointBody, String>>,
}

pub struct MeshesStage {
    params: MeshesParams,
    files: Vec<SpecFile>,
    /// Per `files` source with a body_obj: the OBJ and the content hash of it and the
    /// segmentation.
    bodies: Vec<Option<(PathBuf, String)>>,
    /// Per source: its body segmentation file and its content hash.
    segmentations: Vec<Option<(PathBuf, String)>>,
}

impl MeshesStage {
    /// Resolves the source folders against `base` (the folder of pipeline.toml) and lists their
    /// specifications.
    pub fn new(params: MeshesParams, base: &Path) -> anyhow::Result<Self> {
        if !(params.resolution_cm > 0.05 && params.resolution_cm <= 20.0) {
            bail!(
                "stages.meshes.resolution_cm: {} cm is outside 0.05-20",
                params.resolution_cm
            );
        }
        garmentgen_core::params::check_positive(
            "stages.meshes.png_px_per_cm",
            params.png_px_per_cm,
            50.0,
            "pixels per cm of pattern",
        )?;
        if !(5.0..=33.0).contains(&params.min_angle_deg) {
            bail!("stages.meshes.min_angle_deg: {} is outside 5-33 degrees (Delaunay refinement cannot promise more)", params.min_angle_deg);
        }
        if !(0.0..=10.0).contains(&params.layer_gap_cm) {
            bail!(
                "stages.meshes.layer_gap_cm: {} cm is outside 0-10",
                params.layer_gap_cm
            );
        }
        let mut files = Vec::new();
        let mut bodies = Vec::new();
        let mut seen: HashMap<String, PathBuf> = HashMap::new();
        let mut body_hashes: HashMap<PathBuf, String> = HashMap::new();
        let mut segmentations = Vec::new();
        for (si, src) in params.sources.iter().enumerate() {
            let folder = base.join(&src.folder);
            let segmentation = match &src.body_segmentation {
                Some(s) => {
                    let s = base.join(s);
                    let bytes = std::fs::read(&s).with_context(|| {
                        format!(
                            "stages.meshes.sources[{si}].body_segmentation: {}",
                            s.display()
                        )
                    })?;
                    Some((s, bytes))
                }
                None => None,
            };
            let listed = match src.layout {
                SourceLayout::Files => list_files(&folder, si)?,
                SourceLayout::Garmentcodedata => {
                    if src.body_obj.is_some() {
                        bail!("stages.meshes.sources[{si}]: body_obj is for a `files` folder; a garmentcodedata folder finds each body by its body_sample in body_meshes");
                    }
                    if src.body_meshes.is_empty() {
                        bail!("stages.meshes.sources[{si}].body_meshes: a garmentcodedata folder needs the folders of its bodies' OBJ files");
                    }
                    let meshes: Vec<PathBuf> =
                        src.body_meshes.iter().map(|m| base.join(m)).collect();
                    list_garmentcodedata(&folder, si, &meshes, &mut body_hashes)?
                }
            };
            for (name, path, body) in listed {
                let id = format!("{}{name}", src.id_prefix);
                if !is_valid_sample_id(&id) {
                    bail!(
                        "{}: {id:?} is not a usable sample id (letters, digits, - _ .)",
                        path.display()
                    );
                }
                if let Some(other) = seen.insert(id.clone(), path.clone()) {
                    bail!(
                        "{} and {} both give sample id {id:?}; set id_prefix on one source",
                        other.display(),
                        path.display()
                    );
                }
                let bytes = std::fs::read(&path).with_context(|| path.display().to_string())?;
                files.push(SpecFile {
                    id,
                    hash: hash_bytes(&bytes),
                    path,
                    source: si,
                    body,
                });
            }
            // a `files` source's body: its hash covers the OBJ and the segmentation
            let body = match &src.body_obj {
                Some(obj) => {
                    let obj = base.join(obj);
                    let mut h = std::fs::read(&obj).with_context(|| {
                        format!("stages.meshes.sources[{si}].body_obj: {}", obj.display())
                    })?;
                    if let Some((_, bytes)) = &segmentation {
                        h.extend(bytes);
                    }
                    Some((obj, hash_bytes(&h)))
                }
                None => None,
            };
            bodies.push(body);
            segmentations.push(segmentation.map(|(path, bytes)| (path, hash_bytes(&bytes))));
        }
        Ok(Self {
            params,
            files,
            bodies,
            segmentations,
        })
    }
}

impl MeshesStage {
    /// The body OBJ a specification of a source was made for: its data point's own, else its
    /// source's; none for the bodies stage's mean body.
    fn body_obj<'a>(&'a self, f: &'a SpecFile) -> Option<&'a Path> {
        match (&f.body, &self.bodies[f.source]) {
            (Some(Ok(own)), _) => Some(&own.obj),
            (_, Some((obj, _))) => Some(obj),
            _ => None,
        }
    }
}

/// A source's specifications, sorted: (sample name, path, and for a `garmentcodedata` source
/// the data point's own body).
type Listed = Vec<(String, PathBuf, Option<Result<DataPointBody, String>>)>;

fn list_files(folder: &Path, si: usize) -> anyhow::Result<Listed> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(folder)
        .with_context(|| format!("stages.meshes.sources[{si}].folder: {}", folder.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    Ok(paths
        .into_iter()
        .map(|path| {
            let stem = path.file_stem().unwrap_or_default().to_string_lossy();
            let name = stem.trim_end_matches("_specification").to_string();
            (name, path, None)
        })
        .collect())
}

/// A `garmentcodedata` folder's data points, searched recursively: (the data point's folder
/// relative to `folder` with `.` for `/`, its specification, its body), sorted.
fn list_garmentcodedata(
    folder: &Path,
    si: usize,
    body_meshes: &[PathBuf],
    body_hashes: &mut HashMap<PathBuf, String>,
) -> anyhow::Result<Listed> {
    let mut specs = Vec::new();
    let mut stack = vec![folder.to_path_buf()];
    // a folder reached twice (through a link) is searched once
    let mut searched = std::collections::HashSet::new();
    while let Some(dir) = stack.pop() {
        let canonical = std::fs::canonicalize(&dir).with_context(|| dir.display().to_string())?;
        if !searched.insert(canonical) {
            continue;
        }
        let entries = std::fs::read_dir(&dir)
            .with_context(|| format!("stages.meshes.sources[{si}].folder: {}", dir.display()))?;
        for entry in entries {
            let path = entry.with_context(|| dir.display().to_string())?.path();
            if path.is_dir() {
                stack.push(path);
            } else if path
                .file_name()
                .is_some_and(|n| n.to_string_lossy().ends_with("_specification.json"))
            {
                specs.push(path);
            }
        }
    }
    specs.sort();
    let mut listed = Vec::new();
    for spec in specs {
        let dir = spec.parent().unwrap_or(folder);
        let relative: Vec<String> = dir
            .strip_prefix(folder)
            .unwrap_or(dir)
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        let name = if relative.is_empty() {
            let stem = spec.file_stem().unwrap_or_default().to_string_lossy();
            stem.trim_end_matches("_specification").to_string()
        } else {
            relative.join(".")
        };
        let body = data_point_body(dir, body_meshes, body_hashes);
        listed.push((name, spec, Some(body)));
    }
    if listed.is_empty() {
        bail!(
            "stages.meshes.sources[{si}].folder: {}: no *_specification.json below it (layout garmentcodedata)",
            folder.display()
        );
    }
    Ok(listed)
}

/// The body OBJ a GarmentCodeData data point was made for: the `body_sample` of its
/// `*body_measurements.yaml`, found as `<body_sample>.obj` in the first of `body_meshes` that
/// has it.
fn data_point_body(
    dir: &Path,
    body_meshes: &[PathBuf],
    body_hashes: &mut HashMap<PathBuf, String>,
) -> Result<DataPointBody, String> {
    let mut yamls: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().ends_with("body_measurements.yaml"))
        })
        .collect();
    yamls.sort();
    let yaml = match yamls.as_slice() {
        [one] => one,
        [] => {
            return Err(format!(
                "{}: no *body_measurements.yaml beside the specification, so its body is unknown",
                dir.display()
            ))
        }
        _ => {
            return Err(format!(
                "{}: {} *body_measurements.yaml files; a data point has one",
                dir.display(),
                yamls.len()
            ))
        }
    };
    let text = std::fs::read_to_string(yaml).map_err(|e| format!("{}: {e}", yaml.display()))?;
    let body =
        BodyParams::from_yaml(&text, &yaml.display().to_string()).map_err(|e| e.to_string())?;
    let sample = body.extra("body_sample").ok_or_else(|| {
        format!(
            "{}: no body_sample naming the body mesh the data point was made for",
            yaml.display()
        )
    })?;
    for folder in body_meshes {
        let obj = folder.join(format!("{sample}.obj"));
        if obj.is_file() {
            let hash = match body_hashes.get(&obj) {
                Some(h) => h.clone(),
                None => {
                    let bytes =
                        std::fs::read(&obj).map_err(|e| format!("{}: {e}", obj.display()))?;
                    let h = hash_bytes(&bytes);
                    body_hashes.insert(obj.clone(), h.clone());
                    h
                }
            };
            return Ok(DataPointBody { obj, hash });
        }
    }
    Err(format!(
        "{}: body_sample {sample:?}: no {sample}.obj in {}",
        yaml.display(),
        body_meshes
            .iter()
            .map(|m| m.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

fn load_body(obj: &Path, seg: Option<&Path>) -> anyhow::Result<LabelledBody> {
    let mesh = read_mesh_file(obj)?;
    // the bodies stage's checks: a body in millimetres must not size the grids below
    garmentgen_body::import::check_body_units(&obj.display().to_string(), &mesh)?;
    match seg {
        Some(seg) => {
            let text = std::fs::read_to_string(seg).with_context(|| seg.display().to_string())?;
            LabelledBody::from_segmentation_json(&mesh.positions, &text)
                .map_err(|e| anyhow::anyhow!("{}: {e}", seg.display()))
        }
        None => Ok(LabelledBody::from_segmentation(
            &mesh.positions,
            std::iter::empty(),
        )),
    }
}

/// Attachment labels counted in the table.
const ATTACHMENT_LABELS: [&str; 4] = [
    "lower_interface",
    "left_collar",
    "right_collar",
    "strapless_top",
];

fn parquet(columns: &[ColumnSpec], rows: &[Row]) -> anyhow::Result<Vec<u8>> {
    let mut df = rows_to_dataframe(columns, rows)?;
    Ok(dataframe_to_parquet(&mut df)?)
}

const VERTEX_COLUMNS: fn() -> Vec<ColumnSpec> = || {
    vec![
        ColumnSpec::new("vertex", T::I64, "", "0-based index into the box mesh's vertices"),
        ColumnSpec::new("panel", T::Str, "", "the panel the vertex lies on (a seam vertex: the first of its panels in panel order)"),
        ColumnSpec::new("on_seam", T::Bool, "", "whether the vertex joins panels along a stitch"),
        ColumnSpec::new("body_part", T::Str, "", "body, left_arm, right_arm, left_leg, right_leg: from the panel's label, else the nearest body vertex"),
        ColumnSpec::new("labels", T::Str, "", "edge labels the vertex carries (lower_interface, left_collar, right_collar, strapless_top, left/right_armhole), comma-separated; null when none"),
    ]
};

const FACE_COLUMNS: fn() -> Vec<ColumnSpec> = || {
    vec![
        ColumnSpec::new(
            "face",
            T::I64,
            "",
            "0-based index into the box mesh's faces",
        ),
        ColumnSpec::new("panel", T::Str, "", "the panel the triangle belongs to"),
        ColumnSpec::new(
            "body_part",
            T::Str,
            "",
            "the body part most of its vertices have",
        ),
    ]
};

const EDGE_COLUMNS: fn() -> Vec<ColumnSpec> = || {
    vec![
        ColumnSpec::new("v0", T::I64, "", "smaller vertex index"),
        ColumnSpec::new("v1", T::I64, "", "larger vertex index"),
        ColumnSpec::new("rest_length_cm", T::F64, "cm", "length in the flat pattern (an edge sewn from two panels: the shorter, within its faces' triangle inequality)"),
    ]
};

/// A sample's specification: its text, where it is (for messages and the table), and where its
/// body is.
struct SampleSpec<'a> {
    text: String,
    spec_path: String,
    body: BodySource<'a>,
}

/// The body a specification was fitted to: a body of the dataset's bodies stage (a design of
/// the patterns stage), or the body of a source folder's file.
enum BodySource<'a> {
    InDataset(String),
    OfFile(&'a SpecFile),
}

/// The body a garment is labelled against: its mesh with segmentation, its name in the table
/// and its body.json.
struct GarmentBody {
    mesh: LabelledBody,
    name: String,
    json: serde_json::Value,
}

impl MeshesStage {
    /// The specification of `sample` and the body it was fitted to: a design of the patterns
    /// stage, or a file of a source folder.
    fn specification_of<'a>(
        &'a self,
        sample: &SamplePlan,
        ctx: &SampleContext,
    ) -> anyhow::Result<SampleSpec<'a>> {
        if let Some(design) = sample.params.get("patterns") {
            let design = design.as_str().context("patterns")?;
            let tag = sample.params["tag"].as_str().context("tag")?;
            let input = SampleRef {
                stage: "patterns".into(),
                sample: design.into(),
            };
            let path = ctx.input_file(&input, &format!("specification_{tag}.json"));
            let bodies_path = ctx.input_file(&input, "bodies.json");
            let bodies: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(&bodies_path)
                    .with_context(|| bodies_path.display().to_string())?,
            )
            .with_context(|| bodies_path.display().to_string())?;
            let body = bodies[tag]
                .as_str()
                .with_context(|| format!("{}: no body for {tag}", bodies_path.display()))?
                .to_string();
            let text =
                std::fs::read_to_string(&path).with_context(|| path.display().to_string())?;
            Ok(SampleSpec {
                text,
                spec_path: format!("patterns/{design}/specification_{tag}.json"),
                body: BodySource::InDataset(body),
            })
        } else {
            let f = self
                .files
                .iter()
                .find(|f| f.id == sample.id)
                .context("specification vanished from the plan")?;
            let text =
                std::fs::read_to_string(&f.path).with_context(|| f.path.display().to_string())?;
            if let Some(Err(why)) = &f.body {
                bail!("{}: {why}", f.path.display());
            }
            Ok(SampleSpec {
                text,
                spec_path: f.path.display().to_string(),
                body: BodySource::OfFile(f),
            })
        }
    }

    /// The body of `source`: the dataset's body of that id, or a source file's own or its
    /// folder's body (the dataset's mean body when it has none).
    fn garment_body(&self, ctx: &SampleContext, source: BodySource) -> anyhow::Result<GarmentBody> {
        let in_dataset = |id: &str| -> anyhow::Result<GarmentBody> {
            let body_ref = SampleRef {
                stage: "bodies".into(),
                sample: id.into(),
            };
            let obj = ctx.input_mesh_file(&body_ref, "body")?;
            let file = obj.file_name().unwrap_or_default().to_string_lossy();
            let seg = ctx
                .root
                .join("bodies")
                .join(id)
                .join("segmentation_ggg.json");
            Ok(GarmentBody {
                mesh: load_body(&obj, Some(&seg))?,
                name: format!("bodies/{id}"),
                json: json!({"obj": format!("bodies/{id}/{file}"), "segmentation": format!("bodies/{id}/segmentation_ggg.json"), "in_dataset": true}),
            })
        };
        match source {
            BodySource::InDataset(id) => in_dataset(&id),
            BodySource::OfFile(f) => match self.body_obj(f) {
                Some(obj) => {
                    let seg = self.segmentations[f.source].as_ref().map(|(p, _)| p);
                    Ok(GarmentBody {
                        mesh: load_body(obj, seg.map(PathBuf::as_path))?,
                        name: obj.display().to_string(),
                        json: json!({"obj": obj.display().to_string(), "segmentation": seg.map(|s| s.display().to_string()), "in_dataset": false}),
                    })
                }
                None => in_dataset("mean"),
            },
        }
    }
}

/// The rows of vertices.parquet (panel, seam, body part, labels) and faces.parquet (panel,
/// body part) of a box mesh labelled against `body`.
fn vertex_and_face_rows(mesh: &BoxMesh, body: &LabelledBody) -> (Vec<Row>, Vec<Row>) {
    let vparts = vertex_body_parts(mesh, Some(body));
    let fparts = face_body_parts(mesh, &vparts);
    let mut vertex_labels: Vec<Vec<&str>> = vec![Vec::new(); mesh.positions.len()];
    for (label, ids) in &mesh.labels {
        for &v in ids {
            vertex_labels[v as usize].push(label);
        }
    }
    let names: Vec<&str> = mesh.panels.iter().map(|p| p.name.as_str()).collect();
    let vrows: Vec<Row> = (0..mesh.positions.len())
        .map(|v| {
            let mut r = Row::new();
            r.insert("vertex".into(), Value::I64(v as i64));
            r.insert(
                "panel".into(),
                Value::Str(names[mesh.vertex_panel[v] as usize].to_string()),
            );
            r.insert("on_seam".into(), Value::Bool(mesh.vertex_on_seam[v]));
            r.insert(
                "body_part".into(),
                Value::Str(BODY_PARTS[vparts[v] as usize].to_string()),
            );
            r.insert(
                "labels".into(),
                if vertex_labels[v].is_empty() {
                    Value::Null
                } else {
                    Value::Str(vertex_labels[v].join(","))
                },
            );
            r
        })
        .collect();
    let frows: Vec<Row> = (0..mesh.faces.len())
        .map(|i| {
            let mut r = Row::new();
            r.insert("face".into(), Value::I64(i as i64));
            r.insert(
                "panel".into(),
                Value::Str(names[mesh.face_panel[i] as usize].to_string()),
            );
            r.insert(
                "body_part".into(),
                Value::Str(BODY_PARTS[fparts[i] as usize].to_string()),
            );
            r
        })
        .collect();
    (vrows, frows)
}

/// The box mesh's file, `box_mesh.ply` or `box_mesh.obj`, with `header` as its comments: the
/// positions (cm), the faces and each face corner's UV.
fn box_mesh_file(
    mesh: &BoxMesh,
    format: MeshFormat,
    header: &[String],
) -> anyhow::Result<OutputFile> {
    let bytes = match format {
        MeshFormat::Obj => write_obj_with_uvs(
            &mesh.positions,
            &mesh.uvs,
            &mesh.faces,
            &mesh.face_uvs,
            header,
        )
        .into_bytes(),
        MeshFormat::Ply => {
            let positions: Vec<[f32; 3]> =
                mesh.positions.iter().map(|p| p.map(|c| c as f32)).collect();
            let corners = corner_uvs(&mesh.uvs, &mesh.face_uvs);
            let comments: Vec<&str> = header.iter().map(String::as_str).collect();
            write_ply_mesh(&positions, &mesh.faces, Some(&corners), &comments)?
        }
    };
    Ok(OutputFile {
        name: format.file_name("box_mesh"),
        bytes,
    })
}

/// The rows of edges.parquet: every edge with its rest length.
fn edge_rows(mesh: &BoxMesh) -> Vec<Row> {
    mesh.rest_lengths
        .iter()
        .map(|&(a, b, l)| {
            let mut r = Row::new();
            r.insert("v0".into(), Value::I64(a as i64));
            r.insert("v1".into(), Value::I64(b as i64));
            r.insert("rest_length_cm".into(), Value::F64(l));
            r
        })
        .collect()
}

/// The meshes.parquet row of a box mesh (written as `mesh_file`): its counts and topology,
/// panels, labels and the parameters it was made with.
fn mesh_row(
    sample_id: &str,
    spec_path: &str,
    body_name: String,
    mesh: &BoxMesh,
    params: &BoxMeshParams,
    mesh_file: &str,
) -> Row {
    let names: Vec<&str> = mesh.panels.iter().map(|p| p.name.as_str()).collect();
    let topo = garmentgen_mesh::TriMesh::new(mesh.positions.clone(), mesh.faces.clone()).topology();
    let (edges, open, non_manifold) = (topo.edges, topo.boundary_edges, topo.non_manifold_edges);
    let label_count = |l: &str| {
        mesh.labels
            .iter()
            .find(|(k, _)| k == l)
            .map_or(0, |(_, v)| v.len()) as i64
    };
    let mut row = Row::new();
    row.insert("sample_id".into(), Value::Str(sample_id.to_string()));
    row.insert("spec_file".into(), Value::Str(spec_path.to_string()));
    row.insert("body".into(), Value::Str(body_name));
    row.insert("vertices".into(), Value::I64(mesh.positions.len() as i64));
    row.insert("edges".into(), Value::I64(edges as i64));
    row.insert("faces".into(), Value::I64(mesh.faces.len() as i64));
    row.insert("open_edges".into(), Value::I64(open as i64));
    row.insert("non_manifold_edges".into(), Value::I64(non_manifold as i64));
    row.insert("components".into(), Value::I64(topo.components as i64));
    row.insert("panels".into(), Value::I64(names.len() as i64));
    row.insert("panel_names".into(), Value::Str(names.join(",")));
    row.insert(
        "panel_areas_cm2".into(),
        Value::F64List(mesh.panels.iter().map(|p| p.flat_area).collect()),
    );
    row.insert(
        "panel_mesh_areas_cm2".into(),
        Value::F64List(mesh.panels.iter().map(|p| p.mesh_area).collect()),
    );
    row.insert(
        "layered_panels".into(),
        Value::Str(
            mesh.layered
                .iter()
                .map(|o| format!("{}>{}", names[o.upper], names[o.lower]))
                .collect::<Vec<_>>()
                .join(","),
        ),
    );
    row.insert(
        "min_angle_deg".into(),
        Value::F64(
            mesh.panels
                .iter()
                .map(|p| p.min_angle_deg)
                .fold(180.0, f64::min),
        ),
    );
    for l in ATTACHMENT_LABELS {
        row.insert(format!("{l}_vertices"), Value::I64(label_count(l)));
    }
    row.insert(
        "mesh_path".into(),
        Value::Str(format!("meshes/{sample_id}/{mesh_file}")),
    );
    row.insert("resolution_cm".into(), Value::F64(params.resolution_cm));
    row.insert(
        "target_min_angle_deg".into(),
        Value::F64(params.min_angle_deg),
    );
    row.insert("layer_gap_cm".into(), Value::F64(params.layer_gap_cm));
    row
}

impl Stage for MeshesStage {
    fn name(&self) -> &'static str {
        "meshes"
    }
    fn code_version(&self) -> &'static str {
        "meshes-4"
    }
    /// The box mesh and its edge table: made again from the specification, byte for byte.
    fn rebuildable_files(&self) -> &'static [&'static str] {
        &["box_mesh.ply", "box_mesh.obj", "edges.parquet"]
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["bodies", "patterns"]
    }
    fn params(&self) -> serde_json::Value {
        let mut params = json!({
            "resolution_cm": self.params.resolution_cm,
            "min_angle_deg": self.params.min_angle_deg,
            "png_px_per_cm": self.params.png_px_per_cm,
            "layer_gap_cm": self.params.layer_gap_cm,
        });
        // OBJ box meshes are what this stage wrote before the format could be chosen: out of the
        // hash, so that such a dataset stays up to date with `mesh_format = "obj"`
        if self.params.mesh_format != MeshFormat::Obj {
            params["mesh_format"] = json!(self.params.mesh_format);
        }
        params
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "meshes.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", T::Str, "", "garment id: the source's id_prefix and the spec file's name without _specification.json (a garmentcodedata source: its data point's folder, . for /)"),
                ColumnSpec::new("spec_file", T::Str, "", "the specification the mesh was made from"),
                ColumnSpec::new("body", T::Str, "", "the body the pattern was made for: an OBJ file, or bodies/mean"),
                ColumnSpec::new("vertices", T::I64, "", "vertex count of the box mesh"),
                ColumnSpec::new("edges", T::I64, "", "edge count"),
                ColumnSpec::new("faces", T::I64, "", "triangle count"),
                ColumnSpec::new("open_edges", T::I64, "", "edges with one triangle: the unstitched pattern edges (hems, necklines, cuffs)"),
                ColumnSpec::new("non_manifold_edges", T::I64, "", "edges with more than two triangles (0 for a valid pattern)"),
                ColumnSpec::new("components", T::I64, "", "connected pieces of the joined mesh (1 for a garment sewn together)"),
                ColumnSpec::new("panels", T::I64, "", "panel count"),
                ColumnSpec::new("panel_names", T::Str, "", "panels in panel order (the order of vertices, faces and UV islands), comma-separated"),
                ColumnSpec::new("panel_areas_cm2", T::F64List, "cm²", "area of every panel enclosed by its exact edge curves, in panel order"),
                ColumnSpec::new("panel_mesh_areas_cm2", T::F64List, "cm²", "area of every panel's triangles in the flat pattern"),
                ColumnSpec::new("layered_panels", T::Str, "", "panels moved out of the plane of a panel they overlapped, as upper>lower (layer_gap_cm), comma-separated"),
                ColumnSpec::new("min_angle_deg", T::F64, "deg", "smallest triangle angle (small only at sharp corners of the outline)"),
                ColumnSpec::new("lower_interface_vertices", T::I64, "", "vertices labelled lower_interface (attached at the waist in simulation)"),
                ColumnSpec::new("left_collar_vertices", T::I64, "", "vertices labelled left_collar"),
                ColumnSpec::new("right_collar_vertices", T::I64, "", "vertices labelled right_collar"),
                ColumnSpec::new("strapless_top_vertices", T::I64, "", "vertices labelled strapless_top"),
                ColumnSpec::new("mesh_path", T::Str, "", "box_mesh.ply (or box_mesh.obj: mesh_format), relative to the dataset root"),
                ColumnSpec::new("resolution_cm", T::F64, "cm", "the edge length the mesh was made at (stages.meshes.resolution_cm)"),
                ColumnSpec::new("target_min_angle_deg", T::F64, "deg", "the smallest angle the refinement aimed for (stages.meshes.min_angle_deg)"),
                ColumnSpec::new("layer_gap_cm", T::F64, "cm", "the gap between layered panels (stages.meshes.layer_gap_cm)"),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec { name: "box_mesh.ply", doc: "the box mesh (`mesh_format = \"ply\"`, the default), centimetres, y up: binary little-endian PLY, float `x y z`, seam vertices first, then each panel's own in panel order; faces `vertex_indices` with each corner's UV in `texcoord` (UV islands per panel in [0,1]²; a seam vertex keeps one vertex and a UV per side)" },
            FileSpec { name: "box_mesh.obj", doc: "the box mesh as OBJ text instead (`mesh_format = \"obj\"`): the same vertices and faces; one `vt` per panel-local vertex, faces `f v/vt`" },
            FileSpec { name: "vertices.parquet", doc: "per vertex: panel, on_seam, body_part, labels" },
            FileSpec { name: "faces.parquet", doc: "per triangle: panel, body_part" },
            FileSpec { name: "edges.parquet", doc: "every edge (v0 < v1) with its rest length in the flat pattern (cm)" },
            FileSpec { name: "specification.json", doc: "the specification as read (GarmentCode's format)" },
            FileSpec { name: "body.json", doc: "the body the pattern was made for: `obj` and `segmentation` paths (`in_dataset`: relative to the dataset root)" },
            FileSpec { name: "pattern.svg", doc: "the flat pattern: panels with names and labels, stitches marked s<i> on both edges" },
            FileSpec { name: "pattern.png", doc: "the flat pattern as an image (png_px_per_cm), without text" },
        ]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        let bodies = (ctx.upstream_samples)("bodies");
        let mut plans = Vec::new();
        for f in &self.files {
            let (inputs, body) = match (&f.body, &self.bodies[f.source]) {
                (Some(Ok(own)), _) => (
                    vec![],
                    json!({"obj": own.obj.display().to_string(), "hash": own.hash,
                           "segmentation_hash": self.segmentations[f.source].as_ref().map(|(_, h)| h)}),
                ),
                (Some(Err(why)), _) => (vec![], json!({ "unknown": why })),
                (None, body) => match body {
                    Some((obj, hash)) => (
                        vec![],
                        json!({"obj": obj.display().to_string(), "hash": hash}),
                    ),
                    None if bodies.iter().any(|b| b == "mean") => (
                        vec![SampleRef {
                            stage: "bodies".into(),
                            sample: "mean".into(),
                        }],
                        json!("bodies/mean"),
                    ),
                    None => continue, // waits for the mean body
                },
            };
            plans.push(SamplePlan {
                id: f.id.clone(),
                inputs,
                params: json!({"spec": f.path.display().to_string(), "spec_hash": f.hash, "body": body}),
            });
        }
        // every design of the patterns stage, fitted to the neutral and to its random body
        for design in (ctx.upstream_samples)("patterns") {
            for tag in ["mean", "random"] {
                plans.push(SamplePlan {
                    id: format!("{design}_{tag}"),
                    inputs: vec![SampleRef {
                        stage: "patterns".into(),
                        sample: design.clone(),
                    }],
                    params: json!({"patterns": design, "tag": tag}),
                });
            }
        }
        Ok(plans)
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let params = BoxMeshParams {
            resolution_cm: self.params.resolution_cm,
            min_angle_deg: self.params.min_angle_deg,
            refine: true,
            layer_gap_cm: self.params.layer_gap_cm,
        };
        let source = self.specification_of(sample, ctx)?;
        let spec_path = &source.spec_path;
        let spec = Specification::from_json(&source.text)
            .with_context(|| format!("{spec_path}: not a GarmentCode specification"))?;
        let mesh = box_mesh(&spec, &params).with_context(|| spec_path.clone())?;
        ctx.check_cancelled()?;
        let body = self.garment_body(ctx, source.body)?;
        let names: Vec<&str> = mesh.panels.iter().map(|p| p.name.as_str()).collect();
        let header = vec![
            format!("garmentgen box mesh of {spec_path} (cm, y up)"),
            format!("{} panels: {}", names.len(), names.join(", ")),
        ];
        let box_mesh_file = box_mesh_file(&mesh, self.params.mesh_format, &header)?;
        let (vrows, frows) = vertex_and_face_rows(&mesh, &body.mesh);
        let row = mesh_row(
            &sample.id,
            spec_path,
            body.name,
            &mesh,
            &params,
            &box_mesh_file.name,
        );
        let svg = garmentgen_pattern::draw::svg(&spec)?;
        let png = garmentgen_pattern::draw::png(&spec, self.params.png_px_per_cm)?;
        Ok(SampleOutput {
            files: vec![
                box_mesh_file,
                OutputFile {
                    name: "vertices.parquet".into(),
                    bytes: parquet(&VERTEX_COLUMNS(), &vrows)?,
                },
                OutputFile {
                    name: "faces.parquet".into(),
                    bytes: parquet(&FACE_COLUMNS(), &frows)?,
                },
                OutputFile {
                    name: "edges.parquet".into(),
                    bytes: parquet(&EDGE_COLUMNS(), &edge_rows(&mesh))?,
                },
                OutputFile {
                    name: "specification.json".into(),
                    bytes: spec.to_json().into_bytes(),
                },
                OutputFile {
                    name: "body.json".into(),
                    bytes: serde_json::to_vec_pretty(&body.json)?,
                },
                OutputFile {
                    name: "pattern.svg".into(),
                    bytes: svg.into_bytes(),
                },
                OutputFile {
                    name: "pattern.png".into(),
                    bytes: png,
                },
            ],
            row,
            ..Default::default()
        })
    }
}
