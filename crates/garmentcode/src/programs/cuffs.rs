//! Cuffs for sleeves and trouser legs (GarmentCode's `CuffBand`, `CuffSkirt`,
//! `CuffBandSkirt`).

use super::bands::straight_band_panel;
use super::skirt2::skirt_panel;
use super::{front_back_part, Part};
use crate::{BuildError, Garment};

/// The cuff design (cm where noted).
#[derive(Clone, Copy, Debug)]
pub struct CuffDesign {
    /// The opening the cuff closes around (cm).
    pub b_width: f64,
    /// The cuff's length (cm).
    pub cuff_len: f64,
    /// The share of `cuff_len` that is the flared skirt (the rest is the band).
    pub skirt_fraction: f64,
    /// The skirt's bottom width over its top width.
    pub skirt_flare: f64,
    /// The skirt's top gathered by this factor.
    pub skirt_ruffle: f64,
}

fn front_back(g: &mut Garment, f: usize, b: usize, length: f64) -> Result<Part, BuildError> {
    g.panels[f].translate_by(&mut g.sketch, [0.0, 0.0, 15.0]);
    g.panels[b].translate_by(&mut g.sketch, [0.0, 0.0, -15.0]);
    front_back_part(g, f, b, length, 1.0)
}

/// GarmentCode's `CuffBand`: a straight band in two halves.
pub fn cuff_band(
    g: &mut Garment,
    tag: &str,
    c: &CuffDesign,
    length: Option<f64>,
) -> Result<Part, BuildError> {
    let l = length.unwrap_or(c.cuff_len);
    let f = straight_band_panel(g, &format!("{tag}_cuff_f"), c.b_width / 2.0, l, None)?;
    let b = straight_band_panel(g, &format!("{tag}_cuff_b"), c.b_width / 2.0, l, None)?;
    let len = g.panels[f].length(&g.sketch);
    front_back(g, f, b, len)
}

/// GarmentCode's `CuffSkirt`: a flared, gathered cuff in two halves.
pub fn cuff_skirt(
    g: &mut Garment,
    tag: &str,
    c: &CuffDesign,
    length: Option<f64>,
) -> Result<Part, BuildError> {
    let l = length.unwrap_or(c.cuff_len);
    let flare = (c.skirt_flare - 1.0) * c.b_width / 2.0;
    let mut half = |side: &str| {
        let name = format!("{tag}_cuff_skirt_{side}");
        skirt_panel(
            g,
            &name,
            c.b_width / 2.0,
            l,
            c.skirt_ruffle,
            None,
            0.0,
            flare,
        )
    };
    let (f, b) = (half("f")?, half("b")?);
    let len = g.panels[f].length(&g.sketch);
    front_back(g, f, b, len)
}

/// GarmentCode's `CuffBandSkirt`: a band with a flared cuff below it.
pub fn cuff_band_skirt(g: &mut Garment, tag: &str, c: &CuffDesign) -> Result<Part, BuildError> {
    let band = cuff_band(g, tag, c, Some(c.cuff_len * (1.0 - c.skirt_fraction)))?;
    let skirt = cuff_skirt(g, tag, c, Some(c.cuff_len * c.skirt_fraction))?;
    g.place_below(&skirt.panels, &band.panels, 2.0);
    g.stitch(band.interface("bottom")?, skirt.interface("top")?)?;
    let mut part = Part {
        panels: band.panels.iter().chain(&skirt.panels).copied().collect(),
        length: band.length + skirt.length,
        ..Default::default()
    };
    part.interfaces
        .insert("top".into(), band.interface("top")?.clone());
    part.interfaces
        .insert("bottom".into(), skirt.interface("bottom")?.clone());
    Ok(part)
}

/// The cuff class by GarmentCode's name.
pub fn cuff(g: &mut Garment, class: &str, tag: &str, c: &CuffDesign) -> Result<Part, BuildError> {
    match class {
        "CuffBand" => cuff_band(g, tag, c, None),
        "CuffSkirt" => cuff_skirt(g, tag, c, None),
        "CuffBandSkirt" => cuff_band_skirt(g, tag, c),
        other => Err(BuildError::Geometry(format!("unknown cuff {other}"))),
    }
}
