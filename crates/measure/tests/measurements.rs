//! The measurement procedure on analytic shapes, on GarmentCode's three mean bodies against
//! their shipped YAML, on the embedded body model, under remeshing and rotation, and on bodies
//! that cannot be measured.

use garmentgen_measure::curve::horizontal_girth;
use garmentgen_measure::section::SectionIndex;
use garmentgen_measure::{
    measure_body, BodyMeasurements, MeasureError, Unit, EXTRA_KEYS, GARMENTCODE_KEYS,
};
use garmentgen_mesh::obj::read_obj_file;
use garmentgen_mesh::TriMesh;
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/garmentcode/bodies")
}

fn gc_body(name: &str) -> TriMesh {
    read_obj_file(&shared().join(format!("{name}.obj"))).unwrap()
}

fn gc_yaml(name: &str) -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(shared().join(format!("{name}.yaml"))).unwrap();
    text.lines()
        .filter_map(|l| {
            let (k, v) = l.trim().split_once(": ")?;
            Some((k.to_string(), v.parse().ok()?))
        })
        .collect()
}

/// A closed prism over a planar closed curve (x, z), from y = 0 to y = `h`, with `rings`
/// layers, capped by fans.
fn prism(curve: &[[f64; 2]], h: f64, rings: usize) -> TriMesh {
    let n = curve.len();
    let mut positions = Vec::new();
    for r in 0..=rings {
        let y = h * r as f64 / rings as f64;
        for c in curve {
            positions.push([c[0], y, c[1]]);
        }
    }
    let bottom = positions.len() as u32;
    positions.push([0.0, 0.0, 0.0]);
    let top = positions.len() as u32;
    positions.push([0.0, h, 0.0]);
    let mut faces = Vec::new();
    let id = |r: usize, i: usize| (r * n + i % n) as u32;
    for r in 0..rings {
        for i in 0..n {
            faces.push([id(r, i), id(r + 1, i), id(r + 1, i + 1)]);
            faces.push([id(r, i), id(r + 1, i + 1), id(r, i + 1)]);
        }
    }
    for i in 0..n {
        faces.push([bottom, id(0, i), id(0, i + 1)]);
        faces.push([top, id(rings, i + 1), id(rings, i)]);
    }
    TriMesh::new(positions, faces)
}

fn superellipse(a: f64, b: f64, p: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            let (s, c) = t.sin_cos();
            [
                a * c.signum() * c.abs().powf(2.0 / p),
                b * s.signum() * s.abs().powf(2.0 / p),
            ]
        })
        .collect()
}

fn closed_length(c: &[[f64; 2]]) -> f64 {
    (0..c.len())
        .map(|i| {
            let (p, q) = (c[i], c[(i + 1) % c.len()]);
            ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt()
        })
        .sum()
}

