//! The contract between a stage and the runner.
//!
//! A stage is a thin adapter: it declares its upstream stages, its parameters (hashed into every
//! fingerprint), its table and its samples; it turns one sample's inputs into output files and a
//! table row by calling domain code. The runner alone decides what is up to date, runs samples
//! in parallel, writes files atomically, keeps the ledger and assembles the table.

use crate::table::{ColumnSpec, Row, Value};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A reference to one sample of one stage.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct SampleRef {
    /// The stage's name.
    pub stage: String,
    /// The sample's id in that stage.
    pub sample: String,
}

/// One unit of work of a stage, as planned before running.
#[derive(Clone, Debug)]
pub struct SamplePlan {
    /// Stable id; also the name of the sample's folder under the stage folder.
    pub id: String,
    /// The upstream samples this one reads.
    pub inputs: Vec<SampleRef>,
    /// Everything specific to this sample that decides its output (its seed, the hash of an
    /// imported file, ...). Hashed into the fingerprint together with the stage parameters.
    pub params: serde_json::Value,
}

/// One file a sample produces, relative to the sample's folder.
#[derive(Clone, Debug)]
pub struct OutputFile {
    /// The file's name in the sample's folder.
    pub name: String,
    /// Its contents, written atomically by the runner.
    pub bytes: Vec<u8>,
}

/// A file of another sample placed unchanged in this sample's folder: by a hard link where the
/// file system allows one (no second copy on disk), else by a copy. Either way the runner places
/// it atomically and records its hash as for a written file. Files in the dataset are never
/// changed in place (every write replaces the file), so a link keeps the content it had when it
/// was placed even after its source is remade.
#[derive(Clone, Debug)]
pub struct LinkedFile {
    /// The file's name in the sample's folder.
    pub name: String,
    /// The file it is the same as (an upstream sample's file, [`SampleContext::input_file`]).
    pub source: PathBuf,
}

/// The column of a stage table in which the runner records how many of a sample's
/// [`SampleOutput::links`] it placed by hard link (the others it copied). A stage that returns
/// links lists it in its table (an I64 column); the runner sets it in every non-empty row of
/// such a sample, the one value of a row the stage does not set itself.
pub const FILES_LINKED_COLUMN: &str = "files_linked";

/// What a sample returns: its files and its row in the stage table. An empty row puts no row in
/// the table (a stage that filters, such as an index of accepted data points).
#[derive(Clone, Debug, Default)]
pub struct SampleOutput {
    /// The sample's files.
    pub files: Vec<OutputFile>,
    /// Files of other samples it holds unchanged (hard links where possible, else copies).
    pub links: Vec<LinkedFile>,
    /// The sample's row in the stage table (empty: no row).
    pub row: Row,
}

/// A file a stage writes per sample, for the documentation.
#[derive(Clone, Debug)]
pub struct FileSpec {
    /// The file's name in the sample's folder.
    pub name: &'static str,
    /// What it holds, for docs/dataset.md.
    pub doc: &'static str,
}

/// The stage table: its file name (under the stage folder) and columns. The runner adds no
/// columns of its own (it only fills [`FILES_LINKED_COLUMN`] where a stage declares it); a stage
/// lists `sample_id` itself.
#[derive(Clone, Debug)]
pub struct TableSpec {
    /// The table's file name under the stage folder.
    pub file: &'static str,
    /// Its columns, in order.
    pub columns: Vec<ColumnSpec>,
}

