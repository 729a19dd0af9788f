//! Point clouds as binary PLY (little endian), as trimesh, Open3D, MeshLab and Blender read them:
//! one `vertex` element with float `x y z`, optional float `nx ny nz`, and any number of integer
//! properties per point (a label index) in the smallest of PLY's `char`, `short` and `int` that
//! holds every value of that label, with comments (what the labels' indices mean).

use crate::ply_format::{parse_header, read_record, Cursor, Property, Scalar};

/// An integer property of every point of a cloud.
#[derive(Clone, Debug, PartialEq)]
pub struct PointLabels<'a> {
    /// The property's name in the PLY header.
    pub name: &'a str,
    /// A value per point.
    pub values: &'a [i32],
}

/// Why a cloud could not be written or read.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlyError {
    /// A per-point list does not have one entry per point.
    #[error("{what}: {got} values for {points} points")]
    Length {
        /// The list.
        what: String,
        /// Its length.
        got: usize,
        /// The cloud's points.
        points: usize,
    },
    /// A name or comment that PLY cannot hold (empty, with white space or a line break).
    #[error("{0:?} cannot be a PLY name or comment")]
    BadName(String),
    /// The bytes are not a cloud as [`write_point_cloud`] writes it.
    #[error("not a binary little-endian PLY point cloud: {0}")]
    Format(String),
}

/// A cloud read back by [`read_point_cloud`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    /// The points.
    pub positions: Vec<[f32; 3]>,
    /// Their normals, if the file has them.
    pub normals: Option<Vec<[f32; 3]>>,
    /// The integer properties, by name, in the file's order.
    pub labels: Vec<(String, Vec<i32>)>,
    /// The header's comments.
    pub comments: Vec<String>,
}

