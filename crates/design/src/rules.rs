//! The combinations GarmentCodeData rejects before building anything
//! (`assert_param_combinations` with `filter_belts`): garments that are empty or only a belt,
//! and lower garments likely to slide off (ruffled Skirt2 without a snug belt; heavy flared
//! skirts without a snug, wide enough belt).

use crate::design::{Design, DesignError};

/// Why a design is rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Rejection {
    /// No upper garment and no bottom (at most a waistband).
    EmptyOrBeltOnly,
    /// A ruffled Skirt2 (also as the base of a godet or levels skirt) without a belt, or with
    /// a loose one.
    Skirt2RufflesWithoutSnugBelt,
    /// A long or wide flared skirt (circle, asymmetric circle, many panels, or levels on one
    /// of those) without a snug belt at least a quarter of the hip line wide.
    FlareSkirtWithoutSnugBelt,
}

impl Rejection {
    /// The name recorded in the rejection statistics.
    pub fn name(self) -> &'static str {
        match self {
            Rejection::EmptyOrBeltOnly => "empty_or_belt_only",
            Rejection::Skirt2RufflesWithoutSnugBelt => "skirt2_ruffles_without_snug_belt",
            Rejection::FlareSkirtWithoutSnugBelt => "flare_skirt_without_snug_belt",
        }
    }
}

const FLARED: [&str; 3] = ["SkirtCircle", "AsymmSkirtCircle", "SkirtManyPanels"];

/// Ok, or the first rule the design breaks.
pub fn check_combination(d: &Design) -> Result<Result<(), Rejection>, DesignError> {
    if d.class("meta.upper")?.is_some() {
        // hangs from the shoulders
        return Ok(Ok(()));
    }
    let Some(bottom) = d.class("meta.bottom")? else {
        return Ok(Err(Rejection::EmptyOrBeltOnly));
    };
    if matches!(bottom, "Pants" | "PencilSkirt") {
        return Ok(Ok(()));
    }
    let belt = d.class("meta.wb")?.is_some();
    let loose = !belt || d.num("waistband.waist")? > 1.0;
    let base = match bottom {
        "GodetSkirt" => d.class("godet-skirt.base")?,
        "SkirtLevels" => d.class("levels-skirt.base")?,
        _ => Some(bottom),
    };
    if base == Some("Skirt2") && d.num("skirt.ruffle")? > 1.0 && loose {
        return Ok(Err(Rejection::Skirt2RufflesWithoutSnugBelt));
    }
    let flared = FLARED.contains(&bottom)
        || (bottom == "SkirtLevels" && base.is_some_and(|b| FLARED.contains(&b)));
    if flared && (loose || d.num("waistband.width")? <= 0.25) {
        let length = if bottom == "SkirtLevels" {
            d.num("levels-skirt.length")?
        } else {
            d.num("flare-skirt.length")?
        };
        if length > 0.5 || d.num("flare-skirt.suns")? > 0.75 {
            return Ok(Err(Rejection::FlareSkirtWithoutSnugBelt));
        }
    }
    Ok(Ok(()))
}
