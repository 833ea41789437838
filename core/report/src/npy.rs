//! NumPy `.npy` files (format versions 1.0, 2.0 and 3.0), read and write, and
//! uncompressed `.npz` archives, read and write.
//!
//! The Python toolbox stores vertex indices (`sources.npy`, `source_sink.npy`,
//! `vert_ref_geo.npy`) and landmark pairs as `.npy` files. Plain numeric arrays
//! are read directly; numpy *object* arrays (dtype `|O`) are stored as a pickle
//! of the array, which is decoded by a small, safe pickle reader (the private
//! `pickle` module): it never executes anything and only recognises the few
//! globals numpy itself uses (any other global is an error naming it).
//!
//! Arrays are always returned in C order (a `fortran_order` file is
//! transposed on read). Every numeric dtype maps to [`NpyArray::F64`] (floats)
//! or [`NpyArray::I64`] (integers; an unsigned value above `i64::MAX` is an
//! error), booleans to [`NpyArray::Bool`].

use std::path::Path;

use crate::{ReportError, create_parent};

/// A numpy array, in C (row-major) order.
#[derive(Debug, Clone, PartialEq)]
pub enum NpyArray {
    /// Any float dtype (`f2`, `f4`, `f8`, either byte order).
    F64 { shape: Vec<usize>, data: Vec<f64> },
    /// Any integer dtype (`i1`..`i8`, `u1`..`u8`, either byte order).
    I64 { shape: Vec<usize>, data: Vec<i64> },
    /// `b1`.
    Bool { shape: Vec<usize>, data: Vec<bool> },
    /// `|O`: one Python value per element.
    Object {
        shape: Vec<usize>,
        items: Vec<PyValue>,
    },
}

/// A Python value held by an object array.
#[derive(Debug, Clone, PartialEq)]
pub enum PyValue {
    None,
    Bool(bool),
    /// Python ints and numpy integer scalars (must fit in `i64`).
    Int(i64),
    /// Python floats and numpy float scalars.
    Float(f64),
    Str(String),
    Bytes(Vec<u8>),
    List(Vec<PyValue>),
    Tuple(Vec<PyValue>),
    /// Key/value pairs in insertion order.
    Dict(Vec<(PyValue, PyValue)>),
    /// A nested ndarray inside an object array.
    Array(NpyArray),
}

/// Why an array could not be turned into the requested shape of values.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct NpyValueError(pub String);

impl NpyArray {
    /// The shape (empty for a 0-d array).
    pub fn shape(&self) -> &[usize] {
        match self {
            NpyArray::F64 { shape, .. }
            | NpyArray::I64 { shape, .. }
            | NpyArray::Bool { shape, .. }
            | NpyArray::Object { shape, .. } => shape,
        }
    }

    /// Number of dimensions.
    pub fn ndim(&self) -> usize {
        self.shape().len()
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        match self {
            NpyArray::F64 { data, .. } => data.len(),
            NpyArray::I64 { data, .. } => data.len(),
            NpyArray::Bool { data, .. } => data.len(),
            NpyArray::Object { items, .. } => items.len(),
        }
    }

    /// True when the array has no element.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A short dtype name: `float64`, `int64`, `bool` or `object`.
    pub fn dtype_name(&self) -> &'static str {
        match self {
            NpyArray::F64 { .. } => "float64",
            NpyArray::I64 { .. } => "int64",
            NpyArray::Bool { .. } => "bool",
            NpyArray::Object { .. } => "object",
        }
    }

    /// The flat data of an integer array.
    pub fn as_i64(&self) -> Option<&[i64]> {
        match self {
            NpyArray::I64 { data, .. } => Some(data),
            _ => None,
        }
    }

    /// The flat data of a float array.
    pub fn as_f64(&self) -> Option<&[f64]> {
        match self {
            NpyArray::F64 { data, .. } => Some(data),
            _ => None,
        }
    }

    /// The flat data of a numeric array as `f64` (ints converted, booleans as
    /// 0/1); `None` for object arrays.
    pub fn to_f64_vec(&self) -> Option<Vec<f64>> {
        match self {
            NpyArray::F64 { data, .. } => Some(data.clone()),
            NpyArray::I64 { data, .. } => Some(data.iter().map(|&v| v as f64).collect()),
            NpyArray::Bool { data, .. } => {
                Some(data.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect())
            }
            NpyArray::Object { .. } => None,
        }
    }

    /// The array as nested Python values, like `ndarray.tolist()`: a 0-d
    /// array gives its single value, otherwise nested [`PyValue::List`]s.
    pub fn to_nested(&self) -> PyValue {
        let scalars: Vec<PyValue> = match self {
            NpyArray::F64 { data, .. } => data.iter().map(|&v| PyValue::Float(v)).collect(),
            NpyArray::I64 { data, .. } => data.iter().map(|&v| PyValue::Int(v)).collect(),
            NpyArray::Bool { data, .. } => data.iter().map(|&v| PyValue::Bool(v)).collect(),
            NpyArray::Object { items, .. } => items.clone(),
        };
        nest(self.shape(), scalars)
    }

    /// Per entry of the first axis, the integers it holds (flattened), or
    /// `None` for a Python `None` entry of an object array.
    ///
    /// Accepted: integer arrays of any rank ≥ 1 (a 1-D array gives one-element
    /// lists), float arrays whose values are all integral, and object arrays of
    /// ints, `None`, (nested) lists/tuples of ints and nested integer arrays —
    /// the shapes of `sources.npy`, `source_sink.npy` and landmark files.
    pub fn to_index_lists(&self) -> Result<Vec<Option<Vec<i64>>>, NpyValueError> {
        let shape = self.shape();
        let Some((&first, rest)) = shape.split_first() else {
            return Err(NpyValueError(
                "a 0-d array has no first axis to split into index lists".into(),
            ));
        };
        let row: usize = rest.iter().product();
        let mut out = Vec::with_capacity(first);
        for i in 0..first {
            let lo = i * row;
            let hi = lo + row;
            let entry = match self {
                NpyArray::I64 { data, .. } => Some(slice(data, lo, hi)?.to_vec()),
                NpyArray::F64 { data, .. } => {
                    let mut v = Vec::with_capacity(row);
                    for &x in slice(data, lo, hi)? {
                        v.push(float_index(x)?);
                    }
                    Some(v)
                }
                NpyArray::Bool { .. } => {
                    return Err(NpyValueError(
                        "a bool array does not hold vertex indices".into(),
                    ));
                }
                NpyArray::Object { items, .. } => {
                    let cell = slice(items, lo, hi)?;
                    match cell {
                        [PyValue::None] => None,
                        _ => {
                            let mut v = Vec::new();
                            for item in cell {
                                flatten_ints(item, &mut v, 0)?;
                            }
                            Some(v)
                        }
                    }
                }
            };
            out.push(entry);
        }
        Ok(out)
    }
}

