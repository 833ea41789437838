//! Geomview OFF reader (ASCII).
//!
//! Accepts the header `OFF` and its variants with per-vertex extras (`COFF`,
//! `NOFF`, `CNOFF`, `STOFF`, …: only the first three numbers of a vertex line
//! are used), counts on the header line or the next, `#` comments and blank
//! lines, polygons fan-triangulated (v0, vi, vi+1), per-face colours after the
//! indices ignored. Indices are 0-based as in the file. Not supported:
//! `OFF BINARY`, 4-D (`4OFF`) and n-D (`nOFF`) files. One vertex / face per line.

use std::path::Path;

use dynmesh_mesh::TriMesh;

use crate::error::{Location, ReadError, build_mesh};
use crate::text::{Lines, fan, parse_f64, show, skip_token, skip_ws};

/// Reads an OFF file.
pub fn read_off(path: &Path) -> Result<TriMesh, ReadError> {
    let bytes = crate::read_file(path)?;
    read_off_bytes(&bytes, path)
}

/// Content lines: comments stripped, blank lines skipped.
struct ContentLines<'a> {
    lines: Lines<'a>,
}

impl<'a> ContentLines<'a> {
    fn next_line(&mut self) -> Option<(usize, &'a [u8])> {
        for (no, line) in self.lines.by_ref() {
            let line = match memchr::memchr(b'#', line) {
                Some(k) => line.get(..k).unwrap_or_default(),
                None => line,
            };
            if skip_ws(line, 0) < line.len() {
                return Some((no, line));
            }
        }
        None
    }
}

/// Whitespace tokens of one line.
fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut i = 0usize;
    std::iter::from_fn(move || {
        let s = skip_ws(line, i);
        if s >= line.len() {
            return None;
        }
        let e = skip_token(line, s);
        i = e;
        line.get(s..e)
    })
}

fn parse_count(tok: &[u8], what: &str, path: &Path, line: usize) -> Result<u64, ReadError> {
    std::str::from_utf8(tok)
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
        .ok_or_else(|| ReadError::line(path, line, format!("cannot parse {what} '{}' as a non-negative integer", show(tok))))
}

/// Parses OFF content; `path` is only used in error messages.
pub fn read_off_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    let mut cl = ContentLines { lines: Lines::new(bytes) };
    let Some((hline, header)) = cl.next_line() else {
        return Err(ReadError::line(path, 1, "the file is empty"));
    };
    let mut htoks = tokens(header);
    let magic = htoks.next().unwrap_or_default();
    let ok_magic = magic.ends_with(b"OFF")
        && magic[..magic.len() - 3].iter().all(|c| matches!(c, b'S' | b'T' | b'C' | b'N'));
    if !ok_magic {
        let msg = if magic.ends_with(b"OFF") {
            format!("unsupported OFF variant '{}' (only 3-D OFF/COFF/NOFF/STOFF are supported)", show(magic))
        } else {
            format!("not an OFF file: expected the header 'OFF', found '{}'", show(magic))
        };
        return Err(ReadError::line(path, hline, msg));
    }
    let mut counts: Vec<(&[u8], usize)> = htoks.map(|t| (t, hline)).collect();
    if counts.first().is_some_and(|(t, _)| t.eq_ignore_ascii_case(b"BINARY")) {
        return Err(ReadError::line(path, hline, "binary OFF is not supported"));
    }
    if counts.is_empty() {
        let Some((cline, c)) = cl.next_line() else {
            return Err(ReadError::line(path, hline, "missing vertex/face counts after the OFF header"));
        };
        counts = tokens(c).map(|t| (t, cline)).collect();
    }
    let count_line = counts.first().map_or(hline, |&(_, l)| l);
    if counts.len() < 2 {
        return Err(ReadError::line(path, count_line, "expected counts 'n_vertices n_faces n_edges'"));
    }
    let nv = parse_count(counts[0].0, "vertex count", path, count_line)?;
    let nf = parse_count(counts[1].0, "face count", path, count_line)?;
    if nv > u64::from(u32::MAX) {
        return Err(ReadError::line(path, count_line, format!("vertex count {nv} is too large")));
    }
    // Every vertex/face needs at least a few bytes: cap allocations by the file size.
    let cap = bytes.len() / 4 + 1;
    let mut vertices: Vec<[f64; 3]> = Vec::with_capacity((nv as usize).min(cap));
    let mut faces: Vec<[u32; 3]> = Vec::with_capacity((nf as usize).min(cap));
    for k in 0..nv {
        let Some((no, line)) = cl.next_line() else {
            return Err(ReadError::line(
                path,
                cl.lines.line_number().max(1),
                format!("unexpected end of file: the header announces {nv} vertices, found {k}"),
            ));
        };
        let mut xyz = [0.0; 3];
        let mut t = tokens(line);
        for (c, slot) in xyz.iter_mut().enumerate() {
            let Some(tok) = t.next() else {
                return Err(ReadError::line(path, no, format!("vertex has {c} coordinate(s), expected 3")));
            };
            let v = parse_f64(tok).ok_or_else(|| {
                ReadError::line(path, no, format!("cannot parse vertex coordinate '{}' as a number", show(tok)))
            })?;
            if !v.is_finite() {
                return Err(ReadError::line(path, no, format!("vertex coordinate '{}' is not finite", show(tok))));
            }
            *slot = v;
        }
        vertices.push(xyz);
    }
    let mut poly: Vec<u32> = Vec::new();
    for k in 0..nf {
        let Some((no, line)) = cl.next_line() else {
            return Err(ReadError::line(
                path,
                cl.lines.line_number().max(1),
                format!("unexpected end of file: the header announces {nf} faces, found {k}"),
            ));
        };
        let mut t = tokens(line);
        let tok = t.next().unwrap_or_default();
        let n = parse_count(tok, "face vertex count", path, no)?;
        if n < 3 {
            return Err(ReadError::line(path, no, format!("face has {n} vertices; a face needs at least 3")));
        }
        poly.clear();
        for _ in 0..n {
            let Some(tok) = t.next() else {
                return Err(ReadError::line(path, no, format!("face announces {n} vertices but lists {}", poly.len())));
            };
            let idx = parse_count(tok, "face index", path, no)?;
            if idx >= nv {
                return Err(ReadError::line(
                    path,
                    no,
                    format!("face index {idx} is out of range: the file has {nv} vertices (OFF indices are 0-based)"),
                ));
            }
            poly.push(idx as u32);
        }
        fan(&poly, &mut faces);
    }
    if faces.is_empty() {
        return Err(ReadError::line(path, count_line, format!("no faces ({nv} vertices): not a surface mesh")));
    }
    build_mesh(path, Location::Line(cl.lines.line_number().max(1)), vertices, faces)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn counts_on_the_header_line() {
        let m = read_off_bytes(b"OFF 4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n", Path::new("q.off")).unwrap();
        assert_eq!(m.faces(), &[[0, 1, 2], [0, 2, 3]]);
    }
}
