//! GarmentCode's specification JSON (`<name>_specification.json`), read and written without
//! loss: panels keep their file order, unknown keys are carried along.

use indexmap::IndexMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::{Map, Value};

/// A whole specification file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct Specification {
    /// The panels and stitches.
    pub pattern: Pattern,
    /// GarmentCode's `parameters` (kept as read).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameters: Option<Value>,
    /// GarmentCode's `parameter_order` (kept as read).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameter_order: Option<Value>,
    /// How the file's numbers are to be read.
    #[serde(default)]
    pub properties: Properties,
    /// Keys this reader does not know, carried along.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// The pattern: panels by name (in file order) and the stitches between their edges.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct Pattern {
    /// The panels, by name, in the file's order.
    pub panels: IndexMap<String, Panel>,
    /// The stitches.
    #[serde(default)]
    pub stitches: Vec<Stitch>,
    /// GarmentCode's panel order (None: the file's order).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub panel_order: Option<Vec<String>>,
    /// Keys this reader does not know, carried along.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// The specification's `properties`: how its numbers are to be read.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct Properties {
    /// `relative`: control points in edge coordinates (the only kind read; GarmentCode's).
    #[serde(default = "relative")]
    pub curvature_coords: String,
    /// GarmentCode's flag, kept as read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalize_panel_translation: Option<bool>,
    /// GarmentCode's flag, kept as read.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normalized_edge_loops: Option<bool>,
    /// The file's units per metre (100: centimetres).
    #[serde(default = "hundred")]
    pub units_in_meter: f64,
    /// Keys this reader does not know, carried along.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

fn relative() -> String {
    "relative".into()
}
fn hundred() -> f64 {
    100.0
}

impl Default for Properties {
    fn default() -> Self {
        Self {
            curvature_coords: relative(),
            normalize_panel_translation: Some(false),
            normalized_edge_loops: Some(true),
            units_in_meter: 100.0,
            extra: Map::new(),
        }
    }
}

/// One panel: a closed loop of edges in its own 2-D frame (cm, y up), placed in 3-D by
/// `P = R (x, y, 0) + translation` with `R = Rz Ry Rx` of `rotation` (degrees).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct Panel {
    /// Its placement in 3-D: the translation (cm)...
    pub translation: [f64; 3],
    /// ...and the rotation (degrees, about x, y, z).
    pub rotation: [f64; 3],
    /// The outline's corners in the panel's frame (cm).
    pub vertices: Vec<[f64; 2]>,
    /// The outline's edges, in loop order.
    pub edges: Vec<Edge>,
    /// GarmentCode's panel label (`body`, `arm`, `leg`, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Keys this reader does not know, carried along.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// One edge of a panel's outline.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
pub struct Edge {
    /// Its start and end (indices into the panel's `vertices`).
    pub endpoints: [usize; 2],
    /// Its curve (None: a straight line).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub curvature: Option<Curvature>,
    /// GarmentCode's edge label (lower_interface, left_collar, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
    /// Keys this reader does not know, carried along.
    #[serde(flatten)]
    pub extra: Map<String, Value>,
}

/// Edge curvature: control points in edge-relative coordinates (`P = S + x e + y rot90(e)`),
/// or a circular arc `[radius (cm), large_arc, right]`.
#[derive(Clone, Debug, PartialEq)]
pub enum Curvature {
    /// A quadratic Bézier's control point.
    Quadratic([f64; 2]),
    /// A cubic Bézier's two control points.
    Cubic([f64; 2], [f64; 2]),
    /// A circular arc through the edge's ends, as GarmentCode writes it.
    Circle {
        /// Its radius (cm).
        radius: f64,
        /// The longer of the two arcs between the ends.
        large_arc: bool,
        /// The arc bulges to the right of the edge's direction (start to end).
        right: bool,
    },
    /// The legacy bare `[x, y]` form of a quadratic control point.
    LegacyQuadratic([f64; 2]),
    /// A type this reader does not know (kept, and reported when meshed).
    Other(Value),
}

