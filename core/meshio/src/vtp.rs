//! VTK XML PolyData (`.vtp`) reader and ASCII writer, with point data.
//!
//! Reads the first `<Piece>`: `<Points>` (a 3-component DataArray) and
//! `<Polys>` (`connectivity` and `offsets` DataArrays), polygons
//! fan-triangulated (v0, vi, vi+1), indices 0-based as in the file.
//! DataArray formats: `ascii`, `binary` (base64, with a UInt32 or UInt64 —
//! `header_type` — byte-count header) and `appended` (raw or base64
//! `<AppendedData>`), any numeric `type`, either `byte_order`.
//! Not supported (clear errors): compressed files (`compressor=`), triangle
//! strips, several pieces. `Verts`, `Lines` and cell data are ignored.
//!
//! Point data (`<PointData>` DataArrays) is read by [`read_vtp_point_data`]
//! and [`read_vtp_with_point_data`] as `(name, components, values)` with the
//! values point-major (the components of point 0, then of point 1, …) and
//! converted to `f64`; [`read_vtp`] ignores it.
//!
//! The writer produces ASCII XML that ParaView opens: Points as Float64,
//! connectivity/offsets as Int64, point data ([`encode_vtp_with_fields`]) as
//! Float64 arrays written with the shortest round-trip formatting, so values
//! read back bit-exactly. An array holding NaN or ±∞ (which VTK's ASCII
//! parser does not accept) is written as a base64 `binary` array instead,
//! still exact.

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

/// Replaces the five predefined XML entities and numeric character
/// references (`&#10;`, `&#xA;`); anything else is kept as written.
fn unescape(v: &[u8]) -> String {
    let s = String::from_utf8_lossy(v);
    if !s.contains('&') {
        return s.into_owned();
    }
    let mut out = String::with_capacity(s.len());
    let mut rest: &str = &s;
    while let Some(p) = rest.find('&') {
        out.push_str(rest.get(..p).unwrap_or_default());
        rest = rest.get(p..).unwrap_or_default();
        let entity = rest.find(';').and_then(|e| rest.get(1..e).map(|name| (name, e)));
        let decoded = entity.and_then(|(name, e)| {
            let c = match name {
                "lt" => Some('<'),
                "gt" => Some('>'),
                "quot" => Some('"'),
                "apos" => Some('\''),
                "amp" => Some('&'),
                _ => {
                    let code = match name.strip_prefix("#x").or_else(|| name.strip_prefix("#X")) {
                        Some(hex) => u32::from_str_radix(hex, 16).ok(),
                        None => name.strip_prefix('#').and_then(|d| d.parse().ok()),
                    };
                    code.and_then(char::from_u32)
                }
            };
            c.map(|c| (c, e))
        });
        match decoded {
            Some((c, e)) => {
                out.push(c);
                rest = rest.get(e + 1..).unwrap_or_default();
            }
            None => {
                out.push('&');
                rest = rest.get(1..).unwrap_or_default();
            }
        }
    }
    out.push_str(rest);
    out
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
            if memchr::memmem::find(body, b"</DataArray").is_none() {
                return Err("unterminated <DataArray>".into());
            }
            // The data ends at the first child element (VTK 9 writes
            // <InformationKey> elements after the values) or the end tag.
            let end = memchr::memchr(b'<', body).unwrap_or(body.len());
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

/// A point-data array: its `Name`, its `NumberOfComponents` and its values,
/// point-major (`values.len() == n_points * components`).
pub type VtpPointArray = (String, usize, Vec<f64>);

/// The scanned XML of a VTP file: its tags, the data context and its piece.
struct Doc<'a> {
    tags: Vec<Tag<'a>>,
    ctx: Ctx<'a>,
    piece: usize,
    n_points: u64,
}

/// Splits off appended data, scans the XML and checks the root and the piece.
fn parse_doc<'a>(bytes: &'a [u8], path: &Path) -> Result<Doc<'a>, ReadError> {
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
    let pieces: Vec<usize> = tags.iter().enumerate().filter(|(_, t)| t.name == b"Piece").map(|(i, _)| i).collect();
    let Some(&piece) = pieces.first() else {
        return Err(ferr("Piece", "no <Piece> element".into()));
    };
    if pieces.len() > 1 {
        return Err(ferr("Piece", format!("{} pieces: only single-piece VTP files are supported", pieces.len())));
    }
    let n_points = match tags.get(piece).and_then(|t| t.attr("NumberOfPoints")) {
        None => 0,
        Some(s) => s.trim().parse().map_err(|_| ferr("Piece", format!("invalid NumberOfPoints=\"{s}\"")))?,
    };
    Ok(Doc { tags, ctx, piece, n_points })
}

