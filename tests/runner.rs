//! The runner end to end: up-to-date detection, incremental growth, invalidation through the DAG,
//! failures, time limits, retries, corrupted artifacts and kill -9.

use garmentgen::config::{load_config, parse_config, LoadedConfig};
use garmentgen::registry::{build_pipeline, build_stages};
use garmentgen::runner::ledger::{Ledger, Status};
use garmentgen::runner::{Pipeline, RunOptions, StageSummary};
use garmentgen_core::stage::{
    FailureKind, FileSpec, InputRecord, OutputFile, PlanContext, SampleContext, SampleFailure,
    SamplePlan, SampleRef, Stage, TableSpec,
};
use garmentgen_core::table::{read_parquet, ColumnSpec, ColumnType, Row, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Duration;

fn config(dir: &Path, size: usize, extra: &str) -> LoadedConfig {
    let text =
        format!("[dataset]\nsize = {size}\nseed = 7\nout = \"ds\"\n[stages.bodies]\n{extra}\n");
    let path = dir.join("pipeline.toml");
    std::fs::write(&path, text).unwrap();
    load_config(Some(&path)).unwrap()
}

/// Runs the test stage `counts` and what it needs (the bodies), not the whole pipeline.
fn opts() -> RunOptions {
    RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(60),
        compact_every: 4,
        ..RunOptions::for_targets(&["counts"])
    }
}

fn get<'a>(s: &'a [StageSummary], stage: &str) -> &'a StageSummary {
    s.iter().find(|x| x.stage == stage).unwrap()
}

/// A downstream test stage: reads each body's OBJ, writes its vertex count; fails or panics or
/// hangs on request, to exercise the runner.
struct CountVertices {
    offset: i64,
    fail: Vec<String>,
    panic: Vec<String>,
    hang: Vec<String>,
    /// These samples meet a full disk (ENOSPC) while they work.
    disk_full: Vec<String>,
    /// These samples say they diverged (a failure of kind non_finite).
    diverge: Vec<String>,
}

impl Stage for CountVertices {
    fn name(&self) -> &'static str {
        "counts"
    }
    fn code_version(&self) -> &'static str {
        "1"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["bodies"]
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({ "offset": self.offset })
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "counts.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", ColumnType::Str, "", ""),
                ColumnSpec::new("count", ColumnType::I64, "", ""),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        Ok((ctx.upstream_samples)("bodies")
            .into_iter()
            .map(|id| SamplePlan {
                inputs: vec![SampleRef {
                    stage: "bodies".into(),
                    sample: id.clone(),
                }],
                id,
                params: serde_json::json!({}),
            })
            .collect())
    }
    fn run_sample(
        &self,
        s: &SamplePlan,
        ctx: &SampleContext,
    ) -> anyhow::Result<garmentgen_core::stage::SampleOutput> {
        if self.fail.contains(&s.id) {
            anyhow::bail!("asked to fail");
        }
        if self.panic.contains(&s.id) {
            panic!("asked to panic");
        }
        if self.diverge.contains(&s.id) {
            let e = SampleFailure {
                kind: FailureKind::NonFinite,
                message: "asked to diverge".into(),
            };
            return Err(anyhow::Error::new(e).context("counting"));
        }
        if self.disk_full.contains(&s.id) {
            let e = std::io::Error::from(std::io::ErrorKind::StorageFull);
            return Err(anyhow::Error::new(e).context("writing /the/dataset/scratch.bin"));
        }
        if self.hang.contains(&s.id) {
            while !ctx.is_cancelled() {
                std::thread::sleep(Duration::from_millis(10));
            }
            anyhow::bail!("cancelled");
        }
        let body = ctx.input_mesh_file(&s.inputs[0], "body")?;
        let n = garmentgen_mesh::mesh_file::read_mesh_file(&body)?
            .positions
            .len() as i64
            + self.offset;
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(s.id.clone()));
        row.insert("count".into(), Value::I64(n));
        Ok(garmentgen_core::stage::SampleOutput {
            files: vec![OutputFile {
                name: "count.txt".into(),
                bytes: n.to_string().into_bytes(),
            }],
            row,
            ..Default::default()
        })
    }
}

fn pipeline(cfg: &LoadedConfig, counts: CountVertices) -> Pipeline {
    let mut stages = build_stages(cfg).unwrap();
    stages.push(Arc::new(counts));
    Pipeline::new(
        cfg.base_dir.join("ds"),
        cfg.config.dataset.size,
        cfg.config.dataset.seed,
        stages,
    )
    .unwrap()
}

