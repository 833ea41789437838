//! Closest-point queries on a triangle soup: a bounding volume hierarchy of
//! axis-aligned boxes (median split on the longest axis, at most
//! four triangles per leaf), searched best-first.
//!
//! Used to project vertices back onto a reference surface (ACVD centroids,
//! relaxation) and to measure unsigned distances for the implicit remesher.

use crate::geom::{closest_point_on_triangle, norm2, sub, tri_normal2};

const LEAF_SIZE: usize = 4;

#[derive(Debug, Clone, Copy)]
struct Node {
    lo: [f64; 3],
    hi: [f64; 3],
    /// Leaf (`count > 0`): triangles `order[start..start + count]`;
    /// inner node (`count == 0`): children `left` and `right`.
    start: u32,
    count: u32,
    left: u32,
    right: u32,
}

/// A closest-point structure over the triangles of a reference surface.
#[derive(Debug, Clone)]
pub struct SurfaceProjector {
    tris: Vec<[[f64; 3]; 3]>,
    order: Vec<u32>,
    nodes: Vec<Node>,
}

/// Result of a closest-point query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    /// The closest point on the surface.
    pub point: [f64; 3],
    /// Index of the triangle it lies on (an index into the face list given).
    pub face: usize,
    /// Squared distance from the query point.
    pub dist2: f64,
}

