//! Rows of stage tables and their Parquet files.
//!
//! A stage declares its table's columns ([`ColumnSpec`]); each sample returns a [`Row`]; the runner
//! turns the rows of all finished samples into one Parquet file. The column list is also what the
//! dataset documentation is checked against.

use polars::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

/// The type of a table column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnType {
    /// UTF-8 text.
    Str,
    /// A 64-bit integer.
    I64,
    /// A 64-bit float.
    F64,
    /// A boolean.
    Bool,
    /// A list of f64 per row.
    F64List,
}

impl ColumnType {
    /// The type's name in docs/dataset.md and in errors (Parquet's logical type).
    pub fn parquet_name(self) -> &'static str {
        match self {
            ColumnType::Str => "string",
            ColumnType::I64 => "int64",
            ColumnType::F64 => "float64",
            ColumnType::Bool => "bool",
            ColumnType::F64List => "list<float64>",
        }
    }
}

/// One column of a stage table: name, type, unit and meaning.
#[derive(Clone, Debug)]
pub struct ColumnSpec {
    /// The column's name.
    pub name: &'static str,
    /// Its type.
    pub dtype: ColumnType,
    /// Unit ("m", "deg", "s", "" for none).
    pub unit: &'static str,
    /// What it holds, for docs/dataset.md.
    pub doc: &'static str,
}

impl ColumnSpec {
    /// A column of this name, type, unit and meaning.
    pub const fn new(
        name: &'static str,
        dtype: ColumnType,
        unit: &'static str,
        doc: &'static str,
    ) -> Self {
        Self {
            name,
            dtype,
            unit,
            doc,
        }
    }
}

/// A value in a row. `Null` stands for a missing value in any column type.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Value {
    /// A boolean cell.
    Bool(bool),
    /// An integer cell.
    I64(i64),
    /// A float cell.
    F64(f64),
    /// A text cell.
    Str(String),
    /// A list-of-floats cell.
    F64List(Vec<f64>),
    /// A missing value.
    Null,
}

/// One row of a stage table: column name to value.
pub type Row = BTreeMap<String, Value>;

/// Why a table could not be built, written or read.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// A row's value is not of its column's declared type.
    #[error("column `{column}`: expected {expected}, got {got:?}")]
    Type {
        /// The column.
        column: String,
        /// Its declared type.
        expected: &'static str,
        /// The value the row has.
        got: Value,
    },
    /// A row has a column the table does not declare.
    #[error("row has column `{0}` that the table does not declare")]
    Undeclared(String),
    /// polars failed on a frame in memory.
    #[error(transparent)]
    Polars(#[from] PolarsError),
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The IO error.
        source: std::io::Error,
    },
    /// The file is not a readable Parquet file.
    #[error("{path}: not a readable Parquet file (damaged or cut off; remove it, and the run that made it makes it again): {source}")]
    Decode {
        /// The file.
        path: String,
        /// polars' error.
        source: PolarsError,
    },
}

/// Builds a DataFrame with exactly the declared columns, in their order. Missing values are null.
pub fn rows_to_dataframe(columns: &[ColumnSpec], rows: &[Row]) -> Result<DataFrame, TableError> {
    for row in rows {
        if let Some(k) = row
            .keys()
            .find(|k| !columns.iter().any(|c| c.name == k.as_str()))
        {
            return Err(TableError::Undeclared(k.clone()));
        }
    }
    let mut cols = Vec::with_capacity(columns.len());
    let type_err = |c: &ColumnSpec, v: &Value| TableError::Type {
        column: c.name.to_string(),
        expected: c.dtype.parquet_name(),
        got: v.clone(),
    };
    for c in columns {
        let values = rows.iter().map(|r| r.get(c.name).unwrap_or(&Value::Null));
        let name = PlSmallStr::from_static(c.name);
        let col = match c.dtype {
            ColumnType::Str => {
                let v: Result<Vec<Option<&str>>, _> = values
                    .map(|v| match v {
                        Value::Str(s) => Ok(Some(s.as_str())),
                        Value::Null => Ok(None),
                        o => Err(type_err(c, o)),
                    })
                    .collect();
                Column::new(name, v?)
            }
            ColumnType::I64 => {
                let v: Result<Vec<Option<i64>>, _> = values
                    .map(|v| match v {
                        Value::I64(x) => Ok(Some(*x)),
                        Value::Null => Ok(None),
                        o => Err(type_err(c, o)),
                    })
                    .collect();
                Column::new(name, v?)
            }
            ColumnType::F64 => {
                let v: Result<Vec<Option<f64>>, _> = values
                    .map(|v| match v {
                        Value::F64(x) => Ok(Some(*x)),
                        Value::I64(x) => Ok(Some(*x as f64)),
                        Value::Null => Ok(None),
                        o => Err(type_err(c, o)),
                    })
                    .collect();
                Column::new(name, v?)
            }
            ColumnType::Bool => {
                let v: Result<Vec<Option<bool>>, _> = values
                    .map(|v| match v {
                        Value::Bool(x) => Ok(Some(*x)),
                        Value::Null => Ok(None),
                        o => Err(type_err(c, o)),
                    })
                    .collect();
                Column::new(name, v?)
            }
            ColumnType::F64List => {
                let mut series = Vec::with_capacity(rows.len());
                for v in values {
                    series.push(match v {
                        Value::F64List(x) => Some(Series::new(PlSmallStr::EMPTY, x.as_slice())),
                        Value::Null => None,
                        o => return Err(type_err(c, o)),
                    });
                }
                let mut s: Series = series.into_iter().collect::<ListChunked>().into_series();
                if s.dtype() != &DataType::List(Box::new(DataType::Float64)) {
                    s = s.cast(&DataType::List(Box::new(DataType::Float64)))?;
                }
                s.rename(name);
                s.into_column()
            }
        };
        cols.push(col);
    }
    Ok(DataFrame::new(rows.len(), cols)?)
}

