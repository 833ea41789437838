//! Writing one frame and reading a trajectory back.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use dynmesh_mesh::TriMesh;
use dynmesh_meshio::PlyEncoding;
use dynmesh_report::NpyArray;

use crate::metrics::read_metrics;
use crate::{FieldData, FrameFormat, PointField, TrajectoryError};

/// Side-car key of the STL vertex numbering (see [`write_frame`]); field
/// names may not use it.
pub const STL_ORDER_KEY: &str = "__stl_vertex_order__";

/// The metrics file [`load_trajectory`] reads the frame times from.
pub const METRICS_FILE: &str = "metrics.csv";

/// The file stem of frame `index`: `frame_0000`, `frame_0042`, `frame_12345`
/// (4 digits, more when needed).
pub fn frame_stem(index: usize) -> String {
    format!("frame_{index:04}")
}

/// `dir/frame_XXXX.<ext>`.
pub fn frame_path(dir: &Path, index: usize, format: FrameFormat) -> PathBuf {
    dir.join(format!("{}.{}", frame_stem(index), format.extension()))
}

/// `dir/frame_XXXX_fields.npz`, the side-car of the geometry-only formats.
pub fn fields_path(dir: &Path, index: usize) -> PathBuf {
    dir.join(format!("{}_fields.npz", frame_stem(index)))
}

/// Writes `bytes` to a temporary name next to `path`, then renames it, so an
/// interrupted write never leaves a truncated frame under the final name.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrajectoryError> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes).map_err(|e| TrajectoryError::io(&tmp, "cannot write file", e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        TrajectoryError::io(path, "cannot move the written file into place", e)
    })
}

/// Checks names (non-empty, unique, no path separators or control
/// characters, not [`STL_ORDER_KEY`]) and lengths (one entry per vertex).
fn validate_fields(frame: &Path, mesh: &TriMesh, fields: &[PointField]) -> Result<(), TrajectoryError> {
    let n = mesh.n_vertices();
    for (k, f) in fields.iter().enumerate() {
        let bad_name = |m: &str| Err(TrajectoryError::field(frame, &f.name, m));
        if f.name.is_empty() {
            return bad_name("the name is empty");
        }
        if f.name.contains(['/', '\\']) || f.name.chars().any(char::is_control) {
            return bad_name("the name contains a path separator or a control character");
        }
        if f.name == STL_ORDER_KEY {
            return bad_name("the name is reserved for the STL vertex numbering");
        }
        if fields.get(..k).unwrap_or_default().iter().any(|g| g.name == f.name) {
            return bad_name("two fields have this name");
        }
        if f.len() != n {
            let what = if f.data.components() == 1 { "values" } else { "vectors" };
            return Err(TrajectoryError::field(frame, &f.name, format!("{} {what}, but the mesh has {n} vertices", f.len())));
        }
    }
    Ok(())
}

/// The vertex numbering the STL reader will produce: for each vertex it
/// creates (first appearance in face order, corners with equal `f32`
/// coordinates shared), the mesh vertex it comes from. `None` when that is
/// the mesh's own numbering.
fn stl_vertex_order(mesh: &TriMesh) -> Option<Vec<i64>> {
    let key = |p: [f64; 3]| p.map(|c| (f64::from(c as f32) + 0.0).to_bits());
    let mut seen: HashMap<[u64; 3], ()> = HashMap::with_capacity(mesh.n_vertices());
    let mut order = Vec::with_capacity(mesh.n_vertices());
    let vertices = mesh.vertices();
    for f in mesh.faces() {
        for &v in f {
            let Some(&p) = vertices.get(v as usize) else { continue };
            if seen.insert(key(p), ()).is_none() {
                order.push(i64::from(v));
            }
        }
    }
    let identity = order.len() == mesh.n_vertices() && order.iter().enumerate().all(|(k, &v)| v == k as i64);
    (!identity).then_some(order)
}

