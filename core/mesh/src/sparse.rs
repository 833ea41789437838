//! A minimal compressed-sparse-row matrix of `f64`, enough to hand the
//! cotangent operators to a solver crate (see [`CsrMatrix::to_triplets`]).

/// Errors raised when building a [`CsrMatrix`] from raw arrays.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SparseError {
    /// `row_ptr` does not have `n_rows + 1` non-decreasing entries ending at `nnz`.
    #[error("row_ptr is malformed: {0}")]
    BadRowPtr(&'static str),
    /// `col_idx` and `values` have different lengths.
    #[error("col_idx has {cols} entries but values has {vals}")]
    LengthMismatch { cols: usize, vals: usize },
    /// A column index is out of range, or columns of a row are not strictly increasing.
    #[error("row {row}: column indices must be strictly increasing and below {n_cols}")]
    BadColumns { row: usize, n_cols: usize },
    /// A triplet refers to a row or column outside the matrix.
    #[error("triplet ({row}, {col}) is outside a {n_rows}×{n_cols} matrix")]
    TripletOutOfRange { row: usize, col: usize, n_rows: usize, n_cols: usize },
}

/// A sparse matrix in compressed-sparse-row form.
///
/// Row `i` holds the entries `row_ptr[i]..row_ptr[i+1]` of `col_idx` and
/// `values`; inside a row the column indices are strictly increasing (sorted,
/// no duplicates). Explicit zeros may be stored (the cotangent Laplacian keeps
/// its full pattern even where a weight happens to vanish).
#[derive(Debug, Clone, PartialEq)]
pub struct CsrMatrix {
    n_rows: usize,
    n_cols: usize,
    row_ptr: Vec<usize>,
    col_idx: Vec<u32>,
    values: Vec<f64>,
}

impl CsrMatrix {
    /// Builds a matrix from CSR arrays, checking every invariant.
    pub fn from_parts(
        n_rows: usize,
        n_cols: usize,
        row_ptr: Vec<usize>,
        col_idx: Vec<u32>,
        values: Vec<f64>,
    ) -> Result<Self, SparseError> {
        if row_ptr.len() != n_rows + 1 {
            return Err(SparseError::BadRowPtr("length is not n_rows + 1"));
        }
        if col_idx.len() != values.len() {
            return Err(SparseError::LengthMismatch { cols: col_idx.len(), vals: values.len() });
        }
        if row_ptr[0] != 0 || row_ptr[n_rows] != col_idx.len() {
            return Err(SparseError::BadRowPtr("must start at 0 and end at nnz"));
        }
        for r in 0..n_rows {
            if row_ptr[r] > row_ptr[r + 1] {
                return Err(SparseError::BadRowPtr("decreasing entries"));
            }
            let cols = &col_idx[row_ptr[r]..row_ptr[r + 1]];
            let sorted = cols.windows(2).all(|w| w[0] < w[1]);
            let in_range = cols.last().is_none_or(|&c| (c as usize) < n_cols);
            if !sorted || !in_range {
                return Err(SparseError::BadColumns { row: r, n_cols });
            }
        }
        Ok(Self { n_rows, n_cols, row_ptr, col_idx, values })
    }

    /// Crate-internal constructor for arrays that are correct by construction.
    pub(crate) fn from_parts_unchecked(
        n_rows: usize,
        n_cols: usize,
        row_ptr: Vec<usize>,
        col_idx: Vec<u32>,
        values: Vec<f64>,
    ) -> Self {
        debug_assert_eq!(row_ptr.len(), n_rows + 1);
        debug_assert_eq!(col_idx.len(), values.len());
        Self { n_rows, n_cols, row_ptr, col_idx, values }
    }

    /// Builds a matrix from `(row, col, value)` triplets; duplicates are summed.
    pub fn from_triplets(
        n_rows: usize,
        n_cols: usize,
        triplets: &[(usize, usize, f64)],
    ) -> Result<Self, SparseError> {
        let mut t: Vec<(usize, usize, f64)> = triplets.to_vec();
        for &(row, col, _) in &t {
            if row >= n_rows || col >= n_cols {
                return Err(SparseError::TripletOutOfRange { row, col, n_rows, n_cols });
            }
        }
        t.sort_unstable_by_key(|&(r, c, _)| (r, c));
        let mut row_ptr = vec![0usize; n_rows + 1];
        let mut col_idx: Vec<u32> = Vec::with_capacity(t.len());
        let mut values: Vec<f64> = Vec::with_capacity(t.len());
        let mut last: Option<(usize, usize)> = None;
        for (r, c, v) in t {
            if last == Some((r, c)) {
                if let Some(x) = values.last_mut() {
                    *x += v;
                }
            } else {
                col_idx.push(c as u32);
                values.push(v);
                row_ptr[r + 1] += 1;
                last = Some((r, c));
            }
        }
        for r in 0..n_rows {
            row_ptr[r + 1] += row_ptr[r];
        }
        Ok(Self { n_rows, n_cols, row_ptr, col_idx, values })
    }

