//! Body parts: the per-vertex segmentation and its GarmentCode-compatible coarse form.

use std::collections::BTreeMap;

/// The body part of a vertex. `Internal` marks cavities (mouth, eye sockets) that no garment can
/// reach; collision code ignores them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(u8)]
pub enum BodyPart {
    /// The trunk.
    Trunk = 0,
    /// The head.
    Head = 1,
    /// The left arm (+x).
    LeftArm = 2,
    /// The right arm (−x).
    RightArm = 3,
    /// The left hand.
    LeftHand = 4,
    /// The right hand.
    RightHand = 5,
    /// The left leg.
    LeftLeg = 6,
    /// The right leg.
    RightLeg = 7,
    /// The left foot.
    LeftFoot = 8,
    /// The right foot.
    RightFoot = 9,
    /// Cavities (mouth, eye sockets) no garment can reach.
    Internal = 10,
}

impl BodyPart {
    /// Every part, in index order.
    pub const ALL: [BodyPart; 11] = [
        BodyPart::Trunk,
        BodyPart::Head,
        BodyPart::LeftArm,
        BodyPart::RightArm,
        BodyPart::LeftHand,
        BodyPart::RightHand,
        BodyPart::LeftLeg,
        BodyPart::RightLeg,
        BodyPart::LeftFoot,
        BodyPart::RightFoot,
        BodyPart::Internal,
    ];

    /// The part of index `i` (its `repr(u8)` value; None past the last).
    pub fn from_index(i: u8) -> Option<Self> {
        Self::ALL.get(i as usize).copied()
    }

    /// The name in files and tables ("left_arm", ...).
    pub fn name(self) -> &'static str {
        match self {
            BodyPart::Trunk => "trunk",
            BodyPart::Head => "head",
            BodyPart::LeftArm => "left_arm",
            BodyPart::RightArm => "right_arm",
            BodyPart::LeftHand => "left_hand",
            BodyPart::RightHand => "right_hand",
            BodyPart::LeftLeg => "left_leg",
            BodyPart::RightLeg => "right_leg",
            BodyPart::LeftFoot => "left_foot",
            BodyPart::RightFoot => "right_foot",
            BodyPart::Internal => "internal",
        }
    }

    /// The label of GarmentCode's `ggg_body_segmentation.json` that this part falls under.
    pub fn garmentcode_label(self) -> &'static str {
        match self {
            BodyPart::Trunk | BodyPart::Head => "body",
            BodyPart::LeftArm | BodyPart::LeftHand => "left_arm",
            BodyPart::RightArm | BodyPart::RightHand => "right_arm",
            BodyPart::LeftLeg | BodyPart::LeftFoot => "left_leg",
            BodyPart::RightLeg | BodyPart::RightFoot => "right_leg",
            BodyPart::Internal => "face_internal",
        }
    }

    /// An arm or a hand.
    pub fn is_arm(self) -> bool {
        matches!(
            self,
            BodyPart::LeftArm | BodyPart::RightArm | BodyPart::LeftHand | BodyPart::RightHand
        )
    }

    /// A leg or a foot.
    pub fn is_leg(self) -> bool {
        matches!(
            self,
            BodyPart::LeftLeg | BodyPart::RightLeg | BodyPart::LeftFoot | BodyPart::RightFoot
        )
    }
}

/// Vertex lists per label, in GarmentCode's segmentation layout (`{label: [vertex, ...]}`), with
/// garmentgen's fine labels.
pub fn segmentation_json(parts: &[BodyPart]) -> BTreeMap<&'static str, Vec<u32>> {
    let mut map: BTreeMap<&'static str, Vec<u32>> = BodyPart::ALL
        .iter()
        .map(|p| (p.name(), Vec::new()))
        .collect();
    for (i, p) in parts.iter().enumerate() {
        map.get_mut(p.name())
            .expect("all labels present")
            .push(i as u32);
    }
    map
}

/// Vertex lists with GarmentCode's coarse labels (body, left_arm, right_arm, left_leg,
/// right_leg, face_internal), so GarmentCode's simulator reads our bodies unchanged.
pub fn garmentcode_segmentation_json(parts: &[BodyPart]) -> BTreeMap<&'static str, Vec<u32>> {
    let mut map: BTreeMap<&'static str, Vec<u32>> = BTreeMap::new();
    for label in garmentgen_mesh::labels::GARMENTCODE_BODY_PARTS {
        map.insert(label, Vec::new());
    }
    for (i, p) in parts.iter().enumerate() {
        map.get_mut(p.garmentcode_label())
            .expect("label present")
            .push(i as u32);
    }
    map
}

/// The garmentgen part for a label of a GarmentCode segmentation file (or one of ours).
pub fn part_from_label(label: &str) -> Option<BodyPart> {
    if let Some(p) = BodyPart::ALL.iter().find(|p| p.name() == label) {
        return Some(*p);
    }
    match label {
        "body" => Some(BodyPart::Trunk),
        "face_internal" => Some(BodyPart::Internal),
        _ => None,
    }
}
