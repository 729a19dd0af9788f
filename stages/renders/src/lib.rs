//! The renders stage: front and back images (RGBA PNG, transparent background) of each drape on
//! its body, through wgpu offscreen rendering (crates/render) with GarmentCode's camera. The
//! garment is coloured by panel, the body a neutral grey. Accepted data points are rendered;
//! rejected ones too unless `render_rejected = false`, for inspection (the dataset index leaves
//! them out either way). Beside the images, where `maps` asks: per view the depth, the normals
//! and the labels (garment panels, body parts) of what each pixel sees, through the same
//! cameras (docs/renders.md).

use anyhow::{bail, Context};
use garmentgen_core::stage::{box_mesh_body_files, drapes_with_verdicts, sample_seed};
use garmentgen_core::stage::{
    FileSpec, OutputFile, PlanContext, SampleContext, SampleOutput, SamplePlan, SampleRef, Stage,
    TableSpec,
};
use garmentgen_core::table::{read_parquet, str_column, ColumnSpec, ColumnType as T, Row, Value};
use garmentgen_mesh::mesh_file::read_mesh_file;
use garmentgen_render::camera::{Camera, Side};
use garmentgen_render::gpu::{
    garmentcode_lights, Colours, LabelledMesh, Labels, Maps, Mesh, Renderer, BACKGROUND,
};
use garmentgen_render::panel_colours;
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

/// `[stages.renders]` in pipeline.toml. Defaults are GarmentCode's (pythonrender.py), but for the
/// cameras' distance, which frames the body and the garment (`camera = "fit"`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RendersParams {
    /// Image width and height (pixels).
    pub width: u32,
    pub height: u32,
    /// Vertical field of view (degrees).
    pub yfov_deg: f32,
    /// Where the cameras stand: "fit" (GarmentCode's directions and field of view, moved to
    /// frame the body and the garment: the sphere around their bounding box fills the view) or
    /// "garmentcode" (GarmentCode's fixed cameras, which cut off what hangs low).
    pub camera: CameraPlacement,
    /// The front camera before its turn (m, the body's frame: feet at y = 0, facing +z).
    pub front_camera_location: [f32; 3],
    /// The camera is turned about the world origin: down by `camera_tilt_deg` (about x), then
    /// by `camera_turn_deg` about y; the back view turns a further 180°.
    pub camera_tilt_deg: f32,
    pub camera_turn_deg: f32,
    /// Which of GarmentCode's views: "front", "back" (`views` is another name for it, as
    /// issue 26 calls it; the ring and random views are counted apart).
    #[serde(alias = "views")]
    pub sides: Vec<String>,
    /// Cameras on a ring around the figure besides the sides: this many, evenly spaced in
    /// azimuth from the front (0: none); views `ring_00`, `ring_01`, ...
    pub ring_views: u32,
    /// The ring's elevation (degrees above the horizontal: its cameras look down at the
    /// figure's centre).
    pub ring_elevation_deg: f32,
    /// The ring's distance from the figure's centre: this times the distance that frames the
    /// figure (at least 1 keeps it whole in view).
    pub ring_distance_scale: f32,
    /// Cameras drawn per data point from its seed (0: none): azimuth anywhere, elevation and
    /// distance scale uniform within the ranges below; views `random_00`, `random_01`, ...
    pub random_views: u32,
    /// The random cameras' elevation range (degrees).
    pub random_elevation_deg: [f32; 2],
    /// The random cameras' distance range, in times the framing distance.
    pub random_distance_scale: [f32; 2],
    /// Intensity of each of GarmentCode's five point lights, and the ambient term.
    pub light_intensity: f32,
    pub ambient: f32,
    /// The body's colour (linear RGB, 0..1).
    pub body_colour: [f32; 3],
    /// Render drapes that qc rejected as well (for inspection).
    pub render_rejected: bool,
    /// What each view gets, in any order: "rgb" (the shaded render), "depth", "normals",
    /// "segmentation" (the label map and the garment/body/background mask). Only what is named
    /// is rendered.
    pub maps: Vec<String>,
}

/// Which of the maps are rendered.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct MapSet {
    rgb: bool,
    depth: bool,
    normals: bool,
    segmentation: bool,
}

impl MapSet {
    fn parse(names: &[String]) -> anyhow::Result<Self> {
        let mut set = MapSet::default();
        for name in names {
            let slot = match name.as_str() {
                "rgb" => &mut set.rgb,
                "depth" => &mut set.depth,
                "normals" => &mut set.normals,
                "segmentation" => &mut set.segmentation,
                other => bail!(
                    "stages.renders.maps: {other:?} is not a map (rgb, depth, normals, segmentation)"
                ),
            };
            if *slot {
                bail!("stages.renders.maps: {name:?} twice");
            }
            *slot = true;
        }
        if set == MapSet::default() {
            bail!("stages.renders.maps: name at least one of rgb, depth, normals, segmentation");
        }
        Ok(set)
    }

    /// Whether the label pass (depth, normals, segmentation) is needed.
    fn any_label_pass(self) -> bool {
        self.depth || self.normals || self.segmentation
    }
}

/// The label of a body part in the segmentation maps: this plus the part's index.
pub const BODY_LABEL_BASE: u32 = 1000;

