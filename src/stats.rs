//! `garmentgen stats`: polars queries over the stage tables and ledgers of a dataset, as tables.
//!
//! Every table is computed from the files on disk (stage tables, ledgers), so it says what a
//! reader of the dataset would find. A stage that has not run yet contributes nothing.
//!
//! The group aggregations are polars' eager ones, which polars marks deprecated in favour of its
//! lazy engine: the lazy engine is a build of its own (polars-lazy, -plan, -expr, -stream) that
//! nothing else here needs, for tables of at most a few hundred thousand rows.
#![allow(deprecated)]

use crate::runner::{Decision, Pipeline};
use anyhow::Context;
use garmentgen_core::artifact::write_atomic;
use garmentgen_core::table::str_column;
use garmentgen_quality::{judge, DrapeMeasures, Reason, Thresholds};
use garmentgen_render::chart::{bar_chart, histogram, Bar, ChartError, ChartImage};
use garmentgen_render::png_bytes;
use polars::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// One table of the report.
pub struct StatsTable {
    pub title: String,
    pub df: DataFrame,
}

/// Measurements summarised by `stats` (cm, GarmentCode's keys).
pub const SUMMARISED_MEASUREMENTS: [&str; 8] = [
    "height",
    "bust",
    "underbust",
    "waist",
    "hips",
    "arm_length",
    "shoulder_w",
    "leg_circ",
];

/// A stage table with the partitions of sharded runs, if there is any of it.
fn read_if_present(path: &Path) -> anyhow::Result<Option<DataFrame>> {
    garmentgen_core::table::read_stage_table(path).with_context(|| path.display().to_string())
}

/// The garment type of a garment id: its design's, for the designs of the patterns stage
/// (`<design>_mean`, `<design>_random`), else `source` (GarmentCode patterns from a folder).
fn garment_types(ids: &[Option<String>], designs: &HashMap<String, String>) -> Vec<String> {
    ids.iter()
        .map(|id| {
            let id = id.as_deref().unwrap_or_default();
            id.rsplit_once('_')
                .and_then(|(design, _)| designs.get(design))
                .cloned()
                .unwrap_or_else(|| "source".into())
        })
        .collect()
}

/// A failure message with its particulars (numbers, paths, quoted names) taken out, so that
/// failures of one kind count together.
pub fn failure_kind(reason: &str) -> String {
    let last = reason.rsplit(": ").next().unwrap_or(reason);
    let mut out = String::new();
    let mut in_quote = false;
    for c in last.chars() {
        match c {
            '"' => {
                in_quote = !in_quote;
                if in_quote {
                    out.push_str("\"…\"");
                }
            }
            _ if in_quote => {}
            '0'..='9' => {
                if !out.ends_with('#') {
                    out.push('#');
                }
            }
            '.' if out.ends_with('#') => {}
            _ => out.push(c),
        }
    }
    out.trim().to_string()
}

/// Counts per group of `keys`, sorted, with the share of all rows.
fn counts(df: &DataFrame, keys: &[&str]) -> PolarsResult<DataFrame> {
    let n = df.height().max(1) as f64;
    let mut ones = df.select(keys.iter().copied())?;
    ones.with_column(Column::new("count".into(), vec![1u64; df.height()]))?;
    let mut out = ones
        .group_by(keys.iter().copied())?
        .select(["count"])
        .sum()?;
    out.rename("count_sum", "count".into())?;
    let share: Float64Chunked = out
        .column("count")?
        .cast(&DataType::Float64)?
        .f64()?
        .apply_values(|c| 100.0 * c / n);
    out.with_column(
        share
            .into_series()
            .with_name("percent".into())
            .into_column(),
    )?;
    out.sort(keys.iter().copied(), SortMultipleOptions::default())
}

/// The report: a list of titled tables.
pub fn dataset_stats(p: &Pipeline) -> anyhow::Result<Vec<StatsTable>> {
    let mut out = ledger_tables(p)?;
    let root = &p.root;
    let design_type = design_tables(root, &mut out)?;
    drape_tables(root, &design_type, &mut out)?;
    qc_tables(root, &design_type, &mut out)?;
    garmentcodedata_check_tables(root, &design_type, &mut out)?;
    render_tables(root, &mut out)?;
    measurement_tables(root, &mut out)?;
    out.push(disk_table(root, &p.stage_names())?);
    Ok(out)
}

/// Per stage what the ledgers say (as `status` does): samples ok, failed and pending, and the
/// failures by kind.
fn ledger_tables(p: &Pipeline) -> anyhow::Result<Vec<StatsTable>> {
    let mut out = Vec::new();
    let status = p.status()?;
    let mut stage_names = Vec::new();
    let mut up_to_date = Vec::new();
    let mut failed = Vec::new();
    let mut pending = Vec::new();
    let mut fail_stage = Vec::new();
    let mut fail_kind = Vec::new();
    for s in &status {
        let n = |d: &Decision| s.by_decision.get(d).map_or(0, Vec::len) as u64;
        let total: u64 = s.by_decision.values().map(|v| v.len() as u64).sum();
        stage_names.push(s.stage.clone());
        up_to_date.push(n(&Decision::UpToDate));
        failed.push(n(&Decision::KeptFailure));
        pending.push(total - n(&Decision::UpToDate) - n(&Decision::KeptFailure));
        for (_, reason) in &s.failures {
            fail_stage.push(s.stage.clone());
            fail_kind.push(failure_kind(reason));
        }
    }
    let ok_rate: Vec<f64> = up_to_date
        .iter()
        .zip(&failed)
        .map(|(&o, &f)| {
            if o + f == 0 {
                f64::NAN
            } else {
                100.0 * o as f64 / (o + f) as f64
            }
        })
        .collect();
    out.push(StatsTable {
        title: "samples per stage (ok among finished)".into(),
        df: df!(
            "stage" => stage_names,
            "ok" => up_to_date,
            "failed" => failed,
            "pending" => pending,
            "ok_percent" => ok_rate,
        )?,
    });
    if !fail_stage.is_empty() {
        let df = df!("stage" => fail_stage, "failure" => fail_kind)?;
        out.push(StatsTable {
            title: "failures per stage, by kind".into(),
            df: counts(&df, &["stage", "failure"])?,
        });
    }

    Ok(out)
}

