//! Sleeves (GarmentCode's `sleeves.py`): the ArmholeCurve opening, `even_armhole_openings`,
//! `SleevePanel` and the sleeve of two panels.

use garmentgen_design::{BodyParams, Design};

use super::Part;
use crate::curve::{self, Curve};
use crate::interface::Interface;
use crate::operators::curve_match_tangents;
use crate::panel::{rot_z, Panel};
use crate::sketch::{EId, Shape};
use crate::{BuildError, Garment, P2};

/// The ArmholeCurve pair: the bodice cut-out (a cubic from (0, 0) to (incl, width)) and the
/// matching sleeve opening (GarmentCode's `ArmholeCurve` with `invert`), `angle` in radians.
pub fn armhole_curve(
    g: &mut Garment,
    incl: f64,
    width: f64,
    angle: f64,
    mix: f64,
) -> Result<(Vec<EId>, Vec<EId>), BuildError> {
    let sk = &mut g.sketch;
    let (a, b) = (sk.vertex([0.0, 0.0]), sk.vertex([incl, width]));
    let proj = sk.edge(a, b, Shape::Bezier(vec![[0.2, -0.35], [0.5, -0.2]]))?;
    let target = sk.length(proj);
    let chord = curve::norm([incl, width]);
    // the inverse: from (incl, width) down by the chord, turned by -angle about its start
    let s0: P2 = [incl, width];
    let d = [0.0, -chord];
    let (c, s) = ((-angle).cos(), (-angle).sin());
    let e0 = curve::add(s0, [c * d[0] - s * d[1], s * d[0] + c * d[1]]);
    let inv = Curve::Cubic(
        s0,
        curve::rel_to_abs(s0, e0, [0.2, -0.35]),
        curve::rel_to_abs(s0, e0, [0.5, 0.2]),
        e0,
    );
    let r = {
        let v = curve::sub(e0, s0);
        curve::scale(v, 1.0 / curve::norm(v))
    };
    let extra = if mix > 0.0 {
        curve::scale([0.0, -1.0], mix)
    } else {
        curve::scale([-1.0, 0.0], -mix)
    };
    let dir = curve::add(curve::scale(r, 1.0 - mix), extra);
    let Curve::Cubic(p0, p1, p2, p3) = inv else {
        unreachable!()
    };
    let fin = curve_match_tangents([p0, p1, p2, p3], [0.0, -1.0], dir, target);
    let (vs, ve) = (sk.vertex(fin[0]), sk.vertex(fin[3]));
    let rel = vec![
        curve::abs_to_rel(fin[0], fin[3], fin[1]),
        curve::abs_to_rel(fin[0], fin[3], fin[2]),
    ];
    let mut open = vec![sk.edge(vs, ve, Shape::Bezier(rel))?];
    sk.reverse_seq(&mut open);
    Ok((vec![proj], open))
}

