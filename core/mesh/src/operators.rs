//! Discrete differential operators on a [`TriMesh`], libigl style: free
//! functions over the mesh as stored.
//!
//! Shapes: per-vertex results have `n_vertices` entries, per-face results
//! `n_faces` entries (repeated faces included). Units: lengths are the file's
//! units `u`; areas `u²`, volumes `u³`, curvatures `u⁻¹` (mean) and `u⁻²`
//! (Gaussian).
//!
//! Degenerate input never produces NaN or infinity:
//! - a face is *degenerate* when twice its area is at most
//!   [`DEGENERATE_EPS`] times the sum of its squared edge lengths (zero area,
//!   coincident or collinear corners); it has a zero normal, zero gradient,
//!   contributes nothing to the cotangent stiffness and zero to the masses;
//! - the cotangents of the other faces are clamped to `±`[`COT_MAX`]
//!   (an angle of about 1 µrad, or within 1 µrad of π);
//! - vertices with zero area (unreferenced, or only in degenerate faces) get
//!   zero curvature.

use crate::edges::{EdgeIndex, NO_EDGE};
use crate::sparse::CsrMatrix;
use crate::trimesh::TriMesh;
use crate::vec3::{add, cross, dot, norm, scale, sub};
use std::f64::consts::PI;

/// Relative threshold below which a face counts as degenerate:
/// `2·area ≤ DEGENERATE_EPS · (|e0|² + |e1|² + |e2|²)`.
pub const DEGENERATE_EPS: f64 = 1e-12;
/// Bound on the magnitude of every cotangent used by [`cotan_laplacian`].
pub const COT_MAX: f64 = 1e6;

/// Errors of operators that take a per-vertex field.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum OperatorError {
    /// The field does not have one value per vertex.
    #[error("the field has {got} values but the mesh has {expected} vertices")]
    FieldLength { expected: usize, got: usize },
}

#[inline]
fn corners(v: &[[f64; 3]], f: &[u32; 3]) -> [[f64; 3]; 3] {
    [v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]]
}

/// Per-face geometry used by several operators: the un-normalised normal
/// `(p1 − p0) × (p2 − p0)` (length = 2·area), and the dot products at each
/// corner (`dots[k]` = (p_{k+1} − p_k)·(p_{k+2} − p_k)).
#[inline]
fn face_frame(p: &[[f64; 3]; 3]) -> ([f64; 3], f64, [f64; 3], bool) {
    let e0 = sub(p[2], p[1]);
    let e1 = sub(p[0], p[2]);
    let e2 = sub(p[1], p[0]);
    let n = cross(e2, scale(e1, -1.0));
    let dbl = norm(n);
    let dots = [-dot(e2, e1), -dot(e0, e2), -dot(e1, e0)];
    let degenerate = dbl <= DEGENERATE_EPS * (dot(e0, e0) + dot(e1, e1) + dot(e2, e2));
    (n, dbl, dots, degenerate)
}

/// Area of every face, `n_faces` entries, `u²`, always ≥ 0.
pub fn face_areas(mesh: &TriMesh) -> Vec<f64> {
    let v = mesh.vertices();
    mesh.faces()
        .iter()
        .map(|f| {
            let p = corners(v, f);
            0.5 * norm(cross(sub(p[1], p[0]), sub(p[2], p[0])))
        })
        .collect()
}

/// Total surface area `Σ face_areas`, `u²` (repeated faces count each time).
pub fn area(mesh: &TriMesh) -> f64 {
    face_areas(mesh).iter().sum()
}

/// Unit normal of every face from its winding, `(p1 − p0) × (p2 − p0)`
/// normalised (outward for counter-clockwise faces). Degenerate faces get
/// the zero vector.
pub fn face_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let v = mesh.vertices();
    mesh.faces()
        .iter()
        .map(|f| {
            let (n, dbl, _, degenerate) = face_frame(&corners(v, f));
            if degenerate { [0.0; 3] } else { scale(n, 1.0 / dbl) }
        })
        .collect()
}

