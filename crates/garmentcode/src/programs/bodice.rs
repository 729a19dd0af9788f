//! Tops (GarmentCode's `bodice.py`, `sleeves.py`, `collars.py`): the fitted bodice halves, the
//! armhole and neckline cut-outs, the strapless top and the shirt made of two mirrored halves.

use std::f64::consts::PI;

use garmentgen_design::{BodyParams, Design};

use super::bands::straight_band_panel;
use super::pencil::add_dart;
use super::Part;
use crate::curve::Curve;
use crate::interface::Interface;
use crate::operators::{curve_from_tangents, cut_corner, dart_shape};
use crate::panel::Panel;
use crate::sketch::{EId, Shape};
use crate::{BuildError, Garment, P2};

/// A torso panel with the interfaces the bodice needs.
struct Torso {
    panel: usize,
    shoulder_corner: [EId; 2],
    collar_corner: [EId; 2],
    /// Half-width at `level` cm below the shoulder tip: (slope x/y of the side, shoulder_w / 2);
    /// None: constant `w`.
    width: WidthRule,
}

enum WidthRule {
    /// Along the side edge's slope (GarmentCode's `BaseBodicePanel.get_width`).
    Slope,
    Constant(f64),
    /// From `w` at the shoulder to `b_w` at `length` below it (the loose torso panels).
    Linear {
        w: f64,
        b_w: f64,
        length: f64,
    },
}

impl Torso {
    fn get_width(&self, g: &Garment, body: &BodyParams, level: f64) -> Result<f64, BuildError> {
        match self.width {
            WidthRule::Constant(w) => Ok(w),
            WidthRule::Linear { w, b_w, length } => Ok(w + level * (b_w - w) / length),
            WidthRule::Slope => {
                let side = *g.interface(self.panel, "outside")?.edges.last().unwrap();
                let e = &g.sketch.e[side];
                let (a, b) = (g.sketch.v[e.start], g.sketch.v[e.end]);
                let (mut x, mut y) = (b[0] - a[0], b[1] - a[1]);
                if y < 0.0 {
                    (x, y) = (-x, -y);
                }
                Ok(level * x / y + body.get("shoulder_w")? / 2.0)
            }
        }
    }
}

/// Collar panels and the interfaces that continue the centre seams up them.
struct CollarPanels {
    panels: Vec<usize>,
    front: Option<Interface>,
    back: Option<Interface>,
}

/// GarmentCode's `SimpleLapelPanel`: (0, 0) -> (depth, 0) -> (depth, -length), and a quadratic
/// back to the start.
fn lapel_panel(g: &mut Garment, name: &str, length: f64, depth: f64) -> Result<usize, BuildError> {
    let sk = &mut g.sketch;
    let v = [
        sk.vertex([0.0, 0.0]),
        sk.vertex([depth, 0.0]),
        sk.vertex([depth, -length]),
    ];
    let e0 = sk.line(v[0], v[1])?;
    let e1 = sk.line(v[1], v[2])?;
    let e2 = sk.edge(v[2], v[0], Shape::Bezier(vec![[0.7, 0.2]]))?;
    let id = g.panels.len();
    let mut p = Panel::new(name, vec![e0, e1, e2]);
    p.interfaces
        .insert("to_collar".into(), Interface::new(id, vec![e0], 1.0));
    p.interfaces
        .insert("to_bodice".into(), Interface::new(id, vec![e1], 1.0));
    Ok(g.add_panel(p))
}

