//! MATLAB `.mat` reader: v5 (incl. compressed) and v7.3 (HDF5).
//!
//! Mesh layout (the original toolbox's): a struct variable `surface` with
//! fields `vertices` (N×3 or 3×N, any numeric class) and `faces` (M×3 or 3×M,
//! 1-based, any numeric class with integral values). Orientation is detected
//! by which dimension is 3; when both are 3 the rows are taken as the items
//! (N×3, MATLAB's `patch` convention). Faces are converted to 0-based; a 0
//! index is an error. Fallbacks, in order: any other struct with fields
//! `vertices` and `faces`, then top-level variables `vertices` and `faces`.
//!
//! v7.3 files are HDF5 with a 512-byte user block; HDF5 stores MATLAB arrays
//! with reversed dimensions (MATLAB 3×N appears as HDF5 N×3); both layouts
//! are read. Read with the pure-Rust `hdf5-reader` (deflate-compressed
//! chunked datasets supported). v4 files, sparse, complex (imaginary part
//! ignored), cell meshes and MATLAB objects are not supported as meshes.
//!
//! Image stacks ([`read_mat_content_bytes`]): the first numeric variable with
//! 2 or 3 dimensions, MATLAB size rows×cols×pages. See [`ImageStack`].

use std::io::Read;
use std::path::Path;

use dynmesh_mesh::TriMesh;

use crate::error::{Location, ReadError, build_mesh};

/// Largest decompressed size of one compressed v5 variable (guards against zip bombs).
const MAX_DECOMPRESSED: u64 = 2 << 30;
/// Deepest struct/cell nesting followed.
const MAX_DEPTH: usize = 32;

/// Reads a mesh from a `.mat` file (see the module docs for the layout).
pub fn read_mat(path: &Path) -> Result<TriMesh, ReadError> {
    let bytes = crate::read_file(path)?;
    read_mat_bytes(&bytes, path)
}

/// Reads a mesh from `.mat` content; `path` is only used in error messages.
pub fn read_mat_bytes(bytes: &[u8], path: &Path) -> Result<TriMesh, ReadError> {
    let vars = load(bytes, path)?;
    match find_mesh(&vars) {
        Some((vname, v, fname, f)) => mesh_from(path, &vname, v, &fname, f),
        None => Err(ReadError::field(
            path,
            "surface",
            format!(
                "no mesh found: expected a struct 'surface' with fields 'vertices' and 'faces' (variables in the file: {})",
                list_names(&vars)
            ),
        )),
    }
}

/// Pixel data of an [`ImageStack`], in TIFF-ready types.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageData {
    /// uint8 / logical arrays.
    U8(Vec<u8>),
    /// uint16 arrays.
    U16(Vec<u16>),
    /// single arrays, and double / other integer classes converted to f32.
    F32(Vec<f32>),
}

/// A 3-D (or 2-D) numeric array of a `.mat` file, laid out for TIFF.
///
/// Axis convention: for a MATLAB array `A` of size rows×cols×pages, page `k`
/// is `A(:,:,k)`; within a page, image row `r` and column `c` hold `A(r,c,k)`
/// (MATLAB's `imshow`/`imwrite` convention: first index = image row). `data`
/// is page-major, then row-major: index `k*rows*cols + r*cols + c`.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageStack {
    /// Variable (or dataset) name.
    pub name: String,
    /// Image height (MATLAB's first dimension).
    pub rows: usize,
    /// Image width (MATLAB's second dimension).
    pub cols: usize,
    /// Number of pages (MATLAB's third dimension, 1 for a 2-D array).
    pub pages: usize,
    /// The samples.
    pub data: ImageData,
}

/// What a `.mat` file holds.
#[derive(Debug, Clone)]
pub enum MatContent {
    /// A `surface` mesh.
    Mesh(TriMesh),
    /// An image stack.
    Image(ImageStack),
}

/// Reads a `.mat` file as a mesh if it holds one, else as an image stack.
pub fn read_mat_content(path: &Path) -> Result<MatContent, ReadError> {
    let bytes = crate::read_file(path)?;
    read_mat_content_bytes(&bytes, path)
}