/// Writes frame `index` of a trajectory into `dir` (created if needed).
///
/// * One `frame_XXXX.<ext>` per format in `formats` (duplicates ignored):
///   OBJ text, binary PLY (doubles), binary STL (`f32`), ASCII VTP.
/// * When `store_fields` is true and `fields` is not empty:
///   - VTP files get the fields as `<PointData>` Float64 arrays
///     (`NumberOfComponents="3"` for vectors), readable by ParaView;
///   - if a geometry-only format (OBJ, PLY, STL) is among `formats`,
///     `frame_XXXX_fields.npz` holds one float64 array per field, keyed by
///     the field name, shape `(n,)` for scalars and `(n, 3)` for vectors, in
///     the mesh's vertex order (`np.load(f)["concentration"]`). With STL, whose
///     reader renumbers vertices by first appearance, the side-car also holds
///     an int64 array [`STL_ORDER_KEY`] (the mesh vertex of each STL vertex)
///     unless that numbering is the mesh's own.
/// * Otherwise no side-car is written and a stale `frame_XXXX_fields.npz`
///   from an earlier run is removed when a geometry-only format is written,
///   so that it is never read back with the new geometry.
///
/// Field names must be non-empty, unique, free of `/`, `\` and control
/// characters; every field must have one value (or vector) per vertex: the
/// error names the field. Every file is written under a temporary name and
/// renamed, so an interrupted run leaves no truncated frame. Returns the
/// written paths: the geometry files in `formats` order, then the side-car.
pub fn write_frame(
    dir: &Path,
    index: usize,
    mesh: &TriMesh,
    fields: &[PointField],
    formats: &[FrameFormat],
    store_fields: bool,
) -> Result<Vec<PathBuf>, TrajectoryError> {
    let stem = dir.join(frame_stem(index));
    let mut unique: Vec<FrameFormat> = Vec::with_capacity(formats.len());
    for &f in formats {
        if !unique.contains(&f) {
            unique.push(f);
        }
    }
    if unique.is_empty() {
        return Err(TrajectoryError::invalid(&stem, "no output format given (expected some of obj, ply, stl, vtp)"));
    }
    let store = store_fields && !fields.is_empty();
    if store {
        validate_fields(&stem, mesh, fields)?;
    }
    std::fs::create_dir_all(dir).map_err(|e| TrajectoryError::io(dir, "cannot create folder", e))?;

    let mut written = Vec::with_capacity(unique.len() + 1);
    let geometry_only = unique.iter().any(|f| f.is_geometry_only());
    let side_car = fields_path(dir, index);
    // The side-car goes first: a geometry file on disk implies its fields are.
    if geometry_only && store {
        let mut arrays: Vec<(String, NpyArray)> = fields
            .iter()
            .map(|f| {
                let shape = match f.data {
                    FieldData::Scalar(_) => vec![f.len()],
                    FieldData::Vector(_) => vec![f.len(), 3],
                };
                (f.name.clone(), NpyArray::F64 { shape, data: f.data.as_flat().to_vec() })
            })
            .collect();
        if unique.contains(&FrameFormat::Stl)
            && let Some(order) = stl_vertex_order(mesh)
        {
            arrays.push((STL_ORDER_KEY.to_string(), NpyArray::I64 { shape: vec![order.len()], data: order }));
        }
        let refs: Vec<(&str, &NpyArray)> = arrays.iter().map(|(k, a)| (k.as_str(), a)).collect();
        let bytes = dynmesh_report::npy::npz_bytes(&refs).map_err(|m| TrajectoryError::invalid(&side_car, m))?;
        write_atomic(&side_car, &bytes)?;
    } else if geometry_only {
        match std::fs::remove_file(&side_car) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(TrajectoryError::io(&side_car, "cannot remove the stale side-car", e)),
        }
    }

    for format in unique {
        let path = frame_path(dir, index, format);
        let bytes = match format {
            FrameFormat::Obj => dynmesh_meshio::encode_obj(mesh),
            FrameFormat::Ply => dynmesh_meshio::encode_ply(mesh, PlyEncoding::BinaryLittleEndian),
            FrameFormat::Stl => {
                if u32::try_from(mesh.n_faces()).is_err() {
                    return Err(TrajectoryError::invalid(&path, "too many faces for binary STL"));
                }
                dynmesh_meshio::encode_stl(mesh)
            }
            FrameFormat::Vtp if store => {
                let arrays: Vec<(&str, usize, &[f64])> =
                    fields.iter().map(|f| (f.name.as_str(), f.data.components(), f.data.as_flat())).collect();
                dynmesh_meshio::encode_vtp_with_fields(mesh, &arrays)
                    .map_err(|e| TrajectoryError::field(&path, &e.name, e.message))?
            }
            FrameFormat::Vtp => dynmesh_meshio::encode_vtp(mesh),
        };
        write_atomic(&path, &bytes)?;
        written.push(path);
    }
    if geometry_only && store {
        written.push(side_car);
    }
    Ok(written)
}

