//! CSV tables in the form pandas (and the Python toolbox) reads back.
//!
//! A table has a label column (the first column, e.g. `frame` holding the
//! frame's file name) and typed value columns. All values are `f64` in memory:
//!
//! | kind | written as | read back by pandas as |
//! |---|---|---|
//! | [`ColumnKind::Float`] | shortest round-trip form, always with a `.` or an exponent (`1.0`, `0.1`, `1e-7`) | `float64` |
//! | [`ColumnKind::Integer`] | `42` (no decimals) | `int64` (`float64` when a value is `nan`) |
//! | [`ColumnKind::Bool`] | `True` / `False` (any non-zero is `True`) | `bool` |
//!
//! NaN is written as `nan` in every kind, ±∞ as `inf`/`-inf`. Labels and
//! headers containing `,`, `"`, line breaks or surrounding spaces are quoted
//! (RFC 4180, `"` doubled).

use std::fmt::Write as _;
use std::path::Path;

use crate::{ReportError, create_parent};

/// How the values of a column are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColumnKind {
    #[default]
    Float,
    /// A count: integral values are written without decimals.
    Integer,
    /// 0 is `False`, anything else `True`.
    Bool,
}

/// A value column: its header and kind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    pub name: String,
    pub kind: ColumnKind,
}

impl Column {
    pub fn new(name: impl Into<String>, kind: ColumnKind) -> Self {
        Column {
            name: name.into(),
            kind,
        }
    }
    pub fn float(name: impl Into<String>) -> Self {
        Self::new(name, ColumnKind::Float)
    }
    pub fn integer(name: impl Into<String>) -> Self {
        Self::new(name, ColumnKind::Integer)
    }
    pub fn boolean(name: impl Into<String>) -> Self {
        Self::new(name, ColumnKind::Bool)
    }
}

/// One row: the label (first column) and one value per value column.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub label: String,
    pub values: Vec<f64>,
}

impl Row {
    pub fn new(label: impl Into<String>, values: Vec<f64>) -> Self {
        Row {
            label: label.into(),
            values,
        }
    }
}

/// A whole table: the label column's header (e.g. `frame`), the value
/// columns and the rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub label_header: String,
    pub columns: Vec<Column>,
    pub rows: Vec<Row>,
}

impl Table {
    pub fn new(label_header: impl Into<String>, columns: Vec<Column>) -> Self {
        Table {
            label_header: label_header.into(),
            columns,
            rows: Vec::new(),
        }
    }

    /// Index of the value column named `name`.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// The values of the column named `name`, one per row.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.column_index(name)?;
        Some(
            self.rows
                .iter()
                .map(|r| r.values.get(i).copied().unwrap_or(f64::NAN))
                .collect(),
        )
    }

    /// The row labels.
    pub fn labels(&self) -> Vec<String> {
        self.rows.iter().map(|r| r.label.clone()).collect()
    }

    /// Writes the table to `path` (see [`write_table`]).
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_table(path, &self.label_header, &self.columns, &self.rows)
    }

    /// The CSV text of the table. Fails when a row has the wrong number of
    /// values (the message says which).
    pub fn to_csv_string(&self) -> Result<String, String> {
        to_csv_string(&self.label_header, &self.columns, &self.rows)
    }
}

/// Writes a table to `path`, creating its parent directory. The first column
/// is `label_header` holding each row's label; every row must have one value
/// per column.
pub fn write_table(
    path: &Path,
    label_header: &str,
    columns: &[Column],
    rows: &[Row],
) -> Result<(), ReportError> {
    let text =
        to_csv_string(label_header, columns, rows).map_err(|m| ReportError::invalid(path, m))?;
    create_parent(path)?;
    std::fs::write(path, text).map_err(|e| ReportError::io(path, e))
}

fn to_csv_string(label_header: &str, columns: &[Column], rows: &[Row]) -> Result<String, String> {
    let mut out = String::new();
    push_field(&mut out, label_header);
    for c in columns {
        out.push(',');
        push_field(&mut out, &c.name);
    }
    out.push('\n');
    for (i, row) in rows.iter().enumerate() {
        if row.values.len() != columns.len() {
            return Err(format!(
                "row {i} ({:?}) has {} values for {} columns",
                row.label,
                row.values.len(),
                columns.len()
            ));
        }
        push_field(&mut out, &row.label);
        for (v, c) in row.values.iter().zip(columns) {
            out.push(',');
            out.push_str(&format_value(*v, c.kind));
        }
        out.push('\n');
    }
    Ok(out)
}

