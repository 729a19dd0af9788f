//! A drape is a function of its inputs and the thread count: a garment of the real-garment set
//! draped with the pipeline's retry policy twice gives the same attempts bit for bit, and its
//! second attempt (under the retry's speed limit) is bit for bit the drape of the same garment
//! started alone under that limit. Each on one thread and on two.

use garmentgen::bench_garments::{prepare_garment, DrapeOptions};
use garmentgen_drape::{attempt, drape, Attempt, DrapeControl, DrapeSettings, Unlimited};
use std::path::Path;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

fn model() -> garmentgen_body::BodyModel {
    garmentgen_body::BodyModel::from_bytes(garmentgen_stage_bodies::EMBEDDED_MODEL).unwrap()
}

/// The pipeline's settings with a frame limit too short to settle in, so that the first attempt
/// fails GarmentCodeData's checks and the retry runs: a coarse drape of at most 40 frames (the
/// attachments' limit), then the garment's own for the rest.
fn options() -> DrapeOptions {
    DrapeOptions {
        threads: 1,
        time_limit_s: 600.0,
        drapes: DrapeSettings {
            backend: garmentgen_drape::Backend::Cpu,
            max_frames: 90,
            attachment_frames: 40,
            coarse_max_frames: 40,
            ..DrapeSettings::default()
        },
        meshes: garmentgen_boxmesh::BoxMeshParams::default(),
        qc: garmentgen_quality::Thresholds::default(),
    }
}

fn bits(a: &Attempt) -> Vec<u32> {
    a.x.iter().flatten().map(|c| c.to_bits()).collect()
}

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn second_phase_ran(a: &Attempt) -> bool {
    a.coarse_frames
        .is_some_and(|c| c <= 40 && a.frames >= c + 40)
}

#[test]
fn a_retried_drape_is_the_same_every_time_and_alone() {
    let set = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench/garments");
    let opts = options();
    let settings = &opts.drapes;
    assert!(settings.coarse_first() && settings.retry_max_velocity_cm_s > 0.0);
    for threads in [1, 2] {
        let (retried, again, alone) = on_threads(threads, || {
            let mut g = prepare_garment(&model(), &set, "design_00252_random", &opts).unwrap();
            let retried = drape(settings, &mut g.setup, &Unlimited).unwrap();
            let again = drape(settings, &mut g.setup, &Unlimited).unwrap();
            // the second attempt's conditions from the start, in a setup of its own
            let mut fresh = prepare_garment(&model(), &set, "design_00252_random", &opts).unwrap();
            fresh.setup.sim.max_velocity_cm_s = settings.retry_max_velocity_cm_s;
            let alone = attempt(settings, &fresh.setup, &Unlimited).unwrap();
            (retried, again, alone)
        });
        assert!(
            second_phase_ran(&retried.kept),
            "the garment's own drape ran"
        );
        assert_eq!(
            retried.attempts(),
            2,
            "90 frames are too few: the drape is retried"
        );
        let second = retried.other.as_ref().expect("the attempt not kept");
        // neither settles in 90 frames: the first is kept, the second is the other
        assert_eq!(retried.kept.max_velocity_cm_s, 25.0);
        assert_eq!(second.max_velocity_cm_s, 15.0);
        assert_eq!(bits(&retried.kept), bits(&again.kept), "{threads} threads");
        assert_eq!(
            bits(second),
            bits(again.other.as_ref().unwrap()),
            "{threads} threads"
        );
        assert_eq!(
            bits(second),
            bits(&alone),
            "{threads} threads: retry against alone"
        );
        assert_eq!(
            (second.frames, second.self_crossings, second.body_crossings),
            (alone.frames, alone.self_crossings, alone.body_crossings)
        );
        assert_ne!(bits(&retried.kept), bits(second), "the speed limit matters");
        assert!(retried.kept.x.iter().flatten().all(|c| c.is_finite()));
    }
}

/// A time limit that runs short during the retry: 1000 s left until the retry's tenth frame,
/// then half a second (inside the retry's reserve, while the limit itself has not passed).
struct ShortForTheRetry {
    retry_frames: AtomicU32,
}

