//! Operators on the reduced (spectral) basis, `k × k` column-major
//! (`X[a + k·b]`), built from the first `k` eigenvectors `Φ` of a mesh.
//!
//! - [`spectral_coefficients`]: `A = Φᵀ M Ψ` (`k × p`), the coefficients of
//!   `p` vertex functions.
//! - [`descriptor_operators`]: the multiplication operators
//!   `D_m = Φᵀ M diag(ψ_m) Φ` (symmetric), one per descriptor column.
//! - [`orientation_operators`]: the orientation operators of Ren et al.
//!   2018 (pyFM's `compute_orientation_op`): for a descriptor `f` the vertex
//!   operator `g ↦ ⟨n × ∇f, ∇g⟩`, evaluated per face and averaged to the
//!   vertices with the face areas (`(O g)_v = Σ_{f∋v} (A_f/3) ⟨n_f × ∇f, ∇g⟩_f / A_v`),
//!   projected as `Φᵀ M O Φ`.
//!
//! # How the orientation operator is computed
//! On a face with corners `v₀ v₁ v₂` (counter-clockwise about its normal)
//! the barycentric gradients satisfy `⟨n × ∇B_l, ∇B_k⟩ = ±1/(2A)` (`+` for
//! `k = l + 1`), so `(A/3)⟨n × ∇f, ∇B_k⟩ = (f(v_{k−1}) − f(v_{k+1}))/6`: the
//! projected operator is metric-free,
//! `O[a, b] = ⅙ Σ_faces Σ_{w ∈ face} f(w) s_a (φ_b(next(w)) − φ_b(prev(w)))`
//! with `s_a = Σ_{i ∈ face} φ_a(i)`. It is assembled as one GEMM
//! `(k² × n) · (n × p)` over per-vertex `k × k` blocks, in vertex chunks.
//! Degenerate faces (zero normal in [`dynmesh_mesh::operators::face_normals`])
//! are skipped, as their gradient is zero. Each face uses its own winding, so
//! non-manifold and inconsistently oriented meshes need nothing special.
//! The result equals the face-gradient construction of pyFM (checked in the
//! tests against [`dynmesh_mesh::operators::face_gradient`]).
//!
//! # Antisymmetry
//! Per face, `T_ab + T_ba = −Σ_{u→v} (f(v) − f(u))·q_uv(a, b)` over the
//! face's three directed edges, with the symmetric
//! `q_uv(a, b) = 2φ_a(u)φ_b(u) + φ_a(u)φ_b(v) + φ_a(v)φ_b(u) + 2φ_a(v)φ_b(v)`
//! (the discrete integration by parts of `∫φ_a⟨n×∇f, ∇φ_b⟩`). On an edge
//! shared by two consistently oriented faces the two terms cancel, so on a
//! closed oriented manifold `O` is exactly antisymmetric. Only the upper
//! triangle is assembled (half the GEMM), and the lower one is
//! `O[b, a] = S[a, b] − O[a, b]` with `S = O + Oᵀ` summed over the
//! unmatched edges (boundary, non-manifold, inconsistently oriented or next
//! to a degenerate face): exact on every mesh, no special case.

use crate::MapsError;
use dynmesh_mesh::TriMesh;
use dynmesh_mesh::operators::DEGENERATE_EPS;
use dynmesh_spectral::Eigenpairs;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

/// Per-vertex blocks are built and multiplied in chunks of this many
/// vertices (fixed, so that the sum of the chunks does not depend on the
/// number of threads)...
const VERTEX_CHUNK: usize = 512;
/// ... and of at most this many `f64` (16 MiB).
const CHUNK_DOUBLES: usize = 1 << 21;
/// Chunks computed in parallel before their partial sums are added.
const REDUCE_GROUP: usize = 4;

/// A list of `count` square `k × k` operators, each column-major,
/// stored one after the other: operator `m` is `data[m·k²..(m+1)·k²]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedOperators {
    /// Size of each operator.
    pub k: usize,
    /// Number of operators.
    pub count: usize,
    /// `count · k²` entries.
    pub data: Vec<f64>,
}

impl ReducedOperators {
    /// Operator `m` (`k²` entries, column-major). Panics if `m ≥ count`.
    pub fn op(&self, m: usize) -> &[f64] {
        let kk = self.k * self.k;
        &self.data[m * kk..(m + 1) * kk]
    }

    /// Negates every operator (the orientation-*reversing* variant).
    pub fn negate(&mut self) {
        for x in &mut self.data {
            *x = -*x;
        }
    }
}

