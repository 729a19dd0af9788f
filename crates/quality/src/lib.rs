//! Quality control of draped garments: the checks a data point must pass and, when it fails,
//! why, in GarmentCodeData's terms.
//!
//! GarmentCodeData (`simulation.py`) keeps a drape when it reached static equilibrium within its
//! frame limit and when at most 35 garment edges cross the body and at most 300 cross the
//! garment itself. It cannot see a garment that slid off: a skirt that settled on the floor with
//! no intersection passes. Here a drape whose attached edges (a waistband, a strapless top's
//! upper edge) end more than `max_slide_cm` below the level they were held at fails too.
//!
//! Nothing here reads files: the caller measures, this crate judges.

#![warn(missing_docs)]

/// Why a data point is rejected. The keys are GarmentCodeData's fail keys where it has one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Reason {
    /// The box mesh could not be made (any of GarmentCodeData's meshing keys).
    MeshGeneration,
    /// The drape passed the runner's time limit per sample.
    SimulationTimeout,
    /// A position or velocity became NaN or infinite.
    NonFinite,
    /// The drape failed otherwise (an error or a panic).
    Crashes,
    /// Not static when the frame limit was reached.
    StaticEquilibrium,
    /// The attached edges ended more than the limit below their attachment level.
    SlidDown,
    /// More garment edges through the body than the limit.
    ClothBodyIntersection,
    /// More garment edges through the garment than the limit.
    ClothSelfIntersection,
}

impl Reason {
    /// Every reason, in the order the checks are made (upstream failures first).
    pub const ALL: [Reason; 8] = [
        Reason::MeshGeneration,
        Reason::SimulationTimeout,
        Reason::NonFinite,
        Reason::Crashes,
        Reason::StaticEquilibrium,
        Reason::SlidDown,
        Reason::ClothBodyIntersection,
        Reason::ClothSelfIntersection,
    ];

    /// The name in qc.parquet (GarmentCodeData's key where there is one).
    pub fn key(self) -> &'static str {
        match self {
            Reason::MeshGeneration => "mesh_generation",
            Reason::SimulationTimeout => "simulation_timeout",
            Reason::NonFinite => "non_finite",
            Reason::Crashes => "crashes",
            Reason::StaticEquilibrium => "static_equilibrium",
            Reason::SlidDown => "slid_down",
            Reason::ClothBodyIntersection => "cloth_body_intersection",
            Reason::ClothSelfIntersection => "cloth_self_intersection",
        }
    }

    /// The reason whose [`Reason::key`] is `key`.
    pub fn from_key(key: &str) -> Option<Reason> {
        Reason::ALL.into_iter().find(|r| r.key() == key)
    }

    /// One line for documentation.
    pub fn doc(self) -> &'static str {
        match self {
            Reason::MeshGeneration => "the box mesh could not be made",
            Reason::SimulationTimeout => "the drape passed runner.sample_timeout_s",
            Reason::NonFinite => "a position or velocity became NaN or infinite",
            Reason::Crashes => "the drape failed with an error or a panic",
            Reason::StaticEquilibrium => "not static within the frame limit",
            Reason::SlidDown => {
                "the attached edges ended more than max_slide_cm below their attachment level"
            }
            Reason::ClothBodyIntersection => {
                "more than max_body_intersections garment edges through the body"
            }
            Reason::ClothSelfIntersection => {
                "more than max_self_intersections garment edges through the garment"
            }
        }
    }
}

/// The limits of a drape that is kept. Defaults: GarmentCodeData's, and a slide of 20 cm (about
/// the waist-to-hip distance: a skirt resting on the hips is kept, one that fell past them is not).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thresholds {
    /// A drape not static at its frame limit is rejected.
    pub require_static: bool,
    /// At most this many garment edges through the body.
    pub max_body_intersections: u64,
    /// At most this many garment edges through the garment.
    pub max_self_intersections: u64,
    /// cm; infinite: no slide check (GarmentCodeData's behaviour).
    pub max_slide_cm: f64,
}

impl Thresholds {
    /// GarmentCodeData's own limits (its QC, the success of its study): static, at most 35
    /// garment edges through the body and 300 through the garment, no slide check.
    pub fn garmentcodedata() -> Self {
        Self {
            require_static: true,
            max_body_intersections: 35,
            max_self_intersections: 300,
            max_slide_cm: f64::INFINITY,
        }
    }
}

impl Default for Thresholds {
    fn default() -> Self {
        Self {
            max_slide_cm: 20.0,
            ..Self::garmentcodedata()
        }
    }
}

/// What was measured on a finished drape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrapeMeasures {
    /// Reached static equilibrium before the frame limit.
    pub is_static: bool,
    /// Garment edges through the body.
    pub body_intersections: u64,
    /// Garment edges through a garment triangle not their own.
    pub self_intersections: u64,
    /// How far (cm) the attached edges ended below their attachment level, the largest over
    /// the attachments that hold an edge up (None: no such attachment).
    pub slide_cm: Option<f64>,
    /// Garment vertices with a non-finite coordinate.
    pub non_finite_vertices: usize,
}

