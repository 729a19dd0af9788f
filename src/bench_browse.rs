//! `garmentgen bench browse`: how the browse site grows with the dataset. From the stage tables
//! of a dataset as it stands, datasets of more garments are made by repeating its designs
//! under new ids (tables only: the copies have no files), the site is written over each, and,
//! where headless Chromium is at hand, its garment table is opened and timed. Every figure is
//! reported against the smallest dataset of the same batch, so that the growth, not the
//! machine, is what the table shows.

use crate::browse;
use crate::runner::Pipeline;
use anyhow::Context;
use garmentgen_core::artifact::{place_atomic, write_atomic};
use garmentgen_core::table::{dataframe_to_parquet, read_stage_table, str_column};
use polars::prelude::{DataFrame, NamedFrom, Series};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The stages whose rows are repeated, each row once per copy under its new id (a garment's
/// or a design's).
const REPEATED: &[&str] = &["patterns", "meshes", "drapes", "qc", "points"];
/// The stages whose tables are taken as they are: the renders stand for the first copy only
/// (thumbnails are made once per render, from its files, linked), the bodies and their
/// measurements are shared by the copies.
const AS_THEY_ARE: &[&str] = &["renders", "bodies", "measurements"];
/// Of [`AS_THEY_ARE`], the stages whose files (not their tables) the copies link.
const LINKED_FILES: &[&str] = &["renders"];

/// One dataset of the batch, as the site and the page measured it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScaleRow {
    /// Garments in the garment table.
    pub garments: usize,
    /// Columns of the garment table.
    pub columns: usize,
    /// Data files of the site and their bytes.
    pub data_files: usize,
    pub data_bytes: u64,
    /// Writing the site (s, wall).
    pub site_s: f64,
    /// The garment table in headless Chromium, where one was found.
    pub page: Option<PageLoad>,
}

/// The garment table opened in headless Chromium.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PageLoad {
    /// The browser process from start to the page's DOM (s, wall): the page's own work and the
    /// browser's start, which is the same for every dataset.
    pub wall_s: f64,
    /// The same for a blank page (the median of three, once per batch): the browser's start.
    pub blank_s: f64,
    /// The page's own record of when its table was drawn (ms from the start of the page).
    pub ready_ms: Option<f64>,
    /// Rows the page's filters left (`data-count`) and its rows in all (`data-rows`).
    pub count: Option<usize>,
    pub rows: Option<usize>,
}

/// A new id for `id` in copy `k` of a dataset whose design numbers are below `stride`:
/// `design_<n>` and `design_<n>_<body>` move to design n + k·stride (six digits and more);
/// any other id gets a `_copy<k>` suffix. Copy 0 keeps every id.
pub fn copy_id(id: &str, k: usize, stride: usize) -> String {
    if k == 0 {
        return id.to_string();
    }
    match design_number(id) {
        Some((n, tail)) => format!("design_{:06}{tail}", n + k * stride),
        None => format!("{id}_copy{k}"),
    }
}

/// The design number of `design_<n>` or `design_<n>_<body>`, and what follows it (`""`,
/// `"_<body>"`).
fn design_number(id: &str) -> Option<(usize, &str)> {
    let rest = id.strip_prefix("design_")?;
    let (digits, tail) = rest.split_at(rest.find('_').unwrap_or(rest.len()));
    Some((digits.parse().ok()?, tail))
}

/// The largest design number among `ids`, plus one.
fn design_stride(ids: &[Option<String>]) -> usize {
    ids.iter()
        .flatten()
        .filter_map(|id| design_number(id))
        .map(|(n, _)| n)
        .max()
        .map_or(1, |n| n + 1)
}

/// `copies` copies of `df`, each with its `sample_id` renamed by [`copy_id`].
fn repeated(df: &DataFrame, copies: usize, stride: usize, what: &str) -> anyhow::Result<DataFrame> {
    let ids = str_column(df, "sample_id").with_context(|| what.to_string())?;
    let mut out: Option<DataFrame> = None;
    for k in 0..copies {
        let renamed: Vec<Option<String>> = ids
            .iter()
            .map(|id| id.as_deref().map(|id| copy_id(id, k, stride)))
            .collect();
        let mut copy = df.clone();
        copy.with_column(Series::new("sample_id".into(), renamed).into())
            .with_context(|| what.to_string())?;
        match &mut out {
            None => out = Some(copy),
            Some(o) => {
                o.vstack_mut(&copy).with_context(|| what.to_string())?;
            }
        }
    }
    let mut out = out.context("no copies asked")?;
    out.rechunk_mut();
    Ok(out)
}

