//! Binned ("Mapper-like") Reeb graph: the spec's construction with `bins`
//! equal-width level bands.
//!
//! - Bands: `bins` equal-width intervals over `[min f, max f]`; vertex `v` is
//!   in band `⌊(f(v) − min) / (max − min) · bins⌋`, the maximum going to the
//!   last band; a constant field puts every vertex in band 0.
//! - Nodes: connected pieces of each band (vertices of the band linked by
//!   mesh edges whose two ends are in the band).
//! - Edges: one edge between two different nodes whenever some mesh edge joins
//!   a vertex of one to a vertex of the other; one edge per pair, so the
//!   result is a simple graph. Exception: a mesh edge that skips a band
//!   (`|bin(a) − bin(b)| ≥ 2`) inside a triangle whose third vertex lies in a
//!   band strictly between adds no edge: the triangle's middle level piece
//!   belongs to the third vertex's node, so the connection already runs
//!   through it (keeping it would create a spurious 3-cycle per such
//!   triangle on coarse meshes).
//! - Node attributes: `pos` mean position of its vertices, `bin`, `f_value`
//!   mean field value of its vertices, `n_vertices`, `vertices` (sorted).
//! - Order: nodes sorted by band, then by their smallest vertex index.
//!
//! Vertices that no face references are not part of the surface and belong
//! to no node.

use crate::adjacency::UnionFind;
use crate::error::ReebError;
use dynmesh_graph::{ReebGraph, ReebNode};
use dynmesh_mesh::TriMesh;

/// Checks a field against the mesh: one finite value per vertex.
pub(crate) fn check_field(mesh: &TriMesh, f: &[f64]) -> Result<(), ReebError> {
    if f.len() != mesh.n_vertices() {
        return Err(ReebError::FieldLength { expected: mesh.n_vertices(), got: f.len() });
    }
    if let Some((vertex, &value)) = f.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(ReebError::NonFinite { vertex, value });
    }
    Ok(())
}

/// Band index of every value (`bins` equal-width bands over `[min, max]`).
pub fn band_indices(f: &[f64], bins: usize) -> Vec<usize> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &x in f {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    f.iter().map(|&x| band_of(x, lo, hi, bins)).collect()
}

#[inline]
pub(crate) fn band_of(x: f64, lo: f64, hi: f64, bins: usize) -> usize {
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || bins <= 1 {
        return 0;
    }
    let b = ((x - lo) / (hi - lo) * bins as f64).floor();
    if b <= 0.0 { 0 } else { (b as usize).min(bins - 1) }
}

/// Binned Reeb graph of the vertex field `f` (one value per vertex) with
/// `bins ≥ 1` level bands; see the module documentation.
pub fn binned_reeb_graph(mesh: &TriMesh, f: &[f64], bins: usize) -> Result<ReebGraph, ReebError> {
    check_field(mesh, f)?;
    if bins == 0 {
        return Err(ReebError::Bins(bins));
    }
    let n = mesh.n_vertices();
    let faces = mesh.faces();
    let band: Vec<u32> = band_indices(f, bins).into_iter().map(|b| b as u32).collect();
    let mut referenced = vec![false; n];
    let mut uf = UnionFind::new(n);
    for t in faces {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            referenced[a as usize] = true;
            if a != b && band[a as usize] == band[b as usize] {
                uf.union(a, b);
            }
        }
    }
    // Roots are the smallest vertex of each piece (union by smaller index).
    let mut node_of = vec![u32::MAX; n];
    let mut keys: Vec<(u32, u32)> = Vec::new(); // (band, smallest vertex)
    for v in 0..n {
        if referenced[v] && uf.find(v as u32) == v as u32 {
            keys.push((band[v], v as u32));
        }
    }
    keys.sort_unstable();
    for (i, &(_, root)) in keys.iter().enumerate() {
        node_of[root as usize] = i as u32;
    }
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); keys.len()];
    for v in 0..n {
        if referenced[v] {
            let r = uf.find(v as u32) as usize;
            let id = node_of[r] as usize;
            node_of[v] = id as u32;
            members[id].push(v as u32);
        }
    }
    let verts = mesh.vertices();
    let nodes: Vec<ReebNode> = keys
        .iter()
        .zip(members)
        .map(|(&(b, _), vs)| {
            let mut pos = [0.0; 3];
            let mut fv = 0.0;
            for &v in &vs {
                let p = verts[v as usize];
                pos = [pos[0] + p[0], pos[1] + p[1], pos[2] + p[2]];
                fv += f[v as usize];
            }
            let m = vs.len() as f64;
            ReebNode {
                pos: [pos[0] / m, pos[1] / m, pos[2] / m],
                bin: b as usize,
                f_value: fv / m,
                n_vertices: vs.len(),
                vertices: vs,
                label: None,
            }
        })
        .collect();
    // Band-skipping mesh edges routed through a triangle's middle vertex.
    let mut covered: Vec<(u32, u32)> = Vec::new();
    for t in faces {
        let mut c = *t;
        c.sort_unstable_by_key(|&v| band[v as usize]);
        let (b0, b1, b2) = (band[c[0] as usize], band[c[1] as usize], band[c[2] as usize]);
        if b0 < b1 && b1 < b2 {
            covered.push((c[0].min(c[2]), c[0].max(c[2])));
        }
    }
    covered.sort_unstable();
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for t in faces {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (na, nb) = (node_of[a as usize], node_of[b as usize]);
            if band[a as usize].abs_diff(band[b as usize]) >= 2 && covered.binary_search(&(a.min(b), a.max(b))).is_ok() {
                continue;
            }
            if na != nb {
                pairs.push((na.min(nb), na.max(nb)));
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let edges = pairs.into_iter().map(|(a, b)| [a as usize, b as usize]).collect();
    Ok(ReebGraph { nodes, edges })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::shapes;

    #[test]
    fn bands_cover_the_range() {
        assert_eq!(band_indices(&[0.0, 0.5, 1.0, 0.999, 0.1], 10), vec![0, 5, 9, 9, 1]);
        assert_eq!(band_indices(&[2.0, 2.0], 10), vec![0, 0]);
        assert_eq!(band_indices(&[0.0, 1.0], 1), vec![0, 0]);
    }

    #[test]
    fn band_skipping_edge_through_a_middle_vertex_adds_no_edge() {
        // One triangle with its corners in bands 0, 1, 2: a path, not a 3-cycle.
        let m = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
        let g = binned_reeb_graph(&m, &[0.0, 0.5, 1.0], 3).unwrap();
        assert_eq!(g.edges, vec![[0, 1], [1, 2]]);
        // Two separate pieces in one band are two nodes.
        let two = shapes::concat(&[shapes::unit_cube(), shapes::translate(&shapes::unit_cube(), [3.0, 0.0, 0.0])]);
        let z: Vec<f64> = two.vertices().iter().map(|p| p[2]).collect();
        let g = binned_reeb_graph(&two, &z, 2).unwrap();
        assert_eq!((g.n_nodes(), g.n_edges(), g.n_components()), (4, 2, 2));
        assert_eq!(g.nodes[0].vertices, vec![0, 1, 2, 3]);
        assert_eq!(g.nodes[1].vertices, vec![8, 9, 10, 11]);
    }
}
