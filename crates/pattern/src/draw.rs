//! Flat drawings of a pattern: SVG with panel names, edge labels and stitch marks, and a PNG
//! raster (no text, as GarmentCode's) of the same layout.

use crate::geometry::{outline, Curve, P2};
use crate::spec::Specification;
use crate::PatternError;

/// Panels laid out flat, side by side in rows, each in its own frame (cm).
pub struct FlatLayout {
    /// Per panel (in panel order): name, outline shifted into place, offset applied.
    pub panels: Vec<(String, Vec<P2>, P2)>,
    /// The layout's width (cm)...
    pub width: f64,
    /// ...and height (cm).
    pub height: f64,
}

const GAP: f64 = 5.0;
const PER_EDGE: usize = 24;

/// Every panel's outline laid out flat, in panel order (for the pattern drawings).
pub fn layout(spec: &Specification) -> Result<FlatLayout, PatternError> {
    let order = spec.panel_order();
    let mut outlines = Vec::new();
    for name in &order {
        let panel = &spec.pattern.panels[name];
        outlines.push((name.clone(), outline(name, panel, PER_EDGE)?));
    }
    let total: f64 = outlines
        .iter()
        .map(|(_, o)| {
            let (lo, hi) = bbox(o);
            (hi[0] - lo[0] + GAP) * (hi[1] - lo[1] + GAP)
        })
        .sum();
    let row_width = total.sqrt().max(50.0) * 1.5;
    let (mut x, mut y, mut row_h, mut width) = (GAP, GAP, 0.0f64, 0.0f64);
    let mut panels = Vec::new();
    for (name, o) in outlines {
        let (lo, hi) = bbox(&o);
        let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
        if x + w > row_width && x > GAP {
            x = GAP;
            y += row_h + GAP;
            row_h = 0.0;
        }
        let off = [x - lo[0], y - lo[1]];
        panels.push((
            name,
            o.iter().map(|p| [p[0] + off[0], p[1] + off[1]]).collect(),
            off,
        ));
        x += w + GAP;
        width = width.max(x);
        row_h = row_h.max(h);
    }
    Ok(FlatLayout {
        panels,
        width,
        height: y + row_h + GAP,
    })
}

fn bbox(o: &[P2]) -> (P2, P2) {
    o.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        },
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const PALETTE: [&str; 10] = [
    "#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6", "#9a6324",
    "#800000", "#000075",
];

/// The SVG drawing: 1 user unit = 1 cm, y up in the pattern (flipped for SVG).
pub fn svg(spec: &Specification) -> Result<String, PatternError> {
    let lay = layout(spec)?;
    let (w, h) = (lay.width, lay.height);
    let fy = |y: f64| h - y;
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{:.1}cm\" height=\"{:.1}cm\" viewBox=\"0 0 {w:.2} {h:.2}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        w, h
    );
    let mut stitch_of = std::collections::HashMap::new();
    for (i, st) in spec.pattern.stitches.iter().enumerate() {
        for s in &st.sides {
            stitch_of.insert((s.panel.clone(), s.edge), i);
        }
    }
    for (name, poly, off) in &lay.panels {
        let panel = &spec.pattern.panels[name];
        let d: Vec<String> = poly
            .iter()
            .map(|p| format!("{:.3},{:.3}", p[0], fy(p[1])))
            .collect();
        out.push_str(&format!(
            "<polygon points=\"{}\" fill=\"#dde8f0\" fill-opacity=\"0.8\" stroke=\"black\" stroke-width=\"0.25\"/>\n",
            d.join(" ")
        ));
        let n = poly.len() as f64;
        let c = poly
            .iter()
            .fold([0.0, 0.0], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n]);
        let label = panel
            .label
            .as_deref()
            .map(|l| format!(" ({l})"))
            .unwrap_or_default();
        out.push_str(&format!(
            "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"2.5\" text-anchor=\"middle\" font-family=\"sans-serif\">{}{}</text>\n",
            c[0],
            fy(c[1]),
            escape(name),
            escape(&label)
        ));
        for k in 0..panel.edges.len() {
            let curve = Curve::of_edge(name, panel, k)?;
            let m = curve.point(0.5);
            let m = [m[0] + off[0], m[1] + off[1]];
            // a point a little inside the panel: towards the centroid
            let inward = [c[0] - m[0], c[1] - m[1]];
            let l = (inward[0].powi(2) + inward[1].powi(2)).sqrt().max(1e-9);
            let t = [m[0] + 2.0 * inward[0] / l, m[1] + 2.0 * inward[1] / l];
            if let Some(&i) = stitch_of.get(&(name.clone(), k)) {
                let colour = PALETTE[i % PALETTE.len()];
                out.push_str(&format!(
                    "<circle cx=\"{:.2}\" cy=\"{:.2}\" r=\"0.8\" fill=\"{colour}\"/><text x=\"{:.2}\" y=\"{:.2}\" font-size=\"1.8\" fill=\"{colour}\" text-anchor=\"middle\" font-family=\"sans-serif\">s{i}</text>\n",
                    m[0], fy(m[1]), t[0], fy(t[1]) + 0.6
                ));
            }
            if let Some(lbl) = &panel.edges[k].label {
                out.push_str(&format!(
                    "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"1.5\" fill=\"#555\" text-anchor=\"middle\" font-family=\"sans-serif\">{}</text>\n",
                    t[0], fy(t[1]) + 2.2, escape(lbl)
                ));
            }
        }
    }
    out.push_str("</svg>\n");
    Ok(out)
}

