//! `garmentgen browse`: a static site over the dataset as it stands, opened from the file system
//! (no server): a table of every garment with filters, sorting and counts, charts of the
//! garments the filters leave (uPlot), the `stats` tables, and a page per garment (its renders,
//! its flat pattern, its design parameters, its body's measurements, its drape's numbers, the qc
//! verdict with every failed check, links to its files, the same design on its other body).
//!
//! The site lives in a folder of its own (by default `<dataset>/browse/`) and links the dataset's
//! files where they are. Its data is one table, a row per garment (the union of the garments of
//! meshes, drapes, qc and renders) and a column per value of the stages' tables
//! (`<stage>.<column>`; a design's values on both its garments, a body's measurements on every
//! garment on it), written column by column in files of [`CHUNK_ROWS`] rows
//! (`data/c<column>_<chunk>.js`, run as scripts, since a page opened from the file system may not
//! fetch files): the garment table loads the columns it shows and the ones a filter asks for, a
//! garment page one file of every column. Thumbnails are made once, and again only where the
//! render is newer.

use crate::runner::Pipeline;
use crate::stats::{self, StatsTable};
use anyhow::Context;
use garmentgen_core::artifact::{
    hash_bytes, path_in_dataset, write_atomic, write_atomic_if_changed,
};
use garmentgen_core::table::read_stage_table;
use garmentgen_quality::Reason;
use polars::prelude::{AnyValue, DataFrame, DataType};
use serde_json::{json, Value as Json};
use std::collections::{BTreeSet, HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Rows per data file.
pub const CHUNK_ROWS: usize = 2000;

/// Longest side of a thumbnail (px).
pub const THUMBNAIL_PX: u32 = 160;

/// The columns the garment table loads at once and shows, where the dataset has them; any other
/// column is loaded when a filter or the column picker asks for it.
pub const LIST_COLUMNS: &[&str] = &[
    "sample_id",
    "thumbnail",
    "body",
    "patterns.garment_type",
    "patterns.upper",
    "patterns.waistband",
    "patterns.bottom",
    "drapes.material",
    "qc.accepted",
    "qc.reason",
    "drapes.status",
    "drapes.frames",
    "drapes.time_s",
    "qc.body_intersections",
    "qc.self_intersections",
    "qc.slide_cm",
];

/// The stages whose tables make the garment table, with what their rows are keyed by.
const SOURCES: &[(&str, Key)] = &[
    ("patterns", Key::Design),
    ("meshes", Key::Garment),
    ("drapes", Key::Garment),
    ("qc", Key::Garment),
    ("renders", Key::Garment),
    ("points", Key::Garment),
    ("measurements", Key::Body),
];

/// What a stage table's `sample_id` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Key {
    /// A garment (a design on one body, or a garment of a specification folder).
    Garment,
    /// A design of the patterns stage (on both its bodies).
    Design,
    /// A body of the measurements stage (under every garment on it).
    Body,
}

/// How the pages show and filter a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    Str,
    Int,
    Float,
    Bool,
}

impl ColumnKind {
    fn name(self) -> &'static str {
        match self {
            ColumnKind::Str => "str",
            ColumnKind::Int => "int",
            ColumnKind::Float => "float",
            ColumnKind::Bool => "bool",
        }
    }
}

/// One column of the garment table: a value per garment (JSON null where there is none; a
/// non-finite float as the string "NaN", "inf" or "-inf").
#[derive(Clone, Debug)]
pub struct SiteColumn {
    /// `<stage>.<column>`, or a column of the garment itself (`sample_id`, `design`, `body`, ...).
    pub name: String,
    /// The stage it comes from, or `garment`.
    pub group: String,
    pub kind: ColumnKind,
    pub values: Vec<Json>,
}

/// The garment table: a row per garment, sorted by id.
#[derive(Clone, Debug)]
pub struct GarmentTable {
    pub ids: Vec<String>,
    pub columns: Vec<SiteColumn>,
}

impl GarmentTable {
    /// The column `name`.
    pub fn column(&self, name: &str) -> Option<&SiteColumn> {
        self.columns.iter().find(|c| c.name == name)
    }
}

