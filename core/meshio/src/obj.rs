//! Wavefront OBJ reader and writer.
//!
//! Conventions: OBJ indices are 1-based (negative = relative to the last
//! vertex defined so far); [`TriMesh`] indices are 0-based. Polygons are
//! fan-triangulated as (v0, vi, vi+1), keeping the file's orientation.
//! Coordinates are in the file's units. `vt`, `vn`, `vp`, groups, objects,
//! materials, smoothing groups, lines, points and unknown statements are
//! tolerated and ignored; texture/normal indices in `f a/b/c` are ignored.
//! Nothing is welded, deduplicated or reoriented.

use std::io::Write;
use std::path::Path;

use dynmesh_mesh::TriMesh;

use crate::error::{Location, ReadError, WriteError, build_mesh};
use crate::text::{is_ws, show, skip_token, skip_ws};

/// Reads an OBJ file.
pub fn read_obj(path: &Path) -> Result<TriMesh, ReadError> {
    let bytes = crate::read_file(path)?;
    read_obj_bytes(&bytes, path)
}

#[inline]
fn end_of_field(c: Option<&u8>) -> bool {
    match c {
        None => true,
        Some(&c) => is_ws(c) || c == b'#',
    }
}

/// Parses OBJ content; `path` is only used in error messages.
pub fn read_obj_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    let mut faces: Vec<[u32; 3]> = Vec::new();
    // Forward references (index >= vertices defined so far): checked at the end.
    let mut pending: Vec<(usize, u64)> = Vec::new();
    let mut line_no = 0usize;
    let mut pos = 0usize;
    let n = bytes.len();
    while pos < n {
        line_no += 1;
        let rest = bytes.get(pos..).unwrap_or_default();
        let len = memchr::memchr(b'\n', rest).unwrap_or(rest.len());
        let line = rest.get(..len).unwrap_or_default();
        pos += len + 1;

        let i = skip_ws(line, 0);
        let Some(&c0) = line.get(i) else { continue };
        let c1 = line.get(i + 1);
        match c0 {
            b'v' if c1.is_some_and(|&c| c == b' ' || c == b'\t') => {
                let mut j = i + 2;
                let mut xyz = [0.0f64; 3];
                for (k, slot) in xyz.iter_mut().enumerate() {
                    j = skip_ws(line, j);
                    let field = line.get(j..).unwrap_or_default();
                    if end_of_field(field.first()) {
                        return Err(ReadError::line(
                            path,
                            line_no,
                            format!("vertex has {k} coordinate(s), expected 3 (x y z)"),
                        ));
                    }
                    match fast_float2::parse_partial::<f64, _>(field) {
                        Ok((v, used)) if used > 0 && end_of_field(field.get(used)) => {
                            if !v.is_finite() {
                                return Err(ReadError::line(
                                    path,
                                    line_no,
                                    format!("vertex coordinate '{}' is not finite", show(&field[..used])),
                                ));
                            }
                            *slot = v;
                            j += used;
                        }
                        _ => {
                            let end = skip_token(field, 0);
                            return Err(ReadError::line(
                                path,
                                line_no,
                                format!("cannot parse vertex coordinate '{}' as a number", show(&field[..end])),
                            ));
                        }
                    }
                }
                vertices.push(xyz);
            }
            b'f' if c1.is_none_or(|&c| is_ws(c)) => {
                let mut j = i + 1;
                let mut first = 0u32;
                let mut prev = 0u32;
                let mut count = 0usize;
                loop {
                    j = skip_ws(line, j);
                    let field = line.get(j..).unwrap_or_default();
                    if end_of_field(field.first()) {
                        break;
                    }
                    let (idx, used) = parse_face_index(field, vertices.len(), &mut pending, path, line_no)?;
                    j += used;
                    match count {
                        0 => first = idx,
                        1 => {}
                        _ => faces.push([first, prev, idx]),
                    }
                    prev = idx;
                    count += 1;
                }
                if count < 3 {
                    return Err(ReadError::line(
                        path,
                        line_no,
                        format!("face has {count} vertex index(es); a face needs at least 3"),
                    ));
                }
            }
            // comments, vt/vn/vp, g, o, s, usemtl, mtllib, l, p, unknown: ignored
            _ => {}
        }
    }
    let last_line = line_no.max(1);
    if vertices.is_empty() && faces.is_empty() {
        let what = if bytes.iter().all(|&c| is_ws(c)) { "the file is empty" } else { "no vertices and no faces found" };
        return Err(ReadError::line(path, last_line, what));
    }
    if faces.is_empty() {
        return Err(ReadError::line(
            path,
            last_line,
            format!("no faces found ({} vertices): not a surface mesh", vertices.len()),
        ));
    }
    let nv = vertices.len() as u64;
    if let Some(&(line, idx)) = pending.iter().find(|&&(_, idx)| idx >= nv) {
        return Err(ReadError::line(
            path,
            line,
            format!("face index {} is out of range: the file has {nv} vertices", idx + 1),
        ));
    }
    build_mesh(path, Location::Line(last_line), vertices, faces)
}

