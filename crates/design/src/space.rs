//! A design space: GarmentCode's parameter file (default.yaml, t-shirt.yaml), read unchanged.
//!
//! The file is a tree of groups under `design:`; a leaf is a mapping with a `v` key (the
//! default) and `range`, `type` and optionally `default_prob`. Leaves keep the file's order,
//! which is the sampling order.

use std::collections::HashMap;

use yaml_rust2::{Yaml, YamlLoader};

use crate::design::Design;
use crate::value::Value;

/// How a parameter is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Uniform in [lo, hi].
    Float,
    /// Uniform over lo..=hi.
    Int,
    /// true or false.
    Bool,
    /// One of the listed options.
    Select,
    /// One of the listed options or null.
    SelectNull,
}

impl Kind {
    /// GarmentCode's type names; any type containing "file" is drawn like a select.
    fn parse(s: &str) -> Option<Kind> {
        Some(match s {
            "float" => Kind::Float,
            "int" => Kind::Int,
            "bool" => Kind::Bool,
            "select" => Kind::Select,
            "select_null" => Kind::SelectNull,
            s if s.contains("file") => Kind::Select,
            _ => return None,
        })
    }
    /// GarmentCode's name of the type.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Float => "float",
            Kind::Int => "int",
            Kind::Bool => "bool",
            Kind::Select => "select",
            Kind::SelectNull => "select_null",
        }
    }
    /// Whether the values are a list of options (bool, select, select_null).
    pub fn is_discrete(self) -> bool {
        matches!(self, Kind::Bool | Kind::Select | Kind::SelectNull)
    }
}

/// One parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Leaf {
    /// Dotted path below `design`, e.g. `shirt.length`.
    pub path: String,
    /// The value GarmentCode's file gives it (`v`).
    pub default: Value,
    /// [lo, hi] for floats and ints, the options otherwise.
    pub range: Vec<Value>,
    /// How it is drawn.
    pub kind: Kind,
    /// Probability of keeping the default; None: uniform over the whole range.
    pub default_prob: Option<f64>,
}

impl Leaf {
    /// The numeric range of a float or int parameter.
    pub fn bounds(&self) -> Option<(f64, f64)> {
        match (self.range.first()?.as_f64(), self.range.get(1)?.as_f64()) {
            (Some(lo), Some(hi)) => Some((lo, hi)),
            _ => None,
        }
    }
}

/// Why a design-parameter file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SpaceError {
    /// The file is not a design space.
    #[error("{source_name}: {message}")]
    Invalid {
        /// The file as the caller named it.
        source_name: String,
        /// What is wrong with it.
        message: String,
    },
}

/// The parameters of a design space, in file order.
#[derive(Clone, Debug)]
pub struct DesignSpace {
    /// Every parameter.
    pub leaves: Vec<Leaf>,
    index: HashMap<String, usize>,
}

impl DesignSpace {
    /// Reads a parameter file; `source_name` names it in errors.
    pub fn from_yaml(text: &str, source_name: &str) -> Result<Self, SpaceError> {
        let err = |message: String| SpaceError::Invalid {
            source_name: source_name.to_string(),
            message,
        };
        let docs = YamlLoader::load_from_str(text).map_err(|e| err(format!("not YAML: {e}")))?;
        let root = docs.first().ok_or_else(|| err("empty file".into()))?;
        let top = match root {
            Yaml::Hash(h) => h.get(&Yaml::String("design".into())).unwrap_or(root),
            _ => return Err(err("expected a mapping of parameter groups".into())),
        };
        let mut leaves = Vec::new();
        collect(top, "", &mut leaves).map_err(err)?;
        if leaves.is_empty() {
            return Err(err(
                "no parameters (a parameter is a mapping with a `v` key)".into(),
            ));
        }
        let index = leaves
            .iter()
            .enumerate()
            .map(|(i, l)| (l.path.clone(), i))
            .collect();
        Ok(Self { leaves, index })
    }

    /// The parameter at `path` (None: no such parameter).
    pub fn leaf(&self, path: &str) -> Option<&Leaf> {
        self.index.get(path).map(|&i| &self.leaves[i])
    }

    /// Every parameter at its default.
    pub fn defaults(&self) -> Design {
        Design::new(
            self.leaves
                .iter()
                .map(|l| (l.path.clone(), l.default.clone()))
                .collect(),
        )
    }

