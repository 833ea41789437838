//! Timings of the per-frame operators on a camel frame (no criterion):
//! `cargo bench -p dynmesh-mesh --bench operators [-- FRAME ITERATIONS]`.

#[path = "../tests/support/obj.rs"]
mod obj;

use dynmesh_mesh::{
    CotanAssembly, Metric, Topology, convex_hull_volume, cotan_laplacian, global_geometry, laplacian_and_mass,
    vertex_areas,
};
use std::hint::black_box;
use std::time::Instant;

fn time<T>(label: &str, iters: usize, mut f: impl FnMut() -> T) {
    for _ in 0..iters.min(20) {
        black_box(f());
    }
    let mut ms: Vec<f64> = (0..iters)
        .map(|_| {
            let t = Instant::now();
            black_box(f());
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    println!(
        "{label:<32} min {:>8.4} ms  median {:>8.4} ms  max {:>8.4} ms  ({iters} iterations)",
        ms[0],
        ms[ms.len() / 2],
        ms[ms.len() - 1]
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let frame: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(2);
    let iters: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(500);
    let mesh = match obj::load_obj(&obj::camel_path(frame)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("cannot load camel frame {frame}: {e}");
            std::process::exit(1);
        }
    };
    println!("camel frame {frame}: {} vertices, {} faces", mesh.n_vertices(), mesh.n_faces());
    time("cotan_laplacian + vertex_areas", iters, || (cotan_laplacian(&mesh), vertex_areas(&mesh)));
    time("laplacian_and_mass (one pass)", iters, || laplacian_and_mass(&mesh));
    let asm = CotanAssembly::new(&mesh);
    time("CotanAssembly::stiffness (reuse)", iters, || asm.stiffness(mesh.vertices()));
    time("cotan_laplacian", iters, || cotan_laplacian(&mesh));
    time("vertex_areas", iters, || vertex_areas(&mesh));
    time("Topology::new", iters, || Topology::new(&mesh));
    time("convex_hull_volume", iters, || convex_hull_volume(mesh.vertices()));
    time("global_geometry (all metrics)", iters, || global_geometry(&mesh, &Metric::ALL));
}
