//! Camel frames of scene 1 (5,000 vertices; frames 0 and 1 are non-manifold:
//! repeated triangles and pinched vertices).
#![allow(clippy::unwrap_used)]
mod common;
use dynmesh_mesh::laplacian_and_mass;
use dynmesh_spectral::*;

#[test]
fn camel_frames_100_pairs() {
    let opts = EigenOptions::default();
    for frame in [0usize, 1, 3] {
        let mesh = common::read_obj(&common::scene1(frame));
        let (w, m) = laplacian_and_mass(&mesh);
        // check_count is on: a missed eigenvalue would be an Err.
        let e = eigenpairs_of(&w, &m, 100, &opts).unwrap();
        assert_eq!(e.k, 100);
        assert!(
            e.residuals.iter().all(|&r| r <= opts.tol),
            "frame {frame}: {:?}",
            e.residuals
        );
        assert!(
            e.values[0].abs() < 1e-8 * e.values[99],
            "frame {frame}: λ₀ = {}",
            e.values[0]
        );
        assert!(e.values.windows(2).all(|p| p[0] <= p[1]));
        assert!(e.values[1] > 0.0);
        // M-orthonormality ΦᵀMΦ = I.
        let mut worst = 0.0f64;
        for i in 0..100 {
            let mi: Vec<f64> = e.vector(i).iter().zip(&m).map(|(x, a)| x * a).collect();
            for j in 0..=i {
                let g: f64 = mi.iter().zip(e.vector(j)).map(|(x, y)| x * y).sum();
                worst = worst.max((g - if i == j { 1.0 } else { 0.0 }).abs());
            }
        }
        assert!(worst < 1e-10, "frame {frame}: ΦᵀMΦ − I = {worst:e}");
        // Inertia just above λ₉₉ (midpoint to λ₁₀₀ computed by a k = 101 solve).
        let e101 = eigenpairs_of(&w, &m, 101, &opts).unwrap();
        let mid = 0.5 * (e101.values[99] + e101.values[100]);
        assert_eq!(count_below(&w, &m, mid).unwrap(), 100);
        // Values agree between the two solves.
        for j in 0..100 {
            assert!((e.values[j] - e101.values[j]).abs() <= 1e-9 * e.values[99]);
        }
        // Sign convention: φ₀ has a positive M-weighted sum; the other
        // (simple) eigenvectors have their largest-magnitude entry positive.
        let s0: f64 = e.vector(0).iter().zip(&m).map(|(x, a)| x * a).sum();
        assert!(s0 > 0.0);
        for j in 1..100 {
            let simple = (j == 0 || e.values[j] - e.values[j - 1] > 1e-6 * e.values[j])
                && (j == 99 || e.values[j + 1] - e.values[j] > 1e-6 * e.values[j]);
            if simple {
                let v = e.vector(j);
                let mx = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                let first = v.iter().position(|x| x.abs() >= mx * (1.0 - 1e-6)).unwrap();
                assert!(v[first] > 0.0, "frame {frame}, vector {j}");
            }
        }
    }
}

#[test]
fn camel_deterministic() {
    let mesh = common::read_obj(&common::scene1(0));
    let a = eigenpairs(&mesh, 20, &EigenOptions::default()).unwrap();
    let b = eigenpairs(&mesh, 20, &EigenOptions::default()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn the_same_pairs_on_one_thread_and_on_two() {
    // The count check's LDLᵀ, the halves of the band's inverse iteration
    // and of the Ritz product run on a second thread when there is one:
    // the result must not depend on it, bit for bit.
    let mesh = common::read_obj(&common::scene1(0));
    let (w, m) = laplacian_and_mass(&mesh);
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| eigenpairs_of(&w, &m, 100, &EigenOptions::default()).unwrap())
    };
    let one = on(1);
    assert_eq!(one, on(2));
    assert_eq!(one.k, 100);
}

#[test]
fn the_interior_shift_and_a_definite_shift_give_the_same_pairs() {
    // The default shift sits inside the wanted spectrum (an indefinite
    // factor); a given σ > 0 factors the SPD −W + σM, as scipy's `eigsh`
    // with sigma does. Same eigenvalues, same (canonical) vectors.
    let mesh = common::read_obj(&common::scene1(3));
    let (w, m) = laplacian_and_mass(&mesh);
    let interior = eigenpairs_of(&w, &m, 60, &EigenOptions::default()).unwrap();
    let area: f64 = m.iter().sum();
    let definite = EigenOptions { shift: Some(0.05 * 4.0 * std::f64::consts::PI / area), ..EigenOptions::default() };
    let spd = eigenpairs_of(&w, &m, 60, &definite).unwrap();
    let top = interior.values[59];
    for j in 0..60 {
        assert!((interior.values[j] - spd.values[j]).abs() <= 1e-12 * top, "λ_{j}: {} vs {}", interior.values[j], spd.values[j]);
    }
    // ΦᵀMΨ = I: the same vectors, signs included (eigenvector accuracy is
    // about ε·λ_max/gap: the closest pairs of the camel set the tolerance).
    let mut worst = 0.0f64;
    for i in 0..60 {
        let mi: Vec<f64> = interior.vector(i).iter().zip(&m).map(|(x, a)| x * a).collect();
        for j in 0..60 {
            let g: f64 = mi.iter().zip(spd.vector(j)).map(|(x, y)| x * y).sum();
            worst = worst.max((g - if i == j { 1.0 } else { 0.0 }).abs());
        }
    }
    assert!(worst < 1e-6, "ΦᵀMΨ − I = {worst:e}");
}
