//! Orthographic software rendering (z-buffer, two-sided Lambert shading) of triangle meshes to
//! an RGB image, for previews of drapes. Units are whatever the meshes share (cm for drapes).
//! [`chart`]: bar charts and histograms with text, for dataset reports. [`gpu`]: perspective
//! rendering through wgpu with GarmentCode's [`camera`], for the renders stage. [`texture`]: UV
//! texture images of the panels.
#![warn(missing_docs)]

pub mod camera;
pub mod chart;
pub mod gpu;
pub mod texture;

use std::collections::HashMap;

/// Panel colours: soft, distinct, in panel order (linear RGB).
pub const PANEL_PALETTE: [[f32; 3]; 12] = [
    [0.30, 0.47, 0.78],
    [0.90, 0.55, 0.25],
    [0.35, 0.68, 0.40],
    [0.82, 0.35, 0.38],
    [0.58, 0.45, 0.75],
    [0.60, 0.45, 0.35],
    [0.88, 0.55, 0.75],
    [0.55, 0.75, 0.85],
    [0.80, 0.78, 0.35],
    [0.40, 0.75, 0.70],
    [0.95, 0.75, 0.55],
    [0.70, 0.85, 0.50],
];

/// One colour per face from its panel, panels numbered in order of first appearance.
pub fn panel_colours(face_panels: &[Option<String>]) -> Vec<[f32; 3]> {
    let mut index: HashMap<&str, usize> = HashMap::new();
    face_panels
        .iter()
        .map(|p| {
            let p = p.as_deref().unwrap_or("");
            let n = index.len();
            let k = *index.entry(p).or_insert(n);
            PANEL_PALETTE[k % PANEL_PALETTE.len()]
        })
        .collect()
}

/// A mesh to draw, with its colour.
pub struct Drawable<'a> {
    /// Vertex positions, in the unit the meshes of one image share.
    pub positions: &'a [[f32; 3]],
    /// Triangles, as indices into `positions`.
    pub faces: &'a [[u32; 3]],
    /// Linear RGB in 0–1, shaded by the light.
    pub colour: [f32; 3],
}

/// Which way the camera looks.
#[derive(Clone, Copy, Debug)]
pub enum View {
    /// From +z towards -z (the body's front).
    Front,
    /// From -z (the back).
    Back,
    /// From +x (the body's left side).
    Side,
}

/// Renders `items` into an RGB image `height` pixels high (width from the bounding box), so that
/// views of the same scene share one scale.
pub fn render(items: &[Drawable], view: View, height: usize) -> (usize, usize, Vec<u8>) {
    let project = |p: [f32; 3]| -> [f32; 3] {
        match view {
            View::Front => [p[0], p[1], p[2]],
            View::Back => [-p[0], p[1], -p[2]],
            View::Side => [-p[2], p[1], p[0]],
        }
    };
    let (mut lo, mut hi) = ([f32::INFINITY; 2], [f32::NEG_INFINITY; 2]);
    for it in items {
        for p in it.positions {
            let q = project(*p);
            lo = [lo[0].min(q[0]), lo[1].min(q[1])];
            hi = [hi[0].max(q[0]), hi[1].max(q[1])];
        }
    }
    let pad = 0.03 * (hi[1] - lo[1]).max(hi[0] - lo[0]).max(1e-6);
    let (lo, hi) = ([lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad]);
    let s = height as f32 / (hi[1] - lo[1]);
    let width = ((hi[0] - lo[0]) * s).ceil().max(1.0) as usize;
    let mut depth = vec![f32::NEG_INFINITY; width * height];
    let mut img = vec![255u8; width * height * 3];
    let light = {
        let l = [0.3f32, 0.5, 1.0];
        let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        [l[0] / n, l[1] / n, l[2] / n]
    };
    for it in items {
        for f in it.faces {
            let q = f.map(|v| project(it.positions[v as usize]));
            let sp = q.map(|p| [(p[0] - lo[0]) * s, (hi[1] - p[1]) * s, p[2]]);
            let (u, v) = (
                [q[1][0] - q[0][0], q[1][1] - q[0][1], q[1][2] - q[0][2]],
                [q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]],
            );
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let nl = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if nl == 0.0 {
                continue;
            }
            let shade =
                0.25 + 0.75 * ((n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / nl).abs();
            let c = it
                .colour
                .map(|c| (c * shade * 255.0).clamp(0.0, 255.0) as u8);
            let x0 = sp
                .iter()
                .map(|p| p[0])
                .fold(f32::INFINITY, f32::min)
                .floor()
                .max(0.0) as usize;
            let x1 = (sp
                .iter()
                .map(|p| p[0])
                .fold(f32::NEG_INFINITY, f32::max)
                .ceil() as usize)
                .min(width.saturating_sub(1));
            let y0 = sp
                .iter()
                .map(|p| p[1])
                .fold(f32::INFINITY, f32::min)
                .floor()
                .max(0.0) as usize;
            let y1 = (sp
                .iter()
                .map(|p| p[1])
                .fold(f32::NEG_INFINITY, f32::max)
                .ceil() as usize)
                .min(height.saturating_sub(1));
            let area = (sp[1][0] - sp[0][0]) * (sp[2][1] - sp[0][1])
                - (sp[2][0] - sp[0][0]) * (sp[1][1] - sp[0][1]);
            if area.abs() < 1e-12 {
                continue;
            }
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                    let w0 = ((sp[1][0] - px) * (sp[2][1] - py)
                        - (sp[2][0] - px) * (sp[1][1] - py))
                        / area;
                    let w1 = ((sp[2][0] - px) * (sp[0][1] - py)
                        - (sp[0][0] - px) * (sp[2][1] - py))
                        / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                        continue;
                    }
                    let z = w0 * sp[0][2] + w1 * sp[1][2] + w2 * sp[2][2];
                    let k = y * width + x;
                    if z > depth[k] {
                        depth[k] = z;
                        img[3 * k..3 * k + 3].copy_from_slice(&c);
                    }
                }
            }
        }
    }
    (width, height, img)
}

