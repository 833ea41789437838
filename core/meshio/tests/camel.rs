//! The 10 real camel frames of the example scene read with exact counts.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

#[test]
fn camel_frames_exact_counts() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/Mesh_models/scene1");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("model_") && n.ends_with(".obj"))
        .collect();
    names.sort_by(|a, b| dynmesh_meshio::natural_cmp(a, b));
    assert_eq!(names.len(), 10);
    assert_eq!(names[0], "model_0.obj");
    assert_eq!(names[9], "model_9.obj");
    for name in names {
        let path = dir.join(&name);
        let text = std::fs::read_to_string(&path).unwrap();
        let nv = text.lines().filter(|l| l.starts_with("v ")).count();
        let nf = text.lines().filter(|l| l.starts_with("f ")).count();
        let m = dynmesh_meshio::read_mesh(&path).unwrap();
        assert_eq!(m.n_vertices(), nv, "{name}");
        assert_eq!(m.n_faces(), nf, "{name}");
        assert!((4990..=5010).contains(&nv), "{name}: {nv}");
        assert_eq!(nf, 10000, "{name}");
        // the first vertex of model_0 is known
        if name == "model_0.obj" {
            assert_eq!(m.vertices()[0], [-0.015627, 0.4266035, 0.345574]);
            assert_eq!(m.faces()[0], [3497, 3, 4]);
        }
    }
}