fn slice<T>(data: &[T], lo: usize, hi: usize) -> Result<&[T], NpyValueError> {
    data.get(lo..hi)
        .ok_or_else(|| NpyValueError("array data shorter than its shape".into()))
}

fn float_index(x: f64) -> Result<i64, NpyValueError> {
    if x.is_finite() && x.fract() == 0.0 && x.abs() < 9.0e15 {
        Ok(x as i64)
    } else {
        Err(NpyValueError(format!("{x} is not an integer index")))
    }
}

fn flatten_ints(v: &PyValue, out: &mut Vec<i64>, depth: usize) -> Result<(), NpyValueError> {
    if depth > 64 {
        return Err(NpyValueError("values nested too deeply".into()));
    }
    match v {
        PyValue::Int(i) => out.push(*i),
        PyValue::Float(x) => out.push(float_index(*x)?),
        PyValue::List(items) | PyValue::Tuple(items) => {
            for item in items {
                flatten_ints(item, out, depth + 1)?;
            }
        }
        PyValue::Array(a) => match a {
            NpyArray::I64 { data, .. } => out.extend_from_slice(data),
            NpyArray::F64 { data, .. } => {
                for &x in data {
                    out.push(float_index(x)?);
                }
            }
            NpyArray::Object { items, .. } => {
                for item in items {
                    flatten_ints(item, out, depth + 1)?;
                }
            }
            NpyArray::Bool { .. } => {
                return Err(NpyValueError("a bool array is not an index list".into()));
            }
        },
        PyValue::None => return Err(NpyValueError("None inside an index list".into())),
        other => {
            return Err(NpyValueError(format!(
                "{} is not an integer index",
                py_type_name(other)
            )));
        }
    }
    Ok(())
}

fn py_type_name(v: &PyValue) -> &'static str {
    match v {
        PyValue::None => "None",
        PyValue::Bool(_) => "a bool",
        PyValue::Int(_) => "an int",
        PyValue::Float(_) => "a float",
        PyValue::Str(_) => "a str",
        PyValue::Bytes(_) => "a bytes value",
        PyValue::List(_) => "a list",
        PyValue::Tuple(_) => "a tuple",
        PyValue::Dict(_) => "a dict",
        PyValue::Array(_) => "an ndarray",
    }
}

/// Nests `flat` (C order) into lists following `shape`.
fn nest(shape: &[usize], flat: Vec<PyValue>) -> PyValue {
    let Some((&first, rest)) = shape.split_first() else {
        return flat.into_iter().next().unwrap_or(PyValue::None);
    };
    if rest.is_empty() {
        return PyValue::List(flat);
    }
    let row: usize = rest.iter().product();
    let mut out = Vec::with_capacity(first);
    let mut it = flat.into_iter();
    for _ in 0..first {
        let chunk: Vec<PyValue> = it.by_ref().take(row).collect();
        out.push(nest(rest, chunk));
    }
    PyValue::List(out)
}

// ---------------------------------------------------------------------------
// dtypes and raw data

/// Kind of an element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Bool,
    Signed,
    Unsigned,
    Float,
    Object,
}

/// A simple (non-structured) dtype.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Dtype {
    pub(crate) kind: Kind,
    pub(crate) size: usize,
    pub(crate) big_endian: bool,
}

impl Dtype {
    /// Parses a dtype string such as `<f8`, `|u1`, `>i8`, `|b1`, `|O`, `i8`,
    /// `O8`. `byteorder` overrides a missing or native prefix (`=`).
    pub(crate) fn parse(descr: &str) -> Option<Dtype> {
        let (big_endian, rest) = match descr.as_bytes().first()? {
            b'<' | b'|' | b'=' => (false, descr.get(1..)?),
            b'>' | b'!' => (true, descr.get(1..)?),
            _ => (false, descr),
        };
        let mut chars = rest.chars();
        let code = chars.next()?;
        let digits = chars.as_str();
        let size: Option<usize> = if digits.is_empty() {
            None
        } else {
            Some(digits.parse().ok()?)
        };
        let (kind, size) = match (code, size) {
            ('b', Some(1)) | ('?', None) => (Kind::Bool, 1),
            ('i', Some(s @ (1 | 2 | 4 | 8))) => (Kind::Signed, s),
            ('u', Some(s @ (1 | 2 | 4 | 8))) => (Kind::Unsigned, s),
            ('f', Some(s @ (2 | 4 | 8))) => (Kind::Float, s),
            ('O', None | Some(4 | 8)) => (Kind::Object, 8),
            _ => return None,
        };
        Some(Dtype {
            kind,
            size,
            big_endian,
        })
    }
}

/// Number of elements of `shape`, `None` on overflow.
pub(crate) fn element_count(shape: &[usize]) -> Option<usize> {
    shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d))
}

