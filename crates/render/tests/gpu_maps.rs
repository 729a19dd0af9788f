//! The depth, normal and label maps against an independent CPU ray cast (Möller–Trumbore
//! through every pixel centre by the camera's OpenCV K, R, t): a sphere labelled by octant in
//! front of a wall, seen by GarmentCode's front camera fitted to it; the normals against the
//! corners' area-weighted normals interpolated at the ray's hit (software adapters included:
//! lavapipe in CI).

use garmentgen_render::camera::{Camera, CameraConventions, Side};
use garmentgen_render::gpu::{LabelledMesh, Labels, Maps, Renderer, BACKGROUND};

/// A UV sphere of `radius` (m) around `centre`: positions and outward-wound faces.
fn sphere(
    centre: [f32; 3],
    radius: f32,
    rings: u32,
    segments: u32,
) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut p = Vec::new();
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let phi = 2.0 * std::f32::consts::PI * j as f32 / segments as f32;
            p.push([
                centre[0] + radius * theta.sin() * phi.cos(),
                centre[1] + radius * theta.cos(),
                centre[2] + radius * theta.sin() * phi.sin(),
            ]);
        }
    }
    let at = |i: u32, j: u32| i * segments + j % segments;
    let mut f = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            f.push([at(i, j), at(i, j + 1), at(i + 1, j)]);
            f.push([at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    (p, f)
}

/// The scene: a sphere (labels 1–8 by octant) in front of a square wall (label 20).
struct Scene {
    sphere: (Vec<[f32; 3]>, Vec<[u32; 3]>),
    octants: Vec<u32>,
    wall: (Vec<[f32; 3]>, Vec<[u32; 3]>),
}

const WALL: u32 = 20;

fn scene() -> Scene {
    let (centre, radius) = ([0.05f32, 1.0, 0.1], 0.3f32);
    let sphere = sphere(centre, radius, 24, 48);
    let octants = sphere
        .1
        .iter()
        .map(|f| {
            let c: [f32; 3] = std::array::from_fn(|k| {
                f.iter().map(|&i| sphere.0[i as usize][k]).sum::<f32>() / 3.0
            });
            1 + (c[0] > centre[0]) as u32
                + 2 * (c[1] > centre[1]) as u32
                + 4 * (c[2] > centre[2]) as u32
        })
        .collect();
    let (z, s) = (-0.4f32, 0.7f32);
    let wall = (
        vec![
            [-s, 1.0 - s, z],
            [s, 1.0 - s, z],
            [s, 1.0 + s, z],
            [-s, 1.0 + s, z],
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    Scene {
        sphere,
        octants,
        wall,
    }
}

/// GarmentCode's front camera, moved to frame the wall's corners.
fn camera(w: u32, h: u32) -> Camera {
    Camera::garmentcode([0.0, 0.97, 4.15], 15.0, 20.0, 30.0, Side::Front).fitted(
        [0.0, 1.0, -0.1],
        0.75,
        w as f32 / h as f32,
    )
}

/// The hit of the ray from `o` along `d` with triangle `(a, b, c)`: its parameter and the
/// barycentric weights of b and c.
fn hit(o: [f64; 3], d: [f64; 3], t: [[f32; 3]; 3]) -> Option<(f64, f64, f64)> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let [a, b, c] = t.map(|p| p.map(f64::from));
    let (e1, e2) = (sub(b, a), sub(c, a));
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-14 {
        return None;
    }
    let s = sub(o, a);
    let u = dot(s, p) / det;
    let q = cross(s, e1);
    let v = dot(d, q) / det;
    let t = dot(e2, q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 1e-9).then_some((t, u, v))
}

/// What a ray sees first: the depth along the camera's axis (m), the face's label, and on the
/// sphere the face and the barycentric weights of its corners at the hit.
struct Seen {
    depth: f64,
    label: u32,
    sphere_face: Option<(usize, [f64; 3])>,
}

/// Area-weighted vertex normals, unit (the smooth normals a renderer interpolates).
fn vertex_normals(p: &[[f32; 3]], faces: &[[u32; 3]]) -> Vec<[f64; 3]> {
    let mut n = vec![[0.0f64; 3]; p.len()];
    for f in faces {
        let [a, b, c] = f.map(|i| p[i as usize].map(f64::from));
        let (u, v) = (
            [0, 1, 2].map(|k| b[k] - a[k]),
            [0, 1, 2].map(|k| c[k] - a[k]),
        );
        let cr = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        for &i in f {
            for k in 0..3 {
                n[i as usize][k] += cr[k];
            }
        }
    }
    n.iter()
        .map(|v| {
            let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-30);
            v.map(|c| c / l)
        })
        .collect()
}

/// What the ray through pixel (col, row)'s centre sees first (None: nothing).
fn cast(s: &Scene, c: &CameraConventions, col: u32, row: u32) -> Option<Seen> {
    // the ray in the camera's frame, z = 1: K⁻¹ (u, v, 1); in the world: Rᵀ of it
    let dc = [
        (col as f64 - c.k[0][2]) / c.k[0][0],
        (row as f64 - c.k[1][2]) / c.k[1][1],
        1.0,
    ];
    let d: [f64; 3] = std::array::from_fn(|j| (0..3).map(|i| c.r[i][j] * dc[i]).sum());
    let mut best: Option<(f64, Seen)> = None;
    let sphere = (s.sphere.1.iter().enumerate())
        .map(|(f, face)| (face.map(|i| s.sphere.0[i as usize]), s.octants[f], Some(f)));
    let wall = (s.wall.1.iter()).map(|face| (face.map(|i| s.wall.0[i as usize]), WALL, None));
    for (triangle, label, face) in sphere.chain(wall) {
        if let Some((t, u, v)) = hit(c.eye, d, triangle) {
            if best.as_ref().is_none_or(|(b, _)| t < *b) {
                // with the ray's z = 1 in the camera's frame, its parameter is the depth
                let seen = Seen {
                    depth: t,
                    label,
                    sphere_face: face.map(|f| (f, [1.0 - u - v, u, v])),
                };
                best = Some((t, seen));
            }
        }
    }
    best.map(|(_, seen)| seen)
}

fn maps(s: &Scene, w: u32, h: u32) -> Maps {
    let r = Renderer::new().expect("a wgpu adapter (lavapipe without a GPU)");
    r.render_maps(
        &[
            LabelledMesh {
                positions: &s.sphere.0,
                faces: &s.sphere.1,
                labels: Labels::PerFace(&s.octants),
            },
            LabelledMesh {
                positions: &s.wall.0,
                faces: &s.wall.1,
                labels: Labels::Uniform(WALL),
            },
        ],
        &camera(w, h),
        w,
        h,
    )
    .unwrap()
}

/// Whether the pixel's 3×3 neighbourhood has one label (its centre is no silhouette or border).
fn inside_one_label(m: &Maps, col: u32, row: u32) -> bool {
    let l = m.labels[(row * m.width + col) as usize];
    (row.saturating_sub(1)..=(row + 1).min(m.height - 1)).all(|r| {
        (col.saturating_sub(1)..=(col + 1).min(m.width - 1))
            .all(|c| m.labels[(r * m.width + c) as usize] == l)
    })
}

#[test]
fn depth_labels_and_normals_match_a_ray_cast() {
    let s = scene();
    let (w, h) = (160, 120);
    let m = maps(&s, w, h);
    let c = camera(w, h).conventions(w, h);
    let normals = vertex_normals(&s.sphere.0, &s.sphere.1);
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = |n: u32| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng % n as u64) as u32
    };
    let (mut checked, mut on_sphere) = (0, 0);
    for _ in 0..400 {
        let (col, row) = (next(w), next(h));
        if !inside_one_label(&m, col, row) {
            continue;
        }
        let i = (row * w + col) as usize;
        match cast(&s, &c, col, row) {
            None => assert_eq!(m.labels[i], BACKGROUND, "pixel ({col}, {row})"),
            Some(Seen {
                depth,
                label,
                sphere_face,
            }) => {
                assert_eq!(m.labels[i], label, "pixel ({col}, {row})");
                // depth: within 1 mm of the ray cast (a triangle's depth interpolates exactly)
                let d = m.depth_m[i] as f64;
                assert!(
                    (d - depth).abs() < 1e-3,
                    "pixel ({col}, {row}): {d} against {depth}"
                );
                let n = m.normals[i].map(f64::from);
                let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
                assert!((len - 1.0).abs() < 1e-3, "normal length {len}");
                // facing the camera: against the ray (the camera's frame, z forward)
                let ray = [
                    (col as f64 - c.k[0][2]) / c.k[0][0],
                    (row as f64 - c.k[1][2]) / c.k[1][1],
                    1.0,
                ];
                assert!(n[0] * ray[0] + n[1] * ray[1] + n[2] * ray[2] < 0.0);
                if let Some((f, w)) = sphere_face {
                    // the smooth normal at the hit (the corners' normals by the barycentric
                    // weights), in the camera's frame, turned to the camera: within 1°
                    let corners = s.sphere.1[f].map(|v| normals[v as usize]);
                    let world: [f64; 3] =
                        std::array::from_fn(|k| (0..3).map(|j| w[j] * corners[j][k]).sum());
                    let mut rc: [f64; 3] =
                        std::array::from_fn(|i| (0..3).map(|j| c.r[i][j] * world[j]).sum());
                    if (0..3).map(|k| rc[k] * ray[k]).sum::<f64>() > 0.0 {
                        rc = rc.map(|x| -x);
                    }
                    let rl = (rc[0] * rc[0] + rc[1] * rc[1] + rc[2] * rc[2]).sqrt();
                    let cos = (n[0] * rc[0] + n[1] * rc[1] + n[2] * rc[2]) / (len * rl);
                    assert!(
                        cos > 1f64.to_radians().cos(),
                        "pixel ({col}, {row}): cos {cos}"
                    );
                    on_sphere += 1;
                } else {
                    // the wall faces +z: in the camera's frame R·(0, 0, 1)
                    let cos = (0..3).map(|i| c.r[i][2] * n[i]).sum::<f64>();
                    assert!(cos > 0.999, "wall normal {n:?}");
                }
            }
        }
        checked += 1;
    }
    assert!(
        checked > 300 && on_sphere > 40,
        "{checked} pixels, {on_sphere} on the sphere"
    );
}

