//! Graph similarity metrics between consecutive frames (the spec's "Graph
//! Similarity Metrics"). The spec's metrics are named after TDA distances
//! that are expensive or ill-defined on arbitrary Reeb graphs; here each is a
//! documented, deterministic proxy computed from the node levels
//! (`f_value`) and the graph structure. Units: `f_value` units unless said.
//!
//! Shared notions:
//! * level order: nodes by `(f_value, index)`; a node's *rank* is its
//!   position in that order;
//! * a node is *regular* when exactly one of its edges (with multiplicity)
//!   goes to a node earlier in the level order and exactly one to a later
//!   node; otherwise it is *critical* (minima, maxima, forks, leaves,
//!   isolated nodes, and degree-2 nodes with both neighbours on the same
//!   side). This contains every node of degree ≠ 2;
//! * `H∞(A, B)`: the Hausdorff distance on the line between finite sets
//!   `max(max_a min_b |a − b|, max_b min_a |a − b|)`.
//!
//! Any metric between an empty graph and a non-empty one is NaN, between two
//! empty graphs 0.

use std::collections::BTreeMap;

use crate::graph::ReebGraph;
use crate::persistence::extended_persistence_bottleneck;
use crate::spectral::{laplacian_spectrum, spectral_laplacian_distance, spectrum_distance};
use crate::structure::{degrees, level_order, valid_edges, wasserstein_1d};

/// One similarity metric (one CSV column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum GraphMetric {
    /// `degree_wasserstein`: exact W1 between the node-degree distributions
    /// (degree with multiplicity, each node weighing `1/n`). Unit: edges.
    DegreeWasserstein,
    /// `spectral_laplacian`: Euclidean distance between the decreasing
    /// Laplacian spectra, the shorter padded with zeros
    /// ([`crate::spectral_laplacian_distance`]). Dimensionless.
    SpectralLaplacian,
    /// `interleaving_distance` (proxy): `H∞` between the sets of levels of
    /// the critical nodes of the two graphs. Not the interleaving distance
    /// itself; `extended_persistence_bottleneck` is the principled (stable)
    /// lower bound of it.
    InterleavingDistance,
    /// `labeled_interleaving_distance` (proxy): when every node of both
    /// graphs has a label: the maximum of (a) over labels present in both,
    /// `H∞` between the levels of the nodes carrying that label (`|Δf|` for
    /// unique labels), and (b) over nodes whose label is absent from the
    /// other graph, the distance from their level to the nearest critical
    /// level of the other graph (the unlabeled proxy's one-sided term).
    /// Otherwise equal to `interleaving_distance` (as the spec says).
    LabeledInterleavingDistance,
    /// `function_distortion_distance` (proxy): with `d_i` the shortest-path
    /// distances of graph `i` where an edge weighs `|Δf|` between its ends
    /// (pairs in different components: `Σ` of all edge weights of both
    /// graphs, which exceeds every finite distance), and the correspondence
    /// `C` = {(rank-`i` node of G1, rank-`⌊i·n2/n1⌋` node of G2)} ∪
    /// {(rank-`⌊j·n1/n2⌋` node of G1, rank-`j` node of G2)}, the value
    /// `max(½ max_{(x,y),(x',y')∈C} |d1(x,x') − d2(y,y')|,
    /// max_{(x,y)∈C} |f(x) − g(y)|)` — the functional distortion of
    /// Bauer–Ge–Wang evaluated on this one rank correspondence between nodes.
    FunctionDistortionDistance,
    /// `branch_decomposition_distance`: `|Δβ0| + |Δβ1| + |Δ branch nodes| +
    /// |Δ leaves|` (branch node: degree ≥ 3; leaf: degree 1; degrees with
    /// multiplicity; β1 = E − V + C). Unit: counts.
    BranchDecompositionDistance,
    /// `extended_persistence_bottleneck` (not in the spec): max over the four
    /// extended persistence diagram types of the bottleneck distance
    /// ([`crate::extended_persistence_bottleneck`]); a stable lower bound of
    /// the interleaving distance.
    ExtendedPersistenceBottleneck,
}

impl GraphMetric {
    /// The spec's six metrics, in the spec's order.
    pub const SPEC: [GraphMetric; 6] = [
        GraphMetric::DegreeWasserstein,
        GraphMetric::SpectralLaplacian,
        GraphMetric::InterleavingDistance,
        GraphMetric::LabeledInterleavingDistance,
        GraphMetric::FunctionDistortionDistance,
        GraphMetric::BranchDecompositionDistance,
    ];
    /// The six plus `extended_persistence_bottleneck` (what `'all'` selects).
    pub const ALL: [GraphMetric; 7] = [
        GraphMetric::DegreeWasserstein,
        GraphMetric::SpectralLaplacian,
        GraphMetric::InterleavingDistance,
        GraphMetric::LabeledInterleavingDistance,
        GraphMetric::FunctionDistortionDistance,
        GraphMetric::BranchDecompositionDistance,
        GraphMetric::ExtendedPersistenceBottleneck,
    ];