/// GarmentCode's `HoodPanel`: the neck curves (fitted to the neckline lengths by
/// curve_match_tangents), the top and the back of the hood.
#[allow(clippy::too_many_arguments)]
fn hood_panel(
    g: &mut Garment,
    name: &str,
    f_depth: f64,
    b_depth: f64,
    f_length: f64,
    b_length: f64,
    width: f64,
    in_length: f64,
    depth: f64,
) -> Result<usize, BuildError> {
    use crate::curve::rel_to_abs;
    use crate::operators::curve_match_tangents;
    let w = width / 2.0;
    let length = in_length + w / 2.0;
    let cubic = |s: P2, e: P2, c: [P2; 2]| [s, rel_to_abs(s, e, c[0]), rel_to_abs(s, e, c[1]), e];
    let back = curve_match_tangents(
        cubic([-w, -b_depth], [0.0, 0.0], [[0.3, -0.2], [0.6, 0.2]]),
        [1.0, 0.0],
        [1.0, 0.0],
        b_length,
    );
    let front = curve_match_tangents(
        cubic(back[3], [w, -f_depth], [[0.3, 0.2], [0.6, -0.2]]),
        [1.0, 0.0],
        [1.0, 0.0],
        f_length,
    );
    let sk = &mut g.sketch;
    let rel = |c: &[P2; 4]| {
        vec![
            crate::curve::abs_to_rel(c[0], c[3], c[1]),
            crate::curve::abs_to_rel(c[0], c[3], c[2]),
        ]
    };
    // curve_match_tangents gives each curve its own end points (assembly merges equal ones)
    let (a0, a1) = (sk.vertex(back[0]), sk.vertex(back[3]));
    let e0 = sk.edge(a0, a1, Shape::Bezier(rel(&back)))?;
    let (b0, b1) = (sk.vertex(front[0]), sk.vertex(front[3]));
    let e1 = sk.edge(b0, b1, Shape::Bezier(rel(&front)))?;
    let v2 = sk.vertex([1.2 * w, length]);
    let v3 = sk.vertex([1.2 * w - depth, length]);
    let e2 = sk.line(b1, v2)?;
    let e3 = sk.line(v2, v3)?;
    let e4 = sk.edge(v3, a0, Shape::Bezier(vec![[0.2, -0.5]]))?;
    let id = g.panels.len();
    let mut p = Panel::new(name, vec![e0, e1, e2, e3, e4]);
    p.interfaces.insert(
        "to_other_side".into(),
        Interface::new(id, vec![e3, e4], 1.0),
    );
    p.interfaces.insert(
        "to_bodice".into(),
        Interface::new(id, vec![e0, e1], 1.0).reverse(false),
    );
    g.add_panel(p);
    g.panels[id].rotate_by(&mut g.sketch, &crate::panel::rot_y(-90.0));
    g.panels[id].translate_by(&mut g.sketch, [-w, 0.0, 0.0]);
    Ok(id)
}

fn tan_s(body: &BodyParams) -> Result<f64, BuildError> {
    Ok(body.get("_shoulder_incl")?.to_radians().tan())
}

/// GarmentCode's `BodiceFrontHalf`: the fitted front (right half, x <= 0) with a side dart and
/// a waist dart.
fn bodice_front(g: &mut Garment, name: &str, body: &BodyParams) -> Result<Torso, BuildError> {
    let b = |k: &str| body.get(k);
    let tan = tan_s(body)?;
    let w = (b("bust")? - b("back_width")?) / 2.0;
    let waist = (b("waist")? - b("waist_back_width")?) / 2.0;
    let shoulder_incl = tan * w;
    let bottom_d_width = (w - waist) * 2.0 / 3.0;
    let max_len = b("waist_over_bust_line")? - tan * (w - b("shoulder_w")? / 2.0);
    let front_frac = (b("bust")? - b("back_width")?) / 2.0 / b("bust")?;
    let fb_diff = (front_frac - (0.5 - front_frac)) * b("bust")?;
    let side_len =
        b("waist_line")? - tan * (b("back_width")? / 2.0 - b("shoulder_w")? / 2.0) - tan * fb_diff;
    let e = g.sketch.polyline(
        &[
            [0.0, 0.0],
            [-w, 0.0],
            [-w, max_len],
            [0.0, max_len + shoulder_incl],
        ],
        true,
    )?;
    let id = g.add_panel(Panel::new(&format!("{name}_ftorso"), e.clone()));
    // side dart, then the shoulder tip moves in to the shoulder width
    let bust_line = b("waist_line")? - b("_bust_line")?;
    let side_d_width = max_len - side_len;
    let shape = dart_shape(
        &mut g.sketch,
        side_d_width,
        None,
        Some(0.75 * (w - b("bust_points")? / 2.0)),
    )?;
    let side = add_dart(g, id, &shape, e[1], bust_line + side_d_width / 2.0)?;
    let tip = g.sketch.e[*side.last().unwrap()].end;
    g.sketch.v[tip][0] += w - b("shoulder_w")? / 2.0;
    g.sketch.v[tip][1] += tan * (w - b("shoulder_w")? / 2.0);
    // waist dart, then the side corner moves to the waist
    let shape = dart_shape(&mut g.sketch, bottom_d_width, None, Some(0.9 * bust_line))?;
    let bottom = add_dart(
        g,
        id,
        &shape,
        e[0],
        b("bust_points")? / 2.0 + bottom_d_width / 2.0,
    )?;
    let corner = g.sketch.e[*bottom.last().unwrap()].end;
    g.sketch.v[corner][0] = -(waist + bottom_d_width);
    let edges = g.panels[id].edges.clone();
    let n = edges.len();
    let p = &mut g.panels[id];
    p.interfaces
        .insert("outside".into(), Interface::new(id, side.clone(), 1.0));
    p.interfaces
        .insert("inside".into(), Interface::new(id, vec![edges[n - 1]], 1.0));
    p.interfaces.insert(
        "shoulder".into(),
        Interface::new(id, vec![edges[n - 2]], 1.0),
    );
    p.interfaces
        .insert("bottom".into(), Interface::new(id, bottom, 1.0));
    let y = b("height")? - b("head_l")? - max_len - shoulder_incl;
    p.translate_to(&mut g.sketch, [0.0, y, 0.0]);
    Ok(Torso {
        panel: id,
        shoulder_corner: [edges[n - 3], edges[n - 2]],
        collar_corner: [edges[n - 2], edges[n - 1]],
        width: WidthRule::Slope,
    })
}

