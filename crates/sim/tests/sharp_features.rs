//! The body-contact pass lifts garment edges off sharp body features (fingers, toes, sole rims)
//! that they cut through with both ends outside; it tests only edges with an end whose closest
//! body face is near a sharp feature. Here, on the model's mean body: every short segment with
//! both ends resting in the contact band that does cut through the body has such an end.
//! Resting garment vertices keep at least the particle radius (0.1 cm) off the surface (the
//! solver projects them out to it).

use garmentgen_sim::BodyBvh;

/// The mean body (cm) and its parts per vertex.
fn mean_body_cm() -> (BodyBvh, Vec<garmentgen_body::BodyPart>) {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/body_model/anny_adult_pca.ggbm"
    );
    let model = garmentgen_body::BodyModel::from_bytes(&std::fs::read(p).unwrap()).unwrap();
    let body = garmentgen_body::sample::mean_body(&model);
    let positions = body
        .mesh
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32 * 100.0))
        .collect();
    (
        BodyBvh::new(positions, body.mesh.faces.clone(), |_| true),
        model.parts().to_vec(),
    )
}

/// xorshift64*: uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / (1u64 << 24) as f32
    }
}

#[test]
fn segments_through_the_body_have_an_end_near_a_sharp_feature() {
    let (body, parts) = mean_body_cm();
    let n = body.positions.len();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut tested, mut crossing) = (0, 0);
    // contacts reach out to thickness + margin + radius = 0.55 cm
    let band = 0.55;
    while tested < 300_000 {
        let v = ((rng.next() * n as f32) as usize).min(n - 1);
        let p = body.positions[v];
        let Some(c) = body.closest([p[0], p[1] + 1e-3, p[2]], 5.0) else {
            continue;
        };
        let h = 0.1 + 0.45 * rng.next();
        let a = [0, 1, 2].map(|k| c.point[k] + c.normal[k] * h);
        let u = [0, 1, 2].map(|_| rng.next() * 2.0 - 1.0);
        let l = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        if !(0.1..=1.0).contains(&l) {
            continue;
        }
        let len = 0.5 + rng.next();
        let b = [0, 1, 2].map(|k| a[k] + u[k] / l * len);
        let (Some(ca), Some(cb)) = (body.closest(a, 5.0), body.closest(b, 5.0)) else {
            continue;
        };
        if !(0.1..band).contains(&ca.distance) || !(0.1..band).contains(&cb.distance) {
            continue;
        }
        tested += 1;
        if body.segment_crossings(a, b, [u32::MAX; 2]) > 0 {
            crossing += 1;
            assert!(
                body.near_sharp(ca.face) || body.near_sharp(cb.face),
                "segment {a:?} -> {b:?} crosses the body away from sharp features"
            );
        }
    }
    // the test means something: segments do cut through features
    assert!(crossing > 50, "only {crossing} crossing segments");
    // and the pass is skipped on most of the trunk and the legs, where garments rest
    let (mut area, mut sharp) = (0.0f64, 0.0f64);
    for (i, f) in body.faces.iter().enumerate() {
        use garmentgen_body::BodyPart::*;
        if !matches!(parts[f[0] as usize], Trunk | LeftLeg | RightLeg) {
            continue;
        }
        let [a, b, c] = f.map(|v| body.positions[v as usize]);
        let (u, w) = (
            [0, 1, 2].map(|k| b[k] - a[k]),
            [0, 1, 2].map(|k| c[k] - a[k]),
        );
        let x = [
            u[1] * w[2] - u[2] * w[1],
            u[2] * w[0] - u[0] * w[2],
            u[0] * w[1] - u[1] * w[0],
        ];
        let s = 0.5 * ((x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) as f64).sqrt();
        area += s;
        if body.near_sharp(i as u32) {
            sharp += s;
        }
    }
    let share = sharp / area;
    assert!(
        share < 0.15,
        "{:.0} % of the trunk and legs near sharp features",
        share * 100.0
    );
    eprintln!(
        "{crossing} of {tested} segments cross; {:.1} % of the trunk and legs near sharp features",
        share * 100.0
    );
}
