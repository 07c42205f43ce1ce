//! The result table of a study: columns in the order of `flexair.study.run` (`case_id`, the
//! cases' keys in order of first appearance, the result columns in order of first appearance,
//! `error_type`, `error`), column types as pandas infers them from the Python route's rows, and
//! the two file formats: JSON Lines and Parquet (the `parquet` crate without arrow). Files are
//! written whole under a temporary name and renamed.

use super::spec::Cell;
use super::tasks::{Outcome, Row};
use flexair_core::Error;
use std::collections::HashMap;
use std::path::Path;

/// A table: column names and rows of cells (one per column).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows, each with one cell per column.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// The cells of column `name` (None when there is no such column).
    pub fn column(&self, name: &str) -> Option<Vec<&Cell>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| &r[i]).collect())
    }
}

/// The table of `cases` (their own columns) with the outcomes run (`results[i]`) and the rows
/// kept from an earlier output (`previous`, by case index); cases with neither are left out.
pub fn build(cases: &[Row], results: &[Option<Outcome>], previous: &HashMap<usize, Row>) -> Table {
    let mut in_cols: Vec<String> = Vec::new();
    for c in cases {
        for (k, _) in c {
            if !in_cols.contains(k) {
                in_cols.push(k.clone());
            }
        }
    }
    let fixed = |k: &str| matches!(k, "case_id" | "error_type" | "error");
    let mut res_cols: Vec<String> = Vec::new();
    let mut rows: Vec<Row> = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let row: Row = if let Some(Some(o)) = results.get(i) {
            let mut r: Row = vec![("case_id".into(), Cell::Int(i as i64))];
            r.extend(case.iter().cloned());
            for (k, v) in &o.columns {
                match r.iter_mut().find(|(n, _)| n == k) {
                    Some(slot) => slot.1 = v.clone(),
                    None => r.push((k.clone(), v.clone())),
                }
            }
            let (t, m) = match &o.error {
                Some((t, m)) => (Cell::Str(t.clone()), Cell::Str(m.clone())),
                None => (Cell::Null, Cell::Null),
            };
            r.push(("error_type".into(), t));
            r.push(("error".into(), m));
            r
        } else if let Some(p) = previous.get(&i) {
            p.clone()
        } else {
            continue;
        };
        for (k, _) in &row {
            if !res_cols.contains(k) && !in_cols.contains(k) && !fixed(k) {
                res_cols.push(k.clone());
            }
        }
        rows.push(row);
    }
    let mut columns = vec!["case_id".to_string()];
    columns.extend(in_cols);
    columns.extend(res_cols);
    columns.push("error_type".into());
    columns.push("error".into());
    let rows = rows
        .into_iter()
        .map(|r| {
            columns
                .iter()
                .map(|c| {
                    r.iter()
                        .find(|(k, _)| k == c)
                        .map_or(Cell::Null, |(_, v)| match v {
                            Cell::Float(x) if x.is_nan() => Cell::Null,
                            v => v.clone(),
                        })
                })
                .collect()
        })
        .collect();
    Table { columns, rows }
}

/// The type pandas gives a column of these cells (`DataFrame.from_records`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Every cell missing (pandas: object of None; Parquet: the null type).
    Null,
    /// Booleans, possibly missing.
    Bool,
    /// Integers, none missing (int64).
    Int,
    /// Numbers, possibly missing (float64; integers become floats).
    Float,
    /// Strings, possibly missing.
    Str,
    /// Anything else (object): written as is in JSON, as JSON text in Parquet.
    Mixed,
}

