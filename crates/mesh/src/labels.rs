//! Label vocabularies shared by several stages.

/// GarmentCode's coarse body parts, in the order of its segmentation files
/// (ggg_body_segmentation.json) and of its simulator's collision filters.
pub const GARMENTCODE_BODY_PARTS: [&str; 6] = [
    "body",
    "left_arm",
    "right_arm",
    "left_leg",
    "right_leg",
    "face_internal",
];
