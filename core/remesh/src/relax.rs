//! Tangential relaxation of the triangle quality.
//!
//! Every iteration (until every face has quality `q_f ≥ min_quality` or the
//! iterations are exhausted):
//! 1. **edge flips**: an interior edge is flipped when that raises the
//!    smaller quality of its two triangles, the two triangles are nearly
//!    coplanar (dihedral angle below 30°; when one of them is a sliver,
//!    `q < 0.2`, whose normal is meaningless, the two new triangles must be
//!    within 30° of each other and of the other one), neither end would drop below
//!    three neighbours and the new edge does not exist yet (so the
//!    connectivity stays a valid manifold);
//! 2. **tangential smoothing**: every free vertex moves half-way towards the
//!    mean of its neighbours, the motion projected onto the tangent plane
//!    (area-weighted vertex normal) so that the shape does not shrink;
//! 3. **projection** of the moved vertices back onto the reference surface:
//!    the offset to the closest point is removed along the vertex normal
//!    (when the surface there faces the same way), so that the moves stay on
//!    the original surface without gathering vertices on sharp tips;
//! 4. moves that would turn a triangle against the surface (the mean normal
//!    of its corners) or shrink it below a tenth of its area are undone;
//!    triangles that are already folded may move, so that they unfold.
//!
//! Vertices on boundary or non-manifold edges never move. The vertex count
//! never changes; faces keep their orientation.

use std::collections::HashMap;

use dynmesh_mesh::TriMesh;

use crate::bvh::SurfaceProjector;
use crate::geom::{
    QualityStats, add, corners, dot, norm, norm2, scale, sub, tri_normal2, tri_quality,
};

/// Largest dihedral angle (between face normals) across which an edge may be flipped.
const MAX_FLIP_DIHEDRAL_COS: f64 = 0.866_025_403_784_438_6; // cos 30°
/// Below this quality a face counts as a sliver for the flip test.
const SLIVER_QUALITY: f64 = 0.2;
/// Fraction of the way to the neighbour mean moved per iteration.
const STEP: f64 = 0.5;

/// What [`relax_onto`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct RelaxReport {
    /// Iterations run (smoothing passes).
    pub iterations: usize,
    /// Edges flipped in total.
    pub flips: usize,
    /// Quality of the input.
    pub before: QualityStats,
    /// Quality of the result.
    pub after: QualityStats,
    /// Whether every face of the result reaches `min_quality`.
    pub target_met: bool,
    /// The `min_quality` asked for.
    pub min_quality: f64,
}

#[inline]
fn ekey(a: u32, b: u32) -> u64 {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    (u64::from(lo) << 32) | u64::from(hi)
}

/// Relaxes `mesh` onto itself: [`relax_onto`] with the input as the
/// reference surface. Returns the relaxed mesh only.
pub fn relax(mesh: &TriMesh, iterations: usize, min_quality: f64) -> TriMesh {
    let proj = SurfaceProjector::new(mesh.vertices(), mesh.faces());
    relax_onto(mesh, Some(&proj), iterations, min_quality).0
}