impl Default for RendersParams {
    fn default() -> Self {
        Self {
            width: 800,
            height: 800,
            yfov_deg: 30.0,
            camera: CameraPlacement::Fit,
            front_camera_location: [0.0, 0.97, 4.15],
            camera_tilt_deg: 15.0,
            camera_turn_deg: 20.0,
            sides: vec!["front".into(), "back".into()],
            ring_views: 0,
            ring_elevation_deg: 15.0,
            ring_distance_scale: 1.0,
            random_views: 0,
            random_elevation_deg: [-10.0, 45.0],
            random_distance_scale: [1.0, 1.5],
            light_intensity: 0.3,
            ambient: 0.2,
            body_colour: [0.62, 0.62, 0.62],
            render_rejected: true,
            maps: vec!["rgb".into()],
        }
    }
}

/// Where the renders' cameras stand (`[stages.renders] camera`).
#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum CameraPlacement {
    /// GarmentCode's directions and field of view, at the distance that frames the body and the
    /// garment.
    Fit,
    /// GarmentCode's fixed cameras.
    Garmentcode,
}

pub struct RendersStage {
    params: RendersParams,
    sides: Vec<Side>,
    maps: MapSet,
    renderer: OnceLock<Result<Renderer, String>>,
    /// Recently read bodies (m) by file: half the garments are on the mean body.
    bodies: Mutex<HashMap<PathBuf, Arc<Body>>>,
}

/// A body mesh ready to draw (m), with the label of each face's body part for the
/// segmentation maps (`BODY_LABEL_BASE` + the index of its part in `parts`).
struct Body {
    positions: Vec<[f32; 3]>,
    faces: Vec<[u32; 3]>,
    face_labels: Vec<u32>,
    parts: Vec<String>,
}

/// Per face of a body, the index of its part among `parts` (sorted names), from a GarmentCode
/// segmentation (`{part: [vertex, ...]}`, read by crates/boxmesh): the part most of its corners
/// are in (ties: its first corner's); a vertex in several parts is in the first that lists it,
/// one in none in "unlabelled". Without a segmentation every face is "body".
fn body_face_parts(
    vertices: usize,
    faces: &[[u32; 3]],
    segmentation: Option<(&str, &std::path::Path)>,
) -> anyhow::Result<(Vec<u32>, Vec<String>)> {
    let Some((text, path)) = segmentation else {
        return Ok((vec![0; faces.len()], vec!["body".into()]));
    };
    let parsed = garmentgen_boxmesh::parts::parse_segmentation(text, vertices)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    if parsed.len() >= u8::MAX as usize {
        bail!("{}: {} parts, more than 254", path.display(), parsed.len());
    }
    if let Some(f) = faces
        .iter()
        .find(|f| f.iter().any(|&v| v as usize >= vertices))
    {
        bail!("a body face {f:?} beyond its {vertices} vertices");
    }
    let mut parts: Vec<String> = parsed.keys().cloned().collect();
    let unlabelled = parts.len() as u8;
    let mut vertex_part = vec![unlabelled; vertices];
    for (index, ids) in parsed.values().enumerate() {
        for &v in ids {
            if vertex_part[v] == unlabelled {
                vertex_part[v] = index as u8;
            }
        }
    }
    let labels = garmentgen_boxmesh::parts::face_majority(faces, &vertex_part);
    if labels.contains(&unlabelled) {
        parts.push("unlabelled".into());
    }
    Ok((labels.into_iter().map(u32::from).collect(), parts))
}

/// Bodies kept in memory at most (a full cache would hold every random body).
const BODY_CACHE: usize = 8;

