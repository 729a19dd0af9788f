//! Trousers (GarmentCode's `pants.py`): `PantPanel`, `PantsHalf` and `Pants`.

use garmentgen_design::{BodyParams, Design};

use super::cuffs::{cuff, CuffDesign};
use super::pencil::add_dart;
use super::{eval_rise, Part};
use crate::garment::Align;
use crate::interface::Interface;
use crate::operators::{curve_from_tangents, dart_shape};
use crate::panel::Panel;
use crate::{BuildError, Garment};

struct PantPanel<'a> {
    name: &'a str,
    length: f64,
    waist: f64,
    hips: f64,
    hips_depth: f64,
    crotch_width: f64,
    dart_position: f64,
    match_top: f64,
    hipline_ext: f64,
    double_dart: bool,
}

fn pant_panel(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    pp: &PantPanel,
) -> Result<usize, BuildError> {
    let flare = body.get("leg_circ")? * (d.num("pants.flare")? - 1.0) / 4.0;
    let hd = pp.hips_depth * pp.hipline_ext;
    let dart_depth = 0.8 * hd;
    let cdd = body.get("crotch_hip_diff")?;
    let (hips, waist, length) = (pp.hips, pp.waist, pp.length);
    let w_diff = hips - waist;
    let hw = (body.get("_hip_inclination")?.to_radians().tan() * hd).min(w_diff);
    let sk = &mut g.sketch;
    let v_hem_r = sk.vertex([-flare, 0.0]);
    let v_r = sk.vertex([0.0, length]);
    let v_rt = sk.vertex([hw, length + hd]);
    let v_ct = sk.vertex([w_diff + waist, length + hd]);
    let v_cm = sk.vertex([hips, length + 0.45 * hd]);
    let v_cb = sk.vertex([hips + pp.crotch_width, length - cdd]);
    let right_bottom = if (d.num("pants.flare")? - 1.0).abs() < 1e-4 {
        sk.line(v_hem_r, v_r)?
    } else {
        curve_from_tangents(sk, v_hem_r, v_r, None, Some([0.0, 1.0]), [0.75, 0.0])?
    };
    let right_top = curve_from_tangents(sk, v_r, v_rt, Some([0.0, 1.0]), None, [0.5, 0.0])?;
    let top = sk.line(v_rt, v_ct)?;
    let crotch_top = sk.line(v_ct, v_cm)?;
    let crotch_bottom = curve_from_tangents(
        sk,
        v_cm,
        v_cb,
        Some([0.0, -1.0]),
        Some([1.0, 0.0]),
        [0.5, -0.5],
    )?;
    let cb_end = sk.v[v_cb];
    let y = (length - 1.5 * cdd).min(0.0);
    let v_hem_l = sk.vertex([cb_end[0] - 2.0 + flare, y]);
    let left = curve_from_tangents(
        sk,
        v_cb,
        v_hem_l,
        None,
        Some([flare, y - cb_end[1]]),
        [0.3, 0.0],
    )?;
    let hem = sk.line(v_hem_l, v_hem_r)?;
    let id = g.panels.len();
    let mut p = Panel::new(
        pp.name,
        vec![
            right_bottom,
            right_top,
            top,
            crotch_top,
            crotch_bottom,
            left,
            hem,
        ],
    );
    let pivot = g.sketch.v[v_cb];
    p.set_pivot(&mut g.sketch, pivot, false);
    p.translation = [-0.5, -hd - cdd + 5.0, 0.0];
    g.add_panel(p);
    let top_inter = if w_diff > hw {
        let dw = w_diff - hw;
        let pos = pp.dart_position;
        let len = g.sketch.length(top);
        let pieces = if pp.double_dart {
            let dist = pos / 2.0;
            let small = dart_shape(&mut g.sketch, dw / 2.0, None, Some(0.9 * dart_depth))?;
            let mut pieces = add_dart(
                g,
                id,
                &small,
                top,
                len - (pos + dist / 2.0 + dw / 2.0 + dw / 4.0),
            )?;
            let last = pieces.pop().unwrap();
            let full = dart_shape(&mut g.sketch, dw / 2.0, None, Some(dart_depth))?;
            let offset = g.sketch.length(last) - (pos - dist / 2.0) - dw / 4.0;
            pieces.extend(add_dart(g, id, &full, last, offset)?);
            pieces
        } else {
            let shape = dart_shape(&mut g.sketch, dw, None, Some(dart_depth))?;
            add_dart(g, id, &shape, top, len - pos - dw / 2.0)?
        };
        Interface::new(id, pieces, waist / pp.match_top)
    } else {
        Interface::new(id, vec![top], waist / pp.match_top)
    };
    let p = &mut g.panels[id];
    p.interfaces.insert(
        "outside".into(),
        Interface::with_ruffles(id, vec![right_bottom, right_top], &[1.0, pp.hipline_ext]),
    );
    p.interfaces.insert(
        "crotch".into(),
        Interface::new(id, vec![crotch_top, crotch_bottom], 1.0),
    );
    p.interfaces
        .insert("inside".into(), Interface::new(id, vec![left], 1.0));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, vec![hem], 1.0));
    p.interfaces.insert("top".into(), top_inter);
    Ok(id)
}

