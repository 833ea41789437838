//! Graph edit distance between Reeb graphs.
//!
//! Cost model (unit costs, edges unlabeled):
//! * node deletion or insertion: 1; node substitution `u → v`:
//!   `|f(u) − f(v)| / R`, `R` = range of `f_value` over the nodes of both
//!   graphs (so in `[0, 1]`; 0 when `R = 0`);
//! * edge deletion or insertion: 1 per edge; parallel edges count with
//!   multiplicity, so mapping a pair joined by `m1` edges onto a pair joined
//!   by `m2` edges costs `|m1 − m2|`; an edge with a deleted (inserted) end is
//!   deleted (inserted).
//!
//! For a node map `φ` (an injective partial map from `G1`'s nodes to `G2`'s;
//! unmapped nodes of `G1` are deleted, of `G2` inserted) the edit cost is
//! `Σ node costs + E1 + E2 − 2 Σ_{u<w mapped} min(m1(u,w), m2(φu,φw))`;
//! the GED is the minimum over all `φ`.
//!
//! * [`exact_ged`]: depth-first branch and bound over `φ` (nodes of `G1` in
//!   connectivity order: most edges to already ordered nodes, then highest
//!   degree, then smallest index; candidates by increasing immediate cost —
//!   substitution plus edge cost against processed nodes — ties by index,
//!   deletion last), started from
//!   the bipartite upper bound improved by local search, pruned with an
//!   admissible bound on the cost still to come: nodes — every remaining
//!   node of one side is at best substituted at its cheapest remaining
//!   partner or deleted, plus the size difference (the larger of the two
//!   sides); edges — the edges between a processed node `w` and remaining
//!   nodes can only be kept against the edges between `φ(w)` and unused
//!   nodes (`Σ_w c1(w) + Σ c2 − 2 Σ_w min(c1(w), c2(φw))`), plus
//!   `|Δ edges among remaining nodes|`. Exponential in principle; used when
//!   both graphs have at most [`EXACT_GED_MAX_NODES`] nodes (slowest of 200
//!   random dense 10-node multigraph pairs: 10–25 ms in release builds).
//! * [`bipartite_ged`]: Riesen & Bunke (2009): the Hungarian algorithm on the
//!   `(n1+n2)²` cost matrix with substitution `c(u→v) + |deg u − deg v|`,
//!   deletion `1 + deg u`, insertion `1 + deg v` (∞ off the diagonals of
//!   those blocks, 0 in the ε→ε block); the node map found is then costed
//!   exactly, so the result is the cost of a real edit path: an upper bound
//!   of the GED. Run both ways and against the level-rank map, keeping the
//!   cheapest (see [`bipartite_ged`]).
//!
//! The exact search returns the cost (recomputed from its node map) of a map
//! within `1e-9` of the optimum.
//!
//! Both are deterministic: no clock, no threads, ties by index.

use crate::assignment::hungarian;
use crate::graph::ReebGraph;
use crate::structure::{degrees, level_order, valid_edges};

/// Largest node count (of each graph) for which [`graph_edit_distance`] is
/// exact.
pub const EXACT_GED_MAX_NODES: usize = 10;

/// How a GED value was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GedMethod {
    Exact,
    Bipartite,
}

impl GedMethod {
    /// `"exact"` or `"bipartite"` (the `ged_method` CSV column).
    pub fn as_str(self) -> &'static str {
        match self {
            GedMethod::Exact => "exact",
            GedMethod::Bipartite => "bipartite",
        }
    }
}

/// A graph edit distance (edit operations, see the module doc) and how it was
/// computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ged {
    pub distance: f64,
    pub method: GedMethod,
}

/// Exact GED when both graphs have ≤ [`EXACT_GED_MAX_NODES`] nodes, else the
/// bipartite upper bound.
pub fn graph_edit_distance(g1: &ReebGraph, g2: &ReebGraph) -> Ged {
    if g1.nodes.len() <= EXACT_GED_MAX_NODES && g2.nodes.len() <= EXACT_GED_MAX_NODES {
        Ged {
            distance: exact_ged(g1, g2),
            method: GedMethod::Exact,
        }
    } else {
        Ged {
            distance: bipartite_ged(g1, g2),
            method: GedMethod::Bipartite,
        }
    }
}

struct Costs {
    n1: usize,
    n2: usize,
    /// Edge multiplicities, row-major.
    m1: Vec<u32>,
    m2: Vec<u32>,
    e1: u32,
    e2: u32,
    /// Substitution costs, row-major `n1 × n2`.
    sub: Vec<f64>,
}

