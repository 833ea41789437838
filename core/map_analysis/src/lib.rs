//! dynmesh-map-analysis: analysis of the functional-map matrices of a mesh
//! sequence (the spec's "Isometry Transformation Tracking" and "Heatmaps
//! Similarity Metrics").
//!
//! # Conventions
//!
//! * A functional map `C = C_{t_{i-1} → t_i}` is a `k2 × k1` [`Matrix`]
//!   stored row-major: it maps the `k1` spectral coefficients of a function
//!   on the source mesh `t_{i-1}` to the `k2` coefficients on the target mesh
//!   `t_i`. Row index `i` (0-based) = target eigenfunction, column index `j`
//!   (0-based) = source eigenfunction; `c_ij = C[i][j]`.
//! * The "energy" of a cell is `c_ij²`; the distance of a cell to the main
//!   diagonal is `|i − j|`.
//! * Every value must be finite: NaN or ±∞ is an [`AnalysisError::NonFinite`]
//!   naming the cell (checked when a [`Matrix`] is built).
//!
//! # Diagonality ([`diagonality`], [`diagonal_analysis`])
//!
//! With `E = Σ c_ij²` and `d_max = max(k1, k2) − 1`:
//!
//! * moment of inertia `MI = 1 − Σ |i−j|² c_ij² / (d_max² E)`, in `[0, 1]`;
//!   `1` = all energy on the diagonal, `0` = all energy in the far corners
//!   (`|i − j| = d_max`). For a `1 × 1` matrix (`d_max = 0`) `MI = 1`.
//! * exponential decay `ED = Σ c_ij² e^{−0.5 |i−j|} / E`, in `(0, 1]`.
//! * CDF bandwidth curve `CDF(k) = Σ_{|i−j| ≤ k} c_ij² / E` for
//!   `k = 0, 1, …, d_max` (`max(k1, k2)` values; the last is exactly 1, and
//!   `CDF(k) = 1` for every larger `k`).
//! * summaries: the diagonal energy `CDF(0)`, and the bandwidths
//!   `bandwidth_90/95/99` = the smallest `k` with `CDF(k) ≥ 0.90 / 0.95 /
//!   0.99` (see [`bandwidth_at`]).
//!
//! An all-zero matrix (`E = 0`) has no defined metrics:
//! [`AnalysisError::ZeroEnergy`] from [`diagonality`], a row of `nan` in the
//! CSV files of [`diagonal_analysis`].
//!
//! # Similarity of consecutive maps ([`similarity`], [`isometric_analysis`])
//!
//! `C_a = C_{t_{i-1} → t_i}` against `C_b = C_{t_i → t_{i+1}}`, on their
//! common top-left block (`min` of the row counts × `min` of the column
//! counts, reported as `block_rows × block_cols`) when their sizes differ:
//! Jensen–Shannon divergence (base 2, in `[0, 1]`) of the normalised energy
//! distributions `c²/Σc²`, Pearson and Spearman correlation of the cell
//! values, L1 and L2 distances of the cell values.
//!
//! The library never prints; all errors are [`AnalysisError`].

mod diagonal;
mod matrix;
mod similarity;

use std::path::PathBuf;

pub use diagonal::{
    BANDWIDTH_FRACTIONS, DiagonalReport, DiagonalityMetrics, ED_RATE, bandwidth_at, cdf_bandwidth,
    diagonal_analysis, diagonality, exponential_decay, moment_of_inertia,
};
pub use matrix::Matrix;
pub use similarity::{
    Comparison, IsometricReport, Similarity, isometric_analysis, jensen_shannon, l1_distance,
    l2_distance, pearson, ranks, similarity, spearman,
};

/// Name of the folder [`diagonal_analysis`] writes into.
pub const DIAGONAL_DIR: &str = "Diagonal_analysis";
/// Name of the folder [`isometric_analysis`] writes into.
pub const ISOMETRIC_DIR: &str = "Isometric_analysis";

/// The label of the map from frame `from` to frame `to`, e.g.
/// `pair_label(0, 1) == "FMC_T0000_T0001"` (indices zero-padded to 4
/// digits, more when larger).
pub fn pair_label(from: usize, to: usize) -> String {
    format!("FMC_T{from:04}_T{to:04}")
}

/// Errors of this crate.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A matrix with no rows or no columns.
    #[error("empty {rows}×{cols} matrix")]
    Empty { rows: usize, cols: usize },
    /// The data does not have `rows × cols` values (or the rows of
    /// [`Matrix::from_rows`] have different lengths).
    #[error("shape mismatch: {message}")]
    Shape { message: String },
    /// A NaN or infinite value at `(row, col)`.
    #[error("value at ({row}, {col}) is {value}; every value must be finite")]
    NonFinite { row: usize, col: usize, value: f64 },
    /// A NaN or infinite value at position `index` of a slice given to a
    /// statistic of [`jensen_shannon`], [`pearson`], ….
    #[error("value {index} is {value}; every value must be finite")]
    NonFiniteValue { index: usize, value: f64 },
    /// Every cell is 0 (Σ c² = 0): the energy-normalised metrics are
    /// undefined.
    #[error("the matrix has zero energy (every cell is 0); the metric is undefined")]
    ZeroEnergy,
    /// Two slices of different lengths given to a paired statistic.
    #[error("{a} values against {b} values")]
    Length { a: usize, b: usize },
    /// A map label that cannot be used (empty, not usable as a file name,
    /// duplicated).
    #[error("map label {label:?}: {message}")]
    Label { label: String, message: String },
    /// Writing a result file failed.
    #[error(transparent)]
    Report(#[from] dynmesh_report::ReportError),
    /// Creating the output folder failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Checks the labels of a map sequence: non-empty, unique, usable as a file
/// name stem (ASCII letters, digits, `_`, `-`, `.`; not starting with `.`).
pub(crate) fn check_labels<S: AsRef<str>>(
    labels: impl Iterator<Item = S>,
) -> Result<(), AnalysisError> {
    let mut seen = std::collections::HashSet::new();
    for l in labels {
        let l = l.as_ref();
        let bad = |message: &str| AnalysisError::Label {
            label: l.to_string(),
            message: message.to_string(),
        };
        if l.is_empty() {
            return Err(bad("empty"));
        }
        if l.starts_with('.')
            || !l
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            return Err(bad(
                "must be ASCII letters, digits, '_', '-' or '.' and not start with '.' (it names a file)",
            ));
        }
        if !seen.insert(l.to_string()) {
            return Err(bad("appears twice"));
        }
    }
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn pair_labels() {
        assert_eq!(pair_label(0, 1), "FMC_T0000_T0001");
        assert_eq!(pair_label(12345, 12346), "FMC_T12345_T12346");
    }

    #[test]
    fn labels_checked() {
        assert!(check_labels(["a", "FMC_T0000_T0001", "x-1.2"].iter()).is_ok());
        assert!(check_labels(["a", "a"].iter()).is_err());
        assert!(check_labels([""].iter()).is_err());
        assert!(check_labels(["../x"].iter()).is_err());
        assert!(check_labels([".hidden"].iter()).is_err());
        assert!(check_labels(["a b"].iter()).is_err());
    }
}