/// How one value of a column of `kind` is written.
pub fn format_value(v: f64, kind: ColumnKind) -> String {
    if v.is_nan() {
        return "nan".to_string();
    }
    match kind {
        ColumnKind::Bool => if v != 0.0 { "True" } else { "False" }.to_string(),
        ColumnKind::Integer if v.is_finite() && v.fract() == 0.0 && v.abs() < 9.0e15 => {
            format!("{}", v as i64)
        }
        _ => format_float(v),
    }
}

fn format_float(v: f64) -> String {
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    // Debug is the shortest string that round-trips and always marks the
    // value as a float ("1.0", "1e-7", "1e20").
    let mut s = String::new();
    let _ = write!(s, "{v:?}");
    s
}

fn needs_quotes(s: &str) -> bool {
    s.contains([',', '"', '\n', '\r']) || s.starts_with([' ', '\t']) || s.ends_with([' ', '\t'])
}

fn push_field(out: &mut String, s: &str) {
    if needs_quotes(s) {
        out.push('"');
        out.push_str(&s.replace('"', "\"\""));
        out.push('"');
    } else {
        out.push_str(s);
    }
}

/// Splits CSV text into records of fields (RFC 4180: quoted fields may hold
/// commas, doubled quotes and line breaks). Returns each record with the
/// 1-based line it starts on.
/// A parsed record: the line it starts on and its fields.
type Record = (usize, Vec<String>);

fn parse_records(text: &str) -> Result<Vec<Record>, (usize, String)> {
    let mut records = Vec::new();
    let mut fields: Vec<String> = Vec::new();
    let mut field = String::new();
    let mut in_quotes = false;
    let mut was_quoted = false;
    let mut line = 1usize;
    let mut record_line = 1usize;
    let mut chars = text.chars().peekable();
    let mut at_record_start = true;
    while let Some(c) = chars.next() {
        if in_quotes {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    field.push('"');
                }
                '"' => in_quotes = false,
                '\n' => {
                    line += 1;
                    field.push(c);
                }
                _ => field.push(c),
            }
            continue;
        }
        match c {
            '"' if field.is_empty() && !was_quoted => {
                in_quotes = true;
                was_quoted = true;
                at_record_start = false;
            }
            '"' => return Err((line, "unexpected '\"' inside an unquoted field".into())),
            ',' => {
                fields.push(std::mem::take(&mut field));
                was_quoted = false;
                at_record_start = false;
            }
            '\r' if chars.peek() == Some(&'\n') => {}
            '\n' => {
                if !(at_record_start && fields.is_empty() && field.is_empty()) {
                    fields.push(std::mem::take(&mut field));
                    records.push((record_line, std::mem::take(&mut fields)));
                }
                was_quoted = false;
                at_record_start = true;
                line += 1;
                record_line = line;
            }
            _ => {
                if was_quoted {
                    return Err((line, "text after the closing quote of a field".into()));
                }
                field.push(c);
                at_record_start = false;
            }
        }
    }
    if in_quotes {
        return Err((record_line, "unterminated quoted field".into()));
    }
    if !at_record_start {
        fields.push(field);
        records.push((record_line, fields));
    }
    Ok(records)
}

fn parse_value(s: &str) -> Option<(f64, ColumnKind)> {
    let t = s.trim();
    match t {
        "True" | "true" | "TRUE" => return Some((1.0, ColumnKind::Bool)),
        "False" | "false" | "FALSE" => return Some((0.0, ColumnKind::Bool)),
        "" | "nan" | "NaN" | "NAN" | "NA" | "null" => return Some((f64::NAN, ColumnKind::Float)),
        _ => {}
    }
    if let Ok(i) = t.parse::<i64>() {
        return Some((i as f64, ColumnKind::Integer));
    }
    let v = match t {
        "inf" | "Inf" | "+inf" | "Infinity" => f64::INFINITY,
        "-inf" | "-Inf" | "-Infinity" => f64::NEG_INFINITY,
        _ => t.parse::<f64>().ok()?,
    };
    Some((v, ColumnKind::Float))
}

