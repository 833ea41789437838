//! The eigenvalues of a symmetric band matrix, and selected eigenvectors
//! by inverse iteration.
//!
//! The block Lanczos of [`crate::eigen`] ends with a Rayleigh–Ritz step on
//! its block tridiagonal matrix `T` (`m × m`, semi-bandwidth `b`), of which
//! only the largest hundred or so eigenpairs are wanted. A dense
//! eigendecomposition computes all `m` vectors; here the eigenvalues come
//! from a reduction of the band to tridiagonal form ([`band_eigenvalues`],
//! `O(m² b)`) and each wanted vector from inverse iteration on the band
//! ([`InverseIteration`], `O(m b²)` per vector), as LAPACK's `stein` does
//! for tridiagonal matrices.
//!
//! Storage: the lower band of `T`, `band[d + i·(b+1)] = T(i+d, i)` for
//! `d = 0..=b` (entries past the last row are zero).

use crate::vector::{Lcg, dot, norm};

/// The eigenvalues, ascending, of the symmetric band matrix `band`
/// (`m × m`, semi-bandwidth `b`, module doc): Schwarz's reduction to
/// tridiagonal form by Givens rotations, each fill-in chased down the band
/// (`O(m² b)`, LAPACK `sbtrd` without the transformation), then the
/// implicit QL algorithm with Wilkinson shifts on the tridiagonal matrix.
/// Both steps are backward stable: every eigenvalue is within a small
/// multiple of `ε ‖T‖`. `None` when an entry is not finite or the QL
/// iteration does not converge (60 sweeps for one eigenvalue; not seen in
/// practice).
pub(crate) fn band_eigenvalues(band: &[f64], m: usize, b: usize) -> Option<Vec<f64>> {
    // The lower band with room for one bulge, `A(i, k) = a[(i − k) + k·ld]`
    // for `0 ≤ i − k ≤ b + 1` (small enough to stay in the L1 cache).
    // Scaled to entries of magnitude ≤ 1, so that the rotations may take
    // `√(x² + y²)` (a third of the cost of `hypot`) without overflow.
    let ld = b + 2;
    let scale = band.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if !scale.is_finite() {
        return None;
    }
    if scale == 0.0 {
        return Some(vec![0.0; m]);
    }
    let mut a = vec![0.0; ld * m];
    for j in 0..m {
        for d in 0..=b.min(m - 1 - j) {
            a[d + j * ld] = band[d + j * (b + 1)] / scale;
        }
    }
    // A ← G A Gᵀ in the plane (p, p+1), G = [c s; −s c]. Rows p and p+1
    // hold non-zeros in columns p − b .. p + b + 1 only: the band, plus the
    // one bulge being chased (at distance b + 1).
    let rotate = |a: &mut [f64], p: usize, c: f64, s: f64| {
        let q = p + 1;
        for k in p.saturating_sub(b)..p {
            let (ip, iq) = ((p - k) + k * ld, (q - k) + k * ld);
            let (x, y) = (a[ip], a[iq]);
            a[ip] = c * x + s * y;
            a[iq] = c * y - s * x;
        }
        let (app, aqp, aqq) = (a[p * ld], a[1 + p * ld], a[q * ld]);
        // The 2 × 2 block [app aqp; aqp aqq] ← G · it · Gᵀ.
        let (x0, x1) = (c * app + s * aqp, c * aqp + s * aqq);
        let (y0, y1) = (c * aqp - s * app, c * aqq - s * aqp);
        a[p * ld] = c * x0 + s * x1;
        a[1 + p * ld] = c * y0 + s * y1;
        a[q * ld] = c * y1 - s * y0;
        let hi = (q + b).min(m - 1);
        for k in q + 1..=hi {
            let (kp, kq) = ((k - p) + p * ld, (k - q) + q * ld);
            let (x, y) = (a[kp], a[kq]);
            a[kp] = c * x + s * y;
            a[kq] = c * y - s * x;
        }
    };
    // The rotation in the plane (r − 1, r) that zeroes A(r, k) against A(r − 1, k).
    let annihilate = |a: &mut [f64], r: usize, k: usize| {
        let (x, y) = (a[(r - 1 - k) + k * ld], a[(r - k) + k * ld]);
        if y != 0.0 {
            let h = (x * x + y * y).sqrt();
            let h = if h > 0.0 { h } else { x.hypot(y) };
            rotate(a, r - 1, x / h, y / h);
            a[(r - k) + k * ld] = 0.0;
        }
    };
    if b > 1 {
        for j in 0..m.saturating_sub(2) {
            for i in (j + 2..=(j + b).min(m - 1)).rev() {
                if a[(i - j) + j * ld] == 0.0 {
                    continue;
                }
                annihilate(&mut a, i, j);
                // The fill-in at (i + b, i − 1), chased down by steps of b.
                let (mut r, mut k) = (i + b, i - 1);
                while r < m {
                    annihilate(&mut a, r, k);
                    k = r - 1;
                    r += b;
                }
            }
        }
    }
    let mut d: Vec<f64> = (0..m).map(|i| a[i * ld]).collect();
    let mut e: Vec<f64> = (0..m)
        .map(|i| if i + 1 < m { a[1 + i * ld] } else { 0.0 })
        .collect();
    tridiagonal_eigenvalues(&mut d, &mut e)?;
    for v in &mut d {
        *v *= scale;
    }
    d.sort_by(f64::total_cmp);
    Some(d)
}

