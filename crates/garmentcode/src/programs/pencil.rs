//! Fitted skirts (GarmentCode's `skirt_paneled.py`): `FittedSkirtPanel` and `PencilSkirt`.

use garmentgen_design::{BodyParams, Design};

use super::{eval_rise, front_back_part, rise_of, tag_suffix, Part};
use crate::interface::Interface;
use crate::operators::{curve_from_tangents, cut_into_edge, dart_shape};
use crate::panel::Panel;
use crate::sketch::EId;
use crate::{BuildError, Garment};

/// A dart cut into edge `edge` of panel `p` at `offset` (cm from the edge's start), on its
/// right; the dart's two sides are stitched together. Returns the leftover pieces of the edge.
pub fn add_dart(
    g: &mut Garment,
    p: usize,
    shape: &[EId],
    edge: EId,
    offset: f64,
) -> Result<Vec<EId>, BuildError> {
    let cut = cut_into_edge(&mut g.sketch, shape, edge, offset, true)?;
    g.substitute_edge(p, edge, &cut.all)?;
    let a = Interface::new(p, vec![cut.shape[0]], 1.0);
    let b = Interface::new(p, vec![cut.shape[1]], 1.0);
    g.stitch(&a, &b)?;
    Ok(cut.leftovers)
}

/// The parameters of one fitted skirt panel (GarmentCode's `FittedSkirtPanel`; `waist` and
/// `hips` are quarter measurements, cm).
pub struct FittedPanel<'a> {
    /// The panel's name.
    pub name: &'a str,
    /// The quarter waist (cm).
    pub waist: f64,
    /// The quarter hips (cm).
    pub hips: f64,
    /// From the waist down to the hip line (cm).
    pub hips_depth: f64,
    /// The panel's length (cm).
    pub length: f64,
    /// The hip line's depth as a share of `hips_depth` (the top's ruffle factor).
    pub hipline_ext: f64,
    /// The dart's distance from the centre (cm).
    pub dart_position: f64,
    /// The dart's depth as a share of `hips_depth`.
    pub dart_frac: f64,
    /// Two darts instead of one.
    pub double_dart: bool,
    /// The length the top interface is gathered to (cm).
    pub match_top: f64,
    /// A slit at the centre of the hem, as a share of `length` (0: none).
    pub slit: f64,
    /// A slit at the left side, as a share of the side's lower edge (0: none).
    pub left_slit: f64,
    /// A slit at the right side, as a share of the side's lower edge (0: none).
    pub right_slit: f64,
}

/// GarmentCode's `FittedSkirtPanel`: one panel of a pencil skirt, with darts and slits.
pub fn fitted_skirt_panel(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    fp: &FittedPanel,
) -> Result<usize, BuildError> {
    let flare = d.num("pencil-skirt.flare")?;
    let hips = fp.hips;
    let low_w = body.get("hips")? * (flare - 1.0) / 4.0 + hips;
    let ahd = fp.hips_depth * fp.hipline_ext;
    let dart_depth = (fp.hips_depth * fp.dart_frac - (fp.hips_depth - ahd)).max(0.0);
    let w_diff = hips - fp.waist;
    let hw = (body.get("_hip_inclination")?.to_radians().tan() * ahd).min(w_diff);
    let angle_shift = d.num("pencil-skirt.low_angle")?.to_radians().tan() * low_w;
    let length = fp.length;
    let sk = &mut g.sketch;
    let v_rb = sk.vertex([hips - low_w, angle_shift]);
    let v_r = sk.vertex([0.0, length]);
    let v_rt = sk.vertex([hw, length + ahd]);
    let v_lt = sk.vertex([2.0 * hips - hw, length + ahd]);
    let v_l = sk.vertex([2.0 * hips, length]);
    let v_lb = sk.vertex([hips + low_w, -angle_shift]);
    let straight = (flare - 1.0).abs() < 1e-4;
    let right_bottom = if straight {
        sk.line(v_rb, v_r)?
    } else {
        curve_from_tangents(sk, v_rb, v_r, None, Some([0.0, 1.0]), [0.75, 0.0])?
    };
    let right_top = curve_from_tangents(sk, v_r, v_rt, Some([0.0, 1.0]), None, [0.5, 0.0])?;
    let top = sk.line(v_rt, v_lt)?;
    let left_top = curve_from_tangents(sk, v_lt, v_l, None, Some([0.0, -1.0]), [0.5, 0.0])?;
    let left_bottom = if straight {
        sk.line(v_l, v_lb)?
    } else {
        curve_from_tangents(sk, v_l, v_lb, Some([0.0, -1.0]), None, [0.25, 0.0])?
    };
    let bottom = sk.line(v_lb, v_rb)?;
    let id = g.panels.len();
    g.add_panel(Panel::new(
        fp.name,
        vec![right_bottom, right_top, top, left_top, left_bottom, bottom],
    ));
    let mut bottom_edges = vec![bottom];
    if fp.slit > 0.0 {
        let shape = dart_shape(&mut g.sketch, 2.0, Some(fp.slit * length), None)?;
        let l = g.sketch.length(bottom);
        let cut = cut_into_edge(&mut g.sketch, &shape, bottom, l / 2.0, true)?;
        g.substitute_edge(id, bottom, &cut.all)?;
        bottom_edges = cut.leftovers;
    }
    let mut left_side = left_bottom;
    if fp.left_slit > 0.0 {
        let pieces = g
            .sketch
            .subdivide(left_bottom, &[1.0 - fp.left_slit, fp.left_slit], true)?;
        g.substitute_edge(id, left_bottom, &pieces)?;
        left_side = pieces[0];
    }
    let mut right_side = right_bottom;
    if fp.right_slit > 0.0 {
        let pieces =
            g.sketch
                .subdivide(right_bottom, &[fp.right_slit, 1.0 - fp.right_slit], true)?;
        g.substitute_edge(id, right_bottom, &pieces)?;
        right_side = pieces[1];
    }
    {
        let sk = &mut g.sketch;
        let p = &mut g.panels[id];
        p.top_center_pivot(sk);
        p.translation = [-hips / 2.0, 5.0, 0.0];
    }
    let mut right =
        Interface::with_ruffles(id, vec![right_side, right_top], &[1.0, fp.hipline_ext]);
    right.flipped[1] = true;
    let mut left = Interface::with_ruffles(id, vec![left_top, left_side], &[fp.hipline_ext, 1.0]);
    left.flipped[0] = true;
    let top_inter = if w_diff > hw {
        let dw = w_diff - hw;
        let top_len = g.sketch.length(top);
        let pos = fp.dart_position;
        let (offsets, shapes): (Vec<f64>, Vec<(f64, f64)>) = if fp.double_dart {
            let dist = pos / 2.0;
            (
                vec![
                    -(pos + dist / 2.0 + dw / 2.0) - dw / 4.0,
                    -(pos - dist / 2.0) - dw / 4.0,
                    pos - dist / 2.0 + dw / 4.0,
                    pos + dist / 2.0 + dw / 2.0 + dw / 4.0,
                ],
                vec![
                    (dw / 2.0, 0.9 * dart_depth),
                    (dw / 2.0, dart_depth),
                    (dw / 2.0, dart_depth),
                    (dw / 2.0, 0.9 * dart_depth),
                ],
            )
        } else {
            (
                vec![-pos - dw / 2.0, pos + dw / 2.0],
                vec![(dw, dart_depth), (dw, dart_depth)],
            )
        };
        let mut pieces = vec![top];
        for (off, (w, side)) in offsets.iter().zip(shapes) {
            let last = pieces.pop().unwrap();
            let shape = dart_shape(&mut g.sketch, w, None, Some(side))?;
            let offset = g.sketch.length(last) - top_len / 2.0 + off;
            let left_over = add_dart(g, id, &shape, last, offset)?;
            pieces.extend(left_over);
        }
        let l = g.sketch.seq_length(&pieces);
        Interface::new(id, pieces, l / fp.match_top)
    } else {
        Interface::new(id, vec![top], g.sketch.length(top) / fp.match_top)
    };
    let p = &mut g.panels[id];
    p.interfaces
        .insert("bottom".into(), Interface::new(id, bottom_edges, 1.0));
    p.interfaces.insert("right".into(), right);
    p.interfaces.insert("left".into(), left);
    p.interfaces.insert("top".into(), top_inter);
    Ok(id)
}

