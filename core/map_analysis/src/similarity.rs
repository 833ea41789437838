//! Cross-heatmap similarity of consecutive functional maps and the
//! `Isometric_analysis` result folder.

use std::path::{Path, PathBuf};

use dynmesh_report::{Column, Panel, Row, Table, evolution_summary};

use crate::{AnalysisError, ISOMETRIC_DIR, Matrix, check_labels};

/// The similarity of two maps on their common top-left block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Similarity {
    /// Rows of the compared block: `min` of the two row counts.
    pub block_rows: usize,
    /// Columns of the compared block: `min` of the two column counts.
    pub block_cols: usize,
    /// Jensen–Shannon divergence (base 2, in `[0, 1]`) of the energy
    /// distributions `c²/Σc²` of the blocks; NaN when a block is all zero.
    pub jensen_shannon: f64,
    /// Pearson correlation of the cell values; NaN when a block is constant
    /// (or has a single cell).
    pub pearson: f64,
    /// Spearman rank correlation of the cell values (average ranks for
    /// ties); NaN when a block is constant (or has a single cell).
    pub spearman: f64,
    /// `Σ |a − b|` over the block.
    pub l1: f64,
    /// `sqrt(Σ (a − b)²)` over the block.
    pub l2: f64,
}

/// Compares `a = C_{t_{i-1} → t_i}` with `b = C_{t_i → t_{i+1}}` on their
/// common top-left block (the whole matrices when the sizes agree). Never
/// fails: a [`Matrix`] is non-empty and finite; undefined statistics are NaN
/// (see [`Similarity`]).
pub fn similarity(a: &Matrix, b: &Matrix) -> Similarity {
    let (r, c) = (a.rows().min(b.rows()), a.cols().min(b.cols()));
    let (x, y) = (a.top_left(r, c), b.top_left(r, c));
    // The slices are finite and of equal length: the statistics cannot fail
    // except for the documented NaN cases.
    Similarity {
        block_rows: r,
        block_cols: c,
        jensen_shannon: jensen_shannon(&x, &y).unwrap_or(f64::NAN),
        pearson: pearson(&x, &y).unwrap_or(f64::NAN),
        spearman: spearman(&x, &y).unwrap_or(f64::NAN),
        l1: l1_distance(&x, &y).unwrap_or(f64::NAN),
        l2: l2_distance(&x, &y).unwrap_or(f64::NAN),
    }
}

