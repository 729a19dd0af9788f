//! The qc stage end to end: a verdict for every garment, the finished and the failed, with the
//! values behind it; thresholds from pipeline.toml.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::{Pipeline, RunOptions, StageSummary};
use garmentgen_core::table::read_parquet;
use polars::prelude::DataFrame;
use std::path::Path;

mod common;
use common::headless_images_loaded;
use std::time::Duration;

/// Row `i` of the string column `c`.
fn str_at(df: &DataFrame, c: &str, i: usize) -> Option<String> {
    df.column(c)
        .unwrap()
        .str()
        .unwrap()
        .get(i)
        .map(str::to_string)
}

/// The reference data of GarmentCode the test reads.
fn shared() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/garmentcode")
}

/// Two box-mesh sources in `dir`/specs: GarmentCode's pencil dress, and a copy whose first
/// stitch names an edge that does not exist (no box mesh can be made of it).
fn write_sources(dir: &Path) {
    let specs = dir.join("specs");
    std::fs::create_dir(&specs).unwrap();
    let dress = shared().join("patterns/dress_pencil_specification.json");
    std::fs::copy(&dress, specs.join("dress_specification.json")).unwrap();
    let mut broken: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&dress).unwrap()).unwrap();
    broken["pattern"]["stitches"][0][0]["edge"] = serde_json::json!(99);
    std::fs::write(
        specs.join("broken_specification.json"),
        serde_json::to_vec(&broken).unwrap(),
    )
    .unwrap();
}

/// The pipeline of `dir` (its dataset ds/) with these lines added to `[stages.drapes]` and
/// `[stages.qc]`: the two sources on mean_all, 30 frames.
fn pipeline_with(dir: &Path, drapes: &str, qc: &str) -> Pipeline {
    let text = format!(
        "[dataset]\nsize = 0\nseed = 3\nout = \"ds\"\n[stages.meshes]\nsources = [{{ folder = \"specs\", body_obj = \"{}\", body_segmentation = \"{}\" }}]\n\
         [stages.drapes]\nmax_frames = 30\nmaterials = [\"mid_bending\"]\nbackend = \"cpu\"\n{drapes}\n[stages.qc]\n{qc}\n",
        shared().join("bodies/mean_all.obj").display(),
        shared().join("bodies/ggg_body_segmentation.json").display()
    );
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    build_pipeline(
        &load_config(Some(&dir.join("pipeline.toml"))).unwrap(),
        None,
    )
    .unwrap()
}

/// qc.parquet, and the rows of the dress and of the broken pattern in it.
fn qc_table(p: &Pipeline) -> (DataFrame, usize, usize) {
    let df = read_parquet(&p.root.join("qc/qc.parquet")).unwrap();
    assert_eq!(df.height(), 2);
    let ids = df.column("sample_id").unwrap().str().unwrap().clone();
    let row = |id: &str| (0..df.height()).find(|&i| ids.get(i) == Some(id)).unwrap();
    let (dress, broken) = (row("dress"), row("broken"));
    (df, dress, broken)
}

/// The run's counts of finished and failed samples of `stage`.
fn counts(s: &[StageSummary], stage: &str) -> (usize, usize) {
    let x = s.iter().find(|x| x.stage == stage).unwrap();
    (x.done, x.failed)
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn every_garment_gets_a_verdict_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    write_sources(dir.path());
    let opts = RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(300),
        compact_every: 4,
        ..RunOptions::for_targets(&["qc"])
    };
    let p = pipeline_with(dir.path(), "", "");
    let s = p.run(&opts).unwrap();
    assert_eq!(counts(&s, "meshes"), (1, 1));
    assert_eq!(counts(&s, "drapes"), (1, 0));
    assert_eq!(
        counts(&s, "qc"),
        (2, 0),
        "a verdict for the failed box mesh too"
    );
    let slide = check_first_verdicts(&p);
    check_stats_and_report(&p, dir.path());
    check_thresholds_from_the_configuration(dir.path(), &opts, slide);
    check_a_timeout(dir.path(), &opts);

    // an unknown key is an error that names it
    std::fs::write(
        dir.path().join("pipeline.toml"),
        "[dataset]\nsize = 0\nseed = 3\n[stages.qc]\nmax_slid_cm = 3\n",
    )
    .unwrap();
    let e = format!(
        "{:#}",
        load_config(Some(&dir.path().join("pipeline.toml"))).unwrap_err()
    );
    assert!(e.contains("max_slid_cm"), "{e}");
}