/// Like [`read_mat_content`], from bytes.
pub fn read_mat_content_bytes(bytes: &[u8], path: &Path) -> Result<MatContent, ReadError> {
    let vars = load(bytes, path)?;
    if let Some((vname, v, fname, f)) = find_mesh(&vars) {
        return mesh_from(path, &vname, v, &fname, f).map(MatContent::Mesh);
    }
    for (name, value) in &vars {
        if let Value::Numeric(a) = value
            && (a.dims.len() == 2 || a.dims.len() == 3)
            && a.dims.iter().all(|&d| d > 0)
        {
            return Ok(MatContent::Image(image_from(name, a)));
        }
    }
    Err(ReadError::field(
        path,
        "surface",
        format!(
            "neither a mesh (struct 'surface' with 'vertices' and 'faces') nor a 2-D/3-D numeric array (variables: {})",
            list_names(&vars)
        ),
    ))
}

// ---------------------------------------------------------------------------
// In-memory representation

/// Numeric samples as read.
#[derive(Debug, Clone)]
enum Samples {
    U8(Vec<u8>),
    U16(Vec<u16>),
    F32(Vec<f32>),
    F64(Vec<f64>),
}

impl Samples {
    fn len(&self) -> usize {
        match self {
            Samples::U8(v) => v.len(),
            Samples::U16(v) => v.len(),
            Samples::F32(v) => v.len(),
            Samples::F64(v) => v.len(),
        }
    }
    fn get(&self, i: usize) -> Option<f64> {
        match self {
            Samples::U8(v) => v.get(i).map(|&x| f64::from(x)),
            Samples::U16(v) => v.get(i).map(|&x| f64::from(x)),
            Samples::F32(v) => v.get(i).map(|&x| f64::from(x)),
            Samples::F64(v) => v.get(i).copied(),
        }
    }
}

/// A numeric array in MATLAB's view: `dims` in MATLAB order, data column-major.
#[derive(Debug, Clone)]
struct NumArray {
    dims: Vec<usize>,
    data: Samples,
}

#[derive(Debug, Clone)]
enum Value {
    Numeric(NumArray),
    /// Struct array: field name → one value per element.
    Struct(Vec<(String, Vec<Value>)>),
    Other(&'static str),
}

fn list_names(vars: &[(String, Value)]) -> String {
    if vars.is_empty() {
        return "none".into();
    }
    vars.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
}

fn struct_field<'a>(fields: &'a [(String, Vec<Value>)], name: &str) -> Option<&'a Value> {
    fields.iter().find(|(n, _)| n == name).and_then(|(_, v)| v.first())
}

/// (vertices field name, vertices, faces field name, faces)
fn from_struct<'a>(name: &str, v: &'a Value) -> Option<(String, &'a Value, String, &'a Value)> {
    if let Value::Struct(fields) = v {
        let vv = struct_field(fields, "vertices")?;
        let ff = struct_field(fields, "faces")?;
        return Some((format!("{name}.vertices"), vv, format!("{name}.faces"), ff));
    }
    None
}

fn find_mesh(vars: &[(String, Value)]) -> Option<(String, &Value, String, &Value)> {
    if let Some((n, v)) = vars.iter().find(|(n, _)| n == "surface")
        && let Some(m) = from_struct(n, v)
    {
        return Some(m);
    }
    for (n, v) in vars {
        if let Some(m) = from_struct(n, v) {
            return Some(m);
        }
    }
    let get = |name: &str| vars.iter().find(|(n, _)| n == name).map(|(_, v)| v);
    match (get("vertices"), get("faces")) {
        (Some(v), Some(f)) => Some(("vertices".into(), v, "faces".into(), f)),
        _ => None,
    }
}