/// The binary PLY of a point cloud: `positions`, `normals` if given, then each label property
/// (PLY `int`), with `comments` in the header.
pub fn write_point_cloud(
    positions: &[[f32; 3]],
    normals: Option<&[[f32; 3]]>,
    labels: &[PointLabels],
    comments: &[&str],
) -> Result<Vec<u8>, PlyError> {
    let n = positions.len();
    let check = |what: &str, got: usize| {
        if got == n {
            Ok(())
        } else {
            Err(PlyError::Length {
                what: what.into(),
                got,
                points: n,
            })
        }
    };
    if let Some(normals) = normals {
        check("normals", normals.len())?;
    }
    for l in labels {
        if l.name.is_empty() || l.name.contains(char::is_whitespace) {
            return Err(PlyError::BadName(l.name.into()));
        }
        check(l.name, l.values.len())?;
    }
    let mut header = String::from("ply\nformat binary_little_endian 1.0\n");
    for c in comments {
        if c.contains(['\n', '\r']) {
            return Err(PlyError::BadName((*c).into()));
        }
        header += &format!("comment {c}\n");
    }
    header += &format!("element vertex {n}\n");
    for p in ["x", "y", "z"] {
        header += &format!("property float {p}\n");
    }
    if normals.is_some() {
        for p in ["nx", "ny", "nz"] {
            header += &format!("property float {p}\n");
        }
    }
    let types: Vec<LabelType> = labels
        .iter()
        .map(|l| LabelType::holding(l.values))
        .collect();
    for (l, t) in labels.iter().zip(&types) {
        header += &format!("property {} {}\n", t.name(), l.name);
    }
    header += "end_header\n";
    let label_bytes: usize = types.iter().map(|t| t.size()).sum();
    let per_point = 12 + if normals.is_some() { 12 } else { 0 } + label_bytes;
    let mut out = Vec::with_capacity(header.len() + n * per_point);
    out.extend_from_slice(header.as_bytes());
    for i in 0..n {
        for x in positions[i] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        if let Some(normals) = normals {
            for x in normals[i] {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        for (l, t) in labels.iter().zip(&types) {
            let v = l.values[i];
            // each value fits its label's type: the type was chosen to hold them all
            match t {
                LabelType::Char => out.push(v as i8 as u8),
                LabelType::Short => out.extend_from_slice(&(v as i16).to_le_bytes()),
                LabelType::Int => out.extend_from_slice(&v.to_le_bytes()),
            }
        }
    }
    Ok(out)
}

/// The PLY integer type a label is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LabelType {
    Char,
    Short,
    Int,
}

impl LabelType {
    /// The smallest type that holds all of `values`.
    fn holding(values: &[i32]) -> Self {
        let (lo, hi) = values
            .iter()
            .fold((0, 0), |(lo, hi), &v| (v.min(lo), v.max(hi)));
        if lo >= i8::MIN as i32 && hi <= i8::MAX as i32 {
            Self::Char
        } else if lo >= i16::MIN as i32 && hi <= i16::MAX as i32 {
            Self::Short
        } else {
            Self::Int
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Char => "char",
            Self::Short => "short",
            Self::Int => "int",
        }
    }

    fn size(self) -> usize {
        match self {
            Self::Char => 1,
            Self::Short => 2,
            Self::Int => 4,
        }
    }
}

/// Reads a cloud as [`write_point_cloud`] writes it (float positions, optional float normals,
/// char, short or int properties), for tests and for users' checks.
pub fn read_point_cloud(bytes: &[u8]) -> Result<PointCloud, PlyError> {
    let bad = |why: &str| PlyError::Format(why.into());
    let (elements, comments, body) = parse_header(bytes)?;
    let [vertex] = elements.as_slice() else {
        return Err(bad("a cloud has one element, vertex"));
    };
    let props = &vertex.properties;
    let names: Vec<&str> = props.iter().map(|p| p.name.as_str()).collect();
    let has_normals = names.len() >= 6 && names[3..6] == ["nx", "ny", "nz"];
    let floats = if has_normals { 6 } else { 3 };
    let is_float = |p: &Property| p.count.is_none() && p.item == Scalar::F32;
    let is_label = |p: &Property| {
        p.count.is_none() && matches!(p.item, Scalar::I8 | Scalar::I16 | Scalar::I32)
    };
    if vertex.name != "vertex"
        || names.len() < 3
        || names[..3] != ["x", "y", "z"]
        || !props[..floats].iter().all(is_float)
        || !props[floats..].iter().all(is_label)
    {
        return Err(bad(
            "properties are not float x y z [nx ny nz] then char, short or int labels",
        ));
    }
    let mut data = Cursor {
        data: &bytes[body..],
        at: 0,
    };
    // a count from the header is not trusted with memory: at most one per byte left
    let capacity = vertex.count.min(data.data.len());
    let mut cloud = PointCloud {
        positions: Vec::with_capacity(capacity),
        normals: has_normals.then(|| Vec::with_capacity(capacity)),
        labels: names[floats..]
            .iter()
            .map(|n| (n.to_string(), Vec::with_capacity(capacity)))
            .collect(),
        comments,
    };
    let mut values = vec![0.0f64; props.len()];
    for _ in 0..vertex.count {
        read_record(&mut data, vertex, &mut values, |_, _| Ok(()))?;
        // f32 and the integer types round-trip through f64 exactly
        cloud.positions.push([0, 1, 2].map(|k| values[k] as f32));
        if let Some(normals) = cloud.normals.as_mut() {
            normals.push([3, 4, 5].map(|k| values[k] as f32));
        }
        for ((_, label), v) in cloud.labels.iter_mut().zip(&values[floats..]) {
            label.push(*v as i32);
        }
    }
    if data.at != data.data.len() {
        return Err(bad(&format!(
            "{} data bytes after the {} points",
            data.data.len() - data.at,
            vertex.count
        )));
    }
    Ok(cloud)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cloud_reads_back_as_written() {
        let positions = [[0.0, 1.5, -2.0], [3.25, 4.0, 5.0f32]];
        let normals = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0f32]];
        let panel = [3, -1];
        let part = [0, 4];
        let bytes = write_point_cloud(
            &positions,
            Some(&normals),
            &[
                PointLabels {
                    name: "panel",
                    values: &panel,
                },
                PointLabels {
                    name: "body_part",
                    values: &part,
                },
            ],
            &["panel 3: front", "body_part 0: body"],
        )
        .unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("ply\nformat binary_little_endian 1.0\ncomment panel 3: front\n"));
        assert!(text.contains("element vertex 2\n"));
        let cloud = read_point_cloud(&bytes).unwrap();
        assert_eq!(cloud.positions, positions);
        assert_eq!(cloud.normals.as_deref(), Some(&normals[..]));
        assert_eq!(
            cloud.labels,
            vec![
                (String::from("panel"), vec![3, -1]),
                (String::from("body_part"), vec![0, 4])
            ]
        );
        assert_eq!(cloud.comments, vec!["panel 3: front", "body_part 0: body"]);
        // 2 points of 3 + 3 floats and 2 labels that fit a char each
        assert!(text.contains("property char panel\nproperty char body_part\n"));
        assert_eq!(
            bytes.len() - text.find("end_header\n").unwrap() - 11,
            2 * 26
        );
    }

    #[test]
    fn each_label_takes_the_smallest_type_that_holds_it() {
        let positions = [[0.0f32; 3]; 3];
        let (small, mid, big) = ([-128, 0, 127], [-1, 300, -32768], [0, 40_000, -7]);
        let labels = [
            PointLabels {
                name: "small",
                values: &small,
            },
            PointLabels {
                name: "mid",
                values: &mid,
            },
            PointLabels {
                name: "big",
                values: &big,
            },
        ];
        let bytes = write_point_cloud(&positions, None, &labels, &[]).unwrap();
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.contains("property char small\nproperty short mid\nproperty int big\n"));
        let cloud = read_point_cloud(&bytes).unwrap();
        let got: Vec<Vec<i32>> = cloud.labels.into_iter().map(|(_, v)| v).collect();
        assert_eq!(got, vec![small.to_vec(), mid.to_vec(), big.to_vec()]);
        assert_eq!(
            bytes.len() - text.find("end_header\n").unwrap() - 11,
            3 * (12 + 7)
        );
    }

    #[test]
    fn wrong_lengths_and_names_are_errors() {
        let positions = [[0.0f32; 3]; 3];
        let short = [1, 2];
        let e = write_point_cloud(
            &positions,
            None,
            &[PointLabels {
                name: "panel",
                values: &short,
            }],
            &[],
        )
        .unwrap_err();
        assert_eq!(
            e,
            PlyError::Length {
                what: "panel".into(),
                got: 2,
                points: 3
            }
        );
        let e = write_point_cloud(&positions, None, &[], &["two\nlines"]).unwrap_err();
        assert!(matches!(e, PlyError::BadName(_)));
        let cloud = read_point_cloud(&write_point_cloud(&positions, None, &[], &[]).unwrap());
        assert_eq!(cloud.unwrap().normals, None);
        assert!(read_point_cloud(b"ply\nformat ascii 1.0\nend_header\n").is_err());
    }
}
