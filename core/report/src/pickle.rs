//! A minimal, safe pickle reader for numpy object arrays.
//!
//! numpy stores an object array in a `.npy` file as `pickle.dump(array)`:
//! `_reconstruct(ndarray, (0,), b'b')` followed by `BUILD` with the state
//! `(version, shape, dtype, is_fortran, list_of_objects)`. This module runs
//! the pickle opcodes needed for that (protocols 0 to 5) on a small value
//! model. It never executes anything: `GLOBAL` / `STACK_GLOBAL` only accept
//! the exact names numpy's pickles use, and `REDUCE` / `BUILD` only apply
//! their fixed meaning for those names. Any other global is an error naming
//! it.
//!
//! Containers live in an arena and values refer to them by index, so shared
//! and even cyclic references are fine and nothing is dropped recursively.
//! The conversion to [`PyValue`] caps the nesting depth and the number of
//! produced values (shared references cannot blow up the memory).

use std::collections::HashMap;

use crate::npy::{At, Dtype, Kind, NpyArray, PyValue, decode_numeric, element_count};

/// Deepest nesting of values converted out of a pickle.
const MAX_DEPTH: usize = 64;
/// Length cap of one text line (protocol 0 arguments).
const MAX_LINE: usize = 1 << 20;

/// A stack value: scalars inline, everything else an index into the arena.
#[derive(Debug, Clone, Copy)]
enum Val {
    None,
    Bool(bool),
    Int(i64),
    Float(f64),
    Obj(usize),
}

/// The globals that are recognised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Global {
    Reconstruct,
    Ndarray,
    Dtype,
    Scalar,
    FromBuffer,
    Int,
    CodecsEncode,
}

#[derive(Debug)]
enum ArrData {
    Numeric(NpyArray),
    Object(Vec<Val>),
}

#[derive(Debug)]
enum Obj {
    Str(String),
    Bytes(Vec<u8>),
    Tuple(Vec<Val>),
    List(Vec<Val>),
    Dict(Vec<(Val, Val)>),
    Global(Global),
    /// `numpy.dtype(descr)`, with the byte order set by its `BUILD`.
    Dtype {
        descr: String,
        byteorder: Option<char>,
    },
    /// From `_reconstruct`, waiting for its `BUILD`.
    EmptyArray,
    Array {
        shape: Vec<usize>,
        data: ArrData,
    },
}

struct Vm<'a> {
    data: &'a [u8],
    pos: usize,
    base: usize,
    stack: Vec<Val>,
    marks: Vec<usize>,
    memo: HashMap<u64, Val>,
    arena: Vec<Obj>,
}

/// Runs the pickle in `data` (which starts at byte `base` of the file) and
/// returns the ndarray it holds.
pub(crate) fn load_array(data: &[u8], base: usize) -> Result<NpyArray, At> {
    let mut vm = Vm {
        data,
        pos: 0,
        base,
        stack: Vec::new(),
        marks: Vec::new(),
        memo: HashMap::new(),
        arena: Vec::new(),
    };
    let top = vm.run()?;
    let end = base + vm.pos;
    let mut budget = data.len().saturating_mul(64).max(1 << 20);
    match vm.convert(top, 0, &mut budget, end)? {
        PyValue::Array(a) => Ok(a),
        _ => Err(At::new(base, "the pickle does not hold an ndarray")),
    }
}

fn op_name(op: u8) -> String {
    format!("0x{op:02X}")
}

