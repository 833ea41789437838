//! Exact nearest neighbours in 3-D: a k-d tree over a fixed point set.
//!
//! The answer is the `f64` brute-force one of [`crate::p2p`]'s search:
//! the smallest `Σ (q_t − p_t)²`, ties to the lowest point index (subtrees
//! whose bound equals the current best are still visited, so a tie on the
//! far side is found). Built once per point set in `O(n log n)`; a query
//! costs `O(log n)` on surface samples, against `O(n)` for the GEMM brute
//! force, which is what the deformation polish of
//! [`crate::zoomout`] repeats for every target vertex.

use crate::p2p::sqdist;
use rayon::prelude::*;

/// Points per leaf.
const LEAF: usize = 8;

#[derive(Debug, Clone, Copy)]
enum Node {
    /// `order[start..end]` are this leaf's points.
    Leaf { start: u32, end: u32 },
    /// Points of `left` have coordinate `axis` ≤ `value`, those of `right` ≥.
    Split {
        axis: u8,
        value: f64,
        left: u32,
        right: u32,
    },
}

/// A k-d tree over borrowed points (finite coordinates).
#[derive(Debug)]
pub(crate) struct KdTree3<'a> {
    points: &'a [[f64; 3]],
    order: Vec<u32>,
    nodes: Vec<Node>,
}

impl<'a> KdTree3<'a> {
    /// Builds the tree: split at the median of the widest coordinate.
    pub(crate) fn new(points: &'a [[f64; 3]]) -> Self {
        let mut tree = Self {
            points,
            order: (0..points.len() as u32).collect(),
            nodes: Vec::new(),
        };
        if !points.is_empty() {
            tree.build(0, points.len());
        }
        tree
    }

    fn build(&mut self, start: usize, end: usize) -> u32 {
        let id = self.nodes.len() as u32;
        if end - start <= LEAF {
            self.nodes.push(Node::Leaf {
                start: start as u32,
                end: end as u32,
            });
            return id;
        }
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for &i in &self.order[start..end] {
            let p = self.points[i as usize];
            for t in 0..3 {
                lo[t] = lo[t].min(p[t]);
                hi[t] = hi[t].max(p[t]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
            .unwrap_or(0);
        let mid = (start + end) / 2;
        let points = self.points;
        self.order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            points[a as usize][axis].total_cmp(&points[b as usize][axis])
        });
        let value = points[self.order[mid] as usize][axis];
        // Placeholder, overwritten once both children exist.
        self.nodes.push(Node::Leaf { start: 0, end: 0 });
        let left = self.build(start, mid);
        let right = self.build(mid, end);
        self.nodes[id as usize] = Node::Split {
            axis: axis as u8,
            value,
            left,
            right,
        };
        id
    }

    /// Index of the point nearest to `q` (ties to the lowest index); 0 for
    /// an empty set.
    pub(crate) fn nearest(&self, q: &[f64; 3]) -> u32 {
        let mut best = (f64::INFINITY, 0u32);
        if !self.nodes.is_empty() {
            self.visit(0, q, &mut best);
        }
        best.1
    }

    fn visit(&self, node: u32, q: &[f64; 3], best: &mut (f64, u32)) {
        match self.nodes[node as usize] {
            Node::Leaf { start, end } => {
                for &i in &self.order[start as usize..end as usize] {
                    let d = sqdist(q, &self.points[i as usize]);
                    if d < best.0 || (d == best.0 && i < best.1) {
                        *best = (d, i);
                    }
                }
            }
            Node::Split {
                axis,
                value,
                left,
                right,
            } => {
                let diff = q[axis as usize] - value;
                let (near, far) = if diff < 0.0 {
                    (left, right)
                } else {
                    (right, left)
                };
                self.visit(near, q, best);
                if diff * diff <= best.0 {
                    self.visit(far, q, best);
                }
            }
        }
    }

    /// [`KdTree3::nearest`] of every query, in parallel.
    pub(crate) fn nearest_all(&self, queries: &[[f64; 3]]) -> Vec<u32> {
        queries.par_iter().map(|q| self.nearest(q)).collect()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::p2p::{Rows, nn_exact};

    fn brute(points: &[[f64; 3]], queries: &[[f64; 3]]) -> Vec<u32> {
        let flat = |x: &[[f64; 3]]| -> Vec<f64> { x.iter().flatten().copied().collect() };
        let (p, q) = (flat(points), flat(queries));
        let rows = |data, n| Rows {
            data,
            n,
            dim: 3,
            stride: 3,
        };
        nn_exact(rows(&p, points.len()), rows(&q, queries.len()))
    }

    #[test]
    fn agrees_with_the_brute_force_including_ties() {
        // Pseudo-random points on a sphere and a bump, plus an integer grid
        // (many exact ties, duplicated points) and queries on grid points.
        let mut rng = crate::fixtures::Lcg(7);
        let mut rnd = || rng.next() * 2.0 - 1.0;
        let mut points: Vec<[f64; 3]> = (0..3000)
            .map(|_| {
                let v = [rnd(), rnd(), rnd()];
                let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt().max(1e-9);
                [v[0] / r, v[1] / r, 0.3 * v[2] / r]
            })
            .collect();
        for x in 0..6 {
            for y in 0..6 {
                for z in 0..3 {
                    let p = [x as f64 * 0.25, y as f64 * 0.25, z as f64 * 0.25];
                    points.push(p);
                    if (x + y + z) % 4 == 0 {
                        points.push(p);
                    }
                }
            }
        }
        let mut queries: Vec<[f64; 3]> = (0..2000).map(|_| [rnd(), rnd(), rnd()]).collect();
        for x in 0..11 {
            for y in 0..11 {
                queries.push([x as f64 * 0.125, y as f64 * 0.125, 0.125]);
            }
        }
        let tree = KdTree3::new(&points);
        assert_eq!(tree.nearest_all(&queries), brute(&points, &queries));
        // A query exactly between two grid points goes to the lower index.
        let i = tree.nearest(&[0.125, 0.0, 0.0]) as usize;
        assert_eq!(points[i], [0.0, 0.0, 0.0]);
        assert!(KdTree3::new(&[]).nearest_all(&queries[..3]) == vec![0, 0, 0]);
    }
}