impl Costs {
    fn new(g1: &ReebGraph, g2: &ReebGraph) -> Self {
        let (n1, n2) = (g1.nodes.len(), g2.nodes.len());
        let mult = |g: &ReebGraph, n: usize| {
            let mut m = vec![0u32; n * n];
            let mut e = 0;
            for (_, [a, b]) in valid_edges(g) {
                m[a * n + b] += 1;
                m[b * n + a] += 1;
                e += 1;
            }
            (m, e)
        };
        let (m1, e1) = mult(g1, n1);
        let (m2, e2) = mult(g2, n2);
        let levels = g1.nodes.iter().chain(&g2.nodes).map(|n| n.f_value);
        let lo = levels.clone().fold(f64::INFINITY, f64::min);
        let hi = levels.fold(f64::NEG_INFINITY, f64::max);
        let range = hi - lo;
        let mut sub = vec![0.0; n1 * n2];
        for (i, a) in g1.nodes.iter().enumerate() {
            for (j, b) in g2.nodes.iter().enumerate() {
                sub[i * n2 + j] = substitution_cost(a.f_value, b.f_value, range);
            }
        }
        Costs {
            n1,
            n2,
            m1,
            m2,
            e1,
            e2,
            sub,
        }
    }

    /// Exact cost of the edit path given by `map` (`map[u]`: image of `G1`'s
    /// node `u`, `None`: deleted).
    fn path_cost(&self, map: &[Option<usize>]) -> f64 {
        // Substitution costs summed in sorted order, so that the value does
        // not depend on the order of the nodes (exact symmetry).
        let mut subs: Vec<f64> = Vec::with_capacity(map.len());
        let mut unit = 0usize;
        for (u, m) in map.iter().enumerate() {
            match m {
                Some(v) => subs.push(self.sub[u * self.n2 + v]),
                None => unit += 1,
            }
        }
        unit += self.n2 - subs.len();
        subs.sort_by(f64::total_cmp);
        let node = subs.iter().sum::<f64>() + unit as f64;
        let mut common = 0u64;
        for u in 0..self.n1 {
            for w in u + 1..self.n1 {
                if let (Some(a), Some(b)) = (map[u], map[w]) {
                    common += u64::from(self.m1[u * self.n1 + w].min(self.m2[a * self.n2 + b]));
                }
            }
        }
        node + (u64::from(self.e1) + u64::from(self.e2) - 2 * common) as f64
    }
}

fn substitution_cost(a: f64, b: f64, range: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    let c = (a - b).abs() / range;
    if c.is_nan() { 1.0 } else { c.min(1.0) }
}

/// Cost of the edit path given by a node map (`map[u]`: image in `g2` of
/// `g1`'s node `u`, `None`: deleted), with the costs of the module doc. NaN
/// when `map` is not a valid map (length ≠ `g1.nodes.len()`, an image out of
/// range, or two nodes with the same image).
pub fn edit_path_cost(g1: &ReebGraph, g2: &ReebGraph, map: &[Option<usize>]) -> f64 {
    let mut seen = vec![false; g2.nodes.len()];
    if map.len() != g1.nodes.len() {
        return f64::NAN;
    }
    for &v in map.iter().flatten() {
        if v >= seen.len() || seen[v] {
            return f64::NAN;
        }
        seen[v] = true;
    }
    Costs::new(g1, g2).path_cost(map)
}

/// Riesen–Bunke bipartite approximation (an upper bound of the GED): the
/// cheapest of three node maps, each costed exactly — the Hungarian map of
/// `g1 → g2`, the (inverted) Hungarian map of `g2 → g1`, and the level-rank
/// map (the `i`-th node of `g1` in `(f_value, index)` order to the `i`-th of
/// `g2`, the surplus deleted / inserted). Taking the minimum keeps it an
/// upper bound, makes it symmetric, and makes it 0 between equal graphs.
pub fn bipartite_ged(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    let c = Costs::new(g1, g2);
    c.path_cost(&best_upper_map(g1, g2, &c))
}