impl Vm<'_> {
    fn err(&self, at: usize, message: impl Into<String>) -> At {
        At::new(self.base + at, message)
    }

    fn take(&mut self, n: usize) -> Result<&[u8], At> {
        let end = self.pos.checked_add(n);
        match end.and_then(|e| self.data.get(self.pos..e)) {
            Some(s) => {
                self.pos += n;
                Ok(s)
            }
            None => Err(At::new(
                self.base + self.data.len(),
                format!(
                    "truncated at byte {}: pickle needs {n} more bytes at byte {}",
                    self.base + self.data.len(),
                    self.base + self.pos
                ),
            )),
        }
    }

    fn u8(&mut self) -> Result<u8, At> {
        Ok(*self.take(1)?.first().unwrap_or(&0))
    }

    fn arr<const N: usize>(&mut self) -> Result<[u8; N], At> {
        let at = self.pos;
        self.take(N)?
            .try_into()
            .map_err(|_| self.err(at, "internal: short read"))
    }

    fn len_u32(&mut self) -> Result<usize, At> {
        Ok(u32::from_le_bytes(self.arr()?) as usize)
    }

    fn len_u64(&mut self) -> Result<usize, At> {
        let at = self.pos;
        let n = u64::from_le_bytes(self.arr()?);
        usize::try_from(n).map_err(|_| self.err(at, format!("length {n} too big")))
    }

    fn line(&mut self) -> Result<String, At> {
        let start = self.pos;
        let rest = self.data.get(start..).unwrap_or(&[]);
        let Some(n) = rest.iter().take(MAX_LINE).position(|&b| b == b'\n') else {
            return Err(self.err(
                self.data.len(),
                format!(
                    "truncated at byte {}: unterminated text argument from byte {}",
                    self.base + self.data.len(),
                    self.base + start
                ),
            ));
        };
        let text: String = rest
            .get(..n)
            .unwrap_or(&[])
            .iter()
            .map(|&b| char::from(b))
            .collect();
        self.pos = start + n + 1;
        Ok(text)
    }

    fn new_obj(&mut self, o: Obj) -> Val {
        self.arena.push(o);
        Val::Obj(self.arena.len() - 1)
    }

    fn obj(&self, v: Val) -> Option<&Obj> {
        match v {
            Val::Obj(i) => self.arena.get(i),
            _ => None,
        }
    }

    fn push(&mut self, v: Val) {
        self.stack.push(v);
    }

    fn pop(&mut self, at: usize) -> Result<Val, At> {
        let floor = self.marks.last().copied().unwrap_or(0);
        if self.stack.len() <= floor {
            return Err(self.err(at, "pickle stack underflow"));
        }
        self.stack
            .pop()
            .ok_or_else(|| self.err(at, "pickle stack underflow"))
    }

    fn top(&self, at: usize) -> Result<Val, At> {
        self.stack
            .last()
            .copied()
            .ok_or_else(|| self.err(at, "pickle stack is empty"))
    }

    fn pop_mark(&mut self, at: usize) -> Result<Vec<Val>, At> {
        let mark = self
            .marks
            .pop()
            .ok_or_else(|| self.err(at, "pickle has no MARK"))?;
        if mark > self.stack.len() {
            return Err(self.err(at, "pickle MARK above the stack"));
        }
        Ok(self.stack.split_off(mark))
    }

    fn memo_get(&self, key: u64, at: usize) -> Result<Val, At> {
        self.memo
            .get(&key)
            .copied()
            .ok_or_else(|| self.err(at, format!("pickle memo key {key} is not set")))
    }

    fn memo_put(&mut self, key: u64, at: usize) -> Result<(), At> {
        let v = self.top(at)?;
        self.memo.insert(key, v);
        Ok(())
    }

    fn str_val(&mut self, bytes: &[u8], at: usize) -> Result<Val, At> {
        let s = std::str::from_utf8(bytes)
            .map_err(|_| self.err(at, "pickle string is not UTF-8"))?
            .to_string();
        Ok(self.new_obj(Obj::Str(s)))
    }

    /// Python 2 `str` (8-bit): a latin-1 string.
    fn latin1_val(&mut self, bytes: &[u8]) -> Val {
        let s: String = bytes.iter().map(|&b| char::from(b)).collect();
        self.new_obj(Obj::Str(s))
    }

    fn append_to(&mut self, list: Val, items: Vec<Val>, at: usize) -> Result<(), At> {
        match list {
            Val::Obj(i) => match self.arena.get_mut(i) {
                Some(Obj::List(l)) => {
                    l.extend(items);
                    Ok(())
                }
                _ => Err(self.err(at, "APPEND to something that is not a list")),
            },
            _ => Err(self.err(at, "APPEND to something that is not a list")),
        }
    }

    fn set_items(&mut self, dict: Val, items: Vec<Val>, at: usize) -> Result<(), At> {
        if !items.len().is_multiple_of(2) {
            return Err(self.err(at, "SETITEMS with an odd number of values"));
        }
        let pairs: Vec<(Val, Val)> = items
            .chunks_exact(2)
            .filter_map(|c| match c {
                [k, v] => Some((*k, *v)),
                _ => None,
            })
            .collect();
        match dict {
            Val::Obj(i) => match self.arena.get_mut(i) {
                Some(Obj::Dict(d)) => {
                    d.extend(pairs);
                    Ok(())
                }
                _ => Err(self.err(at, "SETITEM on something that is not a dict")),
            },
            _ => Err(self.err(at, "SETITEM on something that is not a dict")),
        }
    }

    fn run(&mut self) -> Result<Val, At> {
        loop {
            let at = self.pos;
            let op = self.u8()?;
            match op {
                0x80 => {
                    // PROTO
                    let p = self.u8()?;
                    if p > 5 {
                        return Err(self.err(at, format!("unsupported pickle protocol {p}")));
                    }
                }
                0x95 => {
                    // FRAME: just a length hint
                    self.len_u64()?;
                }
                b'(' => self.marks.push(self.stack.len()),
                b'.' => {
                    let v = self.pop(at)?;
                    return Ok(v);
                }
                b'0' => {
                    if self.marks.last() == Some(&self.stack.len()) {
                        self.pop_mark(at)?;
                    } else {
                        self.pop(at)?;
                    }
                }
                b'1' => {
                    self.pop_mark(at)?;
                }
                b'2' => {
                    let v = self.top(at)?;
                    self.push(v);
                }
                b'N' => self.push(Val::None),
                0x88 => self.push(Val::Bool(true)),
                0x89 => self.push(Val::Bool(false)),
                b'I' => {
                    let line = self.line()?;
                    let v = match line.as_str() {
                        "00" => Val::Bool(false),
                        "01" => Val::Bool(true),
                        t => Val::Int(self.parse_int(t, at)?),
                    };
                    self.push(v);
                }
                b'J' => {
                    let v = i32::from_le_bytes(self.arr()?);
                    self.push(Val::Int(i64::from(v)));
                }
                b'K' => {
                    let v = self.u8()?;
                    self.push(Val::Int(i64::from(v)));
                }
                b'M' => {
                    let v = u16::from_le_bytes(self.arr()?);
                    self.push(Val::Int(i64::from(v)));
                }
                b'L' => {
                    let line = self.line()?;
                    let v = self.parse_int(line.trim_end_matches('L'), at)?;
                    self.push(Val::Int(v));
                }
                0x8a | 0x8b => {
                    let n = if op == 0x8a {
                        usize::from(self.u8()?)
                    } else {
                        let n = i32::from_le_bytes(self.arr()?);
                        usize::try_from(n).map_err(|_| self.err(at, "negative LONG4 length"))?
                    };
                    let bytes = self.take(n)?.to_vec();
                    let v = long_from_bytes(&bytes)
                        .ok_or_else(|| self.err(at, "integer does not fit in 64 bits"))?;
                    self.push(Val::Int(v));
                }
                b'G' => {
                    let v = f64::from_be_bytes(self.arr()?);
                    self.push(Val::Float(v));
                }
                b'F' => {
                    let line = self.line()?;
                    let v = parse_py_float(line.trim())
                        .ok_or_else(|| self.err(at, format!("bad float '{line}'")))?;
                    self.push(Val::Float(v));
                }
                b'U' | b'T' => {
                    let n = if op == b'U' {
                        usize::from(self.u8()?)
                    } else {
                        let n = i32::from_le_bytes(self.arr()?);
                        usize::try_from(n).map_err(|_| self.err(at, "negative string length"))?
                    };
                    let bytes = self.take(n)?.to_vec();
                    let v = self.latin1_val(&bytes);
                    self.push(v);
                }
                b'S' => {
                    let line = self.line()?;
                    let bytes =
                        unquote_py2(&line).ok_or_else(|| self.err(at, "bad STRING argument"))?;
                    let v = self.latin1_val(&bytes);
                    self.push(v);
                }
                b'X' | 0x8c | 0x8d => {
                    let n = match op {
                        b'X' => self.len_u32()?,
                        0x8c => usize::from(self.u8()?),
                        _ => self.len_u64()?,
                    };
                    let bytes = self.take(n)?.to_vec();
                    let v = self.str_val(&bytes, at)?;
                    self.push(v);
                }
                b'V' => {
                    let line = self.line()?;
                    let s = raw_unicode_unescape(&line)
                        .ok_or_else(|| self.err(at, "bad UNICODE argument"))?;
                    let v = self.new_obj(Obj::Str(s));
                    self.push(v);
                }
                b'B' | b'C' | 0x8e | 0x96 => {
                    let n = match op {
                        b'B' => self.len_u32()?,
                        b'C' => usize::from(self.u8()?),
                        _ => self.len_u64()?,
                    };
                    let bytes = self.take(n)?.to_vec();
                    let v = self.new_obj(Obj::Bytes(bytes));
                    self.push(v);
                }
                b']' => {
                    let v = self.new_obj(Obj::List(Vec::new()));
                    self.push(v);
                }
                b'a' => {
                    let item = self.pop(at)?;
                    let list = self.top(at)?;
                    self.append_to(list, vec![item], at)?;
                }
                b'e' => {
                    let items = self.pop_mark(at)?;
                    let list = self.top(at)?;
                    self.append_to(list, items, at)?;
                }
                b'l' => {
                    let items = self.pop_mark(at)?;
                    let v = self.new_obj(Obj::List(items));
                    self.push(v);
                }
                b')' => {
                    let v = self.new_obj(Obj::Tuple(Vec::new()));
                    self.push(v);
                }
                b't' => {
                    let items = self.pop_mark(at)?;
                    let v = self.new_obj(Obj::Tuple(items));
                    self.push(v);
                }
                0x85..=0x87 => {
                    let n = usize::from(op - 0x84);
                    let mut items = Vec::with_capacity(n);
                    for _ in 0..n {
                        items.push(self.pop(at)?);
                    }
                    items.reverse();
                    let v = self.new_obj(Obj::Tuple(items));
                    self.push(v);
                }
                b'}' => {
                    let v = self.new_obj(Obj::Dict(Vec::new()));
                    self.push(v);
                }
                b's' => {
                    let value = self.pop(at)?;
                    let key = self.pop(at)?;
                    let dict = self.top(at)?;
                    self.set_items(dict, vec![key, value], at)?;
                }
                b'u' => {
                    let items = self.pop_mark(at)?;
                    let dict = self.top(at)?;
                    self.set_items(dict, items, at)?;
                }
                b'd' => {
                    let items = self.pop_mark(at)?;
                    let dict = self.new_obj(Obj::Dict(Vec::new()));
                    self.set_items(dict, items, at)?;
                    self.push(dict);
                }
                b'c' => {
                    let module = self.line()?;
                    let name = self.line()?;
                    let g = global(&module, &name).map_err(|m| self.err(at, m))?;
                    let v = self.new_obj(Obj::Global(g));
                    self.push(v);
                }
                0x93 => {
                    let name = self.pop(at)?;
                    let module = self.pop(at)?;
                    let (Some(Obj::Str(module)), Some(Obj::Str(name))) =
                        (self.obj(module), self.obj(name))
                    else {
                        return Err(self.err(at, "STACK_GLOBAL needs two strings"));
                    };
                    let g = global(module, name).map_err(|m| self.err(at, m))?;
                    let v = self.new_obj(Obj::Global(g));
                    self.push(v);
                }
                b'R' => {
                    let args = self.pop(at)?;
                    let func = self.pop(at)?;
                    let v = self.reduce(func, args, at)?;
                    self.push(v);
                }
                b'b' => {
                    let state = self.pop(at)?;
                    let target = self.top(at)?;
                    self.build(target, state, at)?;
                }
                b'p' => {
                    let line = self.line()?;
                    let key = line
                        .trim()
                        .parse()
                        .map_err(|_| self.err(at, format!("bad PUT key '{line}'")))?;
                    self.memo_put(key, at)?;
                }
                b'q' => {
                    let key = u64::from(self.u8()?);
                    self.memo_put(key, at)?;
                }
                b'r' => {
                    let key = u64::from(u32::from_le_bytes(self.arr()?));
                    self.memo_put(key, at)?;
                }
                0x94 => {
                    let key = self.memo.len() as u64;
                    self.memo_put(key, at)?;
                }
                b'g' => {
                    let line = self.line()?;
                    let key = line
                        .trim()
                        .parse()
                        .map_err(|_| self.err(at, format!("bad GET key '{line}'")))?;
                    let v = self.memo_get(key, at)?;
                    self.push(v);
                }
                b'h' => {
                    let key = u64::from(self.u8()?);
                    let v = self.memo_get(key, at)?;
                    self.push(v);
                }
                b'j' => {
                    let key = u64::from(u32::from_le_bytes(self.arr()?));
                    let v = self.memo_get(key, at)?;
                    self.push(v);
                }
                _ => {
                    return Err(self.err(
                        at,
                        format!(
                            "unsupported pickle opcode {} at byte {}",
                            op_name(op),
                            self.base + at
                        ),
                    ));
                }
            }
        }
    }

    fn parse_int(&self, t: &str, at: usize) -> Result<i64, At> {
        let t = t.trim();
        t.parse::<i64>().map_err(|_| {
            if !t.is_empty()
                && t.trim_start_matches('-')
                    .bytes()
                    .all(|b| b.is_ascii_digit())
            {
                self.err(at, format!("integer {t} does not fit in 64 bits"))
            } else {
                self.err(at, format!("bad integer '{t}'"))
            }
        })
    }

    /// The items of a tuple argument.
    fn tuple(&self, v: Val, at: usize, what: &str) -> Result<Vec<Val>, At> {
        match self.obj(v) {
            Some(Obj::Tuple(items)) => Ok(items.clone()),
            _ => Err(self.err(at, format!("{what}: expected a tuple"))),
        }
    }

    fn string(&self, v: Val, at: usize, what: &str) -> Result<String, At> {
        match self.obj(v) {
            Some(Obj::Str(s)) => Ok(s.clone()),
            _ => Err(self.err(at, format!("{what}: expected a string"))),
        }
    }

    /// Bytes, or a Python 2 / latin-1 string standing for them.
    fn bytes(&self, v: Val, at: usize, what: &str) -> Result<Vec<u8>, At> {
        match self.obj(v) {
            Some(Obj::Bytes(b)) => Ok(b.clone()),
            Some(Obj::Str(s)) => latin1_bytes(s)
                .ok_or_else(|| self.err(at, format!("{what}: string is not latin-1"))),
            _ => Err(self.err(at, format!("{what}: expected bytes"))),
        }
    }

    fn shape(&self, v: Val, at: usize) -> Result<Vec<usize>, At> {
        let items = match self.obj(v) {
            Some(Obj::Tuple(items) | Obj::List(items)) => items,
            _ => return Err(self.err(at, "array shape: expected a tuple")),
        };
        items
            .iter()
            .map(|d| match d {
                Val::Int(n) => usize::try_from(*n)
                    .map_err(|_| self.err(at, format!("array shape: bad dimension {n}"))),
                _ => Err(self.err(at, "array shape: dimension is not an int")),
            })
            .collect()
    }

    fn dtype(&self, v: Val, at: usize) -> Result<Dtype, At> {
        let Some(Obj::Dtype { descr, byteorder }) = self.obj(v) else {
            return Err(self.err(at, "expected a numpy.dtype"));
        };
        let mut dt = Dtype::parse(descr)
            .ok_or_else(|| self.err(at, format!("unsupported dtype '{descr}'")))?;
        if matches!(byteorder, Some('>')) {
            dt.big_endian = true;
        }
        if matches!(byteorder, Some('<')) {
            dt.big_endian = false;
        }
        Ok(dt)
    }

    fn reduce(&mut self, func: Val, args: Val, at: usize) -> Result<Val, At> {
        let Some(Obj::Global(g)) = self.obj(func) else {
            return Err(self.err(at, "REDUCE on something that is not a known global"));
        };
        let g = *g;
        let args = self.tuple(args, at, "REDUCE arguments")?;
        match (g, args.as_slice()) {
            (Global::Reconstruct, [cls, _shape, _typecode]) => {
                if !matches!(self.obj(*cls), Some(Obj::Global(Global::Ndarray))) {
                    return Err(self.err(at, "_reconstruct of a class other than numpy.ndarray"));
                }
                Ok(self.new_obj(Obj::EmptyArray))
            }
            (Global::Dtype, [descr, ..]) => {
                let descr = self.string(*descr, at, "numpy.dtype")?;
                Ok(self.new_obj(Obj::Dtype {
                    descr,
                    byteorder: None,
                }))
            }
            (Global::Scalar, [dtype, data]) => {
                let dt = self.dtype(*dtype, at)?;
                if dt.kind == Kind::Object {
                    // scalar(dtype('O'), obj) is the object itself
                    return Ok(*data);
                }
                let bytes = self.bytes(*data, at, "numpy scalar")?;
                let a = decode_numeric(dt, &[], &bytes, false).map_err(|m| self.err(at, m))?;
                Ok(match a {
                    NpyArray::F64 { data, .. } => Val::Float(data.first().copied().unwrap_or(0.0)),
                    NpyArray::I64 { data, .. } => Val::Int(data.first().copied().unwrap_or(0)),
                    NpyArray::Bool { data, .. } => {
                        Val::Bool(data.first().copied().unwrap_or(false))
                    }
                    NpyArray::Object { .. } => Val::None,
                })
            }
            (Global::FromBuffer, [buf, dtype, shape, order]) => {
                let dt = self.dtype(*dtype, at)?;
                let shape = self.shape(*shape, at)?;
                let order = self.string(*order, at, "_frombuffer order")?;
                let bytes = self.bytes(*buf, at, "_frombuffer buffer")?;
                if dt.kind == Kind::Object {
                    return Err(self.err(at, "_frombuffer of an object dtype"));
                }
                let a = decode_numeric(dt, &shape, &bytes, order == "F")
                    .map_err(|m| self.err(at, m))?;
                Ok(self.new_obj(Obj::Array {
                    shape,
                    data: ArrData::Numeric(a),
                }))
            }
            (Global::Int, [x, ..]) => match (x, self.obj(*x)) {
                (Val::Int(i), _) => Ok(Val::Int(*i)),
                (Val::Bool(b), _) => Ok(Val::Int(i64::from(*b))),
                (_, Some(Obj::Str(s))) => {
                    let s = s.clone();
                    Ok(Val::Int(self.parse_int(&s, at)?))
                }
                _ => Err(self.err(at, "builtins.int of an unsupported value")),
            },
            (Global::CodecsEncode, [text, encoding]) => {
                let text = self.string(*text, at, "_codecs.encode")?;
                let encoding = self.string(*encoding, at, "_codecs.encode")?;
                if !matches!(encoding.as_str(), "latin1" | "latin-1" | "iso-8859-1") {
                    return Err(self.err(at, format!("_codecs.encode with encoding '{encoding}'")));
                }
                let bytes = latin1_bytes(&text)
                    .ok_or_else(|| self.err(at, "_codecs.encode: text is not latin-1"))?;
                Ok(self.new_obj(Obj::Bytes(bytes)))
            }
            (Global::Ndarray, _) => Err(self.err(at, "calling numpy.ndarray is not supported")),
            (g, a) => Err(self.err(at, format!("{g:?} called with {} arguments", a.len()))),
        }
    }

    fn build(&mut self, target: Val, state: Val, at: usize) -> Result<(), At> {
        let Val::Obj(index) = target else {
            return Err(self.err(at, "BUILD on a plain value"));
        };
        match self.arena.get(index) {
            Some(Obj::Dtype { .. }) => {
                let st = self.tuple(state, at, "dtype state")?;
                let order = match st.get(1) {
                    Some(v) => self.string(*v, at, "dtype byte order")?,
                    None => return Err(self.err(at, "dtype state too short")),
                };
                if let Some(names) = st.get(3)
                    && !matches!(names, Val::None)
                {
                    return Err(self.err(at, "unsupported dtype: structured arrays"));
                }
                if let Some(Obj::Dtype { byteorder, .. }) = self.arena.get_mut(index) {
                    *byteorder = order.chars().next();
                }
                Ok(())
            }
            Some(Obj::EmptyArray) => {
                let st = self.tuple(state, at, "ndarray state")?;
                // (version, shape, dtype, is_fortran, data) or the old form
                // without the version.
                let st = match st.as_slice() {
                    [_version, rest @ ..] if rest.len() == 4 => rest.to_vec(),
                    s if s.len() == 4 => s.to_vec(),
                    _ => return Err(self.err(at, "ndarray state of unexpected length")),
                };
                let [shape, dtype, fortran, data] = st.as_slice() else {
                    return Err(self.err(at, "ndarray state of unexpected length"));
                };
                let shape = self.shape(*shape, at)?;
                let dt = self.dtype(*dtype, at)?;
                let fortran = match fortran {
                    Val::Bool(b) => *b,
                    Val::Int(i) => *i != 0,
                    _ => return Err(self.err(at, "ndarray state: is_fortran is not a bool")),
                };
                let count =
                    element_count(&shape).ok_or_else(|| self.err(at, "array shape overflows"))?;
                let data = if dt.kind == Kind::Object {
                    let items = match self.obj(*data) {
                        Some(Obj::List(items)) => items.clone(),
                        _ => return Err(self.err(at, "object array data is not a list")),
                    };
                    if items.len() != count {
                        return Err(self.err(
                            at,
                            format!(
                                "object array of shape {shape:?} holds {} items",
                                items.len()
                            ),
                        ));
                    }
                    // numpy lists the items in C order even for Fortran arrays.
                    ArrData::Object(items)
                } else {
                    let bytes = self.bytes(*data, at, "ndarray data")?;
                    ArrData::Numeric(
                        decode_numeric(dt, &shape, &bytes, fortran).map_err(|m| self.err(at, m))?,
                    )
                };
                if let Some(slot) = self.arena.get_mut(index) {
                    *slot = Obj::Array { shape, data };
                }
                Ok(())
            }
            _ => Err(self.err(at, "BUILD on an unsupported object")),
        }
    }

    /// Turns a value into a [`PyValue`], spending `budget` (values produced).
    fn convert(&self, v: Val, depth: usize, budget: &mut usize, at: usize) -> Result<PyValue, At> {
        if depth > MAX_DEPTH {
            return Err(At::new(at, "pickled values nested too deeply"));
        }
        *budget = budget
            .checked_sub(1)
            .ok_or_else(|| At::new(at, "pickle expands to too many values"))?;
        let index = match v {
            Val::None => return Ok(PyValue::None),
            Val::Bool(b) => return Ok(PyValue::Bool(b)),
            Val::Int(i) => return Ok(PyValue::Int(i)),
            Val::Float(f) => return Ok(PyValue::Float(f)),
            Val::Obj(i) => i,
        };
        let seq = |items: &[Val], budget: &mut usize| -> Result<Vec<PyValue>, At> {
            items
                .iter()
                .map(|&x| self.convert(x, depth + 1, budget, at))
                .collect()
        };
        Ok(match self.arena.get(index) {
            Some(Obj::Str(s)) => PyValue::Str(s.clone()),
            Some(Obj::Bytes(b)) => {
                *budget = budget
                    .checked_sub(b.len() / 8)
                    .ok_or_else(|| At::new(at, "pickle expands to too many values"))?;
                PyValue::Bytes(b.clone())
            }
            Some(Obj::Tuple(items)) => PyValue::Tuple(seq(items, budget)?),
            Some(Obj::List(items)) => PyValue::List(seq(items, budget)?),
            Some(Obj::Dict(pairs)) => {
                let mut out = Vec::with_capacity(pairs.len());
                for &(k, x) in pairs {
                    out.push((
                        self.convert(k, depth + 1, budget, at)?,
                        self.convert(x, depth + 1, budget, at)?,
                    ));
                }
                PyValue::Dict(out)
            }
            Some(Obj::Array { shape, data }) => PyValue::Array(match data {
                ArrData::Numeric(a) => {
                    *budget = budget
                        .checked_sub(a.len())
                        .ok_or_else(|| At::new(at, "pickle expands to too many values"))?;
                    a.clone()
                }
                ArrData::Object(items) => NpyArray::Object {
                    shape: shape.clone(),
                    items: seq(items, budget)?,
                },
            }),
            Some(Obj::EmptyArray) => {
                return Err(At::new(
                    at,
                    "pickled ndarray was never given its data (BUILD)",
                ));
            }
            Some(Obj::Global(g)) => {
                return Err(At::new(
                    at,
                    format!("pickle leaves the global {g:?} as a value"),
                ));
            }
            Some(Obj::Dtype { descr, .. }) => {
                return Err(At::new(
                    at,
                    format!("pickle leaves dtype '{descr}' as a value"),
                ));
            }
            None => return Err(At::new(at, "internal: dangling pickle reference")),
        })
    }
}

