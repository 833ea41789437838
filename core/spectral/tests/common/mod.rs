//! Test helpers: a tiny OBJ reader (`v x y z`, `f a b c` with optional `/t/n`).
#![allow(dead_code, clippy::unwrap_used)]
use dynmesh_mesh::TriMesh;
use std::path::PathBuf;

pub fn scene1(frame: usize) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!(
        "../../examples/Mesh_models/scene1/model_{frame}.obj"
    ))
}

pub fn read_obj(path: &std::path::Path) -> TriMesh {
    let text = std::fs::read_to_string(path).unwrap();
    let mut v = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let p: Vec<f64> = it.take(3).map(|s| s.parse().unwrap()).collect();
                v.push([p[0], p[1], p[2]]);
            }
            Some("f") => {
                let idx: Vec<u32> = it
                    .map(|s| s.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                    .collect();
                for t in 1..idx.len() - 1 {
                    f.push([idx[0], idx[t], idx[t + 1]]);
                }
            }
            _ => {}
        }
    }
    TriMesh::new(v, f).unwrap()
}