/// One saved frame, read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The frame number in the file name (`frame_0042` → 42).
    pub index: usize,
    /// The simulation time, from the `Time` (or `time`) column of the
    /// folder's `metrics.csv` (row k ↔ k-th frame in index order); `None`
    /// without such a file, column or row, or for a `nan` entry.
    pub time: Option<f64>,
    /// The geometry, vertex order as stored.
    pub mesh: TriMesh,
    /// The point fields: from the VTP file, or from the `_fields.npz`
    /// side-car (empty when there is none).
    pub fields: Vec<PointField>,
    /// The geometry file.
    pub path: PathBuf,
}

impl Frame {
    /// The field named `name`.
    pub fn field(&self, name: &str) -> Option<&PointField> {
        self.fields.iter().find(|f| f.name == name)
    }
}

/// Splits `frame_0042.vtp` into (42, Vtp); `None` for any other name.
fn parse_frame_name(name: &str) -> Option<(usize, FrameFormat)> {
    let (stem, ext) = name.rsplit_once('.')?;
    let format = match ext.to_ascii_lowercase().as_str() {
        "obj" => FrameFormat::Obj,
        "ply" => FrameFormat::Ply,
        "stl" => FrameFormat::Stl,
        "vtp" => FrameFormat::Vtp,
        _ => return None,
    };
    let digits = stem.strip_prefix("frame_")?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((digits.parse().ok()?, format))
}

/// The frame files of `dir`, sorted by index, in `format` or (when `None`) in
/// the first of VTP, OBJ, PLY, STL the folder has. Errors when the folder
/// cannot be listed, holds no such file, or holds two files for one index
/// (`frame_1.obj` and `frame_0001.obj`).
pub fn frame_files(dir: &Path, format: Option<FrameFormat>) -> Result<(FrameFormat, Vec<(usize, PathBuf)>), TrajectoryError> {
    let entries = std::fs::read_dir(dir).map_err(|e| TrajectoryError::io(dir, "cannot list folder", e))?;
    let mut found: Vec<(usize, FrameFormat, PathBuf)> = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| TrajectoryError::io(dir, "cannot list folder", e))?;
        let name = entry.file_name();
        let Some((index, f)) = name.to_str().and_then(parse_frame_name) else { continue };
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            continue;
        }
        found.push((index, f, entry.path()));
    }
    let chosen = match format {
        Some(f) => Some(f),
        None => FrameFormat::LOAD_PREFERENCE.into_iter().find(|f| found.iter().any(|(_, g, _)| g == f)),
    };
    let Some(chosen) = chosen else {
        return Err(TrajectoryError::NoFrames {
            dir: dir.to_path_buf(),
            expected: "no frame_XXXX.vtp, .obj, .ply or .stl file".into(),
        });
    };
    let others: Vec<&str> = FrameFormat::LOAD_PREFERENCE
        .iter()
        .filter(|&&f| f != chosen && found.iter().any(|(_, g, _)| *g == f))
        .map(|f| f.extension())
        .collect();
    let mut frames: Vec<(usize, PathBuf)> = found.into_iter().filter(|(_, f, _)| *f == chosen).map(|(i, _, p)| (i, p)).collect();
    if frames.is_empty() {
        let hint = if others.is_empty() { String::new() } else { format!("; the folder has {} frames", others.join(", ")) };
        return Err(TrajectoryError::NoFrames { dir: dir.to_path_buf(), expected: format!("no frame_XXXX.{chosen} file{hint}") });
    }
    frames.sort_by(|a, b| a.0.cmp(&b.0).then_with(|| a.1.cmp(&b.1)));
    if let Some(w) = frames.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(TrajectoryError::invalid(
            &w[1].1,
            format!("frame {} is stored twice (also as {})", w[0].0, w[0].1.display()),
        ));
    }
    Ok((chosen, frames))
}

