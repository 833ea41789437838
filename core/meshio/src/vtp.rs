//! VTK XML PolyData (`.vtp`) reader and ASCII writer.
//!
//! Reads the first `<Piece>`: `<Points>` (a 3-component DataArray) and
//! `<Polys>` (`connectivity` and `offsets` DataArrays), polygons
//! fan-triangulated (v0, vi, vi+1), indices 0-based as in the file.
//! DataArray formats: `ascii`, `binary` (base64, with a UInt32 or UInt64 —
//! `header_type` — byte-count header) and `appended` (raw or base64
//! `<AppendedData>`), any numeric `type`, either `byte_order`.
//! Not supported (clear errors): compressed files (`compressor=`), triangle
//! strips, several pieces. `Verts`, `Lines`, point and cell data are ignored.
//!
//! The writer produces ASCII XML that ParaView opens: Points as Float64,
//! connectivity/offsets as Int64.

use std::io::Write;
use std::path::Path;

use base64::Engine;
use dynmesh_mesh::TriMesh;

use crate::error::{Location, ReadError, WriteError, build_mesh};
use crate::text::{parse_f64, show, skip_token, skip_ws};

/// Reads a VTP file.
pub fn read_vtp(path: &Path) -> Result<TriMesh, ReadError> {
    let bytes = crate::read_file(path)?;
    read_vtp_bytes(&bytes, path)
}

/// A start tag with its attributes and, for DataArray, its text content.
#[derive(Debug, Default, Clone)]
struct Tag<'a> {
    name: &'a [u8],
    attrs: Vec<(&'a [u8], String)>,
    text: &'a [u8],
    /// Names of the enclosing elements, outermost first.
    parents: Vec<&'a [u8]>,
}

impl Tag<'_> {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| *k == name.as_bytes()).map(|(_, v)| v.as_str())
    }
}

fn unescape(v: &[u8]) -> String {
    String::from_utf8_lossy(v)
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Minimal XML scanner: collects the start tags of interest (with parents);
/// DataArray tags also get their text content. Errors are plain messages.
fn scan(xml: &[u8]) -> Result<Vec<Tag<'_>>, String> {
    let mut out = Vec::new();
    let mut stack: Vec<&[u8]> = Vec::new();
    let mut i = 0usize;
    while let Some(k) = memchr::memchr(b'<', xml.get(i..).unwrap_or_default()) {
        let lt = i + k;
        let rest = xml.get(lt..).unwrap_or_default();
        if rest.starts_with(b"<!--") {
            let end = memchr::memmem::find(rest, b"-->").ok_or("unterminated XML comment")?;
            i = lt + end + 3;
            continue;
        }
        if rest.starts_with(b"<?") || rest.starts_with(b"<!") {
            let end = memchr::memchr(b'>', rest).ok_or("unterminated XML declaration")?;
            i = lt + end + 1;
            continue;
        }
        if rest.starts_with(b"</") {
            let end = memchr::memchr(b'>', rest).ok_or("unterminated XML end tag")?;
            let name = rest.get(2..end).unwrap_or_default().trim_ascii();
            match stack.pop() {
                Some(open) if open == name => {}
                Some(open) => {
                    return Err(format!("XML end tag </{}> does not match <{}>", show(name), show(open)));
                }
                None => return Err(format!("unexpected XML end tag </{}>", show(name))),
            }
            i = lt + end + 1;
            continue;
        }
        // start tag
        let mut j = 1usize;
        let ns = j;
        while rest.get(j).is_some_and(|&c| !c.is_ascii_whitespace() && c != b'>' && c != b'/') {
            j += 1;
        }
        let name = rest.get(ns..j).unwrap_or_default();
        if name.is_empty() {
            return Err("malformed XML tag".into());
        }
        let mut attrs = Vec::new();
        let self_closing;
        loop {
            j = skip_ws(rest, j);
            match rest.get(j) {
                None => return Err(format!("unterminated XML tag <{}>", show(name))),
                Some(b'>') => {
                    self_closing = false;
                    j += 1;
                    break;
                }
                Some(b'/') if rest.get(j + 1) == Some(&b'>') => {
                    self_closing = true;
                    j += 2;
                    break;
                }
                Some(_) => {
                    let ks = j;
                    while rest.get(j).is_some_and(|&c| c != b'=' && !c.is_ascii_whitespace() && c != b'>') {
                        j += 1;
                    }
                    let key = rest.get(ks..j).unwrap_or_default();
                    j = skip_ws(rest, j);
                    if rest.get(j) != Some(&b'=') {
                        return Err(format!("malformed attribute '{}' in <{}>", show(key), show(name)));
                    }
                    j = skip_ws(rest, j + 1);
                    let Some(&q) = rest.get(j).filter(|&&c| c == b'"' || c == b'\'') else {
                        return Err(format!("unquoted attribute '{}' in <{}>", show(key), show(name)));
                    };
                    let vs = j + 1;
                    let ve = memchr::memchr(q, rest.get(vs..).unwrap_or_default())
                        .ok_or_else(|| format!("unterminated attribute '{}' in <{}>", show(key), show(name)))?;
                    attrs.push((key, unescape(rest.get(vs..vs + ve).unwrap_or_default())));
                    j = vs + ve + 1;
                }
            }
        }
        let content_start = lt + j;
        let mut tag = Tag { name, attrs, text: &[], parents: stack.clone() };
        if name == b"DataArray" && !self_closing {
            let body = xml.get(content_start..).unwrap_or_default();
            let end = memchr::memmem::find(body, b"</DataArray").ok_or("unterminated <DataArray>")?;
            tag.text = body.get(..end).unwrap_or_default();
            i = content_start + end;
            stack.push(name);
        } else {
            i = content_start;
            if !self_closing {
                stack.push(name);
            }
        }
        out.push(tag);
    }
    Ok(out)
}