/// What a stage sees while planning.
pub struct PlanContext<'a> {
    /// `dataset.size` from pipeline.toml.
    pub dataset_size: usize,
    /// `dataset.seed` from pipeline.toml.
    pub seed: u64,
    /// The samples of each upstream stage that are (or, in a dry run, will be) available.
    pub upstream_samples: &'a dyn Fn(&str) -> Vec<String>,
    /// The samples of each upstream stage that failed with their current fingerprint, with the
    /// reason. A stage whose [`Stage::reads_failed_inputs`] is true may list them as inputs.
    pub upstream_failed: &'a dyn Fn(&str) -> Vec<(String, String)>,
    /// Every sample each upstream stage planned, in its plan order, whatever became of it
    /// (finished, failed, or waiting on its own inputs). A plan that must not move when some
    /// upstream sample fails (which body a design is fitted to) is made from this list, with
    /// `upstream_samples` to find what it can read.
    pub upstream_planned: &'a dyn Fn(&str) -> Vec<String>,
}

/// The kind of a sample's failure, recorded in the ledger beside its message
/// (`failure_kind`), so that downstream stages tell them apart without reading the message.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// The stage returned an error.
    Error,
    /// The stage panicked.
    Panic,
    /// The sample passed the runner's time limit (`runner.sample_timeout_s`).
    TimeLimit,
    /// A simulation diverged: a position or velocity became NaN or infinite.
    NonFinite,
}

impl FailureKind {
    /// Every kind.
    pub const ALL: [FailureKind; 4] = [
        FailureKind::Error,
        FailureKind::Panic,
        FailureKind::TimeLimit,
        FailureKind::NonFinite,
    ];

    /// The name in the ledger.
    pub fn key(self) -> &'static str {
        match self {
            FailureKind::Error => "error",
            FailureKind::Panic => "panic",
            FailureKind::TimeLimit => "time_limit",
            FailureKind::NonFinite => "non_finite",
        }
    }

    /// The kind of a ledger name (None: no kind has it).
    pub fn from_key(key: &str) -> Option<FailureKind> {
        FailureKind::ALL.into_iter().find(|k| k.key() == key)
    }

    /// The kind of a failure a stage returned: the [`SampleFailure`] in its chain, else
    /// [`FailureKind::Error`].
    pub fn of_error(e: &anyhow::Error) -> FailureKind {
        e.chain()
            .find_map(|c| c.downcast_ref::<SampleFailure>())
            .map_or(FailureKind::Error, |f| f.kind)
    }
}

/// An error by which a stage says what kind of failure its sample's is (any other error is a
/// [`FailureKind::Error`]). Context added around it keeps the kind.
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct SampleFailure {
    /// The kind the ledger records.
    pub kind: FailureKind,
    /// What went wrong.
    pub message: String,
}

/// Why an upstream sample failed: its kind and the message.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Its kind.
    pub kind: FailureKind,
    /// Its message, as the ledger has it.
    pub reason: String,
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.reason)
    }
}

/// What a running sample knows of one of its upstream samples: its row in the upstream stage
/// table, or why it failed (only for stages that read failed inputs).
#[derive(Clone, Debug, PartialEq)]
pub enum InputRecord {
    /// Finished: its row in the upstream stage table.
    Ok(Row),
    /// Failed, and why.
    Failed(Failure),
}

/// The records of upstream samples: stage name → sample id → record.
pub type InputRecords = HashMap<String, Arc<BTreeMap<String, InputRecord>>>;

/// What a sample sees while running.
pub struct SampleContext<'a> {
    /// The dataset root.
    pub root: &'a Path,
    cancel: &'a AtomicBool,
    records: Option<&'a InputRecords>,
    /// When the runner's time limit for this sample passes.
    deadline: Option<Instant>,
}

impl<'a> SampleContext<'a> {
    /// A context without upstream records (tools that run one sample by hand).
    pub fn new(root: &'a Path, cancel: &'a AtomicBool) -> Self {
        Self {
            root,
            cancel,
            records: None,
            deadline: None,
        }
    }

    /// The same context with the time by which the sample must finish (the runner's limit).
    pub fn with_deadline(mut self, deadline: Instant) -> Self {
        self.deadline = Some(deadline);
        self
    }

    /// Time left before the runner's limit cancels the sample; `None` without a limit.
    pub fn time_left(&self) -> Option<Duration> {
        self.deadline
            .map(|d| d.saturating_duration_since(Instant::now()))
    }