/// The designs by garment type; returns each design's garment type, for the tables after.
fn design_tables(
    root: &Path,
    out: &mut Vec<StatsTable>,
) -> anyhow::Result<HashMap<String, String>> {
    let designs = read_if_present(&root.join("patterns/designs.parquet"))?;
    let mut design_type = HashMap::new();
    if let Some(d) = &designs {
        let ids = str_column(d, "sample_id")?;
        let types = str_column(d, "garment_type")?;
        for (i, t) in ids.into_iter().zip(types) {
            if let (Some(i), Some(t)) = (i, t) {
                design_type.insert(i, t);
            }
        }
        out.push(StatsTable {
            title: "designs by garment type".into(),
            df: counts(d, &["garment_type"])?,
        });
    }
    Ok(design_type)
}

/// The drapes by garment type and material, and their times and frames by garment type.
fn drape_tables(
    root: &Path,
    design_type: &HashMap<String, String>,
    out: &mut Vec<StatsTable>,
) -> anyhow::Result<()> {
    if let Some(mut drapes) = read_if_present(&root.join("drapes/drapes.parquet"))? {
        let types = garment_types(&str_column(&drapes, "sample_id")?, design_type);
        drapes.with_column(Column::new("garment_type".into(), types))?;
        out.push(StatsTable {
            title: "drapes by garment type and material".into(),
            df: counts(&drapes, &["garment_type", "material"])?,
        });
        // stable groups: the three aggregations list the types in one order
        let by = drapes.group_by_stable(["garment_type"])?;
        let agg = by.select(["time_s", "frames"]);
        let (mean, median) = (agg.mean()?, agg.median()?);
        let p95 = agg.quantile(0.95, QuantileMethod::Linear)?;
        let col = |df: &DataFrame, i: usize, name: &str| -> PolarsResult<Column> {
            let mut c = df.columns()[i].clone();
            c.rename(name.into());
            c.cast(&DataType::Float64)
        };
        let df = DataFrame::new_infer_height(vec![
            mean.column("garment_type")?.clone(),
            col(&mean, 1, "time_s_mean")?,
            col(&median, 1, "time_s_median")?,
            col(&p95, 1, "time_s_p95")?,
            col(&mean, 2, "frames_mean")?,
            col(&median, 2, "frames_median")?,
            col(&p95, 2, "frames_p95")?,
        ])?
        .sort(["garment_type"], SortMultipleOptions::default())?;
        out.push(StatsTable {
            title: "drape wall time (s) and frames by garment type".into(),
            df,
        });
    }
    Ok(())
}

/// The qc's verdicts by garment type, and its rejections by reason.
fn qc_tables(
    root: &Path,
    design_type: &HashMap<String, String>,
    out: &mut Vec<StatsTable>,
) -> anyhow::Result<()> {
    if let Some(mut qc) = read_if_present(&root.join("qc/qc.parquet"))? {
        let types = garment_types(&str_column(&qc, "sample_id")?, design_type);
        qc.with_column(Column::new("garment_type".into(), types))?;
        let accepted = qc.column("accepted")?.bool()?.clone();
        let types = str_column(&qc, "garment_type")?;
        let mut per: BTreeMap<String, (u64, u64)> = BTreeMap::new();
        for (i, t) in types.iter().enumerate() {
            let a = accepted.get(i);
            let e = per.entry(t.clone().unwrap_or_default()).or_default();
            e.0 += 1;
            e.1 += u64::from(a == Some(true));
        }
        let all = per.values().fold((0, 0), |s, v| (s.0 + v.0, s.1 + v.1));
        per.insert("all".into(), all);
        let (names, vals): (Vec<String>, Vec<(u64, u64)>) = per.into_iter().unzip();
        out.push(StatsTable {
            title: "qc: accepted garments by garment type".into(),
            df: df!(
                "garment_type" => names,
                "garments" => vals.iter().map(|v| v.0).collect::<Vec<_>>(),
                "accepted" => vals.iter().map(|v| v.1).collect::<Vec<_>>(),
                "accepted_percent" => vals.iter().map(|v| 100.0 * v.1 as f64 / v.0.max(1) as f64).collect::<Vec<_>>(),
            )?,
        });
        let accepted = qc.column("accepted")?.bool()?.clone();
        let rejected = qc.filter(&!&accepted)?;
        if rejected.height() > 0 {
            out.push(StatsTable {
                title: "qc: rejections by reason (the first failed check)".into(),
                df: counts(&rejected, &["reason"])?,
            });
            out.push(StatsTable {
                title: "qc: rejections by garment type and reason".into(),
                df: counts(&rejected, &["garment_type", "reason"])?,
            });
        }
    }
    Ok(())
}

/// Drapes slower than this (wall s, one thread each) are counted apart: the study's goal is none.
pub const SLOW_DRAPE_S: f64 = 120.0;

/// One garment under GarmentCodeData's checks, from its qc row. A garment without a drape fails
/// by its upstream reason (the time limit, or another: box mesh, crash); with one, by every check
/// it misses. Missing intersection counts on a drape are a failure, never a pass.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct GcdVerdict {
    passed: bool,
    not_static: bool,
    body_over: bool,
    self_over: bool,
    time_limit: bool,
    other_failure: bool,
}

