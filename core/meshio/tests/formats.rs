//! Readers parse known meshes exactly; writers round-trip; malformed input
//! gives errors naming the file and the location.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use dynmesh_meshio::*;

fn p(name: &str) -> &Path {
    Path::new(name)
}

/// Unit square split in two triangles, plus a pyramid apex.
fn small_mesh() -> TriMesh {
    TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.5, 0.5, 0.75]],
        vec![[0, 1, 2], [0, 2, 3], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]],
    )
    .unwrap()
}

/// A mesh with awkward floats, a repeated face and a duplicate vertex.
fn awkward_mesh() -> TriMesh {
    TriMesh::new(
        vec![
            [0.1, -0.2, 1e-300],
            [1.0 / 3.0, 2.5e17, -0.0],
            [f64::MIN_POSITIVE, 123456.789, -7.0],
            [0.1, -0.2, 1e-300],
        ],
        vec![[0, 1, 2], [0, 1, 2], [3, 2, 1]],
    )
    .unwrap()
}

fn msg(e: &ReadError) -> String {
    e.to_string()
}

// ---------------------------------------------------------------- OBJ

#[test]
fn obj_features() {
    let src = "# comment\r\nmtllib x.mtl\r\no thing\r\ng group1\r\n\r\nv 0 0 0\r\nv\t1 0 0 1.0\r\nv 1 1 0 0.5 0.5 0.5\r\nv 0 1 0\r\nvt 0 0\r\nvt 1 0\r\nvn 0 0 1\r\nvp 0.5\r\ns off\r\nusemtl m\r\nf 1/1/1 2/2/1 3/1/1\r\nf 1//1 3//1 4//1 # trailing comment\r\nl 1 2\r\np 3\r\nf 1/2 2/1 -1\r\nf -4 -3 -2 -1\r\nunknown statement here\r\n";
    let m = read_obj_bytes(src.as_bytes(), p("feat.obj")).unwrap();
    assert_eq!(m.vertices(), &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
    assert_eq!(m.faces(), &[[0, 1, 2], [0, 2, 3], [0, 1, 3], [0, 1, 2], [0, 2, 3]]);
}

#[test]
fn obj_polygon_fan_and_forward_reference() {
    let src = "f 1 2 3 4 5\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\n";
    let m = read_obj_bytes(src.as_bytes(), p("fan.obj")).unwrap();
    assert_eq!(m.faces(), &[[0, 1, 2], [0, 2, 3], [0, 3, 4]]);
}

#[test]
fn obj_no_welding_two_cubes() {
    // two unit cubes sharing the face x = 1, written with 16 distinct vertices
    let mut s = String::new();
    for dx in [0.0, 1.0] {
        for (x, y, z) in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)] {
            s += &format!("v {} {y} {z}\n", f64::from(x) + dx);
        }
    }
    let quads = [[1, 4, 3, 2], [5, 6, 7, 8], [1, 2, 6, 5], [2, 3, 7, 6], [3, 4, 8, 7], [4, 1, 5, 8]];
    for off in [0, 8] {
        for q in quads {
            s += &format!("f {} {} {} {}\n", q[0] + off, q[1] + off, q[2] + off, q[3] + off);
        }
    }
    s += "f 1 2 3\nf 1 2 3\n"; // repeated face
    let m = read_obj_bytes(s.as_bytes(), p("cubes.obj")).unwrap();
    assert_eq!(m.n_vertices(), 16);
    assert_eq!(m.n_faces(), 26);
    assert_eq!(m.faces()[24], m.faces()[25]);
    // and through every writer that keeps connectivity
    for enc in [encode_ply(&m, PlyEncoding::BinaryLittleEndian), encode_ply(&m, PlyEncoding::Ascii)] {
        assert_eq!(read_ply_bytes(&enc, p("c.ply")).unwrap(), m);
    }
    assert_eq!(read_vtp_bytes(&encode_vtp(&m), p("c.vtp")).unwrap(), m);
    assert_eq!(read_obj_bytes(&encode_obj(&m), p("c.obj")).unwrap(), m);
}

