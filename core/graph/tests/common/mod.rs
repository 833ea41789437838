#![allow(dead_code)]
//! Test helpers: hand-built and pseudo-random graphs.

use dynmesh_graph::{ReebGraph, ReebNode};

pub fn node(f: f64) -> ReebNode {
    ReebNode {
        pos: [0.0, 0.0, f],
        bin: 0,
        f_value: f,
        n_vertices: 1,
        vertices: vec![0],
        label: None,
    }
}

/// Graph with the given levels and edges.
pub fn graph(levels: &[f64], edges: &[(usize, usize)]) -> ReebGraph {
    let mut g = ReebGraph {
        nodes: levels.iter().map(|&f| node(f)).collect(),
        edges: vec![],
    };
    for &(a, b) in edges {
        g.add_edge(a, b);
    }
    g
}

pub fn path(levels: &[f64]) -> ReebGraph {
    let e: Vec<(usize, usize)> = (1..levels.len()).map(|i| (i - 1, i)).collect();
    graph(levels, &e)
}

/// SplitMix64.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random graph with `n` nodes, `m` random edges (parallel edges possible),
/// levels on a coarse grid (ties happen) when `grid`.
pub fn random_graph(rng: &mut Rng, n: usize, m: usize, grid: bool) -> ReebGraph {
    let levels: Vec<f64> = (0..n)
        .map(|_| {
            if grid {
                rng.below(4) as f64
            } else {
                rng.unit() * 3.0
            }
        })
        .collect();
    let mut g = graph(&levels, &[]);
    if n >= 2 {
        for _ in 0..m {
            let a = rng.below(n);
            let b = rng.below(n);
            g.add_edge(a, b);
        }
    }
    g
}

/// A set of varied small graphs: empty edges, multi-edges, disconnected,
/// cycles, trees.
pub fn zoo() -> Vec<ReebGraph> {
    let mut rng = Rng(7);
    let mut v = vec![
        graph(&[0.0], &[]),
        path(&[0.0, 1.0, 2.0]),
        path(&[0.0, 1.0, 2.0, 3.0]),
        graph(&[0.0, 1.0, 1.0, 2.0], &[(0, 1), (0, 2), (1, 3), (2, 3)]),
        graph(&[0.0, 1.0, 2.0, 3.0], &[(0, 1), (1, 2), (1, 2), (2, 3)]),
        graph(&[0.0, 0.5, 1.0, 2.0], &[(0, 2), (1, 2), (2, 3)]),
        graph(&[0.0, 1.0, 2.0, 5.0, 6.0], &[(0, 1), (1, 2), (3, 4)]),
    ];
    let mut labeled = path(&[0.0, 1.0, 2.0]);
    let mut labeled2 = graph(&[0.0, 1.5, 2.0, 0.5], &[(0, 1), (1, 2), (1, 3)]);
    for (g, names) in [
        (&mut labeled, &["a", "b", "c"][..]),
        (&mut labeled2, &["a", "x", "c", "b"][..]),
    ] {
        for (n, l) in g.nodes.iter_mut().zip(names) {
            n.label = Some(l.to_string());
        }
    }
    v.push(labeled);
    v.push(labeled2);
    for i in 0..6 {
        let n = 2 + rng.below(6);
        let m = rng.below(2 * n);
        v.push(random_graph(&mut rng, n, m, i % 2 == 0));
    }
    v
}