/// The verdicts of the first run: the broken pattern rejected with its meshing error, the dress
/// (30 frames: still falling) not static, with the drape's values; returns the dress's slide.
fn check_first_verdicts(p: &Pipeline) -> f64 {
    let (df, dress, broken) = qc_table(p);
    let st = |c: &str, i: usize| str_at(&df, c, i);
    let b = |c: &str, i: usize| df.column(c).unwrap().bool().unwrap().get(i).unwrap();
    let f = |c: &str, i: usize| df.column(c).unwrap().f64().unwrap().get(i);
    let int = |c: &str, i: usize| df.column(c).unwrap().i64().unwrap().get(i);
    // the box mesh that could not be made: rejected, with the meshing error
    assert!(!b("accepted", broken));
    assert_eq!(st("reason", broken).as_deref(), Some("mesh_generation"));
    assert!(
        st("detail", broken).unwrap().contains("edge"),
        "{:?}",
        st("detail", broken)
    );
    assert_eq!(st("drape_status", broken), None);
    // 30 frames: the dress is still falling, so not static; its values are the drape's
    assert!(!b("accepted", dress));
    assert_eq!(st("reason", dress).as_deref(), Some("static_equilibrium"));
    assert_eq!(st("drape_status", dress).as_deref(), Some("not_static"));
    assert_eq!(int("frames", dress), Some(30));
    let drapes = read_parquet(&p.root.join("drapes/drapes.parquet")).unwrap();
    for c in ["body_intersections", "self_intersections"] {
        assert_eq!(
            int(c, dress),
            drapes.column(c).unwrap().i64().unwrap().get(0)
        );
    }
    assert_eq!(int("non_finite_vertices", dress), Some(0));
    // this dress's waist seam starts 25 cm below the waist level and is pulled up by its
    // attachment: no slide
    assert_eq!(st("slide_label", dress).as_deref(), Some("lower_interface"));
    let slide = f("slide_cm", dress).unwrap();
    assert!(slide < 1.0, "slide {slide} cm");
    slide
}

/// The GarmentCodeData table's "all" row, recounted from drapes.parquet and qc.parquet: every qc
/// garment is a drape; the box mesh that failed is an other failure; a drape passes when static
/// with at most 35 and 300 crossing edges.
fn check_garmentcodedata_table(
    gcd: &polars::prelude::DataFrame,
    qc: &polars::prelude::DataFrame,
    drapes: &polars::prelude::DataFrame,
) {
    let all = gcd.height() - 1;
    let key = gcd.column("garment_type").unwrap().str().unwrap().get(all);
    assert_eq!(key, Some("all"));
    let n = |c: &str| gcd.column(c).unwrap().u64().unwrap().get(all).unwrap();
    let status = drapes.column("status").unwrap().str().unwrap().clone();
    let body = drapes
        .column("body_intersections")
        .unwrap()
        .i64()
        .unwrap()
        .clone();
    let cloth = drapes
        .column("self_intersections")
        .unwrap()
        .i64()
        .unwrap()
        .clone();
    let passing = (0..drapes.height())
        .filter(|&i| {
            status.get(i) == Some("static")
                && body.get(i).unwrap() <= 35
                && cloth.get(i).unwrap() <= 300
        })
        .count() as u64;
    let not_static = (0..drapes.height())
        .filter(|&i| status.get(i) == Some("not_static"))
        .count() as u64;
    assert_eq!(n("drapes"), qc.height() as u64);
    assert_eq!(n("pass"), passing);
    assert_eq!(n("not_static"), not_static);
    assert_eq!(n("other_failure"), 1, "the box mesh that failed");
    assert_eq!(n("time_limit"), 0);
    assert_eq!(n("qc_accepted"), accepted_count(qc));
}

/// How many garments of a qc table are accepted.
fn accepted_count(qc: &polars::prelude::DataFrame) -> u64 {
    qc.column("accepted")
        .unwrap()
        .bool()
        .unwrap()
        .sum()
        .unwrap_or(0) as u64
}

