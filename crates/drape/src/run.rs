//! Running a drape: one attempt on the CPU or GPU backend, and the retry policy (a drape that
//! fails GarmentCodeData's checks is draped once more under a lower speed limit when there is
//! time for it).

use garmentgen_sim::gpu::GpuSolver;
use garmentgen_sim::{FrameStats, Outcome, Solver};
use std::time::{Duration, Instant};

use crate::{Backend, DrapeError, DrapeSettings, DrapeSetup};

/// What a drape may ask of whoever runs it: whether to stop now, and how much time is left
/// under its time limit (None: no limit).
pub trait DrapeControl: Sync {
    /// Whether to stop now (the drape ends with [`crate::DrapeError::Cancelled`]).
    fn is_cancelled(&self) -> bool;
    /// The time left under the drape's time limit (None: no limit).
    fn time_left(&self) -> Option<Duration>;
    /// Sees every frame as it ends (attempt 1 or 2), also of a drape that is then cancelled.
    fn frame(&self, _attempt: u32, _stats: &FrameStats) {}
}

/// No limit, never cancelled.
pub struct Unlimited;

impl DrapeControl for Unlimited {
    fn is_cancelled(&self) -> bool {
        false
    }
    fn time_left(&self) -> Option<Duration> {
        None
    }
}

/// One drape from the start, with what the tables report of it.
pub struct Attempt {
    /// The drape's vertex positions at its end (cm).
    pub x: Vec<[f32; 3]>,
    /// How the garment's own drape ended (static, or not by its frame limit).
    pub outcome: Outcome,
    /// Every frame's numbers, the coarse drape's first.
    pub history: Vec<FrameStats>,
    /// Frames in all, the coarse drape's included.
    pub frames: u32,
    /// Frames of the coarse drape among them (None without one).
    pub coarse_frames: Option<u32>,
    /// Wall time of the simulations (both attempts, for a kept drape that had two).
    pub time_s: f64,
    /// The backend that ran it, as drapes.parquet names it.
    pub backend: String,
    /// The speed limit it ran under (cm/s).
    pub max_velocity_cm_s: f32,
    /// The springs' relative stretch at the end: (rms, max) of (length - rest) / rest.
    pub stretch_residual: (f32, f32),
    /// The smallest signed distance of a vertex to the body surface at the end (cm), and how
    /// many vertices are inside the body.
    pub clearance: f32,
    /// Vertices inside the body at the end.
    pub inside: usize,
    /// GarmentCodeData's counts at the end: garment edges through the body, and through a
    /// garment triangle not their own.
    pub body_crossings: usize,
    /// Garment edges through a garment triangle not their own.
    pub self_crossings: usize,
    /// Garment edges through the garment at the first self-contact search (the box mesh's own
    /// tangles; None without self-collision).
    pub start_self_crossings: Option<usize>,
    /// The frame the attachments were released at because the garment was static under them
    /// (None: held to their frame limit, or none).
    pub released_at: Option<u32>,
    /// Wall time of the final counts (intersections, clearance, residual), s.
    pub counts_s: f64,
}

impl Attempt {
    /// This attempt, reporting the simulation time of `other` too.
    fn with_time_of(mut self, other: &Attempt) -> Self {
        self.time_s += other.time_s;
        self.counts_s += other.counts_s;
        self
    }

    /// One line for `first_attempt`.
    pub fn summary(&self) -> String {
        format!(
            "{}, {} frames, body {}, self {}, speed limit {} cm/s, {:.1} s",
            if self.outcome == Outcome::Static {
                "static"
            } else {
                "not_static"
            },
            self.frames,
            self.body_crossings,
            self.self_crossings,
            self.max_velocity_cm_s,
            self.time_s
        )
    }
}

/// A finished drape: the attempt kept and, when there were two, the first one's summary and
/// the attempt not kept.
pub struct Drape {
    /// The attempt kept: the retry when it passed GarmentCodeData's checks, else the first.
    pub kept: Attempt,
    /// With a retry: the first attempt's summary ([`Attempt::summary`]).
    pub first_attempt: Option<String>,
    /// The attempt not kept, when there were two.
    pub other: Option<Attempt>,
    /// Why a retry that was started gave no drape (it ran into the time reserve or diverged):
    /// the first attempt is then kept.
    pub retry_error: Option<String>,
}

impl Drape {
    /// 1, or 2 when a retry was started.
    pub fn attempts(&self) -> u32 {
        1 + (self.first_attempt.is_some() || self.retry_error.is_some()) as u32
    }
}

/// The share of the time left when a retry starts that it leaves for writing the drape kept
/// (at least [`RETRY_RESERVE_MIN_S`]): a retry still running then stops, and the first attempt
/// is kept, so that a retry never costs the drape already made.
pub const RETRY_RESERVE_SHARE: f64 = 0.05;
/// The least time a retry leaves for writing the drape kept (s).
pub const RETRY_RESERVE_MIN_S: f64 = 1.0;

