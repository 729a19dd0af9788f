//! The bust and the underbust on sampled bodies that showed the defects, kept as their PCA
//! coefficients and arm offsets (tests/data/sampled_bodies.json; dataset seed 1, bodies of
//! the shipped model, found among 400 sampled ones).
//!
//! - Heavy bodies whose arms join the trunk about the bust (00074, 00138, 00215, 00218; waist
//!   106-119 cm): the bust plane had missed the chest, landing on the belly (bust points 11-12
//!   cm apart, 14-22 cm on the other bodies; bust 0.2-2.7 cm above the underbust).
//! - Bodies whose abdomen goes on receding below the breasts (00063, 00145, 00383): the
//!   underbust plane was the lowest point of its search range, 3-10 cm below the fold.

use garmentgen_body::sample::posed_body;
use garmentgen_body::BodyModel;
use garmentgen_measure::section::SectionIndex;
use garmentgen_measure::BodyMeasurements;
use garmentgen_mesh::TriMesh;

fn model() -> BodyModel {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/body_model/anny_adult_pca.ggbm"
    );
    BodyModel::from_bytes(&std::fs::read(path).unwrap()).unwrap()
}

/// The body of `id` in the committed file (`"id": {"arm_offset_deg": x, "coefficients": [...]}`
/// per line), posed as the sampler posed it.
fn body(m: &BodyModel, id: &str) -> TriMesh {
    let text = include_str!("data/sampled_bodies.json");
    let line = text
        .lines()
        .find(|l| l.trim().starts_with(&format!("\"{id}\"")))
        .unwrap_or_else(|| panic!("no body {id}"));
    let offset: f64 = line
        .split("\"arm_offset_deg\":")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let list = line.split('[').nth(1).unwrap().split(']').next().unwrap();
    let coefficients: Vec<f64> = list.split(',').map(|x| x.trim().parse().unwrap()).collect();
    posed_body(m, &coefficients, offset)
}

fn plane(r: &BodyMeasurements, k: &str) -> f64 {
    r.planes.iter().find(|p| p.0 == k).unwrap().1
}

#[test]
fn the_bust_plane_of_heavy_bodies_sits_on_the_chest() {
    let m = model();
    for id in ["00074", "00138", "00215", "00218"] {
        let r = garmentgen_measure::measure_body(&body(&m, id)).unwrap();
        let get = |k: &str| r.get(k).unwrap();
        let underarm =
            r.landmark("underarm_left").unwrap()[1].min(r.landmark("underarm_right").unwrap()[1]);
        let (bust, underbust, points) = (get("bust"), get("underbust"), get("bust_points"));
        assert!(
            (16.0..=24.0).contains(&points),
            "{id}: bust points {points:.1} cm apart"
        );
        assert!(
            bust >= underbust + 4.0,
            "{id}: bust {bust:.1}, underbust {underbust:.1}"
        );
        assert!(
            plane(&r, "bust") > plane(&r, "underbust") && plane(&r, "bust") < underarm,
            "{id}: bust plane {:.3}, underbust {:.3}, underarm {underarm:.3}",
            plane(&r, "bust"),
            plane(&r, "underbust")
        );
    }
}

/// The front profile (z, m) of a vertical line through `x` at height `y`: the most forward
/// crossing of the section there, computed here from the mesh's own sections.
fn front_z(index: &SectionIndex, x: f64, y: f64) -> f64 {
    index
        .horizontal(y)
        .into_iter()
        .filter(|l| l.closed)
        .flat_map(|l| {
            let n = l.points.len();
            (0..n)
                .filter_map(|i| {
                    let (p, q) = (l.points[i], l.points[(i + 1) % n]);
                    let crosses = (p[0] - x) * (q[0] - x) <= 0.0 && p[0] != q[0];
                    crosses.then(|| p[2] + (x - p[0]) / (q[0] - p[0]) * (q[2] - p[2]))
                })
                .collect::<Vec<_>>()
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn the_underbust_sits_at_the_fold_where_the_abdomen_recedes_below_it() {
    let m = model();
    for id in ["00063", "00145", "00383"] {
        let mesh = body(&m, id);
        let r = garmentgen_measure::measure_body(&mesh).unwrap();
        let index = SectionIndex::new(&mesh);
        let x = r.landmark("bust_right").unwrap()[0];
        let y = plane(&r, "underbust");
        let z = |dy: f64| front_z(&index, x, y + dy);
        // at the fold the breast's underside rises steeply above, the abdomen falls gently below
        let above = z(0.015) - z(0.0);
        let below = z(0.0) - z(-0.015);
        assert!(
            above >= 0.008 && above > 2.0 * below,
            "{id}: underbust plane {y:.3}: the profile rises {:.1} cm in the 1.5 cm above and \
             falls {:.1} cm in the 1.5 cm below",
            100.0 * above,
            100.0 * below
        );
        assert!(
            r.get("bust").unwrap() > r.get("underbust").unwrap() + 2.0,
            "{id}"
        );
        assert!(
            y > plane(&r, "waist") + 0.05,
            "{id}: underbust plane near the waist"
        );
    }
}