    /// The column / configuration name (`degree_wasserstein`, ...).
    pub fn name(self) -> &'static str {
        match self {
            GraphMetric::DegreeWasserstein => "degree_wasserstein",
            GraphMetric::SpectralLaplacian => "spectral_laplacian",
            GraphMetric::InterleavingDistance => "interleaving_distance",
            GraphMetric::LabeledInterleavingDistance => "labeled_interleaving_distance",
            GraphMetric::FunctionDistortionDistance => "function_distortion_distance",
            GraphMetric::BranchDecompositionDistance => "branch_decomposition_distance",
            GraphMetric::ExtendedPersistenceBottleneck => "extended_persistence_bottleneck",
        }
    }

    /// Inverse of [`GraphMetric::name`] (exact match).
    pub fn from_name(name: &str) -> Option<GraphMetric> {
        GraphMetric::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The metric between two graphs.
    pub fn compute(self, g1: &ReebGraph, g2: &ReebGraph) -> f64 {
        match (g1.nodes.is_empty(), g2.nodes.is_empty()) {
            (true, true) => return 0.0,
            (true, false) | (false, true) => return f64::NAN,
            _ => {}
        }
        match self {
            GraphMetric::DegreeWasserstein => degree_wasserstein(g1, g2),
            GraphMetric::SpectralLaplacian => spectral_laplacian_distance(g1, g2),
            GraphMetric::InterleavingDistance => interleaving_proxy(g1, g2),
            GraphMetric::LabeledInterleavingDistance => labeled_interleaving_proxy(g1, g2),
            GraphMetric::FunctionDistortionDistance => function_distortion_proxy(g1, g2),
            GraphMetric::BranchDecompositionDistance => branch_decomposition_distance(g1, g2),
            GraphMetric::ExtendedPersistenceBottleneck => extended_persistence_bottleneck(g1, g2),
        }
    }
}

/// The similarity table: one row per consecutive pair of frames.
#[derive(Debug, Clone, PartialEq)]
pub struct Similarity {
    /// Row labels `"{previous}_{current}"`, e.g. `T0000_T0001` (the CSV's
    /// first column).
    pub pairs: Vec<String>,
    /// Metric names, in the order asked for (the following CSV columns).
    pub columns: Vec<&'static str>,
    /// `values[row][column]`.
    pub values: Vec<Vec<f64>>,
}

/// Computes `metrics` (in that order) for every consecutive pair
/// `(t−1, t)` of `graphs` (`(frame label, graph)`, in time order).
pub fn graph_similarity(graphs: &[(String, ReebGraph)], metrics: &[GraphMetric]) -> Similarity {
    let mut s = Similarity {
        pairs: Vec::new(),
        columns: metrics.iter().map(|m| m.name()).collect(),
        values: Vec::new(),
    };
    // Each frame's spectrum is used by two rows: compute it once.
    let spectra: Vec<Vec<f64>> = if metrics.contains(&GraphMetric::SpectralLaplacian) {
        graphs.iter().map(|(_, g)| laplacian_spectrum(g)).collect()
    } else {
        Vec::new()
    };
    for (i, w) in graphs.windows(2).enumerate() {
        let [(l1, g1), (l2, g2)] = w else { continue };
        s.pairs.push(format!("{l1}_{l2}"));
        s.values.push(
            metrics
                .iter()
                .map(|&m| match m {
                    GraphMetric::SpectralLaplacian
                        if !g1.nodes.is_empty() && !g2.nodes.is_empty() =>
                    {
                        spectrum_distance(&spectra[i], &spectra[i + 1])
                    }
                    m => m.compute(g1, g2),
                })
                .collect(),
        );
    }
    s
}

fn degree_wasserstein(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    let d = |g: &ReebGraph| degrees(g).into_iter().map(|x| x as f64).collect::<Vec<_>>();
    wasserstein_1d(&d(g1), &d(g2))
}

/// Which nodes are critical (module doc).
pub(crate) fn critical_nodes(g: &ReebGraph) -> Vec<bool> {
    let order = level_order(g);
    let mut rank = vec![0; order.len()];
    for (r, &v) in order.iter().enumerate() {
        rank[v] = r;
    }
    let (mut down, mut up) = (vec![0usize; order.len()], vec![0usize; order.len()]);
    for (_, [a, b]) in valid_edges(g) {
        let (lo, hi) = if rank[a] < rank[b] { (a, b) } else { (b, a) };
        up[lo] += 1;
        down[hi] += 1;
    }
    (0..order.len())
        .map(|v| !(down[v] == 1 && up[v] == 1))
        .collect()
}

