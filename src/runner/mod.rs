//! The DAG runner. It knows stages and artifacts, nothing of bodies or garments.
//!
//! A sample's output is up to date when its ledger entry is `ok`, its fingerprint (a hash of the
//! stage name and code version, the stage's parameters, the sample's own parameters and the
//! fingerprints of the upstream samples it reads) matches, and every output file still has its
//! recorded content hash. Everything else runs, and nothing else does.

pub mod compact;
pub mod ledger;
pub mod lock;
pub mod pool;
mod progress;
pub mod shard;

use anyhow::{bail, Context};
use garmentgen_core::artifact::{hash_bytes, hash_file, write_atomic};
use garmentgen_core::stage::{
    is_valid_sample_id, Failure, InputRecord, InputRecords, PlanContext, SamplePlan, Stage,
};
use garmentgen_core::table::{dataframe_to_parquet, rows_to_dataframe, Row};
use ledger::{Ledger, LedgerEntry, OutputRecord, Status};
use pool::{Event, Job, Outcome};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};

/// Why a sample runs (or does not).
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Decision {
    UpToDate,
    /// Failed before with this fingerprint; kept until `--retry-failed`.
    KeptFailure,
    /// An upstream sample it needs is not available.
    Waiting,
    /// Another shard's sample (`run --shard`): left to it.
    OtherShard,
    New,
    Interrupted,
    Changed,
    OutputMissing,
    OutputModified,
    RetryFailed,
}

impl Decision {
    pub fn runs(&self) -> bool {
        !matches!(
            self,
            Decision::UpToDate | Decision::KeptFailure | Decision::Waiting | Decision::OtherShard
        )
    }
    pub fn describe(&self) -> &'static str {
        match self {
            Decision::UpToDate => "up to date",
            Decision::KeptFailure => "failed before (run with --retry-failed to retry)",
            Decision::Waiting => "waiting on upstream samples",
            Decision::OtherShard => "another shard's sample",
            Decision::New => "new (never run)",
            Decision::Interrupted => "interrupted (started, never finished)",
            Decision::Changed => "out of date (parameters, code or inputs changed)",
            Decision::OutputMissing => "output file missing",
            Decision::OutputModified => "output file modified or truncated (hash mismatch)",
            Decision::RetryFailed => "failed before, retried (--retry-failed)",
        }
    }
}

/// Options of `run`.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub targets: Vec<String>,
    /// Run only the targets: upstream stages are read as their ledgers stand (what finished,
    /// what failed), nothing upstream runs.
    pub only: bool,
    pub dry_run: bool,
    pub retry_failed: bool,
    pub jobs: usize,
    pub sample_timeout: Duration,
    pub compact_every: usize,
    /// A running stage rewrites its table with the samples finished so far this often (the CLI:
    /// every minute), so that a long stage, or one interrupted, shows what it has done.
    pub table_every: Duration,
    /// Run only this shard's samples (`--shard K/N`); its ledger part and table partition are
    /// its own, so shards never write the same file.
    pub shard: Option<shard::Shard>,
}

impl RunOptions {
    /// Bring `targets` up to date, as `run` with no flags: one worker per core, the runner
    /// configuration's default time limit (600 s) and ledger compaction, the table rewritten
    /// every minute.
    pub fn for_targets(targets: &[&str]) -> Self {
        Self {
            targets: targets.iter().map(|t| t.to_string()).collect(),
            only: false,
            dry_run: false,
            retry_failed: false,
            jobs: 0,
            sample_timeout: Duration::from_secs(600),
            compact_every: 500,
            table_every: Duration::from_secs(60),
            shard: None,
        }
    }
}

/// Counts per stage for the summary.
#[derive(Clone, Debug, Default)]
pub struct StageSummary {
    pub stage: String,
    pub planned: usize,
    pub done: usize,
    pub skipped: usize,
    pub failed: usize,
    pub waiting: usize,
    /// Samples left to other shards (`run --shard`).
    pub other_shards: usize,
    pub wall: Duration,
}

/// What `status` reports for one stage.
#[derive(Clone, Debug)]
pub struct StageStatus {
    pub stage: String,
    /// Sample ids by decision.
    pub by_decision: BTreeMap<Decision, Vec<String>>,
    /// Kept failures: sample id and reason.
    pub failures: Vec<(String, String)>,
}

impl StageStatus {
    /// Per shard of `count` (index 0 = shard 1): samples done, failed, and pending (to run,
    /// waiting on upstream samples, or left to another shard).
    pub fn by_shard(&self, count: u32) -> Vec<[usize; 3]> {
        let mut out = vec![[0usize; 3]; count.max(1) as usize];
        for (d, ids) in &self.by_decision {
            let col = match d {
                Decision::UpToDate => 0,
                Decision::KeptFailure => 1,
                _ => 2,
            };
            for id in ids {
                out[shard::owner(id, count) as usize - 1][col] += 1;
            }
        }
        out
    }
}