/// Where the segment a -> b crosses curve `c` (its parameter), if it does.
fn cross_param(c: &Curve, a: P2, b: P2) -> Option<f64> {
    let d = curve::sub(b, a);
    let side = |t: f64| curve::cross(d, curve::sub(c.point(t), a));
    let n = 400;
    for k in 0..n {
        let (t0, t1) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        let (f0, f1) = (side(t0), side(t1));
        if f0 == 0.0 || f0.signum() != f1.signum() {
            let (mut lo, mut hi) = (t0, t1);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if side(m).signum() == side(lo).signum() {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let t = 0.5 * (lo + hi);
            let u = curve::dot(curve::sub(c.point(t), a), d) / curve::dot(d, d);
            if (0.0..=1.0).contains(&u) {
                return Some(t);
            }
        }
    }
    None
}

/// GarmentCode's `even_armhole_openings`: moves part of the longer front opening to the back,
/// so that both meet the sleeve's top seam at the same height, and turns them upright.
pub fn even_armhole_openings(
    g: &mut Garment,
    front: &mut Vec<EId>,
    back: &mut Vec<EId>,
    tol: f64,
) -> Result<(), BuildError> {
    let sk = &mut g.sketch;
    let f_start = sk.v[sk.e[front[0]].start];
    let f_end = sk.v[sk.e[*front.last().unwrap()].end];
    // the back mirrored over the x axis, reversed and appended after the front
    let (mut cb, _) = sk.copy_chain(back);
    sk.reflect_seq(&cb, [0.0, 0.0], [1.0, 0.0]);
    sk.reverse_seq(&mut cb);
    let o = sk.v[sk.e[cb[0]].start];
    sk.translate_seq(&cb, curve::sub(f_end, o));
    let cb_end = sk.v[sk.e[*cb.last().unwrap()].end];
    let vec = curve::sub(cb_end, f_start);
    let perp = [-vec[1], vec[0]];
    let mid = curve::lerp(f_start, cb_end, 0.5);
    let (a, b) = (
        curve::sub(mid, curve::scale(perp, 20.0)),
        curve::add(mid, curve::scale(perp, 20.0)),
    );
    let last = *front.last().unwrap();
    if let Some(t) = cross_param(&sk.seg(last), a, b) {
        if t > tol && t < 1.0 - tol {
            let pieces = sk.subdivide(last, &[t, 1.0 - t], false)?;
            front.pop();
            front.push(pieces[0]);
            // the rest goes to the back, mirrored: its own vertices
            let (mut moved, _) = sk.copy_chain(&pieces[1..]);
            sk.reflect_seq(&moved, [0.0, 0.0], [1.0, 0.0]);
            sk.reverse_seq(&mut moved);
            let back_end = sk.e[*back.last().unwrap()].end;
            let o = sk.v[sk.e[moved[0]].start];
            sk.translate_seq(&moved, curve::sub(sk.v[back_end], o));
            sk.e[moved[0]].start = back_end;
            back.extend(moved);
        }
    }
    let angle = (-vec[0] / vec[1]).atan();
    let (fs, bs) = (sk.v[sk.e[front[0]].start], sk.v[sk.e[back[0]].start]);
    sk.rotate_seq(front, fs, -angle);
    sk.rotate_seq(back, bs, angle);
    Ok(())
}

/// GarmentCode's `SleevePanel`: the cuff end, the underarm seam, the opening and the top seam.
fn sleeve_panel(
    g: &mut Garment,
    name: &str,
    body: &BodyParams,
    d: &Design,
    open: &mut [EId],
    length_shift: f64,
) -> Result<usize, BuildError> {
    let shoulder = body.get("_shoulder_incl")?.to_radians();
    let rest = d.num("sleeve.sleeve_angle")?.to_radians().max(shoulder);
    let sk = &mut g.sketch;
    let o0 = sk.v[sk.e[open[0]].start];
    let o1 = sk.v[sk.e[*open.last().unwrap()].end];
    let end_width =
        (d.num("sleeve.end_width")? * (o0[1] - o1[1]).abs()).max(body.get("wrist")? / 2.0);
    let ruffle = d.num("sleeve.connect_ruffle")?;
    if ruffle != 1.0 {
        // GarmentCode's EdgeSequence.extend: the opening stretched by the ruffle along its
        // chord, its first vertex fixed (control points follow, being edge-relative)
        let v0 = sk.v[sk.e[open[0]].start];
        let chord = curve::sub(sk.v[sk.e[*open.last().unwrap()].end], v0);
        let u = curve::scale(chord, 1.0 / curve::norm(chord));
        for v in sk.chain_vertices(open) {
            let along = curve::dot(curve::sub(sk.v[v], v0), u);
            sk.v[v] = curve::sub(sk.v[v], curve::scale(u, (1.0 - ruffle) * along));
        }
    }
    let (o0, o1) = (
        sk.v[sk.e[open[0]].start],
        sk.v[sk.e[*open.last().unwrap()].end],
    );
    let (open_len, arm_w) = ((o1[0] - o0[0]).abs(), (o1[1] - o0[1]).abs());
    let length =
        (d.num("sleeve.length")? * (body.get("arm_length")? - open_len) + length_shift).max(5.0);
    let v0 = sk.vertex([0.0, 0.0]);
    let v1 = sk.vertex([0.0, -end_width]);
    let e0 = sk.line(v0, v1)?;
    let start = sk.e[open[0]].start;
    let at = sk.v[start];
    sk.translate_seq(open, curve::sub([length, -arm_w], at));
    let e1 = sk.line(v1, start)?;
    let last = sk.e[*open.last().unwrap()].end;
    let top = sk.line(last, v0)?;
    let mut edges = vec![e0, e1];
    edges.extend(open.iter());
    edges.push(top);
    let mut top_edges = vec![top];
    if d.flag("sleeve.standing_shoulder")? && rest > shoulder + 5f64.to_radians() {
        let l = d.num("sleeve.standing_shoulder_len")?;
        let s = sk.v[last];
        let nv = sk.vertex([
            s[0] - l * (rest - shoulder).cos(),
            s[1] + l * (rest - shoulder).sin(),
        ]);
        let stand = sk.line(last, nv)?;
        sk.e[top].start = nv;
        edges.insert(edges.len() - 1, stand);
        top_edges = vec![stand, top];
    }
    let id = g.panels.len();
    let mut p = Panel::new(name, edges.clone());
    p.interfaces
        .insert("in".into(), Interface::new(id, open.to_vec(), ruffle));
    p.interfaces.insert(
        "out".into(),
        Interface::new(id, vec![e0], d.num("sleeve.cuff.top_ruffle")?),
    );
    p.interfaces
        .insert("top".into(), Interface::new(id, top_edges, 1.0));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, vec![e1], 1.0));
    let pivot = g.sketch.v[g.sketch.e[*edges.last().unwrap()].start];
    p.set_pivot(&mut g.sketch, pivot, false);
    g.add_panel(p);
    let y = body.get("height")? - body.get("head_l")?;
    g.panels[id].translate_to(&mut g.sketch, [-body.get("shoulder_w")? / 2.0, y, 0.0]);
    Ok(id)
}

