//! The garmentcodedata stage: every accepted data point (qc) placed in GarmentCodeData's folder
//! layout (the files it holds unchanged as hard links where the file system allows, else as
//! copies), `garmentcodedata/<default_body|random_body>/<name>/<name>_<file>`, so that code
//! written for GarmentCodeData reads ours; its table, `garmentcodedata/index.parquet`, is the
//! dataset index: one row per accepted data point, rejected ones left out (they stay in the
//! stage folders upstream).
//!
//! A garment of the patterns stage, `<design>_mean` or `<design>_random`, goes to `default_body/`
//! or `random_body/` under its design's name, as GarmentCodeData files one design under both
//! bodies; a garment from a specification folder goes to `custom_body/<garment>/`.

use anyhow::{bail, Context};
use garmentgen_core::stage::{
    FileSpec, LinkedFile, OutputFile, PlanContext, SampleContext, SampleOutput, SamplePlan,
    SampleRef, Stage, TableSpec, FILES_LINKED_COLUMN,
};
use garmentgen_core::table::{
    bool_column, read_parquet, str_column, ColumnSpec, ColumnType as T, Row, Value,
};
use garmentgen_mesh::mesh_file::{read_textured_mesh_file, TexturedMesh};
use garmentgen_render::panel_colours;
use garmentgen_render::texture::uv_texture;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::{BTreeMap, BTreeSet};

/// Where a garment goes: (body folder, element name, design id when it is a sampled design).
pub fn placement(garment: &str) -> (&'static str, &str, Option<&str>) {
    if let Some(design) = garment.strip_suffix("_mean") {
        ("default_body", design, Some(design))
    } else if let Some(design) = garment.strip_suffix("_random") {
        ("random_body", design, Some(design))
    } else {
        ("custom_body", garment, None)
    }
}

/// GarmentCodeData's `<name>_sim_segmentation.txt`: one line per vertex, its panel, or
/// `stitch` for a vertex on a seam (GarmentCodeData writes its stitch ids there, `stitch_<k>`,
/// which readers map to the class `stitch`).
pub fn segmentation_txt(panels: &[Option<String>], on_seam: &[Option<bool>]) -> String {
    let mut s = String::with_capacity(12 * panels.len());
    for (p, seam) in panels.iter().zip(on_seam) {
        if *seam == Some(true) {
            s += "stitch";
        } else {
            s += p.as_deref().unwrap_or("none");
        }
        s.push('\n');
    }
    s
}

/// GarmentCodeData's `<name>_vertex_labels.yaml`: each label and its vertex ids (0-based).
pub fn vertex_labels_yaml(labels: &[Option<String>]) -> String {
    let mut by: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, l) in labels.iter().enumerate() {
        for label in l
            .iter()
            .flat_map(|l| l.split(','))
            .filter(|l| !l.is_empty())
        {
            by.entry(label).or_default().push(i);
        }
    }
    let mut s = String::new();
    for (label, ids) in by {
        let list: Vec<String> = ids.iter().map(usize::to_string).collect();
        s += &format!("{label}: [{}]\n", list.join(", "));
    }
    if s.is_empty() {
        s = "{}\n".into();
    }
    s
}

/// `[stages.garmentcodedata]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GarmentCodeDataParams {
    /// Resolution of `<name>_texture.png` (pixels per cm of pattern; GarmentCodeData: 15, at
    /// dpi 1500); the image is square, its side at most 8192 px.
    pub texture_px_per_cm: f64,
}

impl Default for GarmentCodeDataParams {
    fn default() -> Self {
        Self {
            texture_px_per_cm: 5.0,
        }
    }
}

/// The largest texture side (px).
pub const MAX_TEXTURE_PX: u32 = 8192;

pub struct GarmentCodeDataStage {
    params: GarmentCodeDataParams,
}

impl GarmentCodeDataStage {
    pub fn new(params: GarmentCodeDataParams) -> anyhow::Result<Self> {
        if !(params.texture_px_per_cm > 0.0 && params.texture_px_per_cm <= 100.0) {
            bail!(
                "stages.garmentcodedata.texture_px_per_cm: {} is not in (0, 100]",
                params.texture_px_per_cm
            );
        }
        Ok(Self { params })
    }
}