/// Decodes `count` elements of `dtype` from `bytes` (which must hold exactly
/// `count * size` bytes), in file order (C, or Fortran when `fortran`), into a
/// C-order array of `shape`.
pub(crate) fn decode_numeric(
    dtype: Dtype,
    shape: &[usize],
    bytes: &[u8],
    fortran: bool,
) -> Result<NpyArray, String> {
    let count = element_count(shape).ok_or("shape overflows")?;
    let needed = count
        .checked_mul(dtype.size)
        .ok_or("array size overflows")?;
    if bytes.len() != needed {
        return Err(format!(
            "data holds {} bytes, shape {:?} of {}-byte elements needs {needed}",
            bytes.len(),
            shape,
            dtype.size
        ));
    }
    let shape = shape.to_vec();
    let chunks = bytes.chunks_exact(dtype.size.max(1));
    let mut array = match dtype.kind {
        Kind::Bool => NpyArray::Bool {
            data: bytes.iter().map(|&b| b != 0).collect(),
            shape,
        },
        Kind::Signed | Kind::Unsigned => {
            let mut data = Vec::with_capacity(count);
            for c in chunks {
                data.push(int_from_bytes(c, dtype)?);
            }
            NpyArray::I64 { shape, data }
        }
        Kind::Float => {
            let mut data = Vec::with_capacity(count);
            for c in chunks {
                data.push(float_from_bytes(c, dtype)?);
            }
            NpyArray::F64 { shape, data }
        }
        Kind::Object => return Err("object data is not raw bytes".into()),
    };
    if fortran && array.ndim() > 1 {
        array = match array {
            NpyArray::F64 { shape, data } => NpyArray::F64 {
                data: fortran_to_c(&shape, &data)?,
                shape,
            },
            NpyArray::I64 { shape, data } => NpyArray::I64 {
                data: fortran_to_c(&shape, &data)?,
                shape,
            },
            NpyArray::Bool { shape, data } => NpyArray::Bool {
                data: fortran_to_c(&shape, &data)?,
                shape,
            },
            other => other,
        };
    }
    Ok(array)
}

fn ordered<const N: usize>(c: &[u8], big_endian: bool) -> Result<[u8; N], String> {
    let mut a: [u8; N] = c.try_into().map_err(|_| "bad element size".to_string())?;
    if big_endian {
        a.reverse();
    }
    Ok(a)
}

/// One integer element (`c` holds exactly `dtype.size` bytes).
pub(crate) fn int_from_bytes(c: &[u8], dtype: Dtype) -> Result<i64, String> {
    let be = dtype.big_endian;
    let signed = dtype.kind == Kind::Signed;
    Ok(match (dtype.size, signed) {
        (1, true) => i64::from(i8::from_le_bytes(ordered::<1>(c, be)?)),
        (1, false) => i64::from(u8::from_le_bytes(ordered::<1>(c, be)?)),
        (2, true) => i64::from(i16::from_le_bytes(ordered::<2>(c, be)?)),
        (2, false) => i64::from(u16::from_le_bytes(ordered::<2>(c, be)?)),
        (4, true) => i64::from(i32::from_le_bytes(ordered::<4>(c, be)?)),
        (4, false) => i64::from(u32::from_le_bytes(ordered::<4>(c, be)?)),
        (8, true) => i64::from_le_bytes(ordered::<8>(c, be)?),
        (8, false) => {
            let v = u64::from_le_bytes(ordered::<8>(c, be)?);
            i64::try_from(v).map_err(|_| format!("uint64 value {v} does not fit in int64"))?
        }
        _ => return Err(format!("unsupported integer size {}", dtype.size)),
    })
}

/// One float element (`c` holds exactly `dtype.size` bytes).
pub(crate) fn float_from_bytes(c: &[u8], dtype: Dtype) -> Result<f64, String> {
    let be = dtype.big_endian;
    Ok(match dtype.size {
        2 => f16_to_f64(u16::from_le_bytes(ordered::<2>(c, be)?)),
        4 => f64::from(f32::from_le_bytes(ordered::<4>(c, be)?)),
        8 => f64::from_le_bytes(ordered::<8>(c, be)?),
        s => return Err(format!("unsupported float size {s}")),
    })
}

fn f16_to_f64(h: u16) -> f64 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f64::from(h & 0x3ff);
    match exp {
        0 => sign * frac * 2f64.powi(-24),
        31 if frac == 0.0 => sign * f64::INFINITY,
        31 => f64::NAN,
        e => sign * (1.0 + frac / 1024.0) * 2f64.powi(e - 15),
    }
}

