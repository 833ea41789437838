//! # dynmesh-mesh
//!
//! Triangle meshes exactly as their files store them, and everything that is
//! computed from one mesh alone: topology, discrete differential operators
//! (cotangent Laplacian, lumped mass, normals, curvatures, gradients) and the
//! global geometry metrics of the spec's "Global Geometry" section.
//!
//! What it is not: a file reader (see `dynmesh-meshio`), a repair tool (the
//! connectivity is never welded, deduplicated or reoriented before measuring)
//! or a solver (see `dynmesh-spectral`).
//!
//! Conventions used throughout:
//! - Faces are counter-clockwise seen from outside; normals point outwards.
//! - The cotangent stiffness `W` is negative semi-definite:
//!   `W_ij = (cot α_ij + cot β_ij) / 2` for an edge `ij`, `W_ii = -Σ_j W_ij`.
//! - Vertex areas are barycentric (one third of each incident face).
//! - Mean curvature `H = ((M⁻¹ W X) · n) / 2` is `+1/R` on a sphere of radius `R`
//!   (since W is negative semi-definite this is `H = −(M⁻¹ W X)·n / 2`).
//!
//! Modules:
//! - [`topology`]: [`Topology`] — unique edges, boundary and non-manifold
//!   edges and vertices, components, χ = V − E + F (V = referenced vertices),
//!   `is_watertight` (closed, every edge in two faces, every vertex one fan),
//!   genus.
//! - [`operators`]: face/vertex areas and normals, [`cotan_laplacian`] (CSR),
//!   [`laplacian_and_mass`] (both in one pass), [`CotanAssembly`] (pattern
//!   reused across frames with the same faces), mass, angle defect, Gaussian and mean curvature, gradients, face
//!   quality, signed volume. Degenerate faces never produce NaN/inf.
//! - [`sparse`]: the [`CsrMatrix`] those operators return.
//! - [`hull`]: in-house 3-D quickhull, [`convex_hull_volume`].
//! - [`metrics`]: the spec's global metrics, [`Metric`], [`global_geometry`],
//!   canonical CSV columns [`ALL_COLUMNS`].
//! - [`shapes`]: analytic test meshes (icosphere, torus, open cylinder, cube,
//!   planar grid) for this and other crates' tests.

mod edges;
pub mod hull;
pub mod metrics;
pub mod operators;
pub mod shapes;
pub mod sparse;
pub mod topology;
mod trimesh;
pub mod vec3;

pub use hull::{ConvexHull, convex_hull, convex_hull_volume};
pub use metrics::{ALL_COLUMNS, GlobalGeometry, Metric, global_geometry, selected_columns};
pub use operators::{
    CotanAssembly, OperatorError, angle_defect, area, corner_angles, cotan_laplacian, face_areas, face_gradient,
    face_normals, face_quality, gaussian_curvature, laplacian_and_mass, mass_matrix, mean_curvature, mean_curvature_normal,
    signed_volume, vertex_areas, vertex_gradient, vertex_normals,
};
pub use sparse::{CsrMatrix, SparseError};
pub use topology::Topology;
pub use trimesh::{MeshError, TriMesh};
