//! The per-stage ledger: every sample's status, fingerprint, duration and output hashes.
//!
//! Two files under `<root>/.garmentgen/ledger/`: `<stage>.parquet` (the compacted ledger, one row
//! per planned sample, readable by polars or pandas) and `<stage>.journal.jsonl` (events since the
//! last compaction, one JSON line each, appended and flushed as samples start and finish). Loading
//! reads the Parquet file and replays the journal; a torn last line (kill -9 during a write) is
//! ignored, so a crash loses at most the samples in flight.

use anyhow::Context;
use garmentgen_core::artifact::write_atomic;
use garmentgen_core::stage::{Failure, FailureKind};
use garmentgen_core::table::{
    dataframe_to_parquet, read_parquet, rows_to_dataframe, ColumnSpec, ColumnType as T, Row, Value,
};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

use super::shard::Shard;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Ok,
    Failed,
    Pending,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
            Status::Pending => "pending",
        }
    }
}

/// One output file of a sample: path relative to the dataset root and content hash.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputRecord {
    pub path: String,
    pub hash: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LedgerEntry {
    pub sample_id: String,
    pub status: Status,
    pub reason: Option<String>,
    /// The kind of a failure (`None` for a sample that succeeded, and for failures recorded
    /// before kinds were: see [`LedgerEntry::failure`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure_kind: Option<FailureKind>,
    pub fingerprint: String,
    pub duration_s: f64,
    pub attempts: u32,
    pub finished_unix: f64,
    pub outputs: Vec<OutputRecord>,
    pub row: Row,
}

impl LedgerEntry {
    /// Why a failed sample failed, with its kind. A failure recorded before the ledger kept kinds
    /// has its kind read from the fixed wording the code of that time gave it (the runner's
    /// "time limit passed" and "panic", the drapes stage's "the simulation diverged"), so that
    /// verdicts made from it stay as they were; any other is an error.
    pub fn failure(&self) -> Option<Failure> {
        if self.status != Status::Failed {
            return None;
        }
        let reason = self.reason.clone().unwrap_or_default();
        let legacy_kind = || {
            if reason.starts_with("time limit passed") {
                FailureKind::TimeLimit
            } else if reason.starts_with("panic") {
                FailureKind::Panic
            } else if reason.contains("the simulation diverged") {
                FailureKind::NonFinite
            } else {
                FailureKind::Error
            }
        };
        let kind = self.failure_kind.unwrap_or_else(legacy_kind);
        Some(Failure { kind, reason })
    }
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "lowercase")]
enum JournalEvent {
    Start {
        sample_id: String,
        fingerprint: String,
    },
    Done {
        entry: LedgerEntry,
    },
}

pub const LEDGER_COLUMNS: &[ColumnSpec] = &[
    ColumnSpec::new("sample_id", T::Str, "", "sample id"),
    ColumnSpec::new(
        "status",
        T::Str,
        "",
        "ok, failed or pending (planned, not finished: never run, interrupted or out of date)",
    ),
    ColumnSpec::new(
        "reason",
        T::Str,
        "",
        "why it failed (error, panic or time limit), or why it is pending",
    ),
    ColumnSpec::new(
        "failure_kind",
        T::Str,
        "",
        "of a failure: error, panic, time_limit or non_finite",
    ),
    ColumnSpec::new(
        "fingerprint",
        T::Str,
        "",
        "hash of stage name, code version, stage and sample parameters and input fingerprints",
    ),
    ColumnSpec::new("duration_s", T::F64, "s", "wall time of the last attempt"),
    ColumnSpec::new(
        "attempts",
        T::I64,
        "",
        "times the sample was run with this fingerprint",
    ),
    ColumnSpec::new(
        "finished_unix",
        T::F64,
        "s",
        "when the last attempt ended (Unix time)",
    ),
    ColumnSpec::new(
        "outputs",
        T::Str,
        "",
        "JSON list of {path, hash}: output files relative to the dataset root, BLAKE3 hashes",
    ),
    ColumnSpec::new(
        "row",
        T::Str,
        "",
        "JSON of the sample's row in the stage table",
    ),
];