/// GarmentCode's `BodiceBackHalf`: the fitted back with two waist darts.
fn bodice_back(g: &mut Garment, name: &str, body: &BodyParams) -> Result<Torso, BuildError> {
    let b = |k: &str| body.get(k);
    let tan = tan_s(body)?;
    let w = b("back_width")? / 2.0;
    let waist = b("waist_back_width")? / 2.0;
    let waist_width = if waist < w { w } else { waist };
    let shoulder_incl = tan * w;
    let length = b("waist_line")? - tan * (w - b("shoulder_w")? / 2.0);
    let sk = &mut g.sketch;
    let v0 = sk.vertex([0.0, shoulder_incl / 4.0]);
    let v1 = sk.vertex([-waist_width, 0.0]);
    let e0 = curve_from_tangents(sk, v0, v1, Some([-1.0, 0.0]), None, [0.5, 0.0])?;
    let v2 = sk.vertex([-w, b("waist_line")? - b("_bust_line")?]);
    let v3 = sk.vertex([-w, length]);
    let v4 = sk.vertex([0.0, length + shoulder_incl]);
    let e1 = sk.line(v1, v2)?;
    let e2 = sk.line(v2, v3)?;
    let e3 = sk.line(v3, v4)?;
    let e4 = sk.line(v4, v0)?;
    let id = g.add_panel(Panel::new(
        &format!("{name}_btorso"),
        vec![e0, e1, e2, e3, e4],
    ));
    let mut bottom = vec![e0];
    if waist < w {
        let w_diff = waist_width - waist;
        let side_adj = if w_diff < 4.0 { 0.0 } else { w_diff / 6.0 };
        let dw = (w_diff - side_adj) / 2.0;
        let depth = length - b("_bust_line")?;
        let pos = b("bum_points")? / 2.0;
        let dist = pos / 2.0;
        let shape = dart_shape(&mut g.sketch, dw, None, Some(0.9 * depth))?;
        let mut pieces = add_dart(g, id, &shape, e0, pos + dist / 2.0 + dw + dw / 2.0)?;
        let first = pieces.remove(0);
        let shape = dart_shape(&mut g.sketch, dw, None, Some(depth))?;
        let mut left = add_dart(g, id, &shape, first, pos - dist / 2.0 + dw / 2.0)?;
        left.extend(pieces);
        bottom = left;
        let corner = g.sketch.e[*bottom.last().unwrap()].end;
        g.sketch.v[corner][0] += side_adj;
    }
    let p = &mut g.panels[id];
    p.interfaces
        .insert("outside".into(), Interface::new(id, vec![e1, e2], 1.0));
    p.interfaces
        .insert("inside".into(), Interface::new(id, vec![e4], 1.0));
    p.interfaces
        .insert("shoulder".into(), Interface::new(id, vec![e3], 1.0));
    p.interfaces
        .insert("bottom".into(), Interface::new(id, bottom, 1.0));
    let y = b("height")? - b("head_l")? - length - shoulder_incl;
    p.translate_to(&mut g.sketch, [0.0, y, 0.0]);
    Ok(Torso {
        panel: id,
        shoulder_corner: [e2, e3],
        collar_corner: [e3, e4],
        width: WidthRule::Constant(w),
    })
}

