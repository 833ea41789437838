//! The crate's error type. Every message names the element or the parameter
//! at fault.

/// Everything that can go wrong in this crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LandmarkError {
    /// A landmark value (config list or `landmark.npy`) has the wrong shape
    /// or a bad element; `path` names it, e.g. `landmarks[2][1]`.
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    /// A landmark index is not a vertex of its mesh.
    #[error(
        "landmarks of pair {pair} (T{pair:04}→T{next:04}): {path} = {index} is not a vertex of mesh {mesh} (frame T{frame:04}, {n_vertices} vertices)",
        next = pair + 1,
        frame = pair + usize::from(*mesh) - 1
    )]
    VertexOutOfRange {
        /// Pair index `p` (mesh 1 = frame `p`, mesh 2 = frame `p + 1`).
        pair: usize,
        /// Element path, e.g. `landmarks[3][0][1]`.
        path: String,
        /// 1 (source) or 2 (target).
        mesh: u8,
        index: u32,
        n_vertices: usize,
    },
    /// A `landmark_params` value is out of its range.
    #[error("landmark_params.{param}: {message}")]
    InvalidParameter {
        param: &'static str,
        message: String,
    },
    /// `match: 'identity'` between meshes of different sizes.
    #[error(
        "landmark_params.match = 'identity' pairs vertex i with vertex i and needs meshes with the same number of vertices (mesh 1 has {n1}, mesh 2 has {n2}); use 'hybrid' or 'extrinsic'"
    )]
    IdentityMismatch { n1: usize, n2: usize },
    /// `match: 'hybrid'` without descriptor rows.
    #[error(
        "landmark_params.match = 'hybrid' needs per-vertex descriptors of both meshes (none were given)"
    )]
    MissingDescriptors,
    /// An input array has the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    /// A NaN or an infinity in an input array.
    #[error("{what}: entry {index} is not finite ({value})")]
    NonFinite {
        what: &'static str,
        index: usize,
        value: f64,
    },
    /// A mesh that cannot carry landmarks (all vertices at one point, no edge).
    #[error("mesh {mesh}: {message}")]
    DegenerateMesh { mesh: u8, message: String },
    /// `landmark.npy` could not be read.
    #[error("{0}")]
    Read(String),
    /// A landmark-localised block whose energy is zero or not finite.
    #[error("the landmark-localised descriptors have zero or non-finite energy ({0})")]
    ZeroEnergy(f64),
}
