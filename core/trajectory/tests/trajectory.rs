#![allow(clippy::unwrap_used)]

use dynmesh_mesh::TriMesh;
use dynmesh_report::{NpyArray, read_npz};
use dynmesh_trajectory::{
    Column, FieldData, FrameFormat, MetricsWriter, PointField, STL_ORDER_KEY, TrajectoryError, fields_path, frame_path,
    load_frame, load_trajectory, read_metrics, write_frame,
};

/// Values that only survive a bit-exact round trip.
fn tricky(i: usize) -> f64 {
    match i % 7 {
        0 => 1.0 / 3.0,
        1 => 0.1 + 0.2,
        2 => -0.0,
        3 => 1e-300 * (i as f64),
        4 => f64::MAX / (i as f64 + 1.0),
        5 => -(2.0f64.sqrt()) * i as f64,
        _ => 5e-324,
    }
}

fn mesh() -> TriMesh {
    dynmesh_mesh::shapes::icosphere(2, 1.0)
}

fn fields(m: &TriMesh, k: usize) -> Vec<PointField> {
    let n = m.n_vertices();
    vec![
        PointField::scalar("concentration", (0..n).map(|i| tricky(i + k)).collect()),
        PointField::scalar("mean_curvature", (0..n).map(|i| i as f64 + 0.5 + k as f64).collect()),
        PointField::vector("velocity", (0..n).map(|i| [tricky(i), tricky(i + 1), tricky(i + 2 + k)]).collect()),
    ]
}

fn bits(f: &PointField) -> Vec<u64> {
    f.data.as_flat().iter().map(|v| v.to_bits()).collect()
}

fn assert_fields_bit_exact(got: &[PointField], want: &[PointField]) {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g.name, w.name);
        assert_eq!(g.data.components(), w.data.components(), "{}", g.name);
        assert_eq!(bits(g), bits(w), "{}", g.name);
    }
}

#[test]
fn round_trip_obj_ply_vtp_is_bit_exact() {
    let m = mesh();
    let f = fields(&m, 0);
    for format in [FrameFormat::Obj, FrameFormat::Ply, FrameFormat::Vtp] {
        let dir = tempfile::tempdir().unwrap();
        let written = write_frame(dir.path(), 7, &m, &f, &[format], true).unwrap();
        let frames = load_trajectory(dir.path(), Some(format)).unwrap();
        assert_eq!(frames.len(), 1);
        let fr = &frames[0];
        assert_eq!(fr.index, 7);
        assert_eq!(fr.time, None);
        assert_eq!(fr.path, frame_path(dir.path(), 7, format));
        assert_eq!(fr.mesh, m, "{format}");
        assert_fields_bit_exact(&fr.fields, &f);
        if format == FrameFormat::Vtp {
            assert_eq!(written, vec![dir.path().join("frame_0007.vtp")]);
            assert!(!fields_path(dir.path(), 7).exists(), "VTP needs no side-car");
        } else {
            assert_eq!(written, vec![frame_path(dir.path(), 7, format), dir.path().join("frame_0007_fields.npz")]);
        }
    }
}

#[test]
fn round_trip_stl_maps_fields_to_the_renumbered_vertices() {
    let m = mesh();
    let n = m.n_vertices();
    // A field that *is* the position: after the STL round trip it must still
    // match the vertex it is attached to (up to the f32 rounding of STL).
    let pos = PointField::vector("position", m.vertices().to_vec());
    let id = PointField::scalar("id", (0..n).map(|i| i as f64).collect());
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 0, &m, &[pos, id], &[FrameFormat::Stl], true).unwrap();
    let side = read_npz(&fields_path(dir.path(), 0)).unwrap();
    assert!(side.iter().any(|(k, _)| k == STL_ORDER_KEY), "icosphere numbering differs from STL's");
    let fr = load_trajectory(dir.path(), None).unwrap().remove(0);
    assert_eq!(fr.mesh.n_vertices(), n);
    assert_eq!(fr.mesh.n_faces(), m.n_faces());
    assert_eq!(fr.fields.len(), 2, "the numbering array is not a field");
    let p = fr.field("position").unwrap().as_vector().unwrap();
    let ids = fr.field("id").unwrap().as_scalar().unwrap();
    for (k, v) in fr.mesh.vertices().iter().enumerate() {
        for d in 0..3 {
            assert_eq!(v[d], f64::from(p[k][d] as f32), "vertex {k}");
        }
        // the id points at the original vertex, bit-exact values carried along
        let orig = m.vertices()[ids[k] as usize];
        assert_eq!(p[k], orig);
    }
}