fn counts(offset: i64) -> CountVertices {
    CountVertices {
        offset,
        fail: vec![],
        panic: vec![],
        hang: vec![],
        disk_full: vec![],
        diverge: vec![],
    }
}

#[test]
fn reruns_only_what_changed() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), 4, "");
    let p = pipeline(&cfg, counts(0));
    let s = p.run(&opts()).unwrap();
    assert_eq!(get(&s, "bodies").done, 5, "4 sampled + mean");
    assert_eq!(get(&s, "counts").done, 5);
    // nothing to do
    let s = p.run(&opts()).unwrap();
    assert_eq!((get(&s, "bodies").done, get(&s, "bodies").skipped), (0, 5));
    assert_eq!(get(&s, "counts").done, 0);
    let table = read_parquet(&p.root.join("bodies/bodies.parquet")).unwrap();
    assert_eq!(table.height(), 5);
    let before = std::fs::read(p.root.join("bodies/00002/body.ply")).unwrap();

    // a downstream parameter: bodies untouched
    let p = pipeline(&cfg, counts(1));
    let s = p.run(&opts()).unwrap();
    assert_eq!(get(&s, "bodies").done, 0);
    assert_eq!(get(&s, "counts").done, 5);

    // growing the dataset computes only the new samples, upstream and downstream
    let cfg = config(dir.path(), 7, "");
    let p = pipeline(&cfg, counts(1));
    let s = p.run(&opts()).unwrap();
    assert_eq!(get(&s, "bodies").done, 3);
    assert_eq!(get(&s, "counts").done, 3);
    assert_eq!(
        std::fs::read(p.root.join("bodies/00002/body.ply")).unwrap(),
        before,
        "old bodies unchanged"
    );
    assert_eq!(
        read_parquet(&p.root.join("bodies/bodies.parquet"))
            .unwrap()
            .height(),
        8
    );
    assert_eq!(
        read_parquet(&p.root.join("counts/counts.parquet"))
            .unwrap()
            .height(),
        8
    );

    // a truncated artifact is detected by its hash and recomputed, with its downstream kept
    let obj = p.root.join("bodies/00004/body.ply");
    let full = std::fs::read(&obj).unwrap();
    std::fs::write(&obj, &full[..full.len() / 2]).unwrap();
    let dry = RunOptions {
        dry_run: true,
        ..opts()
    };
    let s = p.run(&dry).unwrap();
    assert_eq!(get(&s, "bodies").done, 1, "dry run counts what would run");
    assert_eq!(
        std::fs::read(&obj).unwrap().len(),
        full.len() / 2,
        "dry run touches nothing"
    );
    let s = p.run(&opts()).unwrap();
    assert_eq!(get(&s, "bodies").done, 1);
    assert_eq!(
        get(&s, "counts").done,
        0,
        "same fingerprint: downstream stays valid"
    );
    assert_eq!(
        std::fs::read(&obj).unwrap(),
        full,
        "deterministic recomputation"
    );
    // an edited table is rewritten
    std::fs::write(p.root.join("bodies/bodies.parquet"), b"garbage").unwrap();
    p.run(&opts()).unwrap();
    assert_eq!(
        read_parquet(&p.root.join("bodies/bodies.parquet"))
            .unwrap()
            .height(),
        8
    );

    // a body parameter: everything downstream of it reruns
    let cfg = config(dir.path(), 7, "arm_angle_range_deg = 5.0");
    let p = pipeline(&cfg, counts(1));
    let s = p.run(&opts()).unwrap();
    assert_eq!(get(&s, "bodies").done, 8);
    assert_eq!(get(&s, "counts").done, 8);
}

