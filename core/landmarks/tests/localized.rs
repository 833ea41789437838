//! Landmark-localised descriptors.
#![allow(clippy::unwrap_used)]

mod common;

use common::*;
use dynmesh_landmarks::{
    LandmarkError, append_with_energy, localized_descriptor_pair, localized_descriptors,
};
use dynmesh_mesh::{TriMesh, shapes};
use dynmesh_spectral::{EigenOptions, Eigenpairs, eigenpairs};

/// An icosphere squashed and bumped so that its spectrum has no multiple
/// eigenvalue (eigenvectors unique up to sign).
fn blob() -> TriMesh {
    let s = shapes::icosphere(3, 1.0);
    let v = s
        .vertices()
        .iter()
        .map(|p| {
            let b = 1.0 + 0.15 * (2.0 * p[0] + 0.3).sin() * (1.5 * p[1]).cos();
            [
                1.0 * b * p[0],
                1.3 * b * p[1],
                0.8 * b * p[2] + 0.1 * p[0] * p[0],
            ]
        })
        .collect();
    s.with_vertices(v).unwrap()
}

fn heat_filters(eig: &Eigenpairs, k: usize, times: &[f64]) -> Vec<Vec<f64>> {
    times
        .iter()
        .map(|&t| eig.values[..k].iter().map(|&l| (-t * l).exp()).collect())
        .collect()
}

#[test]
fn heat_block_peaks_at_the_landmark_and_orders_columns() {
    let m = blob();
    let n = m.n_vertices();
    let k = 40;
    let eig = eigenpairs(&m, k, &EigenOptions::default()).unwrap();
    let lk = eig.values[k - 1];
    let times = [3.0 / lk, 6.0 / lk, 12.0 / lk];
    let f = heat_filters(&eig, k, &times);
    let centres = [0u32, 100, 333, 641];
    let out = localized_descriptors(&eig, &f, &centres).unwrap();
    assert_eq!(out.len(), n * centres.len() * times.len());
    for (l, &c) in centres.iter().enumerate() {
        for s in 0..times.len() {
            let col = &out[(l * times.len() + s) * n..(l * times.len() + s + 1) * n];
            let (arg, _) = col
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .unwrap();
            assert_eq!(arg as u32, c, "landmark {l} scale {s}");
            // Decays with the geodesic distance: the far half is much lower.
            let d = dynmesh_reeb::dijkstra_distance(&m, &[c]).unwrap();
            let dmax = d.iter().copied().fold(0.0, f64::max);
            let far = (0..n)
                .filter(|&i| d[i] > 0.5 * dmax)
                .map(|i| col[i])
                .fold(f64::NEG_INFINITY, f64::max);
            assert!(
                far < 0.5 * col[c as usize],
                "landmark {l} scale {s}: {far} vs {}",
                col[c as usize]
            );
            // Column (l, s) is Σ_k g_s(λ_k) φ_k(c) φ_k(x) at a probe vertex.
            let x = 57usize;
            let want: f64 = (0..k)
                .map(|j| f[s][j] * eig.vectors[j * n + c as usize] * eig.vectors[j * n + x])
                .sum();
            assert!((col[x] - want).abs() <= 1e-12 * want.abs().max(1e-300) + 1e-14);
        }
    }
    // Fewer eigenpairs than computed: the first K are used.
    let f10 = heat_filters(&eig, 10, &times[..1]);
    let o10 = localized_descriptors(&eig, &f10, &[5]).unwrap();
    let want: f64 = (0..10)
        .map(|j| f10[0][j] * eig.vectors[j * n + 5] * eig.vectors[j * n + 9])
        .sum();
    assert!((o10[9] - want).abs() < 1e-12 * want.abs());
}