/// The checks a finished drape fails, in check order (empty: accepted).
pub fn judge(m: &DrapeMeasures, t: &Thresholds) -> Vec<Reason> {
    let mut out = Vec::new();
    if m.non_finite_vertices > 0 {
        // nothing else measured on such a drape means anything
        return vec![Reason::NonFinite];
    }
    if t.require_static && !m.is_static {
        out.push(Reason::StaticEquilibrium);
    }
    // a NaN slide fails too
    if m.slide_cm.is_some_and(|s| s.is_nan() || s > t.max_slide_cm) {
        out.push(Reason::SlidDown);
    }
    if m.body_intersections > t.max_body_intersections {
        out.push(Reason::ClothBodyIntersection);
    }
    if m.self_intersections > t.max_self_intersections {
        out.push(Reason::ClothSelfIntersection);
    }
    out
}

/// How far (cm) held vertices ended below where they were held: below their attachment level,
/// or below where they started when they started lower (a low-waisted design is pulled up while
/// attached and may settle back to its own height, which is no slide). That is
/// `min(level, mean start height) - mean final height` (negative: above). None without
/// vertices; NaN heights give NaN, which the slide check rejects.
pub fn slide_below(
    level_cm: f64,
    start_heights_cm: impl IntoIterator<Item = f64>,
    final_heights_cm: impl IntoIterator<Item = f64>,
) -> Option<f64> {
    let start = mean(start_heights_cm)?;
    let end = mean(final_heights_cm)?;
    Some(level_cm.min(start) - end)
}

fn mean(values: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for v in values {
        sum += v;
        n += 1;
    }
    (n > 0).then(|| sum / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn good() -> DrapeMeasures {
        DrapeMeasures {
            is_static: true,
            body_intersections: 35,
            self_intersections: 300,
            slide_cm: Some(19.9),
            non_finite_vertices: 0,
        }
    }

    #[test]
    fn garmentcode_limits_are_inclusive() {
        assert!(judge(&good(), &Thresholds::default()).is_empty());
        let m = DrapeMeasures {
            body_intersections: 36,
            self_intersections: 301,
            ..good()
        };
        assert_eq!(
            judge(&m, &Thresholds::default()),
            [Reason::ClothBodyIntersection, Reason::ClothSelfIntersection]
        );
    }

    #[test]
    fn every_failing_check_is_reported_in_order() {
        let m = DrapeMeasures {
            is_static: false,
            body_intersections: 100,
            self_intersections: 1000,
            slide_cm: Some(60.0),
            non_finite_vertices: 0,
        };
        assert_eq!(
            judge(&m, &Thresholds::default()),
            [
                Reason::StaticEquilibrium,
                Reason::SlidDown,
                Reason::ClothBodyIntersection,
                Reason::ClothSelfIntersection
            ]
        );
        let lax = Thresholds {
            require_static: false,
            max_slide_cm: f64::INFINITY,
            ..Thresholds::default()
        };
        assert_eq!(
            judge(&m, &lax),
            [Reason::ClothBodyIntersection, Reason::ClothSelfIntersection]
        );
    }

    #[test]
    fn non_finite_drapes_are_rejected_for_that_alone() {
        let m = DrapeMeasures {
            non_finite_vertices: 1,
            is_static: false,
            ..good()
        };
        assert_eq!(judge(&m, &Thresholds::default()), [Reason::NonFinite]);
        // a NaN slide is no pass either
        let m = DrapeMeasures {
            slide_cm: slide_below(100.0, [100.0], [f64::NAN, 1.0]),
            ..good()
        };
        assert_eq!(judge(&m, &Thresholds::default()), [Reason::SlidDown]);
    }

    #[test]
    fn slide_is_measured_from_the_level_or_the_lower_start() {
        assert_eq!(slide_below(100.0, [100.0], []), None);
        // started at the level (or above it): measured from the level
        assert_eq!(slide_below(100.0, [100.0], [90.0, 80.0]), Some(15.0));
        assert_eq!(slide_below(100.0, [120.0], [104.0]), Some(-4.0));
        // a low waist that started 25 cm below the level and settled back there: no slide
        assert_eq!(slide_below(100.0, [75.0, 75.0], [75.0]), Some(0.0));
        assert_eq!(slide_below(100.0, [75.0], [50.0]), Some(25.0));
    }

    #[test]
    fn every_reason_reads_back_from_its_key() {
        for reason in Reason::ALL {
            assert_eq!(Reason::from_key(reason.key()), Some(reason));
        }
        assert_eq!(Reason::from_key("diverged"), None);
    }
}
