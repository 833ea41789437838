//! `landmark.npy`: the real object file and its int64 twin, and synthetic
//! layouts.
#![allow(clippy::unwrap_used)]

use std::path::Path;

use dynmesh_landmarks::{LandmarkError, PrecomputedLandmarks, precomputed_path};
use dynmesh_report::npy::{NpyArray, PyValue};

const CAMEL: &str = "/work/shared/data/camel";
/// Vertex counts of the camel frames model_0 … model_9.
const COUNTS: [usize; 10] = [4999, 5001, 5002, 5001, 5001, 5002, 5001, 5001, 5001, 5000];

#[test]
fn camel_object_and_int64_files_agree() {
    let dir = Path::new(CAMEL);
    if !dir.exists() {
        eprintln!("skipped: {CAMEL} not present");
        return;
    }
    let obj = PrecomputedLandmarks::read(&precomputed_path(dir)).unwrap();
    let int = PrecomputedLandmarks::read(&dir.join("landmark_int64.npy")).unwrap();
    assert_eq!(obj.per_pair, int.per_pair);
    assert_eq!(obj.per_pair.len(), 9);
    for (t, pairs) in obj.per_pair.iter().enumerate() {
        assert_eq!(pairs.len(), 17, "transformation {t}");
        // Chained selection: the targets of T{t}→T{t+1} are the sources of
        // the next transformation.
        if t > 0 {
            let prev: Vec<u32> = obj.per_pair[t - 1].iter().map(|p| p.1).collect();
            let cur: Vec<u32> = pairs.iter().map(|p| p.0).collect();
            assert_eq!(prev, cur, "transformation {t}");
        }
        // In range for the bundled frames (their vertex counts differ).
        assert!(
            obj.check(t, COUNTS[t], COUNTS[t + 1]).unwrap().is_some(),
            "pair {t}"
        );
    }
    // Checked against the wrong sizes (4999 for every frame), pair 1 fails
    // and the error names the element.
    assert!(obj.check(0, 4999, 4999).is_ok());
    match obj.check(1, 4999, 4999).unwrap_err() {
        LandmarkError::VertexOutOfRange {
            pair,
            path,
            mesh,
            index,
            n_vertices,
        } => {
            assert_eq!((pair, mesh, index, n_vertices), (1, 2, 4999, 4999));
            assert!(path.ends_with("landmark.npy[1][13][1]"), "{path}");
        }
        other => panic!("{other:?}"),
    }
    let (kept, warnings) =
        dynmesh_landmarks::spec::retain_in_range(1, &obj.resolve(1).unwrap(), 4999, 4999);
    assert_eq!(kept.len(), 16);
    assert_eq!(warnings.len(), 1);
    assert_eq!(obj.resolve(9), None);
    assert!(obj.coverage_warnings(9).is_empty());
    // The raw array is (9, 17, 2) and entry t, row j is (source, target).
    let raw = dynmesh_report::npy::read_npy(&dir.join("landmark_int64.npy")).unwrap();
    assert_eq!(raw.shape(), &[9, 17, 2]);
    let data = raw.as_i64().unwrap();
    for t in 0..9 {
        for j in 0..17 {
            let (s, g) = obj.per_pair[t][j];
            assert_eq!(i64::from(s), data[(t * 17 + j) * 2]);
            assert_eq!(i64::from(g), data[(t * 17 + j) * 2 + 1]);
        }
    }
}

#[test]
fn synthetic_layouts() {
    // int (2, 3, 2)
    let a = NpyArray::I64 {
        shape: vec![2, 3, 2],
        data: vec![1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12],
    };
    let p = PrecomputedLandmarks::from_npy(&a, "landmark.npy").unwrap();
    assert_eq!(
        p.per_pair,
        vec![
            vec![(1, 2), (3, 4), (5, 6)],
            vec![(7, 8), (9, 10), (11, 12)]
        ]
    );
    assert_eq!(p.resolve(2), None);
    assert_eq!(p.coverage_warnings(5).len(), 1);
    // object (3,): ragged lists, None, a nested (2, n) array.
    let pair = |a: i64, b: i64| PyValue::List(vec![PyValue::Int(a), PyValue::Int(b)]);
    let a = NpyArray::Object {
        shape: vec![3],
        items: vec![
            PyValue::List(vec![pair(1, 2)]),
            PyValue::None,
            PyValue::Array(NpyArray::I64 {
                shape: vec![2, 3],
                data: vec![1, 2, 3, 4, 5, 6],
            }),
        ],
    };
    let p = PrecomputedLandmarks::from_npy(&a, "landmark.npy").unwrap();
    assert_eq!(
        p.per_pair,
        vec![vec![(1, 2)], vec![], vec![(1, 4), (2, 5), (3, 6)]]
    );
    assert_eq!(p.resolve(1), None);
    // Out of range, with the element path.
    match p.check(2, 10, 6).unwrap_err() {
        LandmarkError::VertexOutOfRange {
            pair,
            path,
            mesh,
            index,
            ..
        } => {
            assert_eq!(
                (pair, path.as_str(), mesh, index),
                (2, "landmark.npy[2][2][1]", 2, 6)
            );
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_files_are_errors() {
    let a = NpyArray::I64 {
        shape: vec![2, 3],
        data: vec![1, 2, 3, 4, 5, 6],
    };
    let e = PrecomputedLandmarks::from_npy(&a, "landmark.npy")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("landmark.npy[0][0]: expected a [source, target] pair"),
        "{e}"
    );
    let a = NpyArray::I64 {
        shape: vec![1, 1, 2],
        data: vec![-1, 2],
    };
    let e = PrecomputedLandmarks::from_npy(&a, "landmark.npy")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "landmark.npy[0][0][0]: expected a vertex index ≥ 0, got -1"
    );
    let a = NpyArray::Bool {
        shape: vec![1],
        data: vec![true],
    };
    assert!(PrecomputedLandmarks::from_npy(&a, "x").is_err());
    let a = NpyArray::Object {
        shape: vec![1],
        items: vec![PyValue::Str("a".into())],
    };
    assert!(PrecomputedLandmarks::from_npy(&a, "x").is_err());
    assert!(matches!(
        PrecomputedLandmarks::read(Path::new("/nonexistent/landmark.npy")),
        Err(LandmarkError::Read(_))
    ));
}
