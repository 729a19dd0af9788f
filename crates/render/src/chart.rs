//! Bar charts and histograms for dataset reports, as RGB images, drawn by plotters with a real
//! font (DejaVu Sans, embedded: see fonts/DejaVuSans.LICENSE): a title, axes with ticks and
//! labelled tick values, a grid, and every bar's value written on the chart.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::sync::OnceLock;

/// One bar: its label and value (drawn to scale from zero).
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    /// Written beside the bar, on the category axis.
    pub label: String,
    /// The bar's length, to scale from zero, written at its end.
    pub value: f64,
}

/// A chart as drawn: its size and RGB pixels, row by row.
#[derive(Clone, Debug, PartialEq)]
pub struct ChartImage {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    /// Three bytes per pixel, rows from the top.
    pub rgb: Vec<u8>,
}

/// What can fail when drawing a chart: the font (embedded, so only a broken build) or plotters.
#[derive(Debug)]
pub struct ChartError(String);

impl std::fmt::Display for ChartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "drawing a chart: {}", self.0)
    }
}

impl std::error::Error for ChartError {}

fn chart_error(e: impl std::fmt::Display) -> ChartError {
    ChartError(e.to_string())
}

/// The bar colour.
pub const BAR: [u8; 3] = [70, 110, 190];
const BAR_COLOR: RGBColor = RGBColor(BAR[0], BAR[1], BAR[2]);
const INK: RGBColor = RGBColor(30, 30, 30);
const GRID: RGBColor = RGBColor(225, 225, 225);
/// The family name the embedded font is registered under.
const FAMILY: &str = "sans-serif";
/// Text sizes (pixels).
const TITLE_PX: u32 = 22;
const LABEL_PX: u32 = 15;
/// Pixels per bar of a bar chart, bar and gap.
const BAR_ROW_PX: usize = 30;

/// Registers the embedded font with plotters once (ab_glyph finds fonts by family name only).
fn font() -> Result<(), ChartError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(
                FAMILY,
                FontStyle::Normal,
                include_bytes!("../fonts/DejaVuSans.ttf"),
            )
            .map_err(|_| "the embedded DejaVu Sans is not a font ab_glyph reads".to_string())
        })
        .clone()
        .map_err(ChartError)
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

/// The upper end of a value axis from 0 that holds `max` and room for the value written after
/// the longest bar.
fn axis_end(max: f64) -> f64 {
    if max > 0.0 && max.is_finite() {
        max * 1.15
    } else {
        1.0
    }
}

/// Draws into a fresh white RGB buffer of `width` × `height` with `draw`.
fn draw_image(
    width: usize,
    height: usize,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), ChartError>,
) -> Result<ChartImage, ChartError> {
    font()?;
    let mut rgb = vec![255u8; width * height * 3];
    {
        let root =
            BitMapBackend::with_buffer(&mut rgb, (width as u32, height as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(chart_error)?;
        draw(&root)?;
        root.present().map_err(chart_error)?;
    }
    Ok(ChartImage { width, height, rgb })
}

/// A horizontal bar chart: a title, one row per bar with its label on the category axis, the
/// value axis from 0 with ticks and a grid, and each bar's value after it. `width` pixels
/// across; the height follows the number of bars.
pub fn bar_chart(title: &str, bars: &[Bar], width: usize) -> Result<ChartImage, ChartError> {
    let height = 90 + bars.len().max(1) * BAR_ROW_PX;
    let max = bars
        .iter()
        .map(|b| b.value)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let label_px = bars
        .iter()
        .map(|b| b.label.chars().count())
        .max()
        .unwrap_or(1) as u32
        * (LABEL_PX * 6 / 10)
        + 16;
    let rows = bars.len().max(1) as i32;
    draw_image(width, height, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, (FAMILY, TITLE_PX).into_font().color(&INK))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(label_px.min(width as u32 / 2))
            // a segmented 0..n has a segment for each of 0..=n: n bars are 0..n - 1
            .build_cartesian_2d(0.0..axis_end(max), (0..rows - 1).into_segmented())
            .map_err(chart_error)?;
        let labels: Vec<String> = bars.iter().map(|b| b.label.clone()).collect();
        chart
            .configure_mesh()
            .disable_y_mesh()
            .light_line_style(TRANSPARENT)
            .bold_line_style(GRID)
            .axis_style(INK)
            .label_style((FAMILY, LABEL_PX).into_font().color(&INK))
            .x_label_formatter(&|v| short_number(*v))
            .y_labels(bars.len().max(1))
            .y_label_formatter(&|s| match s {
                SegmentValue::CenterOf(i) => labels
                    .get((rows - 1 - *i) as usize)
                    .cloned()
                    .unwrap_or_default(),
                _ => String::new(),
            })
            .draw()
            .map_err(chart_error)?;
        // the first bar on top: bar k in segment rows - 1 - k
        let value_font = (FAMILY, LABEL_PX).into_font().color(&INK);
        for (k, b) in bars.iter().enumerate() {
            let row = rows - 1 - k as i32;
            let v = if b.value.is_finite() {
                b.value.max(0.0)
            } else {
                0.0
            };
            let (top, bottom) = (SegmentValue::Exact(row + 1), SegmentValue::Exact(row));
            let mut bar = Rectangle::new([(0.0, top), (v, bottom)], BAR_COLOR.filled());
            bar.set_margin(4, 4, 0, 0);
            chart
                .draw_series(std::iter::once(bar))
                .map_err(chart_error)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!(" {}", short_number(b.value)),
                    (v, SegmentValue::CenterOf(row)),
                    value_font.clone().pos(Pos::new(HPos::Left, VPos::Center)),
                )))
                .map_err(chart_error)?;
        }
        Ok(())
    })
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