/// Writes into `root` a dataset of `copies` copies of the stage tables of `like`'s dataset (see
/// [`REPEATED`] and [`AS_THEY_ARE`]).
fn write_copies(like: &Pipeline, root: &Path, copies: usize) -> anyhow::Result<()> {
    let table_path = |stage: &str| -> Option<PathBuf> {
        like.stage(stage)
            .map(|s| like.root.join(stage).join(s.table().file))
    };
    let patterns = table_path("patterns").context("the pipeline has no patterns stage")?;
    let designs = read_stage_table(&patterns)?.with_context(|| {
        format!(
            "{}: no designs yet: run the pipeline first",
            patterns.display()
        )
    })?;
    let stride = design_stride(&str_column(&designs, "sample_id")?);
    for &stage in REPEATED.iter().chain(AS_THEY_ARE) {
        let Some(path) = table_path(stage) else {
            continue;
        };
        let Some(df) = read_stage_table(&path)? else {
            continue;
        };
        let mut df = if REPEATED.contains(&stage) {
            repeated(&df, copies, stride, &path.display().to_string())?
        } else {
            df
        };
        let to = root.join(path.strip_prefix(&like.root).unwrap_or(&path));
        write_atomic(&to, &dataframe_to_parquet(&mut df)?)
            .with_context(|| to.display().to_string())?;
    }
    for &stage in LINKED_FILES {
        link_files(&like.root.join(stage), &root.join(stage))?;
    }
    Ok(())
}

/// Every file under `from` but its Parquet tables, placed at the same place under `to` by
/// [`place_atomic`] (a hard link, a copy where refused).
fn link_files(from: &Path, to: &Path) -> anyhow::Result<()> {
    let Ok(entries) = std::fs::read_dir(from) else {
        return Ok(());
    };
    for e in entries {
        let e = e.with_context(|| from.display().to_string())?;
        let (src, dst) = (e.path(), to.join(e.file_name()));
        if e.file_type()
            .with_context(|| src.display().to_string())?
            .is_dir()
        {
            link_files(&src, &dst)?;
        } else if src.extension().is_none_or(|x| x != "parquet") {
            place_atomic(&src, &dst)?;
        }
    }
    Ok(())
}

/// The first of Chromium's names on the PATH that runs.
pub fn find_chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find(|b| {
            std::process::Command::new(b)
                .arg("--version")
                .output()
                .is_ok_and(|o| o.status.success())
        })
}

/// The value of the attribute `name` where it first appears in `dom` (None: it does not).
pub fn dom_attr(dom: &str, name: &str) -> Option<String> {
    let key = format!("{name}=\"");
    let at = dom.find(&key)?;
    dom[at + key.len()..].split('"').next().map(str::to_string)
}

/// Headless `browser` on `address` with the profile folder `profile`, its DOM dumped once the
/// page's scripts are done or `virtual_time_ms` of the page's virtual time (its loads and
/// timers, not the wall clock) have passed.
pub fn headless_chromium(
    browser: &str,
    address: &str,
    profile: &Path,
    virtual_time_ms: u64,
) -> std::io::Result<std::process::Output> {
    std::process::Command::new(browser)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--dump-dom"])
        .arg(format!("--virtual-time-budget={virtual_time_ms}"))
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(address)
        .output()
}

/// Opens `page` (with its `#` part) in headless Chromium, a profile of its own at `profile`
/// (removed after), until its scripts are done (10 minutes of virtual time at most), and reads
/// what it recorded; `blank_s`: the browser's own start, as measured apart.
fn open_page(browser: &str, page: &str, profile: &Path, blank_s: f64) -> anyhow::Result<PageLoad> {
    let start = Instant::now();
    let out = headless_chromium(browser, page, profile, 600_000);
    let wall_s = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(profile);
    let out = out.with_context(|| format!("{browser} {page}"))?;
    let dom = String::from_utf8_lossy(&out.stdout);
    if dom_attr(&dom, "data-ready").as_deref() != Some("1") {
        anyhow::bail!(
            "{page}: the page did not get ready in {browser} ({}; error: {:?}; stderr: {})",
            out.status,
            dom_attr(&dom, "data-error"),
            String::from_utf8_lossy(&out.stderr)
                .lines()
                .last()
                .unwrap_or("")
        );
    }
    let num = |name: &str| dom_attr(&dom, name).and_then(|v| v.parse::<f64>().ok());
    Ok(PageLoad {
        wall_s,
        blank_s,
        ready_ms: num("data-ready-ms"),
        count: num("data-count").map(|v| v as usize),
        rows: num("data-rows").map(|v| v as usize),
    })
}