#[test]
fn obj_errors_name_file_and_line() {
    let cases: &[(&str, &str)] = &[
        ("", "e.obj:1: the file is empty"),
        ("\n\n  \n", "e.obj:3: the file is empty"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n", "e.obj:3: no faces"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "e.obj:4: face index 0 is invalid (OBJ indices are 1-based)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n# x\nf 1 2 4\n", "e.obj:5: face index 4 is out of range: the file has 3 vertices"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n", "e.obj:4: relative face index -4"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "e.obj:4: face has 2 vertex index(es)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "e.obj:4: cannot parse face vertex 'x'"),
        ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", "e.obj:2: vertex coordinate 'nan' is not finite"),
        ("v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n", "e.obj:2: vertex coordinate 'inf' is not finite"),
        ("v 0 0 0\nv 1 0 1.2.3\nv 0 1 0\nf 1 2 3\n", "e.obj:2: cannot parse vertex coordinate '1.2.3'"),
        ("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", "e.obj:2: vertex has 2 coordinate(s)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", "e.obj:4: face index 99999999999999999999 is out of range"),
    ];
    for (src, want) in cases {
        let e = read_obj_bytes(src.as_bytes(), p("e.obj")).unwrap_err();
        assert!(msg(&e).starts_with(want), "got {:?}, want prefix {:?}", msg(&e), want);
    }
}

#[test]
fn obj_round_trip_exact() {
    for m in [small_mesh(), awkward_mesh()] {
        assert_eq!(read_obj_bytes(&encode_obj(&m), p("r.obj")).unwrap(), m);
    }
}

// ---------------------------------------------------------------- OFF

#[test]
fn off_variants() {
    let a = "OFF\n# comment\n5 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 0.75\n3 0 1 2\n4 0 1 4 3 255 0 0\n3 1 2 4\n";
    let m = read_off_bytes(a.as_bytes(), p("a.off")).unwrap();
    assert_eq!(m.n_vertices(), 5);
    assert_eq!(m.faces(), &[[0, 1, 2], [0, 1, 4], [0, 4, 3], [1, 2, 4]]);
    let b = "COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 255 0 0 255\n0 1 0 255 0 0 255\n3 0 1 2\n";
    let m = read_off_bytes(b.as_bytes(), p("b.off")).unwrap();
    assert_eq!(m.vertices()[1], [1.0, 0.0, 0.0]);
    let c = "NOFF\r\n3 1 3\r\n0 0 0 0 0 1\r\n1 0 0 0 0 1\r\n0 1 0 0 0 1\r\n3 2 1 0\r\n";
    assert_eq!(read_off_bytes(c.as_bytes(), p("c.off")).unwrap().faces(), &[[2, 1, 0]]);
}

#[test]
fn off_errors() {
    let cases: &[(&str, &str)] = &[
        ("", "e.off:1: the file is empty"),
        ("PLY\n", "e.off:1: not an OFF file"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "e.off:6: face index 3 is out of range"),
        ("OFF\n3 1 0\n0 0 0\n1 x 0\n0 1 0\n3 0 1 2\n", "e.off:4: cannot parse vertex coordinate 'x'"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 nan 0\n3 0 1 2\n", "e.off:5: vertex coordinate 'nan' is not finite"),
        ("OFF\n4000000000 1 0\n0 0 0\n", "e.off:3: unexpected end of file"),
        ("OFF\n1000000000000 1 0\n0 0 0\n", "e.off:2: vertex count 1000000000000 is too large"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "e.off:6: face has 2 vertices"),
        ("OFF BINARY\n", "e.off:1: binary OFF is not supported"),
    ];
    for (src, want) in cases {
        let e = read_off_bytes(src.as_bytes(), p("e.off")).unwrap_err();
        assert!(msg(&e).starts_with(want), "got {:?}, want prefix {:?}", msg(&e), want);
    }
}

// ---------------------------------------------------------------- PLY

#[test]
fn ply_ascii_with_extra_properties_and_elements() {
    let src = "ply\r\nformat ascii 1.0\r\ncomment hi\r\nelement vertex 4\r\nproperty float32 x\r\nproperty uchar red\r\nproperty double y\r\nproperty list uchar int tags\r\nproperty int z\r\nelement face 2\r\nproperty uchar flags\r\nproperty list uchar uint vertex_index\r\nproperty list uchar float texcoord\r\nelement edge 1\r\nproperty list uchar int verts\r\nend_header\r\n0 1 0 2 7 8 0\r\n1 2 0 0 0\r\n1 3 1 1 9 0\r\n0 4 1 0 0\r\n5 4 0 1 2 3 2 0.5 0.5\r\n6 3 2 1 0 0\r\n2 0 1\r\n";
    let m = read_ply_bytes(src.as_bytes(), p("a.ply")).unwrap();
    assert_eq!(m.vertices(), &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
    assert_eq!(m.faces(), &[[0, 1, 2], [0, 2, 3], [2, 1, 0]]);
}

fn binary_ply(big: bool) -> Vec<u8> {
    let fmt = if big { "binary_big_endian" } else { "binary_little_endian" };
    let mut b = format!("ply\nformat {fmt} 1.0\nelement vertex 3\nproperty short q\nproperty double x\nproperty float y\nproperty list uchar ushort extra\nproperty uchar z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n").into_bytes();
    let verts = [(1i16, 0.5f64, 1.5f32, 2u8), (2, -1.0, 2.0, 3), (3, 4.0, -3.25, 0)];
    for (q, x, y, z) in verts {
        if big {
            b.extend(q.to_be_bytes());
            b.extend(x.to_be_bytes());
            b.extend(y.to_be_bytes());
            b.push(2);
            b.extend(7u16.to_be_bytes());
            b.extend(8u16.to_be_bytes());
        } else {
            b.extend(q.to_le_bytes());
            b.extend(x.to_le_bytes());
            b.extend(y.to_le_bytes());
            b.push(2);
            b.extend(7u16.to_le_bytes());
            b.extend(8u16.to_le_bytes());
        }
        b.push(z);
    }
    b.push(3);
    for i in [2i32, 0, 1] {
        b.extend(if big { i.to_be_bytes() } else { i.to_le_bytes() });
    }
    b
}

#[test]
fn ply_binary_both_endians() {
    for big in [false, true] {
        let m = read_ply_bytes(&binary_ply(big), p("b.ply")).unwrap();
        assert_eq!(m.vertices(), &[[0.5, 1.5, 2.0], [-1.0, 2.0, 3.0], [4.0, -3.25, 0.0]]);
        assert_eq!(m.faces(), &[[2, 0, 1]]);
    }
}

#[test]
fn ply_truncated_and_lying_headers() {
    let full = binary_ply(false);
    let header_len = full.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    for cut in [header_len, header_len + 5, full.len() - 1] {
        let e = read_ply_bytes(&full[..cut], p("t.ply")).unwrap_err();
        assert!(matches!(e.location(), Some(Location::Byte(_))), "{e}");
        assert!(msg(&e).starts_with("t.ply (byte offset "), "{e}");
        assert!(msg(&e).contains("truncated"), "{e}");
    }
    // 10^12 vertices must not allocate
    let lie = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\x00\x00\x00\x00";
    let e = read_ply_bytes(lie, p("lie.ply")).unwrap_err();
    assert!(msg(&e).contains("1000000000000 items"), "{e}");
    let lie_ascii = "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n";
    let e = read_ply_bytes(lie_ascii.as_bytes(), p("lie.ply")).unwrap_err();
    assert!(msg(&e).starts_with("lie.ply:11: unexpected end of file"), "{e}");
    let e = read_ply_bytes(lie_ascii.replace("4000000000", "1000000000000").as_bytes(), p("lie.ply")).unwrap_err();
    assert!(msg(&e).contains("too many"), "{e}");
    // an element with no properties and a huge count is skipped instantly
    let empty_el = b"ply\nformat ascii 1.0\nelement junk 1000000000000000\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    assert_eq!(read_ply_bytes(empty_el, p("ok.ply")).unwrap().n_faces(), 1);
}

#[test]
fn ply_errors() {
    let head = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
    let cases: &[(&str, &str)] = &[
        ("", "e.ply:1: the file is empty"),
        ("plx\n", "e.ply:1: not a PLY file"),
        ("ply\nformat ascii 1.0\nelement vertex 1\n", "e.ply:3: unexpected end of file in the header"),
        ("0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "e.ply:13: face index 3 is out of range"),
        ("0 0 0\n1 zz 0\n0 1 0\n3 0 1 2\n", "e.ply:11: cannot parse vertex property 'zz'"),
        ("0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n", "e.ply:11: vertex 1 has a non-finite coordinate"),
        ("0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "e.ply:13: face has 2 vertices"),
    ];
    for (body, want) in cases {
        let src = if body.is_empty() || body.starts_with("pl") { body.to_string() } else { format!("{head}{body}") };
        let e = read_ply_bytes(src.as_bytes(), p("e.ply")).unwrap_err();
        assert!(msg(&e).starts_with(want), "got {:?}, want prefix {:?}", msg(&e), want);
    }
}

#[test]
fn ply_round_trips() {
    for m in [small_mesh(), awkward_mesh()] {
        assert_eq!(read_ply_bytes(&encode_ply(&m, PlyEncoding::BinaryLittleEndian), p("r.ply")).unwrap(), m);
        assert_eq!(read_ply_bytes(&encode_ply(&m, PlyEncoding::Ascii), p("r.ply")).unwrap(), m);
    }
}

// ---------------------------------------------------------------- STL

#[test]
fn stl_ascii_and_binary() {
    let a = "solid cube\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 1 1 0\n  endloop\n endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n  endloop\n endfacet\nendsolid cube\n";
    let m = read_stl_bytes(a.as_bytes(), p("a.stl")).unwrap();
    assert_eq!(m.vertices(), &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]]);
    assert_eq!(m.faces(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(read_stl_bytes(a.to_uppercase().as_bytes(), p("u.stl")).unwrap(), m);
    // binary whose header starts with "solid"
    let mut bin = encode_stl(&m);
    bin[..10].copy_from_slice(b"solid evil");
    assert_eq!(read_stl_bytes(&bin, p("b.stl")).unwrap(), m);
    // STL round trip keeps the triangles (coordinates are f32)
    let s = small_mesh();
    let back = read_stl_bytes(&encode_stl(&s), p("r.stl")).unwrap();
    assert_eq!(back, s);
}

#[test]
fn stl_truncated_and_errors() {
    let bin = encode_stl(&small_mesh());
    for cut in [10usize, 84, 100, bin.len() - 1] {
        let e = read_stl_bytes(&bin[..cut], p("t.stl")).unwrap_err();
        assert!(matches!(e.location(), Some(Location::Byte(_))), "{e}");
        assert!(msg(&e).contains("truncated"), "{e}");
    }
    let e = read_stl_bytes(b"", p("e.stl")).unwrap_err();
    assert_eq!(msg(&e), "e.stl (byte offset 0): the file is empty");
    let bad = "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 nan 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n";
    let e = read_stl_bytes(bad.as_bytes(), p("n.stl")).unwrap_err();
    assert!(msg(&e).starts_with("n.stl:5: vertex coordinate 'nan' is not finite"), "{e}");
    let mut nanbin = bin.clone();
    nanbin[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = read_stl_bytes(&nanbin, p("n.stl")).unwrap_err();
    assert!(msg(&e).starts_with("n.stl (byte offset 96): triangle 0 has a non-finite coordinate"), "{e}");
}

// ---------------------------------------------------------------- VTP

#[test]
fn vtp_ascii_binary_appended() {
    use base64::Engine;
    let m = small_mesh();
    assert_eq!(read_vtp_bytes(&encode_vtp(&m), p("a.vtp")).unwrap(), m);
    assert_eq!(read_vtp_bytes(&encode_vtp(&awkward_mesh()), p("a.vtp")).unwrap(), awkward_mesh());

    let pts: Vec<u8> = m.vertices().iter().flatten().flat_map(|&c| (c as f32).to_le_bytes()).collect();
    let conn: Vec<u8> = m.faces().iter().flatten().flat_map(|&i| (i as i32).to_le_bytes()).collect();
    let offs: Vec<u8> = (1..=m.n_faces() as i64).flat_map(|k| (3 * k).to_le_bytes()).collect();
    let enc = |d: &[u8], sep: bool| {
        let h = (d.len() as u32).to_le_bytes();
        let e = base64::engine::general_purpose::STANDARD;
        if sep { format!("{}{}", e.encode(h), e.encode(d)) } else { e.encode([&h[..], d].concat()) }
    };
    for sep in [false, true] {
        let x = format!(
            "<?xml version=\"1.0\"?>\n<!-- c -->\n<VTKFile type=\"PolyData\" version=\"0.1\" byte_order=\"LittleEndian\">\n<PolyData><Piece NumberOfPoints=\"5\" NumberOfPolys=\"6\">\n<PointData><DataArray type=\"Float32\" Name=\"junk\" format=\"ascii\">1 2 3 4 5</DataArray></PointData>\n<Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"binary\">\n{}\n</DataArray></Points>\n<Polys><DataArray type=\"Int32\" Name=\"connectivity\" format=\"binary\">{}</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"binary\">{}</DataArray></Polys>\n</Piece></PolyData></VTKFile>\n",
            enc(&pts, sep), enc(&conn, sep), enc(&offs, sep)
        );
        assert_eq!(read_vtp_bytes(x.as_bytes(), p("b.vtp")).unwrap(), m, "sep={sep}");
    }
    // raw appended, UInt64 headers
    let mut app = Vec::new();
    let mut offsets = Vec::new();
    for d in [&pts, &conn, &offs] {
        offsets.push(app.len());
        app.extend((d.len() as u64).to_le_bytes());
        app.extend(d.iter());
    }
    let mut x = format!(
        "<VTKFile type=\"PolyData\" byte_order=\"LittleEndian\" header_type=\"UInt64\"><PolyData><Piece NumberOfPoints=\"5\" NumberOfPolys=\"6\"><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/></Points><Polys><DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/><DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/></Polys></Piece></PolyData><AppendedData encoding=\"raw\">\n_",
        offsets[0], offsets[1], offsets[2]
    )
    .into_bytes();
    x.extend(&app);
    x.extend(b"\n</AppendedData></VTKFile>\n");
    assert_eq!(read_vtp_bytes(&x, p("c.vtp")).unwrap(), m);

    let comp = "<VTKFile type=\"PolyData\" compressor=\"vtkZLibDataCompressor\"><PolyData></PolyData></VTKFile>";
    let e = read_vtp_bytes(comp.as_bytes(), p("z.vtp")).unwrap_err();
    assert!(msg(&e).starts_with("z.vtp [VTKFile]: compressed VTP is not supported"), "{e}");
    let bad = String::from_utf8(encode_vtp(&m)).unwrap().replace("          0 1 4\n", "          0 1 9\n");
    let e = read_vtp_bytes(bad.as_bytes(), p("i.vtp")).unwrap_err();
    assert!(msg(&e).starts_with("i.vtp [Polys/connectivity]: polygon 2 refers to point 9"), "{e}");
}

// ---------------------------------------------------------------- dispatch, garbage

#[test]
fn extensions() {
    assert!(is_mesh_file(p("a/b/Model_1.OBJ")));
    assert!(is_mesh_file(p("x.vtp")));
    assert!(!is_mesh_file(p("x.txt")));
    assert!(!is_mesh_file(p("obj")));
    assert_eq!(MESH_EXTENSIONS.len(), 6);
    let e = read_mesh(p("/nonexistent/x.obj")).unwrap_err();
    assert!(msg(&e).starts_with("/nonexistent/x.obj: cannot read file"), "{e}");
    let e = read_mesh(p("x.xyz")).unwrap_err();
    assert!(matches!(e, ReadError::UnsupportedFormat { .. }));
}

#[test]
fn write_mesh_dispatch_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let m = small_mesh();
    for ext in ["obj", "ply", "stl", "vtp", "OBJ"] {
        let path = dir.path().join(format!("m.{ext}"));
        write_mesh(&path, &m).unwrap();
        assert_eq!(read_mesh(&path).unwrap(), m, "{ext}");
    }
    assert!(matches!(write_mesh(&dir.path().join("m.off"), &m), Err(WriteError::UnsupportedFormat { .. })));
}

/// Tiny deterministic PRNG (xorshift) for garbage inputs.
fn garbage(seed: u64, len: usize) -> Vec<u8> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..len)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 24) as u8
        })
        .collect()
}

