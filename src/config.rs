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
    /// A sample running longer is recorded as failed and the stage goes on (seconds).
    pub sample_timeout_s: f64,
    /// The ledger journal is folded into the ledger's Parquet file after this many samples.
    pub ledger_compact_every: usize,
}

impl Default for RunnerConfig {
    fn default() -> Self {
        Self {
            jobs: 0,
            sample_timeout_s: 600.0,
            ledger_compact_every: 500,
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
    pub garmentcodedata: garmentgen_stage_garmentcodedata::GarmentCodeDataParams,
}

/// A loaded configuration and where it came from.
#[derive(Clone, Debug)]
pub struct LoadedConfig {
    pub config: PipelineConfig,
    /// The file, or "<embedded pipeline.toml>".
    pub source: String,
    /// Relative paths in the config resolve against this folder.
    pub base_dir: PathBuf,
}

/// Parses pipeline.toml text. Errors name `source`, the line and the key's full path.
pub fn parse_config(text: &str, source: &str) -> anyhow::Result<PipelineConfig> {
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
            Ok(LoadedConfig {
                config,
                source,
                base_dir,
            })
        }
        None => Ok(LoadedConfig {
            config: parse_config(DEFAULT_PIPELINE_TOML, "<embedded pipeline.toml>")?,
            source: "<embedded pipeline.toml>".into(),
            base_dir: PathBuf::from("."),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn wrong_type_names_path_and_line() {
        let text = "[dataset]\nsize = \"ten\"\nseed = 1\n";
        let e = parse_config(text, "p.toml").unwrap_err().to_string();
        assert!(e.contains("p.toml:2") && e.contains("dataset.size"), "{e}");
        let text = "[dataset]\nsize = 3\nseed = 1\n[runner]\njobs = -1\n";
        let e = parse_config(text, "p.toml").unwrap_err().to_string();
        assert!(e.contains("p.toml:5") && e.contains("runner.jobs"), "{e}");
    }
}
