//! Timing of the Reeb crate on a camel frame (median of 50 runs).
//! Run: `CARGO_TARGET_DIR=/work/target-reeb cargo bench -p dynmesh-reeb --bench reeb`.
#![allow(clippy::unwrap_used)]

use dynmesh_reeb::*;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

fn median_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    f();
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn main() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/Mesh_models/scene1/model_0.obj");
    let m = dynmesh_meshio::read_mesh(&path).unwrap();
    println!("camel frame: {} vertices, {} faces", m.n_vertices(), m.n_faces());
    let d = median_ms(50, || {
        black_box(dijkstra_distance(&m, &[4896]).unwrap());
    });
    println!("dijkstra geodesic (from 4896)        {d:8.3} ms   goal ≤ 5");
    let h = median_ms(50, || {
        black_box(heat_method_distance(&m, &[4896]).unwrap());
    });
    println!("heat-method geodesic (2 factorisations) {h:6.3} ms   goal ≤ 10");
    let g = dijkstra_distance(&m, &[4896]).unwrap();
    let b = median_ms(50, || {
        black_box(binned_reeb_graph(&m, &g, 30).unwrap());
    });
    println!("binned Reeb graph, 30 bins            {b:8.3} ms   goal ≤ 5");
    let e = median_ms(50, || {
        black_box(exact_reeb_graph(&m, &g, 30).unwrap());
    });
    let eg = exact_reeb_graph(&m, &g, 30).unwrap();
    println!("exact Reeb graph (geodesic field)     {e:8.3} ms   ({} nodes, {} arcs, betti_1 {})", eg.n_nodes(), eg.n_edges(), eg.betti_1());
    let z: Vec<f64> = m.vertices().iter().map(|p| p[2]).collect();
    let ez = median_ms(50, || {
        black_box(exact_reeb_graph(&m, &z, 30).unwrap());
    });
    println!("exact Reeb graph (z field)            {ez:8.3} ms");
    let h = dynmesh_mesh::mean_curvature(&m);
    let ec = median_ms(20, || {
        black_box(exact_reeb_graph(&m, &h, 30).unwrap());
    });
    let gc = exact_reeb_graph(&m, &h, 30).unwrap();
    println!("exact Reeb graph (mean curvature)     {ec:8.3} ms   ({} nodes, {} arcs)", gc.n_nodes(), gc.n_edges());
    let hm = median_ms(20, || {
        black_box(harmonic_field(&m, 0, 4896).unwrap());
    });
    println!("harmonic field                        {hm:8.3} ms");
}