/// A histogram: a title with the count of values, `bins` columns over the values' range, the
/// value axis in `unit` and the count axis with ticks and a grid, each column's count above it.
pub fn histogram(
    title: &str,
    values: &[f64],
    bins: usize,
    unit: &str,
    width: usize,
    height: usize,
) -> Result<ChartImage, ChartError> {
    let n = values.iter().filter(|v| v.is_finite()).count();
    let (lo, hi, counts) = bin_counts(values, bins);
    // a range of one value still gets a column's width
    let (x0, x1) = if hi > lo {
        (lo, hi)
    } else {
        (lo - 0.5, lo + 0.5)
    };
    let step = (x1 - x0) / counts.len() as f64;
    // counts are whole: an integer axis has whole ticks, with room above for the counts
    let max_count = counts.iter().copied().max().unwrap_or(0).max(1) as u64;
    let top = max_count + max_count.div_ceil(8);
    draw_image(width, height, |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{title} (n = {n})"),
                (FAMILY, TITLE_PX).into_font().color(&INK),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, 0u64..top)
            .map_err(chart_error)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(TRANSPARENT)
            .bold_line_style(GRID)
            .axis_style(INK)
            .label_style((FAMILY, LABEL_PX).into_font().color(&INK))
            .x_desc(unit)
            .y_desc("count")
            .axis_desc_style((FAMILY, LABEL_PX).into_font().color(&INK))
            .x_label_formatter(&|v| short_number(*v))
            .y_label_formatter(&|v| v.to_string())
            .draw()
            .map_err(chart_error)?;
        let count_font = (FAMILY, LABEL_PX - 2)
            .into_font()
            .color(&INK)
            .pos(Pos::new(HPos::Center, VPos::Bottom));
        for (k, &c) in counts.iter().enumerate() {
            let (a, b) = (x0 + k as f64 * step, x0 + (k + 1) as f64 * step);
            let mut column = Rectangle::new([(a, 0), (b, c as u64)], BAR_COLOR.filled());
            column.set_margin(0, 0, 1, 1);
            chart
                .draw_series(std::iter::once(column))
                .map_err(chart_error)?;
            if c > 0 {
                chart
                    .draw_series(std::iter::once(Text::new(
                        c.to_string(),
                        ((a + b) / 2.0, c as u64),
                        count_font.clone(),
                    )))
                    .map_err(chart_error)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn is_bar(img: &ChartImage, x: usize, y: usize) -> bool {
        let k = (y * img.width + x) * 3;
        img.rgb[k..k + 3] == BAR
    }

    /// Per row of pixels, how many are the bar colour.
    fn bar_pixels_per_row(img: &ChartImage) -> Vec<usize> {
        (0..img.height)
            .map(|y| (0..img.width).filter(|&x| is_bar(img, x, y)).count())
            .collect()
    }

    /// Per column of pixels, how many are the bar colour.
    fn bar_pixels_per_column(img: &ChartImage) -> Vec<usize> {
        (0..img.width)
            .map(|x| (0..img.height).filter(|&y| is_bar(img, x, y)).count())
            .collect()
    }

    /// The runs of consecutive non-zero entries: (start, length, the largest entry).
    fn runs(v: &[usize]) -> Vec<(usize, usize, usize)> {
        let mut out = Vec::new();
        let mut k = 0;
        while k < v.len() {
            if v[k] == 0 {
                k += 1;
                continue;
            }
            let start = k;
            let mut top = 0;
            while k < v.len() && v[k] > 0 {
                top = top.max(v[k]);
                k += 1;
            }
            out.push((start, k - start, top));
        }
        out
    }

    /// Dark pixels (text and axes) within a box.
    fn ink_in(img: &ChartImage, x: std::ops::Range<usize>, y: std::ops::Range<usize>) -> usize {
        y.flat_map(|y| x.clone().map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let k = (y * img.width + x) * 3;
                img.rgb[k..k + 3].iter().all(|&c| c < 120)
            })
            .count()
    }

    #[test]
    fn bars_are_drawn_to_scale_in_their_order() {
        let bars = vec![
            Bar {
                label: "dress".into(),
                value: 10.0,
            },
            Bar {
                label: "skirt".into(),
                value: 5.0,
            },
            Bar {
                label: "pants".into(),
                value: 0.0,
            },
            Bar {
                label: "upper_garment".into(),
                value: 2.5,
            },
        ];
        let img = bar_chart("garments by type", &bars, 600).unwrap();
        assert_eq!(img.rgb.len(), img.width * img.height * 3);
        // one band of rows per bar drawn (the zero bar has none), top to bottom in order, each
        // as long as its value to scale
        let bands = runs(&bar_pixels_per_row(&img));
        assert_eq!(bands.len(), 3, "{bands:?}");
        let lengths: Vec<f64> = bands.iter().map(|b| b.2 as f64).collect();
        assert!((lengths[0] / lengths[1] - 2.0).abs() < 0.03, "{lengths:?}");
        assert!((lengths[0] / lengths[2] - 4.0).abs() < 0.1, "{lengths:?}");
        // all bars start at the same x (the axis' zero)
        let starts: Vec<usize> = bands
            .iter()
            .map(|&(y, ..)| (0..img.width).find(|&x| is_bar(&img, x, y + 2)).unwrap())
            .collect();
        assert!(starts.iter().all(|&s| s == starts[0]), "{starts:?}");
        // the labels are written left of the bars, the title above them
        for &(y, h, _) in &bands {
            assert!(
                ink_in(&img, 0..starts[0] - 4, y..y + h) > 20,
                "a label at row {y}"
            );
        }
        assert!(ink_in(&img, 0..img.width, 0..bands[0].0.saturating_sub(4)) > 50);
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
    }

    #[test]
    fn histogram_columns_are_as_tall_as_their_counts() {
        // 1, 3 and 2 values in three bins over [0, 3]
        let v = [0.0, 1.1, 1.5, 1.9, 2.5, 3.0, f64::NAN];
        assert_eq!(bin_counts(&v, 3).2, vec![1, 3, 2]);
        let img = histogram("drape time", &v, 3, "s", 600, 360).unwrap();
        assert_eq!(img.rgb.len(), img.width * img.height * 3);
        let columns = runs(&bar_pixels_per_column(&img));
        assert_eq!(columns.len(), 3, "{columns:?}");
        let heights: Vec<f64> = columns.iter().map(|c| c.2 as f64).collect();
        assert!((heights[1] / heights[0] - 3.0).abs() < 0.05, "{heights:?}");
        assert!((heights[2] / heights[0] - 2.0).abs() < 0.05, "{heights:?}");
        // equal widths, side by side
        let widths: Vec<usize> = columns.iter().map(|c| c.1).collect();
        assert!(
            widths.iter().all(|&w| w.abs_diff(widths[0]) <= 2),
            "{widths:?}"
        );
        // tick labels under the axis
        let below = columns.iter().map(|c| c.0).min().unwrap();
        let bottom = (0..img.height)
            .rev()
            .find(|&y| is_bar(&img, below + 2, y))
            .unwrap();
        assert!(ink_in(&img, 0..img.width, bottom + 3..img.height) > 100);
    }

    #[test]
    fn one_value_and_no_value_still_draw() {
        let img = histogram("x", &[5.0; 3], 4, "cm", 400, 300).unwrap();
        assert_eq!(runs(&bar_pixels_per_column(&img)).len(), 1);
        let img = histogram("x", &[], 4, "cm", 400, 300).unwrap();
        assert_eq!(runs(&bar_pixels_per_column(&img)).len(), 0);
        let img = bar_chart("none", &[], 400).unwrap();
        assert_eq!(runs(&bar_pixels_per_row(&img)).len(), 0);
        let one = [Bar {
            label: "all".into(),
            value: 3.0,
        }];
        let img = bar_chart("one", &one, 400).unwrap();
        assert_eq!(runs(&bar_pixels_per_row(&img)).len(), 1);
    }
}
