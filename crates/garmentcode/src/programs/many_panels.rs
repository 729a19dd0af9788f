//! GarmentCode's `SkirtManyPanels`: n narrow flared panels around the body.

use std::f64::consts::PI;

use garmentgen_design::{BodyParams, Design};

use super::{eval_rise, Part};
use crate::interface::Interface;
use crate::panel::{align, rot_y, Panel};
use crate::{BuildError, Garment};

/// GarmentCode's `ThinSkirtPanel`: a trapezoid `top_w` wide at the top and `bot_w` at the hem,
/// the hem an arc through edge-relative (0.5, `b_curvature`) unless that is within 1e-4 of 0.
pub fn thin_skirt_panel(
    g: &mut Garment,
    name: &str,
    top_w: f64,
    bot_w: f64,
    length: f64,
    b_curvature: f64,
) -> Result<usize, BuildError> {
    let fl = (bot_w - top_w) / 2.0;
    let sk = &mut g.sketch;
    let mut e = sk.polyline(
        &[
            [0.0, 0.0],
            [fl, length],
            [fl + top_w, length],
            [2.0 * fl + top_w, 0.0],
        ],
        false,
    )?;
    let (first, last) = (sk.e[e[0]].start, sk.e[e[2]].end);
    let closing = if b_curvature.abs() < 1e-4 {
        sk.line(last, first)?
    } else {
        let through = crate::curve::rel_to_abs(sk.v[last], sk.v[first], [0.5, b_curvature]);
        sk.arc_three_points(last, first, through)?
    };
    e.push(closing);
    let id = g.panels.len();
    let mut p = Panel::new(name, e.clone());
    let corner = g.sketch.v[g.sketch.e[e[0]].end];
    p.set_pivot(&mut g.sketch, corner, false);
    p.interfaces
        .insert("right".into(), Interface::new(id, vec![e[0]], 1.0));
    p.interfaces
        .insert("top".into(), Interface::new(id, vec![e[1]], 1.0));
    p.interfaces
        .insert("left".into(), Interface::new(id, vec![e[2]], 1.0));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, vec![e[3]], 1.0));
    Ok(g.add_panel(p))
}

/// GarmentCode's `SkirtManyPanels` (design group `flare-skirt`).
pub fn skirt_many_panels(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    rise: Option<f64>,
) -> Result<Part, BuildError> {
    let n = d.num("flare-skirt.skirt-many-panels.n_panels")? as usize;
    let rise = super::rise_of(d, "flare-skirt", rise)?;
    let (waist, hips_depth, _) = eval_rise(body, rise)?;
    let length = super::skirt_length(body, d, "flare-skirt", None, hips_depth)?;
    let k = 1.0 + d.num("flare-skirt.suns")? * length * 2.0 * PI / waist;
    let pw = waist / n as f64;
    let curve = d.num("flare-skirt.skirt-many-panels.panel_curve")?;
    let front = thin_skirt_panel(g, "skirt_panel_0", pw, pw * k, length, curve)?;
    let bottom = g.interface(front, "bottom")?;
    let dist = g.sketch.seq_length(&bottom.edges) / (2.0 * (PI / n as f64).tan());
    let sk = &mut g.sketch;
    let p = &mut g.panels[front];
    p.translate_to(sk, [-dist, body.get("_waist_level")?, 0.0]);
    p.rotate_by(sk, &rot_y(-90.0));
    let target = [-dist, 0.0, pw / 2.0];
    let tn = (target.iter().map(|x| x * x).sum::<f64>()).sqrt();
    let r = align(p.normal(sk), target.map(|x| x / tn));
    p.rotate_by(sk, &r);
    let top = p.interfaces["top"].clone().reverse(true);
    p.interfaces.insert("top".into(), top);
    // GarmentCode's distribute_Y: each copy turned a further 360/n degrees about y
    let mut panels = vec![front];
    let turn = rot_y(360.0 / n as f64);
    for i in 1..n {
        let c = g.copy_panel(*panels.last().unwrap(), &format!("skirt_panel_{i}"));
        let sk = &mut g.sketch;
        let p = &mut g.panels[c];
        p.rotate_by(sk, &turn);
        let t = crate::panel::mat_vec(&turn, p.translation);
        p.translate_to(sk, t);
        panels.push(c);
    }
    for i in 1..=n {
        let (a, b) = (panels[i - 1], panels[i % n]);
        let (x, y) = (g.interface(a, "left")?, g.interface(b, "right")?);
        g.stitch(&x, &y)?;
    }
    let tops: Vec<Interface> = panels
        .iter()
        .map(|&p| g.interface(p, "top"))
        .collect::<Result<_, _>>()?;
    let mut part = Part {
        length: g.panels[front].length(&g.sketch),
        panels,
        rise,
        ..Default::default()
    };
    part.interfaces.insert(
        "top".into(),
        Interface::concat(&tops.iter().collect::<Vec<_>>()),
    );
    Ok(part)
}