impl RendersStage {
    pub fn new(params: RendersParams) -> anyhow::Result<Self> {
        let max = 16384;
        if params.width == 0 || params.height == 0 || params.width > max || params.height > max {
            bail!(
                "stages.renders: width and height must be 1..={max} pixels, not {}×{}",
                params.width,
                params.height
            );
        }
        if !(params.yfov_deg > 1.0 && params.yfov_deg < 170.0) {
            bail!(
                "stages.renders.yfov_deg: {} is not a field of view (1..170 degrees)",
                params.yfov_deg
            );
        }
        let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
        if !finite(&params.front_camera_location)
            || !finite(&[params.camera_tilt_deg, params.camera_turn_deg])
        {
            bail!("stages.renders: camera location and angles must be finite numbers");
        }
        use garmentgen_core::params::check_range;
        check_range(
            "stages.renders.light_intensity",
            params.light_intensity as f64,
            0.0..=1000.0,
            "relative intensity",
        )?;
        check_range(
            "stages.renders.ambient",
            params.ambient as f64,
            0.0..=1000.0,
            "relative intensity",
        )?;
        check_range(
            "stages.renders.camera_tilt_deg",
            params.camera_tilt_deg as f64,
            -90.0..=90.0,
            "degrees",
        )?;
        check_range(
            "stages.renders.camera_turn_deg",
            params.camera_turn_deg as f64,
            -360.0..=360.0,
            "degrees",
        )?;
        if !params
            .front_camera_location
            .iter()
            .all(|c| c.is_finite() && c.abs() <= 1000.0)
        {
            bail!("stages.renders.front_camera_location: each coordinate must be finite and within 1000 m");
        }
        if !params.body_colour.iter().all(|c| (0.0..=1.0).contains(c)) {
            bail!("stages.renders.body_colour: components in 0..1");
        }
        let mut sides = Vec::new();
        for s in &params.sides {
            let side = match s.as_str() {
                "front" => Side::Front,
                "back" => Side::Back,
                other => bail!("stages.renders.sides: {other:?} is not a side (front, back)"),
            };
            if sides.contains(&side) {
                bail!("stages.renders.sides: {s:?} twice");
            }
            sides.push(side);
        }
        if sides.is_empty() && params.ring_views == 0 && params.random_views == 0 {
            bail!("stages.renders.sides: name at least one of front, back (or ask for ring_views or random_views)");
        }
        check_range(
            "stages.renders.ring_views",
            params.ring_views as f64,
            0.0..=360.0,
            "cameras",
        )?;
        check_range(
            "stages.renders.random_views",
            params.random_views as f64,
            0.0..=360.0,
            "cameras",
        )?;
        check_range(
            "stages.renders.ring_elevation_deg",
            params.ring_elevation_deg as f64,
            -89.0..=89.0,
            "degrees",
        )?;
        check_range(
            "stages.renders.ring_distance_scale",
            params.ring_distance_scale as f64,
            0.1..=100.0,
            "times the framing distance",
        )?;
        let [e0, e1] = params.random_elevation_deg;
        let [d0, d1] = params.random_distance_scale;
        if !(-89.0..=89.0).contains(&e0) || !(-89.0..=89.0).contains(&e1) || e0 > e1 {
            bail!("stages.renders.random_elevation_deg: [{e0}, {e1}] is not a range within -89..89 degrees");
        }
        if !(0.1..=100.0).contains(&d0) || !(0.1..=100.0).contains(&d1) || d0 > d1 {
            bail!(
                "stages.renders.random_distance_scale: [{d0}, {d1}] is not a range within 0.1..100"
            );
        }
        let maps = MapSet::parse(&params.maps)?;
        Ok(Self {
            params,
            sides,
            maps,
            renderer: OnceLock::new(),
            bodies: Mutex::new(HashMap::new()),
        })
    }

    fn renderer(&self) -> anyhow::Result<&Renderer> {
        self.renderer
            .get_or_init(|| Renderer::new().map_err(|e| e.to_string()))
            .as_ref()
            .map_err(|e| anyhow::anyhow!("renders: {e}"))
    }

    /// The body of a garment, from the cache or its file.
    fn body(&self, ctx: &SampleContext, mesh: &SampleRef) -> anyhow::Result<Arc<Body>> {
        let (path, segmentation) = box_mesh_body_files(ctx, mesh)?;
        if let Some(b) = self.bodies.lock().ok().and_then(|c| c.get(&path).cloned()) {
            return Ok(b);
        }
        let m = read_mesh_file(&path).with_context(|| format!("the body of {}", mesh.sample))?;
        let seg_text = match &segmentation {
            Some(p) if self.maps.segmentation => {
                Some(std::fs::read_to_string(p).with_context(|| p.display().to_string())?)
            }
            _ => None,
        };
        let (face_labels, parts) = body_face_parts(
            m.positions.len(),
            &m.faces,
            seg_text.as_deref().zip(segmentation.as_deref()),
        )?;
        let body = Arc::new(Body {
            positions: f32s(&m, 1.0),
            faces: m.faces,
            face_labels: face_labels.iter().map(|&p| BODY_LABEL_BASE + p).collect(),
            parts,
        });
        if let Ok(mut c) = self.bodies.lock() {
            if c.len() >= BODY_CACHE {
                c.clear();
            }
            c.insert(path, body.clone());
        }
        Ok(body)
    }

    /// GarmentCode's camera of one side.
    pub fn camera(&self, side: Side) -> Camera {
        let p = &self.params;
        Camera::garmentcode(
            p.front_camera_location,
            p.camera_tilt_deg,
            p.camera_turn_deg,
            p.yfov_deg,
            side,
        )
    }

