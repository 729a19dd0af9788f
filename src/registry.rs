//! The stages of the pipeline, built from the configuration.

use crate::config::LoadedConfig;
use crate::runner::Pipeline;
use garmentgen_core::stage::Stage;
use garmentgen_stage_bodies::BodiesStage;
use garmentgen_stage_drapes::DrapesStage;
use garmentgen_stage_garmentcodedata::GarmentCodeDataStage;
use garmentgen_stage_measurements::MeasurementsStage;
use garmentgen_stage_meshes::MeshesStage;
use garmentgen_stage_patterns::PatternsStage;
use garmentgen_stage_points::PointsStage;
use garmentgen_stage_qc::QcStage;
use garmentgen_stage_renders::RendersStage;
use std::path::PathBuf;
use std::sync::Arc;

/// Every stage, in pipeline order.
pub fn build_stages(cfg: &LoadedConfig) -> anyhow::Result<Vec<Arc<dyn Stage>>> {
    let base = &cfg.base_dir;
    let bodies =
        BodiesStage::new(cfg.config.stages.bodies.clone(), base).map_err(|e| cfg.locate(e))?;
    let measurements = MeasurementsStage::new(cfg.config.stages.measurements.clone())
        .map_err(|e| cfg.locate(e))?;
    let patterns =
        PatternsStage::new(cfg.config.stages.patterns.clone(), base).map_err(|e| cfg.locate(e))?;
    let meshes =
        MeshesStage::new(cfg.config.stages.meshes.clone(), base).map_err(|e| cfg.locate(e))?;
    let drapes = DrapesStage::new(cfg.config.stages.drapes.clone()).map_err(|e| cfg.locate(e))?;
    let qc = QcStage::new(cfg.config.stages.qc.clone()).map_err(|e| cfg.locate(e))?;
    let renders =
        RendersStage::new(cfg.config.stages.renders.clone()).map_err(|e| cfg.locate(e))?;
    let points = PointsStage::new(cfg.config.stages.points.clone()).map_err(|e| cfg.locate(e))?;
    let gcd = GarmentCodeDataStage::new(cfg.config.stages.garmentcodedata.clone())
        .map_err(|e| cfg.locate(e))?;
    Ok(vec![
        Arc::new(bodies),
        Arc::new(measurements),
        Arc::new(patterns),
        Arc::new(meshes),
        Arc::new(drapes),
        Arc::new(qc),
        Arc::new(renders),
        Arc::new(points),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The stages that measure bodies (the measurements stage, and drapes and qc, which measure
    /// each garment's body again) carry the measurement code's version in their parameters, so
    /// that a change of it makes their samples out of date; the others do not.
    #[test]
    fn the_stages_that_measure_bodies_carry_the_measurement_code_version() {
        let cfg = crate::config::load_config(Some(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/pipeline.toml"
        ))))
        .unwrap();
        let carrying: Vec<&str> = build_stages(&cfg)
            .unwrap()
            .iter()
            .filter(|s| {
                s.params().get("measure_code").and_then(|v| v.as_str())
                    == Some(garmentgen_measure::CODE_VERSION)
            })
            .map(|s| s.name())
            .collect();
        assert_eq!(carrying, ["measurements", "drapes", "qc"]);
    }
}
