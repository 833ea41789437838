//! Fixtures with known correspondences, shared by the unit tests and the
//! accuracy bench (`core/engine/benches/fmap_accuracy.rs`; feature
//! `fixtures`): camel frames, smooth deformations, permutations, an exactly
//! mirror-symmetric surface, a gallop-like articulation. They panic on failure (test code).
#![allow(clippy::unwrap_used, dead_code)]

use dynmesh_mesh::TriMesh;
use std::path::PathBuf;

/// Camel frame `model_{frame}.obj` of scene 1 (read-only).
pub fn camel(frame: usize) -> TriMesh {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!(
        "../../examples/Mesh_models/scene1/model_{frame}.obj"
    ));
    dynmesh_meshio::read_mesh(&p).unwrap()
}

/// A deterministic pseudo-random generator (LCG), values in `[0, 1)`.
pub struct Lcg(pub u64);
impl Lcg {
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
}

/// A random permutation `perm` of `0..n` (Fisher–Yates).
pub fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = Lcg(seed);
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (rng.next() * (i + 1) as f64) as usize;
        p.swap(i, j.min(i));
    }
    p
}

/// The mesh whose vertex `j` is vertex `perm[j]` of `mesh` (faces
/// relabelled, face order reversed too).
pub fn permuted(mesh: &TriMesh, perm: &[usize]) -> TriMesh {
    let mut inv = vec![0u32; perm.len()];
    for (j, &i) in perm.iter().enumerate() {
        inv[i] = j as u32;
    }
    let v: Vec<[f64; 3]> = perm.iter().map(|&i| mesh.vertices()[i]).collect();
    let f: Vec<[u32; 3]> = mesh
        .faces()
        .iter()
        .rev()
        .map(|t| [inv[t[0] as usize], inv[t[1] as usize], inv[t[2] as usize]])
        .collect();
    TriMesh::new(v, f).unwrap()
}