/// A set of stages over one dataset root.
pub struct Pipeline {
    pub root: PathBuf,
    pub dataset_size: usize,
    pub seed: u64,
    stages: Vec<Arc<dyn Stage>>,
}

impl Pipeline {
    /// The stages, in pipeline order.
    pub fn stages(&self) -> &[Arc<dyn Stage>] {
        &self.stages
    }
}

pub fn fingerprint(
    stage: &dyn Stage,
    params_hash: &str,
    plan: &SamplePlan,
    input_fps: &[String],
) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"garmentgen fingerprint v1\0");
    h.update(stage.name().as_bytes());
    h.update(b"\0");
    h.update(stage.code_version().as_bytes());
    h.update(b"\0");
    h.update(params_hash.as_bytes());
    h.update(b"\0");
    h.update(plan.id.as_bytes());
    h.update(b"\0");
    h.update(canonical_json(&plan.params).as_bytes());
    for (r, fp) in plan.inputs.iter().zip(input_fps) {
        h.update(format!("\0{}/{}={}", r.stage, r.sample, fp).as_bytes());
    }
    h.finalize().to_hex()[..32].to_string()
}

/// JSON with sorted keys (serde_json's map is a BTreeMap here), so hashes are stable.
fn canonical_json(v: &serde_json::Value) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

/// Upstream samples that failed with their planned fingerprint: id → (fingerprint, failure).
type FailedSamples = BTreeMap<String, (String, Failure)>;

/// The failures of a planned stage, as its ledger records them.
fn failures_of(planned: &[PlannedSample], ledger: &Ledger) -> FailedSamples {
    planned
        .iter()
        .filter_map(|s| {
            let e = ledger.entries.get(&s.plan.id)?;
            let failure = e.failure().filter(|_| e.fingerprint == s.fingerprint)?;
            Some((s.plan.id.clone(), (s.fingerprint.clone(), failure)))
        })
        .collect()
}

/// What downstream samples may read of a stage: the rows of its available samples and the
/// reasons of its failures.
fn stage_records(
    available: &BTreeMap<String, String>,
    failed: &FailedSamples,
    ledger: &Ledger,
) -> BTreeMap<String, InputRecord> {
    let mut out: BTreeMap<String, InputRecord> = failed
        .iter()
        .map(|(id, (_, failure))| (id.clone(), InputRecord::Failed(failure.clone())))
        .collect();
    for id in available.keys() {
        if let Some(e) = ledger.entries.get(id) {
            out.insert(id.clone(), InputRecord::Ok(e.row.clone()));
        }
    }
    out
}

/// The ledger entry of a sample that finished: its outputs and row, or why it failed (with no
/// outputs and an empty row), and its attempts with this fingerprint so far.
fn finished_entry(
    ledger: &Ledger,
    sample_id: String,
    fingerprint: String,
    duration: Duration,
    result: Result<(Vec<OutputRecord>, Row), Failure>,
) -> LedgerEntry {
    let attempts = ledger.attempts(&sample_id, &fingerprint) + 1;
    let finished_unix = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0);
    let (status, failure, outputs, row) = match result {
        Ok((outputs, row)) => (Status::Ok, None, outputs, row),
        Err(failure) => (
            Status::Failed,
            Some(failure),
            Vec::new(),
            Default::default(),
        ),
    };
    LedgerEntry {
        sample_id,
        status,
        failure_kind: failure.as_ref().map(|f| f.kind),
        reason: failure.map(|f| f.reason),
        fingerprint,
        duration_s: duration.as_secs_f64(),
        attempts,
        finished_unix,
        outputs,
        row,
    }
}

/// A stage that `run --only` does not run, read as it stands: its finished and verified samples
/// and its failures, for the stages downstream.
fn read_as_it_stands(
    name: &str,
    planned: &[PlannedSample],
    ledger: &Ledger,
    upstream: &mut Upstream,
    records: &mut InputRecords,
) -> StageSummary {
    let avail: BTreeMap<String, String> = planned
        .iter()
        .filter(|s| s.decision == Decision::UpToDate)
        .map(|s| (s.plan.id.clone(), s.fingerprint.clone()))
        .collect();
    let stage_failed = failures_of(planned, ledger);
    records.insert(
        name.into(),
        Arc::new(stage_records(&avail, &stage_failed, ledger)),
    );
    let summary = StageSummary {
        stage: name.into(),
        planned: planned.len(),
        skipped: avail.len(),
        failed: stage_failed.len(),
        waiting: planned.len() - avail.len() - stage_failed.len(),
        ..Default::default()
    };
    upstream.record(name, planned, avail, stage_failed);
    summary
}

