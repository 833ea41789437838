//! `cargo bench -p dynmesh-remesh --bench prepare`: prepares camel frames
//! (bundled under `examples/Mesh_models/scene1/`) to 2,562 vertices with the
//! ACVD and the implicit remesher and prints one line per run (vertices,
//! method, milliseconds); plain `std::time`, best of three runs.
//!
//! Optional arguments: frame indices (default `0 9`).

use std::path::PathBuf;
use std::time::Instant;

use dynmesh_mesh::TriMesh;
use dynmesh_remesh::{
    PrepareError, PrepareOptions, RemeshMethod, keep_largest_component, prepare_mesh, remesh_acvd,
    remesh_implicit, repair,
};

fn main() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../examples/Mesh_models/scene1");
    let frames: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let frames = if frames.is_empty() {
        vec![0, 9]
    } else {
        frames
    };
    let target = 2562;
    println!(
        "{:>6} {:>9} {:>13} {:>10} {:>9} {:>9} {:>10}",
        "frame", "stage", "method", "vertices", "min_q", "mean_q", "ms"
    );
    for frame in frames {
        let path = dir.join(format!("model_{frame}.obj"));
        let mesh = match dynmesh_meshio::read_mesh(&path) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("cannot read {}: {e}", path.display());
                continue;
            }
        };
        // The building blocks alone (on the largest repaired component, as
        // prepare_mesh does).
        let t = Instant::now();
        let repaired = match repair(&mesh).and_then(|(m, _)| keep_largest_component(&m)) {
            Ok((m, _)) => m,
            Err(e) => {
                eprintln!("frame {frame}: {e}");
                continue;
            }
        };
        let ms = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "{frame:>6} {:>9} {:>13} {:>10} {:>9} {:>9} {ms:>10.1}",
            "repair",
            "-",
            repaired.n_vertices(),
            "",
            ""
        );
        for (name, f) in [
            (
                "acvd",
                remesh_acvd as fn(&TriMesh, usize) -> Result<TriMesh, PrepareError>,
            ),
            ("implicit", remesh_implicit),
        ] {
            let mut best = f64::INFINITY;
            let mut n = 0;
            for _ in 0..3 {
                let t = Instant::now();
                match f(&repaired, target) {
                    Ok(m) => n = m.n_vertices(),
                    Err(e) => eprintln!("frame {frame} {name}: {e}"),
                }
                best = best.min(t.elapsed().as_secs_f64() * 1e3);
            }
            println!(
                "{frame:>6} {:>9} {name:>13} {n:>10} {:>9} {:>9} {best:>10.1}",
                "remesh", "", ""
            );
        }
        // The whole prepare_mesh.
        for method in [
            RemeshMethod::Acvd,
            RemeshMethod::Implicit,
            RemeshMethod::Auto,
        ] {
            let opts = PrepareOptions {
                target_vertices: Some(target),
                remesh: method,
                ..Default::default()
            };
            let mut best = f64::INFINITY;
            let mut line = String::new();
            for _ in 0..3 {
                let t = Instant::now();
                match prepare_mesh(&mesh, &opts) {
                    Ok(p) => {
                        let ms = t.elapsed().as_secs_f64() * 1e3;
                        best = best.min(ms);
                        let r = &p.report;
                        let used = if method == RemeshMethod::Auto {
                            format!("auto:{}", r.method_used.name())
                        } else {
                            r.method_used.name().to_string()
                        };
                        line = format!(
                            "{frame:>6} {:>9} {:>13} {:>10} {:>9.3} {:>9.3}",
                            "prepare",
                            used,
                            r.output_vertices,
                            r.quality_output.min,
                            r.quality_output.mean
                        );
                    }
                    Err(e) => {
                        eprintln!("frame {frame} {method}: {e}");
                        break;
                    }
                }
            }
            if !line.is_empty() {
                println!("{line} {best:>10.1}");
            }
        }
    }
}
