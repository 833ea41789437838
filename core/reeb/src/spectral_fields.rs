//! Fields built from the lowest Laplace–Beltrami eigenpairs
//! `−W φ_i = λ_i M φ_i` (λ ascending, `φ_i` M-orthonormal, `φ_0` constant on
//! a connected mesh, deterministic signs from `dynmesh-spectral`).
//!
//! - [`lb_eigen`]: `φ_n`, the n-th non-trivial eigenfunction (n ≥ 1).
//! - [`heat_kernel`]: `u(x) = Σ_i exp(−λ_i t) φ_i(x) Σ_s φ_i(s)`, the heat
//!   emitted by unit sources at `s` after time `t` (several sources add up).
//!   Mass conservation: `Σ_x M_x u(x)` = number of sources (only `φ_0`
//!   carries mass). `t` in squared mesh units; `HeatTime::Auto` picks
//!   `t = 1/√(λ_1 λ_K)`, `λ_K` the largest computed eigenvalue.
//! - [`matern_kernel`]: `k(x) = Σ_i (2ν/ℓ² + λ_i)^(−ν−1) φ_i(x) Σ_s φ_i(s)`
//!   (surface dimension d = 2, exponent `−(ν + d/2)`), ℓ in mesh units.
//!
//! All sums run over the lowest `k_eigen` pairs (capped at `n − 1`), the
//! constant pair included.

use crate::error::FieldError;
use crate::fields::HeatTime;
use dynmesh_mesh::TriMesh;

/// The eigenpairs as this crate uses them.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// λ_i ≥ 0, ascending.
    pub values: Vec<f64>,
    /// `n × k` column-major, M-orthonormal.
    pub vectors: Vec<f64>,
    pub n: usize,
    pub k: usize,
}

impl Spectrum {
    /// Eigenvector `j` (`n` entries).
    pub fn vector(&self, j: usize) -> &[f64] {
        &self.vectors[j * self.n..(j + 1) * self.n]
    }
}

/// The lowest `k` eigenpairs of the mesh (from `dynmesh-spectral`).
pub fn spectrum(mesh: &TriMesh, k: usize, field: &'static str) -> Result<Spectrum, FieldError> {
    let n = mesh.n_vertices();
    if n < 2 {
        return Err(FieldError::Spectral { field, message: format!("the mesh has {n} vertex; need at least 2") });
    }
    let k = k.clamp(1, n - 1);
    bridge::eigen(mesh, k).map_err(|message| FieldError::Spectral { field, message })
}

mod bridge {
    use super::Spectrum;
    use dynmesh_mesh::TriMesh;
    use dynmesh_spectral::{EigenOptions, eigenpairs};

    pub(super) fn eigen(mesh: &TriMesh, k: usize) -> Result<Spectrum, String> {
        let e = eigenpairs(mesh, k, &EigenOptions::default()).map_err(|e| e.to_string())?;
        Ok(Spectrum { values: e.values, vectors: e.vectors, n: e.n, k: e.k })
    }
}

/// `Σ_i g(λ_i) φ_i(x) Σ_s φ_i(s)` over the pairs of `s`.
fn spectral_filter(s: &Spectrum, sources: &[u32], g: impl Fn(f64) -> f64) -> Vec<f64> {
    let mut out = vec![0.0; s.n];
    for i in 0..s.k {
        let phi = s.vector(i);
        let c: f64 = sources.iter().map(|&v| phi[v as usize]).sum::<f64>() * g(s.values[i].max(0.0));
        if c != 0.0 {
            for (o, &p) in out.iter_mut().zip(phi) {
                *o += c * p;
            }
        }
    }
    out
}

/// `φ_n` (n ≥ 1), the n-th non-trivial eigenfunction.
pub fn lb_eigen(mesh: &TriMesh, n: usize) -> Result<Vec<f64>, FieldError> {
    if n == 0 {
        return Err(FieldError::InvalidParameter { param: "n", message: "lb_eigen_n needs n ≥ 1 (φ_0 is constant)".into() });
    }
    if n + 1 > mesh.n_vertices().saturating_sub(1) {
        return Err(FieldError::InvalidParameter {
            param: "n",
            message: format!("lb_eigen_{n} needs at least {} vertices, the mesh has {}", n + 2, mesh.n_vertices()),
        });
    }
    let s = spectrum(mesh, n + 1, "lb_eigen_n")?;
    Ok(s.vector(n).to_vec())
}

/// The diffusion time actually used for `t` on this spectrum.
pub fn heat_time(s: &Spectrum, t: HeatTime) -> Result<f64, FieldError> {
    match t {
        HeatTime::Fixed(t) => Ok(t),
        HeatTime::Auto => {
            let lk = s.values.last().copied().unwrap_or(0.0);
            let l1 = s.values.iter().copied().find(|&l| l > 1e-9 * lk.max(f64::MIN_POSITIVE)).unwrap_or(0.0);
            if l1 > 0.0 && lk > 0.0 {
                Ok(1.0 / (l1 * lk).sqrt())
            } else {
                Err(FieldError::InvalidParameter { param: "t", message: "t='auto' needs a positive eigenvalue (k_eigen ≥ 2)".into() })
            }
        }
    }
}

/// Heat kernel from `sources` (see the module documentation).
pub fn heat_kernel(mesh: &TriMesh, sources: &[u32], t: HeatTime, k_eigen: usize) -> Result<Vec<f64>, FieldError> {
    let s = spectrum(mesh, k_eigen, "heat_diffusion")?;
    let t = heat_time(&s, t)?;
    Ok(spectral_filter(&s, sources, |l| (-l * t).exp()))
}

/// Matérn kernel from `sources` (see the module documentation).
pub fn matern_kernel(
    mesh: &TriMesh,
    sources: &[u32],
    nu: f64,
    lengthscale: f64,
    k_eigen: usize,
) -> Result<Vec<f64>, FieldError> {
    let s = spectrum(mesh, k_eigen, "matern_kernel")?;
    let kappa = 2.0 * nu / (lengthscale * lengthscale);
    let raw = spectral_filter(&s, sources, |l| (kappa + l).powf(-nu - 1.0));
    Ok(raw)
}
