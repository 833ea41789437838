//! `normal_displacement`: how far each vertex stands out of the previous
//! frame along its normal — the spec's "protrusion mapping based on mesh
//! M_{t−1}" — through a point-to-point map between the frames.

use dynmesh_mesh::{TriMesh, vertex_normals};

use crate::error::FieldError;

/// `d_j = (x_j − y_{m(j)}) · n_j` for every vertex `j` of `mesh`, where
/// `y = previous.vertices()`, `m = matched` (`matched[j]` is the vertex of
/// `previous` matched to vertex `j` of `mesh`: the spec's
/// `FMV_T0001_T0000.npy`) and `n_j` the outward unit vertex normal of
/// `mesh`. Positive where the surface moved outwards (a protrusion), in mesh
/// units.
pub fn normal_displacement(mesh: &TriMesh, previous: &TriMesh, matched: &[u32]) -> Result<Vec<f64>, FieldError> {
    if matched.len() != mesh.n_vertices() {
        return Err(FieldError::InvalidParameter {
            param: "normal_displacement",
            message: format!("the map has {} entries but the mesh has {} vertices", matched.len(), mesh.n_vertices()),
        });
    }
    let y = previous.vertices();
    if let Some((j, &m)) = matched.iter().enumerate().find(|(_, m)| **m as usize >= y.len()) {
        return Err(FieldError::InvalidParameter {
            param: "normal_displacement",
            message: format!("map entry {j} is vertex {m}, but the previous mesh has {} vertices", y.len()),
        });
    }
    let normals = vertex_normals(mesh);
    Ok(mesh
        .vertices()
        .iter()
        .zip(matched)
        .zip(&normals)
        .map(|((x, &m), n)| {
            let p = y[m as usize];
            (x[0] - p[0]) * n[0] + (x[1] - p[1]) * n[1] + (x[2] - p[2]) * n[2]
        })
        .collect())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::shapes::icosphere;

    #[test]
    fn an_inflated_shuffled_sphere_stands_out_by_the_radius_change() {
        let s = icosphere(3, 1.0);
        let n = s.n_vertices();
        // new vertex j is old vertex perm[j], moved outwards by 5 %.
        let perm: Vec<u32> = (0..n as u32).map(|j| (j * 7 + 3) % n as u32).collect();
        assert_eq!({ let mut p = perm.clone(); p.sort(); p.dedup(); p.len() }, n, "a permutation");
        let mut inverse = vec![0u32; n];
        for (j, &o) in perm.iter().enumerate() {
            inverse[o as usize] = j as u32;
        }
        let vertices: Vec<[f64; 3]> = perm.iter().map(|&o| s.vertices()[o as usize].map(|c| c * 1.05)).collect();
        let faces: Vec<[u32; 3]> = s.faces().iter().map(|f| f.map(|v| inverse[v as usize])).collect();
        let moved = TriMesh::new(vertices, faces).unwrap();
        let d = normal_displacement(&moved, &s, &perm).unwrap();
        for v in d {
            assert!((v - 0.05).abs() < 2e-3, "{v}");
        }
        assert!(normal_displacement(&moved, &s, &perm[1..]).is_err());
        let mut bad = perm.clone();
        bad[0] = n as u32;
        assert!(normal_displacement(&moved, &s, &bad).is_err());
    }
}