/// The control of a retry: its caller's, and stopped once only the reserve is left of the
/// caller's time (the reserve fixed when the retry starts).
struct RetryControl<'c> {
    caller: &'c dyn DrapeControl,
    reserve: Option<Duration>,
}

impl RetryControl<'_> {
    fn new(caller: &dyn DrapeControl) -> RetryControl<'_> {
        let reserve = caller.time_left().map(|left| {
            let left = left.as_secs_f64();
            Duration::from_secs_f64(
                (left * RETRY_RESERVE_SHARE)
                    .max(RETRY_RESERVE_MIN_S)
                    .min(left),
            )
        });
        RetryControl { caller, reserve }
    }

    fn out_of_time(&self) -> bool {
        match (self.caller.time_left(), self.reserve) {
            (Some(left), Some(reserve)) => left <= reserve,
            _ => false,
        }
    }
}

impl DrapeControl for RetryControl<'_> {
    fn is_cancelled(&self) -> bool {
        self.caller.is_cancelled() || self.out_of_time()
    }
    fn time_left(&self) -> Option<Duration> {
        let left = self.caller.time_left()?;
        Some(left.saturating_sub(self.reserve.unwrap_or_default()))
    }
    fn frame(&self, attempt: u32, stats: &FrameStats) {
        self.caller.frame(attempt, stats)
    }
}

/// Whether a drape passes the retry test (GarmentCodeData's checks).
pub fn passes(settings: &DrapeSettings, a: &Attempt) -> bool {
    a.outcome == Outcome::Static
        && a.body_crossings as u64 <= settings.retry_max_body_intersections
        && a.self_crossings as u64 <= settings.retry_max_self_intersections
}

/// Drapes `setup` with the retry policy of `settings`: a drape that fails GarmentCodeData's
/// checks is draped again from the start under `retry_max_velocity_cm_s`, when the time left is
/// at least what the first took; the second is kept when it passes, else the first. A retry
/// that runs into the time reserve (`RETRY_RESERVE_SHARE`, 5 % of the time left at its start)
/// or diverges stops, and the first attempt is kept, with the reason in `retry_error`.
pub fn drape(
    settings: &DrapeSettings,
    setup: &mut DrapeSetup,
    control: &dyn DrapeControl,
) -> Result<Drape, DrapeError> {
    let first = attempt_numbered(settings, setup, control, 1)?;
    let retry = settings.retry_max_velocity_cm_s;
    let time_for_retry = control
        .time_left()
        .is_none_or(|left| left.as_secs_f64() >= first.time_s);
    if !(retry > 0.0 && !passes(settings, &first) && time_for_retry) {
        return Ok(Drape {
            kept: first,
            first_attempt: None,
            other: None,
            retry_error: None,
        });
    }
    let first_speed = setup.sim.max_velocity_cm_s;
    setup.sim.max_velocity_cm_s = retry;
    let coarse = if settings.retry_without_coarse {
        setup.coarse.take()
    } else {
        None
    };
    let retry_control = RetryControl::new(control);
    let started = Instant::now();
    let second = attempt_numbered(settings, setup, &retry_control, 2);
    setup.sim.max_velocity_cm_s = first_speed;
    if coarse.is_some() {
        setup.coarse = coarse;
    }
    let retry_error = match &second {
        Err(DrapeError::Cancelled) if !control.is_cancelled() && retry_control.out_of_time() => {
            Some(format!(
                "the retry stopped after {:.1} s, with {:.1} s left of the time limit kept to \
                 write the first attempt",
                started.elapsed().as_secs_f64(),
                control.time_left().map_or(0.0, |d| d.as_secs_f64())
            ))
        }
        Err(e @ DrapeError::Diverged { .. }) => Some(format!("the retry failed: {e}")),
        _ => None,
    };
    if let Some(retry_error) = retry_error {
        let mut kept = first;
        kept.time_s += started.elapsed().as_secs_f64();
        return Ok(Drape {
            kept,
            first_attempt: None,
            other: None,
            retry_error: Some(retry_error),
        });
    }
    let second = second?;
    let summary = first.summary();
    let (kept, other) = if passes(settings, &second) {
        (second.with_time_of(&first), first)
    } else {
        (first.with_time_of(&second), second)
    };
    Ok(Drape {
        kept,
        first_attempt: Some(summary),
        other: Some(other),
        retry_error: None,
    })
}

/// Drapes `setup` once from the start, on the backend of `settings`.
pub fn attempt(
    settings: &DrapeSettings,
    setup: &DrapeSetup,
    control: &dyn DrapeControl,
) -> Result<Attempt, DrapeError> {
    attempt_numbered(settings, setup, control, 1)
}