/// Reads an array of triples (N×3 or 3×N) as rows.
fn triples(path: &Path, field: &str, v: &Value) -> Result<Vec<[f64; 3]>, ReadError> {
    let Value::Numeric(a) = v else {
        let what = match v {
            Value::Struct(_) => "a struct",
            Value::Other(w) => w,
            Value::Numeric(_) => "numeric",
        };
        return Err(ReadError::field(path, field, format!("expected a numeric matrix, found {what}")));
    };
    let mut dims: Vec<usize> = a.dims.clone();
    while dims.len() > 2 && dims.last() == Some(&1) {
        dims.pop();
    }
    let (rows, cols) = match dims.as_slice() {
        [r, c] => (*r, *c),
        _ => {
            return Err(ReadError::field(path, field, format!("expected an N×3 or 3×N matrix, found size {:?}", a.dims)));
        }
    };
    if rows.checked_mul(cols) != Some(a.data.len()) {
        return Err(ReadError::field(path, field, "array size does not match its data"));
    }
    let mut out = Vec::new();
    let get = |i: usize| a.data.get(i).unwrap_or(f64::NAN);
    if cols == 3 {
        // N×3, column-major: item i = (d[i], d[i+N], d[i+2N])
        out.reserve(rows);
        for i in 0..rows {
            out.push([get(i), get(i + rows), get(i + 2 * rows)]);
        }
    } else if rows == 3 {
        out.reserve(cols);
        for i in 0..cols {
            out.push([get(3 * i), get(3 * i + 1), get(3 * i + 2)]);
        }
    } else {
        return Err(ReadError::field(path, field, format!("expected an N×3 or 3×N matrix, found {rows}×{cols}")));
    }
    Ok(out)
}

fn mesh_from(path: &Path, vname: &str, v: &Value, fname: &str, f: &Value) -> Result<TriMesh, ReadError> {
    let verts = triples(path, vname, v)?;
    if let Some((i, p)) = verts.iter().enumerate().find(|(_, p)| p.iter().any(|c| !c.is_finite())) {
        return Err(ReadError::field(path, vname, format!("vertex {} has a non-finite coordinate {p:?}", i + 1)));
    }
    let nv = verts.len();
    let tris = triples(path, fname, f)?;
    let mut faces = Vec::with_capacity(tris.len());
    for (k, t) in tris.iter().enumerate() {
        let mut tri = [0u32; 3];
        for (slot, &x) in tri.iter_mut().zip(t) {
            if x == 0.0 {
                return Err(ReadError::field(
                    path,
                    fname,
                    format!("face {} has index 0 (MATLAB indices are 1-based)", k + 1),
                ));
            }
            if x.fract() != 0.0 || x < 1.0 || x > nv as f64 {
                return Err(ReadError::field(
                    path,
                    fname,
                    format!("face {} has index {x}, out of range 1..={nv}", k + 1),
                ));
            }
            *slot = (x as u64 - 1) as u32;
        }
        faces.push(tri);
    }
    if faces.is_empty() || verts.is_empty() {
        return Err(ReadError::field(path, fname, format!("empty mesh ({nv} vertices, {} faces)", faces.len())));
    }
    build_mesh(path, Location::Field(fname.to_string()), verts, faces)
}

fn image_from(name: &str, a: &NumArray) -> ImageStack {
    let rows = a.dims.first().copied().unwrap_or(1);
    let cols = a.dims.get(1).copied().unwrap_or(1);
    let pages = a.dims.get(2).copied().unwrap_or(1);
    let n = rows * cols * pages;
    // column-major (r + c*rows + k*rows*cols) → page-major row-major
    let order = (0..n).map(move |o| {
        let k = o / (rows * cols);
        let rc = o % (rows * cols);
        let (r, c) = (rc / cols, rc % cols);
        r + c * rows + k * rows * cols
    });
    let data = match &a.data {
        Samples::U8(v) => ImageData::U8(order.map(|i| v.get(i).copied().unwrap_or(0)).collect()),
        Samples::U16(v) => ImageData::U16(order.map(|i| v.get(i).copied().unwrap_or(0)).collect()),
        Samples::F32(v) => ImageData::F32(order.map(|i| v.get(i).copied().unwrap_or(0.0)).collect()),
        Samples::F64(v) => ImageData::F32(order.map(|i| v.get(i).copied().unwrap_or(0.0) as f32).collect()),
    };
    ImageStack { name: name.to_string(), rows, cols, pages, data }
}

