//! Small byte-level helpers shared by the text parsers.

/// True for the ASCII whitespace the text formats separate tokens with.
#[inline]
pub(crate) fn is_ws(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c)
}

/// Index of the first non-whitespace byte at or after `i`.
#[inline]
pub(crate) fn skip_ws(s: &[u8], mut i: usize) -> usize {
    while let Some(&c) = s.get(i) {
        if !is_ws(c) {
            break;
        }
        i += 1;
    }
    i
}

/// Index of the first whitespace byte at or after `i`.
#[inline]
pub(crate) fn skip_token(s: &[u8], mut i: usize) -> usize {
    while let Some(&c) = s.get(i) {
        if is_ws(c) {
            break;
        }
        i += 1;
    }
    i
}

/// A token for an error message: at most 40 bytes, lossy UTF-8.
pub(crate) fn show(tok: &[u8]) -> String {
    let cut = tok.get(..40).unwrap_or(tok);
    let mut s = String::from_utf8_lossy(cut).into_owned();
    if tok.len() > 40 {
        s.push('…');
    }
    s
}

/// Parses a whole token as a finite or non-finite f64; `None` if it is not a number.
#[inline]
pub(crate) fn parse_f64(tok: &[u8]) -> Option<f64> {
    match fast_float2::parse_partial::<f64, _>(tok) {
        Ok((v, n)) if n == tok.len() && n > 0 => Some(v),
        _ => None,
    }
}

/// Splits `s` into lines, yielding `(1-based line number, line without '\n')`.
pub(crate) struct Lines<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Lines { data, pos: 0, line: 0 }
    }

    /// Number of the last line returned (0 before the first).
    pub(crate) fn line_number(&self) -> usize {
        self.line
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        let rest = self.data.get(self.pos..)?;
        if rest.is_empty() {
            return None;
        }
        let len = memchr::memchr(b'\n', rest).unwrap_or(rest.len());
        let line = rest.get(..len)?;
        self.pos += len + 1;
        self.line += 1;
        Some((self.line, line))
    }
}

/// Fan-triangulates a polygon given as a slice: (v0, vi, vi+1).
pub(crate) fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    if let Some((&v0, rest)) = poly.split_first() {
        for w in rest.windows(2) {
            if let [a, b] = *w {
                out.push([v0, a, b]);
            }
        }
    }
}