/// GarmentCode's `TorsoFrontHalfPanel` / `TorsoBackHalfPanel` (the loose Shirt): a trapezoid
/// `shirt.width` of the bust wide, flaring by `shirt.flare` to the hem.
fn torso_panel(
    g: &mut Garment,
    name: &str,
    body: &BodyParams,
    d: &Design,
    front: bool,
) -> Result<Torso, BuildError> {
    let b = |k: &str| body.get(k);
    let tan = tan_s(body)?;
    let m_w = d.num("shirt.width")? * b("bust")?;
    let frac = if front {
        (b("bust")? - b("back_width")?) / 2.0 / b("bust")?
    } else {
        b("back_width")? / 2.0 / b("bust")?
    };
    let w = frac * m_w;
    let b_w = frac * d.num("shirt.flare")? * m_w;
    let shoulder_incl = tan * w;
    let mut length = d.num("shirt.length")? * b("waist_line")?;
    if front {
        length -= tan * (frac - (0.5 - frac)) * b("bust")?;
    }
    let e = g.sketch.polyline(
        &[
            [0.0, 0.0],
            [-b_w, 0.0],
            [-w, length],
            [0.0, length + shoulder_incl],
        ],
        true,
    )?;
    let suffix = if front { "ftorso" } else { "btorso" };
    let id = g.add_panel(Panel::new(&format!("{name}_{suffix}"), e.clone()));
    let waist_part = if front {
        (b("waist")? - b("waist_back_width")?) / 2.0
    } else {
        b("waist_back_width")? / 2.0
    };
    let p = &mut g.panels[id];
    p.interfaces
        .insert("outside".into(), Interface::new(id, vec![e[1]], 1.0));
    p.interfaces
        .insert("inside".into(), Interface::new(id, vec![e[3]], 1.0));
    p.interfaces
        .insert("shoulder".into(), Interface::new(id, vec![e[2]], 1.0));
    p.interfaces.insert(
        "bottom".into(),
        Interface::new(id, vec![e[0]], b_w / waist_part),
    );
    let y = b("height")? - b("head_l")? - length - shoulder_incl;
    p.translate_to(&mut g.sketch, [0.0, y, 0.0]);
    Ok(Torso {
        panel: id,
        shoulder_corner: [e[1], e[2]],
        collar_corner: [e[2], e[3]],
        width: WidthRule::Linear { w, b_w, length },
    })
}

/// An armhole cut-out (GarmentCode's armhole shape functions, the bodice side only).
fn armhole_projection(
    g: &mut Garment,
    kind: &str,
    incl: f64,
    width: f64,
    coeff: f64,
) -> Result<Vec<EId>, BuildError> {
    let sk = &mut g.sketch;
    Ok(match kind {
        "ArmholeSquare" => sk.polyline(&[[0.0, 0.0], [incl, 0.0], [incl, width]], false)?,
        "ArmholeAngle" => {
            let di = incl * (1.0 - coeff);
            sk.polyline(&[[0.0, 0.0], [di, coeff * width], [incl, width]], false)?
        }
        "ArmholeCurve" => {
            // GarmentCode reverses the curve from (incl, width) to (0, 0): these are its control
            // points after the reversal
            let (a, b) = (sk.vertex([0.0, 0.0]), sk.vertex([incl, width]));
            vec![sk.edge(a, b, Shape::Bezier(vec![[0.2, -0.35], [0.5, -0.2]]))?]
        }
        other => {
            return Err(BuildError::Geometry(format!(
                "unknown armhole shape {other}"
            )))
        }
    })
}

/// A neckline half (GarmentCode's `*NeckHalf`): from (0, 0) to (width / 2, -depth).
#[allow(clippy::too_many_arguments)]
fn neckline(
    g: &mut Garment,
    kind: &str,
    depth: f64,
    width: f64,
    angle: f64,
    flip: bool,
    bx: f64,
    by: f64,
) -> Result<Vec<EId>, BuildError> {
    let sk = &mut g.sketch;
    let end: P2 = [width / 2.0, -depth];
    let v_neck = |sk: &mut crate::Sketch| sk.polyline(&[[0.0, 0.0], end], false);
    Ok(match kind {
        "VNeckHalf" => v_neck(sk)?,
        "SquareNeckHalf" => sk.polyline(&[[0.0, 0.0], [0.0, -depth], end], false)?,
        "TrapezoidNeckHalf" => {
            let a = angle.to_radians();
            if (angle).abs() < 1.0 || (angle - 180.0).abs() < 1.0 {
                v_neck(sk)?
            } else {
                let x = -depth * a.cos() / a.sin();
                if x > width / 2.0 {
                    v_neck(sk)?
                } else {
                    sk.polyline(&[[0.0, 0.0], [x, -depth], end], false)?
                }
            }
        }
        "CurvyNeckHalf" => {
            let s = if flip { -1.0 } else { 1.0 };
            let (a, b) = (sk.vertex([0.0, 0.0]), sk.vertex(end));
            vec![sk.edge(a, b, Shape::Bezier(vec![[0.4, s * 0.3], [0.8, -s * 0.3]]))?]
        }
        "CircleArcNeckHalf" => {
            // GarmentCode's CircleEdgeFactory.from_points_angle
            let mut alpha = angle.to_radians();
            let sum = alpha > PI;
            if sum {
                alpha = 2.0 * PI - alpha;
            }
            let rho = 1.0 / (2.0 * (alpha / 2.0).sin());
            let h = 1.0 / (2.0 * (alpha / 2.0).tan());
            let mut cy = if sum { rho + h } else { rho - h };
            if !flip {
                cy = -cy; // right = not flip
            }
            let (a, b) = (sk.vertex([0.0, 0.0]), sk.vertex(end));
            vec![sk.edge(a, b, Shape::Circle { cy })?]
        }
        "CircleNeckHalf" => {
            let (a, b) = (sk.vertex([0.0, 0.0]), sk.vertex([width, 0.0]));
            let arc = sk.arc_three_points(a, b, end)?;
            vec![sk.subdivide(arc, &[0.5, 0.5], true)?[0]]
        }
        "Bezier2NeckHalf" => {
            let s = if flip { 1.0 } else { -1.0 };
            let (a, b) = (sk.vertex([0.0, 0.0]), sk.vertex(end));
            vec![sk.edge(a, b, Shape::Bezier(vec![[bx, s * by]]))?]
        }
        other => return Err(BuildError::Geometry(format!("unknown neckline {other}"))),
    })
}

