//! `garmentgen slurm --submit` on a real Slurm: the test starts munged (if it is not running),
//! slurmctld and slurmd on localhost with a configuration of its own, submits a 4-shard chain of
//! a tiny pipeline up to the drapes, kills one drape task mid-way (the task is requeued and
//! resumes), waits for the chain, and compares the dataset with the same pipeline run on one
//! machine: every file byte for byte, every table cell apart from timing columns. It stops the
//! daemons it started.
//!
//! Ignored unless asked for (`--include-ignored`), and then it needs GARMENTGEN_SLURM_TEST=1
//! (.ci/run installs slurm-wlm and munge and sets it) and root, as slurmd does.

mod common;
use common::dataset_files;
use garmentgen_core::table::read_parquet;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn sh(cmd: &str) -> (bool, String) {
    let out = Command::new("sh").arg("-c").arg(cmd).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr),
    )
}

/// The daemons this test started, stopped when dropped.
struct LocalSlurm {
    conf: PathBuf,
    dir: PathBuf,
    munged_started: bool,
}

impl LocalSlurm {
    fn start(dir: &Path) -> Self {
        for bin in [
            "munged",
            "slurmctld",
            "slurmd",
            "sbatch",
            "squeue",
            "scontrol",
        ] {
            assert!(
                sh(&format!("command -v {bin} || test -x /usr/sbin/{bin}")).0,
                "{bin} is missing (apt-get install slurm-wlm munge)"
            );
        }
        assert!(sh("test $(id -u) = 0").0, "the Slurm test needs root");
        let mut munged_started = false;
        if !sh("munge -n | unmunge").0 {
            let (ok, out) = sh("mkdir -p /run/munge /var/log/munge /var/lib/munge && \
                 chown munge:munge /run/munge /var/log/munge /var/lib/munge && \
                 chmod 0755 /run/munge && \
                 (test -s /etc/munge/munge.key || (mkdir -p /etc/munge && \
                   dd if=/dev/urandom of=/etc/munge/munge.key bs=128 count=1 2>/dev/null && \
                   chown munge:munge /etc/munge/munge.key && chmod 0400 /etc/munge/munge.key)) && \
                 runuser -u munge -- /usr/sbin/munged");
            assert!(ok, "starting munged: {out}");
            munged_started = true;
            for _ in 0..50 {
                if sh("munge -n | unmunge").0 {
                    break;
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        let host = sh("hostname -s").1.trim().to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let port = 20000 + (std::process::id() % 5000) * 2;
        let d = dir.display();
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        let conf = dir.join("slurm.conf");
        std::fs::write(
            &conf,
            format!(
                "ClusterName=ggtest\nSlurmctldHost={host}(127.0.0.1)\nSlurmUser=root\nSlurmdUser=root\n\
                 AuthType=auth/munge\nStateSaveLocation={d}/state\nSlurmdSpoolDir={d}/spool\n\
                 SlurmctldPidFile={d}/slurmctld.pid\nSlurmdPidFile={d}/slurmd.pid\n\
                 SlurmctldLogFile={d}/log/slurmctld.log\nSlurmdLogFile={d}/log/slurmd.log\n\
                 SlurmctldPort={port}\nSlurmdPort={}\nProctrackType=proctrack/linuxproc\n\
                 TaskPlugin=task/none\nSelectType=select/cons_tres\nSelectTypeParameters=CR_Core_Memory\n\
                 MpiDefault=none\nSwitchType=switch/none\nJobCompType=jobcomp/none\n\
                 AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n\
                 ReturnToService=2\nJobRequeue=1\nMinJobAge=3600\nSchedulerType=sched/backfill\n\
                 NodeName={host} NodeAddr=127.0.0.1 NodeHostname={host} CPUs={cpus} RealMemory=4000 State=UNKNOWN\n\
                 PartitionName=ggtest Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
                port + 1
            ),
        )
        .unwrap();
        let c = conf.display();
        let (ok, out) = sh(&format!(
            "/usr/sbin/slurmctld -f {c} && /usr/sbin/slurmd -f {c}"
        ));
        let cluster = Self {
            conf: conf.clone(),
            dir: dir.to_path_buf(),
            munged_started,
        };
        assert!(ok, "starting slurmctld and slurmd: {out}");
        let t = Instant::now();
        loop {
            let (_, state) = cluster.run("sinfo -h -o %T");
            if state.trim() == "idle" {
                break;
            }
            assert!(
                t.elapsed() < Duration::from_secs(60),
                "the node did not come up: {state}"
            );
            std::thread::sleep(Duration::from_millis(300));
        }
        cluster
    }

    /// A shell command with SLURM_CONF set.
    fn run(&self, cmd: &str) -> (bool, String) {
        sh(&format!("SLURM_CONF={} {cmd}", self.conf.display()))
    }
}

impl Drop for LocalSlurm {
    fn drop(&mut self) {
        let _ = self.run("scancel --user=root");
        for pid in ["slurmd.pid", "slurmctld.pid"] {
            if let Ok(p) = std::fs::read_to_string(self.dir.join(pid)) {
                let _ = sh(&format!("kill {}", p.trim()));
            }
        }
        if self.munged_started {
            let _ = sh("pkill -x munged");
        }
    }
}

/// Columns that hold timings, which differ between runs.
fn timing(name: &str) -> bool {
    name.ends_with("time_s") || name.ends_with("_ms") || name == "duration_s"
}

fn same_table(a: &Path, b: &Path) -> Result<(), String> {
    let (x, y) = (read_parquet(a).unwrap(), read_parquet(b).unwrap());
    if x.height() != y.height() || x.get_column_names() != y.get_column_names() {
        return Err(format!(
            "shape or columns differ: {:?} {:?}",
            x.shape(),
            y.shape()
        ));
    }
    for c in x.columns() {
        let name = c.name().as_str();
        if timing(name) {
            continue;
        }
        let d = y.column(name).unwrap();
        if !c.equals_missing(d) {
            return Err(format!("column {name} differs"));
        }
    }
    Ok(())
}

#[test]
#[ignore = "needs root, Debian's slurm-wlm and munge, and GARMENTGEN_SLURM_TEST=1 (.ci/run sets it): cargo test -- --include-ignored"]
fn a_four_shard_slurm_chain_with_a_killed_task_makes_the_one_machine_dataset() {
    // asked for (--include-ignored) where it cannot run: a failure that says so, not a pass
    assert_eq!(
        std::env::var("GARMENTGEN_SLURM_TEST").as_deref(),
        Ok("1"),
        "set GARMENTGEN_SLURM_TEST=1 (as .ci/run does, as root with slurm-wlm and munge) to run \
         this test on a local Slurm, or leave out --include-ignored"
    );
    // under /var/tmp: slurmd's tasks run as root on this machine and read the same paths
    let dir = tempfile::Builder::new()
        .prefix("gg-slurm-")
        .tempdir_in("/var/tmp")
        .unwrap();
    let slurm = LocalSlurm::start(&dir.path().join("slurm"));
    let gg = env!("CARGO_BIN_EXE_garmentgen");
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cfg = dir.path().join("pipeline.toml");
    std::fs::write(
        &cfg,
        "[dataset]\nsize = 4\nseed = 11\nout = \"unused\"\n\
         [runner]\nsample_timeout_s = 600.0\n\
         [stages.drapes]\nbackend = \"cpu\"\nmax_frames = 60\nretry_max_velocity_cm_s = 0.0\n\
         [cluster]\nshards = 4\nmax_requeue = 2\n\
         defaults = { cpus = 1, mem_gb = 0.5, time = \"00:20:00\" }\n",
    )
    .unwrap();
    let (single, sharded) = (dir.path().join("single"), dir.path().join("sharded"));

    // the same pipeline on one machine first (one thread per drape, as in the tasks)
    let t_single = Instant::now();
    let (ok, out) = sh(&format!(
        "{gg} --config {} --out {} run drapes --jobs {cpus}",
        cfg.display(),
        single.display()
    ));
    assert!(ok, "{out}");
    let t_single = t_single.elapsed();

    // the cluster: a job array per stage up to the drapes, then the merge job
    let t0 = Instant::now();
    let (ok, out) = slurm.run(&format!(
        "{gg} --config {} --out {} slurm --until drapes --submit",
        cfg.display(),
        sharded.display()
    ));
    assert!(ok, "{out}");
    let ids: Vec<(String, String)> = std::fs::read_to_string(sharded.join("slurm/jobs.tsv"))
        .unwrap()
        .lines()
        .map(|l| {
            let (n, i) = l.split_once('\t').unwrap();
            (n.to_string(), i.to_string())
        })
        .collect();
    assert_eq!(
        ids.len(),
        6,
        "bodies, measurements, patterns, meshes, drapes, merge: {ids:?}"
    );
    let drapes_job = ids[4].1.clone();

    // kill one drape task mid-way: its garmentgen process, once it has started a sample
    let killed = kill_a_running_drape_task(&slurm, &sharded, gg, t0);
    let task_id = format!("{drapes_job}_{killed}");
    wait_for_the_requeue_and_the_merge(&slurm, &task_id, &ids[5].1);
    let wall = t0.elapsed();
    let log = |suffix: &str| {
        std::fs::read_to_string(sharded.join(format!(
            "slurm/logs/05_drapes_{drapes_job}_{killed}.{suffix}"
        )))
        .unwrap_or_default()
    };
    assert!(log("err").contains("requeued"), "{}", log("err"));
    assert!(log("out").contains("restart 1"), "{}", log("out"));
    for (name, id) in &ids[..5] {
        let (_, job) = slurm.run(&format!("scontrol show job {id}"));
        let states: Vec<&str> = job
            .split_whitespace()
            .filter_map(|w| w.strip_prefix("JobState="))
            .collect();
        assert_eq!(states.len(), 4, "{name}: four tasks");
        assert!(
            states.iter().all(|s| *s == "COMPLETED"),
            "{name}: {states:?}"
        );
    }
    // the dataset one machine makes: the same files, the same bytes, the same tables
    assert_the_same_dataset(&single, &sharded);
    eprintln!(
        "one machine ({cpus} workers): {:.0} s; 4-shard Slurm chain on the same machine: {:.0} s \
         from submission to the merge job's end (one drape task killed and requeued, Slurm's \
         two-minute requeue delay cut short)",
        t_single.as_secs_f64(),
        wall.as_secs_f64()
    );
}

/// Kills (SIGKILL) the garmentgen process of one drape task of the chain writing `sharded`,
/// once some drape task has started a sample; returns its array task id.
fn kill_a_running_drape_task(slurm: &LocalSlurm, sharded: &Path, gg: &str, t0: Instant) -> String {
    let mut killed = None;
    while killed.is_none() {
        assert!(
            t0.elapsed() < Duration::from_secs(900),
            "no drape task seen running: {}",
            slurm.run("squeue").1
        );
        let started = std::fs::read_dir(sharded.join(".garmentgen/ledger"))
            .into_iter()
            .flatten()
            .flatten()
            .any(|e| {
                let n = e.file_name().to_string_lossy().to_string();
                n.starts_with("drapes.shard-")
                    && n.ends_with(".journal.jsonl")
                    && std::fs::read_to_string(e.path()).is_ok_and(|t| t.contains("\"start\""))
            });
        if started {
            for proc_dir in std::fs::read_dir("/proc").unwrap().flatten() {
                let cmdline = std::fs::read(proc_dir.path().join("cmdline")).unwrap_or_default();
                let cmd = String::from_utf8_lossy(&cmdline).replace('\0', " ");
                if cmd.contains(gg) && cmd.contains("--only drapes --shard slurm") {
                    let env = std::fs::read(proc_dir.path().join("environ")).unwrap_or_default();
                    let env = String::from_utf8_lossy(&env).to_string();
                    let task = env
                        .split('\0')
                        .find_map(|v| v.strip_prefix("SLURM_ARRAY_TASK_ID="))
                        .map(str::to_string);
                    let pid = proc_dir.file_name().to_string_lossy().to_string();
                    if let Some(task) = task {
                        assert!(sh(&format!("kill -9 {pid}")).0);
                        killed = Some(task);
                        break;
                    }
                }
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    killed.unwrap()
}

/// Waits until Slurm has requeued the killed task (and lets it start at once instead of after
/// Slurm's two-minute hold), then until the merge job completes, none failing on the way.
fn wait_for_the_requeue_and_the_merge(slurm: &LocalSlurm, task_id: &str, merge: &str) {
    // the killed task is requeued (Slurm holds a requeued job back for two minutes; let it go)
    let t = Instant::now();
    loop {
        let (_, job) = slurm.run(&format!("scontrol show job {task_id}"));
        if job.contains("Restarts=1") || job.contains("Restarts=2") {
            break;
        }
        assert!(
            t.elapsed() < Duration::from_secs(300),
            "{task_id} not requeued: {job}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    let _ = slurm.run(&format!("scontrol update JobId={task_id} StartTime=now"));
    let t = Instant::now();
    loop {
        let (_, job) = slurm.run(&format!("scontrol show job {merge}"));
        if job.contains("JobState=COMPLETED") {
            break;
        }
        assert!(
            !job.contains("JobState=FAILED") && !job.contains("DependencyNeverSatisfied"),
            "{job}\n{}",
            slurm.run("squeue").1
        );
        assert!(
            t.elapsed() < Duration::from_secs(1200),
            "the chain did not finish: {}",
            slurm.run("squeue").1
        );
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// The sharded dataset is the one machine's: the same files, the same bytes, the same tables
/// (the ledgers and Slurm's own files aside), with the 8 drapes.
fn assert_the_same_dataset(single: &Path, sharded: &Path) {
    // the dataset one machine makes: the same files, the same bytes, the same tables
    let (a, b) = (
        dataset_files(single, &[".garmentgen", "slurm"]),
        dataset_files(sharded, &[".garmentgen", "slurm"]),
    );
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "the same files"
    );
    let mut tables = 0;
    for (path, bytes) in &a {
        if path.ends_with(".parquet") {
            tables += 1;
            if let Err(e) = same_table(&single.join(path), &sharded.join(path)) {
                panic!("{path}: {e}");
            }
        } else {
            assert!(bytes == &b[path], "{path} differs");
        }
    }
    assert!(a.contains_key("drapes/drapes.parquet") && tables > 10);
    assert_eq!(
        read_parquet(&sharded.join("drapes/drapes.parquet"))
            .unwrap()
            .height(),
        8
    );
}