/// A stage in a dry run: what would run, counted as if it succeeded, for the stages
/// downstream.
fn dry_run_stage(
    name: &str,
    planned: &[PlannedSample],
    ledger: &Ledger,
    upstream: &mut Upstream,
) -> StageSummary {
    let avail: BTreeMap<String, String> = planned
        .iter()
        .filter(|s| {
            !matches!(
                s.decision,
                Decision::KeptFailure | Decision::Waiting | Decision::OtherShard
            )
        })
        .map(|s| (s.plan.id.clone(), s.fingerprint.clone()))
        .collect();
    let other_shards = planned
        .iter()
        .filter(|s| s.decision == Decision::OtherShard)
        .count();
    let skipped = planned.iter().filter(|s| !s.decision.runs()).count() - other_shards;
    let summary = StageSummary {
        stage: name.into(),
        planned: planned.len(),
        other_shards,
        skipped,
        done: planned.len() - skipped - other_shards,
        ..Default::default()
    };
    let stage_failed = failures_of(planned, ledger);
    upstream.record(name, planned, avail, stage_failed);
    summary
}

/// Deletes the files of `before` that are not in `now`, and the folders that leaves empty
/// (never the stage folder itself). A file that cannot be removed stays; it is not an error.
fn remove_stale_outputs(root: &Path, before: &[OutputRecord], now: &[OutputRecord]) {
    for o in before {
        if now.iter().any(|n| n.path == o.path) {
            continue;
        }
        // the ledger's paths are checked when it loads; checked again before a delete
        let Ok(path) = garmentgen_core::artifact::path_in_dataset(root, &o.path) else {
            continue;
        };
        if std::fs::remove_file(&path).is_err() {
            continue;
        }
        // empty folders between the file and its stage folder
        let depth = Path::new(&o.path).components().count();
        let mut dir = path.parent();
        for _ in 2..depth {
            match dir {
                Some(d) if std::fs::remove_dir(d).is_ok() => dir = d.parent(),
                _ => break,
            }
        }
    }
}

/// What the stages planned so far in a run offer the next one.
#[derive(Default)]
struct Upstream {
    /// Samples downstream may read: id → fingerprint.
    available: HashMap<String, BTreeMap<String, String>>,
    /// Samples that failed with their planned fingerprint.
    failed: HashMap<String, FailedSamples>,
    /// Every planned sample id, in plan order.
    planned: HashMap<String, Vec<String>>,
}

impl Upstream {
    fn record(
        &mut self,
        stage: &str,
        planned: &[PlannedSample],
        available: BTreeMap<String, String>,
        failed: FailedSamples,
    ) {
        self.planned.insert(
            stage.into(),
            planned.iter().map(|s| s.plan.id.clone()).collect(),
        );
        self.available.insert(stage.into(), available);
        self.failed.insert(stage.into(), failed);
    }
}

/// Whether a file name is a temporary file of [`write_atomic`]: `.NAME.PID.ThreadIdN.tmp`.
fn is_atomic_temp_name(name: &str) -> bool {
    let Some(rest) = name.strip_prefix('.').and_then(|r| r.strip_suffix(".tmp")) else {
        return false;
    };
    let mut parts = rest.rsplitn(3, '.');
    let (Some(thread), Some(pid), Some(file)) = (parts.next(), parts.next(), parts.next()) else {
        return false;
    };
    !file.is_empty()
        && !pid.is_empty()
        && pid.bytes().all(|b| b.is_ascii_digit())
        && thread
            .strip_prefix("ThreadId")
            .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
}

/// Removes the temporary files that killed runs left in the dataset (a write cut off between
/// its temporary file and the rename). Only under the exclusive lock: then no other writer is
/// alive, so every such file is stale. Returns the files removed.
fn remove_stale_temp_files(root: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut removed = Vec::new();
    let mut folders = vec![root.to_path_buf()];
    while let Some(dir) = folders.pop() {
        let entries = match std::fs::read_dir(&dir) {
            Ok(e) => e,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => bail!("{}: {e}", dir.display()),
        };
        for entry in entries {
            let entry = entry.with_context(|| dir.display().to_string())?;
            let path = entry.path();
            let kind = entry
                .file_type()
                .with_context(|| path.display().to_string())?;
            if kind.is_dir() {
                folders.push(path);
            } else if kind.is_file() && is_atomic_temp_name(&entry.file_name().to_string_lossy()) {
                std::fs::remove_file(&path)
                    .with_context(|| format!("removing {}", path.display()))?;
                removed.push(path);
            }
        }
    }
    Ok(removed)
}