    /// The same context with the records of the upstream samples (the runner's).
    pub fn with_records(mut self, records: &'a InputRecords) -> Self {
        self.records = Some(records);
        self
    }

    /// The record of an upstream sample: its table row, or why it failed.
    pub fn input_record(&self, input: &SampleRef) -> Option<&'a InputRecord> {
        self.records?.get(&input.stage)?.get(&input.sample)
    }

    /// The row of an upstream sample in its stage table.
    pub fn input_row(&self, input: &SampleRef) -> anyhow::Result<&'a Row> {
        match self.input_record(input) {
            Some(InputRecord::Ok(row)) => Ok(row),
            Some(InputRecord::Failed(reason)) => {
                anyhow::bail!("{}/{} failed: {reason}", input.stage, input.sample)
            }
            None => anyhow::bail!(
                "no record of {}/{} (the runner passes the rows of upstream samples)",
                input.stage,
                input.sample
            ),
        }
    }

    /// A boolean of an upstream sample's row (qc's `accepted`): an error when the column is
    /// missing or holds anything but true or false.
    pub fn input_bool(&self, input: &SampleRef, column: &str) -> anyhow::Result<bool> {
        match self.input_value(input, column)? {
            Value::Bool(b) => Ok(b),
            other => anyhow::bail!(
                "{}/{}: {column} is {other:?}, not true or false",
                input.stage,
                input.sample
            ),
        }
    }

    /// One value of an upstream sample's row; an error when its row has no such column (a
    /// misspelt name, or a row written by a stage that does not make that column), which would
    /// otherwise read as null.
    pub fn input_value(&self, input: &SampleRef, column: &str) -> anyhow::Result<Value> {
        let row = self.input_row(input)?;
        match row.get(column) {
            Some(v) => Ok(v.clone()),
            None => anyhow::bail!(
                "{}/{}: its row has no column {column:?} (it has {})",
                input.stage,
                input.sample,
                row.keys()
                    .map(String::as_str)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }

    /// The path of a file of an upstream sample.
    pub fn input_file(&self, input: &SampleRef, name: &str) -> PathBuf {
        self.root.join(&input.stage).join(&input.sample).join(name)
    }

    /// The mesh file `<stem>.ply` or `<stem>.obj` of an upstream sample, whichever it has (a
    /// stage writes its meshes in one of the two: `[stages.meshes] mesh_format`); an error naming
    /// both when it has neither.
    pub fn input_mesh_file(&self, input: &SampleRef, stem: &str) -> anyhow::Result<PathBuf> {
        let [ply, obj] = ["ply", "obj"].map(|ext| self.input_file(input, &format!("{stem}.{ext}")));
        if ply.exists() {
            Ok(ply)
        } else if obj.exists() {
            Ok(obj)
        } else {
            anyhow::bail!(
                "{}/{}: neither {stem}.ply nor {stem}.obj",
                input.stage,
                input.sample
            )
        }
    }

    /// Whether the runner has given up on this sample (its time limit passed). Long loops in
    /// domain code should poll this through [`SampleContext::check_cancelled`].
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// An error when the sample was cancelled (its time limit passed), to return with `?`.
    pub fn check_cancelled(&self) -> anyhow::Result<()> {
        if self.is_cancelled() {
            anyhow::bail!("cancelled: time limit passed")
        }
        Ok(())
    }
}

/// A pipeline stage.
pub trait Stage: Send + Sync {
    /// The stage's name: its folder, its `[stages.<name>]` table in pipeline.toml, its ledger.
    fn name(&self) -> &'static str;
    /// Bump when the stage's code changes its outputs: every sample is then out of date.
    fn code_version(&self) -> &'static str;
    /// Upstream stages whose samples this stage reads.
    fn inputs(&self) -> &'static [&'static str];
    /// The stage's parameters as JSON; any change makes every sample out of date.
    fn params(&self) -> serde_json::Value;
    /// The stage table.
    fn table(&self) -> TableSpec;
    /// The files each sample writes (documentation).
    fn files(&self) -> Vec<FileSpec>;
    /// The samples to produce.
    fn plan(&self, ctx: &PlanContext) -> anyhow::Result<Vec<SamplePlan>>;
    /// Whether samples of this stage may read upstream samples that failed (a quality-control
    /// stage records why): such inputs then count as available, their fingerprint includes the
    /// failure, and [`SampleContext::input_record`] gives the reason.
    fn reads_failed_inputs(&self) -> bool {
        false
    }
    /// The folder of a sample's files under the stage folder (one or more path components,
    /// `/`-separated). The default, the sample id, is what [`SampleContext::input_file`]
    /// resolves; a stage that lays its files out otherwise (an export in another dataset's
    /// layout) is read by no stage downstream.
    fn sample_folder(&self, sample_id: &str) -> String {
        sample_id.to_string()
    }
    /// [`Stage::sample_folder`] in words, for the documentation.
    fn sample_folder_pattern(&self) -> &'static str {
        "<sample_id>"
    }
    /// The output files (by name) that `garmentgen compact` may remove from a finished sample:
    /// a re-run of the sample writes them again byte for byte from its inputs (the stage is
    /// deterministic), and no stage's up-to-date outputs change without them. Default: none.
    fn rebuildable_files(&self) -> &'static [&'static str] {
        &[]
    }
    /// Produces one sample.
    fn run_sample(&self, sample: &SamplePlan, ctx: &SampleContext) -> anyhow::Result<SampleOutput>;
}