/// Unit vertex normals: the area-weighted sum of the incident face normals,
/// normalised. Vertices with no (non-degenerate) incident face, or whose sum
/// vanishes, get the zero vector.
pub fn vertex_normals(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let v = mesh.vertices();
    let mut acc = vec![[0.0; 3]; v.len()];
    for f in mesh.faces() {
        let (n, _, _, degenerate) = face_frame(&corners(v, f));
        if degenerate {
            continue;
        }
        for &i in f {
            acc[i as usize] = add(acc[i as usize], n);
        }
    }
    for a in acc.iter_mut() {
        let l = norm(*a);
        *a = if l > 0.0 { scale(*a, 1.0 / l) } else { [0.0; 3] };
    }
    acc
}

/// Barycentric lumped vertex areas `A_i = Σ_{f ∋ i} area_f / 3`, `n_vertices`
/// entries, `u²`. Repeated faces count each time; unreferenced vertices get 0.
/// `Σ A_i` equals the total area.
pub fn vertex_areas(mesh: &TriMesh) -> Vec<f64> {
    let v = mesh.vertices();
    let mut a = vec![0.0; v.len()];
    for f in mesh.faces() {
        let p = corners(v, f);
        let third = norm(cross(sub(p[1], p[0]), sub(p[2], p[0]))) / 6.0;
        for &i in f {
            a[i as usize] += third;
        }
    }
    a
}

/// The lumped mass matrix `M = diag(vertex_areas)`, `n_vertices × n_vertices`.
pub fn mass_matrix(mesh: &TriMesh) -> CsrMatrix {
    CsrMatrix::from_diagonal(&vertex_areas(mesh))
}

/// Sparsity pattern of the cotangent stiffness of a fixed connectivity, so
/// that a time sequence with constant faces assembles each frame with one
/// pass over the faces ([`CotanAssembly::stiffness`]).
#[derive(Debug, Clone)]
pub struct CotanAssembly {
    n_vertices: usize,
    faces: Vec<[u32; 3]>,
    row_ptr: Vec<usize>,
    col_idx: Vec<u32>,
    diag_pos: Vec<u32>,
    /// For every half-edge `3f + k`: CSR positions of `(i, j)` and `(j, i)`
    /// for its edge, `[u32::MAX; 2]` for a degenerate half-edge `a → a`.
    he_pos: Vec<[u32; 2]>,
}

impl CotanAssembly {
    /// Builds the pattern: the diagonal plus both `(i, j)` and `(j, i)` for
    /// every unique edge; columns sorted in every row.
    pub fn new(mesh: &TriMesh) -> Self {
        let n = mesh.n_vertices();
        let faces = mesh.faces();
        let ei = EdgeIndex::new(n, faces);
        let mut row_ptr = vec![0usize; n + 1];
        for r in 0..n {
            row_ptr[r + 1] = 1;
        }
        for &[a, b] in &ei.edges {
            row_ptr[a as usize + 1] += 1;
            row_ptr[b as usize + 1] += 1;
        }
        for r in 0..n {
            row_ptr[r + 1] += row_ptr[r];
        }
        let nnz = row_ptr[n];
        let mut col_idx = vec![0u32; nnz];
        let mut pos: Vec<usize> = row_ptr[..n].to_vec();
        let mut diag_pos = vec![0u32; n];
        let mut edge_pos = vec![[0u32; 2]; ei.edges.len()];
        let mut e = 0usize;
        // Edges are sorted by (i, j): every entry (r, c < r) of row r comes
        // from an edge (c, r) of an earlier bucket, so writing the diagonal
        // when bucket r starts keeps each row sorted.
        for r in 0..n {
            diag_pos[r] = pos[r] as u32;
            col_idx[pos[r]] = r as u32;
            pos[r] += 1;
            while e < ei.edges.len() && ei.edges[e][0] as usize == r {
                let j = ei.edges[e][1] as usize;
                col_idx[pos[r]] = j as u32;
                col_idx[pos[j]] = r as u32;
                edge_pos[e] = [pos[r] as u32, pos[j] as u32];
                pos[r] += 1;
                pos[j] += 1;
                e += 1;
            }
        }
        let he_pos = ei
            .halfedge_edge
            .iter()
            .map(|&e| if e == NO_EDGE { [u32::MAX; 2] } else { edge_pos[e as usize] })
            .collect();
        Self { n_vertices: n, faces: faces.to_vec(), row_ptr, col_idx, diag_pos, he_pos }
    }

    /// Number of stored entries of the pattern.
    pub fn nnz(&self) -> usize {
        self.col_idx.len()
    }