// ---------------------------------------------------------------------------
// Format detection

fn load(bytes: &[u8], path: &Path) -> Result<Vec<(String, Value)>, ReadError> {
    if bytes.is_empty() {
        return Err(ReadError::byte(path, 0, "the file is empty"));
    }
    let hdf5_magic = b"\x89HDF\r\n\x1a\n";
    if bytes.starts_with(b"MATLAB 7.3") || bytes.get(512..520) == Some(hdf5_magic) || bytes.starts_with(hdf5_magic) {
        return load_v73(bytes, path);
    }
    if bytes.len() < 128 {
        return Err(ReadError::byte(
            path,
            bytes.len() as u64,
            "not a MATLAB v5/v7.3 file: shorter than the 128-byte header (v4 files are not supported)",
        ));
    }
    if !bytes.starts_with(b"MATLAB 5.0 MAT-file") && !matches!(bytes.get(126..128), Some(b"IM" | b"MI")) {
        return Err(ReadError::byte(path, 0, "not a MATLAB v5/v7.3 .mat file (no 'MATLAB' header)"));
    }
    let big = match bytes.get(126..128) {
        Some(b"IM") => false,
        Some(b"MI") => true,
        _ => return Err(ReadError::byte(path, 126, "invalid endian indicator in the MATLAB header")),
    };
    load_v5(bytes, path, big)
}

// ---------------------------------------------------------------------------
// v5

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

struct V5<'a> {
    buf: &'a [u8],
    big: bool,
}

impl<'a> V5<'a> {
    fn u32_at(&self, pos: usize) -> Option<u32> {
        let b = self.buf.get(pos..pos.checked_add(4)?)?;
        let a = [b[0], b[1], b[2], b[3]];
        Some(if self.big { u32::from_be_bytes(a) } else { u32::from_le_bytes(a) })
    }

    /// Reads the data element at `pos`: (type, data, next position).
    fn element(&self, pos: usize) -> Result<(u32, &'a [u8], usize), String> {
        let first = self.u32_at(pos).ok_or_else(|| format!("truncated data element tag at offset {pos}"))?;
        if first >> 16 != 0 {
            // small data element: 2-byte size, 2-byte type, 4 bytes data
            let n = (first >> 16) as usize;
            let ty = first & 0xffff;
            if n > 4 {
                return Err(format!("invalid small data element size {n} at offset {pos}"));
            }
            let data = self.buf.get(pos + 4..pos + 4 + n).ok_or_else(|| format!("truncated data element at offset {pos}"))?;
            Ok((ty, data, (pos + 8).min(self.buf.len())))
        } else {
            let n = self.u32_at(pos + 4).ok_or_else(|| format!("truncated data element tag at offset {pos}"))? as usize;
            let start = pos + 8;
            let data = self.buf.get(start..start.saturating_add(n)).ok_or_else(|| {
                format!("truncated data element at offset {pos}: needs {n} bytes, {} left", self.buf.len().saturating_sub(start))
            })?;
            let padded = if first == MI_COMPRESSED { n } else { n.div_ceil(8) * 8 };
            Ok((first, data, start.saturating_add(padded).min(self.buf.len())))
        }
    }

    fn numbers(&self, ty: u32, data: &[u8]) -> Result<Vec<f64>, String> {
        let big = self.big;
        macro_rules! conv {
            ($t:ty, $n:literal) => {
                data.chunks_exact($n)
                    .map(|c| {
                        let mut a = [0u8; $n];
                        a.copy_from_slice(c);
                        (if big { <$t>::from_be_bytes(a) } else { <$t>::from_le_bytes(a) }) as f64
                    })
                    .collect()
            };
        }
        Ok(match ty {
            MI_INT8 => data.iter().map(|&b| f64::from(b as i8)).collect(),
            MI_UINT8 => data.iter().map(|&b| f64::from(b)).collect(),
            MI_INT16 => conv!(i16, 2),
            MI_UINT16 => conv!(u16, 2),
            MI_INT32 => conv!(i32, 4),
            MI_UINT32 => conv!(u32, 4),
            MI_SINGLE => conv!(f32, 4),
            MI_DOUBLE => conv!(f64, 8),
            MI_INT64 => conv!(i64, 8),
            MI_UINT64 => conv!(u64, 8),
            other => return Err(format!("unsupported numeric data type {other}")),
        })
    }

