//! Mesh file readers and writers for dynmesh.
//!
//! **For**: loading the frames of a mesh sequence (OBJ, OFF, PLY, STL, VTK
//! XML PolyData `.vtp`, MATLAB `.mat` v5 and v7.3) into a
//! [`dynmesh_mesh::TriMesh`] *exactly as stored*: vertex order, duplicate
//! vertices, repeated faces and face orientation are kept; polygons are
//! fan-triangulated (v0, vi, vi+1). Indices in a [`TriMesh`] are 0-based;
//! coordinates are in the file's units. Writers for OBJ, PLY, STL and VTP,
//! natural ordering of frame file names ([`natural_cmp`]) and the `.mat` →
//! `.obj`/`.tiff` folder converter ([`convert::convert_mat_folder`]).
//!
//! **Not for**: mesh repair or cleaning (no welding of nearby vertices, no
//! removal of degenerate or repeated faces), materials, textures, normals,
//! colours, point clouds or volumetric meshes. STL stores no connectivity: its
//! reader shares only vertices with exactly equal coordinates (see [`stl`]).
//!
//! Every reader validates its input and returns a [`ReadError`] naming the
//! file and the line (text), byte offset (binary) or field (.mat, VTP); no
//! input makes it panic, hang or allocate more than the file can hold.

pub mod convert;
pub mod error;
pub mod mat;
pub mod natural;
pub mod obj;
pub mod off;
pub mod ply;
mod scalar;
pub mod stl;
mod text;
pub mod vtp;

use std::path::Path;

pub use dynmesh_mesh::TriMesh;
pub use error::{Location, ReadError, WriteError};
pub use mat::{read_mat, read_mat_bytes};
pub use natural::natural_cmp;
pub use obj::{encode_obj, read_obj, read_obj_bytes, write_obj};
pub use off::{read_off, read_off_bytes};
pub use ply::{PlyEncoding, encode_ply, read_ply, read_ply_bytes, write_ply};
pub use stl::{encode_stl, read_stl, read_stl_bytes, write_stl};
pub use vtp::{
    PointDataError, VtpPointArray, encode_vtp, encode_vtp_with_fields, read_vtp, read_vtp_bytes, read_vtp_point_data,
    read_vtp_point_data_bytes, read_vtp_with_point_data, read_vtp_with_point_data_bytes, write_vtp, write_vtp_with_fields,
};

/// Extensions [`read_mesh`] understands (lower case, without the dot).
pub const MESH_EXTENSIONS: &[&str] = &["obj", "off", "ply", "stl", "vtp", "mat"];

/// Extensions [`write_mesh`] can write.
pub const WRITE_EXTENSIONS: &[&str] = &["obj", "ply", "stl", "vtp"];

fn extension_lower(path: &Path) -> Option<String> {
    path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase)
}

/// True if the path's extension (case-insensitive) is one of [`MESH_EXTENSIONS`].
pub fn is_mesh_file(path: &Path) -> bool {
    extension_lower(path).is_some_and(|e| MESH_EXTENSIONS.contains(&e.as_str()))
}

pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>, ReadError> {
    std::fs::read(path).map_err(|source| ReadError::Io { path: path.to_path_buf(), source })
}

/// Reads a mesh, choosing the format by extension (case-insensitive):
/// obj, off, ply, stl, vtp, mat.
pub fn read_mesh(path: &Path) -> Result<TriMesh, ReadError> {
    let Some(ext) = extension_lower(path) else {
        return Err(ReadError::UnsupportedFormat { path: path.to_path_buf() });
    };
    let reader: fn(&[u8], &Path) -> Result<TriMesh, ReadError> = match ext.as_str() {
        "obj" => read_obj_bytes,
        "off" => read_off_bytes,
        "ply" => read_ply_bytes,
        "stl" => read_stl_bytes,
        "vtp" => read_vtp_bytes,
        "mat" => read_mat_bytes,
        _ => return Err(ReadError::UnsupportedFormat { path: path.to_path_buf() }),
    };
    let bytes = read_file(path)?;
    reader(&bytes, path)
}

/// Writes a mesh, choosing the format by extension (case-insensitive):
/// obj (text), ply (binary little endian), stl (binary), vtp (ASCII XML).
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<(), WriteError> {
    match extension_lower(path).as_deref() {
        Some("obj") => write_obj(path, mesh),
        Some("ply") => write_ply(path, mesh, PlyEncoding::BinaryLittleEndian),
        Some("stl") => write_stl(path, mesh),
        Some("vtp") => write_vtp(path, mesh),
        _ => Err(WriteError::UnsupportedFormat { path: path.to_path_buf() }),
    }
}