#[test]
fn vtp_keeps_fields_inside_as_ascii_float64_point_data() {
    let m = mesh();
    let f = fields(&m, 0);
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 0, &m, &f, &[FrameFormat::Vtp], true).unwrap();
    let text = std::fs::read_to_string(dir.path().join("frame_0000.vtp")).unwrap();
    assert!(text.contains("<PointData Scalars=\"concentration\" Vectors=\"velocity\">"));
    assert!(text.contains("<DataArray type=\"Float64\" Name=\"concentration\" format=\"ascii\">"));
    assert!(text.contains("<DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">"));
    // shortest round-trip ({:?}) formatting
    assert!(text.contains(&format!("{:?}", 1.0f64 / 3.0)));
    let arrays = dynmesh_meshio::read_vtp_point_data(&dir.path().join("frame_0000.vtp")).unwrap();
    assert_eq!(arrays.len(), 3);
    assert_eq!((arrays[2].0.as_str(), arrays[2].1), ("velocity", 3));
}

#[test]
fn non_finite_field_values_round_trip_in_vtp_and_npz() {
    let m = mesh();
    let n = m.n_vertices();
    let vals: Vec<f64> = (0..n).map(|i| [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1.0][i % 4]).collect();
    let f = vec![PointField::scalar("gaussian_curvature", vals)];
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 0, &m, &f, &[FrameFormat::Vtp, FrameFormat::Obj], true).unwrap();
    for format in [FrameFormat::Vtp, FrameFormat::Obj] {
        let fr = load_trajectory(dir.path(), Some(format)).unwrap().remove(0);
        assert_fields_bit_exact(&fr.fields, &f);
    }
}

#[test]
fn side_car_is_numpy_shaped_float64_keyed_by_name() {
    let m = mesh();
    let n = m.n_vertices();
    let f = fields(&m, 0);
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 3, &m, &f, &[FrameFormat::Obj], true).unwrap();
    let bytes = std::fs::read(dir.path().join("frame_0003_fields.npz")).unwrap();
    assert_eq!(&bytes[..4], b"PK\x03\x04");
    let arrays = read_npz(&dir.path().join("frame_0003_fields.npz")).unwrap();
    let keys: Vec<&str> = arrays.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(keys, ["concentration", "mean_curvature", "velocity"]);
    assert!(matches!(&arrays[0].1, NpyArray::F64 { shape, .. } if shape == &[n]));
    assert!(matches!(&arrays[2].1, NpyArray::F64 { shape, .. } if shape == &[n, 3]));
    assert_eq!(arrays[2].1.as_f64().unwrap(), f[2].data.as_flat());
}

#[test]
fn several_formats_at_once() {
    let m = mesh();
    let f = fields(&m, 1);
    let dir = tempfile::tempdir().unwrap();
    let formats = FrameFormat::parse_list(["OBJ", "ply", "stl", "vtp", "obj"]).unwrap();
    assert_eq!(formats.len(), 4);
    let written = write_frame(dir.path(), 0, &m, &f, &formats, true).unwrap();
    let names: Vec<String> = written.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["frame_0000.obj", "frame_0000.ply", "frame_0000.stl", "frame_0000.vtp", "frame_0000_fields.npz"]);
    for format in [FrameFormat::Obj, FrameFormat::Ply, FrameFormat::Vtp] {
        let fr = load_trajectory(dir.path(), Some(format)).unwrap().remove(0);
        assert_eq!(fr.mesh, m);
        assert_fields_bit_exact(&fr.fields, &f);
    }
    // STL shares the side-car: same values, on its own numbering.
    let stl = load_trajectory(dir.path(), Some(FrameFormat::Stl)).unwrap().remove(0);
    assert_eq!(stl.fields.len(), 3);
    // None prefers VTP
    let any = load_trajectory(dir.path(), None).unwrap();
    assert_eq!(any[0].path.extension().unwrap(), "vtp");
}

