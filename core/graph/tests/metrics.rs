//! Time analysis, GED and similarity metrics: metric properties, known
//! values, brute-force GED, determinism.

mod common;
use common::*;
use dynmesh_graph::*;

/// Every edit path by enumeration of all injective partial node maps.
fn brute_force_ged(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    fn rec(
        g1: &ReebGraph,
        g2: &ReebGraph,
        u: usize,
        map: &mut Vec<Option<usize>>,
        used: &mut Vec<bool>,
        best: &mut f64,
    ) {
        if u == g1.nodes.len() {
            *best = best.min(edit_path_cost(g1, g2, map));
            return;
        }
        map.push(None);
        rec(g1, g2, u + 1, map, used, best);
        map.pop();
        for v in 0..g2.nodes.len() {
            if !used[v] {
                used[v] = true;
                map.push(Some(v));
                rec(g1, g2, u + 1, map, used, best);
                map.pop();
                used[v] = false;
            }
        }
    }
    let mut best = f64::INFINITY;
    rec(
        g1,
        g2,
        0,
        &mut vec![],
        &mut vec![false; g2.nodes.len()],
        &mut best,
    );
    best
}

#[test]
fn exact_ged_matches_brute_force_and_bipartite_bounds_it() {
    let mut rng = Rng(11);
    for i in 0..300 {
        let (n1, n2) = (rng.below(6), rng.below(6));
        let (m1, m2) = (rng.below(2 * n1 + 1), rng.below(2 * n2 + 1));
        let g1 = random_graph(&mut rng, n1, m1, i % 2 == 0);
        let g2 = random_graph(&mut rng, n2, m2, i % 2 == 0);
        let exact = exact_ged(&g1, &g2);
        let brute = brute_force_ged(&g1, &g2);
        assert!(
            (exact - brute).abs() < 1e-9,
            "exact {exact} brute {brute}\n{g1:?}\n{g2:?}"
        );
        let bp = bipartite_ged(&g1, &g2);
        assert!(bp >= exact - 1e-9, "bipartite {bp} < exact {exact}");
        assert_eq!(graph_edit_distance(&g1, &g2).method, GedMethod::Exact);
    }
}

#[test]
fn exact_ged_matches_brute_force_on_seven_nodes() {
    let mut rng = Rng(23);
    for i in 0..30 {
        let (n1, n2) = (5 + rng.below(3), 5 + rng.below(3));
        let (m1, m2) = (rng.below(2 * n1 + 1), rng.below(2 * n2 + 1));
        let flat = i % 3 == 2;
        let mut g1 = random_graph(&mut rng, n1, m1, i % 3 == 0);
        let mut g2 = random_graph(&mut rng, n2, m2, i % 3 == 0);
        if flat {
            for n in g1.nodes.iter_mut().chain(g2.nodes.iter_mut()) {
                n.f_value = 1.0;
            }
        }
        let (exact, brute) = (exact_ged(&g1, &g2), brute_force_ged(&g1, &g2));
        assert!(
            (exact - brute).abs() < 1e-9,
            "exact {exact} brute {brute}\n{g1:?}\n{g2:?}"
        );
    }
}

#[test]
fn ged_known_values() {
    // One more node and one more edge.
    let a = path(&[0.0, 1.0, 2.0]);
    let b = path(&[0.0, 1.0, 2.0, 3.0]);
    assert_eq!(exact_ged(&a, &b), 2.0);
    assert_eq!(exact_ged(&b, &a), 2.0);
    assert_eq!(bipartite_ged(&a, &b), 2.0);
    // A double arc vs a single arc: one edge.
    let c = graph(&[0.0, 1.0], &[(0, 1), (0, 1)]);
    let d = graph(&[0.0, 1.0], &[(0, 1)]);
    assert_eq!(exact_ged(&c, &d), 1.0);
    // Levels differing by half the range: substitution costs 0.5 each.
    let e = graph(&[0.0, 2.0], &[(0, 1)]);
    let f = graph(&[1.0, 2.0], &[(0, 1)]);
    assert_eq!(exact_ged(&e, &f), 0.5);
    // Empty vs a triangle: 3 nodes + 3 edges.
    let tri = graph(&[0.0, 1.0, 2.0], &[(0, 1), (1, 2), (0, 2)]);
    assert_eq!(exact_ged(&ReebGraph::default(), &tri), 6.0);
}