/// Checks the eigenpairs against `k` and returns the first `k` eigenvectors.
pub(crate) fn basis<'a>(
    ep: &'a Eigenpairs,
    k: usize,
    what: &'static str,
) -> Result<&'a [f64], MapsError> {
    if k == 0 {
        return Err(MapsError::BadParameter {
            name: what,
            value: "0".into(),
            reason: "needs at least one eigenfunction",
        });
    }
    if ep.k < k {
        return Err(MapsError::TooFewEigenpairs {
            what,
            needed: k,
            got: ep.k,
        });
    }
    if ep.vectors.len() != ep.n * ep.k {
        return Err(MapsError::LengthMismatch {
            what: "eigenvectors (n × k)",
            expected: ep.n * ep.k,
            got: ep.vectors.len(),
        });
    }
    if ep.mass.len() != ep.n {
        return Err(MapsError::LengthMismatch {
            what: "mass",
            expected: ep.n,
            got: ep.mass.len(),
        });
    }
    Ok(&ep.vectors[..ep.n * k])
}

/// Number of columns of an `n × p` column-major descriptor matrix.
pub(crate) fn descriptor_columns(
    descr: &[f64],
    n: usize,
    what: &'static str,
) -> Result<usize, MapsError> {
    if n == 0 || (descr.len() / n) * n != descr.len() {
        return Err(MapsError::LengthMismatch {
            what,
            expected: n * (descr.len() / n.max(1)).max(1),
            got: descr.len(),
        });
    }
    if descr.iter().any(|x| !x.is_finite()) {
        return Err(MapsError::NonFinite(what));
    }
    Ok(descr.len() / n)
}

/// `Φ[:, :k]ᵀ M F` (`k × p`, column-major) for `p` vertex functions `F`
/// (`n × p`, column-major), `M = diag(eigenpairs.mass)`.
pub fn spectral_coefficients(ep: &Eigenpairs, k: usize, f: &[f64]) -> Result<Vec<f64>, MapsError> {
    let phi = basis(ep, k, "spectral coefficients")?;
    let n = ep.n;
    let p = descriptor_columns(f, n, "functions (n × p)")?;
    let mut mf = f.to_vec();
    for c in 0..p {
        for (x, m) in mf[c * n..(c + 1) * n].iter_mut().zip(&ep.mass) {
            *x *= m;
        }
    }
    let mut out = vec![0.0; k * p];
    matmul(
        MatMut::from_column_major_slice_mut(&mut out, k, p),
        Accum::Replace,
        MatRef::from_column_major_slice(phi, n, k).transpose(),
        MatRef::from_column_major_slice(&mf, n, p),
        1.0,
        Par::Seq,
    );
    Ok(out)
}

/// `Σ_w G_w ⊗ F[w, :]`: returns `out (r × p) = Σ_chunks G (r × nb) · F[chunk, :]`
/// where `G`'s column `w − v0` (`r` entries) is filled by `fill(w, column)`.
fn assemble_by_vertex<Fill>(n: usize, kk: usize, f: &[f64], p: usize, fill: Fill) -> Vec<f64>
where
    Fill: Fn(usize, &mut [f64], &mut Vec<f64>) + Sync,
{
    use rayon::prelude::*;
    let nb = (CHUNK_DOUBLES / kk.max(1)).clamp(1, VERTEX_CHUNK);
    let chunks: Vec<(usize, usize)> = (0..n).step_by(nb).map(|s| (s, (s + nb).min(n))).collect();
    // Chunks are reduced a few at a time, in chunk order (the same sums
    // whatever the grouping), so that at most `REDUCE_GROUP` partial
    // results are alive.
    let mut out = vec![0.0; kk * p];
    for group in chunks.chunks(REDUCE_GROUP) {
        let partials: Vec<Vec<f64>> = group
            .par_iter()
            .map(|&(s, e)| {
                let m = e - s;
                let mut g = vec![0.0; kk * m];
                let mut scratch = Vec::new();
                for (w, col) in (s..e).zip(g.chunks_exact_mut(kk)) {
                    fill(w, col, &mut scratch);
                }
                // The rows s..e of F (a column-major n × p slice with stride n).
                let fb = MatRef::from_column_major_slice_with_stride(&f[s..], m, p, n);
                let mut part = vec![0.0; kk * p];
                matmul(
                    MatMut::from_column_major_slice_mut(&mut part, kk, p),
                    Accum::Replace,
                    MatRef::from_column_major_slice(&g, kk, m),
                    fb,
                    1.0,
                    Par::Seq,
                );
                part
            })
            .collect();
        for part in partials {
            for (o, x) in out.iter_mut().zip(part) {
                *o += x;
            }
        }
    }
    out
}

