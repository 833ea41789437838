//! Convex hull of a 3-D point set (quickhull with conflict lists), used for
//! the `convexity` metric.
//!
//! Robustness: a point counts as outside a face only when its distance to the
//! face's plane exceeds a tolerance `τ = 1e-10 · L`, with `L` the largest
//! extent of the bounding box; points within `τ` of the hull are treated as on
//! it (so coplanar, collinear and duplicate points are harmless). Inputs whose
//! points are all within `τ` of one plane (coplanar, collinear, coincident, or
//! fewer than four points) have no 3-D hull: volume 0 and no faces. Every
//! point is added at most once and a point whose horizon is not a simple loop
//! (only possible through rounding) is dropped, so the algorithm always
//! terminates; it never panics.

use crate::vec3::{cross, dot, norm, scale, sub};

/// Relative tolerance of the hull (multiplied by the largest bounding-box extent).
pub const HULL_EPS: f64 = 1e-10;

/// A convex hull: triangles over the indices of the input points,
/// counter-clockwise seen from outside, and the enclosed volume.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvexHull {
    /// Hull triangles, indices into the input point slice; empty when the
    /// input is degenerate.
    pub faces: Vec<[u32; 3]>,
    /// Enclosed volume (`u³`, ≥ 0; 0 for degenerate input).
    pub volume: f64,
}

struct Face {
    v: [u32; 3],
    n: [f64; 3],
    d: f64,
    nb: [u32; 3],
    outside: Vec<u32>,
    alive: bool,
}

const NONE: u32 = u32::MAX;

fn plane(p: &[[f64; 3]], v: [u32; 3]) -> ([f64; 3], f64) {
    let (a, b, c) = (p[v[0] as usize], p[v[1] as usize], p[v[2] as usize]);
    let n = cross(sub(b, a), sub(c, a));
    let l = norm(n);
    if l == 0.0 || !l.is_finite() {
        return ([0.0; 3], 0.0);
    }
    let n = scale(n, 1.0 / l);
    let centroid = [(a[0] + b[0] + c[0]) / 3.0, (a[1] + b[1] + c[1]) / 3.0, (a[2] + b[2] + c[2]) / 3.0];
    (n, dot(n, centroid))
}

#[inline]
fn dist(f: &Face, q: [f64; 3]) -> f64 {
    dot(f.n, q) - f.d
}

/// Volume of the convex hull of `points` (`u³`, 0 for degenerate input, see
/// the module doc). Non-finite points are ignored.
pub fn convex_hull_volume(points: &[[f64; 3]]) -> f64 {
    convex_hull(points).volume
}

