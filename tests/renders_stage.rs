//! A small pipeline end to end, bodies to renders (two sampled designs, each on the mean body
//! and on its random body), on whatever wgpu adapter there is (lavapipe in CI): every drape
//! gets its images, the images show the garment in front of the body, and `stats` counts what
//! the files say.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::{Pipeline, RunOptions};
use garmentgen_core::table::{read_parquet, str_column};
use garmentgen_mesh::obj::read_obj_file;
use garmentgen_render::camera::{Camera, Side};
use garmentgen_render::gpu::Image;
use garmentgen_render::PANEL_PALETTE;
use polars::prelude::ChunkAgg;
use std::path::Path;
use std::time::Duration;

mod common;

/// Data points qc accepted, from qc.parquet.
fn accepted_count(root: &std::path::Path) -> usize {
    let qc = read_parquet(&root.join("qc/qc.parquet")).unwrap();
    qc.column("accepted")
        .unwrap()
        .bool()
        .unwrap()
        .sum()
        .unwrap() as usize
}

#[test]
fn a_small_dataset_is_rendered_front_and_back() {
    let tmp = tempfile::tempdir().unwrap();
    // GARMENTGEN_KEEP=DIR keeps the dataset there, to look at
    let dir = std::env::var_os("GARMENTGEN_KEEP")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| tmp.path().to_path_buf());
    std::fs::create_dir_all(&dir).unwrap();
    // 25 frames do not settle a drape: qc here accepts what is not static, and the
    // intersections of an unsettled drape
    let p = small_pipeline(
        &dir,
        "require_static = false\nmax_body_intersections = 100000\nmax_self_intersections = 100000\nmax_slide_cm = inf",
    );
    let opts = RunOptions {
        jobs: 2,
        sample_timeout: Duration::from_secs(600),
        ..RunOptions::for_targets(&["garmentcodedata"])
    };
    let s = p.run(&opts).unwrap();
    let get = |stage: &str| s.iter().find(|x| x.stage == stage).unwrap();
    let drapes = get("drapes").done;
    assert!(drapes >= 2, "{drapes} drapes");
    // every drape has a verdict and images (rejected ones too, by default)
    assert_eq!(get("qc").done, get("meshes").done + get("meshes").failed);
    assert_eq!((get("renders").done, get("renders").failed), (drapes, 0));

    check_images(&p, drapes);
    let accepted = check_stats_and_report(&p, &dir, drapes);
    // the permissive qc accepts every drape
    assert_eq!(accepted, drapes);
    let folders = check_the_garmentcodedata_layout(&p, accepted);
    // a stricter qc rejects the unsettled drapes: they leave the index and its folders
    let p = small_pipeline(&dir, "require_static = true");
    p.run(&opts).unwrap();
    check_the_index_follows_qc(&p, &folders);
}

/// The pipeline of a pipeline.toml in `dir`: two sampled designs, 25 frames of drape, 240-pixel
/// renders, and these lines in `[stages.qc]`.
fn small_pipeline(dir: &Path, qc: &str) -> Pipeline {
    std::fs::write(
        dir.join("pipeline.toml"),
        format!(
            "[dataset]\nsize = 2\nseed = 11\nout = \"ds\"\n\
             [stages.drapes]\nmax_frames = 25\nmaterials = [\"mid_bending\"]\nbackend = \"cpu\"\n\
             [stages.qc]\n{qc}\n[stages.renders]\nwidth = 240\nheight = 240\n"
        ),
    )
    .unwrap();
    build_pipeline(
        &load_config(Some(&dir.join("pipeline.toml"))).unwrap(),
        None,
    )
    .unwrap()
}

/// Every drape's two images: the size asked, a figure on a transparent background, the garment
/// in front of the body.
fn check_images(p: &Pipeline, drapes: usize) {
    let df = read_parquet(&p.root.join("renders/renders.parquet")).unwrap();
    assert_eq!(df.height(), drapes);
    let ids = str_column(&df, "sample_id").unwrap();
    let images = str_column(&df, "images").unwrap();
    let share = df
        .column("garment_share_front")
        .unwrap()
        .f64()
        .unwrap()
        .clone();
    for (i, id) in ids.iter().enumerate() {
        let id = id.as_deref().unwrap();
        let files: Vec<&str> = images[i].as_deref().unwrap().split(',').collect();
        assert_eq!(files.len(), 2, "{id}: {files:?}");
        let s = share.get(i).unwrap();
        assert!(
            s > 0.005 && s < 0.6,
            "{id}: garment covers {s} of the front image"
        );
        for f in &files {
            let img = Image::from_png(&std::fs::read(p.root.join(f)).unwrap()).unwrap();
            assert_eq!((img.width, img.height), (240, 240));
            // non-empty, not full: a figure on a transparent background
            let covered = img.covered() as f64 / (240.0 * 240.0);
            assert!(covered > 0.03 && covered < 0.6, "{f}: {covered}");
        }
        // the garment is in front of the body: where the garment's vertices nearest to the
        // front camera land, the image mostly shows panel colours, not the grey body (a hand
        // may cover a cuff)
        let drape = read_obj_file(&p.root.join(format!("drapes/{id}/drape.obj"))).unwrap();
        let cam = Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, Side::Front);
        let front = Image::from_png(&std::fs::read(p.root.join(files[0])).unwrap()).unwrap();
        let mut near: Vec<[f32; 3]> = drape
            .positions
            .iter()
            .map(|v| v.map(|x| x as f32 / 100.0))
            .collect();
        let dist = |v: &[f32; 3]| (0..3).map(|k| (v[k] - cam.eye[k]).powi(2)).sum::<f32>();
        near.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        near.truncate(near.len() / 20);
        let coloured = near
            .iter()
            .filter(|v| {
                let q = cam.project(**v, 240, 240).unwrap();
                let px = front.pixel(q[0].clamp(0.0, 239.0) as u32, q[1].clamp(0.0, 239.0) as u32);
                let spread = px[..3].iter().max().unwrap() - px[..3].iter().min().unwrap();
                px[3] > 200 && spread > 12
            })
            .count();
        assert!(
            coloured * 2 > near.len(),
            "{id}: {coloured} of the {} garment vertices nearest the camera show a panel colour",
            near.len()
        );
    }
    assert!(PANEL_PALETTE.len() >= 8);
}