fn gcd_verdict(
    qc_reason: Option<&str>,
    drape_status: Option<&str>,
    body_intersections: Option<i64>,
    self_intersections: Option<i64>,
) -> GcdVerdict {
    let Some(status) = drape_status else {
        let time_limit = qc_reason == Some(Reason::SimulationTimeout.key());
        return GcdVerdict {
            time_limit,
            other_failure: !time_limit,
            ..GcdVerdict::default()
        };
    };
    // a missing count on a drape fails: it is judged as over any limit
    let count = |n: Option<i64>| n.and_then(|n| u64::try_from(n).ok()).unwrap_or(u64::MAX);
    let measures = DrapeMeasures {
        is_static: status == "static",
        body_intersections: count(body_intersections),
        self_intersections: count(self_intersections),
        slide_cm: None,
        non_finite_vertices: 0,
    };
    let reasons = judge(&measures, &Thresholds::garmentcodedata());
    let other_failure = qc_reason == Some(Reason::NonFinite.key());
    GcdVerdict {
        passed: reasons.is_empty() && !other_failure,
        not_static: reasons.contains(&Reason::StaticEquilibrium),
        body_over: reasons.contains(&Reason::ClothBodyIntersection),
        self_over: reasons.contains(&Reason::ClothSelfIntersection),
        time_limit: false,
        other_failure,
    }
}

/// The counts of one row of the GarmentCodeData table.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
struct GcdTally {
    drapes: u64,
    passed: u64,
    passed_on_second_attempt: u64,
    not_static: u64,
    body_over: u64,
    self_over: u64,
    time_limit: u64,
    other_failure: u64,
    slow: u64,
    qc_accepted: u64,
}

impl GcdTally {
    fn add(&mut self, v: GcdVerdict, second_attempt: bool, slow: bool, qc_accepted: bool) {
        self.drapes += 1;
        self.passed += u64::from(v.passed);
        self.passed_on_second_attempt += u64::from(v.passed && second_attempt);
        self.not_static += u64::from(v.not_static);
        self.body_over += u64::from(v.body_over);
        self.self_over += u64::from(v.self_over);
        self.time_limit += u64::from(v.time_limit);
        self.other_failure += u64::from(v.other_failure);
        self.slow += u64::from(slow);
        self.qc_accepted += u64::from(qc_accepted);
    }
}

/// Per group, then `all`, the counts as a table.
fn gcd_table(
    key_name: &str,
    per: &BTreeMap<String, GcdTally>,
    all: &GcdTally,
) -> PolarsResult<DataFrame> {
    let rows: Vec<(&str, &GcdTally)> = per
        .iter()
        .map(|(k, t)| (k.as_str(), t))
        .chain([("all", all)])
        .collect();
    let n = |f: fn(&GcdTally) -> u64| rows.iter().map(|(_, t)| f(t)).collect::<Vec<u64>>();
    let pct = |f: fn(&GcdTally) -> u64| {
        rows.iter()
            .map(|(_, t)| (1000.0 * f(t) as f64 / t.drapes.max(1) as f64).round() / 10.0)
            .collect::<Vec<f64>>()
    };
    df!(
        key_name => rows.iter().map(|(k, _)| *k).collect::<Vec<_>>(),
        "drapes" => n(|t| t.drapes),
        "pass" => n(|t| t.passed),
        "pass_percent" => pct(|t| t.passed),
        "on_second_attempt" => n(|t| t.passed_on_second_attempt),
        "not_static" => n(|t| t.not_static),
        "body_over_35" => n(|t| t.body_over),
        "self_over_300" => n(|t| t.self_over),
        "time_limit" => n(|t| t.time_limit),
        "other_failure" => n(|t| t.other_failure),
        "over_120_s" => n(|t| t.slow),
        "qc_accepted" => n(|t| t.qc_accepted),
        "qc_accepted_percent" => pct(|t| t.qc_accepted),
    )
}

/// GarmentCodeData's checks (static, body <= 35, self <= 300; a drape over the time limit or
/// without a box mesh fails) by garment type and by body, with the drapes that passed on their
/// second attempt, those slower than [`SLOW_DRAPE_S`], and the qc stage's own verdicts beside
/// them (its limits and the slide check). Every garment of qc.parquet is one drape.
fn garmentcodedata_check_tables(
    root: &Path,
    design_type: &HashMap<String, String>,
    out: &mut Vec<StatsTable>,
) -> anyhow::Result<()> {
    let Some(qc) = read_if_present(&root.join("qc/qc.parquet"))? else {
        return Ok(());
    };
    let mut attempts: HashMap<String, i64> = HashMap::new();
    if let Some(drapes) = read_if_present(&root.join("drapes/drapes.parquet"))? {
        let ids = str_column(&drapes, "sample_id")?;
        for (id, n) in ids.into_iter().zip(optional_i64s(&drapes, "attempts")?) {
            if let (Some(id), Some(n)) = (id, n) {
                attempts.insert(id, n);
            }
        }
    }
    let ids = str_column(&qc, "sample_id")?;
    let types = garment_types(&ids, design_type);
    let reasons = str_column(&qc, "reason")?;
    let statuses = str_column(&qc, "drape_status")?;
    let body = optional_i64s(&qc, "body_intersections")?;
    let cloth = optional_i64s(&qc, "self_intersections")?;
    let time_s = qc.column("drape_time_s")?.cast(&DataType::Float64)?;
    let time_s = time_s.f64()?;
    let accepted = garmentgen_core::table::bool_column(&qc, "accepted")?;
    let mut by_type: BTreeMap<String, GcdTally> = BTreeMap::new();
    let mut by_body: BTreeMap<String, GcdTally> = BTreeMap::new();
    let mut all = GcdTally::default();
    for i in 0..qc.height() {
        let id = ids[i]
            .as_deref()
            .with_context(|| format!("qc/qc.parquet: row {i} has no sample_id"))?;
        let verdict = gcd_verdict(
            reasons[i].as_deref(),
            statuses[i].as_deref(),
            body[i],
            cloth[i],
        );
        let second = attempts.get(id).is_some_and(|&n| n >= 2);
        let slow = time_s.get(i).is_some_and(|t| t > SLOW_DRAPE_S) || verdict.time_limit;
        let qc_ok = accepted[i] == Some(true);
        by_type
            .entry(types[i].clone())
            .or_default()
            .add(verdict, second, slow, qc_ok);
        let body_name = id.rsplit_once('_').map_or("source", |(_, b)| b);
        by_body
            .entry(body_name.to_string())
            .or_default()
            .add(verdict, second, slow, qc_ok);
        all.add(verdict, second, slow, qc_ok);
    }
    out.push(StatsTable {
        title: "GarmentCodeData's checks by garment type (static, body <= 35, self <= 300; time limit a failure), with the qc stage's verdicts".into(),
        df: gcd_table("garment_type", &by_type, &all)?,
    });
    out.push(StatsTable {
        title: "GarmentCodeData's checks by body".into(),
        df: gcd_table("body", &by_body, &all)?,
    });
    Ok(())
}