#[test]
fn frames_are_sorted_by_index_not_by_name() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    for k in [10, 2, 0, 10000, 1] {
        write_frame(dir.path(), k, &m, &fields(&m, k), &[FrameFormat::Obj], true).unwrap();
    }
    assert!(dir.path().join("frame_10000.obj").exists());
    std::fs::write(dir.path().join("notes.txt"), "not a frame").unwrap();
    std::fs::write(dir.path().join("frame_0003.off"), "not ours").unwrap();
    let frames = load_trajectory(dir.path(), None).unwrap();
    let idx: Vec<usize> = frames.iter().map(|f| f.index).collect();
    assert_eq!(idx, [0, 1, 2, 10, 10000]);
    for fr in &frames {
        assert_fields_bit_exact(&fr.fields, &fields(&m, fr.index));
    }
}

#[test]
fn missing_side_car_gives_no_fields() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 0, &m, &fields(&m, 0), &[FrameFormat::Ply], true).unwrap();
    write_frame(dir.path(), 1, &m, &fields(&m, 1), &[FrameFormat::Ply], true).unwrap();
    std::fs::remove_file(fields_path(dir.path(), 1)).unwrap();
    let frames = load_trajectory(dir.path(), None).unwrap();
    assert_eq!(frames[0].fields.len(), 3);
    assert!(frames[1].fields.is_empty());
    assert_eq!(frames[1].mesh, m);
}

#[test]
fn store_fields_false_writes_geometry_only_and_removes_a_stale_side_car() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 0, &m, &fields(&m, 0), &[FrameFormat::Obj, FrameFormat::Vtp], true).unwrap();
    assert!(fields_path(dir.path(), 0).exists());
    let written = write_frame(dir.path(), 0, &m, &fields(&m, 0), &[FrameFormat::Obj, FrameFormat::Vtp], false).unwrap();
    assert_eq!(written.len(), 2);
    assert!(!fields_path(dir.path(), 0).exists());
    for format in [FrameFormat::Obj, FrameFormat::Vtp] {
        assert!(load_trajectory(dir.path(), Some(format)).unwrap()[0].fields.is_empty());
    }
    // no temporary files are left behind
    let names: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
}

#[test]
fn wrong_field_length_is_an_error_naming_the_field() {
    let m = mesh();
    let n = m.n_vertices();
    let dir = tempfile::tempdir().unwrap();
    let f = vec![PointField::scalar("tension", vec![0.0; n]), PointField::vector("velocity", vec![[0.0; 3]; n - 1])];
    for format in [FrameFormat::Obj, FrameFormat::Vtp] {
        let e = write_frame(dir.path(), 0, &m, &f, &[format], true).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(&e, TrajectoryError::Field { name, .. } if name == "velocity"), "{msg}");
        assert!(msg.contains("velocity") && msg.contains(&format!("{} vectors", n - 1)) && msg.contains("frame_0000"), "{msg}");
    }
    assert!(!frame_path(dir.path(), 0, FrameFormat::Obj).exists(), "nothing is written on error");
    // names
    let bad = |name: &str| {
        let f = vec![PointField::scalar(name, vec![0.0; n])];
        write_frame(dir.path(), 0, &m, &f, &[FrameFormat::Obj], true).unwrap_err().to_string()
    };
    assert!(bad("").contains("empty"));
    assert!(bad("a/b").contains("separator"));
    assert!(bad(STL_ORDER_KEY).contains("reserved"));
    let dup = vec![PointField::scalar("c", vec![0.0; n]), PointField::scalar("c", vec![0.0; n])];
    assert!(write_frame(dir.path(), 0, &m, &dup, &[FrameFormat::Vtp], true).unwrap_err().to_string().contains("two fields"));
    assert!(write_frame(dir.path(), 0, &m, &[], &[], true).is_err());
    // with store_fields = false the fields are not looked at
    write_frame(dir.path(), 0, &m, &f, &[FrameFormat::Obj], false).unwrap();
}

#[test]
fn corrupt_side_car_is_an_error_naming_the_file() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 0, &m, &fields(&m, 0), &[FrameFormat::Obj], true).unwrap();
    let npz = fields_path(dir.path(), 0);
    let mut bytes = std::fs::read(&npz).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xFF;
    std::fs::write(&npz, &bytes).unwrap();
    let e = load_trajectory(dir.path(), None).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("frame_0000_fields.npz"), "{msg}");
    assert_eq!(e.path(), Some(npz.as_path()));
    // garbage
    std::fs::write(&npz, b"definitely not a zip").unwrap();
    let msg = load_trajectory(dir.path(), None).unwrap_err().to_string();
    assert!(msg.contains("frame_0000_fields.npz") && msg.contains("not a ZIP"), "{msg}");
    // truncated
    std::fs::write(&npz, &bytes[..bytes.len() - 30]).unwrap();
    assert!(load_trajectory(dir.path(), None).unwrap_err().to_string().contains("frame_0000_fields.npz"));
}