    /// The space as GarmentCode's YAML (`design:` tree, leaves with v, range, type and
    /// default_prob), with the values of `design` as `v` (full precision) where given.
    pub fn to_yaml(&self, design: Option<&Design>) -> String {
        let mut out = String::from("design:\n");
        let mut open: Vec<&str> = Vec::new();
        for leaf in &self.leaves {
            let parts: Vec<&str> = leaf.path.split('.').collect();
            let (groups, name) = parts.split_at(parts.len() - 1);
            let common = open.iter().zip(groups).take_while(|(a, b)| a == b).count();
            open.truncate(common);
            for g in &groups[common..] {
                out.push_str(&format!("{}{g}:\n", "  ".repeat(open.len() + 1)));
                open.push(g);
            }
            let ind = "  ".repeat(open.len() + 1);
            let v = design
                .and_then(|d| d.get(&leaf.path))
                .unwrap_or(&leaf.default);
            out.push_str(&format!(
                "{ind}{}:\n{ind}  v: {}\n{ind}  range:\n",
                name[0], v
            ));
            for r in &leaf.range {
                out.push_str(&format!("{ind}  - {r}\n"));
            }
            out.push_str(&format!("{ind}  type: {}\n", leaf.kind.name()));
            if let Some(p) = leaf.default_prob {
                out.push_str(&format!("{ind}  default_prob: {}\n", Value::Float(p)));
            }
        }
        out
    }
}

fn scalar(y: &Yaml) -> Option<Value> {
    Some(match y {
        Yaml::Null => Value::Null,
        Yaml::Boolean(b) => Value::Bool(*b),
        Yaml::Integer(i) => Value::Int(*i),
        Yaml::Real(_) => Value::Float(y.as_f64()?),
        Yaml::String(s) => Value::Str(s.clone()),
        _ => return None,
    })
}

fn collect(node: &Yaml, path: &str, out: &mut Vec<Leaf>) -> Result<(), String> {
    let Yaml::Hash(h) = node else {
        return Err(format!("{path}: expected a mapping"));
    };
    let key = |k: &str| h.get(&Yaml::String(k.into()));
    if let Some(v) = key("v") {
        return leaf(path, v, key("range"), key("type"), key("default_prob")).map(|l| out.push(l));
    }
    for (k, child) in h {
        let name = match k {
            Yaml::String(s) => s.clone(),
            Yaml::Integer(i) => i.to_string(),
            other => return Err(format!("{path}: unexpected key {other:?}")),
        };
        let p = if path.is_empty() {
            name
        } else {
            format!("{path}.{name}")
        };
        collect(child, &p, out)?;
    }
    Ok(())
}

fn leaf(
    path: &str,
    v: &Yaml,
    range: Option<&Yaml>,
    kind: Option<&Yaml>,
    default_prob: Option<&Yaml>,
) -> Result<Leaf, String> {
    let default = scalar(v).ok_or_else(|| format!("{path}.v: expected a single value"))?;
    let kind_name = kind
        .and_then(|k| k.as_str())
        .ok_or_else(|| format!("{path}: missing `type`"))?;
    let kind = Kind::parse(kind_name).ok_or_else(|| {
        format!("{path}.type: unknown type {kind_name:?} (float, int, bool, select, select_null)")
    })?;
    let range: Vec<Value> = match range {
        Some(Yaml::Array(a)) => a
            .iter()
            .map(|r| scalar(r).ok_or_else(|| format!("{path}.range: expected single values")))
            .collect::<Result<_, _>>()?,
        _ => return Err(format!("{path}: missing `range` (a list)")),
    };
    let default_prob = match default_prob {
        None | Some(Yaml::Null) => None,
        Some(p) => {
            let p = p
                .as_f64()
                .or_else(|| p.as_i64().map(|i| i as f64))
                .ok_or_else(|| format!("{path}.default_prob: expected a number"))?;
            if !(0.0..=1.0).contains(&p) {
                return Err(format!("{path}.default_prob: {p} is not a probability"));
            }
            Some(p)
        }
    };
    let l = Leaf {
        path: path.to_string(),
        default,
        range,
        kind,
        default_prob,
    };
    match kind {
        Kind::Float | Kind::Int => {
            let (lo, hi) = l
                .bounds()
                .filter(|_| l.range.len() == 2)
                .ok_or_else(|| format!("{path}.range: expected [lo, hi] numbers"))?;
            if lo > hi {
                return Err(format!("{path}.range: lower end {lo} above upper end {hi}"));
            }
            if l.default.as_f64().is_none() {
                return Err(format!("{path}.v: expected a number"));
            }
        }
        _ => {
            if l.range.is_empty() {
                return Err(format!("{path}.range: no options"));
            }
            // the sampler removes the default from the options when it draws another value
            let listed = l.range.iter().any(|r| r.same(&l.default))
                || (kind == Kind::SelectNull && l.default.is_null());
            if l.default_prob.is_some_and(|p| p < 1.0) && !listed {
                return Err(format!(
                    "{path}: default {} is not among the options of the range",
                    l.default
                ));
            }
        }
    }
    Ok(l)
}
