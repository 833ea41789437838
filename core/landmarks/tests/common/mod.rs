//! Shared test helpers.
#![allow(clippy::unwrap_used, dead_code)]

use std::path::Path;

use dynmesh_mesh::TriMesh;

pub const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/Mesh_models/scene1"
);

pub fn camel(frame: usize) -> TriMesh {
    dynmesh_meshio::read_mesh(&Path::new(SCENE).join(format!("model_{frame}.obj"))).unwrap()
}

/// A deterministic permutation of `0..n` (LCG + Fisher–Yates).
pub fn permutation(n: usize, seed: u64) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    let mut s = seed;
    for i in (1..n).rev() {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let j = ((s >> 33) % (i as u64 + 1)) as usize;
        p.swap(i, j);
    }
    p
}

/// The mesh with its vertices renumbered: old vertex `v` becomes `perm[v]`.
pub fn shuffled(mesh: &TriMesh, perm: &[u32]) -> TriMesh {
    let mut v = vec![[0.0; 3]; mesh.n_vertices()];
    for (old, p) in mesh.vertices().iter().enumerate() {
        v[perm[old] as usize] = *p;
    }
    let f = mesh
        .faces()
        .iter()
        .map(|t| {
            [
                perm[t[0] as usize],
                perm[t[1] as usize],
                perm[t[2] as usize],
            ]
        })
        .collect();
    TriMesh::new(v, f).unwrap()
}

pub fn mean_edge_length(mesh: &TriMesh) -> f64 {
    let p = mesh.vertices();
    let (mut s, mut c) = (0.0, 0usize);
    for t in mesh.faces() {
        for k in 0..3 {
            let (a, b) = (p[t[k] as usize], p[t[(k + 1) % 3] as usize]);
            s += ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            c += 1;
        }
    }
    s / c as f64
}

pub fn diagonal(mesh: &TriMesh) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in mesh.vertices() {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
}

/// Heat kernel signatures at `n_scales` log-spaced times, `n × n_scales`
/// column-major.
pub fn hks(eig: &dynmesh_spectral::Eigenpairs, n_scales: usize) -> Vec<f64> {
    let n = eig.n;
    let (l1, lk) = (eig.values[1].max(1e-12), eig.values[eig.k - 1]);
    let (t0, t1) = (
        4.0 * std::f64::consts::LN_10 / lk,
        4.0 * std::f64::consts::LN_10 / l1,
    );
    let mut out = vec![0.0; n * n_scales];
    for s in 0..n_scales {
        let t = t0 * (t1 / t0).powf(s as f64 / (n_scales.max(2) - 1) as f64);
        for k in 0..eig.k {
            let w = (-t * eig.values[k]).exp();
            let phi = &eig.vectors[k * n..(k + 1) * n];
            for i in 0..n {
                out[i + n * s] += w * phi[i] * phi[i];
            }
        }
    }
    out
}