/// Reads one frame file (`frame_XXXX.<ext>`): its geometry and its fields
/// (VTP point data, or the side-car next to it). `time` is `None`.
pub fn load_frame(path: &Path) -> Result<Frame, TrajectoryError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
    let Some((index, format)) = parse_frame_name(name) else {
        return Err(TrajectoryError::invalid(path, "not a frame file name (expected frame_XXXX.obj, .ply, .stl or .vtp)"));
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    read_frame(dir, index, format, path)
}

fn read_frame(dir: &Path, index: usize, format: FrameFormat, path: &Path) -> Result<Frame, TrajectoryError> {
    let (mesh, fields) = match format {
        FrameFormat::Vtp => {
            let (mesh, arrays) = dynmesh_meshio::read_vtp_with_point_data(path)?;
            // Arrays with other component counts (e.g. 2-D texture
            // coordinates added by another tool) have no FieldData form.
            let fields = arrays.into_iter().filter_map(|(name, c, v)| PointField::from_flat(name, c, v)).collect();
            (mesh, fields)
        }
        _ => {
            let mesh = dynmesh_meshio::read_mesh(path)?;
            let fields = read_side_car(&fields_path(dir, index), &mesh, path, format == FrameFormat::Stl)?;
            (mesh, fields)
        }
    };
    Ok(Frame { index, time: None, mesh, fields, path: path.to_path_buf() })
}

/// The fields of a side-car, checked against (and, for STL, renumbered to)
/// the geometry read from `geometry`. A missing side-car gives no fields.
fn read_side_car(npz: &Path, mesh: &TriMesh, geometry: &Path, stl: bool) -> Result<Vec<PointField>, TrajectoryError> {
    let bytes = match std::fs::read(npz) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(TrajectoryError::io(npz, "cannot read file", e)),
    };
    let arrays = dynmesh_report::read_npz_bytes(&bytes, npz)?;
    let n = mesh.n_vertices();
    let order: Option<Vec<usize>> = match arrays.iter().find(|(k, _)| k == STL_ORDER_KEY) {
        Some((_, a)) if stl => {
            let bad = |m: String| TrajectoryError::field(npz, STL_ORDER_KEY, m);
            let (Some(data), [len]) = (a.as_i64(), a.shape()) else {
                return Err(bad(format!("expected a 1-D int64 array, found {} of shape {:?}", a.dtype_name(), a.shape())));
            };
            if *len != n {
                return Err(bad(format!("{len} entries, but {} has {n} vertices", geometry.display())));
            }
            let order = data.iter().map(|&v| usize::try_from(v).map_err(|_| bad(format!("negative vertex {v}"))));
            Some(order.collect::<Result<_, _>>()?)
        }
        _ => None,
    };
    let mut fields = Vec::with_capacity(arrays.len());
    for (name, array) in arrays {
        if name == STL_ORDER_KEY {
            continue;
        }
        let shape = array.shape().to_vec();
        let values = array.to_f64_vec().ok_or_else(|| {
            TrajectoryError::field(npz, &name, format!("a {} array is not a numeric field", array.dtype_name()))
        })?;
        let (rows, components) = match shape.as_slice() {
            [r] => (*r, 1),
            [r, 3] => (*r, 3),
            _ => return Err(TrajectoryError::field(npz, &name, format!("shape {shape:?} is neither (n,) nor (n, 3)"))),
        };
        let values = match &order {
            Some(order) => {
                let mut out = Vec::with_capacity(n * components);
                for &v in order {
                    let src = values.get(v * components..(v + 1) * components).ok_or_else(|| {
                        TrajectoryError::field(npz, &name, format!("{rows} rows, but the STL numbering refers to vertex {v}"))
                    })?;
                    out.extend_from_slice(src);
                }
                out
            }
            None if rows != n => {
                return Err(TrajectoryError::field(
                    npz,
                    &name,
                    format!("{rows} rows, but {} has {n} vertices", geometry.display()),
                ));
            }
            None => values,
        };
        if let Some(f) = PointField::from_flat(name, components, values) {
            fields.push(f);
        }
    }
    Ok(fields)
}

