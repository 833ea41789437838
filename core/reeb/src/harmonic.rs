//! Harmonic field with Dirichlet conditions at a source and a sink.
//!
//! Convention: `u = 0` at the **source** (`source_idx`), `u = 1` at the
//! **sink** (`sink_idx`), and `(W u)_i = 0` at every other vertex (discrete
//! Laplace equation with cotangent weights). With non-negative weights the
//! maximum principle keeps `u` in `[0, 1]`.
//!
//! Solved as the reduced SPD system of the free vertices,
//! `(−W)_FF u_F = W_{F,sink}`, by sparse Cholesky. Vertices in a connected
//! component (of the edge graph) that holds neither the source nor the sink
//! have no boundary value: they get `0.5`, and a note says so. A component
//! holding only the source is 0 throughout (only the sink: 1).

use crate::adjacency::Adjacency;
use crate::error::FieldError;
use crate::fields::FieldResult;
use dynmesh_mesh::{CsrMatrix, TriMesh, cotan_laplacian};
use dynmesh_spectral::Cholesky;

/// Harmonic field, 0 at `source`, 1 at `sink`; see the module documentation.
pub fn harmonic_field(mesh: &TriMesh, source: u32, sink: u32) -> Result<FieldResult, FieldError> {
    let n = mesh.n_vertices();
    for (param, v) in [("source_idx", source), ("sink_idx", sink)] {
        if v as usize >= n {
            return Err(FieldError::VertexOutOfRange { param, index: u64::from(v), n_vertices: n });
        }
    }
    if source == sink {
        return Err(FieldError::InvalidParameter {
            param: "sink_idx",
            message: format!("must differ from source_idx (both are vertex {source})"),
        });
    }
    let w = cotan_laplacian(mesh);
    harmonic_with(mesh, &w, source, sink)
}

pub(crate) fn harmonic_with(mesh: &TriMesh, w: &CsrMatrix, source: u32, sink: u32) -> Result<FieldResult, FieldError> {
    let n = mesh.n_vertices();
    let adj = Adjacency::new(mesh);
    let (comp, _) = adj.components();
    let (cs, ct) = (comp[source as usize], comp[sink as usize]);
    let mut u = vec![0.5; n];
    let mut notes = Vec::new();
    // Free vertices: in the component of the source or the sink, not Dirichlet.
    let mut free_id = vec![u32::MAX; n];
    let mut free: Vec<u32> = Vec::new();
    let mut orphan = 0usize;
    for v in 0..n {
        if v == source as usize || v == sink as usize {
            continue;
        }
        if comp[v] == cs || comp[v] == ct {
            free_id[v] = free.len() as u32;
            free.push(v as u32);
        } else {
            orphan += 1;
        }
    }
    u[source as usize] = 0.0;
    u[sink as usize] = 1.0;
    if orphan > 0 {
        notes.push(format!(
            "harmonic: {orphan} vertices lie in components without source_idx or sink_idx; they get 0.5"
        ));
    }
    if cs != ct {
        notes.push("harmonic: source_idx and sink_idx are in different components; each component is constant".into());
    }
    if free.is_empty() {
        return Ok(FieldResult { values: u, solver_used: None, notes });
    }
    // Reduced system (−W)_FF u_F = W_{F,sink}.
    let m = free.len();
    let mut row_ptr = Vec::with_capacity(m + 1);
    let mut cols: Vec<u32> = Vec::new();
    let mut vals: Vec<f64> = Vec::new();
    let mut rhs = vec![0.0; m];
    row_ptr.push(0);
    for (i, &v) in free.iter().enumerate() {
        let (c, x) = w.row(v as usize);
        for (&j, &wij) in c.iter().zip(x) {
            if j == sink {
                rhs[i] += wij;
            } else if free_id[j as usize] != u32::MAX {
                cols.push(free_id[j as usize]);
                vals.push(-wij);
            }
        }
        // Free ids are increasing with the vertex index, so columns stay sorted.
        row_ptr.push(cols.len());
    }
    let a = CsrMatrix::from_parts(m, m, row_ptr, cols, vals)
        .map_err(|e| FieldError::Solver { field: "harmonic", message: e.to_string() })?;
    let chol = Cholesky::factor(&a).map_err(|e| FieldError::Solver {
        field: "harmonic",
        message: format!("{e} (a free vertex with no positive cotangent weight?)"),
    })?;
    chol.solve_in_place(&mut rhs);
    for (&v, &x) in free.iter().zip(&rhs) {
        u[v as usize] = x;
    }
    Ok(FieldResult { values: u, solver_used: None, notes })
}
