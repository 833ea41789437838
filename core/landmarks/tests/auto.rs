//! Automatic landmarks: sampling, matching, rejection.
#![allow(clippy::unwrap_used)]

mod common;

use std::time::Instant;

use common::*;
use dynmesh_landmarks::{
    CandidateStatus, DescriptorRows, LandmarkError, LandmarkParams, MatchMode, Rejection,
    auto_landmarks, farthest_point_sampling, filter_candidates, match_landmarks,
};
use dynmesh_mesh::shapes;
use dynmesh_spectral::{EigenOptions, eigenpairs};

fn params(mode: MatchMode) -> LandmarkParams {
    LandmarkParams {
        match_mode: mode,
        ..LandmarkParams::default()
    }
}

fn check_result(
    m1: &dynmesh_mesh::TriMesh,
    m2: &dynmesh_mesh::TriMesh,
    r: &dynmesh_landmarks::AutoLandmarks,
    p: &LandmarkParams,
) {
    let kept: Vec<(u32, u32)> = r
        .candidates
        .iter()
        .filter(|c| c.is_kept())
        .map(|c| (c.source, c.target))
        .collect();
    assert_eq!(kept, r.pairs);
    assert!(r.pairs.len() >= p.min_landmarks, "{:#?}", r.report_lines());
    let diag = diagonal(m1);
    assert!((r.diagonal - diag).abs() < 1e-12 * diag);
    let (p1, p2) = (m1.vertices(), m2.vertices());
    for &(s, t) in &r.pairs {
        let a = p1[s as usize];
        let b = p2[t as usize];
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        assert!(
            d <= p.max_rel_dist * diag,
            "pair ({s}, {t}) moved {d} > {}",
            p.max_rel_dist * diag
        );
    }
    // Spread: the kept sources are far apart on mesh 1.
    let h = mean_edge_length(m1);
    let src: Vec<u32> = r.pairs.iter().map(|p| p.0).collect();
    let mut min_d = f64::INFINITY;
    for (i, &s) in src.iter().enumerate() {
        let d = dynmesh_reeb::dijkstra_distance(m1, &[s]).unwrap();
        for &t in &src[i + 1..] {
            min_d = min_d.min(d[t as usize]);
        }
    }
    assert!(
        min_d > 10.0 * h,
        "closest landmarks {min_d} apart, mean edge {h}"
    );
    // Distinct targets.
    let mut t: Vec<u32> = r.pairs.iter().map(|p| p.1).collect();
    t.sort_unstable();
    t.dedup();
    assert_eq!(t.len(), r.pairs.len());
}

/// A smooth displacement of every vertex (same connectivity).
fn wobble(m: &dynmesh_mesh::TriMesh, amp: f64) -> dynmesh_mesh::TriMesh {
    let v = m
        .vertices()
        .iter()
        .map(|p| {
            [
                p[0] + amp * (3.0 * p[1]).sin(),
                p[1] + amp * (2.0 * p[2]).cos(),
                p[2] + amp * (2.5 * p[0]).sin(),
            ]
        })
        .collect();
    m.with_vertices(v).unwrap()
}

#[test]
fn camel_pair_extrinsic_and_identity() {
    let (m1, m2) = (camel(0), camel(1));
    // Frames of different sizes (4999, 5001): identity is an error.
    assert_eq!(
        auto_landmarks(&m1, &m2, &params(MatchMode::Identity), None).unwrap_err(),
        LandmarkError::IdentityMismatch { n1: 4999, n2: 5001 }
    );
    let m3 = wobble(&m1, 0.005 * diagonal(&m1));
    for (mode, m2) in [(MatchMode::Extrinsic, &m2), (MatchMode::Identity, &m3)] {
        let m2 = m2.clone();
        let p = params(mode);
        let t = Instant::now();
        let r = auto_landmarks(&m1, &m2, &p, None).unwrap();
        eprintln!("auto {} on camel: {:?}", mode.name(), t.elapsed());
        for l in r.report_lines() {
            eprintln!("{l}");
        }
        assert_eq!(r.candidates.len(), 12);
        check_result(&m1, &m2, &r, &p);
        // These frames are close: nearly everything survives.
        assert!(r.pairs.len() >= 10, "{:#?}", r.report_lines());
    }
}

