//! A parameter value as GarmentCode's YAML holds it.

use std::fmt;

/// A design-parameter value: GarmentCode's YAML mixes nulls, booleans, integers, floats and
/// class names.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// No value (a select_null parameter's "none").
    Null,
    /// A boolean.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A float.
    Float(f64),
    /// A class name or other string option.
    Str(String),
}

/// A JSON scalar as a parameter value (GarmentCodeData's design values, the golden files); arrays
/// and objects are no value.
impl TryFrom<&serde_json::Value> for Value {
    type Error = String;
    fn try_from(v: &serde_json::Value) -> Result<Self, String> {
        Ok(match v {
            serde_json::Value::Null => Value::Null,
            serde_json::Value::Bool(b) => Value::Bool(*b),
            serde_json::Value::Number(n) => match n.as_i64() {
                Some(i) => Value::Int(i),
                None => Value::Float(n.as_f64().ok_or(format!("{n} is no number"))?),
            },
            serde_json::Value::String(s) => Value::Str(s.clone()),
            other => return Err(format!("{other} is no parameter value")),
        })
    }
}

impl Value {
    /// The number, for integers and floats.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(i) => Some(*i as f64),
            Value::Float(f) => Some(*f),
            _ => None,
        }
    }
    /// The boolean, for booleans.
    pub fn as_bool(&self) -> Option<bool> {
        match self {
            Value::Bool(b) => Some(*b),
            _ => None,
        }
    }
    /// The class name; None for null (and for anything else).
    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::Str(s) => Some(s),
            _ => None,
        }
    }
    /// Whether it is null.
    pub fn is_null(&self) -> bool {
        matches!(self, Value::Null)
    }
    /// Equal as GarmentCode compares them: numbers by value (1 == 1.0), the rest exactly.
    pub fn same(&self, other: &Value) -> bool {
        match (self.as_f64(), other.as_f64()) {
            (Some(a), Some(b)) => a == b,
            _ => self == other,
        }
    }
    /// The value as YAML text: floats at full precision (shortest text that reads back the same
    /// f64), always with a decimal point or exponent so that they stay floats.
    pub fn to_yaml(&self) -> String {
        match self {
            Value::Null => "null".into(),
            Value::Bool(b) => b.to_string(),
            Value::Int(i) => i.to_string(),
            Value::Float(f) => {
                let s = format!("{f:?}");
                if s.contains(['.', 'e', 'E']) || !f.is_finite() {
                    s
                } else {
                    format!("{s}.0")
                }
            }
            Value::Str(s) => {
                let plain = !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "_-".contains(c))
                    && !matches!(s.as_str(), "null" | "true" | "false" | "~")
                    && s.parse::<f64>().is_err();
                if plain {
                    s.clone()
                } else {
                    format!("{s:?}")
                }
            }
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_yaml())
    }
}