fn best_upper_map(g1: &ReebGraph, g2: &ReebGraph, c: &Costs) -> Vec<Option<usize>> {
    let forward = bipartite_map(g1, g2, c);
    let c21 = Costs::new(g2, g1);
    let back = bipartite_map(g2, g1, &c21);
    let mut backward = vec![None; c.n1];
    for (v, m) in back.iter().enumerate() {
        if let Some(u) = m {
            backward[*u] = Some(v);
        }
    }
    let (o1, o2) = (level_order(g1), level_order(g2));
    let mut rank = vec![None; c.n1];
    for (&u, &v) in o1.iter().zip(&o2) {
        rank[u] = Some(v);
    }
    let mut best = forward;
    let mut best_cost = c.path_cost(&best);
    for cand in [backward, rank] {
        let cost = c.path_cost(&cand);
        if cost < best_cost {
            best = cand;
            best_cost = cost;
        }
    }
    best
}

fn bipartite_map(g1: &ReebGraph, g2: &ReebGraph, c: &Costs) -> Vec<Option<usize>> {
    let (n1, n2) = (c.n1, c.n2);
    let n = n1 + n2;
    if n1 == 0 {
        return Vec::new();
    }
    let (d1, d2) = (degrees(g1), degrees(g2));
    // Larger than any finite total: forbids the off-diagonal ε entries.
    let big = 4.0 * (n as f64 + f64::from(c.e1) + f64::from(c.e2) + 1.0);
    let mut m = vec![0.0; n * n];
    for i in 0..n1 {
        for j in 0..n2 {
            m[i * n + j] = c.sub[i * n2 + j] + d1[i].abs_diff(d2[j]) as f64;
        }
        for k in 0..n1 {
            m[i * n + n2 + k] = if k == i { 1.0 + d1[i] as f64 } else { big };
        }
    }
    for k in 0..n2 {
        for j in 0..n2 {
            m[(n1 + k) * n + j] = if k == j { 1.0 + d2[j] as f64 } else { big };
        }
    }
    let col = hungarian(&m, n);
    (0..n1).map(|i| (col[i] < n2).then_some(col[i])).collect()
}

/// Exact GED by depth-first branch and bound (see the module doc). Intended
/// for small graphs (≤ [`EXACT_GED_MAX_NODES`] nodes); cost grows
/// exponentially with the node count.
pub fn exact_ged(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    let c = Costs::new(g1, g2);
    let start = refine(&c, best_upper_map(g1, g2, &c));
    let best = c.path_cost(&start);
    let order = search_order(&c, &degrees(g1));
    let mut s = Search {
        c: &c,
        order,
        map: vec![None; c.n1],
        used: vec![false; c.n2],
        image: Vec::new(),
        best,
        best_map: start,
    };
    s.dfs(0, 0.0, 0, 0);
    c.path_cost(&s.best_map)
}

/// Local search on a node map: first-improvement moves (re-map a node of
/// `G1` to another node of `G2`, swapping with its current owner, or delete
/// it), in index order, until no move lowers the cost by more than `EPS`
/// (at most 100 passes). Gives the exact search a tight starting bound.
fn refine(c: &Costs, mut map: Vec<Option<usize>>) -> Vec<Option<usize>> {
    let mut cost = c.path_cost(&map);
    for _ in 0..100 {
        let mut improved = false;
        for u in 0..c.n1 {
            for t in (0..c.n2).map(Some).chain([None]) {
                if map[u] == t {
                    continue;
                }
                let owner = t.and_then(|_| map.iter().position(|&m| m == t));
                let old = map[u];
                map[u] = t;
                if let Some(o) = owner {
                    map[o] = old;
                }
                let new = c.path_cost(&map);
                if new < cost - EPS {
                    cost = new;
                    improved = true;
                } else {
                    if let Some(o) = owner {
                        map[o] = t;
                    }
                    map[u] = old;
                }
            }
        }
        if !improved {
            break;
        }
    }
    map
}

/// Processing order of `G1`'s nodes: repeatedly the node with the most
/// edges to already ordered nodes, then the highest degree, then the
/// smallest index (so edge costs are charged early and prune early).
fn search_order(c: &Costs, deg: &[usize]) -> Vec<usize> {
    let mut order = Vec::with_capacity(c.n1);
    let mut done = vec![false; c.n1];
    let mut links = vec![0u32; c.n1];
    for _ in 0..c.n1 {
        let Some(u) = (0..c.n1).filter(|&u| !done[u]).max_by(|&a, &b| {
            links[a]
                .cmp(&links[b])
                .then(deg[a].cmp(&deg[b]))
                .then(b.cmp(&a))
        }) else {
            break;
        };
        done[u] = true;
        order.push(u);
        for (w, l) in links.iter_mut().enumerate() {
            *l += c.m1[u * c.n1 + w];
        }
    }
    order
}

