//! `metrics.csv`: one row of observables per saved frame, appended as the
//! simulation runs.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use dynmesh_report::Column;
use dynmesh_report::csv::format_value;

use crate::TrajectoryError;

/// Appends rows to a metrics CSV file, one line per call, each written with
/// a single `write` so that an interrupted run keeps every completed row.
///
/// The header (the column names) is written once, when the file is created.
/// Values are written like [`dynmesh_report::csv`] writes them (which pandas
/// reads back): `Float` columns with the shortest round-trip form (`1.0`,
/// `0.1`, `1e-7`, Rust's `{:?}`), `Integer` columns without decimals, `Bool`
/// as `True`/`False`; NaN is `nan` and ±∞ `inf`/`-inf` in every kind.
/// Names holding `,`, `"` or surrounding spaces are quoted (RFC 4180).
///
/// Rows reach the operating system at once (no user-space buffer); they are
/// not `fsync`ed, so a power loss can still lose the last rows.
#[derive(Debug)]
pub struct MetricsWriter {
    path: PathBuf,
    file: File,
    columns: Vec<Column>,
    rows: usize,
}

fn float_columns(names: &[&str]) -> Vec<Column> {
    names.iter().map(|n| Column::float(*n)).collect()
}

fn needs_quotes(s: &str) -> bool {
    s.contains([',', '"']) || s.starts_with([' ', '\t']) || s.ends_with([' ', '\t'])
}

fn header_line(columns: &[Column]) -> String {
    let mut out = String::new();
    for (k, c) in columns.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        if needs_quotes(&c.name) {
            out.push('"');
            out.push_str(&c.name.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(&c.name);
        }
    }
    out.push('\n');
    out
}

fn check_columns(path: &Path, columns: &[Column]) -> Result<(), TrajectoryError> {
    if columns.is_empty() {
        return Err(TrajectoryError::invalid(path, "a metrics file needs at least one column"));
    }
    for (k, c) in columns.iter().enumerate() {
        if c.name.is_empty() || c.name.contains(['\n', '\r']) {
            return Err(TrajectoryError::invalid(path, format!("column {k}: {:?} is not a valid column name", c.name)));
        }
        if columns.get(..k).unwrap_or_default().iter().any(|d| d.name == c.name) {
            return Err(TrajectoryError::invalid(path, format!("column {:?} is given twice", c.name)));
        }
    }
    Ok(())
}

fn create_parent(path: &Path) -> Result<(), TrajectoryError> {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => {
            std::fs::create_dir_all(p).map_err(|e| TrajectoryError::io(p, "cannot create folder", e))
        }
        _ => Ok(()),
    }
}

impl MetricsWriter {
    /// Creates (or truncates) `path` with `Float` columns named `names` and
    /// writes the header.
    pub fn create(path: &Path, names: &[&str]) -> Result<Self, TrajectoryError> {
        Self::create_columns(path, float_columns(names))
    }

    /// [`MetricsWriter::create`] with explicit column kinds (e.g.
    /// `Column::integer("N_vertices")`).
    pub fn create_columns(path: &Path, columns: Vec<Column>) -> Result<Self, TrajectoryError> {
        check_columns(path, &columns)?;
        create_parent(path)?;
        let mut file = File::create(path).map_err(|e| TrajectoryError::io(path, "cannot create file", e))?;
        file.write_all(header_line(&columns).as_bytes()).map_err(|e| TrajectoryError::io(path, "cannot write file", e))?;
        Ok(MetricsWriter { path: path.to_path_buf(), file, columns, rows: 0 })
    }

    /// Opens `path` to add rows after the ones it holds (a resumed run), with
    /// `Float` columns named `names`. A missing or empty file is created with
    /// the header; an existing header must list exactly these names (the
    /// error says how they differ). An incomplete last line — a row cut off
    /// by a crash — is removed.
    pub fn append(path: &Path, names: &[&str]) -> Result<Self, TrajectoryError> {
        Self::append_columns(path, float_columns(names))
    }

    /// [`MetricsWriter::append`] with explicit column kinds.
    pub fn append_columns(path: &Path, columns: Vec<Column>) -> Result<Self, TrajectoryError> {
        check_columns(path, &columns)?;
        create_parent(path)?;
        let mut file = OpenOptions::new()
            .read(true)
            .append(true)
            .create(true)
            .open(path)
            .map_err(|e| TrajectoryError::io(path, "cannot open file", e))?;
        let mut text = String::new();
        file.read_to_string(&mut text).map_err(|e| TrajectoryError::io(path, "cannot read file", e))?;
        // Drop an incomplete last line (everything after the last newline).
        let complete = text.rfind('\n').map_or(0, |p| p + 1);
        if complete < text.len() {
            text.truncate(complete);
            file.set_len(complete as u64).map_err(|e| TrajectoryError::io(path, "cannot truncate file", e))?;
        }
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let rows = match lines.next() {
            None => {
                if !text.is_empty() {
                    file.set_len(0).map_err(|e| TrajectoryError::io(path, "cannot truncate file", e))?;
                }
                file.write_all(header_line(&columns).as_bytes())
                    .map_err(|e| TrajectoryError::io(path, "cannot write file", e))?;
                0
            }
            Some((line, header)) => {
                let found = split_record(header).map_err(|m| TrajectoryError::Metrics {
                    path: path.to_path_buf(),
                    line: line + 1,
                    message: m,
                })?;
                let expected: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
                if found != expected {
                    return Err(TrajectoryError::Metrics {
                        path: path.to_path_buf(),
                        line: line + 1,
                        message: format!("the header lists columns {found:?}, the writer was given {expected:?}"),
                    });
                }
                lines.count()
            }
        };
        Ok(MetricsWriter { path: path.to_path_buf(), file, columns, rows })
    }