/// The kind of a column.
pub fn kind<'a>(cells: impl IntoIterator<Item = &'a Cell>) -> Kind {
    let (mut null, mut b, mut i, mut f, mut s, mut other) =
        (false, false, false, false, false, false);
    for c in cells {
        match c {
            Cell::Null => null = true,
            Cell::Bool(_) => b = true,
            Cell::Int(_) => i = true,
            Cell::Float(x) if x.is_nan() => null = true,
            Cell::Float(_) => f = true,
            Cell::Str(_) => s = true,
            Cell::List(_) => other = true,
        }
    }
    match (b, i || f, s, other) {
        (false, false, false, false) => Kind::Null,
        (true, false, false, false) => Kind::Bool,
        (false, true, false, false) if i && !f && !null => Kind::Int,
        (false, true, false, false) => Kind::Float,
        (false, false, true, false) => Kind::Str,
        _ => Kind::Mixed,
    }
}

fn json_of(c: &Cell, k: Kind) -> serde_json::Value {
    use serde_json::Value;
    match (c, k) {
        (Cell::Null, _) => Value::Null,
        (Cell::Int(i), Kind::Float) => serde_json::json!(*i as f64),
        (Cell::Int(i), _) => serde_json::json!(i),
        (Cell::Float(x), _) => serde_json::Number::from_f64(*x).map_or(Value::Null, Value::Number),
        (Cell::Bool(b), _) => Value::Bool(*b),
        (Cell::Str(s), _) => Value::String(s.clone()),
        (Cell::List(v), _) => Value::Array(v.iter().map(|x| json_of(x, Kind::Mixed)).collect()),
    }
}

/// The table as JSON Lines: one object a line, keys in column order, NaN as null.
pub fn to_jsonl(t: &Table) -> String {
    let kinds: Vec<Kind> = (0..t.columns.len())
        .map(|j| kind(t.rows.iter().map(|r| &r[j])))
        .collect();
    let mut out = String::new();
    for r in &t.rows {
        out.push('{');
        for (j, c) in r.iter().enumerate() {
            if j > 0 {
                out.push_str(", ");
            }
            out.push_str(&serde_json::Value::String(t.columns[j].clone()).to_string());
            out.push_str(": ");
            out.push_str(&json_of(c, kinds[j]).to_string());
        }
        out.push_str("}\n");
    }
    out
}

fn pq_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.display().to_string(),
        source: std::io::Error::other(format!("Parquet: {e}")),
    }
}