/// True for a DataArray directly inside the element `section`.
fn in_section(t: &Tag<'_>, section: &[u8]) -> bool {
    t.name == b"DataArray" && t.parents.last() == Some(&section)
}

/// Parses VTP content; `path` is only used in error messages.
pub fn read_vtp_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    let doc = parse_doc(bytes, path)?;
    mesh_from_doc(&doc, path)
}

/// Reads the `<PointData>` arrays of a VTP file (see [`VtpPointArray`]), in
/// file order. A file without point data gives an empty list.
pub fn read_vtp_point_data(path: &Path) -> Result<Vec<VtpPointArray>, ReadError> {
    let bytes = crate::read_file(path)?;
    read_vtp_point_data_bytes(&bytes, path)
}

/// [`read_vtp_point_data`] on content; `path` is only used in error messages.
pub fn read_vtp_point_data_bytes(bytes: &[u8], path: &Path) -> Result<Vec<VtpPointArray>, ReadError> {
    let doc = parse_doc(bytes, path)?;
    point_data_from_doc(&doc, path)
}

/// Reads the mesh and the point data of a VTP file in one pass.
pub fn read_vtp_with_point_data(path: &Path) -> Result<(TriMesh, Vec<VtpPointArray>), ReadError> {
    let bytes = crate::read_file(path)?;
    read_vtp_with_point_data_bytes(&bytes, path)
}

/// [`read_vtp_with_point_data`] on content; `path` is only used in error
/// messages.
pub fn read_vtp_with_point_data_bytes(bytes: &[u8], path: &Path) -> Result<(TriMesh, Vec<VtpPointArray>), ReadError> {
    let doc = parse_doc(bytes, path)?;
    Ok((mesh_from_doc(&doc, path)?, point_data_from_doc(&doc, path)?))
}

fn point_data_from_doc(doc: &Doc<'_>, path: &Path) -> Result<Vec<VtpPointArray>, ReadError> {
    let mut out = Vec::new();
    for (k, tag) in doc.tags.iter().filter(|t| in_section(t, b"PointData")).enumerate() {
        let name = tag.attr("Name").map_or_else(|| format!("PointData_{k}"), str::to_string);
        let field = format!("PointData/{name}");
        let components = match tag.attr("NumberOfComponents") {
            None => 1,
            Some(s) => match s.trim().parse::<usize>() {
                Ok(c) if c > 0 => c,
                _ => return Err(ReadError::field(path, field, format!("invalid NumberOfComponents=\"{s}\""))),
            },
        };
        let values = read_array(tag, &doc.ctx).map_err(|m| ReadError::field(path, field.clone(), m))?;
        let expected = doc.n_points.saturating_mul(components as u64);
        if values.len() as u64 != expected {
            return Err(ReadError::field(
                path,
                field,
                format!(
                    "{} values for NumberOfPoints=\"{}\" with {components} component(s) (expected {expected})",
                    values.len(),
                    doc.n_points
                ),
            ));
        }
        out.push((name, components, values));
    }
    Ok(out)
}