/// VTK's names of the numeric types.
fn parse_num_type(s: &str) -> Option<Scalar> {
    Some(match s {
        "Int8" | "Char" => Scalar::I8,
        "UInt8" => Scalar::U8,
        "Int16" => Scalar::I16,
        "UInt16" => Scalar::U16,
        "Int32" => Scalar::I32,
        "UInt32" => Scalar::U32,
        "Int64" => Scalar::I64,
        "UInt64" => Scalar::U64,
        "Float32" => Scalar::F32,
        "Float64" => Scalar::F64,
        _ => return None,
    })
}

fn decode_binary(raw: &[u8], ty: Scalar, big: bool) -> Vec<f64> {
    raw.chunks_exact(ty.size()).filter_map(|b| ty.decode(b, big)).collect()
}

use crate::scalar::Scalar;

struct Ctx<'a> {
    big: bool,
    header_u64: bool,
    appended: Option<Appended<'a>>,
}

struct Appended<'a> {
    raw: bool,
    data: &'a [u8],
}

fn b64(s: &[u8]) -> Result<Vec<u8>, String> {
    base64::engine::general_purpose::STANDARD.decode(s).map_err(|e| format!("invalid base64 data: {e}"))
}

fn header_count(h: &[u8], ctx: &Ctx<'_>) -> Result<u64, String> {
    let hs = if ctx.header_u64 { 8 } else { 4 };
    let b = h.get(..hs).ok_or("data block shorter than its byte-count header")?;
    let mut a = [0u8; 8];
    for (k, &x) in b.iter().enumerate() {
        let idx = if ctx.big { hs - 1 - k } else { k };
        if let Some(s) = a.get_mut(idx) {
            *s = x;
        }
    }
    Ok(u64::from_le_bytes(a))
}