/// GarmentCode's `PencilSkirt` (design group `pencil-skirt`): a front and a back fitted
/// panel with darts and optional slits.
pub fn pencil_skirt(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    tag: &str,
    length: Option<f64>,
    rise: Option<f64>,
    slit: bool,
) -> Result<Part, BuildError> {
    let rise = rise_of(d, "pencil-skirt", rise)?;
    let (waist, hips_depth, back) = eval_rise(body, rise)?;
    let length = match length {
        Some(l) => l - hips_depth,
        None => d.num("pencil-skirt.length")? * body.get("_leg_length")?,
    };
    let suffix = tag_suffix(tag);
    let slits = |k: &str| -> Result<f64, BuildError> { Ok(if slit { d.num(k)? } else { 0.0 }) };
    let (hips, hip_back) = (body.get("hips")?, body.get("hip_back_width")?);
    let (b_waist, waist_back) = (body.get("waist")?, body.get("waist_back_width")?);
    let front_name = format!("skirt_front{suffix}");
    let f = fitted_skirt_panel(
        g,
        body,
        d,
        &FittedPanel {
            name: &front_name,
            waist: (waist - back) / 2.0,
            hips: (hips - hip_back) / 2.0,
            hips_depth,
            length,
            hipline_ext: 1.0,
            dart_position: body.get("bust_points")? / 2.0,
            dart_frac: 0.8,
            double_dart: false,
            match_top: b_waist - waist_back,
            slit: slits("pencil-skirt.front_slit")?,
            left_slit: slits("pencil-skirt.left_slit")?,
            right_slit: slits("pencil-skirt.right_slit")?,
        },
    )?;
    let level = body.get("_waist_level")?;
    g.panels[f].translate_to(&mut g.sketch, [0.0, level, 25.0]);
    let back_name = format!("skirt_back{suffix}");
    let b = fitted_skirt_panel(
        g,
        body,
        d,
        &FittedPanel {
            name: &back_name,
            waist: back / 2.0,
            hips: hip_back / 2.0,
            hips_depth,
            length,
            hipline_ext: 1.05,
            dart_position: body.get("bum_points")? / 2.0,
            dart_frac: 0.85,
            double_dart: true,
            match_top: waist_back,
            slit: slits("pencil-skirt.back_slit")?,
            left_slit: slits("pencil-skirt.left_slit")?,
            right_slit: slits("pencil-skirt.right_slit")?,
        },
    )?;
    g.panels[b].translate_to(&mut g.sketch, [0.0, level, -20.0]);
    let length = g.panels[f].length(&g.sketch);
    let mut part = front_back_part(g, f, b, length, rise)?;
    // the waist runs around the body: the front's edges flipped, the back's reversed
    let (ft, bt) = (g.interface(f, "top")?, g.interface(b, "top")?);
    part.interfaces.insert(
        "top".into(),
        Interface::concat(&[&ft.flip_edges(), &bt.reverse(true)]),
    );
    Ok(part)
}
