//! Point-to-point maps from functional maps, and back.
//!
//! Convention (pyFM's, the spec's `FMV_T0001_T0000`): the point-to-point
//! map `p2p_21` has one entry per vertex `j` of mesh 2 (the target of `C`),
//! the vertex of mesh 1 matched to it:
//! `p2p_21[j] = argmin_i ‖Φ2(j, :k2) − C Φ1(i, :k1)ᵀ‖` ([`fm_to_p2p`], pyFM's
//! `FM_to_p2p`), and [`p2p_to_fm`] is `C = Φ2ᵀ M2 Φ1[p2p_21, :]`.
//!
//! # Nearest neighbours
//! [`nearest_neighbors`] is an exact brute force shaped as GEMM: in blocks
//! of queries, `‖p‖² − 2 p·q` is computed in `f32` by a faer matmul, every
//! point within a rigorous bound of the `f32` minimum (the rounding error of
//! a `d`-term `f32` dot product and of the inputs' conversion) is rescored
//! in `f64` as `Σ (q_t − p_t)²`, and the smallest wins, ties to the lowest
//! index. So the result is the `f64` brute-force answer, at `f32` GEMM
//! speed; rayon runs the query blocks in parallel.

use crate::MapsError;
use crate::fit::FunctionalMap;
use crate::operators::basis;
use dynmesh_spectral::Eigenpairs;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Queries per GEMM block.
const QUERY_BLOCK: usize = 64;

/// A row-major point set: point `i` is `data[i·stride .. i·stride + dim]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rows<'a> {
    pub data: &'a [f64],
    pub n: usize,
    pub dim: usize,
    pub stride: usize,
}

impl<'a> Rows<'a> {
    #[inline]
    pub fn row(&self, i: usize) -> &'a [f64] {
        &self.data[i * self.stride..i * self.stride + self.dim]
    }
}

#[inline]
pub(crate) fn sqdist(a: &[f64], b: &[f64]) -> f64 {
    let mut s = 0.0;
    for (x, y) in a.iter().zip(b) {
        let d = x - y;
        s += d * d;
    }
    s
}

/// Column-major `n × d` → row-major.
pub(crate) fn to_rows(x: &[f64], n: usize, d: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * d];
    for t in 0..d {
        for i in 0..n {
            out[i * d + t] = x[i + n * t];
        }
    }
    out
}

/// Lane-wise minimum of a slice (vectorises; no NaN in the input).
#[inline]
fn slice_min(x: &[f32]) -> f32 {
    const L: usize = 16;
    let mut m = [f32::INFINITY; L];
    let chunks = x.chunks_exact(L);
    let rem = chunks.remainder();
    for ch in chunks {
        for l in 0..L {
            m[l] = if ch[l] < m[l] { ch[l] } else { m[l] };
        }
    }
    let mut best = f32::INFINITY;
    for &v in m.iter().chain(rem) {
        best = if v < best { v } else { best };
    }
    best
}

/// Pushes the indices `offset + i` of the entries `≤ thr`.
#[inline]
fn collect_below(x: &[f32], thr: f32, out: &mut Vec<u32>) {
    const L: usize = 16;
    let mut start = 0;
    for ch in x.chunks(L) {
        let mut hit = false;
        for &v in ch {
            hit |= v <= thr;
        }
        if hit {
            for (l, &v) in ch.iter().enumerate() {
                if v <= thr {
                    out.push((start + l) as u32);
                }
            }
        }
        start += ch.len();
    }
}