/// The eigenvalues (unordered, in `d`) of the symmetric tridiagonal matrix
/// with diagonal `d` and off-diagonal `e` (`e[i]` couples `i` and `i + 1`;
/// `e[n−1]` is ignored), entries of magnitude about 1 or less: implicit QL
/// with Wilkinson shifts, values only.
fn tridiagonal_eigenvalues(d: &mut [f64], e: &mut [f64]) -> Option<()> {
    let n = d.len();
    if n == 0 {
        return Some(());
    }
    e[n - 1] = 0.0;
    for l in 0..n {
        let mut sweeps = 0;
        loop {
            let mut mm = l;
            while mm + 1 < n {
                let dd = d[mm].abs() + d[mm + 1].abs();
                if e[mm].abs() <= f64::EPSILON * dd {
                    break;
                }
                mm += 1;
            }
            if mm == l {
                break;
            }
            sweeps += 1;
            if sweeps > 60 {
                return None;
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = g.hypot(1.0);
            g = d[mm] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0f64, 1.0f64, 0.0f64);
            let mut i = mm;
            let mut deflated = false;
            while i > l {
                i -= 1;
                let f = s * e[i];
                let bb = c * e[i];
                r = (f * f + g * g).sqrt();
                e[i + 1] = r;
                if r == 0.0 {
                    d[i + 1] -= p;
                    e[mm] = 0.0;
                    deflated = true;
                    break;
                }
                let inv = 1.0 / r;
                s = f * inv;
                c = g * inv;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * bb;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - bb;
            }
            if deflated {
                continue;
            }
            d[l] -= p;
            e[l] = g;
            e[mm] = 0.0;
        }
    }
    Some(())
}

/// The LU factors, with partial pivoting, of `T − θI` for a symmetric band
/// `T` (LAPACK `gbtf2`'s layout: `kl = ku = b`, `2b` super-diagonals in `U`
/// after the row interchanges, `ldab = 3b + 1`).
struct ShiftedBandLu {
    m: usize,
    b: usize,
    /// `T` itself in the factor's layout, copied before each factorisation.
    base: Vec<f64>,
    ab: Vec<f64>,
    piv: Vec<usize>,
}

impl ShiftedBandLu {
    /// A workspace for the `m × m` band `band` (module doc) of
    /// semi-bandwidth `b`.
    fn new(band: &[f64], m: usize, b: usize) -> Self {
        let ldab = 3 * b + 1;
        let kv = 2 * b;
        let mut base = vec![0.0; ldab * m];
        for j in 0..m {
            let col = &mut base[j * ldab..(j + 1) * ldab];
            // Rows j−b ..= j+b of column j: T(i, j) = T(j, i) above the diagonal.
            for i in j.saturating_sub(b)..=(j + b).min(m - 1) {
                col[kv + i - j] = if i >= j {
                    band[(i - j) + j * (b + 1)]
                } else {
                    band[(j - i) + i * (b + 1)]
                };
            }
        }
        Self {
            m,
            b,
            ab: base.clone(),
            base,
            piv: vec![0; m],
        }
    }

