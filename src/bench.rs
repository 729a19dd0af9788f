//! Benchmarks (`garmentgen bench ...`): speed is measured here, never in tests.

use garmentgen_body::sample::{sample_body, SamplerConfig, ShapeDistribution};
use garmentgen_body::BodyModel;
use garmentgen_measure::{measure_body_with, MeasureOptions};
use std::time::Instant;

/// Timings of the measurement procedure over sampled bodies, on one thread.
#[derive(Debug)]
pub struct MeasureBench {
    pub bodies: usize,
    pub failed: usize,
    pub triangles: usize,
    /// Per body, seconds.
    pub measure_s: Vec<f64>,
    /// Per body, seconds: sampling and posing the same body (the baseline, side by side).
    pub sample_s: Vec<f64>,
}

impl MeasureBench {
    fn stats(v: &[f64]) -> (f64, f64, f64) {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let mean = s.iter().sum::<f64>() / s.len().max(1) as f64;
        let at = |q: f64| s[((s.len() as f64 - 1.0) * q).round() as usize];
        (mean, at(0.5), at(0.95))
    }

    pub fn report(&self) -> String {
        let (m, med, p95) = Self::stats(&self.measure_s);
        let (sm, _, _) = Self::stats(&self.sample_s);
        format!(
            "measurements: {} bodies ({} failed), {} triangles each, one thread\n\
             measure: mean {:.1} ms, median {:.1} ms, p95 {:.1} ms per body\n\
             baseline (sampling and posing the body, same run): mean {:.1} ms; measuring costs {:.2}x that\n",
            self.bodies,
            self.failed,
            self.triangles,
            m * 1e3,
            med * 1e3,
            p95 * 1e3,
            sm * 1e3,
            m / sm.max(1e-12)
        )
    }
}

/// Samples `n` bodies from `model` (seeds 1..=n) and measures each, timing both.
pub fn bench_measurements(model: &BodyModel, n: usize) -> MeasureBench {
    let config = SamplerConfig {
        distribution: ShapeDistribution::Empirical { bandwidth: 0.3 },
        arm_angle_range_deg: 15.0,
        height_range_m: (1.45, 2.05),
        max_draws: 50,
    };
    let mut out = MeasureBench {
        bodies: 0,
        failed: 0,
        triangles: 0,
        measure_s: Vec::new(),
        sample_s: Vec::new(),
    };
    for seed in 1..=n as u64 {
        let t = Instant::now();
        let Ok(body) = sample_body(model, &config, seed) else {
            continue;
        };
        let t_sample = t.elapsed().as_secs_f64() / body.rejected.len().saturating_add(1) as f64;
        let t = Instant::now();
        let result = measure_body_with(&body.mesh, &MeasureOptions::default());
        out.measure_s.push(t.elapsed().as_secs_f64());
        out.sample_s.push(t_sample);
        out.bodies += 1;
        out.triangles = body.mesh.faces.len();
        if result.is_err() {
            out.failed += 1;
        }
    }
    out
}

/// Timings of box meshing, one thread: every specification of `folder`, `repeats` times.
pub fn bench_meshes(folder: &std::path::Path, repeats: usize) -> anyhow::Result<String> {
    use anyhow::Context;
    use garmentgen_boxmesh::{box_mesh, BoxMeshParams};
    let mut paths: Vec<std::path::PathBuf> = std::fs::read_dir(folder)
        .with_context(|| folder.display().to_string())?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    let mut out = String::from(
        "| pattern | vertices | triangles | box mesh, ms | outline-only CDT, ms (baseline) | ratio |\n|---|---:|---:|---:|---:|---:|\n",
    );
    let repeats = repeats.max(1);
    for p in paths {
        let spec = garmentgen_pattern::Specification::from_json(&std::fs::read_to_string(&p)?)
            .with_context(|| p.display().to_string())?;
        let time = |params: &BoxMeshParams| -> anyhow::Result<(f64, usize, usize)> {
            let mut best = f64::INFINITY;
            let mut counts = (0, 0);
            for _ in 0..repeats {
                let t = Instant::now();
                let m = box_mesh(&spec, params)?;
                best = best.min(t.elapsed().as_secs_f64());
                counts = (m.positions.len(), m.faces.len());
            }
            Ok((best, counts.0, counts.1))
        };
        let (full, v, f) = time(&BoxMeshParams::default())?;
        let (floor, _, _) = time(&BoxMeshParams {
            refine: false,
            ..BoxMeshParams::default()
        })?;
        out.push_str(&format!(
            "| {} | {v} | {f} | {:.1} | {:.1} | {:.1}x |\n",
            p.file_stem().unwrap_or_default().to_string_lossy(),
            full * 1e3,
            floor * 1e3,
            full / floor.max(1e-12)
        ));
    }
    Ok(out)
}
