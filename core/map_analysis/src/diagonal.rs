//! Diagonality metrics of a functional map and the `Diagonal_analysis`
//! result folder.

use std::path::{Path, PathBuf};

use dynmesh_report::{
    Column, HeatmapOptions, Panel, Row, Series, Table, evolution_summary, heatmap, line_plot,
};

use crate::{AnalysisError, DIAGONAL_DIR, Matrix, check_labels};

/// The rate of the exponential decay metric: `ED = Σ c² e^{−ED_RATE |i−j|} / Σ c²`.
pub const ED_RATE: f64 = 0.5;

/// The energy fractions of the bandwidth summaries `bandwidth_90`,
/// `bandwidth_95`, `bandwidth_99`.
pub const BANDWIDTH_FRACTIONS: [f64; 3] = [0.90, 0.95, 0.99];

/// Tolerance of [`bandwidth_at`]: `CDF(k) ≥ fraction − BANDWIDTH_TOL` counts
/// as reaching the fraction (so that a band holding exactly 90 % of the
/// energy is not missed by a rounding error).
const BANDWIDTH_TOL: f64 = 1e-12;

/// The diagonality metrics of one `k2 × k1` matrix (see the crate
/// documentation for the definitions).
#[derive(Debug, Clone, PartialEq)]
pub struct DiagonalityMetrics {
    /// `k2`, the number of rows.
    pub rows: usize,
    /// `k1`, the number of columns.
    pub cols: usize,
    /// `Σ c_ij²` (may overflow to `inf` for values above ~1e154; the other
    /// metrics are computed on the matrix scaled by `1 / max|c_ij|` and stay
    /// exact).
    pub energy: f64,
    /// `MI = 1 − Σ |i−j|² c² / (d_max² Σ c²)`, `d_max = max(k1, k2) − 1`;
    /// 1 for a `1 × 1` matrix.
    pub moment_of_inertia: f64,
    /// `ED = Σ c² e^{−0.5 |i−j|} / Σ c²`.
    pub exponential_decay: f64,
    /// `CDF(0)`: the fraction of the energy on the main diagonal.
    pub diagonal_energy: f64,
    /// Smallest `k` with `CDF(k) ≥ 0.90`.
    pub bandwidth_90: usize,
    /// Smallest `k` with `CDF(k) ≥ 0.95`.
    pub bandwidth_95: usize,
    /// Smallest `k` with `CDF(k) ≥ 0.99`.
    pub bandwidth_99: usize,
    /// `CDF(k)` for `k = 0 ..= d_max` (`max(k1, k2)` values, non-decreasing,
    /// the last exactly 1).
    pub cdf: Vec<f64>,
}

/// The energy `Σ c²` of each diagonal band `|i − j| = d`, `d = 0 ..= d_max`,
/// of the matrix scaled by `1 / max|c|`, and that scale. `None` when every
/// value is 0.
fn band_energies(c: &Matrix) -> Option<(Vec<f64>, f64)> {
    let (rows, cols) = (c.rows(), c.cols());
    let max = c.data().iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if max == 0.0 {
        return None;
    }
    let inv = 1.0 / max;
    let mut band = vec![0.0; rows.max(cols)];
    for (i, row) in c.data().chunks_exact(cols).enumerate() {
        for (j, v) in row.iter().enumerate() {
            let s = v * inv;
            band[i.abs_diff(j)] += s * s;
        }
    }
    Some((band, max))
}

/// `(Σ_d d² band[d], Σ_d e^{−0.5 d} band[d], Σ_d band[d])` and the CDF.
fn from_bands(band: &[f64]) -> (f64, f64, f64, Vec<f64>) {
    let mut cdf = Vec::with_capacity(band.len());
    let (mut inertia, mut decay, mut total) = (0.0, 0.0, 0.0);
    for (d, e) in band.iter().enumerate() {
        let df = d as f64;
        inertia += df * df * e;
        decay += (-ED_RATE * df).exp() * e;
        total += e;
        cdf.push(total);
    }
    for v in &mut cdf {
        *v /= total;
    }
    // The last prefix sum is `total` itself, so the last value is exactly 1.
    (inertia, decay, total, cdf)
}

