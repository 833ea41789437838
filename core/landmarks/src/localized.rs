//! Landmark-localised descriptors (the spec's "Landmarks." paragraph):
//! for a spectral filter `g_s` at scale `s` and a landmark vertex `x_l`,
//!
//! `L_{l,s}(x) = Σ_{k<K} g_s(λ_k) φ_k(x_l) φ_k(x)`
//!
//! on mesh 1 with its eigenpairs, and the same centred at `y_l` on mesh 2
//! with mesh 2's eigenpairs (and the filter evaluated at mesh 2's
//! eigenvalues). The functions peak at the landmark and decay with the
//! geodesic distance to it; they are invariant to the sign of each
//! eigenvector and to the basis chosen inside an eigenspace included whole.
//!
//! Filters are passed as values, `filters[s][k] = g_s(λ_k)` for `k < K`
//! (the first `K ≤ eig.k` eigenpairs are used), so this crate needs no
//! filter family of its own. Output: `n × (n_landmarks · n_scales)`
//! column-major (`out[i + n·col]`), **landmark-major**: column
//! `col = l · n_scales + s` (the `n_scales` columns of landmark 0, then those
//! of landmark 1, …), the landmarks in the order given. No normalisation is
//! applied (the engine normalises the block's energy).

use dynmesh_spectral::Eigenpairs;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

use crate::LandmarkError;
use crate::spec::Pair;

fn check(
    eig: &Eigenpairs,
    filters: &[Vec<f64>],
    what: &'static str,
) -> Result<usize, LandmarkError> {
    if eig.vectors.len() != eig.n * eig.k {
        return Err(LandmarkError::LengthMismatch {
            what: "eigenvectors (n × k)",
            expected: eig.n * eig.k,
            got: eig.vectors.len(),
        });
    }
    let kk = filters.first().map_or(0, Vec::len);
    for f in filters {
        if f.len() != kk {
            return Err(LandmarkError::LengthMismatch {
                what,
                expected: kk,
                got: f.len(),
            });
        }
        if let Some((index, &value)) = f.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LandmarkError::NonFinite { what, index, value });
        }
    }
    if kk > eig.k {
        return Err(LandmarkError::LengthMismatch {
            what,
            expected: eig.k,
            got: kk,
        });
    }
    Ok(kk)
}

/// `L_{l,s}` on one mesh for the landmark vertices `centres` (module doc);
/// `n × (centres.len() · filters.len())` column-major, column
/// `l · filters.len() + s`. Errors: a centre out of range, filters of
/// unequal lengths or longer than the number of eigenpairs, non-finite
/// filter values.
pub fn localized_descriptors(
    eig: &Eigenpairs,
    filters: &[Vec<f64>],
    centres: &[u32],
) -> Result<Vec<f64>, LandmarkError> {
    let kk = check(eig, filters, "filter values g_s(λ_k)")?;
    let n = eig.n;
    if let Some(&c) = centres.iter().find(|&&c| c as usize >= n) {
        return Err(LandmarkError::Parse {
            path: "landmark centres".into(),
            message: format!("vertex {c} is out of range (the mesh has {n} vertices)"),
        });
    }
    let ns = filters.len();
    let cols = centres.len() * ns;
    // One product `Φ[:, :kk] · G` with `G[k, l·ns + s] = g_s(λ_k) φ_k(c_l)`.
    let mut g = vec![0.0; kk * cols];
    for (l, &c) in centres.iter().enumerate() {
        for (s, f) in filters.iter().enumerate() {
            let col = &mut g[(l * ns + s) * kk..(l * ns + s + 1) * kk];
            for (k, x) in col.iter_mut().enumerate() {
                *x = f[k] * eig.vectors[c as usize + k * n];
            }
        }
    }
    let mut out = vec![0.0; n * cols];
    if cols > 0 && kk > 0 {
        matmul(
            MatMut::from_column_major_slice_mut(&mut out, n, cols),
            Accum::Replace,
            MatRef::from_column_major_slice(&eig.vectors[..n * kk], n, kk),
            MatRef::from_column_major_slice(&g, kk, cols),
            1.0,
            Par::Seq,
        );
    }
    Ok(out)
}

/// Both meshes at once: mesh 1 centred at the sources, mesh 2 at the
/// targets of `pairs`; `filters1[s][k] = g_s(λ¹_k)`,
/// `filters2[s][k] = g_s(λ²_k)` (same scales, same order). Returns
/// `(block of mesh 1, block of mesh 2)`, each with the column order of
/// [`localized_descriptors`].
pub fn localized_descriptor_pair(
    eig1: &Eigenpairs,
    filters1: &[Vec<f64>],
    eig2: &Eigenpairs,
    filters2: &[Vec<f64>],
    pairs: &[Pair],
) -> Result<(Vec<f64>, Vec<f64>), LandmarkError> {
    if filters1.len() != filters2.len() {
        return Err(LandmarkError::LengthMismatch {
            what: "scales of the mesh 2 filters (one per scale of mesh 1)",
            expected: filters1.len(),
            got: filters2.len(),
        });
    }
    let src: Vec<u32> = pairs.iter().map(|p| p.0).collect();
    let tgt: Vec<u32> = pairs.iter().map(|p| p.1).collect();
    Ok((
        localized_descriptors(eig1, filters1, &src)?,
        localized_descriptors(eig2, filters2, &tgt)?,
    ))
}

/// `base` (`n × p` column-major) followed by the columns of `block`
/// scaled so that their total `L²(M)` energy `Σ_c Σ_i M_i block_ic²` is
/// `weight` (the engine's landmark block next to point signatures of
/// energy 1). Errors: `block` not a whole number of columns, or of zero or
/// non-finite energy.
pub fn append_with_energy(
    base: &[f64],
    mut block: Vec<f64>,
    mass: &[f64],
    weight: f64,
) -> Result<Vec<f64>, LandmarkError> {
    let n = mass.len();
    if n == 0 || !block.len().is_multiple_of(n) {
        return Err(LandmarkError::LengthMismatch {
            what: "landmark-localised block (a multiple of the vertex count)",
            expected: n * (block.len() / n.max(1)),
            got: block.len(),
        });
    }
    let energy: f64 = block
        .chunks(n)
        .map(|col| col.iter().zip(mass).map(|(x, m)| m * x * x).sum::<f64>())
        .sum();
    if !(energy.is_finite() && energy > 0.0) {
        return Err(LandmarkError::ZeroEnergy(energy));
    }
    let s = (weight / energy).sqrt();
    block.iter_mut().for_each(|x| *x *= s);
    let mut out = Vec::with_capacity(base.len() + block.len());
    out.extend_from_slice(base);
    out.extend_from_slice(&block);
    Ok(out)
}