/// An integer column (any integer type) with its nulls.
fn optional_i64s(df: &DataFrame, name: &str) -> anyhow::Result<Vec<Option<i64>>> {
    let c = df.column(name)?.cast(&DataType::Int64)?;
    let c = c.i64()?;
    Ok((0..c.len()).map(|i| c.get(i)).collect())
}

/// The renders: how many, their time and the garment's share of the front image.
fn render_tables(root: &Path, out: &mut Vec<StatsTable>) -> anyhow::Result<()> {
    if let Some(r) = read_if_present(&root.join("renders/renders.parquet"))? {
        let rendered = r.column("rendered")?.bool()?.clone();
        let r = r.filter(&rendered)?;
        if r.height() > 0 {
            let accepted = r.column("accepted")?.bool()?.clone();
            let col = |df: &DataFrame, c: &str| -> anyhow::Result<(f64, f64, f64)> {
                let s = df.column(c)?.as_materialized_series().clone();
                Ok((
                    s.mean().unwrap_or(f64::NAN),
                    s.median().unwrap_or(f64::NAN),
                    s.max::<f64>()?.unwrap_or(f64::NAN),
                ))
            };
            let mut names = Vec::new();
            let mut cols: [Vec<f64>; 4] = Default::default();
            let mut n = Vec::new();
            for (name, part) in [
                ("accepted", r.filter(&accepted)?),
                ("rejected", r.filter(&!&accepted)?),
            ] {
                if part.height() == 0 {
                    continue;
                }
                let t = col(&part, "render_time_s")?;
                let g = col(&part, "garment_share_front")?;
                names.push(name);
                n.push(part.height() as u64);
                cols[0].push(t.0);
                cols[1].push(t.2);
                cols[2].push(100.0 * g.0);
                cols[3].push(100.0 * g.1);
            }
            let [t_mean, t_max, g_mean, g_median] = cols;
            out.push(StatsTable {
                title: "renders: drapes rendered, time and garment share of the front image".into(),
                df: df!(
                    "qc" => names,
                    "rendered" => n,
                    "time_mean_s" => t_mean,
                    "time_max_s" => t_max,
                    "garment_percent_mean" => g_mean,
                    "garment_percent_median" => g_median,
                )?,
            });
        }
    }
    Ok(())
}

/// The body measurements over the dataset's bodies.
fn measurement_tables(root: &Path, out: &mut Vec<StatsTable>) -> anyhow::Result<()> {
    if let Some(m) = read_if_present(&root.join("measurements/measurements.parquet"))? {
        let mut keys = Vec::new();
        let mut cols: [Vec<f64>; 5] = Default::default();
        for k in SUMMARISED_MEASUREMENTS {
            let Ok(c) = m.column(k) else { continue };
            let s = c.as_materialized_series();
            keys.push(k);
            cols[0].push(s.min::<f64>()?.unwrap_or(f64::NAN));
            cols[1].push(s.mean().unwrap_or(f64::NAN));
            cols[2].push(s.std(1).unwrap_or(f64::NAN));
            cols[3].push(s.median().unwrap_or(f64::NAN));
            cols[4].push(s.max::<f64>()?.unwrap_or(f64::NAN));
        }
        let [min, mean, std, median, max] = cols;
        out.push(StatsTable {
            title: format!("body measurements (cm) over {} bodies", m.height()),
            df: df!(
                "measurement" => keys,
                "min" => min,
                "mean" => mean,
                "std" => std,
                "median" => median,
                "max" => max,
            )?,
        });
    }
    Ok(())
}

/// The title of the disk-use table of [`dataset_stats`] (it goes on with the count of data points).
pub const DISK_TABLE_TITLE: &str =
    "disk use by stage and file kind (each file once, however many names it has)";

/// One file kind's share of the dataset's disk: its files and their bytes.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct DiskUse {
    /// Files (each once, however many names it has).
    pub files: u64,
    /// Their bytes.
    pub bytes: u64,
}

/// The files under `dir` and their bytes, each file once (the walk of the disk table).
pub fn disk_use(dir: &Path) -> anyhow::Result<DiskUse> {
    let mut uses = BTreeMap::new();
    walk_disk_use(
        dir,
        &|_| String::new(),
        &mut std::collections::HashSet::new(),
        &mut uses,
    )?;
    Ok(uses.into_values().next().unwrap_or_default())
}

/// The kind of a dataset file, for [`disk_table`]: its name, less the `<folder>_` prefix that
/// GarmentCodeData's layout puts before every file of a data point (`<name>/<name>_sim.obj`
/// is `sim.obj`).
fn file_kind(path: &Path) -> String {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let folder = path
        .parent()
        .and_then(Path::file_name)
        .map(|f| f.to_string_lossy().into_owned());
    match folder.and_then(|f| name.strip_prefix(&format!("{f}_")).map(str::to_string)) {
        Some(kind) if !kind.is_empty() => kind,
        _ => name,
    }
}

