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

fn default_space() -> DesignSpace {
    DesignSpace::from_yaml(
        include_str!("../../../data/design_space/default.yaml"),
        "default.yaml",
    )
    .unwrap()
}

#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn accepted_designs_can_be_meshed() {
    let space = default_space();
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

/// The caller's check of both fitted patterns (the patterns stage's: the box mesh can be made)
/// rejects designs as `invalid_pattern` and they are drawn again.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn a_further_pattern_check_rejects_and_redraws() {
    use garmentgen_garmentcode::sampling::sample_valid_checked;
    let space = default_space();
    let (neutral, other) = (body("mean_all.yaml"), body("mean_male.yaml"));
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let few_panels = |spec: &garmentgen_pattern::Specification| {
        let n = spec.pattern.panels.len();
        if n > 6 {
            Err(format!("{n} panels"))
        } else {
            Ok(())
        }
    };
    let (mut rejected, mut accepted) = (0, 0);
    for _ in 0..12 {
        let r = sample_valid_checked(&space, &neutral, &other, &mut rng, 100, &few_panels).unwrap();
        rejected += r.rejections.get("invalid_pattern").copied().unwrap_or(0);
        if let Some(a) = r.accepted {
            accepted += 1;
            assert!(a.neutral.spec.pattern.panels.len() <= 6);
            assert!(a.other.spec.pattern.panels.len() <= 6);
        } else {
            assert!(r.last_error.unwrap().ends_with(" panels"));
        }
    }
    assert!(
        accepted > 0 && rejected > 0,
        "{accepted} accepted, {rejected} rejected"
    );
}