struct PlannedSample {
    plan: SamplePlan,
    fingerprint: String,
    decision: Decision,
}

impl Pipeline {
    pub fn new(
        root: PathBuf,
        dataset_size: usize,
        seed: u64,
        stages: Vec<Arc<dyn Stage>>,
    ) -> anyhow::Result<Self> {
        let names: Vec<&str> = stages.iter().map(|s| s.name()).collect();
        for s in &stages {
            for i in s.inputs() {
                if !names.contains(i) {
                    bail!("stage {} reads unknown stage {i}", s.name());
                }
            }
        }
        let p = Self {
            root,
            dataset_size,
            seed,
            stages,
        };
        p.order(&[])?; // rejects cycles
        Ok(p)
    }

    pub fn stage_names(&self) -> Vec<&'static str> {
        self.stages.iter().map(|s| s.name()).collect()
    }

    pub fn stage(&self, name: &str) -> Option<&Arc<dyn Stage>> {
        self.stages.iter().find(|s| s.name() == name)
    }

    /// Stages in dependency order: the targets and everything upstream of them (all stages when
    /// `targets` is empty).
    pub fn order(&self, targets: &[String]) -> anyhow::Result<Vec<Arc<dyn Stage>>> {
        for t in targets {
            if self.stage(t).is_none() {
                bail!(
                    "unknown stage {t:?}; stages are: {}",
                    self.stage_names().join(", ")
                );
            }
        }
        let mut wanted: Vec<&str> = if targets.is_empty() {
            self.stage_names()
        } else {
            targets.iter().map(String::as_str).collect()
        };
        // a stage named twice is wanted once
        let mut seen = Vec::new();
        wanted.retain(|s| {
            let first = !seen.contains(s);
            seen.push(*s);
            first
        });
        let mut i = 0;
        while i < wanted.len() {
            let s = self.stage(wanted[i]).expect("known");
            for inp in s.inputs() {
                if !wanted.contains(inp) {
                    wanted.push(inp);
                }
            }
            i += 1;
        }
        // Kahn's algorithm, ties in registration order
        let mut order: Vec<Arc<dyn Stage>> = Vec::new();
        let mut placed: Vec<&str> = Vec::new();
        while placed.len() < wanted.len() {
            let next = self.stages.iter().find(|s| {
                wanted.contains(&s.name())
                    && !placed.contains(&s.name())
                    && s.inputs().iter().all(|i| placed.contains(i))
            });
            match next {
                Some(s) => {
                    placed.push(s.name());
                    order.push(s.clone());
                }
                None => bail!("the stages form a cycle"),
            }
        }
        Ok(order)
    }

    fn stage_dir(&self, stage: &str) -> PathBuf {
        self.root.join(stage)
    }

    /// Plans one stage and decides per sample. `available` holds upstream samples' fingerprints,
    /// `failed` the fingerprints and reasons of upstream samples that failed.
    fn plan_stage(
        &self,
        stage: &dyn Stage,
        ledger: &Ledger,
        upstream: &Upstream,
        retry_failed: bool,
    ) -> anyhow::Result<Vec<PlannedSample>> {
        let Upstream {
            available,
            failed,
            planned,
        } = upstream;
        let upstream = |name: &str| {
            available
                .get(name)
                .map(|m| m.keys().cloned().collect())
                .unwrap_or_default()
        };
        let upstream_failed = |name: &str| {
            failed
                .get(name)
                .map(|m| {
                    m.iter()
                        .map(|(id, (_, failure))| (id.clone(), failure.reason.clone()))
                        .collect()
                })
                .unwrap_or_default()
        };
        let upstream_planned = |name: &str| planned.get(name).cloned().unwrap_or_default();
        let plans = self.plans_of(stage, &upstream, &upstream_failed, &upstream_planned)?;
        let params_hash = hash_bytes(canonical_json(&stage.params()).as_bytes());
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::with_capacity(plans.len());
        for plan in plans {
            if !is_valid_sample_id(&plan.id) || !seen.insert(plan.id.clone()) {
                bail!(
                    "stage {}: bad or repeated sample id {:?}",
                    stage.name(),
                    plan.id
                );
            }
            let mut input_fps = Vec::with_capacity(plan.inputs.len());
            let mut waiting = false;
            for r in &plan.inputs {
                let ok = available.get(&r.stage).and_then(|m| m.get(&r.sample));
                let failure = || {
                    failed
                        .get(&r.stage)
                        .and_then(|m| m.get(&r.sample))
                        .filter(|_| stage.reads_failed_inputs())
                };
                match (ok, failure()) {
                    (Some(fp), _) => input_fps.push(fp.clone()),
                    // a failure is an input too: retried upstream, it changes the fingerprint
                    // (its message, not its kind: the kind follows from the code that wrote
                    // the message, and fingerprints made before kinds were stay as they are)
                    (None, Some((fp, failure))) => input_fps.push(format!(
                        "failed:{fp}:{}",
                        hash_bytes(failure.reason.as_bytes())
                    )),
                    (None, None) => {
                        waiting = true;
                        input_fps.push(String::new());
                    }
                }
            }
            let fp = fingerprint(stage, &params_hash, &plan, &input_fps);
            let decision = if waiting {
                Decision::Waiting
            } else {
                match ledger.entries.get(&plan.id) {
                    _ if ledger.interrupted.contains_key(&plan.id) => Decision::Interrupted,
                    None => Decision::New,
                    Some(e) if e.fingerprint != fp => Decision::Changed,
                    Some(e) if e.status == Status::Failed => {
                        if retry_failed {
                            Decision::RetryFailed
                        } else {
                            Decision::KeptFailure
                        }
                    }
                    Some(_) => Decision::UpToDate, // files verified below
                }
            };
            out.push(PlannedSample {
                plan,
                fingerprint: fp,
                decision,
            });
        }
        self.verify_outputs(ledger, &mut out);
        Ok(out)
    }

    /// The stage's own plan, given what its upstream stages offer (see [`PlanContext`]).
    fn plans_of(
        &self,
        stage: &dyn Stage,
        samples: &dyn Fn(&str) -> Vec<String>,
        failed: &dyn Fn(&str) -> Vec<(String, String)>,
        planned: &dyn Fn(&str) -> Vec<String>,
    ) -> anyhow::Result<Vec<SamplePlan>> {
        let ctx = PlanContext {
            dataset_size: self.dataset_size,
            seed: self.seed,
            upstream_samples: samples,
            upstream_failed: failed,
            upstream_planned: planned,
        };
        stage
            .plan(&ctx)
            .with_context(|| format!("planning stage {}", stage.name()))
    }

    /// Plans every stage of `order` as if every upstream sample succeeded and checks that each
    /// stage's sample ids are valid and distinct, so that two samples with one id (a source
    /// file named like a generated sample) stop the run before any stage has run.
    fn check_sample_ids(&self, order: &[Arc<dyn Stage>]) -> anyhow::Result<()> {
        let mut planned: HashMap<String, Vec<String>> = HashMap::new();
        for stage in order {
            let ids = |name: &str| planned.get(name).cloned().unwrap_or_default();
            let plans = self.plans_of(stage.as_ref(), &ids, &|_| Vec::new(), &ids)?;
            let mut seen: HashMap<&str, usize> = HashMap::new();
            for (k, plan) in plans.iter().enumerate() {
                if !is_valid_sample_id(&plan.id) {
                    bail!(
                        "stage {}: {:?} is not a sample id (1-128 letters, digits, '-', '_', \
                         '.'; not starting with '.'); nothing was run",
                        stage.name(),
                        plan.id
                    );
                }
                if let Some(first) = seen.insert(&plan.id, k) {
                    bail!(
                        "stage {}: two of its samples have the id {:?} (planned {} and {}): \
                         two inputs give one name, such as a source file named like a sample \
                         the pipeline makes; rename one (a source's id_prefix). Nothing was run",
                        stage.name(),
                        plan.id,
                        first + 1,
                        k + 1
                    );
                }
            }
            planned.insert(
                stage.name().to_string(),
                plans.into_iter().map(|p| p.id).collect(),
            );
        }
        Ok(())
    }

    /// Checks that every output of an up-to-date sample exists with its recorded hash.
    fn verify_outputs(&self, ledger: &Ledger, samples: &mut [PlannedSample]) {
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        let chunk = samples.len().div_ceil(threads).max(1);
        let root = &self.root;
        std::thread::scope(|scope| {
            for part in samples.chunks_mut(chunk) {
                scope.spawn(move || {
                    for s in part.iter_mut().filter(|s| s.decision == Decision::UpToDate) {
                        let entry = &ledger.entries[&s.plan.id];
                        for o in &entry.outputs {
                            let path = garmentgen_core::artifact::path_in_dataset(root, &o.path);
                            match path.map(|p| hash_file(&p)) {
                                Err(_) | Ok(Err(_)) => {
                                    s.decision = Decision::OutputMissing;
                                    break;
                                }
                                Ok(Ok(h)) if h != o.hash => {
                                    s.decision = Decision::OutputModified;
                                    break;
                                }
                                Ok(Ok(_)) => {}
                            }
                        }
                    }
                });
            }
        });
    }

    /// `run`: brings the targets and their upstream stages up to date.
    pub fn run(&self, opts: &RunOptions) -> anyhow::Result<Vec<StageSummary>> {
        let order = self.order(&opts.targets)?;
        // before anything runs: every stage's sample ids, as if every sample succeeded
        self.check_sample_ids(&order)?;
        let _lock = self.hold_dataset(opts)?;
        let mut upstream = Upstream::default();
        // the rows and failures of finished stages, for the stages that read them
        let mut records = InputRecords::new();
        let mut summaries = Vec::new();
        for stage in order {
            let t0 = Instant::now();
            let name = stage.name();
            let mut ledger = Ledger::load_as(&self.root, name, opts.shard)?;
            print_warnings(&ledger);
            let mut planned =
                self.plan_stage(stage.as_ref(), &ledger, &upstream, opts.retry_failed)?;
            if let Some(shard) = opts.shard {
                for s in planned.iter_mut() {
                    if s.decision.runs() && !shard.owns(&s.plan.id) {
                        s.decision = Decision::OtherShard;
                    }
                }
            }
            let mut summary = if opts.only && !opts.targets.iter().any(|t| t == name) {
                let s = read_as_it_stands(name, &planned, &ledger, &mut upstream, &mut records);
                if opts.dry_run {
                    println!(
                        "{name}: read as it stands (--only): {} finished, {} failed, {} not available",
                        s.skipped, s.failed, s.waiting
                    );
                }
                s
            } else if opts.dry_run {
                print_decisions(name, &planned);
                dry_run_stage(name, &planned, &ledger, &mut upstream)
            } else {
                self.execute_stage(
                    &stage,
                    &planned,
                    &mut ledger,
                    opts,
                    &mut upstream,
                    &mut records,
                )?
            };
            summary.wall = t0.elapsed();
            summaries.push(summary);
        }
        Ok(summaries)
    }

    /// A dry run only reads; a run writes and holds the dataset (or its shard) until it ends,
    /// and first removes the temporary files an interrupted run left.
    fn hold_dataset(&self, opts: &RunOptions) -> anyhow::Result<Option<lock::DatasetLock>> {
        Ok(match (opts.dry_run, opts.shard) {
            (true, _) => None,
            (false, None) => {
                let held = lock::DatasetLock::exclusive(&self.root, "run")?;
                let stale = remove_stale_temp_files(&self.root)?;
                if !stale.is_empty() {
                    eprintln!(
                        "removed {} temporary files that an interrupted run left (e.g. {})",
                        stale.len(),
                        stale[0].display()
                    );
                }
                Some(held)
            }
            (false, Some(s)) => Some(lock::DatasetLock::shard(
                &self.root,
                s,
                &format!("run --shard {s}"),
            )?),
        })
    }

    /// Runs the samples of `stage` that `planned` says must run, records each in the ledger as
    /// it finishes (with the stage table written now and then), then the table, the compacted
    /// ledger, and what downstream stages may read.
    fn execute_stage(
        &self,
        stage: &Arc<dyn Stage>,
        planned: &[PlannedSample],
        ledger: &mut Ledger,
        opts: &RunOptions,
        upstream: &mut Upstream,
        records: &mut InputRecords,
    ) -> anyhow::Result<StageSummary> {
        let name = stage.name();
        let mut summary = StageSummary {
            stage: name.into(),
            planned: planned.len(),
            ..Default::default()
        };
        let mut jobs = Vec::new();
        for s in planned {
            match s.decision {
                Decision::UpToDate => summary.skipped += 1,
                Decision::KeptFailure => summary.failed += 1,
                Decision::Waiting => summary.waiting += 1,
                Decision::OtherShard => summary.other_shards += 1,
                _ => jobs.push(Job {
                    plan: s.plan.clone(),
                    fingerprint: s.fingerprint.clone(),
                }),
            }
        }
        let workers = if opts.jobs == 0 {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        } else {
            opts.jobs
        };
        let mut bar = progress::StageProgress::new(name, jobs.len(), summary.skipped);
        let mut compact_due = false;
        let mut table_written = Instant::now();
        let inputs: InputRecords = stage
            .inputs()
            .iter()
            .filter_map(|i| Some((i.to_string(), records.get(*i)?.clone())))
            .collect();
        let result = pool::execute(
            stage.clone(),
            self.root.clone(),
            Arc::new(inputs),
            jobs,
            workers,
            opts.sample_timeout,
            |ev| {
                match ev {
                    Event::Started {
                        sample_id,
                        fingerprint,
                    } => ledger.record_start(&sample_id, &fingerprint)?,
                    Event::Finished {
                        sample_id,
                        fingerprint,
                        duration,
                        outcome,
                    } => {
                        let entry = match outcome {
                            Outcome::Ok { outputs, row } => {
                                summary.done += 1;
                                bar.finished(true, &sample_id, None);
                                // outputs of the sample's last run that this successful run
                                // did not write again are stale: a data point that left an
                                // index loses its files (a failed run keeps the old ones to
                                // look at)
                                if let Some(before) = ledger.entries.get(&sample_id) {
                                    remove_stale_outputs(&self.root, &before.outputs, &outputs);
                                }
                                finished_entry(
                                    ledger,
                                    sample_id,
                                    fingerprint,
                                    duration,
                                    Ok((outputs, row)),
                                )
                            }
                            // the pool stops the stage on these before they get here
                            Outcome::DatasetIo { reason } => anyhow::bail!(reason),
                            Outcome::Failed { kind, reason } => {
                                summary.failed += 1;
                                bar.finished(false, &sample_id, Some(&reason));
                                finished_entry(
                                    ledger,
                                    sample_id,
                                    fingerprint,
                                    duration,
                                    Err(Failure { kind, reason }),
                                )
                            }
                        };
                        compact_due |= ledger.record_done(entry, opts.compact_every)?;
                        if compact_due {
                            ledger.compact(&BTreeMap::new())?;
                            compact_due = false;
                        }
                        // a long stage shows its table as it goes, not only at its end
                        if table_written.elapsed() >= opts.table_every {
                            self.write_table(stage.as_ref(), planned, ledger)?;
                            table_written = Instant::now();
                        }
                    }
                }
                Ok(())
            },
        );
        bar.finish();
        result?;
        // what downstream may read: ok samples with the fingerprint planned now
        let avail: BTreeMap<String, String> = planned
            .iter()
            .filter(|s| {
                ledger
                    .entries
                    .get(&s.plan.id)
                    .is_some_and(|e| e.status == Status::Ok && e.fingerprint == s.fingerprint)
            })
            .map(|s| (s.plan.id.clone(), s.fingerprint.clone()))
            .collect();
        let pending: BTreeMap<String, (String, String)> = planned
            .iter()
            .filter(|s| s.decision == Decision::Waiting)
            .map(|s| {
                (
                    s.plan.id.clone(),
                    (
                        s.fingerprint.clone(),
                        Decision::Waiting.describe().to_string(),
                    ),
                )
            })
            .collect();
        self.write_table(stage.as_ref(), planned, ledger)?;
        ledger.compact(&pending)?;
        let stage_failed = failures_of(planned, ledger);
        records.insert(
            name.into(),
            Arc::new(stage_records(&avail, &stage_failed, ledger)),
        );
        upstream.record(name, planned, avail, stage_failed);
        Ok(summary)
    }

    /// Writes the stage table from the rows of its ok samples, in plan order, when it changed.
    /// A shard writes its own samples' rows to its partition, `<stage>/shards/<table>.<part>
    /// .parquet`; read the partitions together (`shards/<table>.shard-*.parquet`) as one
    /// table. An unsharded run writes the whole table and removes the partitions.
    fn write_table(
        &self,
        stage: &dyn Stage,
        planned: &[PlannedSample],
        ledger: &Ledger,
    ) -> anyhow::Result<()> {
        let spec = stage.table();
        let part = ledger.part();
        let rows: Vec<_> = planned
            .iter()
            .filter(|s| part.is_none_or(|p| p.owns(&s.plan.id)))
            .filter_map(|s| {
                ledger
                    .entries
                    .get(&s.plan.id)
                    .filter(|e| e.status == Status::Ok && e.fingerprint == s.fingerprint)
            })
            .filter(|e| !e.row.is_empty())
            .map(|e| e.row.clone())
            .collect();
        let mut df = rows_to_dataframe(&spec.columns, &rows)
            .with_context(|| format!("stage {} table", stage.name()))?;
        let bytes = dataframe_to_parquet(&mut df)?;
        let dir = self.stage_dir(stage.name());
        let stem = spec.file.strip_suffix(".parquet").unwrap_or(spec.file);
        let path = match part {
            None => dir.join(spec.file),
            Some(p) => dir
                .join("shards")
                .join(format!("{stem}.{}.parquet", p.part_name())),
        };
        if hash_file(&path).ok().as_deref() != Some(hash_bytes(&bytes).as_str()) {
            write_atomic(&path, &bytes)?;
        }
        if part.is_none() {
            let prefix = format!("{stem}.shard-");
            let shards = dir.join("shards");
            for e in std::fs::read_dir(&shards).into_iter().flatten().flatten() {
                if e.file_name().to_string_lossy().starts_with(&prefix) {
                    std::fs::remove_file(e.path())?;
                }
            }
            let _ = std::fs::remove_dir(&shards); // only when empty
        }
        Ok(())
    }

    /// `status`: per stage, what is up to date and what would run, without running anything.
    pub fn status(&self) -> anyhow::Result<Vec<StageStatus>> {
        let mut upstream = Upstream::default();
        let mut out = Vec::new();
        for stage in self.order(&[])? {
            let ledger = Ledger::load(&self.root, stage.name())?;
            print_warnings(&ledger);
            let planned = self.plan_stage(stage.as_ref(), &ledger, &upstream, false)?;
            let mut by_decision: BTreeMap<Decision, Vec<String>> = BTreeMap::new();
            let mut failures = Vec::new();
            for s in &planned {
                by_decision
                    .entry(s.decision.clone())
                    .or_default()
                    .push(s.plan.id.clone());
                if s.decision == Decision::KeptFailure {
                    let reason = ledger.entries[&s.plan.id]
                        .reason
                        .clone()
                        .unwrap_or_default();
                    failures.push((s.plan.id.clone(), reason));
                }
            }
            let avail = planned
                .iter()
                .filter(|s| s.decision == Decision::UpToDate)
                .map(|s| (s.plan.id.clone(), s.fingerprint.clone()))
                .collect();
            let stage_failed = failures_of(&planned, &ledger);
            upstream.record(stage.name(), &planned, avail, stage_failed);
            out.push(StageStatus {
                stage: stage.name().to_string(),
                by_decision,
                failures,
            });
        }
        Ok(out)
    }

    /// `clean`: removes the named stages' folders and ledgers (all stages when empty).
    pub fn clean(&self, targets: &[String]) -> anyhow::Result<Vec<PathBuf>> {
        for t in targets {
            if self.stage(t).is_none() {
                bail!(
                    "unknown stage {t:?}; stages are: {}",
                    self.stage_names().join(", ")
                );
            }
        }
        let names: Vec<String> = if targets.is_empty() {
            self.stage_names().into_iter().map(String::from).collect()
        } else {
            targets.to_vec()
        };
        if !self.root.exists() {
            return Ok(Vec::new());
        }
        let _lock = lock::DatasetLock::exclusive(&self.root, "clean")?;
        let mut removed = Vec::new();
        for n in &names {
            let dir = self.stage_dir(n);
            if dir.exists() {
                std::fs::remove_dir_all(&dir)
                    .with_context(|| format!("removing {}", dir.display()))?;
                removed.push(dir);
            }
            let (p, j) = Ledger::paths(&self.root, n);
            if p.exists() || j.exists() {
                Ledger::remove(&self.root, n)?;
                removed.push(p);
            }
        }
        Ok(removed)
    }
}