/// Serialises a DataFrame to Parquet bytes (zstd).
pub fn dataframe_to_parquet(df: &mut DataFrame) -> Result<Vec<u8>, TableError> {
    let mut buf = Cursor::new(Vec::new());
    ParquetWriter::new(&mut buf).finish(df)?;
    Ok(buf.into_inner())
}

/// Reads a Parquet file into a DataFrame.
pub fn read_parquet(path: &Path) -> Result<DataFrame, TableError> {
    let file = std::fs::File::open(path).map_err(|source| TableError::Io {
        path: path.display().to_string(),
        source,
    })?;
    ParquetReader::new(file)
        .finish()
        .map_err(|source| TableError::Decode {
            path: path.display().to_string(),
            source,
        })
}

/// A stage table as one dataset: `<dir>/<name>.parquet` together with the partitions that
/// sharded runs write beside it (`<dir>/shards/<name>.shard-K-of-N.parquet`), a partition's row
/// standing for the same sample's row in the whole table. `None` when there is neither.
pub fn read_stage_table(path: &Path) -> Result<Option<DataFrame>, TableError> {
    let (Some(dir), Some(stem)) = (
        path.parent(),
        path.file_name()
            .and_then(|f| f.to_str())
            .and_then(|f| f.strip_suffix(".parquet")),
    ) else {
        return path.exists().then(|| read_parquet(path)).transpose();
    };
    let prefix = format!("{stem}.shard-");
    let mut parts: Vec<std::path::PathBuf> = std::fs::read_dir(dir.join("shards"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name()
                .and_then(|f| f.to_str())
                .is_some_and(|f| f.starts_with(&prefix) && f.ends_with(".parquet"))
        })
        .collect();
    parts.sort();
    let mut out: Option<DataFrame> = None;
    for p in &parts {
        let df = read_parquet(p)?;
        match out.as_mut() {
            None => out = Some(df),
            Some(o) => {
                o.vstack_mut(&df)?;
            }
        }
    }
    if path.exists() {
        let whole = read_parquet(path)?;
        out = Some(match out {
            None => whole,
            Some(parts_df) => {
                let newer: std::collections::HashSet<String> = str_column(&parts_df, "sample_id")?
                    .into_iter()
                    .flatten()
                    .collect();
                let keep: BooleanChunked = str_column(&whole, "sample_id")?
                    .iter()
                    .map(|id| Some(id.as_ref().is_none_or(|i| !newer.contains(i))))
                    .collect();
                let mut rest = whole.filter(&keep)?;
                rest.vstack_mut(&parts_df)?;
                rest
            }
        });
    }
    Ok(out)
}

/// A boolean column of a DataFrame (None for null).
pub fn bool_column(df: &DataFrame, name: &str) -> Result<Vec<Option<bool>>, TableError> {
    let c = df.column(name)?.bool()?;
    Ok((0..c.len()).map(|i| c.get(i)).collect())
}

/// A string column as owned strings (null as None).
pub fn str_column(df: &DataFrame, name: &str) -> Result<Vec<Option<String>>, TableError> {
    let c = df.column(name)?.str()?;
    Ok((0..c.len()).map(|i| c.get(i).map(str::to_string)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    const COLS: &[ColumnSpec] = &[
        ColumnSpec::new("id", ColumnType::Str, "", "id"),
        ColumnSpec::new("n", ColumnType::I64, "", "n"),
        ColumnSpec::new("x", ColumnType::F64, "m", "x"),
        ColumnSpec::new("ok", ColumnType::Bool, "", "ok"),
        ColumnSpec::new("w", ColumnType::F64List, "", "w"),
    ];

    #[test]
    fn rows_round_trip_through_parquet() {
        let mut rows = Vec::new();
        for i in 0..3 {
            let mut r = Row::new();
            r.insert("id".into(), Value::Str(format!("s{i}")));
            r.insert("n".into(), Value::I64(i));
            r.insert(
                "x".into(),
                if i == 1 {
                    Value::Null
                } else {
                    Value::F64(i as f64 * 0.5)
                },
            );
            r.insert("ok".into(), Value::Bool(i % 2 == 0));
            r.insert("w".into(), Value::F64List(vec![i as f64; i as usize + 1]));
            rows.push(r);
        }
        let mut df = rows_to_dataframe(COLS, &rows).unwrap();
        let bytes = dataframe_to_parquet(&mut df).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        std::fs::write(&p, bytes).unwrap();
        let back = read_parquet(&p).unwrap();
        assert_eq!(back.height(), 3);
        assert_eq!(back.column("x").unwrap().null_count(), 1);
        let w = back
            .column("w")
            .unwrap()
            .list()
            .unwrap()
            .get_as_series(2)
            .unwrap();
        assert_eq!(w.len(), 3);
        assert!(back.equals_missing(&df));
    }

    #[test]
    fn wrong_types_and_undeclared_columns_are_errors() {
        let mut r = Row::new();
        r.insert("n".into(), Value::Str("x".into()));
        assert!(matches!(
            rows_to_dataframe(COLS, &[r]),
            Err(TableError::Type { .. })
        ));
        let mut r = Row::new();
        r.insert("zzz".into(), Value::I64(1));
        assert!(matches!(
            rows_to_dataframe(COLS, &[r]),
            Err(TableError::Undeclared(_))
        ));
    }
}