pub struct Ledger {
    pub stage: String,
    parquet_path: PathBuf,
    journal_path: PathBuf,
    journal: Option<File>,
    /// Finished samples (ok or failed), from the stage's ledger and all its shard parts (the
    /// latest finish of a sample wins).
    pub entries: BTreeMap<String, LedgerEntry>,
    /// Samples whose last event is a start without an end: interrupted.
    pub interrupted: BTreeMap<String, String>,
    since_compaction: usize,
    /// The shard whose part this ledger writes; `None`: the stage's own ledger, which takes
    /// in every part when it is compacted.
    part: Option<Shard>,
    /// The samples of the files this ledger writes (a part writes only its own).
    own: BTreeSet<String>,
    /// What loading skipped (damaged journal lines, damaged entries), naming the file and line:
    /// the runner prints them; those samples are recomputed.
    pub warnings: Vec<String>,
}

/// One ledger file pair's contents: entries, interrupted starts, warnings.
type FileEntries = (
    BTreeMap<String, LedgerEntry>,
    BTreeMap<String, String>,
    Vec<String>,
);

impl Ledger {
    pub fn dir(root: &Path) -> PathBuf {
        root.join(".garmentgen").join("ledger")
    }

    pub fn paths(root: &Path, stage: &str) -> (PathBuf, PathBuf) {
        let d = Self::dir(root);
        (
            d.join(format!("{stage}.parquet")),
            d.join(format!("{stage}.journal.jsonl")),
        )
    }

    /// The ledger files of one shard's part of `stage`.
    pub fn part_paths(root: &Path, stage: &str, shard: Shard) -> (PathBuf, PathBuf) {
        let d = Self::dir(root);
        let part = shard.part_name();
        (
            d.join(format!("{stage}.{part}.parquet")),
            d.join(format!("{stage}.{part}.journal.jsonl")),
        )
    }