fn mi_from(inertia: f64, total: f64, rows: usize, cols: usize) -> f64 {
    let d_max = (rows.max(cols) - 1) as f64;
    if d_max == 0.0 {
        1.0
    } else {
        1.0 - inertia / (d_max * d_max * total)
    }
}

/// All the diagonality metrics of `c` in one pass over the cells.
/// Errors: [`AnalysisError::ZeroEnergy`] when every value is 0.
pub fn diagonality(c: &Matrix) -> Result<DiagonalityMetrics, AnalysisError> {
    let (band, scale) = band_energies(c).ok_or(AnalysisError::ZeroEnergy)?;
    let (inertia, decay, total, cdf) = from_bands(&band);
    let bw = |f: f64| bandwidth_at(&cdf, f).unwrap_or(cdf.len().saturating_sub(1));
    Ok(DiagonalityMetrics {
        rows: c.rows(),
        cols: c.cols(),
        energy: total * scale * scale,
        moment_of_inertia: mi_from(inertia, total, c.rows(), c.cols()),
        exponential_decay: decay / total,
        diagonal_energy: cdf.first().copied().unwrap_or(f64::NAN),
        bandwidth_90: bw(BANDWIDTH_FRACTIONS[0]),
        bandwidth_95: bw(BANDWIDTH_FRACTIONS[1]),
        bandwidth_99: bw(BANDWIDTH_FRACTIONS[2]),
        cdf,
    })
}

/// The moment of inertia metric `MI = 1 − Σ |i−j|² c² / (d_max² Σ c²)`
/// (1 for a `1 × 1` matrix). Errors: [`AnalysisError::ZeroEnergy`].
pub fn moment_of_inertia(c: &Matrix) -> Result<f64, AnalysisError> {
    let (band, _) = band_energies(c).ok_or(AnalysisError::ZeroEnergy)?;
    let (inertia, _, total, _) = from_bands(&band);
    Ok(mi_from(inertia, total, c.rows(), c.cols()))
}

/// The exponential decay metric `ED = Σ c² e^{−0.5 |i−j|} / Σ c²`.
/// Errors: [`AnalysisError::ZeroEnergy`].
pub fn exponential_decay(c: &Matrix) -> Result<f64, AnalysisError> {
    let (band, _) = band_energies(c).ok_or(AnalysisError::ZeroEnergy)?;
    let (_, decay, total, _) = from_bands(&band);
    Ok(decay / total)
}

/// The CDF bandwidth curve `CDF(k) = Σ_{|i−j| ≤ k} c² / Σ c²` for
/// `k = 0 ..= max(k1, k2) − 1`. Errors: [`AnalysisError::ZeroEnergy`].
pub fn cdf_bandwidth(c: &Matrix) -> Result<Vec<f64>, AnalysisError> {
    let (band, _) = band_energies(c).ok_or(AnalysisError::ZeroEnergy)?;
    Ok(from_bands(&band).3)
}

/// The smallest bandwidth `k` whose band holds at least `fraction` of the
/// energy: the first index with `cdf[k] ≥ fraction − 1e-12`. `None` when
/// `cdf` is empty, `fraction` is not in `(0, 1]` or no value reaches it.
pub fn bandwidth_at(cdf: &[f64], fraction: f64) -> Option<usize> {
    if !(fraction > 0.0 && fraction <= 1.0) {
        return None;
    }
    cdf.iter().position(|v| *v >= fraction - BANDWIDTH_TOL)
}

/// What [`diagonal_analysis`] computed and wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct DiagonalReport {
    /// Per map, in input order: its metrics, `None` for an all-zero matrix
    /// (a `nan` row in the CSV files).
    pub metrics: Vec<Option<DiagonalityMetrics>>,
    /// Every file written, in the order written.
    pub files: Vec<PathBuf>,
}

/// Metric columns of `diagonal_metrics.csv`, after the label column `pair`.
pub(crate) const METRIC_COLUMNS: [&str; 8] = [
    "k2",
    "k1",
    "moment_of_inertia",
    "exponential_decay",
    "diagonal_energy",
    "bandwidth_90",
    "bandwidth_95",
    "bandwidth_99",
];