    /// Factors `T − θI` (inlined into [`InverseIteration::vector`]'s
    /// dispatched body). A pivot of magnitude below `tiny` is replaced by
    /// `±tiny`, so that `θ` may be an eigenvalue (then the solves amplify
    /// its eigenvector, which is the point).
    #[inline(always)]
    fn factor(&mut self, theta: f64, tiny: f64) {
        let (m, b) = (self.m, self.b);
        let ldab = 3 * b + 1;
        let kv = 2 * b;
        self.ab.copy_from_slice(&self.base);
        let ab = &mut self.ab;
        for j in 0..m {
            ab[kv + j * ldab] -= theta;
        }
        let mut ju = 0usize;
        for j in 0..m {
            let km = b.min(m - 1 - j);
            let (left, right) = ab.split_at_mut((j + 1) * ldab);
            let col = &mut left[j * ldab..];
            let mut jp = 0;
            let mut best = col[kv].abs();
            for (t, v) in col[kv + 1..=kv + km].iter().enumerate() {
                if v.abs() > best {
                    best = v.abs();
                    jp = t + 1;
                }
            }
            self.piv[j] = j + jp;
            ju = ju.max((j + b + jp).min(m - 1));
            if jp != 0 {
                // Swap rows j and j + jp over columns j ..= ju.
                col.swap(kv, kv + jp);
                for (c, cc) in (j + 1..=ju).zip(right.chunks_exact_mut(ldab)) {
                    cc.swap(kv + j - c, kv + j + jp - c);
                }
            }
            let p = col[kv];
            let p = if p.abs() < tiny {
                if p < 0.0 { -tiny } else { tiny }
            } else {
                p
            };
            col[kv] = p;
            if km > 0 {
                let inv = 1.0 / p;
                let lcol = &mut col[kv + 1..=kv + km];
                for l in lcol.iter_mut() {
                    *l *= inv;
                }
                let lcol: &[f64] = lcol;
                for (c, cc) in (j + 1..=ju).zip(right.chunks_exact_mut(ldab)) {
                    let u = cc[kv + j - c];
                    if u != 0.0 {
                        let dst = &mut cc[kv + j + 1 - c..=kv + j + km - c];
                        for (d, l) in dst.iter_mut().zip(lcol) {
                            *d -= l * u;
                        }
                    }
                }
            }
        }
    }

    /// Solves `(T − θI) x = y` in place with the last factors.
    #[inline(always)]
    fn solve(&self, x: &mut [f64]) {
        let (m, b) = (self.m, self.b);
        let ldab = 3 * b + 1;
        let kv = 2 * b;
        for (j, col) in self.ab.chunks_exact(ldab).enumerate() {
            let l = self.piv[j];
            if l != j {
                x.swap(l, j);
            }
            let km = b.min(m - 1 - j);
            let (head, tail) = x.split_at_mut(j + 1);
            let xj = head[j];
            if xj != 0.0 {
                for (xi, l) in tail[..km].iter_mut().zip(&col[kv + 1..=kv + km]) {
                    *xi -= l * xj;
                }
            }
        }
        for (j, col) in self.ab.chunks_exact(ldab).enumerate().rev() {
            let xj = x[j] / col[kv];
            x[j] = xj;
            if xj != 0.0 {
                let lo = j.saturating_sub(kv);
                let u = &col[kv - (j - lo)..kv];
                for (xi, ui) in x[lo..j].iter_mut().zip(u) {
                    *xi -= ui * xj;
                }
            }
        }
    }
}

/// Inverse iterations per vector. The start is a fixed pseudo-random
/// vector; each solve shrinks its components along the other eigenvectors
/// by `|θ̂ − θ| / |θ_i − θ̂|`, where `θ̂`, computed by a backward-stable
/// method, is within about `ε‖T‖` of `θ`: for eigenvalues `10⁻⁶ ‖T‖` apart
/// or more (closer ones form a cluster, orthogonalised against each other
/// at every iteration) that is `2·10⁻¹⁰` or less, and two solves leave
/// `4·10⁻²⁰`.
const ITERATIONS: usize = 2;

/// Eigenvectors of a symmetric band matrix for given eigenvalues, computed
/// one at a time (in the order asked) by [`InverseIteration::vector`].
pub(crate) struct InverseIteration {
    m: usize,
    lu: ShiftedBandLu,
    tiny: f64,
    cluster_gap: f64,
    /// Vectors found so far (`m` each) with their eigenvalues.
    found: Vec<f64>,
    thetas: Vec<f64>,
    /// The start vectors' generator.
    rng: Lcg,
}