#[test]
fn exact_ged_at_ten_nodes_is_fast_enough() {
    let mut rng = Rng(5);
    let start = std::time::Instant::now();
    for _ in 0..20 {
        let g1 = random_graph(&mut rng, 10, 12, false);
        let g2 = random_graph(&mut rng, 10, 12, false);
        let e = exact_ged(&g1, &g2);
        assert!(e <= bipartite_ged(&g1, &g2) + 1e-9);
    }
    // Generous: debug builds on a loaded machine.
    assert!(start.elapsed().as_secs_f64() < 60.0);
}

#[test]
fn ged_switches_to_bipartite_above_ten_nodes() {
    let a = path(&(0..11).map(f64::from).collect::<Vec<_>>());
    let b = path(&(0..10).map(f64::from).collect::<Vec<_>>());
    let g = graph_edit_distance(&a, &b);
    assert_eq!(g.method, GedMethod::Bipartite);
    assert_eq!(g.distance, 2.0);
    assert_eq!(graph_edit_distance(&b, &b).method, GedMethod::Exact);
}

#[test]
fn wasserstein_known_values() {
    assert_eq!(wasserstein_1d(&[0.0, 1.0], &[1.0, 0.0]), 0.0);
    assert_eq!(wasserstein_1d(&[0.0], &[1.0]), 1.0);
    assert_eq!(wasserstein_1d(&[0.0, 1.0], &[0.5]), 0.5);
    assert!((wasserstein_1d(&[0.0, 0.0, 3.0], &[1.0]) - (2.0 / 3.0 + 2.0 / 3.0)).abs() < 1e-12);
    assert_eq!(wasserstein_1d(&[], &[]), 0.0);
    assert!(wasserstein_1d(&[], &[1.0]).is_nan());
}

#[test]
fn laplacian_spectra() {
    let close = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-10)
    };
    let p2 = path(&[0.0, 1.0]);
    let k3 = graph(&[0.0, 1.0, 2.0], &[(0, 1), (1, 2), (0, 2)]);
    let c4 = graph(&[0.0; 4], &[(0, 1), (1, 2), (2, 3), (0, 3)]);
    assert!(close(&laplacian_spectrum(&p2), &[2.0, 0.0]));
    assert!(close(&laplacian_spectrum(&k3), &[3.0, 3.0, 0.0]));
    assert!(close(&laplacian_spectrum(&c4), &[4.0, 2.0, 2.0, 0.0]));
    // Double edge: L = [[2,-2],[-2,2]] → 4, 0.
    assert!(close(
        &laplacian_spectrum(&graph(&[0.0, 1.0], &[(0, 1), (0, 1)])),
        &[4.0, 0.0]
    ));
    assert!((spectral_laplacian_distance(&p2, &k3) - 10f64.sqrt()).abs() < 1e-10);
    // Path P5: eigenvalues 2 − 2cos(kπ/5).
    let p5 = path(&[0.0; 5]);
    let mut want: Vec<f64> = (0..5)
        .map(|k| 2.0 - 2.0 * (k as f64 * std::f64::consts::PI / 5.0).cos())
        .collect();
    want.sort_by(|a, b| b.total_cmp(a));
    assert!(close(&laplacian_spectrum(&p5), &want));
}

#[test]
fn structure_columns() {
    // Triangle (0,1,2) and path (3,4,5): equal sizes, the first wins.
    let g = graph(&[0.0; 6], &[(0, 1), (1, 2), (0, 2), (3, 4), (4, 5)]);
    assert_eq!(lcc_diameter(&g), 1);
    let h = graph(&[0.0; 6], &[(3, 4), (4, 5), (0, 1), (1, 2), (0, 2)]);
    assert_eq!(lcc_diameter(&h), 1);
    let p = path(&[0.0; 7]);
    assert_eq!(lcc_diameter(&p), 6);
    assert_eq!(lcc_diameter(&ReebGraph::default()), 0);
    let t = time_graph_analysis(&[("T0000".into(), g.clone()), ("T0001".into(), p.clone())]);
    assert_eq!(t.frames, vec!["T0000", "T0001"]);
    assert_eq!(t.columns, TIME_COLUMNS.to_vec());
    assert_eq!(&t.values[0][..4], &[6.0, 5.0, 1.0, 1.0]);
    assert!(t.values[0][4..].iter().all(|x| x.is_nan()));
    assert_eq!(&t.values[1][..4], &[7.0, 6.0, 0.0, 6.0]);
    assert_eq!(t.ged_methods, vec!["".to_string(), "exact".to_string()]);
    assert!(t.values[1][4..].iter().all(|x| x.is_finite() && *x >= 0.0));
}