/// GarmentCode's `Sleeve` (with sleeves): its projections into the bodice, and its panels.
pub struct Sleeve {
    /// The edges the sleeve cuts into the bodice's front...
    pub front_proj: Vec<EId>,
    /// ...and back.
    pub back_proj: Vec<EId>,
    /// The sleeve's panels and interfaces.
    pub part: Part,
}

/// GarmentCode's `Sleeve`: the sleeve and its armhole cut-outs, for a front and a back bodice
/// whose widths at the armhole are `fw` and `bw`, the armhole `cw` wide (cm).
pub fn sleeve(
    g: &mut Garment,
    tag: &str,
    body: &BodyParams,
    d: &Design,
    fw: f64,
    bw: f64,
    cw: f64,
) -> Result<Sleeve, BuildError> {
    let balance = body.get("_base_sleeve_balance")? / 2.0;
    let rest = d
        .num("sleeve.sleeve_angle")?
        .to_radians()
        .max(body.get("_shoulder_incl")?.to_radians());
    let mix = d.num("sleeve.opening_dir_mix")?;
    let (fproj, mut fopen) = armhole_curve(g, fw - balance, cw, rest, mix)?;
    let (bproj, mut bopen) = armhole_curve(g, bw - balance, cw, rest, mix)?;
    if fw != bw {
        let tol = 0.2 / g.sketch.seq_length(&fopen);
        even_armhole_openings(g, &mut fopen, &mut bopen, tol)?;
    }
    let cuff_class = d.class("sleeve.cuff.type")?.map(str::to_string);
    let arm = body.get("arm_length")?;
    let cuff_adj = if cuff_class.is_some() {
        (d.num("sleeve.cuff.cuff_len")? * arm).min(0.7 * d.num("sleeve.length")? * arm)
    } else {
        0.0
    };
    let f = sleeve_panel(
        g,
        &format!("{tag}_sleeve_f"),
        body,
        d,
        &mut fopen,
        -cuff_adj,
    )?;
    g.panels[f].translate_by(&mut g.sketch, [0.0, 0.0, 15.0]);
    let b = sleeve_panel(
        g,
        &format!("{tag}_sleeve_b"),
        body,
        d,
        &mut bopen,
        -cuff_adj,
    )?;
    g.panels[b].translate_by(&mut g.sketch, [0.0, 0.0, -15.0]);
    for side in ["top", "bottom"] {
        let (x, y) = (g.interface(f, side)?, g.interface(b, side)?);
        g.stitch(&x, &y)?;
    }
    let mut part = Part {
        panels: vec![f, b],
        length: 0.0,
        rise: 1.0,
        ..Default::default()
    };
    part.interfaces.insert(
        "in".into(),
        Interface::concat(&[&g.interface(f, "in")?, &g.interface(b, "in")?.reverse(true)]),
    );
    let out = Interface::concat(&[&g.interface(f, "out")?, &g.interface(b, "out")?]);
    part.interfaces.insert("out".into(), out.clone());
    if let Some(class) = cuff_class {
        // the cuff: as wide as the sleeve end (at least the wrist), turned to hang from it
        let c = super::cuffs::CuffDesign {
            b_width: (g.sketch.seq_length(&out.edges) / d.num("sleeve.cuff.top_ruffle")?)
                .max(body.get("wrist")?),
            cuff_len: cuff_adj,
            skirt_fraction: d.num("sleeve.cuff.skirt_fraction")?,
            skirt_flare: d.num("sleeve.cuff.skirt_flare")?,
            skirt_ruffle: d.num("sleeve.cuff.skirt_ruffle")?,
        };
        let cf = super::cuffs::cuff(g, &class, &format!("sl_{tag}"), &c)?;
        g.rotate_panels(&cf.panels, &rot_z(-90.0));
        let top = cf.interface("top")?.clone();
        g.place_by_interface_aligned(&cf.panels, &top, &out, 2.0, crate::garment::Align::Top);
        g.stitch(&top, &out)?;
        part.panels.extend(&cf.panels);
        part.interfaces
            .insert("out".into(), cf.interface("bottom")?.clone());
    }
    // turned down to the body's arm angle, about the sleeve's pivot (GarmentCode's
    // Component.rotate_by)
    let r = rot_z(body.get("arm_pose_angle")?);
    g.rotate_panels(&part.panels, &r);
    g.set_panel_label(&part.panels, "arm", true);
    Ok(Sleeve {
        front_proj: fproj,
        back_proj: bproj,
        part,
    })
}
