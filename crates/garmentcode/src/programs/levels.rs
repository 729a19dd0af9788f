//! GarmentCode's `SkirtLevels`: a base skirt with tiers below it, each gathered to the hem
//! above.

use garmentgen_design::{BodyParams, Design};

use super::{pencil, skirt2, skirt_circle, Part};
use crate::panel::rot_z;
use crate::{BuildError, Garment};

/// A skirt class usable as a base or a level, at the given length (cm), without slits.
#[allow(clippy::too_many_arguments)]
fn skirt(
    g: &mut Garment,
    class: &str,
    body: &BodyParams,
    d: &Design,
    tag: &str,
    length: f64,
    rise: Option<f64>,
    top_ruffles: bool,
) -> Result<Part, BuildError> {
    match class {
        "Skirt2" => skirt2::skirt2(g, body, d, tag, Some(length), rise, false, top_ruffles),
        "PencilSkirt" => pencil::pencil_skirt(g, body, d, tag, Some(length), rise, false),
        "SkirtCircle" => {
            skirt_circle::skirt_circle(g, body, d, tag, Some(length), rise, false, false)
        }
        "AsymmSkirtCircle" => {
            skirt_circle::skirt_circle(g, body, d, tag, Some(length), rise, false, true)
        }
        other => Err(BuildError::Geometry(format!(
            "unknown levels-skirt base or level {other}"
        ))),
    }
}

/// GarmentCode's `SkirtLevels`: a base skirt with tiers sewn below it.
pub fn skirt_levels(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    rise: Option<f64>,
) -> Result<Part, BuildError> {
    let total = d.num("levels-skirt.length")? * body.get("_leg_length")?;
    let levels = d.num("levels-skirt.num_levels")? as usize;
    let mut base_len = total * d.num("levels-skirt.base_length_frac")?;
    let level_len = (total - base_len) / levels as f64;
    // GarmentCode adds the design's own rise here, even when the caller forces another
    base_len += body.get("hips_line")? * d.num("levels-skirt.rise")?;
    let rise = super::rise_of(d, "levels-skirt", rise)?;
    let base_class = d
        .class("levels-skirt.base")?
        .unwrap_or("PencilSkirt")
        .to_string();
    let level_class = d
        .class("levels-skirt.level")?
        .unwrap_or("Skirt2")
        .to_string();
    let base = skirt(g, &base_class, body, d, "", base_len, Some(rise), true)?;
    let mut part = Part {
        panels: base.panels.clone(),
        length: base.length,
        rise: base.rise,
        ..Default::default()
    };
    part.interfaces
        .insert("top".into(), base.interface("top")?.clone());
    let ruffle = d.num("levels-skirt.level_ruffle")?;
    // GarmentCode turns every level by -low_angle about z when the base has that parameter
    // (only PencilSkirt does), so that the tiers follow a slanted hem
    let base_low_angle = if base_class == "PencilSkirt" {
        d.num("pencil-skirt.low_angle")?
    } else {
        0.0
    };
    let mut prev = base;
    for i in 0..levels {
        let mut level_body = body.clone();
        let bottom = prev.interface("bottom")?.clone();
        let bottom_b = prev.interface("bottom_b")?.clone();
        level_body.set("waist", ruffle * g.sketch.seq_length(&bottom.edges));
        level_body.set(
            "waist_back_width",
            ruffle * g.sketch.seq_length(&bottom_b.edges),
        );
        let mut level = skirt(
            g,
            &level_class,
            &level_body,
            d,
            &i.to_string(),
            level_len,
            None,
            false,
        )?;
        g.rotate_panels(&level.panels, &rot_z(-base_low_angle));
        let top = level.interface("top")?.clone();
        g.place_by_interface(&level.panels, &top, &bottom, 5.0);
        let (_, top) = g.stitch(&bottom, &top)?;
        level.interfaces.insert("top".into(), top);
        part.panels.extend(&level.panels);
        part.length += level.length;
        prev = level;
    }
    Ok(part)
}