#[test]
fn each_labels_mask_matches_a_ray_cast_of_the_whole_image() {
    let s = scene();
    let (w, h) = (96, 72);
    let m = maps(&s, w, h);
    let c = camera(w, h).conventions(w, h);
    for label in (1..=8).chain([WALL]) {
        let (mut both, mut either) = (0usize, 0usize);
        for row in 0..h {
            for col in 0..w {
                let gpu = m.labels[(row * w + col) as usize] == label;
                let cpu = cast(&s, &c, col, row).is_some_and(|seen| seen.label == label);
                both += (gpu && cpu) as usize;
                either += (gpu || cpu) as usize;
            }
        }
        if either == 0 {
            continue; // an octant behind the sphere
        }
        let iou = both as f64 / either as f64;
        assert!(
            iou > 0.97,
            "label {label}: IoU {iou:.3} over {either} pixels"
        );
    }
}

#[test]
fn the_maps_encode_as_documented() {
    let s = scene();
    let (w, h) = (64, 48);
    let m = maps(&s, w, h);
    let decode = |bytes: Vec<u8>| {
        let mut r = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (w, h));
        (info.color_type, info.bit_depth, buf)
    };
    let (ct, bd, depth) = decode(m.depth_png_mm().unwrap());
    assert_eq!(
        (ct, bd),
        (png::ColorType::Grayscale, png::BitDepth::Sixteen)
    );
    let (_, _, labels) = decode(m.labels_png().unwrap());
    let (ct, _, normals) = decode(m.normals_png().unwrap());
    assert_eq!(ct, png::ColorType::Rgba);
    for i in 0..(w * h) as usize {
        let mm = u16::from_be_bytes([depth[2 * i], depth[2 * i + 1]]);
        assert!((mm as f32 - m.depth_m[i] * 1000.0).abs() <= 0.5);
        assert_eq!(
            u16::from_be_bytes([labels[2 * i], labels[2 * i + 1]]) as u32,
            m.labels[i]
        );
        let alpha = normals[4 * i + 3];
        assert_eq!(alpha == 0, m.labels[i] == BACKGROUND);
        for k in 0..3 {
            let n = normals[4 * i + k] as f32 / 127.5 - 1.0;
            if alpha > 0 {
                assert!((n - m.normals[i][k]).abs() <= 0.5 / 127.5 + 1e-6);
            }
        }
    }
    // the pictures to look at: transparent exactly where nothing is seen, the nearest pixel
    // darkest, labels under the first grey in the panel palette
    let dp = garmentgen_render::gpu::depth_preview(&m.depth_png_mm().unwrap()).unwrap();
    let lp = garmentgen_render::gpu::labels_preview(&m.labels_png().unwrap(), WALL).unwrap();
    let mask = m.classes_png(|l| {
        if l == BACKGROUND {
            0
        } else if l == WALL {
            1
        } else {
            2
        }
    });
    let mp = garmentgen_render::gpu::mask_preview(&mask.unwrap()).unwrap();
    let nearest = (0..m.depth_m.len())
        .filter(|&i| m.labels[i] != BACKGROUND)
        .min_by(|&a, &b| m.depth_m[a].total_cmp(&m.depth_m[b]))
        .unwrap();
    for i in 0..(w * h) as usize {
        let (col, row) = (i as u32 % w, i as u32 / w);
        assert_eq!(dp.pixel(col, row)[3] == 0, m.labels[i] == BACKGROUND);
        assert_eq!(lp.pixel(col, row)[3] == 0, m.labels[i] == BACKGROUND);
        let want = match m.labels[i] {
            BACKGROUND => [255, 255, 255, 0],
            WALL => [150, 150, 150, 255],
            _ => [230, 120, 30, 255],
        };
        assert_eq!(mp.pixel(col, row), want);
        if m.labels[i] != BACKGROUND {
            let (c, r) = (nearest as u32 % w, nearest as u32 / w);
            assert!(dp.pixel(col, row)[0] >= dp.pixel(c, r)[0]);
        }
        if (1..WALL).contains(&m.labels[i]) {
            let want = garmentgen_render::PANEL_PALETTE[m.labels[i] as usize - 1]
                .map(|c| (c * 255.0) as u8);
            assert_eq!(lp.pixel(col, row)[..3], want);
        }
    }
    // a label of 0 is the background's: refused
    let r = Renderer::new().unwrap();
    let zero = vec![0u32; s.wall.1.len()];
    let e = r
        .render_maps(
            &[LabelledMesh {
                positions: &s.wall.0,
                faces: &s.wall.1,
                labels: Labels::PerFace(&zero),
            }],
            &camera(w, h),
            w,
            h,
        )
        .unwrap_err();
    assert!(e.to_string().contains("label 0"), "{e}");
}
