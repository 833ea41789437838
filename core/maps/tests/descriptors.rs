//! Numerical properties of the descriptor families and of the combination.
#![allow(clippy::unwrap_used)]

use dynmesh_maps::*;
use dynmesh_mesh::{TriMesh, laplacian_and_mass, shapes};
use dynmesh_spectral::{EigenOptions, Eigenpairs, eigenpairs};

fn ep(mesh: &TriMesh, k: usize) -> Eigenpairs {
    eigenpairs(mesh, k, &EigenOptions::default()).unwrap()
}

/// Deterministic pseudo-random numbers in [0, 1).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

/// Mesh with vertex `i` moved to index `perm[i]` and rotated by `r`.
fn permute_rotate(mesh: &TriMesh, perm: &[usize], r: [[f64; 3]; 3]) -> TriMesh {
    let v = mesh.vertices();
    let mut nv = vec![[0.0; 3]; v.len()];
    for (i, p) in v.iter().enumerate() {
        let mut q = [0.0; 3];
        for a in 0..3 {
            q[a] = r[a][0] * p[0] + r[a][1] * p[1] + r[a][2] * p[2] + [0.3, -1.2, 2.5][a];
        }
        nv[perm[i]] = q;
    }
    let nf = mesh
        .faces()
        .iter()
        .map(|f| f.map(|i| perm[i as usize] as u32))
        .collect();
    TriMesh::new(nv, nf).unwrap()
}

fn rotation(ax: f64, ay: f64, az: f64) -> [[f64; 3]; 3] {
    let (sx, cx, sy, cy, sz, cz) = (ax.sin(), ax.cos(), ay.sin(), ay.cos(), az.sin(), az.cos());
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
            }
        }
        c
    };
    mul(rz, mul(ry, rx))
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

#[test]
fn hks_wks_mks_invariant_under_rigid_motion_and_relabeling() {
    // icosphere(3): 642 vertices (Lanczos path). k = 16 = 1+3+5+7 closes the
    // (icosahedrally split) degree-3 eigenspace, so the truncation cuts no cluster.
    let a = shapes::icosphere(3, 1.0);
    let n = a.n_vertices();
    let mut seed = 7u64;
    let mut perm: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (lcg(&mut seed) * (i + 1) as f64) as usize;
        perm.swap(i, j);
    }
    let b = permute_rotate(&a, &perm, rotation(0.3, -1.1, 2.0));
    let (ea, eb) = (ep(&a, 16), ep(&b, 16));
    for (la, lb) in ea.values.iter().zip(&eb.values) {
        assert!((la - lb).abs() < 1e-9 * (1.0 + la), "{la} {lb}");
    }
    type F = fn(&Eigenpairs) -> Vec<f64>;
    let fams: [(&str, F); 3] = [
        ("HKS", |e| hks(&e.values, &e.vectors, 20).unwrap()),
        ("WKS", |e| wks(&e.values, &e.vectors, 40).unwrap()),
        ("MKS", |e| {
            mks(&e.values, &e.vectors, 20, 1.5, None, None).unwrap()
        }),
    ];
    for (name, f) in fams {
        let (da, db) = (f(&ea), f(&eb));
        let m = da.len() / n;
        let scale = max_abs(&da);
        let mut worst = 0.0f64;
        for c in 0..m {
            for i in 0..n {
                worst = worst.max((da[i + n * c] - db[perm[i] + n * c]).abs() / scale);
            }
        }
        assert!(worst < 1e-8, "{name}: relative deviation {worst:e}");
    }
}

/// Largest relative deviation from its area-weighted mean over the columns of
/// the scaled HKS of an icosphere, and the mean of the first column.
fn sphere_hks_spread(subdivisions: u32) -> (f64, f64) {
    let s = shapes::icosphere(subdivisions, 1.0);
    let e = ep(&s, 25);
    let h = hks(&e.values, &e.vectors, 10).unwrap();
    let n = s.n_vertices();
    let area: f64 = e.mass.iter().sum();
    let mut worst = 0.0f64;
    let mut mean0 = 0.0;
    for c in 0..10 {
        let col = &h[c * n..(c + 1) * n];
        let mean: f64 = col.iter().zip(&e.mass).map(|(v, m)| v * m).sum::<f64>() / area;
        if c == 0 {
            mean0 = mean;
        }
        worst = worst.max(
            col.iter()
                .map(|v| (v / mean - 1.0).abs())
                .fold(0.0, f64::max),
        );
    }
    (worst, mean0)
}