/// Reorders Fortran-order `data` of `shape` into C order.
pub(crate) fn fortran_to_c<T: Copy>(shape: &[usize], data: &[T]) -> Result<Vec<T>, String> {
    let n = data.len();
    let mut strides = Vec::with_capacity(shape.len());
    let mut s = 1usize;
    for &d in shape {
        strides.push(s);
        s = s.saturating_mul(d);
    }
    let mut out = Vec::with_capacity(n);
    let mut index = vec![0usize; shape.len()];
    for _ in 0..n {
        let offset: usize = index.iter().zip(&strides).map(|(i, s)| i * s).sum();
        out.push(
            *data
                .get(offset)
                .ok_or("fortran data shorter than its shape")?,
        );
        // Increment the C-order multi-index (last axis fastest).
        for axis in (0..shape.len()).rev() {
            let (Some(i), Some(&d)) = (index.get_mut(axis), shape.get(axis)) else {
                break;
            };
            *i += 1;
            if *i < d {
                break;
            }
            *i = 0;
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------------------
// reading

/// A located problem inside a file, turned into [`ReportError::Npy`].
#[derive(Debug)]
pub(crate) struct At {
    pub(crate) offset: usize,
    pub(crate) message: String,
}

impl At {
    pub(crate) fn new(offset: usize, message: impl Into<String>) -> Self {
        At {
            offset,
            message: message.into(),
        }
    }
    fn into_error(self, path: &Path) -> ReportError {
        ReportError::Npy {
            path: path.to_path_buf(),
            offset: self.offset,
            message: self.message,
        }
    }
}

const MAGIC: &[u8; 6] = b"\x93NUMPY";

/// Reads a `.npy` file.
pub fn read_npy(path: &Path) -> Result<NpyArray, ReportError> {
    let bytes = std::fs::read(path).map_err(|e| ReportError::io(path, e))?;
    read_npy_bytes(&bytes, path)
}

/// Reads the contents of a `.npy` file; `path_for_errors` names it in errors.
///
/// Bytes after the data are ignored, as numpy does.
pub fn read_npy_bytes(bytes: &[u8], path_for_errors: &Path) -> Result<NpyArray, ReportError> {
    parse_npy(bytes).map_err(|e| e.into_error(path_for_errors))
}

fn parse_npy(bytes: &[u8]) -> Result<NpyArray, At> {
    let prefix = bytes.get(..MAGIC.len().min(bytes.len())).unwrap_or(&[]);
    if prefix != MAGIC.get(..prefix.len()).unwrap_or(&[]) || prefix.is_empty() {
        return Err(At::new(0, "bad magic: not a .npy file"));
    }
    let (Some(&major), Some(&minor)) = (bytes.get(6), bytes.get(7)) else {
        return Err(At::new(
            bytes.len(),
            truncated(bytes.len(), "format version"),
        ));
    };
    let (len_size, utf8) = match (major, minor) {
        (1, 0) => (2, false),
        (2, 0) => (4, false),
        (3, 0) => (4, true),
        _ => {
            return Err(At::new(
                6,
                format!("unsupported .npy format version {major}.{minor}"),
            ));
        }
    };
    let header_start = 8 + len_size;
    let len_bytes = bytes
        .get(8..header_start)
        .ok_or_else(|| At::new(bytes.len(), truncated(bytes.len(), "header length")))?;
    let header_len = len_bytes
        .iter()
        .rev()
        .fold(0usize, |acc, &b| (acc << 8) | usize::from(b));
    let data_start = header_start + header_len;
    let header = bytes.get(header_start..data_start).ok_or_else(|| {
        At::new(
            bytes.len(),
            truncated(bytes.len(), &format!("{header_len}-byte header")),
        )
    })?;
    let text: String = if utf8 {
        std::str::from_utf8(header)
            .map_err(|e| At::new(header_start + e.valid_up_to(), "header is not UTF-8"))?
            .to_string()
    } else {
        header.iter().map(|&b| char::from(b)).collect()
    };
    let header = parse_header(&text).map_err(|m| At::new(header_start, m))?;
    let data = bytes.get(data_start..).unwrap_or(&[]);
    if header.dtype.kind == Kind::Object {
        let array = crate::pickle::load_array(data, data_start)?;
        if array.shape() != header.shape.as_slice() {
            return Err(At::new(
                data_start,
                format!(
                    "pickled array has shape {:?}, header says {:?}",
                    array.shape(),
                    header.shape
                ),
            ));
        }
        return Ok(array);
    }
    let count =
        element_count(&header.shape).ok_or_else(|| At::new(header_start, "shape overflows"))?;
    let needed = count
        .checked_mul(header.dtype.size)
        .ok_or_else(|| At::new(header_start, "array size overflows"))?;
    let raw = data.get(..needed).ok_or_else(|| {
        At::new(
            bytes.len(),
            truncated(
                bytes.len(),
                &format!(
                    "{needed} data bytes from byte {data_start} (shape {:?})",
                    header.shape
                ),
            ),
        )
    })?;
    decode_numeric(header.dtype, &header.shape, raw, header.fortran_order)
        .map_err(|m| At::new(data_start, m))
}

fn truncated(at: usize, what: &str) -> String {
    format!("truncated at byte {at}: expected {what}")
}

struct Header {
    dtype: Dtype,
    fortran_order: bool,
    shape: Vec<usize>,
}

/// A Python literal of the header dictionary.
#[derive(Debug)]
enum Lit {
    Str(String),
    Bool(bool),
    Int(i128),
    None,
    Seq(Vec<Lit>),
    Dict(Vec<(Lit, Lit)>),
}

fn parse_header(text: &str) -> Result<Header, String> {
    let mut p = LitParser {
        s: text.as_bytes(),
        i: 0,
        depth: 0,
    };
    let lit = p.value()?;
    p.ws();
    if p.i != p.s.len() {
        return Err(format!(
            "header: unexpected text after the dictionary at {}",
            p.i
        ));
    }
    let Lit::Dict(entries) = lit else {
        return Err("header is not a dictionary".into());
    };
    let (mut descr, mut fortran, mut shape) = (None, None, None);
    for (k, v) in entries {
        let Lit::Str(k) = k else {
            return Err("header: non-string key".into());
        };
        match k.as_str() {
            "descr" => descr = Some(v),
            "fortran_order" => fortran = Some(v),
            "shape" => shape = Some(v),
            other => return Err(format!("header: unexpected key '{other}'")),
        }
    }
    let dtype = match descr {
        Some(Lit::Str(s)) => Dtype::parse(&s).ok_or_else(|| format!("unsupported dtype '{s}'"))?,
        Some(_) => return Err("unsupported dtype: structured arrays are not supported".into()),
        None => return Err("header has no 'descr'".into()),
    };
    let fortran_order = match fortran {
        Some(Lit::Bool(b)) => b,
        Some(_) => return Err("header: 'fortran_order' is not a bool".into()),
        None => return Err("header has no 'fortran_order'".into()),
    };
    let shape = match shape {
        Some(Lit::Seq(items)) => items
            .into_iter()
            .map(|d| match d {
                Lit::Int(n) => usize::try_from(n).map_err(|_| format!("bad dimension {n}")),
                _ => Err("header: shape entry is not an int".to_string()),
            })
            .collect::<Result<Vec<_>, _>>()?,
        Some(_) => return Err("header: 'shape' is not a tuple".into()),
        None => return Err("header has no 'shape'".into()),
    };
    Ok(Header {
        dtype,
        fortran_order,
        shape,
    })
}

struct LitParser<'a> {
    s: &'a [u8],
    i: usize,
    depth: usize,
}

impl LitParser<'_> {
    fn ws(&mut self) {
        while matches!(self.s.get(self.i), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.i += 1;
        }
    }
    fn eat(&mut self, c: u8) -> bool {
        self.ws();
        if self.s.get(self.i) == Some(&c) {
            self.i += 1;
            true
        } else {
            false
        }
    }
    fn value(&mut self) -> Result<Lit, String> {
        self.ws();
        self.depth += 1;
        if self.depth > 32 {
            return Err("header nested too deeply".into());
        }
        let start = self.i;
        let v = match self.s.get(self.i) {
            Some(b'{') => {
                self.i += 1;
                let mut entries = Vec::new();
                while !self.eat(b'}') {
                    let k = self.value()?;
                    if !self.eat(b':') {
                        return Err(format!("header: expected ':' at {}", self.i));
                    }
                    let v = self.value()?;
                    entries.push((k, v));
                    if !self.eat(b',') {
                        if self.eat(b'}') {
                            break;
                        }
                        return Err(format!("header: expected ',' or '}}' at {}", self.i));
                    }
                }
                Lit::Dict(entries)
            }
            Some(&open @ (b'(' | b'[')) => {
                let close = if open == b'(' { b')' } else { b']' };
                self.i += 1;
                let mut items = Vec::new();
                while !self.eat(close) {
                    items.push(self.value()?);
                    if !self.eat(b',') {
                        if self.eat(close) {
                            break;
                        }
                        return Err(format!("header: expected ',' at {}", self.i));
                    }
                }
                Lit::Seq(items)
            }
            Some(&q @ (b'\'' | b'"')) => {
                self.i += 1;
                let mut out = String::new();
                loop {
                    match self.s.get(self.i) {
                        None => return Err("header: unterminated string".into()),
                        Some(&c) if c == q => {
                            self.i += 1;
                            break;
                        }
                        Some(b'\\') => {
                            let c = *self.s.get(self.i + 1).ok_or("header: bad escape")?;
                            out.push(char::from(c));
                            self.i += 2;
                        }
                        Some(&c) => {
                            out.push(char::from(c));
                            self.i += 1;
                        }
                    }
                }
                // The header was decoded byte-per-char; re-decode UTF-8 text.
                let bytes: Vec<u8> = out.chars().map(|c| c as u32 as u8).collect();
                Lit::Str(String::from_utf8(bytes).unwrap_or(out))
            }
            Some(c) if c.is_ascii_digit() || *c == b'-' => {
                self.i += 1;
                while matches!(self.s.get(self.i), Some(c) if c.is_ascii_digit()) {
                    self.i += 1;
                }
                // Python 2 long suffix
                if matches!(self.s.get(self.i), Some(b'L')) {
                    self.i += 1;
                }
                let t = std::str::from_utf8(self.s.get(start..self.i).unwrap_or(&[]))
                    .unwrap_or("")
                    .trim_end_matches('L');
                Lit::Int(
                    t.parse()
                        .map_err(|_| format!("header: bad integer '{t}'"))?,
                )
            }
            Some(c) if c.is_ascii_alphabetic() => {
                while matches!(self.s.get(self.i), Some(c) if c.is_ascii_alphanumeric()) {
                    self.i += 1;
                }
                match self.s.get(start..self.i).unwrap_or(&[]) {
                    b"True" => Lit::Bool(true),
                    b"False" => Lit::Bool(false),
                    b"None" => Lit::None,
                    w => {
                        return Err(format!(
                            "header: unexpected word '{}'",
                            String::from_utf8_lossy(w)
                        ));
                    }
                }
            }
            _ => return Err(format!("header: unexpected character at {}", self.i)),
        };
        self.depth -= 1;
        Ok(v)
    }
}

// ---------------------------------------------------------------------------
// writing

/// The bytes of a `.npy` file holding `array`, exactly as `np.save` writes
/// them (`<f8`, `<i8` or `|b1`, C order, version 1.0 unless the header needs
/// 2.0, header padded with spaces to a multiple of 64 bytes).
///
/// Object arrays cannot be written.
pub fn npy_bytes(array: &NpyArray) -> Result<Vec<u8>, String> {
    let shape = array.shape();
    let count = element_count(shape).ok_or("shape overflows")?;
    if count != array.len() {
        return Err(format!(
            "shape {shape:?} holds {count} elements, the data has {}",
            array.len()
        ));
    }
    let descr = match array {
        NpyArray::F64 { .. } => "<f8",
        NpyArray::I64 { .. } => "<i8",
        NpyArray::Bool { .. } => "|b1",
        NpyArray::Object { .. } => return Err("writing object arrays is not supported".into()),
    };
    let mut out = npy_header(descr, shape)?;
    match array {
        NpyArray::F64 { data, .. } => data.iter().for_each(|v| out.extend(v.to_le_bytes())),
        NpyArray::I64 { data, .. } => data.iter().for_each(|v| out.extend(v.to_le_bytes())),
        NpyArray::Bool { data, .. } => out.extend(data.iter().map(|&b| u8::from(b))),
        NpyArray::Object { .. } => {}
    }
    Ok(out)
}

/// Magic, version, header length and the padded header (numpy 2.x layout,
/// including the spare space numpy leaves for growing the first axis).
fn npy_header(descr: &str, shape: &[usize]) -> Result<Vec<u8>, String> {
    let shape_repr = match shape {
        [] => "()".to_string(),
        [d] => format!("({d},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let mut header =
        format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape_repr}, }}");
    if let Some(first) = shape.first() {
        let growth = 21usize.saturating_sub(first.to_string().len());
        header.extend(std::iter::repeat_n(' ', growth));
    }
    let hlen = header.len() + 1;
    for (major, len_size) in [(1u8, 2usize), (2, 4)] {
        let padlen = 64 - ((MAGIC.len() + 2 + len_size + hlen) % 64);
        let total = hlen + padlen;
        let len_bytes = if len_size == 2 {
            match u16::try_from(total) {
                Ok(v) => v.to_le_bytes().to_vec(),
                Err(_) => continue,
            }
        } else {
            u32::try_from(total)
                .map_err(|_| "header too long".to_string())?
                .to_le_bytes()
                .to_vec()
        };
        let mut out = Vec::with_capacity(MAGIC.len() + 2 + len_size + total);
        out.extend_from_slice(MAGIC);
        out.extend([major, 0]);
        out.extend(len_bytes);
        out.extend(header.as_bytes());
        out.extend(std::iter::repeat_n(b' ', padlen));
        out.push(b'\n');
        return Ok(out);
    }
    Err("header too long".into())
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    create_parent(path)?;
    std::fs::write(path, bytes).map_err(|e| ReportError::io(path, e))
}

