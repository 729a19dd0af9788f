//! pipeline.toml: the dataset size, the master seed, runner settings and each stage's parameters.
//!
//! Unknown keys and wrong types are errors that name the key's full path and the line.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The default pipeline.toml, compiled into the binary.
pub const DEFAULT_PIPELINE_TOML: &str = include_str!("../pipeline.toml");

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PipelineConfig {
    pub dataset: DatasetConfig,
    #[serde(default)]
    pub runner: RunnerConfig,
    #[serde(default)]
    pub stages: StagesConfig,
    /// Slurm job arrays (`garmentgen slurm`).
    #[serde(default)]
    pub cluster: crate::slurm::ClusterConfig,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetConfig {
    /// Number of samples (bodies, designs) to make.
    pub size: usize,
    /// Master seed; every sample's seed derives from it and the sample's id.
    pub seed: u64,
    /// Dataset root, relative to the config file's folder (or the working directory for the
    /// embedded default).
    #[serde(default = "default_out")]
    pub out: PathBuf,
}

fn default_out() -> PathBuf {
    PathBuf::from("dataset")
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunnerConfig {
    /// Worker threads; 0 = one per core.
    pub jobs: usize,
    /// A sample running longer is recorded as failed and the stage goes on (seconds, positive
    /// and finite), or `"none"`: no limit.
    pub sample_timeout_s: TimeLimit,
    /// The ledger journal is folded into the ledger's Parquet file after this many samples.
    pub ledger_compact_every: usize,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        Self {
            jobs: 0,
            sample_timeout_s: TimeLimit::Seconds(600.0),
            ledger_compact_every: 500,
        }
    }
}

/// A time limit: seconds, positive and finite (at most a year), or `"none"`. Anything else (0,
/// negative, NaN, inf, 1e20, another word) is an error at load, naming the key and line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeLimit {
    Seconds(f64),
    None,
}

/// The longest time limit a number may give: a year.
pub const MAX_TIME_LIMIT_S: f64 = 365.0 * 86_400.0;

impl TimeLimit {
    /// The limit as a duration; no limit is `Duration::MAX` (the runner adds it to no instant).
    pub fn duration(self) -> std::time::Duration {
        match self {
            TimeLimit::Seconds(s) => std::time::Duration::from_secs_f64(s),
            TimeLimit::None => std::time::Duration::MAX,
        }
    }

    /// Seconds, or infinity for no limit.
    pub fn seconds(self) -> f64 {
        match self {
            TimeLimit::Seconds(s) => s,
            TimeLimit::None => f64::INFINITY,
        }
    }
}

impl<'de> Deserialize<'de> for TimeLimit {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Number(f64),
            Word(String),
        }
        use serde::de::Error;
        match Raw::deserialize(d)? {
            Raw::Number(s) if s.is_finite() && s > 0.0 && s <= MAX_TIME_LIMIT_S => {
                Ok(TimeLimit::Seconds(s))
            }
            Raw::Number(s) => Err(D::Error::custom(format!(
                "{s} is not a time limit: give seconds, more than 0 and at most {MAX_TIME_LIMIT_S} \
                 (a year), or \"none\" for no limit"
            ))),
            Raw::Word(w) if w == "none" => Ok(TimeLimit::None),
            Raw::Word(w) => Err(D::Error::custom(format!(
                "{w:?} is not a time limit: give seconds, or \"none\" for no limit"
            ))),
        }
    }
}

impl Serialize for TimeLimit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            TimeLimit::Seconds(x) => s.serialize_f64(*x),
            TimeLimit::None => s.serialize_str("none"),
        }
    }
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StagesConfig {
    #[serde(default)]
    pub bodies: garmentgen_stage_bodies::BodiesParams,
    #[serde(default)]
    pub measurements: garmentgen_stage_measurements::MeasurementsParams,
    #[serde(default)]
    pub patterns: garmentgen_stage_patterns::PatternsParams,
    #[serde(default)]
    pub meshes: garmentgen_stage_meshes::MeshesParams,
    #[serde(default)]
    pub drapes: garmentgen_stage_drapes::DrapesParams,
    #[serde(default)]
    pub qc: garmentgen_stage_qc::QcParams,
    #[serde(default)]
    pub renders: garmentgen_stage_renders::RendersParams,
    #[serde(default)]
    pub points: garmentgen_stage_points::PointsParams,
    #[serde(default)]
    pub garmentcodedata: garmentgen_stage_garmentcodedata::GarmentCodeDataParams,
}