/// The table as a Parquet file (one row group, uncompressed, every column optional).
pub fn to_parquet(t: &Table, path: &Path) -> Result<Vec<u8>, Error> {
    use parquet::basic::{LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{
        BoolType, ByteArray, ByteArrayType, DoubleType, Int32Type, Int64Type,
    };
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;
    use std::sync::Arc;
    let e = |x: parquet::errors::ParquetError| pq_err(path, x);
    let kinds: Vec<Kind> = (0..t.columns.len())
        .map(|j| kind(t.rows.iter().map(|r| &r[j])))
        .collect();
    let mut fields = Vec::new();
    for (name, k) in t.columns.iter().zip(&kinds) {
        let (phys, logical) = match k {
            Kind::Null => (Physical::INT32, Some(LogicalType::Unknown)),
            Kind::Bool => (Physical::BOOLEAN, None),
            Kind::Int => (Physical::INT64, None),
            Kind::Float => (Physical::DOUBLE, None),
            Kind::Str | Kind::Mixed => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
        };
        fields.push(Arc::new(
            Type::primitive_type_builder(name, phys)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(logical)
                .build()
                .map_err(e)?,
        ));
    }
    let schema = Arc::new(
        Type::group_type_builder("schema")
            .with_fields(fields)
            .build()
            .map_err(e)?,
    );
    let mut buf = Vec::new();
    {
        let props = Arc::new(WriterProperties::builder().build());
        let mut w = SerializedFileWriter::new(&mut buf, schema, props).map_err(e)?;
        let mut rg = w.next_row_group().map_err(e)?;
        let mut j = 0;
        while let Some(mut col) = rg.next_column().map_err(e)? {
            let cells: Vec<&Cell> = t.rows.iter().map(|r| &r[j]).collect();
            let def: Vec<i16> = cells
                .iter()
                .map(|c| i16::from(!matches!(c, Cell::Null)))
                .collect();
            match kinds[j] {
                Kind::Null => {
                    col.typed::<Int32Type>()
                        .write_batch(&[], Some(&def), None)
                        .map_err(e)?;
                }
                Kind::Bool => {
                    let v: Vec<bool> = cells
                        .iter()
                        .filter_map(|c| match c {
                            Cell::Bool(b) => Some(*b),
                            _ => None,
                        })
                        .collect();
                    col.typed::<BoolType>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(e)?;
                }
                Kind::Int => {
                    let v: Vec<i64> = cells
                        .iter()
                        .filter_map(|c| match c {
                            Cell::Int(i) => Some(*i),
                            _ => None,
                        })
                        .collect();
                    col.typed::<Int64Type>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(e)?;
                }
                Kind::Float => {
                    let v: Vec<f64> = cells.iter().filter_map(|c| c.as_f64()).collect();
                    col.typed::<DoubleType>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(e)?;
                }
                Kind::Str | Kind::Mixed => {
                    let v: Vec<ByteArray> = cells
                        .iter()
                        .filter(|c| !matches!(c, Cell::Null))
                        .map(|c| match c {
                            Cell::Str(s) => ByteArray::from(s.as_str()),
                            c => ByteArray::from(json_of(c, Kind::Mixed).to_string().as_str()),
                        })
                        .collect();
                    col.typed::<ByteArrayType>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(e)?;
                }
            }
            col.close().map_err(e)?;
            j += 1;
        }
        rg.close().map_err(e)?;
        w.close().map_err(e)?;
    }
    Ok(buf)
}

/// Write the table to `path` (`.parquet` or `.jsonl`), whole or not at all.
pub fn write(t: &Table, path: &Path) -> Result<(), Error> {
    let bytes = if is_parquet(path) {
        to_parquet(t, path)?
    } else {
        to_jsonl(t).into_bytes()
    };
    flexair_core::run::write_atomic(path, &bytes)
}

/// Whether `path` names a Parquet file (else JSON Lines).
pub fn is_parquet(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
}

/// A JSON object with its keys in file order.
struct Ordered(Row);

impl<'de> serde::Deserialize<'de> for Ordered {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Ordered;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a JSON object")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Ordered, A::Error> {
                let mut row = Row::new();
                while let Some((k, v)) = m.next_entry::<String, serde_json::Value>()? {
                    row.push((k, cell_of_json(&v)));
                }
                Ok(Ordered(row))
            }
        }
        d.deserialize_map(V)
    }
}

