//! The error type of this crate.

use dynmesh_mesh::MeshError;

/// Everything that can go wrong while preparing a mesh. Every message says
/// what is wrong and, where it helps, what to do about it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrepareError {
    /// Nothing usable is left once degenerate and repeated faces are removed.
    #[error("the mesh has no usable surface: {0}")]
    NoSurface(String),
    /// The requested vertex count is outside the supported range.
    #[error("target_vertices = {target} is out of range: it must be between {min} and {max}")]
    TargetOutOfRange {
        /// The value asked for.
        target: usize,
        /// Smallest supported value.
        min: usize,
        /// Largest supported value.
        max: usize,
    },
    /// An option has a value that cannot be used.
    #[error("invalid option {name} = {value}: {reason}")]
    InvalidOption {
        /// Option name, as in the spec.
        name: &'static str,
        /// The value given.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// `remesh` names no known method.
    #[error("unknown remesh method {0:?}: expected one of 'auto', 'acvd', 'implicit', 'none'")]
    UnknownMethod(String),
    /// The surface encloses no volume (flat, a doubled sheet, or a volume
    /// below `1e-9 · area^{3/2}`), so neither the outward orientation nor
    /// `R_eq` is defined.
    #[error(
        "the surface encloses no volume (signed volume {volume:e}); it cannot be oriented or normalised"
    )]
    NoVolume {
        /// The signed volume found, in the input's units cubed.
        volume: f64,
    },
    /// The repaired surface is still not closed and manifold and the chosen
    /// method keeps the connectivity.
    #[error(
        "the repaired surface is not closed and manifold ({boundary_edges} boundary edges, {nonmanifold_edges} non-manifold edges); use remesh='implicit' (or 'auto' with target_vertices) to rebuild it"
    )]
    NotWatertight {
        /// Edges with one face left.
        boundary_edges: usize,
        /// Edges with more than two faces left.
        nonmanifold_edges: usize,
    },
    /// A remeshing method could not produce a valid surface.
    #[error("{method} remeshing failed: {reason}")]
    RemeshFailed {
        /// The method name.
        method: &'static str,
        /// What went wrong.
        reason: String,
    },
    /// A mesh could not be built from the computed arrays (internal
    /// inconsistency reported rather than panicking).
    #[error("invalid mesh produced: {0}")]
    Mesh(String),
}

impl From<MeshError> for PrepareError {
    fn from(e: MeshError) -> Self {
        Self::Mesh(e.to_string())
    }
}
