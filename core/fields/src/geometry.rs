//! Per-frame geometry shared by the two transitions a frame takes part in.

use dynmesh_mesh::TriMesh;
use dynmesh_mesh::operators::{mean_curvature, signed_volume, vertex_areas, vertex_normals};

use crate::vec3::{norm, sub};

/// What the fields need of one frame on its own, computed once per frame
/// (a frame is the current mesh of one transition and the previous mesh of
/// the next one).
///
/// Conventions are those of `dynmesh_mesh::operators`: unit area-weighted
/// vertex normals (zero vector where undefined), barycentric vertex areas
/// (`u²`), cotangent mean curvature `H` in `u⁻¹`, positive on convex regions
/// of an outward-oriented mesh (`+1/R` on a sphere of radius `R`), signed
/// enclosed volume (`u³`).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameGeometry {
    /// Vertex positions (copied from the mesh), `u`.
    pub vertices: Vec<[f64; 3]>,
    /// Unit vertex normals; the zero vector where no non-degenerate face
    /// touches the vertex.
    pub vertex_normals: Vec<[f64; 3]>,
    /// Barycentric vertex areas, `u²`.
    pub vertex_areas: Vec<f64>,
    /// Cotangent mean curvature, `u⁻¹` (0 where the vertex area is 0).
    pub mean_curvature: Vec<f64>,
    /// Total surface area, `u²`.
    pub area: f64,
    /// Signed enclosed volume, `u³` (meaningful for closed meshes).
    pub volume: f64,
    /// Diagonal of the axis-aligned bounding box, `u`: the length scale
    /// below which a pulled-back edge counts as collapsed.
    pub bbox_diagonal: f64,
}

impl FrameGeometry {
    /// Computes the geometry of `mesh` as stored (nothing repaired).
    pub fn new(mesh: &TriMesh) -> Self {
        let vertex_areas = vertex_areas(mesh);
        let area = vertex_areas.iter().sum();
        let (lo, hi) = bbox(mesh.vertices());
        FrameGeometry {
            vertices: mesh.vertices().to_vec(),
            vertex_normals: vertex_normals(mesh),
            mean_curvature: mean_curvature(mesh),
            vertex_areas,
            area,
            volume: signed_volume(mesh),
            bbox_diagonal: norm(sub(hi, lo)),
        }
    }

    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.vertices.len()
    }
}

/// Axis-aligned bounding box `(min, max)` of a non-empty point set.
pub(crate) fn bbox(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if points.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    (lo, hi)
}
