//! Runs the drape of one box mesh of a dataset again on the CPU, printing its trajectory: moving
//! vertices, self contacts, crossing edges and the QC counts every `--every` frames. Solver
//! parameters can be changed for the run (`name=value`, SimParams' field names), so that a
//! failing drape can be studied without touching the dataset.
//!
//! cargo run --release -p garmentgen-stage-drapes --example redrape -- <dataset> <sample> \
//!     [--seed N] [--every N] [--obj out.obj (.ply for a PLY box mesh)] [self_thickness=0.3 ...]

use anyhow::{bail, Context};
use garmentgen_core::stage::{sample_seed, SampleContext, SamplePlan, SampleRef};
use garmentgen_stage_drapes::{DrapesParams, DrapesStage};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let root = PathBuf::from(
        args.next()
            .context("usage: redrape <dataset> <sample> [options]")?,
    );
    let id = args.next().context("no sample")?;
    let (mut seed, mut every, mut obj, mut trace) = (1u64, 50u32, None::<PathBuf>, 0u32);
    let mut overrides = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--seed" => seed = args.next().context("--seed N")?.parse()?,
            "--every" => every = args.next().context("--every N")?.parse()?,
            "--obj" => obj = Some(args.next().context("--obj path")?.into()),
            "--trace" => trace = args.next().context("--trace FRAMES")?.parse()?,
            kv => overrides.push(kv.to_string()),
        }
    }
    let stage = DrapesStage::new(DrapesParams {
        backend: garmentgen_drape::Backend::Cpu,
        ..DrapesParams::default()
    })?;
    let plan = SamplePlan {
        id: id.clone(),
        inputs: vec![SampleRef {
            stage: "meshes".into(),
            sample: id.clone(),
        }],
        params: serde_json::json!({ "seed": sample_seed(seed, "drapes", &id) }),
    };
    let cancel = AtomicBool::new(false);
    let ctx = SampleContext::new(&root, &cancel);
    let mut loaded = stage.load(&plan, &ctx)?;
    let setup = &mut loaded.setup;
    for kv in &overrides {
        let (k, v) = kv.split_once('=').context("parameters as name=value")?;
        let p = &mut setup.sim;
        let value = || -> anyhow::Result<f32> { Ok(v.parse()?) };
        match k {
            "substeps" => p.substeps = v.parse()?,
            "iterations" => p.iterations = v.parse()?,
            "max_frames" => p.max_frames = v.parse()?,
            "self_collision" => p.self_collision = v.parse()?,
            "self_thickness" => p.self_thickness = value()?,
            "self_margin" => p.self_margin = value()?,
            "self_slack" => p.self_slack = value()?,
            "drag_margin" => p.drag_margin = value()?,
            "untangle_share" => p.untangle_share = value()?,
            "max_velocity" | "max_velocity_cm_s" => p.max_velocity_cm_s = value()?,
            "body_thickness" => p.body_thickness = value()?,
            "bend_ke" => p.bend_ke = value()?,
            "damping" => p.damping = value()?,
            "friction" => p.friction = value()?,
            _ => bail!("unknown solver parameter {k}"),
        }
    }
    println!(
        "{id}: {} vertices, {} faces, material {}, attachments {:?}",
        setup.scene.positions.len(),
        setup.scene.faces.len(),
        setup.material,
        setup.attachments
    );
    let setup = &loaded.setup;
    let mut solver = setup.solver();
    if trace > 0 {
        return trace_crossings(&mut solver, setup, trace);
    }
    let t = Instant::now();
    let (mut self_ms, mut body_ms) = (0.0, 0.0);
    let (outcome, _) = solver.run(|s| {
        self_ms += s.self_search_s as f64 * 1e3;
        body_ms += s.contact_search_s as f64 * 1e3;
        let f = s.frame;
        if f % every == 0 || f == 1 {
            println!(
                "  frame {f:5}  moving {:.3}  pt {:6} ee {:6} crossing {:5} dragged {:4} untangling {:4}  {:.1} s",
                s.moving_fraction,
                s.point_triangle,
                s.edge_edge,
                s.crossing_edges,
                s.dragged,
                s.untangling,
                t.elapsed().as_secs_f64()
            );
        }
        false
    });
    let (b, c) = solver.intersection_counts();
    println!(
        "  {outcome:?} after {} frames, {:.1} s (self search {:.1} s, body search {:.1} s): body {b}, self {c}",
        solver.frame,
        t.elapsed().as_secs_f64(),
        self_ms / 1e3,
        body_ms / 1e3
    );
    if let Some(path) = obj {
        let file = loaded.drape_file(&solver.x, &format!("redrape of {id}"))?;
        // the box mesh's format: out.obj becomes out.ply for a PLY box mesh
        let ext = Path::new(file.name).extension().unwrap_or_default();
        std::fs::write(path.with_extension(ext), file.bytes)?;
    }
    Ok(())
}

