//! Properties of sampled and imported bodies, on the shipped model and GarmentCode's bodies.

use garmentgen_body::import::import_body;
use garmentgen_body::model::arm_angle_from_points;
use garmentgen_body::sample::{
    arm_intersections, mean_body, posed_body, sample_body, SamplerConfig, ShapeDistribution,
};
use garmentgen_body::{BodyError, BodyModel, BodyPart, Side};
use garmentgen_mesh::obj::{parse_obj, read_obj_file, write_obj};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn model() -> &'static BodyModel {
    static M: OnceLock<BodyModel> = OnceLock::new();
    M.get_or_init(|| {
        let p = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../data/body_model/anny_adult_pca.ggbm"
        );
        BodyModel::from_bytes(&std::fs::read(p).expect("model file")).expect("model parses")
    })
}

fn cfg(distribution: ShapeDistribution) -> SamplerConfig {
    SamplerConfig {
        distribution,
        arm_angle_range_deg: 15.0,
        height_range_m: (1.45, 2.05),
        max_draws: 50,
    }
}

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/garmentcode/bodies")
}

#[test]
fn sampled_bodies_are_closed_manifolds_without_arm_intersections() {
    let m = model();
    for dist in [
        ShapeDistribution::Empirical { bandwidth: 0.3 },
        ShapeDistribution::Gaussian { sigma: 1.0 },
    ] {
        for seed in 0..12u64 {
            let b = sample_body(m, &cfg(dist), seed).unwrap();
            let t = b.mesh.topology();
            assert!(t.is_closed_manifold(), "seed {seed}: {t:?}");
            assert_eq!(t.components, 1);
            assert_eq!(t.euler_characteristic(), 2, "genus 0");
            assert!(
                b.mesh.signed_volume() > 0.03,
                "outward faces, plausible volume"
            );
            assert_eq!(arm_intersections(&b.mesh, m.parts()), 0, "seed {seed}");
            let crossings = garmentgen_body::intersect::self_intersections(
                &b.mesh,
                m.parts(),
                garmentgen_body::sample::SELF_INTERSECTION_CELL_M,
            );
            assert_eq!(
                crossings.face_pairs(),
                0,
                "seed {seed}: {}",
                crossings.describe()
            );
            assert!(b.mesh.positions.iter().flatten().all(|x| x.is_finite()));
            let min_y = b
                .mesh
                .positions
                .iter()
                .map(|p| p[1])
                .fold(f64::INFINITY, f64::min);
            assert_eq!(min_y, 0.0, "feet on the floor");
        }
    }
    // the mean body too
    let mb = mean_body(m);
    assert!(mb.mesh.topology().is_closed_manifold());
    assert_eq!(arm_intersections(&mb.mesh, m.parts()), 0);
}

/// Bodies the sampler meets that pass through themselves, found by drawing without the check
/// (`posed_body`, the same mesh a draw gives): the sampler redraws each of them.
#[test]
fn the_sampler_redraws_bodies_that_pass_through_themselves() {
    use garmentgen_body::intersect::self_intersections;
    use garmentgen_body::sample::SELF_INTERSECTION_CELL_M;
    let m = model();
    // Gaussian shapes at 1.5 sigma: heavier and thinner than most; some cross at the thighs
    let mut found = 0;
    for seed in 0..40u64 {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = Normal::new(0.0, 1.5).unwrap();
        let coefficients: Vec<f64> = (0..m.components()).map(|_| n.sample(&mut rng)).collect();
        let mesh = posed_body(m, &coefficients, 0.0);
        if self_intersections(&mesh, m.parts(), SELF_INTERSECTION_CELL_M).face_pairs() > 0 {
            found += 1;
        }
    }
    assert!(
        found > 0,
        "no crossing body among 40 at 1.5 sigma: the test shows nothing"
    );
    for seed in 0..12u64 {
        let b = sample_body(m, &cfg(ShapeDistribution::Gaussian { sigma: 1.5 }), seed).unwrap();
        assert_eq!(
            self_intersections(&b.mesh, m.parts(), SELF_INTERSECTION_CELL_M).face_pairs(),
            0
        );
    }
}