#[test]
fn garbage_never_panics_and_errors_name_the_file() {
    type Reader = fn(&[u8], &Path) -> Result<TriMesh, ReadError>;
    let readers: [(&str, Reader); 6] = [
        ("g.obj", read_obj_bytes),
        ("g.off", read_off_bytes),
        ("g.ply", read_ply_bytes),
        ("g.stl", read_stl_bytes),
        ("g.vtp", read_vtp_bytes),
        ("g.mat", read_mat_bytes),
    ];
    let valid: Vec<(usize, Vec<u8>)> = vec![
        (0, encode_obj(&small_mesh())),
        (2, encode_ply(&small_mesh(), PlyEncoding::BinaryLittleEndian)),
        (2, encode_ply(&small_mesh(), PlyEncoding::Ascii)),
        (3, encode_stl(&small_mesh())),
        (4, encode_vtp(&small_mesh())),
    ];
    for seed in 0..300u64 {
        let len = (seed as usize * 37) % 3000;
        let g = garbage(seed, len);
        for (name, r) in readers {
            if let Err(e) = r(&g, p(name)) {
                assert!(msg(&e).starts_with(name), "{e}");
            }
        }
        // with a valid-looking header and garbage after it
        for (mi, v) in &valid {
            let mut x = v.clone();
            let k = (seed as usize * 131) % x.len();
            let n = x.len();
            x[k.min(n - 1)..].iter_mut().zip(&g).for_each(|(a, b)| *a ^= b);
            let (name, r) = readers[*mi];
            if let Err(e) = r(&x, p(name)) {
                assert!(msg(&e).starts_with(name), "{e}");
            }
            // truncations
            if let Err(e) = r(&v[..k], p(name)) {
                assert!(msg(&e).starts_with(name), "{e}");
            }
        }
    }
}

#[test]
fn garbage_files_with_each_extension() {
    let dir = tempfile::tempdir().unwrap();
    for (k, ext) in MESH_EXTENSIONS.iter().enumerate() {
        for seed in 0..20u64 {
            let path = dir.path().join(format!("junk_{seed}.{ext}"));
            std::fs::write(&path, garbage(seed * 7 + k as u64, 50 + seed as usize * 97)).unwrap();
            let e = read_mesh(&path).unwrap_err();
            assert!(e.to_string().starts_with(&path.display().to_string()), "{e}");
            assert!(e.location().is_some(), "{e}");
        }
    }
}
