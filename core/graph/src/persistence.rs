//! Extended persistence of a Reeb graph's level function, and the bottleneck
//! distance between diagrams.
//!
//! The graph is a 1-complex with `f` given on the nodes (`f_value`) and
//! linear on the edges, so all critical points are nodes. Nodes are ordered
//! by `(f_value, index)` (ties broken by index). The extended filtration of
//! Cohen-Steiner, Edelsbrunner & Harer (2009) is built explicitly with the
//! cone construction: a cone vertex `ω` first, then the ascending pass (each
//! node, then its edges to earlier nodes), then the descending pass (for each
//! node from the top: the cone edge `ω·v`, then the cone triangles `ω·e` of
//! its edges to later nodes); the Z/2 boundary matrix is reduced by the
//! standard column algorithm, and each pair `(birth simplex, death simplex)`
//! gives a point `(birth level, death level)` of type
//!
//! * **Ord0** — ascending vertex × ascending edge: a minimum dies where its
//!   branch merges into an older one (down-fork / join saddle);
//!   `birth < death`;
//! * **Ext0** — ascending vertex × cone edge: one point per component,
//!   `(global min, global max)` of the component;
//! * **Ext1** — ascending edge × cone triangle: one point per independent
//!   cycle, `(level at which the sublevel sweep closes the cycle, level at
//!   which the superlevel sweep closes it)`, i.e. (an up-fork saddle or the
//!   cycle's top, a down-fork saddle or the cycle's bottom); usually
//!   `birth > death` (a loop with levels 0,1,1,2 gives `(2, 0)`);
//! * **Rel1** — cone edge × cone triangle: a maximum, born in the superlevel
//!   sweep, dies where its branch splits off an older one (up-fork / split
//!   saddle); `birth > death`.
//!
//! Points with `birth == death` are dropped (they lie on the diagonal). The
//! cone vertex is the only unpaired simplex. Cost: a boundary matrix of
//! `1 + 2(V + E)` columns, reduced in (at worst) cubic time; fine for graphs
//! of a few hundred nodes.
//!
//! Bottleneck distance (per diagram type): `inf` over partial matchings of
//! the maximum cost, where a matched pair costs the L∞ distance
//! `max(|b1 − b2|, |d1 − d2|)` and an unmatched point costs its L∞ distance
//! to the diagonal, `|d − b| / 2` (the same for points above and below the
//! diagonal). Computed exactly: binary search over the candidate costs, each
//! tested by a perfect matching (augmenting paths) on the usual bipartite
//! graph with diagonal copies.
//!
//! The bottleneck distance between the extended persistence diagrams is
//! stable: it is a lower bound of the interleaving distance and of the
//! functional distortion distance of the two Reeb graphs (Bauer, Ge & Wang
//! 2014, "Measuring distance between Reeb graphs"; Bauer, Munch & Wang 2015).

use crate::graph::ReebGraph;
use crate::structure::{level_order, valid_edges};

/// A diagram point `(birth level, death level)` in units of `f_value`.
pub type Point = (f64, f64);

/// The four extended persistence diagrams of a graph's level function (see
/// the module doc). Points sorted by `(birth, death)`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExtendedDiagrams {
    pub ord0: Vec<Point>,
    pub ext0: Vec<Point>,
    pub ext1: Vec<Point>,
    pub rel1: Vec<Point>,
}

#[derive(Clone, Copy, PartialEq)]
enum Phase {
    Cone,
    Up,
    Down,
}

struct Simplex {
    dim: u8,
    phase: Phase,
    level: f64,
    boundary: Vec<usize>,
}