impl<'de> Deserialize<'de> for Curvature {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        let pt =
            |p: &Value| -> Option<[f64; 2]> { Some([p.get(0)?.as_f64()?, p.get(1)?.as_f64()?]) };
        if let Some(a) = v.as_array() {
            if let Some(p) = pt(&v) {
                if a.len() == 2 {
                    return Ok(Curvature::LegacyQuadratic(p));
                }
            }
            return Err(serde::de::Error::custom(format!(
                "curvature {v}: expected an object or [x, y]"
            )));
        }
        let kind = v.get("type").and_then(Value::as_str).unwrap_or("");
        let params = v.get("params").cloned().unwrap_or(Value::Null);
        let bad =
            || serde::de::Error::custom(format!("curvature {v}: bad params for type {kind:?}"));
        match kind {
            "quadratic" => Ok(Curvature::Quadratic(
                pt(params.get(0).ok_or_else(bad)?).ok_or_else(bad)?,
            )),
            "cubic" => Ok(Curvature::Cubic(
                pt(params.get(0).ok_or_else(bad)?).ok_or_else(bad)?,
                pt(params.get(1).ok_or_else(bad)?).ok_or_else(bad)?,
            )),
            "circle" => {
                let num = |i: usize| -> Option<f64> {
                    let x = params.get(i)?;
                    x.as_f64().or_else(|| x.as_bool().map(|b| b as u8 as f64))
                };
                Ok(Curvature::Circle {
                    radius: num(0).ok_or_else(bad)?,
                    large_arc: num(1).ok_or_else(bad)? != 0.0,
                    right: num(2).ok_or_else(bad)? != 0.0,
                })
            }
            _ => Ok(Curvature::Other(v)),
        }
    }
}

impl Serialize for Curvature {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let v = match self {
            Curvature::Quadratic(p) => serde_json::json!({"type": "quadratic", "params": [p]}),
            Curvature::Cubic(a, b) => serde_json::json!({"type": "cubic", "params": [a, b]}),
            Curvature::Circle {
                radius,
                large_arc,
                right,
            } => {
                serde_json::json!({"type": "circle", "params": [radius, *large_arc as u8, *right as u8]})
            }
            Curvature::LegacyQuadratic(p) => serde_json::json!(p),
            Curvature::Other(v) => v.clone(),
        };
        v.serialize(s)
    }
}

/// One side of a stitch.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct EdgeRef {
    /// The panel's name.
    pub panel: String,
    /// The edge's index in the panel.
    pub edge: usize,
}

/// Two edges sewn together. By default the right sides face each other: the end of the first
/// edge meets the start of the second. `right_wrong`: start meets start.
#[derive(Clone, Debug, PartialEq)]
pub struct Stitch {
    /// The two edges.
    pub sides: [EdgeRef; 2],
    /// Start meets start (see above).
    pub right_wrong: bool,
}

impl<'de> Deserialize<'de> for Stitch {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<Value>::deserialize(d)?;
        let side = |x: &Value| -> Result<EdgeRef, D::Error> {
            serde_json::from_value(x.clone())
                .map_err(|e| serde::de::Error::custom(format!("stitch side {x}: {e}")))
        };
        match v.as_slice() {
            [a, b] => Ok(Stitch {
                sides: [side(a)?, side(b)?],
                right_wrong: false,
            }),
            [a, b, flag] if flag.as_str() == Some("right_wrong") => Ok(Stitch {
                sides: [side(a)?, side(b)?],
                right_wrong: true,
            }),
            _ => Err(serde::de::Error::custom(format!(
                "stitch {}: expected [side, side] or [side, side, \"right_wrong\"]",
                Value::Array(v)
            ))),
        }
    }
}

impl Serialize for Stitch {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut v = vec![
            serde_json::to_value(&self.sides[0]).unwrap(),
            serde_json::to_value(&self.sides[1]).unwrap(),
        ];
        if self.right_wrong {
            v.push(Value::String("right_wrong".into()));
        }
        v.serialize(s)
    }
}

impl Specification {
    /// Parses a specification, or GarmentCodeData's golden layout `{name, body, spec: {...}}`.
    /// Geometry that no garment has (a coordinate beyond 100 m, a rotation beyond ten turns,
    /// an edge whose endpoint is not a vertex) is an error naming the panel.
    pub fn from_json(text: &str) -> Result<Self, serde_json::Error> {
        let v: Value = serde_json::from_str(text)?;
        let spec: Self = match v.get("spec") {
            Some(spec) if v.get("pattern").is_none() => serde_json::from_value(spec.clone()),
            _ => serde_json::from_value(v),
        }?;
        spec.check_geometry()
            .map_err(<serde_json::Error as serde::de::Error>::custom)?;
        Ok(spec)
    }

