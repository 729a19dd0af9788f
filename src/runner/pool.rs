//! Runs the samples of one stage on worker threads, with a time limit per sample.
//!
//! A sample that errors or panics comes back as a failure; one that passes its time limit is
//! reported as failed at once, its cancel flag is raised (domain loops poll it) and a fresh worker
//! takes its place, so one stuck sample never stalls the stage. Workers write the sample's files
//! atomically and hash them; the caller records the result in the ledger.

use super::ledger::OutputRecord;
use garmentgen_core::artifact::{
    hash_bytes, hash_file, place_atomic, with_path, write_atomic, Placement,
};
use garmentgen_core::stage::{
    FailureKind, InputRecords, SampleContext, SampleOutput, SamplePlan, Stage, FILES_LINKED_COLUMN,
};
use garmentgen_core::table::{Row, Value};
use std::cell::RefCell;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex, Once};
use std::time::{Duration, Instant};

pub struct Job {
    pub plan: SamplePlan,
    pub fingerprint: String,
}

pub enum Outcome {
    Ok {
        outputs: Vec<OutputRecord>,
        row: Row,
    },
    Failed {
        kind: FailureKind,
        reason: String,
    },
    /// The dataset itself could not be written or read (no space, read-only, permission): not
    /// the sample's failure. The stage stops; the sample stays pending and runs next time.
    DatasetIo {
        reason: String,
    },
}

/// Whether an IO error is the dataset's (the disk or its permissions) rather than a sample's.
pub fn is_dataset_io(e: &std::io::Error) -> bool {
    use std::io::ErrorKind as K;
    matches!(
        e.kind(),
        K::StorageFull | K::ReadOnlyFilesystem | K::PermissionDenied | K::QuotaExceeded
    )
}

/// Whether a sample's error comes from an IO error of the dataset, anywhere in its chain.
fn error_is_dataset_io(e: &anyhow::Error) -> bool {
    e.chain()
        .filter_map(|c| c.downcast_ref::<std::io::Error>())
        .any(is_dataset_io)
}

pub enum Event {
    Started {
        sample_id: String,
        fingerprint: String,
    },
    Finished {
        sample_id: String,
        fingerprint: String,
        duration: Duration,
        outcome: Outcome,
    },
}

struct Running {
    sample_id: String,
    fingerprint: String,
    started: Instant,
    cancel: Arc<AtomicBool>,
}

enum Msg {
    Started {
        worker: usize,
        sample_id: String,
        fingerprint: String,
    },
    Done {
        worker: usize,
        sample_id: String,
        fingerprint: String,
        duration: Duration,
        outcome: Outcome,
    },
}

thread_local! {
    static PANIC_LOCATION: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Worker panics are reported through the ledger, not printed over the progress bars.
fn install_panic_hook() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let is_worker = std::thread::current()
                .name()
                .is_some_and(|n| n.starts_with("gg-worker"));
            if is_worker {
                let loc = info
                    .location()
                    .map(|l| format!("{}:{}", l.file(), l.line()));
                PANIC_LOCATION.with(|p| *p.borrow_mut() = loc);
            } else {
                default(info);
            }
        }));
    });
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".into()
    }
}

/// Writes a finished sample's files and places its linked files (hard links where the file
/// system allows, else copies), hashing each; fills [`FILES_LINKED_COLUMN`] of its row where it
/// links. A file that cannot be written is the dataset's problem (no space, read-only, a folder
/// in the way), never the sample's failure; a linked file whose source is missing is the
/// sample's.
fn write_outputs(
    stage: &dyn Stage,
    root: &std::path::Path,
    sample_id: &str,
    out: SampleOutput,
) -> Result<(Vec<OutputRecord>, Row), Outcome> {
    let rel_of = |name: &str| format!("{}/{}/{name}", stage.name(), stage.sample_folder(sample_id));
    let dataset_io = |rel: &str, e: std::io::Error| Outcome::DatasetIo {
        reason: format!("cannot write {rel} of sample {sample_id}: {e}"),
    };
    let mut outputs = Vec::with_capacity(out.files.len() + out.links.len());
    for f in &out.files {
        let rel = rel_of(&f.name);
        write_atomic(&root.join(&rel), &f.bytes).map_err(|e| dataset_io(&rel, e))?;
        outputs.push(OutputRecord {
            path: rel,
            hash: hash_bytes(&f.bytes),
        });
    }
    let mut linked = 0i64;
    for l in &out.links {
        let rel = rel_of(&l.name);
        if !l.source.is_file() {
            return Err(Outcome::Failed {
                kind: FailureKind::Error,
                reason: format!(
                    "{}: no such file (to be {rel} of sample {sample_id})",
                    l.source.display()
                ),
            });
        }
        let dest = root.join(&rel);
        if place_atomic(&l.source, &dest).map_err(|e| dataset_io(&rel, e))? == Placement::HardLink {
            linked += 1;
        }
        let hash = hash_file(&dest).map_err(|e| dataset_io(&rel, with_path(e, &dest)))?;
        outputs.push(OutputRecord { path: rel, hash });
    }
    let mut row = out.row;
    if !out.links.is_empty() && !row.is_empty() {
        row.insert(FILES_LINKED_COLUMN.into(), Value::I64(linked));
    }
    Ok((outputs, row))
}