/// GarmentCode's `PantsHalf`: one leg, a front and a back panel, with its cuff.
fn pants_half(
    g: &mut Garment,
    tag: &str,
    body: &BodyParams,
    d: &Design,
    rise: Option<f64>,
) -> Result<Part, BuildError> {
    let rise = super::rise_of(d, "pants", rise)?;
    let (waist, hips_depth, back) = eval_rise(body, rise)?;
    let (hips, hip_back) = (body.get("hips")?, body.get("hip_back_width")?);
    let min_ext = body.get("leg_circ")? - hips / 2.0 + 5.0;
    let front_hip = (hips - hip_back) / 2.0;
    let crotch_ext = min_ext * d.num("pants.width")?;
    let front_ext = front_hip / 4.0;
    let back_ext = crotch_ext - front_ext;
    let cuff_class = d.class("pants.cuff.type")?.map(str::to_string);
    let mut length = d.num("pants.length")?;
    let mut cuff_len = d.num("pants.cuff.cuff_len")?;
    if cuff_class.is_some() {
        // GarmentCode keeps at least the lower end of the length range for the leg itself
        let min_length = 0.2;
        if length - cuff_len < min_length {
            cuff_len = length - min_length;
        }
        length -= cuff_len;
    }
    let leg = body.get("_leg_length")?;
    let (length, cuff_len) = (length * leg, cuff_len * leg);
    let (b_waist, waist_back) = (body.get("waist")?, body.get("waist_back_width")?);
    let front_name = format!("pant_f_{tag}");
    let f = pant_panel(
        g,
        body,
        d,
        &PantPanel {
            name: &front_name,
            length,
            waist: (waist - back) / 2.0,
            hips: front_hip,
            hips_depth,
            crotch_width: front_ext,
            dart_position: body.get("bust_points")? / 2.0,
            match_top: (b_waist - waist_back) / 2.0,
            hipline_ext: 1.0,
            double_dart: false,
        },
    )?;
    let level = body.get("_waist_level")?;
    g.panels[f].translate_by(&mut g.sketch, [0.0, level - 5.0, 25.0]);
    let back_name = format!("pant_b_{tag}");
    let b = pant_panel(
        g,
        body,
        d,
        &PantPanel {
            name: &back_name,
            length,
            waist: back / 2.0,
            hips: hip_back / 2.0,
            hips_depth,
            crotch_width: back_ext,
            dart_position: body.get("bum_points")? / 2.0,
            match_top: waist_back / 2.0,
            hipline_ext: 1.1,
            double_dart: true,
        },
    )?;
    g.panels[b].translate_by(&mut g.sketch, [0.0, level - 5.0, -20.0]);
    for side in ["outside", "inside"] {
        let (x, y) = (g.interface(f, side)?, g.interface(b, side)?);
        g.stitch(&x, &y)?;
    }
    let mut part = Part {
        panels: vec![f, b],
        length: g.panels[f].length(&g.sketch),
        rise,
        ..Default::default()
    };
    if let Some(class) = cuff_class {
        let pb = Interface::concat(&[&g.interface(f, "bottom")?, &g.interface(b, "bottom")?]);
        let c = CuffDesign {
            b_width: g.sketch.seq_length(&pb.edges) / d.num("pants.cuff.top_ruffle")?,
            cuff_len,
            skirt_fraction: d.num("pants.cuff.skirt_fraction")?,
            skirt_flare: d.num("pants.cuff.skirt_flare")?,
            skirt_ruffle: d.num("pants.cuff.skirt_ruffle")?,
        };
        let cf = cuff(g, &class, &format!("pant_{tag}"), &c)?;
        let top = cf.interface("top")?.clone();
        g.place_by_interface_aligned(&cf.panels, &top, &pb, 5.0, Align::Left);
        g.stitch(&pb, &top)?;
        part.panels.extend(&cf.panels);
        part.length += cf.length;
    }
    for (name, side) in [("crotch_f", f), ("crotch_b", b)] {
        part.interfaces
            .insert(name.into(), g.interface(side, "crotch")?);
    }
    part.interfaces
        .insert("top_f".into(), g.interface(f, "top")?);
    part.interfaces
        .insert("top_b".into(), g.interface(b, "top")?);
    Ok(part)
}

/// GarmentCode's `Pants`: a right half and a mirrored left half, joined at the crotch.
pub fn pants(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    rise: Option<f64>,
) -> Result<Part, BuildError> {
    let right = pants_half(g, "r", body, d, rise)?;
    let left = pants_half(g, "l", body, d, rise)?;
    for &p in &left.panels {
        g.panels[p].mirror(&mut g.sketch);
    }
    for name in ["crotch_f", "crotch_b"] {
        g.stitch(right.interface(name)?, left.interface(name)?)?;
    }
    let mut part = Part {
        panels: right.panels.iter().chain(&left.panels).copied().collect(),
        length: right.length,
        rise: right.rise,
        ..Default::default()
    };
    let top = Interface::concat(&[
        &right.interface("top_f")?.clone().flip_edges(),
        &left.interface("top_f")?.clone().reverse(true),
        &left.interface("top_b")?.clone().flip_edges(),
        &right.interface("top_b")?.clone().reverse(true),
    ]);
    part.interfaces.insert("top".into(), top);
    Ok(part)
}
