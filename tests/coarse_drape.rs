//! The coarse drape's end: it goes on past the attachments' release, released, until it is
//! static, at rest over a window (`coarse_rest_window_frames`, `coarse_rest_cm`) or at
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
fn drape(coarse_max_frames: u32, rest: Option<(u32, f32)>) -> Attempt {
    drape_with(coarse_max_frames, rest, 0)
}

fn drape_with(coarse_max_frames: u32, rest: Option<(u32, f32)>, coarse_substeps: u32) -> Attempt {
    let (coarse_rest_window_frames, coarse_rest_cm) = rest.unwrap_or((0, 0.5));
    let opts = DrapeOptions {
        threads: 1,
        time_limit_s: 600.0,
        drapes: DrapeSettings {
            backend: garmentgen_drape::Backend::Cpu,
            max_frames: MAX_FRAMES,
            attachment_frames: ATTACHMENT_FRAMES,
            coarse_max_frames,
            coarse_rest_window_frames,
            coarse_rest_cm,
            coarse_substeps,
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
        let a = drape(limit, None);
        let (coarse, _) = coarse_part(&a);
        // not static within 90 frames: the coarse drape runs to its limit, released past 40,
        // and leaves the garment's own drape a frame at least
        assert_eq!(coarse, limit.min(MAX_FRAMES - 1), "limit {limit}");
        ends.push(coarse);
    }
    assert_eq!(ends, [40, 70, 89]);
}

/// The frame the first rest window opens at: the first frame's end with the attachments
/// released (released early at frame r: they hold no more from frame r + 1; else at
/// `attachment_frames`).
fn first_free_frame(a: &Attempt) -> u32 {
    a.released_at.map_or(ATTACHMENT_FRAMES, |r| r + 1)
}

#[test]
fn a_released_coarse_drape_ends_at_the_first_window_at_rest() {
    const WINDOW: u32 = 10;
    const LIMIT: u32 = 85;
    // every vertex within 100 cm of where it was: at rest at the first window's end
    let a = drape(LIMIT, Some((WINDOW, 100.0)));
    let (coarse, _) = coarse_part(&a);
    let first_end = first_free_frame(&a) + WINDOW;
    assert!(first_end < LIMIT, "the window ends within the limit");
    assert_eq!(coarse, first_end, "at rest at the first window's end");
    // no vertex at rest (1e-6 cm): the drape runs to its limit
    let a = drape(LIMIT, Some((WINDOW, 1e-6)));
    assert_eq!(coarse_part(&a).0, LIMIT);
    // in between, it ends at a window's end, the first one with fewer than static_fraction of
    // its vertices farther than 0.3 cm from where they were at the window's start
    let a = drape(LIMIT, Some((WINDOW, 0.3)));
    let (coarse, _) = coarse_part(&a);
    let static_fraction = DrapeSettings::default().static_fraction;
    let windows: Vec<_> = a.history[..coarse as usize]
        .iter()
        .filter_map(|h| h.window_moving_fraction.map(|f| (h.frame, f)))
        .collect();
    let free = first_free_frame(&a);
    let expected: Vec<u32> = (1..)
        .map(|k| free + k * WINDOW)
        .take_while(|&f| f <= coarse)
        .collect();
    assert_eq!(
        windows.iter().map(|w| w.0).collect::<Vec<_>>(),
        expected,
        "a window every {WINDOW} frames from the release"
    );
    let at_rest = windows.iter().position(|w| w.1 < static_fraction);
    match at_rest {
        Some(i) => {
            assert_eq!(i, windows.len() - 1, "ends at the first window at rest");
            assert_eq!(windows[i].0, coarse);
        }
        None => assert_eq!(coarse, LIMIT, "never at rest: runs to the limit"),
    }
}

/// `coarse_substeps`: 0 drapes the coarse mesh at the garment's substeps (the same drape, bit
/// for bit, as naming them), another count drapes it otherwise; out of range is refused.
#[test]
fn the_coarse_drape_runs_at_its_own_substeps() {
    let substeps = DrapeSettings::default().substeps;
    let same = drape_with(60, None, 0);
    let named = drape_with(60, None, substeps);
    assert_eq!(same.coarse_frames, named.coarse_frames);
    assert!(
        same.x == named.x,
        "coarse_substeps = 0 is not the garment's substeps"
    );
    let fewer = drape_with(60, None, substeps / 2);
    assert!(
        fewer.x != same.x,
        "coarse_substeps = {} changed nothing",
        substeps / 2
    );
    let bad = DrapeSettings {
        coarse_substeps: 1001,
        ..DrapeSettings::default()
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("stages.drapes.coarse_substeps"), "{e}");
    // at its default the option is not in the parameters a drape's fingerprint hashes: drapes
    // made before it stay up to date
    let hashed = serde_json::to_value(DrapeSettings::default()).unwrap();
    assert!(hashed.get("coarse_substeps").is_none(), "{hashed}");
    let five = DrapeSettings {
        coarse_substeps: 5,
        ..DrapeSettings::default()
    };
    assert_eq!(serde_json::to_value(five).unwrap()["coarse_substeps"], 5);
}
