//! # dynmesh-remesh
//!
//! Mesh preparation for the virtual lab: the spec's `prepare_mesh` and
//! `to_physical_units`. A cell surface as read from a file (any triangle
//! soup) becomes a closed, manifold, outward-oriented surface with
//! isotropic, well-shaped triangles, a chosen number of vertices and the
//! equivalent-sphere radius `R_eq = (3V/4π)^{1/3} = 1`, together with the
//! map back to the original units.
//!
//! ```no_run
//! use dynmesh_remesh::{PrepareOptions, RemeshMethod, prepare_mesh};
//! # fn demo(mesh: &dynmesh_mesh::TriMesh) -> Result<(), dynmesh_remesh::PrepareError> {
//! let opts = PrepareOptions { target_vertices: Some(2562), remesh: "auto".parse()?, ..Default::default() };
//! let prepared = prepare_mesh(mesh, &opts)?;
//! for line in prepared.report.lines() {
//!     println!("{line}");
//! }
//! let physical = prepared.to_physical_units(prepared.mesh.vertices());
//! # let _ = (physical, RemeshMethod::Acvd); Ok(()) }
//! ```
//!
//! Conventions: faces counter-clockwise seen from outside (normals outward,
//! signed volume > 0); triangle quality `q_f = 4√3 A_f / Σ|e|²` (1 for an
//! equilateral triangle — the spec's definition, which is not the `2r/R` of
//! `dynmesh_mesh::face_quality`); simulation units
//! `simulated = (physical − center) · scale` with `scale = 1/R_eq` and
//! `center` the volume centroid ([`Normalization`]).
//!
//! Modules (the building blocks are public and usable on their own):
//! - [`repair`](mod@repair): [`repair()`] — weld identical vertices, drop
//!   degenerate and duplicate faces, cut non-manifold edges and vertices,
//!   orient consistently, fill holes, orient outward;
//!   [`keep_largest_component`].
//! - [`acvd`]: [`remesh_acvd`] — approximated centroidal Voronoi clustering
//!   (Valette/pyacvd) with dual triangulation; needs a closed manifold
//!   (repairs the input first), preserves the topology or fails.
//! - [`implicit`]: [`remesh_implicit`] — robust inside test on a grid,
//!   signed distance, marching cubes, largest component; works on holey or
//!   non-manifold input but may lose features thinner than the grid.
//! - [`relax`](mod@relax): [`relax()`] / [`relax_onto`] — tangential
//!   smoothing with edge flips, projected back onto the reference surface.
//! - [`prepare`]: [`prepare_mesh`], [`PreparedMesh`], [`PrepareReport`].
//! - [`options`]: [`PrepareOptions`] (spec defaults), [`RemeshMethod`].
//! - [`normalize`]: [`Normalization`] (`to_physical_units`,
//!   `to_simulation_units`).
//! - [`bvh`]: [`SurfaceProjector`], closest points on a triangle mesh.
//! - [`geom`]: [`face_quality`] (the spec's `q_f`), [`QualityStats`].
//!
//! Pipeline of [`prepare_mesh`]: [`repair()`] → keep the largest component →
//! remesh → [`relax_onto`] the repaired surface → check the orientation →
//! normalise. `remesh = 'auto'` uses ACVD when the repaired input is a
//! closed manifold (always the case after a successful repair) and falls
//! back to the implicit remesher when it is not, or when ACVD cannot give a
//! closed manifold of the input's Euler characteristic within 10 % of the
//! target (targets too coarse for thin parts); the fallback is recorded in
//! [`PrepareReport::notes`]. Relaxation stops as soon as every face has
//! `q_f ≥ min_quality` (the spec's semantics), so well-shaped remeshes get
//! few or no iterations; when the target is not reached the report says so
//! ([`PrepareReport::quality_target_met`]).
//!
//! What it is not: a general-purpose remesher for open surfaces (the
//! results are always closed; open input is closed by hole filling or by the
//! implicit remesher), a feature-preserving remesher (sharp creases are
//! rounded by ACVD and the implicit grid), nor a mesh reader (see
//! `dynmesh-meshio`). [`prepare_mesh`] keeps only the largest component of
//! an input with several.
//! No function panics on bad input: every failure is a [`PrepareError`].

// Index loops over parallel per-vertex / per-face arrays are the clearest
// form for this numeric code.
#![allow(clippy::needless_range_loop)]

pub mod acvd;
pub mod bvh;
mod cleanup;
pub mod error;
pub mod geom;
pub mod implicit;
pub mod normalize;
pub mod options;
pub mod prepare;
pub mod relax;
pub mod repair;

pub use acvd::{AcvdReport, remesh_acvd, remesh_acvd_with_report};
pub use bvh::{Closest, SurfaceProjector};
pub use error::PrepareError;
pub use geom::{QualityStats, face_quality};
pub use implicit::remesh_implicit;
pub use normalize::Normalization;
pub use options::{MAX_TARGET_VERTICES, MIN_TARGET_VERTICES, PrepareOptions, RemeshMethod};
pub use prepare::{PrepareReport, PreparedMesh, prepare_mesh};
pub use relax::{RelaxReport, relax, relax_onto};
pub use repair::{RepairReport, keep_largest_component, repair};
