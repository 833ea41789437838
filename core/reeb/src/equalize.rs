//! Histogram equalisation: a field replaced by its normalised rank.

/// Normalised rank of every value in `[0, 1]`: `rank / (n − 1)` with ranks
/// `0..n` in ascending order; **tied values get the mean of their ranks**
/// (so equal inputs stay equal, and the smallest value is 0 and the largest
/// 1 unless they are tied). A constant field gives 0.5 everywhere, a single
/// value gives `[0.0]`, an empty slice an empty vector. NaN sorts last
/// (`total_cmp`). The Reeb graph depends only on the order, so equalising
/// does not change it; it makes the level bands equally populated.
pub fn equalize_histogram(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n <= 1 {
        return vec![0.0; n];
    }
    let mut idx: Vec<u32> = (0..n as u32).collect();
    idx.sort_unstable_by(|&a, &b| values[a as usize].total_cmp(&values[b as usize]).then(a.cmp(&b)));
    let mut out = vec![0.0; n];
    let denom = (n - 1) as f64;
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && values[idx[j] as usize].total_cmp(&values[idx[i] as usize]).is_eq() {
            j += 1;
        }
        let r = (i + j - 1) as f64 / 2.0 / denom;
        for &k in &idx[i..j] {
            out[k as usize] = r;
        }
        i = j;
    }
    out
}