#[test]
fn failures_panics_and_time_limits_are_recorded_and_retried() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), 5, "");
    let bad = CountVertices {
        offset: 0,
        fail: vec!["00001".into()],
        panic: vec!["00003".into()],
        hang: vec!["00004".into()],
        disk_full: vec![],
        diverge: vec!["00000".into()],
    };
    let p = pipeline(&cfg, bad);
    let o = RunOptions {
        sample_timeout: Duration::from_millis(1500),
        ..opts()
    };
    let s = p.run(&o).unwrap();
    assert_eq!(get(&s, "counts").done, 2);
    assert_eq!(get(&s, "counts").failed, 4);
    let ledger = Ledger::load(&p.root, "counts").unwrap();
    let reason = |id: &str| ledger.entries[id].reason.clone().unwrap_or_default();
    assert_eq!(ledger.entries["00001"].status, Status::Failed);
    assert!(reason("00001").contains("asked to fail"));
    assert!(
        reason("00003").contains("panic") && reason("00003").contains("asked to panic"),
        "{}",
        reason("00003")
    );
    assert!(
        reason("00004").contains("time limit"),
        "{}",
        reason("00004")
    );
    assert_eq!(reason("00000"), "counting: asked to diverge");
    // each failure's kind, from what happened, not from its message
    let kinds = [
        ("00001", FailureKind::Error),
        ("00003", FailureKind::Panic),
        ("00004", FailureKind::TimeLimit),
        ("00000", FailureKind::NonFinite),
    ];
    for (id, kind) in kinds {
        assert_eq!(ledger.entries[id].failure_kind, Some(kind), "{id}");
    }
    assert_eq!(ledger.entries["00002"].failure_kind, None);
    // the ledger Parquet file says the same to any reader, and reads back the same
    let df = read_parquet(&Ledger::paths(&p.root, "counts").0).unwrap();
    let status = df.column("status").unwrap().str().unwrap().clone();
    assert_eq!(
        (0..status.len())
            .filter(|&i| status.get(i) == Some("failed"))
            .count(),
        4
    );
    let ids = df.column("sample_id").unwrap().str().unwrap().clone();
    let kind_column = df.column("failure_kind").unwrap().str().unwrap().clone();
    for (id, kind) in kinds {
        let i = (0..df.height()).find(|&i| ids.get(i) == Some(id)).unwrap();
        assert_eq!(kind_column.get(i), Some(kind.key()), "{id}");
    }
    assert_eq!(
        read_parquet(&p.root.join("counts/counts.parquet"))
            .unwrap()
            .height(),
        2
    );

    // a plain rerun keeps failures; --retry-failed reruns exactly them
    let s = p.run(&o).unwrap();
    assert_eq!((get(&s, "counts").done, get(&s, "counts").failed), (0, 4));
    let reloaded = Ledger::load(&p.root, "counts").unwrap();
    for (id, kind) in kinds {
        assert_eq!(reloaded.entries[id].failure_kind, Some(kind), "{id}");
    }
    let p = pipeline(&cfg, counts(0));
    let s = p
        .run(&RunOptions {
            retry_failed: true,
            ..o.clone()
        })
        .unwrap();
    assert_eq!(get(&s, "counts").done, 4);
    assert_eq!(get(&s, "counts").failed, 0);
    assert_eq!(get(&s, "bodies").done, 0);
    assert_eq!(
        read_parquet(&p.root.join("counts/counts.parquet"))
            .unwrap()
            .height(),
        6
    );
}

/// A downstream stage that reads failed inputs, as a quality-control stage: one verdict per
/// counts sample, finished or failed, from the upstream row or failure.
struct Verdicts;

impl Stage for Verdicts {
    fn name(&self) -> &'static str {
        "verdicts"
    }
    fn code_version(&self) -> &'static str {
        "1"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["counts"]
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({})
    }
    fn reads_failed_inputs(&self) -> bool {
        true
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "verdicts.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", ColumnType::Str, "", ""),
                ColumnSpec::new("verdict", ColumnType::Str, "", ""),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        let mut ids = (ctx.upstream_samples)("counts");
        ids.extend((ctx.upstream_failed)("counts").into_iter().map(|f| f.0));
        Ok(ids
            .into_iter()
            .map(|id| SamplePlan {
                inputs: vec![SampleRef {
                    stage: "counts".into(),
                    sample: id.clone(),
                }],
                id,
                params: serde_json::json!({}),
            })
            .collect())
    }
    fn run_sample(
        &self,
        s: &SamplePlan,
        ctx: &SampleContext,
    ) -> anyhow::Result<garmentgen_core::stage::SampleOutput> {
        let verdict = match ctx.input_record(&s.inputs[0]) {
            Some(InputRecord::Ok(_)) => match ctx.input_value(&s.inputs[0], "count")? {
                Value::I64(n) => format!("ok {n}"),
                v => anyhow::bail!("count is {v:?}"),
            },
            Some(InputRecord::Failed(why)) => format!("failed ({}): {why}", why.kind.key()),
            None => anyhow::bail!("no record"),
        };
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(s.id.clone()));
        row.insert("verdict".into(), Value::Str(verdict));
        Ok(garmentgen_core::stage::SampleOutput {
            row,
            ..Default::default()
        })
    }
}

