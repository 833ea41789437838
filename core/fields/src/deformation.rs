//! The deformation gradient of one triangle and the measures derived from
//! its principal stretches.

use dynmesh_mesh::operators::DEGENERATE_EPS;

use crate::vec3::{cross, dot, norm, sub};

/// Relative threshold below which a triangle (reference or deformed) counts
/// as degenerate: `2·area ≤ DEGENERATE_EPS · (|e0|² + |e1|² + |e2|²)`, the
/// same test as `dynmesh_mesh::operators`.
pub const TRIANGLE_DEGENERATE_EPS: f64 = DEGENERATE_EPS;

/// Principal stretches of a triangle mapped from `reference` onto
/// `deformed` (corner `k` onto corner `k`), with the reference area.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleStretch {
    /// Largest principal stretch `λ1` (dimensionless, `> 0`).
    pub stretch_max: f64,
    /// Smallest principal stretch `λ2 ≤ λ1` (dimensionless, `> 0`).
    pub stretch_min: f64,
    /// Area of the reference triangle, `u²`.
    pub reference_area: f64,
}

/// Whether a triangle is degenerate (see [`TRIANGLE_DEGENERATE_EPS`]).
pub fn is_degenerate(p: &[[f64; 3]; 3]) -> bool {
    let e0 = sub(p[2], p[1]);
    let e1 = sub(p[0], p[2]);
    let e2 = sub(p[1], p[0]);
    let dbl = norm(cross(e2, e1));
    // Written so that a NaN area also counts as degenerate.
    dbl.is_nan() || dbl <= TRIANGLE_DEGENERATE_EPS * (dot(e0, e0) + dot(e1, e1) + dot(e2, e2))
}

/// Singular values `λ1 ≥ λ2` of the deformation gradient `F` of the affine
/// map sending the `reference` triangle onto the `deformed` one, i.e. the
/// square roots of the eigenvalues of the right Cauchy–Green tensor
/// `C = FᵀF`.
///
/// Each triangle gets its own orthonormal 2-D frame (first axis along the
/// edge from corner 0 to corner 1, second axis in the plane of the triangle,
/// towards corner 2), so the edge matrices are upper triangular,
/// `Dm = [[|e1|, e1·e2/|e1|], [0, 2A/|e1|]]` (reference) and likewise `Ds`
/// (deformed), and `F = Ds Dm⁻¹ = [[a, b], [0, d]]`. Its singular values come
/// from the closed form `λ = Q ± R`, `Q = ½√((a+d)² + b²)`,
/// `R = ½√((a−d)² + b²)`, which is exact to rounding for a rigid motion
/// (no `√ε` loss); `λ2` is taken as `(ad)/λ1 = (A_def/A_ref)/λ1` so that
/// `λ1 λ2` is the area ratio. A rigid motion gives `λ1 = λ2 = 1`, a uniform
/// scaling by `s` gives `λ1 = λ2 = s`.
///
/// Returns `None` when either triangle is degenerate.
pub fn triangle_stretch(
    reference: &[[f64; 3]; 3],
    deformed: &[[f64; 3]; 3],
) -> Option<TriangleStretch> {
    if is_degenerate(reference) || is_degenerate(deformed) {
        return None;
    }
    let (m11, m12, m22) = upper_triangular(reference);
    let (s11, s12, s22) = upper_triangular(deformed);
    let a = s11 / m11;
    let d = s22 / m22;
    let b = (s12 - a * m12) / m22;
    let q = 0.5 * (a + d).hypot(b);
    let r = 0.5 * (a - d).hypot(b);
    let l1 = q + r;
    let det = a * d;
    if !l1.is_finite() || l1 <= 0.0 || det.is_nan() || det <= 0.0 {
        return None;
    }
    let l2 = det / l1;
    Some(TriangleStretch {
        stretch_max: l1,
        stretch_min: l2.min(l1),
        reference_area: 0.5 * m11 * m22,
    })
}

/// The entries `(m11, m12, m22)` of the upper-triangular edge matrix of a
/// triangle in its own frame.
fn upper_triangular(p: &[[f64; 3]; 3]) -> (f64, f64, f64) {
    let e1 = sub(p[1], p[0]);
    let e2 = sub(p[2], p[0]);
    let l = norm(e1);
    (l, dot(e1, e2) / l, norm(cross(e1, e2)) / l)
}

