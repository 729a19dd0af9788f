//! Heavy bodies whose arms join the trunk about the bust: the bust plane must sit on the chest,
//! not below it on the belly. Four bodies of the shipped model, found among 400 sampled ones
//! (dataset seed 1, bodies 00074, 00138, 00215 and 00218; waist 106-119 cm), kept as their PCA
//! coefficients and arm offsets (tests/data/heavy_bodies.json). Before the fix their bust points
//! were 11-12 cm apart (14-22 cm on the other bodies) and the bust 0.2-2.7 cm above the
//! underbust: the plane had missed the chest.

use garmentgen_body::sample::posed_body;
use garmentgen_body::BodyModel;

fn model() -> BodyModel {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/body_model/anny_adult_pca.ggbm"
    );
    BodyModel::from_bytes(&std::fs::read(path).unwrap()).unwrap()
}

/// (id, coefficients, arm offset) from the committed file: `"id": {"arm_offset_deg": x,
/// "coefficients": [...]}` per line.
fn bodies() -> Vec<(String, Vec<f64>, f64)> {
    let text = include_str!("data/heavy_bodies.json");
    text.lines()
        .filter_map(|l| {
            let (id, rest) = l.trim().strip_prefix('"')?.split_once('"')?;
            let offset: f64 = rest
                .split("\"arm_offset_deg\":")
                .nth(1)?
                .split(',')
                .next()?
                .trim()
                .parse()
                .ok()?;
            let list = rest.split('[').nth(1)?.split(']').next()?;
            let coefficients = list.split(',').map(|x| x.trim().parse().unwrap()).collect();
            Some((id.to_string(), coefficients, offset))
        })
        .collect()
}

#[test]
fn the_bust_plane_of_heavy_bodies_sits_on_the_chest() {
    let m = model();
    let bodies = bodies();
    assert_eq!(bodies.len(), 4);
    for (id, coefficients, offset) in bodies {
        let mesh = posed_body(&m, &coefficients, offset);
        let r = garmentgen_measure::measure_body(&mesh).unwrap();
        let get = |k: &str| r.get(k).unwrap();
        let plane = |k: &str| r.planes.iter().find(|p| p.0 == k).unwrap().1;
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
            plane("bust") > plane("underbust") && plane("bust") < underarm,
            "{id}: bust plane {:.3}, underbust {:.3}, underarm {underarm:.3}",
            plane("bust"),
            plane("underbust")
        );
    }
}