/// GarmentCode's `_adjust_top_level` (strapless tops): lowers the shoulder edge's neck end by
/// `in_level` and slides its outer end down the side by `out_level`.
fn adjust_top_level(
    g: &mut Garment,
    t: &Torso,
    mut out_level: f64,
    in_level: f64,
    target_remove: Option<f64>,
) -> Result<(), BuildError> {
    let top = g.interface(t.panel, "shoulder")?.edges[0];
    let (s, e) = (g.sketch.e[top].start, g.sketch.e[top].end);
    let min_y = g.sketch.v[s][1].min(g.sketch.v[e][1]);
    let (ins, out) = if g.sketch.v[s][1] > g.sketch.v[e][1] {
        (s, e)
    } else {
        (e, s)
    };
    g.sketch.v[ins][1] = min_y - in_level;
    let side = *g.interface(t.panel, "outside")?.edges.last().unwrap();
    let (a, b2) = (g.sketch.e[side].start, g.sketch.e[side].end);
    let bot = if a != out { a } else { b2 };
    let (po, pb) = (g.sketch.v[out], g.sketch.v[bot]);
    if let Some(remove) = target_remove {
        let sin_a = (po[1] - pb[1]).abs() / g.sketch.length(side);
        out_level += (remove - out_level / sin_a) * sin_a;
    }
    g.sketch.v[out][0] -= out_level * (po[0] - pb[0]).abs() / (po[1] - pb[1]).abs();
    g.sketch.v[out][1] = min_y - out_level;
    Ok(())
}