/// The largest pattern image: a side of at most this many pixels ...
pub const MAX_IMAGE_SIDE_PX: f64 = 16_384.0;
/// ... and at most this many pixels in all (64 Mpx, 256 MB of RGBA).
pub const MAX_IMAGE_PIXELS: f64 = 64.0 * 1024.0 * 1024.0;

/// The PNG drawing at `px_per_cm` (GarmentCode uses 3): panels filled, outlines black.
pub fn png(spec: &Specification, px_per_cm: f64) -> Result<Vec<u8>, PatternError> {
    if !(px_per_cm.is_finite() && px_per_cm > 0.0) {
        return Err(PatternError::general(format!(
            "png: {px_per_cm} px per cm is not a positive resolution"
        )));
    }
    let lay = layout(spec)?;
    // sized before allocating: a huge layout or resolution is an error, never an abort
    let (wf, hf) = (
        (lay.width * px_per_cm).ceil() + 1.0,
        (lay.height * px_per_cm).ceil() + 1.0,
    );
    if !(wf <= MAX_IMAGE_SIDE_PX && hf <= MAX_IMAGE_SIDE_PX && wf * hf <= MAX_IMAGE_PIXELS) {
        return Err(PatternError::general(format!(
            "png: the pattern ({:.0} × {:.0} cm) at {px_per_cm} px per cm would be {wf:.0} × \
             {hf:.0} px, more than {MAX_IMAGE_SIDE_PX} px a side or {MAX_IMAGE_PIXELS} px in all",
            lay.width, lay.height
        )));
    }
    let (w, h) = (wf as usize, hf as usize);
    let mut img = vec![255u8; w * h * 4];
    let to_px = |p: P2| [p[0] * px_per_cm, (lay.height - p[1]) * px_per_cm];
    for (_, poly, _) in &lay.panels {
        let pts: Vec<P2> = poly.iter().map(|p| to_px(*p)).collect();
        fill_polygon(&mut img, w, h, &pts, [221, 232, 240, 255]);
    }
    for (_, poly, _) in &lay.panels {
        let pts: Vec<P2> = poly.iter().map(|p| to_px(*p)).collect();
        for i in 0..pts.len() {
            line(
                &mut img,
                w,
                h,
                pts[i],
                pts[(i + 1) % pts.len()],
                [0, 0, 0, 255],
            );
        }
    }
    let mut bytes = Vec::new();
    {
        let mut enc = ::png::Encoder::new(&mut bytes, w as u32, h as u32);
        enc.set_color(::png::ColorType::Rgba);
        enc.set_depth(::png::BitDepth::Eight);
        let mut writer = enc
            .write_header()
            .map_err(|e| PatternError::general(format!("png: {e}")))?;
        writer
            .write_image_data(&img)
            .map_err(|e| PatternError::general(format!("png: {e}")))?;
    }
    Ok(bytes)
}

fn put(img: &mut [u8], w: usize, h: usize, x: i64, y: i64, c: [u8; 4]) {
    if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
        let i = (y as usize * w + x as usize) * 4;
        img[i..i + 4].copy_from_slice(&c);
    }
}

fn line(img: &mut [u8], w: usize, h: usize, a: P2, b: P2, c: [u8; 4]) {
    let steps = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).max(1);
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        put(
            img,
            w,
            h,
            (a[0] + t * (b[0] - a[0])).round() as i64,
            (a[1] + t * (b[1] - a[1])).round() as i64,
            c,
        );
    }
}

/// Even-odd scanline fill.
fn fill_polygon(img: &mut [u8], w: usize, h: usize, pts: &[P2], c: [u8; 4]) {
    let n = pts.len();
    for y in 0..h {
        let yc = y as f64 + 0.5;
        let mut xs: Vec<f64> = Vec::new();
        for i in 0..n {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            if (p[1] > yc) != (q[1] > yc) {
                xs.push(p[0] + (yc - p[1]) * (q[0] - p[0]) / (q[1] - p[1]));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks(2) {
            if let [x0, x1] = pair {
                for x in (x0.round() as i64)..(x1.round() as i64) {
                    put(img, w, h, x, y as i64, c);
                }
            }
        }
    }
}
