//! Running a drape: one attempt on the CPU or GPU backend, and the retry policy (a drape that
//! fails GarmentCodeData's checks is draped once more under a lower speed limit when there is
//! time for it).

use garmentgen_sim::gpu::GpuSolver;
use garmentgen_sim::{FrameStats, Outcome, Solver};
use std::time::{Duration, Instant};

use crate::{DrapeError, DrapeSettings, DrapeSetup};

/// What a drape may ask of whoever runs it: whether to stop now, and how much time is left
/// under its time limit (None: no limit).
pub trait DrapeControl: Sync {
    fn is_cancelled(&self) -> bool;
    fn time_left(&self) -> Option<Duration>;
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
    pub x: Vec<[f32; 3]>,
    pub outcome: Outcome,
    pub history: Vec<FrameStats>,
    pub frames: u32,
    /// Wall time of the simulations (both attempts, for a kept drape that had two).
    pub time_s: f64,
    pub backend: String,
    pub max_velocity: f32,
    pub stretch_residual: (f32, f32),
    pub clearance: f32,
    pub inside: usize,
    pub body_crossings: usize,
    pub self_crossings: usize,
    pub start_self_crossings: Option<usize>,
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
            self.max_velocity,
            self.time_s
        )
    }
}

/// A finished drape: the attempt kept and, when there were two, the first one's summary and
/// history.
pub struct Drape {
    pub kept: Attempt,
    pub first_attempt: Option<String>,
    /// The frames of the attempt not kept, when there were two.
    pub other_history: Vec<FrameStats>,
}

impl Drape {
    pub fn attempts(&self) -> u32 {
        1 + self.first_attempt.is_some() as u32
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
/// at least what the first took (a second attempt cut off by the time limit would lose the first
/// drape too); the second is kept when it passes, else the first.
pub fn drape(
    settings: &DrapeSettings,
    setup: &mut DrapeSetup,
    control: &dyn DrapeControl,
) -> Result<Drape, DrapeError> {
    let first = attempt(settings, setup, control)?;
    let retry = settings.retry_max_velocity_cm_s;
    let time_for_retry = control
        .time_left()
        .is_none_or(|left| left.as_secs_f64() >= first.time_s);
    if !(retry > 0.0 && !passes(settings, &first) && time_for_retry) {
        return Ok(Drape {
            kept: first,
            first_attempt: None,
            other_history: Vec::new(),
        });
    }
    let first_speed = setup.sim.max_velocity;
    setup.sim.max_velocity = retry;
    let second = attempt(settings, setup, control);
    setup.sim.max_velocity = first_speed;
    let second = second?;
    let summary = first.summary();
    Ok(if passes(settings, &second) {
        Drape {
            other_history: first.history.clone(),
            kept: second.with_time_of(&first),
            first_attempt: Some(summary),
        }
    } else {
        Drape {
            other_history: second.history.clone(),
            kept: first.with_time_of(&second),
            first_attempt: Some(summary),
        }
    })
}

/// Drapes `setup` once from the start, on the backend of `settings`.
pub fn attempt(
    settings: &DrapeSettings,
    setup: &DrapeSetup,
    control: &dyn DrapeControl,
) -> Result<Attempt, DrapeError> {
    let solver = setup.solver();
    let (solver, outcome, history, time_s, backend) = match settings.backend.as_str() {
        "cpu" => run_cpu(solver, control),
        want => match GpuSolver::with_adapter_choice(solver, want == "gpu") {
            Ok(mut gpu) => {
                let t = Instant::now();
                let (outcome, history) = gpu.run(|_| control.is_cancelled());
                let backend = format!("gpu: {}", gpu.adapter);
                (
                    gpu.host,
                    outcome,
                    history,
                    t.elapsed().as_secs_f64(),
                    backend,
                )
            }
            Err(e) if want == "auto" => {
                static SAID: std::sync::Once = std::sync::Once::new();
                SAID.call_once(|| eprintln!("drapes: {e}; using the CPU backend"));
                run_cpu(setup.solver(), control)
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
            frame: solver.frame,
            max_velocity: setup.sim.max_velocity,
        });
    }
    let t = Instant::now();
    let (clearance, inside) = solver.body_clearance();
    let (body_crossings, self_crossings) = solver.intersection_counts();
    let stretch_residual = solver.stretch_residual();
    Ok(Attempt {
        outcome,
        history,
        frames: solver.frame,
        time_s,
        backend,
        max_velocity: setup.sim.max_velocity,
        stretch_residual,
        clearance,
        inside,
        body_crossings,
        self_crossings,
        start_self_crossings: solver.start_self_crossings(),
        counts_s: t.elapsed().as_secs_f64(),
        x: solver.x.clone(),
    })
}

type CpuDrape<'a> = (Solver<'a>, Outcome, Vec<FrameStats>, f64, String);

fn run_cpu<'a>(mut solver: Solver<'a>, control: &dyn DrapeControl) -> CpuDrape<'a> {
    let t = Instant::now();
    let (outcome, history) = solver.run(|_| control.is_cancelled());
    (
        solver,
        outcome,
        history,
        t.elapsed().as_secs_f64(),
        "cpu".into(),
    )
}