    /// The rendered views for a scene of these points (m): the sides, GarmentCode's cameras or
    /// with `camera = "fit"` the same moved to frame the sphere around the points' bounding box;
    /// then the ring's cameras and those drawn from `seed` (the sample's; needed only for random
    /// views), each framing that sphere.
    pub fn cameras_for(
        &self,
        scene: &[&[[f32; 3]]],
        seed: Option<u64>,
    ) -> anyhow::Result<Vec<View>> {
        let p = &self.params;
        let view = |name: String, camera: Camera| View { name, camera };
        let fixed = self
            .sides
            .iter()
            .map(|&s| view(s.name().to_string(), self.camera(s)));
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for q in scene.iter().flat_map(|s| s.iter()) {
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        if !lo.iter().chain(&hi).all(|x| x.is_finite()) {
            if p.ring_views + p.random_views > 0 {
                bail!("the scene has no finite bounding box to place the ring and random cameras around");
            }
            return Ok(fixed.collect());
        }
        let centre = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let radius = 0.5 * (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f32>().sqrt();
        let aspect = p.width as f32 / p.height as f32;
        let mut views: Vec<View> = if p.camera == CameraPlacement::Garmentcode {
            fixed.collect()
        } else {
            fixed
                .map(|v| view(v.name, v.camera.fitted(centre, radius, aspect)))
                .collect()
        };
        for i in 0..p.ring_views {
            let azimuth = 360.0 * i as f32 / p.ring_views as f32;
            let cam = Camera::orbit(azimuth, p.ring_elevation_deg, p.yfov_deg);
            views.push(view(
                format!("ring_{i:02}"),
                cam.framing(centre, radius, aspect, p.ring_distance_scale),
            ));
        }
        if p.random_views > 0 {
            use rand::{Rng, SeedableRng};
            let seed = seed.context("random views need the sample's seed")?;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let [e0, e1] = p.random_elevation_deg;
            let [d0, d1] = p.random_distance_scale;
            for i in 0..p.random_views {
                let azimuth = rng.random_range(0.0..360.0f32);
                let elevation = e0 + (e1 - e0) * rng.random::<f32>();
                let scale = d0 + (d1 - d0) * rng.random::<f32>();
                let cam = Camera::orbit(azimuth, elevation, p.yfov_deg);
                views.push(view(
                    format!("random_{i:02}"),
                    cam.framing(centre, radius, aspect, scale),
                ));
            }
        }
        Ok(views)
    }
}

/// A rendered view: its name (in its files' names and cameras.json) and its camera.
pub struct View {
    /// "front", "back", "ring_00", ..., "random_00", ...
    pub name: String,
    /// Its camera.
    pub camera: Camera,
}

/// The cameras' file name in a sample folder.
pub const CAMERAS_FILE: &str = "cameras.json";

/// The cameras of the rendered views as `cameras.json` holds them (the file's doc in
/// [`Stage::files`]).
fn cameras_json(views: &[View], maps: MapSet, width: u32, height: u32) -> serde_json::Value {
    let mut out = serde_json::Map::new();
    for View { name, camera } in views {
        let c = camera.conventions(width, height);
        let mut view = json!({
            "K": c.k, "R": c.r, "t": c.t, "eye": c.eye,
            "view": c.view, "projection": c.projection,
        });
        if maps.rgb {
            view["image"] = json!(image_file(name));
        }
        for (kind, on) in [
            ("depth", maps.depth),
            ("normals", maps.normals),
            ("segmentation", maps.segmentation),
            ("mask", maps.segmentation),
        ] {
            if on {
                view[kind] = json!(map_file(kind, name));
            }
        }
        out.insert(name.clone(), view);
    }
    json!({
        "convention": "world: metres, the body's frame (y up, the body faces +z; drapes and point clouds are in cm: divide by 100). OpenCV: x_cam = R X + t (x right, y down, z forward), pixel = K x_cam / z_cam, (0, 0) the centre of the top-left pixel. OpenGL: clip = projection view X (looks down -z, y up, depth 0 at near and 1 at far), matrices as rows",
        "width": width,
        "height": height,
        "views": out,
    })
}

/// Garment vertices (m) that land outside a `width` × `height` view of `camera`, or behind it.
fn out_of_view(camera: &Camera, garment_m: &[[f32; 3]], width: u32, height: u32) -> usize {
    let (w, h) = (width as f32, height as f32);
    not_in_frame(camera, garment_m, width, height, |c, r| {
        (0.0..=w).contains(&c) && (0.0..=h).contains(&r)
    })
}

/// Whether the garment reaches a pixel of the image's border in the view of `camera`: a vertex
/// lands on or beyond the centre of a border pixel (half a pixel in from the edge), or behind
/// the camera.
fn touches_border(camera: &Camera, garment_m: &[[f32; 3]], width: u32, height: u32) -> bool {
    let (w, h) = (width as f32, height as f32);
    let strictly_in = |q: f32, size: f32| q > 0.5 && q < size - 0.5;
    not_in_frame(camera, garment_m, width, height, |c, r| {
        strictly_in(c, w) && strictly_in(r, h)
    }) > 0
}

/// Vertices (m) behind the camera or whose pixel (column, row) `in_frame` refuses.
fn not_in_frame(
    camera: &Camera,
    garment_m: &[[f32; 3]],
    width: u32,
    height: u32,
    in_frame: impl Fn(f32, f32) -> bool,
) -> usize {
    garment_m
        .iter()
        .filter(|&&v| match camera.project(v, width, height) {
            Some([c, r, _]) => !in_frame(c, r),
            None => true,
        })
        .count()
}

/// The image file of one view.
pub fn image_file(view: &str) -> String {
    format!("render_{view}.png")
}

/// The file of one map (depth, normals, segmentation, mask) of one view.
pub fn map_file(kind: &str, view: &str) -> String {
    format!("{kind}_{view}.png")
}

/// The segmentation maps' legend file in a sample folder.
pub const SEGMENTATION_FILE: &str = "segmentation_labels.json";

/// The mask's values: nothing, the body, the garment.
const MASK_BODY: u8 = 1;
const MASK_GARMENT: u8 = 2;

/// The labels of one data point's segmentation maps: each garment face's (its panel's index
/// among the box mesh's panels, in their order, plus 1), and the legend.
struct Segmentation {
    garment_labels: Vec<u32>,
    panels: Vec<String>,
    body_parts: Vec<String>,
}

impl Segmentation {
    fn of(face_panels: &[Option<String>], body: &Body) -> Self {
        let mut panels: Vec<String> = Vec::new();
        let garment_labels = face_panels
            .iter()
            .map(|p| {
                let name = p.as_deref().unwrap_or("unnamed");
                let index = match panels.iter().position(|q| q == name) {
                    Some(i) => i,
                    None => {
                        panels.push(name.to_string());
                        panels.len() - 1
                    }
                };
                index as u32 + 1
            })
            .collect();
        Self {
            garment_labels,
            panels,
            body_parts: body.parts.clone(),
        }
    }

    /// segmentation_labels.json (its doc in [`Stage::files`]).
    fn json(&self) -> serde_json::Value {
        let panels: serde_json::Map<String, serde_json::Value> = self
            .panels
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), json!(i + 1)))
            .collect();
        let parts: serde_json::Map<String, serde_json::Value> = self
            .body_parts
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), json!(BODY_LABEL_BASE as usize + i)))
            .collect();
        json!({
            "background": 0,
            "panels": panels,
            "body_parts": parts,
            "mask": {"background": 0, "body": MASK_BODY, "garment": MASK_GARMENT},
        })
    }
}