    /// Assembles the cotangent stiffness `W` (see [`cotan_laplacian`]) for
    /// positions `vertices` (`n_vertices` entries; a different count gives
    /// `None`).
    pub fn stiffness(&self, vertices: &[[f64; 3]]) -> Option<CsrMatrix> {
        if vertices.len() != self.n_vertices {
            return None;
        }
        let mut values = vec![0.0; self.col_idx.len()];
        for (fi, f) in self.faces.iter().enumerate() {
            let p = corners(vertices, f);
            let (_, dbl, dots, degenerate) = face_frame(&p);
            if degenerate {
                continue;
            }
            let inv = 1.0 / dbl;
            for k in 0..3 {
                // Corner k is opposite half-edge 3f + (k+1) % 3.
                let w = 0.5 * (dots[k] * inv).clamp(-COT_MAX, COT_MAX);
                let h = 3 * fi + (k + 1) % 3;
                let [pu, pl] = self.he_pos[h];
                if pu == u32::MAX {
                    continue;
                }
                values[pu as usize] += w;
                values[pl as usize] += w;
                let a = f[(k + 1) % 3] as usize;
                let b = f[(k + 2) % 3] as usize;
                values[self.diag_pos[a] as usize] -= w;
                values[self.diag_pos[b] as usize] -= w;
            }
        }
        Some(CsrMatrix::from_parts_unchecked(
            self.n_vertices,
            self.n_vertices,
            self.row_ptr.clone(),
            self.col_idx.clone(),
            values,
        ))
    }
}

/// Cotangent stiffness matrix `W`, `n_vertices × n_vertices`, symmetric and
/// negative semi-definite, units `u⁰` (dimensionless):
///
/// `W_ij = Σ_{faces ∋ edge ij} cot(angle opposite ij) / 2` for `i ≠ j`
/// (the usual `(cot α + cot β)/2` on a manifold edge, one term on a boundary
/// edge, every incident face summed on a non-manifold edge), and
/// `W_ii = −Σ_{j≠i} W_ij`, so `W·1 = 0` and `−xᵀWx = ∫|∇x|²`.
///
/// Degenerate faces contribute nothing and cotangents are clamped to
/// `±`[`COT_MAX`] (see the module doc). The pattern holds the diagonal and
/// both directions of every edge, even where the sum of the weights is 0.
pub fn cotan_laplacian(mesh: &TriMesh) -> CsrMatrix {
    assemble(mesh, None)
}

/// The cotangent stiffness `W` ([`cotan_laplacian`]) and the barycentric
/// vertex areas ([`vertex_areas`], the diagonal of the lumped mass `M`) in one
/// pass over the faces.
pub fn laplacian_and_mass(mesh: &TriMesh) -> (CsrMatrix, Vec<f64>) {
    let mut areas = vec![0.0; mesh.n_vertices()];
    let w = assemble(mesh, Some(&mut areas));
    (w, areas)
}