/// Bounding-box diagonal.
pub fn diagonal(mesh: &TriMesh) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in mesh.vertices() {
        for t in 0..3 {
            lo[t] = lo[t].min(p[t]);
            hi[t] = hi[t].max(p[t]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt()
}

/// A smooth non-rigid deformation `x ↦ x + amp·L·sin(...)`, `L` the diagonal.
pub fn deformed(mesh: &TriMesh, amp: f64) -> TriMesh {
    deformed_with_scale(mesh, amp, diagonal(mesh))
}

/// [`deformed`] with the length `l` given, so that another triangulation of
/// the same surface gets the same displacement field.
pub fn deformed_with_scale(mesh: &TriMesh, amp: f64, l: f64) -> TriMesh {
    let v: Vec<[f64; 3]> = mesh
        .vertices()
        .iter()
        .map(|p| {
            let (x, y, z) = (p[0] / l, p[1] / l, p[2] / l);
            [
                p[0] + amp * l * (3.0 * y + 1.0).sin(),
                p[1] + amp * l * (2.0 * z - 0.5).sin(),
                p[2] + amp * l * (2.5 * x + 0.3).sin(),
            ]
        })
        .collect();
    mesh.with_vertices(v).unwrap()
}

/// A non-rigid deformation that keeps the `x ↦ −x` mirror symmetry of
/// [`mirror_symmetric_surface`].
pub fn symmetric_deformation(mesh: &TriMesh) -> TriMesh {
    let v: Vec<[f64; 3]> = mesh
        .vertices()
        .iter()
        .map(|p| {
            [
                p[0] * (1.0 + 0.1 * p[1]),
                p[1] + 0.08 * (1.5 * p[2]).sin(),
                p[2] + 0.05 * p[0] * p[0],
            ]
        })
        .collect();
    mesh.with_vertices(v).unwrap()
}

/// Mean Euclidean error of `p2p_21` against the truth `truth[j]` (both
/// index vertices of `mesh1`), relative to `√area(mesh1)`.
pub fn mean_error(mesh1: &TriMesh, p2p_21: &[u32], truth: &[usize]) -> f64 {
    let v = mesh1.vertices();
    let s: f64 = p2p_21
        .iter()
        .zip(truth)
        .map(|(&i, &t)| {
            let (a, b) = (v[i as usize], v[t]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        })
        .sum();
    s / p2p_21.len() as f64 / dynmesh_mesh::operators::area(mesh1).sqrt()
}

/// An exactly mirror-symmetric (under `x ↦ −x`) closed surface with no
/// other symmetry: a deformed icosphere, and its mirror permutation.
pub fn mirror_symmetric_surface(subdivisions: u32) -> (TriMesh, Vec<usize>) {
    let s = dynmesh_mesh::shapes::icosphere(subdivisions, 1.0);
    let v: Vec<[f64; 3]> = s
        .vertices()
        .iter()
        .map(|p| {
            let (x, y, z) = (p[0], p[1], p[2]);
            [
                x * (1.0 + 0.25 * z),
                1.7 * y + 0.35 * z * z + 0.2 * x * x,
                0.8 * z + 0.3 * y * y,
            ]
        })
        .collect();
    let mesh = s.with_vertices(v).unwrap();
    let pts = mesh.vertices();
    let sigma: Vec<usize> = pts
        .iter()
        .map(|p| {
            let m = [-p[0], p[1], p[2]];
            let mut best = (f64::INFINITY, 0);
            for (i, q) in pts.iter().enumerate() {
                let d = (q[0] - m[0]).powi(2) + (q[1] - m[1]).powi(2) + (q[2] - m[2]).powi(2);
                if d < best.0 {
                    best = (d, i);
                }
            }
            assert!(best.0 < 1e-20, "mesh not mirror symmetric");
            best.1
        })
        .collect();
    (mesh, sigma)
}

/// A gallop-like articulated motion of a camel frame (`y` up). The legs
/// are the four largest connected pieces of the surface below 40 % of the
/// height, paired along `z` (hind pair, fore pair); each pair turns
/// rigidly about an axis `x` at the top of its legs (40 % of the height,
/// the pair's mean `z`), the hind pair by `+angle`, the fore pair by
/// `−angle`. Above, a vertex follows the pair nearest along the surface
/// (shortest paths on the edges below 55 % of the height) with a weight
/// that is 1 at the legs and falls smoothly to 0 at 55 % of the height,
/// at 0.2 of the height from the legs and where the vertex is as far from
/// the other pair as from its own. The surface stays continuous: rigid on
/// the legs and on the body, bent and stretched in a joint at the top of
/// each leg (on camel frame 0 at `angle` 0.8, about 9 % of the edges
/// change length by more than 10 %, none by more than a factor 5).
pub fn articulated(mesh: &TriMesh, angle: f64) -> TriMesh {
    let v = mesh.vertices();
    let n = v.len();
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[1]), b.max(p[1]))
        });
    let h = hi - lo;
    let (y_hip, y_leg) = (lo + 0.55 * h, lo + 0.40 * h);
    // Connected pieces of the vertices below y_leg (union-find on edges).
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let edges: Vec<(usize, usize)> = mesh
        .faces()
        .iter()
        .flat_map(|f| (0..3).map(move |c| (f[c] as usize, f[(c + 1) % 3] as usize)))
        .collect();
    for &(a, b) in &edges {
        if v[a][1] < y_leg && v[b][1] < y_leg {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let mut pieces: std::collections::BTreeMap<usize, (usize, f64)> = Default::default();
    for (i, p) in v.iter().enumerate() {
        if p[1] < y_leg {
            let r = find(&mut parent, i);
            let e = pieces.entry(r).or_insert((0, 0.0));
            e.0 += 1;
            e.1 += p[2];
        }
    }
    // The four largest pieces, sorted along z, in pairs: (roots, hip z).
    let mut pieces_z: Vec<(usize, f64)> = pieces
        .iter()
        .map(|(&r, &(c, z))| (r, z / c as f64))
        .collect();
    pieces_z.sort_by_key(|(r, _)| std::cmp::Reverse(pieces[r].0));
    pieces_z.truncate(4);
    pieces_z.sort_by(|a, b| a.1.total_cmp(&b.1));
    let legs: Vec<(Vec<usize>, f64)> = pieces_z
        .chunks(2)
        .map(|pair| {
            let count: usize = pair.iter().map(|(r, _)| pieces[r].0).sum();
            let z: f64 = pair.iter().map(|(r, _)| pieces[r].1).sum();
            (pair.iter().map(|(r, _)| *r).collect(), z / count as f64)
        })
        .collect();
    // Distance along the edges below the hips from each leg.
    let mut adj: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for &(a, b) in &edges {
        if v[a][1] < y_hip && v[b][1] < y_hip {
            let d = (0..3)
                .map(|t| (v[a][t] - v[b][t]).powi(2))
                .sum::<f64>()
                .sqrt();
            adj[a].push((b, d));
            adj[b].push((a, d));
        }
    }
    let dist: Vec<Vec<f64>> = legs
        .iter()
        .map(|(roots, _)| {
            let mut d = vec![f64::INFINITY; n];
            let mut heap = std::collections::BinaryHeap::new();
            for i in 0..n {
                if v[i][1] < y_leg && roots.contains(&find(&mut parent, i)) {
                    d[i] = 0.0;
                    heap.push((std::cmp::Reverse(Dist(0.0)), i));
                }
            }
            while let Some((std::cmp::Reverse(Dist(di)), i)) = heap.pop() {
                if di > d[i] {
                    continue;
                }
                for &(j, l) in &adj[i] {
                    if di + l < d[j] {
                        d[j] = di + l;
                        heap.push((std::cmp::Reverse(Dist(d[j])), j));
                    }
                }
            }
            d
        })
        .collect();
    let smooth = |t: f64| {
        let t = t.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let out: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let p = v[i];
            let wy = smooth((y_hip - p[1]) / (y_hip - y_leg));
            // The nearest pair and the distance to the other one.
            let mut order: Vec<usize> = (0..legs.len()).collect();
            order.sort_by(|&a, &b| dist[a][i].total_cmp(&dist[b][i]));
            let Some(&l) = order.first() else { return p };
            let own = dist[l][i];
            if wy == 0.0 || !own.is_finite() {
                return p;
            }
            let other = order.get(1).map_or(f64::INFINITY, |&m| dist[m][i]);
            let r = if other.is_finite() {
                own / (own + other)
            } else {
                0.0
            };
            let w = wy * smooth(1.0 - 2.0 * r) * smooth(1.0 - own / (0.2 * h));
            let sign = if l % 2 == 0 { 1.0 } else { -1.0 };
            let th = sign * angle * w;
            let (c, s) = (th.cos(), th.sin());
            let hip_z = legs[l].1;
            let (dy, dz) = (p[1] - y_leg, p[2] - hip_z);
            [p[0], y_leg + c * dy - s * dz, hip_z + s * dy + c * dz]
        })
        .collect();
    mesh.with_vertices(out).unwrap()
}