#[test]
fn girths_of_analytic_sections_are_within_two_millimetres() {
    // elliptic-cylinder trunk: semi-axes 16 cm x 11 cm; Ramanujan's second formula
    let (a, b): (f64, f64) = (0.16, 0.11);
    let hh = ((a - b) / (a + b)).powi(2);
    let exact =
        std::f64::consts::PI * (a + b) * (1.0 + 3.0 * hh / (10.0 + (4.0 - 3.0 * hh).sqrt()));
    let mesh = prism(&superellipse(a, b, 2.0, 180), 0.6, 12);
    let index = SectionIndex::new(&mesh);
    for y in [0.013, 0.2, 0.31, 0.577] {
        let loops = index.horizontal(y);
        assert_eq!(loops.len(), 1);
        assert!(loops[0].closed);
        let g = horizontal_girth(&loops[0]);
        assert!(
            (g - exact).abs() < 0.002,
            "ellipse at y {y}: {g} vs {exact}"
        );
    }
    // super-ellipse |x/a|^2.5 + |z/b|^2.5 = 1: the truth from a dense sampling of the curve
    let exact = closed_length(&superellipse(0.15, 0.12, 2.5, 200_000));
    let mesh = prism(&superellipse(0.15, 0.12, 2.5, 160), 0.5, 9);
    let g = horizontal_girth(&SectionIndex::new(&mesh).horizontal(0.27)[0]);
    assert!((g - exact).abs() < 0.002, "super-ellipse: {g} vs {exact}");
    // a section with a dent (a kidney): the tape bridges it, so the girth is the hull's
    let kidney: Vec<[f64; 2]> = (0..240)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / 240.0;
            let r = 0.12 * (1.0 - 0.3 * (-(t - std::f64::consts::FRAC_PI_2).powi(2) / 0.1).exp());
            [r * t.cos(), r * t.sin()]
        })
        .collect();
    let dense: Vec<[f64; 2]> = (0..100_000)
        .map(|i| {
            let t = 2.0 * std::f64::consts::PI * i as f64 / 100_000.0;
            let r = 0.12 * (1.0 - 0.3 * (-(t - std::f64::consts::FRAC_PI_2).powi(2) / 0.1).exp());
            [r * t.cos(), r * t.sin()]
        })
        .collect();
    let hull_truth = closed_length(&garmentgen_measure::hull::convex_hull(&dense));
    let raw_truth = closed_length(&dense);
    let mesh = prism(&kidney, 0.4, 5);
    let section = &SectionIndex::new(&mesh).horizontal(0.2)[0];
    let g = horizontal_girth(section);
    assert!(
        (g - hull_truth).abs() < 0.002,
        "dented section: {g} vs hull {hull_truth}"
    );
    assert!(
        section.length() > hull_truth + 0.005,
        "{} vs {hull_truth}",
        section.length()
    );
    assert!(
        (section.length() - raw_truth).abs() < 0.002,
        "{} vs {raw_truth}",
        section.length()
    );
}

/// Allowed difference from GarmentCode's YAML per key, and why it is wider than the default
/// (circumferences 1.5 cm, lengths 1 cm, angles 1 degree).
fn tolerance(key: &str) -> (f64, &'static str) {
    match key {
        "waist_back_width" | "back_width" | "hip_back_width" => (
            2.5,
            "side points differ on purpose: ours lie on the straight side seam from the underarm to the hip's silhouette point; \
             GarmentMeasurements' are fixed template vertices. A 1 cm shift of the side line moves a back width by about 2 cm",
        ),
        "neck_w" => (
            2.5,
            "our neck base is a horizontal section at the knee of the neck's width profile; GarmentMeasurements follows a fixed \
             vertex path that dips 6 mm lower at the nape, round a wider part of the neck",
        ),
        "head_l" => (1.5, "the nape lies on our horizontal neck-base section, 0.3-1.1 cm above GarmentMeasurements' nape vertex"),
        "hips_line" | "waist_over_bust_line" => (
            2.0,
            "our waist plane is the local minimum of the girth near the hollow of the back; GarmentMeasurements' optimum sits \
             on the +2 cm edge of its window, about 1 cm below the true minimum on these bodies",
        ),
        "bust_line" => (
            1.5,
            "our bust plane starts at the bust apex height, GarmentMeasurements' at its template ring 1.1 cm lower; both end \
             on the +2 cm edge of the search window, so the shoulder-to-bust curve is about 1.1 cm shorter",
        ),
        "bust" | "underbust" | "waist" | "hips" | "leg_circ" | "wrist" => (1.5, "circumference"),
        "arm_pose_angle" | "hip_inclination" | "shoulder_incl" => (1.0, "angle (degrees)"),
        _ => (1.0, "length"),
    }
}