/// GarmentCode's `BodiceHalf`: the torso front and back of one half (fitted or loose) with
/// their armhole and neckline, or the fitted strapless top.
fn bodice_half(
    g: &mut Garment,
    name: &str,
    body: &BodyParams,
    d: &Design,
    fitted: bool,
) -> Result<Part, BuildError> {
    let front = if fitted {
        bodice_front(g, name, body)?
    } else {
        torso_panel(g, name, body, d, true)?
    };
    g.panels[front.panel].translate_by(&mut g.sketch, [0.0, 0.0, 30.0]);
    let back = if fitted {
        bodice_back(g, name, body)?
    } else {
        torso_panel(g, name, body, d, false)?
    };
    g.panels[back.panel].translate_by(&mut g.sketch, [0.0, 0.0, -25.0]);
    let tan = tan_s(body)?;
    let mut collar: Option<CollarPanels> = None;
    let mut sleeve_panels: Vec<usize> = Vec::new();
    // the design values in cm (GarmentCode's eval_dep_params)
    let max_cw = g.sketch.length(front.shoulder_corner[0]) - 1.0;
    let min_cw = body.get("_armscye_depth")?;
    let cw = (min_cw * (1.0 + d.num("sleeve.connecting_width")?)).min(max_cw);
    let (max_w, min_w) = (body.get("_base_sleeve_balance")? - 2.0, body.get("neck_w")?);
    let v = d.num("collar.width")?;
    let width = if v >= 0.0 {
        (1.0 - v) * min_w + v * max_w
    } else {
        v.mul_add(0.0, (1.0 + v) * min_w)
    };
    let fw0 = front.get_width(g, body, 0.0)?;
    let bw0 = back.get_width(g, body, 0.0)?;
    let f_adj = tan * (fw0 - width / 2.0);
    let b_adj = tan * (bw0 - width / 2.0);
    let max_f = g.sketch.length(front.collar_corner[1]) - tan * fw0 - 1.0;
    let max_b = g.sketch.length(back.collar_corner[1]) - tan * bw0 - 1.0;
    let bust_line = body.get("_bust_line")?;
    let f_strapless = (d.num("collar.fc_depth")? * bust_line).min(max_f);
    let b_strapless = (d.num("collar.bc_depth")? * bust_line).min(max_b);
    let (fc_depth, bc_depth) = (f_strapless + f_adj, b_strapless + b_adj);
    if fitted && d.flag("shirt.strapless")? {
        let out = cw - tan * (bw0 - body.get("_base_sleeve_balance")? / 2.0);
        adjust_top_level(g, &back, out, b_strapless, None)?;
        let (fo, bo) = (
            g.interface(front.panel, "outside")?,
            g.interface(back.panel, "outside")?,
        );
        let remove = g.sketch.seq_length(&fo.edges) - g.sketch.seq_length(&bo.edges);
        adjust_top_level(g, &front, out, f_strapless, Some(remove))?;
        for t in [&front, &back] {
            let top = g.interface(t.panel, "shoulder")?;
            g.label_edges(&top, "strapless_top");
        }
    } else {
        let label = format!("{name}_armhole");
        if d.flag("sleeve.sleeveless")? {
            // the armhole cut-outs (GarmentCode's Sleeve, sleeveless: no panels)
            let balance = body.get("_base_sleeve_balance")? / 2.0;
            let shape = d
                .class("sleeve.armhole_shape")?
                .unwrap_or("ArmholeCurve")
                .to_string();
            let sm = d.num("sleeve.smoothing_coeff")?;
            for t in [&front, &back] {
                let incl = t.get_width(g, body, cw)? - balance;
                let proj = armhole_projection(g, &shape, incl, cw, sm)?;
                let cut = cut_corner(g, t.panel, &proj, t.shoulder_corner)?;
                g.label_edges(&Interface::new(t.panel, cut, 1.0), &label);
            }
        } else {
            // GarmentCode's add_sleeves: the sleeve, its armhole cut into the torso, sewn in
            let (fw, bw) = (front.get_width(g, body, cw)?, back.get_width(g, body, cw)?);
            let sl = super::sleeves::sleeve(g, name, body, d, fw, bw, cw)?;
            let f_int = cut_corner(g, front.panel, &sl.front_proj, front.shoulder_corner)?;
            let b_int = cut_corner(g, back.panel, &sl.back_proj, back.shoulder_corner)?;
            let bint = Interface::concat(&[
                &Interface::new(front.panel, f_int.clone(), 1.0).reverse(true),
                &Interface::new(back.panel, b_int.clone(), 1.0).reverse(false),
            ]);
            let sin = sl.part.interface("in")?.clone();
            let (sin, bint) = g.stitch(&sin, &bint)?;
            let gap = -1.0 - body.get("arm_pose_angle")? / 10.0;
            g.place_by_interface_aligned(
                &sl.part.panels,
                &sin,
                &bint,
                gap,
                crate::garment::Align::Top,
            );
            // labelled after the stitch, on the edges as cut: an edge the stitch split loses the
            // label (GarmentCode's order)
            for (t, cut) in [(&front, f_int), (&back, b_int)] {
                let alive: Vec<EId> = cut
                    .into_iter()
                    .filter(|e| g.panels[t.panel].edges.contains(e))
                    .collect();
                g.label_edges(&Interface::new(t.panel, alive, 1.0), &label);
            }
            sleeve_panels = sl.part.panels;
        }
        // the necklines; the sleeve cut replaced the shoulder edge, so each corner is the
        // current shoulder edge and the centre edge
        let label = format!("{name}_collar");
        let neck_shape = |g: &mut Garment,
                          p: &str,
                          depth: f64,
                          kind: Option<&str>|
         -> Result<Vec<EId>, BuildError> {
            let kind = match kind {
                Some(k) => k.to_string(),
                None => d
                    .class(&format!("collar.{p}_collar"))?
                    .unwrap_or("CircleNeckHalf")
                    .to_string(),
            };
            neckline(
                g,
                &kind,
                depth,
                width,
                d.num(&format!("collar.{p}c_angle"))?,
                d.flag(&format!("collar.{p}_flip_curve"))?,
                d.num(&format!("collar.{p}_bezier_x"))?,
                d.num(&format!("collar.{p}_bezier_y"))?,
            )
        };
        let cut_neck =
            |g: &mut Garment, t: &Torso, shape: &[EId]| -> Result<Vec<EId>, BuildError> {
                let shoulder = g.interface(t.panel, "shoulder")?.edges[0];
                cut_corner(g, t.panel, shape, [shoulder, t.collar_corner[1]])
            };
        match d.class("collar.component.style")? {
            None => {
                // GarmentCode's NoPanelsCollar: the neckline shapes only
                for (t, p, depth) in [(&front, "f", fc_depth), (&back, "b", bc_depth)] {
                    let shape = neck_shape(g, p, depth, None)?;
                    let cut = cut_neck(g, t, &shape)?;
                    g.label_edges(&Interface::new(t.panel, cut, 1.0), &label);
                }
            }
            Some(style) => {
                // collar panels: their projections cut into the necklines, their bottom sewn
                // to the cuts
                let depth = d.num("collar.component.depth")?;
                let head = body.get("height")? - body.get("head_l")?;
                let round = Some("CircleNeckHalf");
                let (fproj, bproj, panels, bottom, front_ext, back_ext) = match style {
                    "Turtle" => {
                        // GarmentCode's Turtle: a straight band around round necklines
                        let fproj = neck_shape(g, "f", fc_depth, round)?;
                        let bproj = neck_shape(g, "b", bc_depth, round)?;
                        let (lf, lb) = (g.sketch.seq_length(&fproj), g.sketch.seq_length(&bproj));
                        let hp = head + depth;
                        let cf = straight_band_panel(
                            g,
                            &format!("{name}_collar_front"),
                            lf,
                            depth,
                            None,
                        )?;
                        g.panels[cf].translate_by(&mut g.sketch, [-lf / 2.0, hp, 10.0]);
                        let cb = straight_band_panel(
                            g,
                            &format!("{name}_collar_back"),
                            lb,
                            depth,
                            None,
                        )?;
                        g.panels[cb].translate_by(&mut g.sketch, [-lb / 2.0, hp, -10.0]);
                        let (x, y) = (g.interface(cf, "right")?, g.interface(cb, "right")?);
                        g.stitch(&x, &y)?;
                        let bottom = Interface::concat(&[
                            &g.interface(cf, "bottom")?,
                            &g.interface(cb, "bottom")?,
                        ]);
                        let (fe, be) = (g.interface(cf, "left")?, g.interface(cb, "left")?);
                        (fproj, bproj, vec![cf, cb], bottom, Some(fe), Some(be))
                    }
                    "SimpleLapel" => {
                        let standing = d.flag("collar.component.lapel_standing")?;
                        let kind = d
                            .class("collar.f_collar")?
                            .unwrap_or("CircleNeckHalf")
                            .to_string();
                        let fproj = neckline(
                            g,
                            &kind,
                            fc_depth,
                            width,
                            d.num("collar.fc_angle")?,
                            d.flag("collar.f_flip_curve")?,
                            0.5,
                            0.3,
                        )?;
                        let bproj = neck_shape(g, "b", bc_depth, round)?;
                        let (lf, lb) = (g.sketch.seq_length(&fproj), g.sketch.seq_length(&bproj));
                        let hp = head + 2.0 * depth;
                        let cf = lapel_panel(g, &format!("{name}_collar_front"), lf, depth)?;
                        g.panels[cf].translate_by(&mut g.sketch, [-2.0 * depth, hp, 35.0]);
                        let back_name = format!("{name}_collar_back");
                        let cb = if standing {
                            let cb = straight_band_panel(g, &back_name, lb, depth, None)?;
                            g.panels[cb].translate_by(&mut g.sketch, [-lb / 2.0, hp, -10.0]);
                            let mut right = g.interface(cb, "right")?;
                            right.right_wrong.iter_mut().for_each(|f| *f = true);
                            g.panels[cb].interfaces.insert("right".into(), right);
                            cb
                        } else {
                            let arc = g.sketch.seg(bproj[0]);
                            let Curve::Arc { radius, sweep, .. } = arc else {
                                return Err(BuildError::Geometry(
                                    "the back neckline is not an arc".into(),
                                ));
                            };
                            let cb = super::skirt_circle::circle_arc_panel(
                                g,
                                &back_name,
                                radius,
                                depth,
                                sweep.abs(),
                                None,
                                None,
                            )?;
                            g.panels[cb].translate_by(&mut g.sketch, [-lb, hp, -10.0]);
                            // GarmentCode's two-axis rotation: scipy's intrinsic XYZ [90, 45, 0]
                            let r = crate::panel::mat_mul(
                                &crate::panel::rot_x(90.0),
                                &crate::panel::rot_y(45.0),
                            );
                            g.panels[cb].rotate_by(&mut g.sketch, &r);
                            cb
                        };
                        let (x, y) = (g.interface(cf, "to_collar")?, g.interface(cb, "right")?);
                        g.stitch(&x, &y)?;
                        let mut to_bodice = g.interface(cf, "to_bodice")?;
                        to_bodice.right_wrong.iter_mut().for_each(|f| *f = true);
                        let mut back_side =
                            g.interface(cb, if standing { "bottom" } else { "top" })?;
                        if !standing {
                            back_side.right_wrong.iter_mut().for_each(|f| *f = true);
                        }
                        let bottom = Interface::concat(&[&to_bodice, &back_side]);
                        let be = g.interface(cb, "left")?;
                        (fproj, bproj, vec![cf, cb], bottom, None, Some(be))
                    }
                    "Hood2Panels" => {
                        // GarmentCode's Hood2Panels: one hood panel per half over round necklines
                        let fproj = neck_shape(g, "f", fc_depth, round)?;
                        let bproj = neck_shape(g, "b", bc_depth, round)?;
                        let (lf, lb) = (g.sketch.seq_length(&fproj), g.sketch.seq_length(&bproj));
                        let in_length =
                            body.get("head_l")? * d.num("collar.component.hood_length")?;
                        let hood_depth = width / 2.0 * d.num("collar.component.hood_depth")?;
                        let h = hood_panel(
                            g,
                            &format!("{name}_hood"),
                            fc_depth,
                            bc_depth,
                            lf,
                            lb,
                            width,
                            in_length,
                            hood_depth,
                        )?;
                        g.panels[h].translate_by(&mut g.sketch, [0.0, head + 10.0, 0.0]);
                        let bottom = g.interface(h, "to_bodice")?;
                        let back_side = g.interface(h, "to_other_side")?;
                        (fproj, bproj, vec![h], bottom, None, Some(back_side))
                    }
                    other => return Err(BuildError::Geometry(format!("unknown collar {other}"))),
                };
                let fc = cut_neck(g, &front, &fproj)?;
                let bc = cut_neck(g, &back, &bproj)?;
                let neck = Interface::concat(&[
                    &Interface::new(front.panel, fc.clone(), 1.0),
                    &Interface::new(back.panel, bc.clone(), 1.0),
                ]);
                g.stitch(&neck, &bottom)?;
                // labelled after the stitch, on the edges as cut (GarmentCode's order: an edge
                // the stitch split loses the label)
                for (t, cut) in [(&front, fc), (&back, bc)] {
                    let alive: Vec<EId> = cut
                        .into_iter()
                        .filter(|e| g.panels[t.panel].edges.contains(e))
                        .collect();
                    g.label_edges(&Interface::new(t.panel, alive, 1.0), &label);
                }
                collar = Some(CollarPanels {
                    panels,
                    front: front_ext,
                    back: back_ext,
                });
            }
        }
        let (fs, bs) = (
            g.interface(front.panel, "shoulder")?,
            g.interface(back.panel, "shoulder")?,
        );
        g.stitch(&fs, &bs)?;
    }
    let (fo, bo) = (
        g.interface(front.panel, "outside")?,
        g.interface(back.panel, "outside")?,
    );
    g.stitch(&fo, &bo)?;
    let mut part = Part {
        panels: vec![front.panel, back.panel],
        length: g.panels[back.panel].length(&g.sketch),
        rise: 1.0,
        ..Default::default()
    };
    part.interfaces
        .insert("f_bottom".into(), g.interface(front.panel, "bottom")?);
    part.interfaces
        .insert("b_bottom".into(), g.interface(back.panel, "bottom")?);
    part.panels.extend(&sleeve_panels);
    let mut front_in = g.interface(front.panel, "inside")?;
    let mut back_in = g.interface(back.panel, "inside")?;
    if let Some(c) = collar {
        // the centre seams go on up the collar
        if let Some(f) = c.front {
            front_in = Interface::concat(&[&front_in, &f]);
        }
        if let Some(b) = c.back {
            back_in = Interface::concat(&[&back_in, &b]);
        }
        part.panels.extend(c.panels);
    }
    part.interfaces.insert("front_in".into(), front_in);
    part.interfaces.insert("back_in".into(), back_in);
    Ok(part)
}