#[test]
fn heights_and_proportions_over_1000_bodies() {
    let m = model();
    let c = cfg(ShapeDistribution::Empirical { bandwidth: 0.3 });
    let parts = m.parts();
    let mut heights = Vec::new();
    for seed in 0..1000u64 {
        let b = sample_body(m, &c, 10_000 + seed).unwrap();
        let h = b.height_m;
        assert!((1.45..=2.05).contains(&h), "seed {seed}: height {h}");
        let p = &b.mesh.positions;
        // top of the legs (hip joint level) over height: 0.44-0.56 in adults
        let leg_top = (0..p.len())
            .filter(|&i| parts[i].is_leg())
            .map(|i| p[i][1])
            .fold(0.0, f64::max);
        let r = leg_top / h;
        assert!(
            (0.40..=0.58).contains(&r),
            "seed {seed}: leg top / height {r}"
        );
        // shoulder breadth (trunk width above the armpits) over height: 0.17-0.29
        let arm_pit = 0.75 * h;
        let (lo, hi) = (0..p.len())
            .filter(|&i| parts[i] == BodyPart::Trunk && p[i][1] > arm_pit)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), i| {
                (lo.min(p[i][0]), hi.max(p[i][0]))
            });
        let sb = (hi - lo) / h;
        assert!(
            (0.15..=0.30).contains(&sb),
            "seed {seed}: shoulder breadth / height {sb}"
        );
        // hip breadth (widest trunk/leg point below the waist) over height
        let hip = (0..p.len())
            .filter(|&i| {
                matches!(
                    parts[i],
                    BodyPart::Trunk | BodyPart::LeftLeg | BodyPart::RightLeg
                ) && p[i][1] < 0.6 * h
                    && p[i][1] > 0.4 * h
            })
            .map(|i| p[i][0].abs())
            .fold(0.0, f64::max)
            * 2.0
            / h;
        assert!(
            (0.15..=0.30).contains(&hip),
            "seed {seed}: hip breadth / height {hip}"
        );
        heights.push(h);
    }
    let mean = heights.iter().sum::<f64>() / heights.len() as f64;
    let sd =
        (heights.iter().map(|h| (h - mean).powi(2)).sum::<f64>() / heights.len() as f64).sqrt();
    // adults of both sexes: mean about 1.70 m, spread about 0.09-0.10 m
    assert!((1.62..=1.78).contains(&mean), "mean height {mean}");
    assert!((0.05..=0.14).contains(&sd), "height sd {sd}");
}

#[test]
fn same_seed_gives_bit_identical_bodies() {
    let m = model();
    let c = cfg(ShapeDistribution::Empirical { bandwidth: 0.3 });
    let a = sample_body(m, &c, 42).unwrap();
    let b = sample_body(m, &c, 42).unwrap();
    let bits = |v: &Vec<[f64; 3]>| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.mesh.positions), bits(&b.mesh.positions));
    assert_eq!(write_obj(&a.mesh, &[]), write_obj(&b.mesh, &[]));
    let other = sample_body(m, &c, 43).unwrap();
    assert_ne!(bits(&a.mesh.positions), bits(&other.mesh.positions));
}

/// A sampled body rebuilt from its recorded coefficients and arm offset (as the garment
/// benchmark stores its bodies) is the same mesh, bit for bit.
#[test]
fn a_body_rebuilds_from_its_coefficients_and_arm_offset() {
    let m = model();
    for seed in [3u64, 17, 40] {
        let b = sample_body(
            m,
            &cfg(ShapeDistribution::Empirical { bandwidth: 0.3 }),
            seed,
        )
        .unwrap();
        assert!(b.arm_offset_deg != 0.0);
        let again = posed_body(m, &b.coefficients, b.arm_offset_deg);
        assert_eq!(again.faces, b.mesh.faces);
        assert_eq!(again.positions, b.mesh.positions, "seed {seed}");
    }
}