/// The extended persistence diagrams of `g`'s level function.
pub fn extended_persistence(g: &ReebGraph) -> ExtendedDiagrams {
    let n = g.nodes.len();
    let order = level_order(g);
    let mut rank = vec![0usize; n];
    for (r, &v) in order.iter().enumerate() {
        rank[v] = r;
    }
    // Lower / upper edges of each node, sorted by (rank of the other end, edge index).
    let mut lower: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    let mut upper: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
    for (e, [a, b]) in valid_edges(g) {
        let (lo, hi) = if rank[a] < rank[b] { (a, b) } else { (b, a) };
        lower[hi].push((rank[lo], e));
        upper[lo].push((rank[hi], e));
    }
    for l in lower.iter_mut().chain(upper.iter_mut()) {
        l.sort_unstable();
    }
    let mut cx: Vec<Simplex> = Vec::with_capacity(1 + 2 * (n + g.edges.len()));
    cx.push(Simplex {
        dim: 0,
        phase: Phase::Cone,
        level: f64::NAN,
        boundary: Vec::new(),
    });
    let mut vertex_ix = vec![0usize; n];
    let mut edge_ix = vec![0usize; g.edges.len()];
    let mut cone_ix = vec![0usize; n];
    for &v in &order {
        let level = g.nodes[v].f_value;
        vertex_ix[v] = cx.len();
        cx.push(Simplex {
            dim: 0,
            phase: Phase::Up,
            level,
            boundary: Vec::new(),
        });
        for &(_, e) in &lower[v] {
            let [a, b] = g.edges[e];
            edge_ix[e] = cx.len();
            let mut bd = vec![vertex_ix[a], vertex_ix[b]];
            bd.sort_unstable();
            cx.push(Simplex {
                dim: 1,
                phase: Phase::Up,
                level,
                boundary: bd,
            });
        }
    }
    for &v in order.iter().rev() {
        let level = g.nodes[v].f_value;
        cone_ix[v] = cx.len();
        cx.push(Simplex {
            dim: 1,
            phase: Phase::Down,
            level,
            boundary: vec![0, vertex_ix[v]],
        });
        for &(_, e) in &upper[v] {
            let [a, b] = g.edges[e];
            let w = if a == v { b } else { a };
            let mut bd = vec![edge_ix[e], cone_ix[v], cone_ix[w]];
            bd.sort_unstable();
            cx.push(Simplex {
                dim: 2,
                phase: Phase::Down,
                level,
                boundary: bd,
            });
        }
    }

    // Standard Z/2 column reduction.
    let mut pivot_owner: Vec<Option<usize>> = vec![None; cx.len()];
    let mut reduced: Vec<Vec<usize>> = Vec::with_capacity(cx.len());
    let mut d = ExtendedDiagrams::default();
    for j in 0..cx.len() {
        let mut col = cx[j].boundary.clone();
        while let Some(&low) = col.last() {
            match pivot_owner[low] {
                Some(k) => col = symmetric_difference(&col, &reduced[k]),
                None => break,
            }
        }
        if let Some(&low) = col.last() {
            pivot_owner[low] = Some(j);
            let (b, t) = (&cx[low], &cx[j]);
            let p = (b.level, t.level);
            if p.0 != p.1 {
                match (b.phase, b.dim, t.phase) {
                    (Phase::Up, 0, Phase::Up) => d.ord0.push(p),
                    (Phase::Up, 0, Phase::Down) => d.ext0.push(p),
                    (Phase::Up, 1, Phase::Down) => d.ext1.push(p),
                    (Phase::Down, 1, Phase::Down) => d.rel1.push(p),
                    // Not produced by this filtration (Ord1 needs 2-cells of M).
                    _ => {}
                }
            }
        }
        reduced.push(col);
    }
    for diagram in [&mut d.ord0, &mut d.ext0, &mut d.ext1, &mut d.rel1] {
        diagram.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.total_cmp(&y.1)));
    }
    d
}

fn symmetric_difference(a: &[usize], b: &[usize]) -> Vec<usize> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

fn linf(p: Point, q: Point) -> f64 {
    (p.0 - q.0).abs().max((p.1 - q.1).abs())
}

fn diag(p: Point) -> f64 {
    (p.1 - p.0).abs() / 2.0
}

/// Exact bottleneck distance between two diagrams (see the module doc);
/// 0 when both are empty. Points with a non-finite coordinate are ignored.
pub fn bottleneck_distance(a: &[Point], b: &[Point]) -> f64 {
    let fin = |p: &&Point| p.0.is_finite() && p.1.is_finite();
    let a: Vec<Point> = a.iter().filter(fin).copied().collect();
    let b: Vec<Point> = b.iter().filter(fin).copied().collect();
    if a.is_empty() && b.is_empty() {
        return 0.0;
    }
    let mut cand: Vec<f64> = a.iter().chain(&b).map(|&p| diag(p)).collect();
    for &p in &a {
        for &q in &b {
            cand.push(linf(p, q));
        }
    }
    cand.sort_by(f64::total_cmp);
    cand.dedup();
    // The largest diagonal cost is always feasible (everything to the diagonal).
    let (mut lo, mut hi) = (0usize, cand.len() - 1);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if perfect_matching(&a, &b, cand[mid]) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    cand[lo]
}

/// Is there a matching of cost ≤ `eps`? Left: `a` then diagonal copies of
/// `b`; right: `b` then diagonal copies of `a`.
fn perfect_matching(a: &[Point], b: &[Point], eps: f64) -> bool {
    let (na, nb) = (a.len(), b.len());
    let n = na + nb;
    let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, &p) in a.iter().enumerate() {
        for (j, &q) in b.iter().enumerate() {
            if linf(p, q) <= eps {
                adj[i].push(j);
            }
        }
        if diag(p) <= eps {
            adj[i].push(nb + i);
        }
    }
    for (j, &q) in b.iter().enumerate() {
        if diag(q) <= eps {
            adj[na + j].push(j);
        }
        adj[na + j].extend(nb..nb + na);
    }
    let mut match_right: Vec<Option<usize>> = vec![None; n];
    for l in 0..n {
        let mut seen = vec![false; n];
        if !augment(l, &adj, &mut seen, &mut match_right) {
            return false;
        }
    }
    true
}

fn augment(
    l: usize,
    adj: &[Vec<usize>],
    seen: &mut [bool],
    match_right: &mut [Option<usize>],
) -> bool {
    for &r in &adj[l] {
        if seen[r] {
            continue;
        }
        seen[r] = true;
        if match_right[r].is_none_or(|l2| augment(l2, adj, seen, match_right)) {
            match_right[r] = Some(l);
            return true;
        }
    }
    false
}

/// Bottleneck distance between the extended persistence diagrams of the two
/// graphs: the maximum over the four types (Ord0, Ext0, Ext1, Rel1) of the
/// per-type bottleneck distance. Units of `f_value`.
pub fn extended_persistence_bottleneck(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    let (d1, d2) = (extended_persistence(g1), extended_persistence(g2));
    [
        bottleneck_distance(&d1.ord0, &d2.ord0),
        bottleneck_distance(&d1.ext0, &d2.ext0),
        bottleneck_distance(&d1.ext1, &d2.ext1),
        bottleneck_distance(&d1.rel1, &d2.rel1),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}