/// GarmentCode's `Shirt` / `FittedShirt`: a right half and a mirrored left half sewn at the
/// centre front and back.
pub fn shirt(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    fitted: bool,
) -> Result<Part, BuildError> {
    // an asymmetric top: the left half reads the `left` group (GarmentCode's eval_dep_params:
    // no collar panels on either half; the left half keeps the right's length and depths)
    let (right_d, left_d) = if d.flag("left.enable_asym")? {
        let mut r = d.clone();
        r.set("collar.component.style", garmentgen_design::Value::Null);
        let mut l = r.clone();
        for (path, v) in d.iter() {
            if let Some(rest) = path.strip_prefix("left.") {
                l.set(rest, v.clone());
            }
        }
        l.set("collar.component.style", garmentgen_design::Value::Null);
        (r, l)
    } else {
        (d.clone(), d.clone())
    };
    let right = bodice_half(g, "right", body, &right_d, fitted)?;
    let left = bodice_half(g, "left", body, &left_d, fitted)?;
    for &p in &left.panels {
        g.panels[p].mirror(&mut g.sketch);
    }
    for name in ["front_in", "back_in"] {
        g.stitch(right.interface(name)?, left.interface(name)?)?;
    }
    let mut part = Part {
        panels: right.panels.iter().chain(&left.panels).copied().collect(),
        length: right.length,
        rise: 1.0,
        ..Default::default()
    };
    let bottom = Interface::concat(&[
        &right.interface("f_bottom")?.clone().reverse(false),
        left.interface("f_bottom")?,
        &left.interface("b_bottom")?.clone().reverse(false),
        right.interface("b_bottom")?,
    ]);
    part.interfaces.insert("bottom".into(), bottom);
    Ok(part)
}
