//! A small pipeline end to end, bodies to renders (two sampled designs, each on the mean body
//! and on its random body), on whatever wgpu adapter there is (lavapipe in CI): every drape
//! gets its images, the images show the garment in front of the body, and `stats` counts what
//! the files say.

use garmentgen::config::load_config;
use garmentgen::registry::build_pipeline;
use garmentgen::runner::{Pipeline, RunOptions};
use garmentgen_core::table::{read_parquet, str_column};
use garmentgen_mesh::mesh_file::read_mesh_file;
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
    check_maps(&p, drapes);
    check_point_clouds(&p);
    let accepted = check_stats_and_report(&p, &dir, drapes);
    // the permissive qc accepts every drape
    assert_eq!(accepted, drapes);
    let folders = check_the_garmentcodedata_layout(&p, accepted);
    check_disk_use(&p, accepted);
    check_compact(&p, &opts);
    // a stricter qc rejects the unsettled drapes: they leave the index and its folders
    let p = small_pipeline(&dir, "require_static = true");
    p.run(&opts).unwrap();
    check_the_index_follows_qc(&p, &folders);
    check_the_browser_pages(&p);
    check_the_browse_bench(&p, &dir);
}

/// Every file under the dataset root but the runner's own, with its bytes.
fn dataset_files(root: &Path) -> std::collections::BTreeMap<std::path::PathBuf, Vec<u8>> {
    fn walk(dir: &Path, out: &mut std::collections::BTreeMap<std::path::PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                if path.file_name() != Some(std::ffi::OsStr::new(".garmentgen")) {
                    walk(&path, out);
                }
            } else {
                out.insert(path.clone(), std::fs::read(&path).unwrap());
            }
        }
    }
    let mut out = std::collections::BTreeMap::new();
    walk(root, &mut out);
    out
}

/// `compact` removes the box meshes, edge tables, clouds, the model's bodies and the layout's
/// links to them, freeing their bytes; the next `run` makes every one again byte for byte, links included,
/// without draping, rendering or judging again.
fn check_compact(p: &Pipeline, opts: &RunOptions) {
    use std::os::unix::fs::MetadataExt;
    let before = dataset_files(&p.root);
    let links_before = before
        .keys()
        .filter(|f| std::fs::metadata(f).unwrap().nlink() > 1)
        .count();
    let s = p.compact().unwrap();
    let after = dataset_files(&p.root);
    let gone: Vec<String> = before
        .keys()
        .filter(|f| !after.contains_key(*f))
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(gone.len(), s.files());
    // every box mesh and cloud goes
    let named = |m: &std::collections::BTreeMap<std::path::PathBuf, Vec<u8>>, n: &str| {
        m.keys()
            .filter(|f| f.file_name() == Some(std::ffi::OsStr::new(n)))
            .count()
    };
    assert!(named(&before, "box_mesh.ply") > 0 && named(&before, "points.ply") > 0);
    // (and, the bodies all sampled from the model, their meshes and segmentations)
    for n in ["box_mesh.ply", "edges.parquet", "points.ply", "body.ply"] {
        assert_eq!(named(&after, n), 0, "{n} left");
    }
    let rebuildable = [
        "box_mesh.ply",
        "edges.parquet",
        "points.ply",
        "scan.ply",
        "body.ply",
        "segmentation.json",
        "segmentation_ggg.json",
    ];
    assert!(
        gone.iter().all(|f| rebuildable.contains(&f.as_str())
            || f.ends_with("_boxmesh.ply")
            || f.ends_with("_points.ply")
            || f.ends_with("_scan.ply")),
        "{gone:?}"
    );
    let freed: u64 = before
        .iter()
        .filter(|(f, _)| !after.contains_key(*f))
        .map(|(f, b)| {
            // a layout link's bytes are its source's
            if f.to_string_lossy().contains("garmentcodedata") {
                0
            } else {
                b.len() as u64
            }
        })
        .sum();
    assert_eq!(s.bytes(), freed);
    let summary = p.run(opts).unwrap();
    let get = |stage: &str| summary.iter().find(|x| x.stage == stage).unwrap().done;
    assert!(get("bodies") > 0 && get("meshes") > 0 && get("points") > 0);
    assert_eq!(
        (
            get("measurements"),
            get("drapes"),
            get("qc"),
            get("renders")
        ),
        (0, 0, 0, 0)
    );
    let restored = dataset_files(&p.root);
    assert_eq!(restored.len(), before.len());
    for (f, bytes) in &before {
        assert!(
            restored.get(f) == Some(bytes),
            "{} is not as it was",
            f.display()
        );
    }
    let links_after = restored
        .keys()
        .filter(|f| std::fs::metadata(f).unwrap().nlink() > 1)
        .count();
    assert_eq!(links_after, links_before);
}

