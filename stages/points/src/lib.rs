//! The points stage: a point cloud per accepted drape, `points` points drawn uniformly by area on
//! the draped garment (crates/mesh `surface`), each with its face's normal, its panel (the
//! face's, an index into the box mesh's `panel_names`) and its body part (the nearest corner's,
//! an index into GarmentCode's body parts), as binary PLY (crates/mesh `ply`), in centimetres as
//! the drape. With `scan_views`, a second cloud, `scan.ply`: what a depth scanner would see of
//! the drape on its body from that many views, with the scanner's artefacts (crates/mesh
//! `scan`), with the same labels and the view that saw each point. The draws come from the
//! sample's seed: the same drape gives the same clouds.

use anyhow::{bail, Context};
use garmentgen_core::stage::{
    box_mesh_body_files, drapes_with_verdicts, sample_seed, FileSpec, OutputFile, PlanContext,
    SampleContext, SampleOutput, SamplePlan, SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{read_parquet, str_column, ColumnSpec, ColumnType as T, Row, Value};
use garmentgen_mesh::labels::GARMENTCODE_BODY_PARTS;
use garmentgen_mesh::mesh_file::read_mesh_file;
use garmentgen_mesh::ply::{write_point_cloud, PointLabels};
use garmentgen_mesh::scan::{
    cast, corrupt, scanner_views, DepthNoise, ScanArtefacts, ScanLosses, ScanRig,
};
use garmentgen_mesh::surface::sample_surface;
use garmentgen_mesh::TriMesh;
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
    /// Views of the scan-like cloud (0: none): cameras on a ring around the garment.
    pub scan_views: usize,
    /// The scanner's cameras' height angle above the garment's centre (degrees).
    pub scan_elevation_deg: f64,
    /// Their square field of view (degrees).
    pub scan_fov_deg: f64,
    /// Their pixels along each side.
    pub scan_resolution: usize,
    /// The standard deviation of the depth error along each ray (cm), with
    /// `scan_depth_noise_model = "constant"`.
    pub scan_depth_noise_cm: f64,
    /// How the depth error is spread: "constant" (`scan_depth_noise_cm` everywhere) or
    /// "kinect" (a structured-light sensor's, growing with the depth and the angle of
    /// incidence: Nguyen, Izadi and Lovell 2012). Left out of the parameters' hash at
    /// "constant", so clouds made before the option stay up to date.
    #[serde(skip_serializing_if = "is_constant")]
    pub scan_depth_noise_model: String,
    /// Points seen at more than this angle from their surface's normal are lost (degrees).
    pub scan_grazing_deg: f64,
    /// The chance that a point is lost at random.
    pub scan_dropout: f64,
    /// Holes per scan.
    pub scan_holes: usize,
    /// Their radius (cm).
    pub scan_hole_radius_cm: f64,
}

impl Default for PointsParams {
    fn default() -> Self {
        Self {
            points: 16_384,
            rejected: false,
            scan_views: 0,
            scan_elevation_deg: 10.0,
            scan_fov_deg: 40.0,
            scan_resolution: 256,
            scan_depth_noise_cm: 0.2,
            scan_depth_noise_model: "constant".into(),
            scan_grazing_deg: 80.0,
            scan_dropout: 0.02,
            scan_holes: 2,
            scan_hole_radius_cm: 3.0,
        }
    }
}

impl PointsParams {
    /// The scanner's cameras as the scan module takes them.
    fn rig(&self) -> ScanRig {
        ScanRig {
            views: self.scan_views,
            elevation_deg: self.scan_elevation_deg,
            fov_deg: self.scan_fov_deg,
            resolution: self.scan_resolution,
        }
    }

    /// The depth error's model (an error for an unknown name).
    fn depth_noise(&self) -> anyhow::Result<DepthNoise> {
        Ok(match self.scan_depth_noise_model.as_str() {
            "constant" => DepthNoise::Constant,
            // the stage's meshes are in centimetres
            "kinect" => DepthNoise::Kinect {
                units_per_metre: 100.0,
            },
            other => bail!(
                "stages.points.scan_depth_noise_model: {other:?} is not \"constant\" or \"kinect\""
            ),
        })
    }

