//! Bench: whole runs on the 10 bundled camel frames, through
//! `dynmesh_engine::run` as the CLI runs it: Basic_Geometry (all metrics,
//! table only, then table + plot) and the Reeb part of
//! `examples/config.yaml` (geodesic from vertex 4896, 30 bins, time graph
//! analysis and every graph similarity metric).
//!
//! `cargo bench -p dynmesh-engine --bench basic_geometry [-- ITERATIONS]`

use std::path::Path;
use std::time::Instant;

use dynmesh_engine::{CancelToken, NullSink, RunConfig};

fn main() {
    let iterations: usize = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(20);
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let out = std::env::temp_dir().join(format!("dynmesh-bench-{}", std::process::id()));
    let reeb = "Data: {path_str: './Mesh_models'}\nReeb_Graph: {compute_reeb: True, time_graph_analysis: True, reeb_scalar: 'geodesic', bins: 30, scalar_args: {vertex_ref_index: [4896]}}\nGraph_similarity: {graph_sim: True, graph_metrics: all}\n";
    let cases = [
        ("Basic_Geometry, table only", "Data: {path_str: './Mesh_models'}\nBasic_Geometry: {compute_basicGeo: True, plot_basicGeo: False, metrics: 'all'}\n".to_string()),
        ("Basic_Geometry, table + plot", "Data: {path_str: './Mesh_models'}\nBasic_Geometry: {compute_basicGeo: True, plot_basicGeo: True, metrics: 'all'}\n".to_string()),
        ("Reeb part of examples/config.yaml", reeb.to_string()),
    ];
    for (label, yaml) in cases {
        let mut config = match RunConfig::from_yaml_str(&yaml, &examples, false, "bench") {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(1);
            }
        };
        config.set_out_root(out.clone());
        let mut times = Vec::with_capacity(iterations);
        for i in 0..iterations + 1 {
            let t = Instant::now();
            let summary = match dynmesh_engine::run(&config, &NullSink, &CancelToken::new()) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("{e}");
                    std::process::exit(1);
                }
            };
            assert!(!summary.any_failed(), "{summary:?}");
            if i > 0 {
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
        }
        times.sort_by(f64::total_cmp);
        println!(
            "{label}, 10 camel frames, {} threads: min {:.2} ms  median {:.2} ms  max {:.2} ms  ({} runs)",
            rayon::current_num_threads(),
            times[0],
            times[times.len() / 2],
            times[times.len() - 1],
            times.len()
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}
