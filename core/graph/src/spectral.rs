//! Laplacian spectra: dense symmetric eigenvalues by cyclic Jacobi.

use crate::graph::ReebGraph;
use crate::structure::valid_edges;

/// Convergence threshold of the Jacobi eigenvalue iteration: the off-diagonal
/// Frobenius norm relative to the matrix's Frobenius norm.
pub const JACOBI_TOLERANCE: f64 = 1e-12;
/// Upper bound on Jacobi sweeps (convergence is quadratic; ~10 suffice).
pub const JACOBI_MAX_SWEEPS: usize = 100;

/// Dense combinatorial Laplacian `L = D − A`, row-major `n × n`; `A[i][j]`
/// is the number of edges between `i` and `j` (multi-edges with multiplicity).
pub fn laplacian(g: &ReebGraph) -> Vec<f64> {
    let n = g.nodes.len();
    let mut l = vec![0.0; n * n];
    for (_, [a, b]) in valid_edges(g) {
        l[a * n + b] -= 1.0;
        l[b * n + a] -= 1.0;
        l[a * n + a] += 1.0;
        l[b * n + b] += 1.0;
    }
    l
}

/// Eigenvalues of the symmetric row-major `n × n` matrix `a` (`a.len() == n * n`), in decreasing
/// order, by the cyclic Jacobi method: sweeps of rotations over all `(p, q)`,
/// `p < q`, until the off-diagonal Frobenius norm is at most
/// [`JACOBI_TOLERANCE`] × the Frobenius norm (or [`JACOBI_MAX_SWEEPS`]).
pub(crate) fn symmetric_eigenvalues(a: Vec<f64>, n: usize) -> Vec<f64> {
    jacobi(a, n).0
}

/// Eigenvalues (decreasing) and the number of sweeps used.
fn jacobi(mut a: Vec<f64>, n: usize) -> (Vec<f64>, usize) {
    let mut sweeps = 0;
    debug_assert_eq!(a.len(), n * n);
    let norm = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    let target = JACOBI_TOLERANCE * norm;
    for _ in 0..JACOBI_MAX_SWEEPS {
        let mut off = 0.0;
        for p in 0..n {
            for q in 0..n {
                if p != q {
                    off += a[p * n + q] * a[p * n + q];
                }
            }
        }
        if off.sqrt() <= target {
            break;
        }
        sweeps += 1;
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p * n + q];
                if apq == 0.0 {
                    continue;
                }
                let theta = (a[q * n + q] - a[p * n + p]) / (2.0 * apq);
                let t = if theta == 0.0 {
                    1.0
                } else {
                    theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt())
                };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                // Symmetric update: rows p, q read contiguously, mirrored.
                for k in 0..n {
                    if k == p || k == q {
                        continue;
                    }
                    let (akp, akq) = (a[p * n + k], a[q * n + k]);
                    let (np, nq) = (c * akp - s * akq, s * akp + c * akq);
                    a[p * n + k] = np;
                    a[k * n + p] = np;
                    a[q * n + k] = nq;
                    a[k * n + q] = nq;
                }
                a[p * n + p] -= t * apq;
                a[q * n + q] += t * apq;
                a[p * n + q] = 0.0;
                a[q * n + p] = 0.0;
            }
        }
    }
    let mut ev: Vec<f64> = (0..n).map(|i| a[i * n + i]).collect();
    ev.sort_by(|x, y| y.total_cmp(x));
    (ev, sweeps)
}

/// Laplacian eigenvalues of `g`, decreasing.
pub fn laplacian_spectrum(g: &ReebGraph) -> Vec<f64> {
    symmetric_eigenvalues(laplacian(g), g.nodes.len())
}

/// Spectral Laplacian distance: the Euclidean distance between the two
/// Laplacian spectra sorted in decreasing order, the shorter padded with
/// zeros at its end, which is the same as adding isolated nodes (eigenvalue
/// 0) to the smaller graph. Dimensionless (eigenvalues of `D − A`).
pub fn spectral_laplacian_distance(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    spectrum_distance(&laplacian_spectrum(g1), &laplacian_spectrum(g2))
}

pub(crate) fn spectrum_distance(s1: &[f64], s2: &[f64]) -> f64 {
    let n = s1.len().max(s2.len());
    (0..n)
        .map(|i| {
            let d = s1.get(i).copied().unwrap_or(0.0) - s2.get(i).copied().unwrap_or(0.0);
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::ReebNode;

    #[test]
    fn jacobi_converges_in_few_sweeps() {
        let n = 300;
        let mut g = ReebGraph::default();
        for i in 0..n {
            let f = i as f64;
            g.nodes.push(ReebNode {
                pos: [0.0; 3],
                bin: 0,
                f_value: f,
                n_vertices: 0,
                vertices: vec![],
                label: None,
            });
            if i > 0 {
                g.add_edge(i - 1, i);
            }
        }
        g.add_edge(3, 40);
        let (ev, sweeps) = jacobi(laplacian(&g), n);
        eprintln!("n = {n}: {sweeps} sweeps");
        assert!(sweeps <= 20, "{sweeps}");
        let trace: f64 = ev.iter().sum();
        assert!((trace - 2.0 * g.n_edges() as f64).abs() < 1e-8);
        assert!(ev[n - 1].abs() < 1e-9);
    }
}