impl DrapeControl for ShortForTheRetry {
    fn is_cancelled(&self) -> bool {
        false
    }
    fn time_left(&self) -> Option<Duration> {
        Some(if self.retry_frames.load(Ordering::Relaxed) >= 10 {
            Duration::from_millis(500)
        } else {
            Duration::from_secs(1000)
        })
    }
    fn frame(&self, attempt: u32, _stats: &garmentgen_sim::FrameStats) {
        if attempt == 2 {
            self.retry_frames.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// A retry that runs into the time kept for writing stops there and gives the first attempt,
/// bit for bit, with the reason; it does not lose the drape already made.
#[test]
fn a_retry_out_of_time_keeps_the_first_attempt() {
    let set = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench/garments");
    let opts = options();
    let settings = &opts.drapes;
    let mut g = prepare_garment(&model(), &set, "design_00252_random", &opts).unwrap();
    let first = attempt(settings, &g.setup, &Unlimited).unwrap();
    let control = ShortForTheRetry {
        retry_frames: AtomicU32::new(0),
    };
    let d = drape(settings, &mut g.setup, &control).expect("the first attempt is kept");
    let frames = control.retry_frames.load(Ordering::Relaxed);
    assert!(
        (10..=12).contains(&frames),
        "the retry stopped at once: {frames} frames"
    );
    let why = d.retry_error.as_deref().expect("the retry's reason");
    assert!(why.contains("the retry stopped"), "{why}");
    assert_eq!(d.attempts(), 2);
    assert!(d.first_attempt.is_none() && d.other.is_none());
    assert_eq!(bits(&d.kept), bits(&first), "the first attempt, unchanged");
    assert_eq!(d.kept.max_velocity_cm_s, 25.0);
    // the speed limit of the setup is restored for whoever drapes it next
    assert_eq!(g.setup.sim.max_velocity_cm_s, 25.0);
}

/// With `retry_without_coarse` the second attempt drapes the garment's own mesh from the start
/// (no coarse frames), bit for bit as the same garment started alone without a coarse drape
/// under the retry's speed limit; the setup keeps its coarse cloth for the next drape.
#[test]
fn a_retry_without_the_coarse_drape_drapes_the_garment_alone() {
    let set = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bench/garments");
    let mut opts = options();
    opts.drapes.retry_without_coarse = true;
    let settings = &opts.drapes;
    let mut g = prepare_garment(&model(), &set, "design_00252_random", &opts).unwrap();
    let d = drape(settings, &mut g.setup, &Unlimited).unwrap();
    assert_eq!(
        d.attempts(),
        2,
        "90 frames are too few: the drape is retried"
    );
    // the retry is the attempt under its speed limit, kept or not
    let other = d.other.as_ref().expect("both attempts");
    let (first, second) = if d.kept.max_velocity_cm_s == settings.retry_max_velocity_cm_s {
        (other, &d.kept)
    } else {
        (&d.kept, other)
    };
    assert!(
        first.coarse_frames.is_some(),
        "the first attempt drapes coarse first"
    );
    assert_eq!(
        second.coarse_frames, None,
        "the retry drapes the garment alone"
    );
    assert_eq!(first.max_velocity_cm_s, 25.0);
    assert!(g.setup.coarse.is_some(), "the setup keeps its coarse cloth");
    let mut fresh = prepare_garment(&model(), &set, "design_00252_random", &opts).unwrap();
    fresh.setup.coarse = None;
    fresh.setup.sim.max_velocity_cm_s = settings.retry_max_velocity_cm_s;
    let alone = attempt(settings, &fresh.setup, &Unlimited).unwrap();
    assert_eq!(bits(second), bits(&alone));
    // off (the default), the option is not in the parameters a drape's fingerprint hashes:
    // drapes made before it stay up to date
    let hashed = serde_json::to_value(DrapeSettings::default()).unwrap();
    assert!(hashed.get("retry_without_coarse").is_none(), "{hashed}");
    assert_eq!(
        serde_json::to_value(settings).unwrap()["retry_without_coarse"],
        true
    );
}