/// Adds every file under `dir` to `uses` by its kind (`kind_of`), each file (device, inode) once
/// over the whole walk: a hard link met again adds nothing. Folders in sorted order, so a file with two names is
/// counted where it is met first.
fn walk_disk_use(
    dir: &Path,
    kind_of: &dyn Fn(&Path) -> String,
    seen: &mut std::collections::HashSet<(u64, u64)>,
    uses: &mut BTreeMap<String, DiskUse>,
) -> anyhow::Result<()> {
    use std::os::unix::fs::MetadataExt;
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .with_context(|| dir.display().to_string())?
        .collect::<Result<_, _>>()
        .with_context(|| dir.display().to_string())?;
    entries.sort_by_key(|e| e.file_name());
    for e in entries {
        let path = e.path();
        let meta = std::fs::symlink_metadata(&path).with_context(|| path.display().to_string())?;
        if meta.is_dir() {
            walk_disk_use(&path, kind_of, seen, uses)?;
        } else if meta.is_file() && seen.insert((meta.dev(), meta.ino())) {
            let u = uses.entry(kind_of(&path)).or_default();
            u.files += 1;
            u.bytes += meta.len();
        }
    }
    Ok(())
}

/// The data points of the dataset: the rows of the dataset index (garmentcodedata), else the
/// drapes qc accepted; `None` before qc has run.
fn data_points(root: &Path) -> anyhow::Result<Option<usize>> {
    if let Some(index) = read_if_present(&root.join("garmentcodedata/index.parquet"))? {
        return Ok(Some(index.height()));
    }
    match read_if_present(&root.join("qc/qc.parquet"))? {
        Some(qc) => Ok(Some(
            qc.column("accepted")?.bool()?.sum().unwrap_or(0) as usize
        )),
        None => Ok(None),
    }
}

/// The dataset's bytes on disk by stage folder and file kind, and per accepted data point: each
/// file counted once however many names it has (GarmentCodeData's layout links the stages'
/// files), in the stage folder where it is met first (stages in pipeline order, then whatever
/// else the dataset root holds, whose files count by extension); the bytes are the files'
/// lengths. An "all" row sums them.
fn disk_table(root: &Path, stages: &[&str]) -> anyhow::Result<StatsTable> {
    let mut seen = std::collections::HashSet::new();
    let mut rows: Vec<(String, String, DiskUse)> = Vec::new();
    let mut folders: Vec<String> = stages.iter().map(|s| s.to_string()).collect();
    if root.is_dir() {
        let mut others: Vec<String> = std::fs::read_dir(root)
            .with_context(|| root.display().to_string())?
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_dir())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| !stages.contains(&n.as_str()))
            .collect();
        others.sort();
        folders.extend(others);
    }
    for folder in &folders {
        let dir = root.join(folder);
        if !dir.is_dir() {
            continue;
        }
        let mut uses = BTreeMap::new();
        // a stage's files by name; another folder's (the ledgers, the browse site, Slurm
        // scripts) by extension
        let by_extension = |p: &Path| {
            p.extension().map_or_else(
                || "(no extension)".into(),
                |e| format!("*.{}", e.to_string_lossy()),
            )
        };
        let kind_of: &dyn Fn(&Path) -> String = if stages.contains(&folder.as_str()) {
            &file_kind
        } else {
            &by_extension
        };
        walk_disk_use(&dir, kind_of, &mut seen, &mut uses)?;
        rows.extend(uses.into_iter().map(|(kind, u)| (folder.clone(), kind, u)));
    }
    let total = rows.iter().fold(DiskUse::default(), |t, r| DiskUse {
        files: t.files + r.2.files,
        bytes: t.bytes + r.2.bytes,
    });
    rows.push(("all".into(), "all".into(), total));
    let points = data_points(root)?;
    let per_point = |b: u64| {
        points
            .filter(|&n| n > 0)
            .map_or(f64::NAN, |n| b as f64 / n as f64)
    };
    Ok(StatsTable {
        title: format!(
            "{DISK_TABLE_TITLE}; {} accepted data points",
            points.map_or_else(|| "no".into(), |n| n.to_string())
        ),
        df: df!(
            "stage" => rows.iter().map(|r| r.0.clone()).collect::<Vec<_>>(),
            "file_kind" => rows.iter().map(|r| r.1.clone()).collect::<Vec<_>>(),
            "files" => rows.iter().map(|r| r.2.files).collect::<Vec<_>>(),
            "bytes" => rows.iter().map(|r| r.2.bytes).collect::<Vec<_>>(),
            "bytes_per_data_point" => rows.iter().map(|r| per_point(r.2.bytes)).collect::<Vec<_>>(),
        )?,
    })
}

/// How [`format_stats`] lays the tables out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatsFormat {
    /// Boxes drawn for a terminal.
    Text,
    /// Markdown: each title a heading, each table a pipe table (for docs and notes).
    Markdown,
}

/// The report as text: each table under its title.
pub fn format_stats(tables: &[StatsTable], format: StatsFormat) -> String {
    let (style, heading) = match format {
        StatsFormat::Text => ("UTF8_FULL_CONDENSED", ""),
        StatsFormat::Markdown => ("ASCII_MARKDOWN", "### "),
    };
    std::env::set_var("POLARS_FMT_TABLE_FORMATTING", style);
    // a pipe table is read by a Markdown renderer, not a terminal: never wrap its cells
    if format == StatsFormat::Markdown {
        std::env::set_var("POLARS_TABLE_WIDTH", "-1");
    }
    std::env::set_var("POLARS_FMT_MAX_ROWS", "200");
    std::env::set_var("POLARS_FMT_MAX_COLS", "20");
    std::env::set_var("POLARS_FMT_TABLE_HIDE_DATAFRAME_SHAPE_INFORMATION", "1");
    std::env::set_var("POLARS_FMT_TABLE_HIDE_COLUMN_DATA_TYPES", "1");
    std::env::set_var("POLARS_FMT_STR_LEN", "90");
    let mut s = String::new();
    for t in tables {
        s += &format!("{heading}{}\n\n{}\n\n", t.title, t.df);
    }
    s
}

/// Bars from two columns of a table (labels, values).
fn bars_of(df: &DataFrame, label: &str, value: &str) -> anyhow::Result<Vec<Bar>> {
    let labels = str_column(df, label)?;
    let values = df.column(value)?.cast(&DataType::Float64)?;
    let values = values.f64()?;
    Ok(labels
        .into_iter()
        .enumerate()
        .map(|(i, l)| Bar {
            label: l.unwrap_or_else(|| "null".into()),
            value: values.get(i).unwrap_or(f64::NAN),
        })
        .collect())
}