#[test]
fn side_car_that_does_not_fit_the_mesh_is_an_error() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 0, &m, &fields(&m, 0), &[FrameFormat::Obj], true).unwrap();
    // replace the geometry with a smaller mesh, keep the old side-car
    let small = dynmesh_mesh::shapes::icosphere(1, 1.0);
    std::fs::write(frame_path(dir.path(), 0, FrameFormat::Obj), dynmesh_meshio::encode_obj(&small)).unwrap();
    let msg = load_trajectory(dir.path(), None).unwrap_err().to_string();
    assert!(msg.contains("frame_0000_fields.npz") && msg.contains("concentration") && msg.contains("frame_0000.obj"), "{msg}");
}

#[test]
fn no_frames_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let e = load_trajectory(dir.path(), None).unwrap_err();
    assert!(matches!(e, TrajectoryError::NoFrames { .. }));
    assert!(e.to_string().contains("no frames found"), "{e}");
    let m = mesh();
    write_frame(dir.path(), 0, &m, &[], &[FrameFormat::Obj], true).unwrap();
    let msg = load_trajectory(dir.path(), Some(FrameFormat::Vtp)).unwrap_err().to_string();
    assert!(msg.contains("frame_XXXX.vtp") && msg.contains("obj"), "{msg}");
    let msg = load_trajectory(&dir.path().join("missing"), None).unwrap_err().to_string();
    assert!(msg.contains("missing") && msg.contains("cannot list folder"), "{msg}");
}

#[test]
fn corrupt_geometry_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("frame_0000.vtp"), "<VTKFile type=\"PolyData\"><PolyData>").unwrap();
    let msg = load_trajectory(dir.path(), None).unwrap_err().to_string();
    assert!(msg.contains("frame_0000.vtp"), "{msg}");
}

#[test]
fn duplicate_indices_are_an_error() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 1, &m, &[], &[FrameFormat::Obj], false).unwrap();
    std::fs::copy(frame_path(dir.path(), 1, FrameFormat::Obj), dir.path().join("frame_1.obj")).unwrap();
    let msg = load_trajectory(dir.path(), None).unwrap_err().to_string();
    assert!(msg.contains("frame 1 is stored twice"), "{msg}");
}

#[test]
fn format_names() {
    assert_eq!("VtP".parse::<FrameFormat>().unwrap(), FrameFormat::Vtp);
    assert_eq!(" stl ".parse::<FrameFormat>().unwrap(), FrameFormat::Stl);
    let e = "vtk".parse::<FrameFormat>().unwrap_err().to_string();
    assert!(e.contains("'vtk'") && e.contains("obj, ply, stl, vtp"), "{e}");
    assert_eq!(FrameFormat::Ply.extension(), "ply");
    assert_eq!(FrameFormat::Obj.to_string(), "obj");
    assert!(FrameFormat::Stl.is_geometry_only() && !FrameFormat::Vtp.is_geometry_only());
    assert!(FrameFormat::parse_list(["obj", "png"]).is_err());
}

#[test]
fn load_frame_reads_one_file() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    write_frame(dir.path(), 12, &m, &fields(&m, 0), &[FrameFormat::Obj], true).unwrap();
    let fr = load_frame(&dir.path().join("frame_0012.obj")).unwrap();
    assert_eq!(fr.index, 12);
    assert_fields_bit_exact(&fr.fields, &fields(&m, 0));
    assert!(load_frame(&dir.path().join("mesh.obj")).is_err());
}