/// A distance ordered by `total_cmp` (for the shortest-path heap).
#[derive(PartialEq, Clone, Copy)]
struct Dist(f64);
impl Eq for Dist {}
impl PartialOrd for Dist {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Dist {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distance(p: [f64; 3], q: [f64; 3]) -> f64 {
        ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
    }

    #[test]
    fn the_articulation_swings_the_legs_and_keeps_the_rest_rigid_and_whole() {
        let m = camel(0);
        let a = articulated(&m, 0.8);
        let (v, w) = (m.vertices(), a.vertices());
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p[1]), b.max(p[1]))
            });
        let h = hi - lo;
        // Above 55 % of the height nothing moves; the hooves (lowest 5 %)
        // move by more than a quarter of the height.
        for i in 0..v.len() {
            let moved = distance(v[i], w[i]);
            if v[i][1] > lo + 0.55 * h {
                assert_eq!(moved, 0.0, "vertex {i} above the hips moved");
            }
            if v[i][1] < lo + 0.05 * h {
                assert!(moved > 0.25 * h, "hoof vertex {i} moved by {moved}");
            }
        }
        // Edges with both ends on a leg (below 40 %) or on the body (above
        // 55 %) keep their lengths; the joints stretch, but no edge tears.
        let (mut changed, mut edges, mut worst) = (0, 0, 1.0f64);
        for f in m.faces() {
            for c in 0..3 {
                let (i, j) = (f[c] as usize, f[(c + 1) % 3] as usize);
                let (l0, l1) = (distance(v[i], v[j]), distance(w[i], w[j]));
                let leg = |y: f64| y < lo + 0.40 * h;
                let body = |y: f64| y > lo + 0.55 * h;
                if (leg(v[i][1]) && leg(v[j][1])) || (body(v[i][1]) && body(v[j][1])) {
                    assert!((l1 - l0).abs() <= 1e-9 * l0, "edge {i}-{j}: {l0} → {l1}");
                }
                let ratio = (l1 / l0).max(l0 / l1);
                worst = worst.max(ratio);
                changed += usize::from(ratio > 1.1);
                edges += 1;
            }
        }
        let share = changed as f64 / edges as f64;
        assert!(
            share < 0.1 && worst < 5.0,
            "{share} of the edges changed by 10 %, worst {worst}"
        );
    }
}
