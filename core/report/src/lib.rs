//! dynmesh-report: the result files of an analysis.
//!
//! * [`csv`]: tables such as `Basic_Geometry/features_computed.csv`, written the
//!   way pandas reads them back (`nan`, `True`/`False`, integer columns without
//!   decimals, floats with shortest round-trip precision), and a reader for our
//!   own files.
//! * [`plot`]: PNG figures, e.g. `mesh_evolution_summary.png` (one panel per
//!   metric over the frames, red crosses on non-watertight frames of the
//!   volume-based panels), and a generic line plot.
//! * [`mod@heatmap`]: a matrix (e.g. a functional map) as a PNG heatmap with a
//!   colour bar.
//!
//! * [`npy`]: NumPy `.npy` files (numeric and pickled object arrays) read and
//!   write, and uncompressed `.npz` archives read and write.
//!
//! The library never prints; every error names the file it concerns.

pub mod csv;
pub mod heatmap;
pub mod npy;
mod pickle;
pub mod plot;

use std::path::{Path, PathBuf};

pub use csv::{Column, ColumnKind, Row, Table, read_table, write_table};
pub use heatmap::{ColorScale, HeatmapOptions, heatmap};
pub use npy::{
    NpyArray, NpyValueError, PyValue, read_npy, read_npy_bytes, read_npz, read_npz_bytes,
    write_npy, write_npy_f64, write_npy_i64, write_npz,
};
pub use plot::{Panel, Series, evolution_summary, line_plot};

/// Errors of this crate; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: line {line}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
    #[error("{}: drawing the plot failed: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    /// A `.npy` file that cannot be read; `offset` is the byte it concerns.
    #[error("{}: byte {offset}: {message}", path.display())]
    Npy {
        path: PathBuf,
        offset: usize,
        message: String,
    },
}

impl ReportError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
    pub(crate) fn invalid(path: &Path, message: impl Into<String>) -> Self {
        ReportError::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            ReportError::Io { path, .. }
            | ReportError::Parse { path, .. }
            | ReportError::Invalid { path, .. }
            | ReportError::Plot { path, .. }
            | ReportError::Npy { path, .. } => path,
        }
    }
}

/// Creates the parent directory of `path` when it has one.
pub(crate) fn create_parent(path: &Path) -> Result<(), ReportError> {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => {
            std::fs::create_dir_all(parent).map_err(|e| ReportError::io(path, e))
        }
        _ => Ok(()),
    }
}