/// Resolves a `module.name` global against the allowed list.
fn global(module: &str, name: &str) -> Result<Global, String> {
    Ok(match (module, name) {
        ("numpy.core.multiarray" | "numpy._core.multiarray", "_reconstruct") => Global::Reconstruct,
        ("numpy", "ndarray") => Global::Ndarray,
        ("numpy", "dtype") => Global::Dtype,
        ("numpy.core.multiarray" | "numpy._core.multiarray", "scalar") => Global::Scalar,
        ("numpy.core.numeric" | "numpy._core.numeric", "_frombuffer") => Global::FromBuffer,
        ("builtins" | "__builtin__", "int") => Global::Int,
        ("_codecs", "encode") => Global::CodecsEncode,
        _ => {
            let shown: String = format!("{module}.{name}").chars().take(200).collect();
            return Err(format!(
                "pickle refers to the global '{shown}', which is not allowed (only numpy's own array reconstruction globals are)"
            ));
        }
    })
}

/// Little-endian two's complement integer of `bytes`, `None` beyond 64 bits.
fn long_from_bytes(bytes: &[u8]) -> Option<i64> {
    let Some(&last) = bytes.last() else {
        return Some(0);
    };
    let negative = last & 0x80 != 0;
    let fill = if negative { 0xFF } else { 0x00 };
    let mut buf = [fill; 8];
    for (i, &b) in bytes.iter().enumerate() {
        match buf.get_mut(i) {
            Some(slot) => *slot = b,
            None if b == fill => {}
            None => return None,
        }
    }
    let v = i64::from_le_bytes(buf);
    // the sign of the truncated value must match the full one
    if (v < 0) != negative {
        return None;
    }
    Some(v)
}