/// The multiplication operators `D_m = Φᵀ M diag(ψ_m) Φ` (`k × k`,
/// symmetric) of the `p` columns of `descr` (`n × p` column-major).
pub fn descriptor_operators(
    ep: &Eigenpairs,
    k: usize,
    descr: &[f64],
) -> Result<ReducedOperators, MapsError> {
    let phi = basis(ep, k, "descriptor operators")?;
    let n = ep.n;
    let p = descriptor_columns(descr, n, "descriptors (n × p)")?;
    let mass = &ep.mass;
    // The upper triangle only (a ≤ b, packed column by column), then mirrored.
    let tri = k * (k + 1) / 2;
    let packed = assemble_by_vertex(n, tri, descr, p, |w, col, _| {
        let mw = mass[w];
        let mut t = 0;
        for b in 0..k {
            let pb = mw * phi[w + n * b];
            for a in 0..=b {
                col[t] = phi[w + n * a] * pb;
                t += 1;
            }
        }
    });
    let mut data = vec![0.0; k * k * p];
    for m in 0..p {
        let src = &packed[m * tri..(m + 1) * tri];
        let dst = &mut data[m * k * k..(m + 1) * k * k];
        let mut t = 0;
        for b in 0..k {
            for a in 0..=b {
                dst[a + k * b] = src[t];
                dst[b + k * a] = src[t];
                t += 1;
            }
        }
    }
    Ok(ReducedOperators { k, count: p, data })
}

/// Vertex → incident face corners, CSR: for vertex `w`, the faces `f` and
/// the corner index `c ∈ {0,1,2}` with `faces[f][c] = w`.
fn vertex_corners(n: usize, faces: &[[u32; 3]], keep: &[bool]) -> (Vec<usize>, Vec<(u32, u8)>) {
    let mut ptr = vec![0usize; n + 1];
    for (f, tri) in faces.iter().enumerate() {
        if keep[f] {
            for &v in tri {
                ptr[v as usize + 1] += 1;
            }
        }
    }
    for i in 0..n {
        ptr[i + 1] += ptr[i];
    }
    let mut fill = ptr.clone();
    let mut items = vec![(0u32, 0u8); ptr[n]];
    for (f, tri) in faces.iter().enumerate() {
        if keep[f] {
            for (c, &v) in tri.iter().enumerate() {
                items[fill[v as usize]] = (f as u32, c as u8);
                fill[v as usize] += 1;
            }
        }
    }
    (ptr, items)
}

/// Non-degenerate faces, by the criterion of `dynmesh_mesh::operators`.
fn nondegenerate_faces(mesh: &TriMesh) -> Vec<bool> {
    let v = mesh.vertices();
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    mesh.faces()
        .iter()
        .map(|f| {
            let p = [v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]];
            let e0 = sub(p[2], p[1]);
            let e1 = sub(p[0], p[2]);
            let e2 = sub(p[1], p[0]);
            let n = [
                e2[1] * e1[2] - e2[2] * e1[1],
                e2[2] * e1[0] - e2[0] * e1[2],
                e2[0] * e1[1] - e2[1] * e1[0],
            ];
            let dbl = dot(n, n).sqrt();
            dbl > DEGENERATE_EPS * (dot(e0, e0) + dot(e1, e1) + dot(e2, e2))
        })
        .collect()
}