/// Reads a table written by [`write_table`] (or any simple CSV with a label
/// column and numeric/boolean value columns). Column kinds are inferred: a
/// column of only `True`/`False` (or `nan`) is `Bool`, one of only integers
/// (or `nan`) is `Integer`, anything else `Float`.
pub fn read_table(path: &Path) -> Result<Table, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
    let parse_err = |line: usize, message: String| ReportError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    let records = parse_records(&text).map_err(|(l, m)| parse_err(l, m))?;
    let mut it = records.into_iter();
    let Some((_, header)) = it.next() else {
        return Err(ReportError::invalid(path, "empty file: no header line"));
    };
    let mut header = header.into_iter();
    let label_header = header.next().unwrap_or_default();
    let names: Vec<String> = header.collect();
    // Per column: saw a bool, an integer, a float.
    let mut seen = vec![(false, false, false); names.len()];
    let mut rows = Vec::new();
    for (line, rec) in it {
        if rec.len() != names.len() + 1 {
            return Err(parse_err(
                line,
                format!("{} fields, the header has {}", rec.len(), names.len() + 1),
            ));
        }
        let mut rec = rec.into_iter();
        let label = rec.next().unwrap_or_default();
        let mut values = Vec::with_capacity(names.len());
        for (j, s) in rec.enumerate() {
            let (v, kind) = parse_value(&s).ok_or_else(|| {
                parse_err(line, format!("column {:?}: not a number: {s:?}", names[j]))
            })?;
            if !v.is_nan() {
                match kind {
                    ColumnKind::Bool => seen[j].0 = true,
                    ColumnKind::Integer => seen[j].1 = true,
                    ColumnKind::Float => seen[j].2 = true,
                }
            }
            values.push(v);
        }
        rows.push(Row { label, values });
    }
    let columns = names
        .into_iter()
        .zip(seen)
        .map(|(name, (b, i, f))| {
            let kind = if b && !i && !f {
                ColumnKind::Bool
            } else if i && !f && !b {
                ColumnKind::Integer
            } else {
                ColumnKind::Float
            };
            Column { name, kind }
        })
        .collect();
    Ok(Table {
        label_header,
        columns,
        rows,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn formats_values() {
        assert_eq!(format_value(f64::NAN, ColumnKind::Float), "nan");
        assert_eq!(format_value(f64::NAN, ColumnKind::Integer), "nan");
        assert_eq!(format_value(f64::NAN, ColumnKind::Bool), "nan");
        assert_eq!(format_value(1.0, ColumnKind::Float), "1.0");
        assert_eq!(format_value(0.1, ColumnKind::Float), "0.1");
        assert_eq!(format_value(1e-7, ColumnKind::Float), "1e-7");
        assert_eq!(format_value(f64::INFINITY, ColumnKind::Float), "inf");
        assert_eq!(format_value(3000.0, ColumnKind::Integer), "3000");
        assert_eq!(format_value(-2.0, ColumnKind::Integer), "-2");
        assert_eq!(format_value(2.5, ColumnKind::Integer), "2.5");
        assert_eq!(format_value(1.0, ColumnKind::Bool), "True");
        assert_eq!(format_value(0.0, ColumnKind::Bool), "False");
    }

    #[test]
    fn quotes_fields() {
        let mut s = String::new();
        push_field(&mut s, "a,b \"c\"");
        assert_eq!(s, "\"a,b \"\"c\"\"\"");
    }

    #[test]
    fn parses_quoted_records() {
        let recs = parse_records("a,\"b,\"\"x\"\"\"\r\n\"multi\nline\",2\n").unwrap();
        assert_eq!(recs.len(), 2);
        assert_eq!(recs[0].1, vec!["a", "b,\"x\""]);
        assert_eq!(recs[1].0, 2);
        assert_eq!(recs[1].1, vec!["multi\nline", "2"]);
        assert!(parse_records("\"open").is_err());
    }
}