fn mesh_from_doc(doc: &Doc<'_>, path: &Path) -> Result<TriMesh, ReadError> {
    let ferr = |field: &str, msg: String| ReadError::field(path, field, msg);
    let (tags, ctx, n_points) = (&doc.tags, &doc.ctx, doc.n_points);
    let Some(piece) = tags.get(doc.piece) else {
        return Err(ferr("Piece", "no <Piece> element".into()));
    };
    let count = |name: &str| -> Result<u64, ReadError> {
        match piece.attr(name) {
            None => Ok(0),
            Some(s) => s.trim().parse().map_err(|_| ferr("Piece", format!("invalid {name}=\"{s}\""))),
        }
    };
    if count("NumberOfStrips")? > 0 {
        return Err(ferr("Strips", "triangle strips are not supported".into()));
    }
    let Some(pts) = tags.iter().find(|t| in_section(t, b"Points")) else {
        return Err(ferr("Points", "no <Points> DataArray".into()));
    };
    if let Some(nc) = pts.attr("NumberOfComponents")
        && nc.trim() != "3"
    {
        return Err(ferr("Points", format!("points have NumberOfComponents=\"{nc}\", expected 3")));
    }
    let coords = read_array(pts, ctx).map_err(|m| ferr("Points", m))?;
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
    let conn = read_array(conn_tag, ctx).map_err(|m| ferr("Polys/connectivity", m))?;
    let offs = read_array(off_tag, ctx).map_err(|m| ferr("Polys/offsets", m))?;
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

/// Why point data cannot be written: the array it concerns and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("point data array '{name}': {message}")]
pub struct PointDataError {
    /// The array's name.
    pub name: String,
    /// What is wrong, for a human.
    pub message: String,
}

/// Encodes a mesh as ASCII VTK XML PolyData.
pub fn encode_vtp(mesh: &TriMesh) -> Vec<u8> {
    encode(mesh, &[])
}

/// Encodes a mesh and point data as VTK XML PolyData (ParaView-compatible).
///
/// Each entry of `fields` is `(name, components, values)`, values point-major
/// (`values.len() == n_vertices * components`, `components >= 1`). Arrays are
/// written as `Float64` DataArrays inside `<PointData>` (with
/// `NumberOfComponents` when it is not 1), in ASCII with the shortest
/// round-trip formatting; an array holding NaN or ±∞ is written as base64
/// `binary` instead. The first 1-component array is marked as the active
/// `Scalars` and the first 3-component one as the active `Vectors`.
///
/// Fails when a name is empty or repeated or a length does not match.
pub fn encode_vtp_with_fields(mesh: &TriMesh, fields: &[(&str, usize, &[f64])]) -> Result<Vec<u8>, PointDataError> {
    let n = mesh.n_vertices();
    let err = |name: &str, message: String| PointDataError { name: name.to_string(), message };
    for (k, &(name, components, values)) in fields.iter().enumerate() {
        if name.is_empty() {
            return Err(err(name, "the name is empty".into()));
        }
        if fields.get(..k).unwrap_or_default().iter().any(|f| f.0 == name) {
            return Err(err(name, "the name is used twice".into()));
        }
        if components == 0 {
            return Err(err(name, "0 components".into()));
        }
        if Some(values.len()) != n.checked_mul(components) {
            return Err(err(
                name,
                format!(
                    "{} values, but the mesh has {n} vertices × {components} component(s) = {}",
                    values.len(),
                    n * components
                ),
            ));
        }
    }
    Ok(encode(mesh, fields))
}

/// Writes a mesh and point data as VTP (see [`encode_vtp_with_fields`]).
pub fn write_vtp_with_fields(path: &Path, mesh: &TriMesh, fields: &[(&str, usize, &[f64])]) -> Result<(), WriteError> {
    let bytes = encode_vtp_with_fields(mesh, fields)
        .map_err(|e| WriteError::Invalid { path: path.to_path_buf(), message: e.to_string() })?;
    std::fs::write(path, bytes).map_err(|e| WriteError::io(path, e))
}

/// Escapes a string for an XML attribute value.
fn escape_attr(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            '\n' => o.push_str("&#10;"),
            '\r' => o.push_str("&#13;"),
            '\t' => o.push_str("&#9;"),
            c => o.push(c),
        }
    }
    o
}

/// One point-data DataArray (lengths already checked).
fn encode_point_array(o: &mut Vec<u8>, name: &str, components: usize, values: &[f64]) {
    let nc = if components == 1 { String::new() } else { format!(" NumberOfComponents=\"{components}\"") };
    let name = escape_attr(name);
    if values.iter().all(|v| v.is_finite()) {
        let _ = writeln!(o, "        <DataArray type=\"Float64\" Name=\"{name}\"{nc} format=\"ascii\">");
        let per_line = (6 / components).max(1) * components;
        for line in values.chunks(per_line) {
            o.extend_from_slice(b"          ");
            for (k, v) in line.iter().enumerate() {
                if k > 0 {
                    o.push(b' ');
                }
                let _ = write!(o, "{v:?}");
            }
            o.push(b'\n');
        }
    } else {
        // VTK's ASCII parser rejects nan/inf: keep the exact bits in base64.
        let _ = writeln!(o, "        <DataArray type=\"Float64\" Name=\"{name}\"{nc} format=\"binary\">");
        let mut raw = Vec::with_capacity(8 + 8 * values.len());
        raw.extend_from_slice(&(8 * values.len() as u64).to_le_bytes());
        for v in values {
            raw.extend_from_slice(&v.to_le_bytes());
        }
        o.extend_from_slice(b"          ");
        o.extend_from_slice(base64::engine::general_purpose::STANDARD.encode(&raw).as_bytes());
        o.push(b'\n');
    }
    o.extend_from_slice(b"        </DataArray>\n");
}

