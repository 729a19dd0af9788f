//! Waistbands (GarmentCode's `bands.py`): straight and fitted.

use garmentgen_design::{BodyParams, Design};

use super::skirt_circle::circle_arc_panel;
use super::{front_back_part, Part};
use crate::interface::Interface;
use crate::panel::Panel;
use crate::{BuildError, Garment};

/// GarmentCode's `StraightBandPanel`: a `width` x `depth` rectangle; the top and bottom are
/// gathered to `match_proportion` when given.
pub fn straight_band_panel(
    g: &mut Garment,
    name: &str,
    width: f64,
    depth: f64,
    match_proportion: Option<f64>,
) -> Result<usize, BuildError> {
    let e = g.sketch.polyline(
        &[[0.0, 0.0], [0.0, depth], [width, depth], [width, 0.0]],
        true,
    )?;
    let ruffle = match_proportion.map_or(1.0, |m| width / m);
    let id = g.panels.len();
    let mut p = Panel::new(name, e.clone());
    p.interfaces
        .insert("right".into(), Interface::new(id, vec![e[0]], 1.0));
    p.interfaces.insert(
        "top".into(),
        Interface::new(id, vec![e[1]], ruffle).reverse(true),
    );
    p.interfaces
        .insert("left".into(), Interface::new(id, vec![e[2]], 1.0));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, vec![e[3]], ruffle));
    p.top_center_pivot(&mut g.sketch);
    p.center_x(&g.sketch);
    Ok(g.add_panel(p))
}

/// GarmentCode's `StraightWB` (`fitted` false) and `FittedWB`: a band of height
/// `waistband.width x hips_line` whose bottom sits at the lower garment's `rise`.
pub fn waistband(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    rise: f64,
    fitted: bool,
) -> Result<Part, BuildError> {
    let factor = d.num("waistband.waist")?;
    let (b_waist, b_hips) = (body.get("waist")?, body.get("hips")?);
    let (waist, hips) = (factor * b_waist, factor * b_hips);
    let wbf = body.get("waist_back_width")? / b_waist;
    let hbf = body.get("hip_back_width")? / b_hips;
    let wf = d.num("waistband.width")?;
    let rise = if rise + wf > 1.0 { 1.0 - wf } else { rise };
    let lerp = |a: f64, b: f64, f: f64| (1.0 - f) * a + f * b;
    let top_w = lerp(hips, waist, rise + wf);
    let top_bf = lerp(hbf, wbf, rise + wf);
    let h = wf * body.get("hips_line")?;
    let front_match = b_waist - body.get("waist_back_width")?;
    let back_match = body.get("waist_back_width")?;
    let (f, b) = if fitted {
        let bot_w = lerp(hips, waist, rise);
        let bot_bf = lerp(hbf, wbf, rise);
        // GarmentCode's CircleArcPanel.from_all_length
        let arc_panel = |g: &mut Garment, name: &str, top: f64, bot: f64, m: f64| {
            let arc = (bot - top) / h;
            circle_arc_panel(g, name, top / arc, h, arc, Some(m), Some(m))
        };
        (
            arc_panel(
                g,
                "wb_front",
                top_w * (1.0 - top_bf),
                bot_w * (1.0 - bot_bf),
                front_match,
            )?,
            arc_panel(g, "wb_back", top_w * top_bf, bot_w * bot_bf, back_match)?,
        )
    } else {
        (
            straight_band_panel(g, "wb_front", top_w * (1.0 - top_bf), h, Some(front_match))?,
            straight_band_panel(g, "wb_back", top_w * top_bf, h, Some(back_match))?,
        )
    };
    // translated by, not to: the bands keep the x offset center_x gave them
    let level = body.get("_waist_level")?;
    g.panels[f].translate_by(&mut g.sketch, [0.0, level, 20.0]);
    g.panels[b].translate_by(&mut g.sketch, [0.0, level, -15.0]);
    let length = if fitted {
        h
    } else {
        g.panels[f].length(&g.sketch)
    };
    front_back_part(g, f, b, length, rise)
}