/// What `bench browse` measures: for each entry of `garments`, a dataset of at least that many
/// garments under `out` (as many copies of `source`'s designs as it takes), its site, and its
/// table page opened with `filter` (the part after `#`) where `browser` is given. `build` makes
/// the pipeline over a dataset root.
pub fn bench_browse(
    source: &Pipeline,
    build: impl Fn(PathBuf) -> anyhow::Result<Pipeline>,
    garments: &[usize],
    out: &Path,
    browser: Option<&str>,
    filter: &str,
) -> anyhow::Result<Vec<ScaleRow>> {
    let per_copy = browse::garment_table(source)?.ids.len().max(1);
    // the browser's own start, from a blank page, to tell the page's work from it
    let blank_s = match browser {
        Some(b) => {
            let blank = out.join("blank.html");
            write_atomic(
                &blank,
                b"<!DOCTYPE html><html><body data-ready=\"1\"></body></html>",
            )?;
            let mut times = Vec::new();
            for k in 0..3 {
                let profile = out.join(format!("profile_blank_{k}"));
                let address = format!("file://{}", blank.display());
                times.push(open_page(b, &address, &profile, 0.0)?.wall_s);
            }
            times.sort_by(f64::total_cmp);
            times[1]
        }
        None => 0.0,
    };
    let mut rows = Vec::new();
    for &g in garments {
        let n = g.div_ceil(per_copy).max(1);
        let root = out.join(format!("garments_{g}"));
        if root.exists() {
            std::fs::remove_dir_all(&root).with_context(|| root.display().to_string())?;
        }
        write_copies(source, &root, n)?;
        let p = build(root.clone())?;
        let site = root.join("browse");
        let start = Instant::now();
        let summary = browse::write_site(&p, &site)?;
        let site_s = start.elapsed().as_secs_f64();
        let data = crate::stats::disk_use(&site.join("data"))?;
        let page = match browser {
            Some(b) => {
                let profile = out.join(format!("profile_{n}"));
                let address = format!("file://{}#{filter}", summary.index.display());
                Some(open_page(b, &address, &profile, blank_s)?)
            }
            None => None,
        };
        rows.push(ScaleRow {
            garments: summary.garments,
            columns: summary.columns,
            data_files: data.files as usize,
            data_bytes: data.bytes,
            site_s,
            page,
        });
    }
    Ok(rows)
}

/// The batch's summary.md: what was made from which dataset, and [`report`]'s table.
pub fn summary(garments: &[usize], source: &Path, rows: &[ScaleRow], filter: &str) -> String {
    let asked: Vec<String> = garments.iter().map(|g| g.to_string()).collect();
    format!(
        "# The browse site by dataset size\n\n`garmentgen bench browse --garments {}` over {}: \
         the designs of that dataset repeated under new ids (tables only; renders and \
         thumbnails of the first copy only).\n\n{}",
        asked.join(","),
        source.display(),
        report(rows, filter)
    )
}

/// The batch as a markdown table, each figure also as a ratio to the first row's.
pub fn report(rows: &[ScaleRow], filter: &str) -> String {
    let mut s = String::from(
        "| garments | columns | data files | data MB | site written, × the first | page ready (`data-ready-ms`), × the first | browser process less a blank page's, × the first | rows the filter leaves |\n|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let Some(first) = rows.first() else {
        return s;
    };
    let ratio = |a: f64, b: f64| {
        if b > 0.0 {
            format!("{:.2}", a / b)
        } else {
            "-".into()
        }
    };
    for r in rows {
        let ready = match (
            r.page.as_ref().and_then(|p| p.ready_ms),
            first.page.as_ref().and_then(|p| p.ready_ms),
        ) {
            (Some(a), Some(b)) => ratio(a, b),
            _ => "-".into(),
        };
        let wall = match (&r.page, &first.page) {
            (Some(a), Some(b)) => ratio(a.wall_s - a.blank_s, b.wall_s - b.blank_s),
            _ => "-".into(),
        };
        let count = r
            .page
            .as_ref()
            .and_then(|p| Some(format!("{} of {}", p.count?, p.rows?)))
            .unwrap_or_else(|| "-".into());
        s += &format!(
            "| {} | {} | {} | {:.1} | {} | {} | {} | {} |\n",
            r.garments,
            r.columns,
            r.data_files,
            r.data_bytes as f64 / 1e6,
            ratio(r.site_s, first.site_s),
            ready,
            wall,
            count
        );
    }
    s += &format!("\nThe page opened at `index.html#{filter}`.\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn copies_move_designs_past_the_originals_and_keep_their_body() {
        assert_eq!(copy_id("design_00003_mean", 0, 20), "design_00003_mean");
        assert_eq!(copy_id("design_00003_mean", 2, 20), "design_000043_mean");
        assert_eq!(copy_id("design_00003", 2, 20), "design_000043");
        assert_eq!(
            copy_id("design_00019_random", 1, 20),
            "design_000039_random"
        );
        assert_eq!(copy_id("shirt_a", 3, 20), "shirt_a_copy3");
        assert_eq!(copy_id("design_x", 1, 20), "design_x_copy1");
        // no two copies of a dataset's ids meet
        let ids: Vec<Option<String>> = (0..20)
            .flat_map(|d| ["", "_mean", "_random"].map(move |t| Some(format!("design_{d:05}{t}"))))
            .collect();
        let stride = design_stride(&ids);
        assert_eq!(stride, 20);
        let mut all = std::collections::HashSet::new();
        for k in 0..50 {
            for id in ids.iter().flatten() {
                assert!(all.insert(copy_id(id, k, stride)), "{id} in copy {k}");
            }
        }
    }
}