struct Search<'a> {
    c: &'a Costs,
    order: Vec<usize>,
    map: Vec<Option<usize>>,
    used: Vec<bool>,
    image: Vec<usize>,
    best: f64,
    best_map: Vec<Option<usize>>,
}

/// Pruning slack: a branch must beat the best cost by more than this.
const EPS: f64 = 1e-9;

impl Search<'_> {
    /// `k`: nodes of `order` processed; `g`: cost so far (node costs plus
    /// edge costs of processed pairs); `e1_done`: G1 edges within processed
    /// nodes; `e2_done`: G2 edges within the current image.
    fn dfs(&mut self, k: usize, g: f64, e1_done: u32, e2_done: u32) {
        let c = self.c;
        if k == c.n1 {
            let total = g + (c.n2 - self.image.len()) as f64 + f64::from(c.e2 - e2_done);
            if total < self.best - EPS {
                self.best = total;
                self.best_map.clone_from(&self.map);
            }
            return;
        }
        if g + self.lower_bound(k, e1_done, e2_done) >= self.best - EPS {
            return;
        }
        let u = self.order[k];
        let mut cands: Vec<usize> = (0..c.n2).filter(|&v| !self.used[v]).collect();
        cands.sort_by(|&a, &b| {
            c.sub[u * c.n2 + a]
                .total_cmp(&c.sub[u * c.n2 + b])
                .then(a.cmp(&b))
        });
        for v in cands {
            let (ec, e1) = self.pair_terms(k, u, Some(v));
            let e2: u32 = self.image.iter().map(|&y| c.m2[v * c.n2 + y]).sum();
            self.map[u] = Some(v);
            self.used[v] = true;
            self.image.push(v);
            self.dfs(
                k + 1,
                g + c.sub[u * c.n2 + v] + f64::from(ec),
                e1_done + e1,
                e2_done + e2,
            );
            self.image.pop();
            self.used[v] = false;
            self.map[u] = None;
        }
        let (ec, e1) = self.pair_terms(k, u, None);
        self.dfs(k + 1, g + 1.0 + f64::from(ec), e1_done + e1, e2_done);
    }

    /// Edge cost of the pairs (u, earlier node) when `u` goes to `target`,
    /// and the number of G1 edges those pairs hold.
    fn pair_terms(&self, k: usize, u: usize, target: Option<usize>) -> (u32, u32) {
        let c = self.c;
        let (mut cost, mut e1) = (0u32, 0u32);
        for &w in &self.order[..k] {
            let m1 = c.m1[u * c.n1 + w];
            e1 += m1;
            cost += match (target, self.map[w]) {
                (Some(a), Some(b)) => m1.abs_diff(c.m2[a * c.n2 + b]),
                _ => m1,
            };
        }
        (cost, e1)
    }

    /// Admissible bound on the cost still to come (module doc).
    fn lower_bound(&self, k: usize, e1_done: u32, e2_done: u32) -> f64 {
        let c = self.c;
        let rest1 = &self.order[k..];
        let rest2: Vec<usize> = (0..c.n2).filter(|&v| !self.used[v]).collect();
        let (r1, r2) = (rest1.len(), rest2.len());
        let mut side1 = r2.saturating_sub(r1) as f64;
        for &u in rest1 {
            side1 += rest2
                .iter()
                .map(|&v| c.sub[u * c.n2 + v])
                .fold(1.0, f64::min);
        }
        let mut side2 = r1.saturating_sub(r2) as f64;
        for &v in &rest2 {
            side2 += rest1
                .iter()
                .map(|&u| c.sub[u * c.n2 + v])
                .fold(1.0, f64::min);
        }
        // Edges still to pay: "cross" edges (remaining – processed node in
        // G1, unused – image node in G2) and "residual" edges (both ends
        // remaining / unused). A G1 cross edge at processed `w` can only be
        // kept by a G2 cross edge at `φ(w)`.
        let (mut cross1, mut cross2, mut kept) = (0u32, 0u32, 0u32);
        for &w in &self.order[..k] {
            let c1: u32 = rest1.iter().map(|&u| c.m1[w * c.n1 + u]).sum();
            cross1 += c1;
            if let Some(y) = self.map[w] {
                let c2: u32 = rest2.iter().map(|&v| c.m2[y * c.n2 + v]).sum();
                cross2 += c2;
                kept += c1.min(c2);
            }
        }
        let res1 = c.e1 - e1_done - cross1;
        let res2 = c.e2 - e2_done - cross2;
        let edges = cross1 + cross2 - 2 * kept + res1.abs_diff(res2);
        side1.max(side2) + f64::from(edges)
    }
}
