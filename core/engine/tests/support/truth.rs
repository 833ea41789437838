//! Known correspondences and how a map is scored against them, shared by
//! the accuracy bench (`benches/fmap_accuracy.rs`) and the tests. Errors
//! are shortest paths on the edge graph of the source mesh (mesh 1) divided
//! by √area(mesh 1); for a truth inside a triangle, the minimum over its
//! corners `c` of `d(pred, c) + |c − x|`. Also the 3-D nearest vertex, the
//! baseline map and a proxy truth. Test code: it panics on bad input.
#![allow(dead_code, clippy::unwrap_used)]

use dynmesh_landmarks::EdgeGraph;
use dynmesh_mesh::TriMesh;
use dynmesh_mesh::vec3::{norm, sub};
use rayon::prelude::*;

/// The true point of mesh 1 of a vertex of mesh 2.
#[derive(Clone, Copy)]
pub enum Truth {
    Vertex(u32),
    /// Triangle of mesh 1 and barycentric coordinates.
    Point(u32, [f64; 3]),
    /// No known correspondence: the vertex is left out of the scores.
    Unknown,
}

/// One `face b0 b1 b2` line per vertex of mesh 2 (`#` lines are comments).
pub fn read_truth(path: &std::path::Path) -> Vec<Truth> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let p: Vec<&str> = l.split_whitespace().collect();
            Truth::Point(
                p[0].parse().unwrap(),
                [
                    p[1].parse().unwrap(),
                    p[2].parse().unwrap(),
                    p[3].parse().unwrap(),
                ],
            )
        })
        .collect()
}

/// Points as three columns (`x` of every point, then `y`, then `z`).
fn columns(points: &[[f64; 3]]) -> Vec<f64> {
    let n = points.len();
    let mut out = vec![0.0; 3 * n];
    for (i, p) in points.iter().enumerate() {
        for t in 0..3 {
            out[i + n * t] = p[t];
        }
    }
    out
}

/// For every query point, the nearest vertex of `mesh` (exact,
/// [`dynmesh_maps::nearest_neighbors`]).
pub fn nearest_vertex(mesh: &TriMesh, queries: &[[f64; 3]]) -> Vec<u32> {
    let (xyz, q) = (columns(mesh.vertices()), columns(queries));
    dynmesh_maps::nearest_neighbors(&xyz, mesh.n_vertices(), &q, queries.len(), 3).unwrap()
}

/// Shortest-path distance on the edge graph from `src` to the true point
/// (the search stops once the truth's corners are settled).
pub fn geodesic_error(mesh: &TriMesh, g: &EdgeGraph, src: u32, truth: Truth) -> f64 {
    let v = mesh.vertices();
    let targets: Vec<(u32, f64)> = match truth {
        Truth::Vertex(t) => vec![(t, 0.0)],
        Truth::Unknown => return f64::NAN,
        Truth::Point(f, b) => {
            let tri = mesh.faces()[f as usize];
            let x = [0, 1, 2].map(|t| {
                b[0] * v[tri[0] as usize][t]
                    + b[1] * v[tri[1] as usize][t]
                    + b[2] * v[tri[2] as usize][t]
            });
            tri.iter()
                .map(|&c| (c, norm(sub(v[c as usize], x))))
                .collect()
        }
    };
    if targets.len() == 1 && targets[0].0 == src {
        return 0.0;
    }
    let corners: Vec<u32> = targets.iter().map(|t| t.0).collect();
    let d = g.dijkstra(src, Some(&corners));
    targets
        .iter()
        .map(|&(t, off)| d[t as usize] + off)
        .fold(f64::INFINITY, f64::min)
}

/// (mean error / √area, share above 0.1 √area), errors on mesh 1.
pub fn score(mesh1: &TriMesh, g: &EdgeGraph, p2p: &[u32], truth: &[Truth]) -> (f64, f64) {
    let sa = dynmesh_mesh::operators::area(mesh1).sqrt();
    let errs: Vec<f64> = p2p
        .par_iter()
        .zip(truth)
        .filter(|(_, t)| !matches!(t, Truth::Unknown))
        .map(|(&p, &t)| geodesic_error(mesh1, g, p, t) / sa)
        .collect();
    let n = errs.len() as f64;
    (
        errs.iter().sum::<f64>() / n,
        errs.iter().filter(|&&e| e > 0.1).count() as f64 / n,
    )
}
