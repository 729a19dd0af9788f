//! A damaged ledger never passes in silence: a garbage journal line is skipped with a warning
//! and the lines after it still count; a damaged entry (bad JSON, an output path that leaves
//! the dataset) is recomputed, with a warning, and nothing outside the dataset is touched; a
//! ledger file that no longer decodes says how to recover.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::ledger::{Ledger, LedgerEntry, LEDGER_COLUMNS};
use garmentgen::runner::{Pipeline, RunOptions, StageSummary};
use garmentgen_core::table::{dataframe_to_parquet, rows_to_dataframe, Row, Value};
use std::path::{Path, PathBuf};
use std::time::Duration;

fn pipeline(dir: &Path) -> Pipeline {
    let text = "[dataset]\nsize = 5\nseed = 9\nout = \"ds\"\n";
    std::fs::write(dir.join("pipeline.toml"), text).unwrap();
    let cfg = load_config(Some(&dir.join("pipeline.toml"))).unwrap();
    build_pipeline(&cfg, None).unwrap()
}

fn run_bodies(p: &Pipeline) -> StageSummary {
    p.run(&RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(120),
        ..RunOptions::for_targets(&["bodies"])
    })
    .unwrap()
    .remove(0)
}

fn done_line(e: &LedgerEntry) -> String {
    serde_json::json!({"event": "done", "entry": e}).to_string()
}

/// The made bodies' ledger entries, and the ledger's file paths.
fn made(dir: &Path) -> (Pipeline, Vec<LedgerEntry>, PathBuf, PathBuf) {
    let p = pipeline(dir);
    let s = run_bodies(&p);
    assert_eq!((s.done, s.failed), (6, 0));
    let entries: Vec<LedgerEntry> = Ledger::load(&p.root, "bodies")
        .unwrap()
        .entries
        .into_values()
        .collect();
    let (parquet, journal) = Ledger::paths(&p.root, "bodies");
    (p, entries, parquet, journal)
}

#[test]
fn a_garbage_journal_line_is_skipped_and_the_rest_kept() {
    let dir = tempfile::tempdir().unwrap();
    let (p, entries, parquet, journal) = made(dir.path());
    // the ledger as a journal only, with garbage in the middle
    std::fs::remove_file(&parquet).unwrap();
    let mut lines: Vec<String> = entries.iter().map(done_line).collect();
    lines.insert(2, "{\"event\": \"done\", \"entry\": {garbage".into());
    lines.insert(4, "\u{0}\u{0}binary junk".into());
    std::fs::write(&journal, lines.join("\n") + "\n").unwrap();
    let l = Ledger::load(&p.root, "bodies").unwrap();
    assert_eq!(l.entries.len(), 6, "every good line counts");
    assert_eq!(l.warnings.len(), 2, "{:?}", l.warnings);
    let name = journal.display().to_string();
    assert!(
        l.warnings[0].contains(&format!("{name}:3")),
        "{}",
        l.warnings[0]
    );
    assert!(
        l.warnings[1].contains(&format!("{name}:5")),
        "{}",
        l.warnings[1]
    );
    // nothing is recomputed: the samples after the garbage are up to date
    let s = run_bodies(&p);
    assert_eq!((s.done, s.skipped), (0, 6));
}

/// Rewrites the compacted ledger with `damage` applied to the row of sample `id`.
fn rewrite_ledger(parquet: &Path, entries: &[LedgerEntry], id: &str, damage: &dyn Fn(&mut Row)) {
    let rows: Vec<Row> = entries
        .iter()
        .map(|e| {
            let mut r = Row::new();
            let s = |v: &str| Value::Str(v.to_string());
            r.insert("sample_id".into(), s(&e.sample_id));
            r.insert("status".into(), s("ok"));
            r.insert("fingerprint".into(), s(&e.fingerprint));
            r.insert("duration_s".into(), Value::F64(e.duration_s));
            r.insert("attempts".into(), Value::I64(e.attempts as i64));
            r.insert("finished_unix".into(), Value::F64(e.finished_unix));
            r.insert(
                "outputs".into(),
                s(&serde_json::to_string(&e.outputs).unwrap()),
            );
            r.insert("row".into(), s(&serde_json::to_string(&e.row).unwrap()));
            if e.sample_id == id {
                damage(&mut r);
            }
            r
        })
        .collect();
    let mut df = rows_to_dataframe(LEDGER_COLUMNS, &rows).unwrap();
    std::fs::write(parquet, dataframe_to_parquet(&mut df).unwrap()).unwrap();
}

