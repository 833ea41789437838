//! # dynmesh-reeb
//!
//! Scalar fields on one triangle mesh and the Reeb graphs they induce (the
//! spec's "Reeb Graph" section).
//!
//! What it is for: computing, for one frame, any of the spec's scalar fields
//! ([`ScalarField`], [`compute_field`]) with parameters already resolved to
//! concrete values, optional histogram equalisation ([`equalize_histogram`]),
//! and the Reeb graph of a field, binned ([`binned_reeb_graph`]) or exact
//! ([`exact_reeb_graph`]).
//!
//! What it is not for: resolving per-mesh parameter lists, `None` holes,
//! `'precomputed'` landmark files or `'mass_center'` (the engine does that,
//! using [`mass_center_vertex`]), reading meshes, writing graphs, or graph
//! metrics (see `dynmesh-graph`). Nothing here prints or logs: fallbacks are
//! reported in [`FieldResult::notes`].
//!
//! Modules:
//! - [`fields`]: the field catalogue, names, parameters and computation.
//! - [`geodesic`]: Dijkstra on the edge graph and the heat method.
//! - [`graph_build`]: binned Reeb graph; [`exact`]: exact PL Reeb graph.
//! - [`adjacency`]: CSR vertex adjacency used by both.

pub mod adjacency;
pub mod displacement;
pub mod equalize;
pub mod error;
pub mod exact;
pub mod fields;
pub mod geodesic;
pub mod graph_build;
pub mod harmonic;
mod pca;
pub mod spectral_fields;

pub use displacement::normal_displacement;
pub use equalize::equalize_histogram;
pub use error::{FieldError, ReebError};
pub use exact::exact_reeb_graph;
pub use fields::{
    Axis, FIELD_NAMES, FieldName, FieldParams, FieldResult, GeodesicSolver, HeatTime, LAST_VERTEX, ScalarField,
    compute_field, mass_center_vertex,
};
pub use geodesic::{dijkstra_distance, geodesic_distance, heat_method_distance};
pub use graph_build::{band_indices, binned_reeb_graph};
pub use harmonic::harmonic_field;
