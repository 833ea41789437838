//! The unit sphere: eigenvalues l(l+1) with multiplicity 2l+1, orthonormality,
//! residuals, inertia counts, determinism and the canonical basis.
#![allow(clippy::unwrap_used, clippy::needless_range_loop)]
use dynmesh_mesh::shapes::{concat, icosphere, translate};
use dynmesh_mesh::{laplacian_and_mass, vertex_areas};
use dynmesh_spectral::*;

/// (first index, multiplicity, exact value) for l = 0..=4.
const LEVELS: [(usize, usize, f64); 5] = [
    (0, 1, 0.0),
    (1, 3, 2.0),
    (4, 5, 6.0),
    (9, 7, 12.0),
    (16, 9, 20.0),
];

fn level_errors(values: &[f64]) -> Vec<f64> {
    LEVELS
        .iter()
        .map(|&(s, c, exact)| {
            values[s..s + c]
                .iter()
                .map(|v| {
                    if exact == 0.0 {
                        v.abs()
                    } else {
                        (v - exact).abs() / exact
                    }
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn sphere_spectrum_converges_to_l_l_plus_1() {
    let e3 = eigenpairs(&icosphere(3, 1.0), 25, &EigenOptions::default()).unwrap();
    let e4 = eigenpairs(&icosphere(4, 1.0), 25, &EigenOptions::default()).unwrap();
    let err3 = level_errors(&e3.values);
    let err4 = level_errors(&e4.values);
    assert!(err3[0] < 1e-10 && err4[0] < 1e-10, "λ₀ {err3:?} {err4:?}");
    for l in 1..5 {
        assert!(err4[l] < err3[l], "level {l}: {} !< {}", err4[l], err3[l]);
    }
    for l in 1..4 {
        assert!(err4[l] < 0.01, "level {l}: relative error {}", err4[l]);
    }
    // The levels are separated: the largest of level l is far below the smallest of level l+1.
    for w in LEVELS.windows(2) {
        let (s, c, _) = w[0];
        assert!(e4.values[s + c - 1] < e4.values[w[1].0] - 1.0);
    }
}

#[test]
fn orthonormal_residuals_and_sign() {
    let mesh = icosphere(3, 1.0);
    let opts = EigenOptions::default();
    let e = eigenpairs(&mesh, 30, &opts).unwrap();
    assert_eq!(
        (e.n, e.k, e.values.len(), e.vectors.len(), e.residuals.len()),
        (642, 30, 30, 642 * 30, 30)
    );
    for i in 0..e.k {
        for j in 0..e.k {
            let g: f64 = (0..e.n)
                .map(|r| e.vector(i)[r] * e.mass[r] * e.vector(j)[r])
                .sum();
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((g - want).abs() < 1e-10, "ΦᵀMΦ[{i},{j}] = {g}");
        }
    }
    assert!(
        e.residuals.iter().all(|&r| r <= opts.tol),
        "{:?}",
        e.residuals
    );
    // φ₀ is constant 1/√area and positive.
    let area: f64 = vertex_areas(&mesh).iter().sum();
    assert!(
        e.vector(0)
            .iter()
            .all(|&x| (x - 1.0 / area.sqrt()).abs() < 1e-8)
    );
}

#[test]
fn count_below_on_sphere() {
    let (w, m) = laplacian_and_mass(&icosphere(3, 1.0));
    assert_eq!(count_below(&w, &m, 3.0).unwrap(), 4);
    assert_eq!(count_below(&w, &m, 7.0).unwrap(), 9);
    assert_eq!(count_below(&w, &m, 1.0).unwrap(), 1);
    assert_eq!(count_below(&w, &m, -1.0).unwrap(), 0);
    assert_eq!(count_below(&w, &m, 15.0).unwrap(), 16);
}

#[test]
fn deterministic_and_start_independent() {
    let mesh = icosphere(3, 1.0);
    let opts = EigenOptions::default();
    let a = eigenpairs(&mesh, 16, &opts).unwrap();
    let b = eigenpairs(&mesh, 16, &opts).unwrap();
    assert_eq!(a.values, b.values);
    assert_eq!(a.vectors, b.vectors);
    assert_eq!(a, b);
    // Another random start: same canonical basis inside every cluster
    // (up to the accuracy of the eigenvectors).
    let c = eigenpairs(
        &mesh,
        16,
        &EigenOptions {
            seed: 12345,
            ..opts.clone()
        },
    )
    .unwrap();
    for j in 0..16 {
        let d = a
            .vector(j)
            .iter()
            .zip(c.vector(j))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let s = a.vector(j).iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(d < 1e-6 * s, "vector {j} differs by {d} (max entry {s})");
    }
    // Another block size: same too.
    let d = eigenpairs(
        &mesh,
        16,
        &EigenOptions {
            block_size: 6,
            ..opts
        },
    )
    .unwrap();
    for j in 0..16 {
        let e = a
            .vector(j)
            .iter()
            .zip(d.vector(j))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(e < 1e-6, "vector {j} differs by {e}");
    }
}

#[test]
fn two_components_have_two_zero_eigenvalues() {
    let a = icosphere(2, 1.0);
    let b = translate(&icosphere(3, 0.5), [5.0, 0.0, 0.0]);
    let mesh = concat(&[a, b]);
    let e = eigenpairs(&mesh, 10, &EigenOptions::default()).unwrap();
    assert!(
        e.values[0].abs() < 1e-9 && e.values[1].abs() < 1e-9,
        "{:?}",
        e.values
    );
    assert!(e.values[2] > 1.0);
    assert!(e.residuals.iter().all(|&r| r <= 1e-10));
}

#[test]
fn errors() {
    let mesh = icosphere(1, 1.0);
    let (w, m) = laplacian_and_mass(&mesh);
    let n = m.len();
    let o = EigenOptions::default();
    assert!(matches!(
        eigenpairs_of(&w, &m, 0, &o),
        Err(SpectralError::BadK { .. })
    ));
    assert!(matches!(
        eigenpairs_of(&w, &m, n, &o),
        Err(SpectralError::BadK { .. })
    ));
    assert!(matches!(
        eigenpairs_of(&w, &m[1..], 3, &o),
        Err(SpectralError::LengthMismatch { .. })
    ));
    let mut bad = w.clone();
    bad.values_mut()[0] = f64::NAN;
    assert!(matches!(
        eigenpairs_of(&bad, &m, 3, &o),
        Err(SpectralError::NonFinite(_))
    ));
    assert!(matches!(
        count_below(&bad, &m, 1.0),
        Err(SpectralError::NonFinite(_))
    ));
    let mut m0 = m.clone();
    m0[4] = 0.0;
    assert!(matches!(
        eigenpairs_of(&w, &m0, 3, &o),
        Err(SpectralError::BadMass { index: 4, .. })
    ));
    let msg = eigenpairs_of(&w, &m, 0, &o).unwrap_err().to_string();
    assert!(msg.contains("k = 0"), "{msg}");
    // Small problems (dense path) work up to k = n − 1.
    let e = eigenpairs_of(&w, &m, n - 1, &o).unwrap();
    assert_eq!(e.k, n - 1);
}