/// One-shot assembly: half-edge weights from the faces, half-edges sorted by
/// `(smaller vertex, larger vertex)` with two stable counting sorts (by the
/// larger, then by the smaller vertex: linear time, no comparisons), merged
/// into the upper triangle, then mirrored into a full CSR with sorted rows.
fn assemble(mesh: &TriMesh, mut areas: Option<&mut [f64]>) -> CsrMatrix {
    let n = mesh.n_vertices();
    let v = mesh.vertices();
    let faces = mesh.faces();

    // Bucket sizes by smaller (lo) and larger (hi) vertex.
    let mut start_lo = vec![0u32; n + 1];
    let mut start_hi = vec![0u32; n + 1];
    for f in faces {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            if a != b {
                start_lo[a.min(b) as usize + 1] += 1;
                start_hi[a.max(b) as usize + 1] += 1;
            }
        }
    }
    for i in 0..n {
        start_lo[i + 1] += start_lo[i];
        start_hi[i + 1] += start_hi[i];
    }
    let total = start_lo[n] as usize;

    // Weight of half-edge k of a face (from corner k to corner k+1): half the
    // cotangent of the angle at corner k+2. Scattered by hi.
    let mut by_hi: Vec<(u64, f64)> = vec![(0, 0.0); total];
    {
        let mut pos = start_hi;
        for f in faces {
            let p = corners(v, f);
            let (_, dbl, dots, degenerate) = face_frame(&p);
            if let Some(a) = areas.as_deref_mut() {
                let third = dbl / 6.0;
                a[f[0] as usize] += third;
                a[f[1] as usize] += third;
                a[f[2] as usize] += third;
            }
            let hw = if degenerate {
                [0.0; 3]
            } else {
                let inv = 1.0 / dbl;
                [
                    0.5 * (dots[2] * inv).clamp(-COT_MAX, COT_MAX),
                    0.5 * (dots[0] * inv).clamp(-COT_MAX, COT_MAX),
                    0.5 * (dots[1] * inv).clamp(-COT_MAX, COT_MAX),
                ]
            };
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                if a != b {
                    let (lo, hi) = (a.min(b), a.max(b));
                    let slot = &mut pos[hi as usize];
                    by_hi[*slot as usize] = ((u64::from(lo) << 32) | u64::from(hi), hw[k]);
                    *slot += 1;
                }
            }
        }
    }
    // Stable scatter by lo: sorted by (lo, hi).
    let mut sorted: Vec<(u32, f64)> = vec![(0, 0.0); total];
    {
        let mut pos: Vec<u32> = start_lo[..n].to_vec();
        for &(key, w) in &by_hi {
            let lo = (key >> 32) as usize;
            sorted[pos[lo] as usize] = (key as u32, w);
            pos[lo] += 1;
        }
    }
    drop(by_hi);

    // Upper triangle: unique (lo, hi) per bucket with summed weights.
    let mut up_ptr = vec![0u32; n + 1];
    let mut up_col: Vec<u32> = Vec::with_capacity(total / 2 + 8);
    let mut up_w: Vec<f64> = Vec::with_capacity(total / 2 + 8);
    let mut lower_count = vec![0u32; n];
    for lo in 0..n {
        let mut prev = u32::MAX;
        for &(hi, w) in &sorted[start_lo[lo] as usize..start_lo[lo + 1] as usize] {
            if hi != prev {
                up_col.push(hi);
                up_w.push(w);
                lower_count[hi as usize] += 1;
                prev = hi;
            } else if let Some(last) = up_w.last_mut() {
                *last += w;
            }
        }
        up_ptr[lo + 1] = up_col.len() as u32;
    }
    drop(sorted);

    // Full symmetric CSR. Row r = [(r, c < r) mirrored from earlier buckets,
    // in increasing c] + diagonal + [(r, c > r) from bucket r].
    let mut row_ptr = vec![0usize; n + 1];
    for r in 0..n {
        row_ptr[r + 1] = row_ptr[r] + lower_count[r] as usize + 1 + (up_ptr[r + 1] - up_ptr[r]) as usize;
    }
    let nnz = row_ptr[n];
    let mut col_idx = vec![0u32; nnz];
    let mut values = vec![0.0f64; nnz];
    let mut pos: Vec<usize> = row_ptr[..n].to_vec();
    let mut diag = vec![0.0f64; n];
    for r in 0..n {
        let d = pos[r];
        col_idx[d] = r as u32;
        pos[r] += 1;
        let mut pr = pos[r];
        let mut dr = diag[r];
        for k in up_ptr[r] as usize..up_ptr[r + 1] as usize {
            let j = up_col[k] as usize;
            let w = up_w[k];
            col_idx[pr] = j as u32;
            values[pr] = w;
            pr += 1;
            let pj = pos[j];
            col_idx[pj] = r as u32;
            values[pj] = w;
            pos[j] = pj + 1;
            dr += w;
            diag[j] += w;
        }
        pos[r] = pr;
        values[d] = -dr;
    }
    CsrMatrix::from_parts_unchecked(n, n, row_ptr, col_idx, values)
}

/// Interior angles of every face corner, `n_faces` rows, radians in `[0, π]`
/// (`angles[f][k]` at `faces[f][k]`). Degenerate corners (a zero-length edge)
/// get 0.
pub fn corner_angles(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let v = mesh.vertices();
    mesh.faces()
        .iter()
        .map(|f| {
            let (_, dbl, dots, _) = face_frame(&corners(v, f));
            [dbl.atan2(dots[0]), dbl.atan2(dots[1]), dbl.atan2(dots[2])]
        })
        .collect()
}