/// `O + Oᵀ` of every descriptor, packed upper triangle (`k(k+1)/2 × p`),
/// or `None` when every edge is matched (then `O` is antisymmetric). An
/// undirected edge `{u, v}` (`u < v`) used `m` more times as `u → v` than as
/// `v → u` by the kept faces contributes
/// `−sixth·m·(ψ(v) − ψ(u))·q_uv(a, b)` (`sixth = ±1/6`, the sign of the
/// orientation) with
/// `q_uv(a, b) = 2φ_a(u)φ_b(u) + φ_a(u)φ_b(v) + φ_a(v)φ_b(u) + 2φ_a(v)φ_b(v)`.
#[allow(clippy::too_many_arguments)]
fn unmatched_edge_part(
    faces: &[[u32; 3]],
    keep: &[bool],
    rows: &[f64],
    k: usize,
    descr: &[f64],
    n: usize,
    p: usize,
    sixth: f64,
) -> Option<Vec<f64>> {
    let mut directed: Vec<(u32, u32, i32)> = Vec::with_capacity(3 * faces.len());
    for (f, tri) in faces.iter().enumerate() {
        if keep[f] {
            for c in 0..3 {
                let (u, v) = (tri[c], tri[(c + 1) % 3]);
                directed.push(if u < v { (u, v, 1) } else { (v, u, -1) });
            }
        }
    }
    directed.sort_unstable_by_key(|&(u, v, _)| (u, v));
    let mut edges: Vec<(u32, u32, f64)> = Vec::new();
    let mut i = 0;
    while i < directed.len() {
        let (u, v, _) = directed[i];
        let mut m = 0;
        while i < directed.len() && (directed[i].0, directed[i].1) == (u, v) {
            m += directed[i].2;
            i += 1;
        }
        if m != 0 && u != v {
            edges.push((u, v, f64::from(m)));
        }
    }
    if edges.is_empty() {
        return None;
    }
    let tri = k * (k + 1) / 2;
    let ne = edges.len();
    // Q (tri × ne): q_uv packed; W (ne × p): −sixth·m·(ψ(v) − ψ(u)).
    let mut q = vec![0.0; tri * ne];
    let mut w = vec![0.0; ne * p];
    for (e, &(u, v, m)) in edges.iter().enumerate() {
        let (ru, rv) = (
            &rows[u as usize * k..(u as usize + 1) * k],
            &rows[v as usize * k..(v as usize + 1) * k],
        );
        let col = &mut q[e * tri..(e + 1) * tri];
        let mut t = 0;
        for b in 0..k {
            for a in 0..=b {
                col[t] = 2.0 * ru[a] * ru[b] + ru[a] * rv[b] + rv[a] * ru[b] + 2.0 * rv[a] * rv[b];
                t += 1;
            }
        }
        for c in 0..p {
            w[e + ne * c] = -sixth * m * (descr[v as usize + n * c] - descr[u as usize + n * c]);
        }
    }
    let mut out = vec![0.0; tri * p];
    matmul(
        MatMut::from_column_major_slice_mut(&mut out, tri, p),
        Accum::Replace,
        MatRef::from_column_major_slice(&q, tri, ne),
        MatRef::from_column_major_slice(&w, ne, p),
        1.0,
        Par::Seq,
    );
    Some(out)
}