fn run_one(
    stage: &dyn Stage,
    root: &std::path::Path,
    plan: &SamplePlan,
    cancel: &AtomicBool,
    records: &InputRecords,
    deadline: Option<Instant>,
) -> Outcome {
    let ctx = SampleContext::new(root, cancel).with_records(records);
    let ctx = match deadline {
        Some(d) => ctx.with_deadline(d),
        None => ctx,
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        stage.run_sample(plan, &ctx)
    }));
    match result {
        Ok(Ok(out)) => {
            if cancel.load(Ordering::Relaxed) {
                return Outcome::Failed {
                    kind: FailureKind::TimeLimit,
                    reason: "time limit passed".into(),
                };
            }
            match write_outputs(stage, root, &plan.id, out) {
                Ok((outputs, row)) => Outcome::Ok { outputs, row },
                Err(failed) => failed,
            }
        }
        Ok(Err(e)) if error_is_dataset_io(&e) => Outcome::DatasetIo {
            reason: format!("sample {}: {e:#}", plan.id),
        },
        Ok(Err(e)) => Outcome::Failed {
            kind: FailureKind::of_error(&e),
            reason: format!("{e:#}"),
        },
        Err(payload) => {
            let loc = PANIC_LOCATION
                .with(|p| p.borrow_mut().take())
                .map(|l| format!(" at {l}"))
                .unwrap_or_default();
            Outcome::Failed {
                kind: FailureKind::Panic,
                reason: format!("panic{loc}: {}", panic_message(payload.as_ref())),
            }
        }
    }
}

/// What the workers of one stage share with each other and with the thread that runs them.
#[derive(Clone)]
struct Shared {
    stage: Arc<dyn Stage>,
    root: PathBuf,
    records: Arc<InputRecords>,
    queue: Arc<Mutex<VecDeque<Job>>>,
    tx: mpsc::Sender<Msg>,
    /// The sample each worker runs, by worker id.
    slots: Arc<Mutex<Vec<Option<Running>>>>,
    /// A worker whose sample timed out is retired: it must not take another job.
    retired: Arc<Mutex<Vec<bool>>>,
    timeout: Duration,
    /// Threads of the sample's own data parallelism (rayon) on each worker.
    threads_per_sample: usize,
}

/// The cores samples may use: inside a Slurm task, the CPUs it was given (the node may have
/// more); else the machine's.
fn available_cores() -> usize {
    std::env::var("SLURM_CPUS_PER_TASK")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

impl Shared {
    /// Starts a worker on a thread of its own; its id is its slot's index.
    fn spawn(&self) -> anyhow::Result<()> {
        let id = {
            let mut slots = self.slots.lock().expect("slots");
            slots.push(None);
            slots.len() - 1
        };
        self.retired.lock().expect("retired").push(false);
        let shared = self.clone();
        std::thread::Builder::new()
            .name(format!("gg-worker-{id}"))
            .spawn(move || shared.work(id))?;
        Ok(())
    }

    /// A worker's life: jobs from the queue until it is empty, the worker is retired or the
    /// stage no longer listens.
    fn work(self, id: usize) {
        // the sample's own data parallelism (rayon) runs on this worker's share of the cores:
        // one thread each when the workers fill the machine, so that concurrent samples do not
        // contend for one pool
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads_per_sample)
            .thread_name(move |k| format!("gg-worker-{id}-{k}"))
            .build()
            .ok();
        loop {
            if self.retired.lock().map(|r| r[id]).unwrap_or(true) {
                return;
            }
            let Some(job) = self.queue.lock().ok().and_then(|mut q| q.pop_front()) else {
                return;
            };
            if !self.run_job(id, job, pool.as_ref()) {
                return;
            }
        }
    }

    /// Runs one job on worker `id` and reports its start and end; false when the stage no
    /// longer listens.
    fn run_job(&self, id: usize, job: Job, pool: Option<&rayon::ThreadPool>) -> bool {
        let cancel = Arc::new(AtomicBool::new(false));
        if let Ok(mut s) = self.slots.lock() {
            s[id] = Some(Running {
                sample_id: job.plan.id.clone(),
                fingerprint: job.fingerprint.clone(),
                started: Instant::now(),
                cancel: cancel.clone(),
            });
        }
        let _ = self.tx.send(Msg::Started {
            worker: id,
            sample_id: job.plan.id.clone(),
            fingerprint: job.fingerprint.clone(),
        });
        let t0 = Instant::now();
        // no limit ("none") is a duration no instant can add
        let deadline = t0.checked_add(self.timeout);
        let run = || {
            run_one(
                self.stage.as_ref(),
                &self.root,
                &job.plan,
                &cancel,
                &self.records,
                deadline,
            )
        };
        let outcome = match pool {
            Some(pool) => pool.install(run),
            None => run(),
        };
        let duration = t0.elapsed();
        if let Ok(mut s) = self.slots.lock() {
            s[id] = None;
        }
        self.tx
            .send(Msg::Done {
                worker: id,
                sample_id: job.plan.id,
                fingerprint: job.fingerprint,
                duration,
                outcome,
            })
            .is_ok()
    }

    fn is_retired(&self, worker: usize) -> bool {
        self.retired.lock().expect("retired")[worker]
    }

    /// The samples past their time limit, each cancelled and its worker retired: (sample id,
    /// fingerprint, time it ran).
    fn expire_overdue(&self) -> Vec<(String, String, Duration)> {
        let mut expired = Vec::new();
        let mut s = self.slots.lock().expect("slots");
        let mut r = self.retired.lock().expect("retired");
        for (id, slot) in s.iter_mut().enumerate() {
            if let Some(run) = slot {
                if !r[id] && run.started.elapsed() > self.timeout {
                    run.cancel.store(true, Ordering::Relaxed);
                    r[id] = true;
                    expired.push((
                        run.sample_id.clone(),
                        run.fingerprint.clone(),
                        run.started.elapsed(),
                    ));
                    *slot = None;
                }
            }
        }
        expired
    }

    /// No new sample starts, and the running ones are cancelled.
    fn stop(&self) {
        self.queue.lock().expect("queue").clear();
        for run in self.slots.lock().expect("slots").iter().flatten() {
            run.cancel.store(true, Ordering::Relaxed);
        }
    }
}