#[test]
fn arm_angle_on_the_mesh_matches_the_sampled_one() {
    let m = model();
    let c = cfg(ShapeDistribution::Empirical { bandwidth: 0.3 });
    let mut offsets = Vec::new();
    for seed in 0..60u64 {
        let b = sample_body(m, &c, 500 + seed).unwrap();
        // read back through OBJ text, as a user would
        let mesh = parse_obj(&write_obj(&b.mesh, &[]), Path::new("body.obj")).unwrap();
        let target = m.default_arm_angle_deg() + b.arm_offset_deg;
        for side in Side::BOTH {
            let s = m.shoulder_landmark(side).position(&mesh.positions);
            let w = m.wrist_landmark(side).position(&mesh.positions);
            let measured = arm_angle_from_points(s, w);
            assert!(
                (measured - target).abs() < 1.0,
                "seed {seed} {side:?}: measured {measured}, sampled {target}"
            );
        }
        assert!((b.arm_angle_deg - target).abs() < 0.01);
        offsets.push(b.arm_offset_deg);
    }
    assert!(offsets.iter().all(|o| o.abs() <= 15.0));
    assert!(
        offsets.iter().any(|&o| o > 7.0) && offsets.iter().any(|&o| o < -7.0),
        "offsets spread over ±15°"
    );
    // the default angle is an A-pose
    assert!((35.0..=55.0).contains(&m.default_arm_angle_deg()));
}