/// PNG bytes of an RGB image.
pub fn png_bytes(width: usize, height: usize, rgb: &[u8]) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width as u32, height as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().map_err(|e| e.to_string())?;
        w.write_image_data(rgb).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Several images side by side (same height assumed; shorter ones padded white).
pub fn side_by_side(images: &[(usize, usize, Vec<u8>)]) -> (usize, usize, Vec<u8>) {
    let w: usize = images.iter().map(|i| i.0).sum();
    let h = images.iter().map(|i| i.1).max().unwrap_or(0);
    let mut out = vec![255u8; w * h * 3];
    let mut x0 = 0;
    for (iw, ih, img) in images {
        for y in 0..*ih {
            let src = &img[y * iw * 3..(y + 1) * iw * 3];
            out[(y * w + x0) * 3..(y * w + x0 + iw) * 3].copy_from_slice(src);
        }
        x0 += iw;
    }
    (w, h, out)
}

/// A point of a scatter plot: x, y (both > 0, drawn on log axes), colour, radius in pixels.
pub struct PlotPoint {
    /// Horizontal value (> 0, log axis).
    pub x: f64,
    /// Vertical value (> 0, log axis).
    pub y: f64,
    /// sRGB colour of the dot.
    pub colour: [u8; 3],
    /// Dot radius in pixels.
    pub radius: f64,
}

/// A log-log scatter plot with grid lines at every power of ten (no text: the caller states the
/// axes and the legend next to the image).
pub fn log_scatter(points: &[PlotPoint], width: usize, height: usize) -> Vec<u8> {
    let mut img = vec![255u8; width * height * 3];
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.x > 0.0 && p.y > 0.0)
        .map(|p| (p.x.log10(), p.y.log10()))
        .collect();
    if logs.is_empty() {
        return img;
    }
    let (x0, x1) = (
        logs.iter()
            .map(|p| p.0)
            .fold(f64::INFINITY, f64::min)
            .floor(),
        logs.iter()
            .map(|p| p.0)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil(),
    );
    let (y0, y1) = (
        logs.iter()
            .map(|p| p.1)
            .fold(f64::INFINITY, f64::min)
            .floor(),
        logs.iter()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max)
            .ceil(),
    );
    let (x1, y1) = (
        if x1 > x0 { x1 } else { x0 + 1.0 },
        if y1 > y0 { y1 } else { y0 + 1.0 },
    );
    let m = 30.0;
    let px = |lx: f64| m + (lx - x0) / (x1 - x0) * (width as f64 - 2.0 * m);
    let py = |ly: f64| height as f64 - m - (ly - y0) / (y1 - y0) * (height as f64 - 2.0 * m);
    let mut set = |x: i64, y: i64, c: [u8; 3]| {
        if x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height {
            let k = (y as usize * width + x as usize) * 3;
            img[k..k + 3].copy_from_slice(&c);
        }
    };
    // grid at decades and their 2x, 5x
    let mut e = x0;
    while e <= x1 {
        for f in [1.0f64, 2.0, 5.0] {
            let lx = e + f.log10();
            if lx <= x1 {
                let c = if f == 1.0 {
                    [150, 150, 150]
                } else {
                    [225, 225, 225]
                };
                for y in m as i64..(height as f64 - m) as i64 {
                    set(px(lx) as i64, y, c);
                }
            }
        }
        e += 1.0;
    }
    let mut e = y0;
    while e <= y1 {
        for f in [1.0f64, 2.0, 5.0] {
            let ly = e + f.log10();
            if ly <= y1 {
                let c = if f == 1.0 {
                    [150, 150, 150]
                } else {
                    [225, 225, 225]
                };
                for x in m as i64..(width as f64 - m) as i64 {
                    set(x, py(ly) as i64, c);
                }
            }
        }
        e += 1.0;
    }
    for (p, (lx, ly)) in points.iter().zip(&logs) {
        let (cx, cy) = (px(*lx), py(*ly));
        let r = p.radius;
        for dy in -(r as i64)..=(r as i64) {
            for dx in -(r as i64)..=(r as i64) {
                if ((dx * dx + dy * dy) as f64) <= r * r {
                    set(cx as i64 + dx, cy as i64 + dy, p.colour);
                }
            }
        }
    }
    img
}

#[cfg(test)]
mod palette_tests {
    use super::*;

    #[test]
    fn panels_keep_their_colour_and_differ_from_their_neighbours() {
        let faces: Vec<Option<String>> = ["front", "front", "back", "front", "sleeve"]
            .iter()
            .map(|s| Some(s.to_string()))
            .collect();
        let c = panel_colours(&faces);
        assert_eq!(c[0], c[1]);
        assert_eq!(c[0], c[3]);
        assert_ne!(c[0], c[2]);
        assert_ne!(c[2], c[4]);
    }
}
