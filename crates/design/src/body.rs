//! The body parameters a garment program reads: GarmentCode's body measurements (the `body:`
//! section of its body YAML, which the measurements stage writes; centimetres and degrees) and
//! the quantities GarmentCode derives from them (`BodyParameters.eval_dependencies`).

use std::collections::BTreeMap;

use yaml_rust2::{Yaml, YamlLoader};

/// Measurements a body may leave out (GarmentCode derives `_bust_line` without it).
pub const OPTIONAL_MEASUREMENTS: [&str; 1] = ["vert_bust_line"];

/// The measurements every garment program may read.
pub const MEASUREMENTS: [&str; 25] = [
    "height",
    "head_l",
    "waist_line",
    "waist_over_bust_line",
    "bust_line",
    "hips_line",
    "crotch_hip_diff",
    "arm_length",
    "armscye_depth",
    "shoulder_w",
    "neck_w",
    "bust",
    "waist",
    "hips",
    "underbust",
    "leg_circ",
    "wrist",
    "back_width",
    "waist_back_width",
    "hip_back_width",
    "bust_points",
    "bum_points",
    "hip_inclination",
    "shoulder_incl",
    "arm_pose_angle",
];

/// Why body parameters could not be read or a parameter is not there.
#[derive(Debug, thiserror::Error)]
pub enum BodyError {
    /// The body file is not what it should be.
    #[error("{source_name}: {message}")]
    Invalid {
        /// The file (or other source) as the caller named it.
        source_name: String,
        /// What is wrong with it.
        message: String,
    },
    /// A garment program asked for a measurement the body does not have.
    #[error("body parameter {0} is missing")]
    Missing(String),
}

/// Measurements and derived quantities by name (derived ones start with `_`).
#[derive(Clone, Debug, PartialEq)]
pub struct BodyParams {
    values: BTreeMap<String, f64>,
    /// Entries of a body YAML that are not numbers and not measurements (GarmentCodeData's
    /// `body_sample: <mesh name>`), carried along as text.
    extra: BTreeMap<String, String>,
}

impl BodyParams {
    /// From measurements by name; every name of [`MEASUREMENTS`] must be there (those of
    /// [`OPTIONAL_MEASUREMENTS`] may, as in GarmentCode).
    pub fn new(measurements: BTreeMap<String, f64>) -> Result<Self, BodyError> {
        for m in MEASUREMENTS {
            match measurements.get(m) {
                None => return Err(BodyError::Missing(m.into())),
                Some(v) if !v.is_finite() => {
                    return Err(BodyError::Missing(format!("{m} (not a number: {v})")))
                }
                _ => {}
            }
        }
        let mut b = Self {
            values: measurements,
            extra: BTreeMap::new(),
        };
        b.derive();
        Ok(b)
    }

    /// GarmentCode's body YAML (a `body:` mapping of measurements), as GarmentCode and
    /// GarmentCodeData write it: the derived `_...` values it may hold are computed again, and
    /// entries that are neither numbers nor measurements (`body_sample: <mesh name>`) are carried
    /// along as text ([`BodyParams::extra`]); a measurement that is not a number is an error.
    /// `source_name` names the file in errors.
    pub fn from_yaml(text: &str, source_name: &str) -> Result<Self, BodyError> {
        let err = |message: String| BodyError::Invalid {
            source_name: source_name.into(),
            message,
        };
        let docs = YamlLoader::load_from_str(text).map_err(|e| err(format!("not YAML: {e}")))?;
        let body = docs
            .first()
            .and_then(|d| d.as_hash())
            .and_then(|h| h.get(&Yaml::String("body".into())))
            .and_then(|b| b.as_hash())
            .ok_or_else(|| err("no `body:` mapping".into()))?;
        let mut m = BTreeMap::new();
        let mut extra = BTreeMap::new();
        for (k, v) in body {
            let name = k
                .as_str()
                .ok_or_else(|| err(format!("key {k:?} is not a name")))?;
            let number = v.as_f64().or_else(|| v.as_i64().map(|i| i as f64));
            let measurement = MEASUREMENTS.contains(&name) || OPTIONAL_MEASUREMENTS.contains(&name);
            match (number, measurement) {
                (Some(x), _) => {
                    m.insert(name.to_string(), x);
                }
                (None, true) => {
                    return Err(err(format!("body.{name}: expected a number, found {v:?}")))
                }
                (None, false) => {
                    let text = match v {
                        Yaml::String(s) => s.clone(),
                        Yaml::Boolean(b) => b.to_string(),
                        Yaml::Null => String::new(),
                        other => format!("{other:?}"),
                    };
                    extra.insert(name.to_string(), text);
                }
            }
        }
        let mut params = Self::new(m).map_err(|e| err(e.to_string()))?;
        params.extra = extra;
        Ok(params)
    }

    /// A body YAML's entry that is neither a number nor a measurement, as text.
    pub fn extra(&self, key: &str) -> Option<&str> {
        self.extra.get(key).map(String::as_str)
    }

    /// The derived quantities (GarmentCode's `eval_dependencies`).
    fn derive(&mut self) {
        let g = |k: &str| self.values[k];
        let waist_level = g("height") - g("head_l") - g("waist_line");
        let bust_line = match self.values.get("vert_bust_line") {
            Some(&v) => 2.0 / 3.0 * v + 1.0 / 3.0 * g("bust_line"),
            None => g("bust_line"),
        };
        let derived = [
            ("_waist_level", waist_level),
            ("_leg_length", waist_level - g("hips_line")),
            ("_base_sleeve_balance", g("shoulder_w") - 2.0),
            ("_bust_line", bust_line),
            ("_hip_inclination", g("hip_inclination") / 2.0),
            ("_shoulder_incl", g("shoulder_incl")),
            ("_armscye_depth", g("armscye_depth") + 2.5),
        ];
        for (k, v) in derived {
            self.values.insert(k.into(), v);
        }
    }

    /// The measurement or derived quantity `name` (cm, or degrees for angles); an error
    /// naming it when the body has none.
    pub fn get(&self, name: &str) -> Result<f64, BodyError> {
        self.values
            .get(name)
            .copied()
            .ok_or_else(|| BodyError::Missing(name.into()))
    }

    /// Sets a measurement and recomputes the derived quantities (GarmentCode's SkirtLevels
    /// edits the waist of its level bodies this way).
    pub fn set(&mut self, name: &str, v: f64) {
        self.values.insert(name.into(), v);
        self.derive();
    }

    /// Every (name, value), derived quantities included.
    pub fn iter(&self) -> impl Iterator<Item = (&str, f64)> {
        self.values.iter().map(|(k, v)| (k.as_str(), *v))
    }
}