/// Writes a numeric or bool array as `.npy` (see [`npy_bytes`]).
pub fn write_npy(path: &Path, array: &NpyArray) -> Result<(), ReportError> {
    let bytes = npy_bytes(array).map_err(|m| ReportError::invalid(path, m))?;
    write_file(path, &bytes)
}

/// Writes `data` (C order) of `shape` as a `<f8` `.npy` file, version 1.0.
pub fn write_npy_f64(path: &Path, shape: &[usize], data: &[f64]) -> Result<(), ReportError> {
    write_npy(
        path,
        &NpyArray::F64 {
            shape: shape.to_vec(),
            data: data.to_vec(),
        },
    )
}

/// Writes `data` (C order) of `shape` as a `<i8` `.npy` file, version 1.0.
pub fn write_npy_i64(path: &Path, shape: &[usize], data: &[i64]) -> Result<(), ReportError> {
    write_npy(
        path,
        &NpyArray::I64 {
            shape: shape.to_vec(),
            data: data.to_vec(),
        },
    )
}

// ---------------------------------------------------------------------------
// npz

/// CRC-32 (IEEE 802.3, as used by ZIP and zlib).
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut table = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            table[i] = c;
            i += 1;
        }
        table
    };
    let mut crc = 0xFFFF_FFFFu32;
    for &b in bytes {
        let idx = usize::from((crc as u8) ^ b);
        crc = TABLE.get(idx).copied().unwrap_or(0) ^ (crc >> 8);
    }
    !crc
}