/// Angle defect `2π − Σ θ` of every vertex, radians (`n_vertices` entries).
///
/// `2π` is used for every referenced vertex, boundary vertices included (the
/// spec's formula; on a boundary the geodesic-curvature term `π` is *not*
/// subtracted). Unreferenced vertices get 0. On a closed mesh
/// `Σ defect = 2π χ` (Gauss–Bonnet).
pub fn angle_defect(mesh: &TriMesh) -> Vec<f64> {
    let n = mesh.n_vertices();
    let mut sum = vec![0.0; n];
    let mut referenced = vec![false; n];
    for (f, ang) in mesh.faces().iter().zip(corner_angles(mesh)) {
        for k in 0..3 {
            sum[f[k] as usize] += ang[k];
            referenced[f[k] as usize] = true;
        }
    }
    sum.iter().zip(&referenced).map(|(&s, &r)| if r { 2.0 * PI - s } else { 0.0 }).collect()
}

/// Discrete Gaussian curvature `K_i = (2π − Σ θ) / A_i`, `u⁻²`, with `A_i` the
/// barycentric vertex area. Vertices with `A_i = 0` get 0.
pub fn gaussian_curvature(mesh: &TriMesh) -> Vec<f64> {
    let a = vertex_areas(mesh);
    angle_defect(mesh).iter().zip(&a).map(|(&d, &ai)| if ai > 0.0 { d / ai } else { 0.0 }).collect()
}

/// Mean-curvature normal `H_i n_i = −(M⁻¹ W X)_i / 2`, `u⁻¹`, one 3-vector
/// per vertex. On a sphere with outward faces it points outwards with length
/// `1/R` (`W X` itself points inwards, W being negative semi-definite).
/// Vertices with `A_i = 0` get the zero vector.
pub fn mean_curvature_normal(mesh: &TriMesh) -> Vec<[f64; 3]> {
    let a = vertex_areas(mesh);
    let wx = cotan_laplacian(mesh).mul_vec3(mesh.vertices());
    wx.iter().zip(&a).map(|(&l, &ai)| if ai > 0.0 { scale(l, -0.5 / ai) } else { [0.0; 3] }).collect()
}

/// Discrete mean curvature `H_i = −((M⁻¹ W X)_i · n_i) / 2`, `u⁻¹`, with `n_i`
/// the area-weighted unit vertex normal ([`vertex_normals`]). The sign makes a
/// sphere with outward faces `+1/R` (the spec's `H = (Wx)·n / 2A` with the
/// sign fixed by that convention; W here is negative semi-definite). Convex
/// regions are positive, saddles/concave regions negative. Vertices with
/// `A_i = 0` get 0.
pub fn mean_curvature(mesh: &TriMesh) -> Vec<f64> {
    let hn = mean_curvature_normal(mesh);
    let n = vertex_normals(mesh);
    hn.iter().zip(&n).map(|(&h, &ni)| dot(h, ni)).collect()
}

/// Gradient of a piecewise-linear vertex field on every face, `n_faces`
/// 3-vectors, units `[field]/u`, tangent to the face. Degenerate faces get
/// the zero vector. `field` must have `n_vertices` entries.
pub fn face_gradient(mesh: &TriMesh, field: &[f64]) -> Result<Vec<[f64; 3]>, OperatorError> {
    let v = mesh.vertices();
    if field.len() != v.len() {
        return Err(OperatorError::FieldLength { expected: v.len(), got: field.len() });
    }
    Ok(mesh
        .faces()
        .iter()
        .map(|f| {
            let p = corners(v, f);
            let (n, dbl, _, degenerate) = face_frame(&p);
            if degenerate {
                return [0.0; 3];
            }
            // ∇φ_k = N × e_k / |N|², e_k the edge opposite corner k, counter-clockwise.
            let mut g = [0.0; 3];
            for k in 0..3 {
                let e = sub(p[(k + 2) % 3], p[(k + 1) % 3]);
                g = add(g, scale(cross(n, e), field[f[k] as usize]));
            }
            scale(g, 1.0 / (dbl * dbl))
        })
        .collect())
}

