//! Plain timing loop (no criterion): medians of 10 runs on camel frame
//! `examples/Mesh_models/scene1/model_0.obj`.
//!
//! `CARGO_TARGET_DIR=/work/target-spectral cargo bench -p dynmesh-spectral --bench eigenpairs`
#![allow(clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use dynmesh_mesh::laplacian_and_mass;
use dynmesh_spectral::{Cholesky, EigenOptions, eigenpairs, eigenpairs_of, mass_plus_stiffness};
use std::time::{Duration, Instant};

fn median<F: FnMut()>(runs: usize, mut f: F) -> Duration {
    let mut t: Vec<Duration> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed()
        })
        .collect();
    t.sort();
    t[runs / 2]
}

/// Process CPU time (user + system) from `/proc/self/stat`, seconds (10 ms ticks);
/// the machine is shared, so this is the figure to compare for sequential code.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|s| s.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    ticks / 100.0
}

fn cpu_per_run<F: FnMut()>(runs: usize, mut f: F) -> f64 {
    let c0 = cpu_seconds();
    for _ in 0..runs {
        f();
    }
    (cpu_seconds() - c0) / runs as f64
}

fn main() {
    let path = common::scene1(0);
    let mesh = common::read_obj(&path);
    let n = mesh.n_vertices();
    let opts = EigenOptions::default();
    let t_asm = median(10, || {
        let (w, m) = laplacian_and_mass(&mesh);
        std::hint::black_box((w, m));
    });
    let (w, m) = laplacian_and_mass(&mesh);
    let t_af = median(10, || {
        let (w, m) = laplacian_and_mass(&mesh);
        let a = mass_plus_stiffness(&w, &m, 0.01, -1.0);
        std::hint::black_box(Cholesky::factor(&a).unwrap());
    });
    let a = mass_plus_stiffness(&w, &m, 0.01, -1.0);
    let chol = Cholesky::factor(&a).unwrap();
    let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let t_solve = median(50, || {
        std::hint::black_box(chol.solve(&b));
    });
    let mut bb: Vec<f64> = (0..n * 16).map(|i| (i as f64 * 0.37).sin()).collect();
    let t_solve16 = median(20, || {
        chol.solve_many(&mut bb, 16);
    });
    let t100 = median(10, || {
        std::hint::black_box(eigenpairs(&mesh, 100, &opts).unwrap());
    });
    let t100_nocheck = median(10, || {
        std::hint::black_box(
            eigenpairs_of(
                &w,
                &m,
                100,
                &EigenOptions {
                    check_count: false,
                    ..opts.clone()
                },
            )
            .unwrap(),
        );
    });
    let t20 = median(10, || {
        std::hint::black_box(eigenpairs(&mesh, 20, &opts).unwrap());
    });
    let c100 = cpu_per_run(20, || {
        std::hint::black_box(eigenpairs(&mesh, 100, &opts).unwrap());
    });
    let c20 = cpu_per_run(40, || {
        std::hint::black_box(eigenpairs(&mesh, 20, &opts).unwrap());
    });
    println!(
        "camel frame 0: n = {n}, nnz(W) = {}, nnz(L) = {}",
        w.nnz(),
        chol.factor_nnz()
    );
    println!(
        "assembly (W, M)              {:>9.3} ms",
        t_asm.as_secs_f64() * 1e3
    );
    println!(
        "assembly + factor            {:>9.3} ms",
        t_af.as_secs_f64() * 1e3
    );
    println!(
        "one solve                    {:>9.3} ms",
        t_solve.as_secs_f64() * 1e3
    );
    println!(
        "solve_many (16 columns)      {:>9.3} ms",
        t_solve16.as_secs_f64() * 1e3
    );
    println!(
        "eigenpairs k = 100           {:>9.3} ms",
        t100.as_secs_f64() * 1e3
    );
    println!(
        "eigenpairs_of k = 100, no count check {:>9.3} ms",
        t100_nocheck.as_secs_f64() * 1e3
    );
    println!(
        "eigenpairs k = 20            {:>9.3} ms",
        t20.as_secs_f64() * 1e3
    );
    println!(
        "CPU time per call: k = 100 {:.1} ms, k = 20 {:.1} ms",
        c100 * 1e3,
        c20 * 1e3
    );
}