/// What [`write_site`] wrote.
#[derive(Clone, Debug)]
pub struct SiteSummary {
    /// The overview and garment table; garment pages are `garment.html#<sample_id>` beside it.
    pub index: PathBuf,
    pub garments: usize,
    pub columns: usize,
    pub data_files: usize,
    pub thumbnails_made: usize,
    pub thumbnails_kept: usize,
}

/// A stage table and the row of each of its sample ids.
struct StageFrame {
    stage: &'static str,
    key: Key,
    df: DataFrame,
    rows: HashMap<String, usize>,
}

/// The garment-level facts every garment has: its design and body.
struct GarmentKeys {
    design: Option<String>,
    /// `mean`, `random` (the design's two fits) or `source` (a garment of a specification
    /// folder).
    body: &'static str,
    /// The body's sample id in measurements (null for a source garment).
    body_sample: Option<String>,
}

/// Writes the site into `out` (created where missing): see the module documentation.
pub fn write_site(p: &Pipeline, out: &Path) -> anyhow::Result<SiteSummary> {
    std::fs::create_dir_all(out).with_context(|| out.display().to_string())?;
    let mut table = garment_table(p)?;
    let thumbs = write_thumbnails(p, &table, &out.join("thumbs"))?;
    table.columns.insert(
        1,
        SiteColumn {
            name: "thumbnail".into(),
            group: "garment".into(),
            kind: ColumnKind::Str,
            values: thumbs.paths,
        },
    );
    let data_files = write_data(&table, &out.join("data"))?;
    let stats_tables = stats::dataset_stats(p)?;
    write_manifest(p, &table, out)?;
    let index = write_pages(p, &stats_tables, out)?;
    Ok(SiteSummary {
        index,
        garments: table.ids.len(),
        columns: table.columns.len(),
        data_files,
        thumbnails_made: thumbs.made,
        thumbnails_kept: thumbs.kept,
    })
}

/// The garment table of the dataset as it stands (see the module documentation); an error
/// where no stage has a table yet.
pub fn garment_table(p: &Pipeline) -> anyhow::Result<GarmentTable> {
    let frames = read_frames(p)?;
    let ids: Vec<String> = frames
        .iter()
        .filter(|f| f.key == Key::Garment)
        .flat_map(|f| f.rows.keys().cloned())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    if ids.is_empty() {
        anyhow::bail!(
            "{}: no garments yet (no table of meshes, drapes, qc or renders): run the pipeline first",
            p.root.display()
        );
    }
    let keys = garment_keys(&ids, &frames)?;
    let mut columns = own_columns(p, &ids, &keys, &frames)?;
    for f in &frames {
        columns.extend(stage_columns(f, &ids, &keys)?);
    }
    Ok(GarmentTable { ids, columns })
}

/// The tables of [`SOURCES`] that the dataset has, each with its rows by sample id.
fn read_frames(p: &Pipeline) -> anyhow::Result<Vec<StageFrame>> {
    let mut frames = Vec::new();
    for &(stage, key) in SOURCES {
        let Some(st) = p.stage(stage) else { continue };
        let path = p.root.join(stage).join(st.table().file);
        let Some(df) = read_stage_table(&path).with_context(|| path.display().to_string())? else {
            continue;
        };
        let ids = garmentgen_core::table::str_column(&df, "sample_id")
            .with_context(|| path.display().to_string())?;
        let mut rows = HashMap::with_capacity(ids.len());
        for (i, id) in ids.into_iter().enumerate() {
            let id = id.with_context(|| format!("{}: row {i} has no sample_id", path.display()))?;
            rows.insert(id, i);
        }
        frames.push(StageFrame {
            stage,
            key,
            df,
            rows,
        });
    }
    Ok(frames)
}