fn check_pair(a: &[f64], b: &[f64]) -> Result<(), AnalysisError> {
    if a.len() != b.len() {
        return Err(AnalysisError::Length {
            a: a.len(),
            b: b.len(),
        });
    }
    let finite = |v: &[f64]| v.iter().fold(true, |ok, x| ok & x.is_finite());
    if finite(a) && finite(b) {
        return Ok(());
    }
    match a.iter().zip(b).enumerate().find_map(|(k, (x, y))| {
        (!x.is_finite())
            .then_some((k, *x))
            .or_else(|| (!y.is_finite()).then_some((k, *y)))
    }) {
        Some((index, value)) => Err(AnalysisError::NonFiniteValue { index, value }),
        None => Ok(()),
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// The normalised energy distribution `p_k = a_k² / Σ a²` (computed on `a`
/// scaled by `1 / max|a|`, so it neither overflows nor underflows); `None`
/// when every value is 0.
fn energy_distribution(a: &[f64]) -> Option<Vec<f64>> {
    let m = max_abs(a);
    if m == 0.0 {
        return None;
    }
    let inv = 1.0 / m;
    let mut p: Vec<f64> = a.iter().map(|v| (v * inv) * (v * inv)).collect();
    let total: f64 = p.iter().sum();
    for v in &mut p {
        *v /= total;
    }
    Some(p)
}

/// Jensen–Shannon divergence, base 2, of the energy distributions
/// `P = a²/Σa²` and `Q = b²/Σb²` (the cells of the two matrices, flattened
/// the same way): `JSD = ½ Σ P log₂(P/M) + ½ Σ Q log₂(Q/M)`, `M = (P+Q)/2`,
/// `0 log 0 = 0`. In `[0, 1]`: 0 for identical distributions (e.g. `b = ±a`
/// or any multiple), 1 for disjoint supports. This is the divergence, the
/// square of what `scipy.spatial.distance.jensenshannon(P, Q, base=2)`
/// returns.
///
/// Errors: different lengths ([`AnalysisError::Length`]), a non-finite
/// value ([`AnalysisError::NonFiniteValue`]), an all-zero (or empty) side
/// ([`AnalysisError::ZeroEnergy`]).
pub fn jensen_shannon(a: &[f64], b: &[f64]) -> Result<f64, AnalysisError> {
    check_pair(a, b)?;
    let p = energy_distribution(a).ok_or(AnalysisError::ZeroEnergy)?;
    let q = energy_distribution(b).ok_or(AnalysisError::ZeroEnergy)?;
    let mut sum = 0.0;
    for (p, q) in p.iter().zip(&q) {
        let m = 0.5 * (p + q);
        if *p > 0.0 {
            sum += p * (p / m).log2();
        }
        if *q > 0.0 {
            sum += q * (q / m).log2();
        }
    }
    Ok((0.5 * sum).clamp(0.0, 1.0))
}

/// Pearson correlation `Σ (a−ā)(b−b̄) / sqrt(Σ (a−ā)² Σ (b−b̄)²)` (two-pass,
/// clamped to `[−1, 1]`). NaN when either side is constant or has fewer
/// than 2 values (as scipy). Errors: different lengths, a non-finite value.
pub fn pearson(a: &[f64], b: &[f64]) -> Result<f64, AnalysisError> {
    check_pair(a, b)?;
    Ok(pearson_unchecked(a, b))
}

fn pearson_unchecked(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len();
    if n < 2 {
        return f64::NAN;
    }
    // Scaling each side by 1/max|·| keeps the sums finite for any finite
    // input; the correlation is scale invariant.
    let (sa, sb) = (max_abs(a), max_abs(b));
    if sa == 0.0 || sb == 0.0 {
        return f64::NAN;
    }
    let (ia, ib) = (1.0 / sa, 1.0 / sb);
    let mean_a = a.iter().map(|v| v * ia).sum::<f64>() / n as f64;
    let mean_b = b.iter().map(|v| v * ib).sum::<f64>() / n as f64;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let dx = x * ia - mean_a;
        let dy = y * ib - mean_b;
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    if sxx == 0.0 || syy == 0.0 {
        return f64::NAN;
    }
    (sxy / (sxx * syy).sqrt()).clamp(-1.0, 1.0)
}

/// The 1-based ranks of `v` in increasing order, ties getting the average
/// of the ranks they span (`scipy.stats.rankdata(method="average")`).
/// Errors: a non-finite value.
pub fn ranks(v: &[f64]) -> Result<Vec<f64>, AnalysisError> {
    check_pair(v, v)?;
    Ok(ranks_unchecked(v))
}

/// A key whose unsigned order is the numeric order of finite `v`, with
/// `-0.0` and `0.0` equal.
fn order_key(v: f64) -> u64 {
    let bits = (v + 0.0).to_bits(); // -0.0 + 0.0 = +0.0
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

/// From this many values on, [`radix_sort`] beats the comparison sort.
const RADIX_MIN: usize = 512;

/// Stable LSD radix sort of `(key, payload)` pairs by key, one byte per
/// pass; a pass where every key has the same byte is skipped (the high
/// bytes of floats of similar magnitude often agree). About 3× faster than
/// `sort_unstable` for the 10⁴ cells of a 100×100 map.
fn radix_sort(items: &mut Vec<(u64, usize)>) {
    let n = items.len();
    let mut counts = [[0usize; 256]; 8];
    for (key, _) in items.iter() {
        for (byte, c) in counts.iter_mut().enumerate() {
            c[((key >> (8 * byte)) & 0xff) as usize] += 1;
        }
    }
    let mut buf = vec![(0u64, 0usize); n];
    for (byte, c) in counts.iter().enumerate() {
        if c.contains(&n) {
            continue;
        }
        let mut offset = [0usize; 256];
        let mut sum = 0;
        for (o, k) in offset.iter_mut().zip(c) {
            *o = sum;
            sum += k;
        }
        for item in items.iter() {
            let d = ((item.0 >> (8 * byte)) & 0xff) as usize;
            // offset[d] < n: it starts at the number of keys with a smaller
            // byte and grows once per key with this byte.
            if let Some(slot) = buf.get_mut(offset[d]) {
                *slot = *item;
            }
            offset[d] += 1;
        }
        std::mem::swap(items, &mut buf);
    }
}

fn ranks_unchecked(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<(u64, usize)> = v
        .iter()
        .enumerate()
        .map(|(k, x)| (order_key(*x), k))
        .collect();
    if order.len() < RADIX_MIN {
        order.sort_unstable();
    } else {
        radix_sort(&mut order);
    }
    let mut out = vec![0.0; v.len()];
    let mut start = 0;
    while start < order.len() {
        let key = order[start].0;
        let mut end = start + 1;
        while end < order.len() && order[end].0 == key {
            end += 1;
        }
        // Ranks start + 1 ..= end, averaged.
        let rank = (start + 1 + end) as f64 / 2.0;
        for &(_, k) in &order[start..end] {
            out[k] = rank;
        }
        start = end;
    }
    out
}

/// Spearman rank correlation: the Pearson correlation of the average ranks
/// ([`ranks`]). NaN when either side is constant or has fewer than 2 values.
/// Errors: different lengths, a non-finite value.
pub fn spearman(a: &[f64], b: &[f64]) -> Result<f64, AnalysisError> {
    check_pair(a, b)?;
    Ok(pearson_unchecked(&ranks_unchecked(a), &ranks_unchecked(b)))
}

/// Manhattan distance `Σ |a − b|`. Errors: different lengths, a non-finite
/// value.
pub fn l1_distance(a: &[f64], b: &[f64]) -> Result<f64, AnalysisError> {
    check_pair(a, b)?;
    Ok(a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum())
}

/// Euclidean distance `sqrt(Σ (a − b)²)` (computed on the differences scaled
/// by their largest magnitude, so it does not overflow). Errors: different
/// lengths, a non-finite value.
pub fn l2_distance(a: &[f64], b: &[f64]) -> Result<f64, AnalysisError> {
    check_pair(a, b)?;
    let s = a
        .iter()
        .zip(b)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    if s == 0.0 || !s.is_finite() {
        // 0: identical; ∞: a difference overflowed (|a − b| > f64::MAX).
        return Ok(s);
    }
    let inv = 1.0 / s;
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| {
            let d = (x - y) * inv;
            d * d
        })
        .sum();
    Ok(s * sum.sqrt())
}

/// One row of [`isometric_analysis`]: map `index_a` against the next map.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Label of `C_{t_{i-1} → t_i}`.
    pub map_a: String,
    /// Label of `C_{t_i → t_{i+1}}`.
    pub map_b: String,
    /// Position of `map_a` in the input (`map_b` is the next one).
    pub index_a: usize,
    pub similarity: Similarity,
}

/// What [`isometric_analysis`] computed and wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct IsometricReport {
    /// One per consecutive pair of maps, in order.
    pub comparisons: Vec<Comparison>,
    /// Every file written, in the order written.
    pub files: Vec<PathBuf>,
}