#[test]
fn shuffled_copy_gives_the_same_functions() {
    let m1 = blob();
    let n = m1.n_vertices();
    let perm = permutation(n, 11);
    let m2 = shuffled(&m1, &perm);
    let k = 30;
    let opts = EigenOptions::default();
    let (e1, e2) = (
        eigenpairs(&m1, k + 1, &opts).unwrap(),
        eigenpairs(&m2, k + 1, &opts).unwrap(),
    );
    for j in 0..=k {
        assert!((e1.values[j] - e2.values[j]).abs() <= 1e-8 * e1.values[k]);
    }
    // The truncation K = k does not cut an eigenvalue cluster, so the
    // kernel does not depend on the basis chosen inside (near-)multiple
    // eigenspaces nor on the signs.
    let gap = e1.values[k] - e1.values[k - 1];
    assert!(gap > 1e-2 * e1.values[k], "gap {gap} at the cut");
    let lk = e1.values[k - 1];
    let times = [2.0 / lk, 8.0 / lk];
    let (f1, f2) = (heat_filters(&e1, k, &times), heat_filters(&e2, k, &times));
    let src = [3u32, 200, 500];
    let pairs: Vec<(u32, u32)> = src.iter().map(|&s| (s, perm[s as usize])).collect();
    let (b1, b2) = localized_descriptor_pair(&e1, &f1, &e2, &f2, &pairs).unwrap();
    assert_eq!(b1.len(), b2.len());
    let scale = b1.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for col in 0..src.len() * times.len() {
        for v in 0..n {
            let (a, b) = (b1[col * n + v], b2[col * n + perm[v] as usize]);
            assert!(
                (a - b).abs() <= 1e-6 * scale,
                "column {col} vertex {v}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn bad_inputs() {
    let m = blob();
    let eig = eigenpairs(&m, 12, &EigenOptions::default()).unwrap();
    let f = vec![vec![1.0; 12], vec![1.0; 11]];
    assert!(matches!(
        localized_descriptors(&eig, &f, &[0]),
        Err(LandmarkError::LengthMismatch { .. })
    ));
    let f = vec![vec![1.0; 13]];
    assert!(matches!(
        localized_descriptors(&eig, &f, &[0]),
        Err(LandmarkError::LengthMismatch { .. })
    ));
    let f = vec![vec![f64::NAN; 12]];
    assert!(matches!(
        localized_descriptors(&eig, &f, &[0]),
        Err(LandmarkError::NonFinite { .. })
    ));
    let f = vec![vec![1.0; 12]];
    assert!(localized_descriptors(&eig, &f, &[m.n_vertices() as u32]).is_err());
    assert!(localized_descriptors(&eig, &f, &[]).unwrap().is_empty());
    assert!(
        localized_descriptors(&eig, &[], &[1, 2])
            .unwrap()
            .is_empty()
    );
    assert!(localized_descriptor_pair(&eig, &f, &eig, &[], &[(0, 0)]).is_err());
}

#[test]
fn appended_block_has_the_requested_energy() {
    let mass = [1.0, 2.0, 0.5];
    let base = [7.0, 8.0, 9.0];
    let block = vec![1.0, 0.0, 2.0, 0.0, 3.0, 0.0];
    let out = append_with_energy(&base, block, &mass, 0.25).unwrap();
    assert_eq!(&out[..3], &base);
    let energy: f64 = out[3..]
        .chunks(3)
        .map(|c| c.iter().zip(&mass).map(|(x, m)| m * x * x).sum::<f64>())
        .sum();
    assert!((energy - 0.25).abs() < 1e-15, "{energy}");
    // The shape of each column is kept (a common positive scale).
    assert!((out[5] / out[3] - 2.0).abs() < 1e-15);
    assert!(matches!(
        append_with_energy(&base, vec![0.0; 3], &mass, 1.0),
        Err(LandmarkError::ZeroEnergy(_))
    ));
    assert!(matches!(
        append_with_energy(&base, vec![1.0; 4], &mass, 1.0),
        Err(LandmarkError::LengthMismatch { .. })
    ));
}