fn check_against_yaml(name: &str) -> BodyMeasurements {
    let m = measure_body(&gc_body(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let reference = gc_yaml(name);
    assert_eq!(reference.len(), 26);
    let mut report = Vec::new();
    for (key, want) in &reference {
        let got = m.get(key).unwrap_or_else(|| panic!("{key} missing"));
        let (tol, why) = tolerance(key);
        report.push(format!("{key:22} {got:9.3} {want:9.3} {:+6.2}", got - want));
        assert!(
            (got - want).abs() <= tol,
            "{name} {key}: {got} vs GarmentCode {want} (tolerance {tol}: {why})\n{}",
            report.join("\n")
        );
    }
    m
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn mean_all_matches_garmentcode() {
    check_against_yaml("mean_all");
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn mean_female_matches_garmentcode() {
    check_against_yaml("mean_female");
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn mean_male_matches_garmentcode() {
    check_against_yaml("mean_male");
}

fn rotate_y(m: &TriMesh, deg: f64) -> TriMesh {
    let (s, c) = deg.to_radians().sin_cos();
    TriMesh::new(
        m.positions
            .iter()
            .map(|p| [c * p[0] + s * p[2], p[1], -s * p[0] + c * p[2]])
            .collect(),
        m.faces.clone(),
    )
}

/// Every value of `b` within `limit` (cm, degrees for angles) of `a`, except `exempt`.
fn assert_close(
    a: &BodyMeasurements,
    b: &BodyMeasurements,
    limit_cm: f64,
    limit_deg: f64,
    exempt: &[(&str, f64)],
    what: &str,
) {
    for (key, unit) in GARMENTCODE_KEYS.iter().chain(EXTRA_KEYS.iter()) {
        let (x, y) = (a.get(key).unwrap(), b.get(key).unwrap());
        let limit = exempt
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, l)| *l)
            .unwrap_or(if *unit == Unit::Deg {
                limit_deg
            } else {
                limit_cm
            });
        assert!(
            (x - y).abs() < limit,
            "{what}: {key} moved {:+.3} (limit {limit})",
            y - x
        );
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn rotation_about_the_vertical_changes_nothing() {
    let mesh = gc_body("mean_all");
    let base = measure_body(&mesh).unwrap();
    for deg in [5.0, -5.0] {
        let m = measure_body(&rotate_y(&mesh, deg)).unwrap();
        assert_close(
            &base,
            &m,
            0.2,
            0.2,
            &[],
            &format!("rotation by {deg} degrees"),
        );
        // landmarks come back in the input frame: rotated with the body
        let p = base.landmark("bust_right").unwrap();
        let q = rotate_y(&TriMesh::new(vec![p], vec![]), deg).positions[0];
        let r = m.landmark("bust_right").unwrap();
        assert!(garmentgen_mesh::norm(garmentgen_mesh::sub(q, r)) < 0.002);
    }
}

/// The same surface, four times the triangles: every edge split at its midpoint.
fn midpoint_subdivide(mesh: &TriMesh) -> TriMesh {
    let mut out = mesh.loop_subdivide();
    let n = mesh.positions.len();
    out.positions[..n].copy_from_slice(&mesh.positions);
    for (fi, f) in mesh.faces.iter().enumerate() {
        let inner = out.faces[4 * fi + 3]; // [ab, bc, ca]
        for e in 0..3 {
            let (a, b) = (
                mesh.positions[f[e] as usize],
                mesh.positions[f[(e + 1) % 3] as usize],
            );
            out.positions[inner[e] as usize] = [
                (a[0] + b[0]) / 2.0,
                (a[1] + b[1]) / 2.0,
                (a[2] + b[2]) / 2.0,
            ];
        }
    }
    out
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn remeshing_moves_results_by_less_than_two_millimetres() {
    let mesh = gc_body("mean_all");
    let base = measure_body(&mesh).unwrap();
    // the same surface with four times the triangles: the method alone
    let fine = measure_body(&midpoint_subdivide(&mesh)).unwrap();
    assert_close(&base, &fine, 0.2, 0.2, &[], "midpoint subdivision");
    // one Loop subdivision also smooths the surface: it pulls convex regions in by up to
    // 1.5 mm (girths shrink by about 2 mm), moves the armpit vault by 2.4 mm (armscye_depth)
    // and rounds the shoulder the arm's geodesic runs over (arm_length, 54 cm, by 2.4 mm)
    let sub = mesh.loop_subdivide();
    assert!(garmentgen_mesh::norm(garmentgen_mesh::sub(sub.positions[0], mesh.positions[0])) > 0.0);
    let smooth = measure_body(&sub).unwrap();
    assert_close(
        &base,
        &smooth,
        0.2,
        0.3,
        &[("armscye_depth", 0.4), ("arm_length", 0.3)],
        "Loop subdivision",
    );
}

fn embedded_model() -> garmentgen_body::BodyModel {
    let bytes = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/body_model/anny_adult_pca.ggbm"),
    )
    .unwrap();
    garmentgen_body::BodyModel::from_bytes(&bytes).unwrap()
}

#[test]
fn sampled_bodies_of_the_embedded_model_are_measured() {
    let model = embedded_model();
    let mut bodies = vec![garmentgen_body::sample::mean_body(&model).mesh];
    let config = garmentgen_body::sample::SamplerConfig {
        distribution: garmentgen_body::sample::ShapeDistribution::Empirical { bandwidth: 0.3 },
        arm_angle_range_deg: 15.0,
        height_range_m: (1.45, 2.05),
        max_draws: 50,
    };
    for seed in 1..=8u64 {
        bodies.push(
            garmentgen_body::sample::sample_body(&model, &config, seed)
                .unwrap()
                .mesh,
        );
    }
    for (i, mesh) in bodies.iter().enumerate() {
        let m = measure_body(mesh).unwrap_or_else(|e| panic!("body {i}: {e}"));
        for (k, v) in &m.values {
            assert!(v.is_finite() && *v > 0.0, "body {i}: {k} = {v}");
        }
        let g = |k: &str| m.get(k).unwrap();
        // orderings every standing adult satisfies
        assert!(
            g("bust") > g("underbust") && g("hips") > g("waist") * 0.9,
            "body {i}"
        );
        assert!(g("height") > 140.0 && g("height") < 210.0);
        assert!(g("waist_back_width") < g("waist") && g("hip_back_width") < g("hips"));
        assert!(g("wrist") < g("leg_circ") && g("neck_w") < g("shoulder_w"));
        assert!(
            (g("arm_pose_angle") - g("arm_pose_angle_left")).abs() < 1.0,
            "the model's pose is symmetric"
        );
        assert!(
            (g("leg_circ_left") - g("leg_circ_right")).abs() < 1.0,
            "so is its shape"
        );
        assert!(
            m.yaw_deg.abs() < 0.5,
            "the model faces +z already: {}",
            m.yaw_deg
        );
        let yaml = m.garmentcode_yaml("test");
        assert_eq!(yaml.lines().filter(|l| l.starts_with("  ")).count(), 26);
    }
}

fn scaled(m: &TriMesh, s: f64) -> TriMesh {
    TriMesh::new(
        m.positions
            .iter()
            .map(|p| [p[0] * s, p[1] * s, p[2] * s])
            .collect(),
        m.faces.clone(),
    )
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn bodies_that_cannot_be_measured_get_a_clear_error() {
    let mesh = gc_body("mean_all");
    // centimetres
    let e = measure_body(&scaled(&mesh, 100.0)).unwrap_err();
    assert!(
        matches!(e, MeasureError::Units(_)) && e.to_string().contains("centimetres"),
        "{e}"
    );
    // z up
    let zup = TriMesh::new(
        mesh.positions.iter().map(|p| [p[0], -p[2], p[1]]).collect(),
        mesh.faces.clone(),
    );
    let e = measure_body(&zup).unwrap_err();
    assert!(
        matches!(e, MeasureError::Orientation(_) | MeasureError::Units(_)),
        "{e}"
    );
    // open at the waist: drop the faces crossing y = 1.10 m on the back
    let mut open = mesh.clone();
    open.faces.retain(|f| {
        let p = f.map(|v| mesh.positions[v as usize]);
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), q| {
                (a.min(q[1]), b.max(q[1]))
            });
        !(lo < 1.12 && hi > 1.08 && p[0][2] < -0.05 && p[0][0].abs() < 0.05)
    });
    assert!(open.faces.len() < mesh.faces.len());
    let e = measure_body(&open).unwrap_err();
    assert!(
        e.to_string().contains("open") || e.to_string().contains("hole"),
        "{e}"
    );
    // arms out horizontally (a T-pose) and arms down along the body: not an A-pose
    let model = embedded_model();
    let shape = model.shape(&vec![0.0; model.components()]);
    for angle in [2.0, 86.0] {
        let (vertices, _) = model.pose_arms(&shape, angle);
        let e = measure_body(&model.mesh(vertices)).unwrap_err();
        assert!(
            matches!(e, MeasureError::Pose(_)),
            "arms at {angle} degrees: {e}"
        );
    }
}