/// Runs `jobs` on `workers` threads; `on_event` sees every start and finish, in the calling thread.
/// `records` are the upstream samples' rows and failures the samples may read.
pub fn execute(
    stage: Arc<dyn Stage>,
    root: PathBuf,
    records: Arc<InputRecords>,
    jobs: Vec<Job>,
    workers: usize,
    timeout: Duration,
    mut on_event: impl FnMut(Event) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    install_panic_hook();
    let total = jobs.len();
    if total == 0 {
        return Ok(());
    }
    let (tx, rx) = mpsc::channel::<Msg>();
    let shared = Shared {
        stage,
        root,
        records,
        queue: Arc::new(Mutex::new(jobs.into_iter().collect())),
        tx,
        slots: Arc::new(Mutex::new(Vec::new())),
        retired: Arc::new(Mutex::new(Vec::new())),
        timeout,
        threads_per_sample: (available_cores() / workers.max(1)).max(1),
    };
    for _ in 0..workers.max(1).min(total) {
        shared.spawn()?;
    }
    let mut finished = 0usize;
    while finished < total {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(Msg::Started {
                worker,
                sample_id,
                fingerprint,
            }) => {
                if !shared.is_retired(worker) {
                    on_event(Event::Started {
                        sample_id,
                        fingerprint,
                    })?;
                }
            }
            Ok(Msg::Done {
                outcome: Outcome::DatasetIo { reason },
                ..
            }) => {
                // stop: the running samples' starts are in the ledger without an end, so they
                // rerun next time
                shared.stop();
                anyhow::bail!(
                    "{reason}\nThe run stops here: an error of the dataset's disk or permissions \
                     is not a sample's failure. Samples not finished stay pending; fix the cause \
                     and run again"
                );
            }
            Ok(Msg::Done {
                worker,
                sample_id,
                fingerprint,
                duration,
                outcome,
            }) => {
                if !shared.is_retired(worker) {
                    finished += 1;
                    on_event(Event::Finished {
                        sample_id,
                        fingerprint,
                        duration,
                        outcome,
                    })?;
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                anyhow::bail!("all workers ended with samples left")
            }
        }
        for (sample_id, fingerprint, duration) in shared.expire_overdue() {
            finished += 1;
            let reason = format!(
                "time limit passed ({:.1} s > runner.sample_timeout_s = {:.1} s)",
                duration.as_secs_f64(),
                timeout.as_secs_f64()
            );
            on_event(Event::Finished {
                sample_id,
                fingerprint,
                duration,
                outcome: Outcome::Failed {
                    kind: FailureKind::TimeLimit,
                    reason,
                },
            })?;
            // a fresh worker takes the retired one's place
            if !shared.queue.lock().expect("queue").is_empty() {
                shared.spawn()?;
            }
        }
    }
    Ok(())
}