    /// Appends one row (one value per column, in column order) and hands it
    /// to the operating system.
    pub fn write_row(&mut self, values: &[f64]) -> Result<(), TrajectoryError> {
        if values.len() != self.columns.len() {
            return Err(TrajectoryError::invalid(
                &self.path,
                format!("row {}: {} values for {} columns", self.rows, values.len(), self.columns.len()),
            ));
        }
        let mut line = String::with_capacity(24 * values.len());
        for (k, (v, c)) in values.iter().zip(&self.columns).enumerate() {
            if k > 0 {
                line.push(',');
            }
            line.push_str(&format_value(*v, c.kind));
        }
        line.push('\n');
        self.file.write_all(line.as_bytes()).map_err(|e| TrajectoryError::io(&self.path, "cannot write file", e))?;
        self.file.flush().map_err(|e| TrajectoryError::io(&self.path, "cannot write file", e))?;
        self.rows += 1;
        Ok(())
    }

    /// The file written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The columns, in file order.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Data rows in the file (including those found by
    /// [`MetricsWriter::append`]).
    pub fn rows(&self) -> usize {
        self.rows
    }
}

/// Splits one CSV line into fields (RFC 4180 quotes, `""` inside quotes).
fn split_record(line: &str) -> Result<Vec<String>, String> {
    let line = line.strip_suffix('\r').unwrap_or(line);
    let mut out = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        let mut field = String::new();
        if chars.peek() == Some(&'"') {
            chars.next();
            loop {
                match chars.next() {
                    None => return Err("unterminated quoted field".into()),
                    Some('"') if chars.peek() == Some(&'"') => {
                        chars.next();
                        field.push('"');
                    }
                    Some('"') => break,
                    Some(c) => field.push(c),
                }
            }
            match chars.next() {
                None => {
                    out.push(field);
                    return Ok(out);
                }
                Some(',') => out.push(field),
                Some(_) => return Err("text after the closing quote of a field".into()),
            }
        } else {
            loop {
                match chars.next() {
                    None => {
                        out.push(field);
                        return Ok(out);
                    }
                    Some(',') => break,
                    Some('"') => return Err("unexpected '\"' inside an unquoted field".into()),
                    Some(c) => field.push(c),
                }
            }
            out.push(field);
        }
    }
}

/// Parses a value as [`dynmesh_report::csv`] writes it (and pandas does):
/// numbers, `nan`/empty, `inf`/`-inf`, `True`/`False`.
fn parse_value(s: &str) -> Option<f64> {
    let t = s.trim();
    match t {
        "True" | "true" | "TRUE" => Some(1.0),
        "False" | "false" | "FALSE" => Some(0.0),
        "" | "nan" | "NaN" | "NAN" | "NA" | "null" => Some(f64::NAN),
        "inf" | "Inf" | "+inf" | "Infinity" => Some(f64::INFINITY),
        "-inf" | "-Inf" | "-Infinity" => Some(f64::NEG_INFINITY),
        _ => t.parse().ok(),
    }
}

/// Reads a metrics CSV: the column names and, per data row, one value per
/// column (`True`/`False` as 1/0, `nan` or empty as NaN). Blank lines are
/// skipped; a row with the wrong number of fields or a non-numeric value is
/// an error naming the file, the line and the column.
pub fn read_metrics(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), TrajectoryError> {
    let text = std::fs::read_to_string(path).map_err(|e| TrajectoryError::io(path, "cannot read file", e))?;
    let err = |line: usize, message: String| TrajectoryError::Metrics { path: path.to_path_buf(), line, message };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l)).filter(|(_, l)| !l.trim().is_empty());
    let Some((hline, header)) = lines.next() else {
        return Err(TrajectoryError::invalid(path, "empty file: no header line"));
    };
    let header = header.strip_prefix('\u{feff}').unwrap_or(header);
    let columns: Vec<String> = split_record(header).map_err(|m| err(hline, m))?;
    let mut rows = Vec::new();
    for (line, text) in lines {
        let fields = split_record(text).map_err(|m| err(line, m))?;
        if fields.len() != columns.len() {
            return Err(err(line, format!("{} fields, the header has {}", fields.len(), columns.len())));
        }
        let mut row = Vec::with_capacity(fields.len());
        for (s, name) in fields.iter().zip(&columns) {
            row.push(parse_value(s).ok_or_else(|| err(line, format!("column {name:?}: not a number: {s:?}")))?);
        }
        rows.push(row);
    }
    Ok((columns, rows))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn splits_quoted_records() {
        assert_eq!(split_record("a,\"b,\"\"c\"\"\",d\r").unwrap(), vec!["a", "b,\"c\"", "d"]);
        assert_eq!(split_record("x,,\"\"").unwrap(), vec!["x", "", ""]);
        assert_eq!(split_record("").unwrap(), vec![""]);
        assert!(split_record("\"open").is_err());
        assert!(split_record("\"a\"b").is_err());
    }
}