#[test]
fn metrics_writer_appends_and_reopens() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run").join("metrics.csv");
    let cols = vec![Column::float("Time"), Column::float("Area"), Column::integer("N_vertices")];
    let mut w = MetricsWriter::create_columns(&path, cols.clone()).unwrap();
    w.write_row(&[0.0, 12.566370614359172, 642.0]).unwrap();
    w.write_row(&[0.1, f64::NAN, 642.0]).unwrap();
    // every row is on disk as soon as it is written
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "Time,Area,N_vertices\n0.0,12.566370614359172,642\n0.1,nan,642\n");
    assert!(w.write_row(&[1.0]).unwrap_err().to_string().contains("1 values for 3 columns"));
    drop(w);
    // a row cut off by a crash is dropped on reopen
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str("0.2,12.5");
    std::fs::write(&path, text).unwrap();
    let mut w = MetricsWriter::append_columns(&path, cols).unwrap();
    assert_eq!(w.rows(), 2);
    w.write_row(&[0.30000000000000004, 1e-7, 700.0]).unwrap();
    assert_eq!(w.rows(), 3);
    drop(w);
    let (names, rows) = read_metrics(&path).unwrap();
    assert_eq!(names, ["Time", "Area", "N_vertices"]);
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[2], vec![0.30000000000000004, 1e-7, 700.0]);
    assert!(rows[1][1].is_nan());
    // the header must match
    let e = MetricsWriter::append(&path, &["Time", "Volume"]).unwrap_err().to_string();
    assert!(e.contains("metrics.csv") && e.contains("Volume"), "{e}");
    // a missing file is created with its header
    let fresh = dir.path().join("new.csv");
    let mut w = MetricsWriter::append(&fresh, &["time", "a,b"]).unwrap();
    w.write_row(&[1.5, f64::INFINITY]).unwrap();
    assert_eq!(std::fs::read_to_string(&fresh).unwrap(), "time,\"a,b\"\n1.5,inf\n");
    assert_eq!(read_metrics(&fresh).unwrap().0, ["time", "a,b"]);
    assert!(MetricsWriter::create(&fresh, &["x", "x"]).is_err());
}

#[test]
fn malformed_metrics_name_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("metrics.csv");
    std::fs::write(&path, "Time,Area\n0.0,1.0\n0.1,abc\n").unwrap();
    let e = read_metrics(&path).unwrap_err().to_string();
    assert!(e.contains("metrics.csv: line 3") && e.contains("Area") && e.contains("abc"), "{e}");
    std::fs::write(&path, "Time,Area\n0.0\n").unwrap();
    assert!(read_metrics(&path).unwrap_err().to_string().contains("line 2"));
    std::fs::write(&path, "").unwrap();
    assert!(read_metrics(&path).unwrap_err().to_string().contains("empty"));
}

#[test]
fn frame_times_come_from_metrics_csv() {
    let m = mesh();
    let dir = tempfile::tempdir().unwrap();
    let mut w = MetricsWriter::create(&dir.path().join("metrics.csv"), &["Time", "Volume"]).unwrap();
    for k in 0..3 {
        write_frame(dir.path(), k * 5, &m, &fields(&m, k), &[FrameFormat::Vtp], true).unwrap();
        if k < 2 {
            w.write_row(&[0.25 * k as f64, 4.18]).unwrap();
        }
    }
    let frames = load_trajectory(dir.path(), None).unwrap();
    let times: Vec<Option<f64>> = frames.iter().map(|f| f.time).collect();
    assert_eq!(times, [Some(0.0), Some(0.25), None], "one metrics row per saved frame, in order");
    // lower-case `time` works too; no time column gives no times
    std::fs::write(dir.path().join("metrics.csv"), "step,time\n0,1.0\n1,2.0\n2,nan\n").unwrap();
    let times: Vec<Option<f64>> = load_trajectory(dir.path(), None).unwrap().iter().map(|f| f.time).collect();
    assert_eq!(times, [Some(1.0), Some(2.0), None]);
    std::fs::write(dir.path().join("metrics.csv"), "Area\n1.0\n").unwrap();
    assert!(load_trajectory(dir.path(), None).unwrap().iter().all(|f| f.time.is_none()));
}

#[test]
fn vector_fields_keep_their_kind() {
    let m = mesh();
    let n = m.n_vertices();
    let dir = tempfile::tempdir().unwrap();
    let f = vec![PointField::vector("velocity", (0..n).map(|i| [i as f64, -(i as f64), 0.5]).collect())];
    write_frame(dir.path(), 0, &m, &f, &[FrameFormat::Obj, FrameFormat::Vtp], true).unwrap();
    for format in [FrameFormat::Obj, FrameFormat::Vtp] {
        let fr = load_trajectory(dir.path(), Some(format)).unwrap().remove(0);
        assert!(matches!(&fr.fields[0].data, FieldData::Vector(v) if v.len() == n));
        assert_eq!(fr.fields, f);
    }
}