/// The UV texture of a box mesh (cm, with UVs; `path` names it in errors), each panel's island
/// in its colour: the image side covers the UV square at `px_per_cm` of pattern, the scale found
/// from the areas of the flat box mesh and of its UV faces.
pub fn box_mesh_texture(
    textured: &TexturedMesh,
    face_panels: &[Option<String>],
    px_per_cm: f64,
    path: &std::path::Path,
) -> anyhow::Result<Vec<u8>> {
    let TexturedMesh {
        mesh,
        uvs,
        face_uvs,
    } = textured;
    if face_uvs.len() != mesh.faces.len() || face_panels.len() != mesh.faces.len() {
        bail!(
            "{}: {} faces, {} with UVs, {} panel labels",
            path.display(),
            mesh.faces.len(),
            face_uvs.len(),
            face_panels.len()
        );
    }
    let (mut area, mut uv_area) = (0.0, 0.0);
    for (f, t) in mesh.faces.iter().zip(face_uvs) {
        let [a, b, c] = f.map(|i| mesh.positions[i as usize]);
        let (u, v) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        area += 0.5 * (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let [p, q, r] = t.map(|i| uvs[i as usize]);
        uv_area += 0.5 * ((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])).abs();
    }
    if !(uv_area > 0.0 && area > 0.0) {
        bail!("{}: the UV faces have no area", path.display());
    }
    let cm_per_uv = (area / uv_area).sqrt();
    let size = ((cm_per_uv * px_per_cm).ceil() as u32).clamp(16, MAX_TEXTURE_PX);
    Ok(uv_texture(uvs, face_uvs, &panel_colours(face_panels), size).to_png())
}

fn read(path: &std::path::Path) -> anyhow::Result<Vec<u8>> {
    std::fs::read(path).with_context(|| path.display().to_string())
}

/// The renders stage's cameras file, and its name in the layout (`<name>_camera.json`, as
/// issue 26 names it); the layout links it besides the images and maps its row lists.
const CAMERAS: (&str, &str) = ("cameras.json", "camera.json");
/// The label maps' legend of the renders stage, linked under its own name where there is one.
const LABELS_LEGEND: &str = "segmentation_labels.json";

