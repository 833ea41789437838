//! Stanford PLY reader (ASCII, binary little and big endian) and writer.
//!
//! Reads `element vertex` properties `x`, `y`, `z` of any numeric type and
//! skips every other property (scalar or list); reads `element face` list
//! property `vertex_indices` (or `vertex_index`), fan-triangulating polygons
//! (v0, vi, vi+1); skips every other element. Indices are 0-based as in the
//! file. Type names: `char uchar short ushort int uint float double` and the
//! aliases `int8 uint8 int16 uint16 int32 uint32 float32 float64` (also
//! `int64 uint64 float64`). Header counts are checked against the file size
//! before anything is allocated.

use std::io::Write;
use std::path::Path;

use dynmesh_mesh::TriMesh;

use crate::error::{Location, ReadError, WriteError, build_mesh};
use crate::text::{is_ws, parse_f64, show, skip_token};

/// PLY body encoding for the writer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyEncoding {
    /// `binary_little_endian 1.0` (compact, exact).
    #[default]
    BinaryLittleEndian,
    /// `ascii 1.0` (shortest round-trip decimal).
    Ascii,
}

/// Reads a PLY file.
pub fn read_ply(path: &Path) -> Result<TriMesh, ReadError> {
    let bytes = crate::read_file(path)?;
    read_ply_bytes(&bytes, path)
}

/// PLY's names of the numeric types (both the classic and the sized spelling).
fn parse_scalar(name: &[u8]) -> Option<Scalar> {
    Some(match name {
        b"char" | b"int8" => Scalar::I8,
        b"uchar" | b"uint8" => Scalar::U8,
        b"short" | b"int16" => Scalar::I16,
        b"ushort" | b"uint16" => Scalar::U16,
        b"int" | b"int32" => Scalar::I32,
        b"uint" | b"uint32" => Scalar::U32,
        b"int64" | b"long" => Scalar::I64,
        b"uint64" | b"ulong" => Scalar::U64,
        b"float" | b"float32" => Scalar::F32,
        b"double" | b"float64" => Scalar::F64,
        _ => return None,
    })
}

use crate::scalar::Scalar;

#[derive(Debug, Clone)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: Vec<u8>,
    kind: Kind,
}

#[derive(Debug, Clone)]
struct Element {
    name: Vec<u8>,
    count: u64,
    props: Vec<Property>,
}

impl Element {
    /// Smallest number of bytes one binary item can take.
    fn min_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum()
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Le,
    Be,
}

/// Reads values from the body, binary or ASCII.
struct Body<'a> {
    data: &'a [u8],
    pos: usize,
    /// Offset of `data[0]` in the file (binary) / line number of it (ASCII).
    base: usize,
    format: Format,
    line: usize,
}