/// Each garment's design and body: `<design>_mean` and `<design>_random` are a design's two
/// fits (its random body is the design's `random_body`); any other id is a garment of a
/// specification folder.
fn garment_keys(ids: &[String], frames: &[StageFrame]) -> anyhow::Result<Vec<GarmentKeys>> {
    let patterns = frames.iter().find(|f| f.stage == "patterns");
    let random_body = match patterns {
        Some(f) => Some(
            garmentgen_core::table::str_column(&f.df, "random_body")
                .context("patterns/designs.parquet")?,
        ),
        None => None,
    };
    Ok(ids
        .iter()
        .map(|id| {
            let fit = id.rsplit_once('_').and_then(|(design, body)| {
                let row = *patterns?.rows.get(design)?;
                match body {
                    "mean" => Some((design, "mean", Some("mean".to_string()))),
                    "random" => Some((
                        design,
                        "random",
                        random_body.as_ref().and_then(|b| b[row].clone()),
                    )),
                    _ => None,
                }
            });
            match fit {
                Some((design, body, body_sample)) => GarmentKeys {
                    design: Some(design.to_string()),
                    body,
                    body_sample,
                },
                None => GarmentKeys {
                    design: None,
                    body: "source",
                    body_sample: None,
                },
            }
        })
        .collect())
}

/// The garment's own columns: its id, design, body, the body's sample, the same design on its
/// other body, its flat pattern and its files (relative to the dataset root, where they exist).
fn own_columns(
    p: &Pipeline,
    ids: &[String],
    keys: &[GarmentKeys],
    frames: &[StageFrame],
) -> anyhow::Result<Vec<SiteColumn>> {
    let id_set: HashSet<&str> = ids.iter().map(String::as_str).collect();
    let other_body = keys
        .iter()
        .map(|k| {
            let other = match k.body {
                "mean" => "random",
                "random" => "mean",
                _ => return Json::Null,
            };
            match &k.design {
                Some(d) if id_set.contains(format!("{d}_{other}").as_str()) => {
                    Json::String(format!("{d}_{other}"))
                }
                _ => Json::Null,
            }
        })
        .collect();
    let mut pattern_svg = Vec::with_capacity(ids.len());
    let mut files = Vec::with_capacity(ids.len());
    for (id, k) in ids.iter().zip(keys) {
        let f = garment_files(p, id, k, frames)?;
        pattern_svg.push(
            f.iter()
                .find(|f| f.ends_with("pattern.svg"))
                .map_or(Json::Null, |f| Json::String(f.clone())),
        );
        files.push(if f.is_empty() {
            Json::Null
        } else {
            Json::String(f.join(","))
        });
    }
    let text = |name: &str, values: Vec<Json>| SiteColumn {
        name: name.into(),
        group: "garment".into(),
        kind: ColumnKind::Str,
        values,
    };
    let opt = |v: &Option<String>| v.clone().map_or(Json::Null, Json::String);
    Ok(vec![
        text(
            "sample_id",
            ids.iter().map(|i| Json::String(i.clone())).collect(),
        ),
        text("design", keys.iter().map(|k| opt(&k.design)).collect()),
        text(
            "body",
            keys.iter().map(|k| Json::String(k.body.into())).collect(),
        ),
        text(
            "body_sample",
            keys.iter().map(|k| opt(&k.body_sample)).collect(),
        ),
        text("other_body_garment", other_body),
        text("pattern_svg", pattern_svg),
        text("files", files),
    ])
}

/// A garment's files that exist, relative to the dataset root: its specification, box mesh and
/// flat pattern (meshes), its drape, its renders, its point cloud, its design's parameters, its
/// body's measurements.
fn garment_files(
    p: &Pipeline,
    id: &str,
    keys: &GarmentKeys,
    frames: &[StageFrame],
) -> anyhow::Result<Vec<String>> {
    let mut out = Vec::new();
    let mut add = |rel: String| {
        if p.root.join(&rel).is_file() && !out.contains(&rel) {
            out.push(rel);
        }
    };
    let folder = |stage: &str, sample: &str| {
        let f = p
            .stage(stage)
            .map_or_else(|| sample.to_string(), |s| s.sample_folder(sample));
        format!("{stage}/{f}")
    };
    let meshes = folder("meshes", id);
    for name in [
        "specification.json",
        "box_mesh.ply",
        "box_mesh.obj",
        "pattern.svg",
        "pattern.png",
    ] {
        add(format!("{meshes}/{name}"));
    }
    for name in ["drape.ply", "drape.obj"] {
        add(format!("{}/{name}", folder("drapes", id)));
    }
    if let Some(f) = frames.iter().find(|f| f.stage == "renders") {
        if let Some(&row) = f.rows.get(id) {
            if let Some(images) = f.df.column("images")?.str()?.get(row) {
                images.split(',').for_each(|i| add(i.to_string()));
            }
        }
    }
    add(format!("{}/points.ply", folder("points", id)));
    if let Some(d) = &keys.design {
        add(format!("{}/design_params.yaml", folder("patterns", d)));
    }
    if let Some(b) = &keys.body_sample {
        add(format!("{}/measurements.yaml", folder("measurements", b)));
    }
    Ok(out)
}

