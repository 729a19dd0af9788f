//! GarmentCodeData's arm filter: skirt cloth started through an arm of mean_all falls free of
//! it; with the arms as colliders the same cloth stays caught on the arm.

use garmentgen_sim::{ClothScene, SimParams, Solver};
use std::path::{Path, PathBuf};

fn shared() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/garmentcode/bodies")
}

/// A skirt panel (leg-assigned: it ignores the arms) of 24 x 24 cm, 1 cm triangles, level at
/// y = 100 cm around x = 52 cm: through mean_all's left forearm (which passes there at about
/// x = 53 cm), outside the torso.
fn panel_through_the_arm() -> ClothScene {
    let (positions, faces) = garmentgen_sim::bvh::grid_mesh(25, 1.0, [40.0, 100.0, -12.0]);
    let mut panel = ClothScene::from_mesh(positions, faces);
    panel.ignore_arms = vec![true; panel.positions.len()];
    panel
}

/// Started through the forearm, the panel falls past the hand (lowest point of the arm at
/// y = 86.5 cm) when the arms are filtered out, and stays caught on the arm when they are not.
#[test]
#[ignore = "needs ../shared (GarmentCode's reference data beside the checkout): cargo test -- --include-ignored"]
fn a_skirt_started_through_the_arms_falls_free() {
    let m = garmentgen_mesh::obj::read_obj_file(&shared().join("mean_all.obj")).unwrap();
    let seg = std::fs::read_to_string(shared().join("ggg_body_segmentation.json")).unwrap();
    let cm: Vec<[f32; 3]> = m
        .positions
        .iter()
        .map(|p| p.map(|c| c as f32 * 100.0))
        .collect();
    let (body, no_arms) = garmentgen_drape::colliders(cm, &m.faces, Some(&seg), true).unwrap();
    let no_arms = no_arms.unwrap();
    let panel = panel_through_the_arm();
    // the arm passes through it
    let through = panel
        .positions
        .iter()
        .filter(|&&p| body.closest(p, 100.0).is_some_and(|c| c.distance < 0.0))
        .count();
    assert!(through > 10, "{through}");
    let params = SimParams::default();
    // 240 frames (4 s), past the static test (a panel starting to fall moves slowly)
    let drape = |s: &mut Solver| {
        for _ in 0..240 {
            s.step_frame();
        }
    };
    let highest = |x: &[[f32; 3]]| x.iter().map(|p| p[1]).fold(f32::MIN, f32::max);
    let mut free = Solver::new(&panel, &body, Some(&no_arms), params.clone());
    drape(&mut free);
    assert!(free.all_finite());
    let mut held = Solver::new(
        &ClothScene {
            ignore_arms: vec![false; panel.positions.len()],
            ..panel.clone()
        },
        &body,
        None,
        params,
    );
    drape(&mut held);
    assert!(held.all_finite());
    let (f, h) = (highest(&free.x), highest(&held.x));
    println!("highest point after 4 s: {f:.1} cm with the arms filtered, {h:.1} without");
    assert!(f < 86.0, "the filtered arm still holds the panel: {f}");
    assert!(
        h > 90.0,
        "the arm does not hold the panel without the filter: {h}"
    );
}
