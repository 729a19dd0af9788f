//! The stages of the pipeline, built from the configuration.

use crate::config::LoadedConfig;
use crate::runner::Pipeline;
use anyhow::Context;
use garmentgen_core::stage::Stage;
use garmentgen_stage_bodies::BodiesStage;
use garmentgen_stage_drapes::DrapesStage;
use garmentgen_stage_garmentcodedata::GarmentCodeDataStage;
use garmentgen_stage_measurements::MeasurementsStage;
use garmentgen_stage_meshes::MeshesStage;
use garmentgen_stage_patterns::PatternsStage;
use garmentgen_stage_qc::QcStage;
use garmentgen_stage_renders::RendersStage;
use std::path::PathBuf;
use std::sync::Arc;

/// Every stage, in pipeline order.
pub fn build_stages(cfg: &LoadedConfig) -> anyhow::Result<Vec<Arc<dyn Stage>>> {
    let base = &cfg.base_dir;
    let bodies = BodiesStage::new(cfg.config.stages.bodies.clone(), base)
        .with_context(|| cfg.source.clone())?;
    let measurements = MeasurementsStage::new(cfg.config.stages.measurements.clone())
        .with_context(|| cfg.source.clone())?;
    let patterns = PatternsStage::new(cfg.config.stages.patterns.clone(), base)
        .with_context(|| cfg.source.clone())?;
    let meshes = MeshesStage::new(cfg.config.stages.meshes.clone(), base)
        .with_context(|| cfg.source.clone())?;
    let drapes =
        DrapesStage::new(cfg.config.stages.drapes.clone()).with_context(|| cfg.source.clone())?;
    let qc = QcStage::new(cfg.config.stages.qc.clone()).with_context(|| cfg.source.clone())?;
    let renders =
        RendersStage::new(cfg.config.stages.renders.clone()).with_context(|| cfg.source.clone())?;
    let gcd = GarmentCodeDataStage::new(cfg.config.stages.garmentcodedata.clone())
        .with_context(|| cfg.source.clone())?;
    Ok(vec![
        Arc::new(bodies),
        Arc::new(measurements),
        Arc::new(patterns),
        Arc::new(meshes),
        Arc::new(drapes),
        Arc::new(qc),
        Arc::new(renders),
        Arc::new(gcd),
    ])
}

/// The pipeline over `out` (or the configured dataset root).
pub fn build_pipeline(cfg: &LoadedConfig, out: Option<PathBuf>) -> anyhow::Result<Pipeline> {
    let root = out.unwrap_or_else(|| cfg.base_dir.join(&cfg.config.dataset.out));
    Pipeline::new(
        root,
        cfg.config.dataset.size,
        cfg.config.dataset.seed,
        build_stages(cfg)?,
    )
}