/// The XML text (fields already validated).
fn encode(mesh: &TriMesh, fields: &[(&str, usize, &[f64])]) -> Vec<u8> {
    let field_bytes: usize = fields.iter().map(|f| 24 * f.2.len() + 128).sum();
    let mut o = Vec::with_capacity(64 * mesh.n_vertices() + 40 * mesh.n_faces() + field_bytes + 1024);
    let _ = write!(
        o,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <PolyData>\n    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">\n",
        mesh.n_vertices(),
        mesh.n_faces()
    );
    if !fields.is_empty() {
        o.extend_from_slice(b"      <PointData");
        if let Some(f) = fields.iter().find(|f| f.1 == 1) {
            let _ = write!(o, " Scalars=\"{}\"", escape_attr(f.0));
        }
        if let Some(f) = fields.iter().find(|f| f.1 == 3) {
            let _ = write!(o, " Vectors=\"{}\"", escape_attr(f.0));
        }
        o.extend_from_slice(b">\n");
        for &(name, components, values) in fields {
            encode_point_array(&mut o, name, components, values);
        }
        o.extend_from_slice(b"      </PointData>\n");
    }
    let _ = write!(
        o,
        "      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">\n"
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

    fn tet() -> TriMesh {
        TriMesh::new(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        )
        .unwrap()
    }

    #[test]
    fn point_data_round_trip_is_bit_exact() {
        let m = tet();
        let s = [0.1, 1.0 / 3.0, -2.5e-300, 7.0];
        let v = [0.1, 0.2, 0.3, 1e20, -1e-20, 0.0, -0.0, 5.0, 6.0, f64::MIN_POSITIVE, f64::MAX, 2.0f64.sqrt()];
        let bytes = encode_vtp_with_fields(&m, &[("conc & <c>", 1, &s), ("velocity", 3, &v)]).unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.contains("<PointData Scalars=\"conc &amp; &lt;c&gt;\" Vectors=\"velocity\">"));
        assert!(text.contains("NumberOfComponents=\"3\" format=\"ascii\""));
        let (mesh, data) = read_vtp_with_point_data_bytes(&bytes, Path::new("f.vtp")).unwrap();
        assert_eq!(mesh, m);
        assert_eq!(data.len(), 2);
        assert_eq!(data[0].0, "conc & <c>");
        assert_eq!(data[0].1, 1);
        assert_eq!(data[1].1, 3);
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&data[0].2), bits(&s));
        assert_eq!(bits(&data[1].2), bits(&v));
        // The plain reader ignores the point data.
        assert_eq!(read_vtp_bytes(&bytes, Path::new("f.vtp")).unwrap(), m);
        assert!(read_vtp_point_data_bytes(&encode_vtp(&m), Path::new("f.vtp")).unwrap().is_empty());
    }

    #[test]
    fn non_finite_point_data_is_written_in_binary() {
        let m = tet();
        let s = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1.5];
        let bytes = encode_vtp_with_fields(&m, &[("h", 1, &s)]).unwrap();
        assert!(String::from_utf8_lossy(&bytes).contains("Name=\"h\" format=\"binary\""));
        let data = read_vtp_point_data_bytes(&bytes, Path::new("f.vtp")).unwrap();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&data[0].2), bits(&s));
    }

    #[test]
    fn ascii_nan_and_inf_tokens_are_read() {
        let x = br#"<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<PointData><DataArray type="Float32" Name="a" format="ascii">nan inf -inf</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0</DataArray></Points>
<Polys><DataArray type="Int32" Name="connectivity">0 1 2</DataArray><DataArray type="Int32" Name="offsets">3</DataArray></Polys>
</Piece></PolyData></VTKFile>"#;
        let d = read_vtp_point_data_bytes(x, Path::new("q.vtp")).unwrap();
        assert!(d[0].2[0].is_nan());
        assert_eq!(&d[0].2[1..], &[f64::INFINITY, f64::NEG_INFINITY]);
    }

    #[test]
    fn appended_and_binary_point_data_are_read() {
        use base64::Engine as _;
        let enc = |vals: &[f64]| {
            let mut raw = (8 * vals.len() as u32).to_le_bytes().to_vec();
            vals.iter().for_each(|v| raw.extend(v.to_le_bytes()));
            raw
        };
        let pts = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0];
        let vel = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0];
        let b64 = base64::engine::general_purpose::STANDARD.encode(enc(&[0.5, 0.25, 0.125]));
        let mut appended = enc(&pts);
        let off = appended.len();
        appended.extend(enc(&vel));
        let mut x = format!(
            r#"<VTKFile type="PolyData" header_type="UInt32"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<PointData><DataArray type="Float64" Name="s" format="binary">{b64}</DataArray>
<DataArray type="Float64" Name="v" NumberOfComponents="3" format="appended" offset="{off}"/></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="appended" offset="0"/></Points>
<Polys><DataArray type="Int32" Name="connectivity">0 1 2</DataArray><DataArray type="Int32" Name="offsets">3</DataArray></Polys>
</Piece></PolyData><AppendedData encoding="raw">_"#
        )
        .into_bytes();
        x.extend(appended);
        x.extend(b"</AppendedData></VTKFile>");
        let (m, d) = read_vtp_with_point_data_bytes(&x, Path::new("a.vtp")).unwrap();
        assert_eq!(m.n_vertices(), 3);
        assert_eq!(d, vec![("s".to_string(), 1, vec![0.5, 0.25, 0.125]), ("v".to_string(), 3, vel.to_vec())]);
    }

    #[test]
    fn bad_point_data_is_reported() {
        let m = tet();
        let e = encode_vtp_with_fields(&m, &[("c", 1, &[1.0, 2.0])]).unwrap_err();
        assert_eq!(e.name, "c");
        assert!(e.message.contains("2 values"), "{e}");
        assert!(encode_vtp_with_fields(&m, &[("", 1, &[0.0; 4])]).is_err());
        assert!(encode_vtp_with_fields(&m, &[("a", 1, &[0.0; 4]), ("a", 1, &[0.0; 4])]).is_err());
        let x = br#"<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<PointData><DataArray type="Float64" Name="short" format="ascii">1 2</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0</DataArray></Points>
<Polys><DataArray type="Int32" Name="connectivity">0 1 2</DataArray><DataArray type="Int32" Name="offsets">3</DataArray></Polys>
</Piece></PolyData></VTKFile>"#;
        let e = read_vtp_point_data_bytes(x, Path::new("q.vtp")).unwrap_err().to_string();
        assert!(e.contains("q.vtp") && e.contains("PointData/short") && e.contains("2 values"), "{e}");
    }

    #[test]
    fn attribute_entities_are_decoded() {
        assert_eq!(unescape(b"a&amp;lt;b &#10;&#x41;&bogus; &"), "a&lt;b \nA&bogus; &");
    }

    #[test]
    fn information_keys_after_the_values_are_skipped() {
        // As VTK 9's vtkXMLPolyDataWriter writes 3-component arrays.
        let x = br#"<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1">
<PointData><DataArray type="Float64" Name="v" NumberOfComponents="3" format="ascii" RangeMin="0" RangeMax="1">
1 2 3 4 5 6 7 8 9
<InformationKey name="L2_NORM_RANGE" location="vtkDataArray" length="2"><Value index="0">
1
</Value><Value index="1">2</Value></InformationKey>
</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 1 1 0
<InformationKey name="L2_NORM_RANGE" location="vtkDataArray" length="2"><Value index="0">0</Value></InformationKey>
</DataArray></Points>
<Polys><DataArray type="Int32" Name="connectivity">0 1 2</DataArray><DataArray type="Int32" Name="offsets">3</DataArray></Polys>
</Piece></PolyData></VTKFile>"#;
        assert_eq!(read_vtp_bytes(x, Path::new("k.vtp")).unwrap().vertices()[2], [1.0, 1.0, 0.0]);
        let d = read_vtp_point_data_bytes(x, Path::new("k.vtp")).unwrap();
        assert_eq!(d, vec![("v".to_string(), 3, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])]);
    }
}
