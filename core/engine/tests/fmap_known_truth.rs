//! The recommended Functional_Map configuration of `dynmesh run` against a
//! KNOWN correspondence of every vertex, in the situation of a pair of
//! camel frames: another triangulation of frame 0
//! (`benches/data/camel0_remeshed.obj`, 3,500 vertices against 4,999) whose
//! four legs swing by ±0.8 rad about their hips, a large, nearly isometric
//! motion that the 3-D nearest vertex gets wrong. The truth of each vertex
//! is its closest point on frame 0 before the motion
//! (`benches/data/camel0_remeshed_truth.txt`).
#![allow(clippy::unwrap_used)]

#[path = "support/truth.rs"]
mod truth;

use dynmesh_engine::{CancelToken, NullSink, RunConfig};
use dynmesh_landmarks::EdgeGraph;
use dynmesh_maps::fixtures::{articulated, camel};
use std::path::PathBuf;
use truth::{Truth, read_truth, score};

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/data")
}

#[test]
fn the_recommended_map_of_a_remeshed_galloping_copy_meets_the_accuracy_goal() {
    let source = camel(0);
    let remeshed = dynmesh_meshio::read_mesh(&data().join("camel0_remeshed.obj")).unwrap();
    let truth = read_truth(&data().join("camel0_remeshed_truth.txt"));
    assert_eq!(truth.len(), remeshed.n_vertices());
    let target = articulated(&remeshed, 0.8);
    // The motion is large: the hooves move by more than twice the error
    // threshold of the goal (0.1·√area).
    let moved = remeshed
        .vertices()
        .iter()
        .zip(target.vertices())
        .map(|(a, b)| truth::dist(*a, *b))
        .fold(0.0, f64::max);
    let sa = dynmesh_mesh::operators::area(&source).sqrt();
    assert!(
        moved > 0.25 * sa,
        "largest displacement {moved} against √area {sa}"
    );

    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("Mesh_models/scene1");
    std::fs::create_dir_all(&scene).unwrap();
    std::fs::copy(
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/Mesh_models/scene1/model_0.obj"),
        scene.join("model_0.obj"),
    )
    .unwrap();
    dynmesh_meshio::write_mesh(&scene.join("model_1.obj"), &target).unwrap();
    let yaml = "Data: {path_str: './Mesh_models'}\nFunctional_Map:\n  matrix_tranformation: True\n  \
                k_eigenfunctions: 20\n  descriptor: '0.6*WKS + 0.4*MKS'\n  landmarks: 'auto'\n  \
                fm_params:\n    symmetry_mode: 'landmarks+orientation+extrinsic'\n    \
                subsample_step: 4\n";
    let mut config = RunConfig::from_yaml_str(yaml, dir.path(), false, "test.yaml").unwrap();
    let out = dir.path().join("Results");
    config.set_out_root(out.clone());
    let summary = dynmesh_engine::run(&config, &NullSink, &CancelToken::new()).unwrap();
    assert!(!summary.any_failed(), "{:?}", summary.scenes);

    let fmv =
        dynmesh_report::npy::read_npy(&out.join("scene1/Transform_Matrices/FMV_T0001_T0000.npy"))
            .unwrap();
    let fmv = fmv.as_i64().unwrap();
    assert_eq!(fmv.len(), target.n_vertices());
    assert!(
        fmv.iter()
            .all(|&i| (0..source.n_vertices() as i64).contains(&i))
    );
    let p2p: Vec<u32> = fmv.iter().map(|&i| i as u32).collect();
    let graph = EdgeGraph::new(&source);
    let (mean, share) = score(&source, &graph, &p2p, &truth);
    // The goal for camel pairs: ≤ 0.03·√area on average and ≤ 2 %
    // of the vertices beyond 0.1·√area.
    assert!(mean <= 0.03 && share <= 0.02, "mean {mean}, share {share}");

    // The 3-D nearest vertex, scored the same way, is far off: the case is
    // not one that a small-motion map solves.
    let nn: Vec<u32> = target
        .vertices()
        .iter()
        .map(|p| {
            (0..source.n_vertices())
                .min_by(|&a, &b| {
                    truth::dist(source.vertices()[a], *p)
                        .total_cmp(&truth::dist(source.vertices()[b], *p))
                })
                .unwrap() as u32
        })
        .collect();
    let (nn_mean, nn_share) = score(&source, &graph, &nn, &truth);
    assert!(
        nn_share > 0.1 && nn_mean > 2.0 * mean,
        "nearest vertex: {nn_mean}, {nn_share}"
    );
    assert!(truth.iter().all(|t| matches!(t, Truth::Point(..))));
}