fn all_distances(g1: &ReebGraph, g2: &ReebGraph) -> Vec<(String, f64)> {
    let mut v: Vec<(String, f64)> = GraphMetric::ALL
        .iter()
        .map(|m| (m.name().to_string(), m.compute(g1, g2)))
        .collect();
    let t = time_graph_analysis(&[("a".into(), g1.clone()), ("b".into(), g2.clone())]);
    for (k, name) in t.columns.iter().enumerate().skip(4) {
        v.push((name.to_string(), t.values[1][k]));
    }
    v
}

#[test]
fn metrics_are_zero_on_self_symmetric_and_non_negative() {
    let zoo = zoo();
    for g in &zoo {
        for (name, d) in all_distances(g, g) {
            assert!(d.abs() < 1e-9, "{name}(g, g) = {d} for {g:?}");
        }
    }
    for g1 in &zoo {
        for g2 in &zoo {
            let (a, b) = (all_distances(g1, g2), all_distances(g2, g1));
            for ((name, x), (_, y)) in a.iter().zip(&b) {
                assert!(*x >= 0.0, "{name} negative");
                assert!(
                    (x - y).abs() < 1e-9,
                    "{name} asymmetric: {x} vs {y}\n{g1:?}\n{g2:?}"
                );
            }
        }
    }
}

#[test]
fn empty_graphs() {
    let e = ReebGraph::default();
    let p = path(&[0.0, 1.0]);
    for m in GraphMetric::ALL {
        assert_eq!(m.compute(&e, &e), 0.0);
        assert!(m.compute(&e, &p).is_nan());
    }
}

fn shifted(g: &ReebGraph, c: f64) -> ReebGraph {
    let mut h = g.clone();
    for n in &mut h.nodes {
        n.f_value += c;
    }
    h
}

#[test]
fn similarity_known_values() {
    let y = graph(&[0.0, 0.5, 1.0, 2.0], &[(0, 2), (1, 2), (2, 3)]);
    let lp = graph(&[0.0, 1.0, 1.0, 2.0], &[(0, 1), (0, 2), (1, 3), (2, 3)]);
    let c = 0.25;
    for g in [&y, &lp] {
        let h = shifted(g, c);
        for m in [
            GraphMetric::InterleavingDistance,
            GraphMetric::LabeledInterleavingDistance,
            GraphMetric::FunctionDistortionDistance,
            GraphMetric::ExtendedPersistenceBottleneck,
        ] {
            assert!((m.compute(g, &h) - c).abs() < 1e-12, "{}", m.name());
        }
        // Structure unchanged.
        for m in [
            GraphMetric::DegreeWasserstein,
            GraphMetric::SpectralLaplacian,
            GraphMetric::BranchDecompositionDistance,
        ] {
            assert_eq!(m.compute(g, &h), 0.0, "{}", m.name());
        }
    }
    // Y (1 branch node, 3 leaves, β1 0) vs loop (0 branch nodes, 0 leaves, β1 1).
    assert_eq!(
        GraphMetric::BranchDecompositionDistance.compute(&y, &lp),
        1.0 + 1.0 + 3.0
    );
    // Degrees Y: 1,1,3,1; loop: 2,2,2,2 → W1 = (3·1 + 1)/4 = 1.
    assert_eq!(GraphMetric::DegreeWasserstein.compute(&y, &lp), 1.0);
    // Critical levels Y {0, 0.5, 1, 2}, loop {0, 2} (the 1s are regular): 1 is 1 away.
    assert_eq!(GraphMetric::InterleavingDistance.compute(&y, &lp), 1.0);
    // Function distortion: path 0-1-2 vs 0-2-4 (stretched ×2): the rank
    // correspondence is the identity, f differs by ≤ 2, distances by ≤ 2.
    let p = path(&[0.0, 1.0, 2.0]);
    let q = path(&[0.0, 2.0, 4.0]);
    assert_eq!(GraphMetric::FunctionDistortionDistance.compute(&p, &q), 2.0);
}