#[test]
fn arm_posing_moves_the_forearm_rigidly_and_the_shoulder_smoothly() {
    let m = model();
    let shape = m.shape(&vec![0.0; m.components()]);
    let (posed, rot) = m.pose_arms(&shape, m.default_arm_angle_deg() + 12.0);
    assert!(rot[0] > 5.0 && rot[1] > 5.0, "{rot:?}");
    // edge lengths change little (no tearing at the shoulder), forearm edges not at all
    let w = m.arm_weights(Side::Left);
    let mut strains = Vec::new();
    for f in m.faces() {
        for k in 0..3 {
            let (a, b) = (f[k] as usize, f[(k + 1) % 3] as usize);
            let d0 = dist(shape.vertices[a], shape.vertices[b]);
            let d1 = dist(posed[a], posed[b]);
            let strain = (d1 - d0).abs() / d0;
            if w[a] == 1.0 && w[b] == 1.0 {
                assert!(strain < 1e-9, "rigid part stretched by {strain}");
            }
            if w[a] > 0.0 || w[b] > 0.0 {
                strains.push(strain);
            }
        }
    }
    strains.sort_by(f64::total_cmp);
    let p99 = strains[strains.len() * 99 / 100];
    let worst = strains[strains.len() - 1];
    assert!(p99 < 0.10, "99th percentile edge strain {p99} on the arm");
    assert!(worst < 1.0, "edge strain {worst} at the shoulder");
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn garmentcode_bodies_import_with_their_segmentation() {
    let dir = shared();
    let seg_text = std::fs::read_to_string(dir.join("ggg_body_segmentation.json")).unwrap();
    let seg: BTreeMap<String, Vec<u32>> = serde_json::from_str(&seg_text).unwrap();
    for name in ["mean_all", "mean_female", "mean_male"] {
        let mesh = read_obj_file(&dir.join(format!("{name}.obj"))).unwrap();
        let body = import_body(name, mesh, Some(&seg)).unwrap();
        assert!(
            body.topology.is_closed_manifold(),
            "{name}: {:?}",
            body.topology
        );
        assert_eq!(
            body.unlabelled_vertices, 17,
            "GarmentCode leaves 17 vertices unlabelled"
        );
        assert!((1.5..1.9).contains(&body.height_m));
        let arm = body
            .parts
            .iter()
            .filter(|p| **p == BodyPart::LeftArm)
            .count();
        assert!(arm >= 3094, "left arm vertices {arm}");
        assert!(body.parts.contains(&BodyPart::Internal));
    }
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn bad_bodies_get_clear_errors() {
    let dir = shared();
    let mesh = read_obj_file(&dir.join("mean_all.obj")).unwrap();
    // millimetres
    let mut mm = mesh.clone();
    mm.positions
        .iter_mut()
        .for_each(|p| p.iter_mut().for_each(|x| *x *= 1000.0));
    let e = import_body("mm.obj", mm, None).unwrap_err().to_string();
    assert!(e.contains("mm.obj") && e.contains("millimetres"), "{e}");
    // centimetres
    let mut cm = mesh.clone();
    cm.positions
        .iter_mut()
        .for_each(|p| p.iter_mut().for_each(|x| *x *= 100.0));
    assert!(import_body("cm.obj", cm, None)
        .unwrap_err()
        .to_string()
        .contains("centimetres"));
    // z up
    let mut zup = mesh.clone();
    zup.positions
        .iter_mut()
        .for_each(|p| *p = [p[0], p[2], p[1]]);
    assert!(import_body("z.obj", zup, None)
        .unwrap_err()
        .to_string()
        .contains("y up"));
    // non-manifold: a face repeated three times on one edge
    let mut nm = mesh.clone();
    let f = nm.faces[0];
    nm.positions.push([0.0, 1.0, 0.5]);
    nm.faces.push([f[0], f[1], nm.positions.len() as u32 - 1]);
    assert!(import_body("nm.obj", nm, None)
        .unwrap_err()
        .to_string()
        .contains("not a 2-manifold"));
    // a segmentation for another topology
    let mut seg = BTreeMap::new();
    seg.insert("body".to_string(), vec![1_000_000u32]);
    assert!(import_body("s.obj", mesh.clone(), Some(&seg))
        .unwrap_err()
        .to_string()
        .contains("another topology"));
    let mut seg = BTreeMap::new();
    seg.insert("tail".to_string(), vec![0u32]);
    assert!(import_body("s.obj", mesh, Some(&seg))
        .unwrap_err()
        .to_string()
        .contains("unknown label"));
    // non-triangle face and missing file
    let e = parse_obj(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
        Path::new("quad.obj"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("quad.obj:5") && e.contains("only triangles"),
        "{e}"
    );
    let e = read_obj_file(Path::new("/nonexistent/body.obj"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/body.obj"), "{e}");
    // a broken model file
    assert!(matches!(
        BodyModel::from_bytes(b"GGBODY\0\0short"),
        Err(BodyError::Model(_))
    ));
    let full = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/body_model/anny_adult_pca.ggbm"
    ))
    .unwrap();
    assert!(
        BodyModel::from_bytes(&full[..full.len() - 10]).is_err(),
        "truncated model is rejected"
    );
}

/// Orientation from the surface alone: every sampled body (extremes included) stands head up
/// facing +z with a margin, and the same bodies turned upside down or round are refused.
#[test]
fn upside_down_and_turned_bodies_are_refused_at_import() {
    use garmentgen_body::import::{check_body_orientation, orientation};
    let m = model();
    let mut worst = f64::INFINITY;
    for (k, dist) in [
        ShapeDistribution::Empirical { bandwidth: 0.3 },
        ShapeDistribution::Gaussian { sigma: 2.0 },
    ]
    .into_iter()
    .enumerate()
    {
        for seed in 0..16u64 {
            let b = sample_body(m, &cfg(dist), 500 + seed).unwrap();
            let o = orientation(&b.mesh);
            assert_eq!(
                (o.clusters_at_bottom, o.clusters_at_top),
                (2, 1),
                "{k}/{seed}: {o:?}"
            );
            worst = worst.min(o.feet_forward);
            check_body_orientation("ok.obj", &b.mesh).unwrap();
            let mut flipped = b.mesh.clone();
            flipped.positions.iter_mut().for_each(|p| p[1] = -p[1]);
            let e = check_body_orientation("flipped.obj", &flipped)
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("flipped.obj") && e.contains("upside down"),
                "{k}/{seed}: {e}"
            );
            let mut turned = b.mesh.clone();
            turned.positions.iter_mut().for_each(|p| {
                p[0] = -p[0];
                p[2] = -p[2];
            });
            let e = check_body_orientation("turned.obj", &turned)
                .unwrap_err()
                .to_string();
            assert!(e.contains("face -z"), "{k}/{seed}: {e}");
        }
    }
    // the soles lie centimetres in front of the ankles (the check wants 1 % of the height)
    assert!(worst > 0.04, "{worst}");
}
