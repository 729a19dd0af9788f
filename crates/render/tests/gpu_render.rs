//! The wgpu renderer on GarmentCode's mean body (../shared), through GarmentCode's camera:
//! the silhouette matches an independent rasterisation of the projected triangles, a garment
//! around the body hides it, and the shaded image matches a stored reference within a
//! tolerance (software adapters included: lavapipe in CI).

use garmentgen_render::camera::{Camera, Side};
use garmentgen_render::gpu::{garmentcode_lights, Colours, Image, Mesh, Renderer};
use std::path::PathBuf;

fn body() -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/reference/garmentcode/bodies/mean_all.obj");
    // a minimal reader (the file is triangles, `f a b c` or `f a/t b/t c/t`)
    let text = std::fs::read_to_string(&p).expect("mean_all.obj (../shared)");
    let (mut pos, mut faces) = (Vec::new(), Vec::new());
    for line in text.lines() {
        let mut t = line.split_whitespace();
        match t.next() {
            Some("v") => {
                let c: Vec<f32> = t.take(3).map(|x| x.parse().unwrap()).collect();
                pos.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let i: Vec<u32> = t
                    .map(|x| x.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                    .collect();
                faces.push([i[0], i[1], i[2]]);
            }
            _ => {}
        }
    }
    (pos, faces)
}

fn renderer() -> Renderer {
    Renderer::new().expect("a wgpu adapter (lavapipe without a GPU)")
}

fn camera(side: Side) -> Camera {
    Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, side)
}

const GREY: [f32; 3] = [0.7, 0.7, 0.7];

/// The body in grey.
fn grey<'a>(positions: &'a [[f32; 3]], faces: &'a [[u32; 3]]) -> Mesh<'a> {
    Mesh {
        positions,
        faces,
        colours: Colours::Uniform(GREY),
    }
}

/// A render with GarmentCode's lights (each 0.3) and ambient 0.2.
fn draw(r: &Renderer, meshes: &[Mesh], cam: &Camera, w: u32, h: u32) -> Image {
    r.render(meshes, cam, &garmentcode_lights(0.3), 0.2, w, h)
        .unwrap()
}

