//! `garmentgen export-obj`: the dataset's PLY meshes as the OBJ text the stages write with
//! `mesh_format = "obj"`, into a folder laid out as the dataset (`meshes/<id>/box_mesh.obj`,
//! `drapes/<id>/drape.obj`, `bodies/<id>/body.obj`), so that a script written for OBJ datasets
//! reads it by changing its root. The draped OBJ takes its box mesh's UVs and faces (as
//! GarmentCodeData's `_sim.obj`); positions keep 5 decimals (cm) for garments and 7 (m) for
//! bodies, as the stages' OBJs do. It reads the stage tables' paths (`mesh_path`, `drape_path`),
//! so it knows the stages' file names, nothing of how they were made.

use anyhow::{bail, Context};
use garmentgen_core::artifact::write_atomic;
use garmentgen_core::table::{read_stage_table, str_column};
use garmentgen_mesh::mesh_file::{read_mesh_file, read_textured_mesh_file};
use garmentgen_mesh::obj::{write_obj, write_obj_with_uvs};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// What one export wrote and what failed.
#[derive(Debug, Default)]
pub struct ExportSummary {
    /// OBJ files written, per kind: box meshes, drapes, bodies.
    pub box_meshes: usize,
    pub drapes: usize,
    pub bodies: usize,
    /// Meshes that were OBJ already (`mesh_format = "obj"`): not written again.
    pub already_obj: usize,
    /// Each sample that could not be exported, with why.
    pub failures: Vec<String>,
}

/// A stage table's (sample id, dataset-relative path) pairs of one column, for the `only`
/// samples when given; an absent table gives none.
fn paths(
    root: &Path,
    table: &str,
    column: &str,
    only: Option<&BTreeSet<String>>,
) -> anyhow::Result<Vec<(String, String)>> {
    let path = root.join(table);
    let Some(df) = read_stage_table(&path)? else {
        return Ok(Vec::new());
    };
    let ids = str_column(&df, "sample_id").with_context(|| path.display().to_string())?;
    let files = str_column(&df, column).with_context(|| path.display().to_string())?;
    Ok(ids
        .into_iter()
        .zip(files)
        .filter_map(|(id, file)| Some((id?, file?)))
        .filter(|(id, _)| only.is_none_or(|o| o.contains(id)))
        .collect())
}

fn is_ply(rel: &str) -> bool {
    rel.to_ascii_lowercase().ends_with(".ply")
}

/// `rel` (a `.ply` path relative to the dataset root) as an `.obj` path under `dest`.
fn obj_destination(dest: &Path, rel: &str) -> PathBuf {
    dest.join(rel).with_extension("obj")
}

/// Writes the OBJ of every PLY box mesh, drape and body of the dataset at `root` (only the
/// samples `only` names, when given: garment ids for meshes and drapes, body ids for bodies)
/// under `dest`. A sample that fails is recorded and the rest go on.
pub fn export_obj(
    root: &Path,
    dest: &Path,
    only: Option<&BTreeSet<String>>,
) -> anyhow::Result<ExportSummary> {
    let absolute = |p: &Path| std::path::absolute(p).with_context(|| p.display().to_string());
    let (root, dest) = (&absolute(root)?, &absolute(dest)?);
    // inside the dataset only under <dataset>/export: in a stage's folder the runner would meet
    // files it did not write
    if dest.starts_with(root) && !dest.starts_with(root.join("export")) {
        bail!(
            "--dest {}: inside the dataset {}; name a folder outside it, or under {}",
            dest.display(),
            root.display(),
            root.join("export").display()
        );
    }
    let mut s = ExportSummary::default();
    let box_meshes = paths(root, "meshes/meshes.parquet", "mesh_path", only)?;
    for (id, rel) in &box_meshes {
        if !is_ply(rel) {
            s.already_obj += 1;
            continue;
        }
        match export_box_mesh(root, dest, rel) {
            Ok(()) => s.box_meshes += 1,
            Err(e) => s.failures.push(format!("meshes/{id}: {e:#}")),
        }
    }
    let box_of: std::collections::HashMap<&str, &str> = box_meshes
        .iter()
        .map(|(id, rel)| (id.as_str(), rel.as_str()))
        .collect();
    for (id, rel) in paths(root, "drapes/drapes.parquet", "drape_path", only)? {
        if !is_ply(&rel) {
            s.already_obj += 1;
            continue;
        }
        let result = match box_of.get(id.as_str()) {
            Some(box_rel) => export_drape(root, dest, &rel, box_rel),
            None => Err(anyhow::anyhow!("no box mesh in meshes.parquet")),
        };
        match result {
            Ok(()) => s.drapes += 1,
            Err(e) => s.failures.push(format!("drapes/{id}: {e:#}")),
        }
    }
    for (id, rel) in paths(root, "bodies/bodies.parquet", "mesh_path", only)? {
        if !is_ply(&rel) {
            s.already_obj += 1;
            continue;
        }
        match export_body(root, dest, &rel) {
            Ok(()) => s.bodies += 1,
            Err(e) => s.failures.push(format!("bodies/{id}: {e:#}")),
        }
    }
    Ok(s)
}

fn header(root: &Path, rel: &str, what: &str) -> Vec<String> {
    vec![format!(
        "garmentgen export-obj of {} ({what})",
        root.join(rel).display()
    )]
}

fn export_box_mesh(root: &Path, dest: &Path, rel: &str) -> anyhow::Result<()> {
    let t = read_textured_mesh_file(&root.join(rel))?;
    let text = write_obj_with_uvs(
        &t.mesh.positions,
        &t.uvs,
        &t.mesh.faces,
        &t.face_uvs,
        &header(root, rel, "cm, y up"),
    );
    Ok(write_atomic(&obj_destination(dest, rel), text.as_bytes())?)
}

fn export_drape(root: &Path, dest: &Path, rel: &str, box_rel: &str) -> anyhow::Result<()> {
    let drape_path = root.join(rel);
    let drape = read_mesh_file(&drape_path)?;
    let box_mesh = read_textured_mesh_file(&root.join(box_rel))?;
    if drape.faces != box_mesh.mesh.faces {
        bail!(
            "{}: its faces are not its box mesh's ({box_rel})",
            drape_path.display()
        );
    }
    let text = write_obj_with_uvs(
        &drape.positions,
        &box_mesh.uvs,
        &drape.faces,
        &box_mesh.face_uvs,
        &header(root, rel, "cm, y up; the UVs of its box mesh"),
    );
    Ok(write_atomic(&obj_destination(dest, rel), text.as_bytes())?)
}

fn export_body(root: &Path, dest: &Path, rel: &str) -> anyhow::Result<()> {
    let mesh = read_mesh_file(&root.join(rel))?;
    let text = write_obj(&mesh, &header(root, rel, "metres, y up"));
    Ok(write_atomic(&obj_destination(dest, rel), text.as_bytes())?)
}
