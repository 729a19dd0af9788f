//! How far the held edges of a drape slid: the waistband or the strapless top's upper edge,
//! against the level its attachment held it at (the qc stage's `slid_down` check).

use garmentgen_measure::BodyMeasurements;
use garmentgen_quality::slide_below;

use crate::setup::{attachment_plane, labelled};
use crate::DrapeError;

/// The attachments that hold an edge up, whose slide is checked.
pub const HOLDING_LABELS: [&str; 2] = ["lower_interface", "strapless_top"];

/// The larger slide over the held edges (cm below the attachment level, or below the edge's
/// start in the box mesh when that is lower), with its label; None without a held edge.
/// `labels`: per vertex, comma-separated; heights (y, cm) at the start and the end; the body's
/// measurements and its floor height (cm). An error names a measurement an attachment level
/// needs that the body lacks.
pub fn held_slide(
    labels: &[Option<String>],
    start_heights_cm: &[f64],
    final_heights_cm: &[f64],
    body: &BodyMeasurements,
    floor_cm: f32,
) -> Result<Option<(f64, &'static str)>, DrapeError> {
    let mut slide: Option<(f64, &'static str)> = None;
    for label in HOLDING_LABELS {
        let held = labelled(labels, label);
        if held.is_empty() {
            continue;
        }
        let level = attachment_plane(label, body, floor_cm)?.point[1] as f64;
        let slid = slide_below(
            level,
            held.iter().map(|&i| start_heights_cm[i as usize]),
            held.iter().map(|&i| final_heights_cm[i as usize]),
        );
        if let Some(s) = slid {
            if slide.is_none_or(|(best, _)| s.is_nan() || s > best) {
                slide = Some((s, label));
            }
        }
    }
    Ok(slide)
}