/// `bench browse`: datasets of whole copies of the small one hold exactly their copies (the
/// garments, the columns), and the page's filter leaves each copy's rejected garments.
fn check_the_browse_bench(p: &Pipeline, dir: &Path) {
    let qc = read_parquet(&p.root.join("qc/qc.parquet")).unwrap();
    let garments = qc.height();
    let rejected = qc
        .column("accepted")
        .unwrap()
        .bool()
        .unwrap()
        .iter()
        .filter(|a| *a == Some(false))
        .count();
    let config = dir.join("pipeline.toml");
    let out = dir.join("bench-browse");
    let rows = garmentgen::bench_browse::bench_browse(
        p,
        |root| build_pipeline(&load_config(Some(&config))?, Some(root)),
        &[garments, 3 * garments],
        &out,
        garmentgen::bench_browse::find_chromium(),
        "f.qc.accepted=false",
    )
    .unwrap();
    assert_eq!(
        rows.iter().map(|r| r.garments).collect::<Vec<_>>(),
        [garments, 3 * garments]
    );
    assert_eq!(rows[0].columns, rows[1].columns);
    for (r, copies) in rows.iter().zip([1, 3]) {
        let page = r
            .page
            .as_ref()
            .expect("headless Chromium (.ci/run installs it)");
        assert_eq!(
            (page.count, page.rows),
            (Some(copies * rejected), Some(copies * garments))
        );
        assert!(page.wall_s > 0.0 && page.blank_s > 0.0);
    }
    let table = garmentgen::bench_browse::report(&rows, "f.qc.accepted=false");
    assert_eq!(table.lines().filter(|l| l.starts_with("| ")).count(), 3);
}

/// `garmentgen browse`: the garment table's filters count what a polars query of the stage
/// tables counts, its thumbnails decode, a garment page shows its row's values and its images,
/// and a second run makes no thumbnail again.
fn check_the_browser_pages(p: &Pipeline) {
    let site = p.root.join("browse");
    let s = garmentgen::browse::write_site(p, &site).unwrap();
    let qc = read_parquet(&p.root.join("qc/qc.parquet")).unwrap();
    let drapes = read_parquet(&p.root.join("drapes/drapes.parquet")).unwrap();
    let renders = read_parquet(&p.root.join("renders/renders.parquet")).unwrap();
    let designs = read_parquet(&p.root.join("patterns/designs.parquet")).unwrap();
    let ids: Vec<String> = str_column(&qc, "sample_id")
        .unwrap()
        .into_iter()
        .map(Option::unwrap)
        .collect();
    assert_eq!(s.garments, ids.len(), "every garment with a verdict");
    let rendered = renders
        .column("rendered")
        .unwrap()
        .bool()
        .unwrap()
        .sum()
        .unwrap() as usize;
    assert_eq!((s.thumbnails_made, s.thumbnails_kept), (rendered, 0));
    let again = garmentgen::browse::write_site(p, &site).unwrap();
    assert_eq!(
        (again.thumbnails_made, again.thumbnails_kept),
        (0, rendered)
    );

    // the filters against independent counts
    let accepted: Vec<bool> = qc
        .column("accepted")
        .unwrap()
        .bool()
        .unwrap()
        .iter()
        .map(Option::unwrap)
        .collect();
    let types: std::collections::HashMap<String, String> = str_column(&designs, "sample_id")
        .unwrap()
        .into_iter()
        .zip(str_column(&designs, "garment_type").unwrap())
        .map(|(d, t)| (d.unwrap(), t.unwrap()))
        .collect();
    let a_type = types.values().next().unwrap().clone();
    let frames: Vec<i64> = drapes
        .column("frames")
        .unwrap()
        .i64()
        .unwrap()
        .iter()
        .map(Option::unwrap)
        .collect();
    let mut sorted = frames.clone();
    sorted.sort();
    let median = sorted[sorted.len() / 2];
    let type_of = |id: &str| types.get(id.rsplit_once('_').unwrap().0).cloned();
    let cases: Vec<(String, usize)> = vec![
        (String::new(), ids.len()),
        (
            "f.body=mean".into(),
            ids.iter().filter(|i| i.ends_with("_mean")).count(),
        ),
        (
            "f.qc.accepted=false".into(),
            accepted.iter().filter(|a| !**a).count(),
        ),
        (
            format!("f.patterns.garment_type={a_type}&f.body=random"),
            ids.iter()
                .filter(|i| {
                    i.ends_with("_random") && type_of(i).as_deref() == Some(a_type.as_str())
                })
                .count(),
        ),
        (
            format!("min.drapes.frames={median}"),
            frames.iter().filter(|f| **f >= median).count(),
        ),
        (
            format!("max.drapes.frames={median}&f.qc.accepted=true"),
            str_column(&drapes, "sample_id")
                .unwrap()
                .iter()
                .zip(&frames)
                .filter(|(id, f)| {
                    let i = ids.iter().position(|x| Some(x) == id.as_ref()).unwrap();
                    **f <= median && accepted[i]
                })
                .count(),
        ),
    ];
    let index = site.join("index.html");
    for (hash, expected) in &cases {
        let dom = common::headless_dom(&format!("file://{}#{hash}", index.display()));
        let attr = |name: &str| {
            common::dom_attr(&dom, name).unwrap_or_else(|| panic!("#{hash}: no {name}: {dom}"))
        };
        assert_eq!(attr("data-ready"), "1", "#{hash}");
        assert!(
            common::dom_attr(&dom, "data-error").is_none(),
            "#{hash}: {dom}"
        );
        assert_eq!(attr("data-count"), expected.to_string(), "#{hash}");
        assert_eq!(attr("data-rows"), ids.len().to_string());
        if hash.is_empty() {
            // the charts of stats --plot: garments by type, accepted share by type, drape time
            // and frames, body measurements (rejections only where there are some)
            let charts: usize = attr("data-charts").parse().unwrap();
            assert!(charts >= 6, "{charts} charts");
            // every rendered garment's thumbnail (one page: fewer than 100 garments) decodes
            assert_eq!(attr("data-images"), attr("data-images-loaded"));
            let images: usize = attr("data-images").parse().unwrap();
            assert!(
                images >= rendered,
                "{images} images for {rendered} rendered garments"
            );
        }
    }

    // a garment page: its row's values, its renders and pattern, its other body
    let id = &str_column(&drapes, "sample_id").unwrap()[0]
        .clone()
        .unwrap();
    let at = ids.iter().position(|x| x == id).unwrap();
    let page = site.join("garment.html");
    let dom = common::headless_dom(&format!("file://{}#{id}", page.display()));
    assert_eq!(
        common::dom_attr(&dom, "data-ready").as_deref(),
        Some("1"),
        "{dom}"
    );
    assert!(common::dom_attr(&dom, "data-error").is_none(), "{dom}");
    let row = str_column(&drapes, "sample_id")
        .unwrap()
        .iter()
        .position(|x| x.as_deref() == Some(id.as_str()))
        .unwrap();
    for (col, v) in [
        ("drapes.frames", frames[row].to_string()),
        ("qc.accepted", accepted[at].to_string()),
        ("sample_id", id.clone()),
    ] {
        assert!(
            dom.contains(&format!("data-col=\"{col}\">{v}<")),
            "{id}: {col} is not shown as {v}"
        );
    }
    let images: usize = common::dom_attr(&dom, "data-images")
        .unwrap()
        .parse()
        .unwrap();
    let decoded: usize = common::dom_attr(&dom, "data-images-loaded")
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(decoded, images, "every image of {id} decodes");
    assert!(
        images >= 3,
        "{id}: front, back and pattern; {images} images"
    );
    let other = if let Some(d) = id.strip_suffix("_mean") {
        format!("{d}_random")
    } else {
        format!("{}_mean", id.strip_suffix("_random").unwrap())
    };
    assert!(
        dom.contains(&format!(">{other}</a>")),
        "{id}: no link to {other}"
    );
    // a rejected garment's page names every failed check with the value it failed on
    let reasons = str_column(&qc, "reasons").unwrap();
    if let Some(r) = accepted.iter().position(|a| !a) {
        let dom = common::headless_dom(&format!("file://{}#{}", page.display(), ids[r]));
        assert!(dom.contains("id=\"failed-checks\""), "{}: {dom}", ids[r]);
        for reason in reasons[r].as_deref().unwrap().split(',') {
            assert!(
                dom.contains(&format!("<b>{reason}</b>: ")),
                "{}: {reason} not shown",
                ids[r]
            );
        }
    }
    let dom = common::headless_dom(&format!("file://{}#no_such_garment", page.display()));
    assert_eq!(
        common::dom_attr(&dom, "data-error").as_deref(),
        Some("no such garment")
    );
}

