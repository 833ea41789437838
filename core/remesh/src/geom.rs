//! Small geometric helpers shared by the modules of this crate: 3-vectors,
//! the spec's triangle quality, closed-mesh integrals.

use dynmesh_mesh::TriMesh;

pub(crate) use dynmesh_mesh::vec3::{add, cross, dot, norm, scale, sub};

#[inline]
pub(crate) fn norm2(a: [f64; 3]) -> f64 {
    dot(a, a)
}

/// `(p1 − p0) × (p2 − p0)`: twice the area times the unit normal.
#[inline]
pub(crate) fn tri_normal2(p: [[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(p[1], p[0]), sub(p[2], p[0]))
}

#[inline]
pub(crate) fn corners(v: &[[f64; 3]], f: [u32; 3]) -> [[f64; 3]; 3] {
    [v[f[0] as usize], v[f[1] as usize], v[f[2] as usize]]
}

/// The spec's triangle quality `q = 4√3·A / (|e0|² + |e1|² + |e2|²)`:
/// 1 for an equilateral triangle, 0 for a degenerate one.
#[inline]
pub(crate) fn tri_quality(p: [[f64; 3]; 3]) -> f64 {
    let s = norm2(sub(p[1], p[0])) + norm2(sub(p[2], p[1])) + norm2(sub(p[0], p[2]));
    if s <= 0.0 {
        return 0.0;
    }
    let a2 = norm(tri_normal2(p)); // = 2A
    (2.0 * 3f64.sqrt() * a2 / s).clamp(0.0, 1.0)
}

/// Per-face quality `q_f = 4√3·A_f / Σ|e|²` (the spec's definition, the one
/// `min_quality` refers to), `n_faces` entries in `[0, 1]`.
pub fn face_quality(mesh: &TriMesh) -> Vec<f64> {
    let v = mesh.vertices();
    mesh.faces()
        .iter()
        .map(|&f| tri_quality(corners(v, f)))
        .collect()
}

/// Minimum and area-independent mean of [`face_quality`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualityStats {
    /// Smallest per-face quality.
    pub min: f64,
    /// Mean per-face quality (every face counts once).
    pub mean: f64,
}

impl QualityStats {
    /// Quality statistics of `mesh`.
    pub fn of(mesh: &TriMesh) -> Self {
        let q = face_quality(mesh);
        let min = q.iter().copied().fold(f64::INFINITY, f64::min);
        let mean = if q.is_empty() {
            0.0
        } else {
            q.iter().sum::<f64>() / q.len() as f64
        };
        Self {
            min: if min.is_finite() { min } else { 0.0 },
            mean,
        }
    }
}

/// Signed volume `Σ p0·(p1×p2)/6` relative to `origin` (exact for closed meshes
/// whatever the origin, better conditioned near the surface).
pub(crate) fn signed_volume_about(v: &[[f64; 3]], faces: &[[u32; 3]], origin: [f64; 3]) -> f64 {
    faces
        .iter()
        .map(|&f| {
            let p = corners(v, f);
            dot(
                sub(p[0], origin),
                cross(sub(p[1], origin), sub(p[2], origin)),
            )
        })
        .sum::<f64>()
        / 6.0
}

/// Volume centroid of the solid bounded by a closed, outward mesh, together
/// with its signed volume; `None` when the volume is not positive.
pub(crate) fn volume_centroid(v: &[[f64; 3]], faces: &[[u32; 3]]) -> Option<([f64; 3], f64)> {
    let o = area_centroid(v, faces)?;
    let mut c = [0.0; 3];
    let mut vol6 = 0.0;
    for &f in faces {
        let p = corners(v, f);
        let (a, b, cc) = (sub(p[0], o), sub(p[1], o), sub(p[2], o));
        let d = dot(a, cross(b, cc));
        vol6 += d;
        c = add(c, scale(add(add(a, b), cc), d));
    }
    if vol6.is_nan() || vol6 <= 0.0 || !vol6.is_finite() {
        return None;
    }
    // Tetra (o, a, b, c) has centroid (a+b+c)/4 relative to o and volume d/6.
    Some((add(o, scale(c, 1.0 / (4.0 * vol6))), vol6 / 6.0))
}

