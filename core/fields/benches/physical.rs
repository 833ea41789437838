//! Timings of the physical fields on the camel frames (no criterion), with a
//! nearest-vertex map in space standing in for the functional map:
//! `cargo bench -p dynmesh-fields --bench physical [-- ITERATIONS]`.

#[path = "../tests/support/mod.rs"]
mod support;

use std::hint::black_box;
use std::time::Instant;

use dynmesh_fields::{
    FrameGeometry, METRIC_COLUMNS, compute_sequence, compute_transition,
    compute_transition_with_geometry, write_physical_fields,
};

fn time<T>(label: &str, iters: usize, mut f: impl FnMut() -> T) {
    for _ in 0..iters.min(5) {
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
        "{label:<44} min {:>8.3} ms  median {:>8.3} ms  max {:>8.3} ms  ({iters} iterations)",
        ms[0],
        ms[ms.len() / 2],
        ms[ms.len() - 1]
    );
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let iters: usize = args.first().and_then(|a| a.parse().ok()).unwrap_or(100);
    let meshes = match support::camel_frames(10) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let t = Instant::now();
    let maps: Vec<Vec<u32>> = meshes
        .windows(2)
        .map(|w| support::nearest_vertex_map(&w[0], &w[1]))
        .collect();
    println!(
        "camel: {} frames, {} / {} vertices / faces in frame 1; nearest-vertex maps in {:.1} ms (not timed below)",
        meshes.len(),
        meshes[1].n_vertices(),
        meshes[1].n_faces(),
        t.elapsed().as_secs_f64() * 1e3
    );
    let (prev, cur, p2p) = (&meshes[0], &meshes[1], &maps[0]);
    time(
        "compute_transition (T0000_T0001, all fields)",
        iters,
        || compute_transition(prev, cur, p2p, None, 1.0),
    );
    time("FrameGeometry::new (one frame)", iters, || {
        FrameGeometry::new(cur)
    });
    let (pg, cg) = (FrameGeometry::new(prev), FrameGeometry::new(cur));
    time("compute_transition_with_geometry", iters, || {
        compute_transition_with_geometry(&pg, cur, &cg, p2p, None, 1.0)
    });
    time(
        "compute_sequence (10 frames, 9 transitions)",
        iters.div_ceil(10),
        || compute_sequence(&meshes, &maps, 1.0),
    );
    let seq = match compute_sequence(&meshes, &maps, 1.0) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    };
    let Ok(tmp) = tempfile::tempdir() else {
        eprintln!("no temporary directory");
        std::process::exit(1);
    };
    time(
        "write_physical_fields (npz + csv, no plots)",
        iters.div_ceil(10),
        || write_physical_fields(tmp.path(), &meshes, &seq, false),
    );
    time("write_physical_fields (with 16 plots)", 3, || {
        write_physical_fields(tmp.path(), &meshes, &seq, true)
    });
    println!("\nglobal metrics (nearest-vertex maps):");
    println!(
        "{:<28}{}",
        "transition",
        (1..meshes.len())
            .map(|t| format!("{:>10}", format!("{}->{}", t - 1, t)))
            .collect::<String>()
    );
    let metrics = seq.global_metrics();
    for (i, name) in METRIC_COLUMNS.iter().enumerate() {
        let row: String = metrics
            .iter()
            .map(|m| format!("{:>10.4}", m.values()[i]))
            .collect();
        println!("{name:<28}{row}");
    }
}