#[test]
fn a_stage_that_reads_failures_sees_them_and_follows_their_retry() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), 3, "");
    let with = |c: CountVertices| {
        let mut stages = build_stages(&cfg).unwrap();
        stages.push(Arc::new(c));
        stages.push(Arc::new(Verdicts));
        Pipeline::new(cfg.base_dir.join("ds"), 3, 7, stages).unwrap()
    };
    let bad = CountVertices {
        fail: vec!["00001".into()],
        ..counts(0)
    };
    let p = with(bad);
    let o = RunOptions {
        targets: vec!["verdicts".into()],
        ..opts()
    };
    // --only runs nothing upstream: with nothing finished there, nothing to judge
    let only = RunOptions {
        only: true,
        ..o.clone()
    };
    let s = p.run(&only).unwrap();
    assert_eq!((get(&s, "bodies").done, get(&s, "counts").done), (0, 0));
    assert_eq!(get(&s, "verdicts").planned, 0);
    // and a dry run with --only says the same: nothing upstream would run, nothing to judge
    let dry = RunOptions {
        dry_run: true,
        ..only.clone()
    };
    let s = p.run(&dry).unwrap();
    assert_eq!((get(&s, "bodies").done, get(&s, "counts").done), (0, 0));
    assert_eq!(get(&s, "verdicts").planned, 0);
    // a stage named twice is run once
    let twice = RunOptions {
        targets: vec!["verdicts".into(), "counts".into(), "verdicts".into()],
        dry_run: true,
        ..o.clone()
    };
    let s = p.run(&twice).unwrap();
    assert_eq!(s.iter().filter(|x| x.stage == "verdicts").count(), 1);
    let s = p.run(&o).unwrap();
    assert_eq!((get(&s, "counts").done, get(&s, "counts").failed), (3, 1));
    assert_eq!(get(&s, "verdicts").done, 4, "a verdict for the failure too");
    let verdicts = |p: &Pipeline| -> Vec<(String, String)> {
        let df = read_parquet(&p.root.join("verdicts/verdicts.parquet")).unwrap();
        let id = df.column("sample_id").unwrap().str().unwrap().clone();
        let v = df.column("verdict").unwrap().str().unwrap().clone();
        let mut out: Vec<_> = (0..df.height())
            .map(|i| {
                (
                    id.get(i).unwrap().to_string(),
                    v.get(i).unwrap().to_string(),
                )
            })
            .collect();
        out.sort();
        out
    };
    let v = verdicts(&p);
    assert_eq!(v.len(), 4);
    let failed = &v.iter().find(|(id, _)| id == "00001").unwrap().1;
    assert_eq!(failed, "failed (error): asked to fail");
    // the rows it read are the upstream table's
    let counts_df = read_parquet(&p.root.join("counts/counts.parquet")).unwrap();
    let ids = counts_df
        .column("sample_id")
        .unwrap()
        .str()
        .unwrap()
        .clone();
    let n = counts_df.column("count").unwrap().i64().unwrap().clone();
    for i in 0..counts_df.height() {
        let id = ids.get(i).unwrap();
        let got = &v.iter().find(|(x, _)| x == id).unwrap().1;
        assert_eq!(got, &format!("ok {}", n.get(i).unwrap()));
    }
    // nothing changed: nothing runs
    let s = p.run(&o).unwrap();
    assert_eq!(get(&s, "verdicts").done, 0);
    // --only on what stands upstream: the same verdicts, failures included
    p.clean(&["verdicts".into()]).unwrap();
    let s = p.run(&only).unwrap();
    assert_eq!((get(&s, "counts").done, get(&s, "counts").failed), (0, 1));
    assert_eq!(get(&s, "verdicts").done, 4);
    assert_eq!(verdicts(&p), v);
    // the failure retried and finished: exactly its verdict runs again
    let p = with(counts(0));
    let s = p
        .run(&RunOptions {
            retry_failed: true,
            ..o.clone()
        })
        .unwrap();
    assert_eq!(get(&s, "counts").done, 1);
    assert_eq!(
        (get(&s, "verdicts").done, get(&s, "verdicts").skipped),
        (1, 3)
    );
    assert!(verdicts(&p).iter().all(|(_, v)| v.starts_with("ok ")));
}

/// A stage whose samples record how many rows its own table had when they started: the runner
/// rewrites the table as samples finish.
struct SeesOwnTable;

