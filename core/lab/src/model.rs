//! The force densities of the active surface (spec "Constitutive relations
//! and force balance", "Viscoelastic shell").
//!
//! All quantities are per vertex. Normal forces are positive outward.
//! With `φ = φ(c)`, `κ_eff = max(κ + (ζ̃_c + ζ'_c)φ, 10⁻³κ)`,
//! `b = κC0 − ζ_cφ` and `s = γ_H + ζφ + ½κC0² + k_A (A − A0)/A0`:
//!
//! `f_n = Δ(2κ_eff H − b) + 4κ_eff H(H² − K) + 2bK − 2sH − 4ζ'φH² − 4ζ̃φ(H² − K)`
//! (the pressure `p` is added by the integrator),
//!
//! `f_t = ∇s + 2H²∇κ_eff − 2H∇b + ∇(2ζ'φH) + 2ζ̃φ∇H`, evaluated as
//! `(ζ + 2Hζ_c)∇φ + κ(C0 − 2H)∇C0 + 2H²∇κ_eff + ∇(2ζ'φH) + 2ζ̃φ∇H`
//! (the same expression by the chain rule; `γ_H` and `k_A` are uniform).
//!
//! `H² − K` is used as computed (it is ≥ 0 on a smooth surface and may dip
//! below on a mesh; clipping it would break the exact cancellation that
//! makes a shell with `C0 = 2H` force-free). The elastic shell adds edge
//! springs `E_shear (ℓ − ℓ0) d̂` and triangle area springs
//! `−E_area (A_f − A0_f)/A0_f ∇A_f`, as vertex forces divided by `A_i`.

use dynmesh_mesh::vec3::{add, dot, scale, sub};

use crate::geometry::{Connectivity, Geometry};
use crate::params::ConstitutiveParams;

/// The material state the forces depend on besides the positions.
#[derive(Debug, Clone)]
pub struct Material<'a> {
    /// Regulator density `c ≥ 0`.
    pub c: &'a [f64],
    /// Spontaneous-curvature field `C0(x)` (curvature memory), else `None`
    /// for the scalar `C0` of the parameters.
    pub c0_field: Option<&'a [f64]>,
    /// Rest lengths per edge (shell), if any.
    pub rest_length: &'a [f64],
    /// Rest areas per face (shell), if any.
    pub rest_area: &'a [f64],
    /// Reference total area `A0` of the area penalty.
    pub reference_area: f64,
}

/// Force densities and the fields the outputs report.
#[derive(Debug, Clone)]
pub struct Forces {
    /// Total force density per vertex (without the pressure).
    pub total: Vec<[f64; 3]>,
    /// Normal force density `f_n` (without the pressure).
    pub normal: Vec<f64>,
    /// Total isotropic tension `s`.
    pub tension: Vec<f64>,
    /// Effective rigidity `κ_eff`.
    pub kappa_eff: Vec<f64>,
    /// Active tension `ζφ`.
    pub active_tension: Vec<f64>,
    /// Active torque `ζ_cφ`.
    pub active_torque: Vec<f64>,
    /// Largest positive tension of the step (for the implicit operator).
    pub s_max: f64,
    /// Largest effective rigidity of the step.
    pub kappa_max: f64,
}

