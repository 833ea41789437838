//! Geodesic distance to the nearest of a set of reference vertices.
//!
//! - [`dijkstra_distance`]: exact shortest paths on the edge graph (edge
//!   lengths in mesh units). It over-estimates the surface distance (a path
//!   along edges is never shorter than the geodesic), stable among frames.
//! - [`heat_method_distance`]: the heat method of Crane, Weischedel &
//!   Wardetzky (2013), a smooth approximation of the surface distance.
//! - [`geodesic_distance`]: dispatch by [`GeodesicSolver`], with the
//!   automatic fallback from the heat method to Dijkstra.
//!
//! Conventions: distances are in the mesh's length units, 0 at every
//! reference vertex, ≥ 0. Vertices that cannot be reached from any reference
//! (another connected component, unreferenced vertices) get the largest
//! reachable distance, and a note says so.

use crate::adjacency::Adjacency;
use crate::error::FieldError;
use crate::fields::{FieldResult, GeodesicSolver};
use dynmesh_mesh::{CsrMatrix, TriMesh, face_gradient, laplacian_and_mass};
use dynmesh_spectral::{Cholesky, mass_plus_stiffness};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Checks every index of `refs` against the mesh (`param` names it in errors)
/// and that the list is not empty.
pub(crate) fn check_vertices(mesh: &TriMesh, refs: &[u32], param: &'static str) -> Result<(), FieldError> {
    if refs.is_empty() {
        return Err(FieldError::InvalidParameter { param, message: "needs at least one vertex index".into() });
    }
    let n = mesh.n_vertices();
    match refs.iter().find(|&&r| r as usize >= n) {
        Some(&r) => Err(FieldError::VertexOutOfRange { param, index: u64::from(r), n_vertices: n }),
        None => Ok(()),
    }
}

/// Replaces infinite (unreachable) distances by the largest finite one.
fn fill_unreachable(d: &mut [f64], notes: &mut Vec<String>) {
    let max = d.iter().copied().filter(|x| x.is_finite()).fold(0.0, f64::max);
    let mut count = 0usize;
    for x in d.iter_mut().filter(|x| !x.is_finite()) {
        *x = max;
        count += 1;
    }
    if count > 0 {
        notes.push(format!(
            "geodesic: {count} vertices are not connected to any reference vertex; they get the largest reachable distance {max}"
        ));
    }
}

/// Multi-source Dijkstra on the edge graph: `d(v)` = length of the shortest
/// edge path from `v` to the nearest vertex of `refs` (mesh units; 0 at the
/// references, `+∞` where unreachable). Binary heap, CSR adjacency.
pub fn dijkstra_distance(mesh: &TriMesh, refs: &[u32]) -> Result<Vec<f64>, FieldError> {
    check_vertices(mesh, refs, "vertex_ref_index")?;
    let adj = Adjacency::new(mesh);
    Ok(dijkstra_on(mesh, &adj, refs))
}

pub(crate) fn dijkstra_on(mesh: &TriMesh, adj: &Adjacency, refs: &[u32]) -> Vec<f64> {
    let p = mesh.vertices();
    let n = p.len();
    let mut d = vec![f64::INFINITY; n];
    let mut heap: BinaryHeap<Reverse<(u64, u32)>> = BinaryHeap::with_capacity(n);
    for &r in refs {
        d[r as usize] = 0.0;
        heap.push(Reverse((0, r)));
    }
    // Non-negative f64 bit patterns order like the values.
    while let Some(Reverse((bits, v))) = heap.pop() {
        let dv = f64::from_bits(bits);
        let vi = v as usize;
        if dv > d[vi] {
            continue;
        }
        let pv = p[vi];
        for &w in adj.of(vi) {
            let q = p[w as usize];
            let (dx, dy, dz) = (q[0] - pv[0], q[1] - pv[1], q[2] - pv[2]);
            let nd = dv + (dx * dx + dy * dy + dz * dz).sqrt();
            if nd < d[w as usize] {
                d[w as usize] = nd;
                heap.push(Reverse((nd.to_bits(), w)));
            }
        }
    }
    d
}

/// Heat-method geodesic distance (Crane et al. 2013):
///
/// 1. `t = h²`, `h` the mean edge length; solve `(M − tW) u = δ_refs`
///    (`δ` = 1 at the references, 0 elsewhere).
/// 2. `X = −∇u / |∇u|` on every face.
/// 3. Integrated divergence `(div X)_i = ½ Σ_faces [cot θ_k (p_j − p_i)·X +
///    cot θ_j (p_k − p_i)·X]`.
/// 4. Poisson `−W φ = −div X`, regularised as `(−W + εM) φ = −div X` with
///    `ε = 1e-8 / h²` (W alone is singular; the right-hand side sums to zero,
///    so ε only removes the constant null space).
/// 5. Shift so that the smallest value over the references is 0.
///
/// Returns the raw result; it fails with [`FieldError::Solver`] when a
/// factorisation fails (e.g. a vertex of zero area). See
/// [`geodesic_distance`] for the checked version with fallback.
pub fn heat_method_distance(mesh: &TriMesh, refs: &[u32]) -> Result<Vec<f64>, FieldError> {
    check_vertices(mesh, refs, "vertex_ref_index")?;
    let (w, mass) = laplacian_and_mass(mesh);
    heat_method_with(mesh, &w, &mass, refs)
}