impl Stage for SeesOwnTable {
    fn name(&self) -> &'static str {
        "seen"
    }
    fn code_version(&self) -> &'static str {
        "1"
    }
    fn inputs(&self) -> &'static [&'static str] {
        &["bodies"]
    }
    fn params(&self) -> serde_json::Value {
        serde_json::json!({})
    }
    fn table(&self) -> TableSpec {
        TableSpec {
            file: "seen.parquet",
            columns: vec![
                ColumnSpec::new("sample_id", ColumnType::Str, "", ""),
                ColumnSpec::new("rows_seen", ColumnType::I64, "", ""),
            ],
        }
    }
    fn files(&self) -> Vec<FileSpec> {
        vec![]
    }
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>> {
        Ok((ctx.upstream_samples)("bodies")
            .into_iter()
            .map(|id| SamplePlan {
                inputs: vec![],
                id,
                params: serde_json::json!({}),
            })
            .collect())
    }
    fn run_sample(
        &self,
        s: &SamplePlan,
        ctx: &SampleContext,
    ) -> anyhow::Result<garmentgen_core::stage::SampleOutput> {
        // the worker takes this sample as soon as it hands in the one before, while the runner
        // records that one: give the runner the time to write its table
        std::thread::sleep(Duration::from_millis(200));
        let table = ctx.root.join("seen/seen.parquet");
        let seen = if table.exists() {
            read_parquet(&table)?.height() as i64
        } else {
            0
        };
        let mut row = Row::new();
        row.insert("sample_id".into(), Value::Str(s.id.clone()));
        row.insert("rows_seen".into(), Value::I64(seen));
        Ok(garmentgen_core::stage::SampleOutput {
            row,
            ..Default::default()
        })
    }
}

#[test]
fn a_running_stage_rewrites_its_table_as_samples_finish() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), 3, "");
    let with = || {
        let mut stages = build_stages(&cfg).unwrap();
        stages.push(Arc::new(SeesOwnTable));
        Pipeline::new(cfg.base_dir.join("ds"), 3, 7, stages).unwrap()
    };
    let run = |table_every: Duration| {
        let p = with();
        p.clean(&["seen".into()]).unwrap();
        p.run(&RunOptions {
            targets: vec!["seen".into()],
            jobs: 1,
            table_every,
            ..opts()
        })
        .unwrap();
        let df = read_parquet(&p.root.join("seen/seen.parquet")).unwrap();
        let c = df.column("rows_seen").unwrap().i64().unwrap().clone();
        let mut seen: Vec<i64> = (0..c.len()).map(|i| c.get(i).unwrap()).collect();
        seen.sort();
        seen
    };
    // rewritten after every sample: each one sees those before it
    assert_eq!(run(Duration::ZERO), [0, 1, 2, 3]);
    // not within the interval: only at the end of the stage
    assert_eq!(run(Duration::from_secs(3600)), [0, 0, 0, 0]);
}

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_garmentgen"))
}