/// Exact nearest neighbours of `queries` among `points` (see the module
/// doc); one index per query.
///
/// The `f32` GEMM works on augmented vectors, `[p, ‖p‖²] · [−2q, 1]`, so
/// that it returns the score `‖p‖² − 2 p·q` directly. Its error is at most
/// `(d + 3) u (2‖p‖‖q‖ + ‖p‖²)` (a `(d+1)`-term dot product plus the
/// conversion of the inputs to `f32`, `u = 2⁻²⁴`); every point whose score
/// is within twice that bound (itself doubled for safety) of the minimum
/// is rescored in `f64`.
pub(crate) fn nn_exact(points: Rows<'_>, queries: Rows<'_>) -> Vec<u32> {
    let (np, d) = (points.n, points.dim);
    if np == 0 || queries.n == 0 {
        return vec![0; queries.n];
    }
    let da = d + 1;
    // f32 copy of the augmented points, column-major np × (d+1).
    let mut p32 = vec![0f32; np * da];
    let mut pmax = 0.0f64;
    for i in 0..np {
        let r = points.row(i);
        let mut s = 0.0;
        for (t, &x) in r.iter().enumerate() {
            p32[i + np * t] = x as f32;
            s += x * x;
        }
        p32[i + np * d] = s as f32;
        pmax = pmax.max(s);
    }
    let pmax = pmax.sqrt();
    let u = f32::EPSILON as f64 * 0.5;
    let nq = queries.n;
    let mut out = vec![0u32; nq];
    out.par_chunks_mut(QUERY_BLOCK)
        .enumerate()
        .for_each(|(blk, res)| {
            let q0 = blk * QUERY_BLOCK;
            let bq = res.len();
            // Augmented queries [−2q, 1], (d+1) × bq column-major.
            let mut q32 = vec![0f32; da * bq];
            let mut qn = vec![0f64; bq];
            for (c, qn_c) in qn.iter_mut().enumerate() {
                let r = queries.row(q0 + c);
                for (t, &x) in r.iter().enumerate() {
                    q32[t + da * c] = (-2.0 * x) as f32;
                }
                q32[d + da * c] = 1.0;
                *qn_c = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            }
            let mut s = vec![0f32; np * bq];
            matmul(
                MatMut::from_column_major_slice_mut(&mut s, np, bq),
                Accum::Replace,
                MatRef::from_column_major_slice(&p32, np, da),
                MatRef::from_column_major_slice(&q32, da, bq),
                1.0f32,
                Par::Seq,
            );
            let mut cand: Vec<u32> = Vec::new();
            for (c, slot) in res.iter_mut().enumerate() {
                let col = &s[np * c..np * (c + 1)];
                let best = slice_min(col) as f64;
                let bound =
                    2.0 * (d as f64 + 3.0) * u * (2.0 * pmax * qn[c] + pmax * pmax) + 1e-300;
                let thr_f = best + 2.0 * bound;
                // Round the threshold up (never below thr_f).
                let t32 = thr_f as f32;
                let thr = t32 + t32.abs() * f32::EPSILON + f32::MIN_POSITIVE;
                cand.clear();
                collect_below(col, thr, &mut cand);
                let q = queries.row(q0 + c);
                let mut bi = cand.first().copied().unwrap_or(0);
                let mut bd = f64::INFINITY;
                for &i in &cand {
                    let dd = sqdist(q, points.row(i as usize));
                    if dd < bd {
                        bd = dd;
                        bi = i;
                    }
                }
                *slot = bi;
            }
        });
    out
}

/// Exact nearest neighbour of every query among the points (Euclidean,
/// ties to the lowest index). `points` is `n_points × dim` and `queries`
/// `n_queries × dim`, both column-major.
pub fn nearest_neighbors(
    points: &[f64],
    n_points: usize,
    queries: &[f64],
    n_queries: usize,
    dim: usize,
) -> Result<Vec<u32>, MapsError> {
    if points.len() != n_points * dim {
        return Err(MapsError::LengthMismatch {
            what: "points (n × dim)",
            expected: n_points * dim,
            got: points.len(),
        });
    }
    if queries.len() != n_queries * dim {
        return Err(MapsError::LengthMismatch {
            what: "queries (n × dim)",
            expected: n_queries * dim,
            got: queries.len(),
        });
    }
    if n_points == 0 && n_queries > 0 {
        return Err(MapsError::BadParameter {
            name: "n_points",
            value: "0".into(),
            reason: "no points to match the queries to",
        });
    }
    if n_points > u32::MAX as usize {
        return Err(MapsError::BadParameter {
            name: "n_points",
            value: n_points.to_string(),
            reason: "more than u32::MAX points",
        });
    }
    if points.iter().chain(queries).any(|x| !x.is_finite()) {
        return Err(MapsError::NonFinite("nearest-neighbour input"));
    }
    let p = to_rows(points, n_points, dim);
    let q = to_rows(queries, n_queries, dim);
    Ok(nn_exact(
        Rows {
            data: &p,
            n: n_points,
            dim,
            stride: dim,
        },
        Rows {
            data: &q,
            n: n_queries,
            dim,
            stride: dim,
        },
    ))
}

/// The first `k` eigenvector coordinates of every vertex, row-major
/// (`n × k`).
pub(crate) fn basis_rows(ep: &Eigenpairs, k: usize) -> Result<Vec<f64>, MapsError> {
    let phi = basis(ep, k, "point-to-point basis")?;
    Ok(to_rows(phi, ep.n, k))
}

/// Columns of the embedding GEMMs per rayon task.
const EMBED_CHUNK: usize = 512;
/// Rows of mesh 2 per partial sum of [`p2p_to_fm_rows`] (fixed, so that the
/// sum does not depend on the number of threads).
const PROJECT_CHUNK: usize = 1024;