/// The `Time` (or `time`) column of `dir/metrics.csv`; `None` when the file
/// or the column does not exist.
fn frame_times(dir: &Path) -> Result<Option<Vec<f64>>, TrajectoryError> {
    let path = dir.join(METRICS_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let (columns, rows) = read_metrics(&path)?;
    let Some(col) = columns.iter().position(|c| c == "Time").or_else(|| columns.iter().position(|c| c == "time")) else {
        return Ok(None);
    };
    Ok(Some(rows.iter().map(|r| r.get(col).copied().unwrap_or(f64::NAN)).collect()))
}

/// Reads every frame saved in `dir`, sorted by index (`frame_0002` before
/// `frame_0010`).
///
/// `format` picks the frame files; `None` takes the first of VTP, OBJ, PLY,
/// STL the folder has. Geometry is read with `dynmesh_meshio`; fields come
/// from the VTP point data (arrays with 1 or 3 components) or from the
/// `frame_XXXX_fields.npz` side-car (a missing side-car gives no fields; a
/// side-car that does not fit the mesh is an error naming it). When the
/// folder has a `metrics.csv` with a `Time` (or `time`) column, frame k (in
/// index order) gets the time of data row k.
///
/// Errors: the folder cannot be listed or has no frame of the format
/// ([`TrajectoryError::NoFrames`]), a frame or side-car is unreadable (the
/// error names the file), `metrics.csv` is malformed.
pub fn load_trajectory(dir: &Path, format: Option<FrameFormat>) -> Result<Vec<Frame>, TrajectoryError> {
    let (format, files) = frame_files(dir, format)?;
    let times = frame_times(dir)?;
    let mut frames = Vec::with_capacity(files.len());
    for (k, (index, path)) in files.into_iter().enumerate() {
        let mut frame = read_frame(dir, index, format, &path)?;
        frame.time = times.as_ref().and_then(|t| t.get(k).copied()).filter(|t| !t.is_nan());
        frames.push(frame);
    }
    Ok(frames)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn frame_names() {
        assert_eq!(frame_stem(0), "frame_0000");
        assert_eq!(frame_stem(42), "frame_0042");
        assert_eq!(frame_stem(12345), "frame_12345");
        assert_eq!(parse_frame_name("frame_0042.VTP"), Some((42, FrameFormat::Vtp)));
        assert_eq!(parse_frame_name("frame_12345.obj"), Some((12345, FrameFormat::Obj)));
        assert_eq!(parse_frame_name("frame_0042_fields.npz"), None);
        assert_eq!(parse_frame_name("frame_.obj"), None);
        assert_eq!(parse_frame_name("frame_-1.obj"), None);
        assert_eq!(parse_frame_name("frame_0001.off"), None);
        assert_eq!(parse_frame_name("frame_99999999999999999999999.obj"), None);
    }

    #[test]
    fn stl_order_follows_first_appearance() {
        let m = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[0, 1, 2]]).unwrap();
        assert_eq!(stl_vertex_order(&m), None);
        let m = TriMesh::new(vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], vec![[2, 0, 1]]).unwrap();
        assert_eq!(stl_vertex_order(&m), Some(vec![2, 0, 1]));
    }
}