/// The garments that have a drape and a qc verdict, in qc's order, each with those inputs:
/// `[meshes/<id>, drapes/<id>, qc/<id>]` (the plan of a stage that works on finished drapes and
/// reads their verdicts: renders, points).
pub fn drapes_with_verdicts(ctx: &PlanContext) -> Vec<(String, Vec<SampleRef>)> {
    let draped: std::collections::BTreeSet<String> =
        (ctx.upstream_samples)("drapes").into_iter().collect();
    (ctx.upstream_samples)("qc")
        .into_iter()
        .filter(|id| draped.contains(id))
        .map(|id| {
            let inputs = ["meshes", "drapes", "qc"]
                .map(|stage| SampleRef {
                    stage: stage.into(),
                    sample: id.clone(),
                })
                .to_vec();
            (id, inputs)
        })
        .collect()
}

/// A sample's own seed (63 bits), derived from the master seed, the stage and the sample id: stable when the
/// dataset grows, different for every sample.
pub fn sample_seed(master_seed: u64, stage: &str, sample_id: &str) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(b"garmentgen sample seed v1\0");
    h.update(&master_seed.to_le_bytes());
    h.update(stage.as_bytes());
    h.update(b"\0");
    h.update(sample_id.as_bytes());
    let bytes = h.finalize();
    // 63 bits, so the seed fits a signed 64-bit Parquet column unchanged
    u64::from_le_bytes(bytes.as_bytes()[..8].try_into().expect("8 bytes")) >> 1
}