/// The per-triangle measures of page 2 of the spec, all from `λ1 ≥ λ2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StretchMeasures {
    /// `λ1`.
    pub stretch_max: f64,
    /// `λ2`.
    pub stretch_min: f64,
    /// Green–Lagrange `ε1 = ½(λ1² − 1)`.
    pub principal_strain_max: f64,
    /// Green–Lagrange `ε2 = ½(λ2² − 1)`.
    pub principal_strain_min: f64,
    /// `log(λ1/λ2) ≥ 0` (natural log).
    pub shear_anisotropy: f64,
    /// `½(ε1 − ε2) ≥ 0`.
    pub max_shear_strain: f64,
    /// `(λ1 − 1)² + (λ2 − 1)²`, per unit reference area.
    pub elastic_energy_density: f64,
    /// `λ1 λ2 = A_def / A_ref`.
    pub area_ratio: f64,
    /// `log(λ1 λ2)` (natural log): `log 2` for a doubling.
    pub dilatation_log: f64,
}

impl StretchMeasures {
    /// The measures of principal stretches `λ1 ≥ λ2 > 0`.
    pub fn new(stretch_max: f64, stretch_min: f64) -> Self {
        let (l1, l2) = (stretch_max, stretch_min);
        // ½(λ² − 1) as ½(λ − 1)(λ + 1): exact near λ = 1.
        let e1 = 0.5 * (l1 - 1.0) * (l1 + 1.0);
        let e2 = 0.5 * (l2 - 1.0) * (l2 + 1.0);
        StretchMeasures {
            stretch_max: l1,
            stretch_min: l2,
            principal_strain_max: e1,
            principal_strain_min: e2,
            shear_anisotropy: (l1 / l2).ln(),
            max_shear_strain: 0.5 * (e1 - e2),
            elastic_energy_density: (l1 - 1.0).powi(2) + (l2 - 1.0).powi(2),
            area_ratio: l1 * l2,
            dilatation_log: l1.ln() + l2.ln(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const TRI: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [1.0, 0.2, 0.1], [0.3, 0.9, -0.2]];

    fn map(p: &[[f64; 3]; 3], f: impl Fn([f64; 3]) -> [f64; 3]) -> [[f64; 3]; 3] {
        [f(p[0]), f(p[1]), f(p[2])]
    }

    #[test]
    fn rotation_is_unit_stretch_to_rounding() {
        let (c, s) = (0.7f64.cos(), 0.7f64.sin());
        let q = map(&TRI, |p| {
            [
                c * p[0] - s * p[1] + 3.0,
                s * p[0] + c * p[1] - 1.0,
                p[2] + 2.0,
            ]
        });
        let t = triangle_stretch(&TRI, &q).unwrap();
        assert!((t.stretch_max - 1.0).abs() < 1e-14, "{t:?}");
        assert!((t.stretch_min - 1.0).abs() < 1e-14, "{t:?}");
        let m = StretchMeasures::new(t.stretch_max, t.stretch_min);
        assert!(m.shear_anisotropy.abs() < 1e-13);
        assert!(m.elastic_energy_density < 1e-26);
    }

    #[test]
    fn anisotropic_scaling_in_plane() {
        // Triangle in the xy plane, stretch x by 3 and y by 0.5.
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.4, 0.8, 0.0]];
        let q = map(&p, |v| [3.0 * v[0], 0.5 * v[1], 0.0]);
        let t = triangle_stretch(&p, &q).unwrap();
        assert!((t.stretch_max - 3.0).abs() < 1e-13);
        assert!((t.stretch_min - 0.5).abs() < 1e-13);
        assert!((t.reference_area - 0.4).abs() < 1e-15);
    }

    #[test]
    fn degenerate_triangles_are_rejected() {
        let flat = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert!(triangle_stretch(&flat, &TRI).is_none());
        assert!(triangle_stretch(&TRI, &flat).is_none());
        let pinched = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        assert!(triangle_stretch(&pinched, &TRI).is_none());
    }
}