/// Convex hull of `points`: triangles over the input indices and volume.
/// Non-finite points are ignored. Points within the tolerance of the hull's
/// surface may or may not appear as hull vertices.
pub fn convex_hull(points: &[[f64; 3]]) -> ConvexHull {
    let empty = ConvexHull { faces: Vec::new(), volume: 0.0 };
    let n = points.len();
    if n < 4 || n >= u32::MAX as usize {
        return empty;
    }
    // Shift to the bounding-box centre for precision.
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut n_finite = 0;
    for p in points {
        if p.iter().all(|x| x.is_finite()) {
            n_finite += 1;
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    if n_finite < 4 {
        return empty;
    }
    let center = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(hi[2] - lo[2]);
    let tol = HULL_EPS * extent;
    if extent.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !tol.is_finite() {
        return empty;
    }
    let finite: Vec<bool> = points.iter().map(|p| p.iter().all(|x| x.is_finite())).collect();
    let p: Vec<[f64; 3]> =
        points.iter().zip(&finite).map(|(q, &ok)| if ok { sub(*q, center) } else { [0.0; 3] }).collect();

    // Initial simplex: the farthest pair among the axis extremes, then the
    // farthest point from their line, then from their plane.
    let mut ext = [0usize; 6];
    for (i, q) in p.iter().enumerate() {
        if !finite[i] {
            continue;
        }
        for k in 0..3 {
            if q[k] < p[ext[2 * k]][k] || !finite[ext[2 * k]] {
                ext[2 * k] = i;
            }
            if q[k] > p[ext[2 * k + 1]][k] || !finite[ext[2 * k + 1]] {
                ext[2 * k + 1] = i;
            }
        }
    }
    let (mut i0, mut i1, mut best) = (ext[0], ext[1], -1.0);
    for a in 0..6 {
        for b in a + 1..6 {
            let d = norm(sub(p[ext[a]], p[ext[b]]));
            if d > best {
                (i0, i1, best) = (ext[a], ext[b], d);
            }
        }
    }
    if best <= tol {
        return empty;
    }
    let dir = scale(sub(p[i1], p[i0]), 1.0 / best);
    let (mut i2, mut best) = (0usize, -1.0);
    for (i, q) in p.iter().enumerate() {
        if finite[i] {
            let d = norm(cross(sub(*q, p[i0]), dir));
            if d > best {
                (i2, best) = (i, d);
            }
        }
    }
    if best <= tol {
        return empty;
    }
    let pn = cross(sub(p[i1], p[i0]), sub(p[i2], p[i0]));
    let pn = scale(pn, 1.0 / norm(pn));
    let (mut i3, mut best, mut signed) = (0usize, -1.0, 0.0);
    for (i, q) in p.iter().enumerate() {
        if finite[i] {
            let d = dot(sub(*q, p[i0]), pn);
            if d.abs() > best {
                (i3, best, signed) = (i, d.abs(), d);
            }
        }
    }
    if best <= tol {
        return empty;
    }
    // Orient the base so that i3 lies below it.
    let (i1, i2) = if signed > 0.0 { (i2, i1) } else { (i1, i2) };
    let s = [i0 as u32, i1 as u32, i2 as u32, i3 as u32];
    let tet = [[s[0], s[1], s[2]], [s[0], s[3], s[1]], [s[1], s[3], s[2]], [s[2], s[3], s[0]]];
    let mut faces: Vec<Face> = Vec::with_capacity(64);
    for v in tet {
        let (nrm, d) = plane(&p, v);
        faces.push(Face { v, n: nrm, d, nb: [NONE; 3], outside: Vec::new(), alive: true });
    }
    for a in 0..4 {
        for k in 0..3 {
            let (x, y) = (faces[a].v[k], faces[a].v[(k + 1) % 3]);
            for b in 0..4 {
                if b != a && (0..3).any(|j| faces[b].v[j] == y && faces[b].v[(j + 1) % 3] == x) {
                    faces[a].nb[k] = b as u32;
                }
            }
        }
    }
    for (i, q) in p.iter().enumerate() {
        if !finite[i] || s.contains(&(i as u32)) {
            continue;
        }
        for f in faces.iter_mut() {
            if dist(f, *q) > tol {
                f.outside.push(i as u32);
                break;
            }
        }
    }

    let mut stack: Vec<u32> = (0..4).collect();
    let mut mark: Vec<u32> = vec![0; 4];
    let mut generation = 0u32;
    let mut start_of = vec![NONE; n];
    let mut end_of = vec![NONE; n];
    let mut visible: Vec<u32> = Vec::new();
    let mut dfs: Vec<u32> = Vec::new();
    let mut horizon: Vec<(u32, u32, u32)> = Vec::new();
    let mut orphans: Vec<u32> = Vec::new();
    let max_iter = 4 * n + 16;
    let mut iter = 0;
    while let Some(fi) = stack.pop() {
        let fi = fi as usize;
        if !faces[fi].alive || faces[fi].outside.is_empty() {
            continue;
        }
        // Each processed point is either added or dropped: at most 2n rounds.
        iter += 1;
        if iter > max_iter {
            break;
        }
        // Farthest outside point.
        let (mut best_k, mut best_d) = (0usize, f64::NEG_INFINITY);
        for (k, &q) in faces[fi].outside.iter().enumerate() {
            let d = dist(&faces[fi], p[q as usize]);
            if d > best_d {
                (best_k, best_d) = (k, d);
            }
        }
        let eye = faces[fi].outside[best_k];
        let e = p[eye as usize];

        // Visible region and its horizon.
        generation = generation.wrapping_add(1).max(1);
        if mark.len() < faces.len() {
            mark.resize(faces.len(), 0);
        }
        visible.clear();
        horizon.clear();
        dfs.clear();
        dfs.push(fi as u32);
        mark[fi] = generation;
        while let Some(g) = dfs.pop() {
            visible.push(g);
            for k in 0..3 {
                let h = faces[g as usize].nb[k];
                if h == NONE {
                    continue;
                }
                let hu = h as usize;
                if mark[hu] == generation {
                    // Already known visible; horizon edges come from non-visible ones.
                    continue;
                }
                if dist(&faces[hu], e) > tol {
                    mark[hu] = generation;
                    dfs.push(h);
                } else {
                    let fv = faces[g as usize].v;
                    horizon.push((fv[k], fv[(k + 1) % 3], h));
                }
            }
        }
        // A non-visible face can be reached twice; it is still a horizon face
        // (one entry per edge). Check that the horizon is a simple loop.
        let mut ok = horizon.len() >= 3;
        for &(a, b, _) in &horizon {
            if start_of[a as usize] != NONE || end_of[b as usize] != NONE {
                ok = false;
            }
            start_of[a as usize] = 0;
            end_of[b as usize] = 0;
        }
        if ok {
            for &(a, b, _) in &horizon {
                if start_of[b as usize] == NONE || end_of[a as usize] == NONE {
                    ok = false;
                }
            }
        }
        if !ok {
            for &(a, b, _) in &horizon {
                start_of[a as usize] = NONE;
                end_of[b as usize] = NONE;
            }
            // Rounding trouble: drop this point and carry on.
            faces[fi].outside.swap_remove(best_k);
            stack.push(fi as u32);
            continue;
        }
        let first_new = faces.len();
        for (t, &(a, b, _)) in horizon.iter().enumerate() {
            start_of[a as usize] = (first_new + t) as u32;
            end_of[b as usize] = (first_new + t) as u32;
        }
        for &(a, b, g) in &horizon {
            let v = [a, b, eye];
            let (nrm, d) = plane(&p, v);
            let id = faces.len() as u32;
            let nb = [g, start_of[b as usize], end_of[a as usize]];
            let gf = &mut faces[g as usize];
            for j in 0..3 {
                if gf.v[j] == b && gf.v[(j + 1) % 3] == a {
                    gf.nb[j] = id;
                }
            }
            faces.push(Face { v, n: nrm, d, nb, outside: Vec::new(), alive: true });
        }
        for &(a, b, _) in &horizon {
            start_of[a as usize] = NONE;
            end_of[b as usize] = NONE;
        }
        orphans.clear();
        for &g in &visible {
            let gf = &mut faces[g as usize];
            gf.alive = false;
            orphans.append(&mut gf.outside);
        }
        for &q in &orphans {
            if q == eye {
                continue;
            }
            let qp = p[q as usize];
            for f in faces[first_new..].iter_mut() {
                if dist(f, qp) > tol {
                    f.outside.push(q);
                    break;
                }
            }
        }
        for id in first_new..faces.len() {
            stack.push(id as u32);
        }
    }

    let o = {
        let mut c = [0.0; 3];
        for &i in &s {
            for k in 0..3 {
                c[k] += p[i as usize][k] / 4.0;
            }
        }
        c
    };
    let mut volume = 0.0;
    let mut out = Vec::new();
    for f in faces.iter().filter(|f| f.alive) {
        let [a, b, c] = f.v;
        volume += dot(sub(p[a as usize], o), cross(sub(p[b as usize], o), sub(p[c as usize], o))) / 6.0;
        out.push(f.v);
    }
    ConvexHull { faces: out, volume: volume.max(0.0) }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::operators::signed_volume;
    use crate::shapes;
    use crate::topology::Topology;
    use crate::trimesh::TriMesh;
    use std::f64::consts::PI;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
    }

    fn check_hull(pts: &[[f64; 3]]) -> ConvexHull {
        let h = convex_hull(pts);
        assert!(!h.faces.is_empty());
        // Closed manifold over the input points, outward, consistent volume.
        let m = TriMesh::new(pts.to_vec(), h.faces.clone()).unwrap();
        let t = Topology::new(&m);
        assert!(t.is_watertight(), "hull is not watertight");
        assert_eq!(t.genus(), 0.0);
        assert!((signed_volume(&m) - h.volume).abs() < 1e-9 * h.volume.max(1.0));
        // Every point is inside every face plane (within tolerance).
        let scale = 1e-8;
        for f in &h.faces {
            let (a, b, c) = (pts[f[0] as usize], pts[f[1] as usize], pts[f[2] as usize]);
            let nrm = cross(sub(b, a), sub(c, a));
            let l = norm(nrm);
            for (qi, q) in pts.iter().enumerate() {
                let d = dot(sub(*q, a), nrm) / l;
                assert!(d <= scale, "point {qi} outside the hull by {d:e}");
            }
        }
        h
    }

    #[test]
    fn cube_corners_and_interior() {
        let mut pts: Vec<[f64; 3]> = shapes::unit_cube().vertices().to_vec();
        let mut s = 3u64;
        for _ in 0..200 {
            pts.push([lcg(&mut s), lcg(&mut s), lcg(&mut s)]);
        }
        let h = check_hull(&pts);
        assert!((h.volume - 1.0).abs() < 1e-12);
        assert_eq!(h.faces.len(), 12);
    }

    #[test]
    fn cube_surface_grid_with_duplicates() {
        // Many coplanar and duplicate points: a 5×5 grid on each cube face.
        let mut pts = Vec::new();
        for axis in 0..3 {
            for side in [0.0, 1.0] {
                for i in 0..5 {
                    for j in 0..5 {
                        let mut q = [0.0; 3];
                        q[axis] = side;
                        q[(axis + 1) % 3] = i as f64 / 4.0;
                        q[(axis + 2) % 3] = j as f64 / 4.0;
                        pts.push(q);
                    }
                }
            }
        }
        let h = check_hull(&pts);
        assert!((h.volume - 1.0).abs() < 1e-12, "{}", h.volume);
        let mesh = shapes::translate(&shapes::unit_cube(), [2.0, -1.0, 0.5]);
        assert!((convex_hull_volume(mesh.vertices()) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sphere_points() {
        let mut s = 11u64;
        let mut pts = Vec::new();
        for _ in 0..5000 {
            let z = 2.0 * lcg(&mut s) - 1.0;
            let t = 2.0 * PI * lcg(&mut s);
            let r = (1.0 - z * z).sqrt();
            pts.push([2.0 * r * t.cos(), 2.0 * r * t.sin(), 2.0 * z]);
        }
        let v = check_hull(&pts).volume;
        let exact = 4.0 / 3.0 * PI * 8.0;
        assert!(v < exact && (v - exact).abs() / exact < 0.01, "{v} vs {exact}");
        let ico = shapes::icosphere(4, 1.0);
        let v = convex_hull_volume(ico.vertices());
        assert!((v - signed_volume(&ico)).abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs() {
        assert_eq!(convex_hull_volume(&[]), 0.0);
        assert_eq!(convex_hull_volume(&[[0.0; 3]; 3]), 0.0);
        assert_eq!(convex_hull_volume(&[[1.0, 2.0, 3.0]; 50]), 0.0);
        let mut s = 5u64;
        let coplanar: Vec<[f64; 3]> = (0..100).map(|_| [lcg(&mut s), lcg(&mut s), 0.25]).collect();
        assert_eq!(convex_hull_volume(&coplanar), 0.0);
        let tilted: Vec<[f64; 3]> = (0..100)
            .map(|_| {
                let (a, b) = (lcg(&mut s), lcg(&mut s));
                [a, b, 0.3 * a - 0.7 * b + 2.0]
            })
            .collect();
        assert_eq!(convex_hull_volume(&tilted), 0.0);
        let collinear: Vec<[f64; 3]> = (0..30).map(|i| [i as f64, 2.0 * i as f64, -(i as f64)]).collect();
        assert_eq!(convex_hull_volume(&collinear), 0.0);
        let with_nan = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [f64::NAN, 0.0, 0.0]];
        assert!((convex_hull_volume(&with_nan) - 1.0 / 6.0).abs() < 1e-15);
    }

    #[test]
    fn random_small_sets_against_brute_force() {
        let mut s = 99u64;
        for trial in 0..40 {
            let n = 5 + trial % 12;
            let pts: Vec<[f64; 3]> = (0..n).map(|_| [lcg(&mut s), lcg(&mut s) * 2.0, lcg(&mut s) - 3.0]).collect();
            let h = check_hull(&pts);
            // The hull contains every tetrahedron of the points.
            let mut max_tet: f64 = 0.0;
            for a in 0..n {
                for b in a + 1..n {
                    for c in b + 1..n {
                        for d in c + 1..n {
                            let v = dot(sub(pts[b], pts[a]), cross(sub(pts[c], pts[a]), sub(pts[d], pts[a]))).abs() / 6.0;
                            max_tet = max_tet.max(v);
                        }
                    }
                }
            }
            assert!(h.volume >= max_tet - 1e-12);
            // Brute-force hull volume: faces (a,b,c) with every point on one side.
            let mut brute = 0.0;
            let o = pts[0];
            for a in 0..n {
                for b in 0..n {
                    for c in 0..n {
                        if a == b || b == c || a == c {
                            continue;
                        }
                        let nrm = cross(sub(pts[b], pts[a]), sub(pts[c], pts[a]));
                        if (0..n).all(|q| dot(sub(pts[q], pts[a]), nrm) <= 1e-12) && a < b.min(c) {
                            brute += dot(sub(pts[a], o), cross(sub(pts[b], o), sub(pts[c], o))) / 6.0;
                        }
                    }
                }
            }
            assert!((brute - h.volume).abs() < 1e-9, "trial {trial}: {brute} vs {}", h.volume);
        }
    }
}