impl Body<'_> {
    /// Location of the next value (ASCII: skips whitespace first, counting lines).
    fn loc(&mut self) -> Location {
        match self.format {
            Format::Ascii => {
                self.skip_ws();
                Location::Line(self.base + self.line)
            }
            _ => Location::Byte((self.base + self.pos) as u64),
        }
    }

    fn skip_ws(&mut self) {
        while let Some(&c) = self.data.get(self.pos) {
            if !is_ws(c) {
                break;
            }
            if c == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    fn err(&mut self, path: &Path, message: impl Into<String>) -> ReadError {
        ReadError::Parse { path: path.to_path_buf(), location: self.loc(), message: message.into() }
    }

    #[inline]
    fn read(&mut self, ty: Scalar, path: &Path, what: &str) -> Result<f64, ReadError> {
        match self.format {
            Format::Ascii => {
                self.skip_ws();
                let start = self.pos;
                let end = skip_token(self.data, start);
                if end == start {
                    return Err(self.err(path, format!("unexpected end of file while reading {what}")));
                }
                let tok = self.data.get(start..end).unwrap_or_default();
                let v = parse_f64(tok)
                    .ok_or_else(|| self.err(path, format!("cannot parse {what} '{}' as a number", show(tok))))?;
                self.pos = end;
                Ok(v)
            }
            Format::Le | Format::Be => {
                let n = ty.size();
                let Some(b) = self.data.get(self.pos..self.pos + n) else {
                    return Err(self.err(
                        path,
                        format!("truncated file: {n}-byte {what} expected, {} bytes left", self.data.len().saturating_sub(self.pos)),
                    ));
                };
                let Some(v) = ty.decode(b, self.format == Format::Be) else {
                    return Err(self.err(path, format!("truncated file: {n}-byte {what} expected")));
                };
                self.pos += n;
                Ok(v)
            }
        }
    }

    /// Reads a list length.
    fn read_len(&mut self, ty: Scalar, path: &Path) -> Result<u64, ReadError> {
        let loc_before = self.loc();
        let v = self.read(ty, path, "list length")?;
        if v < 0.0 || v.fract() != 0.0 || !v.is_finite() {
            return Err(ReadError::Parse {
                path: path.to_path_buf(),
                location: loc_before,
                message: format!("invalid list length {v}"),
            });
        }
        Ok(v as u64)
    }

    fn skip_list(&mut self, count: Scalar, item: Scalar, path: &Path) -> Result<(), ReadError> {
        let n = self.read_len(count, path)?;
        if self.format == Format::Ascii {
            for _ in 0..n {
                self.read(item, path, "list item")?;
            }
        } else {
            let bytes = (n as u128) * (item.size() as u128);
            let left = self.data.len().saturating_sub(self.pos) as u128;
            if bytes > left {
                return Err(self.err(path, format!("truncated file: list of {n} items needs {bytes} bytes, {left} left")));
            }
            self.pos += bytes as usize;
        }
        Ok(())
    }
}

fn header_err(path: &Path, line: usize, msg: impl Into<String>) -> ReadError {
    ReadError::line(path, line, msg)
}

/// Parses PLY content; `path` is only used in error messages.
pub fn read_ply_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    if bytes.is_empty() {
        return Err(header_err(path, 1, "the file is empty"));
    }
    // --- header ---
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut format: Option<Format> = None;
    let mut elements: Vec<Element> = Vec::new();
    let body_start;
    loop {
        let Some(rest) = bytes.get(pos..).filter(|r| !r.is_empty()) else {
            return Err(header_err(path, line_no.max(1), "unexpected end of file in the header (no 'end_header')"));
        };
        line_no += 1;
        let len = memchr::memchr(b'\n', rest).unwrap_or(rest.len());
        let raw = rest.get(..len).unwrap_or_default();
        pos += len + 1;
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        let toks: Vec<&[u8]> = line.split(|&c| c == b' ' || c == b'\t').filter(|t| !t.is_empty()).collect();
        if line_no == 1 {
            if toks.first() != Some(&&b"ply"[..]) {
                return Err(header_err(path, 1, "not a PLY file: the first line must be 'ply'"));
            }
            continue;
        }
        if line_no > 100_000 {
            return Err(header_err(path, line_no, "PLY header too long (no 'end_header' in 100000 lines)"));
        }
        match toks.first().copied() {
            None => {}
            Some(b"comment" | b"obj_info") => {}
            Some(b"format") => {
                format = Some(match toks.get(1).copied() {
                    Some(b"ascii") => Format::Ascii,
                    Some(b"binary_little_endian") => Format::Le,
                    Some(b"binary_big_endian") => Format::Be,
                    other => {
                        return Err(header_err(
                            path,
                            line_no,
                            format!("unknown PLY format '{}'", show(other.unwrap_or_default())),
                        ));
                    }
                });
            }
            Some(b"element") => {
                let (Some(name), Some(count)) = (toks.get(1), toks.get(2)) else {
                    return Err(header_err(path, line_no, "expected 'element <name> <count>'"));
                };
                let count = std::str::from_utf8(count).ok().and_then(|s| s.parse::<u64>().ok()).ok_or_else(|| {
                    header_err(path, line_no, format!("cannot parse element count '{}'", show(count)))
                })?;
                elements.push(Element { name: name.to_vec(), count, props: Vec::new() });
            }
            Some(b"property") => {
                let Some(el) = elements.last_mut() else {
                    return Err(header_err(path, line_no, "'property' before any 'element'"));
                };
                let bad_type = |t: &[u8]| header_err(path, line_no, format!("unknown property type '{}'", show(t)));
                let prop = if toks.get(1).copied() == Some(b"list") {
                    let (Some(ct), Some(it), Some(name)) = (toks.get(2), toks.get(3), toks.get(4)) else {
                        return Err(header_err(path, line_no, "expected 'property list <count type> <item type> <name>'"));
                    };
                    let count = parse_scalar(ct).ok_or_else(|| bad_type(ct))?;
                    let item = parse_scalar(it).ok_or_else(|| bad_type(it))?;
                    if matches!(count, Scalar::F32 | Scalar::F64) {
                        return Err(header_err(path, line_no, "list count type must be an integer type"));
                    }
                    Property { name: name.to_vec(), kind: Kind::List { count, item } }
                } else {
                    let (Some(t), Some(name)) = (toks.get(1), toks.get(2)) else {
                        return Err(header_err(path, line_no, "expected 'property <type> <name>'"));
                    };
                    Property { name: name.to_vec(), kind: Kind::Scalar(parse_scalar(t).ok_or_else(|| bad_type(t))?) }
                };
                el.props.push(prop);
            }
            Some(b"end_header") => {
                body_start = pos.min(bytes.len());
                break;
            }
            Some(other) => {
                return Err(header_err(path, line_no, format!("unknown PLY header keyword '{}'", show(other))));
            }
        }
    }
    let Some(format) = format else {
        return Err(header_err(path, line_no, "the PLY header has no 'format' line"));
    };
    let header_lines = line_no;

    // --- body ---
    let data = bytes.get(body_start..).unwrap_or_default();
    let mut body = Body {
        data,
        pos: 0,
        base: if format == Format::Ascii { header_lines + 1 } else { body_start },
        format,
        line: 0,
    };
    let mut vertices: Option<Vec<[f64; 3]>> = None;
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut saw_face = false;
    let mut deferred_check = false;
    let mut poly: Vec<u32> = Vec::new();
    for el in &elements {
        let ename = String::from_utf8_lossy(&el.name).into_owned();
        if el.props.is_empty() || el.count == 0 {
            continue;
        }
        let left = data.len().saturating_sub(body.pos) as u128;
        let min_size = el.min_size().max(1) as u128;
        let need = u128::from(el.count) * min_size;
        if format != Format::Ascii && need > left {
            return Err(body.err(
                path,
                format!(
                    "truncated file: element '{ename}' declares {} items of at least {min_size} bytes ({need} bytes) but only {left} bytes remain",
                    el.count
                ),
            ));
        }
        // ASCII: every value takes at least 2 bytes.
        let per_item = if format == Format::Ascii { 2 * el.props.len() as u128 } else { min_size };
        let cap = (left / per_item.max(1)).min(u128::from(el.count)) as usize;
        if el.name == b"vertex" && vertices.is_none() {
            if el.count > u64::from(u32::MAX) {
                return Err(body.err(path, format!("{} vertices: too many (at most 4294967295)", el.count)));
            }
            let find = |n: &[u8]| {
                el.props.iter().position(|p| p.name == n && matches!(p.kind, Kind::Scalar(_)))
            };
            let (Some(ix), Some(iy), Some(iz)) = (find(b"x"), find(b"y"), find(b"z")) else {
                return Err(ReadError::field(path, "element vertex", "vertex element needs scalar properties x, y and z"));
            };
            let mut vs = Vec::with_capacity(cap);
            for _ in 0..el.count {
                let mut xyz = [0.0f64; 3];
                let loc = body.loc();
                for (k, p) in el.props.iter().enumerate() {
                    match p.kind {
                        Kind::Scalar(t) => {
                            let v = body.read(t, path, "vertex property")?;
                            if k == ix {
                                xyz[0] = v;
                            } else if k == iy {
                                xyz[1] = v;
                            } else if k == iz {
                                xyz[2] = v;
                            }
                        }
                        Kind::List { count, item } => body.skip_list(count, item, path)?,
                    }
                }
                if xyz.iter().any(|c| !c.is_finite()) {
                    return Err(ReadError::Parse {
                        path: path.to_path_buf(),
                        location: loc,
                        message: format!("vertex {} has a non-finite coordinate {xyz:?}", vs.len()),
                    });
                }
                vs.push(xyz);
            }
            vertices = Some(vs);
        } else if el.name == b"face" && !saw_face {
            saw_face = true;
            let Some(fi) = el.props.iter().position(|p| {
                (p.name == b"vertex_indices" || p.name == b"vertex_index") && matches!(p.kind, Kind::List { .. })
            }) else {
                return Err(ReadError::field(path, "element face", "face element needs a list property 'vertex_indices'"));
            };
            let nv = vertices.as_ref().map(|v| v.len() as u64);
            if nv.is_none() {
                deferred_check = true;
            }
            faces.reserve(cap);
            for _ in 0..el.count {
                for (k, p) in el.props.iter().enumerate() {
                    match p.kind {
                        Kind::Scalar(t) => {
                            body.read(t, path, "face property")?;
                        }
                        Kind::List { count, item } if k == fi => {
                            let loc = body.loc();
                            let n = body.read_len(count, path)?;
                            if n < 3 {
                                return Err(ReadError::Parse {
                                    path: path.to_path_buf(),
                                    location: loc,
                                    message: format!("face has {n} vertices; a face needs at least 3"),
                                });
                            }
                            if format != Format::Ascii {
                                let need = u128::from(n) * item.size() as u128;
                                let left = data.len().saturating_sub(body.pos) as u128;
                                if need > left {
                                    return Err(body.err(path, format!("truncated file: face of {n} vertices needs {need} bytes, {left} left")));
                                }
                            }
                            poly.clear();
                            for _ in 0..n {
                                let loc = body.loc();
                                let v = body.read(item, path, "face index")?;
                                let bad = v < 0.0 || v.fract() != 0.0 || v >= f64::from(u32::MAX) || nv.is_some_and(|nv| v >= nv as f64);
                                if bad {
                                    let msg = match nv {
                                        Some(nv) => format!("face index {v} is out of range: the file has {nv} vertices (PLY indices are 0-based)"),
                                        None => format!("invalid face index {v}"),
                                    };
                                    return Err(ReadError::Parse { path: path.to_path_buf(), location: loc, message: msg });
                                }
                                poly.push(v as u32);
                            }
                            crate::text::fan(&poly, &mut faces);
                        }
                        Kind::List { count, item } => body.skip_list(count, item, path)?,
                    }
                }
            }
        } else {
            for _ in 0..el.count {
                for p in &el.props {
                    match p.kind {
                        Kind::Scalar(t) => {
                            body.read(t, path, &format!("'{ename}' property"))?;
                        }
                        Kind::List { count, item } => body.skip_list(count, item, path)?,
                    }
                }
            }
        }
    }
    let Some(vertices) = vertices else {
        return Err(ReadError::field(path, "element vertex", "the file has no vertex element (or it is empty)"));
    };
    if !saw_face || faces.is_empty() {
        return Err(ReadError::field(
            path,
            "element face",
            format!("no faces ({} vertices): not a surface mesh", vertices.len()),
        ));
    }
    if deferred_check {
        let nv = vertices.len();
        if let Some((f, i)) = faces.iter().enumerate().find_map(|(f, t)| t.iter().find(|&&i| i as usize >= nv).map(|&i| (f, i))) {
            return Err(ReadError::field(
                path,
                "element face",
                format!("triangle {f} refers to vertex {i}, but the file has {nv} vertices"),
            ));
        }
    }
    let end = body.loc();
    build_mesh(path, end, vertices, faces)
}