/// Sample ids are folder names: letters, digits, `-`, `_` and `.`, not starting with `.`.
pub fn is_valid_sample_id(id: &str) -> bool {
    !id.is_empty()
        && !id.starts_with('.')
        && id.len() <= 128
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

/// The body a box mesh of the meshes stage was made for, from the sample's `body.json`: its OBJ
/// (metres) and, when there is one, its segmentation (GarmentCode's layout). Paths marked
/// `in_dataset` are relative to the dataset root.
pub fn box_mesh_body_files(
    ctx: &SampleContext,
    mesh: &SampleRef,
) -> anyhow::Result<(PathBuf, Option<PathBuf>)> {
    use anyhow::Context;
    let path = ctx.input_file(mesh, "body.json");
    let info: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).with_context(|| path.display().to_string())?)
            .with_context(|| path.display().to_string())?;
    let resolve = |key: &str| -> Option<anyhow::Result<PathBuf>> {
        let p = info[key].as_str()?;
        Some(if info["in_dataset"].as_bool() == Some(true) {
            crate::artifact::path_in_dataset(ctx.root, p)
                .map_err(|e| anyhow::anyhow!("{}: `{key}`: {e}", path.display()))
        } else {
            Ok(PathBuf::from(p))
        })
    };
    let obj = resolve("obj").with_context(|| format!("{}: no `obj`", path.display()))??;
    Ok((obj, resolve("segmentation").transpose()?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_left_counts_down_to_zero_and_is_none_without_a_limit() {
        let cancel = AtomicBool::new(false);
        let root = Path::new("/nonexistent");
        assert_eq!(SampleContext::new(root, &cancel).time_left(), None);
        let soon = SampleContext::new(root, &cancel)
            .with_deadline(Instant::now() + Duration::from_secs(100));
        let left = soon.time_left().unwrap();
        assert!(left <= Duration::from_secs(100) && left > Duration::from_secs(90));
        let past = SampleContext::new(root, &cancel).with_deadline(Instant::now());
        std::thread::sleep(Duration::from_millis(5));
        assert_eq!(past.time_left(), Some(Duration::ZERO));
    }

    /// A stage's failure keeps its kind through the context added around it; any other error
    /// is an error; every kind reads back from its ledger key.
    #[test]
    fn failure_kinds_come_from_the_error_chain() {
        use anyhow::Context;
        let diverged: anyhow::Result<()> = Err(SampleFailure {
            kind: FailureKind::NonFinite,
            message: "diverged at frame 3".into(),
        }
        .into());
        let e = diverged.context("drape of design_1").unwrap_err();
        assert_eq!(FailureKind::of_error(&e), FailureKind::NonFinite);
        assert_eq!(format!("{e:#}"), "drape of design_1: diverged at frame 3");
        let plain = anyhow::anyhow!("no box mesh");
        assert_eq!(FailureKind::of_error(&plain), FailureKind::Error);
        for k in FailureKind::ALL {
            assert_eq!(FailureKind::from_key(k.key()), Some(k));
        }
        assert_eq!(FailureKind::from_key("diverged"), None);
    }

    /// An upstream row's value, null included; a column the row lacks is an error naming the
    /// sample and the column, and so is a failed upstream sample.
    #[test]
    fn input_values_of_columns_a_row_lacks_are_errors() {
        let row: Row = [
            ("accepted".to_string(), Value::Bool(true)),
            ("reason".to_string(), Value::Null),
        ]
        .into();
        let qc: BTreeMap<String, InputRecord> = [
            ("a".to_string(), InputRecord::Ok(row)),
            (
                "b".to_string(),
                InputRecord::Failed(Failure {
                    kind: FailureKind::Error,
                    reason: "no drape".into(),
                }),
            ),
        ]
        .into();
        let records: InputRecords = [("qc".to_string(), Arc::new(qc))].into();
        let cancel = AtomicBool::new(false);
        let ctx = SampleContext::new(Path::new("/nonexistent"), &cancel).with_records(&records);
        let at = |sample: &str| SampleRef {
            stage: "qc".into(),
            sample: sample.into(),
        };
        assert_eq!(
            ctx.input_value(&at("a"), "accepted").unwrap(),
            Value::Bool(true)
        );
        assert_eq!(ctx.input_value(&at("a"), "reason").unwrap(), Value::Null);
        let e = ctx
            .input_value(&at("a"), "acepted")
            .unwrap_err()
            .to_string();
        assert!(e.contains("qc/a") && e.contains("\"acepted\""), "{e}");
        let e = ctx
            .input_value(&at("b"), "accepted")
            .unwrap_err()
            .to_string();
        assert!(e.contains("qc/b failed: no drape"), "{e}");
    }
}
