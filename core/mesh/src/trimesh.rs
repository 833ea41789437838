//! The triangle mesh type shared by every layer of dynmesh.

/// Errors raised when building a [`TriMesh`] from raw arrays.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MeshError {
    /// A face refers to a vertex that does not exist.
    #[error("face {face} refers to vertex {index}, but the mesh has {n_vertices} vertices")]
    IndexOutOfRange { face: usize, index: u64, n_vertices: usize },
    /// A coordinate is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate ({value})")]
    NonFiniteCoordinate { vertex: usize, value: f64 },
    /// The mesh has no vertices or no faces.
    #[error("the mesh is empty ({n_vertices} vertices, {n_faces} faces)")]
    Empty { n_vertices: usize, n_faces: usize },
    /// More vertices than a `u32` index can address.
    #[error("the mesh has {0} vertices; at most 4294967295 are supported")]
    TooManyVertices(usize),
}

/// A triangle mesh: vertex positions and triangles, kept exactly as given.
///
/// - `vertices[i]` is the position of vertex `i` (the file's units).
/// - `faces[f]` are three vertex indices, 0-based, in the file's order
///   (counter-clockwise seen from outside for an outward orientation).
///
/// Repeated faces, repeated vertices, degenerate triangles, non-manifold
/// edges and vertices are all allowed and preserved: measuring must see the
/// mesh as it is.
#[derive(Debug, Clone, PartialEq)]
pub struct TriMesh {
    vertices: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Builds a mesh, checking that it is non-empty, that every coordinate is
    /// finite and that every face index is in range.
    pub fn new(vertices: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Result<Self, MeshError> {
        if vertices.is_empty() || faces.is_empty() {
            return Err(MeshError::Empty { n_vertices: vertices.len(), n_faces: faces.len() });
        }
        if vertices.len() > u32::MAX as usize {
            return Err(MeshError::TooManyVertices(vertices.len()));
        }
        for (i, v) in vertices.iter().enumerate() {
            for &c in v {
                if !c.is_finite() {
                    return Err(MeshError::NonFiniteCoordinate { vertex: i, value: c });
                }
            }
        }
        let n = vertices.len();
        for (f, tri) in faces.iter().enumerate() {
            for &idx in tri {
                if idx as usize >= n {
                    return Err(MeshError::IndexOutOfRange { face: f, index: u64::from(idx), n_vertices: n });
                }
            }
        }
        Ok(Self { vertices, faces })
    }

    /// Crate-internal constructor for arrays that are valid by construction
    /// (non-empty, finite, indices in range).
    pub(crate) fn from_parts_unchecked(vertices: Vec<[f64; 3]>, faces: Vec<[u32; 3]>) -> Self {
        debug_assert!(Self::new(vertices.clone(), faces.clone()).is_ok());
        Self { vertices, faces }
    }

    /// Vertex positions, `n_vertices × 3`.
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// Triangles, `n_faces × 3`, 0-based vertex indices.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// Number of faces (repeated faces counted as often as they appear).
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// The three corner positions of face `f`.
    pub fn face_corners(&self, f: usize) -> [[f64; 3]; 3] {
        let [a, b, c] = self.faces[f];
        [self.vertices[a as usize], self.vertices[b as usize], self.vertices[c as usize]]
    }

    /// Replaces the vertex positions, keeping the connectivity (same count).
    pub fn with_vertices(&self, vertices: Vec<[f64; 3]>) -> Result<Self, MeshError> {
        if vertices.len() != self.vertices.len() {
            return Err(MeshError::IndexOutOfRange {
                face: 0,
                index: vertices.len() as u64,
                n_vertices: self.vertices.len(),
            });
        }
        Self::new(vertices, self.faces.clone())
    }

    /// Gives the arrays back.
    pub fn into_parts(self) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        (self.vertices, self.faces)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_arrays() {
        let v = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(TriMesh::new(v.clone(), vec![[0, 1, 2]]).is_ok());
        assert_eq!(
            TriMesh::new(v.clone(), vec![[0, 1, 3]]),
            Err(MeshError::IndexOutOfRange { face: 0, index: 3, n_vertices: 3 })
        );
        assert!(matches!(TriMesh::new(v.clone(), vec![]), Err(MeshError::Empty { .. })));
        let mut bad = v;
        bad[1][2] = f64::NAN;
        assert!(matches!(TriMesh::new(bad, vec![[0, 1, 2]]), Err(MeshError::NonFiniteCoordinate { vertex: 1, .. })));
    }
}
