//! Timing of the Reeb-graph analysis of a 10-frame run: time graph analysis
//! plus all seven similarity metrics over 10 deterministic path-like graphs
//! of 30–60 nodes (a trunk with a few side branches and loops). Plain timing
//! loop (harness = false): `cargo bench -p dynmesh-graph`.

use std::hint::black_box;
use std::time::Instant;

use dynmesh_graph::{
    GraphMetric, ReebGraph, ReebNode, exact_ged, graph_similarity, time_graph_analysis,
};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn node(f: f64) -> ReebNode {
    ReebNode {
        pos: [0.0, 0.0, f],
        bin: f as usize,
        f_value: f,
        n_vertices: 1,
        vertices: vec![],
        label: None,
    }
}

/// A trunk of `n − 4` nodes with rising levels, 2–4 side branches, 0–2 extra
/// arcs (loops), one double arc.
fn path_like(rng: &mut Rng, n: usize) -> ReebGraph {
    let trunk = n - 4;
    let mut g = ReebGraph::default();
    for i in 0..trunk {
        g.nodes.push(node(i as f64 + 0.5 * rng.unit()));
        if i > 0 {
            g.add_edge(i - 1, i);
        }
    }
    for _ in 0..(2 + rng.below(3)) {
        let at = rng.below(trunk);
        let f = g.nodes[at].f_value;
        g.nodes.push(node(f + 0.3 + rng.unit()));
        let leaf = g.nodes.len() - 1;
        g.add_edge(at, leaf);
    }
    for _ in 0..if trunk > 8 { rng.below(3) } else { 0 } {
        let a = rng.below(trunk - 4);
        g.add_edge(a, a + 2 + rng.below(3));
    }
    let a = rng.below(trunk - 1);
    g.add_edge(a, a + 1);
    g
}

fn frames() -> Vec<(String, ReebGraph)> {
    let mut rng = Rng(2026);
    (0..10)
        .map(|t| {
            let n = 30 + rng.below(31);
            (format!("T{t:04}"), path_like(&mut rng, n))
        })
        .collect()
}

fn time<T>(label: &str, reps: usize, mut f: impl FnMut() -> T) {
    black_box(f());
    let start = Instant::now();
    for _ in 0..reps {
        black_box(f());
    }
    let per = start.elapsed().as_secs_f64() / reps as f64;
    println!("{label:<48} {:>10.3} ms", per * 1e3);
}

fn main() {
    let fr = frames();
    let sizes: Vec<usize> = fr.iter().map(|(_, g)| g.n_nodes()).collect();
    println!("10 frames, node counts {sizes:?}");
    time("time_graph_analysis (10 frames)", 20, || {
        time_graph_analysis(&fr)
    });
    for m in GraphMetric::ALL {
        time(
            &format!("graph_similarity [{}] (9 pairs)", m.name()),
            20,
            || graph_similarity(&fr, &[m]),
        );
    }
    time("graph_similarity ALL (9 pairs)", 20, || {
        graph_similarity(&fr, &GraphMetric::ALL)
    });
    time("time analysis + similarity ALL (10 frames)", 20, || {
        (
            time_graph_analysis(&fr),
            graph_similarity(&fr, &GraphMetric::ALL),
        )
    });
    // A pair of larger graphs (~300 nodes).
    let mut rng = Rng(5);
    let big = vec![
        ("A".to_string(), path_like(&mut rng, 300)),
        ("B".to_string(), path_like(&mut rng, 300)),
    ];
    time(
        "time analysis + similarity ALL, 2 frames of ~300 nodes",
        2,
        || {
            (
                time_graph_analysis(&big),
                graph_similarity(&big, &GraphMetric::ALL),
            )
        },
    );
    for m in GraphMetric::ALL {
        time(&format!("  [{}] ~300 nodes", m.name()), 2, || {
            graph_similarity(&big, &[m])
        });
    }
    time("  bipartite GED ~300 nodes", 2, || {
        dynmesh_graph::bipartite_ged(&big[0].1, &big[1].1)
    });
    // Worst cases of the exact GED (both graphs at the 10-node limit).
    let mut rng = Rng(99);
    let flat = |rng: &mut Rng, m: usize| {
        let mut g = ReebGraph {
            nodes: (0..10).map(|_| node(0.0)).collect(),
            edges: vec![],
        };
        for _ in 0..m {
            let a = rng.below(10);
            g.add_edge(a, rng.below(10));
        }
        g
    };
    let pairs: Vec<(ReebGraph, ReebGraph)> = (0..10)
        .map(|i| (flat(&mut rng, 9 + i), flat(&mut rng, 14 - i / 2)))
        .collect();
    time(
        "exact GED, 10 vs 10 nodes, flat levels (10 pairs)",
        3,
        || pairs.iter().map(|(a, b)| exact_ged(a, b)).sum::<f64>(),
    );
    let mut rng = Rng(7);
    let pairs: Vec<(ReebGraph, ReebGraph)> = (0..10)
        .map(|_| (path_like(&mut rng, 10), path_like(&mut rng, 10)))
        .collect();
    time("exact GED, 8-10 node path-like (10 pairs)", 3, || {
        pairs.iter().map(|(a, b)| exact_ged(a, b)).sum::<f64>()
    });
    // Slowest single exact GED over 200 random pairs at the 10-node limit
    // (levels random, on a 4-value grid, or flat; 5-20 edges).
    let mut rng = Rng(1234);
    let mut worst: f64 = 0.0;
    for i in 0..200 {
        let make = |rng: &mut Rng| {
            let mut g = ReebGraph::default();
            for _ in 0..10 {
                let f = match i % 3 {
                    0 => rng.unit(),
                    1 => rng.below(4) as f64,
                    _ => 0.0,
                };
                g.nodes.push(node(f));
            }
            for _ in 0..(5 + rng.below(16)) {
                let a = rng.below(10);
                g.add_edge(a, rng.below(10));
            }
            g
        };
        let (a, b) = (make(&mut rng), make(&mut rng));
        let start = Instant::now();
        black_box(exact_ged(&a, &b));
        worst = worst.max(start.elapsed().as_secs_f64());
    }
    println!(
        "{:<48} {:>10.3} ms",
        "exact GED, slowest of 200 random 10-node pairs",
        worst * 1e3
    );
}
