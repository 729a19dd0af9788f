//! Straight and A-line skirts (GarmentCode's `skirt_paneled.py`): `SkirtPanel` and `Skirt2`.

use garmentgen_design::{BodyParams, Design};

use super::{eval_rise, front_back_part, rise_of, skirt_length, tag_suffix, Part};
use crate::interface::Interface;
use crate::panel::Panel;
use crate::{BuildError, Garment};

/// GarmentCode's `SkirtPanel`: a trapezoid with the waist (`waist_length` x `ruffles`) on top,
/// the hem `2 flare` wider below, and `bottom_cut` cm of each side left open as a slit.
#[allow(clippy::too_many_arguments)]
pub fn skirt_panel(
    g: &mut Garment,
    name: &str,
    waist_length: f64,
    length: f64,
    ruffles: f64,
    match_top: Option<f64>,
    bottom_cut: f64,
    flare: f64,
) -> Result<usize, BuildError> {
    let top_w = waist_length * ruffles;
    let low_w = top_w + 2.0 * flare;
    let xs = flare;
    let sk = &mut g.sketch;
    let v0 = sk.vertex([0.0, 0.0]);
    let v1 = sk.vertex([xs, length]);
    let v2 = sk.vertex([xs + top_w, length]);
    let v3 = sk.vertex([low_w, 0.0]);
    // a cut fraction that is not zero (even negative, as GarmentCode's truthiness test) makes
    // a side of several pieces
    let right = if bottom_cut != 0.0 {
        sk.side_with_cut(v0, v1, bottom_cut / length, 0.0)?
    } else {
        vec![sk.line(v0, v1)?]
    };
    let waist = sk.line(v1, v2)?;
    let left = if bottom_cut != 0.0 {
        sk.side_with_cut(v2, v3, 0.0, bottom_cut / length)?
    } else {
        vec![sk.line(v2, v3)?]
    };
    let bottom = sk.line(v3, v0)?;
    let ruffle = match match_top {
        Some(m) => sk.length(waist) / m,
        None => ruffles,
    };
    let id = g.panels.len();
    let mut loop_edges = right.clone();
    loop_edges.push(waist);
    loop_edges.extend(&left);
    loop_edges.push(bottom);
    let mut p = Panel::new(name, loop_edges);
    p.interfaces.insert(
        "right".into(),
        Interface::new(id, vec![*right.last().unwrap()], 1.0),
    );
    p.interfaces.insert(
        "top".into(),
        Interface::new(id, vec![waist], ruffle).reverse(true),
    );
    p.interfaces
        .insert("left".into(), Interface::new(id, vec![left[0]], 1.0));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, vec![bottom], 1.0));
    p.top_center_pivot(&mut g.sketch);
    p.center_x(&g.sketch);
    Ok(g.add_panel(p))
}

/// GarmentCode's `Skirt2` (design group `skirt`): a front and a back `SkirtPanel`.
#[allow(clippy::too_many_arguments)]
pub fn skirt2(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    tag: &str,
    length: Option<f64>,
    rise: Option<f64>,
    slit: bool,
    top_ruffles: bool,
) -> Result<Part, BuildError> {
    let rise = rise_of(d, "skirt", rise)?;
    let (waist, hips_depth, back) = eval_rise(body, rise)?;
    let length = skirt_length(body, d, "skirt", length, hips_depth)?;
    let suffix = tag_suffix(tag);
    let ruffles = if top_ruffles {
        d.num("skirt.ruffle")?
    } else {
        1.0
    };
    let flare = d.num("skirt.flare")?;
    let cut = if slit {
        d.num("skirt.bottom_cut")? * d.num("skirt.length")?
    } else {
        0.0
    };
    let level = body.get("_waist_level")?;
    let front_match = body.get("waist")? - body.get("waist_back_width")?;
    let f = skirt_panel(
        g,
        &format!("skirt_front{suffix}"),
        waist - back,
        length,
        ruffles,
        Some(front_match),
        cut,
        flare,
    )?;
    g.panels[f].translate_to(&mut g.sketch, [0.0, level, 25.0]);
    let b = skirt_panel(
        g,
        &format!("skirt_back{suffix}"),
        back,
        length,
        ruffles,
        Some(body.get("waist_back_width")?),
        cut,
        flare,
    )?;
    g.panels[b].translate_to(&mut g.sketch, [0.0, level, -20.0]);
    let length = g.panels[f].length(&g.sketch);
    front_back_part(g, f, b, length, rise)
}
