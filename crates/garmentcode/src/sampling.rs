//! GarmentCodeData's sampler loop (`pattern_sampler.py`): draw a design, reject bad
//! parameter combinations, build it on the neutral body and on a second body, reject it when
//! either version is longer than the floor or has a self-intersecting panel, and try again
//! until a design passes.

use std::collections::BTreeMap;

use garmentgen_design::{check_combination, sample, BodyParams, Design, DesignSpace};
use garmentgen_pattern::Specification;
use rand::Rng;

use crate::checks::self_intersecting_panels;
use crate::programs::meta_garment;
use crate::BuildError;

/// Why an attempt was rejected.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Reject {
    /// One of the combination rules of [`garmentgen_design::rules`].
    Combination(&'static str),
    /// Longer than the floor (`height - head_l + 1` cm) on either body.
    TooLong,
    /// A panel outline crosses itself on either body.
    SelfIntersecting,
    /// GarmentCode's test passes, but the pattern is not one the box mesh can be made from
    /// ([`garmentgen_pattern::check`]: outlines sampled finer, curves crossing themselves,
    /// stitches of unequal sides; or the caller's check, such as the box mesh's own outline
    /// sampling and seam joining): the meshes stage would fail on it.
    InvalidPattern,
    /// The construction failed (GarmentCode raises; the design is resampled).
    BuildFailed,
}

impl Reject {
    /// The reason's name in the tables (one of [`Reject::ALL`]).
    pub fn name(&self) -> &'static str {
        match self {
            Reject::Combination(n) => n,
            Reject::TooLong => "too_long",
            Reject::SelfIntersecting => "self_intersecting",
            Reject::InvalidPattern => "invalid_pattern",
            Reject::BuildFailed => "build_failed",
        }
    }
    /// Every reason, for tables with a column per reason.
    pub const ALL: [&'static str; 7] = [
        "empty_or_belt_only",
        "skirt2_ruffles_without_snug_belt",
        "flare_skirt_without_snug_belt",
        "too_long",
        "self_intersecting",
        "invalid_pattern",
        "build_failed",
    ];
}

/// A design fitted to one body.
#[derive(Clone, Debug)]
pub struct Fitted {
    /// The sewing pattern.
    pub spec: Specification,
    /// GarmentCode's total length (cm), checked against the floor.
    pub length: f64,
}

/// An accepted design.
#[derive(Clone, Debug)]
pub struct Accepted {
    /// The design parameters.
    pub design: Design,
    /// Fitted to the neutral (mean) body.
    pub neutral: Fitted,
    /// Fitted to the other (sampled) body.
    pub other: Fitted,
}

/// The outcome of up to `max_attempts` attempts: the accepted design, if any, the rejections
/// by reason, and the last build error seen (for the record).
#[derive(Clone, Debug, Default)]
pub struct SampleResult {
    /// The accepted design (None: every attempt was rejected).
    pub accepted: Option<Accepted>,
    /// Attempts made.
    pub attempts: usize,
    /// Rejections by reason ([`Reject::name`]).
    pub rejections: BTreeMap<&'static str, usize>,
    /// The last build error's message.
    pub last_error: Option<String>,
}

/// One build: Ok(fitted), Ok(Err(reason, message)) for a rejected design, Err for bad input.
type FitResult = Result<Result<Fitted, (Reject, Option<String>)>, String>;

/// A check of a fitted pattern beyond GarmentCode's (the caller's, e.g. that the box mesh can be
/// made from it); an error message rejects the design as [`Reject::InvalidPattern`].
pub type PatternCheck<'a> = &'a (dyn Fn(&Specification) -> Result<(), String> + Sync);