#[test]
fn camel_pair_hybrid() {
    let (m1, m2) = (camel(0), camel(1));
    let opts = EigenOptions::default();
    let (e1, e2) = (
        eigenpairs(&m1, 30, &opts).unwrap(),
        eigenpairs(&m2, 30, &opts).unwrap(),
    );
    let (d1, d2) = (hks(&e1, 8), hks(&e2, 8));
    let rows = DescriptorRows {
        source: &d1,
        target: &d2,
        n_columns: 8,
    };
    let p = LandmarkParams::default();
    let t = Instant::now();
    let r = auto_landmarks(&m1, &m2, &p, Some(&rows)).unwrap();
    eprintln!("auto hybrid on camel: {:?}", t.elapsed());
    for l in r.report_lines() {
        eprintln!("{l}");
    }
    check_result(&m1, &m2, &r, &p);
    assert!(r.candidates.iter().all(|c| c.descriptor_distance.is_some()));
    // Hybrid and extrinsic agree on most landmarks (aligned frames).
    let e = auto_landmarks(&m1, &m2, &params(MatchMode::Extrinsic), None).unwrap();
    let near = r
        .pairs
        .iter()
        .filter(|(s, t)| {
            e.candidates.iter().any(|c| {
                c.source == *s && {
                    let (a, b) = (m2.vertices()[c.target as usize], m2.vertices()[*t as usize]);
                    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
                        < 0.05 * r.diagonal
                }
            })
        })
        .count();
    assert!(near * 2 >= r.pairs.len(), "{near} of {}", r.pairs.len());
    // Missing or malformed descriptors.
    assert_eq!(
        auto_landmarks(&m1, &m2, &p, None).unwrap_err(),
        LandmarkError::MissingDescriptors
    );
    let bad = DescriptorRows {
        source: &d1[..10],
        target: &d2,
        n_columns: 8,
    };
    assert!(matches!(
        auto_landmarks(&m1, &m2, &p, Some(&bad)),
        Err(LandmarkError::LengthMismatch { .. })
    ));
}

#[test]
fn sampling_starts_at_extremities_and_is_deterministic() {
    let m = camel(0);
    let s = farthest_point_sampling(&m, 12).unwrap();
    assert_eq!(s.len(), 12);
    assert_eq!(s, farthest_point_sampling(&m, 12).unwrap());
    let mut u = s.clone();
    u.sort_unstable();
    u.dedup();
    assert_eq!(u.len(), 12);
    // The first two samples are (nearly) a geodesic diameter: the second is
    // the farthest vertex from the first, and no vertex is much farther
    // from the first sample's farthest point than the second.
    let d0 = dynmesh_reeb::dijkstra_distance(&m, &[s[0]]).unwrap();
    let max0 = d0.iter().copied().fold(0.0, f64::max);
    assert_eq!(d0[s[1] as usize], max0);
    let d1 = dynmesh_reeb::dijkstra_distance(&m, &[s[1]]).unwrap();
    let max1 = d1.iter().copied().fold(0.0, f64::max);
    assert!(max1 <= 1.05 * max0);
    // Farthest-point property: each sample is the farthest from the earlier ones.
    for i in 2..s.len() {
        let d = dynmesh_reeb::dijkstra_distance(&m, &s[..i]).unwrap();
        let max = d.iter().copied().fold(0.0, f64::max);
        assert_eq!(d[s[i] as usize], max, "sample {i}");
    }
}

#[test]
fn shuffled_copy_extrinsic_is_exact() {
    let m1 = camel(3);
    let perm = permutation(m1.n_vertices(), 7);
    let m2 = shuffled(&m1, &perm);
    let p = params(MatchMode::Extrinsic);
    let r = auto_landmarks(&m1, &m2, &p, None).unwrap();
    assert_eq!(r.pairs.len(), 12, "{:#?}", r.report_lines());
    for &(s, t) in &r.pairs {
        assert_eq!(t, perm[s as usize], "source {s}");
    }
    for c in &r.candidates {
        assert_eq!(c.displacement, 0.0);
        assert!(c.distortion.unwrap() < 1e-12);
    }
    // Identity on the shuffled copy: wrong targets, all far → rejected.
    let r = auto_landmarks(&m1, &m2, &params(MatchMode::Identity), None).unwrap();
    assert!(r.pairs.is_empty());
    assert_eq!(r.warnings.len(), 1);
    assert!(
        r.warnings[0].contains("without landmarks"),
        "{}",
        r.warnings[0]
    );
}

