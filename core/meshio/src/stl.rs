//! STL reader (ASCII and binary) and binary writer.
//!
//! STL stores independent triangles, with no connectivity. The reader's only
//! notion of connectivity is the file's own: corners with *exactly equal*
//! coordinates (after the binary f32 → f64 conversion; `-0.0 == 0.0`) become
//! one vertex, numbered in order of first appearance. Nearby-but-different
//! points are never merged. Triangle orientation is the file's corner order;
//! stored normals are ignored. Coordinates are in the file's units.
//!
//! Binary vs ASCII: a file is binary if its size is exactly `84 + 50·n` with
//! `n` the count at byte 80, or if it does not start with `solid` followed by
//! `facet` text (so binary files whose 80-byte header begins with "solid" are
//! read as binary).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::path::Path;

use dynmesh_mesh::TriMesh;

use crate::error::{Location, ReadError, WriteError, build_mesh};
use crate::text::{Lines, parse_f64, show, skip_token, skip_ws};

/// Reads an STL file (ASCII or binary).
pub fn read_stl(path: &Path) -> Result<TriMesh, ReadError> {
    let bytes = crate::read_file(path)?;
    read_stl_bytes(&bytes, path)
}

/// A small fast hasher for coordinate bit patterns.
#[derive(Default)]
struct BitsHasher(u64);

impl Hasher for BitsHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(5) ^ u64::from(b)).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }
    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

/// Shares corners with exactly equal coordinates.
struct Corners {
    map: HashMap<[u64; 3], u32, BuildHasherDefault<BitsHasher>>,
    vertices: Vec<[f64; 3]>,
}

impl Corners {
    fn with_capacity(n: usize) -> Self {
        Corners { map: HashMap::with_capacity_and_hasher(n, BuildHasherDefault::default()), vertices: Vec::with_capacity(n) }
    }

    #[inline]
    fn index(&mut self, p: [f64; 3]) -> u32 {
        // +0.0 normalises -0.0 to 0.0 so that equal coordinates share a vertex.
        let key = [(p[0] + 0.0).to_bits(), (p[1] + 0.0).to_bits(), (p[2] + 0.0).to_bits()];
        let next = self.vertices.len() as u32;
        let vertices = &mut self.vertices;
        *self.map.entry(key).or_insert_with(|| {
            vertices.push(p);
            next
        })
    }
}

fn looks_ascii(bytes: &[u8]) -> bool {
    let s = skip_ws(bytes, 0);
    let Some(rest) = bytes.get(s..) else { return false };
    if rest.len() < 5 || !rest[..5].eq_ignore_ascii_case(b"solid") {
        return false;
    }
    let head = rest.get(..rest.len().min(1024)).unwrap_or(rest).to_ascii_lowercase();
    let head = head.as_slice();
    // Either "facet" text soon after, or an empty solid ("solid x\nendsolid").
    memchr::memmem::find(head, b"facet").is_some() || memchr::memmem::find(head, b"endsolid").is_some()
}

/// Parses STL content; `path` is only used in error messages.
pub fn read_stl_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    if bytes.is_empty() {
        return Err(ReadError::byte(path, 0, "the file is empty"));
    }
    let exact_binary = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]);
        84 + 50 * n as u64 == bytes.len() as u64
    };
    if exact_binary || !looks_ascii(bytes) {
        read_binary(bytes, path)
    } else {
        read_ascii(bytes, path)
    }
}

fn read_binary(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    let Some(c) = bytes.get(80..84) else {
        return Err(ReadError::byte(
            path,
            bytes.len() as u64,
            format!("truncated binary STL: {} bytes, the header alone needs 84", bytes.len()),
        ));
    };
    let n = u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]]));
    let expected = 84 + 50 * n;
    let len = bytes.len() as u64;
    if len < expected {
        let complete = (len - 84) / 50;
        return Err(ReadError::byte(
            path,
            84 + complete * 50,
            format!("truncated binary STL: the header announces {n} triangles ({expected} bytes) but the file has {len} bytes; triangle {complete} is incomplete"),
        ));
    }
    if len > expected {
        return Err(ReadError::byte(
            path,
            expected,
            format!("binary STL has {} unexpected bytes after the {n} triangles the header announces", len - expected),
        ));
    }
    if n == 0 {
        return Err(ReadError::byte(path, 80, "binary STL with 0 triangles"));
    }
    let mut corners = Corners::with_capacity((n as usize).saturating_mul(3) / 5);
    let mut faces = Vec::with_capacity(n as usize);
    let body = bytes.get(84..).unwrap_or_default();
    for (t, rec) in body.chunks_exact(50).enumerate() {
        let mut tri = [0u32; 3];
        for (k, slot) in tri.iter_mut().enumerate() {
            let mut p = [0.0f64; 3];
            for (d, coord) in p.iter_mut().enumerate() {
                let o = 12 + 12 * k + 4 * d;
                let b = rec.get(o..o + 4).unwrap_or(&[0, 0, 0, 0]);
                let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                if !v.is_finite() {
                    return Err(ReadError::byte(
                        path,
                        (84 + 50 * t + o) as u64,
                        format!("triangle {t} has a non-finite coordinate ({v})"),
                    ));
                }
                *coord = f64::from(v);
            }
            *slot = corners.index(p);
        }
        faces.push(tri);
    }
    build_mesh(path, Location::Byte(len), corners.vertices, faces)
}