    /// Parses the content of a miMATRIX element: (name, value).
    fn matrix(&self, content: &'a [u8], depth: usize) -> Result<(String, Value), String> {
        if depth > MAX_DEPTH {
            return Err("structs/cells nested too deeply".into());
        }
        if content.is_empty() {
            return Ok((String::new(), Value::Other("an empty array")));
        }
        let sub = V5 { buf: content, big: self.big };
        let (_, flags, p) = sub.element(0)?;
        let flags = sub_u32(flags, self.big).ok_or("array flags element too short")?;
        let class = flags & 0xff;
        let logical = flags & 0x200 != 0;
        let (dty, dims_raw, p) = sub.element(p)?;
        if dty != MI_INT32 {
            return Err("invalid dimensions element".into());
        }
        let dims: Vec<usize> = sub.numbers(MI_INT32, dims_raw)?.iter().map(|&d| d.max(0.0) as usize).collect();
        let (_, name_raw, mut p) = sub.element(p)?;
        let name = String::from_utf8_lossy(name_raw).trim_end_matches('\0').to_string();
        let count = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or("array dimensions overflow")?;
        let value = match class {
            1 => {
                // cell: not used for meshes; skip its elements
                Value::Other("a cell array")
            }
            2 => {
                let (_, len_raw, q) = sub.element(p)?;
                let flen = sub.numbers(MI_INT32, len_raw)?.first().copied().unwrap_or(0.0) as usize;
                let (_, names_raw, q) = sub.element(q)?;
                p = q;
                if flen == 0 {
                    return Ok((name, Value::Struct(Vec::new())));
                }
                let names: Vec<String> = names_raw
                    .chunks(flen)
                    .map(|c| String::from_utf8_lossy(c).trim_end_matches('\0').to_string())
                    .collect();
                // each field value takes at least an 8-byte tag
                if count.saturating_mul(names.len()).saturating_mul(8) > content.len() {
                    return Err(format!("struct '{name}' claims {count} elements, more than the data can hold"));
                }
                let mut fields: Vec<(String, Vec<Value>)> = names.iter().map(|n| (n.clone(), Vec::new())).collect();
                for _ in 0..count {
                    for (fname, vals) in fields.iter_mut() {
                        let (ty, data, q) = sub.element(p)?;
                        p = q;
                        if ty != MI_MATRIX {
                            return Err(format!("struct field '{fname}' is not a matrix element"));
                        }
                        let (_, v) = sub.matrix(data, depth + 1).map_err(|e| format!("in field '{fname}': {e}"))?;
                        vals.push(v);
                    }
                }
                Value::Struct(fields)
            }
            3 => Value::Other("a MATLAB object"),
            4 => Value::Other("a char array"),
            5 => Value::Other("a sparse array"),
            6..=15 => {
                let (ty, real, _) = sub.element(p)?;
                let vals = sub.numbers(ty, real)?;
                if vals.len() != count {
                    return Err(format!("array '{name}' has {} values for size {dims:?}", vals.len()));
                }
                let data = match class {
                    9 => Samples::U8(vals.iter().map(|&x| x as u8).collect()),
                    11 => Samples::U16(vals.iter().map(|&x| x as u16).collect()),
                    7 => Samples::F32(vals.iter().map(|&x| x as f32).collect()),
                    _ if logical => Samples::U8(vals.iter().map(|&x| x as u8).collect()),
                    _ => Samples::F64(vals),
                };
                Value::Numeric(NumArray { dims, data })
            }
            _ => Value::Other("an unsupported MATLAB class"),
        };
        Ok((name, value))
    }
}

fn sub_u32(b: &[u8], big: bool) -> Option<u32> {
    let b = b.get(..4)?;
    let a = [b[0], b[1], b[2], b[3]];
    Some(if big { u32::from_be_bytes(a) } else { u32::from_le_bytes(a) })
}