    /// Checks that every number is finite and of a garment's size: coordinates and radii
    /// within 100 m (in the file's `units_in_meter`), rotations within ten turns, curvature
    /// control points within 1000 edge lengths, edges between existing vertices.
    pub fn check_geometry(&self) -> Result<(), String> {
        let units = self.properties.units_in_meter;
        if !(units.is_finite() && (1.0..=1e4).contains(&units)) {
            return Err(format!(
                "properties.units_in_meter: {units} is not within 1-10000 (100: centimetres)"
            ));
        }
        if let Some(order) = &self.pattern.panel_order {
            let mut seen = std::collections::HashSet::new();
            for name in order {
                if !self.pattern.panels.contains_key(name) {
                    return Err(format!(
                        "panel_order names panel {name:?}, which is not a panel"
                    ));
                }
                if !seen.insert(name) {
                    return Err(format!("panel_order names panel {name:?} twice"));
                }
            }
        }
        for (k, st) in self.pattern.stitches.iter().enumerate() {
            for side in &st.sides {
                let edges = self.pattern.panels.get(&side.panel).map(|p| p.edges.len());
                if edges.is_none_or(|n| side.edge >= n) {
                    return Err(format!(
                        "stitch {k}: panel {:?}, edge {} does not exist",
                        side.panel, side.edge
                    ));
                }
            }
        }
        let max_len = 100.0 * units;
        let sized = |x: f64| x.is_finite() && x.abs() <= max_len;
        for (name, p) in &self.pattern.panels {
            let bad = |what: String| Err(format!("panel {name:?}: {what}"));
            if let Some(t) = p.translation.iter().find(|t| !sized(**t)) {
                return bad(format!("translation {t} is beyond 100 m"));
            }
            if let Some(r) = p
                .rotation
                .iter()
                .find(|r| !(r.is_finite() && r.abs() <= 3600.0))
            {
                return bad(format!("rotation {r} degrees is beyond ten turns"));
            }
            if let Some((k, v)) = p
                .vertices
                .iter()
                .enumerate()
                .find(|(_, v)| !(sized(v[0]) && sized(v[1])))
            {
                return bad(format!("vertex {k} ({}, {}) is beyond 100 m", v[0], v[1]));
            }
            for (k, e) in p.edges.iter().enumerate() {
                if let Some(&i) = e.endpoints.iter().find(|&&i| i >= p.vertices.len()) {
                    return bad(format!(
                        "edge {k} ends at vertex {i}, but the panel has {} vertices",
                        p.vertices.len()
                    ));
                }
                let control = |c: &[f64; 2]| c.iter().all(|x| x.is_finite() && x.abs() <= 1000.0);
                let ok = match &e.curvature {
                    None | Some(Curvature::Other(_)) => true,
                    Some(Curvature::Quadratic(c)) | Some(Curvature::LegacyQuadratic(c)) => {
                        control(c)
                    }
                    Some(Curvature::Cubic(a, b)) => control(a) && control(b),
                    Some(Curvature::Circle { radius, .. }) => sized(*radius),
                };
                if !ok {
                    return bad(format!("edge {k}: its curvature is not finite or is huge"));
                }
            }
        }
        Ok(())
    }

    /// JSON as GarmentCode writes it (2-space indent).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a specification serialises")
    }

    /// The panel order: the file's `panel_order` when present, else the file order.
    pub fn panel_order(&self) -> Vec<String> {
        match &self.pattern.panel_order {
            Some(o) => o.clone(),
            None => self.pattern.panels.keys().cloned().collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square panel of 40 cm, sewn to itself on two sides.
    fn square(extra: &str, translation_x: &str) -> String {
        format!(
            r#"{{"pattern": {{"panels": {{"front": {{"translation": [{translation_x}, 100, 15],
            "rotation": [0, 0, 0], "vertices": [[0, 0], [40, 0], [40, 40], [0, 40]],
            "edges": [{{"endpoints": [0, 1]}}, {{"endpoints": [1, 2]}},
                      {{"endpoints": [2, 3]}}, {{"endpoints": [3, 0]}}]}}}},
            "stitches": [[{{"panel": "front", "edge": 1}}, {{"panel": "front", "edge": 3}}]]{extra}}},
            "properties": {{"curvature_coords": "relative", "units_in_meter": 100}}}}"#
        )
    }

    #[test]
    fn geometry_no_garment_has_is_an_error_naming_its_place() {
        assert!(Specification::from_json(&square("", "0")).is_ok());
        let cases = [
            (square("", "1e30"), "translation"),
            (square(r#", "panel_order": ["back"]"#, "0"), "panel_order"),
            (
                square(r#", "panel_order": ["front", "front"]"#, "0"),
                "twice",
            ),
            (
                square("", "0").replace(r#""edge": 3"#, r#""edge": 9"#),
                "edge 9 does not exist",
            ),
            (square("", "0").replace("[40, 40]", "[40, 1e9]"), "vertex 2"),
            (
                square("", "0").replace("[3, 0]", "[3, 7]"),
                "ends at vertex 7",
            ),
        ];
        for (text, what) in cases {
            let e = Specification::from_json(&text).unwrap_err().to_string();
            assert!(e.contains(what), "{what}: {e}");
        }
    }
}
