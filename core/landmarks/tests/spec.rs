//! The `landmarks` config option: every explicit shape, per-pair resolution,
//! element paths in errors, range checks.
#![allow(clippy::unwrap_used)]

use dynmesh_landmarks::{LandmarkError, LandmarkSpec, Nested};

fn n(v: impl Into<Nested>) -> Nested {
    v.into()
}

fn parse(v: Nested) -> Result<LandmarkSpec, LandmarkError> {
    LandmarkSpec::from_nested(&v, "landmarks")
}

fn err_text(v: Nested) -> String {
    parse(v).unwrap_err().to_string()
}

#[test]
fn keywords() {
    assert_eq!(
        LandmarkSpec::from_keyword("auto", "landmarks").unwrap(),
        LandmarkSpec::Auto
    );
    assert_eq!(
        LandmarkSpec::from_keyword(" Precomputed ", "landmarks").unwrap(),
        LandmarkSpec::Precomputed
    );
    assert_eq!(
        LandmarkSpec::from_keyword("None", "landmarks").unwrap(),
        LandmarkSpec::None
    );
    let e = LandmarkSpec::from_keyword("automatic", "landmarks")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("landmarks: unknown value 'automatic'"), "{e}");
    for s in [
        LandmarkSpec::None,
        LandmarkSpec::Auto,
        LandmarkSpec::Precomputed,
    ] {
        assert!(!s.is_explicit());
        assert_eq!(s.resolve(0), None);
        assert_eq!(s.check(0, 10, 10, "landmarks").unwrap(), None);
    }
    assert_eq!(parse(n(Vec::<i64>::new())).unwrap(), LandmarkSpec::None);
}

#[test]
fn shared_indices_n() {
    let s = parse(n(vec![1i64, 2, 30])).unwrap();
    assert_eq!(s, LandmarkSpec::Shared(vec![1, 2, 30]));
    assert!(s.is_explicit());
    for p in [0, 1, 1000] {
        assert_eq!(s.resolve(p), Some(vec![(1, 1), (2, 2), (30, 30)]));
    }
    assert!(s.coverage_warnings(9, "landmarks").is_empty());
}

#[test]
fn per_pair_indices_n_m() {
    // One list has a length other than 2, so these are index lists.
    let s = parse(n(vec![vec![1i64, 2, 3], vec![4, 5]])).unwrap();
    assert_eq!(
        s,
        LandmarkSpec::PerPairShared(vec![vec![1, 2, 3], vec![4, 5]])
    );
    assert_eq!(s.resolve(0), Some(vec![(1, 1), (2, 2), (3, 3)]));
    assert_eq!(s.resolve(1), Some(vec![(4, 4), (5, 5)]));
    // Fewer lists than pairs: the rest without landmarks.
    assert_eq!(s.resolve(2), None);
    assert_eq!(s.resolve(8), None);
    let w = s.coverage_warnings(9, "landmarks");
    assert_eq!(w.len(), 1);
    assert!(w[0].contains("2 landmark lists for 9 pairs"), "{}", w[0]);
    assert!(s.coverage_warnings(2, "landmarks").is_empty());
    assert!(s.coverage_warnings(1, "landmarks")[0].contains("ignored"));
    // An empty list: that transformation has no landmarks.
    let s = parse(n(vec![vec![7i64, 8], vec![], vec![9, 10]])).unwrap();
    assert_eq!(
        s,
        LandmarkSpec::PerPairShared(vec![vec![7, 8], vec![], vec![9, 10]])
    );
    assert_eq!(s.resolve(0), Some(vec![(7, 7), (8, 8)]));
    assert_eq!(s.resolve(1), None);
    assert_eq!(s.resolve(2), Some(vec![(9, 9), (10, 10)]));
}

#[test]
fn pairs_2_n() {
    // Every inner list has two entries: [source, target] pairs.
    let s = parse(n(vec![vec![1i64, 2], vec![3, 4], vec![5, 60]])).unwrap();
    assert_eq!(s, LandmarkSpec::Pairs(vec![(1, 2), (3, 4), (5, 60)]));
    for p in [0, 5, 99] {
        assert_eq!(s.resolve(p), Some(vec![(1, 2), (3, 4), (5, 60)]));
    }
    assert_eq!(s.n_lists(), None);
}

#[test]
fn per_pair_pairs_m_2_n() {
    let s = parse(n(vec![
        vec![vec![1i64, 2], vec![3, 4]],
        vec![],
        vec![vec![5, 6], vec![7, 8], vec![9, 10]],
    ]))
    .unwrap();
    assert_eq!(
        s,
        LandmarkSpec::PerPairPairs(vec![
            vec![(1, 2), (3, 4)],
            vec![],
            vec![(5, 6), (7, 8), (9, 10)]
        ])
    );
    assert_eq!(s.resolve(0), Some(vec![(1, 2), (3, 4)]));
    assert_eq!(s.resolve(1), None);
    assert_eq!(s.resolve(2), Some(vec![(5, 6), (7, 8), (9, 10)]));
    assert_eq!(s.resolve(3), None);
    assert_eq!(s.n_lists(), Some(3));
    assert_eq!(s.coverage_warnings(9, "landmarks").len(), 1);
}