fn load_v5(bytes: &[u8], path: &Path, big: bool) -> Result<Vec<(String, Value)>, ReadError> {
    let top = V5 { buf: bytes, big };
    let mut vars = Vec::new();
    let mut pos = 128usize;
    while pos < bytes.len() {
        if bytes.len() - pos < 8 && bytes.get(pos..).is_some_and(|r| r.iter().all(|&b| b == 0)) {
            break; // trailing padding
        }
        let (ty, data, next) = top.element(pos).map_err(|m| ReadError::byte(path, pos as u64, m))?;
        let elem_err = |m: String| ReadError::byte(path, pos as u64, m);
        match ty {
            MI_MATRIX => {
                let (name, value) = top.matrix(data, 0).map_err(elem_err)?;
                vars.push((name, value));
            }
            MI_COMPRESSED => {
                let mut out = Vec::new();
                flate2::read::ZlibDecoder::new(data)
                    .take(MAX_DECOMPRESSED + 1)
                    .read_to_end(&mut out)
                    .map_err(|e| elem_err(format!("cannot decompress variable: {e}")))?;
                if out.len() as u64 > MAX_DECOMPRESSED {
                    return Err(elem_err("variable larger than 2 GiB once decompressed".into()));
                }
                let inner = V5 { buf: &out, big };
                let (ity, idata, _) = inner.element(0).map_err(|m| elem_err(format!("in compressed variable: {m}")))?;
                if ity == MI_MATRIX {
                    let (name, value) = inner.matrix(idata, 0).map_err(|m| elem_err(format!("in compressed variable: {m}")))?;
                    vars.push((name, value));
                }
            }
            _ => {}
        }
        if next <= pos {
            break;
        }
        pos = next;
    }
    Ok(vars)
}

// ---------------------------------------------------------------------------
// v7.3 (HDF5)

fn load_v73(bytes: &[u8], path: &Path) -> Result<Vec<(String, Value)>, ReadError> {
    // hdf5-reader is expected not to panic on corrupt input; guard anyway.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| load_v73_inner(bytes)));
    match result {
        Ok(Ok(vars)) => Ok(vars),
        Ok(Err((field, msg))) => Err(ReadError::field(path, field, msg)),
        Err(_) => Err(ReadError::field(path, "/", "corrupt HDF5 structure (the HDF5 decoder failed)")),
    }
}

type H5Err = (String, String);

fn load_v73_inner(bytes: &[u8]) -> Result<Vec<(String, Value)>, H5Err> {
    let file = hdf5_reader::Hdf5File::from_bytes(bytes)
        .map_err(|e| ("/".to_string(), format!("not a readable MATLAB v7.3 (HDF5) file: {e}")))?;
    let root = file.root_group().map_err(|e| ("/".to_string(), e.to_string()))?;
    read_group(&root, "", 0)
}

fn read_group(g: &hdf5_reader::group::Group, prefix: &str, depth: usize) -> Result<Vec<(String, Value)>, H5Err> {
    let gname = if prefix.is_empty() { "/".to_string() } else { prefix.to_string() };
    let (groups, datasets) = g.members().map_err(|e| (gname.clone(), e.to_string()))?;
    let mut vars = Vec::new();
    for ds in datasets {
        let name = ds.name().rsplit('/').next().unwrap_or("").to_string();
        let full = format!("{prefix}/{name}");
        let value = read_dataset(&ds).map_err(|m| (full.clone(), m))?;
        vars.push((name, value));
    }
    for sub in groups {
        let name = sub.name().rsplit('/').next().unwrap_or("").to_string();
        if name.starts_with('#') || depth >= MAX_DEPTH {
            continue; // #refs#, #subsystem#
        }
        let full = format!("{prefix}/{name}");
        let fields = read_group(&sub, &full, depth + 1)?;
        vars.push((name, Value::Struct(fields.into_iter().map(|(n, v)| (n, vec![v])).collect())));
    }
    Ok(vars)
}