/// The columns of one stage table, `<stage>.<column>`, a value per garment through its key.
fn stage_columns(
    f: &StageFrame,
    ids: &[String],
    keys: &[GarmentKeys],
) -> anyhow::Result<Vec<SiteColumn>> {
    let rows: Vec<Option<usize>> = ids
        .iter()
        .zip(keys)
        .map(|(id, k)| match f.key {
            Key::Garment => f.rows.get(id).copied(),
            Key::Design => k.design.as_ref().and_then(|d| f.rows.get(d).copied()),
            Key::Body => k.body_sample.as_ref().and_then(|b| f.rows.get(b).copied()),
        })
        .collect();
    let mut out = Vec::new();
    for name in f.df.get_column_names() {
        if name.as_str() == "sample_id" {
            continue;
        }
        let (kind, values) = column_values(&f.df, name.as_str())
            .with_context(|| format!("{} table, column {name}", f.stage))?;
        out.push(SiteColumn {
            name: format!("{}.{name}", f.stage),
            group: f.stage.into(),
            kind,
            values: rows
                .iter()
                .map(|r| r.map_or(Json::Null, |r| values[r].clone()))
                .collect(),
        });
    }
    Ok(out)
}

/// A float as JSON: a number, or "NaN", "inf", "-inf" (JSON has no such numbers).
fn float_json(v: f64) -> Json {
    if v.is_finite() {
        json!(v)
    } else if v.is_nan() {
        Json::String("NaN".into())
    } else if v > 0.0 {
        Json::String("inf".into())
    } else {
        Json::String("-inf".into())
    }
}

/// A column of a table as JSON values, with how the pages treat it; a column of another type
/// (a list, a date) as its text.
fn column_values(df: &DataFrame, name: &str) -> anyhow::Result<(ColumnKind, Vec<Json>)> {
    let c = df.column(name)?;
    let dtype = c.dtype().clone();
    if dtype.is_bool() {
        let a = c.bool()?;
        return Ok((
            ColumnKind::Bool,
            a.iter().map(|v| v.map_or(Json::Null, Json::Bool)).collect(),
        ));
    }
    if dtype.is_integer() {
        let cast = c.cast(&DataType::Int64)?;
        let a = cast.i64()?;
        return Ok((
            ColumnKind::Int,
            a.iter()
                .map(|v| v.map_or(Json::Null, |v| json!(v)))
                .collect(),
        ));
    }
    if dtype.is_float() {
        let cast = c.cast(&DataType::Float64)?;
        let a = cast.f64()?;
        return Ok((
            ColumnKind::Float,
            a.iter().map(|v| v.map_or(Json::Null, float_json)).collect(),
        ));
    }
    if dtype.is_string() {
        let a = c.str()?;
        return Ok((
            ColumnKind::Str,
            a.iter()
                .map(|v| v.map_or(Json::Null, |s| Json::String(s.to_string())))
                .collect(),
        ));
    }
    let mut values = Vec::with_capacity(c.len());
    for i in 0..c.len() {
        values.push(match c.get(i)? {
            AnyValue::Null => Json::Null,
            v => Json::String(v.to_string()),
        });
    }
    Ok((ColumnKind::Str, values))
}

/// The thumbnail column and what [`write_thumbnails`] did.
struct Thumbnails {
    /// Per garment: its thumbnail, relative to the site folder (null: no front render).
    paths: Vec<Json>,
    made: usize,
    kept: usize,
}