    /// The scanner's artefacts as the scan module takes them.
    fn artefacts(&self) -> anyhow::Result<ScanArtefacts> {
        Ok(ScanArtefacts {
            depth_noise_cm: self.scan_depth_noise_cm,
            depth_noise: self.depth_noise()?,
            grazing_deg: self.scan_grazing_deg,
            dropout: self.scan_dropout,
            holes: self.scan_holes,
            hole_radius_cm: self.scan_hole_radius_cm,
        })
    }
}

fn is_constant(model: &str) -> bool {
    model == "constant"
}

/// The stage.
pub struct PointsStage {
    params: PointsParams,
}

/// The cloud's file name in its sample folder.
pub const CLOUD_FILE: &str = "points.ply";

/// The scan-like cloud's file name in its sample folder.
pub const SCAN_FILE: &str = "scan.ply";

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
        params.depth_noise()?;
        if params.scan_views > 0 {
            params
                .rig()
                .checked()
                .map_err(|e| anyhow::anyhow!("stages.points.scan_{e}"))?;
            params
                .artefacts()?
                .checked()
                .map_err(|e| anyhow::anyhow!("stages.points.scan_{e}"))?;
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
        "points-3"
    }
    /// The clouds: drawn again from the drape by the sample's seed, byte for byte.
    fn rebuildable_files(&self) -> &'static [&'static str] {
        &["points.ply", "scan.ply"]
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
                ColumnSpec::new(
                    "scan_views",
                    T::I64,
                    "",
                    "views of the scan-like cloud (0: none made: a rejected drape, or `scan_views = 0`)",
                ),
                ColumnSpec::new(
                    "scan_points",
                    T::I64,
                    "",
                    "points in scan.ply (after the losses)",
                ),
                ColumnSpec::new(
                    "scan_seen",
                    T::I64,
                    "",
                    "garment points the views saw before any artefact (pixels whose nearest surface is the garment)",
                ),
                ColumnSpec::new(
                    "scan_lost_grazing",
                    T::I64,
                    "",
                    "points lost for being seen at more than `scan_grazing_deg` from their normal",
                ),
                ColumnSpec::new(
                    "scan_lost_dropout",
                    T::I64,
                    "",
                    "points lost at random (`scan_dropout`)",
                ),
                ColumnSpec::new(
                    "scan_lost_holes",
                    T::I64,
                    "",
                    "points lost in the holes (`scan_holes` of `scan_hole_radius_cm`)",
                ),
                ColumnSpec::new(
                    "scan_path",
                    T::Str,
                    "",
                    "scan.ply, relative to the dataset root; null when none was made",
                ),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![
            FileSpec {
                name: CLOUD_FILE,
                doc: "binary little-endian PLY: float x y z (cm, the drape's frame) and nx ny nz (the face's unit normal), panel (index into the comment `panels`, the box mesh's panel order) and body_part (index into the comment `body_parts`; -1: none), each in the smallest of PLY's char, short and int that holds its values",
            },
            FileSpec {
                name: SCAN_FILE,
                doc: "with `scan_views`: what a depth scanner sees of the drape on its body (docs/points.md), binary little-endian PLY as points.ply (x y z with the depth noise, the face's normal, panel, body_part) and view (the camera, 0: the front; an integer as the labels; the comment `cameras` lists each one's eye, forward, right and up, and tan of half its field of view)",
            },
        ]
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
        let p = &self.params;
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(sample.id.clone()));
        row.insert("accepted".into(), Value::Bool(accepted));
        for (k, v) in [
            ("points", Value::I64(0)),
            ("area_cm2", Value::Null),
            ("panels", Value::I64(0)),
            ("cloud_path", Value::Null),
            ("scan_views", Value::I64(0)),
            ("scan_points", Value::I64(0)),
            ("scan_seen", Value::I64(0)),
            ("scan_lost_grazing", Value::I64(0)),
            ("scan_lost_dropout", Value::I64(0)),
            ("scan_lost_holes", Value::I64(0)),
            ("scan_path", Value::Null),
        ] {
            row.insert(k.into(), v);
        }
        let mut files = Vec::new();
        if (!accepted && !p.rejected) || (p.points == 0 && p.scan_views == 0) {
            return Ok(SampleOutput {
                row,
                ..Default::default()
            });
        }
        let seed = sample.params["seed"]
            .as_u64()
            .context("the sample has no seed")?;
        let labelled = LabelledDrape::read(ctx, mesh, drape)?;
        if p.points > 0 {
            let cloud = draw_cloud(&labelled, p.points, seed)?;
            row.insert("points".into(), Value::I64(p.points as i64));
            row.insert("area_cm2".into(), Value::F64(cloud.area_cm2));
            row.insert("panels".into(), Value::I64(cloud.panels_hit as i64));
            row.insert(
                "cloud_path".into(),
                Value::Str(format!("points/{}/{CLOUD_FILE}", sample.id)),
            );
            files.push(OutputFile {
                name: CLOUD_FILE.into(),
                bytes: cloud.ply,
            });
        }
        if p.scan_views > 0 {
            ctx.check_cancelled()?;
            let (body_path, _) = box_mesh_body_files(ctx, mesh)?;
            let body_m = read_mesh_file(&body_path)
                .with_context(|| format!("the body of {}", mesh.sample))?;
            // drapes are in cm, bodies in m
            let body = TriMesh {
                positions: body_m
                    .positions
                    .iter()
                    .map(|q| q.map(|x| 100.0 * x))
                    .collect(),
                faces: body_m.faces,
            };
            let scan = scan_cloud(&labelled, &body, p, seed)
                .with_context(|| format!("the scan of drapes/{}", drape.sample))?;
            for (k, v) in [
                ("scan_views", p.scan_views),
                ("scan_points", scan.points),
                ("scan_seen", scan.seen),
                ("scan_lost_grazing", scan.losses.grazing),
                ("scan_lost_dropout", scan.losses.dropout),
                ("scan_lost_holes", scan.losses.holes),
            ] {
                row.insert(k.into(), Value::I64(v as i64));
            }
            row.insert(
                "scan_path".into(),
                Value::Str(format!("points/{}/{SCAN_FILE}", sample.id)),
            );
            files.push(OutputFile {
                name: SCAN_FILE.into(),
                bytes: scan.ply,
            });
        }
        Ok(SampleOutput {
            files,
            row,
            ..Default::default()
        })
    }
}