#[test]
fn hks_on_the_sphere_is_constant() {
    // Scaled HKS on the round unit sphere is 1/(4π) at every point when k
    // closes a degree (Σ_m Y_lm² = (2l+1)/(4π)); k = 25: degrees 0..4. On an
    // icosphere the spread is a discretisation error, O(h²): measured 1.06e-3
    // at 4 subdivisions (2,562 vertices), about 4× less than at 3.
    let (s3, _) = sphere_hks_spread(3);
    let (s4, mean0) = sphere_hks_spread(4);
    assert!(s4 < 1.5e-3, "HKS relative spread over the sphere {s4:e}");
    assert!(s3 > 3.0 * s4, "no O(h²) convergence: {s3:e} -> {s4:e}");
    assert!(
        (mean0 * 4.0 * std::f64::consts::PI - 1.0).abs() < 1e-2,
        "{mean0}"
    );
}

#[test]
fn signatures_match_their_formulas() {
    let t = shapes::torus(1.0, 0.4, 24, 12);
    let e = ep(&t, 20);
    let n = t.n_vertices();
    let phi2 = |j: usize, i: usize| e.vectors[i + n * j].powi(2);
    // HKS default times and scaled formula
    let times = hks_default_times(&e.values, 5).unwrap();
    let ln = 4.0 * std::f64::consts::LN_10;
    assert!((times[0] - ln / e.values[19]).abs() < 1e-15 * times[0]);
    assert!((times[4] - ln / e.values[1]).abs() < 1e-15 * times[4]);
    assert!(((times[1] / times[0]) - (times[2] / times[1])).abs() < 1e-12);
    let h = hks(&e.values, &e.vectors, 5).unwrap();
    let hu = hks_at(&e.values, &e.vectors, &times, false).unwrap();
    for c in 0..5 {
        let z: f64 = e.values.iter().map(|l| (-times[c] * l.abs()).exp()).sum();
        for i in [0, 17, n - 1] {
            let direct: f64 = (0..20)
                .map(|j| (-times[c] * e.values[j].abs()).exp() * phi2(j, i))
                .sum();
            assert!((hu[i + n * c] - direct).abs() < 1e-12 * direct);
            assert!((h[i + n * c] - direct / z).abs() < 1e-12 * direct / z);
        }
    }
    // WKS energies and variance (pyFM auto_WKS)
    let (en, sigma) = wks_default_energies(&e.values, 50).unwrap();
    let (emin, emax) = (e.values[1].ln(), e.values[19].ln());
    assert!((sigma - 7.0 * (emax - emin) / 50.0).abs() < 1e-14);
    assert!(
        (en[0] - (emin + 2.0 * sigma)).abs() < 1e-12
            && (en[49] - (emax - 2.0 * sigma)).abs() < 1e-12
    );
    let w = wks(&e.values, &e.vectors, 50).unwrap();
    for c in [0, 25, 49] {
        let g: Vec<f64> = (1..20)
            .map(|j| (-(en[c] - e.values[j].ln()).powi(2) / (2.0 * sigma * sigma)).exp())
            .collect();
        let z: f64 = g.iter().sum();
        for i in [3, n / 2] {
            let direct: f64 = (1..20).map(|j| g[j - 1] * phi2(j, i)).sum::<f64>() / z;
            assert!((w[i + n * c] - direct).abs() < 1e-12 * direct);
        }
    }
    // MKS unscaled formula (all modes, exponent ν + 1)
    let nu = 1.5;
    let ls = [0.1, 0.5, 2.0];
    let mu = mks_at(&e.values, &e.vectors, &ls, nu, false).unwrap();
    for (c, l) in ls.iter().enumerate() {
        for i in [1, n - 2] {
            let direct: f64 = (0..20)
                .map(|j| (2.0 * nu / (l * l) + e.values[j].abs()).powf(-nu - 1.0) * phi2(j, i))
                .sum();
            assert!((mu[i + n * c] - direct).abs() < 1e-12 * direct);
        }
    }
    // subsampling keeps columns 0, s, 2s, ...
    let sub = subsample_columns(&w, n, 4).unwrap();
    assert_eq!(sub.len() / n, 13);
    assert_eq!(&sub[n * 3..n * 4], &w[n * 12..n * 13]);
}