pub(crate) fn mean_edge_length(mesh: &TriMesh) -> f64 {
    let p = mesh.vertices();
    let (mut s, mut c) = (0.0, 0usize);
    for t in mesh.faces() {
        for k in 0..3 {
            let (a, b) = (p[t[k] as usize], p[t[(k + 1) % 3] as usize]);
            s += ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            c += 1;
        }
    }
    if c > 0 { s / c as f64 } else { 0.0 }
}

pub(crate) fn heat_method_with(
    mesh: &TriMesh,
    w: &CsrMatrix,
    mass: &[f64],
    refs: &[u32],
) -> Result<Vec<f64>, FieldError> {
    let solver_err = |e: dynmesh_spectral::SpectralError| FieldError::Solver { field: "geodesic (heat method)", message: e.to_string() };
    let n = mesh.n_vertices();
    let h = mean_edge_length(mesh);
    if h.is_nan() || h <= 0.0 {
        return Err(FieldError::Solver { field: "geodesic (heat method)", message: "the mesh has no edge of positive length".into() });
    }
    let t = h * h;
    let heat = Cholesky::factor(&mass_plus_stiffness(w, mass, 1.0, -t)).map_err(solver_err)?;
    let mut u = vec![0.0; n];
    for &r in refs {
        u[r as usize] = 1.0;
    }
    heat.solve_in_place(&mut u);
    let grad = face_gradient(mesh, &u).map_err(|e| FieldError::Solver { field: "geodesic (heat method)", message: e.to_string() })?;
    let p = mesh.vertices();
    let mut div = vec![0.0; n];
    for (tri, g) in mesh.faces().iter().zip(&grad) {
        let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if gn.is_nan() || gn <= 0.0 {
            continue;
        }
        let x = [-g[0] / gn, -g[1] / gn, -g[2] / gn];
        let c = [p[tri[0] as usize], p[tri[1] as usize], p[tri[2] as usize]];
        // Cotangent of the angle at each corner.
        let mut cot = [0.0; 3];
        for k in 0..3 {
            let (a, b) = (sub(c[(k + 1) % 3], c[k]), sub(c[(k + 2) % 3], c[k]));
            let cr = cross(a, b);
            let s = (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt();
            cot[k] = if s > 0.0 { (dot(a, b) / s).clamp(-1e6, 1e6) } else { 0.0 };
        }
        for k in 0..3 {
            let (j, l) = ((k + 1) % 3, (k + 2) % 3);
            let (e1, e2) = (sub(c[j], c[k]), sub(c[l], c[k]));
            div[tri[k] as usize] += 0.5 * (cot[l] * dot(e1, x) + cot[j] * dot(e2, x));
        }
    }
    let eps = 1e-8 / t;
    // Same pattern as the heat step: reuse its symbolic analysis (ordering).
    let poisson = heat.refactor(&mass_plus_stiffness(w, mass, eps, -1.0)).map_err(solver_err)?;
    let mut phi: Vec<f64> = div.iter().map(|&d| -d).collect();
    poisson.solve_in_place(&mut phi);
    let shift = refs.iter().map(|&r| phi[r as usize]).fold(f64::INFINITY, f64::min);
    for x in phi.iter_mut() {
        *x -= shift;
    }
    Ok(phi)
}

#[inline]
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Geodesic distance from the nearest vertex of `refs` with the chosen
/// solver. With [`GeodesicSolver::Heat`], the result falls back to Dijkstra
/// (and [`FieldResult::solver_used`] says so, with a note) when a
/// factorisation fails, a value is non-finite, or a value is negative by
/// more than `1e-3 ×` the largest distance. An accepted heat result has
/// its small negative values (within that tolerance) clamped to 0.
pub fn geodesic_distance(mesh: &TriMesh, refs: &[u32], solver: GeodesicSolver) -> Result<FieldResult, FieldError> {
    check_vertices(mesh, refs, "vertex_ref_index")?;
    let mut notes = Vec::new();
    if solver == GeodesicSolver::Heat {
        let adj_needed;
        match heat_method_distance(mesh, refs) {
            Ok(mut d) => {
                let max = d.iter().copied().fold(0.0, f64::max);
                let finite = d.iter().all(|x| x.is_finite());
                let min = d.iter().copied().fold(f64::INFINITY, f64::min);
                if finite && max > 0.0 && min >= -1e-3 * max {
                    for x in d.iter_mut() {
                        *x = x.max(0.0);
                    }
                    return Ok(FieldResult { values: d, solver_used: Some(GeodesicSolver::Heat), notes });
                }
                adj_needed = format!(
                    "geodesic_solver: the heat method gave an invalid result (finite: {finite}, min {min:e}, max {max:e}); fell back to Dijkstra"
                );
            }
            Err(e) => adj_needed = format!("geodesic_solver: the heat method failed ({e}); fell back to Dijkstra"),
        }
        notes.push(adj_needed);
    }
    let adj = Adjacency::new(mesh);
    let mut d = dijkstra_on(mesh, &adj, refs);
    fill_unreachable(&mut d, &mut notes);
    Ok(FieldResult { values: d, solver_used: Some(GeodesicSolver::Dijkstra), notes })
}
