//! Benchmarks (`garmentgen bench ...`): speed is measured here, never in tests.

use garmentgen_body::sample::{sample_body, SamplerConfig, ShapeDistribution};
use garmentgen_body::BodyModel;
use garmentgen_measure::plausible::implausibilities;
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
    /// Bodies whose measurements contradict each other: (seed, what).
    pub implausible: Vec<(u64, String)>,
    /// Per measured body: the bust against the chest profile above the underbust.
    pub chest: Vec<ChestCheck>,
    /// Per key: the smallest and largest value over the measured bodies.
    pub ranges: Vec<(&'static str, f64, f64)>,
}

/// One body's bust against its chest profile (`BodyMeasurements::chest_profile`).
#[derive(Debug)]
pub struct ChestCheck {
    pub seed: u64,
    pub bust_cm: f64,
    /// The largest girth of the profile.
    pub widest_cm: f64,
    /// Whether that girth lies more than 1 cm under the top of the profile (else the girth
    /// rises up to the underarms).
    pub peak_below_underarm: bool,
}

impl ChestCheck {
    fn of(seed: u64, m: &garmentgen_measure::BodyMeasurements) -> Option<Self> {
        let top = m.chest_profile.last()?.0;
        let widest = m.chest_profile.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
        Some(Self {
            seed,
            bust_cm: m.get("bust")?,
            widest_cm: widest.1,
            peak_below_underarm: widest.0 < top - 0.01,
        })
    }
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
        ) + &self.implausible_report()
            + &self.chest_report()
            + &self.ranges_report()
    }

    /// The bust against the widest chest section between the underbust plane and the
    /// underarms: where the girth peaks below the underarms (a bust that stands out), the bust
    /// should be that peak; where it rises right up to the underarms (a chest without one, the
    /// armpits' folds widening the section), the gap is reported apart.
    fn chest_report(&self) -> String {
        let (peaked, rising): (Vec<&ChestCheck>, Vec<&ChestCheck>) =
            self.chest.iter().partition(|c| c.peak_below_underarm);
        let line = |what: &str, group: &[&ChestCheck]| -> String {
            let gaps: Vec<f64> = group.iter().map(|c| c.widest_cm - c.bust_cm).collect();
            if gaps.is_empty() {
                return format!("  {what}: none\n");
            }
            let (mean, median, p95) = Self::stats(&gaps);
            format!(
                "  {what}: {} bodies; widest less bust: mean {mean:.2} cm, median {median:.2}, \
                 p95 {p95:.2}, max {:.2}; {} more than 1 cm\n",
                gaps.len(),
                gaps.iter().copied().fold(0.0, f64::max),
                gaps.iter().filter(|&&g| g > 1.0).count()
            )
        };
        let mut s = String::from(
            "bust against the widest trunk section from the underbust plane to 1 cm under the \
             underarms:\n",
        );
        s += &line("girth peaks below the underarms", &peaked);
        s += &line("girth rises up to the underarms", &rising);
        for c in peaked
            .iter()
            .filter(|c| c.widest_cm - c.bust_cm > 1.0)
            .take(20)
        {
            s += &format!(
                "    seed {}: bust {:.1}, peak {:.1} cm\n",
                c.seed, c.bust_cm, c.widest_cm
            );
        }
        s
    }

    /// Each key's smallest and largest value over the bodies.
    fn ranges_report(&self) -> String {
        let mut s = String::from("ranges over the measured bodies:\n");
        for (key, lo, hi) in &self.ranges {
            s += &format!("  {key}: {lo:.2} .. {hi:.2}\n");
        }
        s
    }

    /// The bodies whose measurements contradict each other, a line each (the first 20).
    fn implausible_report(&self) -> String {
        let mut s = format!(
            "implausible: {} of {} bodies (a value outside its plausible range, bust below \
             underbust, bust plane outside underbust plane to underarm, non-finite values)\n",
            self.implausible.len(),
            self.bodies - self.failed
        );
        for (seed, why) in self.implausible.iter().take(20) {
            s += &format!("  seed {seed}: {why}\n");
        }
        s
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
        implausible: Vec::new(),
        chest: Vec::new(),
        ranges: Vec::new(),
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
        match &result {
            Ok(m) => {
                out.chest.extend(ChestCheck::of(seed, m));
                for &(key, v) in &m.values {
                    match out.ranges.iter_mut().find(|r| r.0 == key) {
                        Some(r) => {
                            r.1 = r.1.min(v);
                            r.2 = r.2.max(v);
                        }
                        None => out.ranges.push((key, v, v)),
                    }
                }
                let why = implausibilities(m);
                if !why.is_empty() {
                    out.implausible.push((seed, why.join("; ")));
                }
            }
            Err(_) => out.failed += 1,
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

/// One timed drape of the benchmark scene (../shared/scenes/scene.json).
pub struct SceneRun {
    pub threads: usize,
    pub ms_per_frame_median: f64,
    pub ms_per_substep_median: f64,
    /// Share of the timed wall time spent in the per-frame body contact search.
    pub contact_search_share: f64,
    /// Mean over the timed frames, and the share of the self-collision search in it.
    pub ms_per_frame_mean: f64,
    pub self_search_share: f64,
    /// GarmentCodeData's QC counts of the final drape.
    pub body_intersections: usize,
    pub self_intersections: usize,
    pub frames: u32,
    pub final_positions: Vec<[f32; 3]>,
    pub min_body_distance_cm: f32,
    pub inside: usize,
    pub stretch_max: f32,
    pub stretch_rms: f32,
}

/// Drapes the scene's garment `size` ("30k" or "5k") for `frames` frames on `threads` threads
/// (0 = all), GarmentCodeData's parameters, timing every frame (collision detection included).
/// `gpu`: the wgpu backend instead (threads then only serve the contact search).
pub fn bench_scene(
    scene_file: &std::path::Path,
    size: &str,
    frames: u32,
    threads: usize,
    gpu: bool,
    self_collision: bool,
) -> anyhow::Result<SceneRun> {
    bench_scene_with(
        scene_file,
        size,
        frames,
        Settings {
            threads,
            gpu,
            self_collision,
            ..Settings::default()
        },
    )
}

/// How [`bench_scene_with`] drapes: threads (0 = all), backend, steps, self-collision.
pub struct Settings {
    pub threads: usize,
    pub gpu: bool,
    pub substeps: u32,
    pub iterations: u32,
    pub self_collision: bool,
    /// The per-frame levers (SimParams' switches of the same names).
    pub lift_near_sharp_only: bool,
    pub scatter_self_contacts: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            threads: 0,
            gpu: false,
            substeps: 10,
            iterations: 1,
            self_collision: true,
            lift_near_sharp_only: true,
            scatter_self_contacts: true,
        }
    }
}

