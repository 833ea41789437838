//! The descriptor families: spectral point signatures and low-pass
//! extrinsic functions.
//!
//! Every spectral signature is the diagonal of a spectral filter,
//! `S_g(x) = Σ_j g(λ_j) φ_j(x)²`, evaluated at a list of scales (one output
//! column per scale). With `scaled = true` (what [`hks`], [`wks`] and
//! [`mks`] use, as pyFM's `mesh_HKS` / `mesh_WKS`) each column is divided by
//! `Σ_j g(λ_j)` over the eigenvalues used, which makes the columns
//! comparable across scales and independent of the units of `g`: a scaled
//! signature is a weighted average of `φ_j(x)²`, units 1/area.
//!
//! Inputs: `evals` (`k` values, ascending, `λ ≥ 0`, 1/length²) and `evecs`
//! (`n × k` column-major, `φ_j(i) = evecs[i + n·j]`); `n` is
//! `evecs.len() / k`. Outputs are `n × n_scales` column-major. Tiny negative
//! eigenvalues from rounding are used as `|λ|` (as pyFM does).

use crate::MapsError;
use dynmesh_mesh::{TriMesh, vertex_normals};

/// A descriptor family of the spec (`descriptor` parameter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Family {
    /// Wave kernel signature ([`wks`]).
    Wks,
    /// Heat kernel signature ([`hks`]).
    Hks,
    /// Matérn kernel signature ([`mks`]).
    Mks,
    /// Low-pass aligned coordinates ([`xyz_lowpass`]), 3 columns.
    Xyz,
    /// Low-pass unit vertex normals ([`nrm_lowpass`]), 3 columns.
    Nrm,
}

impl Family {
    /// All families, in the order of the spec.
    pub const ALL: [Family; 5] = [
        Family::Wks,
        Family::Hks,
        Family::Mks,
        Family::Xyz,
        Family::Nrm,
    ];

    /// The spec's name (`"WKS"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Family::Wks => "WKS",
            Family::Hks => "HKS",
            Family::Mks => "MKS",
            Family::Xyz => "XYZ",
            Family::Nrm => "NRM",
        }
    }

    /// Parses a family name, ASCII case-insensitively (`"wks"` = `"WKS"`).
    pub fn from_name(name: &str) -> Option<Family> {
        Family::ALL
            .into_iter()
            .find(|f| f.name().eq_ignore_ascii_case(name))
    }

    /// Whether the family is a spectral point signature (scales, `n_descr`
    /// columns) rather than an extrinsic low-pass family (3 columns).
    pub fn is_spectral(self) -> bool {
        matches!(self, Family::Wks | Family::Hks | Family::Mks)
    }
}

