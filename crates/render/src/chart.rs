//! Bar charts and histograms with text, as RGB images (the public-domain 8×8 bitmap font of
//! the font8x8 crate, drawn at twice its size). For dataset reports: no antialiasing, no
//! layout engine, every number the chart shows is written on it.

/// One bar: its label and value (drawn to scale from zero).
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    /// Written under the bar.
    pub label: String,
    /// The bar's length, to scale from zero, written beside it.
    pub value: f64,
}

/// An RGB image being drawn.
struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

const SCALE: usize = 2;
/// Pixels per character cell, across.
pub const CHAR_W: usize = 8 * SCALE;
/// Pixels per character cell, down.
pub const CHAR_H: usize = 8 * SCALE;
const INK: [u8; 3] = [30, 30, 30];
const GRID: [u8; 3] = [215, 215, 215];
/// The bar colour.
pub const BAR: [u8; 3] = [70, 110, 190];

impl Canvas {
    fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            rgb: vec![255; width * height * 3],
        }
    }

    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let k = (y as usize * self.width + x as usize) * 3;
            self.rgb[k..k + 3].copy_from_slice(&c);
        }
    }

    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0.min(y1)..y0.max(y1) {
            for x in x0.min(x1)..x0.max(x1) {
                self.set(x, y, c);
            }
        }
    }

    /// Text with its top left corner at (x, y); characters outside ASCII are drawn as `?`.
    fn text(&mut self, x: i64, y: i64, s: &str, c: [u8; 3]) {
        for (k, ch) in s.chars().enumerate() {
            let code = if ch.is_ascii() {
                ch as usize
            } else {
                '?' as usize
            };
            let glyph = font8x8::legacy::BASIC_LEGACY[code];
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits >> col & 1 == 1 {
                        let px = x + (k * CHAR_W + col * SCALE) as i64;
                        let py = y + (row * SCALE) as i64;
                        self.rect(px, py, px + SCALE as i64, py + SCALE as i64, c);
                    }
                }
            }
        }
    }
}

