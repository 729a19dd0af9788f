//! Slurm: `garmentgen slurm` writes one sbatch job-array script per stage (one array task per
//! shard, `run --only <stage> --shard slurm`), each array waiting (afterok) for the one before,
//! and a last single-task job that brings the shards' work together (`run` without --shard). The
//! resources come from `[cluster]` in pipeline.toml. With `--submit` it submits the chain.

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `[cluster]` in pipeline.toml.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ClusterConfig {
    /// Array tasks per stage (shards).
    pub shards: u32,
    /// At most this many tasks of one array run at once (0: no limit).
    pub throttle: u32,
    /// A task that ends with an error (killed, out of memory, a node lost) is requeued this
    /// often; it resumes where it stopped.
    pub max_requeue: u32,
    /// Default partition and account ("": the cluster's default).
    pub partition: String,
    pub account: String,
    /// Further sbatch options for every job, e.g. ["--qos=normal"].
    pub sbatch_options: Vec<String>,
    /// The garmentgen binary the tasks run ("": the one writing the scripts).
    pub garmentgen: String,
    /// Resources of every stage's tasks...
    pub defaults: StageResources,
    /// ...and per stage, where they differ (e.g. `[cluster.stages.drapes] gpus = 1`).
    pub stages: BTreeMap<String, StageResources>,
}

impl Default for ClusterConfig {
    fn default() -> Self {
        Self {
            shards: 4,
            throttle: 0,
            max_requeue: 2,
            partition: String::new(),
            account: String::new(),
            sbatch_options: Vec::new(),
            garmentgen: String::new(),
            defaults: StageResources {
                cpus: Some(2),
                mem_gb: Some(4.0),
                time: Some("04:00:00".into()),
                gpus: Some(0),
                partition: None,
            },
            stages: BTreeMap::from([(
                "drapes".to_string(),
                StageResources {
                    time: Some("24:00:00".into()),
                    ..StageResources::default()
                },
            )]),
        }
    }
}

/// One stage's task resources; unset fields take `[cluster.defaults]`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StageResources {
    /// CPUs per task (the task's worker threads).
    pub cpus: Option<u32>,
    /// Memory per task (GiB).
    pub mem_gb: Option<f64>,
    /// Time limit per task: minutes, `HH:MM:SS` or `D-HH:MM:SS`.
    pub time: Option<String>,
    /// GPUs per task (`--gres=gpu:N`): give the drapes stage one on a GPU partition.
    pub gpus: Option<u32>,
    pub partition: Option<String>,
}

/// The resources of one stage, defaults filled in.
#[derive(Clone, Debug, PartialEq)]
pub struct Resources {
    pub cpus: u32,
    pub mem_gb: f64,
    pub time: String,
    pub gpus: u32,
    pub partition: String,
}

impl ClusterConfig {
    /// Checks the section against the pipeline's stage names.
    pub fn check(&self, stage_names: &[&str]) -> anyhow::Result<()> {
        if self.shards == 0 || self.shards > 10_000 {
            bail!("cluster.shards: {} is outside 1-10000", self.shards);
        }
        for name in self.stages.keys() {
            if !stage_names.contains(&name.as_str()) && name != "merge" {
                bail!(
                    "cluster.stages.{name}: unknown stage; stages are: {} (and merge, the last job)",
                    stage_names.join(", ")
                );
            }
        }
        for (key, r) in std::iter::once(("defaults".to_string(), &self.defaults))
            .chain(self.stages.iter().map(|(k, v)| (format!("stages.{k}"), v)))
        {
            if let Some(t) = &r.time {
                if !valid_time(t) {
                    bail!("cluster.{key}.time: {t:?} is not minutes, HH:MM:SS or D-HH:MM:SS");
                }
            }
            if r.cpus == Some(0) {
                bail!("cluster.{key}.cpus: at least 1");
            }
            if r.mem_gb.is_some_and(|m| m.is_nan() || m <= 0.0) {
                bail!("cluster.{key}.mem_gb: must be positive");
            }
        }
        Ok(())
    }

    pub fn resources(&self, stage: &str) -> Resources {
        let s = self.stages.get(stage).cloned().unwrap_or_default();
        let d = &self.defaults;
        Resources {
            cpus: s.cpus.or(d.cpus).unwrap_or(1),
            mem_gb: s.mem_gb.or(d.mem_gb).unwrap_or(4.0),
            time: s
                .time
                .or_else(|| d.time.clone())
                .unwrap_or_else(|| "04:00:00".into()),
            gpus: s.gpus.or(d.gpus).unwrap_or(0),
            partition: s
                .partition
                .or_else(|| d.partition.clone())
                .unwrap_or_else(|| self.partition.clone()),
        }
    }
}

