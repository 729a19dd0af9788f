//! Circle skirts (GarmentCode's `circle_skirt.py`): panels cut from an annulus sector.

use std::f64::consts::PI;

use garmentgen_design::{BodyParams, Design};

use super::{eval_rise, front_back_part, rise_of, skirt_length, tag_suffix, Part};
use crate::interface::Interface;
use crate::operators::{cut_into_edge, dart_shape};
use crate::panel::Panel;
use crate::{BuildError, Garment};

/// A sector of an annulus (GarmentCode's `CircleArcPanel`): inner radius `top_rad`, width
/// `length`, opening angle `angle` (radians); the waist arc on top, the hem arc below, both
/// about one centre. `match_top` / `match_bottom`: the lengths the waist and hem are gathered
/// to (their ruffle).
pub fn circle_arc_panel(
    g: &mut Garment,
    name: &str,
    top_rad: f64,
    length: f64,
    angle: f64,
    match_top: Option<f64>,
    match_bottom: Option<f64>,
) -> Result<usize, BuildError> {
    let ha = angle / 2.0;
    let dw = 2.0 * top_rad * ha.sin();
    let dout = 2.0 * (top_rad + length) * ha.sin();
    let vl = length * ha.cos();
    let large = ha > PI / 2.0;
    let sk = &mut g.sketch;
    let v = [
        sk.vertex([-dw / 2.0, 0.0]),
        sk.vertex([dw / 2.0, 0.0]),
        sk.vertex([dout / 2.0, -vl]),
        sk.vertex([-dout / 2.0, -vl]),
    ];
    let e0 = sk.arc_radius(v[0], v[1], top_rad, large, true)?;
    let e1 = sk.line(v[1], v[2])?;
    let e2 = sk.arc_radius(v[2], v[3], top_rad + length, large, false)?;
    let e3 = sk.line(v[3], v[0])?;
    let ruffle = |e, m: Option<f64>| m.map_or(1.0, |m| g.sketch.length(e) / m);
    let (rt, rb) = (ruffle(e0, match_top), ruffle(e2, match_bottom));
    let id = g.panels.len();
    let mut p = Panel::new(name, vec![e0, e1, e2, e3]);
    p.interfaces
        .insert("top".into(), Interface::new(id, vec![e0], rt).reverse(true));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, vec![e2], rb));
    p.interfaces
        .insert("left".into(), Interface::new(id, vec![e1], 1.0));
    p.interfaces
        .insert("right".into(), Interface::new(id, vec![e3], 1.0));
    Ok(g.add_panel(p))
}

/// GarmentCode's `CircleArcPanel.from_w_length_suns`: a waist arc of length `top_w` on a
/// sector of `suns` full circles.
pub fn circle_panel_from_suns(
    g: &mut Garment,
    name: &str,
    length: f64,
    top_w: f64,
    suns: f64,
    match_top: Option<f64>,
) -> Result<usize, BuildError> {
    let arc = 2.0 * PI * suns;
    circle_arc_panel(g, name, top_w / arc, length, arc, match_top, None)
}

/// GarmentCode's `SkirtCircle` (design group `flare-skirt`): a front and a back sector, each
/// half of the waist, stitched at the sides. `length`/`rise`: overrides (levels skirts).
#[allow(clippy::too_many_arguments)]
pub fn skirt_circle(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    tag: &str,
    length: Option<f64>,
    rise: Option<f64>,
    slit: bool,
    asymm: bool,
) -> Result<Part, BuildError> {
    let rise = rise_of(d, "flare-skirt", rise)?;
    let (waist, hips_depth, _back) = eval_rise(body, rise)?;
    let length = skirt_length(body, d, "flare-skirt", length, hips_depth)?;
    let suffix = tag_suffix(tag);
    let front_match = body.get("waist")? - body.get("waist_back_width")?;
    let back_match = body.get("waist_back_width")?;
    let (front_name, back_name) = (
        format!("skirt_front{suffix}"),
        format!("skirt_back{suffix}"),
    );
    let (f, b, part_length) = if asymm {
        let r = waist / 2.0 / PI;
        let front = d.num("flare-skirt.asymm.front_length")? * length;
        let total = 2.0 * r + length + front;
        let del = total / 2.0 - front - r;
        let side = ((total / 2.0).powi(2) - del * del).sqrt() - r;
        (
            asym_half_circle_panel(g, &front_name, r, front, side, Some(front_match))?,
            asym_half_circle_panel(g, &back_name, r, length, side, Some(back_match))?,
            side,
        )
    } else {
        let suns = d.num("flare-skirt.suns")?;
        (
            circle_panel_from_suns(
                g,
                &front_name,
                length,
                waist / 2.0,
                suns / 2.0,
                Some(front_match),
            )?,
            circle_panel_from_suns(
                g,
                &back_name,
                length,
                waist / 2.0,
                suns / 2.0,
                Some(back_match),
            )?,
            length,
        )
    };
    let level = body.get("_waist_level")?;
    g.panels[f].translate_to(&mut g.sketch, [0.0, level, 15.0]);
    g.panels[b].translate_to(&mut g.sketch, [0.0, level, -15.0]);
    if slit && d.flag("flare-skirt.cut.add")? {
        // an open cut into the hem, on the front or the back
        let place = d.num("flare-skirt.cut.place")?;
        let panel = if place > 0.0 { f } else { b };
        let w = d.num("flare-skirt.cut.width")? * length;
        let depth = d.num("flare-skirt.cut.depth")? * length;
        let edge = g.interface(panel, "bottom")?.edges[0];
        let l = g.sketch.length(edge);
        let offset = (place.abs() * l).clamp(w / 2.0, l - w / 2.0);
        let (s, e) = (
            g.sketch.v[g.sketch.e[edge].start],
            g.sketch.v[g.sketch.e[edge].end],
        );
        let shape = dart_shape(&mut g.sketch, w, Some(depth), None)?;
        let cut = cut_into_edge(&mut g.sketch, &shape, edge, offset, s[0] > e[0])?;
        g.substitute_edge(panel, edge, &cut.all)?;
    }
    front_back_part(g, f, b, part_length, rise)
}

/// GarmentCode's `AsymHalfCirclePanel`: a half annulus whose hem arc reaches `len_f` below
/// the waist in the middle and `len_s` at the sides.
pub fn asym_half_circle_panel(
    g: &mut Garment,
    name: &str,
    r: f64,
    len_f: f64,
    len_s: f64,
    match_top: Option<f64>,
) -> Result<usize, BuildError> {
    let sk = &mut g.sketch;
    let v = [
        sk.vertex([-r, 0.0]),
        sk.vertex([r, 0.0]),
        sk.vertex([r + len_s, 0.0]),
        sk.vertex([-(r + len_s), 0.0]),
    ];
    let e0 = sk.arc_radius(v[0], v[1], r, false, true)?;
    let e1 = sk.line(v[1], v[2])?;
    let e2 = sk.arc_three_points(v[2], v[3], [0.0, -(r + len_f)])?;
    let e3 = sk.line(v[3], v[0])?;
    let rt = match_top.map_or(1.0, |m| g.sketch.length(e0) / m);
    let id = g.panels.len();
    let mut p = Panel::new(name, vec![e0, e1, e2, e3]);
    p.interfaces
        .insert("top".into(), Interface::new(id, vec![e0], rt).reverse(true));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, vec![e2], 1.0));
    p.interfaces
        .insert("left".into(), Interface::new(id, vec![e1], 1.0));
    p.interfaces
        .insert("right".into(), Interface::new(id, vec![e3], 1.0));
    Ok(g.add_panel(p))
}