/// The "Isometry Transformation Tracking" of a sequence of functional maps:
/// writes into `<out_dir>/Diagonal_analysis/` (created):
///
/// * `<label>.png` per map: the heatmap of `C` (rows = target
///   eigenfunctions `i`, columns = source eigenfunctions `j`, diverging
///   colour map over the range `±max|c_ij|` common to all maps, so the
///   figures of a sequence are comparable), its metrics in the subtitle;
///   cell values are written in the cells for maps up to 12×12;
/// * `diagonal_metrics.csv`: one row per map, label column `pair` (the
///   label), then `k2, k1, moment_of_inertia, exponential_decay,
///   diagonal_energy, bandwidth_90, bandwidth_95, bandwidth_99` (`k2`, `k1`
///   and the bandwidths are integers);
/// * `cdf_bandwidth.csv`: the CDF curves, label column `k` (`0, 1, …,
///   K − 1`, `K` the largest `max(k1, k2)` of the maps), one float column
///   per map named by its label; a map smaller than `K` continues with 1
///   (its band already holds all the energy);
/// * `diagonal_metrics.png`: one panel per metric column (except `k2`,
///   `k1`) over the map index;
/// * `cdf_bandwidth.png`: the CDF curves of all maps, `k` on x.
///
/// An all-zero map gets a `nan` row and a `nan` CDF column (and an all-white
/// heatmap). With no maps, the two CSV files hold only their headers and no
/// plot is drawn. `maps` are `(label, C)`; labels must be unique, non-empty
/// and usable as file names (ASCII letters, digits, `_`, `-`, `.`, not
/// starting with `.`), e.g. [`crate::pair_label`]`(0, 1)` =
/// `FMC_T0000_T0001`. Nothing is written when a label is invalid.
pub fn diagonal_analysis<S: AsRef<str>>(
    out_dir: &Path,
    maps: &[(S, Matrix)],
) -> Result<DiagonalReport, AnalysisError> {
    check_labels(maps.iter().map(|(l, _)| l.as_ref()))?;
    let dir = out_dir.join(DIAGONAL_DIR);
    std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Io {
        path: dir.clone(),
        source,
    })?;
    let metrics: Vec<Option<DiagonalityMetrics>> =
        maps.iter().map(|(_, c)| diagonality(c).ok()).collect();
    let mut files = Vec::new();

    // Heatmaps, on a colour range common to the whole sequence.
    let max = maps.iter().fold(0.0_f64, |m, (_, c)| {
        c.data().iter().fold(m, |m, v| m.max(v.abs()))
    });
    for ((label, c), m) in maps.iter().zip(&metrics) {
        let label = label.as_ref();
        let subtitle = match m {
            Some(m) => format!(
                "MI = {:.4}   ED = {:.4}   diagonal energy = {:.4}   bandwidth 90/95/99 % = {}/{}/{}",
                m.moment_of_inertia,
                m.exponential_decay,
                m.diagonal_energy,
                m.bandwidth_90,
                m.bandwidth_95,
                m.bandwidth_99
            ),
            None => "all-zero matrix: metrics undefined".to_string(),
        };
        let options = HeatmapOptions {
            subtitle: Some(subtitle),
            range: (max > 0.0).then_some((-max, max)),
            annotate: c.rows().max(c.cols()) <= 12,
            ..HeatmapOptions::default()
        };
        let path = dir.join(format!("{label}.png"));
        heatmap(
            &path,
            &format!("{label}: functional map C ({}×{})", c.rows(), c.cols()),
            c.rows(),
            c.cols(),
            c.data(),
            &options,
        )?;
        files.push(path);
    }

    // diagonal_metrics.csv
    let mut table = Table::new(
        "pair",
        METRIC_COLUMNS
            .iter()
            .enumerate()
            .map(|(k, name)| {
                if !(2..5).contains(&k) {
                    Column::integer(*name)
                } else {
                    Column::float(*name)
                }
            })
            .collect(),
    );
    for ((label, c), m) in maps.iter().zip(&metrics) {
        let (r, k) = (c.rows() as f64, c.cols() as f64);
        let values = match m {
            Some(m) => vec![
                r,
                k,
                m.moment_of_inertia,
                m.exponential_decay,
                m.diagonal_energy,
                m.bandwidth_90 as f64,
                m.bandwidth_95 as f64,
                m.bandwidth_99 as f64,
            ],
            None => {
                let mut v = vec![f64::NAN; METRIC_COLUMNS.len()];
                v[0] = r;
                v[1] = k;
                v
            }
        };
        table.rows.push(Row::new(label.as_ref(), values));
    }
    let path = dir.join("diagonal_metrics.csv");
    table.write(&path)?;
    files.push(path);

    // cdf_bandwidth.csv: one column per map.
    let kmax = maps
        .iter()
        .map(|(_, c)| c.rows().max(c.cols()))
        .max()
        .unwrap_or(0);
    let cdf_value = |m: &Option<DiagonalityMetrics>, k: usize| match m {
        Some(m) => m.cdf.get(k).copied().unwrap_or(1.0),
        None => f64::NAN,
    };
    let mut cdf_table = Table::new(
        "k",
        maps.iter()
            .map(|(l, _)| Column::float(l.as_ref()))
            .collect(),
    );
    for k in 0..kmax {
        cdf_table.rows.push(Row::new(
            k.to_string(),
            metrics.iter().map(|m| cdf_value(m, k)).collect(),
        ));
    }
    let path = dir.join("cdf_bandwidth.csv");
    cdf_table.write(&path)?;
    files.push(path);

    if maps.is_empty() {
        return Ok(DiagonalReport { metrics, files });
    }

    // diagonal_metrics.png
    let labels = table.labels();
    let panels: Vec<Panel> = METRIC_COLUMNS[2..]
        .iter()
        .filter_map(|name| table.column(name).map(|v| Panel::new(*name, v)))
        .collect();
    let path = dir.join("diagonal_metrics.png");
    evolution_summary(
        &path,
        "Diagonality of the functional maps C_{t_{i-1} -> t_i}",
        &labels,
        &panels,
        &[],
    )?;
    files.push(path);

    // cdf_bandwidth.png
    let series: Vec<Series> = maps
        .iter()
        .zip(&metrics)
        .map(|((label, c), m)| {
            let n = c.rows().max(c.cols());
            Series::new(
                label.as_ref(),
                (0..n).map(|k| k as f64).collect(),
                (0..n).map(|k| cdf_value(m, k)).collect(),
            )
        })
        .collect();
    let path = dir.join("cdf_bandwidth.png");
    line_plot(
        &path,
        "CDF bandwidth: energy within |i - j| <= k",
        "bandwidth k",
        "CDF(k)",
        &series,
    )?;
    files.push(path);

    Ok(DiagonalReport { metrics, files })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn identity_is_perfectly_diagonal() {
        for n in [1, 2, 10, 100] {
            let m = diagonality(&Matrix::identity(n).unwrap()).unwrap();
            assert_eq!(m.moment_of_inertia, 1.0);
            assert_eq!(m.exponential_decay, 1.0);
            assert_eq!(m.diagonal_energy, 1.0);
            assert_eq!(m.cdf.len(), n);
            assert!(m.cdf.iter().all(|v| *v == 1.0));
            assert_eq!((m.bandwidth_90, m.bandwidth_95, m.bandwidth_99), (0, 0, 0));
            assert_eq!(m.energy, n as f64);
        }
    }

    #[test]
    fn corner_energy_has_zero_inertia_metric() {
        // Square: the anti-diagonal corners are at |i-j| = n-1 = d_max.
        for (i, j) in [(0, 4), (4, 0)] {
            let mut d = vec![0.0; 25];
            d[i * 5 + j] = -0.7;
            let c = Matrix::new(5, 5, d).unwrap();
            assert_eq!(moment_of_inertia(&c).unwrap(), 0.0);
            let m = diagonality(&c).unwrap();
            assert_eq!(m.moment_of_inertia, 0.0);
            assert_eq!(m.diagonal_energy, 0.0);
            assert_eq!(m.cdf, vec![0.0, 0.0, 0.0, 0.0, 1.0]);
            assert_eq!(m.bandwidth_90, 4);
            assert!(close(m.exponential_decay, (-2.0_f64).exp()));
        }
        // Rectangular 3×6: d_max = 5, reached at (0, 5).
        let mut d = vec![0.0; 18];
        d[5] = 3.0;
        assert_eq!(
            moment_of_inertia(&Matrix::new(3, 6, d).unwrap()).unwrap(),
            0.0
        );
    }

    #[test]
    fn band_matrix_analytic() {
        // Tridiagonal n×n: diagonal a, off-diagonals b.
        let (n, a, b) = (8usize, 1.0, 0.5);
        let mut d = vec![0.0; n * n];
        for i in 0..n {
            d[i * n + i] = a;
            if i + 1 < n {
                d[i * n + i + 1] = b;
                d[(i + 1) * n + i] = -b;
            }
        }
        let c = Matrix::new(n, n, d).unwrap();
        let e0 = n as f64 * a * a;
        let e1 = 2.0 * (n - 1) as f64 * b * b;
        let total = e0 + e1;
        let m = diagonality(&c).unwrap();
        assert!(close(
            m.exponential_decay,
            (e0 + e1 * (-0.5_f64).exp()) / total
        ));
        assert!(close(exponential_decay(&c).unwrap(), m.exponential_decay));
        let dmax = (n - 1) as f64;
        assert!(close(m.moment_of_inertia, 1.0 - e1 / (dmax * dmax * total)));
        assert!(close(m.diagonal_energy, e0 / total));
        assert_eq!(m.cdf[1], 1.0);
        assert_eq!(m.cdf.len(), n);
        // e0/total = 8/11.5 ≈ 0.696 < 0.9: the 90 % band is k = 1.
        assert_eq!((m.bandwidth_90, m.bandwidth_99), (1, 1));
        assert_eq!(cdf_bandwidth(&c).unwrap(), m.cdf);
        assert!(close(m.energy, total));
    }

    #[test]
    fn scale_invariant_and_extreme_magnitudes() {
        let base = [[1.0, 0.2, -0.1], [0.3, 0.9, 0.05], [0.0, -0.4, 1.1]];
        let m0 = diagonality(&Matrix::from_rows(&base).unwrap()).unwrap();
        for s in [1e-200, 1e200, -3.0] {
            let rows: Vec<Vec<f64>> = base
                .iter()
                .map(|r| r.iter().map(|v| v * s).collect())
                .collect();
            let m = diagonality(&Matrix::from_rows(&rows).unwrap()).unwrap();
            assert!(close(m.moment_of_inertia, m0.moment_of_inertia));
            assert!(close(m.exponential_decay, m0.exponential_decay));
            for (a, b) in m.cdf.iter().zip(&m0.cdf) {
                assert!(close(*a, *b));
            }
        }
    }

    #[test]
    fn degenerate_inputs() {
        let z = Matrix::new(3, 3, vec![0.0; 9]).unwrap();
        assert!(matches!(diagonality(&z), Err(AnalysisError::ZeroEnergy)));
        assert!(matches!(
            moment_of_inertia(&z),
            Err(AnalysisError::ZeroEnergy)
        ));
        assert!(matches!(
            exponential_decay(&z),
            Err(AnalysisError::ZeroEnergy)
        ));
        assert!(matches!(cdf_bandwidth(&z), Err(AnalysisError::ZeroEnergy)));
        let one = diagonality(&Matrix::new(1, 1, vec![-2.0]).unwrap()).unwrap();
        assert_eq!(one.moment_of_inertia, 1.0);
        assert_eq!(one.exponential_decay, 1.0);
        assert_eq!(one.cdf, vec![1.0]);
        // A single row: d_max = 4.
        let row = diagonality(&Matrix::new(1, 5, vec![0.0, 0.0, 1.0, 0.0, 0.0]).unwrap()).unwrap();
        assert!(close(row.moment_of_inertia, 1.0 - 4.0 / 16.0));
        assert_eq!(row.cdf, vec![0.0, 0.0, 1.0, 1.0, 1.0]);
    }

    #[test]
    fn bandwidth_thresholds() {
        let cdf = [0.5, 0.9, 0.95 - 1e-15, 0.991, 1.0];
        assert_eq!(bandwidth_at(&cdf, 0.9), Some(1));
        assert_eq!(bandwidth_at(&cdf, 0.95), Some(2));
        assert_eq!(bandwidth_at(&cdf, 0.99), Some(3));
        assert_eq!(bandwidth_at(&cdf, 1.0), Some(4));
        assert_eq!(bandwidth_at(&cdf, 0.0), None);
        assert_eq!(bandwidth_at(&cdf, f64::NAN), None);
        assert_eq!(bandwidth_at(&[], 0.5), None);
    }
}