/// Slurm's time formats: minutes, M:S, H:M:S, D-H, D-H:M, D-H:M:S.
fn valid_time(t: &str) -> bool {
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    let num = |s: &str| !s.is_empty() && s.len() <= 4 && s.chars().all(|c| c.is_ascii_digit());
    if days.is_some_and(|d| !num(d)) {
        return false;
    }
    let parts: Vec<&str> = rest.split(':').collect();
    parts.len() <= 3 && parts.iter().all(|p| num(p))
}

/// What the scripts run: the binary, the configuration and the dataset root, all absolute.
#[derive(Clone, Debug)]
pub struct Invocation {
    pub garmentgen: PathBuf,
    pub config: PathBuf,
    pub root: PathBuf,
}

/// One job of the chain.
#[derive(Clone, Debug)]
pub struct Job {
    /// `NN_<stage>` or `NN_merge`.
    pub name: String,
    pub script: String,
    /// An array of `shards` tasks, or one task.
    pub array: bool,
}

fn quote(p: &Path) -> String {
    let s = p.display().to_string();
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The job chain for `stages` (in pipeline order): one array per stage, then the merge job.
pub fn jobs(cluster: &ClusterConfig, stages: &[&str], inv: &Invocation) -> Vec<Job> {
    let logs = inv.root.join("slurm").join("logs");
    let header = |name: &str, r: &Resources, array: bool| -> String {
        let mut h = String::from("#!/bin/bash\n");
        let mut opt = |o: String| h.push_str(&format!("#SBATCH {o}\n"));
        opt(format!("--job-name=gg-{name}"));
        if array {
            let throttle = if cluster.throttle > 0 {
                format!("%{}", cluster.throttle)
            } else {
                String::new()
            };
            opt(format!("--array=1-{}{throttle}", cluster.shards));
        }
        opt(format!("--cpus-per-task={}", r.cpus));
        opt(format!("--mem={}M", (r.mem_gb * 1024.0).ceil() as u64));
        opt(format!("--time={}", r.time));
        if !r.partition.is_empty() {
            opt(format!("--partition={}", r.partition));
        }
        if !cluster.account.is_empty() {
            opt(format!("--account={}", cluster.account));
        }
        if r.gpus > 0 {
            opt(format!("--gres=gpu:{}", r.gpus));
        }
        opt("--requeue".into());
        opt("--open-mode=append".into());
        let pattern = if array { "%A_%a" } else { "%j" };
        opt(format!(
            "--output={}",
            logs.join(format!("{name}_{pattern}.out")).display()
        ));
        opt(format!(
            "--error={}",
            logs.join(format!("{name}_{pattern}.err")).display()
        ));
        for o in &cluster.sbatch_options {
            opt(o.clone());
        }
        h
    };
    // a task that fails is requeued (it resumes: finished samples are kept); Slurm counts the
    // restarts in SLURM_RESTART_COUNT
    let body = |args: &str, what: &str| -> String {
        format!(
            "set -u\n\
             echo \"$(date -u +%FT%TZ) {what}: task ${{SLURM_ARRAY_TASK_ID:-1}} on $(hostname), restart ${{SLURM_RESTART_COUNT:-0}}\"\n\
             {gg} --config {cfg} --out {root} {args}\n\
             rc=$?\n\
             if [ $rc -ne 0 ] && [ \"${{SLURM_RESTART_COUNT:-0}}\" -lt {max} ]; then\n\
             \x20 echo \"$(date -u +%FT%TZ) garmentgen ended with status $rc: requeued\" >&2\n\
             \x20 scontrol requeue \"${{SLURM_ARRAY_JOB_ID:-$SLURM_JOB_ID}}${{SLURM_ARRAY_TASK_ID:+_$SLURM_ARRAY_TASK_ID}}\"\n\
             \x20 sleep 120\n\
             fi\n\
             exit $rc\n",
            gg = quote(&inv.garmentgen),
            cfg = quote(&inv.config),
            root = quote(&inv.root),
            max = cluster.max_requeue,
        )
    };
    let mut out = Vec::new();
    for (i, stage) in stages.iter().enumerate() {
        let r = cluster.resources(stage);
        let name = format!("{:02}_{stage}", i + 1);
        let script = header(&name, &r, true)
            + &body(
                &format!("run --only {stage} --shard slurm --jobs {}", r.cpus),
                stage,
            );
        out.push(Job {
            name,
            script,
            array: true,
        });
    }
    let last = stages.last().copied().unwrap_or("garmentcodedata");
    let r = cluster.resources("merge");
    let name = format!("{:02}_merge", stages.len() + 1);
    let script = header(&name, &r, false)
        + &body(
            &format!("run {last} --jobs {}", r.cpus),
            "merge (what is left, the whole tables, the ledgers)",
        );
    out.push(Job {
        name,
        script,
        array: false,
    });
    out
}

/// Writes the scripts into `<root>/slurm/` and a `submit.sh` that submits them in order, each
/// after the one before succeeded; returns the script paths.
pub fn write_scripts(root: &Path, jobs: &[Job]) -> anyhow::Result<Vec<PathBuf>> {
    let dir = root.join("slurm");
    std::fs::create_dir_all(dir.join("logs")).with_context(|| dir.display().to_string())?;
    let mut paths = Vec::new();
    let mut submit = String::from(
        "#!/bin/bash\n# Submits the job chain: each job starts when the one before succeeded.\nset -euo pipefail\nprev=\"\"\n",
    );
    for j in jobs {
        let p = dir.join(format!("{}.sbatch", j.name));
        garmentgen_core::artifact::write_atomic(&p, j.script.as_bytes())?;
        submit.push_str(&format!(
            "id=$(sbatch --parsable ${{prev:+--dependency=afterok:$prev}} {})\nid=${{id%%;*}}\necho \"{} $id\"\nprev=$id\n",
            quote(&p),
            j.name
        ));
        paths.push(p);
    }
    let s = dir.join("submit.sh");
    garmentgen_core::artifact::write_atomic(&s, submit.as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        for p in paths.iter().chain(std::iter::once(&s)) {
            std::fs::set_permissions(p, std::fs::Permissions::from_mode(0o755))?;
        }
    }
    Ok(paths)
}

/// Submits the scripts in order with `sbatch --parsable`, each after the one before
/// (afterok); returns (job name, Slurm job id) and writes them to `<root>/slurm/jobs.tsv`.
pub fn submit(
    root: &Path,
    jobs: &[Job],
    scripts: &[PathBuf],
) -> anyhow::Result<Vec<(String, String)>> {
    let mut ids: Vec<(String, String)> = Vec::new();
    for (j, p) in jobs.iter().zip(scripts) {
        let mut cmd = std::process::Command::new("sbatch");
        cmd.arg("--parsable");
        if let Some((_, prev)) = ids.last() {
            cmd.arg(format!("--dependency=afterok:{prev}"));
        }
        cmd.arg(p);
        let out = cmd
            .output()
            .context("running sbatch (is Slurm installed and SLURM_CONF set?)")?;
        if !out.status.success() {
            bail!(
                "sbatch {}: {}",
                p.display(),
                String::from_utf8_lossy(&out.stderr).trim()
            );
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let id = text.trim().split(';').next().unwrap_or("").to_string();
        if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
            bail!("sbatch {}: no job id in {text:?}", p.display());
        }
        ids.push((j.name.clone(), id));
    }
    let tsv: String = ids.iter().map(|(n, i)| format!("{n}\t{i}\n")).collect();
    garmentgen_core::artifact::write_atomic(&root.join("slurm").join("jobs.tsv"), tsv.as_bytes())?;
    Ok(ids)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripts_carry_resources_dependencies_and_requeue() {
        let mut c = ClusterConfig {
            shards: 3,
            throttle: 2,
            ..ClusterConfig::default()
        };
        c.stages.insert(
            "drapes".into(),
            StageResources {
                gpus: Some(1),
                partition: Some("gpu".into()),
                ..Default::default()
            },
        );
        c.check(&["bodies", "drapes"]).unwrap();
        let inv = Invocation {
            garmentgen: "/opt/gg/garmentgen".into(),
            config: "/data/p.toml".into(),
            root: "/data/ds".into(),
        };
        let j = jobs(&c, &["bodies", "drapes"], &inv);
        assert_eq!(j.len(), 3);
        assert!(j[0].script.contains("#SBATCH --array=1-3%2\n"));
        assert!(j[0].script.contains("--cpus-per-task=2\n"));
        assert!(!j[0].script.contains("--gres"));
        assert!(j[1].script.contains("#SBATCH --gres=gpu:1\n"));
        assert!(j[1].script.contains("#SBATCH --partition=gpu\n"));
        assert!(j[1]
            .script
            .contains("run --only drapes --shard slurm --jobs 2"));
        assert!(j[1]
            .script
            .contains("--output=/data/ds/slurm/logs/02_drapes_%A_%a.out"));
        assert!(j[1].script.contains("scontrol requeue"));
        assert!(!j[2].array && !j[2].script.contains("--array"));
        assert!(j[2].script.contains("run drapes --jobs 2"));
        // unknown stages and bad times are errors naming the key
        let mut bad = c.clone();
        bad.stages.insert("drape".into(), StageResources::default());
        let e = bad.check(&["bodies", "drapes"]).unwrap_err().to_string();
        assert!(e.contains("cluster.stages.drape"), "{e}");
        let mut bad = c.clone();
        bad.defaults.time = Some("4 hours".into());
        let e = bad.check(&["bodies", "drapes"]).unwrap_err().to_string();
        assert!(e.contains("cluster.defaults.time"), "{e}");
        for t in ["30", "04:00:00", "1-00:00:00", "2-12"] {
            assert!(valid_time(t), "{t}");
        }
    }
}
