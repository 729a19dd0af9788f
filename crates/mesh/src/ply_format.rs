//! Binary little-endian PLY as the readers of [`crate::ply`] and [`crate::ply_mesh`] share it:
//! the header's elements and properties, and records read one by one, every read checked
//! against the end of the data.

use crate::ply::PlyError;

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    pub(crate) fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    pub(crate) fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

/// A property of an element: a scalar, or a list with its count and item types.
#[derive(Clone, Debug)]
pub(crate) struct Property {
    pub(crate) name: String,
    /// The list's count type; `None` for a scalar.
    pub(crate) count: Option<Scalar>,
    pub(crate) item: Scalar,
}

#[derive(Clone, Debug)]
pub(crate) struct Element {
    pub(crate) name: String,
    pub(crate) count: usize,
    pub(crate) properties: Vec<Property>,
}

/// Bytes read in order, every read checked against the end.
pub(crate) struct Cursor<'a> {
    pub(crate) data: &'a [u8],
    pub(crate) at: usize,
}

impl Cursor<'_> {
    pub(crate) fn take(&mut self, n: usize) -> Result<&[u8], PlyError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let end = end.ok_or_else(|| {
            PlyError::Format(format!("data ends at byte {} of the body", self.data.len()))
        })?;
        let s = &self.data[self.at..end];
        self.at = end;
        Ok(s)
    }

    pub(crate) fn scalar(&mut self, t: Scalar) -> Result<f64, PlyError> {
        let b = self.take(t.size())?;
        Ok(match t {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes(b.try_into().expect("8 bytes taken")),
        })
    }
}

/// The header's elements and comments, and where the body starts.
pub(crate) fn parse_header(bytes: &[u8]) -> Result<(Vec<Element>, Vec<String>, usize), PlyError> {
    let bad = |why: String| PlyError::Format(why);
    let end = b"end_header";
    let mut at = None;
    let mut line_start = 0;
    for (i, &b) in bytes.iter().enumerate() {
        if b == b'\n' {
            let line = &bytes[line_start..i];
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            if line == end {
                at = Some(i + 1);
                break;
            }
            line_start = i + 1;
        }
    }
    let body = at.ok_or_else(|| bad("no end_header line".into()))?;
    let header = std::str::from_utf8(&bytes[..body]).map_err(|_| bad("header not UTF-8".into()))?;
    let mut lines = header.lines();
    if lines.next().map(str::trim) != Some("ply") {
        return Err(bad("does not start with \"ply\"".into()));
    }
    let (mut elements, mut comments) = (Vec::<Element>::new(), Vec::new());
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["format", "binary_little_endian", _] => {}
            ["format", other, _] => {
                return Err(bad(format!(
                    "format {other}: only binary_little_endian is read (convert it, e.g. with \
                     trimesh or MeshLab)"
                )))
            }
            ["comment", ..] | ["obj_info", ..] => comments.push(
                line.trim_start()
                    .split_once(' ')
                    .map_or("", |(_, rest)| rest)
                    .to_string(),
            ),
            ["element", name, count] => elements.push(Element {
                name: name.to_string(),
                count: count
                    .parse()
                    .map_err(|_| bad(format!("element {name}: count {count:?}")))?,
                properties: Vec::new(),
            }),
            ["property", "list", count, item, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| bad(format!("property {name} before any element")))?;
                let (c, i) = (Scalar::parse(count), Scalar::parse(item));
                let (Some(c), Some(i)) = (c, i) else {
                    return Err(bad(format!("property list {count} {item} {name}: types")));
                };
                e.properties.push(Property {
                    name: name.to_string(),
                    count: Some(c),
                    item: i,
                });
            }
            ["property", ty, name] => {
                let e = elements
                    .last_mut()
                    .ok_or_else(|| bad(format!("property {name} before any element")))?;
                let t = Scalar::parse(ty).ok_or_else(|| bad(format!("property type {ty:?}")))?;
                e.properties.push(Property {
                    name: name.to_string(),
                    count: None,
                    item: t,
                });
            }
            ["end_header"] | [] => {}
            _ => return Err(bad(format!("header line {line:?}"))),
        }
    }
    if !header.lines().any(|l| l.starts_with("format ")) {
        return Err(bad("no format line".into()));
    }
    Ok((elements, comments, body))
}

/// Reads one record of `e`: scalars into `values`, each list handed to `list` with its
/// property's index.
pub(crate) fn read_record(
    data: &mut Cursor,
    e: &Element,
    values: &mut [f64],
    mut list: impl FnMut(usize, &[f64]) -> Result<(), PlyError>,
) -> Result<(), PlyError> {
    let mut items = Vec::new();
    for (k, p) in e.properties.iter().enumerate() {
        match p.count {
            None => values[k] = data.scalar(p.item)?,
            Some(count) => {
                let n = data.scalar(count)?;
                if !(0.0..=1e6).contains(&n) {
                    return Err(PlyError::Format(format!(
                        "{} {}: list of {n} items",
                        e.name, p.name
                    )));
                }
                items.clear();
                for _ in 0..n as usize {
                    items.push(data.scalar(p.item)?);
                }
                list(k, &items)?;
            }
        }
    }
    Ok(())
}
