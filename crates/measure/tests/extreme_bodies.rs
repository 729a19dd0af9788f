//! Extreme bodies of the shipped model: ±3 standard deviations along each of its first five
//! shape components, and the mean body with its arms at the sampler's ±15° limits. Every one
//! must be measured, with finite values inside plausible ranges, and a bust that is not
//! smaller than the underbust.

use garmentgen_body::sample::posed_body;
use garmentgen_body::BodyModel;

fn model() -> BodyModel {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/body_model/anny_adult_pca.ggbm"
    );
    BodyModel::from_bytes(&std::fs::read(path).unwrap()).unwrap()
}

/// (name, coefficients, arm offset in degrees).
fn extreme_set(m: &BodyModel) -> Vec<(String, Vec<f64>, f64)> {
    let k = m.components();
    let mut out = Vec::new();
    for c in 0..5.min(k) {
        for s in [-3.0, 3.0] {
            let mut coefficients = vec![0.0; k];
            coefficients[c] = s;
            out.push((format!("component {c} at {s:+} sigma"), coefficients, 0.0));
        }
    }
    for arms in [-15.0, 0.0, 15.0] {
        out.push((format!("mean, arms {arms:+} deg"), vec![0.0; k], arms));
    }
    out
}

#[test]
fn extreme_bodies_are_measured_plausibly() {
    let m = model();
    let mut table = String::new();
    for (name, coefficients, arms) in extreme_set(&m) {
        let mesh = posed_body(&m, &coefficients, arms);
        let r = garmentgen_measure::measure_body(&mesh)
            .unwrap_or_else(|e| panic!("{name}: not measured: {e}"));
        for (k, v) in &r.values {
            assert!(v.is_finite(), "{name}: {k} = {v}");
        }
        let get = |k: &str| r.get(k).unwrap();
        let (bust, underbust, waist, hips) =
            (get("bust"), get("underbust"), get("waist"), get("hips"));
        for (key, v, lo, hi) in [
            ("bust", bust, 60.0, 170.0),
            ("underbust", underbust, 55.0, 160.0),
            ("waist", waist, 45.0, 170.0),
            ("hips", hips, 65.0, 170.0),
            ("height", get("height"), 130.0, 215.0),
            ("bust_points", get("bust_points"), 10.0, 30.0),
        ] {
            assert!(
                (lo..=hi).contains(&v),
                "{name}: {key} {v:.1} outside {lo}-{hi} cm"
            );
        }
        assert!(
            bust >= underbust,
            "{name}: bust {bust:.1} < underbust {underbust:.1}"
        );
        let plane = |k: &str| r.planes.iter().find(|p| p.0 == k).unwrap().1;
        table += &format!(
            "{name}: bust {bust:.1}, underbust {underbust:.1}, waist {waist:.1}, hips {hips:.1}; \
             planes bust {:.3} underbust {:.3} m, bust points {:.1} cm\n",
            plane("bust"),
            plane("underbust"),
            get("bust_points")
        );
    }
    eprintln!("{table}");
}