/// Steps `frames` frames and, for every garment edge that starts to cross a garment triangle,
/// says whether the frame before had a self contact between the two (or a contact of the edge's
/// vertices at all), and whether its vertices were next to an earlier crossing.
fn trace_crossings(
    solver: &mut garmentgen_sim::Solver,
    setup: &garmentgen_stage_drapes::DrapeSetup,
    frames: u32,
) -> anyhow::Result<()> {
    use garmentgen_sim::BodyBvh;
    use std::collections::HashSet;
    let faces = setup.scene.faces.clone();
    let springs: Vec<(u32, u32)> = setup
        .scene
        .rest_lengths
        .iter()
        .map(|r| (r.0, r.1))
        .collect();
    let mut adjacency = vec![Vec::new(); solver.x.len()];
    for &(i, j) in &springs {
        adjacency[i as usize].push(j);
        adjacency[j as usize].push(i);
    }
    let crossings = |x: &[[f32; 3]]| -> HashSet<(u32, u32, u32)> {
        let cloth = BodyBvh::new(x.to_vec(), faces.clone(), |_| true);
        springs
            .iter()
            .flat_map(|&(i, j)| {
                cloth
                    .crossed_faces(x[i as usize], x[j as usize], [i, j])
                    .into_iter()
                    .map(move |f| (i, j, f))
            })
            .collect()
    };
    let mut before = crossings(&solver.x);
    for _ in 0..frames {
        // the contacts this frame runs with are searched at its start: step, then compare
        let x0 = solver.x.clone();
        let s = solver.step_frame();
        let c = solver.self_contacts();
        let records =
            |i: u32| &c.records[c.offsets[i as usize] as usize..c.offsets[i as usize + 1] as usize];
        let now = crossings(&solver.x);
        let tangled: HashSet<u32> = before.iter().flat_map(|&(i, j, _)| [i, j]).collect();
        let (mut fresh, mut linked, mut had_any, mut near_tangle, mut moved) = (0, 0, 0, 0, 0.0f32);
        for &(i, j, f) in now.difference(&before) {
            fresh += 1;
            let fv = faces[f as usize];
            let mut touch = false;
            for &p in &[i, j] {
                touch |= records(p)
                    .iter()
                    .any(|r| fv.contains(&r.a) || fv.contains(&r.b) || fv.contains(&r.c));
            }
            for &q in &fv {
                touch |= records(q)
                    .iter()
                    .any(|r| [r.a, r.b, r.c].iter().any(|v| *v == i || *v == j));
            }
            linked += touch as u32;
            had_any += (!records(i).is_empty() || !records(j).is_empty()) as u32;
            let near = [i, j].iter().chain(fv.iter()).any(|&v| {
                tangled.contains(&v) || adjacency[v as usize].iter().any(|u| tangled.contains(u))
            });
            near_tangle += near as u32;
            for &v in [i, j].iter().chain(fv.iter()) {
                let d = solver.x[v as usize];
                let e = x0[v as usize];
                moved = moved.max(
                    ((d[0] - e[0]).powi(2) + (d[1] - e[1]).powi(2) + (d[2] - e[2]).powi(2)).sqrt(),
                );
            }
        }
        if fresh > 0 || s.frame.is_multiple_of(20) {
            println!(
                "  frame {:4}: crossing {:5} (+{fresh}, -{}); new ones: with a contact between them {linked}, edge with any contact {had_any}, next to a crossing {near_tangle}; largest move {moved:.2} cm; pt {} ee {}",
                s.frame,
                now.len(),
                before.difference(&now).count(),
                s.point_triangle,
                s.edge_edge
            );
        }
        before = now;
    }
    Ok(())
}