/// Parses one `f` field (`a`, `a/b`, `a//c`, `a/b/c`, negative allowed) into a 0-based index.
#[inline]
fn parse_face_index(
    field: &[u8],
    n_defined: usize,
    pending: &mut Vec<(usize, u64)>,
    path: &Path,
    line_no: usize,
) -> Result<(u32, usize), ReadError> {
    let mut k = 0usize;
    let negative = field.first() == Some(&b'-');
    if negative || field.first() == Some(&b'+') {
        k = 1;
    }
    let digits_start = k;
    let mut value: u64 = 0;
    while let Some(&c) = field.get(k) {
        if !c.is_ascii_digit() {
            break;
        }
        value = value.saturating_mul(10).saturating_add(u64::from(c - b'0'));
        k += 1;
    }
    let ok_end = match field.get(k) {
        None => true,
        Some(&c) => is_ws(c) || c == b'/' || c == b'#',
    };
    if k == digits_start || !ok_end {
        let end = skip_token(field, 0);
        return Err(ReadError::line(
            path,
            line_no,
            format!("cannot parse face vertex '{}' (expected an integer index)", show(&field[..end])),
        ));
    }
    // skip the texture / normal part of the field
    while let Some(&c) = field.get(k) {
        if is_ws(c) || c == b'#' {
            break;
        }
        k += 1;
    }
    if value == 0 {
        return Err(ReadError::line(path, line_no, "face index 0 is invalid (OBJ indices are 1-based)"));
    }
    let idx: u64 = if negative {
        if value > n_defined as u64 {
            return Err(ReadError::line(
                path,
                line_no,
                format!(
                    "relative face index -{value} refers before the first vertex ({n_defined} vertices defined so far)"
                ),
            ));
        }
        n_defined as u64 - value
    } else {
        value - 1
    };
    if idx >= u64::from(u32::MAX) {
        return Err(ReadError::line(
            path,
            line_no,
            format!("face index {} is out of range (too large)", show(&field[..skip_token(field, 0)])),
        ));
    }
    if idx >= n_defined as u64 {
        pending.push((line_no, idx));
    }
    Ok((idx as u32, k))
}

/// Encodes a mesh as OBJ text: `v x y z` lines (shortest round-trip
/// formatting) then `f a b c` lines (1-based).
pub fn encode_obj(mesh: &TriMesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(mesh.n_vertices() * 40 + mesh.n_faces() * 24 + 64);
    // Writing into a Vec cannot fail.
    let _ = writeln!(out, "# written by dynmesh-meshio");
    for v in mesh.vertices() {
        let _ = writeln!(out, "v {:?} {:?} {:?}", v[0], v[1], v[2]);
    }
    for f in mesh.faces() {
        let _ = writeln!(out, "f {} {} {}", u64::from(f[0]) + 1, u64::from(f[1]) + 1, u64::from(f[2]) + 1);
    }
    out
}

/// Writes a mesh as OBJ (see [`encode_obj`]).
pub fn write_obj(path: &Path, mesh: &TriMesh) -> Result<(), WriteError> {
    std::fs::write(path, encode_obj(mesh)).map_err(|e| WriteError::io(path, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_triangle_and_a_quad() {
        let m = read_obj_bytes(b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4 2\n", Path::new("q.obj")).unwrap();
        assert_eq!(m.n_vertices(), 4);
        assert_eq!(m.faces(), &[[0, 1, 2], [0, 2, 3], [0, 3, 1]]);
    }

    #[test]
    fn index_zero_names_file_and_line() {
        let e = read_obj_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 0 2\n", Path::new("model_3.obj")).unwrap_err();
        assert_eq!(e.to_string(), "model_3.obj:5: face index 0 is invalid (OBJ indices are 1-based)");
    }
}
