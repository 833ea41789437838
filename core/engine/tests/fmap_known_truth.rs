//! The recommended Functional_Map configuration of `dynmesh run` against a
//! KNOWN correspondence of every vertex, in the situation of a pair of
//! camel frames: another triangulation of frame 0
//! (`benches/data/camel0_remeshed.obj`, 3,500 vertices against 4,999) whose
//! hind and fore legs swing by ±0.8 rad about the tops of the legs
//! (`support/articulate.rs`), a large motion that the 3-D nearest vertex
//! gets wrong. The truth of each vertex is its closest point on frame 0
//! before the motion (`benches/data/camel0_remeshed_truth.txt`).
#![allow(clippy::unwrap_used)]

#[path = "support/articulate.rs"]
mod articulate;
#[path = "support/truth.rs"]
mod truth;

use articulate::articulated;
use dynmesh_engine::{CancelToken, NullSink, RunConfig};
use dynmesh_landmarks::EdgeGraph;
use dynmesh_maps::fixtures::camel;
use dynmesh_mesh::vec3::{norm, sub};
use std::path::PathBuf;
use truth::{Truth, nearest_vertex, read_truth, score};

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/data")
}

#[test]
fn the_articulation_swings_the_legs_and_keeps_the_rest_rigid_and_whole() {
    let m = camel(0);
    let a = articulated(&m, 0.8);
    let (v, w) = (m.vertices(), a.vertices());
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[1]), b.max(p[1]))
        });
    let h = hi - lo;
    // Above 55 % of the height nothing moves; the hooves (lowest 5 %)
    // move by more than a quarter of the height.
    for i in 0..v.len() {
        let moved = norm(sub(v[i], w[i]));
        if v[i][1] > lo + 0.55 * h {
            assert_eq!(moved, 0.0, "vertex {i} above the hips moved");
        }
        if v[i][1] < lo + 0.05 * h {
            assert!(moved > 0.25 * h, "hoof vertex {i} moved by {moved}");
        }
    }
    // The faces of the legs (below 40 %) and of the body (above 55 %) keep
    // their edge lengths; the joints stretch, but no edge tears.
    let (mut changed, mut edges, mut worst) = (0, 0, 1.0f64);
    for f in m.faces() {
        let rigid = f.iter().all(|&i| v[i as usize][1] < lo + 0.40 * h)
            || f.iter().all(|&i| v[i as usize][1] > lo + 0.55 * h);
        for c in 0..3 {
            let (i, j) = (f[c] as usize, f[(c + 1) % 3] as usize);
            let (l0, l1) = (norm(sub(v[i], v[j])), norm(sub(w[i], w[j])));
            if rigid {
                assert!((l1 - l0).abs() <= 1e-9 * l0, "edge {i}-{j}: {l0} → {l1}");
            }
            let ratio = (l1 / l0).max(l0 / l1);
            worst = worst.max(ratio);
            changed += usize::from(ratio > 1.1);
            edges += 1;
        }
    }
    let share = changed as f64 / edges as f64;
    assert!(
        share < 0.1 && worst < 5.0,
        "{share} of the edges changed by 10 %, worst {worst}"
    );
}

#[test]
fn the_recommended_map_of_a_remeshed_galloping_copy_meets_the_accuracy_goal() {
    let source = camel(0);
    let remeshed = dynmesh_meshio::read_mesh(&data().join("camel0_remeshed.obj")).unwrap();
    let truth = read_truth(&data().join("camel0_remeshed_truth.txt"));
    assert_eq!(truth.len(), remeshed.n_vertices());
    assert!(truth.iter().all(|t| matches!(t, Truth::Point(..))));
    let target = articulated(&remeshed, 0.8);
    // The motion is large: the hooves move by more than twice the error
    // threshold of the goal (0.1·√area).
    let moved = remeshed
        .vertices()
        .iter()
        .zip(target.vertices())
        .map(|(a, b)| norm(sub(*a, *b)))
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
    let nn = nearest_vertex(&source, target.vertices());
    let (nn_mean, nn_share) = score(&source, &graph, &nn, &truth);
    assert!(
        nn_share > 0.1 && nn_mean > 2.0 * mean,
        "nearest vertex: {nn_mean}, {nn_share}"
    );
}