/// Area-weighted centroid of the faces; `None` when the total area is zero.
pub(crate) fn area_centroid(v: &[[f64; 3]], faces: &[[u32; 3]]) -> Option<[f64; 3]> {
    let mut c = [0.0; 3];
    let mut a = 0.0;
    let o = v.first().copied()?;
    for &f in faces {
        let p = corners(v, f);
        let w = norm(tri_normal2(p));
        a += w;
        let m = scale(
            add(add(sub(p[0], o), sub(p[1], o)), sub(p[2], o)),
            1.0 / 3.0,
        );
        c = add(c, scale(m, w));
    }
    if a > 0.0 && a.is_finite() {
        Some(add(o, scale(c, 1.0 / a)))
    } else {
        None
    }
}

/// Total area of the faces.
pub(crate) fn total_area(v: &[[f64; 3]], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|&f| 0.5 * norm(tri_normal2(corners(v, f))))
        .sum()
}

/// Axis-aligned bounding box `(min, max)` of a point set (`None` when empty).
pub(crate) fn bbox(v: &[[f64; 3]]) -> Option<([f64; 3], [f64; 3])> {
    let first = *v.first()?;
    let mut lo = first;
    let mut hi = first;
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    Some((lo, hi))
}

/// Closest point to `p` on triangle `(a, b, c)` (Ericson, Real-Time
/// Collision Detection, 5.1.5). Works for degenerate triangles.
pub(crate) fn closest_point_on_triangle(
    p: [f64; 3],
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
) -> [f64; 3] {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let den = d1 - d3;
        let v = if den > 0.0 { d1 / den } else { 0.0 };
        return add(a, scale(ab, v));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let den = d2 - d6;
        let w = if den > 0.0 { d2 / den } else { 0.0 };
        return add(a, scale(ac, w));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let den = (d4 - d3) + (d5 - d6);
        let w = if den > 0.0 { (d4 - d3) / den } else { 0.0 };
        return add(b, scale(sub(c, b), w));
    }
    let den = va + vb + vc;
    if den.is_nan() || den <= 0.0 || !den.is_finite() {
        // Degenerate triangle: best of the three edges.
        let cands = [
            seg_closest(p, a, b),
            seg_closest(p, b, c),
            seg_closest(p, c, a),
        ];
        let mut best = cands[0];
        for q in cands {
            if norm2(sub(q, p)) < norm2(sub(best, p)) {
                best = q;
            }
        }
        return best;
    }
    let v = vb / den;
    let w = vc / den;
    add(a, add(scale(ab, v), scale(ac, w)))
}

fn seg_closest(p: [f64; 3], a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    let d = sub(b, a);
    let l = norm2(d);
    if l <= 0.0 {
        return a;
    }
    let t = (dot(sub(p, a), d) / l).clamp(0.0, 1.0);
    add(a, scale(d, t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_of_equilateral_and_degenerate() {
        let s3 = 3f64.sqrt();
        let eq = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, s3 / 2.0, 0.0]];
        assert!((tri_quality(eq) - 1.0).abs() < 1e-12);
        let flat = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(tri_quality(flat), 0.0);
        let right = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!((tri_quality(right) - s3 / 2.0).abs() < 1e-12);
    }

    #[test]
    fn closest_point_regions() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let q = closest_point_on_triangle([0.2, 0.2, 5.0], a, b, c);
        assert!(norm(sub(q, [0.2, 0.2, 0.0])) < 1e-12);
        assert_eq!(closest_point_on_triangle([-1.0, -1.0, 0.0], a, b, c), a);
        assert_eq!(
            closest_point_on_triangle([0.5, -1.0, 1.0], a, b, c),
            [0.5, 0.0, 0.0]
        );
        let q = closest_point_on_triangle([1.0, 1.0, 0.0], a, b, c);
        assert!((q[0] - 0.5).abs() < 1e-12 && (q[1] - 0.5).abs() < 1e-12);
        // Degenerate (collinear) triangle.
        let q = closest_point_on_triangle([0.5, 1.0, 0.0], a, b, [2.0, 0.0, 0.0]);
        assert!((q[0] - 0.5).abs() < 1e-12 && q[1].abs() < 1e-12);
    }

    #[test]
    fn volume_centroid_of_sphere() {
        let m = dynmesh_mesh::shapes::translate(
            &dynmesh_mesh::shapes::icosphere(3, 2.0),
            [1.0, -2.0, 3.0],
        );
        let (c, vol) = volume_centroid(m.vertices(), m.faces()).expect("positive volume");
        assert!(
            (c[0] - 1.0).abs() < 1e-9 && (c[1] + 2.0).abs() < 1e-9 && (c[2] - 3.0).abs() < 1e-9
        );
        assert!((vol - dynmesh_mesh::signed_volume(&m)).abs() < 1e-9);
    }
}