/// A loaded configuration and where it came from.
#[derive(Clone, Debug)]
pub struct LoadedConfig {
    pub config: PipelineConfig,
    /// The file, or `"<embedded pipeline.toml>"`.
    pub source: String,
    /// Relative paths in the config resolve against this folder.
    pub base_dir: PathBuf,
    /// The text it was parsed from (to point at a key's line).
    pub text: String,
}

impl LoadedConfig {
    /// An error about one key (its message starts with the key's full path, as the stages'
    /// checks write them) with the file and the key's line: `p.toml:12: key `stages.x.y`: ...`.
    pub fn locate(&self, e: anyhow::Error) -> anyhow::Error {
        let message = format!("{e:#}");
        let key: String = message
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']'))
            .collect();
        let known = ["dataset.", "runner.", "stages.", "cluster."];
        let rest = message[key.len()..].trim_start_matches(':').trim_start();
        if !known.iter().any(|k| key.starts_with(k)) {
            return anyhow::anyhow!("{}: {message}", self.source);
        }
        match line_of_key(&self.text, &key) {
            Some(line) => anyhow::anyhow!("{}:{line}: key `{key}`: {rest}", self.source),
            None => anyhow::anyhow!("{}: key `{key}`: {rest}", self.source),
        }
    }
}

/// The line (1-based) of `path` (`table.sub.key`, or a table `table.sub`) in TOML text: the key's
/// own line, else its table's header; None when neither is written (a default).
pub fn line_of_key(text: &str, path: &str) -> Option<usize> {
    let path = path.split('[').next().unwrap_or(path);
    let (table, key) = path.rsplit_once('.').unwrap_or(("", path));
    let mut current = String::new();
    let mut header = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if let Some(inner) = line.strip_prefix('[') {
            current = inner
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap_or("")
                .trim()
                .to_string();
            if current == path {
                header = Some(i + 1);
            }
            if current == table && header.is_none() {
                header = Some(i + 1);
            }
            continue;
        }
        let Some((k, _)) = line.split_once('=') else {
            continue;
        };
        let k = k.trim().trim_matches('"');
        let full = if current.is_empty() {
            k.to_string()
        } else {
            format!("{current}.{k}")
        };
        if full == path {
            return Some(i + 1);
        }
        // an inline table: `stages = { drapes = { ... } }` or `defaults = { cpus = 2 }`
        if path.starts_with(&format!("{full}.")) && line.contains(&format!("{key} ")) {
            return Some(i + 1);
        }
    }
    header
}

impl PipelineConfig {
    /// Range checks of the dataset's and the runner's numbers (the stages check their own).
    pub fn validate(&self) -> anyhow::Result<()> {
        use garmentgen_core::params::check_range;
        check_range(
            "dataset.size",
            self.dataset.size as f64,
            0.0..=1e7,
            "samples",
        )?;
        check_range(
            "runner.jobs",
            self.runner.jobs as f64,
            0.0..=4096.0,
            "worker threads; 0: one per core",
        )?;
        check_range(
            "runner.ledger_compact_every",
            self.runner.ledger_compact_every as f64,
            0.0..=1e9,
            "samples; 0: only at the end of a stage",
        )?;
        Ok(())
    }
}

/// Parses pipeline.toml text. Errors name `source`, the line and the key's full path.
pub fn parse_config(text: &str, source: &str) -> anyhow::Result<PipelineConfig> {
    let mut config = deserialize_config(text, source)?;
    follow_qc_limits(&mut config, text, source)?;
    Ok(config)
}