/// Vertex gradient: the area-weighted average of [`face_gradient`] over the
/// incident faces (`n_vertices` 3-vectors; zero where the incident area is 0).
pub fn vertex_gradient(mesh: &TriMesh, field: &[f64]) -> Result<Vec<[f64; 3]>, OperatorError> {
    let fg = face_gradient(mesh, field)?;
    let fa = face_areas(mesh);
    let n = mesh.n_vertices();
    let mut acc = vec![[0.0; 3]; n];
    let mut w = vec![0.0; n];
    for ((f, g), &a) in mesh.faces().iter().zip(&fg).zip(&fa) {
        for &i in f {
            acc[i as usize] = add(acc[i as usize], scale(*g, a));
            w[i as usize] += a;
        }
    }
    Ok(acc.iter().zip(&w).map(|(&g, &wi)| if wi > 0.0 { scale(g, 1.0 / wi) } else { [0.0; 3] }).collect())
}

/// Triangle quality `2 r / R` (inradius over circumradius, doubled) of every
/// face, in `[0, 1]`: 1 for an equilateral triangle, 0 for a degenerate one.
/// Computed as `(b+c−a)(c+a−b)(a+b−c) / (a b c)` from the edge lengths.
pub fn face_quality(mesh: &TriMesh) -> Vec<f64> {
    let v = mesh.vertices();
    mesh.faces()
        .iter()
        .map(|f| {
            let p = corners(v, f);
            let a = norm(sub(p[2], p[1]));
            let b = norm(sub(p[0], p[2]));
            let c = norm(sub(p[1], p[0]));
            let abc = a * b * c;
            if abc <= 0.0 {
                return 0.0;
            }
            ((b + c - a) * (c + a - b) * (a + b - c) / abc).clamp(0.0, 1.0)
        })
        .collect()
}