/// The orientation operators `Φᵀ M O_m Φ` (`k × k`) of the `p` columns of
/// `descr` (`n × p` column-major) on `mesh`, with
/// `O_m g = ⟨n × ∇ψ_m, ∇g⟩` averaged to the vertices (module doc). With
/// `reversing`, every operator is negated (pyFM's `reversing=True`, used
/// for the target mesh of an orientation-reversing map).
pub fn orientation_operators(
    mesh: &TriMesh,
    ep: &Eigenpairs,
    k: usize,
    descr: &[f64],
    reversing: bool,
) -> Result<ReducedOperators, MapsError> {
    let phi = basis(ep, k, "orientation operators")?;
    let n = ep.n;
    if mesh.n_vertices() != n {
        return Err(MapsError::LengthMismatch {
            what: "mesh vertices vs eigenpairs rows",
            expected: n,
            got: mesh.n_vertices(),
        });
    }
    let p = descriptor_columns(descr, n, "descriptors (n × p)")?;
    let faces = mesh.faces();
    let keep = nondegenerate_faces(mesh);
    let (ptr, items) = vertex_corners(n, faces, &keep);
    let sixth = if reversing { -1.0 / 6.0 } else { 1.0 / 6.0 };
    // Row-major copy of Φ: the corners of a face are scattered vertices.
    let mut rows = vec![0.0; n * k];
    for a in 0..k {
        for i in 0..n {
            rows[i * k + a] = phi[i + n * a];
        }
    }
    let row = |i: u32| &rows[i as usize * k..(i as usize + 1) * k];
    // The upper triangle `a ≤ b` (packed column by column) ...
    let tri = k * (k + 1) / 2;
    let upper = assemble_by_vertex(n, tri, descr, p, |w, col, scratch| {
        col.fill(0.0);
        scratch.resize(2 * k, 0.0);
        let (s, d) = scratch.split_at_mut(k);
        for &(f, c) in &items[ptr[w]..ptr[w + 1]] {
            let tri = faces[f as usize];
            let c = c as usize;
            let (r0, r1, r2) = (row(tri[0]), row(tri[1]), row(tri[2]));
            let (rn, rp) = (row(tri[(c + 1) % 3]), row(tri[(c + 2) % 3]));
            for a in 0..k {
                s[a] = r0[a] + r1[a] + r2[a];
                d[a] = sixth * (rn[a] - rp[a]);
            }
            let mut t = 0;
            for (b, &db) in d.iter().enumerate() {
                for (x, &sa) in col[t..t + b + 1].iter_mut().zip(&s[..=b]) {
                    *x += sa * db;
                }
                t += b + 1;
            }
        }
    });
    // ... and the symmetric part `O + Oᵀ`, which lives on the unmatched
    // edges only (module doc, "Antisymmetry").
    let sym = unmatched_edge_part(faces, &keep, &rows, k, descr, n, p, sixth);
    let mut data = vec![0.0; k * k * p];
    for m in 0..p {
        let up = &upper[m * tri..(m + 1) * tri];
        let sy = sym.as_ref().map(|x| &x[m * tri..(m + 1) * tri]);
        let dst = &mut data[m * k * k..(m + 1) * k * k];
        let mut t = 0;
        for b in 0..k {
            for a in 0..=b {
                dst[a + k * b] = up[t];
                if a != b {
                    dst[b + k * a] = sy.map_or(0.0, |x| x[t]) - up[t];
                }
                t += 1;
            }
        }
    }
    Ok(ReducedOperators { k, count: p, data })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::operators::{face_areas, face_gradient, face_normals, vertex_areas};
    use dynmesh_spectral::{EigenOptions, eigenpairs};

    fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    /// pyFM's construction, literally: per-face rotated gradient, face-area
    /// average to vertices, then `Φᵀ M O Φ`.
    fn orientation_reference(mesh: &TriMesh, ep: &Eigenpairs, k: usize, f: &[f64]) -> Vec<f64> {
        let n = ep.n;
        let gf = face_gradient(mesh, f).unwrap();
        let nf = face_normals(mesh);
        let fa = face_areas(mesh);
        let va = vertex_areas(mesh);
        let mut out = vec![0.0; k * k];
        for b in 0..k {
            let gb = face_gradient(mesh, &ep.vectors[n * b..n * (b + 1)]).unwrap();
            let mut og = vec![0.0; n];
            for (fi, tri) in mesh.faces().iter().enumerate() {
                let r = cross(nf[fi], gf[fi]);
                let val = r[0] * gb[fi][0] + r[1] * gb[fi][1] + r[2] * gb[fi][2];
                for &v in tri {
                    og[v as usize] += fa[fi] / 3.0 * val;
                }
            }
            for a in 0..k {
                out[a + k * b] = (0..n)
                    .map(|i| ep.vectors[i + n * a] * ep.mass[i] * og[i] / va[i])
                    .sum::<f64>();
            }
        }
        out
    }

    #[test]
    fn orientation_operator_matches_face_gradient_construction() {
        let mesh = dynmesh_mesh::shapes::torus(1.0, 0.4, 16, 10);
        let ep = eigenpairs(&mesh, 12, &EigenOptions::default()).unwrap();
        let n = ep.n;
        let f: Vec<f64> = mesh
            .vertices()
            .iter()
            .map(|p| p[0] + 0.3 * p[1] * p[2] + p[2].sin())
            .collect();
        let g: Vec<f64> = mesh
            .vertices()
            .iter()
            .map(|p| (2.0 * p[1]).cos() - p[0] * p[2])
            .collect();
        let mut descr = f.clone();
        descr.extend_from_slice(&g);
        let k = 8;
        let ops = orientation_operators(&mesh, &ep, k, &descr, false).unwrap();
        assert_eq!(ops.count, 2);
        for (m, field) in [&f, &g].into_iter().enumerate() {
            let reference = orientation_reference(&mesh, &ep, k, field);
            let scale = reference.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            assert!(scale > 1e-3);
            for (x, y) in ops.op(m).iter().zip(&reference) {
                assert!((x - y).abs() <= 1e-10 * scale, "{x} vs {y}");
            }
        }
        let rev = orientation_operators(&mesh, &ep, k, &descr, true).unwrap();
        for (x, y) in rev.data.iter().zip(&ops.data) {
            assert_eq!(*x, -*y);
        }
        assert_eq!(n, mesh.n_vertices());
    }

    /// Whether some edge is not used exactly once in each direction.
    fn has_unmatched_edges(mesh: &TriMesh) -> bool {
        let keep = nondegenerate_faces(mesh);
        let n = mesh.n_vertices();
        let rows = vec![0.0; n];
        let descr = vec![0.0; n];
        unmatched_edge_part(mesh.faces(), &keep, &rows, 1, &descr, n, 1, 1.0).is_some()
    }

    #[test]
    fn orientation_operator_is_exact_on_open_flipped_and_non_manifold_meshes() {
        // An icosphere with a hole, one face flipped and a fin (a third face
        // on one edge): every kind of unmatched edge.
        let s = dynmesh_mesh::shapes::icosphere(2, 1.0);
        let mut v = s.vertices().to_vec();
        let mut f: Vec<[u32; 3]> = s.faces()[3..].to_vec();
        f[10] = [f[10][0], f[10][2], f[10][1]];
        let e = f[40];
        let a = v[e[0] as usize];
        let b = v[e[1] as usize];
        v.push([(a[0] + b[0]) * 0.7, (a[1] + b[1]) * 0.7, (a[2] + b[2]) * 0.7]);
        f.push([e[0], e[1], (v.len() - 1) as u32]);
        let mesh = TriMesh::new(v, f).unwrap();
        let camel = crate::fixtures::camel(0);
        let closed = dynmesh_mesh::shapes::torus(1.0, 0.4, 16, 10);
        assert!(!has_unmatched_edges(&closed));
        for (name, mesh) in [("modified icosphere", &mesh), ("camel frame 0", &camel)] {
            let ep = eigenpairs(mesh, 10, &EigenOptions::default()).unwrap();
            let field: Vec<f64> = mesh
                .vertices()
                .iter()
                .map(|p| 3.0 * p[0] + p[1] * p[2] + (4.0 * p[2]).sin())
                .collect();
            let k = 8;
            let ops = orientation_operators(mesh, &ep, k, &field, false).unwrap();
            let reference = orientation_reference(mesh, &ep, k, &field);
            let scale = reference.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            assert!(scale > 1e-3, "{name}");
            for (x, y) in ops.op(0).iter().zip(&reference) {
                assert!((x - y).abs() <= 1e-10 * scale, "{name}: {x} vs {y}");
            }
        }
        assert!(has_unmatched_edges(&mesh));
    }

    #[test]
    fn descriptor_operator_matches_definition() {
        let mesh = dynmesh_mesh::shapes::icosphere(2, 1.0);
        let ep = eigenpairs(&mesh, 10, &EigenOptions::default()).unwrap();
        let n = ep.n;
        let f: Vec<f64> = mesh.vertices().iter().map(|p| p[0] * p[0] + p[1]).collect();
        let k = 7;
        let d = descriptor_operators(&ep, k, &f).unwrap();
        for a in 0..k {
            for b in 0..k {
                let want: f64 = (0..n)
                    .map(|i| ep.vectors[i + n * a] * ep.mass[i] * f[i] * ep.vectors[i + n * b])
                    .sum();
                assert!((d.op(0)[a + k * b] - want).abs() < 1e-12);
            }
        }
        // The constant function 1 gives the identity (Φᵀ M Φ = I).
        let one = vec![1.0; n];
        let id = descriptor_operators(&ep, k, &one).unwrap();
        for a in 0..k {
            for b in 0..k {
                let want = if a == b { 1.0 } else { 0.0 };
                assert!((id.op(0)[a + k * b] - want).abs() < 1e-9);
            }
        }
        let coef = spectral_coefficients(&ep, k, &f).unwrap();
        for (a, &got) in coef.iter().enumerate() {
            let want: f64 = (0..n)
                .map(|i| ep.vectors[i + n * a] * ep.mass[i] * f[i])
                .sum();
            assert!((got - want).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        let mesh = dynmesh_mesh::shapes::icosphere(1, 1.0);
        let ep = eigenpairs(&mesh, 6, &EigenOptions::default()).unwrap();
        assert!(descriptor_operators(&ep, 7, &vec![1.0; ep.n]).is_err());
        assert!(descriptor_operators(&ep, 0, &vec![1.0; ep.n]).is_err());
        assert!(descriptor_operators(&ep, 3, &vec![1.0; ep.n + 1]).is_err());
        assert!(descriptor_operators(&ep, 3, &vec![f64::NAN; ep.n]).is_err());
        let other = dynmesh_mesh::shapes::icosphere(2, 1.0);
        assert!(orientation_operators(&other, &ep, 3, &vec![1.0; ep.n], false).is_err());
    }
}