impl Stage for GarmentCodeDataStage {
    fn name(&self) -> &'static str {
        "garmentcodedata"
    }
    fn code_version(&self) -> &'static str {
        "garmentcodedata-6"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["patterns", "meshes", "drapes", "qc", "renders", "points"]
    }
    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("garmentcodedata params serialise")
    }
    fn sample_folder(&self, sample_id: &str) -> String {
        let (body, name, _) = placement(sample_id);
        format!("{body}/{name}")
    }
    fn sample_folder_pattern(&self) -> &'static str {
        "<default_body|random_body|custom_body>/<name>"
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "index.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", T::Str, "", "the garment's id in meshes, drapes, qc and renders"),
                ColumnSpec::new("body", T::Str, "", "default_body (the mean body), random_body (the design's random body) or custom_body (a garment from a specification folder)"),
                ColumnSpec::new("name", T::Str, "", "the element name: the design id (the same under both bodies), or the garment id"),
                ColumnSpec::new("folder", T::Str, "", "the data point's folder, relative to the dataset root"),
                ColumnSpec::new("garment_type", T::Str, "", "the design's garment type (patterns); null for a garment from a specification folder"),
                ColumnSpec::new("body_sample", T::Str, "", "the body: mean, or the sampled body's id (bodies/)"),
                ColumnSpec::new("images", T::Str, "", "the renders in the folder (`<name>_render_<view>.png`), comma-separated, relative to the dataset root"),
                ColumnSpec::new("maps", T::Str, "", "the depth, normal, segmentation and mask maps in the folder (`[stages.renders] maps`), comma-separated, relative to the dataset root (empty: none)"),
                ColumnSpec::new("camera", T::Str, "", "the renders' cameras in the folder (`<name>_camera.json`), relative to the dataset root"),
                ColumnSpec::new("points", T::Str, "", "the point cloud in the folder (`<name>_points.ply`), relative to the dataset root; null without one"),
                ColumnSpec::new("scan", T::Str, "", "the scan-like cloud in the folder (`<name>_scan.ply`, `scan_views`), relative to the dataset root; null without one"),
                ColumnSpec::new("files", T::I64, "", "files in the folder"),
                ColumnSpec::new(FILES_LINKED_COLUMN, T::I64, "", "of them, how many are hard links to the file they are the same as in meshes, drapes, renders or patterns (one file on disk, two names; never edit one in place); the others are copies (the file system allows no link between the two folders) or written in GarmentCodeData's formats"),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        let f = |name, doc| FileSpec { name, doc };
        vec![
            f("<name>_specification.json", "the sewing pattern (GarmentCode's format), as fitted to the body (meshes/)"),
            f("<name>_pattern.svg", "the flat pattern drawing"),
            f("<name>_pattern.png", "the flat pattern as an image"),
            f("<name>_boxmesh.ply", "the box mesh before draping (meshes/box_mesh.ply): cm, binary PLY with each face corner's UV (`texcoord`); `<name>_boxmesh.obj` for `[stages.meshes] mesh_format = \"obj\"`"),
            f("<name>_texture.png", "the UV texture: each panel's island in its colour (the renders' colours) at 65 % opacity, island borders black, transparent background (GarmentCodeData's texture_utils), texture_px_per_cm of pattern"),
            f("<name>_sim.ply", "the draped garment (drapes/drape.ply): final positions (cm) and the box mesh's faces, binary PLY, in the box mesh's vertex and face order, so the segmentation, labels and the box mesh's UVs apply (GarmentCodeData's own PLY export splits vertices at UV seams); `<name>_sim.obj`, with UVs, for `mesh_format = \"obj\"`"),
            f("<name>_sim_segmentation.txt", "one line per vertex: its panel, or `stitch` on a seam"),
            f("<name>_vertex_labels.yaml", "each edge label (lower_interface, left_collar, …) and its vertex ids, 0-based"),
            f("<name>_render_front.png", "the front render (renders/)"),
            f("<name>_render_back.png", "the back render"),
            f("<name>_camera.json", "the renders' cameras (renders/cameras.json: OpenCV's K, R, t and OpenGL's matrices per view)"),
            f("<name>_render_<view>.png", "with `[stages.renders] ring_views` or `random_views`: the render of view `ring_00`, ..., `random_00`, ... (and its maps, named as the front's)"),
            f("<name>_depth_front.png", "the front view's depth map (renders/, with `[stages.renders] maps` naming depth: 16-bit, mm along the camera's axis, 0 background); `_back` the same from behind"),
            f("<name>_normals_front.png", "the front view's normal map (renders/, `maps` naming normals: RGBA, camera frame, (n + 1) / 2 × 255, alpha 0 background); `_back` likewise"),
            f("<name>_segmentation_front.png", "the front view's label map (renders/, `maps` naming segmentation: 16-bit, 0 background, panels from 1, body parts from 1000); `_back` likewise"),
            f("<name>_mask_front.png", "the front view's garment/body/background mask (renders/: 8-bit, 2 / 1 / 0); `_back` likewise"),
            f("<name>_segmentation_labels.json", "the names of the label maps' values (renders/)"),
            f("<name>_points.ply", "the point cloud on the drape (points/: binary PLY, labels per point), where the points stage drew one"),
            f("<name>_scan.ply", "the scan-like cloud (points/, `scan_views`), where the points stage made one"),
            f("<name>_design_params.yaml", "the design's parameters (`design:`), for sampled designs"),
            f("<name>_body_measurements.yaml", "the body's measurements (`body:`, cm), with `body_sample:` for a random body"),
        ]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        let designs: BTreeSet<String> = (ctx.upstream_samples)("patterns").into_iter().collect();
        let clouds: BTreeSet<String> = (ctx.upstream_samples)("points").into_iter().collect();
        let r = |stage: &str, id: &str| SampleRef {
            stage: stage.into(),
            sample: id.to_string(),
        };
        Ok((ctx.upstream_samples)("renders")
            .into_iter()
            .map(|id| {
                let mut inputs = vec![
                    r("meshes", &id),
                    r("drapes", &id),
                    r("qc", &id),
                    r("renders", &id),
                ];
                if clouds.contains(&id) {
                    inputs.push(r("points", &id));
                }
                if let (_, _, Some(design)) = placement(&id) {
                    if designs.contains(design) {
                        inputs.push(r("patterns", design));
                    }
                }
                SamplePlan {
                    inputs,
                    id,
                    params: json!({}),
                }
            })
            .collect())
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let [mesh, drape, qc, render, rest @ ..] = &sample.inputs[..] else {
            bail!("garmentcodedata/{}: missing inputs", sample.id);
        };
        let accepted = matches!(ctx.input_value(qc, "accepted")?, Value::Bool(true));
        let rendered = matches!(ctx.input_value(render, "rendered")?, Value::Bool(true));
        if !accepted {
            // not in the index: no files, no row
            return Ok(SampleOutput::default());
        }
        if !rendered {
            bail!("renders/{}: accepted but not rendered", sample.id);
        }
        let (body_kind, name, _) = placement(&sample.id);
        // what the layout holds unchanged is linked (hard links where the file system allows,
        // else copies: the runner places them); what it holds in its own formats is written
        let mut files = Vec::new();
        let mut put = |suffix: &str, bytes: Vec<u8>| {
            files.push(OutputFile {
                name: format!("{name}_{suffix}"),
                bytes,
            })
        };
        let mut links = Vec::new();
        let mut link = |suffix: &str, source: std::path::PathBuf| {
            links.push(LinkedFile {
                name: format!("{name}_{suffix}"),
                source,
            })
        };
        link(
            "specification.json",
            ctx.input_file(mesh, "specification.json"),
        );
        for ext in ["svg", "png"] {
            let f = format!("pattern.{ext}");
            let path = ctx.input_file(mesh, &f);
            if path.exists() {
                link(&f, path);
            }
        }
        let box_path = ctx.input_mesh_file(mesh, "box_mesh")?;
        let box_mesh = read_textured_mesh_file(&box_path)?;
        let face_panels = str_column(
            &read_parquet(&ctx.input_file(mesh, "faces.parquet"))?,
            "panel",
        )?;
        put(
            "texture.png",
            box_mesh_texture(
                &box_mesh,
                &face_panels,
                self.params.texture_px_per_cm,
                &box_path,
            )?,
        );
        // PLY or OBJ, as the stages wrote them: `_boxmesh.ply` and `_sim.ply` are the names of
        // GarmentCodeData's own storage-optimised export
        let ext = |p: &std::path::Path| p.extension().map(|e| e.to_string_lossy().into_owned());
        let drape_path = ctx.input_mesh_file(drape, "drape")?;
        link(
            &format!("boxmesh.{}", ext(&box_path).unwrap_or_default()),
            box_path,
        );
        link(
            &format!("sim.{}", ext(&drape_path).unwrap_or_default()),
            drape_path,
        );
        let vertices = read_parquet(&ctx.input_file(mesh, "vertices.parquet"))?;
        let panels = str_column(&vertices, "panel")?;
        put(
            "sim_segmentation.txt",
            segmentation_txt(&panels, &bool_column(&vertices, "on_seam")?).into_bytes(),
        );
        put(
            "vertex_labels.yaml",
            vertex_labels_yaml(&str_column(&vertices, "labels")?).into_bytes(),
        );
        // the renders and the maps of every view (renders.parquet's `images` and `maps`, as
        // `[stages.renders]` asks), their cameras and the labels' legend
        let render_row = ctx.input_row(render)?;
        // the file names a column lists (renders made before the maps have no `maps` column)
        let listed = |column: &str| -> anyhow::Result<Vec<String>> {
            Ok(match render_row.get(column) {
                Some(Value::Str(list)) => list
                    .split(',')
                    .filter(|f| !f.is_empty())
                    .filter_map(|f| f.rsplit('/').next())
                    .map(str::to_string)
                    .collect(),
                None if column == "maps" => Vec::new(),
                other => bail!("renders/{}: `{column}` is {other:?}", sample.id),
            })
        };
        let folder = format!("garmentcodedata/{body_kind}/{name}");
        let mut columns = Vec::new();
        for column in ["images", "maps"] {
            let files = listed(column)?;
            let paths: Vec<String> = files
                .iter()
                .map(|f| format!("{folder}/{name}_{f}"))
                .collect();
            columns.push((column, Value::Str(paths.join(","))));
            for file in &files {
                link(file, ctx.input_file(render, file));
            }
        }
        let cameras = ctx.input_file(render, CAMERAS.0);
        let camera_column = if cameras.exists() {
            link(CAMERAS.1, cameras);
            Value::Str(format!("{folder}/{name}_{}", CAMERAS.1))
        } else {
            Value::Null
        };
        let legend = ctx.input_file(render, LABELS_LEGEND);
        if legend.exists() {
            link(LABELS_LEGEND, legend);
        }
        let input = |stage: &str| rest.iter().find(|r| r.stage == stage);
        let mut cloud_columns = [Value::Null, Value::Null];
        if let Some(points) = input("points") {
            for (cloud, column) in ["points.ply", "scan.ply"].iter().zip(&mut cloud_columns) {
                let path = ctx.input_file(points, cloud);
                if path.exists() {
                    *column = Value::Str(format!("{folder}/{name}_{cloud}"));
                    link(cloud, path);
                }
            }
        }
        let mut garment_type = Value::Null;
        if let Some(design) = input("patterns") {
            link(
                "design_params.yaml",
                ctx.input_file(design, "design_params.yaml"),
            );
            garment_type = ctx.input_value(design, "garment_type")?;
        }
        // the body: bodies/<id> in the dataset, measured in measurements/<id>
        let body = match ctx.input_value(mesh, "body")? {
            Value::Str(b) => b,
            other => bail!("meshes/{}: body is {other:?}", mesh.sample),
        };
        let body_sample = body.strip_prefix("bodies/").map(str::to_string);
        if let Some(b) = &body_sample {
            let path = ctx
                .root
                .join("measurements")
                .join(b)
                .join("measurements.yaml");
            let mut text = String::from_utf8(read(&path)?)
                .with_context(|| format!("{}: not UTF-8", path.display()))?;
            if b != "mean" {
                text = format!("body_sample: {b}\n{text}");
            }
            put("body_measurements.yaml", text.into_bytes());
        }
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        row.insert("body".into(), Value::Str(body_kind.into()));
        row.insert("name".into(), Value::Str(name.into()));
        row.insert("folder".into(), Value::Str(folder));
        for (column, value) in columns {
            row.insert(column.into(), value);
        }
        row.insert("camera".into(), camera_column);
        let [points_column, scan_column] = cloud_columns;
        row.insert("points".into(), points_column);
        row.insert("scan".into(), scan_column);
        row.insert("garment_type".into(), garment_type);
        row.insert(
            "body_sample".into(),
            body_sample.map_or(Value::Null, Value::Str),
        );
        row.insert(
            "files".into(),
            Value::I64((files.len() + links.len()) as i64),
        );
        // the runner fills FILES_LINKED_COLUMN when it has placed the links
        Ok(SampleOutput { files, links, row })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two 8×8 panels sewn along a column (seam vertices with a UV per side), as OBJ and as PLY
    /// text of one mesh: the texture is the same image from either (the PLY's per-corner UVs
    /// shared again, so only the islands' outlines are borders).
    #[test]
    fn a_texture_is_the_same_from_a_ply_and_an_obj_box_mesh() {
        let n = 8u32;
        let (mut positions, mut uvs, mut faces, mut face_uvs) = (vec![], vec![], vec![], vec![]);
        // vertices: panel A's columns 0..=n, then panel B's columns n+1..=2n (column n shared)
        for i in 0..=2 * n {
            for j in 0..=n {
                positions.push([5.0 * i as f64, 5.0 * j as f64, 0.0]);
            }
        }
        let vertex = |i: u32, j: u32| i * (n + 1) + j;
        // texture vertices: A's (i, j) for i in 0..=n, then B's for i in n..=2n
        for panel in 0..2u32 {
            for i in 0..=n {
                for j in 0..=n {
                    let u = panel as f64 * 0.5 + i as f64 / n as f64 * 0.4375;
                    uvs.push([u, j as f64 / n as f64 * 0.875]);
                }
            }
        }
        let tex = |panel: u32, i: u32, j: u32| (panel * (n + 1) + i) * (n + 1) + j;
        for panel in 0..2u32 {
            for i in 0..n {
                for j in 0..n {
                    let v = |di: u32, dj: u32| vertex(panel * n + i + di, j + dj);
                    let t = |di: u32, dj: u32| tex(panel, i + di, j + dj);
                    faces.extend([[v(0, 0), v(1, 0), v(1, 1)], [v(0, 0), v(1, 1), v(0, 1)]]);
                    face_uvs.extend([[t(0, 0), t(1, 0), t(1, 1)], [t(0, 0), t(1, 1), t(0, 1)]]);
                }
            }
        }
        let panels: Vec<Option<String>> = (0..faces.len())
            .map(|f| Some(if f < faces.len() / 2 { "a" } else { "b" }.to_string()))
            .collect();
        let dir = std::env::temp_dir().join(format!("gg-gcd-texture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let obj = dir.join("box_mesh.obj");
        let text =
            garmentgen_mesh::obj::write_obj_with_uvs(&positions, &uvs, &faces, &face_uvs, &[]);
        std::fs::write(&obj, text).unwrap();
        let ply = dir.join("box_mesh.ply");
        let p32: Vec<[f32; 3]> = positions.iter().map(|p| p.map(|c| c as f32)).collect();
        let corners = garmentgen_mesh::ply_mesh::corner_uvs(&uvs, &face_uvs);
        let bytes =
            garmentgen_mesh::ply_mesh::write_ply_mesh(&p32, &faces, Some(&corners), &[]).unwrap();
        std::fs::write(&ply, bytes).unwrap();
        let texture = |path: &std::path::Path| {
            let mesh = read_textured_mesh_file(path).unwrap();
            box_mesh_texture(&mesh, &panels, 5.0, path).unwrap()
        };
        let (from_obj, from_ply) = (texture(&obj), texture(&ply));
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(
            from_obj, from_ply,
            "the PLY's texture differs from the OBJ's"
        );
        // and the borders are the outlines: few black pixels against the filled ones
        let image = garmentgen_render::gpu::Image::from_png(&from_ply).unwrap();
        let black = image
            .rgba
            .chunks(4)
            .filter(|p| *p == [0, 0, 0, 255])
            .count();
        let filled = image.rgba.chunks(4).filter(|p| p[3] > 0).count();
        assert!(black * 4 < filled, "{black} border pixels of {filled}");
    }

    #[test]
    fn garments_go_under_their_body_by_design_name() {
        assert_eq!(
            placement("design_00012_mean"),
            ("default_body", "design_00012", Some("design_00012"))
        );
        assert_eq!(
            placement("design_00012_random"),
            ("random_body", "design_00012", Some("design_00012"))
        );
        assert_eq!(placement("dress"), ("custom_body", "dress", None));
    }

    #[test]
    fn segmentation_and_labels_in_garmentcodedatas_formats() {
        let p = |s: &str| Some(s.to_string());
        let seg = segmentation_txt(
            &[p("front"), p("front"), p("back")],
            &[Some(false), Some(true), Some(false)],
        );
        assert_eq!(seg, "front\nstitch\nback\n");
        let yaml = vertex_labels_yaml(&[
            p("lower_interface"),
            None,
            p("lower_interface,strapless_top"),
        ]);
        assert_eq!(yaml, "lower_interface: [0, 2]\nstrapless_top: [2]\n");
        assert_eq!(vertex_labels_yaml(&[None]), "{}\n");
    }
}