/// Base64 `binary` block: header + data encoded together or separately.
fn inline_binary(text: &[u8], ctx: &Ctx<'_>) -> Result<Vec<u8>, String> {
    let clean: Vec<u8> = text.iter().copied().filter(|c| !c.is_ascii_whitespace()).collect();
    let hs = if ctx.header_u64 { 8 } else { 4 };
    let hchars = if ctx.header_u64 { 12 } else { 8 };
    let (count, data) = match b64(&clean) {
        Ok(all) => {
            let c = header_count(&all, ctx)?;
            (c, all.get(hs..).unwrap_or_default().to_vec())
        }
        Err(e) => {
            // header encoded separately
            let (h, d) = (clean.get(..hchars).ok_or(e.clone())?, clean.get(hchars..).unwrap_or_default());
            let h = b64(h)?;
            (header_count(&h, ctx)?, b64(d)?)
        }
    };
    take_count(data, count)
}

fn take_count(mut data: Vec<u8>, count: u64) -> Result<Vec<u8>, String> {
    if count > data.len() as u64 {
        return Err(format!("byte-count header says {count} bytes but only {} are present", data.len()));
    }
    data.truncate(count as usize);
    Ok(data)
}

fn appended_block(offset: u64, ctx: &Ctx<'_>) -> Result<Vec<u8>, String> {
    let app = ctx.appended.as_ref().ok_or("format=\"appended\" but the file has no <AppendedData>")?;
    let hs = if ctx.header_u64 { 8 } else { 4 };
    let start = usize::try_from(offset).map_err(|_| "appended offset too large".to_string())?;
    let data = app.data.get(start..).ok_or_else(|| format!("appended offset {offset} is past the end of the data"))?;
    if app.raw {
        let count = header_count(data, ctx)?;
        let body = data.get(hs..).unwrap_or_default();
        if count > body.len() as u64 {
            return Err(format!("appended block at offset {offset} needs {count} bytes, only {} left", body.len()));
        }
        Ok(body.get(..count as usize).unwrap_or_default().to_vec())
    } else {
        let hchars = if ctx.header_u64 { 12 } else { 8 };
        let hpart = data.get(..hchars).ok_or("appended base64 block shorter than its header")?;
        if hpart.ends_with(b"=") {
            let count = header_count(&b64(hpart)?, ctx)?;
            let nchars = count.div_ceil(3).saturating_mul(4);
            let rest = data.get(hchars..).unwrap_or_default();
            let d = rest.get(..nchars.min(rest.len() as u64) as usize).unwrap_or_default();
            take_count(b64(d)?, count)
        } else {
            // header and data encoded together
            let first = b64(data.get(..hchars).unwrap_or_default())?;
            let count = header_count(&first, ctx)?;
            let total = count.saturating_add(hs as u64);
            let nchars = total.div_ceil(3).saturating_mul(4);
            let d = data.get(..nchars.min(data.len() as u64) as usize).unwrap_or_default();
            let all = b64(d)?;
            take_count(all.get(hs..).unwrap_or_default().to_vec(), count)
        }
    }
}

fn read_array(tag: &Tag<'_>, ctx: &Ctx<'_>) -> Result<Vec<f64>, String> {
    let tname = tag.attr("type").ok_or("DataArray has no type attribute")?;
    let ty = parse_num_type(tname).ok_or_else(|| format!("unsupported DataArray type '{tname}'"))?;
    match tag.attr("format").unwrap_or("ascii") {
        "ascii" => {
            let mut out = Vec::new();
            let t = tag.text;
            let mut i = skip_ws(t, 0);
            while i < t.len() {
                let e = skip_token(t, i);
                let tok = t.get(i..e).unwrap_or_default();
                out.push(parse_f64(tok).ok_or_else(|| format!("cannot parse '{}' as a number", show(tok)))?);
                i = skip_ws(t, e);
            }
            Ok(out)
        }
        "binary" => Ok(decode_binary(&inline_binary(tag.text, ctx)?, ty, ctx.big)),
        "appended" => {
            let off = tag.attr("offset").ok_or("appended DataArray has no offset")?;
            let off: u64 = off.trim().parse().map_err(|_| format!("invalid offset '{off}'"))?;
            Ok(decode_binary(&appended_block(off, ctx)?, ty, ctx.big))
        }
        other => Err(format!("unknown DataArray format '{other}'")),
    }
}