/// The points stage: a cloud of the asked size per accepted drape (none for a rejected one),
/// points on the drape's surface (within an edge of a drape vertex), unit normals, labels from
/// the vocabularies the file names.
fn check_point_clouds(p: &Pipeline) {
    let opts = RunOptions {
        jobs: 2,
        ..RunOptions::for_targets(&["points"])
    };
    p.run(&opts).unwrap();
    let t = read_parquet(&p.root.join("points/points.parquet")).unwrap();
    let qc = read_parquet(&p.root.join("qc/qc.parquet")).unwrap();
    let ids = str_column(&t, "sample_id").unwrap();
    let paths = str_column(&t, "cloud_path").unwrap();
    let accepted: std::collections::HashMap<String, bool> = str_column(&qc, "sample_id")
        .unwrap()
        .into_iter()
        .zip(qc.column("accepted").unwrap().bool().unwrap().iter())
        .map(|(i, a)| (i.unwrap(), a.unwrap()))
        .collect();
    let mut clouds = 0;
    for (id, path) in ids.iter().zip(&paths) {
        let id = id.as_deref().unwrap();
        let Some(path) = path else {
            assert!(!accepted[id], "{id}: accepted but no cloud");
            continue;
        };
        clouds += 1;
        let bytes = std::fs::read(p.root.join(path)).unwrap();
        let cloud = garmentgen_mesh::ply::read_point_cloud(&bytes).unwrap();
        assert_eq!(cloud.positions.len(), 300, "{id}");
        let drape = read_mesh_file(&p.root.join(format!("drapes/{id}/drape.ply"))).unwrap();
        let longest = longest_edge(&drape);
        for x in &cloud.positions {
            let x = x.map(f64::from);
            let nearest = nearest_vertex(&drape, x);
            assert!(
                nearest <= longest,
                "{id}: a point {nearest} cm from the drape"
            );
        }
        let normals = cloud.normals.as_ref().unwrap();
        let unit = |n: &[f32; 3]| ((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs();
        assert!(normals.iter().all(|n| unit(n) < 1e-4), "{id}: normals");
        let (panels, parts) = (
            vocabulary(&cloud, "panels "),
            vocabulary(&cloud, "body_parts "),
        );
        for (name, values) in &cloud.labels {
            let n = if name == "panel" { panels } else { parts };
            assert!(values.iter().all(|&v| (0..n).contains(&v)), "{id}: {name}");
        }
    }
    assert_eq!(clouds, accepted.values().filter(|a| **a).count());
    check_scans(p, &t, &accepted);
}

/// The scan-like clouds: one per accepted drape, as many points as the table says, each in
/// front of the camera that saw it (the PLY's `camera` comments) and near the drape (within an
/// edge and five standard deviations of the depth noise), labels from their vocabularies, the
/// losses adding up.
fn check_scans(
    p: &Pipeline,
    t: &polars::prelude::DataFrame,
    accepted: &std::collections::HashMap<String, bool>,
) {
    let ids = str_column(t, "sample_id").unwrap();
    let paths = str_column(t, "scan_path").unwrap();
    let col = |name: &str| t.column(name).unwrap().i64().unwrap().clone();
    let (views, points, seen) = (col("scan_views"), col("scan_points"), col("scan_seen"));
    let lost = ["scan_lost_grazing", "scan_lost_dropout", "scan_lost_holes"].map(col);
    let mut scans = 0;
    for (i, (id, path)) in ids.iter().zip(&paths).enumerate() {
        let id = id.as_deref().unwrap();
        let Some(path) = path else {
            assert!(!accepted[id], "{id}: accepted but no scan");
            assert_eq!(views.get(i), Some(0));
            continue;
        };
        scans += 1;
        assert_eq!(views.get(i), Some(3), "{id}");
        let lost_sum: i64 = lost.iter().map(|c| c.get(i).unwrap()).sum();
        assert_eq!(
            seen.get(i).unwrap(),
            points.get(i).unwrap() + lost_sum,
            "{id}"
        );
        let cloud =
            garmentgen_mesh::ply::read_point_cloud(&std::fs::read(p.root.join(path)).unwrap())
                .unwrap();
        assert_eq!(cloud.positions.len() as i64, points.get(i).unwrap(), "{id}");
        assert!(
            cloud.positions.len() > 100,
            "{id}: {} points",
            cloud.positions.len()
        );
        let cameras: Vec<Vec<f64>> = cloud
            .comments
            .iter()
            .filter_map(|c| c.strip_prefix("camera "))
            .map(|c| c.split(' ').skip(1).map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(cameras.len(), 3, "{id}: {:?}", cloud.comments);
        let drape = read_mesh_file(&p.root.join(format!("drapes/{id}/drape.ply"))).unwrap();
        let longest = longest_edge(&drape);
        let view = &cloud.labels.iter().find(|(n, _)| n == "view").unwrap().1;
        for (k, x) in cloud.positions.iter().enumerate() {
            let x = x.map(f64::from);
            let c = &cameras[view[k] as usize];
            let (eye, forward) = ([c[0], c[1], c[2]], [c[3], c[4], c[5]]);
            assert!(garmentgen_mesh::dot(garmentgen_mesh::sub(x, eye), forward) > 0.0);
            let nearest = nearest_vertex(&drape, x);
            assert!(
                nearest <= longest + 1.0,
                "{id}: a scan point {nearest} cm from the drape"
            );
        }
        let (panels, parts) = (
            vocabulary(&cloud, "panels "),
            vocabulary(&cloud, "body_parts "),
        );
        for (name, values) in &cloud.labels {
            let n = match name.as_str() {
                "panel" => panels,
                "body_part" => parts,
                _ => 3,
            };
            assert!(values.iter().all(|&v| (0..n).contains(&v)), "{id}: {name}");
        }
    }
    assert_eq!(scans, accepted.values().filter(|a| **a).count());
}

/// Where a point (m) lands by a view of cameras.json: OpenCV's K, R, t read from the file,
/// (column, row, depth).
fn project_by_json(cam: &serde_json::Value, v: [f64; 3]) -> (f64, f64, f64) {
    let m = |key: &str, i: usize, j: usize| cam[key][i][j].as_f64().unwrap();
    let x: [f64; 3] = std::array::from_fn(|i| {
        (0..3).map(|j| m("R", i, j) * v[j]).sum::<f64>() + cam["t"][i].as_f64().unwrap()
    });
    (
        m("K", 0, 0) * x[0] / x[2] + m("K", 0, 2),
        m("K", 1, 1) * x[1] / x[2] + m("K", 1, 2),
        x[2],
    )
}

/// The most vertices of `drape` (cm) a view of cameras.json leaves out of its `size`-pixel
/// square image (or behind it), and the views that leave some out.
fn out_of_view_by_json(
    cams: &serde_json::Value,
    drape: &garmentgen_mesh::TriMesh,
    size: u32,
) -> (usize, Vec<&'static str>) {
    assert_eq!(cams["views"].as_object().unwrap().len(), VIEWS.len());
    let mut most = 0;
    let mut cut_sides = Vec::new();
    let inside = |q: f64| (-0.5..=size as f64 - 0.5).contains(&q);
    for side in VIEWS {
        let out = drape
            .positions
            .iter()
            .filter(|v| {
                let (col, row, depth) = project_by_json(&cams["views"][side], v.map(|x| x / 100.0));
                depth <= 0.0 || !(inside(col) && inside(row))
            })
            .count();
        if out > 0 {
            cut_sides.push(side);
        }
        most = most.max(out);
    }
    (most, cut_sides)
}

/// The longest edge of a mesh's faces.
fn longest_edge(m: &garmentgen_mesh::TriMesh) -> f64 {
    let dist = |a: [f64; 3], b: [f64; 3]| garmentgen_mesh::norm(garmentgen_mesh::sub(a, b));
    m.faces
        .iter()
        .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
        .map(|(a, b)| dist(m.positions[a as usize], m.positions[b as usize]))
        .fold(0.0, f64::max)
}

/// The distance from `x` to the nearest vertex of a mesh.
fn nearest_vertex(m: &garmentgen_mesh::TriMesh, x: [f64; 3]) -> f64 {
    m.positions
        .iter()
        .map(|v| garmentgen_mesh::norm(garmentgen_mesh::sub(x, *v)))
        .fold(f64::INFINITY, f64::min)
}

/// How many words a cloud's header comment starting with `key` lists (a label vocabulary).
fn vocabulary(cloud: &garmentgen_mesh::ply::PointCloud, key: &str) -> i32 {
    let words = cloud.comments.iter().find_map(|c| c.strip_prefix(key));
    words.unwrap().split(' ').count() as i32
}

/// The pipeline of a pipeline.toml in `dir`: two sampled designs, 25 frames of drape, 240-pixel
/// renders, and these lines in `[stages.qc]`.
fn small_pipeline(dir: &Path, qc: &str) -> Pipeline {
    std::fs::write(
        dir.join("pipeline.toml"),
        format!(
            "[dataset]\nsize = 2\nseed = 11\nout = \"ds\"\n\
             [stages.drapes]\nmax_frames = 25\nmaterials = [\"mid_bending\"]\nbackend = \"cpu\"\n\
             [stages.qc]\n{qc}\n[stages.renders]\nwidth = 240\nheight = 240\n\
             maps = [\"rgb\", \"depth\", \"normals\", \"segmentation\"]\n\
             ring_views = 2\nrandom_views = 1\n\
             [stages.points]\npoints = 300\nscan_views = 3\nscan_resolution = 64\n"
        ),
    )
    .unwrap();
    build_pipeline(
        &load_config(Some(&dir.join("pipeline.toml"))).unwrap(),
        None,
    )
    .unwrap()
}

/// The views of the small pipeline's renders: the sides, `ring_views = 2`, `random_views = 1`.
const VIEWS: [&str; 5] = ["front", "back", "ring_00", "ring_01", "random_00"];

/// Every drape's images: the size asked, a figure on a transparent background, the garment
/// in front of the body.
fn check_images(p: &Pipeline, drapes: usize) {
    let df = read_parquet(&p.root.join("renders/renders.parquet")).unwrap();
    assert_eq!(df.height(), drapes);
    let ids = str_column(&df, "sample_id").unwrap();
    let images = str_column(&df, "images").unwrap();
    let out_of_view = df
        .column("garment_out_of_view")
        .unwrap()
        .i64()
        .unwrap()
        .clone();
    let out_of_view_sides = str_column(&df, "garment_out_of_view_sides").unwrap();
    let on_border = df
        .column("garment_touches_border")
        .unwrap()
        .bool()
        .unwrap()
        .clone();
    let share = df
        .column("garment_share_front")
        .unwrap()
        .f64()
        .unwrap()
        .clone();
    for (i, id) in ids.iter().enumerate() {
        let id = id.as_deref().unwrap();
        let files: Vec<&str> = images[i].as_deref().unwrap().split(',').collect();
        // front, back, the ring's two and one random view
        assert_eq!(files.len(), VIEWS.len(), "{id}: {files:?}");
        for (f, view) in files.iter().zip(VIEWS) {
            assert!(f.ends_with(&format!("render_{view}.png")), "{f}");
        }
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
        // front camera land by cameras.json's K, R, t, the image mostly shows panel colours,
        // not the grey body (a hand may cover a cuff)
        let drape = read_mesh_file(&p.root.join(format!("drapes/{id}/drape.ply"))).unwrap();
        let cams: serde_json::Value = serde_json::from_slice(
            &std::fs::read(p.root.join(format!("renders/{id}/cameras.json"))).unwrap(),
        )
        .unwrap();
        assert_eq!(
            (cams["width"].as_u64(), cams["height"].as_u64()),
            (Some(240), Some(240))
        );
        let cam = &cams["views"]["front"];
        assert_eq!(cam["image"], "render_front.png");
        let eye: [f64; 3] = std::array::from_fn(|k| cam["eye"][k].as_f64().unwrap());
        let front = Image::from_png(&std::fs::read(p.root.join(files[0])).unwrap()).unwrap();
        // drapes in cm, cameras in m
        let mut near: Vec<[f64; 3]> = drape
            .positions
            .iter()
            .map(|v| v.map(|x| x / 100.0))
            .collect();
        let dist = |v: &[f64; 3]| (0..3).map(|k| (v[k] - eye[k]).powi(2)).sum::<f64>();
        near.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        near.truncate(near.len() / 20);
        let coloured = near
            .iter()
            .filter(|v| {
                let (col, row, depth) = project_by_json(cam, **v);
                assert!(depth > 0.0, "{id}: a vertex behind the camera");
                let px = front.pixel(
                    col.round().clamp(0.0, 239.0) as u32,
                    row.round().clamp(0.0, 239.0) as u32,
                );
                let spread = px[..3].iter().max().unwrap() - px[..3].iter().min().unwrap();
                px[3] > 200 && spread > 12
            })
            .count();
        // the vertices out of view, counted by cameras.json's K, R, t in every view
        let (most, cut_sides) = out_of_view_by_json(&cams, &drape, 240);
        let recorded = out_of_view.get(i).unwrap() as usize;
        assert!(
            recorded.abs_diff(most) <= 2,
            "{id}: {recorded} out of view, counted {most}"
        );
        // the default cameras frame the body and the garment
        assert_eq!(most, 0, "{id}: {most} garment vertices out of view");
        // nor does any garment vertex reach a border pixel's centre (OpenCV's pixel 0 or the
        // last) in any view, counted by cameras.json
        let reaches = VIEWS.iter().any(|view| {
            drape.positions.iter().any(|v| {
                let (col, row, z) = project_by_json(&cams["views"][view], v.map(|x| x / 100.0));
                z <= 0.0 || col <= 0.0 || row <= 0.0 || col >= 239.0 || row >= 239.0
            })
        });
        assert_eq!(on_border.get(i), Some(reaches), "{id}");
        if recorded.abs_diff(most) == 0 {
            assert_eq!(
                out_of_view_sides[i].as_deref(),
                Some(cut_sides.join(",").as_str())
            );
        }
        assert!(
            coloured * 2 > near.len(),
            "{id}: {coloured} of the {} garment vertices nearest the camera show a panel colour",
            near.len()
        );
    }
    assert!(PANEL_PALETTE.len() >= 8);
}

/// A PNG's size, colour type, bit depth and samples.
fn decode_png(path: &Path) -> (u32, u32, png::ColorType, png::BitDepth, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap();
    let mut r = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    (
        info.width,
        info.height,
        info.color_type,
        info.bit_depth,
        buf,
    )
}

/// Every drape's depth, normal, segmentation and mask maps: listed in renders.parquet and
/// cameras.json, in their documented encodings, one consistent with another, and with the
/// garment where cameras.json's K, R, t put its vertices: the garment vertices nearest the
/// front camera land on a pixel of one of their own faces' panels (or next to one: the vertex
/// is a corner of the surface there) at their own depth within a centimetre, for most of them.
fn check_maps(p: &Pipeline, drapes: usize) {
    let df = read_parquet(&p.root.join("renders/renders.parquet")).unwrap();
    assert_eq!(df.height(), drapes);
    let ids = str_column(&df, "sample_id").unwrap();
    let maps = str_column(&df, "maps").unwrap();
    let times = df.column("maps_time_s").unwrap().f64().unwrap().clone();
    for (i, id) in ids.iter().enumerate() {
        let id = id.as_deref().unwrap();
        let listed: Vec<&str> = maps[i].as_deref().unwrap().split(',').collect();
        assert_eq!(listed.len(), 4 * VIEWS.len(), "{id}: {listed:?}");
        assert!(times.get(i).unwrap() > 0.0);
        let dir = p.root.join(format!("renders/{id}"));
        let cams: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("cameras.json")).unwrap()).unwrap();
        let legend: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("segmentation_labels.json")).unwrap())
                .unwrap();
        let cam = &cams["views"]["front"];
        for (kind, file) in [
            ("depth", "depth_front.png"),
            ("normals", "normals_front.png"),
            ("segmentation", "segmentation_front.png"),
            ("mask", "mask_front.png"),
        ] {
            assert_eq!(cam[kind], file, "{id}");
            assert!(listed.contains(&format!("renders/{id}/{file}").as_str()));
        }
        let (w, h, ct, bd, depth) = decode_png(&dir.join("depth_front.png"));
        assert_eq!(
            (w, h, ct, bd),
            (240, 240, png::ColorType::Grayscale, png::BitDepth::Sixteen)
        );
        let (_, _, ct, bd, labels) = decode_png(&dir.join("segmentation_front.png"));
        assert_eq!(
            (ct, bd),
            (png::ColorType::Grayscale, png::BitDepth::Sixteen)
        );
        let (_, _, ct, _, normals) = decode_png(&dir.join("normals_front.png"));
        assert_eq!(ct, png::ColorType::Rgba);
        let (_, _, ct, bd, mask) = decode_png(&dir.join("mask_front.png"));
        assert_eq!((ct, bd), (png::ColorType::Grayscale, png::BitDepth::Eight));
        let px = |col: i64, row: i64| (row.clamp(0, 239) * 240 + col.clamp(0, 239)) as usize;
        let depth_mm = |i: usize| u16::from_be_bytes([depth[2 * i], depth[2 * i + 1]]);
        let label = |i: usize| u16::from_be_bytes([labels[2 * i], labels[2 * i + 1]]) as u64;
        // the maps agree with one another pixel by pixel
        let (mut garment, mut body) = (0, 0);
        for k in 0..(240 * 240) as usize {
            let l = label(k);
            let class = match l {
                0 => 0,
                l if l >= 1000 => 1,
                _ => 2,
            };
            assert_eq!(mask[k], class, "{id}: mask at {k}");
            assert_eq!(depth_mm(k) == 0, l == 0, "{id}: depth at {k}");
            assert_eq!(normals[4 * k + 3] == 0, l == 0, "{id}: normal at {k}");
            if l != 0 {
                let n: Vec<f64> = (0..3)
                    .map(|c| normals[4 * k + c] as f64 / 127.5 - 1.0)
                    .collect();
                let len = n.iter().map(|c| c * c).sum::<f64>().sqrt();
                assert!((len - 1.0).abs() < 0.02, "{id}: normal of length {len}");
            }
            garment += (class == 2) as usize;
            body += (class == 1) as usize;
        }
        assert!(
            garment > 500 && body > 500,
            "{id}: {garment} garment, {body} body pixels"
        );
        // the legend names every label seen; body parts from GarmentCode's segmentation
        let named = |l: u64| {
            legend["panels"]
                .as_object()
                .unwrap()
                .values()
                .chain(legend["body_parts"].as_object().unwrap().values())
                .any(|v| v.as_u64() == Some(l))
        };
        assert!(
            (0..(240 * 240) as usize).all(|k| label(k) == 0 || named(label(k))),
            "{id}"
        );
        assert!(
            legend["body_parts"].as_object().unwrap().len() > 3,
            "{id}: {legend}"
        );
        // the vertices nearest the camera land on their own panels at their own depth
        let drape = read_mesh_file(&p.root.join(format!("drapes/{id}/drape.ply"))).unwrap();
        let faces_df = read_parquet(&p.root.join(format!("meshes/{id}/faces.parquet"))).unwrap();
        let face_panels = str_column(&faces_df, "panel").unwrap();
        let mut vertex_labels: Vec<Vec<u64>> = vec![Vec::new(); drape.positions.len()];
        for (f, face) in drape.faces.iter().enumerate() {
            let l = legend["panels"][face_panels[f].as_deref().unwrap()]
                .as_u64()
                .unwrap();
            for &v in face {
                vertex_labels[v as usize].push(l);
            }
        }
        let eye: [f64; 3] = std::array::from_fn(|k| cam["eye"][k].as_f64().unwrap());
        let dist = |v: &[f64; 3]| (0..3).map(|k| (v[k] / 100.0 - eye[k]).powi(2)).sum::<f64>();
        let mut order: Vec<usize> = (0..drape.positions.len()).collect();
        order.sort_by(|&a, &b| dist(&drape.positions[a]).total_cmp(&dist(&drape.positions[b])));
        order.truncate(order.len() / 20);
        let on_own_panel = order
            .iter()
            .filter(|&&v| {
                let (col, row, z) = project_by_json(cam, drape.positions[v].map(|x| x / 100.0));
                let (c, r) = (col.round() as i64, row.round() as i64);
                (-1..=1).any(|dr| {
                    (-1..=1).any(|dc| {
                        let k = px(c + dc, r + dr);
                        vertex_labels[v].contains(&label(k))
                            && (depth_mm(k) as f64 / 1000.0 - z).abs() < 0.01
                    })
                })
            })
            .count();
        // every vertex the front view sees (the depth map's depth at its pixel within 3 mm of
        // its own) lands, by K, R, t, on a pixel of one of its own faces' panels: the pixel
        // containing its projection (within half a pixel of its centre)
        let (mut visible, mut on_panel) = (0usize, 0usize);
        for (v, x) in drape.positions.iter().enumerate() {
            let (col, row, z) = project_by_json(cam, x.map(|c| c / 100.0));
            let (c, r) = (col.round() as i64, row.round() as i64);
            if !(0..240).contains(&c) || !(0..240).contains(&r) {
                continue;
            }
            let k = px(c, r);
            if depth_mm(k) == 0 || (depth_mm(k) as f64 / 1000.0 - z).abs() > 0.003 {
                continue;
            }
            visible += 1;
            on_panel += vertex_labels[v].contains(&label(k)) as usize;
        }
        assert!(
            visible > 200 && on_panel * 100 >= visible * 99,
            "{id}: {on_panel} of the {visible} vertices the front view sees on their own panels"
        );
        assert!(
            on_own_panel * 10 > order.len() * 8,
            "{id}: {on_own_panel} of the {} vertices nearest the camera on their own panels",
            order.len()
        );
    }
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
    // the maps of the first accepted data points' front views: render, depth, normals,
    // labels, mask
    assert_eq!(
        page.matches("class=\"map\"").count(),
        5 * accepted.min(garmentgen::stats::MAP_ROWS)
    );
    // the thumbnails and maps decode in a browser, with the charts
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
    let ids = str_column(&index, "sample_id").unwrap();
    let linked = index.column("files_linked").unwrap().i64().unwrap().clone();
    let images = str_column(&index, "images").unwrap();
    let maps = str_column(&index, "maps").unwrap();
    for (i, (folder, name)) in folders.iter().zip(&names).enumerate() {
        let (folder, name) = (folder.as_deref().unwrap(), name.as_deref().unwrap());
        let id = ids[i].as_deref().unwrap();
        check_links(p, folder, name, id, linked.get(i).unwrap());
        // the index lists the data point's renders (every view) and maps (four per view), there
        let listed = |column: &[Option<String>]| -> Vec<String> {
            let list = column[i].as_deref().unwrap();
            list.split(',').map(str::to_string).collect()
        };
        let (images, maps) = (listed(&images), listed(&maps));
        assert_eq!(
            (images.len(), maps.len()),
            (VIEWS.len(), 4 * VIEWS.len()),
            "{folder}"
        );
        for f in images.iter().chain(&maps) {
            assert!(f.starts_with(&format!("{folder}/{name}_")), "{f}");
            assert!(p.root.join(f).is_file(), "{f}");
        }
        for view in VIEWS {
            assert!(images.contains(&format!("{folder}/{name}_render_{view}.png")));
            assert!(maps.contains(&format!("{folder}/{name}_depth_{view}.png")));
        }
        // and its cameras and clouds
        for (column, suffix) in [
            ("camera", "camera.json"),
            ("points", "points.ply"),
            ("scan", "scan.ply"),
        ] {
            let path = str_column(&index, column).unwrap()[i].clone().unwrap();
            assert_eq!(path, format!("{folder}/{name}_{suffix}"));
            assert!(p.root.join(&path).is_file(), "{path}");
        }
        assert!(
            folder.starts_with("garmentcodedata/default_body/")
                || folder.starts_with("garmentcodedata/random_body/"),
            "{folder}"
        );
        let f = |suffix: &str| p.root.join(folder).join(format!("{name}_{suffix}"));
        for suffix in [
            "specification.json",
            "pattern.png",
            "boxmesh.ply",
            "sim.ply",
            "render_front.png",
            "render_back.png",
            "texture.png",
            "design_params.yaml",
            "body_measurements.yaml",
            "vertex_labels.yaml",
            "points.ply",
            "scan.ply",
            "camera.json",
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
        let sim = read_mesh_file(&f("sim.ply")).unwrap();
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

/// The files GarmentCodeData's layout holds unchanged are hard links to the stages' own (one
/// dataset in one temporary folder: one file system), and `files_linked` counts them.
fn check_links(p: &Pipeline, folder: &str, name: &str, id: &str, files_linked: i64) {
    use std::os::unix::fs::MetadataExt;
    let inode = |path: &Path| {
        let m = std::fs::metadata(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        (m.dev(), m.ino())
    };
    let design = id.rsplit_once('_').unwrap().0;
    let sources = [
        (
            "specification.json",
            format!("meshes/{id}/specification.json"),
        ),
        ("boxmesh.ply", format!("meshes/{id}/box_mesh.ply")),
        ("sim.ply", format!("drapes/{id}/drape.ply")),
        ("render_front.png", format!("renders/{id}/render_front.png")),
        ("render_back.png", format!("renders/{id}/render_back.png")),
        (
            "design_params.yaml",
            format!("patterns/{design}/design_params.yaml"),
        ),
        ("camera.json", format!("renders/{id}/cameras.json")),
        (
            "render_ring_01.png",
            format!("renders/{id}/render_ring_01.png"),
        ),
        (
            "render_random_00.png",
            format!("renders/{id}/render_random_00.png"),
        ),
        ("depth_front.png", format!("renders/{id}/depth_front.png")),
        ("mask_ring_00.png", format!("renders/{id}/mask_ring_00.png")),
        (
            "segmentation_labels.json",
            format!("renders/{id}/segmentation_labels.json"),
        ),
        ("points.ply", format!("points/{id}/points.ply")),
        ("scan.ply", format!("points/{id}/scan.ply")),
    ];
    for (suffix, source) in &sources {
        let placed = p.root.join(folder).join(format!("{name}_{suffix}"));
        assert_eq!(
            inode(&placed),
            inode(&p.root.join(source)),
            "{folder}: {name}_{suffix} is not a link to {source}"
        );
    }
    // counted apart: the folder's files with more than one name
    let with_two_names = std::fs::read_dir(p.root.join(folder))
        .unwrap()
        .map(|e| e.unwrap().metadata().unwrap())
        .filter(|m| m.nlink() > 1)
        .count();
    assert!(
        with_two_names >= sources.len(),
        "{folder}: {with_two_names}"
    );
    assert_eq!(files_linked, with_two_names as i64, "{folder}");
    // the files written in GarmentCodeData's own formats are files of their own
    for suffix in ["texture.png", "sim_segmentation.txt", "vertex_labels.yaml"] {
        let m = std::fs::metadata(p.root.join(folder).join(format!("{name}_{suffix}"))).unwrap();
        assert_eq!(m.nlink(), 1, "{folder}: {name}_{suffix}");
    }
}

/// `stats`' disk table counts the layout's links once, where the stages wrote them: the drapes'
/// bytes are the sum of their files' sizes, the layout has no draped meshes, box meshes or
/// renders of its own, and the bytes per data point divide by the accepted points.
fn check_disk_use(p: &Pipeline, accepted: usize) {
    let tables = garmentgen::stats::dataset_stats(p).unwrap();
    let t = tables
        .iter()
        .find(|t| t.title.starts_with(garmentgen::stats::DISK_TABLE_TITLE))
        .expect("a disk table");
    let stage = str_column(&t.df, "stage").unwrap();
    let kind = str_column(&t.df, "file_kind").unwrap();
    let bytes = t.df.column("bytes").unwrap().u64().unwrap().clone();
    let per =
        t.df.column("bytes_per_data_point")
            .unwrap()
            .f64()
            .unwrap()
            .clone();
    let row = |s: &str, k: &str| {
        (0..t.df.height())
            .find(|&i| stage[i].as_deref() == Some(s) && kind[i].as_deref() == Some(k))
    };
    let drape_bytes: u64 = std::fs::read_dir(p.root.join("drapes"))
        .unwrap()
        .map(|e| e.unwrap().path().join("drape.ply"))
        .filter(|f| f.is_file())
        .map(|f| std::fs::metadata(f).unwrap().len())
        .sum();
    let i = row("drapes", "drape.ply").expect("drapes' drape.ply");
    assert_eq!(bytes.get(i), Some(drape_bytes));
    for linked in [
        "sim.ply",
        "boxmesh.ply",
        "render_front.png",
        "specification.json",
    ] {
        assert_eq!(
            row("garmentcodedata", linked),
            None,
            "{linked} counted twice"
        );
    }
    assert!(row("garmentcodedata", "texture.png").is_some());
    let all = row("all", "all").unwrap();
    let expect = bytes.get(all).unwrap() as f64 / accepted as f64;
    assert!((per.get(all).unwrap() - expect).abs() < 1e-6 * expect);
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
