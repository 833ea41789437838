//! Error types. Every message names the parameter at fault.

/// Errors of the scalar fields.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum FieldError {
    /// A vertex index parameter is outside the mesh.
    #[error("{param}: vertex {index} is out of range (the mesh has {n_vertices} vertices)")]
    VertexOutOfRange { param: &'static str, index: u64, n_vertices: usize },
    /// A parameter has an invalid value.
    #[error("{param}: {message}")]
    InvalidParameter { param: &'static str, message: String },
    /// The field name is not one of [`crate::FIELD_NAMES`].
    #[error("reeb_scalar: unknown scalar field '{name}'; valid names: {valid}")]
    UnknownField { name: String, valid: String },
    /// `normal_displacement` needs the point-to-point map from the previous frame.
    #[error(
        "reeb_scalar: 'normal_displacement' needs the point-to-point map from the previous frame: call `normal_displacement` with it"
    )]
    NeedsFunctionalMap,
    /// A field that needs the Laplace–Beltrami eigenpairs could not get them.
    #[error("reeb_scalar: '{field}' needs the spectral engine (Laplace–Beltrami eigenpairs): {message}")]
    Spectral { field: &'static str, message: String },
    /// A sparse factorisation failed.
    #[error("{field}: the linear solve failed: {message}")]
    Solver { field: &'static str, message: String },
    /// A per-vertex input has the wrong length.
    #[error("{param}: expected {expected} values (one per vertex), got {got}")]
    Length { param: &'static str, expected: usize, got: usize },
}

/// Errors of the Reeb graph construction.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum ReebError {
    /// The field does not have one value per vertex.
    #[error("scalar field: expected {expected} values (one per vertex), got {got}")]
    FieldLength { expected: usize, got: usize },
    /// The field holds NaN or an infinity.
    #[error("scalar field: vertex {vertex} has a non-finite value ({value})")]
    NonFinite { vertex: usize, value: f64 },
    /// `bins` is zero.
    #[error("bins: must be at least 1 (got {0})")]
    Bins(usize),
    /// An internal consistency check failed (a bug; please report).
    #[error("exact Reeb graph: internal consistency check failed: {0}")]
    Internal(String),
}
