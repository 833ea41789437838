//! Extended persistence diagrams on hand-computed cases, and properties of
//! the bottleneck distance.

mod common;
use common::*;
use dynmesh_graph::*;

#[test]
fn path_has_only_the_ext0_point() {
    let d = extended_persistence(&path(&[0.0, 1.0, 2.0]));
    assert_eq!(d.ext0, vec![(0.0, 2.0)]);
    assert!(
        d.ord0.is_empty() && d.ext1.is_empty() && d.rel1.is_empty(),
        "{d:?}"
    );
}

#[test]
fn y_graph_two_minima_join_once() {
    // minima 0 and 0.5 join at 1, then up to 2.
    let g = graph(&[0.0, 0.5, 1.0, 2.0], &[(0, 2), (1, 2), (2, 3)]);
    let d = extended_persistence(&g);
    assert_eq!(d.ord0, vec![(0.5, 1.0)]);
    assert_eq!(d.ext0, vec![(0.0, 2.0)]);
    assert!(d.ext1.is_empty() && d.rel1.is_empty(), "{d:?}");
    // Upside down: two maxima 2 and 1.5 split at 1.
    let g = graph(&[2.0, 1.5, 1.0, 0.0], &[(0, 2), (1, 2), (2, 3)]);
    let d = extended_persistence(&g);
    assert_eq!(d.rel1, vec![(1.5, 1.0)]);
    assert_eq!(d.ext0, vec![(0.0, 2.0)]);
    assert!(d.ord0.is_empty() && d.ext1.is_empty(), "{d:?}");
}

#[test]
fn loop_gives_one_ext1_point() {
    let g = graph(&[0.0, 1.0, 1.0, 2.0], &[(0, 1), (0, 2), (1, 3), (2, 3)]);
    let d = extended_persistence(&g);
    assert_eq!(d.ext1, vec![(2.0, 0.0)]);
    assert_eq!(d.ext0, vec![(0.0, 2.0)]);
    assert!(d.ord0.is_empty() && d.rel1.is_empty(), "{d:?}");
    // A loop hanging between two saddles, with tails: (upper saddle, lower saddle).
    let g = graph(
        &[0.0, 1.0, 1.5, 1.8, 3.0, 4.0],
        &[(0, 1), (1, 2), (2, 4), (1, 3), (3, 4), (4, 5)],
    );
    assert_eq!(extended_persistence(&g).ext1, vec![(3.0, 1.0)]);
}

#[test]
fn double_arc_is_a_cycle() {
    let g = graph(&[0.0, 1.0, 2.0, 3.0], &[(0, 1), (1, 2), (1, 2), (2, 3)]);
    let d = extended_persistence(&g);
    assert_eq!(d.ext1, vec![(2.0, 1.0)]);
    assert_eq!(d.ext0, vec![(0.0, 3.0)]);
}

#[test]
fn disconnected_components_each_have_ext0() {
    let g = graph(&[0.0, 1.0, 2.0, 5.0, 6.0], &[(0, 1), (1, 2), (3, 4)]);
    assert_eq!(extended_persistence(&g).ext0, vec![(0.0, 2.0), (5.0, 6.0)]);
}

fn shifted(g: &ReebGraph, c: f64) -> ReebGraph {
    let mut h = g.clone();
    for n in &mut h.nodes {
        n.f_value += c;
    }
    h
}

#[test]
fn shift_by_c_gives_bottleneck_c() {
    let c = 0.25;
    for g in [
        path(&[0.0, 1.0, 2.0]),
        graph(&[0.0, 0.5, 1.0, 2.0], &[(0, 2), (1, 2), (2, 3)]),
        graph(&[0.0, 1.0, 1.0, 2.0], &[(0, 1), (0, 2), (1, 3), (2, 3)]),
    ] {
        let d = extended_persistence_bottleneck(&g, &shifted(&g, c));
        assert!((d - c).abs() < 1e-12, "{d}");
    }
}

#[test]
fn small_bump_costs_half_its_height() {
    let eps = 0.1;
    let g = path(&[0.0, 1.0, 2.0]);
    let bumped = path(&[0.0, 1.0, 1.0 - eps, 2.0]);
    let d = extended_persistence(&bumped);
    assert_eq!(d.ord0, vec![(1.0 - eps, 1.0)]);
    assert_eq!(d.rel1, vec![(1.0, 1.0 - eps)]);
    let b = extended_persistence_bottleneck(&g, &bumped);
    assert!((b - eps / 2.0).abs() < 1e-12, "{b}");
}