fn critical_levels(g: &ReebGraph) -> Vec<f64> {
    let c = critical_nodes(g);
    g.nodes
        .iter()
        .zip(c)
        .filter(|(_, c)| *c)
        .map(|(n, _)| n.f_value)
        .collect()
}

/// `max_a min_b |a − b|` (0 for empty `a`, NaN for empty `b` only).
fn directed_hausdorff(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    if b.is_empty() {
        return f64::NAN;
    }
    a.iter()
        .map(|x| {
            b.iter()
                .map(|y| (x - y).abs())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

fn by_label(g: &ReebGraph) -> BTreeMap<&str, Vec<f64>> {
    let mut m: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for n in &g.nodes {
        if let Some(l) = &n.label {
            m.entry(l.as_str()).or_default().push(n.f_value);
        }
    }
    m
}

fn hausdorff(a: &[f64], b: &[f64]) -> f64 {
    directed_hausdorff(a, b).max(directed_hausdorff(b, a))
}

fn interleaving_proxy(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    hausdorff(&critical_levels(g1), &critical_levels(g2))
}

fn labeled_interleaving_proxy(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    let all_labeled = |g: &ReebGraph| g.nodes.iter().all(|n| n.label.is_some());
    if !(all_labeled(g1) && all_labeled(g2)) {
        return interleaving_proxy(g1, g2);
    }
    let (l1, l2) = (by_label(g1), by_label(g2));
    let (c1, c2) = (critical_levels(g1), critical_levels(g2));
    let mut d: f64 = 0.0;
    for (label, levels) in &l1 {
        d = d.max(match l2.get(label) {
            Some(other) => hausdorff(levels, other),
            None => directed_hausdorff(levels, &c2),
        });
    }
    for (label, levels) in &l2 {
        if !l1.contains_key(label) {
            d = d.max(directed_hausdorff(levels, &c1));
        }
    }
    d
}

/// All-pairs shortest paths with edge weight `|Δf|` (Floyd–Warshall);
/// unreachable pairs get `f64::INFINITY`.
fn level_distances(g: &ReebGraph) -> Vec<f64> {
    let n = g.nodes.len();
    let mut d = vec![f64::INFINITY; n * n];
    for i in 0..n {
        d[i * n + i] = 0.0;
    }
    for (_, [a, b]) in valid_edges(g) {
        let w = (g.nodes[a].f_value - g.nodes[b].f_value).abs();
        if w < d[a * n + b] {
            d[a * n + b] = w;
            d[b * n + a] = w;
        }
    }
    for k in 0..n {
        for i in 0..n {
            let dik = d[i * n + k];
            if dik == f64::INFINITY {
                continue;
            }
            for j in 0..n {
                let via = dik + d[k * n + j];
                if via < d[i * n + j] {
                    d[i * n + j] = via;
                }
            }
        }
    }
    d
}

fn total_edge_weight(g: &ReebGraph) -> f64 {
    valid_edges(g)
        .map(|(_, [a, b])| (g.nodes[a].f_value - g.nodes[b].f_value).abs())
        .sum()
}

fn function_distortion_proxy(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    let (n1, n2) = (g1.nodes.len(), g2.nodes.len());
    let cap = total_edge_weight(g1) + total_edge_weight(g2);
    let fix = |mut d: Vec<f64>| {
        for x in &mut d {
            if *x == f64::INFINITY {
                *x = cap;
            }
        }
        d
    };
    let (d1, d2) = (fix(level_distances(g1)), fix(level_distances(g2)));
    let (o1, o2) = (level_order(g1), level_order(g2));
    let mut corr: Vec<(usize, usize)> = Vec::with_capacity(n1 + n2);
    for (i, &x) in o1.iter().enumerate() {
        corr.push((x, o2[i * n2 / n1]));
    }
    for (j, &y) in o2.iter().enumerate() {
        corr.push((o1[j * n1 / n2], y));
    }
    let mut fdiff: f64 = 0.0;
    let mut distortion: f64 = 0.0;
    for (k, &(x, y)) in corr.iter().enumerate() {
        fdiff = fdiff.max((g1.nodes[x].f_value - g2.nodes[y].f_value).abs());
        for &(x2, y2) in &corr[k + 1..] {
            distortion = distortion.max((d1[x * n1 + x2] - d2[y * n2 + y2]).abs());
        }
    }
    fdiff.max(distortion / 2.0)
}

fn branch_decomposition_distance(g1: &ReebGraph, g2: &ReebGraph) -> f64 {
    let counts = |g: &ReebGraph| {
        let d = degrees(g);
        [
            g.n_components(),
            g.betti_1(),
            d.iter().filter(|&&x| x >= 3).count(),
            d.iter().filter(|&&x| x == 1).count(),
        ]
    };
    let (a, b) = (counts(g1), counts(g2));
    a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).sum::<usize>() as f64
}