/// The source embedding `C Φ1(i, :k1)ᵀ` of every vertex `i` of mesh 1,
/// row-major `n1 × k2`, from a row-major basis with `stride ≥ k1`.
pub(crate) fn embed_rows(
    c: &FunctionalMap,
    phi1_rows: &[f64],
    n1: usize,
    stride: usize,
) -> Vec<f64> {
    let (k1, k2) = (c.k1, c.k2);
    let mut e = vec![0.0; k2 * n1];
    let cm = MatRef::from_column_major_slice(&c.c, k2, k1);
    e.par_chunks_mut(k2 * EMBED_CHUNK)
        .enumerate()
        .for_each(|(t, out)| {
            let s = t * EMBED_CHUNK;
            let m = out.len() / k2;
            matmul(
                MatMut::from_column_major_slice_mut(out, k2, m),
                Accum::Replace,
                cm,
                MatRef::from_column_major_slice_with_stride(
                    &phi1_rows[s * stride..],
                    k1,
                    m,
                    stride,
                ),
                1.0,
                Par::Seq,
            );
        });
    e
}

/// [`embed_rows`] in `f32` (for the warm-started searches).
pub(crate) fn embed_rows_f32(
    c: &FunctionalMap,
    phi1_rows: &[f32],
    n1: usize,
    stride: usize,
) -> Vec<f32> {
    let (k1, k2) = (c.k1, c.k2);
    let c32: Vec<f32> = c.c.iter().map(|&x| x as f32).collect();
    let mut e = vec![0f32; k2 * n1];
    let cm = MatRef::from_column_major_slice(&c32, k2, k1);
    e.par_chunks_mut(k2 * EMBED_CHUNK)
        .enumerate()
        .for_each(|(t, out)| {
            let s = t * EMBED_CHUNK;
            let m = out.len() / k2;
            matmul(
                MatMut::from_column_major_slice_mut(out, k2, m),
                Accum::Replace,
                cm,
                MatRef::from_column_major_slice_with_stride(
                    &phi1_rows[s * stride..],
                    k1,
                    m,
                    stride,
                ),
                1.0f32,
                Par::Seq,
            );
        });
    e
}

/// The point-to-point map `p2p_21` of a functional map (module doc): for
/// each vertex `j` of mesh 2, the vertex `i` of mesh 1 whose transported
/// embedding `C Φ1(i, :k1)ᵀ` is nearest to `Φ2(j, :k2)`; exact, ties to the
/// lowest index.
pub fn fm_to_p2p(
    c: &FunctionalMap,
    ep1: &Eigenpairs,
    ep2: &Eigenpairs,
) -> Result<Vec<u32>, MapsError> {
    c.check()?;
    let phi1 = basis_rows(ep1, c.k1)?;
    let phi2 = basis_rows(ep2, c.k2)?;
    let e = embed_rows(c, &phi1, ep1.n, c.k1);
    Ok(nn_exact(
        Rows {
            data: &e,
            n: ep1.n,
            dim: c.k2,
            stride: c.k2,
        },
        Rows {
            data: &phi2,
            n: ep2.n,
            dim: c.k2,
            stride: c.k2,
        },
    ))
}

/// `C = Φ2[:, :k2]ᵀ M2 Φ1[p2p_21, :k1]` (`k2 × k1`) from a row-major
/// `phi1_rows` (stride ≥ k1); `p2p_21` already checked. Partial sums over
/// fixed blocks of mesh 2's rows, added in order (deterministic).
pub(crate) fn p2p_to_fm_rows(
    p2p_21: &[u32],
    phi1_rows: &[f64],
    stride: usize,
    k1: usize,
    ep2: &Eigenpairs,
    k2: usize,
) -> FunctionalMap {
    let n2 = ep2.n;
    let starts: Vec<usize> = (0..n2).step_by(PROJECT_CHUNK).collect();
    let parts: Vec<Vec<f64>> = starts
        .par_iter()
        .map(|&s| {
            let e = (s + PROJECT_CHUNK).min(n2);
            let m = e - s;
            let mut g = vec![0.0; m * k1];
            for j in s..e {
                let i = p2p_21[j] as usize;
                let r = &phi1_rows[i * stride..i * stride + k1];
                let w = ep2.mass[j];
                for (t, &x) in r.iter().enumerate() {
                    g[(j - s) + m * t] = w * x;
                }
            }
            let mut c = vec![0.0; k2 * k1];
            matmul(
                MatMut::from_column_major_slice_mut(&mut c, k2, k1),
                Accum::Replace,
                MatRef::from_column_major_slice_with_stride(&ep2.vectors[s..], m, k2, n2)
                    .transpose(),
                MatRef::from_column_major_slice(&g, m, k1),
                1.0,
                Par::Seq,
            );
            c
        })
        .collect();
    let mut c = vec![0.0; k2 * k1];
    for part in parts {
        for (x, y) in c.iter_mut().zip(part) {
            *x += y;
        }
    }
    FunctionalMap { k1, k2, c }
}

