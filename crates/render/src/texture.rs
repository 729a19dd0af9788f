//! UV texture images as GarmentCodeData draws them (render/texture_utils.py): every panel's UV
//! island filled with its colour at 65 % opacity, the islands' borders in black, on a
//! transparent background. Rows run top to bottom, v upwards (row = (1 − v)·size).

use crate::gpu::Image;
use std::collections::HashMap;

/// Opacity of the island fill (GarmentCodeData: alpha 0.65).
pub const FILL_ALPHA: u8 = 166;

/// A `size`×`size` texture of the UV faces `face_uvs` (indices into `uvs`, in [0, 1]²), each face
/// in its colour (linear RGB, 0..1). Edges that belong to one face only, the islands' borders,
/// are drawn 1 px wide in opaque black.
pub fn uv_texture(
    uvs: &[[f64; 2]],
    face_uvs: &[[u32; 3]],
    face_colours: &[[f32; 3]],
    size: u32,
) -> Image {
    let n = size as usize;
    let mut rgba = vec![0u8; 4 * n * n];
    let to_px = |t: [f64; 2]| [t[0] * size as f64, (1.0 - t[1]) * size as f64];
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for (f, face) in face_uvs.iter().enumerate() {
        if face.iter().any(|&i| i as usize >= uvs.len()) {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (face[k], face[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
        let c = face_colours.get(f).copied().unwrap_or([0.5; 3]);
        let colour = [
            (c[0].clamp(0.0, 1.0) * 255.0).round() as u8,
            (c[1].clamp(0.0, 1.0) * 255.0).round() as u8,
            (c[2].clamp(0.0, 1.0) * 255.0).round() as u8,
            FILL_ALPHA,
        ];
        let q = face.map(|i| to_px(uvs[i as usize]));
        let lo = |k: usize| q.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
        let hi = |k: usize| q.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
        let edge = |a: [f64; 2], b: [f64; 2], x: f64, y: f64| {
            (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        };
        let (x0, x1) = (
            lo(0).floor().max(0.0) as usize,
            (hi(0).ceil() as usize).min(n),
        );
        let (y0, y1) = (
            lo(1).floor().max(0.0) as usize,
            (hi(1).ceil() as usize).min(n),
        );
        for py in y0..y1 {
            for px in x0..x1 {
                let (x, y) = (px as f64 + 0.5, py as f64 + 0.5);
                let e = [
                    edge(q[0], q[1], x, y),
                    edge(q[1], q[2], x, y),
                    edge(q[2], q[0], x, y),
                ];
                if e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0) {
                    let i = 4 * (py * n + px);
                    rgba[i..i + 4].copy_from_slice(&colour);
                }
            }
        }
    }
    for ((a, b), count) in edges {
        if count != 1 {
            continue;
        }
        let (p, q) = (to_px(uvs[a as usize]), to_px(uvs[b as usize]));
        let steps = ((q[0] - p[0]).abs().max((q[1] - p[1]).abs()) * 2.0)
            .ceil()
            .max(1.0) as usize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (x, y) = (p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1]));
            let (px, py) = (x.floor(), y.floor());
            if px >= 0.0 && py >= 0.0 && (px as usize) < n && (py as usize) < n {
                let i = 4 * (py as usize * n + px as usize);
                rgba[i..i + 4].copy_from_slice(&[0, 0, 0, 255]);
            }
        }
    }
    Image {
        width: size,
        height: size,
        rgba,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_island_is_filled_in_its_colour_inside_a_black_border() {
        // a square island, [0.25, 0.75]², of two faces
        let uvs = [[0.25, 0.25], [0.75, 0.25], [0.75, 0.75], [0.25, 0.75]];
        let faces = [[0, 1, 2], [0, 2, 3]];
        let img = uv_texture(&uvs, &faces, &[[1.0, 0.0, 0.0]; 2], 100);
        assert_eq!(img.pixel(50, 50), [255, 0, 0, FILL_ALPHA]);
        // the shared diagonal is not a border; the outline is
        assert_eq!(img.pixel(40, 40)[..3], [255, 0, 0]);
        assert_eq!(img.pixel(25, 50), [0, 0, 0, 255]);
        assert_eq!(img.pixel(50, 25), [0, 0, 0, 255]);
        assert_eq!(img.pixel(5, 5)[3], 0);
        assert_eq!(img.pixel(90, 50)[3], 0);
        let covered = img.covered();
        assert!((2500..2800).contains(&covered), "{covered}");
    }
}
