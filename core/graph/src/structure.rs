//! Plain structural quantities of a [`ReebGraph`]: degrees, components, the
//! diameter of the largest component, and the 1-D Wasserstein distance used
//! on per-node quantities.
//!
//! Edges whose ends are out of range or equal are ignored everywhere in this
//! crate (a well-formed graph has none).

use std::cmp::Ordering;
use std::collections::VecDeque;

use crate::graph::ReebGraph;

/// The edges of `g` that are well formed (both ends in range, distinct).
pub(crate) fn valid_edges(g: &ReebGraph) -> impl Iterator<Item = (usize, [usize; 2])> + '_ {
    let n = g.nodes.len();
    g.edges
        .iter()
        .copied()
        .enumerate()
        .filter(move |(_, [a, b])| a != b && *a < n && *b < n)
}

/// Node degrees, parallel edges counted with multiplicity.
pub fn degrees(g: &ReebGraph) -> Vec<usize> {
    let mut d = vec![0; g.nodes.len()];
    for (_, [a, b]) in valid_edges(g) {
        d[a] += 1;
        d[b] += 1;
    }
    d
}

/// Adjacency lists (a neighbour appears once per parallel edge), sorted.
pub(crate) fn adjacency(g: &ReebGraph) -> Vec<Vec<usize>> {
    let mut adj = vec![Vec::new(); g.nodes.len()];
    for (_, [a, b]) in valid_edges(g) {
        adj[a].push(b);
        adj[b].push(a);
    }
    for l in &mut adj {
        l.sort_unstable();
    }
    adj
}

/// Component id of every node: components are numbered `0, 1, ...` in the
/// order of their smallest node index.
pub fn component_ids(g: &ReebGraph) -> Vec<usize> {
    let adj = adjacency(g);
    let mut comp = vec![usize::MAX; adj.len()];
    let mut next = 0;
    for s in 0..adj.len() {
        if comp[s] != usize::MAX {
            continue;
        }
        comp[s] = next;
        let mut queue = VecDeque::from([s]);
        while let Some(u) = queue.pop_front() {
            for &w in &adj[u] {
                if comp[w] == usize::MAX {
                    comp[w] = next;
                    queue.push_back(w);
                }
            }
        }
        next += 1;
    }
    comp
}

/// Diameter in hops of the largest connected component: the maximum over
/// node pairs of that component of the number of edges of a shortest path
/// (unweighted BFS from every node; parallel edges are one hop). "Largest" is
/// by node count; ties go to the component holding the smallest node index.
/// 0 for a graph without nodes or whose largest component is one node.
pub fn lcc_diameter(g: &ReebGraph) -> usize {
    let comp = component_ids(g);
    let n_comp = comp.iter().copied().max().map_or(0, |m| m + 1);
    let mut size = vec![0usize; n_comp];
    for &c in &comp {
        size[c] += 1;
    }
    // Components are numbered by smallest index, so the first maximum wins ties.
    let Some(best) = (0..n_comp).reduce(|a, b| if size[b] > size[a] { b } else { a }) else {
        return 0;
    };
    let adj = adjacency(g);
    let mut diameter = 0;
    let mut dist = vec![usize::MAX; adj.len()];
    for s in (0..adj.len()).filter(|&s| comp[s] == best) {
        dist.fill(usize::MAX);
        dist[s] = 0;
        let mut queue = VecDeque::from([s]);
        while let Some(u) = queue.pop_front() {
            diameter = diameter.max(dist[u]);
            for &w in &adj[u] {
                if dist[w] == usize::MAX {
                    dist[w] = dist[u] + 1;
                    queue.push_back(w);
                }
            }
        }
    }
    diameter
}

/// Exact 1-Wasserstein distance between the empirical distributions of `a`
/// and `b` on the real line (each sample of `a` weighs `1/a.len()`, each of
/// `b` `1/b.len()`): `W1 = ∫ |F_a(x) − F_b(x)| dx` over the sorted samples'
/// step CDFs. Units: those of the samples. 0 when both are empty, NaN when
/// exactly one is (no distribution to compare with).
pub fn wasserstein_1d(a: &[f64], b: &[f64]) -> f64 {
    match (a.is_empty(), b.is_empty()) {
        (true, true) => return 0.0,
        (true, false) | (false, true) => return f64::NAN,
        _ => {}
    }
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (na, nb) = (a.len() as f64, b.len() as f64);
    let (mut i, mut j) = (0, 0);
    let mut prev = if a[0].total_cmp(&b[0]) == Ordering::Greater {
        b[0]
    } else {
        a[0]
    };
    let mut total = 0.0;
    while i < a.len() || j < b.len() {
        let x = if j >= b.len() || (i < a.len() && a[i] <= b[j]) {
            a[i]
        } else {
            b[j]
        };
        total += (i as f64 / na - j as f64 / nb).abs() * (x - prev);
        prev = x;
        while i < a.len() && a[i] == x {
            i += 1;
        }
        while j < b.len() && b[j] == x {
            j += 1;
        }
        if x.is_nan() {
            return f64::NAN;
        }
    }
    total
}

/// Nodes in increasing level order: by `f_value` (`total_cmp`), ties by
/// index. This strict order is the "simulation of simplicity" used by every
/// level-based computation of the crate.
pub(crate) fn level_order(g: &ReebGraph) -> Vec<usize> {
    let mut order: Vec<usize> = (0..g.nodes.len()).collect();
    order.sort_by(|&x, &y| {
        g.nodes[x]
            .f_value
            .total_cmp(&g.nodes[y].f_value)
            .then(x.cmp(&y))
    });
    order
}