#[test]
fn mks_default_range() {
    let t = shapes::torus(1.0, 0.4, 20, 10);
    let e = ep(&t, 12);
    for nu in [0.5, 1.5, 2.5] {
        let (lo, hi) = mks_default_lengthscales(&e.values, nu).unwrap();
        assert!((lo - (2.0 * nu / e.values[11]).sqrt()).abs() < 1e-15 * lo);
        assert!((hi - (2.0 * nu / e.values[1]).sqrt()).abs() < 1e-15 * hi);
        let d = mks(&e.values, &e.vectors, 7, nu, None, None).unwrap();
        let ls: Vec<f64> = (0..7)
            .map(|i| lo * (hi / lo).powf(i as f64 / 6.0))
            .collect();
        let r = mks_at(&e.values, &e.vectors, &ls, nu, true).unwrap();
        let err = d
            .iter()
            .zip(&r)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-12 * max_abs(&r), "{err}");
        // one bound given, the other defaulted
        let d2 = mks(&e.values, &e.vectors, 7, nu, Some(lo), None).unwrap();
        assert_eq!(d, d2);
    }
    assert!(matches!(
        mks(&e.values, &e.vectors, 4, 1.5, Some(2.0), Some(1.0)),
        Err(MapsError::BadParameter { name: "min_l", .. })
    ));
    assert!(matches!(
        mks(&e.values, &e.vectors, 4, 0.0, None, None),
        Err(MapsError::BadParameter { name: "nu", .. })
    ));
}

#[test]
fn family_energies_equal_shares() {
    let t = shapes::torus(1.0, 0.35, 30, 14);
    let e = ep(&t, 40);
    for (s, step, norm) in [
        ("0.7*WKS + 0.3*MKS", 1, true),
        ("WKS+HKS+MKS+XYZ+NRM", 3, true),
        ("0.5*WKS + 0.3*MKS + 0.2*XYZ", 4, false),
        ("{'HKS': 0.25, 'NRM': None}", 2, true),
    ] {
        let spec = DescriptorSpec::parse(s).unwrap();
        let params = DescriptorParams {
            n_descr: 30,
            subsample_step: step,
            k_smooth: 20,
            normalize_columns: norm,
            ..Default::default()
        };
        let d = compute_descriptors(&t, &e, &spec, &params).unwrap();
        let shares = spec.shares().unwrap();
        assert_eq!(d.blocks.len(), shares.len());
        let mut total = 0.0;
        for (b, (f, w)) in shares.iter().enumerate() {
            assert_eq!(d.blocks[b].family, *f);
            let en = d.block_energy(b, &e.mass).unwrap();
            assert!((en - w).abs() < 1e-12, "{s}: {f} energy {en} share {w}");
            let want_cols = if f.is_spectral() {
                30usize.div_ceil(step)
            } else {
                3
            };
            assert_eq!(d.blocks[b].len, want_cols);
            total += en;
        }
        assert!((total - 1.0).abs() < 1e-12);
        assert_eq!(d.n_columns * d.n, d.data.len());
    }
    // errors of the combination
    let spec = DescriptorSpec::parse("XYZ").unwrap();
    let too_many = DescriptorParams {
        k_smooth: 41,
        ..Default::default()
    };
    assert!(matches!(
        compute_descriptors(&t, &e, &spec, &too_many),
        Err(MapsError::TooFewEigenpairs { .. })
    ));
    let other = shapes::icosphere(1, 1.0);
    assert!(matches!(
        compute_descriptors(&other, &e, &spec, &DescriptorParams::default()),
        Err(MapsError::LengthMismatch { .. })
    ));
}

#[test]
fn lowpass_full_basis_reproduces_xyz() {
    // icosphere(1): 42 vertices, dense path; k = 41 plus the M-orthogonal
    // complement gives a complete M-orthonormal basis.
    let s = shapes::icosphere(1, 1.0);
    let n = s.n_vertices();
    let e = ep(&s, n - 1);
    let mut full = e.vectors.clone();
    let mut seed = 3u64;
    let mut v: Vec<f64> = (0..n).map(|_| lcg(&mut seed) - 0.5).collect();
    for _ in 0..2 {
        for j in 0..n - 1 {
            let phi = &e.vectors[j * n..(j + 1) * n];
            let c: f64 = phi
                .iter()
                .zip(&e.mass)
                .zip(&v)
                .map(|((p, m), x)| p * m * x)
                .sum();
            v.iter_mut().zip(phi).for_each(|(x, p)| *x -= c * p);
        }
    }
    let nn: f64 = v
        .iter()
        .zip(&e.mass)
        .map(|(x, m)| m * x * x)
        .sum::<f64>()
        .sqrt();
    full.extend(v.iter().map(|x| x / nn));
    let x = xyz_lowpass(&s, &full, &e.mass, n).unwrap();
    for i in 0..n {
        for d in 0..3 {
            assert!((x[i + n * d] - s.vertices()[i][d]).abs() < 1e-10, "{i} {d}");
        }
    }
    // normals too
    let nr = nrm_lowpass(&s, &full, &e.mass, n).unwrap();
    let normals = dynmesh_mesh::vertex_normals(&s);
    for i in 0..n {
        for d in 0..3 {
            assert!((nr[i + n * d] - normals[i][d]).abs() < 1e-10);
        }
    }
}