#[test]
fn a_damaged_entry_is_recomputed_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let (p, entries, parquet, _) = made(dir.path());
    for (what, damage) in [
        (
            "outputs",
            &(|r: &mut Row| {
                r.insert("outputs".into(), Value::Str("[{\"path\": \"bod".into()));
            }) as &dyn Fn(&mut Row),
        ),
        ("row", &|r: &mut Row| {
            r.insert("row".into(), Value::Str("{\"sample_id\": ".into()));
        }),
    ] {
        rewrite_ledger(&parquet, &entries, "00002", damage);
        let l = Ledger::load(&p.root, "bodies").unwrap();
        assert_eq!(l.warnings.len(), 1, "{what}: {:?}", l.warnings);
        let w = &l.warnings[0];
        assert!(
            w.contains("00002") && w.contains(what) && w.contains("recomputed"),
            "{what}: {w}"
        );
        assert!(!l.entries.contains_key("00002"));
        let s = run_bodies(&p);
        assert_eq!(
            (s.done, s.skipped),
            (1, 5),
            "{what}: only the damaged sample runs"
        );
    }
}

#[test]
fn an_output_path_outside_the_dataset_is_never_touched() {
    let dir = tempfile::tempdir().unwrap();
    let (p, entries, parquet, journal) = made(dir.path());
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, b"not the dataset's").unwrap();
    let absolute = dir.path().join("absolute.txt");
    std::fs::write(&absolute, b"not the dataset's either").unwrap();
    for bad in ["../victim.txt".to_string(), absolute.display().to_string()] {
        // a finished sample whose recorded outputs point outside the dataset
        let mut e = entries
            .iter()
            .find(|e| e.sample_id == "00001")
            .unwrap()
            .clone();
        e.outputs[0].path = bad.clone();
        e.finished_unix += 1.0;
        std::fs::write(&journal, done_line(&e) + "\n").unwrap();
        let l = Ledger::load(&p.root, "bodies").unwrap();
        assert!(
            l.warnings.iter().any(|w| w.contains(&format!("{bad:?}"))),
            "{:?}",
            l.warnings
        );
        // the Parquet ledger's entry stands; the bad event is skipped
        assert_eq!(l.entries["00001"].outputs, entries[1].outputs);
        run_bodies(&p);
        assert!(victim.exists() && absolute.exists(), "{bad}: deleted");
        // the same path in the compacted ledger: the entry is recomputed, nothing deleted
        rewrite_ledger(&parquet, &entries, "00001", &|r: &mut Row| {
            let mut outputs = entries[1].outputs.clone();
            outputs[0].path = bad.clone();
            r.insert(
                "outputs".into(),
                Value::Str(serde_json::to_string(&outputs).unwrap()),
            );
        });
        let s = run_bodies(&p);
        assert_eq!((s.done, s.skipped), (1, 5), "{bad}");
        assert!(victim.exists() && absolute.exists(), "{bad}: deleted");
    }
}

#[test]
fn a_ledger_that_does_not_decode_says_how_to_recover() {
    let dir = tempfile::tempdir().unwrap();
    let (p, _, parquet, _) = made(dir.path());
    std::fs::write(&parquet, b"PAR1 this is not parquet").unwrap();
    let Err(e) = Ledger::load(&p.root, "bodies") else {
        panic!("a damaged ledger loaded");
    };
    let e = format!("{e:#}");
    assert!(
        e.contains(&parquet.display().to_string()) && e.contains("remove it"),
        "{e}"
    );
    std::fs::remove_file(&parquet).unwrap();
    // every body is checked again; none of the files changed, but the ledger lost them
    let s = run_bodies(&p);
    assert_eq!(s.done, 6);
}

#[test]
fn show_on_a_damaged_table_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (p, _, _, _) = made(dir.path());
    let table = p.root.join("bodies").join("bodies.parquet");
    std::fs::write(&table, b"PAR1 cut off").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_garmentgen"))
        .args([
            "--config",
            dir.path().join("pipeline.toml").to_str().unwrap(),
            "show",
            "bodies",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains(&table.display().to_string()), "{err}");
    // the run rewrites the table from its ledger
    run_bodies(&p);
    garmentgen_core::table::read_parquet(&table).unwrap();
}
