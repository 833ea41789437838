//! The Reeb graph type shared by construction (`dynmesh-reeb`) and analysis.

/// One node: a connected piece of a level band (binned mode) or a critical
/// point / arc sample (exact mode).
#[derive(Debug, Clone, PartialEq)]
pub struct ReebNode {
    /// Position in the mesh's coordinates: the mean of the node's vertices
    /// (binned mode) or the critical vertex (exact mode).
    pub pos: [f64; 3],
    /// Level band index, 0-based, increasing with the field (exact mode: the
    /// band of `f_value`).
    pub bin: usize,
    /// The node's level: mean field value of its vertices (binned mode) or the
    /// critical value (exact mode).
    pub f_value: f64,
    /// Number of mesh vertices the node stands for.
    pub n_vertices: usize,
    /// Those vertices (0-based indices of the frame's mesh).
    pub vertices: Vec<u32>,
    /// Optional label (hand-edited graphs may carry one); used by the
    /// labeled interleaving distance.
    pub label: Option<String>,
}

/// An undirected multigraph: a Reeb graph may join two nodes by two arcs
/// (a torus standing upright has two arcs between its saddles), so `edges`
/// may repeat a pair. No self-loops.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReebGraph {
    pub nodes: Vec<ReebNode>,
    /// Pairs of node indices, each pair stored with the smaller index first.
    pub edges: Vec<[usize; 2]>,
}

impl ReebGraph {
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }

    pub fn n_edges(&self) -> usize {
        self.edges.len()
    }

    /// Adds an edge (ignores self-loops), stored smaller index first.
    pub fn add_edge(&mut self, a: usize, b: usize) {
        if a != b {
            self.edges.push([a.min(b), a.max(b)]);
        }
    }

    /// Number of connected components (isolated nodes count).
    pub fn n_components(&self) -> usize {
        let mut parent: Vec<usize> = (0..self.nodes.len()).collect();
        fn find(p: &mut [usize], mut x: usize) -> usize {
            while p[x] != x {
                p[x] = p[p[x]];
                x = p[x];
            }
            x
        }
        let mut components = self.nodes.len();
        for &[a, b] in &self.edges {
            if a >= parent.len() || b >= parent.len() {
                continue;
            }
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra] = rb;
                components -= 1;
            }
        }
        components
    }

    /// First Betti number (independent cycles): `E − V + C`.
    pub fn betti_1(&self) -> usize {
        (self.edges.len() + self.n_components()).saturating_sub(self.nodes.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(f: f64) -> ReebNode {
        ReebNode {
            pos: [0.0, 0.0, f],
            bin: 0,
            f_value: f,
            n_vertices: 1,
            vertices: vec![0],
            label: None,
        }
    }

    #[test]
    fn betti_1_counts_double_arcs_and_cycles() {
        let mut g = ReebGraph {
            nodes: (0..4).map(|i| node(i as f64)).collect(),
            edges: vec![],
        };
        g.add_edge(0, 1);
        g.add_edge(1, 2);
        g.add_edge(2, 1);
        g.add_edge(2, 3);
        g.add_edge(3, 3);
        assert_eq!(g.n_edges(), 4);
        assert_eq!(g.n_components(), 1);
        assert_eq!(g.betti_1(), 1);
        g.nodes.push(node(9.0));
        assert_eq!(g.n_components(), 2);
        assert_eq!(g.betti_1(), 1);
    }
}
