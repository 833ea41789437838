//! The recommended Functional_Map configuration on real camel frames,
//! scored at the correspondences a person picked with the Python tool
//! (`examples/landmarks/landmark_int64.npy`, 17 vertex pairs per pair; the
//! configuration does not read that file).
#![allow(clippy::unwrap_used)]

use dynmesh_engine::{CancelToken, NullSink, RunConfig};
use dynmesh_landmarks::{EdgeGraph, PrecomputedLandmarks};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Mean and largest geodesic error / √area(source) at the hand-picked
/// points of pairs `0 → 1` and `1 → 2`, for the maps under `results`.
fn hand_picked_errors(scene: &Path, results: &Path) -> (f64, f64) {
    let picked =
        PrecomputedLandmarks::read(&root().join("examples/landmarks/landmark_int64.npy")).unwrap();
    let mut errs = Vec::new();
    for p in 0..2 {
        let source = dynmesh_meshio::read_mesh(&scene.join(format!("model_{p}.obj"))).unwrap();
        let fmv = dynmesh_report::npy::read_npy(
            &results.join(format!("Transform_Matrices/FMV_T{:04}_T{p:04}.npy", p + 1)),
        )
        .unwrap();
        let fmv = fmv.as_i64().unwrap();
        let graph = EdgeGraph::new(&source);
        let sa = dynmesh_mesh::operators::area(&source).sqrt();
        for (j, k) in picked.resolve(p).unwrap() {
            let d = graph.dijkstra(j, None);
            errs.push(d[fmv[k as usize] as usize] / sa);
        }
    }
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    (mean, errs.iter().fold(0.0, |a: f64, &e| a.max(e)))
}

fn run(dir: &Path, polish: usize) -> (f64, f64) {
    let yaml = format!(
        "Data: {{path_str: './Mesh_models'}}\nFunctional_Map:\n  matrix_tranformation: True\n  \
         k_eigenfunctions: 20\n  descriptor: '0.6*WKS + 0.4*MKS'\n  landmarks: 'auto'\n  fm_params:\n    \
         symmetry_mode: 'landmarks+orientation+extrinsic'\n    subsample_step: 4\n    \
         extrinsic_polish: {polish}\n"
    );
    let mut config = RunConfig::from_yaml_str(&yaml, dir, false, "test.yaml").unwrap();
    let out = dir.join(format!("Results_{polish}"));
    config.set_out_root(out.clone());
    let summary = dynmesh_engine::run(&config, &NullSink, &CancelToken::new()).unwrap();
    assert!(!summary.any_failed(), "{:?}", summary.scenes);
    hand_picked_errors(&dir.join("Mesh_models/scene1"), &out.join("scene1"))
}

#[test]
fn the_recommended_maps_of_camel_frames_hit_the_hand_picked_correspondences() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("Mesh_models/scene1");
    std::fs::create_dir_all(&scene).unwrap();
    for i in 0..3 {
        let name = format!("model_{i}.obj");
        std::fs::copy(
            root().join("examples/Mesh_models/scene1").join(&name),
            scene.join(&name),
        )
        .unwrap();
    }
    // One edge is about 0.016·√area; the picking itself is that uncertain.
    let (mean, max) = run(dir.path(), dynmesh_maps::EXTRINSIC_POLISH_ITERATIONS);
    assert!(
        mean < 0.022 && max < 0.1,
        "polished: mean {mean}, max {max}"
    );
    let (raw_mean, raw_max) = run(dir.path(), 0);
    assert!(
        mean < 0.8 * raw_mean,
        "the deformation polish lowers the error: {mean} against {raw_mean} (max {raw_max})"
    );
}