/// The bytes of an uncompressed `.npz` archive (what `np.savez` writes): one
/// stored ZIP entry `NAME.npy` per array, in order.
pub fn npz_bytes(arrays: &[(&str, &NpyArray)]) -> Result<Vec<u8>, String> {
    const DOS_DATE: u16 = (1 << 5) | 1; // 1980-01-01
    let count = u16::try_from(arrays.len()).map_err(|_| "too many arrays for a .npz")?;
    let mut out = Vec::new();
    let mut central = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    for (name, array) in arrays {
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(format!("bad array name '{name}'"));
        }
        if names.contains(name) {
            return Err(format!("duplicate array name '{name}'"));
        }
        names.push(name);
        let file_name = format!("{name}.npy");
        let name_len = u16::try_from(file_name.len()).map_err(|_| "array name too long")?;
        let data = npy_bytes(array).map_err(|m| format!("array '{name}': {m}"))?;
        let size = u32::try_from(data.len())
            .map_err(|_| format!("array '{name}' is too big for a ZIP without ZIP64"))?;
        let offset = u32::try_from(out.len()).map_err(|_| "archive too big (no ZIP64)")?;
        let crc = crc32(&data);
        // local file header
        out.extend(0x0403_4b50u32.to_le_bytes());
        out.extend(20u16.to_le_bytes()); // version needed
        out.extend(0u16.to_le_bytes()); // flags
        out.extend(0u16.to_le_bytes()); // stored
        out.extend(0u16.to_le_bytes()); // time
        out.extend(DOS_DATE.to_le_bytes());
        out.extend(crc.to_le_bytes());
        out.extend(size.to_le_bytes());
        out.extend(size.to_le_bytes());
        out.extend(name_len.to_le_bytes());
        out.extend(0u16.to_le_bytes()); // extra
        out.extend(file_name.as_bytes());
        out.extend(&data);
        // central directory entry
        central.extend(0x0201_4b50u32.to_le_bytes());
        central.extend(20u16.to_le_bytes()); // made by
        central.extend(20u16.to_le_bytes()); // needed
        central.extend(0u16.to_le_bytes());
        central.extend(0u16.to_le_bytes());
        central.extend(0u16.to_le_bytes());
        central.extend(DOS_DATE.to_le_bytes());
        central.extend(crc.to_le_bytes());
        central.extend(size.to_le_bytes());
        central.extend(size.to_le_bytes());
        central.extend(name_len.to_le_bytes());
        central.extend(0u16.to_le_bytes()); // extra
        central.extend(0u16.to_le_bytes()); // comment
        central.extend(0u16.to_le_bytes()); // disk
        central.extend(0u16.to_le_bytes()); // internal attributes
        central.extend(0u32.to_le_bytes()); // external attributes
        central.extend(offset.to_le_bytes());
        central.extend(file_name.as_bytes());
    }
    let cd_offset = u32::try_from(out.len()).map_err(|_| "archive too big (no ZIP64)")?;
    let cd_size = u32::try_from(central.len()).map_err(|_| "archive too big (no ZIP64)")?;
    out.extend(central);
    out.extend(0x0605_4b50u32.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    out.extend(count.to_le_bytes());
    out.extend(count.to_le_bytes());
    out.extend(cd_size.to_le_bytes());
    out.extend(cd_offset.to_le_bytes());
    out.extend(0u16.to_le_bytes());
    Ok(out)
}

/// Writes an uncompressed `.npz` archive that `np.load` reads (see
/// [`npz_bytes`]).
pub fn write_npz(path: &Path, arrays: &[(&str, &NpyArray)]) -> Result<(), ReportError> {
    let bytes = npz_bytes(arrays).map_err(|m| ReportError::invalid(path, m))?;
    write_file(path, &bytes)
}

fn le_u16(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(
        b.get(at..at.checked_add(2)?)?.try_into().ok()?,
    ))
}