#[test]
fn bad_elements_name_their_path() {
    let e = err_text(n(vec![1i64, -2, 3]));
    assert_eq!(e, "landmarks[1]: expected a vertex index ≥ 0, got -2");
    let e = err_text(n(vec![vec![1i64, 2, 3], vec![4, -5]]));
    assert_eq!(e, "landmarks[1][1]: expected a vertex index ≥ 0, got -5");
    let e = err_text(n(vec![vec![1i64, 2], vec![3, -4]]));
    assert_eq!(e, "landmarks[1][1]: expected a vertex index ≥ 0, got -4");
    let e = err_text(n(vec![vec![vec![1i64, 2], vec![3, 4, 5]]]));
    assert!(
        e.starts_with("landmarks[0][1]: expected a [source, target] pair"),
        "{e}"
    );
    let e = err_text(n(vec![vec![vec![1i64, 2]], vec![vec![3, -1]]]));
    assert_eq!(e, "landmarks[1][0][1]: expected a vertex index ≥ 0, got -1");
    let e = err_text(n(vec![vec![vec![vec![1i64, 2]]]]));
    assert!(
        e.starts_with("landmarks[0][0]: expected a [source, target] pair"),
        "{e}"
    );
    // Mixed depths.
    let e = err_text(Nested::List(vec![Nested::Int(1), n(vec![2i64])]));
    assert!(
        e.starts_with("landmarks[1]: expected a vertex index"),
        "{e}"
    );
    let e = err_text(Nested::List(vec![n(vec![1i64, 2]), Nested::Int(3)]));
    assert!(
        e.starts_with("landmarks[1]: expected a list of vertex indices"),
        "{e}"
    );
    let e = err_text(Nested::List(vec![n(vec![vec![1i64, 2]]), n(vec![3i64, 4])]));
    assert!(
        e.starts_with("landmarks[1][0]: expected a [source, target] pair"),
        "{e}"
    );
    // Not a list; index too large.
    assert!(err_text(Nested::Int(3)).starts_with("landmarks: expected"));
    let e = err_text(n(vec![5_000_000_000i64]));
    assert!(
        e.starts_with("landmarks[0]: vertex index 5000000000 is too large"),
        "{e}"
    );
}

#[test]
fn range_checks_name_pair_and_element() {
    let s = parse(n(vec![vec![1i64, 2], vec![3, 99]])).unwrap();
    assert_eq!(
        s.check(4, 100, 100, "landmarks").unwrap(),
        Some(vec![(1, 2), (3, 99)])
    );
    let e = s.check(4, 100, 50, "landmarks").unwrap_err();
    assert_eq!(
        e,
        LandmarkError::VertexOutOfRange {
            pair: 4,
            path: "landmarks[1][1]".into(),
            mesh: 2,
            index: 99,
            n_vertices: 50
        }
    );
    let text = e.to_string();
    assert!(text.contains("pair 4 (T0004→T0005)"), "{text}");
    assert!(text.contains("landmarks[1][1] = 99"), "{text}");
    assert!(text.contains("mesh 2 (frame T0005, 50 vertices)"), "{text}");

    let s = parse(n(vec![vec![vec![1i64, 2]], vec![vec![3, 4], vec![70, 5]]])).unwrap();
    assert!(s.check(0, 10, 10, "landmarks").is_ok());
    match s.check(1, 10, 10, "landmarks").unwrap_err() {
        LandmarkError::VertexOutOfRange {
            pair,
            path,
            mesh,
            index,
            ..
        } => {
            assert_eq!(
                (pair, path.as_str(), mesh, index),
                (1, "landmarks[1][1][0]", 1, 70)
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(s.check(2, 10, 10, "landmarks").unwrap(), None);

    let s = parse(n(vec![0i64, 9])).unwrap();
    match s.check(0, 10, 9, "landmarks").unwrap_err() {
        LandmarkError::VertexOutOfRange { path, mesh, .. } => {
            assert_eq!((path.as_str(), mesh), ("landmarks[1]", 2));
        }
        other => panic!("{other:?}"),
    }
    let s = parse(n(vec![vec![0i64, 9, 3], vec![12]])).unwrap();
    match s.check(1, 10, 20, "landmarks").unwrap_err() {
        LandmarkError::VertexOutOfRange { path, mesh, .. } => {
            assert_eq!((path.as_str(), mesh), ("landmarks[1][0]", 1));
        }
        other => panic!("{other:?}"),
    }
}
