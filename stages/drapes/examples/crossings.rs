//! Where a drape's intersections are: for each drape named, the garment edges that cross the
//! body (by the body part of the face they cross and by height) and the garment edges that cross
//! the garment (by the panels of the edge and of the face, and whether either lies on a seam).
//!
//! cargo run --release -p garmentgen-stage-drapes --example crossings -- <dataset> <sample>...

use anyhow::Context;
use garmentgen_core::table::read_parquet;
use garmentgen_mesh::mesh_file::read_mesh_file;
use garmentgen_sim::BodyBvh;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn strings(df: &polars::prelude::DataFrame, name: &str) -> anyhow::Result<Vec<String>> {
    let c = df.column(name)?.str()?.clone();
    Ok((0..c.len())
        .map(|i| c.get(i).unwrap_or("").to_string())
        .collect())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = PathBuf::from(
        args.first()
            .context("usage: crossings <dataset> <sample>...")?,
    );
    for id in &args[1..] {
        report(&root, id).with_context(|| id.clone())?;
    }
    Ok(())
}

/// `<stem>.ply` or `<stem>.obj` in `dir`, whichever there is.
fn mesh_file(dir: &Path, stem: &str) -> anyhow::Result<std::path::PathBuf> {
    ["ply", "obj"]
        .map(|ext| dir.join(format!("{stem}.{ext}")))
        .into_iter()
        .find(|p| p.exists())
        .with_context(|| format!("{}: no {stem}.ply or {stem}.obj", dir.display()))
}

fn report(root: &Path, id: &str) -> anyhow::Result<()> {
    let mesh_dir = root.join("meshes").join(id);
    let drape = read_mesh_file(&mesh_file(&root.join("drapes").join(id), "drape")?)?;
    let x: Vec<[f32; 3]> = drape
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32))
        .collect();
    let faces = drape.faces.clone();
    let verts = read_parquet(&mesh_dir.join("vertices.parquet"))?;
    let panel = strings(&verts, "panel")?;
    let on_seam = verts.column("on_seam")?.bool()?.clone();
    let seam: Vec<bool> = (0..verts.height())
        .map(|i| on_seam.get(i).unwrap_or(false))
        .collect();
    let edges = read_parquet(&mesh_dir.join("edges.parquet"))?;
    let (v0, v1) = (edges.column("v0")?.i64()?, edges.column("v1")?.i64()?);
    let springs: Vec<(u32, u32)> = (0..edges.height())
        .map(|i| (v0.get(i).unwrap() as u32, v1.get(i).unwrap() as u32))
        .collect();
    let info: serde_json::Value =
        serde_json::from_slice(&std::fs::read(mesh_dir.join("body.json"))?)?;
    let body = read_mesh_file(&root.join(info["obj"].as_str().unwrap()))?;
    let seg: BTreeMap<String, Vec<usize>> = serde_json::from_str(&std::fs::read_to_string(
        root.join(info["segmentation"].as_str().unwrap()),
    )?)?;
    let mut part = vec!["?".to_string(); body.positions.len()];
    for (k, ids) in &seg {
        for &i in ids {
            part[i] = k.clone();
        }
    }
    let bx: Vec<[f32; 3]> = body
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32 * 100.0))
        .collect();
    let body_bvh = BodyBvh::new(bx, body.faces.clone(), |_| true);
    let cloth = BodyBvh::new(x.clone(), faces.clone(), |_| true);
    let mut adjacency = vec![Vec::new(); x.len()];
    for &(i, j) in &springs {
        adjacency[i as usize].push(j);
        adjacency[j as usize].push(i);
    }
    // hops from vertex a to the nearest of `targets`, up to 8 (9: farther)
    let hops = |a: u32, targets: [u32; 3]| -> usize {
        let mut seen = std::collections::HashSet::from([a]);
        let mut ring = vec![a];
        for d in 0..=8 {
            if ring.iter().any(|v| targets.contains(v)) {
                return d;
            }
            let mut next = Vec::new();
            for &v in &ring {
                for &u in &adjacency[v as usize] {
                    if seen.insert(u) {
                        next.push(u);
                    }
                }
            }
            ring = next;
        }
        9
    };
    let mut self_hops: BTreeMap<usize, usize> = BTreeMap::new();
    let mut body_hits: BTreeMap<String, usize> = BTreeMap::new();
    let mut body_heights: BTreeMap<i32, usize> = BTreeMap::new();
    let mut self_hits: BTreeMap<String, usize> = BTreeMap::new();
    let mut self_heights: BTreeMap<i32, usize> = BTreeMap::new();
    let (mut nb, mut ns) = (0, 0);
    for &(i, j) in &springs {
        let (a, b) = (x[i as usize], x[j as usize]);
        let hb = body_bvh.crossed_faces(a, b, [u32::MAX; 2]);
        if let Some(&f) = hb.first() {
            nb += 1;
            let p = &part[body.faces[f as usize][0] as usize];
            *body_hits
                .entry(format!("{p} / {}", panel[i as usize]))
                .or_default() += 1;
            *body_heights
                .entry((a[1] / 10.0).floor() as i32 * 10)
                .or_default() += 1;
        }
        let hs = cloth.crossed_faces(a, b, [i, j]);
        if let Some(&f) = hs.first() {
            ns += 1;
            let fv = faces[f as usize];
            *self_hops.entry(hops(i, fv).min(hops(j, fv))).or_default() += 1;
            let fp = &panel[fv[0] as usize];
            let ep = &panel[i as usize];
            let es = seam[i as usize] || seam[j as usize];
            let fs = fv.iter().any(|&v| seam[v as usize]);
            let key = format!(
                "{} {ep}{} x {fp}{}",
                if ep == fp { "same " } else { "other" },
                if es { "(seam)" } else { "" },
                if fs { "(seam)" } else { "" }
            );
            *self_hits.entry(key).or_default() += 1;
            *self_heights
                .entry((a[1] / 10.0).floor() as i32 * 10)
                .or_default() += 1;
        }
    }
    println!("{id}: body {nb}, self {ns}");
    let top = |m: &BTreeMap<String, usize>| {
        let mut v: Vec<_> = m.iter().collect();
        v.sort_by(|a, b| b.1.cmp(a.1));
        v.into_iter()
            .take(12)
            .map(|(k, n)| format!("    {n:5} {k}"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    if nb > 0 {
        println!(
            "  body crossings (body part / garment panel):\n{}",
            top(&body_hits)
        );
        println!("  by height (cm): {body_heights:?}");
    }
    if ns > 0 {
        println!(
            "  self crossings (edge panel x face panel):\n{}",
            top(&self_hits)
        );
        println!("  by height (cm): {self_heights:?}");
        println!("  by hops from the edge to the face (9: more than 8): {self_hops:?}");
    }
    Ok(())
}