#[test]
fn labeled_interleaving_uses_labels() {
    let mut a = path(&[0.0, 1.0, 2.0]);
    let mut b = path(&[0.0, 1.5, 2.0]);
    // Unlabeled: critical levels {0, 2} on both sides → 0.
    assert_eq!(GraphMetric::InterleavingDistance.compute(&a, &b), 0.0);
    assert_eq!(
        GraphMetric::LabeledInterleavingDistance.compute(&a, &b),
        0.0
    );
    for (g, names) in [(&mut a, ["x", "y", "z"]), (&mut b, ["x", "y", "z"])] {
        for (n, l) in g.nodes.iter_mut().zip(names) {
            n.label = Some(l.to_string());
        }
    }
    assert_eq!(
        GraphMetric::LabeledInterleavingDistance.compute(&a, &b),
        0.5
    );
    // An unmatched label: its level against the other graph's critical levels {0, 2}.
    b.nodes[1].label = Some("w".into());
    let d = GraphMetric::LabeledInterleavingDistance.compute(&a, &b);
    assert_eq!(d, 1.0); // "y" at 1.0 is 1.0 from {0, 2}; "w" at 1.5 is 0.5 from {0, 2}.
    // A node without a label: back to the unlabeled proxy.
    b.nodes[2].label = None;
    assert_eq!(
        GraphMetric::LabeledInterleavingDistance.compute(&a, &b),
        0.0
    );
}

#[test]
fn metric_names() {
    assert_eq!(GraphMetric::SPEC.len(), 6);
    assert_eq!(GraphMetric::ALL.len(), 7);
    for m in GraphMetric::ALL {
        assert_eq!(GraphMetric::from_name(m.name()), Some(m));
    }
    assert_eq!(GraphMetric::from_name("nope"), None);
    assert!(!GraphMetric::SPEC.contains(&GraphMetric::ExtendedPersistenceBottleneck));
}

fn frames(seed: u64, n_frames: usize, size: usize) -> Vec<(String, ReebGraph)> {
    let mut rng = Rng(seed);
    (0..n_frames)
        .map(|t| {
            let n = size + rng.below(size);
            let mut g = path(
                &(0..n)
                    .map(|i| i as f64 + 0.3 * rng.unit())
                    .collect::<Vec<_>>(),
            );
            for _ in 0..rng.below(4) {
                let a = rng.below(n);
                g.add_edge(a, rng.below(n));
            }
            (format!("T{t:04}"), g)
        })
        .collect()
}

#[test]
fn deterministic_tables() {
    let bits = |v: &[Vec<f64>]| {
        v.iter()
            .map(|r| r.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    for size in [4, 30] {
        let fr = frames(9, 6, size);
        let (t1, t2) = (time_graph_analysis(&fr), time_graph_analysis(&fr));
        assert_eq!(bits(&t1.values), bits(&t2.values));
        assert_eq!(t1.ged_methods, t2.ged_methods);
        let (s1, s2) = (
            graph_similarity(&fr, &GraphMetric::ALL),
            graph_similarity(&fr, &GraphMetric::ALL),
        );
        assert_eq!(bits(&s1.values), bits(&s2.values));
        assert_eq!(s1.pairs, s2.pairs);
        assert_eq!(s1.pairs[0], "T0000_T0001");
        assert_eq!(s1.pairs.len(), 5);
        assert_eq!(
            s1.columns,
            GraphMetric::ALL
                .iter()
                .map(|m| m.name())
                .collect::<Vec<_>>()
        );
        let want = if size == 4 { "exact" } else { "bipartite" };
        assert!(t1.ged_methods[1..].iter().all(|m| m == want));
    }
    let s = graph_similarity(
        &frames(1, 3, 5),
        &[GraphMetric::BranchDecompositionDistance],
    );
    assert_eq!(s.columns, vec!["branch_decomposition_distance"]);
    assert_eq!(s.values[0].len(), 1);
}

#[test]
fn extended_bottleneck_bounds_function_distortion_on_shifts_and_noise() {
    // The principled lower bound never exceeds ‖f − g‖∞ for the same graph.
    let mut rng = Rng(17);
    for g in zoo() {
        let mut h = g.clone();
        let mut m: f64 = 0.0;
        for v in &mut h.nodes {
            let d = 0.2 * (2.0 * rng.unit() - 1.0);
            v.f_value += d;
            m = m.max(d.abs());
        }
        assert!(GraphMetric::ExtendedPersistenceBottleneck.compute(&g, &h) <= m + 1e-12);
    }
}