fn float_column(df: &DataFrame, name: &str) -> anyhow::Result<Vec<f64>> {
    let c = df.column(name)?.cast(&DataType::Float64)?;
    let c = c.f64()?;
    Ok((0..c.len()).map(|i| c.get(i).unwrap_or(f64::NAN)).collect())
}

/// One chart of the report: its file name and PNG bytes.
pub struct Plot {
    pub file: String,
    pub png: Vec<u8>,
}

/// The report's charts: bar charts of its counts and histograms of drape times, frames and
/// body measurements.
pub fn plots(p: &Pipeline, tables: &[StatsTable]) -> anyhow::Result<Vec<Plot>> {
    let mut out = Vec::new();
    let mut add = |file: &str, chart: Result<ChartImage, ChartError>| -> anyhow::Result<()> {
        let c = chart.with_context(|| file.to_string())?;
        out.push(Plot {
            file: file.to_string(),
            png: png_bytes(c.width, c.height, &c.rgb).map_err(anyhow::Error::msg)?,
        });
        Ok(())
    };
    let table = |prefix: &str| tables.iter().find(|t| t.title.starts_with(prefix));
    let charts = [
        (
            "samples per stage",
            "stage",
            "ok_percent",
            "stages_ok_percent.png",
            "samples ok (% of finished) per stage",
        ),
        (
            "designs by garment type",
            "garment_type",
            "count",
            "designs_by_type.png",
            "designs by garment type",
        ),
        (
            "qc: accepted",
            "garment_type",
            "accepted_percent",
            "qc_accepted_percent.png",
            "qc: accepted (%) by garment type",
        ),
        (
            "qc: rejections by reason",
            "reason",
            "count",
            "qc_rejections.png",
            "qc: rejections by reason",
        ),
    ];
    for (prefix, label, value, file, title) in charts {
        if let Some(t) = table(prefix) {
            add(file, bar_chart(title, &bars_of(&t.df, label, value)?, 900))?;
        }
    }
    if let Some(d) = read_if_present(&p.root.join("drapes/drapes.parquet"))? {
        let t = float_column(&d, "time_s")?;
        add(
            "drape_time_s.png",
            histogram("drape wall time", &t, 20, "s", 900, 360),
        )?;
        let f = float_column(&d, "frames")?;
        add(
            "drape_frames.png",
            histogram("drape frames", &f, 20, "frames", 900, 360),
        )?;
    }
    if let Some(m) = read_if_present(&p.root.join("measurements/measurements.parquet"))? {
        for k in SUMMARISED_MEASUREMENTS {
            if m.column(k).is_ok() {
                let v = float_column(&m, k)?;
                add(
                    &format!("measurement_{k}.png"),
                    histogram(k, &v, 20, "cm", 900, 360),
                )?;
            }
        }
    }
    Ok(out)
}

/// `stats --plot DIR`: writes the report's charts as PNG files. Returns the files written.
pub fn write_plots(
    p: &Pipeline,
    tables: &[StatsTable],
    dir: &Path,
) -> anyhow::Result<Vec<std::path::PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| dir.display().to_string())?;
    let mut written = Vec::new();
    for plot in plots(p, tables)? {
        let path = dir.join(&plot.file);
        write_atomic(&path, &plot.png).with_context(|| path.display().to_string())?;
        written.push(path);
    }
    Ok(written)
}

pub(crate) fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

pub(crate) fn html_table(df: &DataFrame) -> String {
    let mut s = String::from("<table><tr>");
    for name in df.get_column_names() {
        s += &format!("<th>{}</th>", escape_html(name));
    }
    s += "</tr>";
    for i in 0..df.height() {
        s += "<tr>";
        for c in df.columns() {
            let v = match c.get(i) {
                Ok(AnyValue::Null) | Err(_) => String::new(),
                Ok(AnyValue::String(t)) => t.to_string(),
                Ok(AnyValue::Float64(x)) => format!("{x:.2}"),
                Ok(v) => v.to_string(),
            };
            s += &format!("<td>{}</td>", escape_html(&v));
        }
        s += "</tr>";
    }
    s + "</table>"
}

/// Render thumbnails in the report.
pub const THUMBNAILS: usize = 48;

/// Each accepted data point in renders.parquet with its render and map files (relative to the
/// dataset root, `images` then `maps`), in the table's order; none before the renders stage ran.
pub fn accepted_renders(p: &Pipeline) -> anyhow::Result<Vec<(String, Vec<String>)>> {
    let Some(df) = read_if_present(&p.root.join("renders/renders.parquet"))? else {
        return Ok(vec![]);
    };
    let ids = str_column(&df, "sample_id")?;
    let images = str_column(&df, "images")?;
    // renders made before the maps have no `maps` column
    let maps = match df.column("maps") {
        Ok(_) => str_column(&df, "maps")?,
        Err(_) => vec![None; df.height()],
    };
    let accepted = df.column("accepted")?.bool()?.clone();
    Ok(ids
        .into_iter()
        .enumerate()
        .filter(|(i, _)| accepted.get(*i) == Some(true))
        .filter_map(|(i, id)| {
            let files = [&images[i], &maps[i]]
                .into_iter()
                .flat_map(|f| f.as_deref().unwrap_or("").split(','))
                .filter(|f| !f.is_empty())
                .map(str::to_string)
                .collect();
            Some((id?, files))
        })
        .collect())
}