impl RendersStage {
    /// The files of one view's maps, as the configuration asks.
    fn map_files(&self, view: &str, m: &Maps) -> anyhow::Result<Vec<OutputFile>> {
        let mut out = Vec::new();
        let mut push = |kind: &str, bytes: Vec<u8>| {
            out.push(OutputFile {
                name: map_file(kind, view),
                bytes,
            })
        };
        if self.maps.depth {
            push("depth", m.depth_png_mm()?);
        }
        if self.maps.normals {
            push("normals", m.normals_png()?);
        }
        if self.maps.segmentation {
            push("segmentation", m.labels_png()?);
            push(
                "mask",
                m.classes_png(|l| match l {
                    BACKGROUND => 0,
                    l if l >= BODY_LABEL_BASE => MASK_BODY,
                    _ => MASK_GARMENT,
                })?,
            );
        }
        Ok(out)
    }
}

fn f32s(m: &garmentgen_mesh::TriMesh, scale: f64) -> Vec<[f32; 3]> {
    m.positions
        .iter()
        .map(|p| p.map(|x| (x * scale) as f32))
        .collect()
}

/// What a data point's views draw: the body, the garment (m) with its panel colours and
/// labels.
struct DrawnScene<'a> {
    body: &'a Body,
    garment_m: &'a [[f32; 3]],
    garment_faces: &'a [[u32; 3]],
    colours: Vec<[f32; 3]>,
    segmentation: Segmentation,
}

/// The files of a data point's views and what its row says of them.
struct RenderedViews {
    files: Vec<OutputFile>,
    /// The renders, relative to the dataset root.
    images: Vec<String>,
    /// The maps, relative to the dataset root.
    maps: Vec<String>,
    maps_time_s: f64,
    /// The share of the front image the garment covers (null without a front view).
    share_front: Value,
}

impl RendersStage {
    /// Every view's render (where `maps` has rgb), the front's garment coverage, and its maps.
    fn render_views(
        &self,
        renderer: &Renderer,
        scene: &DrawnScene,
        views: &[View],
        sample_id: &str,
        ctx: &SampleContext,
    ) -> anyhow::Result<RenderedViews> {
        let p = &self.params;
        let lights = garmentcode_lights(p.light_intensity);
        let mut out = RenderedViews {
            files: Vec::new(),
            images: Vec::new(),
            maps: Vec::new(),
            maps_time_s: 0.0,
            share_front: Value::Null,
        };
        let (body, garment_m) = (scene.body, scene.garment_m);
        for View { name: view, camera } in views {
            ctx.check_cancelled()?;
            if self.maps.rgb {
                let img = renderer.render(
                    &[
                        Mesh {
                            positions: &body.positions,
                            faces: &body.faces,
                            colours: Colours::Uniform(p.body_colour),
                        },
                        Mesh {
                            positions: garment_m,
                            faces: scene.garment_faces,
                            colours: Colours::PerFace(&scene.colours),
                        },
                    ],
                    camera,
                    &lights,
                    p.ambient,
                    p.width,
                    p.height,
                )?;
                let name = image_file(view);
                out.images.push(format!("renders/{sample_id}/{name}"));
                out.files.push(OutputFile {
                    name,
                    bytes: img.to_png(),
                });
            }
            if view == "front" {
                // the garment alone, to count the pixels it covers
                let alone = renderer.render(
                    &[Mesh {
                        positions: garment_m,
                        faces: scene.garment_faces,
                        colours: Colours::Uniform([1.0; 3]),
                    }],
                    camera,
                    &[],
                    1.0,
                    p.width,
                    p.height,
                )?;
                out.share_front =
                    Value::F64(alone.covered() as f64 / (p.width as f64 * p.height as f64));
            }
            if self.maps.any_label_pass() {
                let t = Instant::now();
                let m = renderer.render_maps(
                    &[
                        LabelledMesh {
                            positions: &body.positions,
                            faces: &body.faces,
                            labels: Labels::PerFace(&body.face_labels),
                        },
                        LabelledMesh {
                            positions: garment_m,
                            faces: scene.garment_faces,
                            labels: Labels::PerFace(&scene.segmentation.garment_labels),
                        },
                    ],
                    camera,
                    p.width,
                    p.height,
                )?;
                for file in self.map_files(view, &m)? {
                    out.maps.push(format!("renders/{sample_id}/{}", file.name));
                    out.files.push(file);
                }
                out.maps_time_s += t.elapsed().as_secs_f64();
            }
        }
        Ok(out)
    }

