//! Fixtures with known correspondences, shared by the unit tests and the
//! accuracy bench (`core/engine/benches/fmap_accuracy.rs`; feature
//! `fixtures`): camel frames, smooth deformations, permutations, an exactly
//! mirror-symmetric surface. They panic on failure (test code).
#![allow(clippy::unwrap_used, dead_code)]

use dynmesh_mesh::TriMesh;
use std::path::PathBuf;

/// Camel frame `model_{frame}.obj` of scene 1 (read-only).
pub fn camel(frame: usize) -> TriMesh {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!(
        "../../examples/Mesh_models/scene1/model_{frame}.obj"
    ));
    dynmesh_meshio::read_mesh(&p).unwrap()
}

/// A deterministic pseudo-random generator (LCG), values in `[0, 1)`.
pub struct Lcg(pub u64);
impl Lcg {
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
}

/// A random permutation `perm` of `0..n` (Fisher–Yates).
pub fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = Lcg(seed);
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize;
        p.swap(i, j.min(i));
    }
    p
}

/// The mesh whose vertex `j` is vertex `perm[j]` of `mesh` (faces
/// relabelled, face order reversed too).
pub fn permuted(mesh: &TriMesh, perm: &[usize]) -> TriMesh {
    let mut inv = vec![0u32; perm.len()];
    for (j, &i) in perm.iter().enumerate() {
        inv[i] = j as u32;
    }
    let v: Vec<[f64; 3]> = perm.iter().map(|&i| mesh.vertices()[i]).collect();
    let f: Vec<[u32; 3]> = mesh
        .faces()
        .iter()
        .rev()
        .map(|t| [inv[t[0] as usize], inv[t[1] as usize], inv[t[2] as usize]])
        .collect();
    TriMesh::new(v, f).unwrap()
}

/// Bounding-box diagonal.
pub fn diagonal(mesh: &TriMesh) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in mesh.vertices() {
        for t in 0..3 {
            lo[t] = lo[t].min(p[t]);
            hi[t] = hi[t].max(p[t]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
}

/// A smooth non-rigid deformation `x ↦ x + amp·L·sin(...)`, `L` the diagonal.
pub fn deformed(mesh: &TriMesh, amp: f64) -> TriMesh {
    deformed_with_scale(mesh, amp, diagonal(mesh))
}

/// [`deformed`] with the length `l` given, so that another triangulation of
/// the same surface gets the same displacement field.
pub fn deformed_with_scale(mesh: &TriMesh, amp: f64, l: f64) -> TriMesh {
    let v: Vec<[f64; 3]> = mesh
        .vertices()
        .iter()
        .map(|p| {
            let (x, y, z) = (p[0] / l, p[1] / l, p[2] / l);
            [
                p[0] + amp * l * (3.0 * y + 1.0).sin(),
                p[1] + amp * l * (2.0 * z - 0.5).sin(),
                p[2] + amp * l * (2.5 * x + 0.3).sin(),
            ]
        })
        .collect();
    mesh.with_vertices(v).unwrap()
}

/// A non-rigid deformation that keeps the `x ↦ −x` mirror symmetry of
/// [`mirror_symmetric_surface`].
pub fn symmetric_deformation(mesh: &TriMesh) -> TriMesh {
    let v: Vec<[f64; 3]> = mesh
        .vertices()
        .iter()
        .map(|p| {
            [
                p[0] * (1.0 + 0.1 * p[1]),
                p[1] + 0.08 * (1.5 * p[2]).sin(),
                p[2] + 0.05 * p[0] * p[0],
            ]
        })
        .collect();
    mesh.with_vertices(v).unwrap()
}

/// Mean Euclidean error of `p2p_21` against the truth `truth[j]` (both
/// index vertices of `mesh1`), relative to `√area(mesh1)`.
pub fn mean_error(mesh1: &TriMesh, p2p_21: &[u32], truth: &[usize]) -> f64 {
    let v = mesh1.vertices();
    let s: f64 = p2p_21
        .iter()
        .zip(truth)
        .map(|(&i, &t)| {
            let (a, b) = (v[i as usize], v[t]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .sum();
    s / p2p_21.len() as f64 / dynmesh_mesh::operators::area(mesh1).sqrt()
}

/// An exactly mirror-symmetric (under `x ↦ −x`) closed surface with no
/// other symmetry: a deformed icosphere, and its mirror permutation.
pub fn mirror_symmetric_surface(subdivisions: u32) -> (TriMesh, Vec<usize>) {
    let s = dynmesh_mesh::shapes::icosphere(subdivisions, 1.0);
    let v: Vec<[f64; 3]> = s
        .vertices()
        .iter()
        .map(|p| {
            let (x, y, z) = (p[0], p[1], p[2]);
            [
                x * (1.0 + 0.25 * z),
                1.7 * y + 0.35 * z * z + 0.2 * x * x,
                0.8 * z + 0.3 * y * y,
            ]
        })
        .collect();
    let mesh = s.with_vertices(v).unwrap();
    let pts = mesh.vertices();
    let sigma: Vec<usize> = pts
        .iter()
        .map(|p| {
            let m = [-p[0], p[1], p[2]];
            let mut best = (f64::INFINITY, 0);
            for (i, q) in pts.iter().enumerate() {
                let d = (q[0] - m[0]).powi(2) + (q[1] - m[1]).powi(2) + (q[2] - m[2]).powi(2);
                if d < best.0 {
                    best = (d, i);
                }
            }
            assert!(best.0 < 1e-20, "mesh not mirror symmetric");
            best.1
        })
        .collect();
    (mesh, sigma)
}