    /// A diagonal `n × n` matrix.
    pub fn from_diagonal(diag: &[f64]) -> Self {
        let n = diag.len();
        Self {
            n_rows: n,
            n_cols: n,
            row_ptr: (0..=n).collect(),
            col_idx: (0..n as u32).collect(),
            values: diag.to_vec(),
        }
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }
    /// Number of columns.
    pub fn n_cols(&self) -> usize {
        self.n_cols
    }
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.values.len()
    }
    /// Row pointers, `n_rows + 1` entries.
    pub fn row_ptr(&self) -> &[usize] {
        &self.row_ptr
    }
    /// Column index of every stored entry.
    pub fn col_idx(&self) -> &[u32] {
        &self.col_idx
    }
    /// Value of every stored entry.
    pub fn values(&self) -> &[f64] {
        &self.values
    }
    /// Mutable values (the pattern stays fixed).
    pub fn values_mut(&mut self) -> &mut [f64] {
        &mut self.values
    }
    /// The columns and values of row `i`.
    pub fn row(&self, i: usize) -> (&[u32], &[f64]) {
        let r = self.row_ptr[i]..self.row_ptr[i + 1];
        (&self.col_idx[r.clone()], &self.values[r])
    }

    /// Entry `(i, j)`, `0.0` when not stored or out of range.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        if i >= self.n_rows || j >= self.n_cols {
            return 0.0;
        }
        let (cols, vals) = self.row(i);
        match cols.binary_search(&(j as u32)) {
            Ok(k) => vals[k],
            Err(_) => 0.0,
        }
    }

    /// `y = A x`. `x` must have `n_cols` entries; returns `n_rows` entries
    /// (missing entries of a short `x` are treated as zero).
    pub fn mul_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; self.n_rows];
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = 0.0;
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                s += self.values[k] * x.get(self.col_idx[k] as usize).copied().unwrap_or(0.0);
            }
            *yi = s;
        }
        y
    }

    /// `Y = A X` for a matrix of 3-vectors (e.g. vertex positions).
    pub fn mul_vec3(&self, x: &[[f64; 3]]) -> Vec<[f64; 3]> {
        let mut y = vec![[0.0; 3]; self.n_rows];
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = [0.0; 3];
            for k in self.row_ptr[i]..self.row_ptr[i + 1] {
                if let Some(xj) = x.get(self.col_idx[k] as usize) {
                    let w = self.values[k];
                    s[0] += w * xj[0];
                    s[1] += w * xj[1];
                    s[2] += w * xj[2];
                }
            }
            *yi = s;
        }
        y
    }

    /// Dense copy, row-major `n_rows × n_cols` (for tests and small matrices).
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; self.n_cols]; self.n_rows];
        for (i, row) in d.iter_mut().enumerate() {
            let (cols, vals) = self.row(i);
            for (&c, &v) in cols.iter().zip(vals) {
                row[c as usize] = v;
            }
        }
        d
    }

    /// The diagonal, `min(n_rows, n_cols)` entries (zeros where not stored).
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n_rows.min(self.n_cols)).map(|i| self.get(i, i)).collect()
    }

    /// Whether the matrix is square and `|A_ij − A_ji| ≤ tol` for every stored entry.
    pub fn is_symmetric(&self, tol: f64) -> bool {
        if self.n_rows != self.n_cols {
            return false;
        }
        (0..self.n_rows).all(|i| {
            let (cols, vals) = self.row(i);
            cols.iter().zip(vals).all(|(&j, &v)| (v - self.get(j as usize, i)).abs() <= tol)
        })
    }

    /// Triplet export `(rows, cols, values)`, in row-major order, one triplet
    /// per stored entry (no duplicates), ready for e.g. faer's
    /// `SparseColMat::try_new_from_triplets`.
    pub fn to_triplets(&self) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let mut rows = Vec::with_capacity(self.nnz());
        for i in 0..self.n_rows {
            rows.extend(std::iter::repeat_n(i, self.row_ptr[i + 1] - self.row_ptr[i]));
        }
        let cols = self.col_idx.iter().map(|&c| c as usize).collect();
        (rows, cols, self.values.clone())
    }

    /// Gives the arrays back: `(n_rows, n_cols, row_ptr, col_idx, values)`.
    pub fn into_parts(self) -> (usize, usize, Vec<usize>, Vec<u32>, Vec<f64>) {
        (self.n_rows, self.n_cols, self.row_ptr, self.col_idx, self.values)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn triplets_roundtrip_and_ops() {
        let m = CsrMatrix::from_triplets(3, 3, &[(0, 0, 2.0), (0, 2, 1.0), (2, 0, 1.0), (1, 1, 3.0), (0, 0, 1.0)])
            .unwrap();
        assert_eq!(m.nnz(), 4);
        assert_eq!(m.get(0, 0), 3.0);
        assert_eq!(m.get(1, 2), 0.0);
        assert_eq!(m.get(7, 7), 0.0);
        assert!(m.is_symmetric(0.0));
        assert_eq!(m.diagonal(), vec![3.0, 3.0, 0.0]);
        assert_eq!(m.mul_vec(&[1.0, 1.0, 1.0]), vec![4.0, 3.0, 1.0]);
        assert_eq!(m.to_dense()[2], vec![1.0, 0.0, 0.0]);
        let (r, c, v) = m.to_triplets();
        let back = CsrMatrix::from_triplets(3, 3, &r.into_iter().zip(c).zip(v).map(|((a, b), c)| (a, b, c)).collect::<Vec<_>>())
            .unwrap();
        assert_eq!(back, m);
        let (nr, nc, rp, ci, va) = m.clone().into_parts();
        assert_eq!(CsrMatrix::from_parts(nr, nc, rp, ci, va).unwrap(), m);
    }

    #[test]
    fn rejects_bad_parts() {
        assert!(CsrMatrix::from_parts(1, 2, vec![0, 2], vec![1, 0], vec![1.0, 1.0]).is_err());
        assert!(CsrMatrix::from_parts(1, 2, vec![0, 1], vec![2], vec![1.0]).is_err());
        assert!(CsrMatrix::from_parts(1, 2, vec![0], vec![], vec![]).is_err());
        assert!(CsrMatrix::from_triplets(1, 1, &[(1, 0, 1.0)]).is_err());
        assert!(!CsrMatrix::from_triplets(2, 2, &[(0, 1, 1.0)]).unwrap().is_symmetric(0.5));
    }
}