/// Tangential relaxation (see the module documentation) of `mesh`, projecting
/// onto `reference` when given. Stops as soon as the minimum face quality is
/// at least `min_quality`. Never fails: a mesh it cannot improve comes back
/// unchanged (with `target_met = false`).
pub fn relax_onto(
    mesh: &TriMesh,
    reference: Option<&SurfaceProjector>,
    iterations: usize,
    min_quality: f64,
) -> (TriMesh, RelaxReport) {
    let before = QualityStats::of(mesh);
    let mut v: Vec<[f64; 3]> = mesh.vertices().to_vec();
    let mut f: Vec<[u32; 3]> = mesh.faces().to_vec();
    let nv = v.len();

    // Edge → faces (only edges with exactly two faces are "interior").
    let mut edge_faces: HashMap<u64, Vec<u32>> = HashMap::with_capacity(3 * f.len() / 2);
    for (i, t) in f.iter().enumerate() {
        for k in 0..3 {
            if t[k] != t[(k + 1) % 3] {
                edge_faces
                    .entry(ekey(t[k], t[(k + 1) % 3]))
                    .or_default()
                    .push(i as u32);
            }
        }
    }
    let mut fixed = vec![false; nv];
    let mut degree = vec![0u32; nv];
    for (&k, fs) in &edge_faces {
        let (a, b) = ((k >> 32) as usize, (k & 0xffff_ffff) as usize);
        degree[a] += 1;
        degree[b] += 1;
        if fs.len() != 2 {
            fixed[a] = true;
            fixed[b] = true;
        }
    }
    for t in &f {
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            for &x in t {
                fixed[x as usize] = true;
            }
        }
    }

    let mean_edge = {
        let (mut sum, mut n) = (0.0, 0usize);
        for &k in edge_faces.keys() {
            sum += norm(sub(v[(k >> 32) as usize], v[(k & 0xffff_ffff) as usize]));
            n += 1;
        }
        if n > 0 { sum / n as f64 } else { 0.0 }
    };
    let mut hint: Vec<Option<usize>> = vec![None; nv];
    let mut flips = 0usize;
    let mut it = 0usize;
    let min_q = |v: &[[f64; 3]], f: &[[u32; 3]]| {
        f.iter()
            .map(|&t| tri_quality(corners(v, t)))
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = (min_q(&v, &f), v.clone(), f.clone());
    while it < iterations {
        if min_q(&v, &f) >= min_quality {
            break;
        }
        it += 1;
        // 1. Flips.
        let mut keys: Vec<u64> = edge_faces
            .iter()
            .filter(|(_, fs)| fs.len() == 2)
            .map(|(&k, _)| k)
            .collect();
        keys.sort_unstable();
        for key in keys {
            let Some(fs) = edge_faces.get(&key) else {
                continue;
            };
            if fs.len() != 2 {
                continue;
            }
            let (a, b) = ((key >> 32) as u32, (key & 0xffff_ffff) as u32);
            // Orient: f1 contains a→b, f2 contains b→a.
            let (mut f1, mut f2) = (fs[0] as usize, fs[1] as usize);
            let has =
                |t: [u32; 3], x: u32, y: u32| (0..3).any(|k| t[k] == x && t[(k + 1) % 3] == y);
            if !has(f[f1], a, b) {
                std::mem::swap(&mut f1, &mut f2);
            }
            if !has(f[f1], a, b) || !has(f[f2], b, a) {
                continue; // inconsistent orientation: leave it
            }
            let c = f[f1].iter().copied().find(|&x| x != a && x != b);
            let d = f[f2].iter().copied().find(|&x| x != a && x != b);
            let (Some(c), Some(d)) = (c, d) else { continue };
            if c == d
                || degree[a as usize] <= 3
                || degree[b as usize] <= 3
                || edge_faces.contains_key(&ekey(c, d))
            {
                continue;
            }
            let (pa, pb, pc, pd) = (v[a as usize], v[b as usize], v[c as usize], v[d as usize]);
            let n1 = tri_normal2([pa, pb, pc]);
            let n2 = tri_normal2([pb, pa, pd]);
            let (l1, l2) = (norm(n1), norm(n2));
            let (q1, q2) = (tri_quality([pa, pb, pc]), tri_quality([pb, pa, pd]));
            let q_old = q1.min(q2);
            // The normal of a sliver means nothing: the dihedral test is then
            // made against the better face only.
            let sliver = q_old < SLIVER_QUALITY;
            if !sliver && (!(l1 > 0.0 && l2 > 0.0) || dot(n1, n2) < MAX_FLIP_DIHEDRAL_COS * l1 * l2)
            {
                continue;
            }
            let m1 = tri_normal2([pc, pa, pd]);
            let m2 = tri_normal2([pd, pb, pc]);
            let nref = if !sliver {
                add(n1, n2)
            } else if q1 >= q2 {
                n1
            } else {
                n2
            };
            let (lm1, lm2, lr) = (norm(m1), norm(m2), norm(nref));
            if dot(m1, nref) <= 0.0 || dot(m2, nref) <= 0.0 || dot(m1, m2) <= 0.0 {
                continue;
            }
            if sliver
                && (dot(m1, m2) < MAX_FLIP_DIHEDRAL_COS * lm1 * lm2
                    || dot(m1, nref) < MAX_FLIP_DIHEDRAL_COS * lm1 * lr
                    || dot(m2, nref) < MAX_FLIP_DIHEDRAL_COS * lm2 * lr)
            {
                continue;
            }
            let q_new = tri_quality([pc, pa, pd]).min(tri_quality([pd, pb, pc]));
            if q_new <= q_old + 1e-4 {
                continue;
            }
            f[f1] = [c, a, d];
            f[f2] = [d, b, c];
            edge_faces.remove(&key);
            edge_faces.insert(ekey(c, d), vec![f1 as u32, f2 as u32]);
            // (a, d) moved from f2 to f1; (b, c) from f1 to f2.
            if let Some(e) = edge_faces.get_mut(&ekey(a, d)) {
                for x in e.iter_mut() {
                    if *x == f2 as u32 {
                        *x = f1 as u32;
                    }
                }
            }
            if let Some(e) = edge_faces.get_mut(&ekey(b, c)) {
                for x in e.iter_mut() {
                    if *x == f1 as u32 {
                        *x = f2 as u32;
                    }
                }
            }
            degree[a as usize] -= 1;
            degree[b as usize] -= 1;
            degree[c as usize] += 1;
            degree[d as usize] += 1;
            flips += 1;
        }

        // 2. Tangential smoothing.
        let mut nsum = vec![[0.0; 3]; nv];
        let mut old_n = Vec::with_capacity(f.len());
        let mut old_a = Vec::with_capacity(f.len());
        for &t in &f {
            let n = tri_normal2(corners(&v, t));
            for &x in &t {
                nsum[x as usize] = add(nsum[x as usize], n);
            }
            old_n.push(n);
            old_a.push(norm(n));
        }
        let mut acc = vec![[0.0; 3]; nv];
        let mut cnt = vec![0u32; nv];
        for &k in edge_faces.keys() {
            let (a, b) = ((k >> 32) as usize, (k & 0xffff_ffff) as usize);
            acc[a] = add(acc[a], v[b]);
            acc[b] = add(acc[b], v[a]);
            cnt[a] += 1;
            cnt[b] += 1;
        }
        let mut cand = v.clone();
        for i in 0..nv {
            if fixed[i] || cnt[i] == 0 {
                continue;
            }
            let target = scale(acc[i], 1.0 / f64::from(cnt[i]));
            let mut d = scale(sub(target, v[i]), STEP);
            let ln = norm(nsum[i]);
            if norm2(d) <= 1e-12 * mean_edge * mean_edge {
                continue; // converged: no move, no projection
            }
            if ln > 0.0 {
                let n = scale(nsum[i], 1.0 / ln);
                d = sub(d, scale(n, dot(d, n)));
                let mut p = add(v[i], d);
                if let Some(proj) = reference {
                    // Only the offset along the vertex normal is corrected
                    // (three fixed-point steps towards the point of the
                    // surface on the normal line), and only where the surface
                    // faces the same way (not the other side of a thin part):
                    // snapping to the closest point would gather vertices on
                    // sharp tips and ridges.
                    for _ in 0..3 {
                        // The previous answer bounds the search.
                        let Some(cl) = proj.closest_with_hint(p, hint[i]) else {
                            break;
                        };
                        hint[i] = Some(cl.face);
                        if dot(proj.face_normal(cl.face), n) <= 0.0 {
                            break;
                        }
                        let off = dot(sub(cl.point, p), n);
                        p = add(p, scale(n, off));
                        if off.abs() <= 1e-3 * norm(d) {
                            break;
                        }
                    }
                }
                cand[i] = p;
            }
        }
        // 4. Undo moves that turn a face against the surface (the mean of
        // its vertex normals) or collapse it; faces that were already
        // folded may move freely (so that they can unfold).
        let surf_n: Vec<[f64; 3]> = f
            .iter()
            .map(|t| {
                let s = add(
                    add(nsum[t[0] as usize], nsum[t[1] as usize]),
                    nsum[t[2] as usize],
                );
                let l = norm(s);
                if l > 0.0 { scale(s, 1.0 / l) } else { s }
            })
            .collect();
        let was_ok: Vec<bool> = old_n
            .iter()
            .zip(&surf_n)
            .map(|(&n, &s)| dot(n, s) > 0.0)
            .collect();
        for _ in 0..4 {
            let mut bad = false;
            for (fi, &t) in f.iter().enumerate() {
                if !was_ok[fi] {
                    continue;
                }
                let n = tri_normal2(corners(&cand, t));
                if dot(n, surf_n[fi]) <= 0.0 || norm(n) < 0.1 * old_a[fi] {
                    for &x in &t {
                        if cand[x as usize] != v[x as usize] {
                            cand[x as usize] = v[x as usize];
                            bad = true;
                        }
                    }
                }
            }
            if !bad {
                break;
            }
        }
        v = cand;
        let q = min_q(&v, &f);
        if q > best.0 {
            best = (q, v.clone(), f.clone());
        }
    }
    // Keep the final state unless an earlier one had a better minimum quality.
    let final_q = min_q(&v, &f);
    let (v, f) = if best.0 > final_q {
        (best.1, best.2)
    } else {
        (v, f)
    };
    let out = match TriMesh::new(v, f) {
        Ok(m) => m,
        Err(_) => mesh.clone(),
    };
    let after = QualityStats::of(&out);
    let report = RelaxReport {
        iterations: it,
        flips,
        before,
        after,
        target_met: after.min >= min_quality,
        min_quality,
    };
    (out, report)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::{Topology, shapes, signed_volume};

    fn lcg(s: &mut u64) -> f64 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*s >> 11) as f64) / ((1u64 << 53) as f64)
    }

    /// Icosphere with its vertices slid tangentially (radius kept): bad
    /// triangles on an exact sphere.
    fn tangentially_jittered(sub_: u32, amp: f64) -> TriMesh {
        let m = shapes::icosphere(sub_, 1.0);
        let mut s = 3u64;
        let v = m
            .vertices()
            .iter()
            .map(|p| {
                let q = [
                    p[0] + amp * (lcg(&mut s) - 0.5),
                    p[1] + amp * (lcg(&mut s) - 0.5),
                    p[2] + amp * (lcg(&mut s) - 0.5),
                ];
                let l = norm(q);
                scale(q, 1.0 / l)
            })
            .collect();
        m.with_vertices(v).unwrap()
    }

    #[test]
    fn unfolds_a_tangled_mesh() {
        // Jitter of about an edge length: many folded triangles.
        let m = tangentially_jittered(3, 0.2);
        let before = QualityStats::of(&m);
        let (r, rep) = relax_onto(
            &m,
            Some(&SurfaceProjector::new(m.vertices(), m.faces())),
            60,
            0.3,
        );
        assert!(before.min < 0.01);
        assert!(rep.target_met, "{rep:?}");
        let t = Topology::new(&r);
        assert!(t.is_watertight());
        assert!((signed_volume(&r) - signed_volume(&m)).abs() / signed_volume(&m) < 0.02);
    }

    #[test]
    fn improves_quality_without_shrinking() {
        let m = tangentially_jittered(3, 0.12);
        let before = QualityStats::of(&m);
        assert!(before.min < 0.3, "{before:?}");
        let proj = SurfaceProjector::new(m.vertices(), m.faces());
        let (r, rep) = relax_onto(&m, Some(&proj), 60, 0.3);
        assert!(rep.after.min >= 0.3, "{rep:?}");
        assert!(rep.after.mean > before.mean);
        assert!(rep.target_met);
        let t = Topology::new(&r);
        assert!(t.is_watertight());
        assert_eq!(t.euler_number(), 2);
        assert_eq!(r.n_vertices(), m.n_vertices());
        // Every vertex stays near the (polyhedral) sphere and the volume
        // does not shrink.
        for p in r.vertices() {
            let l = norm(*p);
            assert!((l - 1.0).abs() < 0.02, "{l}");
            let d = proj.closest(*p).unwrap().dist2.sqrt();
            assert!(d < 0.005, "{d}");
        }
        assert!((signed_volume(&r) - signed_volume(&m)).abs() / signed_volume(&m) < 0.01);
    }

    #[test]
    fn stops_when_target_met() {
        let m = shapes::icosphere(2, 1.0);
        let (r, rep) = relax_onto(&m, None, 60, 0.3);
        assert_eq!(rep.iterations, 0);
        assert_eq!(r, m);
    }

    #[test]
    fn open_mesh_keeps_boundary() {
        let m = shapes::planar_grid(6, 6, 1.0);
        let mut s = 9u64;
        let v: Vec<[f64; 3]> = m
            .vertices()
            .iter()
            .map(|p| {
                [
                    p[0] + 0.05 * (lcg(&mut s) - 0.5),
                    p[1] + 0.05 * (lcg(&mut s) - 0.5),
                    p[2],
                ]
            })
            .collect();
        let m = m.with_vertices(v).unwrap();
        let r = relax(&m, 20, 0.99);
        let t = Topology::new(&m);
        for (i, (a, b)) in m.vertices().iter().zip(r.vertices()).enumerate() {
            let on_boundary = t.vertex_faces(i).len() < 6;
            if on_boundary && (a[0].abs() < 1e-9 || a[1].abs() < 1e-9) {
                assert_eq!(a, b);
            }
            assert!(b[2].abs() < 1e-12);
        }
    }
}