/// The stats say what the files say (samples per stage, acceptance, rejections by reason, drape
/// time), their plots are PNGs, and the report page is self-contained with every image
/// decoding in a browser.
fn check_stats_and_report(p: &Pipeline, dir: &Path) {
    let (df, _, _) = qc_table(p);
    let drapes = read_parquet(&p.root.join("drapes/drapes.parquet")).unwrap();
    let tables = garmentgen::stats::dataset_stats(p).unwrap();
    let table = |title: &str| {
        tables
            .iter()
            .find(|t| t.title.starts_with(title))
            .unwrap_or_else(|| panic!("no table {title}"))
            .df
            .clone()
    };
    let stages = table("samples per stage");
    let stage_row = |name: &str| {
        let names = stages.column("stage").unwrap().str().unwrap().clone();
        let i = (0..stages.height())
            .find(|&i| names.get(i) == Some(name))
            .unwrap();
        let n = |c: &str| stages.column(c).unwrap().u64().unwrap().get(i).unwrap();
        (n("ok"), n("failed"))
    };
    assert_eq!(stage_row("meshes"), (1, 1));
    assert_eq!(stage_row("drapes"), (1, 0));
    assert_eq!(stage_row("qc"), (2, 0));
    let accepted = table("qc: accepted");
    assert_eq!(accepted.height(), 2, "the sources' garments and all");
    let n = |c: &str| accepted.column(c).unwrap().u64().unwrap().get(1).unwrap();
    assert_eq!((n("garments"), n("accepted")), (2, accepted_count(&df)));
    let reasons = table("qc: rejections by reason");
    let r = reasons.column("reason").unwrap().str().unwrap().clone();
    let c = reasons.column("count").unwrap().u64().unwrap().clone();
    let got: Vec<(String, u64)> = (0..reasons.height())
        .map(|i| (r.get(i).unwrap().to_string(), c.get(i).unwrap()))
        .collect();
    assert_eq!(
        got,
        [
            ("mesh_generation".to_string(), 1),
            ("static_equilibrium".to_string(), 1)
        ]
    );
    let mean_time = table("drape wall time")
        .column("time_s_mean")
        .unwrap()
        .f64()
        .unwrap()
        .get(0)
        .unwrap();
    let time = drapes.column("time_s").unwrap().f64().unwrap().get(0);
    assert_eq!(Some(mean_time), time);
    use garmentgen::stats::{format_stats, StatsFormat};
    assert!(format_stats(&tables, StatsFormat::Text).contains("static_equilibrium"));
    let markdown = format_stats(&tables, StatsFormat::Markdown);
    assert!(
        markdown.contains("### GarmentCodeData's checks by body\n"),
        "{markdown}"
    );
    assert!(
        markdown.lines().any(|l| l.starts_with("| all ")),
        "a pipe table row for all garments: {markdown}"
    );
    assert!(
        markdown.contains("| pass_percent | on_second_attempt | not_static |"),
        "a pipe table's header on one line, its cells not wrapped: {markdown}"
    );
    check_garmentcodedata_table(
        &table("GarmentCodeData's checks by garment type"),
        &df,
        &drapes,
    );
    let by_body = table("GarmentCodeData's checks by body");
    let by_type = table("GarmentCodeData's checks by garment type");
    let last = |t: &polars::prelude::DataFrame, c: &str| {
        t.column(c).unwrap().u64().unwrap().get(t.height() - 1)
    };
    for c in [
        "drapes",
        "pass",
        "not_static",
        "other_failure",
        "qc_accepted",
    ] {
        assert_eq!(
            last(&by_body, c),
            last(&by_type, c),
            "{c}: all bodies against all types"
        );
    }
    let plots = dir.join("plots");
    let files = garmentgen::stats::write_plots(p, &tables, &plots).unwrap();
    for name in [
        "qc_rejections.png",
        "qc_accepted_percent.png",
        "drape_time_s.png",
        "drape_frames.png",
    ] {
        let bytes = std::fs::read(plots.join(name)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{name}");
        assert!(files.contains(&plots.join(name)));
    }
    // the report page: self-contained, and every image decodes in a browser
    let page = garmentgen::stats::html_report(p, &tables).unwrap();
    assert!(!page.contains("src=\"http") && !page.contains("src=\"file"));
    let html = dir.join("report.html");
    std::fs::write(&html, &page).unwrap();
    let loaded = headless_images_loaded(&html);
    assert_eq!(loaded, (files.len(), files.len()), "(decoded, images)");
}

/// Thresholds come from pipeline.toml: without the static check the dress passes (its
/// intersections under the limits), and only qc runs again when the drapes keep the retry
/// limits they were made with (else those follow qc's and the drapes are remade); a slide
/// limit below the dress's measured slide rejects it for that.
fn check_thresholds_from_the_configuration(dir: &Path, opts: &RunOptions, slide: f64) {
    let keep_retry_limits = "retry_max_body_intersections = 35\nretry_max_self_intersections = 300";
    let no_limits =
        "require_static = false\nmax_body_intersections = 100000\nmax_self_intersections = 100000";
    let p = pipeline_with(dir, keep_retry_limits, no_limits);
    let s = p.run(opts).unwrap();
    assert_eq!((counts(&s, "drapes").0, counts(&s, "qc").0), (0, 2));
    let (df, dress, _) = qc_table(&p);
    assert!(df
        .column("accepted")
        .unwrap()
        .bool()
        .unwrap()
        .get(dress)
        .unwrap());
    assert_eq!(str_at(&df, "reason", dress), None);
    let slide_limit = format!("{no_limits}\nmax_slide_cm = {}", slide - 0.5);
    let p = pipeline_with(dir, keep_retry_limits, &slide_limit);
    p.run(opts).unwrap();
    let (df, dress, _) = qc_table(&p);
    assert_eq!(str_at(&df, "reason", dress).as_deref(), Some("slid_down"));
}

/// A drape that passes the runner's time limit is GarmentCodeData's timeout, told by the
/// failure's kind in the ledger; the broken pattern keeps its verdict.
fn check_a_timeout(dir: &Path, opts: &RunOptions) {
    let p = pipeline_with(dir, "substeps = 1000", "");
    let s = p
        .run(&RunOptions {
            sample_timeout: Duration::from_secs(1),
            ..opts.clone()
        })
        .unwrap();
    assert_eq!(counts(&s, "drapes").1, 1);
    let (df, dress, broken) = qc_table(&p);
    let st = |c: &str, i: usize| str_at(&df, c, i);
    assert_eq!(st("reason", dress).as_deref(), Some("simulation_timeout"));
    assert!(
        st("detail", dress)
            .unwrap()
            .starts_with("time limit passed"),
        "{:?}",
        st("detail", dress)
    );
    assert_eq!(st("reason", broken).as_deref(), Some("mesh_generation"));
}