/// A drape with what labels its points: the draped mesh (cm), each face's panel and each
/// vertex's body part as indices into their vocabularies (-1: none or unknown).
struct LabelledDrape {
    sample: String,
    /// The drape's file name (drape.ply or drape.obj).
    file: String,
    draped: TriMesh,
    face_panel: Vec<i32>,
    vertex_part: Vec<i32>,
    panels: Vec<String>,
}

impl LabelledDrape {
    /// Reads the drape and the box mesh's face panels and vertex body parts, checked against
    /// each other.
    fn read(ctx: &SampleContext, mesh: &SampleRef, drape: &SampleRef) -> anyhow::Result<Self> {
        let drape_path = ctx.input_mesh_file(drape, "drape")?;
        let draped = read_mesh_file(&drape_path)?;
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
        let face_panel = face_panels
            .iter()
            .map(|p| index_in(&panels, p.as_deref()))
            .collect();
        let vertex_part = vertex_parts
            .iter()
            .map(|p| index_in(&GARMENTCODE_BODY_PARTS, p.as_deref()))
            .collect();
        Ok(Self {
            sample: drape.sample.clone(),
            file: drape_path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            draped,
            face_panel,
            vertex_part,
            panels: panels.into_iter().map(String::from).collect(),
        })
    }

    /// The header comments every cloud of this drape carries: where it is from, the panels and
    /// the body parts its labels index.
    fn comments(&self, what: &str, seed: u64) -> Vec<String> {
        vec![
            format!(
                "garmentgen {what} of drapes/{}/{} (cm), seed {seed}",
                self.sample, self.file
            ),
            format!("panels {}", self.panels.join(" ")),
            format!("body_parts {}", GARMENTCODE_BODY_PARTS.join(" ")),
        ]
    }