/// Signed enclosed volume by the divergence theorem,
/// `Σ_f p0 · (p1 × p2) / 6` over the faces as stored, `u³`. Positive for a
/// closed mesh with outward (counter-clockwise) faces; for an open or
/// non-manifold mesh it is the value of the same sum (an approximation).
/// The sum is taken relative to the first vertex, which leaves the value of
/// a closed mesh unchanged and reduces cancellation far from the origin.
pub fn signed_volume(mesh: &TriMesh) -> f64 {
    let v = mesh.vertices();
    let o = v[0];
    mesh.faces()
        .iter()
        .map(|f| {
            let p = corners(v, f);
            dot(sub(p[0], o), cross(sub(p[1], o), sub(p[2], o)))
        })
        .sum::<f64>()
        / 6.0
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::shapes;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
    }

    fn jittered_sphere() -> TriMesh {
        let m = shapes::icosphere(2, 1.3);
        let mut s = 7u64;
        let v = m.vertices().iter().map(|p| [p[0] + 0.02 * lcg(&mut s), p[1] + 0.02 * lcg(&mut s), p[2]]).collect();
        m.with_vertices(v).unwrap()
    }

    #[test]
    fn laplacian_is_symmetric_nsd_with_zero_rows() {
        for m in [jittered_sphere(), shapes::torus(2.0, 0.7, 16, 9), shapes::open_cylinder(1.0, 1.0, 12, 4)] {
            let w = cotan_laplacian(&m);
            assert!(w.is_symmetric(1e-14));
            for i in 0..w.n_rows() {
                let (cols, vals) = w.row(i);
                assert!(cols.windows(2).all(|c| c[0] < c[1]));
                assert!(vals.iter().sum::<f64>().abs() < 1e-12);
            }
            assert!(w.mul_vec(&vec![3.5; m.n_vertices()]).iter().all(|x| x.abs() < 1e-11));
            let mut s = 1u64;
            for _ in 0..10 {
                let x: Vec<f64> = (0..m.n_vertices()).map(|_| lcg(&mut s) - 0.5).collect();
                let wx = w.mul_vec(&x);
                let q: f64 = x.iter().zip(&wx).map(|(a, b)| a * b).sum();
                assert!(q <= 1e-12, "xᵀWx = {q}");
            }
        }
    }

    #[test]
    fn laplacian_matches_triplet_assembly() {
        let m = jittered_sphere();
        let w = cotan_laplacian(&m);
        let ang = corner_angles(&m);
        let mut t = Vec::new();
        for (f, a) in m.faces().iter().zip(&ang) {
            for k in 0..3 {
                let (i, j) = (f[(k + 1) % 3] as usize, f[(k + 2) % 3] as usize);
                let c = 0.5 / a[k].tan();
                t.extend([(i, j, c), (j, i, c), (i, i, -c), (j, j, -c)]);
            }
        }
        let r = CsrMatrix::from_triplets(m.n_vertices(), m.n_vertices(), &t).unwrap();
        assert_eq!(r.nnz(), w.nnz());
        for (x, y) in r.values().iter().zip(w.values()) {
            assert!((x - y).abs() < 1e-12);
        }
        assert_eq!(r.col_idx(), w.col_idx());
    }

    #[test]
    fn laplacian_of_linear_function_on_planar_grid() {
        let m = shapes::planar_grid(6, 5, 2.0);
        let v: Vec<[f64; 3]> = m
            .vertices()
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let (ix, iy) = (i % 7, i / 7);
                let interior = ix > 0 && ix < 6 && iy > 0 && iy < 5;
                let j = if interior { 0.05 * ((i * 37 % 11) as f64 / 11.0 - 0.5) } else { 0.0 };
                [p[0] + j, p[1] - j, 0.0]
            })
            .collect();
        let m = m.with_vertices(v).unwrap();
        let f: Vec<f64> = m.vertices().iter().map(|p| 2.0 * p[0] - 3.0 * p[1] + 1.0).collect();
        let wf = cotan_laplacian(&m).mul_vec(&f);
        for (i, x) in wf.iter().enumerate() {
            let (ix, iy) = (i % 7, i / 7);
            if ix > 0 && ix < 6 && iy > 0 && iy < 5 {
                assert!(x.abs() < 1e-12, "vertex {i}: {x}");
            }
        }
    }

    #[test]
    fn dirichlet_energy_matches_gradient() {
        let m = jittered_sphere();
        let w = cotan_laplacian(&m);
        let f: Vec<f64> = m.vertices().iter().map(|p| p[0] * p[1] + p[2].sin()).collect();
        let g = face_gradient(&m, &f).unwrap();
        let a = face_areas(&m);
        let energy: f64 = g.iter().zip(&a).map(|(g, a)| a * dot(*g, *g)).sum();
        let q: f64 = -f.iter().zip(w.mul_vec(&f)).map(|(a, b)| a * b).sum::<f64>();
        assert!((energy - q).abs() < 1e-10 * energy, "{energy} vs {q}");
        assert!(face_gradient(&m, &[1.0]).is_err());
    }

    #[test]
    fn gradient_of_linear_field_is_exact() {
        let m = jittered_sphere();
        let f: Vec<f64> = m.vertices().iter().map(|p| p[0]).collect();
        let g = face_gradient(&m, &f).unwrap();
        let n = face_normals(&m);
        for (g, n) in g.iter().zip(&n) {
            // Tangential projection of (1,0,0).
            let t = sub([1.0, 0.0, 0.0], scale(*n, n[0]));
            assert!(norm(sub(*g, t)) < 1e-10);
        }
        let vg = vertex_gradient(&m, &vec![2.0; m.n_vertices()]).unwrap();
        assert!(vg.iter().all(|g| norm(*g) < 1e-12));
    }

    #[test]
    fn sphere_curvatures() {
        let r = 2.0;
        let mut prev_err = f64::INFINITY;
        for s in 1..=5 {
            let m = shapes::icosphere(s, r);
            let a = vertex_areas(&m);
            let k = gaussian_curvature(&m);
            let gb: f64 = k.iter().zip(&a).map(|(k, a)| k * a).sum();
            assert!((gb - 4.0 * PI).abs() < 1e-9, "Gauss-Bonnet {gb}");
            let h = mean_curvature(&m);
            let willmore: f64 = h.iter().zip(&a).map(|(h, a)| h * h * a).sum();
            let err = (willmore - 4.0 * PI).abs() / (4.0 * PI);
            assert!(err < prev_err, "Willmore error must decrease: {err} after {prev_err}");
            prev_err = err;
            let mean_h = h.iter().sum::<f64>() / h.len() as f64;
            assert!(mean_h > 0.0);
            if s >= 3 {
                assert!((mean_h * r - 1.0).abs() < 0.01, "mean H {mean_h}");
            }
            let hn = mean_curvature_normal(&m);
            let p = m.vertices()[0];
            assert!(dot(hn[0], p) > 0.0, "mean-curvature normal points outwards");
        }
        assert!(prev_err < 0.01);
    }

    #[test]
    fn areas_normals_volume() {
        let c = shapes::unit_cube();
        assert!((area(&c) - 6.0).abs() < 1e-14);
        assert!((signed_volume(&c) - 1.0).abs() < 1e-14);
        let moved = shapes::translate(&c, [1e3, -2e3, 5e2]);
        assert!((signed_volume(&moved) - 1.0).abs() < 1e-9);
        let va = vertex_areas(&c);
        assert!((va.iter().sum::<f64>() - 6.0).abs() < 1e-14);
        for (f, n) in c.faces().iter().zip(face_normals(&c)) {
            let p = corners(c.vertices(), f);
            let centroid = scale(add(add(p[0], p[1]), p[2]), 1.0 / 3.0);
            assert!(dot(n, sub(centroid, [0.5; 3])) > 0.0);
            assert!((norm(n) - 1.0).abs() < 1e-14);
        }
        for n in vertex_normals(&c) {
            assert!((norm(n) - 1.0).abs() < 1e-14);
        }
        let m = mass_matrix(&c);
        assert_eq!(m.diagonal(), va);
    }

    #[test]
    fn quality() {
        let h = 3f64.sqrt() / 2.0;
        let m = TriMesh::new(
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.5, h, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            vec![[0, 1, 2], [0, 1, 3], [0, 0, 4], [0, 1, 4]],
        )
        .unwrap();
        let q = face_quality(&m);
        assert!((q[0] - 1.0).abs() < 1e-12);
        assert_eq!(q[1], 0.0);
        assert_eq!(q[2], 0.0);
        assert!(q[3] > 0.0 && q[3] < 1.0);
    }

    #[test]
    fn degenerate_faces_give_finite_results() {
        let v = vec![[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [5.0; 3]];
        // Collinear face, face with a repeated index, coincident corners,
        // a repeated face, an unreferenced vertex 5.
        let f = vec![[0, 1, 2], [0, 0, 3], [1, 3, 4], [0, 1, 3], [0, 1, 3]];
        let m = TriMesh::new(v, f).unwrap();
        let w = cotan_laplacian(&m);
        assert!(w.values().iter().all(|x| x.is_finite()));
        assert!(w.is_symmetric(0.0));
        for x in gaussian_curvature(&m).into_iter().chain(mean_curvature(&m)).chain(face_quality(&m)) {
            assert!(x.is_finite());
        }
        for n in face_normals(&m).into_iter().chain(vertex_normals(&m)).chain(mean_curvature_normal(&m)) {
            assert!(n.iter().all(|x| x.is_finite()));
        }
        assert_eq!(face_normals(&m)[0], [0.0; 3]);
        let g = face_gradient(&m, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        assert!(g.iter().flatten().all(|x| x.is_finite()));
        assert_eq!(gaussian_curvature(&m)[5], 0.0);
        assert_eq!(angle_defect(&m)[5], 0.0);
    }

    #[test]
    fn assembly_reuse() {
        let m = jittered_sphere();
        let asm = CotanAssembly::new(&m);
        let s = shapes::icosphere(2, 1.3);
        let (a, b) = (asm.stiffness(s.vertices()).unwrap(), cotan_laplacian(&s));
        assert_eq!((a.row_ptr(), a.col_idx()), (b.row_ptr(), b.col_idx()));
        assert!(a.values().iter().zip(b.values()).all(|(x, y)| (x - y).abs() < 1e-13));
        assert_eq!(asm.stiffness(&s.vertices()[1..]), None);
        assert_eq!(asm.nnz(), m.n_vertices() + 2 * crate::topology::Topology::new(&m).n_edges());
        let (w, a) = laplacian_and_mass(&m);
        assert_eq!(a, vertex_areas(&m));
        let reference = asm.stiffness(m.vertices()).unwrap();
        assert_eq!(w.col_idx(), reference.col_idx());
        assert_eq!(w.row_ptr(), reference.row_ptr());
        for (x, y) in w.values().iter().zip(reference.values()) {
            assert!((x - y).abs() < 1e-14);
        }
    }
}
