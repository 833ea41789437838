//! Plain timing loop (no criterion): medians on the camel pair
//! `examples/Mesh_models/scene1/model_{0,1}.obj` (4,999 and 5,001 vertices).
//! `err` is the mean distance, relative to `√area`, between the matched
//! vertex of mesh 1 and the 3-D nearest vertex of mesh 1 (a proxy of the
//! truth: consecutive frames move little).
//!
//! `CARGO_TARGET_DIR=/work/target-fit cargo bench -p dynmesh-maps --bench fit`
//! (append `-- fit-only` to stop after the fit timings).
//!
//! The fit is timed with the 53 descriptor columns of the engine's default
//! descriptors and with 300 landmark-localised columns appended (353, the
//! engine's recommended configuration with 12 landmarks × 25 scales).
//!
//! The Python reference (pyFM) timing the same steps is `benches/fit_pyfm.py`.
#![allow(clippy::unwrap_used)]

use dynmesh_maps::{
    DescriptorParams, DescriptorSpec, FitProblem, FitWeights, MapSide, NnSearch, Refine,
    RefineOptions, compute_descriptors, descriptor_operators, fm_to_p2p, hks_default_times,
    orientation_operators, refine, zoomout,
};
use dynmesh_spectral::{EigenOptions, eigenpairs};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Process CPU time (user + system, all threads) from `/proc/self/stat`, seconds.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|s| s.parse().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|s| s.parse().ok()).unwrap_or(0.0);
    ticks / 100.0
}

/// Median wall time of `runs` runs, with the mean CPU time per run (all
/// threads; the machine may be shared, so both are printed).
struct Timing {
    wall: Duration,
    cpu: f64,
}

fn median<T, F: FnMut() -> T>(runs: usize, mut f: F) -> (Timing, T) {
    let mut last = None;
    let c0 = cpu_seconds();
    let mut t: Vec<Duration> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            let r = f();
            let e = s.elapsed();
            last = Some(r);
            e
        })
        .collect();
    let cpu = (cpu_seconds() - c0) / runs as f64;
    t.sort();
    (
        Timing {
            wall: t[runs / 2],
            cpu,
        },
        last.unwrap(),
    )
}

fn ms(t: Timing) -> String {
    format!(
        "{:8.2} ms (cpu {:7.1} ms)",
        t.wall.as_secs_f64() * 1e3,
        t.cpu * 1e3
    )
}

fn proxy_truth(m1: &dynmesh_mesh::TriMesh, m2: &dynmesh_mesh::TriMesh) -> Vec<u32> {
    let cm = |m: &dynmesh_mesh::TriMesh| {
        let n = m.n_vertices();
        let mut x = vec![0.0; 3 * n];
        for (i, p) in m.vertices().iter().enumerate() {
            for t in 0..3 {
                x[i + n * t] = p[t];
            }
        }
        x
    };
    dynmesh_maps::nearest_neighbors(&cm(m1), m1.n_vertices(), &cm(m2), m2.n_vertices(), 3).unwrap()
}