#[test]
fn lowpass_is_smooth() {
    // A noisy torus: the Dirichlet energy −xᵀWx of the low-pass coordinates
    // grows with k_smooth and stays below that of the raw coordinates.
    let t0 = shapes::torus(1.0, 0.4, 32, 16);
    let mut seed = 11u64;
    let noisy: Vec<[f64; 3]> = t0
        .vertices()
        .iter()
        .map(|p| p.map(|c| c + 0.02 * (lcg(&mut seed) - 0.5)))
        .collect();
    let t = t0.with_vertices(noisy).unwrap();
    let n = t.n_vertices();
    let e = ep(&t, 60);
    let (w, _) = laplacian_and_mass(&t);
    let energy = |x: &[f64]| -> f64 {
        (0..3)
            .map(|d| {
                let col = &x[d * n..(d + 1) * n];
                -col.iter()
                    .zip(w.mul_vec(col))
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
            })
            .sum()
    };
    let raw: Vec<f64> = (0..3)
        .flat_map(|d| t.vertices().iter().map(move |p| p[d]))
        .collect();
    let mut last = 0.0;
    for k in [5, 15, 30, 60] {
        let x = xyz_lowpass(&t, &e.vectors, &e.mass, k).unwrap();
        let en = energy(&x);
        assert!(en >= last - 1e-12, "k = {k}: {en} < {last}");
        // Dirichlet energy of the projection = Σ_{j<k} λ_j c_j²
        let mut spectral = 0.0;
        for d in 0..3 {
            for j in 0..k {
                let phi = &e.vectors[j * n..(j + 1) * n];
                let c: f64 = phi
                    .iter()
                    .zip(&e.mass)
                    .zip(&raw[d * n..(d + 1) * n])
                    .map(|((p, m), v)| p * m * v)
                    .sum();
                spectral += e.values[j] * c * c;
            }
        }
        assert!(
            (en - spectral).abs() < 1e-8 * spectral.max(1.0),
            "{en} vs {spectral}"
        );
        last = en;
    }
    let eraw = energy(&raw);
    assert!(last < eraw, "{last} vs raw {eraw}");
    let x5 = xyz_lowpass(&t, &e.vectors, &e.mass, 5).unwrap();
    // measured: E(k=5) ≈ 0.62·E(raw), E(k=60) ≈ 0.998·E(raw)
    assert!(energy(&x5) < 0.7 * eraw);
}

#[test]
fn input_errors() {
    let t = shapes::torus(1.0, 0.4, 12, 8);
    let e = ep(&t, 6);
    assert!(matches!(
        hks(&e.values, &e.vectors, 0),
        Err(MapsError::BadParameter { .. })
    ));
    assert!(matches!(
        hks(&e.values[..1], &e.vectors[..t.n_vertices()], 4),
        Err(MapsError::TooFewEigenpairs { .. })
    ));
    assert!(matches!(
        wks(&e.values, &e.vectors[1..], 4),
        Err(MapsError::LengthMismatch { .. })
    ));
    let mut z = e.values.clone();
    z[1] = 0.0;
    assert!(matches!(
        wks(&z, &e.vectors, 4),
        Err(MapsError::DegenerateSpectrum { .. })
    ));
    assert!(matches!(
        subsample_columns(&e.vectors, t.n_vertices(), 0),
        Err(MapsError::BadParameter { .. })
    ));
    assert!(matches!(
        xyz_lowpass(&t, &e.vectors, &e.mass, 7),
        Err(MapsError::TooFewEigenpairs { .. })
    ));
}

#[test]
fn disconnected_mesh_is_reported() {
    // two spheres: λ₀ = λ₁ = 0, so the default scales are undefined
    let a = shapes::icosphere(1, 1.0);
    let b = shapes::translate(&a, [3.0, 0.0, 0.0]);
    let two = shapes::concat(&[a, b]);
    let e = ep(&two, 8);
    let spec = DescriptorSpec::parse("WKS").unwrap();
    let params = DescriptorParams {
        n_descr: 10,
        k_smooth: 8,
        ..Default::default()
    };
    assert!(matches!(
        compute_descriptors(&two, &e, &spec, &params),
        Err(MapsError::DegenerateSpectrum { .. })
    ));
    // the extrinsic families do not need λ₁
    let xyz = DescriptorSpec::parse("XYZ + NRM").unwrap();
    assert!(compute_descriptors(&two, &e, &xyz, &params).is_ok());
}
