//! The coarse drape's end: it goes on past the attachments' release, released, until it is
//! static, settled (fewer than `coarse_settled_fraction` of its vertices moving) or at
//! `coarse_max_frames`, and the garment's own drape takes over from there within `max_frames`.

use garmentgen::bench_garments::{prepare_garment, DrapeOptions};
use garmentgen_drape::{attempt, Attempt, DrapeSettings, Unlimited};
use std::path::Path;

fn model() -> garmentgen_body::BodyModel {
    garmentgen_body::BodyModel::from_bytes(garmentgen_stage_bodies::EMBEDDED_MODEL).unwrap()
}

const ATTACHMENT_FRAMES: u32 = 40;
const MAX_FRAMES: u32 = 90;

/// A small skirt of the real-garment set (992 vertices) that is not static within 90 frames:
/// attachments released at frame 40 at the latest.
fn drape(coarse_max_frames: u32, coarse_settled_fraction: f32) -> Attempt {
    let opts = DrapeOptions {
        threads: 1,
        time_limit_s: 600.0,
        drapes: DrapeSettings {
            backend: garmentgen_drape::Backend::Cpu,
            max_frames: MAX_FRAMES,
            attachment_frames: ATTACHMENT_FRAMES,
            coarse_max_frames,
            coarse_settled_fraction,
            retry_max_velocity_cm_s: 0.0,
            ..DrapeSettings::default()
        },
        meshes: garmentgen_boxmesh::BoxMeshParams::default(),
        qc: garmentgen_quality::Thresholds::default(),
    };
    let set = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench/garments");
    let g = prepare_garment(&model(), &set, "design_00252_random", &opts).unwrap();
    let a = attempt(&opts.drapes, &g.setup, &Unlimited).unwrap();
    assert!(a.x.iter().flatten().all(|c| c.is_finite()));
    a
}

/// The coarse drape's frames and the first frame at which it may end (5 after the release).
fn coarse_part(a: &Attempt) -> (u32, u32) {
    let coarse = a.coarse_frames.expect("a coarse drape");
    assert!(a.frames > coarse, "the garment's own drape ran");
    // released early (static under them) or at attachment_frames
    let released = a.released_at.unwrap_or(ATTACHMENT_FRAMES);
    assert!(released <= ATTACHMENT_FRAMES, "released at {released}");
    (coarse, released + 5)
}

#[test]
fn the_coarse_drape_goes_on_released_up_to_its_own_limit() {
    let mut ends = Vec::new();
    for limit in [40, 70, 200] {
        let a = drape(limit, 0.0);
        let (coarse, _) = coarse_part(&a);
        // not static within 90 frames: the coarse drape runs to its limit, released past 40,
        // and leaves the garment's own drape a frame at least
        assert_eq!(coarse, limit.min(MAX_FRAMES - 1), "limit {limit}");
        ends.push(coarse);
    }
    assert_eq!(ends, [40, 70, 89]);
}

#[test]
fn a_released_coarse_drape_ends_at_its_first_settled_frame() {
    let mut settled_early = 0;
    for fraction in [0.3, 0.6, 0.9] {
        let a = drape(80, fraction);
        let (coarse, from) = coarse_part(&a);
        // the coarse frames, numbered from 1, are the history's first ones
        let moving = |frame: u32| a.history[frame as usize - 1].moving_fraction;
        assert_eq!(a.history[coarse as usize - 1].frame, coarse);
        let first_settled = (from..=coarse).find(|&f| moving(f) < fraction);
        match first_settled {
            Some(f) => {
                assert_eq!(coarse, f, "fraction {fraction}: ends where it settles");
                settled_early += 1;
            }
            None => assert_eq!(coarse, 80, "fraction {fraction}: never settled, runs on"),
        }
    }
    assert!(
        settled_early > 0,
        "no coarse drape settled: the test shows nothing"
    );
}