impl std::fmt::Display for Family {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `4 ln 10`: the HKS time bounds of Sun et al. 2009 are `4 ln 10 / λ`.
const HKS_LN: f64 = 4.0 * std::f64::consts::LN_10;

/// Eigenvalues `≤ WKS_ZERO · λ_K` are the zero modes skipped by WKS (its
/// `log λ` is undefined there). pyFM uses an absolute `1e-5`; a relative
/// threshold does not depend on the units of the mesh.
const WKS_ZERO: f64 = 1e-8;

/// `λ₁ ≤ DEGENERATE · λ_K` is taken as a zero eigenvalue (disconnected mesh).
const DEGENERATE: f64 = 1e-10;

/// Checks `evals` / `evecs` and returns `n`.
fn check_spectrum(evals: &[f64], evecs: &[f64]) -> Result<usize, MapsError> {
    let k = evals.len();
    if k == 0 {
        return Err(MapsError::TooFewEigenpairs {
            what: "a spectral signature",
            needed: 1,
            got: 0,
        });
    }
    if evecs.is_empty() || !evecs.len().is_multiple_of(k) {
        return Err(MapsError::LengthMismatch {
            what: "eigenvectors (n × k, k = evals.len())",
            expected: k * (evecs.len() / k).max(1),
            got: evecs.len(),
        });
    }
    if evals.iter().any(|v| !v.is_finite()) {
        return Err(MapsError::NonFinite("eigenvalues"));
    }
    if evecs.iter().any(|v| !v.is_finite()) {
        return Err(MapsError::NonFinite("eigenvectors"));
    }
    Ok(evecs.len() / k)
}

/// `(|λ₁|, |λ_K|)` with the checks that `k ≥ 2` and `λ₁ > 0`.
fn lambda_range(evals: &[f64], what: &'static str) -> Result<(f64, f64), MapsError> {
    if evals.len() < 2 {
        return Err(MapsError::TooFewEigenpairs {
            what,
            needed: 2,
            got: evals.len(),
        });
    }
    let l1 = evals[1].abs();
    let lk = evals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if l1.is_nan() || l1 <= DEGENERATE * lk || !l1.is_finite() {
        return Err(MapsError::DegenerateSpectrum {
            lambda1: evals[1],
            lambda_max: lk,
        });
    }
    Ok((l1, lk))
}

fn check_count(n_scales: usize, name: &'static str) -> Result<(), MapsError> {
    if n_scales == 0 {
        return Err(MapsError::BadParameter {
            name,
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    Ok(())
}

/// numpy's `linspace(a, b, m)` (`[a]` when `m = 1`).
fn linspace(a: f64, b: f64, m: usize) -> Vec<f64> {
    if m == 1 {
        return vec![a];
    }
    (0..m)
        .map(|i| a + (b - a) * (i as f64) / ((m - 1) as f64))
        .collect()
}

/// numpy's `geomspace(a, b, m)` for `a, b > 0`.
fn geomspace(a: f64, b: f64, m: usize) -> Vec<f64> {
    let mut v: Vec<f64> = linspace(a.ln(), b.ln(), m)
        .into_iter()
        .map(f64::exp)
        .collect();
    // exact end points, as numpy
    if let Some(first) = v.first_mut() {
        *first = a;
    }
    if m > 1
        && let Some(last) = v.last_mut()
    {
        *last = b;
    }
    v
}

/// `ψ_c(i) = Σ_j w_c(j) φ_j(i)²` for the eigenvector indices `used`, with
/// `log_w[c][j]` the natural log of the filter value (evaluated stably); with
/// `scaled`, column `c` is divided by `Σ_j w_c(j)`.
fn signature(
    evecs: &[f64],
    n: usize,
    used: &[usize],
    log_w: &[Vec<f64>],
    scaled: bool,
) -> Vec<f64> {
    let m = log_w.len();
    let mut out = vec![0.0; n * m];
    for (c, lw) in log_w.iter().enumerate() {
        // Factor out the largest weight: exact for `scaled`, and it only
        // avoids over/underflow otherwise.
        let top = lw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if top == f64::NEG_INFINITY {
            continue;
        }
        let w: Vec<f64> = lw.iter().map(|v| (v - top).exp()).collect();
        let total: f64 = w.iter().sum();
        let factor = if scaled { 1.0 / total } else { top.exp() };
        let col = &mut out[c * n..(c + 1) * n];
        for (&j, &wj) in used.iter().zip(&w) {
            if wj == 0.0 {
                continue;
            }
            let phi = &evecs[j * n..(j + 1) * n];
            for (o, &p) in col.iter_mut().zip(phi) {
                *o += wj * p * p;
            }
        }
        for o in col.iter_mut() {
            *o *= factor;
        }
    }
    out
}

/// HKS times of Sun et al. 2009 / pyFM's `mesh_HKS`: `n_scales` values
/// log-spaced from `t_min = 4 ln 10 / λ_K` to `t_max = 4 ln 10 / λ₁`
/// (units length²), i.e. from the time at which the highest mode has decayed
/// by `e^{−4 ln 10} = 10⁻⁴` to the time at which the first non-constant
/// mode has.
pub fn hks_default_times(evals: &[f64], n_scales: usize) -> Result<Vec<f64>, MapsError> {
    check_count(n_scales, "n_scales")?;
    let (l1, lk) = lambda_range(evals, "HKS default times")?;
    Ok(geomspace(HKS_LN / lk, HKS_LN / l1, n_scales))
}

/// Heat kernel signature at explicit times `t > 0` (length²) — pyFM's
/// `signatures.HKS(evals, evects, time_list, scaled)`:
///
/// `HKS(x, t) = Σ_j e^{−t λ_j} φ_j(x)²`, and with `scaled`
/// `HKS(x, t) / Σ_j e^{−t λ_j}`; all `k` pairs are used (the constant mode
/// included). Units: 1/area (unscaled: 1/area too, `φ` being M-normalised).
/// Returns `n × times.len()` column-major.
pub fn hks_at(
    evals: &[f64],
    evecs: &[f64],
    times: &[f64],
    scaled: bool,
) -> Result<Vec<f64>, MapsError> {
    let n = check_spectrum(evals, evecs)?;
    if let Some(&t) = times.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(MapsError::BadParameter {
            name: "HKS time",
            value: t.to_string(),
            reason: "must be finite and > 0",
        });
    }
    let used: Vec<usize> = (0..evals.len()).collect();
    let log_w: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| evals.iter().map(|l| -t * l.abs()).collect())
        .collect();
    Ok(signature(evecs, n, &used, &log_w, scaled))
}

/// Heat kernel signature with the default times ([`hks_default_times`]),
/// scaled — pyFM's `mesh_HKS(mesh, num_T, k)` (which calls `auto_HKS` with
/// `scaled=True`). `n × n_scales` column-major, units 1/area. Invariant
/// under isometries (rigid motions in particular) and vertex relabelings,
/// as long as `k` does not cut through a degenerate eigenspace.
pub fn hks(evals: &[f64], evecs: &[f64], n_scales: usize) -> Result<Vec<f64>, MapsError> {
    let times = hks_default_times(evals, n_scales)?;
    hks_at(evals, evecs, &times, true)
}

/// WKS energies and variance of pyFM's `auto_WKS` (Aubry et al. 2011):
/// with `e_min = ln λ₁`, `e_max = ln λ_K` and `δ = (e_max − e_min) / n`,
/// `σ = 7 δ` (the standard "wks_variance" of 7 steps), and the `n` energies
/// are `linspace(e_min + 2σ, e_max − 2σ, n)` (log of 1/length²; note that
/// for `n < 28` the interval is reversed, exactly as in pyFM). Returns
/// `(energies, σ)`.
pub fn wks_default_energies(
    evals: &[f64],
    n_energies: usize,
) -> Result<(Vec<f64>, f64), MapsError> {
    check_count(n_energies, "n_energies")?;
    let (l1, lk) = lambda_range(evals, "WKS default energies")?;
    let (e_min, e_max) = (l1.ln(), lk.ln());
    let sigma = 7.0 * (e_max - e_min) / n_energies as f64;
    if sigma.is_nan() || sigma <= 0.0 {
        return Err(MapsError::DegenerateSpectrum {
            lambda1: l1,
            lambda_max: lk,
        });
    }
    Ok((
        linspace(e_min + 2.0 * sigma, e_max - 2.0 * sigma, n_energies),
        sigma,
    ))
}

/// Wave kernel signature at explicit log-energies `e` with standard
/// deviation `σ > 0` — pyFM's `signatures.WKS(evals, evects, energy_list,
/// sigma, scaled)`:
///
/// `WKS(x, e) = Σ_{j: λ_j > 0} exp(−(e − ln λ_j)² / (2σ²)) φ_j(x)²`,
/// and with `scaled` divided by `Σ_j exp(−(e − ln λ_j)² / (2σ²))`.
/// The zero modes (`λ ≤ 10⁻⁸ λ_K`; pyFM: `λ ≤ 10⁻⁵`) are skipped.
/// Returns `n × energies.len()` column-major, units 1/area.
pub fn wks_at(
    evals: &[f64],
    evecs: &[f64],
    energies: &[f64],
    sigma: f64,
    scaled: bool,
) -> Result<Vec<f64>, MapsError> {
    let n = check_spectrum(evals, evecs)?;
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(MapsError::BadParameter {
            name: "WKS sigma",
            value: sigma.to_string(),
            reason: "must be finite and > 0",
        });
    }
    if energies.iter().any(|e| !e.is_finite()) {
        return Err(MapsError::NonFinite("WKS energies"));
    }
    let lk = evals.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let used: Vec<usize> = (0..evals.len())
        .filter(|&j| evals[j].abs() > WKS_ZERO * lk)
        .collect();
    let logs: Vec<f64> = used.iter().map(|&j| evals[j].abs().ln()).collect();
    let two_s2 = 2.0 * sigma * sigma;
    let log_w: Vec<Vec<f64>> = energies
        .iter()
        .map(|&e| {
            logs.iter()
                .map(|&ll| -(e - ll) * (e - ll) / two_s2)
                .collect()
        })
        .collect();
    Ok(signature(evecs, n, &used, &log_w, scaled))
}

/// Wave kernel signature with the default energies and variance
/// ([`wks_default_energies`]), scaled — pyFM's `mesh_WKS(mesh, num_E, k)`.
/// `n × n_energies` column-major, units 1/area. Same invariances as [`hks`].
pub fn wks(evals: &[f64], evecs: &[f64], n_energies: usize) -> Result<Vec<f64>, MapsError> {
    let (energies, sigma) = wks_default_energies(evals, n_energies)?;
    wks_at(evals, evecs, &energies, sigma, true)
}

/// The spec's mesh-adaptive Matérn lengthscale range
/// `[√(2ν/λ_K), √(2ν/λ₁)]` (units of length): the lengthscales at which the
/// filter's knee `2ν/ℓ² = λ` sits on the highest and on the first non-zero
/// eigenvalue supplied. Returns `(min_l, max_l)`.
pub fn mks_default_lengthscales(evals: &[f64], nu: f64) -> Result<(f64, f64), MapsError> {
    check_nu(nu)?;
    let (l1, lk) = lambda_range(evals, "MKS default lengthscales")?;
    Ok(((2.0 * nu / lk).sqrt(), (2.0 * nu / l1).sqrt()))
}

fn check_nu(nu: f64) -> Result<(), MapsError> {
    if !(nu.is_finite() && nu > 0.0) {
        return Err(MapsError::BadParameter {
            name: "nu",
            value: nu.to_string(),
            reason: "must be finite and > 0",
        });
    }
    Ok(())
}

/// Matérn kernel signature at explicit lengthscales `ℓ > 0` (length):
/// the diagonal of the Matérn kernel of smoothness `ν` on a surface (`d = 2`),
///
/// `MKS(x, ℓ) = Σ_j (2ν/ℓ² + λ_j)^{−(ν + d/2)} φ_j(x)²`, `d = 2`,
///
/// all `k` pairs used (the constant mode included); with `scaled` divided by
/// `Σ_j (2ν/ℓ² + λ_j)^{−(ν+1)}`. Not in pyFM (the spec's own family).
/// Returns `n × lengthscales.len()` column-major; units 1/area when scaled,
/// length^{2ν+2}/area otherwise.
pub fn mks_at(
    evals: &[f64],
    evecs: &[f64],
    lengthscales: &[f64],
    nu: f64,
    scaled: bool,
) -> Result<Vec<f64>, MapsError> {
    let n = check_spectrum(evals, evecs)?;
    check_nu(nu)?;
    if let Some(&l) = lengthscales.iter().find(|l| !(l.is_finite() && **l > 0.0)) {
        return Err(MapsError::BadParameter {
            name: "MKS lengthscale",
            value: l.to_string(),
            reason: "must be finite and > 0",
        });
    }
    let used: Vec<usize> = (0..evals.len()).collect();
    let p = nu + 1.0;
    let log_w: Vec<Vec<f64>> = lengthscales
        .iter()
        .map(|&l| {
            let kappa2 = 2.0 * nu / (l * l);
            evals
                .iter()
                .map(|lam| -p * (kappa2 + lam.abs()).ln())
                .collect()
        })
        .collect();
    Ok(signature(evecs, n, &used, &log_w, scaled))
}

/// Matérn kernel signature at `n_scales` lengthscales log-spaced in
/// `[min_l, max_l]` (each bound defaulting to [`mks_default_lengthscales`]),
/// scaled (as [`hks`] / [`wks`]). `n × n_scales` column-major, units 1/area.
/// Errors: `ν ≤ 0`, a bound `≤ 0` or `min_l > max_l`.
pub fn mks(
    evals: &[f64],
    evecs: &[f64],
    n_scales: usize,
    nu: f64,
    min_l: Option<f64>,
    max_l: Option<f64>,
) -> Result<Vec<f64>, MapsError> {
    check_count(n_scales, "n_scales")?;
    check_nu(nu)?;
    let (lo, hi) = match (min_l, max_l) {
        (Some(a), Some(b)) => (a, b),
        _ => {
            let (a, b) = mks_default_lengthscales(evals, nu)?;
            (min_l.unwrap_or(a), max_l.unwrap_or(b))
        }
    };
    for (name, v) in [("min_l", lo), ("max_l", hi)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(MapsError::BadParameter {
                name,
                value: v.to_string(),
                reason: "must be finite and > 0",
            });
        }
    }
    if lo > hi {
        return Err(MapsError::BadParameter {
            name: "min_l",
            value: lo.to_string(),
            reason: "must not exceed max_l",
        });
    }
    mks_at(evals, evecs, &geomspace(lo, hi, n_scales), nu, true)
}

