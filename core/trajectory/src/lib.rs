//! # dynmesh-trajectory
//!
//! Simulation frames on disk, as the virtual lab saves them: a mesh plus
//! named per-vertex fields per saved step, and a `metrics.csv` with one row
//! of observables per saved frame.
//!
//! **For**: writing frame `k` of a run ([`write_frame`]) in one or several
//! formats at once (the lab's `save_formats`, see [`FrameFormat`]), appending
//! the metrics row of each frame as it is computed ([`MetricsWriter`]), and
//! reading a run folder back ([`load_trajectory`]): frames in index order,
//! with their fields and, from `metrics.csv`, their times.
//!
//! **Not for**: meshes with changing *connectivity* inside one file (each
//! frame is a separate file, so refinement between frames is fine), cell
//! (per-face) data, compressed archives (`np.savez_compressed`, compressed
//! VTP) or time-series containers (`.pvd`, XDMF).
//!
//! ## Layout of a run folder
//!
//! ```text
//! frame_0000.obj            geometry (OBJ / PLY / STL hold nothing else)
//! frame_0000_fields.npz     its point fields: np.load(f)["concentration"]
//! frame_0000.vtp            geometry + fields as <PointData> (ParaView)
//! frame_0001.obj …
//! metrics.csv               Time,Area,Volume,… one row per saved frame
//! ```
//!
//! File names are [`frame_stem`] (`frame_` and at least 4 digits). The
//! fields saved by the lab are scalars (`concentration`, every extra
//! species, `mean_curvature`, `gaussian_curvature`, `speed`,
//! `normal_velocity`, `active_tension`, `active_torque`, `tension`,
//! `normal_force`, `strain_rate`, `stimulus`, `reference_curvature`) and one
//! vector (`velocity`); this crate stores any [`PointField`] list.
//!
//! ## Precision
//!
//! OBJ and VTP write coordinates and VTP field values with the shortest
//! round-trip formatting, PLY binary doubles and the side-car float64: all
//! read back bit-exactly (NaN and ±∞ field values included — VTP writes such
//! an array in base64). STL stores `f32` coordinates and renumbers vertices
//! by first appearance; the side-car records that numbering so the fields of
//! an STL frame still land on the right vertices.
//!
//! ## Example
//!
//! ```
//! use dynmesh_trajectory::{FrameFormat, MetricsWriter, PointField, load_trajectory, write_frame};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let dir = tempfile::tempdir()?;
//! let mesh = dynmesh_mesh::shapes::icosphere(1, 1.0);
//! let n = mesh.n_vertices();
//! let formats = FrameFormat::parse_list(["obj", "vtp"])?;
//! let mut metrics = MetricsWriter::create(&dir.path().join("metrics.csv"), &["Time", "Area"])?;
//! for k in 0..3 {
//!     let fields = vec![
//!         PointField::scalar("concentration", vec![k as f64; n]),
//!         PointField::vector("velocity", vec![[0.0, 0.0, 1.0]; n]),
//!     ];
//!     write_frame(dir.path(), k, &mesh, &fields, &formats, true)?;
//!     metrics.write_row(&[0.1 * k as f64, 12.0])?;
//! }
//! let frames = load_trajectory(dir.path(), Some(FrameFormat::Obj))?;
//! assert_eq!(frames.len(), 3);
//! assert_eq!(frames[2].time, Some(0.2));
//! assert_eq!(frames[2].field("concentration").and_then(|f| f.as_scalar()), Some(&vec![2.0; n][..]));
//! # Ok(())
//! # }
//! ```
//!
//! Every error is a [`TrajectoryError`] naming the file (or folder) and what
//! is wrong; nothing read from disk makes the library panic.

mod error;
mod field;
mod format;
mod frame;
mod metrics;

pub use dynmesh_report::{Column, ColumnKind};
pub use error::TrajectoryError;
pub use field::{FieldData, PointField};
pub use format::FrameFormat;
pub use frame::{
    Frame, METRICS_FILE, STL_ORDER_KEY, fields_path, frame_files, frame_path, frame_stem, load_frame, load_trajectory,
    write_frame,
};
pub use metrics::{MetricsWriter, read_metrics};
