//! A small dense row-major matrix of finite values.

use crate::AnalysisError;

/// A dense `rows × cols` matrix of finite `f64`, row-major: entry `(i, j)` is
/// `data()[i * cols + j]`. For a functional map `C_{t_{i-1} → t_i}` the
/// shape is `k2 × k1` (rows = target eigenfunctions, columns = source
/// eigenfunctions). Always non-empty and finite (checked on construction).
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

impl Matrix {
    /// A matrix from row-major `data`. Errors: a zero dimension
    /// ([`AnalysisError::Empty`]), `data.len() != rows * cols`
    /// ([`AnalysisError::Shape`]), a non-finite value
    /// ([`AnalysisError::NonFinite`], naming the first such cell).
    pub fn new(rows: usize, cols: usize, data: Vec<f64>) -> Result<Self, AnalysisError> {
        if rows == 0 || cols == 0 {
            return Err(AnalysisError::Empty { rows, cols });
        }
        if rows.checked_mul(cols) != Some(data.len()) {
            return Err(AnalysisError::Shape {
                message: format!(
                    "{} values for a {rows}×{cols} matrix (expected {})",
                    data.len(),
                    rows.saturating_mul(cols)
                ),
            });
        }
        if let Some(k) = data.iter().position(|v| !v.is_finite()) {
            return Err(AnalysisError::NonFinite {
                row: k / cols,
                col: k % cols,
                value: data[k],
            });
        }
        Ok(Matrix { rows, cols, data })
    }

    /// A matrix from its rows (all of the same, non-zero length).
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Self, AnalysisError> {
        let cols = rows.first().map_or(0, |r| r.as_ref().len());
        let mut data = Vec::with_capacity(rows.len() * cols);
        for (i, r) in rows.iter().enumerate() {
            let r = r.as_ref();
            if r.len() != cols {
                return Err(AnalysisError::Shape {
                    message: format!("row {i} has {} values, row 0 has {cols}", r.len()),
                });
            }
            data.extend_from_slice(r);
        }
        Matrix::new(rows.len(), cols, data)
    }

    /// The `n × n` identity (`n ≥ 1`).
    pub fn identity(n: usize) -> Result<Self, AnalysisError> {
        let mut data = vec![0.0; n * n];
        for i in 0..n {
            data[i * n + i] = 1.0;
        }
        Matrix::new(n, n, data)
    }

    /// Number of rows (`k2` of a functional map).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns (`k1` of a functional map).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The values, row-major.
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Entry `(i, j)`, `None` outside the matrix.
    pub fn get(&self, i: usize, j: usize) -> Option<f64> {
        if i < self.rows && j < self.cols {
            self.data.get(i * self.cols + j).copied()
        } else {
            None
        }
    }

    /// Row `i`, `None` outside the matrix.
    pub fn row(&self, i: usize) -> Option<&[f64]> {
        if i < self.rows {
            self.data.get(i * self.cols..(i + 1) * self.cols)
        } else {
            None
        }
    }

    /// The values of the top-left `rows × cols` block, row-major (clamped to
    /// the matrix size).
    pub fn top_left(&self, rows: usize, cols: usize) -> Vec<f64> {
        let (r, c) = (rows.min(self.rows), cols.min(self.cols));
        let mut out = Vec::with_capacity(r * c);
        for i in 0..r {
            out.extend_from_slice(&self.data[i * self.cols..i * self.cols + c]);
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn construction_checks() {
        let m = Matrix::from_rows(&[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]).unwrap();
        assert_eq!((m.rows(), m.cols()), (2, 3));
        assert_eq!(m.get(1, 0), Some(4.0));
        assert_eq!(m.get(2, 0), None);
        assert_eq!(m.row(1), Some(&[4.0, 5.0, 6.0][..]));
        assert_eq!(m.top_left(1, 2), vec![1.0, 2.0]);
        assert_eq!(m.top_left(9, 9), m.data().to_vec());
        assert!(matches!(
            Matrix::new(0, 3, vec![]),
            Err(AnalysisError::Empty { .. })
        ));
        assert!(matches!(
            Matrix::new(2, 2, vec![1.0; 3]),
            Err(AnalysisError::Shape { .. })
        ));
        assert!(matches!(
            Matrix::new(2, 2, vec![1.0, 1.0, f64::NAN, 1.0]),
            Err(AnalysisError::NonFinite { row: 1, col: 0, .. })
        ));
        assert!(Matrix::from_rows(&[vec![1.0], vec![1.0, 2.0]]).is_err());
        assert!(Matrix::from_rows::<Vec<f64>>(&[]).is_err());
        assert!(Matrix::identity(0).is_err());
        assert_eq!(Matrix::identity(2).unwrap().data(), &[1.0, 0.0, 0.0, 1.0]);
    }
}