/// What loading a ledger skipped, on stderr.
fn print_warnings(ledger: &Ledger) {
    for w in &ledger.warnings {
        eprintln!("warning: {w}");
    }
}

fn print_decisions(stage: &str, planned: &[PlannedSample]) {
    let mut by: BTreeMap<&Decision, Vec<&str>> = BTreeMap::new();
    for s in planned {
        by.entry(&s.decision).or_default().push(&s.plan.id);
    }
    let runs: usize = planned.iter().filter(|s| s.decision.runs()).count();
    println!("{stage}: {} planned, {runs} would run", planned.len());
    for (d, ids) in by {
        let shown: Vec<&str> = ids.iter().take(5).copied().collect();
        let more = if ids.len() > 5 {
            format!(", … {} more", ids.len() - 5)
        } else {
            String::new()
        };
        let verb = if d.runs() { "run" } else { "skip" };
        println!(
            "  {verb} {:>6}  {}: {}{more}",
            ids.len(),
            d.describe(),
            shown.join(", ")
        );
    }
}

/// The end-of-run table.
pub fn format_summary(summaries: &[StageSummary], total: Duration) -> String {
    let sharded = summaries.iter().any(|x| x.other_shards > 0);
    let mut s = format!(
        "{:<14} {:>8} {:>8} {:>8} {:>8} {:>8} {}{:>10}\n",
        "stage",
        "planned",
        "done",
        "skipped",
        "failed",
        "waiting",
        if sharded { "  others " } else { "" },
        "wall"
    );
    for x in summaries {
        s += &format!(
            "{:<14} {:>8} {:>8} {:>8} {:>8} {:>8} {}{:>9.2}s\n",
            x.stage,
            x.planned,
            x.done,
            x.skipped,
            x.failed,
            x.waiting,
            if sharded {
                format!("{:>8} ", x.other_shards)
            } else {
                String::new()
            },
            x.wall.as_secs_f64()
        );
    }
    s += &format!("total wall time {:.2} s\n", total.as_secs_f64());
    s
}
