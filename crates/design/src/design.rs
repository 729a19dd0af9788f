//! One design: a value for every parameter of its space, by dotted path.

use indexmap::IndexMap;

use crate::value::Value;

/// The values of one design by dotted parameter path (`shirt.length`), in the space's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    values: IndexMap<String, Value>,
}

/// A parameter a garment program needs is missing or of the wrong kind.
#[derive(Debug, thiserror::Error)]
#[error("design parameter {path}: {problem}")]
pub struct DesignError {
    /// The parameter's dotted path.
    pub path: String,
    /// What is wrong: missing, or what was expected and found.
    pub problem: String,
}

impl Design {
    /// A design of these values, in their order.
    pub fn new(values: IndexMap<String, Value>) -> Self {
        Self { values }
    }
    /// The value of `path` (None: the design has no such parameter).
    pub fn get(&self, path: &str) -> Option<&Value> {
        self.values.get(path)
    }
    /// Sets `path` to `v` (a new path goes last).
    pub fn set(&mut self, path: &str, v: Value) {
        self.values.insert(path.to_string(), v);
    }
    /// (path, value) in the space's order.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &Value)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v))
    }
    /// The number of parameters.
    pub fn len(&self) -> usize {
        self.values.len()
    }
    /// Whether the design has no parameters.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    fn need(&self, path: &str) -> Result<&Value, DesignError> {
        self.values.get(path).ok_or_else(|| DesignError {
            path: path.into(),
            problem: "missing".into(),
        })
    }
    /// A number (int or float parameter).
    pub fn num(&self, path: &str) -> Result<f64, DesignError> {
        let v = self.need(path)?;
        v.as_f64().ok_or_else(|| DesignError {
            path: path.into(),
            problem: format!("expected a number, found {v}"),
        })
    }
    /// A boolean parameter.
    pub fn flag(&self, path: &str) -> Result<bool, DesignError> {
        let v = self.need(path)?;
        v.as_bool().ok_or_else(|| DesignError {
            path: path.into(),
            problem: format!("expected true or false, found {v}"),
        })
    }
    /// A class name, or None for null.
    pub fn class(&self, path: &str) -> Result<Option<&str>, DesignError> {
        match self.need(path)? {
            Value::Null => Ok(None),
            Value::Str(s) => Ok(Some(s)),
            v => Err(DesignError {
                path: path.into(),
                problem: format!("expected a class name or null, found {v}"),
            }),
        }
    }
}
