//! Read benchmark: `cargo bench -p dynmesh-meshio --bench read [-- <mesh.obj>]`.
//!
//! Times read_mesh (file read + parse) and parse-only for the camel frame
//! (OBJ), and for the same mesh written as binary PLY and binary STL.
#![allow(clippy::unwrap_used)]

use std::path::{Path, PathBuf};
use std::time::Instant;

fn stats(name: &str, iters: usize, mut f: impl FnMut()) {
    for _ in 0..10 {
        f();
    }
    let mut t: Vec<f64> = (0..iters)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    println!(
        "{name:<28} min {:7.3} ms   median {:7.3} ms   max {:7.3} ms   ({iters} iterations)",
        t[0],
        t[t.len() / 2],
        t[t.len() - 1]
    );
}

fn main() {
    let default = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/Mesh_models/scene1/model_0.obj");
    let path = std::env::args().skip(1).find(|a| !a.starts_with('-')).map(PathBuf::from).unwrap_or(default);
    let iters = 200;
    let mesh = dynmesh_meshio::read_mesh(&path).expect("read the benchmark mesh");
    println!("{}: {} vertices, {} faces", path.display(), mesh.n_vertices(), mesh.n_faces());

    stats("obj read_mesh (read+parse)", iters, || {
        std::hint::black_box(dynmesh_meshio::read_mesh(&path).unwrap());
    });
    let bytes = std::fs::read(&path).unwrap();
    stats("obj parse only", iters, || {
        std::hint::black_box(dynmesh_meshio::read_obj_bytes(&bytes, Path::new("x.obj")).unwrap());
    });

    let dir = std::env::temp_dir().join(format!("dynmesh-meshio-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ext in ["ply", "stl"] {
        let p = dir.join(format!("model.{ext}"));
        dynmesh_meshio::write_mesh(&p, &mesh).unwrap();
        stats(&format!("{ext}-binary read_mesh"), iters, || {
            std::hint::black_box(dynmesh_meshio::read_mesh(&p).unwrap());
        });
        let b = std::fs::read(&p).unwrap();
        stats(&format!("{ext}-binary parse only"), iters, || {
            let m = match ext {
                "ply" => dynmesh_meshio::read_ply_bytes(&b, &p),
                _ => dynmesh_meshio::read_stl_bytes(&b, &p),
            };
            std::hint::black_box(m.unwrap());
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
}