/// The drapes stage's retry test keeps a second attempt by the qc stage's limits:
/// `[stages.drapes]` retry_max_body_intersections and retry_max_self_intersections follow
/// `[stages.qc]` max_body_intersections and max_self_intersections unless given. So a change of
/// qc's limits remakes the drapes (their retry depends on them); giving the two keys the values
/// the drapes were made with keeps them while other qc limits are tried.
fn follow_qc_limits(config: &mut PipelineConfig, text: &str, source: &str) -> anyhow::Result<()> {
    let table: toml::Table = text.parse().map_err(|e| anyhow::anyhow!("{source}: {e}"))?;
    let given = |key: &str| {
        table
            .get("stages")
            .and_then(|s| s.get("drapes"))
            .and_then(|d| d.get(key))
            .is_some()
    };
    let qc = &config.stages.qc;
    let drapes = &mut config.stages.drapes;
    if !given("retry_max_body_intersections") {
        drapes.retry_max_body_intersections = qc.max_body_intersections;
    }
    if !given("retry_max_self_intersections") {
        drapes.retry_max_self_intersections = qc.max_self_intersections;
    }
    Ok(())
}

fn deserialize_config(text: &str, source: &str) -> anyhow::Result<PipelineConfig> {
    let de = toml::Deserializer::new(text);
    let result: Result<PipelineConfig, serde_path_to_error::Error<toml::de::Error>> =
        serde_path_to_error::deserialize(de);
    result.map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let line = inner
            .span()
            .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let message = inner.message().trim().to_string();
        let at = match line {
            Some(l) => format!("{source}:{l}"),
            None => source.to_string(),
        };
        if path.is_empty() || path == "." {
            anyhow::anyhow!("{at}: {message}")
        } else {
            anyhow::anyhow!("{at}: key `{path}`: {message}")
        }
    })
}

/// Loads `path`, or the embedded default when `path` is None and ./pipeline.toml does not exist.
pub fn load_config(path: Option<&Path>) -> anyhow::Result<LoadedConfig> {
    let chosen = match path {
        Some(p) => Some(p.to_path_buf()),
        None => Some(PathBuf::from("pipeline.toml")).filter(|p| p.exists()),
    };
    match chosen {
        Some(p) => {
            let text = std::fs::read_to_string(&p)
                .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", p.display()))?;
            let source = p.display().to_string();
            let config = parse_config(&text, &source)?;
            let base_dir = p
                .parent()
                .map(Path::to_path_buf)
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or_else(|| PathBuf::from("."));
            checked(LoadedConfig {
                config,
                source,
                base_dir,
                text,
            })
        }
        None => checked(LoadedConfig {
            config: parse_config(DEFAULT_PIPELINE_TOML, "<embedded pipeline.toml>")?,
            source: "<embedded pipeline.toml>".into(),
            base_dir: PathBuf::from("."),
            text: DEFAULT_PIPELINE_TOML.to_string(),
        }),
    }
}