/// Computes the force densities on the current geometry.
pub fn forces(p: &ConstitutiveParams, conn: &Connectivity, g: &Geometry, m: &Material<'_>, x: &[[f64; 3]]) -> Forces {
    let n = conn.n_vertices;
    let kappa = p.kappa_b;
    let area_strain = if m.reference_area > 0.0 { (g.area - m.reference_area) / m.reference_area } else { 0.0 };
    let mut phi = vec![0.0; n];
    let mut ke = vec![0.0; n];
    let mut b = vec![0.0; n];
    let mut s = vec![0.0; n];
    let mut active_tension = vec![0.0; n];
    let mut active_torque = vec![0.0; n];
    let mut bend_arg = vec![0.0; n];
    let mut zp_arg = vec![0.0; n];
    for i in 0..n {
        let ph = p.drive(m.c[i].max(0.0));
        phi[i] = ph;
        let c0 = m.c0_field.map_or(p.c0, |f| f[i]);
        ke[i] = (kappa + (p.zeta_c_tilde + p.zeta_c_prime) * ph).max(1e-3 * kappa);
        b[i] = kappa * c0 - p.zeta_c * ph;
        active_tension[i] = p.zeta * ph;
        active_torque[i] = p.zeta_c * ph;
        s[i] = p.gamma_0 + p.zeta * ph + 0.5 * kappa * c0 * c0 + p.k_a * area_strain;
        let h = g.mean_curvature[i];
        bend_arg[i] = 2.0 * ke[i] * h - b[i];
        zp_arg[i] = 2.0 * p.zeta_prime * ph * h;
    }
    // The normal part, the two elastic shell parts and the tangential part
    // are independent: side by side.
    let normal_part = || {
        let lap = g.laplacian(&bend_arg);
        let mut normal = vec![0.0; n];
        for i in 0..n {
            let h = g.mean_curvature[i];
            // `H² − K = ¼(k₁ − k₂)² ≥ 0` on a smooth surface, but the angle
            // defect and the cotangent mean curvature are separate
            // estimates, and at sharp, under-resolved vertices the discrete
            // `K` exceeds `H²` by far (10⁴ against 3·10³ at a camel's ear
            // tip), which makes the linearised normal force anti-dissipative
            // there: `K` is taken as at most `H²` in both of its terms (as in
            // the principal curvatures of Meyer et al. 2003), which keeps a
            // shell whose `C0` is its own `2H` exactly force-free.
            let k = g.gaussian_curvature[i].min(h * h);
            let dev = h * h - k;
            normal[i] = lap[i] + 4.0 * ke[i] * h * dev + 2.0 * b[i] * k - 2.0 * s[i] * h
                - 4.0 * p.zeta_prime * phi[i] * h * h
                - 4.0 * p.zeta_tilde * phi[i] * dev;
        }
        normal
    };
    // Elastic shell (vertex forces).
    let shear_part = || {
        (p.e_shear > 0.0 && m.rest_length.len() == conn.edges.len()).then(|| {
            let mut fv = vec![[0.0; 3]; n];
            for (e, &[a, bb]) in conn.edges.iter().enumerate() {
                let d = sub(x[bb as usize], x[a as usize]);
                let l = g.edge_length[e];
                if l <= 0.0 {
                    continue;
                }
                let f = scale(d, p.e_shear * (l - m.rest_length[e]) / l);
                fv[a as usize] = add(fv[a as usize], f);
                fv[bb as usize] = sub(fv[bb as usize], f);
            }
            fv
        })
    };
    let areal_part = || {
        (p.e_area > 0.0 && m.rest_area.len() == conn.n_faces()).then(|| {
            let mut fv = vec![[0.0; 3]; n];
            for (fi, f) in conn.faces.iter().enumerate() {
                let a0 = m.rest_area[fi];
                if a0 <= 0.0 {
                    continue;
                }
                let coef = -p.e_area * (g.face_area[fi] - a0) / a0 * g.face_area[fi];
                for k in 0..3 {
                    let i = f[k] as usize;
                    fv[i] = add(fv[i], scale(g.face_grad[fi][k], coef));
                }
            }
            fv
        })
    };
    let tangential_part = || {
        // Tangential part: only the gradients that are not identically zero.
        let mut tangential = vec![[0.0; 3]; n];
        let uniform = |f: &[f64]| f.iter().all(|&v| v == f[0]);
        let add_grad = |f: &[f64], weight: &dyn Fn(usize) -> f64, tangential: &mut Vec<[f64; 3]>| {
            if f.is_empty() || uniform(f) {
                return;
            }
            let gr = g.gradient(conn, f);
            for i in 0..n {
                tangential[i] = add(tangential[i], scale(gr[i], weight(i)));
            }
        };
        let h = &g.mean_curvature;
        // ∇s − 2H∇b with s = γ_H + ζφ + ½κC0² + k_A(…) and b = κC0 − ζ_cφ, the
        // C0 parts written with the chain rule, ∇(½κC0²) − 2Hκ∇C0 =
        // κ(C0 − 2H)∇C0, so that a shell whose C0 is its own 2H is exactly
        // force-free (a discrete gradient has no product rule).
        add_grad(&phi, &|i| p.zeta + 2.0 * h[i] * p.zeta_c, &mut tangential);
        if let Some(c0) = m.c0_field {
            add_grad(c0, &|i| kappa * (c0[i] - 2.0 * h[i]), &mut tangential);
        }
        add_grad(&ke, &|i| 2.0 * h[i] * h[i], &mut tangential);
        if p.zeta_prime != 0.0 {
            add_grad(&zp_arg, &|_| 1.0, &mut tangential);
        }
        if p.zeta_tilde != 0.0 {
            add_grad(h, &|i| 2.0 * p.zeta_tilde * phi[i], &mut tangential);
        }
        tangential
    };
    let ((normal, (shear, areal)), tangential) =
        rayon::join(|| rayon::join(normal_part, || rayon::join(shear_part, areal_part)), tangential_part);
    let mut total: Vec<[f64; 3]> =
        (0..n).map(|i| add(scale(g.vertex_normal[i], normal[i]), tangential[i])).collect();
    // Elastic vertex forces → densities.
    for fv in [shear, areal].iter().flatten() {
        add_density(&mut total, fv, &g.vertex_area);
    }
    let s_max = s.iter().fold(0.0f64, |a, &v| a.max(v));
    let kappa_max = ke.iter().fold(0.0f64, |a, &v| a.max(v));
    Forces { total, normal, tension: s, kappa_eff: ke, active_tension, active_torque, s_max, kappa_max }
}

fn add_density(total: &mut [[f64; 3]], fv: &[[f64; 3]], area: &[f64]) {
    for ((t, f), &a) in total.iter_mut().zip(fv).zip(area) {
        if a > 0.0 {
            *t = add(*t, scale(*f, 1.0 / a));
        }
    }
}

/// The normal component of a vector field, `v·n` per vertex.
pub fn normal_component(v: &[[f64; 3]], n: &[[f64; 3]]) -> Vec<f64> {
    v.iter().zip(n).map(|(a, b)| dot(*a, *b)).collect()
}
