//! Errors of this crate.

use std::path::PathBuf;

use dynmesh_report::ReportError;

/// Everything that can go wrong computing or writing the physical fields.
///
/// Errors about a map name the transition as `T0000_T0001` (frame of the
/// previous mesh, frame of the current mesh) when the frame indices are known
/// (sequence functions), or `prev → cur` for a lone [`crate::compute_transition`].
#[derive(Debug, thiserror::Error)]
pub enum FieldsError {
    /// `dt` is zero, negative, NaN or infinite.
    #[error("the time step dt must be finite and > 0, got {0}")]
    BadDt(f64),
    /// No mesh was given to a sequence function.
    #[error("the sequence has no frame")]
    EmptySequence,
    /// The number of maps is not the number of transitions.
    #[error(
        "{n_maps} point-to-point maps for {n_meshes} frames: one map per transition ({expected}) is needed"
    )]
    MapCount {
        n_meshes: usize,
        n_maps: usize,
        expected: usize,
    },
    /// The map does not have one entry per vertex of the current frame.
    #[error(
        "transition {transition}: the point-to-point map has {got} entries, the current frame has {expected} vertices"
    )]
    MapLength {
        transition: String,
        got: usize,
        expected: usize,
    },
    /// A map entry is not a vertex of the previous frame.
    #[error(
        "transition {transition}: point-to-point map entry {entry} is {value}, the previous frame has only {n_prev} vertices"
    )]
    MapEntry {
        transition: String,
        entry: usize,
        value: u32,
        n_prev: usize,
    },
    /// The displacement of the previous transition does not have one vector
    /// per vertex of the previous frame.
    #[error(
        "transition {transition}: the previous displacement has {got} vectors, the previous frame has {expected} vertices"
    )]
    DisplacementLength {
        transition: String,
        got: usize,
        expected: usize,
    },
    /// A precomputed frame geometry does not belong to the mesh it is used with.
    #[error(
        "transition {transition}: the geometry has {got} vertices, the current frame has {expected}"
    )]
    GeometryMismatch {
        transition: String,
        got: usize,
        expected: usize,
    },
    /// A writer was given fields for a different number of frames.
    #[error("{} frames of fields for {meshes} meshes", frames)]
    FrameCount { meshes: usize, frames: usize },
    /// A per-vertex array handed to a writer does not match the mesh.
    #[error("{}: field '{field}' has {got} rows, the mesh has {expected} vertices", path.display())]
    FieldLength {
        path: PathBuf,
        field: String,
        got: usize,
        expected: usize,
    },
    /// A global-metrics CSV lacks a required column.
    #[error("{}: missing column '{column}'", path.display())]
    MissingColumn { path: PathBuf, column: String },
    /// A global-metrics CSV has no row to plot.
    #[error("{}: no transition rows", path.display())]
    NoRows { path: PathBuf },
    /// Reading or writing a result file failed (the error names the file).
    #[error(transparent)]
    Report(#[from] ReportError),
}
