//! Errors of the crate: reading and writing node-link JSON.

use std::path::PathBuf;

/// What can go wrong reading or writing a graph file. Every variant names the
/// source (`file`: a path, or `<json value>` for an in-memory document) and,
/// where it applies, the node or edge (its position in the array and its id)
/// and the field.
#[derive(Debug, thiserror::Error)]
pub enum GraphError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: not valid JSON: {source}", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// The document as a whole is malformed (not an object, no `nodes`, no
    /// edge list, or `edges` and `links` both present and different).
    #[error("{file}: {message}")]
    Document { file: String, message: String },
    /// A node entry is malformed.
    #[error("{file}: node {index} (id {id}): field `{field}`: {message}")]
    Node {
        file: String,
        /// Position in the `nodes` array.
        index: usize,
        /// The node's `id` as written (JSON text), or `?` when missing.
        id: String,
        field: &'static str,
        message: String,
    },
    /// An edge entry is malformed or refers to an unknown node.
    #[error("{file}: {list}[{index}]: field `{field}`: {message}")]
    Edge {
        file: String,
        /// `edges` or `links`.
        list: &'static str,
        index: usize,
        field: &'static str,
        message: String,
    },
}
