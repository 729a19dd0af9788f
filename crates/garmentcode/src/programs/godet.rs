//! GarmentCode's `GodetSkirt`: a straight or pencil skirt with triangular inserts set into
//! cuts along its hem.

use garmentgen_design::{BodyParams, Design};

use super::{pencil, skirt2, Part};
use crate::interface::Interface;
use crate::operators::cut_into_edge;
use crate::panel::Panel;
use crate::sketch::EId;
use crate::{BuildError, Garment};

/// `n` triangular inserts (w wide, `depth` high) set into cuts along hem edge `edge` of panel
/// `panel` (GarmentCode's `GodetSkirt.inserts`).
#[allow(clippy::too_many_arguments)]
fn inserts(
    g: &mut Garment,
    panel: usize,
    mut edge: EId,
    w: f64,
    depth: f64,
    n: usize,
    mut cuts_dist: f64,
    out: &mut Vec<usize>,
) -> Result<(), BuildError> {
    let l = g.sketch.length(edge);
    let tz = g.panels[panel].translation[2];
    let (lo, hi) = g.bbox_3d(&[panel]);
    let z = tz + tz.signum() * 5.0;
    let (y0, xc) = (lo[1], 0.5 * (lo[0] + hi[0]));
    let mut cut_w = (l - cuts_dist * n as f64) / n as f64;
    if cut_w < 1.0 {
        cut_w = 1.0;
        cuts_dist = (l - n as f64) / n as f64;
    }
    // the insert: a triangle, its two slanted sides the interface
    let base_name = format!("ins_{}", g.panels[panel].name);
    let e = g
        .sketch
        .polyline(&[[0.0, 0.0], [w / 2.0, depth], [w, 0.0]], true)?;
    let id = g.panels.len();
    let mut p = Panel::new(&format!("{base_name}_0"), e.clone());
    p.interfaces
        .insert("0".into(), Interface::new(id, vec![e[0], e[1]], 1.0));
    p.top_center_pivot(&mut g.sketch);
    p.center_x(&g.sketch);
    g.add_panel(p);
    g.panels[id].translate_by(
        &mut g.sketch,
        [xc - n as f64 * w / 2.0 + w / 2.0, y0 + depth, z],
    );
    // GarmentCode's distribute_horisontally: copies side by side, `w` apart along -x of the
    // panel's own frame
    let r = g.panels[id].rotation;
    let zaxis = crate::panel::mat_vec(&r, [0.0, 0.0, 1.0]);
    let dir = [-zaxis[2], 0.0, zaxis[0]];
    let dn = (dir[0] * dir[0] + dir[2] * dir[2]).sqrt();
    let stride = -w;
    let mut batch = vec![id];
    for i in 1..n {
        let c = g.copy_panel(*batch.last().unwrap(), &format!("{base_name}_{i}"));
        g.panels[c].translate_by(
            &mut g.sketch,
            [dir[0] / dn * stride, 0.0, dir[2] / dn * stride],
        );
        batch.push(c);
    }
    let side = ((w / 2.0).powi(2) + depth * depth).sqrt();
    let cut_depth = if side > cut_w / 2.0 {
        (side * side - (cut_w / 2.0).powi(2)).sqrt()
    } else {
        cut_w = 2.0 * (side * side - 1.0).sqrt();
        1.0
    };
    let right = z < 0.0;
    for i in 0..n {
        let offset = cut_w / 2.0 + if i == 0 { cuts_dist / 2.0 } else { cuts_dist };
        let shape = g
            .sketch
            .polyline(&[[0.0, 0.0], [cut_w / 2.0, cut_depth], [cut_w, 0.0]], false)?;
        let cut = cut_into_edge(&mut g.sketch, &shape, edge, offset, right)?;
        g.substitute_edge(panel, edge, &cut.all)?;
        edge = *cut.all.last().unwrap();
        let mut ci = Interface::new(panel, cut.shape.clone(), 1.0);
        if right {
            ci = ci.reverse(false);
        }
        let insert = if right { batch[n - 1 - i] } else { batch[i] };
        let own = g.interface(insert, "0")?;
        g.stitch(&own, &ci)?;
    }
    out.extend(batch);
    Ok(())
}

/// GarmentCode's `GodetSkirt`: a base skirt with godets (triangular inserts) in its hem.
pub fn godet_skirt(
    g: &mut Garment,
    body: &BodyParams,
    d: &Design,
    rise: Option<f64>,
) -> Result<Part, BuildError> {
    let base = match d.class("godet-skirt.base")?.unwrap_or("PencilSkirt") {
        "Skirt2" => skirt2::skirt2(g, body, d, "", None, rise, false, true)?,
        "PencilSkirt" => pencil::pencil_skirt(g, body, d, "", None, rise, false)?,
        other => return Err(BuildError::Geometry(format!("unknown godet base {other}"))),
    };
    let bottom = base.interface("bottom")?.clone();
    let num = d.num("godet-skirt.num_inserts")? / bottom.edges.len() as f64;
    let (w, depth) = (
        d.num("godet-skirt.insert_w")?,
        d.num("godet-skirt.insert_depth")?,
    );
    let cuts = d.num("godet-skirt.cuts_distance")?;
    let mut part = Part {
        panels: base.panels.clone(),
        length: base.length,
        rise: base.rise,
        ..Default::default()
    };
    let mut added = Vec::new();
    for (i, &edge) in bottom.edges.iter().enumerate() {
        inserts(
            g,
            bottom.panels[i],
            edge,
            w,
            depth,
            num as usize,
            cuts,
            &mut added,
        )?;
    }
    part.panels.extend(added);
    // GarmentCode's length() is the base's front panel's height when the garment is done:
    // the front's cuts for the inserts open below the hem, and their depth counts
    part.length = g.panels[base.panels[0]].length(&g.sketch);
    part.interfaces
        .insert("top".into(), base.interface("top")?.clone());
    Ok(part)
}
