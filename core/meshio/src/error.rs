//! Error types of the readers and writers.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file an error was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// 1-based line number (text formats).
    Line(usize),
    /// 0-based byte offset (binary formats).
    Byte(u64),
    /// A named dataset, field or XML element (.mat, HDF5, VTP).
    Field(String),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(l) => write!(f, ":{l}"),
            Location::Byte(b) => write!(f, " (byte offset {b})"),
            Location::Field(name) => write!(f, " [{name}]"),
        }
    }
}

/// An error while reading a mesh file. Always names the file; parse errors
/// also name the line (text), byte offset (binary) or field (.mat, VTP).
///
/// Display reads like `model_3.obj:12: face index 0 is invalid (OBJ indices are 1-based)`.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The file could not be read from disk.
    #[error("{}: cannot read file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The extension is not one of [`crate::MESH_EXTENSIONS`].
    #[error("{}: unsupported mesh file extension (expected one of: obj, off, ply, stl, vtp, mat)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// The file content is malformed or unsupported.
    #[error("{}{location}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where in the file.
        location: Location,
        /// What is wrong, for a human.
        message: String,
    },
}

impl ReadError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            ReadError::Io { path, .. } | ReadError::UnsupportedFormat { path } | ReadError::Parse { path, .. } => path,
        }
    }

    /// Where in the file, for parse errors.
    pub fn location(&self) -> Option<&Location> {
        match self {
            ReadError::Parse { location, .. } => Some(location),
            _ => None,
        }
    }

    pub(crate) fn line(path: &Path, line: usize, message: impl Into<String>) -> Self {
        ReadError::Parse { path: path.to_path_buf(), location: Location::Line(line), message: message.into() }
    }

    pub(crate) fn byte(path: &Path, offset: u64, message: impl Into<String>) -> Self {
        ReadError::Parse { path: path.to_path_buf(), location: Location::Byte(offset), message: message.into() }
    }

    pub(crate) fn field(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        ReadError::Parse { path: path.to_path_buf(), location: Location::Field(field.into()), message: message.into() }
    }
}

/// An error while writing a mesh (or image) file.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The file could not be written.
    #[error("{}: cannot write file: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The extension is not one the writers support.
    #[error("{}: unsupported output extension (expected one of: obj, ply, stl, vtp)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
    /// The data cannot be represented in the format.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

impl WriteError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        WriteError::Io { path: path.to_path_buf(), source }
    }
}

/// Builds the mesh; converts a [`dynmesh_mesh::MeshError`] (should not happen
/// after the readers' own checks) into a [`ReadError`] at `location`.
pub(crate) fn build_mesh(
    path: &Path,
    location: Location,
    vertices: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
) -> Result<dynmesh_mesh::TriMesh, ReadError> {
    dynmesh_mesh::TriMesh::new(vertices, faces).map_err(|e| ReadError::Parse {
        path: path.to_path_buf(),
        location,
        message: e.to_string(),
    })
}