/// A number in at most 6 characters: 12, 3.5, 0.042, 1.2e5.
pub fn short_number(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 || (v.fract() == 0.0 && a < 1e5) {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// Where [`bar_chart`] starts its bars (pixels from the left) and how long it draws each.
pub fn bar_layout(bars: &[Bar], width: usize) -> (i64, Vec<i64>) {
    let label_chars = bars
        .iter()
        .map(|b| b.label.chars().count())
        .max()
        .unwrap_or(0);
    let x0 = (label_chars * CHAR_W + 16).min(width / 2) as i64;
    // room after the bar for its value
    let span = (width as i64 - x0 - 7 * CHAR_W as i64).max(1) as f64;
    let max = bars.iter().map(|b| b.value).fold(0.0f64, f64::max);
    let lengths = bars
        .iter()
        .map(|b| {
            if max > 0.0 && b.value > 0.0 {
                (b.value / max * span).round() as i64
            } else {
                0
            }
        })
        .collect();
    (x0, lengths)
}

/// A horizontal bar chart: a title, one row per bar with its label on the left and its value
/// after the bar. Returns (width, height, RGB).
pub fn bar_chart(title: &str, bars: &[Bar], width: usize) -> (usize, usize, Vec<u8>) {
    let row_h = CHAR_H + 10;
    let top = CHAR_H * 2;
    let height = top + bars.len().max(1) * row_h + 10;
    let mut c = Canvas::new(width, height);
    c.text(8, 6, title, INK);
    let (x0, lengths) = bar_layout(bars, width);
    for (i, (b, len)) in bars.iter().zip(lengths).enumerate() {
        let y = (top + i * row_h) as i64;
        c.text(8, y + 5, &b.label, INK);
        c.rect(x0, y + 2, x0 + len, y + row_h as i64 - 2, BAR);
        c.text(x0 + len + 6, y + 5, &short_number(b.value), INK);
    }
    (width, height, c.rgb)
}

/// Counts of `values` in `bins` equal bins over [min, max] (non-finite values left out).
pub fn bin_counts(values: &[f64], bins: usize) -> (f64, f64, Vec<usize>) {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let bins = bins.max(1);
    let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if finite.is_empty() {
        return (0.0, 0.0, vec![0; bins]);
    }
    let mut counts = vec![0; bins];
    for v in finite {
        let k = if hi > lo {
            ((v - lo) / (hi - lo) * bins as f64) as usize
        } else {
            0
        };
        counts[k.min(bins - 1)] += 1;
    }
    (lo, hi, counts)
}

/// A histogram: a title, `bins` columns over the values' range with their counts above them,
/// the range's ends and middle under the axis (in `unit`). Returns (width, height, RGB).
pub fn histogram(
    title: &str,
    values: &[f64],
    bins: usize,
    unit: &str,
    width: usize,
    height: usize,
) -> (usize, usize, Vec<u8>) {
    let mut c = Canvas::new(width, height);
    let n = values.iter().filter(|v| v.is_finite()).count();
    c.text(8, 6, &format!("{title} (n = {n})"), INK);
    let (lo, hi, counts) = bin_counts(values, bins);
    let (left, right) = (16i64, width as i64 - 16);
    let (top, bottom) = (CHAR_H as i64 * 3, height as i64 - CHAR_H as i64 * 2 - 8);
    let max = counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let bw = (right - left) as f64 / counts.len() as f64;
    for frac in [0.25, 0.5, 0.75, 1.0] {
        let y = bottom - ((bottom - top) as f64 * frac) as i64;
        c.rect(left, y, right, y + 1, GRID);
    }
    for (k, &n) in counts.iter().enumerate() {
        let x0 = left + (k as f64 * bw) as i64;
        let x1 = left + ((k + 1) as f64 * bw) as i64 - 1;
        let h = (n as f64 / max * (bottom - top) as f64).round() as i64;
        c.rect(x0, bottom - h, x1, bottom, BAR);
        if n > 0 && bw >= (CHAR_W * n.to_string().len()) as f64 {
            c.text(x0, bottom - h - CHAR_H as i64 - 2, &n.to_string(), INK);
        }
    }
    c.rect(left, bottom, right, bottom + 2, INK);
    let mid = format!("{} {unit}", short_number((lo + hi) / 2.0));
    let lo_s = short_number(lo);
    let hi_s = format!("{} {unit}", short_number(hi));
    let y = bottom + 8;
    c.text(left, y, &lo_s, INK);
    c.text(
        (left + right) / 2 - (mid.len() * CHAR_W / 2) as i64,
        y,
        &mid,
        INK,
    );
    c.text(right - (hi_s.len() * CHAR_W) as i64, y, &hi_s, INK);
    (width, height, c.rgb)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink_columns(w: usize, h: usize, rgb: &[u8], y0: usize, y1: usize) -> usize {
        (0..w)
            .filter(|&x| (y0..y1.min(h)).any(|y| rgb[(y * w + x) * 3..(y * w + x) * 3 + 3] == BAR))
            .count()
    }

    #[test]
    fn bars_are_drawn_to_scale() {
        let bars = vec![
            Bar {
                label: "a".into(),
                value: 10.0,
            },
            Bar {
                label: "bb".into(),
                value: 5.0,
            },
            Bar {
                label: "c".into(),
                value: 0.0,
            },
        ];
        let (w, h, img) = bar_chart("t", &bars, 400);
        assert_eq!(img.len(), w * h * 3);
        let (_, len) = bar_layout(&bars, 400);
        assert_eq!(len[2], 0);
        assert!((len[0] - 2 * len[1]).abs() <= 1, "{len:?}");
        // the pixels say the same
        let row_h = CHAR_H + 10;
        let top = CHAR_H * 2;
        for (i, l) in len.iter().enumerate() {
            let drawn = ink_columns(w, h, &img, top + i * row_h + 4, top + i * row_h + 6);
            assert_eq!(drawn as i64, *l, "bar {i}");
        }
    }

    #[test]
    fn histogram_bins_count_every_finite_value() {
        let v = [1.0, 2.0, 2.0, 3.0, f64::NAN, 4.0];
        let (lo, hi, c) = bin_counts(&v, 3);
        assert_eq!((lo, hi), (1.0, 4.0));
        assert_eq!(c, vec![1, 2, 2]);
        assert_eq!(c.iter().sum::<usize>(), 5);
        let (_, _, c) = bin_counts(&[7.0; 4], 5);
        assert_eq!(c, vec![4, 0, 0, 0, 0]);
        let (w, h, img) = histogram("x", &v, 3, "cm", 300, 200);
        assert_eq!(img.len(), w * h * 3);
        assert!(img.chunks(3).any(|p| p == BAR));
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(short_number(12.0), "12");
        assert_eq!(short_number(3.456), "3.46");
        assert_eq!(short_number(0.0421), "0.042");
        assert_eq!(short_number(123456.0), "1.2e5");
        assert_eq!(short_number(85.59), "85.6");
    }
}