/// Encodes a mesh as PLY: vertex `double x, y, z`, face `list uchar int vertex_indices`.
pub fn encode_ply(mesh: &TriMesh, encoding: PlyEncoding) -> Vec<u8> {
    let mut out = Vec::with_capacity(256 + mesh.n_vertices() * 24 + mesh.n_faces() * 13);
    let fmt = match encoding {
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::Ascii => "ascii",
    };
    let index_type = if mesh.n_vertices() > i32::MAX as usize { "uint" } else { "int" };
    let _ = write!(
        out,
        "ply\nformat {fmt} 1.0\ncomment written by dynmesh-meshio\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\nelement face {}\nproperty list uchar {index_type} vertex_indices\nend_header\n",
        mesh.n_vertices(),
        mesh.n_faces()
    );
    match encoding {
        PlyEncoding::BinaryLittleEndian => {
            for v in mesh.vertices() {
                for c in v {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
            for f in mesh.faces() {
                out.push(3);
                for i in f {
                    out.extend_from_slice(&i.to_le_bytes());
                }
            }
        }
        PlyEncoding::Ascii => {
            for v in mesh.vertices() {
                let _ = writeln!(out, "{:?} {:?} {:?}", v[0], v[1], v[2]);
            }
            for f in mesh.faces() {
                let _ = writeln!(out, "3 {} {} {}", f[0], f[1], f[2]);
            }
        }
    }
    out
}

/// Writes a mesh as PLY (see [`encode_ply`]).
pub fn write_ply(path: &Path, mesh: &TriMesh, encoding: PlyEncoding) -> Result<(), WriteError> {
    std::fs::write(path, encode_ply(mesh, encoding)).map_err(|e| WriteError::io(path, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn binary_round_trip_and_truncation_offset() {
        let m = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2], [0, 1, 2]]).unwrap();
        let b = encode_ply(&m, PlyEncoding::BinaryLittleEndian);
        assert_eq!(read_ply_bytes(&b, Path::new("m.ply")).unwrap(), m);
        let e = read_ply_bytes(&b[..b.len() - 2], Path::new("m.ply")).unwrap_err();
        assert!(matches!(e.location(), Some(Location::Byte(_))), "{e}");
    }
}