/// The file name of a garment's thumbnail: its id where that is a plain file name, else the id
/// made plain with a hash of it (ids of specification folders may hold `/`).
fn thumbnail_name(id: &str) -> String {
    let mut plain: String = id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if plain.starts_with('.') {
        plain.replace_range(0..1, "_");
    }
    if plain == id {
        format!("{id}.png")
    } else {
        format!("{plain}-{}.png", &hash_bytes(id.as_bytes())[..12])
    }
}

/// Whether `made` was written after `source` was (false where either time cannot be read).
fn newer_than(made: &Path, source: &Path) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    matches!((modified(made), modified(source)), (Some(m), Some(s)) if m >= s)
}

/// A thumbnail ([`THUMBNAIL_PX`]) of every garment's front render in `dir`, made where it is
/// missing or older than the render; thumbnails of garments no longer rendered are removed.
fn write_thumbnails(p: &Pipeline, table: &GarmentTable, dir: &Path) -> anyhow::Result<Thumbnails> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let images = table.column("renders.images");
    let mut out = Thumbnails {
        paths: Vec::with_capacity(table.ids.len()),
        made: 0,
        kept: 0,
    };
    let mut wanted = HashSet::new();
    for (i, id) in table.ids.iter().enumerate() {
        let front = images
            .and_then(|c| c.values[i].as_str())
            .and_then(|s| s.split(',').find(|f| f.ends_with("render_front.png")));
        let Some(front) = front else {
            out.paths.push(Json::Null);
            continue;
        };
        let source = path_in_dataset(&p.root, front)
            .map_err(|e| anyhow::anyhow!("renders/renders.parquet: `images` of {id}: {e}"))?;
        let name = thumbnail_name(id);
        let path = dir.join(&name);
        if newer_than(&path, &source) {
            out.kept += 1;
        } else {
            let bytes = std::fs::read(&source).with_context(|| source.display().to_string())?;
            let img = garmentgen_render::gpu::Image::from_png(&bytes)
                .map_err(|e| anyhow::anyhow!("{}: {e}", source.display()))?;
            write_atomic(&path, &img.thumbnail(THUMBNAIL_PX).to_png())
                .with_context(|| path.display().to_string())?;
            out.made += 1;
        }
        out.paths.push(Json::String(format!("thumbs/{name}")));
        wanted.insert(name);
    }
    remove_others(dir, &wanted, |n| n.ends_with(".png"))?;
    Ok(out)
}

/// Removes the files of `dir` that `matches` but `keep` does not hold (what an earlier,
/// larger dataset left).
fn remove_others(
    dir: &Path,
    keep: &HashSet<String>,
    matches: impl Fn(&str) -> bool,
) -> anyhow::Result<()> {
    for e in std::fs::read_dir(dir).with_context(|| dir.display().to_string())? {
        let e = e.with_context(|| dir.display().to_string())?;
        let name = e.file_name().to_string_lossy().into_owned();
        if matches(&name) && !keep.contains(&name) {
            let path = e.path();
            std::fs::remove_file(&path).with_context(|| path.display().to_string())?;
        }
    }
    Ok(())
}

/// One chunk of a column as the pages read it: a string column as a dictionary and codes (-1:
/// null), any other as its values.
fn encode_chunk(kind: ColumnKind, values: &[Json]) -> Json {
    if kind != ColumnKind::Str {
        return Json::Array(values.to_vec());
    }
    let mut dict: Vec<&str> = Vec::new();
    let mut index: HashMap<&str, i64> = HashMap::new();
    let codes: Vec<i64> = values
        .iter()
        .map(|v| match v.as_str() {
            None => -1,
            Some(s) => *index.entry(s).or_insert_with(|| {
                dict.push(s);
                dict.len() as i64 - 1
            }),
        })
        .collect();
    json!({"d": dict, "c": codes})
}