/// As [`bench_scene`] with the settings `run`.
pub fn bench_scene_with(
    scene_file: &std::path::Path,
    size: &str,
    frames: u32,
    run: Settings,
) -> anyhow::Result<SceneRun> {
    let Settings {
        threads,
        gpu,
        substeps,
        iterations,
        self_collision,
        lift_near_sharp_only,
        scatter_self_contacts,
    } = run;
    use anyhow::Context;
    use garmentgen_sim::{Attachment, BodyBvh, ClothScene, SimParams, Solver};
    let scene: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(scene_file).with_context(|| scene_file.display().to_string())?,
    )?;
    let dir = scene_file.parent().unwrap_or(std::path::Path::new("."));
    let body_path = dir.join(scene["body"]["mesh"].as_str().context("body.mesh")?);
    let scale = scene["body"]["scale"].as_f64().unwrap_or(100.0) as f32;
    let garment = &scene["garments"][size];
    let cloth_path = dir.join(
        garment["mesh"]
            .as_str()
            .with_context(|| format!("garments.{size}.mesh"))?,
    );
    let body = garmentgen_mesh::obj::read_obj_file(&body_path)?;
    let cloth = garmentgen_mesh::obj::read_obj_file(&cloth_path)?;
    let bvh = BodyBvh::new(
        body.positions
            .iter()
            .map(|p| p.map(|c| c as f32 * scale))
            .collect(),
        body.faces.clone(),
        |_| true,
    );
    let positions: Vec<[f32; 3]> = cloth
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32))
        .collect();
    let att = &scene["attachment"];
    let top = positions
        .iter()
        .map(|p| p[1])
        .fold(f32::NEG_INFINITY, f32::max);
    let ring: Vec<u32> = (0..positions.len() as u32)
        .filter(|&i| positions[i as usize][1] == top)
        .collect();
    let v3 = |v: &serde_json::Value| -> [f32; 3] {
        [0, 1, 2].map(|k| v[k].as_f64().unwrap_or(0.0) as f32)
    };
    let attachments = if att["enabled"].as_bool() == Some(true) {
        vec![Attachment {
            label: "lower_interface".into(),
            vertices: ring,
            point: v3(&att["point"]),
            normal: v3(&att["normal"]),
            ke: att["stiffness"].as_f64().unwrap_or(1000.0) as f32,
            kd: att["damping"].as_f64().unwrap_or(10.0) as f32,
        }]
    } else {
        vec![]
    };
    let sc = ClothScene {
        attachments,
        ..ClothScene::from_mesh(positions, cloth.faces.clone())
    };
    let params = SimParams {
        base_mass: 0.0,
        attachment_frames: att["active_frames"].as_u64().unwrap_or(400) as u32,
        max_frames: frames,
        static_fraction: -1.0,
        substeps,
        iterations,
        self_collision,
        lift_near_sharp_only,
        scatter_self_contacts,
        ..SimParams::default()
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let threads = pool.current_num_threads();
    pool.install(|| {
        let mut times = Vec::new();
        let mut search = Vec::new();
        let mut self_search = Vec::new();
        let mut record = |st: garmentgen_sim::FrameStats, t: Instant| {
            search.push(st.contact_search_s as f64);
            self_search.push(st.self_search_s as f64);
            times.push(t.elapsed().as_secs_f64());
        };
        let solver = if gpu {
            let mut g =
                garmentgen_sim::gpu::GpuSolver::new(Solver::new(&sc, &bvh, None, params.clone()))?;
            for _ in 0..frames {
                let t = Instant::now();
                record(g.step_frame(), t);
            }
            g.host
        } else {
            let mut s = Solver::new(&sc, &bvh, None, params.clone());
            for _ in 0..frames {
                let t = Instant::now();
                record(s.step_frame(), t);
            }
            s
        };
        let total = times.iter().skip(5).sum::<f64>().max(1e-12);
        let contact_search_share = search.iter().skip(5).sum::<f64>() / total;
        let self_search_share = self_search.iter().skip(5).sum::<f64>() / total;
        let ms_per_frame_mean = total * 1e3 / times.len().saturating_sub(5).max(1) as f64;
        let mut timed: Vec<f64> = times.iter().skip(5).copied().collect();
        timed.sort_by(f64::total_cmp);
        let median = timed.get(timed.len() / 2).copied().unwrap_or(0.0);
        let (clear, inside) = solver.body_clearance();
        let (stretch_rms, stretch_max) = solver.stretch_residual();
        let (body_intersections, self_intersections) = solver.intersection_counts();
        Ok(SceneRun {
            threads,
            ms_per_frame_mean,
            self_search_share,
            body_intersections,
            self_intersections,
            ms_per_frame_median: median * 1e3,
            ms_per_substep_median: median * 1e3 / params.substeps as f64,
            contact_search_share,
            frames,
            final_positions: solver.x.clone(),
            min_body_distance_cm: clear,
            inside,
            stretch_max,
            stretch_rms,
        })
    })
}

