//! # dynmesh-graph
//!
//! Reeb graphs as data, independent of the mesh they came from:
//!
//! * the [`ReebGraph`] type (an undirected multigraph whose nodes carry a
//!   level `f_value`, a position and the mesh vertices they stand for);
//! * its node-link JSON form, what `networkx.node_link_graph` reads
//!   ([`write_json`], [`read_json`], module [`json`] for the format and the
//!   `"edges"` key choice);
//! * the spec's "Time Graph Analysis" ([`time_graph_analysis`]: sizes,
//!   Betti-1, LCC diameter, and Wasserstein / spectral / edit distances
//!   between consecutive frames);
//! * the spec's "Graph Similarity Metrics" ([`graph_similarity`],
//!   [`GraphMetric`]), as documented proxies, plus the extended persistence
//!   bottleneck distance ([`extended_persistence_bottleneck`]).
//!
//! Not for: building graphs from meshes (`dynmesh-reeb`), writing CSVs or
//! plots, or rendering (the engine and report crates). The library never
//! prints and never panics on malformed graphs (edges with out-of-range or
//! equal ends are ignored by the metrics; the JSON reader rejects them with
//! errors naming the file, node or edge and field). Everything is
//! deterministic: no clocks, no threads, ties broken by index.

mod assignment;
mod error;
mod ged;
mod graph;
pub mod json;
mod persistence;
mod similarity;
mod spectral;
mod structure;
mod time_analysis;

pub use error::GraphError;
pub use ged::{
    EXACT_GED_MAX_NODES, Ged, GedMethod, bipartite_ged, edit_path_cost, exact_ged,
    graph_edit_distance,
};
pub use graph::{ReebGraph, ReebNode};
pub use json::{from_node_link_json, read_json, to_node_link_json, write_json};
pub use persistence::{
    ExtendedDiagrams, Point, bottleneck_distance, extended_persistence,
    extended_persistence_bottleneck,
};
pub use similarity::{GraphMetric, Similarity, graph_similarity};
pub use spectral::{
    JACOBI_MAX_SWEEPS, JACOBI_TOLERANCE, laplacian, laplacian_spectrum, spectral_laplacian_distance,
};
pub use structure::{component_ids, degrees, lcc_diameter, wasserstein_1d};
pub use time_analysis::{TIME_COLUMNS, TimeAnalysis, time_graph_analysis};