fn attempt_numbered(
    settings: &DrapeSettings,
    setup: &DrapeSetup,
    control: &dyn DrapeControl,
    number: u32,
) -> Result<Attempt, DrapeError> {
    let mut history = Vec::new();
    let mut time_s = 0.0;
    // a coarse drape first: the garment starts from its shape, released, with gravity on
    let mut coarse_end = None;
    if let Some(c) = &setup.coarse {
        // the coarse drape ends static, at rest over a window or at its frame limit
        let make = || {
            let mut solver = setup.coarse_solver().expect("a coarse cloth");
            // (and leaves the garment's own drape a frame at least, within max_frames)
            let limit = settings.max_frames.saturating_sub(1).max(1);
            solver.params.max_frames = limit.min(settings.coarse_max_frames);
            solver.params.rest_window_frames = settings.coarse_rest_window_frames;
            solver.params.rest_cm = settings.coarse_rest_cm;
            // (0: the garment's own, as the solver's parameters have them)
            if settings.coarse_substeps > 0 {
                solver.params.substeps = settings.coarse_substeps;
            }
            solver
        };
        let phase = run_phase(settings, setup, &make, control, number, 0)?;
        time_s += phase.time_s;
        history.extend(phase.history);
        let x =
            garmentgen_boxmesh::embed::carry_over(&c.embedding, &c.scene.faces, &phase.solver.x);
        coarse_end = Some((phase.solver.frame, phase.solver.released_at, x));
    }
    let offset = coarse_end.as_ref().map_or(0, |c| c.0);
    let make = || {
        let mut solver = setup.solver();
        if let Some((_, _, x)) = &coarse_end {
            solver.x = x.clone();
            solver.release_attachments();
            solver.params.zero_gravity_frames = 0;
            solver.params.max_frames = settings.max_frames.saturating_sub(offset).max(1);
        }
        solver
    };
    let phase = run_phase(settings, setup, &make, control, number, offset)?;
    time_s += phase.time_s;
    history.extend(phase.history);
    let solver = phase.solver;
    let t = Instant::now();
    let (clearance, inside) = solver.body_clearance();
    let (body_crossings, self_crossings) = solver.intersection_counts();
    let stretch_residual = solver.stretch_residual();
    Ok(Attempt {
        outcome: phase.outcome,
        history,
        frames: offset + solver.frame,
        coarse_frames: coarse_end.as_ref().map(|c| c.0),
        time_s,
        backend: phase.backend,
        max_velocity_cm_s: setup.sim.max_velocity_cm_s,
        stretch_residual,
        clearance,
        inside,
        body_crossings,
        self_crossings,
        start_self_crossings: solver.start_self_crossings(),
        released_at: coarse_end.map_or(solver.released_at, |c| c.1),
        counts_s: t.elapsed().as_secs_f64(),
        x: solver.x.clone(),
    })
}

/// One solver run to its end, on the backend of `settings`.
struct Phase<'a> {
    solver: Solver<'a>,
    outcome: Outcome,
    history: Vec<FrameStats>,
    time_s: f64,
    backend: String,
}

/// Runs `solver` to static equilibrium, its frame limit or cancellation; its frames are
/// numbered from `offset` on (after a coarse drape). A cancelled or diverged run is an error.
fn run_phase<'a>(
    settings: &DrapeSettings,
    setup: &DrapeSetup,
    make: &dyn Fn() -> Solver<'a>,
    control: &dyn DrapeControl,
    number: u32,
    offset: u32,
) -> Result<Phase<'a>, DrapeError> {
    let renumbered = |st: &FrameStats| FrameStats {
        frame: st.frame + offset,
        ..*st
    };
    let stop = |st: &FrameStats| {
        control.frame(number, &renumbered(st));
        control.is_cancelled()
    };
    let t = Instant::now();
    let (solver, outcome, history, backend) = match settings.backend {
        Backend::Cpu => run_cpu(make(), stop),
        want => match GpuSolver::with_adapter_choice(make(), want == Backend::Gpu) {
            Ok(mut gpu) => {
                let (outcome, history) = gpu.run(stop);
                let backend = format!("gpu: {}", gpu.adapter);
                (gpu.host, outcome, history, backend)
            }
            Err(e) if want == Backend::Auto => {
                static SAID: std::sync::Once = std::sync::Once::new();
                SAID.call_once(|| eprintln!("drapes: {e}; using the CPU backend"));
                // the solver went into the failed GPU setup: a fresh one
                run_cpu(make(), stop)
            }
            Err(e) => {
                return Err(DrapeError::Backend(format!(
                    "stages.drapes.backend = \"gpu\": {e}"
                )))
            }
        },
    };
    if control.is_cancelled() {
        return Err(DrapeError::Cancelled);
    }
    if !solver.all_finite() {
        return Err(DrapeError::Diverged {
            frame: solver.frame + offset,
            max_velocity_cm_s: setup.sim.max_velocity_cm_s,
        });
    }
    Ok(Phase {
        solver,
        outcome,
        history: history.iter().map(renumbered).collect(),
        time_s: t.elapsed().as_secs_f64(),
        backend,
    })
}

fn run_cpu<'a>(
    mut solver: Solver<'a>,
    stop: impl FnMut(&FrameStats) -> bool,
) -> (Solver<'a>, Outcome, Vec<FrameStats>, String) {
    let (outcome, history) = solver.run(stop);
    (solver, outcome, history, "cpu".into())
}
