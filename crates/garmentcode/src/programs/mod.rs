//! GarmentCode's garment programs: each builds its panels from body and design parameters
//! into a [`Garment`] and returns the [`Part`] it made.

pub mod bands;
pub mod bodice;
pub mod cuffs;
pub mod godet;
pub mod levels;
pub mod many_panels;
pub mod pants;
pub mod pencil;
pub mod skirt2;
pub mod skirt_circle;
pub mod sleeves;

use garmentgen_design::{BodyParams, Design};
use indexmap::IndexMap;

use crate::interface::Interface;
use crate::{BuildError, Garment};

/// What a program made: its panels and the interfaces others connect to.
#[derive(Clone, Debug, Default)]
pub struct Part {
    /// Its panels (indices into the garment's).
    pub panels: Vec<usize>,
    /// Its interfaces by name (GarmentCode's).
    pub interfaces: IndexMap<String, Interface>,
    /// GarmentCode's `length()` of the part (cm), for the floor-length check.
    pub length: f64,
    /// The rise it was made at (1: the waist, 0: the hip line), for a waistband above it.
    pub rise: f64,
}

impl Part {
    /// The interface `name`; an error naming it where there is none.
    pub fn interface(&self, name: &str) -> Result<&Interface, BuildError> {
        self.interfaces
            .get(name)
            .ok_or_else(|| BuildError::Geometry(format!("no interface {name}")))
    }
}

/// A front and a back panel sewn at their `right` and `left` interfaces, as most of
/// GarmentCode's two-panel components are: the part with `top` and `bottom` (front then back)
/// and their front and back halves (`top_f`, `top_b`, `bottom_f`, `bottom_b`).
pub fn front_back_part(
    g: &mut Garment,
    f: usize,
    b: usize,
    length: f64,
    rise: f64,
) -> Result<Part, BuildError> {
    for side in ["right", "left"] {
        let (x, y) = (g.interface(f, side)?, g.interface(b, side)?);
        g.stitch(&x, &y)?;
    }
    let mut part = Part {
        panels: vec![f, b],
        length,
        rise,
        ..Default::default()
    };
    let (ft, bt) = (g.interface(f, "top")?, g.interface(b, "top")?);
    let (fb, bb) = (g.interface(f, "bottom")?, g.interface(b, "bottom")?);
    part.interfaces
        .insert("top".into(), Interface::concat(&[&ft, &bt]));
    part.interfaces
        .insert("bottom".into(), Interface::concat(&[&fb, &bb]));
    part.interfaces.insert("top_f".into(), ft);
    part.interfaces.insert("top_b".into(), bt);
    part.interfaces.insert("bottom_f".into(), fb);
    part.interfaces.insert("bottom_b".into(), bb);
    Ok(part)
}

/// The rise a skirt of design group `group` is made at: the caller's, else the group's own.
pub fn rise_of(d: &Design, group: &str, rise: Option<f64>) -> Result<f64, BuildError> {
    match rise {
        Some(r) => Ok(r),
        None => Ok(d.num(&format!("{group}.rise"))?),
    }
}

/// A skirt's length (cm): the caller's, else the hip depth plus the group's `length` fraction
/// of the leg; at least 5 cm (GarmentCode's `min_len`).
pub fn skirt_length(
    body: &BodyParams,
    d: &Design,
    group: &str,
    length: Option<f64>,
    hips_depth: f64,
) -> Result<f64, BuildError> {
    let l = match length {
        Some(l) => l,
        None => hips_depth + d.num(&format!("{group}.length"))? * body.get("_leg_length")?,
    };
    Ok(l.max(5.0))
}

/// The panel-name suffix of a tag ("" for none, else "_tag").
pub fn tag_suffix(tag: &str) -> String {
    if tag.is_empty() {
        String::new()
    } else {
        format!("_{tag}")
    }
}

