//! The error type of the crate: every variant names the file or folder it
//! concerns and what is wrong.

use std::path::PathBuf;

/// Why a frame, a trajectory or a metrics file could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// A file or folder could not be read, written, renamed or listed.
    #[error("{}: {action}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What was being done (`cannot write file`, `cannot list folder`, …).
        action: &'static str,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A mesh file could not be read (the message names the file and where).
    #[error(transparent)]
    MeshRead(#[from] dynmesh_meshio::ReadError),
    /// A `.npz` side-car could not be read or written (names the file).
    #[error(transparent)]
    Npz(#[from] dynmesh_report::ReportError),
    /// A format name that is not one of `obj`, `ply`, `stl`, `vtp`.
    #[error("unknown frame format '{name}' (valid formats: obj, ply, stl, vtp)")]
    UnknownFormat {
        /// The name as given.
        name: String,
    },
    /// A point field that cannot be written or that does not fit the mesh.
    #[error("{}: field '{name}': {message}", path.display())]
    Field {
        /// The frame (or side-car) file concerned.
        path: PathBuf,
        /// The field's name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A folder without any `frame_XXXX.<ext>` file of the requested format.
    #[error("{}: no frames found ({expected})", dir.display())]
    NoFrames {
        /// The folder searched.
        dir: PathBuf,
        /// What was looked for, e.g. `no frame_XXXX.vtp file`.
        expected: String,
    },
    /// A file whose content does not make sense as part of a trajectory.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A malformed `metrics.csv` line.
    #[error("{}: line {line}: {message}", path.display())]
    Metrics {
        /// The CSV file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

impl TrajectoryError {
    pub(crate) fn io(path: impl Into<PathBuf>, action: &'static str, source: std::io::Error) -> Self {
        TrajectoryError::Io { path: path.into(), action, source }
    }

    pub(crate) fn invalid(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        TrajectoryError::Invalid { path: path.into(), message: message.into() }
    }

    pub(crate) fn field(path: impl Into<PathBuf>, name: &str, message: impl Into<String>) -> Self {
        TrajectoryError::Field { path: path.into(), name: name.to_string(), message: message.into() }
    }

    /// The file or folder the error is about.
    pub fn path(&self) -> Option<&std::path::Path> {
        match self {
            TrajectoryError::Io { path, .. }
            | TrajectoryError::Field { path, .. }
            | TrajectoryError::Invalid { path, .. }
            | TrajectoryError::Metrics { path, .. } => Some(path),
            TrajectoryError::NoFrames { dir, .. } => Some(dir),
            TrajectoryError::MeshRead(e) => Some(e.path()),
            TrajectoryError::Npz(e) => Some(e.path()),
            TrajectoryError::UnknownFormat { .. } => None,
        }
    }
}