/// Value columns of `heatmap_similarity.csv`, after the label column
/// `comparison`.
pub(crate) const SIMILARITY_COLUMNS: [&str; 9] = [
    "map_a",
    "map_b",
    "block_rows",
    "block_cols",
    "jensen_shannon",
    "pearson",
    "spearman",
    "l1",
    "l2",
];

/// The "Heatmaps Similarity Metrics" of a sequence of functional maps: each
/// map `C_{t_{i-1} → t_i}` against the next one `C_{t_i → t_{i+1}}`
/// ([`similarity`]). Writes into `<out_dir>/Isometric_analysis/` (created):
///
/// * `heatmap_similarity.csv`: one row per consecutive pair of maps; label
///   column `comparison` = `"<label a> vs <label b>"` (e.g.
///   `FMC_T0000_T0001 vs FMC_T0001_T0002`), then the integer columns
///   `map_a`, `map_b` (0-based positions of the two maps in `maps`),
///   `block_rows`, `block_cols` (the compared common top-left block), and
///   the float columns `jensen_shannon, pearson, spearman, l1, l2`;
/// * `heatmap_similarity.png`: one panel per metric over the pair index
///   (only when there is at least one pair).
///
/// Fewer than two maps: the CSV holds only its header. Labels as in
/// [`crate::diagonal_analysis`] (nothing is written when one is invalid).
pub fn isometric_analysis<S: AsRef<str>>(
    out_dir: &Path,
    maps: &[(S, Matrix)],
) -> Result<IsometricReport, AnalysisError> {
    check_labels(maps.iter().map(|(l, _)| l.as_ref()))?;
    let dir = out_dir.join(ISOMETRIC_DIR);
    std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Io {
        path: dir.clone(),
        source,
    })?;
    let comparisons: Vec<Comparison> = maps
        .windows(2)
        .enumerate()
        .map(|(k, w)| Comparison {
            map_a: w[0].0.as_ref().to_string(),
            map_b: w[1].0.as_ref().to_string(),
            index_a: k,
            similarity: similarity(&w[0].1, &w[1].1),
        })
        .collect();

    let columns = SIMILARITY_COLUMNS
        .iter()
        .enumerate()
        .map(|(k, name)| {
            if k < 4 {
                Column::integer(*name)
            } else {
                Column::float(*name)
            }
        })
        .collect();
    let mut table = Table::new("comparison", columns);
    for c in &comparisons {
        let s = &c.similarity;
        table.rows.push(Row::new(
            format!("{} vs {}", c.map_a, c.map_b),
            vec![
                c.index_a as f64,
                (c.index_a + 1) as f64,
                s.block_rows as f64,
                s.block_cols as f64,
                s.jensen_shannon,
                s.pearson,
                s.spearman,
                s.l1,
                s.l2,
            ],
        ));
    }
    let mut files = Vec::new();
    let path = dir.join("heatmap_similarity.csv");
    table.write(&path)?;
    files.push(path);

    if !comparisons.is_empty() {
        let labels = table.labels();
        let panels: Vec<Panel> = SIMILARITY_COLUMNS[4..]
            .iter()
            .filter_map(|name| table.column(name).map(|v| Panel::new(*name, v)))
            .collect();
        let path = dir.join("heatmap_similarity.png");
        evolution_summary(
            &path,
            "Cross-heatmap similarity of consecutive maps C_{t_{i-1} -> t_i} vs C_{t_i -> t_{i+1}}",
            &labels,
            &panels,
            &[],
        )?;
        files.push(path);
    }
    Ok(IsometricReport { comparisons, files })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn jsd_identical_and_disjoint() {
        let a = [0.9, -0.1, 0.05, 0.0, 1.0, 0.3];
        assert_eq!(jensen_shannon(&a, &a).unwrap(), 0.0);
        // Same energy distribution up to sign and scale.
        let b: Vec<f64> = a.iter().map(|v| -3.0 * v).collect();
        assert!(jensen_shannon(&a, &b).unwrap() < 1e-15);
        let p = [1.0, 0.5, 0.0, 0.0];
        let q = [0.0, 0.0, -2.0, 0.1];
        assert!(close(jensen_shannon(&p, &q).unwrap(), 1.0));
        // Hand computed: P = (1, 0), Q = (½, ½): M = (¾, ¼);
        // JSD = ½ log2(4/3) + ½ (½ log2(2/3) + ½ log2(2)).
        let want = 0.5 * (4.0_f64 / 3.0).log2() + 0.5 * (0.5 * (2.0_f64 / 3.0).log2() + 0.5);
        assert!(close(
            jensen_shannon(&[1.0, 0.0], &[1.0, -1.0]).unwrap(),
            want
        ));
        assert!(matches!(
            jensen_shannon(&[0.0, 0.0], &[1.0, 0.0]),
            Err(AnalysisError::ZeroEnergy)
        ));
        assert!(matches!(
            jensen_shannon(&[1.0], &[1.0, 0.0]),
            Err(AnalysisError::Length { a: 1, b: 2 })
        ));
        assert!(matches!(
            jensen_shannon(&[1.0, 2.0], &[1.0, f64::NAN]),
            Err(AnalysisError::NonFiniteValue { index: 1, .. })
        ));
    }

    #[test]
    fn correlations() {
        let a = [0.9, -0.1, 0.05, 0.0, 1.0, 0.3, -0.7];
        assert!(close(pearson(&a, &a).unwrap(), 1.0));
        assert!(close(spearman(&a, &a).unwrap(), 1.0));
        let neg: Vec<f64> = a.iter().map(|v| -v).collect();
        assert!(close(pearson(&a, &neg).unwrap(), -1.0));
        assert!(close(spearman(&a, &neg).unwrap(), -1.0));
        // Affine images keep Pearson at 1; monotone ones keep Spearman at 1.
        let aff: Vec<f64> = a.iter().map(|v| 2.0 * v + 5.0).collect();
        assert!(close(pearson(&a, &aff).unwrap(), 1.0));
        let cube: Vec<f64> = a.iter().map(|v| v * v * v).collect();
        assert!(close(spearman(&a, &cube).unwrap(), 1.0));
        assert!(pearson(&a, &cube).unwrap() < 1.0);
        // Hand computed: x = (1, 2, 3), y = (1, 3, 2): r = 0.5.
        assert!(close(
            pearson(&[1.0, 2.0, 3.0], &[1.0, 3.0, 2.0]).unwrap(),
            0.5
        ));
        // Constant or too short: NaN.
        assert!(pearson(&[1.0, 1.0], &[1.0, 2.0]).unwrap().is_nan());
        assert!(spearman(&[1.0], &[2.0]).unwrap().is_nan());
        assert!(pearson(&[1.0, 2.0], &[1.0]).is_err());
    }

    #[test]
    fn spearman_average_ranks_for_ties() {
        assert_eq!(
            ranks(&[10.0, 20.0, 10.0, 30.0, 20.0, 20.0]).unwrap(),
            vec![1.5, 4.0, 1.5, 6.0, 4.0, 4.0]
        );
        assert_eq!(ranks(&[0.0, -0.0, 1.0]).unwrap(), vec![1.5, 1.5, 3.0]);
        // scipy.stats.spearmanr([1, 2, 2, 3], [1, 3, 2, 4]) = 0.9486832980505138
        let r = spearman(&[1.0, 2.0, 2.0, 3.0], &[1.0, 3.0, 2.0, 4.0]).unwrap();
        assert!(close(r, 0.9486832980505138), "{r}");
    }

    #[test]
    fn radix_ranks_equal_comparison_ranks() {
        let mut state = 7u64;
        let mut v: Vec<f64> = (0..3000)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 40) % 200) as f64 / 50.0 - 2.0
            })
            .collect();
        v.extend([0.0, -0.0, 1e-300, -1e300, 5e-324, -5e-324]);
        let mut order: Vec<(u64, usize)> = v
            .iter()
            .enumerate()
            .map(|(k, x)| (order_key(*x), k))
            .collect();
        let mut by_cmp = order.clone();
        by_cmp.sort_by_key(|a| a.0);
        radix_sort(&mut order);
        assert_eq!(order, by_cmp, "stable and in key order");
        for w in order.windows(2) {
            assert!(v[w[0].1] <= v[w[1].1]);
        }
        // Ranks against a naive count: rank = #less + (#equal + 1) / 2.
        let r = ranks(&v).unwrap();
        for k in (0..v.len()).step_by(97) {
            let less = v.iter().filter(|x| **x < v[k]).count() as f64;
            let equal = v.iter().filter(|x| **x == v[k]).count() as f64;
            assert_eq!(r[k], less + (equal + 1.0) / 2.0);
        }
    }

    #[test]
    fn distances_hand_computed() {
        let a = [1.0, -2.0, 0.5, 0.0];
        let b = [0.0, 1.0, 0.5, -4.0];
        assert_eq!(l1_distance(&a, &b).unwrap(), 1.0 + 3.0 + 0.0 + 4.0);
        assert!(close(l2_distance(&a, &b).unwrap(), 26.0_f64.sqrt()));
        assert_eq!(l2_distance(&a, &a).unwrap(), 0.0);
        assert!(close(l2_distance(&[3e200], &[-1e200]).unwrap(), 4e200));
        assert!(l1_distance(&a, &b[..2]).is_err());
    }

    #[test]
    fn different_sizes_use_the_top_left_block() {
        // a: 3×4, b: 4×2 → block 3×2.
        let a = Matrix::from_rows(&[
            [1.0, 0.1, 9.0, 9.0],
            [0.2, 1.0, 9.0, 9.0],
            [0.0, 0.3, 9.0, 9.0],
        ])
        .unwrap();
        let b = Matrix::from_rows(&[[1.0, 0.1], [0.2, 1.0], [0.0, 0.3], [7.0, -7.0]]).unwrap();
        let s = similarity(&a, &b);
        assert_eq!((s.block_rows, s.block_cols), (3, 2));
        assert_eq!(s.jensen_shannon, 0.0);
        assert!(close(s.pearson, 1.0));
        assert!(close(s.spearman, 1.0));
        assert_eq!((s.l1, s.l2), (0.0, 0.0));
        // Same sizes: the whole matrices.
        let i3 = Matrix::identity(3).unwrap();
        let n3 = Matrix::new(3, 3, i3.data().iter().map(|v| -v).collect()).unwrap();
        let s = similarity(&i3, &n3);
        assert_eq!((s.block_rows, s.block_cols), (3, 3));
        assert_eq!(s.jensen_shannon, 0.0);
        assert!(close(s.pearson, -1.0));
        assert_eq!(s.l1, 6.0);
        assert!(close(s.l2, 12.0_f64.sqrt()));
        // An all-zero map: JSD and correlations NaN, distances defined.
        let z = Matrix::new(2, 2, vec![0.0; 4]).unwrap();
        let s = similarity(&i3, &z);
        assert!(s.jensen_shannon.is_nan() && s.pearson.is_nan() && s.spearman.is_nan());
        assert_eq!(s.l1, 2.0);
    }
}