impl InverseIteration {
    /// `band` as in the module doc; `norm` is a bound on `‖T‖` (the largest
    /// eigenvalue magnitude will do).
    pub(crate) fn new(band: &[f64], m: usize, b: usize, norm: f64) -> Self {
        let norm = norm.max(f64::MIN_POSITIVE);
        Self {
            m,
            lu: ShiftedBandLu::new(band, m, b),
            tiny: f64::EPSILON * norm,
            cluster_gap: Self::cluster_gap(norm),
            found: Vec::new(),
            thetas: Vec::new(),
            rng: Lcg(0x1D7E_75E0_0000_0001),
        }
    }

    /// The distance `10⁻⁶ ‖T‖` within which eigenvalues form a cluster
    /// (`norm` as in [`InverseIteration::new`]).
    pub(crate) fn cluster_gap(norm: f64) -> f64 {
        1e-6 * norm.max(f64::MIN_POSITIVE)
    }

    /// The unit eigenvector for the eigenvalue `theta` (as computed by a
    /// backward-stable method), orthogonal to the earlier vectors whose
    /// eigenvalues lie within `10⁻⁶ ‖T‖` of it. Asked in monotone order of
    /// `theta`, each such cluster is contiguous.
    ///
    /// Runs under the best SIMD instruction set of the machine (runtime
    /// dispatch: the same operations in the same order, so the same bits).
    pub(crate) fn vector(&mut self, theta: f64) -> &[f64] {
        faer::traits::pulp::Arch::new().dispatch(NextVector { it: self, theta });
        &self.found[self.found.len() - self.m..]
    }

    #[inline(always)]
    fn compute(&mut self, theta: f64) {
        let m = self.m;
        self.lu.factor(theta, self.tiny);
        let mut x: Vec<f64> = (0..m).map(|_| self.rng.next()).collect();
        // The cluster: the trailing found vectors within the gap.
        let mut c0 = self.thetas.len();
        while c0 > 0 && (self.thetas[c0 - 1] - theta).abs() <= self.cluster_gap {
            c0 -= 1;
        }
        for _ in 0..ITERATIONS {
            self.lu.solve(&mut x);
            for _pass in 0..2 {
                for v in self.found[c0 * m..].chunks_exact(m) {
                    let d = dot(v, &x);
                    for (xi, vi) in x.iter_mut().zip(v) {
                        *xi -= d * vi;
                    }
                }
            }
            let nrm = norm(&x);
            if nrm > 0.0 && nrm.is_finite() {
                for v in &mut x {
                    *v /= nrm;
                }
            }
        }
        self.found.extend_from_slice(&x);
        self.thetas.push(theta);
    }

    /// The vectors found so far, `m` each, in the order asked.
    pub(crate) fn into_vectors(self) -> Vec<f64> {
        self.found
    }
}

/// [`InverseIteration::vector`]'s body, dispatched.
struct NextVector<'a> {
    it: &'a mut InverseIteration,
    theta: f64,
}

impl faer::traits::pulp::WithSimd for NextVector<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) {
        self.it.compute(self.theta);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A random symmetric band matrix: (band, dense column-major).
    fn random_band(m: usize, b: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = Lcg(seed);
        let mut band = vec![0.0; (b + 1) * m];
        let mut dense = vec![0.0; m * m];
        for i in 0..m {
            for d in 0..=b {
                if i + d < m {
                    let v = rng.next() + if d == 0 { 3.0 * (i as f64) / m as f64 } else { 0.0 };
                    band[d + i * (b + 1)] = v;
                    dense[(i + d) + i * m] = v;
                    dense[i + (i + d) * m] = v;
                }
            }
        }
        (band, dense)
    }

    fn dense_values(a: &[f64], m: usize) -> Vec<f64> {
        let a = faer::MatRef::from_column_major_slice(a, m, m);
        let mut s: Vec<f64> = a.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        s.sort_by(f64::total_cmp);
        s
    }

    fn residual(dense: &[f64], m: usize, x: &[f64], theta: f64) -> f64 {
        (0..m)
            .map(|i| {
                let ax: f64 = (0..m).map(|j| dense[i + j * m] * x[j]).sum();
                (ax - theta * x[i]).powi(2)
            })
            .sum::<f64>()
            .sqrt()
    }