fn read_ascii(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    let mut corners = Corners::with_capacity(bytes.len() / 200 + 4);
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut poly: Vec<u32> = Vec::new();
    let mut in_loop = false;
    let mut lines = Lines::new(bytes);
    let mut loop_line = 0usize;
    for (no, line) in lines.by_ref() {
        let s = skip_ws(line, 0);
        let e = skip_token(line, s);
        let raw_kw = line.get(s..e).unwrap_or_default();
        let mut kw_buf = [0u8; 8];
        let kw: &[u8] = match kw_buf.get_mut(..raw_kw.len()) {
            Some(buf) => {
                buf.copy_from_slice(raw_kw);
                buf.make_ascii_lowercase();
                buf
            }
            None => raw_kw,
        };
        match kw {
            b"vertex" => {
                if !in_loop {
                    return Err(ReadError::line(path, no, "'vertex' outside 'outer loop'"));
                }
                let mut p = [0.0f64; 3];
                let mut i = e;
                for (d, slot) in p.iter_mut().enumerate() {
                    let a = skip_ws(line, i);
                    let b = skip_token(line, a);
                    let tok = line.get(a..b).unwrap_or_default();
                    if tok.is_empty() {
                        return Err(ReadError::line(path, no, format!("vertex has {d} coordinate(s), expected 3")));
                    }
                    let v = parse_f64(tok).ok_or_else(|| {
                        ReadError::line(path, no, format!("cannot parse vertex coordinate '{}' as a number", show(tok)))
                    })?;
                    if !v.is_finite() {
                        return Err(ReadError::line(path, no, format!("vertex coordinate '{}' is not finite", show(tok))));
                    }
                    *slot = v;
                    i = b;
                }
                poly.push(corners.index(p));
            }
            b"outer" => {
                in_loop = true;
                loop_line = no;
                poly.clear();
            }
            b"endloop" => {
                if poly.len() < 3 {
                    return Err(ReadError::line(path, no, format!("facet has {} vertices; a facet needs at least 3", poly.len())));
                }
                crate::text::fan(&poly, &mut faces);
                poly.clear();
                in_loop = false;
            }
            b"solid" | b"endsolid" | b"facet" | b"endfacet" | b"" => {}
            _ => {
                return Err(ReadError::line(path, no, format!("unexpected ASCII STL keyword '{}'", show(raw_kw))));
            }
        }
    }
    if in_loop {
        return Err(ReadError::line(path, loop_line, "unterminated 'outer loop' (no 'endloop')"));
    }
    let last = lines.line_number().max(1);
    if faces.is_empty() {
        return Err(ReadError::line(path, last, "no facets found"));
    }
    build_mesh(path, Location::Line(last), corners.vertices, faces)
}

/// Encodes a mesh as binary STL with per-face unit normals (zero for
/// degenerate triangles); coordinates are rounded to f32.
pub fn encode_stl(mesh: &TriMesh) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * mesh.n_faces());
    let mut header = [b' '; 80];
    let text = b"binary STL written by dynmesh-meshio";
    header[..text.len()].copy_from_slice(text);
    out.extend_from_slice(&header);
    out.extend_from_slice(&(mesh.n_faces() as u32).to_le_bytes());
    for f in 0..mesh.n_faces() {
        let [a, b, c] = mesh.face_corners(f);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let n = if len > 0.0 && len.is_finite() { [n[0] / len, n[1] / len, n[2] / len] } else { [0.0; 3] };
        for p in [n, a, b, c] {
            for x in p {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// Writes a mesh as binary STL (see [`encode_stl`]).
pub fn write_stl(path: &Path, mesh: &TriMesh) -> Result<(), WriteError> {
    if mesh.n_faces() > u32::MAX as usize {
        return Err(WriteError::Invalid { path: path.to_path_buf(), message: "too many faces for binary STL".into() });
    }
    std::fs::write(path, encode_stl(mesh)).map_err(|e| WriteError::io(path, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn shares_only_exactly_equal_corners() {
        let m = TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]],
            vec![[0, 1, 2], [1, 3, 2]],
        )
        .unwrap();
        let back = read_stl_bytes(&encode_stl(&m), Path::new("m.stl")).unwrap();
        assert_eq!(back, m);
        // a corner moved by one ulp stays a separate vertex
        let mut b = encode_stl(&m);
        let o = 84 + 50 + 12; // triangle 1, corner 0, x
        let x = f32::from_le_bytes([b[o], b[o + 1], b[o + 2], b[o + 3]]);
        b[o..o + 4].copy_from_slice(&f32::from_bits(x.to_bits() + 1).to_le_bytes());
        assert_eq!(read_stl_bytes(&b, Path::new("m.stl")).unwrap().n_vertices(), 5);
    }
}