fn tri_box(t: &[[f64; 3]; 3]) -> ([f64; 3], [f64; 3]) {
    let mut lo = t[0];
    let mut hi = t[0];
    for p in &t[1..] {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn box_dist2(p: [f64; 3], lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let mut d = 0.0;
    for k in 0..3 {
        let e = if p[k] < lo[k] {
            lo[k] - p[k]
        } else if p[k] > hi[k] {
            p[k] - hi[k]
        } else {
            0.0
        };
        d += e * e;
    }
    d
}

impl SurfaceProjector {
    /// Builds the hierarchy over `faces` of `vertices` (indices must be in range).
    pub fn new(vertices: &[[f64; 3]], faces: &[[u32; 3]]) -> Self {
        let tris: Vec<[[f64; 3]; 3]> = faces
            .iter()
            .map(|f| {
                [
                    vertices[f[0] as usize],
                    vertices[f[1] as usize],
                    vertices[f[2] as usize],
                ]
            })
            .collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let cent: Vec<[f64; 3]> = tris
            .iter()
            .map(|t| {
                [
                    (t[0][0] + t[1][0] + t[2][0]) / 3.0,
                    (t[0][1] + t[1][1] + t[2][1]) / 3.0,
                    (t[0][2] + t[1][2] + t[2][2]) / 3.0,
                ]
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF_SIZE + 2);
        if !tris.is_empty() {
            Self::build(&tris, &cent, &mut order, 0, tris.len(), &mut nodes);
        }
        Self { tris, order, nodes }
    }

    fn build(
        tris: &[[[f64; 3]; 3]],
        cent: &[[f64; 3]],
        order: &mut [u32],
        start: usize,
        end: usize,
        nodes: &mut Vec<Node>,
    ) -> u32 {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut clo = [f64::INFINITY; 3];
        let mut chi = [f64::NEG_INFINITY; 3];
        for &t in &order[start..end] {
            let (a, b) = tri_box(&tris[t as usize]);
            let c = cent[t as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(b[k]);
                clo[k] = clo[k].min(c[k]);
                chi[k] = chi[k].max(c[k]);
            }
        }
        let id = nodes.len() as u32;
        nodes.push(Node {
            lo,
            hi,
            start: start as u32,
            count: (end - start) as u32,
            left: 0,
            right: 0,
        });
        if end - start <= LEAF_SIZE {
            return id;
        }
        let mut axis = 0;
        for k in 1..3 {
            if chi[k] - clo[k] > chi[axis] - clo[axis] {
                axis = k;
            }
        }
        let mid = (start + end) / 2;
        order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
            cent[a as usize][axis].total_cmp(&cent[b as usize][axis])
        });
        let l = Self::build(tris, cent, order, start, mid, nodes);
        let r = Self::build(tris, cent, order, mid, end, nodes);
        let n = &mut nodes[id as usize];
        n.count = 0;
        n.left = l;
        n.right = r;
        id
    }

    /// Un-normalised normal `(p1 − p0) × (p2 − p0)` of triangle `face`
    /// (zero for an index out of range).
    pub fn face_normal(&self, face: usize) -> [f64; 3] {
        self.tris.get(face).map_or([0.0; 3], |&t| tri_normal2(t))
    }

    /// Number of triangles.
    pub fn n_triangles(&self) -> usize {
        self.tris.len()
    }

    /// Closest point of the surface to `p`; `None` only when there are no triangles.
    pub fn closest(&self, p: [f64; 3]) -> Option<Closest> {
        self.closest_within(p, f64::INFINITY)
    }

    /// Closest point of the surface to `p`, using triangle `hint` (e.g. the
    /// answer for a nearby point) to bound the search.
    pub fn closest_with_hint(&self, p: [f64; 3], hint: Option<usize>) -> Option<Closest> {
        match hint.and_then(|h| self.tris.get(h)) {
            Some(t) => {
                let q = closest_point_on_triangle(p, t[0], t[1], t[2]);
                let d = norm2(sub(q, p));
                self.closest_within(p, d).or_else(|| self.closest(p))
            }
            None => self.closest(p),
        }
    }

    /// Closest point within squared distance `max_dist2` (inclusive), if any.
    pub fn closest_within(&self, p: [f64; 3], max_dist2: f64) -> Option<Closest> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best: Option<Closest> = None;
        let mut best_d = max_dist2;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        stack.push((0, box_dist2(p, self.nodes[0].lo, self.nodes[0].hi)));
        while let Some((ni, d)) = stack.pop() {
            if d > best_d {
                continue;
            }
            let n = self.nodes[ni as usize];
            if n.count > 0 {
                for &t in &self.order[n.start as usize..(n.start + n.count) as usize] {
                    let tri = &self.tris[t as usize];
                    let (lo, hi) = tri_box(tri);
                    if box_dist2(p, lo, hi) > best_d {
                        continue;
                    }
                    let q = closest_point_on_triangle(p, tri[0], tri[1], tri[2]);
                    let dq = norm2(sub(q, p));
                    if dq <= best_d {
                        best_d = dq;
                        best = Some(Closest {
                            point: q,
                            face: t as usize,
                            dist2: dq,
                        });
                    }
                }
            } else {
                let (l, r) = (self.nodes[n.left as usize], self.nodes[n.right as usize]);
                let dl = box_dist2(p, l.lo, l.hi);
                let dr = box_dist2(p, r.lo, r.hi);
                // Push the farther first so that the nearer is visited first.
                if dl < dr {
                    if dr <= best_d {
                        stack.push((n.right, dr));
                    }
                    if dl <= best_d {
                        stack.push((n.left, dl));
                    }
                } else {
                    if dl <= best_d {
                        stack.push((n.left, dl));
                    }
                    if dr <= best_d {
                        stack.push((n.right, dr));
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        let m = dynmesh_mesh::shapes::icosphere(2, 1.0);
        let proj = SurfaceProjector::new(m.vertices(), m.faces());
        let mut s = 1u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64) / ((1u64 << 53) as f64) * 4.0 - 2.0
        };
        for _ in 0..200 {
            let p = [rnd(), rnd(), rnd()];
            let c = proj.closest(p).expect("non-empty");
            let mut best = f64::INFINITY;
            for f in m.faces() {
                let t = [
                    m.vertices()[f[0] as usize],
                    m.vertices()[f[1] as usize],
                    m.vertices()[f[2] as usize],
                ];
                best = best.min(norm2(sub(
                    closest_point_on_triangle(p, t[0], t[1], t[2]),
                    p,
                )));
            }
            assert!((c.dist2 - best).abs() < 1e-12, "{} vs {}", c.dist2, best);
        }
    }
}