    #[test]
    fn band_eigenvalues_match_the_dense_ones() {
        for (m, b, seed) in [(1, 3, 1), (2, 1, 2), (9, 1, 3), (40, 5, 4), (200, 8, 5), (33, 8, 6)] {
            let (band, dense) = random_band(m, b, seed);
            let want = dense_values(&dense, m);
            let got = band_eigenvalues(&band, m, b).unwrap();
            let norm = want.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let err = want.iter().zip(&got).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(err <= 1e-13 * norm, "m {m} b {b}: error {err} of {norm}");
        }
        // Repeated eigenvalues: the direct sum of a matrix with itself.
        let (band1, dense1) = random_band(25, 4, 9);
        let mut band = band1.clone();
        band.extend_from_slice(&band1);
        let got = band_eigenvalues(&band, 50, 4).unwrap();
        let one = dense_values(&dense1, 25);
        for (i, v) in one.iter().enumerate() {
            assert!((got[2 * i] - v).abs() < 1e-13 && (got[2 * i + 1] - v).abs() < 1e-13);
        }
    }

    #[test]
    fn lu_solves_a_shifted_band_system() {
        let (m, b) = (40, 5);
        let (band, dense) = random_band(m, b, 7);
        let theta = 0.37;
        let mut lu = ShiftedBandLu::new(&band, m, b);
        lu.factor(theta, 1e-300);
        let x0: Vec<f64> = (0..m).map(|i| (i as f64 * 0.3).sin()).collect();
        let y: Vec<f64> = (0..m)
            .map(|i| (0..m).map(|j| dense[i + j * m] * x0[j]).sum::<f64>() - theta * x0[i])
            .collect();
        let mut x = y.clone();
        lu.solve(&mut x);
        let err = x.iter().zip(&x0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(err < 1e-9, "solve error {err}");
    }

    #[test]
    fn vectors_are_eigenvectors_and_orthonormal() {
        let (m, b) = (120, 8);
        let (band, dense) = random_band(m, b, 11);
        let vals = dense_values(&dense, m);
        let norm = vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut inv = InverseIteration::new(&band, m, b, norm);
        let want = 30;
        for idx in (m - want..m).rev() {
            let x = inv.vector(vals[idx]).to_vec();
            let r = residual(&dense, m, &x, vals[idx]);
            assert!(r < 1e-12 * norm, "pair {idx}: residual {r}");
        }
        let v = inv.into_vectors();
        for i in 0..want {
            for j in 0..want {
                let d: f64 = (0..m).map(|r| v[r + i * m] * v[r + j * m]).sum();
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!((d - expect).abs() < 1e-9, "({i},{j}) {d}");
            }
        }
    }

    #[test]
    fn a_degenerate_eigenspace_gets_an_orthonormal_basis() {
        // Two identical uncoupled blocks: every eigenvalue is double.
        let (h, b) = (30, 4);
        let (band1, dense1) = random_band(h, b, 5);
        let m = 2 * h;
        let mut band = vec![0.0; (b + 1) * m];
        let mut dense = vec![0.0; m * m];
        for i in 0..h {
            for d in 0..=b {
                band[d + i * (b + 1)] = band1[d + i * (b + 1)];
                band[d + (i + h) * (b + 1)] = band1[d + i * (b + 1)];
            }
            for j in 0..h {
                dense[i + j * m] = dense1[i + j * h];
                dense[(i + h) + (j + h) * m] = dense1[i + j * h];
            }
        }
        let vals = dense_values(&dense, m);
        let norm = vals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut inv = InverseIteration::new(&band, m, b, norm);
        let top = [vals[m - 1], vals[m - 2]];
        assert!((top[0] - top[1]).abs() < 1e-12 * norm);
        let x0 = inv.vector(top[0]).to_vec();
        let x1 = inv.vector(top[1]).to_vec();
        for (x, t) in [(&x0, top[0]), (&x1, top[1])] {
            assert!(residual(&dense, m, x, t) < 1e-12 * norm);
        }
        let d: f64 = x0.iter().zip(&x1).map(|(a, b)| a * b).sum();
        assert!(d.abs() < 1e-12, "cluster vectors not orthogonal: {d}");
    }
}
