//! `multi_pca`: the first principal component of several fields (a Mapper
//! lens).
//!
//! Each input field is computed and z-scored (mean 0, standard deviation 1
//! over the vertices, unweighted); constant inputs are skipped (with a
//! note). The result is the projection of the `n_vertices × n_fields` matrix
//! onto its first principal direction (largest eigenvalue of the
//! correlation matrix, cyclic Jacobi). Sign: positively correlated with the
//! first non-constant input field. All inputs constant → zeros.

use crate::error::FieldError;
use crate::fields::{FieldResult, ScalarField, compute_field};
use dynmesh_mesh::TriMesh;

pub(crate) fn multi_pca(mesh: &TriMesh, fields: &[ScalarField]) -> Result<FieldResult, FieldError> {
    let n = mesh.n_vertices();
    let mut notes = Vec::new();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for f in fields {
        let r = compute_field(mesh, f)?;
        notes.extend(r.notes);
        let mean = r.values.iter().sum::<f64>() / n as f64;
        let var = r.values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        let sd = var.sqrt();
        if sd.is_nan() || sd <= 1e-12 * mean.abs().max(1e-300) {
            notes.push(format!("multi_pca: field '{}' is constant and was skipped", f.name()));
            continue;
        }
        cols.push(r.values.iter().map(|x| (x - mean) / sd).collect());
    }
    let p = cols.len();
    if p == 0 {
        notes.push("multi_pca: every input field is constant; the result is 0".into());
        return Ok(FieldResult { values: vec![0.0; n], solver_used: None, notes });
    }
    let mut c = vec![vec![0.0; p]; p];
    for i in 0..p {
        for j in i..p {
            let s = cols[i].iter().zip(&cols[j]).map(|(a, b)| a * b).sum::<f64>() / n as f64;
            c[i][j] = s;
            c[j][i] = s;
        }
    }
    let dir = top_eigenvector(c);
    let mut out = vec![0.0; n];
    for (col, &w) in cols.iter().zip(&dir) {
        for (o, &x) in out.iter_mut().zip(col) {
            *o += w * x;
        }
    }
    let corr: f64 = out.iter().zip(&cols[0]).map(|(a, b)| a * b).sum();
    if corr < 0.0 {
        for o in out.iter_mut() {
            *o = -*o;
        }
    }
    Ok(FieldResult { values: out, solver_used: None, notes })
}

/// Eigenvector of the largest eigenvalue of a small symmetric matrix (cyclic Jacobi).
#[allow(clippy::needless_range_loop)]
fn top_eigenvector(mut a: Vec<Vec<f64>>) -> Vec<f64> {
    let p = a.len();
    let mut v: Vec<Vec<f64>> = (0..p).map(|i| (0..p).map(|j| if i == j { 1.0 } else { 0.0 }).collect()).collect();
    for _sweep in 0..100 {
        let off: f64 = (0..p).flat_map(|i| (0..p).filter(move |&j| j != i).map(move |j| (i, j))).map(|(i, j)| a[i][j] * a[i][j]).sum();
        if off < 1e-30 {
            break;
        }
        for i in 0..p {
            for j in i + 1..p {
                if a[i][j].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[j][j] - a[i][i]) / (2.0 * a[i][j]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let cs = 1.0 / (t * t + 1.0).sqrt();
                let sn = t * cs;
                for k in 0..p {
                    let (aki, akj) = (a[k][i], a[k][j]);
                    a[k][i] = cs * aki - sn * akj;
                    a[k][j] = sn * aki + cs * akj;
                }
                for k in 0..p {
                    let (aik, ajk) = (a[i][k], a[j][k]);
                    a[i][k] = cs * aik - sn * ajk;
                    a[j][k] = sn * aik + cs * ajk;
                }
                for row in v.iter_mut() {
                    let (vi, vj) = (row[i], row[j]);
                    row[i] = cs * vi - sn * vj;
                    row[j] = sn * vi + cs * vj;
                }
            }
        }
    }
    let best = (0..p).fold(0, |b, i| if a[i][i] > a[b][b] { i } else { b });
    (0..p).map(|k| v[k][best]).collect()
}