    /// Points on the drape as binary PLY (f32): each with its normal, its face's panel and its
    /// nearest corner's body part, then the `extra` labels, under `comments`.
    fn cloud_ply(
        &self,
        positions: &[[f64; 3]],
        normals: &[[f64; 3]],
        faces: &[u32],
        corners: &[u32],
        extra: &[PointLabels],
        comments: &[String],
    ) -> anyhow::Result<Vec<u8>> {
        let panel: Vec<i32> = faces.iter().map(|&f| self.face_panel[f as usize]).collect();
        let body_part: Vec<i32> = corners
            .iter()
            .map(|&v| self.vertex_part[v as usize])
            .collect();
        let mut labels = vec![
            PointLabels {
                name: "panel",
                values: &panel,
            },
            PointLabels {
                name: "body_part",
                values: &body_part,
            },
        ];
        labels.extend(extra.iter().map(|l| PointLabels {
            name: l.name,
            values: l.values,
        }));
        let f32s =
            |v: &[[f64; 3]]| -> Vec<[f32; 3]> { v.iter().map(|p| p.map(|x| x as f32)).collect() };
        let comment_refs: Vec<&str> = comments.iter().map(String::as_str).collect();
        Ok(write_point_cloud(
            &f32s(positions),
            Some(&f32s(normals)),
            &labels,
            &comment_refs,
        )?)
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
fn draw_cloud(d: &LabelledDrape, n: usize, seed: u64) -> anyhow::Result<Cloud> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let drawn = sample_surface(&d.draped, n, || rng.random::<f64>())
        .with_context(|| format!("drapes/{}/{}", d.sample, d.file))?;
    let mut hit = vec![false; d.panels.len()];
    for &f in &drawn.faces {
        if let Ok(p) = usize::try_from(d.face_panel[f as usize]) {
            hit[p] = true;
        }
    }
    let ply = d.cloud_ply(
        &drawn.positions,
        &drawn.normals,
        &drawn.faces,
        &drawn.nearest_corners(&d.draped),
        &[],
        &d.comments("points", seed),
    )?;
    Ok(Cloud {
        ply,
        area_cm2: drawn.area,
        panels_hit: hit.iter().filter(|h| **h).count(),
    })
}

/// A scan-like cloud: its PLY, the points the views saw, those left, what was lost.
struct Scan {
    ply: Vec<u8>,
    seen: usize,
    points: usize,
    losses: ScanLosses,
}

/// What the scanner of `p` sees of the drape on `body` (cm), with its artefacts drawn from the
/// sample's seed (a stream of its own, apart from the uniform cloud's).
fn scan_cloud(
    d: &LabelledDrape,
    body: &TriMesh,
    p: &PointsParams,
    seed: u64,
) -> anyhow::Result<Scan> {
    let cameras = scanner_views(&d.draped, p.rig())?;
    let seen = cast(&d.draped, body, &cameras)?;
    let n_seen = seen.positions.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1);
    let (kept, losses) = corrupt(seen, &cameras, p.artefacts()?, || rng.random::<f64>())?;
    let view: Vec<i32> = kept.views.iter().map(|&v| v as i32).collect();
    let mut comments = d.comments("scan", seed);
    let fmt = |v: [f64; 3]| format!("{:.4} {:.4} {:.4}", v[0], v[1], v[2]);
    comments.push(format!(
        "cameras {} (per view: eye, forward, right, up, tan_half_fov; {} x {} pixels)",
        cameras.len(),
        p.scan_resolution,
        p.scan_resolution
    ));
    for (k, c) in cameras.iter().enumerate() {
        comments.push(format!(
            "camera {k} {} {} {} {} {:.6}",
            fmt(c.eye),
            fmt(c.forward),
            fmt(c.right),
            fmt(c.up),
            c.tan_half_fov
        ));
    }
    let ply = d.cloud_ply(
        &kept.positions,
        &kept.normals,
        &kept.faces,
        &kept.nearest_corners(&d.draped),
        &[PointLabels {
            name: "view",
            values: &view,
        }],
        &comments,
    )?;
    Ok(Scan {
        ply,
        seen: n_seen,
        points: kept.positions.len(),
        losses,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The depth error's model is one of two names, checked when the stage is made; at its
    /// default it is not in the parameters a cloud's fingerprint hashes.
    #[test]
    fn the_depth_noise_model_is_checked_and_hashed_only_when_set() {
        let with = |model: &str| PointsParams {
            scan_views: 2,
            scan_depth_noise_model: model.into(),
            ..PointsParams::default()
        };
        assert!(PointsStage::new(with("constant")).is_ok());
        assert!(PointsStage::new(with("kinect")).is_ok());
        let e = PointsStage::new(with("lidar")).err().unwrap().to_string();
        assert!(e.contains("stages.points.scan_depth_noise_model"), "{e}");
        let hashed = serde_json::to_value(PointsParams::default()).unwrap();
        assert!(hashed.get("scan_depth_noise_model").is_none(), "{hashed}");
        assert_eq!(
            serde_json::to_value(with("kinect")).unwrap()["scan_depth_noise_model"],
            "kinect"
        );
    }
}