/// Low-pass filter of `c` vertex functions (`values`, `n × c`
/// column-major) onto the first `k_smooth` eigenfunctions:
/// `Φ_k Φ_kᵀ M X` — the M-orthogonal projection onto `span(φ_0..φ_{k−1})`.
/// `evecs` is `n × k` column-major with `k ≥ k_smooth`, M-orthonormal;
/// with a complete basis (`k_smooth = n`) it reproduces `X`. Output
/// `n × c` column-major, same units as `values`.
pub fn lowpass(
    values: &[f64],
    evecs: &[f64],
    mass: &[f64],
    k_smooth: usize,
) -> Result<Vec<f64>, MapsError> {
    let n = mass.len();
    if n == 0 || !values.len().is_multiple_of(n) {
        return Err(MapsError::LengthMismatch {
            what: "low-pass input (n × c)",
            expected: n,
            got: values.len(),
        });
    }
    if !evecs.len().is_multiple_of(n) {
        return Err(MapsError::LengthMismatch {
            what: "eigenvectors (n × k)",
            expected: n,
            got: evecs.len(),
        });
    }
    let k = evecs.len() / n;
    if k_smooth == 0 {
        return Err(MapsError::BadParameter {
            name: "k_smooth",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    if k_smooth > k {
        return Err(MapsError::TooFewEigenpairs {
            what: "the low-pass filter (k_smooth)",
            needed: k_smooth,
            got: k,
        });
    }
    if values
        .iter()
        .chain(evecs)
        .chain(mass)
        .any(|v| !v.is_finite())
    {
        return Err(MapsError::NonFinite("low-pass input"));
    }
    let c = values.len() / n;
    let mut out = vec![0.0; n * c];
    // One pass over each eigenvector for all the columns (the sums and the
    // updates of every column in the same order as column by column).
    let mut coef = vec![0.0; c];
    for j in 0..k_smooth {
        let phi = &evecs[j * n..(j + 1) * n];
        coef.fill(0.0);
        for (i, (p, m)) in phi.iter().zip(mass).enumerate() {
            let pm = p * m;
            for (col, a) in coef.iter_mut().enumerate() {
                *a += pm * values[col * n + i];
            }
        }
        for (col, &a) in coef.iter().enumerate() {
            for (oi, p) in out[col * n..(col + 1) * n].iter_mut().zip(phi) {
                *oi += a * p;
            }
        }
    }
    Ok(out)
}

fn columns3(rows: &[[f64; 3]]) -> Vec<f64> {
    let n = rows.len();
    let mut out = vec![0.0; 3 * n];
    for (i, r) in rows.iter().enumerate() {
        for d in 0..3 {
            out[i + n * d] = r[d];
        }
    }
    out
}

/// Family XYZ: the vertex coordinates (the mesh's units, not centred: the
/// frames of a sequence are assumed aligned) low-pass filtered,
/// `Φ_k Φ_kᵀ M X` with `k = k_smooth` ([`lowpass`]). `n × 3` column-major
/// (columns x, y, z). Not rigid-motion invariant by design (symmetry-aware).
pub fn xyz_lowpass(
    mesh: &TriMesh,
    evecs: &[f64],
    mass: &[f64],
    k_smooth: usize,
) -> Result<Vec<f64>, MapsError> {
    lowpass_per_vertex(mesh.vertices(), evecs, mass, k_smooth)
}

/// Family NRM: the unit vertex normals (`dynmesh_mesh::vertex_normals`,
/// area-weighted, dimensionless) low-pass filtered with `k_smooth`
/// eigenfunctions ([`lowpass`]). `n × 3` column-major.
pub fn nrm_lowpass(
    mesh: &TriMesh,
    evecs: &[f64],
    mass: &[f64],
    k_smooth: usize,
) -> Result<Vec<f64>, MapsError> {
    lowpass_per_vertex(&vertex_normals(mesh), evecs, mass, k_smooth)
}

/// [`lowpass`] of one 3-vector per vertex; `mass` must have one entry per
/// vertex (a 3-column input alone cannot tell a wrong-length mass).
fn lowpass_per_vertex(
    per_vertex: &[[f64; 3]],
    evecs: &[f64],
    mass: &[f64],
    k_smooth: usize,
) -> Result<Vec<f64>, MapsError> {
    if mass.len() != per_vertex.len() {
        return Err(MapsError::LengthMismatch {
            what: "mass",
            expected: per_vertex.len(),
            got: mass.len(),
        });
    }
    lowpass(&columns3(per_vertex), evecs, mass, k_smooth)
}

/// Keeps every `step`-th column (`0, step, 2·step, …`) of an `n × m`
/// column-major matrix — pyFM's `descr[:, np.arange(0, m, subsample_step)]`
/// (the spec's `subsample_step`). `step = 1` is the identity.
pub fn subsample_columns(data: &[f64], n: usize, step: usize) -> Result<Vec<f64>, MapsError> {
    if step == 0 {
        return Err(MapsError::BadParameter {
            name: "subsample_step",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    if n == 0 || !data.len().is_multiple_of(n) {
        return Err(MapsError::LengthMismatch {
            what: "descriptor matrix (n × m)",
            expected: n,
            got: data.len(),
        });
    }
    let m = data.len() / n;
    Ok((0..m)
        .step_by(step)
        .flat_map(|c| data[c * n..(c + 1) * n].iter().copied())
        .collect())
}

/// Squared `L²(M)` norms of the columns of an `n × m` column-major matrix,
/// `‖ψ_c‖²_M = Σ_i M_i ψ_c(i)²` (pyFM's `mesh.l2_sqnorm`).
pub fn l2_sqnorm_columns(data: &[f64], mass: &[f64]) -> Result<Vec<f64>, MapsError> {
    let n = mass.len();
    if n == 0 || !data.len().is_multiple_of(n) {
        return Err(MapsError::LengthMismatch {
            what: "descriptor matrix (n × m)",
            expected: n,
            got: data.len(),
        });
    }
    Ok(data
        .chunks_exact(n)
        .map(|col| col.iter().zip(mass).map(|(v, m)| m * v * v).sum())
        .collect())
}
