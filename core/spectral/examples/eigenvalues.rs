//! Prints the lowest `k` eigenvalues of an OBJ mesh, one per line
//! (for comparisons with other tools, e.g. scipy's `eigsh`).
//!
//! `cargo run --release -p dynmesh-spectral --example eigenvalues -- mesh.obj 100`
#![allow(clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = std::path::PathBuf::from(&args[1]);
    let k: usize = args.get(2).map_or(100, |s| s.parse().unwrap());
    let mesh = common::read_obj(&path);
    let e =
        dynmesh_spectral::eigenpairs(&mesh, k, &dynmesh_spectral::EigenOptions::default()).unwrap();
    for v in &e.values {
        println!("{v:.17e}");
    }
}