fn fit(body: &BodyParams, d: &Design, extra: PatternCheck) -> FitResult {
    let (mut g, length) = match meta_garment(body, d) {
        Ok(x) => x,
        Err(e @ (BuildError::Design(_) | BuildError::Body(_))) => return Err(e.to_string()),
        Err(e) => return Ok(Err((Reject::BuildFailed, Some(e.to_string())))),
    };
    let height = body.get("height").map_err(|e| e.to_string())?;
    let head = body.get("head_l").map_err(|e| e.to_string())?;
    if length > height - head + 1.0 {
        return Ok(Err((Reject::TooLong, None)));
    }
    let spec = match g.assemble() {
        Ok(s) => s,
        Err(e) => return Ok(Err((Reject::BuildFailed, Some(e.to_string())))),
    };
    let finite = spec.pattern.panels.values().all(|p| {
        p.vertices
            .iter()
            .flatten()
            .chain(p.translation.iter())
            .chain(p.rotation.iter())
            .all(|c| c.is_finite())
    });
    if !finite {
        return Ok(Err((
            Reject::BuildFailed,
            Some("a vertex is not a number".into()),
        )));
    }
    if !self_intersecting_panels(&spec).is_empty() {
        return Ok(Err((Reject::SelfIntersecting, None)));
    }
    if let Err(e) = garmentgen_pattern::check::check(&spec) {
        return Ok(Err((Reject::InvalidPattern, Some(e.to_string()))));
    }
    if let Err(e) = extra(&spec) {
        return Ok(Err((Reject::InvalidPattern, Some(e))));
    }
    Ok(Ok(Fitted { spec, length }))
}

/// Draws designs from `space` until one passes on both bodies, at most `max_attempts` times.
/// An error means bad input (a body or design space the programs cannot read), not a
/// rejected design.
pub fn sample_valid(
    space: &DesignSpace,
    neutral: &BodyParams,
    other: &BodyParams,
    rng: &mut impl Rng,
    max_attempts: usize,
) -> Result<SampleResult, String> {
    sample_valid_checked(space, neutral, other, rng, max_attempts, &|_| Ok(()))
}

/// [`sample_valid`] with a further check of both fitted patterns (`extra`), such as the
/// patterns stage's test that the box mesh can be made from them.
pub fn sample_valid_checked(
    space: &DesignSpace,
    neutral: &BodyParams,
    other: &BodyParams,
    rng: &mut impl Rng,
    max_attempts: usize,
    extra: PatternCheck,
) -> Result<SampleResult, String> {
    let mut out = SampleResult::default();
    for _ in 0..max_attempts {
        out.attempts += 1;
        let d = sample(space, rng);
        let (reason, message) = match check_combination(&d).map_err(|e| e.to_string())? {
            Err(r) => (Reject::Combination(r.name()), None),
            Ok(()) => match fit(neutral, &d, extra)? {
                Err(r) => r,
                Ok(a) => match fit(other, &d, extra)? {
                    Err(r) => r,
                    Ok(b) => {
                        out.accepted = Some(Accepted {
                            design: d,
                            neutral: a,
                            other: b,
                        });
                        return Ok(out);
                    }
                },
            },
        };
        if message.is_some() {
            out.last_error = message;
        }
        *out.rejections.entry(reason.name()).or_default() += 1;
    }
    Ok(out)
}

/// GarmentCodeData's garment type (`stats_utils.garment_type`): jumpsuit (a top with
/// trousers), upper_garment or dress (by the vertical length in the design's own units),
/// pants or skirt.
pub fn garment_type(d: &Design) -> Result<&'static str, BuildError> {
    let upper = d.class("meta.upper")?;
    let bottom = d.class("meta.bottom")?;
    let Some(upper) = upper else {
        return Ok(if bottom == Some("Pants") {
            "pants"
        } else {
            "skirt"
        });
    };
    if bottom == Some("Pants") {
        return Ok("jumpsuit");
    }
    let top = if upper == "FittedShirt" {
        1.0
    } else {
        d.num("shirt.length")?
    };
    let belt = if d.class("meta.wb")?.is_some() {
        d.num("waistband.width")?
    } else {
        0.0
    };
    let bottom_len = match bottom {
        None => 0.0,
        Some("SkirtCircle" | "AsymmSkirtCircle" | "SkirtManyPanels") => {
            d.num("flare-skirt.length")?
        }
        Some("Skirt2") => d.num("skirt.length")?,
        Some("PencilSkirt") => d.num("pencil-skirt.length")?,
        Some("SkirtLevels") => d.num("levels-skirt.length")?,
        Some("GodetSkirt") => match d.class("godet-skirt.base")? {
            Some("Skirt2") => d.num("skirt.length")?,
            _ => d.num("pencil-skirt.length")?,
        },
        Some(_) => d.num("pants.length")?,
    };
    Ok(if top + belt + bottom_len < 1.4 {
        "upper_garment"
    } else {
        "dress"
    })
}
