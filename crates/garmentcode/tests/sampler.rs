//! The sampler's checks: every design it accepts passes the meshes stage's pattern check on
//! both bodies; designs that pass GarmentCode's own self-intersection test but not that check
//! occur and are drawn again.

use garmentgen_design::{BodyParams, DesignSpace};
use garmentgen_garmentcode::sampling::sample_valid;
use rand::SeedableRng;
use std::path::Path;

fn body(name: &str) -> BodyParams {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/reference/garmentcode/bodies")
        .join(name);
    let text = std::fs::read_to_string(&p).unwrap();
    BodyParams::from_yaml(&text, &p.display().to_string()).unwrap()
}

#[test]
fn accepted_designs_can_be_meshed() {
    let space = DesignSpace::from_yaml(
        include_str!("../../../data/design_space/default.yaml"),
        "default.yaml",
    )
    .unwrap();
    let (neutral, other) = (body("mean_all.yaml"), body("mean_male.yaml"));
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let (mut accepted, mut invalid) = (0, 0);
    // draws until one is rejected by the pattern check alone (seed 3: within the first 300)
    let mut designs = 0;
    while invalid == 0 && designs < 300 {
        designs += 1;
        let r = sample_valid(&space, &neutral, &other, &mut rng, 100).unwrap();
        invalid += r.rejections.get("invalid_pattern").copied().unwrap_or(0);
        let Some(a) = r.accepted else { continue };
        accepted += 1;
        for fitted in [&a.neutral, &a.other] {
            garmentgen_pattern::check::check(&fitted.spec).unwrap();
        }
    }
    assert!(accepted > designs * 9 / 10, "{accepted} of {designs}");
    println!("{designs} designs, {invalid} draws rejected by the pattern check");
    assert!(invalid > 0, "no draw failed the pattern check alone");
}