/// Parses VTP content; `path` is only used in error messages.
pub fn read_vtp_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    let ferr = |field: &str, msg: String| ReadError::field(path, field, msg);
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(ferr("VTKFile", "the file is empty".into()));
    }
    // Appended data may be raw binary: split it off before scanning the XML.
    let (xml, appended) = match memchr::memmem::find(bytes, b"<AppendedData") {
        Some(p) => {
            let tag_end = memchr::memchr(b'>', bytes.get(p..).unwrap_or_default())
                .map(|e| p + e)
                .ok_or_else(|| ferr("AppendedData", "unterminated <AppendedData> tag".into()))?;
            let tag_text = bytes.get(p..tag_end).unwrap_or_default();
            let raw = memchr::memmem::find(tag_text, b"base64").is_none();
            let us = memchr::memchr(b'_', bytes.get(tag_end..).unwrap_or_default())
                .map(|u| tag_end + u + 1)
                .ok_or_else(|| ferr("AppendedData", "missing '_' marker before the appended data".into()))?;
            let mut data = bytes.get(us..).unwrap_or_default();
            if !raw {
                let end = memchr::memmem::find(data, b"</AppendedData").unwrap_or(data.len());
                data = data.get(..end).unwrap_or_default().trim_ascii();
            }
            (bytes.get(..p).unwrap_or_default(), Some(Appended { raw, data }))
        }
        None => (bytes, None),
    };
    let tags = scan(xml).map_err(|m| ferr("XML", m))?;
    let Some(root) = tags.iter().find(|t| t.name == b"VTKFile") else {
        return Err(ferr("VTKFile", "not a VTK XML file (no <VTKFile> element)".into()));
    };
    if root.attr("type").is_some_and(|t| t != "PolyData") {
        return Err(ferr("VTKFile", format!("VTK file type '{}' is not PolyData", root.attr("type").unwrap_or(""))));
    }
    if let Some(c) = root.attr("compressor").filter(|c| !c.is_empty()) {
        return Err(ferr("VTKFile", format!("compressed VTP is not supported (compressor=\"{c}\"); save it uncompressed")));
    }
    let ctx = Ctx {
        big: root.attr("byte_order") == Some("BigEndian"),
        header_u64: root.attr("header_type") == Some("UInt64"),
        appended,
    };
    let pieces: Vec<&Tag<'_>> = tags.iter().filter(|t| t.name == b"Piece").collect();
    let Some(piece) = pieces.first() else {
        return Err(ferr("Piece", "no <Piece> element".into()));
    };
    if pieces.len() > 1 {
        return Err(ferr("Piece", format!("{} pieces: only single-piece VTP files are supported", pieces.len())));
    }
    let count = |name: &str| -> Result<u64, ReadError> {
        match piece.attr(name) {
            None => Ok(0),
            Some(s) => s.trim().parse().map_err(|_| ferr("Piece", format!("invalid {name}=\"{s}\""))),
        }
    };
    let n_points = count("NumberOfPoints")?;
    if count("NumberOfStrips")? > 0 {
        return Err(ferr("Strips", "triangle strips are not supported".into()));
    }
    let in_section = |t: &Tag<'_>, section: &[u8]| t.name == b"DataArray" && t.parents.last() == Some(&section);
    let Some(pts) = tags.iter().find(|t| in_section(t, b"Points")) else {
        return Err(ferr("Points", "no <Points> DataArray".into()));
    };
    if let Some(nc) = pts.attr("NumberOfComponents")
        && nc.trim() != "3"
    {
        return Err(ferr("Points", format!("points have NumberOfComponents=\"{nc}\", expected 3")));
    }
    let coords = read_array(pts, &ctx).map_err(|m| ferr("Points", m))?;
    if coords.len() as u64 != n_points.saturating_mul(3) {
        return Err(ferr(
            "Points",
            format!("{} coordinates for NumberOfPoints=\"{n_points}\" (expected {})", coords.len(), n_points.saturating_mul(3)),
        ));
    }
    if n_points > u64::from(u32::MAX) {
        return Err(ferr("Points", "too many points".into()));
    }
    let mut vertices = Vec::with_capacity(coords.len() / 3);
    for (i, c) in coords.chunks_exact(3).enumerate() {
        let p = [c[0], c[1], c[2]];
        if p.iter().any(|x| !x.is_finite()) {
            return Err(ferr("Points", format!("point {i} has a non-finite coordinate {p:?}")));
        }
        vertices.push(p);
    }
    let named = |name: &str| tags.iter().find(|t| in_section(t, b"Polys") && t.attr("Name") == Some(name));
    let (Some(conn_tag), Some(off_tag)) = (named("connectivity"), named("offsets")) else {
        return Err(ferr("Polys", "no <Polys> with 'connectivity' and 'offsets' DataArrays: the file has no polygons".into()));
    };
    let conn = read_array(conn_tag, &ctx).map_err(|m| ferr("Polys/connectivity", m))?;
    let offs = read_array(off_tag, &ctx).map_err(|m| ferr("Polys/offsets", m))?;
    let mut faces = Vec::with_capacity(conn.len() / 3);
    let mut poly: Vec<u32> = Vec::new();
    let mut start = 0usize;
    for (p, &o) in offs.iter().enumerate() {
        if o < start as f64 || o.fract() != 0.0 || o > conn.len() as f64 {
            return Err(ferr(
                "Polys/offsets",
                format!("offset {o} of polygon {p} is invalid (previous {start}, connectivity has {} entries)", conn.len()),
            ));
        }
        let end = o as usize;
        poly.clear();
        for &v in conn.get(start..end).unwrap_or_default() {
            if v < 0.0 || v.fract() != 0.0 || v >= n_points as f64 {
                return Err(ferr(
                    "Polys/connectivity",
                    format!("polygon {p} refers to point {v}, but the piece has {n_points} points (0-based)"),
                ));
            }
            poly.push(v as u32);
        }
        if poly.len() < 3 {
            return Err(ferr("Polys", format!("polygon {p} has {} points; a polygon needs at least 3", poly.len())));
        }
        crate::text::fan(&poly, &mut faces);
        start = end;
    }
    if faces.is_empty() {
        return Err(ferr("Polys", "no polygons".into()));
    }
    build_mesh(path, Location::Field("Polys".into()), vertices, faces)
}