#[test]
fn bottleneck_basics() {
    assert_eq!(bottleneck_distance(&[], &[]), 0.0);
    assert_eq!(bottleneck_distance(&[(0.0, 2.0)], &[]), 1.0);
    assert_eq!(bottleneck_distance(&[(0.0, 2.0)], &[(0.5, 2.0)]), 0.5);
    // Cheaper to send both to the diagonal than to match far apart.
    assert!((bottleneck_distance(&[(0.0, 0.2)], &[(5.0, 5.4)]) - 0.2).abs() < 1e-12);
    // Two-to-two: optimal pairing is crossed.
    let a = [(0.0, 10.0), (1.0, 10.0)];
    let b = [(1.1, 10.0), (0.1, 10.0)];
    assert!((bottleneck_distance(&a, &b) - 0.1).abs() < 1e-12);
}

/// Elder-rule union-find sweep: the finite 0-dim pairs of the sublevel
/// filtration (oracle for Ord0).
fn sublevel_pairs(g: &ReebGraph) -> Vec<(f64, f64)> {
    let n = g.nodes.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| {
        g.nodes[a]
            .f_value
            .total_cmp(&g.nodes[b].f_value)
            .then(a.cmp(&b))
    });
    let mut rank = vec![0; n];
    for (r, &v) in order.iter().enumerate() {
        rank[v] = r;
    }
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    // root = the component's oldest vertex (lowest rank).
    let mut pairs = vec![];
    for &v in &order {
        for &[a, b] in &g.edges {
            let w = if a == v {
                b
            } else if b == v {
                a
            } else {
                continue;
            };
            if rank[w] > rank[v] {
                continue;
            }
            let (rv, rw) = (find(&mut parent, v), find(&mut parent, w));
            if rv == rw {
                continue;
            }
            let (old, young) = if rank[rv] < rank[rw] {
                (rv, rw)
            } else {
                (rw, rv)
            };
            if g.nodes[young].f_value != g.nodes[v].f_value {
                pairs.push((g.nodes[young].f_value, g.nodes[v].f_value));
            }
            parent[young] = old;
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    pairs
}

#[test]
fn diagrams_agree_with_union_find_and_betti_numbers() {
    let mut rng = Rng(42);
    for i in 0..300 {
        let n = 1 + rng.below(12);
        let m = rng.below(3 * n);
        let g = random_graph(&mut rng, n, m, i % 3 == 0);
        let d = extended_persistence(&g);
        assert_eq!(d.ord0, sublevel_pairs(&g), "ord0 of {g:?}");
        let mut neg = g.clone();
        for v in &mut neg.nodes {
            v.f_value = -v.f_value;
        }
        // Rel1 of f = superlevel 0-dim pairs = sublevel pairs of −f, negated.
        let mut rel: Vec<(f64, f64)> = sublevel_pairs(&neg).iter().map(|p| (-p.0, -p.1)).collect();
        rel.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
        assert_eq!(d.rel1, rel, "rel1 of {g:?}");
        // One Ext1 point per independent cycle, unless of zero length (flat).
        assert!(d.ext1.len() <= g.betti_1());
        if i % 3 != 0 {
            // Distinct levels: no cycle is flat.
            assert_eq!(d.ext1.len(), g.betti_1(), "{g:?}");
        }
        // Every Ext1 point lies within the levels of its component.
        let lo = g
            .nodes
            .iter()
            .map(|v| v.f_value)
            .fold(f64::INFINITY, f64::min);
        let hi = g
            .nodes
            .iter()
            .map(|v| v.f_value)
            .fold(f64::NEG_INFINITY, f64::max);
        for p in d.ext1.iter().chain(&d.ext0) {
            assert!(p.0 >= lo && p.0 <= hi && p.1 >= lo && p.1 <= hi);
        }
    }
}

#[test]
fn bottleneck_is_stable_under_perturbation() {
    // |f − g|∞ ≤ δ ⇒ bottleneck ≤ δ (stability of extended persistence).
    let mut rng = Rng(3);
    for _ in 0..200 {
        let n = 2 + rng.below(10);
        let m = rng.below(3 * n);
        let g = random_graph(&mut rng, n, m, false);
        let mut h = g.clone();
        let delta = 0.3 * rng.unit();
        for v in &mut h.nodes {
            v.f_value += delta * (2.0 * rng.unit() - 1.0);
        }
        let b = extended_persistence_bottleneck(&g, &h);
        assert!(b <= delta + 1e-12, "{b} > {delta}");
    }
}