#[test]
fn kill_9_loses_only_samples_in_flight() {
    let dir = tempfile::tempdir().unwrap();
    let cfg_path = dir.path().join("pipeline.toml");
    std::fs::write(
        &cfg_path,
        "[dataset]\nsize = 400\nseed = 3\nout = \"ds\"\n[runner]\nledger_compact_every = 50\n",
    )
    .unwrap();
    let mut child = Command::new(bin())
        .args([
            "--config",
            cfg_path.to_str().unwrap(),
            "run",
            "bodies",
            "--jobs",
            "2",
        ])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let root = dir.path().join("ds");
    let done_before = loop {
        std::thread::sleep(Duration::from_millis(100));
        let l = Ledger::load(&root, "bodies").unwrap();
        if l.entries.len() >= 60 {
            break l.entries.len();
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it could be killed"
        );
    };
    // SIGKILL: no destructor, no flush
    child.kill().unwrap();
    child.wait().unwrap();
    let after_kill = Ledger::load(&root, "bodies").unwrap();
    let recorded = after_kill.entries.len();
    assert!(recorded >= done_before);
    // nothing half-written is visible: every recorded output has its hash
    for e in after_kill.entries.values() {
        for o in &e.outputs {
            let h = garmentgen_core::artifact::hash_file(&root.join(&o.path)).unwrap();
            assert_eq!(h, o.hash, "{}", o.path);
        }
    }
    let out = Command::new(bin())
        .args(["--config", cfg_path.to_str().unwrap(), "run", "bodies"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.starts_with("bodies "))
        .expect("summary line");
    let cols: Vec<usize> = line
        .split_whitespace()
        .skip(1)
        .take(5)
        .map(|x| x.parse().unwrap())
        .collect();
    let (planned, done, skipped) = (cols[0], cols[1], cols[2]);
    assert_eq!(planned, 401);
    assert_eq!(
        skipped, recorded,
        "every sample recorded before the kill is kept"
    );
    assert_eq!(done, 401 - recorded, "only the rest is computed");
    assert_eq!(
        read_parquet(&root.join("bodies/bodies.parquet"))
            .unwrap()
            .height(),
        401
    );
    // and a third run does nothing
    let out = Command::new(bin())
        .args(["--config", cfg_path.to_str().unwrap(), "run", "--dry-run"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("401 planned, 0 would run"));
}

#[test]
fn cli_reports_bad_configuration_and_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let run = |toml: &str| {
        let p = dir.path().join("bad.toml");
        std::fs::write(&p, toml).unwrap();
        let out = Command::new(bin())
            .args(["--config", p.to_str().unwrap(), "run", "--dry-run"])
            .output()
            .unwrap();
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let e = run("[dataset]\nsize = 2\nseed = 1\n[stages.bodies]\nmax_draws = 3\narm_range = 2\n");
    assert!(
        e.contains("bad.toml:6") && e.contains("stages.bodies.arm_range"),
        "{e}"
    );
    let e = run("[dataset]\nsize = 2\nseed = 1\n[stages.bodies]\nsource = \"import\"\nimport = [{ obj = \"missing.obj\" }]\n");
    assert!(
        e.contains("stages.bodies.import[0].obj") && e.contains("missing.obj"),
        "{e}"
    );
    let e = run("[dataset]\nsize = 2\nseed = 1\n[stages.drapes]\nx = 1\n");
    assert!(e.contains("stages.drapes"), "{e}");
    // absurd numbers: the key and its line, before anything runs
    for (toml, key, line) in [
        (
            "[stages.patterns]\npng_px_per_cm = 1000",
            "stages.patterns.png_px_per_cm",
            6,
        ),
        (
            "[stages.patterns]\n# sharp\npng_px_per_cm = 0",
            "stages.patterns.png_px_per_cm",
            7,
        ),
        (
            "[stages.meshes]\npng_px_per_cm = -3",
            "stages.meshes.png_px_per_cm",
            6,
        ),
        (
            "[stages.garmentcodedata]\ntexture_px_per_cm = 1e9",
            "stages.garmentcodedata.texture_px_per_cm",
            6,
        ),
        (
            "[runner]\nsample_timeout_s = inf",
            "runner.sample_timeout_s",
            6,
        ),
        (
            "[runner]\nsample_timeout_s = 1e20",
            "runner.sample_timeout_s",
            6,
        ),
        (
            "[runner]\nsample_timeout_s = -1",
            "runner.sample_timeout_s",
            6,
        ),
        ("[stages.drapes]\nsubsteps = 0", "stages.drapes.substeps", 6),
        (
            "[stages.drapes]\nstatic_fraction = 2.0",
            "stages.drapes.static_fraction",
            6,
        ),
        (
            "[stages.bodies]\nheight_range_m = [1.0, 40.0]",
            "stages.bodies.height_range_m",
            6,
        ),
        (
            "[stages.renders]\nambient = nan",
            "stages.renders.ambient",
            6,
        ),
        (
            "[stages.qc]\nmax_slide_cm = nan",
            "stages.qc.max_slide_cm",
            6,
        ),
    ] {
        let e = run(&format!("[dataset]\nsize = 2\nseed = 1\n\n{toml}\n"));
        assert!(
            e.contains(&format!("bad.toml:{line}")) && e.contains(key),
            "{toml}: {e}"
        );
    }
    let out = Command::new(bin())
        .args(["--config", "/nonexistent/p.toml", "status"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/p.toml"));
    // an unknown stage name
    let ok = dir.path().join("ok.toml");
    std::fs::write(&ok, "[dataset]\nsize = 1\nseed = 1\n").unwrap();
    let out = Command::new(bin())
        .args([
            "--config",
            ok.to_str().unwrap(),
            "run",
            "bodys",
            "--dry-run",
        ])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown stage \"bodys\""));
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn imported_bodies_stand_in_for_sampled_and_mean_bodies() {
    let shared =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/reference/garmentcode/bodies");
    let dir = tempfile::tempdir().unwrap();
    let s = |f: &str| shared.join(f).display().to_string();
    let extra = format!(
        "source = \"import\"\nimport = [{{ obj = \"{}\", segmentation = \"{}\" }}, {{ obj = \"{}\" }}]\nmean = {{ obj = \"{}\", segmentation = \"{}\" }}\n",
        s("mean_female.obj"),
        s("ggg_body_segmentation.json"),
        s("mean_male.obj"),
        s("mean_all.obj"),
        s("ggg_body_segmentation.json")
    );
    let cfg = config(dir.path(), 10, &extra);
    let p = build_pipeline(&cfg, None).unwrap();
    let s = p
        .run(&RunOptions {
            targets: vec!["measurements".into()],
            ..opts()
        })
        .unwrap();
    assert_eq!(
        get(&s, "bodies").done,
        3,
        "mean + two imports, dataset.size ignored"
    );
    let df = read_parquet(&p.root.join("bodies/bodies.parquet")).unwrap();
    let kind = df.column("kind").unwrap().str().unwrap().clone();
    let kinds: Vec<String> = (0..kind.len())
        .map(|i| kind.get(i).unwrap().to_string())
        .collect();
    assert_eq!(kinds, ["mean", "imported", "imported"]);
    let seg: serde_json::Value = serde_json::from_slice(
        &std::fs::read(p.root.join("bodies/mean_female/segmentation_ggg.json")).unwrap(),
    )
    .unwrap();
    assert!(seg["left_arm"].as_array().unwrap().len() >= 3094);
    let mesh =
        garmentgen_mesh::mesh_file::read_mesh_file(&p.root.join("bodies/mean/body.ply")).unwrap();
    assert_eq!(mesh.bounds().0[1], 0.0, "feet on the floor");
}

#[test]
fn docs_list_every_column() {
    let cfg = parse_config(garmentgen::config::DEFAULT_PIPELINE_TOML, "default").unwrap();
    let loaded = LoadedConfig {
        config: cfg,
        source: "default".into(),
        base_dir: PathBuf::from("."),
        text: garmentgen::config::DEFAULT_PIPELINE_TOML.into(),
    };
    let p = build_pipeline(&loaded, Some(PathBuf::from("/nonexistent"))).unwrap();
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/dataset.md"))
            .unwrap();
    for name in p.stage_names() {
        let st = p.stage(name).unwrap();
        for c in st.table().columns {
            assert!(
                doc.contains(&format!("`{}`", c.name)),
                "docs/dataset.md lacks column {name}.{}",
                c.name
            );
        }
        for f in st.files() {
            assert!(
                doc.contains(&format!("`{}`", f.name)),
                "docs/dataset.md lacks file {}",
                f.name
            );
        }
    }
    for c in garmentgen::runner::ledger::LEDGER_COLUMNS {
        assert!(
            doc.contains(&format!("`{}`", c.name)),
            "docs lack ledger column {}",
            c.name
        );
    }
}

#[test]
fn a_second_writer_stops_at_once_and_names_the_first() {
    use garmentgen::runner::lock::DatasetLock;
    use garmentgen::runner::shard::Shard;
    let dir = tempfile::tempdir().unwrap();
    let cfg_path = dir.path().join("pipeline.toml");
    std::fs::write(&cfg_path, "[dataset]\nsize = 2\nseed = 3\nout = \"ds\"\n").unwrap();
    let root = dir.path().join("ds");
    let cli = |args: &[&str]| {
        let mut all = vec!["--config", cfg_path.to_str().unwrap()];
        all.extend_from_slice(args);
        Command::new(bin()).args(&all).output().unwrap()
    };
    // the first writer: this test process, as a run would hold it
    let held = DatasetLock::exclusive(&root, "run").unwrap();
    for args in [
        &["run", "bodies"][..],
        &["clean"],
        &["run", "bodies", "--shard", "1/2"],
    ] {
        let t0 = std::time::Instant::now();
        let out = cli(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} ran beside another writer");
        assert!(
            err.contains("is in use by") && err.contains(&format!("pid {}", std::process::id())),
            "{args:?}: {err}"
        );
        assert!(t0.elapsed() < Duration::from_secs(20), "{args:?} waited");
        eprintln!("{args:?}: {}", err.trim());
    }
    assert!(!root.join("bodies").exists(), "nothing was computed");
    // readers need no lock
    for args in [&["status"][..], &["run", "--dry-run"], &["stats"]] {
        let out = cli(args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    drop(held);
    // shards of one split run side by side; the same shard, another split or a whole run not
    let one = DatasetLock::shard(&root, Shard { index: 1, count: 2 }, "run --shard 1/2").unwrap();
    let out = cli(&["run", "bodies", "--shard", "2/2"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for args in [
        &["run", "bodies", "--shard", "1/2"][..],
        &["run", "bodies", "--shard", "1/3"],
        &["run", "bodies"],
    ] {
        let out = cli(args);
        assert!(!out.status.success(), "{args:?} ran beside shard 1/2");
    }
    drop(one);
    let out = cli(&["run", "bodies"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn an_io_error_of_the_dataset_stops_the_run_and_leaves_the_sample_pending() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), 4, "");
    let full = CountVertices {
        disk_full: vec!["00002".into()],
        ..counts(0)
    };
    let p = pipeline(&cfg, full);
    let one_worker = RunOptions { jobs: 1, ..opts() };
    let e = format!("{:#}", p.run(&one_worker).unwrap_err());
    assert!(
        e.contains("00002") && e.contains("/the/dataset/scratch.bin") && e.contains("stops"),
        "{e}"
    );
    let l = Ledger::load(&p.root, "counts").unwrap();
    assert!(
        !l.entries.contains_key("00002"),
        "recorded as the sample's failure"
    );
    assert!(l.interrupted.contains_key("00002"), "left pending");
    // the disk has room again: the next plain run (no --retry-failed) finishes it
    let p = pipeline(&cfg, counts(0));
    let s = p.run(&opts()).unwrap();
    assert_eq!(get(&s, "counts").failed, 0);
    assert!(Ledger::load(&p.root, "counts").unwrap().entries["00002"].status == Status::Ok);

    // an output that cannot be written (a folder in its way) stops the run, naming the path
    let p = pipeline(&cfg, counts(1));
    let blocker = p.root.join("counts/00001/count.txt");
    std::fs::remove_file(&blocker).unwrap();
    std::fs::create_dir_all(blocker.join("in_the_way")).unwrap();
    let e = format!("{:#}", p.run(&one_worker).unwrap_err());
    assert!(e.contains("counts/00001/count.txt"), "{e}");
    let l = Ledger::load(&p.root, "counts").unwrap();
    assert_ne!(l.entries["00001"].status, Status::Failed);
}

#[test]
fn a_run_removes_temp_files_of_killed_runs_and_with_nothing_to_do_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), 3, "");
    let p = pipeline(&cfg, counts(0));
    p.run(&opts()).unwrap();
    // what a kill -9 between a temporary file and its rename leaves
    let stale = [
        p.root.join("counts/00000/.count.txt.4242.ThreadId7.tmp"),
        p.root
            .join(".garmentgen/ledger/.counts.parquet.4242.ThreadId2.tmp"),
        p.root.join("bodies/.bodies.parquet.17.ThreadId1.tmp"),
    ];
    for f in &stale {
        std::fs::write(f, b"half").unwrap();
    }
    // files that only look alike are the user's
    let kept = [
        p.root.join("counts/00000/notes.tmp"),
        p.root.join("counts/00000/.draft.tmp"),
    ];
    for f in &kept {
        std::fs::write(f, b"mine").unwrap();
    }
    let s = p.run(&opts()).unwrap();
    assert!(s.iter().all(|x| x.done == 0));
    for f in &stale {
        assert!(!f.exists(), "{} left", f.display());
    }
    for f in &kept {
        assert!(f.exists(), "{} removed", f.display());
    }
    // a run with nothing to do writes no file (beyond the lock)
    let snapshot = || -> Vec<(PathBuf, std::time::SystemTime, u64)> {
        let mut out = Vec::new();
        let mut dirs = vec![p.root.clone()];
        while let Some(d) = dirs.pop() {
            for e in std::fs::read_dir(&d).unwrap().flatten() {
                let m = e.metadata().unwrap();
                if m.is_dir() {
                    dirs.push(e.path());
                } else if e.file_name() != "lock" {
                    out.push((e.path(), m.modified().unwrap(), m.len()));
                }
            }
        }
        out.sort();
        out
    };
    let before = snapshot();
    std::thread::sleep(Duration::from_millis(20));
    p.run(&opts()).unwrap();
    assert_eq!(snapshot(), before);
}