/// The rise level (GarmentCode's `eval_rise`): 1 is the waist, 0 the hip line. Returns the
/// waist circumference, hip depth and back waist width at that level.
pub fn eval_rise(body: &BodyParams, rise: f64) -> Result<(f64, f64, f64), BuildError> {
    let lerp = |a: f64, b: f64| (1.0 - rise) * a + rise * b;
    Ok((
        lerp(body.get("hips")?, body.get("waist")?),
        rise * body.get("hips_line")?,
        lerp(body.get("hip_back_width")?, body.get("waist_back_width")?),
    ))
}

/// A whole garment (GarmentCode's MetaGarment): the upper garment, the waistband and the lower
/// garment of the design, placed and stitched together, with GarmentCodeData's labels.
/// Returns the garment and its total length (cm) for the floor check.
pub fn meta_garment(body: &BodyParams, design: &Design) -> Result<(Garment, f64), BuildError> {
    let mut g = Garment::default();
    let upper = design.class("meta.upper")?;
    let belt = design.class("meta.wb")?;
    let bottom = design.class("meta.bottom")?;
    let mut length = 0.0;
    let mut previous_bottom: Option<Interface> = None;
    if let Some(u) = upper {
        let top = match u {
            "FittedShirt" => bodice::shirt(&mut g, body, design, true)?,
            "Shirt" => bodice::shirt(&mut g, body, design, false)?,
            other => {
                return Err(BuildError::Geometry(format!(
                    "unknown upper garment {other}"
                )))
            }
        };
        g.set_panel_label(&top.panels, "body", false);
        length += top.length;
        previous_bottom = Some(top.interface("bottom")?.clone());
    }
    // a fitted top holds the bottoms at the waist
    let forced_rise = upper.filter(|u| u.contains("Fitted")).map(|_| 1.0);
    let lower = match bottom {
        None => None,
        Some(b) => Some(match b {
            "SkirtCircle" | "AsymmSkirtCircle" => skirt_circle::skirt_circle(
                &mut g,
                body,
                design,
                "",
                None,
                forced_rise,
                true,
                b == "AsymmSkirtCircle",
            )?,
            "GodetSkirt" => godet::godet_skirt(&mut g, body, design, forced_rise)?,
            "Pants" => pants::pants(&mut g, body, design, forced_rise)?,
            "PencilSkirt" => {
                pencil::pencil_skirt(&mut g, body, design, "", None, forced_rise, true)?
            }
            "SkirtLevels" => levels::skirt_levels(&mut g, body, design, forced_rise)?,
            "SkirtManyPanels" => many_panels::skirt_many_panels(&mut g, body, design, forced_rise)?,
            "Skirt2" => skirt2::skirt2(&mut g, body, design, "", None, forced_rise, true, true)?,
            other => {
                return Err(BuildError::Geometry(format!(
                    "unknown lower garment {other}"
                )))
            }
        }),
    };
    if let Some(kind) = belt {
        let fitted = match kind {
            "StraightWB" => false,
            "FittedWB" => true,
            other => return Err(BuildError::Geometry(format!("unknown waistband {other}"))),
        };
        let rise = lower.as_ref().map_or(1.0, |l| l.rise);
        let wb = bands::waistband(&mut g, body, design, rise, fitted)?;
        let mut top = wb.interface("top")?.clone();
        if let Some(prev) = &previous_bottom {
            g.place_by_interface(&wb.panels, &top, prev, 5.0);
            top = g.stitch(prev, &top)?.1;
        }
        g.label_edges(&top, "lower_interface");
        g.set_panel_label(&wb.panels, "body", false);
        length += wb.length;
        previous_bottom = Some(wb.interface("bottom")?.clone());
    }
    if let Some(lower) = lower {
        let top = lower.interface("top")?.clone();
        let top = match &previous_bottom {
            Some(prev) => {
                g.place_by_interface(&lower.panels, &top, prev, 5.0);
                g.stitch(prev, &top)?.1
            }
            None => top,
        };
        if belt.is_none() {
            g.label_edges(&top, "lower_interface");
        }
        g.set_panel_label(&lower.panels, "leg", false);
        length += lower.length;
    }
    Ok((g, length))
}