fn checked(loaded: LoadedConfig) -> anyhow::Result<LoadedConfig> {
    match loaded.config.validate() {
        Ok(()) => Ok(loaded),
        Err(e) => Err(loaded.locate(e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drapes_retry_limits_follow_the_qc_limits() {
        let qc = "[dataset]\nsize = 1\nseed = 1\nout = \"ds\"\n\
                  [stages.qc]\nmax_body_intersections = 20\nmax_self_intersections = 150\n";
        let c = parse_config(qc, "p.toml").unwrap();
        assert_eq!(c.stages.drapes.retry_max_body_intersections, 20);
        assert_eq!(c.stages.drapes.retry_max_self_intersections, 150);
        // given: kept (drapes made under other limits stay while qc's are tried)
        let given = format!("{qc}[stages.drapes]\nretry_max_self_intersections = 300\n");
        let c = parse_config(&given, "p.toml").unwrap();
        assert_eq!(c.stages.drapes.retry_max_body_intersections, 20);
        assert_eq!(c.stages.drapes.retry_max_self_intersections, 300);
        // the default configuration: GarmentCodeData's 35 and 300 for both
        let d = parse_config(DEFAULT_PIPELINE_TOML, "embedded").unwrap();
        assert_eq!(d.stages.drapes.retry_max_body_intersections, 35);
        assert_eq!(d.stages.drapes.retry_max_self_intersections, 300);
    }

    #[test]
    fn embedded_default_parses() {
        let c = parse_config(DEFAULT_PIPELINE_TOML, "default").unwrap();
        assert!(c.dataset.size > 0);
    }

    #[test]
    fn unknown_key_names_path_and_line() {
        let text = "[dataset]\nsize = 3\nseed = 1\n\n[stages.bodies]\narm_angle_range_deg = 10.0\nsigmaa = 2\n";
        let e = parse_config(text, "p.toml").unwrap_err().to_string();
        assert!(e.contains("p.toml:7"), "{e}");
        assert!(e.contains("stages.bodies"), "{e}");
        assert!(e.contains("sigmaa"), "{e}");
    }

    #[test]
    fn time_limits_are_positive_and_finite_or_none() {
        let parse = |v: &str| {
            parse_config(
                &format!("[dataset]\nsize = 1\nseed = 1\n[runner]\nsample_timeout_s = {v}\n"),
                "p.toml",
            )
        };
        for bad in ["0", "0.0", "-5", "nan", "inf", "1e20", "\"never\""] {
            let e = parse(bad).unwrap_err().to_string();
            assert!(
                e.contains("p.toml:5") && e.contains("runner.sample_timeout_s"),
                "{bad}: {e}"
            );
        }
        let c = parse("\"none\"").unwrap();
        assert_eq!(c.runner.sample_timeout_s, TimeLimit::None);
        assert_eq!(
            c.runner.sample_timeout_s.duration(),
            std::time::Duration::MAX
        );
        let c = parse("12.5").unwrap();
        assert_eq!(c.runner.sample_timeout_s.duration().as_secs_f64(), 12.5);
        let c = parse("400").unwrap();
        assert_eq!(c.runner.sample_timeout_s, TimeLimit::Seconds(400.0));
    }

    #[test]
    fn backend_and_material_names_are_checked_at_load() {
        let parse = |drapes: &str| {
            parse_config(
                &format!("[dataset]\nsize = 1\nseed = 1\n[stages.drapes]\n{drapes}\n"),
                "p.toml",
            )
        };
        let e = parse("backend = \"tpu\"").unwrap_err().to_string();
        assert!(
            e.contains("p.toml:5") && e.contains("stages.drapes.backend") && e.contains("`gpu`"),
            "{e}"
        );
        let e = parse("materials = [\"soft\", \"silk\"]")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("p.toml:5") && e.contains("stages.drapes.materials") && e.contains("silk"),
            "{e}"
        );
        // an empty list parses; the stage's settings check refuses it
        let c = parse("materials = []").unwrap();
        let e = c.stages.drapes.validate().unwrap_err().to_string();
        assert!(e.contains("stages.drapes.materials"), "{e}");
        let c = parse("backend = \"gpu\"\nmaterials = [\"minimal_bending\"]").unwrap();
        assert_eq!(c.stages.drapes.backend, garmentgen_drape::Backend::Gpu);
        assert_eq!(
            c.stages.drapes.materials,
            vec![garmentgen_drape::Material::MinimalBending]
        );
    }

    #[test]
    fn wrong_type_names_path_and_line() {
        let text = "[dataset]\nsize = \"ten\"\nseed = 1\n";
        let e = parse_config(text, "p.toml").unwrap_err().to_string();
        assert!(e.contains("p.toml:2") && e.contains("dataset.size"), "{e}");
        let text = "[dataset]\nsize = 3\nseed = 1\n[runner]\njobs = -1\n";
        let e = parse_config(text, "p.toml").unwrap_err().to_string();
        assert!(e.contains("p.toml:5") && e.contains("runner.jobs"), "{e}");
    }
}