/// A data point's image `rel` (relative to the dataset root), decoded by `decode`, as a
/// thumbnail PNG of at most 200 px.
fn thumbnail_of(
    p: &Pipeline,
    id: &str,
    rel: &str,
    decode: impl Fn(&[u8]) -> Result<garmentgen_render::gpu::Image, String>,
) -> anyhow::Result<Vec<u8>> {
    let path = garmentgen_core::artifact::path_in_dataset(&p.root, rel)
        .map_err(|e| anyhow::anyhow!("renders/renders.parquet: {rel} of {id}: {e}"))?;
    let bytes = std::fs::read(&path).with_context(|| path.display().to_string())?;
    let img = decode(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    Ok(img.thumbnail(200).to_png())
}

/// Thumbnails (PNG, at most 200 px) of the front renders of the first `max` of `renders`
/// ([`accepted_renders`]), with their sample ids.
pub fn thumbnails(
    p: &Pipeline,
    renders: &[(String, Vec<String>)],
    max: usize,
) -> anyhow::Result<Vec<(String, Vec<u8>)>> {
    let fronts = renders.iter().filter_map(|(id, files)| {
        let front = files.iter().find(|f| f.ends_with("render_front.png"))?;
        Some((id, front))
    });
    fronts
        .take(max)
        .map(|(id, front)| {
            let png = thumbnail_of(p, id, front, garmentgen_render::gpu::Image::from_png)?;
            Ok((id.clone(), png))
        })
        .collect()
}

/// Data points whose front maps the report shows.
pub const MAP_ROWS: usize = 4;

/// One data point's front view in the report: its id and, each a PNG of at most 200 px, its
/// render, depth, normals, labels and mask (as [`garmentgen_render::gpu::depth_preview`],
/// [`garmentgen_render::gpu::labels_preview`] and [`garmentgen_render::gpu::mask_preview`]
/// picture them), with their names.
pub type MapRow = (String, Vec<(&'static str, Vec<u8>)>);

/// The front views' maps of the first `max` of `renders` ([`accepted_renders`]) that have the
/// depth, normal and segmentation maps (`[stages.renders] maps`).
pub fn map_rows(
    p: &Pipeline,
    renders: &[(String, Vec<String>)],
    max: usize,
) -> anyhow::Result<Vec<MapRow>> {
    use garmentgen_render::gpu::{depth_preview, labels_preview, mask_preview, Image};
    const WANTED: [(&str, &str); 5] = [
        ("render", "render_front.png"),
        ("depth", "depth_front.png"),
        ("normals", "normals_front.png"),
        ("segmentation", "segmentation_front.png"),
        ("mask", "mask_front.png"),
    ];
    let with_maps = renders.iter().filter_map(|(id, files)| {
        let find = |name: &str| files.iter().find(|f| f.ends_with(name));
        let paths: Option<Vec<&String>> = WANTED.iter().map(|(_, name)| find(name)).collect();
        Some((id, paths?))
    });
    with_maps
        .take(max)
        .map(|(id, paths)| {
            let row = WANTED
                .iter()
                .zip(paths)
                .map(|(&(kind, _), rel)| {
                    let png = match kind {
                        "depth" => thumbnail_of(p, id, rel, depth_preview),
                        "segmentation" => thumbnail_of(p, id, rel, |b| {
                            labels_preview(b, garmentgen_stage_renders::BODY_LABEL_BASE)
                        }),
                        "mask" => thumbnail_of(p, id, rel, mask_preview),
                        _ => thumbnail_of(p, id, rel, Image::from_png),
                    }?;
                    Ok((kind, png))
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            Ok((id.clone(), row))
        })
        .collect()
}

/// `stats --html FILE`: one self-contained page (the tables, and the charts embedded as PNG data
/// URIs). When the page has loaded, its body carries `data-images-loaded`: how many of its images
/// the browser decoded (a headless browser reads it in the tests).
pub fn html_report(p: &Pipeline, tables: &[StatsTable]) -> anyhow::Result<String> {
    use base64::Engine;
    let mut s = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>garmentgen dataset report</title><style>\n\
         body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:0.5em 0 1.5em}\n\
         td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}th{background:#eee}\n\
         td:first-child{text-align:left}img{max-width:100%;margin:0.5em 0}</style></head><body>\n",
    );
    s += &format!(
        "<h1>garmentgen dataset report</h1><p>dataset: <code>{}</code></p>\n",
        escape_html(&p.root.display().to_string())
    );
    for t in tables {
        s += &format!(
            "<h2>{}</h2>\n{}\n",
            escape_html(&t.title),
            html_table(&t.df)
        );
    }
    s += "<h2>charts</h2>\n";
    for plot in plots(p, tables)? {
        let data = base64::engine::general_purpose::STANDARD.encode(&plot.png);
        s += &format!(
            "<div><img alt=\"{}\" src=\"data:image/png;base64,{data}\"></div>\n",
            escape_html(&plot.file)
        );
    }
    let renders = accepted_renders(p)?;
    let thumbs = thumbnails(p, &renders, THUMBNAILS)?;
    if !thumbs.is_empty() {
        s += &format!(
            "<h2>renders</h2>\n<p>front views of the first {} accepted data points</p>\n<div style=\"display:flex;flex-wrap:wrap\">\n",
            thumbs.len()
        );
        for (id, png) in thumbs {
            let data = base64::engine::general_purpose::STANDARD.encode(&png);
            s += &format!(
                "<figure style=\"margin:4px;text-align:center\"><img alt=\"{id}\" src=\"data:image/png;base64,{data}\"><figcaption style=\"font-size:small\">{id}</figcaption></figure>\n",
                id = escape_html(&id)
            );
        }
        s += "</div>\n";
    }
    let map_rows = map_rows(p, &renders, MAP_ROWS)?;
    if !map_rows.is_empty() {
        s += &format!(
            "<h2>maps</h2>\n<p>front views of the first {} accepted data points with maps: render, depth (near dark), normals (camera frame), segmentation (panels in the renders' colours, body parts grey), mask (garment orange, body grey)</p>\n",
            map_rows.len()
        );
        for (id, row) in map_rows {
            s += "<div style=\"display:flex;flex-wrap:wrap;align-items:flex-end\">";
            for (kind, png) in row {
                let data = base64::engine::general_purpose::STANDARD.encode(&png);
                s += &format!(
                    "<img class=\"map\" style=\"margin:4px\" alt=\"{id} {kind}\" title=\"{id} {kind}\" src=\"data:image/png;base64,{data}\">",
                    id = escape_html(&id)
                );
            }
            s += &format!(
                "<span style=\"font-size:small\">{}</span></div>\n",
                escape_html(&id)
            );
        }
    }
    s += "<script>window.addEventListener('load',()=>{const i=[...document.images];\
          document.body.setAttribute('data-images-loaded',i.filter(x=>x.complete&&x.naturalWidth>0).length);\
          document.body.setAttribute('data-images',i.length);});</script>\n</body></html>\n";
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::{disk_table, failure_kind, file_kind, gcd_verdict, GcdVerdict};
    use garmentgen_core::table::str_column;
    use std::path::Path;

    /// A file with two names counts once, where it is met first; GarmentCodeData's prefix is
    /// taken off the kind; "all" sums the rows; other folders come after the stages.
    #[test]
    fn disk_use_counts_a_linked_file_once() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        let put = |rel: &str, bytes: &[u8]| {
            let p = root.join(rel);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        };
        put("drapes/d_mean/drape.obj", &[1; 1000]);
        put("drapes/d_random/drape.obj", &[2; 700]);
        put("drapes/drapes.parquet", &[0; 30]);
        put("garmentcodedata/default_body/d/d_texture.png", &[3; 50]);
        put("slurm/job.sh", &[4; 9]);
        std::fs::hard_link(
            root.join("drapes/d_mean/drape.obj"),
            root.join("garmentcodedata/default_body/d/d_sim.obj"),
        )
        .unwrap();
        let t = disk_table(root, &["bodies", "drapes", "garmentcodedata"]).unwrap();
        let stage = str_column(&t.df, "stage").unwrap();
        let kind = str_column(&t.df, "file_kind").unwrap();
        let files = t.df.column("files").unwrap().u64().unwrap().clone();
        let bytes = t.df.column("bytes").unwrap().u64().unwrap().clone();
        let rows: Vec<(String, String, u64, u64)> = (0..t.df.height())
            .map(|i| {
                (
                    stage[i].clone().unwrap(),
                    kind[i].clone().unwrap(),
                    files.get(i).unwrap(),
                    bytes.get(i).unwrap(),
                )
            })
            .collect();
        let row = |s: &str, k: &str, f: u64, b: u64| (s.to_string(), k.to_string(), f, b);
        assert_eq!(
            rows,
            vec![
                row("drapes", "drape.obj", 2, 1700),
                row("drapes", "drapes.parquet", 1, 30),
                row("garmentcodedata", "texture.png", 1, 50),
                row("slurm", "*.sh", 1, 9),
                row("all", "all", 5, 1789),
            ]
        );
        // no qc, no index: no data points to divide by
        assert!(t.title.ends_with("no accepted data points"), "{}", t.title);
        let per = t.df.column("bytes_per_data_point").unwrap();
        assert!(per.f64().unwrap().get(0).unwrap().is_nan());
    }

    #[test]
    fn a_file_kind_is_its_name_without_the_data_points_prefix() {
        let k = |p: &str| file_kind(Path::new(p));
        assert_eq!(
            k("garmentcodedata/random_body/design_00001/design_00001_sim.obj"),
            "sim.obj"
        );
        assert_eq!(k("drapes/design_00001_mean/drape.obj"), "drape.obj");
        assert_eq!(k("bodies/00003/body.obj"), "body.obj");
        assert_eq!(k("qc/qc.parquet"), "qc.parquet");
        // a name that is only the prefix stays whole
        assert_eq!(k("x/a/a_"), "a_");
    }

    /// GarmentCodeData's checks: each limit is inclusive, each failure is named, a drape with a
    /// missing count fails, and a garment without a drape fails by its upstream reason.
    #[test]
    fn garmentcodedata_checks_pass_only_static_drapes_within_both_limits() {
        let pass = gcd_verdict(None, Some("static"), Some(35), Some(300));
        assert!(pass.passed, "{pass:?}");
        let v = gcd_verdict(
            Some("cloth_body_intersection"),
            Some("static"),
            Some(36),
            Some(301),
        );
        assert!(
            !v.passed && v.body_over && v.self_over && !v.not_static,
            "{v:?}"
        );
        let v = gcd_verdict(
            Some("static_equilibrium"),
            Some("not_static"),
            Some(0),
            Some(0),
        );
        assert!(!v.passed && v.not_static, "{v:?}");
        // a slide is the qc stage's check, not GarmentCodeData's
        assert!(gcd_verdict(Some("slid_down"), Some("static"), Some(0), Some(0)).passed);
        let v = gcd_verdict(None, Some("static"), None, Some(0));
        assert!(!v.passed && v.body_over, "{v:?}");
        assert!(!gcd_verdict(Some("non_finite"), Some("static"), Some(0), Some(0)).passed);
        let timeout = gcd_verdict(Some("simulation_timeout"), None, None, None);
        assert_eq!(
            timeout,
            GcdVerdict {
                time_limit: true,
                ..GcdVerdict::default()
            }
        );
        let mesh = gcd_verdict(Some("mesh_generation"), None, None, None);
        assert!(!mesh.passed && mesh.other_failure && !mesh.time_limit);
    }

    #[test]
    fn failure_kinds_drop_the_particulars() {
        assert_eq!(
            failure_kind("time limit passed (400.1 s > runner.sample_timeout_s = 400.0 s)"),
            "time limit passed (# s > runner.sample_timeout_s = # s)"
        );
        assert_eq!(
            failure_kind("patterns/design_00032/specification_random.json: panel \"right_ftorso\", edge 7: stitch 5 joins the start and the end of this edge into one point"),
            "stitch # joins the start and the end of this edge into one point"
        );
        assert_eq!(
            failure_kind("x.json: panel \"right_ftorso\": the outline crosses itself near sample 101 ([-10.05, 83.2])"),
            "the outline crosses itself near sample # ([-#, #])"
        );
    }
}