/// `stats` counts what the files say, and its report page's thumbnails and charts decode in a
/// browser; returns the data points qc accepted.
fn check_stats_and_report(p: &Pipeline, dir: &Path, drapes: usize) -> usize {
    // stats counts what the files say
    let tables = garmentgen::stats::dataset_stats(p).unwrap();
    let t = tables
        .iter()
        .find(|t| t.title.starts_with("renders:"))
        .expect("a renders table");
    let rendered: u64 =
        t.df.column("rendered")
            .unwrap()
            .u64()
            .unwrap()
            .sum()
            .unwrap();
    assert_eq!(rendered as usize, drapes);
    let accepted = accepted_count(&p.root);
    let page = garmentgen::stats::html_report(p, &tables).unwrap();
    assert_eq!(
        page.matches("<figure").count(),
        accepted.min(garmentgen::stats::THUMBNAILS)
    );
    // the thumbnails decode in a browser, with the charts
    let html = dir.join("report.html");
    std::fs::write(&html, &page).unwrap();
    let (decoded, images) = common::headless_images_loaded(&html);
    assert_eq!(decoded, images);
    assert!(
        images >= accepted.min(garmentgen::stats::THUMBNAILS) + 2,
        "{images} images"
    );

    accepted
}

/// The dataset index: every accepted data point in GarmentCodeData's layout, with its files;
/// returns the index's folders.
fn check_the_garmentcodedata_layout(p: &Pipeline, accepted: usize) -> Vec<Option<String>> {
    let index = read_parquet(&p.root.join("garmentcodedata/index.parquet")).unwrap();
    assert_eq!(index.height(), accepted);
    let folders = str_column(&index, "folder").unwrap();
    let names = str_column(&index, "name").unwrap();
    for (folder, name) in folders.iter().zip(&names) {
        let (folder, name) = (folder.as_deref().unwrap(), name.as_deref().unwrap());
        assert!(
            folder.starts_with("garmentcodedata/default_body/")
                || folder.starts_with("garmentcodedata/random_body/"),
            "{folder}"
        );
        let f = |suffix: &str| p.root.join(folder).join(format!("{name}_{suffix}"));
        for suffix in [
            "specification.json",
            "pattern.png",
            "boxmesh.obj",
            "sim.obj",
            "render_front.png",
            "render_back.png",
            "texture.png",
            "design_params.yaml",
            "body_measurements.yaml",
            "vertex_labels.yaml",
        ] {
            assert!(f(suffix).is_file(), "{folder}: no {name}_{suffix}");
        }
        // the UV texture: islands in colour with black borders on a transparent background
        let tex = Image::from_png(&std::fs::read(f("texture.png")).unwrap()).unwrap();
        let share = tex.covered() as f64 / (tex.width as f64 * tex.height as f64);
        assert!(
            tex.width >= 100 && share > 0.05 && share < 0.95,
            "{folder}: texture {}px, {share}",
            tex.width
        );
        assert!(
            tex.rgba.chunks(4).any(|p| p == [0, 0, 0, 255]),
            "{folder}: no island border"
        );
        assert!(
            tex.rgba
                .chunks(4)
                .any(|p| p[3] == garmentgen_render::texture::FILL_ALPHA),
            "{folder}: no fill"
        );
        // one segmentation line per vertex of the draped mesh
        let sim = read_obj_file(&f("sim.obj")).unwrap();
        let seg = std::fs::read_to_string(f("sim_segmentation.txt")).unwrap();
        assert_eq!(seg.lines().count(), sim.positions.len(), "{folder}");
        assert!(seg.lines().any(|l| l == "stitch") && seg.lines().any(|l| l != "stitch"));
        let spec: serde_json::Value =
            serde_json::from_slice(&std::fs::read(f("specification.json")).unwrap()).unwrap();
        assert!(spec["pattern"]["panels"]
            .as_object()
            .is_some_and(|p| !p.is_empty()));
        let body = std::fs::read_to_string(f("body_measurements.yaml")).unwrap();
        assert!(body.contains("body:") && body.contains("waist"));
        assert_eq!(
            body.contains("body_sample:"),
            folder.contains("random_body"),
            "{folder}"
        );
    }
    folders
}

/// The index lists what qc accepted, and only the folders of the data points it lists exist.
fn check_the_index_follows_qc(p: &Pipeline, folders: &[Option<String>]) {
    let accepted = accepted_count(&p.root);
    let index = read_parquet(&p.root.join("garmentcodedata/index.parquet")).unwrap();
    assert_eq!(index.height(), accepted);
    for folder in folders.iter().flatten() {
        let kept = str_column(&index, "folder")
            .unwrap()
            .iter()
            .any(|x| x.as_deref() == Some(folder.as_str()));
        assert_eq!(p.root.join(folder).exists(), kept, "{folder}");
    }
}