/// Checks a point-to-point map `p2p_21` against the two vertex counts.
pub(crate) fn check_p2p(p2p_21: &[u32], n1: usize, n2: usize) -> Result<(), MapsError> {
    if p2p_21.len() != n2 {
        return Err(MapsError::LengthMismatch {
            what: "p2p_21 (one entry per vertex of mesh 2)",
            expected: n2,
            got: p2p_21.len(),
        });
    }
    if let Some(&bad) = p2p_21.iter().find(|&&i| i as usize >= n1) {
        return Err(MapsError::BadParameter {
            name: "p2p_21",
            value: bad.to_string(),
            reason: "vertex index out of range of mesh 1",
        });
    }
    Ok(())
}

/// The functional map (`k2 × k1`) of a point-to-point map:
/// `C = Φ2[:, :k2]ᵀ M2 Φ1[p2p_21, :k1]` (pyFM's `p2p_to_FM` with the area
/// matrix).
pub fn p2p_to_fm(
    p2p_21: &[u32],
    ep1: &Eigenpairs,
    k1: usize,
    ep2: &Eigenpairs,
    k2: usize,
) -> Result<FunctionalMap, MapsError> {
    basis(ep2, k2, "p2p_to_fm (target k2)")?;
    let phi1 = basis_rows(ep1, k1)?;
    check_p2p(p2p_21, ep1.n, ep2.n)?;
    Ok(p2p_to_fm_rows(p2p_21, &phi1, k1, k1, ep2, k2))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Values in `[-1, 1)`.
    struct Lcg(crate::fixtures::Lcg);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0.next() * 2.0 - 1.0
        }
    }

    fn naive(points: &[f64], np: usize, queries: &[f64], nq: usize, d: usize) -> Vec<u32> {
        (0..nq)
            .map(|j| {
                let mut best = (f64::INFINITY, 0u32);
                for i in 0..np {
                    let s: f64 = (0..d)
                        .map(|t| (queries[j + nq * t] - points[i + np * t]).powi(2))
                        .sum();
                    if s < best.0 {
                        best = (s, i as u32);
                    }
                }
                best.1
            })
            .collect()
    }

    #[test]
    fn nearest_neighbors_agree_with_naive_f64_brute_force() {
        let mut rng = Lcg(crate::fixtures::Lcg(7));
        for &(np, nq, d, offset) in &[
            (300usize, 257usize, 3usize, 0.0),
            (1000, 130, 20, 0.0),
            (700, 200, 100, 0.0),
            (500, 100, 10, 50.0),
        ] {
            // Clustered points far from the origin stress the f32 cancellation.
            let points: Vec<f64> = (0..np * d).map(|_| offset + rng.next()).collect();
            let queries: Vec<f64> = (0..nq * d).map(|_| offset + rng.next()).collect();
            let got = nearest_neighbors(&points, np, &queries, nq, d).unwrap();
            assert_eq!(
                got,
                naive(&points, np, &queries, nq, d),
                "np {np} nq {nq} d {d}"
            );
        }
    }

    #[test]
    fn nearest_neighbors_near_ties_and_duplicates() {
        // Points on a fine grid with duplicates: exact f64 distances decide,
        // exact ties go to the lowest index.
        let d = 4;
        let np = 400;
        let mut points = vec![0.0; np * d];
        for i in 0..np {
            for t in 0..d {
                points[i + np * t] = 1000.0 + ((i / 2 + t * 7) % 13) as f64 * 1e-3;
            }
        }
        let nq = 50;
        let mut rng = Lcg(crate::fixtures::Lcg(3));
        let queries: Vec<f64> = (0..nq * d)
            .map(|_| 1000.0 + 0.006 + 0.006 * rng.next())
            .collect();
        let got = nearest_neighbors(&points, np, &queries, nq, d).unwrap();
        assert_eq!(got, naive(&points, np, &queries, nq, d));
        // The query equal to point 5 (a duplicate of point 4) maps to 4.
        let q: Vec<f64> = (0..d).map(|t| points[5 + np * t]).collect();
        assert_eq!(nearest_neighbors(&points, np, &q, 1, d).unwrap(), vec![4]);
    }

    #[test]
    fn bad_shapes_are_errors() {
        assert!(nearest_neighbors(&[0.0; 5], 2, &[0.0; 2], 1, 2).is_err());
        assert!(nearest_neighbors(&[], 0, &[0.0; 2], 1, 2).is_err());
        assert!(nearest_neighbors(&[f64::NAN, 0.0], 1, &[0.0; 2], 1, 2).is_err());
        assert!(check_p2p(&[0, 3], 3, 2).is_err());
        assert!(check_p2p(&[0, 2], 3, 3).is_err());
    }
}