/// The column files `data/c<column>_<chunk>.js`, each a call `GG.chunk(column, chunk, values)`;
/// files of an earlier, larger table are removed. Returns how many it wrote.
fn write_data(table: &GarmentTable, dir: &Path) -> anyhow::Result<usize> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let mut written = HashSet::new();
    for (ci, col) in table.columns.iter().enumerate() {
        for (k, chunk) in col.values.chunks(CHUNK_ROWS).enumerate() {
            let name = format!("c{ci}_{k}.js");
            let text = format!("GG.chunk({ci},{k},{});\n", encode_chunk(col.kind, chunk));
            let path = dir.join(&name);
            // a file that holds the same data already stays as it is
            write_atomic_if_changed(&path, text.as_bytes())
                .with_context(|| path.display().to_string())?;
            written.insert(name);
        }
    }
    remove_others(dir, &written, |n| n.starts_with('c') && n.ends_with(".js"))?;
    Ok(written.len())
}

/// How the site reaches the dataset's files: a relative path where the site is inside the
/// dataset root, else the root's `file://` address; ends with `/`.
fn root_address(site: &Path, root: &Path) -> anyhow::Result<String> {
    let site = site
        .canonicalize()
        .with_context(|| site.display().to_string())?;
    let root = root
        .canonicalize()
        .with_context(|| root.display().to_string())?;
    Ok(match site.strip_prefix(&root) {
        Ok(inside) => "../".repeat(inside.components().count()),
        Err(_) => {
            let text = root.display().to_string();
            let escaped = text
                .replace('%', "%25")
                .replace(' ', "%20")
                .replace('#', "%23")
                .replace('?', "%3F");
            format!("file://{escaped}/")
        }
    })
}

/// The qc column a failed check reads and the `[stages.qc]` parameter it is judged against
/// (none: an upstream failure, whose message is `qc.detail`).
fn check_measure(r: Reason) -> (&'static str, Option<&'static str>) {
    match r {
        Reason::StaticEquilibrium => ("qc.drape_status", Some("require_static")),
        Reason::SlidDown => ("qc.slide_cm", Some("max_slide_cm")),
        Reason::ClothBodyIntersection => ("qc.body_intersections", Some("max_body_intersections")),
        Reason::ClothSelfIntersection => ("qc.self_intersections", Some("max_self_intersections")),
        Reason::MeshGeneration
        | Reason::SimulationTimeout
        | Reason::NonFinite
        | Reason::Crashes => ("qc.detail", None),
    }
}

/// `data/manifest.js`: the table's size and columns, which ones the garment table shows, how to
/// reach the dataset, each stage's parameters (the qc limits a verdict was judged by), and what
/// each qc check reads.
fn write_manifest(p: &Pipeline, table: &GarmentTable, site: &Path) -> anyhow::Result<()> {
    let columns: Vec<Json> = table
        .columns
        .iter()
        .map(|c| json!({"name": c.name, "group": c.group, "kind": c.kind.name()}))
        .collect();
    let list: Vec<&str> = LIST_COLUMNS
        .iter()
        .copied()
        .filter(|n| table.column(n).is_some())
        .collect();
    let params: serde_json::Map<String, Json> = p
        .stages()
        .iter()
        .map(|s| (s.name().to_string(), s.params()))
        .collect();
    let checks: Vec<Json> = Reason::ALL
        .iter()
        .map(|&r| {
            let (column, limit) = check_measure(r);
            json!({"reason": r.key(), "doc": r.doc(), "column": column, "limit": limit})
        })
        .collect();
    let manifest = json!({
        "checks": checks,
        "rows": table.ids.len(),
        "chunk_rows": CHUNK_ROWS,
        "columns": columns,
        "list": list,
        "root": root_address(site, &p.root)?,
        "dataset": p.root.display().to_string(),
        "params": params,
    });
    let path = site.join("data/manifest.js");
    write_atomic(&path, format!("GG.setManifest({manifest});\n").as_bytes())
        .with_context(|| path.display().to_string())
}

/// The site's script and style sheet, and the chart library the garment table draws its charts
/// with (uPlot, MIT, by Leon Sorokin: src/browse/vendor/).
const SITE_FILES: &[(&str, &str)] = &[
    ("site.js", include_str!("browse/site.js")),
    ("site.css", include_str!("browse/site.css")),
    ("uplot.js", include_str!("browse/vendor/uPlot.iife.min.js")),
    ("uplot.css", include_str!("browse/vendor/uPlot.min.css")),
    ("uplot.LICENSE", include_str!("browse/vendor/uPlot.LICENSE")),
];