fn le_u32(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(
        b.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}

fn le_u64(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(
        b.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
}

fn to_usize(v: u64, at: usize, what: &str) -> Result<usize, At> {
    usize::try_from(v).map_err(|_| At::new(at, format!("{what} {v} is too large")))
}

/// Reads an `.npz` archive (see [`read_npz_bytes`]).
pub fn read_npz(path: &Path) -> Result<Vec<(String, NpyArray)>, ReportError> {
    let bytes = std::fs::read(path).map_err(|e| ReportError::io(path, e))?;
    read_npz_bytes(&bytes, path)
}

/// Reads the arrays of an `.npz` archive, in archive order, as
/// `(key, array)` with the key being the entry name without `.npy` — the
/// names `np.load(f)[key]` uses. `path_for_errors` names the file in errors.
///
/// Supported: stored (uncompressed) entries, as written by [`write_npz`] and
/// by `np.savez` (including its ZIP64 local headers). Entries compressed
/// with deflate (`np.savez_compressed`) are reported as an error naming the
/// entry, as are encrypted entries, CRC mismatches and malformed headers.
/// Entries whose name does not end in `.npy` are skipped (numpy returns them
/// as raw bytes). Errors are [`ReportError::Npy`] with the byte offset in the
/// archive.
pub fn read_npz_bytes(
    bytes: &[u8],
    path_for_errors: &Path,
) -> Result<Vec<(String, NpyArray)>, ReportError> {
    parse_npz(bytes).map_err(|e| e.into_error(path_for_errors))
}

fn parse_npz(b: &[u8]) -> Result<Vec<(String, NpyArray)>, At> {
    const EOCD: u32 = 0x0605_4b50;
    const EOCD64: u32 = 0x0606_4b50;
    const LOCATOR64: u32 = 0x0706_4b50;
    const CENTRAL: u32 = 0x0201_4b50;
    const LOCAL: u32 = 0x0403_4b50;
    if b.len() < 22 {
        return Err(At::new(
            0,
            format!(
                "not a ZIP archive: {} bytes, shorter than an end-of-central-directory record",
                b.len()
            ),
        ));
    }
    // The end-of-central-directory record is followed by a comment of at
    // most 65535 bytes.
    let last = b.len() - 22;
    let first = last.saturating_sub(0xFFFF);
    let eocd = (first..=last)
        .rev()
        .find(|&i| le_u32(b, i) == Some(EOCD))
        .ok_or_else(|| {
            At::new(
                last,
                "not a ZIP archive (no end-of-central-directory record): not an .npz file or truncated",
            )
        })?;
    let short = |at: usize| At::new(at, "truncated ZIP record");
    let mut count = u64::from(le_u16(b, eocd + 10).ok_or_else(|| short(eocd))?);
    let mut cd_offset = u64::from(le_u32(b, eocd + 16).ok_or_else(|| short(eocd))?);
    if count == 0xFFFF || cd_offset == 0xFFFF_FFFF {
        // ZIP64: the locator sits just before the end record.
        let loc = eocd
            .checked_sub(20)
            .filter(|&l| le_u32(b, l) == Some(LOCATOR64))
            .ok_or_else(|| {
                At::new(
                    eocd,
                    "ZIP64 archive without a ZIP64 end-of-central-directory locator",
                )
            })?;
        let rec = le_u64(b, loc + 8).ok_or_else(|| short(loc))?;
        let rec = to_usize(rec, loc + 8, "ZIP64 record offset")?;
        if le_u32(b, rec) != Some(EOCD64) {
            return Err(At::new(rec, "bad ZIP64 end-of-central-directory record"));
        }
        count = le_u64(b, rec + 32).ok_or_else(|| short(rec))?;
        cd_offset = le_u64(b, rec + 48).ok_or_else(|| short(rec))?;
    }
    let mut at = to_usize(cd_offset, eocd + 16, "central directory offset")?;
    let mut out: Vec<(String, NpyArray)> = Vec::new();
    for k in 0..count {
        if le_u32(b, at) != Some(CENTRAL) {
            return Err(At::new(
                at,
                format!("central directory entry {k} of {count}: bad signature"),
            ));
        }
        let field16 = |off: usize| le_u16(b, at + off).ok_or_else(|| short(at));
        let field32 = |off: usize| le_u32(b, at + off).ok_or_else(|| short(at));
        let flags = field16(8)?;
        let method = field16(10)?;
        let crc = field32(16)?;
        let mut csize = u64::from(field32(20)?);
        let mut usize_ = u64::from(field32(24)?);
        let name_len = usize::from(field16(28)?);
        let extra_len = usize::from(field16(30)?);
        let comment_len = usize::from(field16(32)?);
        let mut local = u64::from(field32(42)?);
        let name_at = at + 46;
        let name_bytes = b
            .get(name_at..name_at + name_len)
            .ok_or_else(|| short(at))?;
        let name = String::from_utf8_lossy(name_bytes).into_owned();
        let extra = b
            .get(name_at + name_len..name_at + name_len + extra_len)
            .ok_or_else(|| short(at))?;
        // ZIP64 extended information: the 0xFFFFFFFF fields, in order.
        let mut e = 0usize;
        while let (Some(id), Some(len)) = (le_u16(extra, e), le_u16(extra, e + 2)) {
            let body = extra
                .get(e + 4..e + 4 + usize::from(len))
                .unwrap_or_default();
            if id == 1 {
                let mut p = 0usize;
                for v in [&mut usize_, &mut csize, &mut local] {
                    if *v == 0xFFFF_FFFF {
                        *v = le_u64(body, p).ok_or_else(|| {
                            At::new(at, format!("entry '{name}': truncated ZIP64 extra field"))
                        })?;
                        p += 8;
                    }
                }
            }
            e += 4 + usize::from(len);
        }
        let entry_err = |at: usize, m: String| At::new(at, format!("entry '{name}': {m}"));
        if flags & 1 != 0 {
            return Err(entry_err(at, "encrypted entries are not supported".into()));
        }
        if method != 0 {
            let what = if method == 8 { " (deflate)" } else { "" };
            return Err(entry_err(
                at,
                format!(
                    "compressed with method {method}{what}: only uncompressed .npz archives \
                     (np.savez, not np.savez_compressed) are supported"
                ),
            ));
        }
        if csize != usize_ {
            return Err(entry_err(
                at,
                format!("stored entry with compressed size {csize} != size {usize_}"),
            ));
        }
        let local = to_usize(local, at + 42, "local header offset")?;
        if le_u32(b, local) != Some(LOCAL) {
            return Err(entry_err(local, "bad local header signature".into()));
        }
        let lname = usize::from(le_u16(b, local + 26).ok_or_else(|| short(local))?);
        let lextra = usize::from(le_u16(b, local + 28).ok_or_else(|| short(local))?);
        let start = local + 30 + lname + lextra;
        let size = to_usize(csize, at + 20, "entry size")?;
        let data = start
            .checked_add(size)
            .and_then(|end| b.get(start..end))
            .ok_or_else(|| {
                entry_err(
                    start,
                    format!(
                        "{size} data bytes from byte {start}, but the archive has {} bytes",
                        b.len()
                    ),
                )
            })?;
        let actual = crc32(data);
        if actual != crc {
            return Err(entry_err(
                start,
                format!(
                    "CRC-32 mismatch (stored {crc:08x}, computed {actual:08x}): the archive is corrupt"
                ),
            ));
        }
        if let Some(key) = name.strip_suffix(".npy") {
            if out.iter().any(|(k, _)| k == key) {
                return Err(entry_err(at, "the archive holds this entry twice".into()));
            }
            let array = parse_npy(data).map_err(|e| {
                At::new(
                    start.saturating_add(e.offset),
                    format!("entry '{name}': {}", e.message),
                )
            })?;
            out.push((key.to_string(), array));
        }
        at = name_at + name_len + extra_len + comment_len;
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod npz_tests {
    use super::*;

    /// Two arrays written by Python's `zipfile` the way `np.savez` does
    /// (`force_zip64=True`: ZIP64 local headers with 0xFFFFFFFF sizes):
    /// `a` = float64 [0.5, -1.25, 3.0], `b` = int32 [[1, 2], [3, 4]].
    const NUMPY_STYLE: &[&str] = &[
        "504b03042d0000000000000021009abd563affffffffffffffff05001400612e6e707901001000980000000000000098",
        "00000000000000934e554d5059010076007b276465736372273a20273c6638272c2027666f727472616e5f6f72646572",
        "273a2046616c73652c20277368617065273a2028332c292c207d20202020202020202020202020202020202020202020",
        "20202020202020202020202020202020202020202020202020202020202020202020202020200a000000000000e03f00",
        "0000000000f4bf0000000000000840504b03042d0000000000000021007bc8617cffffffffffffffff05001400622e6e",
        "70790100100090000000000000009000000000000000934e554d5059010076007b276465736372273a20273c6934272c",
        "2027666f727472616e5f6f72646572273a2046616c73652c20277368617065273a2028322c2032292c207d2020202020",
        "202020202020202020202020202020202020202020202020202020202020202020202020202020202020202020202020",
        "20202020200a01000000020000000300000004000000504b01022d032d0000000000000021009abd563a980000009800",
        "0000050000000000000000000000800100000000612e6e7079504b01022d032d0000000000000021007bc8617c900000",
        "00900000000500000000000000000000008001cf000000622e6e7079504b050600000000020002006600000096010000",
        "0000",
    ];

    fn unhex(lines: &[&str]) -> Vec<u8> {
        let s: String = lines.concat();
        (0..s.len() / 2)
            .map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).unwrap())
            .collect()
    }

    #[test]
    fn round_trip_with_write_npz() {
        let a = NpyArray::F64 {
            shape: vec![3, 2],
            data: vec![0.1, -0.0, f64::NAN, 1e300, f64::INFINITY, 5e-324],
        };
        let b = NpyArray::I64 {
            shape: vec![4],
            data: vec![i64::MIN, -1, 0, i64::MAX],
        };
        let c = NpyArray::Bool {
            shape: vec![2],
            data: vec![true, false],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.npz");
        write_npz(&path, &[("speed", &a), ("ids", &b), ("mask", &c)]).unwrap();
        let back = read_npz(&path).unwrap();
        let keys: Vec<&str> = back.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["speed", "ids", "mask"]);
        let bits = |x: &NpyArray| {
            x.as_f64()
                .unwrap()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(back[0].1.shape(), &[3, 2]);
        assert_eq!(bits(&back[0].1), bits(&a));
        assert_eq!(back[1].1, b);
        assert_eq!(back[2].1, c);
        assert!(
            read_npz_bytes(&npz_bytes(&[]).unwrap(), Path::new("e.npz"))
                .unwrap()
                .is_empty()
        );
    }

    #[test]
    fn reads_numpy_style_zip64_headers() {
        let bytes = unhex(NUMPY_STYLE);
        let back = read_npz_bytes(&bytes, Path::new("np.npz")).unwrap();
        assert_eq!(
            back,
            vec![
                (
                    "a".to_string(),
                    NpyArray::F64 {
                        shape: vec![3],
                        data: vec![0.5, -1.25, 3.0]
                    }
                ),
                (
                    "b".to_string(),
                    NpyArray::I64 {
                        shape: vec![2, 2],
                        data: vec![1, 2, 3, 4]
                    }
                ),
            ]
        );
    }

    #[test]
    fn compressed_entries_are_a_clear_error() {
        let a = NpyArray::F64 {
            shape: vec![1],
            data: vec![1.0],
        };
        let mut z = npz_bytes(&[("conc", &a)]).unwrap();
        // mark the entry as deflated in the local and central headers
        z[8] = 8;
        let cd = z.len() - 22 - (46 + "conc.npy".len());
        z[cd + 10] = 8;
        let e = read_npz_bytes(&z, Path::new("c.npz"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("c.npz"), "{e}");
        assert!(
            e.contains("conc.npy") && e.contains("savez_compressed"),
            "{e}"
        );
    }

    #[test]
    fn corruption_is_an_error_naming_the_file_never_a_panic() {
        let a = NpyArray::F64 {
            shape: vec![4],
            data: vec![1.0, 2.0, 3.0, 4.0],
        };
        let good = npz_bytes(&[("a", &a), ("b", &a)]).unwrap();
        let p = Path::new("dir/frame_0001_fields.npz");
        // flipped data byte: CRC mismatch
        let mut z = good.clone();
        let i = z.len() / 3;
        z[i] ^= 0x40;
        let e = read_npz_bytes(&z, p).unwrap_err().to_string();
        assert!(e.contains("frame_0001_fields.npz"), "{e}");
        // every truncation and every single-byte change is handled
        for n in 0..good.len() {
            let r = read_npz_bytes(&good[..n], p);
            assert!(r.is_err(), "truncated to {n} bytes");
            let mut z = good.clone();
            z[n] = z[n].wrapping_add(0x55);
            let _ = read_npz_bytes(&z, p);
        }
        let e = read_npz_bytes(b"hello world, not a zip at all", p).unwrap_err();
        assert!(e.to_string().contains("not a ZIP archive"), "{e}");
        assert!(matches!(
            read_npz(Path::new("/nonexistent/x.npz")),
            Err(ReportError::Io { .. })
        ));
    }
}