fn latin1_bytes(s: &str) -> Option<Vec<u8>> {
    s.chars().map(|c| u8::try_from(u32::from(c)).ok()).collect()
}

fn parse_py_float(t: &str) -> Option<f64> {
    match t {
        "inf" => Some(f64::INFINITY),
        "-inf" => Some(f64::NEG_INFINITY),
        "nan" | "-nan" => Some(f64::NAN),
        _ => t.parse().ok(),
    }
}

/// The value of a protocol-0 `STRING` argument (a quoted Python 2 repr).
fn unquote_py2(line: &str) -> Option<Vec<u8>> {
    let b = line.trim_end().as_bytes();
    let (&q, rest) = b.split_first()?;
    let (&q2, body) = rest.split_last()?;
    if !(q == b'\'' || q == b'"') || q2 != q {
        return None;
    }
    let mut out = Vec::with_capacity(body.len());
    let mut i = 0;
    while let Some(&c) = body.get(i) {
        i += 1;
        if c != b'\\' {
            out.push(c);
            continue;
        }
        let e = *body.get(i)?;
        i += 1;
        match e {
            b'n' => out.push(b'\n'),
            b't' => out.push(b'\t'),
            b'r' => out.push(b'\r'),
            b'0' => out.push(0),
            b'x' => {
                let h = std::str::from_utf8(body.get(i..i + 2)?).ok()?;
                out.push(u8::from_str_radix(h, 16).ok()?);
                i += 2;
            }
            other => out.push(other),
        }
    }
    Some(out)
}

/// Decodes protocol-0 `UNICODE` text (raw-unicode-escape).
fn raw_unicode_unescape(line: &str) -> Option<String> {
    let chars: Vec<char> = line.chars().collect();
    let mut out = String::with_capacity(chars.len());
    let mut i = 0;
    while let Some(&c) = chars.get(i) {
        if c == '\\' && matches!(chars.get(i + 1), Some('u' | 'U')) {
            let n = if chars.get(i + 1) == Some(&'u') { 4 } else { 8 };
            let hex: String = chars.get(i + 2..i + 2 + n)?.iter().collect();
            out.push(char::from_u32(u32::from_str_radix(&hex, 16).ok()?)?);
            i += 2 + n;
        } else {
            out.push(c);
            i += 1;
        }
    }
    Some(out)
}