/// The head of both pages: the styles, the scripts and the manifest.
fn page_head(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{}</title>\
         <link rel=\"stylesheet\" href=\"uplot.css\"><link rel=\"stylesheet\" href=\"site.css\">\
         <script src=\"uplot.js\"></script><script src=\"site.js\"></script>\
         <script src=\"data/manifest.js\"></script></head>\n",
        stats::escape_html(title)
    )
}

/// `index.html` (the garment table, its charts and the `stats` tables) and `garment.html` (a
/// garment's page, the garment named after `#`), with the scripts and style sheets; returns
/// index.html's path.
fn write_pages(p: &Pipeline, tables: &[StatsTable], site: &Path) -> anyhow::Result<PathBuf> {
    let mut index = page_head("garmentgen dataset");
    index += "<body data-page=\"list\">\n<h1>garmentgen dataset</h1>\n";
    index += &format!(
        "<p>dataset: <code>{}</code></p>\n",
        stats::escape_html(&p.root.display().to_string())
    );
    index += "<h2>garments</h2>\n<div id=\"filters\"></div>\n<p id=\"count\">loading…</p>\n\
              <div id=\"pager\"></div>\n<table id=\"garments\"></table>\n\
              <h2>charts of the garments the filters leave</h2>\n<div id=\"charts\"></div>\n\
              <h2>the dataset in numbers (garmentgen stats)</h2>\n";
    for t in tables {
        index += &format!(
            "<h3>{}</h3>\n{}\n",
            stats::escape_html(&t.title),
            stats::html_table(&t.df)
        );
    }
    index += "<script>GG.start();</script>\n</body></html>\n";
    let garment = page_head("garmentgen garment")
        + "<body data-page=\"garment\">\n<p><a href=\"index.html\">all garments</a></p>\n\
           <div id=\"garment\">loading…</div>\n<script>GG.start();</script>\n</body></html>\n";
    let pages = [
        ("index.html", index.as_str()),
        ("garment.html", garment.as_str()),
    ];
    for (name, text) in pages.iter().chain(SITE_FILES) {
        let path = site.join(name);
        write_atomic(&path, text.as_bytes()).with_context(|| path.display().to_string())?;
    }
    Ok(site.join("index.html"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_string_chunk_is_a_dictionary_and_codes() {
        let v = [json!("dress"), Json::Null, json!("skirt"), json!("dress")];
        assert_eq!(
            encode_chunk(ColumnKind::Str, &v),
            json!({"d": ["dress", "skirt"], "c": [0, -1, 1, 0]})
        );
        let n = [json!(1.5), Json::Null, json!("NaN")];
        assert_eq!(
            encode_chunk(ColumnKind::Float, &n),
            json!([1.5, null, "NaN"])
        );
    }

    #[test]
    fn thumbnail_names_are_plain_and_distinct() {
        assert_eq!(thumbnail_name("design_00001_mean"), "design_00001_mean.png");
        let a = thumbnail_name("gcd/a b");
        let b = thumbnail_name("gcd_a b");
        assert!(a.starts_with("gcd_a_b-") && a.ends_with(".png"), "{a}");
        assert_ne!(a, b);
        assert!(!thumbnail_name(".").starts_with('.'));
    }

    #[test]
    fn non_finite_floats_are_named() {
        assert_eq!(float_json(f64::NAN), json!("NaN"));
        assert_eq!(float_json(f64::INFINITY), json!("inf"));
        assert_eq!(float_json(-f64::INFINITY), json!("-inf"));
        assert_eq!(float_json(2.5), json!(2.5));
    }

    #[test]
    fn the_root_is_relative_from_inside_and_absolute_from_outside() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path().join("data set");
        let inside = root.join("browse");
        let outside = dir.path().join("site");
        std::fs::create_dir_all(&inside).unwrap();
        std::fs::create_dir_all(&outside).unwrap();
        assert_eq!(root_address(&inside, &root).unwrap(), "../");
        let abs = root_address(&outside, &root).unwrap();
        assert!(
            abs.starts_with("file:///") && abs.ends_with("data%20set/"),
            "{abs}"
        );
    }
}