    /// The shards with a ledger part of `stage`.
    pub fn parts(root: &Path, stage: &str) -> Vec<Shard> {
        let mut out: Vec<Shard> = std::fs::read_dir(Self::dir(root))
            .into_iter()
            .flatten()
            .flatten()
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().to_string();
                let rest = name.strip_prefix(&format!("{stage}."))?;
                let part = rest
                    .strip_suffix(".journal.jsonl")
                    .or_else(|| rest.strip_suffix(".parquet"))?;
                Shard::from_part_name(part)
            })
            .collect();
        out.sort_by_key(|s| (s.count, s.index));
        out.dedup();
        out
    }

    /// Loads the ledger of `stage` (empty if none), with every shard part.
    pub fn load(root: &Path, stage: &str) -> anyhow::Result<Self> {
        Self::load_as(root, stage, None)
    }

    /// Loads the ledger of `stage` with every shard part, to be written as `part`'s share
    /// (`None`: the stage's own ledger).
    pub fn load_as(root: &Path, stage: &str, part: Option<Shard>) -> anyhow::Result<Self> {
        let (parquet_path, journal_path) = match part {
            None => Self::paths(root, stage),
            Some(s) => Self::part_paths(root, stage, s),
        };
        let mut files = vec![Self::paths(root, stage)];
        files.extend(
            Self::parts(root, stage)
                .into_iter()
                .map(|s| Self::part_paths(root, stage, s)),
        );
        if !files.contains(&(parquet_path.clone(), journal_path.clone())) {
            files.push((parquet_path.clone(), journal_path.clone()));
        }
        let mut entries: BTreeMap<String, LedgerEntry> = BTreeMap::new();
        let mut from: BTreeMap<String, usize> = BTreeMap::new();
        let mut markers: Vec<BTreeMap<String, String>> = Vec::new();
        let mut own = BTreeSet::new();
        let mut warnings = Vec::new();
        for (k, (p, j)) in files.iter().enumerate() {
            let (e, i, w) = load_files(p, j)?;
            warnings.extend(w);
            let mine = *p == parquet_path;
            for (id, entry) in e {
                if mine {
                    own.insert(id.clone());
                }
                let newer = entries
                    .get(&id)
                    .is_none_or(|old| entry.finished_unix >= old.finished_unix);
                if newer {
                    from.insert(id.clone(), k);
                    entries.insert(id, entry);
                }
            }
            if mine {
                own.extend(i.keys().cloned());
            }
            markers.push(i);
        }
        // a start without an end stands unless another file holds a later finish of the sample
        let mut interrupted = BTreeMap::new();
        for (k, m) in markers.into_iter().enumerate() {
            for (id, fp) in m {
                if from.get(&id).is_none_or(|&f| f == k) {
                    interrupted.insert(id, fp);
                }
            }
        }
        Ok(Self {
            stage: stage.to_string(),
            parquet_path,
            journal_path,
            journal: None,
            entries,
            interrupted,
            since_compaction: 0,
            part,
            own,
            warnings,
        })
    }

    fn append(&mut self, ev: &JournalEvent) -> anyhow::Result<()> {
        let path = self.journal_path.clone();
        let io = |e: std::io::Error| anyhow::anyhow!("ledger journal {}: {e}", path.display());
        if self.journal.is_none() {
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
            }
            // a torn tail from a crash would hide later lines: cut it before appending
            truncate_torn_tail(&path).map_err(io)?;
            self.journal = Some(
                OpenOptions::new()
                    .create(true)
                    .append(true)
                    .open(&path)
                    .map_err(io)?,
            );
        }
        let mut line = serde_json::to_string(ev)?;
        line.push('\n');
        let j = self.journal.as_mut().expect("open");
        j.write_all(line.as_bytes()).map_err(io)?;
        j.flush().map_err(io)?;
        Ok(())
    }

    pub fn record_start(&mut self, sample_id: &str, fingerprint: &str) -> anyhow::Result<()> {
        self.own.insert(sample_id.to_string());
        self.interrupted
            .insert(sample_id.to_string(), fingerprint.to_string());
        self.append(&JournalEvent::Start {
            sample_id: sample_id.into(),
            fingerprint: fingerprint.into(),
        })
    }

    /// Records a finished sample; returns true when a compaction is due.
    pub fn record_done(
        &mut self,
        entry: LedgerEntry,
        compact_every: usize,
    ) -> anyhow::Result<bool> {
        self.interrupted.remove(&entry.sample_id);
        self.own.insert(entry.sample_id.clone());
        self.append(&JournalEvent::Done {
            entry: entry.clone(),
        })?;
        self.entries.insert(entry.sample_id.clone(), entry);
        self.since_compaction += 1;
        Ok(compact_every > 0 && self.since_compaction >= compact_every)
    }

    /// Attempts so far with this fingerprint.
    pub fn attempts(&self, sample_id: &str, fingerprint: &str) -> u32 {
        self.entries
            .get(sample_id)
            .filter(|e| e.fingerprint == fingerprint)
            .map(|e| e.attempts)
            .unwrap_or(0)
    }

    /// Writes the Parquet ledger (finished entries, plus `pending` rows for the planned samples
    /// given, with their reason) and empties the journal. A shard's part holds its own samples
    /// only; the stage's own ledger holds every sample and takes the place of the parts, which
    /// are removed.
    pub fn compact(&mut self, pending: &BTreeMap<String, (String, String)>) -> anyhow::Result<()> {
        let mut rows = Vec::with_capacity(self.entries.len() + pending.len());
        let mut ids: Vec<&String> = self
            .entries
            .keys()
            .chain(pending.keys())
            .chain(self.interrupted.keys())
            .filter(|id| {
                self.part
                    .is_none_or(|part| part.owns(id) || self.own.contains(*id))
            })
            .collect();
        ids.sort();
        ids.dedup();
        for id in ids {
            let mut r = Row::new();
            r.insert("sample_id".into(), Value::Str(id.clone()));
            let interrupted = self.interrupted.get(id);
            match (self.entries.get(id), pending.get(id), interrupted) {
                (_, Some((fp, why)), _) => {
                    r.insert("status".into(), Value::Str("pending".into()));
                    r.insert("reason".into(), Value::Str(why.clone()));
                    r.insert("fingerprint".into(), Value::Str(fp.clone()));
                }
                (_, None, Some(fp)) => {
                    r.insert("status".into(), Value::Str("pending".into()));
                    r.insert("reason".into(), Value::Str("interrupted".into()));
                    r.insert("fingerprint".into(), Value::Str(fp.clone()));
                }
                (Some(e), None, None) => {
                    r.insert("status".into(), Value::Str(e.status.as_str().into()));
                    if let Some(reason) = &e.reason {
                        r.insert("reason".into(), Value::Str(reason.clone()));
                    }
                    if let Some(kind) = e.failure_kind {
                        r.insert("failure_kind".into(), Value::Str(kind.key().into()));
                    }
                    r.insert("fingerprint".into(), Value::Str(e.fingerprint.clone()));
                    r.insert("duration_s".into(), Value::F64(e.duration_s));
                    r.insert("attempts".into(), Value::I64(e.attempts as i64));
                    r.insert("finished_unix".into(), Value::F64(e.finished_unix));
                    r.insert(
                        "outputs".into(),
                        Value::Str(serde_json::to_string(&e.outputs)?),
                    );
                    r.insert("row".into(), Value::Str(serde_json::to_string(&e.row)?));
                }
                (None, None, None) => continue,
            }
            rows.push(r);
        }
        let mut df = rows_to_dataframe(LEDGER_COLUMNS, &rows)?;
        let bytes = dataframe_to_parquet(&mut df)?;
        // a run with nothing to do writes nothing (it works on a read-only dataset)
        let same = garmentgen_core::artifact::hash_file(&self.parquet_path).ok()
            == Some(garmentgen_core::artifact::hash_bytes(&bytes));
        if !same {
            write_atomic(&self.parquet_path, &bytes)?;
        }
        // only after the Parquet file holds everything: empty the journal
        self.journal = None;
        let journal_empty = std::fs::metadata(&self.journal_path).map_or(true, |m| m.len() == 0);
        if !journal_empty {
            write_atomic(&self.journal_path, b"")?;
        }
        self.since_compaction = 0;
        if self.part.is_none() {
            let root = self
                .parquet_path
                .parent()
                .and_then(Path::parent)
                .and_then(Path::parent)
                .expect("<root>/.garmentgen/ledger");
            for shard in Self::parts(root, &self.stage) {
                let (p, j) = Self::part_paths(root, &self.stage, shard);
                for f in [p, j] {
                    if f.exists() {
                        std::fs::remove_file(&f)
                            .with_context(|| format!("removing {}", f.display()))?;
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether this ledger writes a shard's part.
    pub fn part(&self) -> Option<Shard> {
        self.part
    }

    /// Removes the ledger files of a stage, its shard parts included.
    pub fn remove(root: &Path, stage: &str) -> std::io::Result<()> {
        let (p, j) = Self::paths(root, stage);
        let mut files = vec![p, j];
        for shard in Self::parts(root, stage) {
            let (p, j) = Self::part_paths(root, stage, shard);
            files.extend([p, j]);
        }
        for f in files {
            if f.exists() {
                std::fs::remove_file(f)?;
            }
        }
        Ok(())
    }
}

/// The entries, interrupted starts and warnings of one ledger file pair (either may be missing).
fn load_files(parquet_path: &Path, journal_path: &Path) -> anyhow::Result<FileEntries> {
    let mut loaded = LoadedFiles::default();
    if parquet_path.exists() {
        load_parquet(parquet_path, &mut loaded)?;
    }
    if journal_path.exists() {
        replay_journal(journal_path, &mut loaded)?;
    }
    Ok((loaded.entries, loaded.interrupted, loaded.warnings))
}

#[derive(Default)]
struct LoadedFiles {
    entries: BTreeMap<String, LedgerEntry>,
    interrupted: BTreeMap<String, String>,
    warnings: Vec<String>,
}

/// Why a ledger entry cannot be trusted: its output paths leave the dataset, or a field is
/// missing. Such a sample is recomputed.
fn check_entry(e: &LedgerEntry) -> Result<(), String> {
    if e.sample_id.is_empty() {
        return Err("no sample id".into());
    }
    if e.fingerprint.is_empty() {
        return Err("no fingerprint".into());
    }
    for o in &e.outputs {
        garmentgen_core::artifact::check_dataset_relative(&o.path)?;
    }
    Ok(())
}

/// The compacted ledger. A file that no longer decodes is an error saying how to recover; a
/// damaged row is a warning, and its sample is recomputed.
fn load_parquet(path: &Path, loaded: &mut LoadedFiles) -> anyhow::Result<()> {
    let recover = || {
        format!(
            "ledger {} cannot be read. To recover, remove it: the samples it recorded are \
             then computed again (their files rewritten), and what its journal recorded since \
             the last compaction is kept",
            path.display()
        )
    };
    let df = read_parquet(path).with_context(recover)?;
    let s = |name: &str| {
        df.column(name)
            .and_then(|c| c.str().cloned())
            .with_context(|| format!("column {name}"))
            .with_context(recover)
    };
    let f = |name: &str| {
        df.column(name)
            .and_then(|c| c.f64().cloned())
            .with_context(|| format!("column {name}"))
            .with_context(recover)
    };
    let (ids, status, reason, fp, outputs, rows) = (
        s("sample_id")?,
        s("status")?,
        s("reason")?,
        s("fingerprint")?,
        s("outputs")?,
        s("row")?,
    );
    let (dur, fin) = (f("duration_s")?, f("finished_unix")?);
    // a ledger written before failure kinds has no such column
    let kinds = match df.column("failure_kind") {
        Ok(_) => Some(s("failure_kind")?),
        Err(_) => None,
    };
    let attempts = df
        .column("attempts")
        .and_then(|c| c.i64().cloned())
        .context("column attempts")
        .with_context(recover)?;
    for i in 0..df.height() {
        let row_no = i + 1;
        let Some(id) = ids.get(i).map(str::to_string) else {
            loaded.warnings.push(format!(
                "{}: row {row_no} has no sample_id; it is ignored",
                path.display()
            ));
            continue;
        };
        let damaged = |what: String| {
            format!(
                "{}: row {row_no} (sample {id}): {what}; the sample will be recomputed",
                path.display()
            )
        };
        let st = match status.get(i) {
            Some("ok") => Status::Ok,
            Some("failed") => Status::Failed,
            Some("pending") => Status::Pending,
            other => {
                loaded.warnings.push(damaged(format!(
                    "status {other:?} is not ok, failed or pending"
                )));
                continue;
            }
        };
        if st == Status::Pending {
            if reason.get(i) == Some("interrupted") {
                loaded
                    .interrupted
                    .insert(id, fp.get(i).unwrap_or_default().to_string());
            }
            continue;
        }
        let parsed = (|| -> Result<LedgerEntry, String> {
            let json = |name: &str, text: Option<&str>| -> Result<serde_json::Value, String> {
                let text = text.ok_or_else(|| format!("`{name}` is missing"))?;
                serde_json::from_str(text).map_err(|e| format!("`{name}` is not valid JSON: {e}"))
            };
            let outputs: Vec<OutputRecord> =
                serde_json::from_value(json("outputs", outputs.get(i))?)
                    .map_err(|e| format!("`outputs` is not a list of {{path, hash}}: {e}"))?;
            let row: Row = serde_json::from_value(json("row", rows.get(i))?)
                .map_err(|e| format!("`row` is not a table row: {e}"))?;
            let failure_kind = match kinds.as_ref().and_then(|k| k.get(i)) {
                Some(key) => Some(
                    FailureKind::from_key(key)
                        .ok_or_else(|| format!("`failure_kind` {key:?} is not a failure kind"))?,
                ),
                None => None,
            };
            let entry = LedgerEntry {
                sample_id: id.clone(),
                status: st,
                reason: reason.get(i).map(str::to_string),
                failure_kind,
                fingerprint: fp.get(i).ok_or("`fingerprint` is missing")?.to_string(),
                duration_s: dur.get(i).unwrap_or(0.0), // a timing only: never decides a rerun
                attempts: attempts.get(i).unwrap_or(1).clamp(0, u32::MAX as i64) as u32,
                finished_unix: fin.get(i).ok_or("`finished_unix` is missing")?,
                outputs,
                row,
            };
            check_entry(&entry)?;
            Ok(entry)
        })();
        match parsed {
            Ok(entry) => {
                loaded.entries.insert(id, entry);
            }
            Err(why) => loaded.warnings.push(damaged(why)),
        }
    }
    Ok(())
}

/// Replays the journal's events. A line that does not parse (a garbage line, or the torn last
/// line of a write cut off by a crash) is skipped with a warning naming the file and line; the
/// lines after it still count.
fn replay_journal(path: &Path, loaded: &mut LoadedFiles) -> anyhow::Result<()> {
    let bytes =
        std::fs::read(path).with_context(|| format!("ledger journal {}", path.display()))?;
    let text = String::from_utf8_lossy(&bytes);
    let torn_tail = !bytes.is_empty() && !bytes.ends_with(b"\n");
    let lines: Vec<&str> = text.lines().collect();
    for (k, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let last = k + 1 == lines.len();
        let ev = serde_json::from_str::<JournalEvent>(line)
            .map_err(|e| e.to_string())
            .and_then(|ev| match &ev {
                JournalEvent::Done { entry } => check_entry(entry).map(|_| ev),
                JournalEvent::Start { sample_id, .. } if sample_id.is_empty() => {
                    Err("no sample id".into())
                }
                JournalEvent::Start { .. } => Ok(ev),
            });
        let ev = match ev {
            Ok(ev) => ev,
            Err(why) => {
                let what = if last && torn_tail {
                    "an incomplete last line (a write cut off)"
                } else {
                    "a damaged line"
                };
                loaded.warnings.push(format!(
                    "{}:{}: {what} is skipped ({why}); the lines after it are kept, and a sample \
                     it recorded will be recomputed",
                    path.display(),
                    k + 1
                ));
                continue;
            }
        };
        match ev {
            JournalEvent::Start {
                sample_id,
                fingerprint,
            } => {
                loaded.interrupted.insert(sample_id, fingerprint);
            }
            JournalEvent::Done { entry } => {
                loaded.interrupted.remove(&entry.sample_id);
                loaded.entries.insert(entry.sample_id.clone(), entry);
            }
        }
    }
    Ok(())
}

/// Cuts a journal after its last complete line.
fn truncate_torn_tail(path: &Path) -> std::io::Result<()> {
    if !path.exists() {
        return Ok(());
    }
    let bytes = std::fs::read(path)?;
    if bytes.is_empty() || bytes.ends_with(b"\n") {
        return Ok(());
    }
    let keep = bytes
        .iter()
        .rposition(|&b| b == b'\n')
        .map(|i| i + 1)
        .unwrap_or(0);
    write_atomic(path, &bytes[..keep])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A journal line written before the ledger kept failure kinds still loads, and its kind
    /// comes from the fixed wording of that time; anything else is an error.
    #[test]
    fn failures_recorded_before_kinds_get_theirs_from_the_runners_wording() {
        let old = |reason: &str| -> LedgerEntry {
            let line = serde_json::json!({
                "sample_id": "s", "status": "failed", "reason": reason, "fingerprint": "f",
                "duration_s": 1.0, "attempts": 1, "finished_unix": 0.0, "outputs": [], "row": {}
            });
            serde_json::from_value(line).expect("an entry of an older ledger")
        };
        let kind = |reason: &str| old(reason).failure().map(|f| f.kind);
        assert_eq!(
            kind("time limit passed (2.0 s > runner.sample_timeout_s = 1.5 s)"),
            Some(FailureKind::TimeLimit)
        );
        assert_eq!(kind("panic at a.rs:1: boom"), Some(FailureKind::Panic));
        assert_eq!(
            kind("drape of d: the simulation diverged (a position or velocity is not finite)"),
            Some(FailureKind::NonFinite)
        );
        assert_eq!(
            kind("meshes/d failed: no box mesh"),
            Some(FailureKind::Error)
        );
        // a recorded kind wins over the wording
        let mut e = old("panic at a.rs:1: boom");
        e.failure_kind = Some(FailureKind::NonFinite);
        assert_eq!(e.failure().unwrap().kind, FailureKind::NonFinite);
        // a sample that succeeded has no failure
        e.status = Status::Ok;
        assert_eq!(e.failure(), None);
        // and a new entry's kind is written only where there is one
        let text = serde_json::to_string(&e).unwrap();
        assert!(text.contains("\"failure_kind\":\"non_finite\""), "{text}");
        e.failure_kind = None;
        assert!(!serde_json::to_string(&e).unwrap().contains("failure_kind"));
    }
}