fn read_dataset(ds: &hdf5_reader::Dataset) -> Result<Value, String> {
    use hdf5_reader::Datatype as D;
    let shape: Vec<usize> = ds.shape().iter().map(|&d| usize::try_from(d).unwrap_or(usize::MAX)).collect();
    let count = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or("dataset too large")?;
    // MATLAB dims are the HDF5 dims reversed; HDF5 row-major == MATLAB column-major.
    let mut dims: Vec<usize> = shape.iter().rev().copied().collect();
    if dims.len() == 1 {
        dims.push(1);
    }
    if is_empty_marker(ds) {
        return Ok(Value::Other("an empty array"));
    }
    let elem = match ds.dtype() {
        D::FloatingPoint { size, .. } | D::FixedPoint { size, .. } => u64::from(*size),
        _ => 8,
    };
    if (count as u64).saturating_mul(elem) > MAX_DECOMPRESSED {
        return Err(format!("dataset of shape {shape:?} is larger than 2 GiB"));
    }
    macro_rules! read {
        ($t:ty) => {{
            let mut v: Vec<$t> = vec![<$t>::default(); count];
            ds.read_into(&mut v).map_err(|e| e.to_string())?;
            v
        }};
    }
    let data = match ds.dtype() {
        D::FloatingPoint { size: 8, .. } => Samples::F64(read!(f64)),
        D::FloatingPoint { size: 4, .. } => Samples::F32(read!(f32)),
        D::FixedPoint { size: 1, signed: false, .. } => Samples::U8(read!(u8)),
        D::FixedPoint { size: 2, signed: false, .. } => Samples::U16(read!(u16)),
        D::FixedPoint { size: 1, signed: true, .. } => Samples::F64(read!(i8).into_iter().map(f64::from).collect()),
        D::FixedPoint { size: 2, signed: true, .. } => Samples::F64(read!(i16).into_iter().map(f64::from).collect()),
        D::FixedPoint { size: 4, signed: true, .. } => Samples::F64(read!(i32).into_iter().map(f64::from).collect()),
        D::FixedPoint { size: 4, signed: false, .. } => Samples::F64(read!(u32).into_iter().map(f64::from).collect()),
        D::FixedPoint { size: 8, signed: true, .. } => Samples::F64(read!(i64).into_iter().map(|x| x as f64).collect()),
        D::FixedPoint { size: 8, signed: false, .. } => Samples::F64(read!(u64).into_iter().map(|x| x as f64).collect()),
        D::Reference { .. } => return Ok(Value::Other("a cell array")),
        D::Compound { .. } => return Ok(Value::Other("a complex or compound array")),
        _ => return Ok(Value::Other("a non-numeric array")),
    };
    Ok(Value::Numeric(NumArray { dims, data }))
}

fn is_empty_marker(ds: &hdf5_reader::Dataset) -> bool {
    ds.attributes().iter().any(|a| a.name == "MATLAB_empty")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn triples_accepts_both_orientations() {
        let p = Path::new("t.mat");
        // MATLAB 2×3 (N×3), column-major
        let a = Value::Numeric(NumArray { dims: vec![2, 3], data: Samples::F64(vec![1.0, 4.0, 2.0, 5.0, 3.0, 6.0]) });
        assert_eq!(triples(p, "v", &a).unwrap(), vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        // MATLAB 3×2 (3×N)
        let b = Value::Numeric(NumArray { dims: vec![3, 2], data: Samples::F64(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) });
        assert_eq!(triples(p, "v", &b).unwrap(), vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        let c = Value::Numeric(NumArray { dims: vec![2, 2], data: Samples::F64(vec![0.0; 4]) });
        assert!(triples(p, "surface.vertices", &c).unwrap_err().to_string().contains("[surface.vertices]"));
    }

    #[test]
    fn short_files_are_errors() {
        for b in [&b""[..], b"MATLAB 5.0", b"\x89HDF\r\n\x1a\n"] {
            let e = read_mat_bytes(b, Path::new("s.mat")).unwrap_err();
            assert!(e.to_string().starts_with("s.mat"), "{e}");
        }
    }
}