#[test]
fn distortion_rejects_a_wrong_candidate() {
    let m1 = camel(0);
    let m2 = m1.clone();
    let p = LandmarkParams {
        match_mode: MatchMode::Identity,
        // The wrong target is far in space too: let only the distortion test act.
        max_rel_dist: f64::INFINITY,
        ..LandmarkParams::default()
    };
    let src = farthest_point_sampling(&m1, 12).unwrap();
    let (mut cand, _) = match_landmarks(&m1, &m2, &src, &p, None).unwrap();
    // Candidate 5 gets the vertex farthest from its true partner that is
    // not one of the other targets.
    let d = dynmesh_reeb::dijkstra_distance(&m2, &[cand[5].target]).unwrap();
    let wrong = (0..m2.n_vertices() as u32)
        .filter(|v| !src.contains(v))
        .max_by(|&a, &b| d[a as usize].total_cmp(&d[b as usize]))
        .unwrap();
    cand[5].target = wrong;
    let (a, b) = (
        m1.vertices()[src[5] as usize],
        m2.vertices()[wrong as usize],
    );
    eprintln!(
        "wrong target moved {} diag",
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
            / diagonal(&m1)
    );
    let r = filter_candidates(&m1, &m2, cand, &p).unwrap();
    for (i, c) in r.candidates.iter().enumerate() {
        if i == 5 {
            match &c.status {
                CandidateStatus::Rejected(Rejection::Distortion { distortion, max }) => {
                    assert!(distortion > max);
                }
                other => panic!("{other:?}"),
            }
        } else {
            assert!(c.is_kept(), "#{i}: {:?}", c.status);
            assert!(c.distortion.unwrap() < 1e-12);
        }
    }
    assert_eq!(r.pairs.len(), 11);
    let lines = r.report_lines();
    assert_eq!(lines.len(), 13);
    assert!(lines[0].contains("12 candidates, 11 kept"), "{}", lines[0]);
    assert!(
        lines[6].contains("rejected (geodesic distortion"),
        "{}",
        lines[6]
    );
    // max_rel_dist alone catches a target far in space.
    let far = (0..m2.n_vertices() as u32)
        .max_by(|&a, &b| {
            let x = m1.vertices()[src[1] as usize];
            let d = |v: u32| {
                let y = m2.vertices()[v as usize];
                (x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)
            };
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let r = dynmesh_landmarks::filter_pairs(
        &m1,
        &m2,
        &[(src[0], src[0]), (src[1], far)],
        &LandmarkParams {
            min_landmarks: 1,
            ..LandmarkParams::default()
        },
    )
    .unwrap();
    assert!(matches!(
        r.candidates[1].status,
        CandidateStatus::Rejected(Rejection::Displacement { .. })
    ));
    assert_eq!(r.pairs, vec![(src[0], src[0])]);
}

#[test]
fn duplicates_keep_the_better() {
    let m1 = camel(0);
    let m2 = m1.clone();
    let src = farthest_point_sampling(&m1, 6).unwrap();
    let mut pairs: Vec<(u32, u32)> = src.iter().map(|&s| (s, s)).collect();
    // A neighbour of src[2] mapped onto src[2] as well: the exact one stays.
    let nb = m1
        .faces()
        .iter()
        .find(|f| f.contains(&src[2]))
        .map(|f| *f.iter().find(|&&v| v != src[2]).unwrap())
        .unwrap();
    pairs.push((nb, src[2]));
    let p = LandmarkParams {
        min_landmarks: 1,
        ..LandmarkParams::default()
    };
    let r = dynmesh_landmarks::filter_pairs(&m1, &m2, &pairs, &p).unwrap();
    assert_eq!(
        r.candidates[6].status,
        CandidateStatus::Rejected(Rejection::DuplicateTarget {
            kept_source: src[2]
        })
    );
    assert_eq!(r.pairs.len(), 6);
}

#[test]
fn too_few_and_bad_inputs() {
    let (m1, m2) = (camel(0), camel(1));
    let p = LandmarkParams {
        n_landmarks: 12,
        min_landmarks: 13,
        match_mode: MatchMode::Extrinsic,
        ..LandmarkParams::default()
    };
    let r = auto_landmarks(&m1, &m2, &p, None).unwrap();
    assert!(r.pairs.is_empty());
    assert!(r.candidates.iter().all(|c| !c.is_kept()));
    assert!(r.candidates.iter().any(|c| matches!(
        c.status,
        CandidateStatus::Rejected(Rejection::TooFewLandmarks { min: 13, .. })
    )));
    assert_eq!(r.warnings.len(), 1);

    let sphere = shapes::icosphere(2, 1.0);
    let e = auto_landmarks(&m1, &sphere, &params(MatchMode::Identity), None).unwrap_err();
    assert_eq!(
        e,
        LandmarkError::IdentityMismatch {
            n1: m1.n_vertices(),
            n2: sphere.n_vertices()
        }
    );
    assert!(e.to_string().contains("same number of vertices"));

    for bad in [
        LandmarkParams {
            n_landmarks: 0,
            ..LandmarkParams::default()
        },
        LandmarkParams {
            max_rel_dist: -1.0,
            ..LandmarkParams::default()
        },
        LandmarkParams {
            max_distortion: f64::NAN,
            ..LandmarkParams::default()
        },
        LandmarkParams {
            weight: -1.0,
            ..LandmarkParams::default()
        },
        LandmarkParams {
            search_rel_radius: f64::INFINITY,
            ..LandmarkParams::default()
        },
        LandmarkParams {
            descriptor: Some("XYZ".into()),
            ..LandmarkParams::default()
        },
    ] {
        let e = bad.validate().unwrap_err();
        assert!(e.to_string().starts_with("landmark_params."), "{e}");
    }
    assert!(
        LandmarkParams {
            descriptor: Some("wks".into()),
            ..LandmarkParams::default()
        }
        .validate()
        .is_ok()
    );
    assert_eq!(MatchMode::from_name("Hybrid").unwrap(), MatchMode::Hybrid);
    assert!(
        MatchMode::from_name("nearest")
            .unwrap_err()
            .to_string()
            .starts_with("landmark_params.match: unknown value 'nearest'")
    );
}

#[test]
fn several_components_and_unreachable_targets() {
    // Mesh 1: a torus plus a small sphere far away; sampling stays on the
    // torus (largest component).
    let torus = shapes::torus(1.0, 0.4, 40, 16);
    let m1 = shapes::concat(&[
        torus.clone(),
        shapes::translate(&shapes::icosphere(1, 0.2), [3.0, 0.0, 0.0]),
    ]);
    let nt = torus.n_vertices() as u32;
    let s = farthest_point_sampling(&m1, 8).unwrap();
    assert!(s.iter().all(|&v| v < nt));
    let p = LandmarkParams {
        match_mode: MatchMode::Identity,
        n_landmarks: 8,
        ..LandmarkParams::default()
    };
    let r = auto_landmarks(&m1, &m1, &p, None).unwrap();
    assert_eq!(r.pairs.len(), 8);
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("2 connected components"))
    );
    // A target on the other component: its geodesic distances are +∞.
    let mut pairs: Vec<(u32, u32)> = s.iter().map(|&v| (v, v)).collect();
    pairs[3].1 = nt + 1;
    let p = LandmarkParams {
        max_rel_dist: f64::INFINITY,
        ..p
    };
    let r = dynmesh_landmarks::filter_pairs(&m1, &m1, &pairs, &p).unwrap();
    match &r.candidates[3].status {
        CandidateStatus::Rejected(Rejection::Distortion { distortion, .. }) => {
            assert!(distortion.is_infinite())
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(r.pairs.len(), 7);
}

#[test]
fn speed_5000_vertices() {
    let (m1, m2) = (camel(0), camel(1));
    let p = params(MatchMode::Extrinsic);
    let _ = auto_landmarks(&m1, &m2, &p, None).unwrap();
    let t = Instant::now();
    let reps = 5;
    for _ in 0..reps {
        let _ = auto_landmarks(&m1, &m2, &p, None).unwrap();
    }
    let per = t.elapsed() / reps;
    eprintln!("auto_landmarks (12, extrinsic, 4999 vertices): {per:?} per pair");
    // Generous bound for unoptimised test builds; see the release timing.
    assert!(per.as_millis() < 400, "{per:?}");
}

#[test]
fn shuffled_copy_hybrid_is_exact() {
    let m1 = camel(0);
    let n = m1.n_vertices();
    let perm = permutation(n, 3);
    let m2 = shuffled(&m1, &perm);
    let e1 = eigenpairs(&m1, 20, &EigenOptions::default()).unwrap();
    let c = 6;
    let d1 = hks(&e1, c);
    // The same signatures, renumbered.
    let mut d2 = vec![0.0; n * c];
    for j in 0..c {
        for v in 0..n {
            d2[perm[v] as usize + n * j] = d1[v + n * j];
        }
    }
    let rows = DescriptorRows {
        source: &d1,
        target: &d2,
        n_columns: c,
    };
    let r = auto_landmarks(&m1, &m2, &LandmarkParams::default(), Some(&rows)).unwrap();
    assert_eq!(r.pairs.len(), 12, "{:#?}", r.report_lines());
    for &(s, t) in &r.pairs {
        assert_eq!(t, perm[s as usize]);
    }
    assert!(
        r.candidates
            .iter()
            .all(|c| c.descriptor_distance == Some(0.0))
    );
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn unreferenced_vertices_are_never_landmarks() {
    let torus = shapes::torus(1.0, 0.4, 40, 16);
    let s = farthest_point_sampling(&torus, 6).unwrap();
    // Mesh 2: the torus plus a loose vertex exactly at the first landmark.
    let (mut v, f) = torus.clone().into_parts();
    v.push(torus.vertices()[s[0] as usize]);
    let loose = (v.len() - 1) as u32;
    let m2 = dynmesh_mesh::TriMesh::new(v, f).unwrap();
    let p = LandmarkParams {
        n_landmarks: 6,
        ..params(MatchMode::Extrinsic)
    };
    let r = auto_landmarks(&torus, &m2, &p, None).unwrap();
    assert_eq!(r.pairs.len(), 6);
    assert!(r.pairs.iter().all(|&(a, b)| a == b && b != loose));
    // As mesh 1, the loose vertex is never sampled.
    let r = farthest_point_sampling(&m2, 50).unwrap();
    assert!(!r.contains(&loose));
}