fn cell_of_json(v: &serde_json::Value) -> Cell {
    use serde_json::Value;
    match v {
        Value::Null => Cell::Null,
        Value::Bool(b) => Cell::Bool(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => Cell::Int(i),
            None => Cell::float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => Cell::Str(s.clone()),
        Value::Array(a) => Cell::List(a.iter().map(cell_of_json).collect()),
        Value::Object(_) => Cell::Str(v.to_string()),
    }
}

/// The rows of a table written by a study (`.jsonl` or `.parquet`), keys in column order.
pub fn read(path: &Path) -> Result<Vec<Row>, Error> {
    let shown = path.display().to_string();
    let io = |source| Error::Io {
        path: shown.clone(),
        source,
    };
    if is_parquet(path) {
        use parquet::file::reader::FileReader as _;
        use parquet::file::serialized_reader::SerializedFileReader;
        use parquet::record::Field;
        let e = |x: parquet::errors::ParquetError| pq_err(path, x);
        let file = std::fs::File::open(path).map_err(io)?;
        let reader = SerializedFileReader::new(file).map_err(e)?;
        let mut rows = Vec::new();
        for r in reader.get_row_iter(None).map_err(e)? {
            let r = r.map_err(e)?;
            let row = r
                .get_column_iter()
                .map(|(k, f)| {
                    let c = match f {
                        Field::Bool(b) => Cell::Bool(*b),
                        Field::Int(i) => Cell::Int(i64::from(*i)),
                        Field::Long(i) => Cell::Int(*i),
                        Field::Double(x) => Cell::float(*x),
                        Field::Float(x) => Cell::float(f64::from(*x)),
                        Field::Str(s) => Cell::Str(s.clone()),
                        _ => Cell::Null,
                    };
                    (k.clone(), c)
                })
                .collect();
            rows.push(row);
        }
        Ok(rows)
    } else {
        let bytes = std::fs::read(path).map_err(io)?;
        let text = flexair_core::spec::load::decode_utf8(&shown, &bytes)?;
        let mut rows = Vec::new();
        for (n, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let Ordered(row) = serde_json::from_str(line).map_err(|x| {
                Error::invalid(
                    format!("{shown}:{}", n + 1),
                    format!("not a row of a study table ({x})"),
                )
            })?;
            rows.push(row);
        }
        Ok(rows)
    }
}

/// Whether two cells hold the same value (numbers compared as numbers, as Python's `==`).
pub fn same(a: &Cell, b: &Cell) -> bool {
    match (a.as_f64(), b.as_f64()) {
        (Some(x), Some(y)) => x == y || (x.is_nan() && y.is_nan()),
        _ => a == b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_follow_pandas() {
        assert_eq!(kind(&[Cell::Int(1), Cell::Int(2)]), Kind::Int);
        assert_eq!(kind(&[Cell::Int(1), Cell::Null]), Kind::Float);
        assert_eq!(kind(&[Cell::Int(1), Cell::Float(2.5)]), Kind::Float);
        assert_eq!(kind(&[Cell::Bool(true), Cell::Null]), Kind::Bool);
        assert_eq!(kind(&[Cell::Null, Cell::Null]), Kind::Null);
        assert_eq!(kind(&[Cell::Str("a".into()), Cell::Null]), Kind::Str);
        assert_eq!(kind(&[Cell::Str("a".into()), Cell::Int(1)]), Kind::Mixed);
    }

    #[test]
    fn jsonl_and_parquet_round_trip() {
        let t = Table {
            columns: vec![
                "case_id".into(),
                "a.b".into(),
                "ok".into(),
                "n".into(),
                "none".into(),
                "error".into(),
            ],
            rows: vec![
                vec![
                    Cell::Int(0),
                    Cell::Float(1.5),
                    Cell::Bool(true),
                    Cell::Int(3),
                    Cell::Null,
                    Cell::Null,
                ],
                vec![
                    Cell::Int(1),
                    Cell::Int(2),
                    Cell::Null,
                    Cell::Int(4),
                    Cell::Null,
                    Cell::Str("x \"y\"".into()),
                ],
            ],
        };
        let text = to_jsonl(&t);
        assert_eq!(
            text.lines().nth(1).unwrap(),
            r#"{"case_id": 1, "a.b": 2.0, "ok": null, "n": 4, "none": null, "error": "x \"y\""}"#
        );
        let dir = std::env::temp_dir().join(format!("flexair-study-table-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for name in ["t.jsonl", "t.parquet"] {
            let p = dir.join(name);
            write(&t, &p).unwrap();
            let rows = read(&p).unwrap();
            assert_eq!(rows.len(), 2);
            let keys: Vec<&str> = rows[1].iter().map(|(k, _)| k.as_str()).collect();
            assert_eq!(keys, ["case_id", "a.b", "ok", "n", "none", "error"]);
            assert!(same(&rows[1][1].1, &Cell::Float(2.0)));
            assert_eq!(rows[0][2].1, Cell::Bool(true));
            assert_eq!(rows[1][5].1, Cell::Str("x \"y\"".into()));
            assert_eq!(rows[0][4].1, Cell::Null);
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