    /// The row's columns of what the views leave out: the garment vertices out of view (the
    /// most over the views, and which views), and whether it reaches a border pixel.
    fn framing_columns(&self, views: &[View], garment_m: &[[f32; 3]], row: &mut Row) {
        let (w, h) = (self.params.width, self.params.height);
        let cut: Vec<(&str, usize)> = views
            .iter()
            .map(|v| (v.name.as_str(), out_of_view(&v.camera, garment_m, w, h)))
            .filter(|(_, n)| *n > 0)
            .collect();
        row.insert(
            "garment_out_of_view".into(),
            Value::I64(cut.iter().map(|(_, n)| *n).max().unwrap_or(0) as i64),
        );
        let sides: Vec<&str> = cut.iter().map(|(s, _)| *s).collect();
        row.insert(
            "garment_out_of_view_sides".into(),
            Value::Str(sides.join(",")),
        );
        let on_border = views
            .iter()
            .any(|v| touches_border(&v.camera, garment_m, w, h));
        row.insert("garment_touches_border".into(), Value::Bool(on_border));
    }
}

impl Stage for RendersStage {
    fn name(&self) -> &'static str {
        "renders"
    }
    fn code_version(&self) -> &'static str {
        "renders-4"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["meshes", "drapes", "qc"]
    }
    fn params(&self) -> serde_json::Value {
        serde_json::to_value(&self.params).expect("renders params serialise")
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "renders.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", T::Str, "", "the garment's id in meshes, drapes and qc"),
                ColumnSpec::new("accepted", T::Bool, "", "qc's verdict"),
                ColumnSpec::new("rendered", T::Bool, "", "whether images were made (false: rejected and render_rejected is off)"),
                ColumnSpec::new("images", T::Str, "", "the image files, comma-separated, relative to the dataset root"),
                ColumnSpec::new("width", T::I64, "px", "image width"),
                ColumnSpec::new("height", T::I64, "px", "image height"),
                ColumnSpec::new("garment_share_front", T::F64, "", "share of the front image's pixels that show the garment (0 when it is out of view); null without a front view"),
                ColumnSpec::new("garment_out_of_view", T::I64, "", "garment vertices outside the image or behind the camera, in the rendered view that cuts off most (0: the whole garment is in every view; GarmentCode's camera cuts off the hems of floor-length garments on tall bodies)"),
                ColumnSpec::new("garment_out_of_view_sides", T::Str, "", "the rendered views that cut some of the garment off, comma-separated (empty: none)"),
                ColumnSpec::new("garment_touches_border", T::Bool, "", "whether the garment reaches a border pixel of any rendered view (a vertex on or beyond the centre of a pixel of the image's edge, or behind the camera): cut off, or just touching the edge"),
                ColumnSpec::new("render_time_s", T::F64, "s", "wall time of the renders, reading excluded"),
                ColumnSpec::new("maps", T::Str, "", "the depth, normal, segmentation and mask files (`[stages.renders] maps`), comma-separated, relative to the dataset root (empty: none asked)"),
                ColumnSpec::new("maps_time_s", T::F64, "s", "wall time of the maps' passes and their PNGs, among render_time_s; null when no map but rgb is asked"),
                ColumnSpec::new("adapter", T::Str, "", "the wgpu adapter (name, backend, type)"),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec {
                name: "render_front.png",
                doc: "the drape on its body from the front (GarmentCode's camera direction; `camera`: moved to frame the figure, or GarmentCode's fixed camera) (RGBA, transparent background, garment coloured by panel)",
            },
            FileSpec {
                name: "render_back.png",
                doc: "the same from behind",
            },
            FileSpec {
                name: "render_ring_00.png",
                doc: "with `ring_views` or `random_views`: each further view's render, `render_ring_00.png`, `render_ring_01.png`, ..., `render_random_00.png`, ..., and its maps named as the front's (`depth_ring_00.png`, ...); cameras.json has each view's camera under its name",
            },
            FileSpec {
                name: "depth_front.png",
                doc: "with `maps` naming \"depth\": per pixel the depth of the surface seen along the front camera's axis (OpenCV's z), 16-bit greyscale in millimetres, 0 where nothing is seen; the same camera as render_front.png (cameras.json)",
            },
            FileSpec {
                name: "depth_back.png",
                doc: "the same from behind",
            },
            FileSpec {
                name: "normals_front.png",
                doc: "with \"normals\": per pixel the unit normal of the surface seen, in the camera's frame (OpenCV's axes: x right, y down, z forward), turned to face the camera; RGBA, each component n as round((n + 1) / 2 × 255), alpha 255 where a surface is seen and 0 (RGB 0) where not",
            },
            FileSpec {
                name: "normals_back.png",
                doc: "the same from behind",
            },
            FileSpec {
                name: "segmentation_front.png",
                doc: "with \"segmentation\": per pixel the label of the face seen, 16-bit greyscale: 0 background, a garment panel's label (1, 2, ...) or a body part's (1000 + its index); segmentation_labels.json names them",
            },
            FileSpec {
                name: "segmentation_back.png",
                doc: "the same from behind",
            },
            FileSpec {
                name: "mask_front.png",
                doc: "with \"segmentation\": 8-bit greyscale, 0 background, 1 body, 2 garment",
            },
            FileSpec {
                name: "mask_back.png",
                doc: "the same from behind",
            },
            FileSpec {
                name: SEGMENTATION_FILE,
                doc: "with \"segmentation\": the labels of segmentation_*.png: `background` (0), `panels` (name: label, the box mesh's panels in their order from 1), `body_parts` (name: label, GarmentCode's body segmentation, sorted by name, from 1000; `body` alone without a segmentation, `unlabelled` for faces in no part) and the `mask` values",
            },
            FileSpec {
                name: CAMERAS_FILE,
                doc: "each rendered view's camera: `views.<side>` with OpenCV's `K` (px), `R`, `t` (world to camera, x right, y down, z forward; pixel (0, 0) the centre of the top-left one), the `eye`, OpenGL's `view` and `projection` matrices (rows; looks down −z, depth 0..1), its `image` and, where `maps` asks, its `depth`, `normals`, `segmentation` and `mask` files; `width`, `height`; world in metres, the body's frame (drapes and clouds are in cm: divide by 100)",
            },
        ]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        // random views are drawn from the sample's seed (only then in its parameters)
        let random = self.params.random_views > 0;
        Ok(drapes_with_verdicts(ctx)
            .into_iter()
            .map(|(id, inputs)| SamplePlan {
                params: if random {
                    json!({"seed": sample_seed(ctx.seed, "renders", &id)})
                } else {
                    json!({})
                },
                inputs,
                id,
            })
            .collect())
    }
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput> {
        let [mesh, drape, qc] = &sample.inputs[..] else {
            bail!(
                "renders/{}: expected meshes, drapes and qc inputs",
                sample.id
            );
        };
        let accepted = ctx.input_bool(qc, "accepted")?;
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        row.insert("accepted".into(), Value::Bool(accepted));
        let p = &self.params;
        row.insert("width".into(), Value::I64(p.width as i64));
        row.insert("height".into(), Value::I64(p.height as i64));
        if !accepted && !p.render_rejected {
            row.insert("rendered".into(), Value::Bool(false));
            return Ok(SampleOutput {
                row,
                ..Default::default()
            });
        }
        let garment = read_mesh_file(&ctx.input_mesh_file(drape, "drape")?)?;
        let panels = str_column(
            &read_parquet(&ctx.input_file(mesh, "faces.parquet"))?,
            "panel",
        )?;
        if panels.len() != garment.faces.len() {
            bail!(
                "meshes/{}: faces.parquet has {} rows, the drape {} faces",
                mesh.sample,
                panels.len(),
                garment.faces.len()
            );
        }
        let body = self.body(ctx, mesh)?;
        // drapes are in cm, bodies in m
        let garment_m = f32s(&garment, 0.01);
        let scene = DrawnScene {
            body: &body,
            garment_m: &garment_m,
            garment_faces: &garment.faces,
            colours: panel_colours(&panels),
            segmentation: Segmentation::of(&panels, &body),
        };
        let renderer = self.renderer()?;
        let t0 = Instant::now();
        let seed = sample.params.get("seed").and_then(|s| s.as_u64());
        let views = self.cameras_for(&[&body.positions, &garment_m], seed)?;
        let mut out = self.render_views(renderer, &scene, &views, &sample.id, ctx)?;
        if self.maps.segmentation {
            out.files.push(OutputFile {
                name: SEGMENTATION_FILE.into(),
                bytes: serde_json::to_vec_pretty(&scene.segmentation.json())?,
            });
        }
        self.framing_columns(&views, &garment_m, &mut row);
        out.files.push(OutputFile {
            name: CAMERAS_FILE.into(),
            bytes: serde_json::to_vec_pretty(&cameras_json(&views, self.maps, p.width, p.height))?,
        });
        row.insert(
            "render_time_s".into(),
            Value::F64(t0.elapsed().as_secs_f64()),
        );
        row.insert("rendered".into(), Value::Bool(true));
        row.insert("images".into(), Value::Str(out.images.join(",")));
        row.insert("maps".into(), Value::Str(out.maps.join(",")));
        row.insert(
            "maps_time_s".into(),
            if self.maps.any_label_pass() {
                Value::F64(out.maps_time_s)
            } else {
                Value::Null
            },
        );
        row.insert("garment_share_front".into(), out.share_front);
        row.insert("adapter".into(), Value::Str(renderer.adapter().into()));
        Ok(SampleOutput {
            files: out.files,
            row,
            ..Default::default()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ring's cameras are evenly spaced at its elevation; the random ones are the same for
    /// one seed, others for another, within their ranges; every camera sees the whole figure.
    #[test]
    fn ring_and_random_views_frame_the_figure() {
        let stage = RendersStage::new(RendersParams {
            ring_views: 4,
            ring_elevation_deg: 20.0,
            random_views: 3,
            random_elevation_deg: [0.0, 30.0],
            random_distance_scale: [1.0, 1.2],
            ..Default::default()
        })
        .unwrap();
        let figure: Vec<[f32; 3]> = (0..200)
            .map(|i| {
                let t = i as f32 * 0.7;
                [
                    0.4 * t.sin(),
                    0.85 + 0.85 * (t * 0.31).cos(),
                    0.15 * t.cos(),
                ]
            })
            .collect();
        let views = stage.cameras_for(&[&figure], Some(7)).unwrap();
        let names: Vec<&str> = views.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "front",
                "back",
                "ring_00",
                "ring_01",
                "ring_02",
                "ring_03",
                "random_00",
                "random_01",
                "random_02"
            ]
        );
        let (lo, hi) = figure.iter().fold(
            ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |(lo, hi), p| {
                (
                    std::array::from_fn(|k| lo[k].min(p[k])),
                    std::array::from_fn(|k| hi[k].max(p[k])),
                )
            },
        );
        let centre: [f32; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let angles = |v: &View| {
            let d: [f32; 3] = std::array::from_fn(|k| v.camera.eye[k] - centre[k]);
            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            (
                d[0].atan2(d[2]).to_degrees().rem_euclid(360.0),
                (d[1] / len).asin().to_degrees(),
            )
        };
        for (i, v) in views[2..6].iter().enumerate() {
            let (az, el) = angles(v);
            assert!(
                (az - 90.0 * i as f32).abs() < 0.01 && (el - 20.0).abs() < 0.01,
                "{az} {el}"
            );
        }
        for v in &views[6..] {
            let (_, el) = angles(v);
            assert!((-0.01..=30.01).contains(&el), "{el}");
        }
        for v in &views {
            assert_eq!(out_of_view(&v.camera, &figure, 800, 800), 0, "{}", v.name);
        }
        let again = stage.cameras_for(&[&figure], Some(7)).unwrap();
        let other = stage.cameras_for(&[&figure], Some(8)).unwrap();
        for i in 6..9 {
            assert_eq!(views[i].camera, again[i].camera);
            assert_ne!(views[i].camera, other[i].camera);
        }
        assert!(
            stage.cameras_for(&[&figure], None).is_err(),
            "random views without a seed"
        );
    }

    /// A garment reaches the border when a vertex lands on or beyond the centre of an edge
    /// pixel; half a pixel further in, it does not; behind the camera counts as cut off.
    #[test]
    fn the_border_is_the_centres_of_the_edge_pixels() {
        let cam = Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, Side::Front);
        let (w, h) = (100u32, 80u32);
        let c = cam.conventions(w, h);
        // the world point at OpenCV pixel (u, v), 3 m in front of the camera
        let at = |u: f64, v: f64| -> [f32; 3] {
            let x = [
                (u - c.k[0][2]) / c.k[0][0] * 3.0,
                (v - c.k[1][2]) / c.k[1][1] * 3.0,
                3.0,
            ];
            std::array::from_fn(|j| {
                ((0..3).map(|i| c.r[i][j] * (x[i] - c.t[i])).sum::<f64>()) as f32
            })
        };
        let inside = at(50.0, 40.0);
        assert!(!touches_border(&cam, &[inside], w, h));
        // OpenCV's pixel (0, 0) is the centre of the top-left pixel
        assert!(touches_border(&cam, &[inside, at(-0.1, 40.0)], w, h));
        assert!(!touches_border(&cam, &[inside, at(0.1, 40.0)], w, h));
        assert!(touches_border(&cam, &[at(50.0, 79.1)], w, h));
        assert!(!touches_border(&cam, &[at(50.0, 78.9)], w, h));
        assert_eq!(out_of_view(&cam, &[at(-0.1, 40.0)], w, h), 0);
        let behind: [f32; 3] = std::array::from_fn(|k| 2.0 * cam.eye[k]);
        assert!(touches_border(&cam, &[behind], w, h));
    }

    #[test]
    fn params_are_checked() {
        assert!(RendersStage::new(RendersParams::default()).is_ok());
        // `views` names the sides too
        let p: RendersParams = serde_json::from_str(r#"{"views": ["back"]}"#).unwrap();
        assert_eq!(p.sides, ["back"]);
        for bad in [
            RendersParams {
                width: 0,
                ..Default::default()
            },
            RendersParams {
                yfov_deg: f32::NAN,
                ..Default::default()
            },
            RendersParams {
                sides: vec!["left".into()],
                ..Default::default()
            },
            RendersParams {
                sides: vec![],
                ..Default::default()
            },
            RendersParams {
                body_colour: [2.0, 0.0, 0.0],
                ..Default::default()
            },
            RendersParams {
                random_elevation_deg: [30.0, 10.0],
                ..Default::default()
            },
            RendersParams {
                ring_distance_scale: 0.0,
                ..Default::default()
            },
            RendersParams {
                maps: vec!["depth".into(), "depth".into()],
                ..Default::default()
            },
            RendersParams {
                maps: vec!["infrared".into()],
                ..Default::default()
            },
        ] {
            assert!(RendersStage::new(bad).is_err());
        }
    }
}