/// Encodes a mesh as ASCII VTK XML PolyData.
pub fn encode_vtp(mesh: &TriMesh) -> Vec<u8> {
    let mut o = Vec::with_capacity(64 * mesh.n_vertices() + 40 * mesh.n_faces() + 1024);
    let _ = write!(
        o,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n",
        mesh.n_vertices(),
        mesh.n_faces()
    );
    for v in mesh.vertices() {
        let _ = writeln!(o, "          {:?} {:?} {:?}", v[0], v[1], v[2]);
    }
    let _ = write!(
        o,
        "        </DataArray>\n      </Points>\n      <Polys>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n"
    );
    for f in mesh.faces() {
        let _ = writeln!(o, "          {} {} {}", f[0], f[1], f[2]);
    }
    let _ = write!(o, "        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for k in 0..mesh.n_faces() {
        let _ = writeln!(o, "          {}", 3 * (k as u64 + 1));
    }
    let _ = write!(o, "        </DataArray>\n      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    o
}

/// Writes a mesh as ASCII VTP (see [`encode_vtp`]).
pub fn write_vtp(path: &Path, mesh: &TriMesh) -> Result<(), WriteError> {
    std::fs::write(path, encode_vtp(mesh)).map_err(|e| WriteError::io(path, e))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn ascii_round_trip_with_polygon() {
        let x = br#"<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="4" NumberOfPolys="1">
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0 0 1 0</DataArray></Points>
<Polys><DataArray type="Int32" Name="connectivity">0 1 2 3</DataArray><DataArray type="Int32" Name="offsets">4</DataArray></Polys>
</Piece></PolyData></VTKFile>"#;
        let m = read_vtp_bytes(x, Path::new("q.vtp")).unwrap();
        assert_eq!(m.faces(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(read_vtp_bytes(&encode_vtp(&m), Path::new("q.vtp")).unwrap(), m);
    }
}