fn mean_error(mesh: &dynmesh_mesh::TriMesh, truth: &[u32], p2p: &[u32]) -> f64 {
    let v = mesh.vertices();
    let s: f64 = p2p
        .iter()
        .zip(truth)
        .map(|(&i, &j)| {
            let (a, b) = (v[i as usize], v[j as usize]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .sum();
    s / p2p.len() as f64 / dynmesh_mesh::operators::area(mesh).sqrt()
}

/// `base` followed by 300 landmark-localised columns: the heat kernels
/// `Σ_j e^{−t λ_j} φ_j(x) φ_j(l)` at 12 fixed vertices `l` and 25 HKS
/// times, scaled to a total `L²(M)` energy of 1 (as the engine does).
fn with_landmark_block(base: &[f64], ep: &dynmesh_spectral::Eigenpairs) -> Vec<f64> {
    let n = ep.n;
    let times = hks_default_times(&ep.values, 25).unwrap();
    let mut extra = Vec::with_capacity(n * 300);
    for l in 0..12 {
        let v = (l * 397 + 11) % n;
        for &t in &times {
            let w: Vec<f64> = (0..ep.k)
                .map(|j| (-t * ep.values[j]).exp() * ep.vectors[v + n * j])
                .collect();
            extra.extend((0..n).map(|i| (0..ep.k).map(|j| w[j] * ep.vectors[i + n * j]).sum::<f64>()));
        }
    }
    let energy: f64 = extra
        .chunks(n)
        .map(|col| col.iter().zip(&ep.mass).map(|(x, m)| m * x * x).sum::<f64>())
        .sum();
    let s = energy.sqrt().recip();
    let mut out = base.to_vec();
    out.extend(extra.iter().map(|x| x * s));
    out
}

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/Mesh_models/scene1");
    let m1 = dynmesh_meshio::read_mesh(&dir.join("model_0.obj")).unwrap();
    let m2 = dynmesh_meshio::read_mesh(&dir.join("model_1.obj")).unwrap();
    println!(
        "camel pair: {} / {} vertices, {} threads",
        m1.n_vertices(),
        m2.n_vertices(),
        rayon::current_num_threads()
    );
    let truth = proxy_truth(&m1, &m2);
    let opts = EigenOptions::default();
    let (t, ep1) = median(5, || eigenpairs(&m1, 100, &opts).unwrap());
    let ep2 = eigenpairs(&m2, 100, &opts).unwrap();
    println!("eigenpairs k=100 (one mesh)          {}", ms(t));

    let spec = DescriptorSpec::parse("0.5*WKS + 0.3*MKS + 0.2*XYZ").unwrap();
    let params = DescriptorParams {
        n_descr: 100,
        subsample_step: 4,
        ..Default::default()
    };
    let (t, d1) = median(10, || {
        compute_descriptors(&m1, &ep1, &spec, &params).unwrap()
    });
    let d2 = compute_descriptors(&m2, &ep2, &spec, &params).unwrap();
    println!(
        "descriptors ({} columns, one mesh)   {}",
        d1.n_columns,
        ms(t)
    );

    let k = 20;
    let s1 = MapSide {
        mesh: &m1,
        eigenpairs: &ep1,
        k,
        descriptors: &d1.data,
    };
    let s2 = MapSide {
        mesh: &m2,
        eigenpairs: &ep2,
        k,
        descriptors: &d2.data,
    };
    let no_orient = FitWeights {
        w_orient: 0.0,
        ..Default::default()
    };
    // The engine's recommended configuration appends 12 landmarks × 25
    // scales of landmark-localised columns: here heat kernels
    // `Σ_j e^{−t λ_j} φ_j(x) φ_j(l)` at 12 fixed vertices and 25 HKS times.
    let l1 = with_landmark_block(&d1.data, &ep1);
    let l2 = with_landmark_block(&d2.data, &ep2);
    let s1l = MapSide {
        descriptors: &l1,
        ..s1
    };
    let s2l = MapSide {
        descriptors: &l2,
        ..s2
    };
    let mut c = None;
    let mut c0 = None;
    for (label, a, b) in [("", s1, s2), (" +300", s1l, s2l)] {
        let p = a.descriptors.len() / m1.n_vertices();
        let (t, _) = median(9, || descriptor_operators(&ep1, k, a.descriptors).unwrap());
        println!("fit K=20 {p:3} cols: D_m (one mesh)        {}", ms(t));
        let (t, _) = median(9, || {
            orientation_operators(&m1, &ep1, k, a.descriptors, false).unwrap()
        });
        println!("fit K=20 {p:3} cols: O_m (one mesh)        {}", ms(t));
        for (what, w) in [("no orientation  ", no_orient), ("with orientation", FitWeights::default())] {
            let (t, pb) = median(15, || FitProblem::new(a, b, &w).unwrap());
            println!("fit K=20 {p:3} cols: new, {what}  {}", ms(t));
            let (t, _) = median(15, || pb.normal_matrix());
            println!("fit K=20 {p:3} cols: normal matrix, {what}  {}", ms(t));
            let (t, _) = median(15, || pb.solve().unwrap());
            println!("fit K=20 {p:3} cols: solve, {what}  {}", ms(t));
            let (t, fit) = median(15, || FitProblem::new(a, b, &w).unwrap().solve().unwrap());
            println!("fit K=20 {p:3} cols: total, {what}{label}  {}", ms(t));
            if label.is_empty() {
                if w.w_orient > 0.0 {
                    c = Some(fit);
                } else {
                    c0 = Some(fit);
                }
            }
        }
    }
    let (c, c0) = (c.unwrap(), c0.unwrap());
    if std::env::args().any(|a| a == "fit-only") {
        return;
    }

    let (t, p20) = median(20, || fm_to_p2p(&c, &ep1, &ep2).unwrap());
    println!(
        "p2p k=20                             {}   err {:.4} (no orient: {:.4})",
        ms(t),
        mean_error(&m1, &truth, &p20),
        mean_error(&m1, &truth, &fm_to_p2p(&c0, &ep1, &ep2).unwrap())
    );
    let c100 = zoomout(&c, &m1, &ep1, &ep2, 80, 1, &RefineOptions::default())
        .unwrap()
        .map;
    let (t, _) = median(20, || fm_to_p2p(&c100, &ep1, &ep2).unwrap());
    println!("p2p k=100                            {}", ms(t));

    let warm = RefineOptions::default();
    let (t, r) = median(5, || zoomout(&c, &m1, &ep1, &ep2, 80, 1, &warm).unwrap());
    println!(
        "ZoomOut 20→100 step 1 (warm start)   {}   err {:.4}",
        ms(t),
        mean_error(&m1, &truth, &r.p2p_21)
    );
    let exact = RefineOptions {
        search: NnSearch::Exact,
    };
    let (t, r) = median(3, || zoomout(&c, &m1, &ep1, &ep2, 80, 1, &exact).unwrap());
    println!(
        "ZoomOut 20→100 step 1 (exact NN)     {}   err {:.4}",
        ms(t),
        mean_error(&m1, &truth, &r.p2p_21)
    );
    let (t, r) = median(5, || {
        refine(&c, &m1, &ep1, &ep2, &Refine::Auto, &warm).unwrap()
    });
    println!(
        "ZoomOut 'auto' ({} it → {})          {}   err {:.4}",
        r.iterations,
        r.map.k1,
        ms(t),
        mean_error(&m1, &truth, &r.p2p_21)
    );
    let (t, r) = median(5, || {
        refine(&c, &m1, &ep1, &ep2, &Refine::Icp { max_iter: 50 }, &warm).unwrap()
    });
    println!(
        "ICP K=20 ({} it)                      {}   err {:.4}",
        r.iterations,
        ms(t),
        mean_error(&m1, &truth, &r.p2p_21)
    );
}