/// Designs per second on one thread (see `garmentgen bench patterns`).
pub fn bench_patterns(
    designs: usize,
    neutral: &std::path::Path,
    other: &std::path::Path,
    seed: u64,
) -> anyhow::Result<String> {
    use anyhow::Context;
    use garmentgen_design::{BodyParams, DesignSpace};
    use garmentgen_garmentcode::sampling::{garment_type, sample_valid};
    use rand::SeedableRng;
    let read = |p: &std::path::Path| -> anyhow::Result<BodyParams> {
        let text = std::fs::read_to_string(p).with_context(|| p.display().to_string())?;
        Ok(BodyParams::from_yaml(&text, &p.display().to_string())?)
    };
    let (a, b) = (read(neutral)?, read(other)?);
    let space = DesignSpace::from_yaml(garmentgen_stage_patterns::DEFAULT_SPACE, "embedded")?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut attempts = 0usize;
    let mut rejections: std::collections::BTreeMap<&str, usize> = Default::default();
    let mut types: std::collections::BTreeMap<&str, usize> = Default::default();
    let mut failed = 0usize;
    let t = Instant::now();
    for _ in 0..designs {
        let r = sample_valid(&space, &a, &b, &mut rng, 100).map_err(|e| anyhow::anyhow!(e))?;
        attempts += r.attempts;
        for (k, v) in r.rejections {
            *rejections.entry(k).or_default() += v;
        }
        match r.accepted {
            Some(acc) => *types.entry(garment_type(&acc.design)?).or_default() += 1,
            None => failed += 1,
        }
    }
    let secs = t.elapsed().as_secs_f64();
    let mut out = format!(
        "patterns: {designs} designs ({failed} without a valid draw in 100), {attempts} draws, one thread\n\
         {:.0} accepted designs per second ({:.2} ms each, two bodies, checks included); {:.0} draws per second\n\
         acceptance: {:.1} % of draws\n\nrejections (share of draws):\n",
        (designs - failed) as f64 / secs,
        secs * 1e3 / designs as f64,
        attempts as f64 / secs,
        100.0 * (designs - failed) as f64 / attempts.max(1) as f64
    );
    for (k, v) in &rejections {
        out.push_str(&format!(
            "  {k}: {v} ({:.1} %)\n",
            100.0 * *v as f64 / attempts as f64
        ));
    }
    out.push_str("\ngarment types (accepted):\n");
    for (k, v) in &types {
        out.push_str(&format!(
            "  {k}: {v} ({:.1} %)\n",
            100.0 * *v as f64 / (designs - failed).max(1) as f64
        ));
    }
    Ok(out)
}