/// Pixels whose centre a projected triangle covers (no depth), for comparing silhouettes.
fn silhouette(pos: &[[f32; 3]], faces: &[[u32; 3]], cam: &Camera, w: u32, h: u32) -> Vec<bool> {
    let mut cover = vec![false; (w * h) as usize];
    for f in faces {
        let Some(q) = f
            .iter()
            .map(|&i| cam.project(pos[i as usize], w, h))
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let (x0, x1) = (
            q.iter().map(|p| p[0]).fold(f32::MAX, f32::min),
            q.iter().map(|p| p[0]).fold(f32::MIN, f32::max),
        );
        let (y0, y1) = (
            q.iter().map(|p| p[1]).fold(f32::MAX, f32::min),
            q.iter().map(|p| p[1]).fold(f32::MIN, f32::max),
        );
        let edge = |a: [f32; 3], b: [f32; 3], x: f32, y: f32| {
            (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        };
        for py in (y0.floor().max(0.0) as u32)..(y1.ceil().min(h as f32) as u32) {
            for px in (x0.floor().max(0.0) as u32)..(x1.ceil().min(w as f32) as u32) {
                let (x, y) = (px as f32 + 0.5, py as f32 + 0.5);
                let e = [
                    edge(q[0], q[1], x, y),
                    edge(q[1], q[2], x, y),
                    edge(q[2], q[0], x, y),
                ];
                if e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0) {
                    cover[(py * w + px) as usize] = true;
                }
            }
        }
    }
    cover
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn the_bodys_silhouette_matches_its_projected_triangles_front_and_back() {
    let r = renderer();
    let (pos, faces) = body();
    let (w, h) = (200, 200);
    for side in [Side::Front, Side::Back] {
        let cam = camera(side);
        let img = draw(&r, &[grey(&pos, &faces)], &cam, w, h);
        assert_eq!(img.rgba.len(), (4 * w * h) as usize);
        let expected = silhouette(&pos, &faces, &cam, w, h);
        let (mut both, mut either) = (0usize, 0usize);
        for (i, &e) in expected.iter().enumerate() {
            let got = img.rgba[4 * i + 3] > 127;
            both += usize::from(got && e);
            either += usize::from(got || e);
        }
        let iou = both as f64 / either as f64;
        // the body fills a good part of the image, not all of it
        let share = expected.iter().filter(|&&e| e).count() as f64 / (w * h) as f64;
        assert!(share > 0.05 && share < 0.5, "{side:?}: body covers {share}");
        assert!(iou > 0.97, "{side:?}: silhouette IoU {iou}");
        // corners are background: white, transparent
        assert_eq!(img.pixel(0, 0), [255, 255, 255, 0]);
        assert_eq!(img.pixel(w - 1, h - 1), [255, 255, 255, 0]);
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn a_garment_around_the_body_hides_it_and_is_shaded_in_its_colour() {
    let r = renderer();
    let (pos, faces) = body();
    // a tube around the hips, 0.3 m in radius, from 0.8 m to 1.05 m high
    let (segments, mut tube, mut tfaces) = (64u32, Vec::new(), Vec::new());
    for k in 0..segments {
        let a = k as f32 / segments as f32 * std::f32::consts::TAU;
        for y in [0.8f32, 1.05] {
            tube.push([0.3 * a.cos(), y, 0.3 * a.sin()]);
        }
        let (i, j) = (2 * k, 2 * ((k + 1) % segments));
        tfaces.push([i, j, i + 1]);
        tfaces.push([j, j + 1, i + 1]);
    }
    let red = vec![[0.9, 0.1, 0.1]; tfaces.len()];
    let cam = camera(Side::Front);
    let (w, h) = (200, 200);
    let img = draw(
        &r,
        &[
            grey(&pos, &faces),
            Mesh {
                positions: &tube,
                faces: &tfaces,
                colours: Colours::PerFace(&red),
            },
        ],
        &cam,
        w,
        h,
    );
    // the body's centre at hip height is behind the tube: red there
    let c = cam.project([0.0, 0.92, 0.0], w, h).unwrap();
    let p = img.pixel(c[0] as u32, c[1] as u32);
    assert!(
        p[3] == 255 && p[0] > 2 * p[1] && p[0] > 2 * p[2] && p[0] > 60,
        "hips: {p:?}"
    );
    // the head is above it: grey
    let c = cam.project([0.0, 1.6, 0.05], w, h).unwrap();
    let p = img.pixel(c[0] as u32, c[1] as u32);
    let spread = p[..3].iter().max().unwrap() - p[..3].iter().min().unwrap();
    assert!(p[3] == 255 && spread < 8 && p[0] > 60, "head: {p:?}");
}

/// The shaded front view of the mean body against tests/data/mean_all_front.png (made by this
/// renderer on lavapipe; regenerate with GARMENTGEN_BLESS=1 after a deliberate change of the
/// shading): silhouettes agree and colours differ little on average.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn the_shaded_body_matches_its_reference_image() {
    let r = renderer();
    let (pos, faces) = body();
    let img = draw(&r, &[grey(&pos, &faces)], &camera(Side::Front), 160, 160);
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/mean_all_front.png");
    if std::env::var_os("GARMENTGEN_BLESS").is_some() {
        std::fs::write(&path, img.to_png()).unwrap();
        // a run that wrote the reference has compared nothing: it never counts as a pass
        panic!(
            "{} rewritten; run the test again without GARMENTGEN_BLESS",
            path.display()
        );
    }
    let reference = Image::from_png(&std::fs::read(&path).expect("the reference image")).unwrap();
    assert_eq!((reference.width, reference.height), (img.width, img.height));
    let (mut differ, mut covered, mut diff) = (0usize, 0usize, 0f64);
    for (a, b) in img.rgba.chunks(4).zip(reference.rgba.chunks(4)) {
        if (a[3] > 127) != (b[3] > 127) {
            differ += 1;
        }
        if a[3] > 127 && b[3] > 127 {
            covered += 1;
            diff += (0..3)
                .map(|k| (a[k] as f64 - b[k] as f64).abs())
                .sum::<f64>()
                / 3.0;
        }
    }
    let mean = diff / covered as f64;
    assert!(
        differ * 100 < covered,
        "{differ} pixels differ in coverage of {covered}"
    );
    assert!(mean < 4.0, "mean colour difference {mean} (0..255)");
}
