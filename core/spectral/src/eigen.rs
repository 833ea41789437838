//! The lowest eigenpairs of `−W φ = λ M φ` by shift-invert block Lanczos.
//!
//! # Method
//! With `K = −W` (positive semi-definite), `M = diag(mass)` and a shift
//! `σ`, `A = K + σM` is factored once ([`Cholesky`]). The block Lanczos
//! runs on the symmetric operator `T = M^{1/2} A⁻¹ M^{1/2}`, whose
//! eigenvalues are `θ = 1/(λ + σ)`; `φ = M^{-1/2} y` for an eigenvector `y`
//! of `T`.
//!
//! - Shift (default): inside the wanted part of the spectrum, `σ = −s` with
//!   about `0.6 k` eigenvalues below `s`: Weyl's estimate `s = 4π·0.6k/area`,
//!   rescaled by the inertia of `A` (the negative pivots of its `LDLᵀ`
//!   count the eigenvalues below `s`) towards `0.6 k` while the count is
//!   outside `[0.5 k, 0.7 k + 1]` (`interior_shift`; with a shift too
//!   high the lowest pairs converge late, too low the highest). `A` is then indefinite and factored as
//!   `L̃ S L̃ᵀ` (`LDLᵀ` without pivoting beyond the fill-reducing ordering,
//!   `L̃ = L|D|^{1/2}`, `S = sign D`); the lowest `k` pairs are the negative
//!   `θ` (λ below `s`) and the largest positive ones, both ends of the
//!   spectrum of `T`, and the slowest of them, `λ_{k−1}`, is separated from
//!   the unwanted `θ ∈ (0, θ_k]` by a relative gap `(λ_k − λ_{k−1})/(λ_{k−1} − s)`,
//!   about 2.5 times that of a shift below the spectrum
//!   (`(λ_k − λ_{k−1})/λ_{k−1}`, with `s ≈ 0.6 λ_{k−1}`):
//!   on camel frames 100 pairs converge in 272–280 Lanczos vectors instead
//!   of 376–384. Ritz values with `1/θ − σ < 0` (in the gap of the
//!   spectrum of `T` between the two ends) are not eigenvalues of the
//!   semi-definite pencil and are skipped.
//! - Shift given ([`EigenOptions::shift`] `= Some(σ > 0)`): below the
//!   spectrum, `A` SPD and factored by `LLᵀ`, the wanted `θ` the largest
//!   (the classical shift-invert; scipy's `eigsh(…, sigma=−σ)`).
//! - Block size 8 ([`EigenOptions::block_size`]; 12, 16 and 24 were slower
//!   on the camel: they need a larger basis), a fixed-seed start block.
//!   Every new block is orthogonalised against the last two blocks (the
//!   block three-term recurrence) and, every second block, fully
//!   re-orthogonalised against the older ones by block Gram–Schmidt as
//!   BLAS-3 faer matmuls over chunks of 32 basis columns (each chunk is
//!   projected out in turn, so it is read once and reused from cache; a
//!   second pass over the whole basis when the first one cancels more than
//!   30 % of a column, "twice is enough"), then by a column-by-column
//!   classical Gram–Schmidt inside the block, with a second pass by the
//!   same rule, and deflation: a block column that vanishes is replaced by
//!   a fresh orthogonal random one.
//! - The Lanczos vectors are kept in the factor's fill-reducing ordering
//!   (all but the solves is invariant under a permutation of the rows);
//!   the shift-invert products `M^{1/2} A⁻¹ M^{1/2} Q_j` solve the eight
//!   columns of a block together, interleaved row by row (vectorised), and
//!   the Ritz vectors are put back in the mesh's order.
//! - Rayleigh–Ritz on the block tridiagonal matrix (semi-bandwidth 8):
//!   its eigenvalues by a reduction of the band to tridiagonal form and
//!   the QL algorithm, the eigenvectors of only the wanted ones by inverse
//!   iteration on the band ([`crate::band`]; faer's dense
//!   eigendecomposition with all vectors took 20 ms of a 120 ms call, its
//!   eigenvalues alone 9 ms; these take 5 and 5), first when the basis holds `8/3 · want + 64`
//!   vectors for the requested margin `want = k + max(10, k/5)` with a
//!   given shift, `want + 49 ln(want) − 77` with the interior one (where the
//!   camel frames converge for k = 20, 50, 100, a block to spare), then at
//!   basis sizes extrapolated from the growth of the converged count. A
//!   Ritz pair is converged when its Lanczos residual `‖T y − θ y‖ ≤ tol · |θ|`
//!   (ARPACK's shift-invert criterion; it
//!   bounds the reported backward error by about `tol`, in practice it is
//!   ~1e-14); the iteration stops when the lowest `k + 1`
//!   (or `k` when `k + 1 = n`) are converged.
//! - Eigenvalues are the Rayleigh quotients `λ = φᵀKφ / φᵀMφ` of the final
//!   vectors; [`Eigenpairs::residuals`] are recomputed explicitly.
//! - Count check: the Sylvester inertia of `K − σ_c M` ([`count_below`],
//!   simplicial `LDLᵀ` without pivoting — this matrix is quasi-definite in
//!   practice: symmetric with a non-zero leading minor at every step of the
//!   AMD order; an exactly zero pivot is reported as an error) must equal the
//!   number of pairs found below `σ_c`, a point in the first relative gap
//!   `> 10⁻³` at or above `λ_{k−1}`. On a mismatch the whole solve is redone
//!   with a doubled block (up to 32) before giving up with
//!   [`SpectralError::CountMismatch`].
//! - Small problems (`n ≤ 600`, or a basis that would not fit `n`) are
//!   solved densely instead, with the same post-processing.
//! - The tail of a solve uses a second core of rayon's pool when the
//!   problem is large enough ([`worth_two_threads`]): the wanted vectors
//!   of the band by inverse iteration in two halves (split between two
//!   clusters), the Ritz product by halves of the rows, and the count
//!   check's `LDLᵀ` (its shift placed from the Ritz values) while the final
//!   Rayleigh quotients and residuals are formed. The Lanczos steps
//!   themselves stay on one thread (each is a few tenths of a millisecond
//!   on a camel frame; their re-orthogonalisation by halves of the rows,
//!   as one classical Gram–Schmidt pass, gained 3 % at most, in the noise).
//!
//! # Accuracy and cost
//! On camel frames of scene 1 (5,000 vertices) the 100 eigenvalues agree
//! with scipy's `eigsh(−W, 100, M, sigma=−1e-6)` to a relative 3.5e-14
//! (and with those of the given-shift path to 4.4e-14);
//! `eigenpairs(k = 100)` costs 40–45 ms on this machine when scipy's
//! `eigsh` takes 0.23–0.31 s (280 Lanczos vectors, one Rayleigh–Ritz; with
//! a shift below the spectrum, 384 vectors and 58–64 ms in the same minutes).
//!
//! # Determinism
//! The start block comes from a fixed-seed generator, and what runs on a
//! second thread is split the same way, and summed in the same order,
//! whether or not a second thread takes it, so the same input gives the
//! same bits on any number of threads. Eigenvectors are
//! canonicalised: inside a cluster (consecutive eigenvalues within a
//! relative `10⁻⁸`, plus `10⁻¹²·λ_max found` so that the zero eigenvalues of
//! several components form one cluster)
//! the basis is rotated so that its restriction to `c` rows chosen by a
//! greedy pivoted QR of the cluster block (row norms, ties within a relative
//! `10⁻⁶` broken by the lower index) is lower triangular with a positive
//! diagonal; a single vector gets the sign making `Σ Mᵢφᵢ > 0`, or when that
//! sum is negligible (`≤ 10⁻⁶ Σ Mᵢ|φᵢ|`, e.g. every non-constant mode of a
//! connected mesh) the entry of largest magnitude positive (ties within a
//! relative `10⁻⁶` broken by the lower index).

use dynmesh_mesh::{CsrMatrix, TriMesh, laplacian_and_mass};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{ComputeEigenvectors, self_adjoint_evd, self_adjoint_evd_scratch};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

use crate::SpectralError;
use crate::band::{InverseIteration, band_eigenvalues};
use crate::vector::{Lcg, dot, norm, sum_in_order};
use crate::cholesky::{Cholesky, Ldlt, Pattern, mass_plus_stiffness};

/// The lowest `k` eigenpairs of `−W φ = λ M φ`.
#[derive(Debug, Clone, PartialEq)]
pub struct Eigenpairs {
    /// `k` eigenvalues `λ ≥ 0` (up to rounding), ascending, units 1/length².
    pub values: Vec<f64>,
    /// `n × k` column-major: column `j` (`vectors[j·n..(j+1)·n]`) is `φ_j`,
    /// M-orthonormal (`Φᵀ M Φ = I`), canonical sign / cluster basis (module doc).
    pub vectors: Vec<f64>,
    /// Number of vertices (rows).
    pub n: usize,
    /// Number of pairs.
    pub k: usize,
    /// The lumped mass used (`n` entries, vertex areas).
    pub mass: Vec<f64>,
    /// Per pair, the normwise backward error in the M-inner product:
    /// `‖Wφ + λMφ‖_{M⁻¹} / ((‖K̃‖ + |λ|) ‖φ‖_M)`, with
    /// `‖K̃‖ = max_i Σ_j |W_ij| / √(M_i M_j)` (a bound on `λ_max`).
    pub residuals: Vec<f64>,
}

impl Eigenpairs {
    /// Eigenvector `φ_j` (`n` entries).
    ///
    /// # Panics
    /// If `j ≥ k`.
    pub fn vector(&self, j: usize) -> &[f64] {
        assert!(j < self.k, "eigenvector {j} of {}", self.k);
        &self.vectors[j * self.n..(j + 1) * self.n]
    }
}

/// Options of [`eigenpairs`] / [`eigenpairs_of`].
#[derive(Debug, Clone, PartialEq)]
pub struct EigenOptions {
    /// Convergence tolerance (default `1e-10`): a pair is accepted when its
    /// shift-invert residual is `≤ tol · |θ|`, and then its reported residual
    /// ([`Eigenpairs::residuals`]) is about `≤ tol` or better.
    pub tol: f64,
    /// Run the inertia check (default `true`; see the module doc).
    pub check_count: bool,
    /// Most block Lanczos steps per attempt (default 300); the basis is
    /// also capped below `n`.
    pub max_iterations: usize,
    /// Block size (default 8).
    pub block_size: usize,
    /// Shift `σ > 0` of `−W + σM` (below the spectrum: an SPD factor);
    /// `None` (default): a shift inside the wanted spectrum, chosen by
    /// inertia so that about `0.6 k` eigenvalues lie below it (module doc:
    /// about 30 % fewer Lanczos vectors). Both give the same pairs.
    pub shift: Option<f64>,
    /// Seed of the deterministic start block (default a fixed constant).
    pub seed: u64,
}

impl Default for EigenOptions {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            check_count: true,
            max_iterations: 300,
            block_size: 8,
            shift: None,
            seed: 0x5EED_D1A6_0000_0001,
        }
    }
}

/// Lowest `k` eigenpairs of the mesh's Laplace–Beltrami operator
/// (`W` = cotangent stiffness, `M` = barycentric lumped mass).
///
/// Errors: `k = 0` or `k ≥ n`, non-finite vertices, a vertex of zero area
/// (unreferenced), factorisation failure, no convergence, count mismatch.
pub fn eigenpairs(
    mesh: &TriMesh,
    k: usize,
    opts: &EigenOptions,
) -> Result<Eigenpairs, SpectralError> {
    let (w, mass) = laplacian_and_mass(mesh);
    eigenpairs_of(&w, &mass, k, opts)
}

fn validate(w: &CsrMatrix, mass: &[f64]) -> Result<(), SpectralError> {
    let n = w.n_rows();
    if w.n_cols() != n {
        return Err(SpectralError::NotSquare {
            rows: n,
            cols: w.n_cols(),
        });
    }
    if mass.len() != n {
        return Err(SpectralError::LengthMismatch {
            what: "mass",
            expected: n,
            got: mass.len(),
        });
    }
    if let Some((index, &value)) = mass.iter().enumerate().find(|(_, m)| !m.is_finite()) {
        return Err(SpectralError::NonFinite(format!(
            "mass entry {index} is {value}"
        )));
    }
    if let Some((index, &value)) = mass.iter().enumerate().find(|(_, m)| **m <= 0.0) {
        return Err(SpectralError::BadMass { index, value });
    }
    if let Some(pos) = w.values().iter().position(|v| !v.is_finite()) {
        return Err(SpectralError::NonFinite(format!(
            "stiffness entry #{pos} is {}",
            w.values()[pos]
        )));
    }
    for i in 0..n {
        let (cols, _) = w.row(i);
        if cols.binary_search(&(i as u32)).is_err() {
            return Err(SpectralError::Factorization(format!(
                "W does not store its diagonal entry ({i}, {i})"
            )));
        }
    }
    Ok(())
}

/// Number of eigenvalues of `−W φ = λ M φ` strictly below `sigma`: the
/// number of negative pivots of the `LDLᵀ` of `−W − σM` (Sylvester's law of
/// inertia). `sigma` must not be an eigenvalue (an exactly zero pivot is an
/// error); the count is reliable when `sigma` is not within rounding of one.
pub fn count_below(w: &CsrMatrix, mass: &[f64], sigma: f64) -> Result<usize, SpectralError> {
    validate(w, mass)?;
    if !sigma.is_finite() {
        return Err(SpectralError::NonFinite(format!("sigma is {sigma}")));
    }
    let a = mass_plus_stiffness(w, mass, -sigma, -1.0);
    Ok(Ldlt::factor(&a)?.inertia().0)
}

/// Lowest `k` eigenpairs of `−W φ = λ M φ` for a given stiffness `W`
/// (`n × n`, symmetric negative semi-definite, full CSR with the diagonal)
/// and lumped mass (`n` entries, all `> 0`). See the module doc for the method.
pub fn eigenpairs_of(
    w: &CsrMatrix,
    mass: &[f64],
    k: usize,
    opts: &EigenOptions,
) -> Result<Eigenpairs, SpectralError> {
    validate(w, mass)?;
    let n = w.n_rows();
    if k == 0 || k >= n {
        return Err(SpectralError::BadK { k, n });
    }
    if opts.tol.is_nan() || opts.tol <= 0.0 || !opts.tol.is_finite() {
        return Err(SpectralError::NonFinite(format!(
            "tolerance must be a positive number, got {}",
            opts.tol
        )));
    }
    let area: f64 = mass.iter().sum();
    let (chol, pattern, sigma) = match opts.shift {
        Some(s) if s > 0.0 && s.is_finite() => {
            let a = mass_plus_stiffness(w, mass, s, -1.0);
            let pattern = Pattern::new(&a)?;
            (Cholesky::from_pattern(pattern.clone(), &a)?, pattern, s)
        }
        Some(s) => {
            return Err(SpectralError::NonFinite(format!(
                "shift must be a positive number, got {s}"
            )));
        }
        None => interior_shift(w, mass, area, k)?,
    };
    let ctx = Context::new(w, mass);

    let mut block = opts.block_size.max(1);
    let mut last_err = None;
    for _attempt in 0..3 {
        let (vecs, ritz) = solve_once(&ctx, &chol, k, block, opts, sigma)?;
        let n_found = ritz.len();
        let finish = || {
            faer::traits::pulp::Arch::new().dispatch(Finish {
                ctx: &ctx,
                phi: vecs,
                cnt: n_found,
            })
        };
        if !opts.check_count {
            let mut out = finish();
            out.truncate(k);
            return Ok(out);
        }
        // The count check's shift from the Ritz values (within the
        // tolerance of the final ones, far less than the 10⁻³ gap it sits
        // in), so that its LDLᵀ runs on the second core while the final
        // Rayleigh quotients are formed.
        let sigma_c = count_shift(&ritz, k);
        let (mut out, counted) = join_if(worth_two_threads(n, n_found), finish, || {
            let ac = mass_plus_stiffness(w, mass, -sigma_c, -1.0);
            Ldlt::from_pattern(pattern.clone(), &ac).map(|f| f.inertia().0)
        });
        let counted = counted?;
        let expected = out.values.iter().filter(|&&v| v < sigma_c).count();
        if counted != expected {
            last_err = Some(SpectralError::CountMismatch {
                counted,
                found: expected,
                sigma: sigma_c,
            });
            if block >= 32 {
                break;
            }
            block *= 2;
            continue;
        }
        out.truncate(k);
        return Ok(out);
    }
    Err(last_err.unwrap_or(SpectralError::NotConverged {
        converged: 0,
        k,
        iterations: 0,
    }))
}

/// The shift of the count check for the ascending eigenvalues `l` of
/// which the lowest `k` are wanted: the middle of the first relative gap
/// above 10⁻³ at or above `l[k−1]`, or just above the last of `l` when
/// there is none.
fn count_shift(l: &[f64], k: usize) -> f64 {
    let n_found = l.len();
    let scale = l[n_found - 1].abs().max(f64::MIN_POSITIVE);
    let mut j = k;
    while j < n_found && l[j] - l[j - 1] <= 1e-3 * l[j].abs().max(1e-6 * scale) {
        j += 1;
    }
    if j < n_found {
        0.5 * (l[j - 1] + l[j])
    } else {
        l[n_found - 1] + 1e-3 * scale
    }
}

/// The factor of `A = K + σM` for the default shift `σ = −s` inside the
/// wanted part of the spectrum (module doc): `s` starts at Weyl's estimate
/// `4π·t/area` of the eigenvalue numbered `t = 0.6 k` and is rescaled by
/// the inertia of `A` (its negative pivots count the eigenvalues below
/// `s`) towards `t` until that count is within `[0.5 k, 0.7 k + 1]` (at most four
/// refactorisations of the same analysis; the count then only steers the
/// speed, not the result). An exactly zero pivot (`s` an eigenvalue to
/// rounding) moves `s` up by a relative `2⁻²⁰`. Returns the factor
/// (`L̃ S L̃ᵀ`), the analysis and `σ = −s`.
fn interior_shift(
    w: &CsrMatrix,
    mass: &[f64],
    area: f64,
    k: usize,
) -> Result<(Cholesky, Pattern, f64), SpectralError> {
    let kf = k as f64;
    let target = 0.6 * kf;
    let mut s = 4.0 * std::f64::consts::PI * target.max(0.5) / area;
    let mut a = mass_plus_stiffness(w, mass, -s, -1.0);
    let pattern = Pattern::new(&a)?;
    let mut best = None;
    for attempt in 0..4 {
        if attempt > 0 {
            a = mass_plus_stiffness(w, mass, -s, -1.0);
        }
        let chol = match Cholesky::signed_from_pattern(pattern.clone(), &a) {
            Ok(c) => c,
            Err(SpectralError::Factorization(_)) if best.is_none() => {
                s *= 1.0 + f64::powi(2.0, -20);
                continue;
            }
            Err(SpectralError::Factorization(_)) => break,
            Err(e) => return Err(e),
        };
        let count = chol.negative_count() as f64;
        let within = count >= 0.5 * kf && count <= 0.7 * kf + 1.0;
        best = Some((chol, s));
        if within {
            break;
        }
        s *= if count > 0.0 { (target / count).clamp(0.25, 4.0) } else { 2.0 };
    }
    match best {
        Some((chol, s)) => Ok((chol, pattern, -s)),
        None => Err(SpectralError::Factorization(
            "no shift of the spectrum gave a factorisation without a zero pivot".into(),
        )),
    }
}

/// Problem data shared by the solver stages.
struct Context<'a> {
    w: &'a CsrMatrix,
    mass: &'a [f64],
    sqrt_m: Vec<f64>,
    inv_sqrt_m: Vec<f64>,
    /// `max_i Σ_j |W_ij| / √(M_i M_j)` ≥ λ_max.
    k_norm: f64,
}

impl<'a> Context<'a> {
    fn new(w: &'a CsrMatrix, mass: &'a [f64]) -> Self {
        let sqrt_m: Vec<f64> = mass.iter().map(|m| m.sqrt()).collect();
        let inv_sqrt_m: Vec<f64> = sqrt_m.iter().map(|s| 1.0 / s).collect();
        let mut k_norm = 0.0f64;
        for (i, &isq) in inv_sqrt_m.iter().enumerate() {
            let (cols, vals) = w.row(i);
            let s: f64 = cols
                .iter()
                .zip(vals)
                .map(|(&j, &v)| v.abs() * inv_sqrt_m[j as usize])
                .sum();
            k_norm = k_norm.max(s * isq);
        }
        Self {
            w,
            mass,
            sqrt_m,
            inv_sqrt_m,
            k_norm,
        }
    }
}

/// `u −= Q H` with `H = Qᵀ u` (`Q`: the first `cols` columns of `q`, `u`:
/// `n × b`), by chunks of [`ORTH_CHUNK`] columns of `Q` (block classical
/// Gram–Schmidt, i.e. a block modified Gram–Schmidt over the chunks): each
/// chunk is read from memory once and reused from cache for its update.
/// `h` (column-major, leading dimension `ld ≥ cols`) receives `H` in its
/// first `cols` rows.
#[allow(clippy::too_many_arguments)]
fn project_out(
    q: &[f64],
    cols: usize,
    u: &mut [f64],
    b: usize,
    n: usize,
    h: &mut [f64],
    ld: usize,
) {
    let mut hc = vec![0.0; ORTH_CHUNK.min(cols) * b];
    let mut c0 = 0;
    while c0 < cols {
        let c1 = (c0 + ORTH_CHUNK).min(cols);
        let w = c1 - c0;
        let qc = &q[c0 * n..c1 * n];
        gemm_tn(&mut hc[..w * b], qc, u, n, w, b);
        gemm_nn_sub(u, qc, &hc[..w * b], n, w, b);
        for c in 0..b {
            h[c0 + c * ld..c1 + c * ld].copy_from_slice(&hc[c * w..(c + 1) * w]);
        }
        c0 = c1;
    }
}

/// Columns of `Q` per chunk of [`project_out`] (on a camel frame
/// `32 · 5,000` doubles, 1.3 MB: the update rereads the chunk from the L3
/// cache, not from memory).
const ORTH_CHUNK: usize = 32;

/// Dense symmetric eigendecomposition of the `m × m` column-major `a`:
/// ascending eigenvalues and column-major eigenvectors.
fn sym_eig(a: &[f64], m: usize) -> Result<(Vec<f64>, Vec<f64>), SpectralError> {
    let a = MatRef::from_column_major_slice(a, m, m);
    let mut s = faer::diag::Diag::<f64>::zeros(m);
    let mut u = Mat::<f64>::zeros(m, m);
    let par = Par::Seq;
    let mut mem = MemBuffer::try_new(self_adjoint_evd_scratch::<f64>(
        m,
        ComputeEigenvectors::Yes,
        par,
        Default::default(),
    ))
    .map_err(|_| SpectralError::Factorization("out of memory in the dense eigensolver".into()))?;
    self_adjoint_evd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|e| SpectralError::Factorization(format!("dense eigensolver failed: {e:?}")))?;
    let vals: Vec<f64> = (0..m).map(|i| s[i]).collect();
    let mut vecs = vec![0.0; m * m];
    for j in 0..m {
        for i in 0..m {
            vecs[i + j * m] = u[(i, j)];
        }
    }
    Ok((vals, vecs))
}

/// `dst (r×c) = op(a)·b` helpers on column-major slices.
///
/// `dst (ca×cb) = aᵀ b`, computed as `dstᵀ = bᵀ a` and transposed: faer
/// packs a transposed left operand before multiplying, and in the
/// re-orthogonalisation `a` is a chunk of the basis (`n × 32`, 1.3 MB on a
/// camel frame) while `b` is the block (`n × 8`); packing `bᵀ` instead
/// moves a quarter of the bytes (the packing of `aᵀ` was a tenth of a
/// camel call; 3–4 ms saved of about 90).
fn gemm_tn(dst: &mut [f64], a: &[f64], b: &[f64], n: usize, ca: usize, cb: usize) {
    let mut t = vec![0.0; ca * cb];
    {
        let a = MatRef::from_column_major_slice(a, n, ca);
        let b = MatRef::from_column_major_slice(b, n, cb);
        let d = MatMut::from_column_major_slice_mut(&mut t, cb, ca);
        matmul(d, Accum::Replace, b.transpose(), a, 1.0, Par::Seq);
    }
    for i in 0..ca {
        for j in 0..cb {
            dst[i + j * ca] = t[j + i * cb];
        }
    }
}

fn gemm_nn_sub(dst: &mut [f64], a: &[f64], h: &[f64], n: usize, ca: usize, cb: usize) {
    // dst (n×cb) −= a (n×ca) · h (ca×cb)
    let a = MatRef::from_column_major_slice(a, n, ca);
    let h = MatRef::from_column_major_slice(h, ca, cb);
    let d = MatMut::from_column_major_slice_mut(dst, n, cb);
    matmul(d, Accum::Add, a, h, -1.0, Par::Seq);
}

fn gemm_nn(dst: &mut [f64], a: &[f64], h: &[f64], n: usize, ca: usize, cb: usize) {
    let a = MatRef::from_column_major_slice(a, n, ca);
    let h = MatRef::from_column_major_slice(h, ca, cb);
    let d = MatMut::from_column_major_slice_mut(dst, n, cb);
    matmul(d, Accum::Replace, a, h, 1.0, Par::Seq);
}

/// Whether the last steps of a solve for `cols` pairs of an `n`-vertex mesh
/// are worth a second thread ([`join_if`]): from about 50 pairs of a camel
/// frame (5,000 vertices) on. Measured in one process, alternated with a
/// one-thread tail: 100 pairs 0.88–0.97 of the one-thread time, 50 pairs
/// 0.94–1.0, 20 pairs 1.03–1.06 (the hand-off costs more than it saves).
fn worth_two_threads(n: usize, cols: usize) -> bool {
    n.saturating_mul(cols) >= 250_000
}

/// `rayon::join(a, b)` when `split`, else `a` then `b` on this thread.
/// Either way the same operations on the same data, so the same bits.
fn join_if<RA: Send, RB: Send>(
    split: bool,
    a: impl FnOnce() -> RA + Send,
    b: impl FnOnce() -> RB + Send,
) -> (RA, RB) {
    if split {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}

/// [`gemm_nn`] by halves of the rows on two threads (each half is the
/// same product, so the same bits, as on one).
fn gemm_nn_halves(dst: &mut [f64], a: &[f64], h: &[f64], n: usize, ca: usize, cb: usize) {
    let half = n / 2;
    let a = MatRef::from_column_major_slice(a, n, ca);
    let h = MatRef::from_column_major_slice(h, ca, cb);
    let d = MatMut::from_column_major_slice_mut(dst, n, cb);
    let (a0, a1) = a.split_at_row(half);
    let (d0, d1) = d.split_at_row_mut(half);
    join_if(
        worth_two_threads(n, cb),
        || matmul(d0, Accum::Replace, a0, h, 1.0, Par::Seq),
        || matmul(d1, Accum::Replace, a1, h, 1.0, Par::Seq),
    );
}

/// Orthogonalises the `b` columns of `u` (`n × b`) against the last two
/// blocks of the `m` columns of `q`, then (when `full`) against the older
/// ones (in the first two steps against all), with a second classical
/// Gram–Schmidt pass over all `m` when that cancelled much of a column, and
/// then among themselves (column-by-column classical Gram–Schmidt, a second
/// pass likewise). Returns the `b × b` upper-triangular `R` with
/// `u_in − Q H = U_out R`; vanishing columns are replaced by fresh
/// orthonormal ones with a zero column in `R`. `h` (`m × b`) receives the
/// projections `H = Qᵀ u_in`.
#[allow(clippy::too_many_arguments)]
fn orthonormalise(
    q: &[f64],
    m: usize,
    u: &mut [f64],
    b: usize,
    n: usize,
    h: &mut [f64],
    rng: &mut Lcg,
    full: bool,
) -> Vec<f64> {
    let original: Vec<f64> = u.chunks(n).map(norm).collect();
    // The columns' norms once projected against `Q` (each column keeps
    // them until its own turn in the Gram–Schmidt inside the block).
    let mut projected = original.clone();
    h.fill(0.0);
    if m > 0 {
        // Local block three-term step first (the large components along the
        // last two blocks), so that the test below sees only the loss of
        // orthogonality towards older blocks.
        let l0 = m.saturating_sub(2 * b);
        let ml = m - l0;
        let mut hl = vec![0.0; ml * b];
        gemm_tn(&mut hl, &q[l0 * n..m * n], u, n, ml, b);
        gemm_nn_sub(u, &q[l0 * n..m * n], &hl, n, ml, b);
        let before: Vec<f64> = u.chunks(n).map(norm).collect();
        projected.copy_from_slice(&before);
        let mut second = false;
        if full || m <= 2 * b {
            // The older blocks (the last two were just projected out), or
            // in the first steps a second pass over the whole short basis.
            let cols = if m <= 2 * b { m } else { l0 };
            project_out(q, cols, u, b, n, h, m);
            // "Twice is enough" (Kahan–Parlett): a second pass only when the
            // first one cancelled much of some column.
            for (p, c) in projected.iter_mut().zip(u.chunks(n)) {
                *p = norm(c);
            }
            second = projected.iter().zip(&before).any(|(&p, &nb)| p < 0.7 * nb);
        }
        if second {
            let mut h2 = vec![0.0; m * b];
            project_out(q, m, u, b, n, &mut h2, m);
            for (x, y) in h.iter_mut().zip(&h2) {
                *x += y;
            }
            for (p, c) in projected.iter_mut().zip(u.chunks(n)) {
                *p = norm(c);
            }
        }
        for c in 0..b {
            for r in 0..ml {
                h[(l0 + r) + c * m] += hl[r + c * ml];
            }
        }
    }
    let mut r = vec![0.0; b * b];
    for j in 0..b {
        let (done, rest) = u.split_at_mut(j * n);
        let col = &mut rest[..n];
        let before = projected[j];
        let mut after = before;
        if j > 0 {
            // Classical Gram–Schmidt against the earlier columns of the
            // block (as BLAS-2 faer products), a second pass only when the
            // first cancelled much of the column (Kahan–Parlett).
            let mut cbuf = [0.0f64; 64];
            let mut cvec;
            let c: &mut [f64] = if j <= 64 {
                &mut cbuf[..j]
            } else {
                cvec = vec![0.0; j];
                &mut cvec
            };
            let mut reference = before;
            for _pass in 0..2 {
                gemm_tn(c, &done[..j * n], col, n, j, 1);
                gemm_nn_sub(col, &done[..j * n], c, n, j, 1);
                for (i, ci) in c.iter().enumerate() {
                    r[i + j * b] += ci;
                }
                after = norm(col);
                if after >= 0.7 * reference {
                    break;
                }
                reference = after;
            }
        }
        if after > 1e-10 * before.max(original[j]) && after > 0.0 {
            r[j + j * b] = after;
            for x in col.iter_mut() {
                *x /= after;
            }
        } else {
            // Deflation: a fresh random direction orthogonal to everything.
            r[j + j * b] = 0.0;
            loop {
                for x in col.iter_mut() {
                    *x = rng.next();
                }
                for _ in 0..2 {
                    if m > 0 {
                        let mut c = vec![0.0; m];
                        gemm_tn(&mut c, &q[..n * m], col, n, m, 1);
                        gemm_nn_sub(col, &q[..n * m], &c, n, m, 1);
                    }
                    for i in 0..j {
                        let qi = &done[i * n..(i + 1) * n];
                        let c = dot(qi, col);
                        for (x, y) in col.iter_mut().zip(qi) {
                            *x -= c * y;
                        }
                    }
                }
                let nn = norm(col);
                if nn > 1e-3 {
                    for x in col.iter_mut() {
                        *x /= nn;
                    }
                    break;
                }
            }
        }
    }
    r
}

/// One block Lanczos run. Returns the `n_found ≥ k` lowest converged Ritz
/// pairs (the vectors in φ-space; the values are recomputed from them in
/// [`finish`]).
fn solve_once(
    ctx: &Context<'_>,
    chol: &Cholesky,
    k: usize,
    block: usize,
    opts: &EigenOptions,
    sigma: f64,
) -> Result<Ritz, SpectralError> {
    let n = ctx.mass.len();
    let want = (k + (k / 5).max(10)).min(n - 1);
    let need = (k + 1).min(n - 1).max(k);
    let b = block;
    let max_m = (opts.max_iterations.saturating_mul(b)).min(n.saturating_sub(2 * b) / b * b);
    if n <= 600 || max_m < 2 * want + 2 * b {
        return dense_solve(ctx, want);
    }
    let mut rng = Lcg(opts.seed);
    // The Lanczos vectors live in the factor's ordering (every step but
    // the solves is invariant under a permutation of the rows), so that
    // the solves read and write them in order; the Ritz vectors are put
    // back in the mesh's order at the end.
    let order: Vec<usize> = match chol.ordering() {
        Some(o) => o.iter().map(|&i| i as usize).collect(),
        None => (0..n).collect(),
    };
    let sqrt_m: Vec<f64> = order.iter().map(|&r| ctx.sqrt_m[r]).collect();
    let inv_sqrt_m: Vec<f64> = order.iter().map(|&r| ctx.inv_sqrt_m[r]).collect();
    let ordered = Ordered {
        order: &order,
        inv_sqrt_m: &inv_sqrt_m,
    };
    // Rayleigh–Ritz checks: the first once the basis holds
    // `want + 49 ln(want) − 77` vectors with the interior shift (σ < 0),
    // `8/3 · want + 64` with a shift below the spectrum (where the camel
    // frames of scene 1 converge for k = 20, 50, 100 (and 200 with the
    // interior shift), with a block to spare), then by linear extrapolation
    // of the converged count.
    let first = if sigma < 0.0 {
        let w = want as f64;
        (w + 49.0 * w.ln() - 77.0).max(0.0) as usize
    } else {
        8 * want / 3 + 64
    };
    let mut next_check = first.div_ceil(b).max(2);
    // The basis is reserved up to the next check, not up to `max_m`: a
    // reservation that large is mapped afresh on every call, and faulting
    // its pages in cost 15 % of a call; one this size is reused from the
    // heap by the next call.
    let columns_by = |check: usize| (check + 1).saturating_mul(b).min(max_m + b);
    let mut q: Vec<f64> = Vec::with_capacity(n * columns_by(next_check));
    // The start block is drawn in the mesh's order (the same numbers as
    // before the reordering) and then permuted.
    let drawn: Vec<f64> = (0..n * b).map(|_| rng.next()).collect();
    let mut u = vec![0.0; n * b];
    for (col, src) in u.chunks_mut(n).zip(drawn.chunks(n)) {
        for (x, &r) in col.iter_mut().zip(&order) {
            *x = src[r];
        }
    }
    let mut h = vec![0.0; 0];
    orthonormalise(&q, 0, &mut u, b, n, &mut h, &mut rng, true);
    q.extend_from_slice(&u);
    // Band of the block tridiagonal: a[j] (b×b), bsub[j] (b×b upper triangular).
    let mut a_blocks: Vec<Vec<f64>> = Vec::new();
    let mut b_blocks: Vec<Vec<f64>> = Vec::new();
    let mut steps = 0usize;
    let mut last_check: Option<(usize, usize)> = None;
    let mut scratch = Vec::new();
    loop {
        let m = q.len() / n; // columns so far, the last block is Q_j
        let j0 = m - b;
        // U = T Q_j = M^{1/2} A^{-1} M^{1/2} Q_j, formed in place as the
        // next block of the basis (within its reservation).
        q.resize(n * (m + b), 0.0);
        let (basis, u) = q.split_at_mut(m * n);
        chol.solve_scaled_block_ordered(&basis[j0 * n..], u, b, &sqrt_m, &mut scratch);
        h.resize(m * b, 0.0);
        let r = orthonormalise(basis, m, u, b, n, &mut h, &mut rng, steps % 2 == 1);
        // A_j = symmetric part of the projection on Q_j.
        let mut aj = vec![0.0; b * b];
        for c in 0..b {
            for rr in 0..b {
                aj[rr + c * b] = 0.5 * (h[(j0 + rr) + c * m] + h[(j0 + c) + rr * m]);
            }
        }
        a_blocks.push(aj);
        b_blocks.push(r);
        steps += 1;
        let m_done = a_blocks.len() * b;
        if steps >= next_check || m_done + b > max_m {
            let (conv, vecs, n_conv) =
                rayleigh_ritz(&ordered, &q, &a_blocks, &b_blocks, b, n, need, want, opts.tol, sigma)?;
            if let (true, Some(ritz)) = (conv, vecs) {
                return Ok(ritz);
            }
            if m_done + b > max_m {
                let converged = n_conv.min(k);
                return Err(SpectralError::NotConverged {
                    converged,
                    k,
                    iterations: steps,
                });
            }
            let grow = match last_check {
                Some((s0, c0)) if n_conv > c0 => {
                    let slope = (n_conv - c0) as f64 / (steps - s0) as f64;
                    (((need - n_conv) as f64 / slope).ceil() as usize).clamp(1, steps / 2 + 1)
                }
                _ => (steps / 6).max(2),
            };
            last_check = Some((steps, n_conv));
            next_check = steps + grow;
            q.reserve_exact((n * columns_by(next_check)).saturating_sub(q.len()));
        }
    }
}

/// The factor's ordering of the Lanczos vectors' rows (row `k` is vertex
/// `order[k]`) and `M^{-1/2}` in that ordering.
struct Ordered<'a> {
    order: &'a [usize],
    inv_sqrt_m: &'a [f64],
}

/// `(converged, Some(the pairs) when converged, n_conv)`.
type RitzCheck = (bool, Option<Ritz>, usize);

/// Ritz pairs: the vectors `Φ` (`n × count`, mesh order) and their values
/// λ (ascending, `count` of them).
type Ritz = (Vec<f64>, Vec<f64>);

/// Rayleigh–Ritz on the current block tridiagonal matrix. Returns whether
/// the lowest `need` are converged and, if so, the φ-space Ritz vectors of
/// those pairs, extended through a cluster at their end and one beyond
/// (within the lowest `want`, as far as they are converged).
#[allow(clippy::too_many_arguments)]
fn rayleigh_ritz(
    ordered: &Ordered<'_>,
    q: &[f64],
    a_blocks: &[Vec<f64>],
    b_blocks: &[Vec<f64>],
    b: usize,
    n: usize,
    need: usize,
    want: usize,
    tol: f64,
    sigma: f64,
) -> Result<RitzCheck, SpectralError> {
    let s = a_blocks.len();
    let m = s * b;
    // The band of T; its eigenvalues (ascending), and the eigenvectors of
    // only the wanted ones, largest θ (lowest λ) first, by inverse iteration.
    let mut band = vec![0.0; (b + 1) * m];
    for (j, aj) in a_blocks.iter().enumerate() {
        for c in 0..b {
            for r in c..b {
                band[(r - c) + (j * b + c) * (b + 1)] = aj[r + c * b];
            }
        }
        if j + 1 < s {
            // B_j is upper triangular: T[(j+1)b + r, jb + c] for r ≤ c.
            let bj = &b_blocks[j];
            for c in 0..b {
                for r in 0..=c {
                    band[(b + r - c) + (j * b + c) * (b + 1)] = bj[r + c * b];
                }
            }
        }
    }
    let theta = band_eigenvalues(&band, m, b).ok_or_else(|| {
        SpectralError::Factorization("the tridiagonal QL iteration did not converge".into())
    })?;
    let t_norm = theta.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let blast = &b_blocks[s - 1];
    // The pairs to return: the lowest `need`, extended through any cluster
    // (relative gaps ≤ 1e-3 in 1/θ = λ + σ) plus one beyond its gap, for
    // the count check. The Ritz values decide it, so that only those
    // vectors are computed; they are taken in order while converged.
    let lambda = |th: f64| 1.0 / th - sigma;
    let floor = -1e-6 * sigma.abs();
    let mut sel: Vec<usize> = (0..m).filter(|&i| theta[i] != 0.0 && lambda(theta[i]) >= floor).collect();
    sel.sort_by(|&i, &j| lambda(theta[i]).total_cmp(&lambda(theta[j])));
    let lam = |c: usize| lambda(theta[sel[c]]);
    let available = want.min(sel.len());
    let mut n_out = need.min(available);
    while n_out < available && lam(n_out) - lam(n_out - 1) <= 1e-3 * lam(n_out).abs() {
        n_out += 1;
    }
    let target = (n_out + 1).min(available);
    // The vectors of `sel[range]` while converged (the residual of a Ritz
    // pair is `‖B_last s_last‖`): the vectors and how many converged.
    let converged_vectors = |range: std::ops::Range<usize>| {
        let mut inverse = InverseIteration::new(&band, m, b, t_norm);
        let mut n_ok = 0usize;
        for &idx in &sel[range] {
            let th = theta[idx];
            let col = inverse.vector(th);
            let last = &col[(s - 1) * b..s * b];
            let mut e2 = 0.0;
            for r in 0..b {
                let mut x = 0.0;
                for c in 0..b {
                    x += blast[r + c * b] * last[c];
                }
                e2 += x * x;
            }
            if e2.sqrt() <= tol * th.abs() {
                n_ok += 1;
            } else {
                break;
            }
        }
        let mut v = inverse.into_vectors();
        v.truncate(m * n_ok);
        (v, n_ok)
    };
    // The two halves on the two cores, split where no cluster spans the
    // halves (each half orthogonalises within its own clusters; the result
    // does not depend on which thread runs which half).
    let gap = InverseIteration::cluster_gap(t_norm);
    let mut half = target / 2;
    while half > 0 && half < target && (theta[sel[half]] - theta[sel[half - 1]]).abs() <= gap {
        half += 1;
    }
    // On one thread the second half is computed only when the first
    // converged throughout (as the pairs were taken in order while converged).
    let first = || converged_vectors(0..half);
    let second = || converged_vectors(half..target);
    let ((mut ssel, n_first), rest) = if worth_two_threads(n, target) {
        let (a, b) = rayon::join(first, second);
        (a, Some(b))
    } else {
        let a = first();
        let b = (a.1 == half).then(second);
        (a, b)
    };
    let n_conv = match rest {
        Some((second, n_second)) if n_first == half => {
            ssel.extend_from_slice(&second);
            half + n_second
        }
        _ => n_first,
    };
    if n_conv < need {
        return Ok((false, None, n_conv));
    }
    // Ritz vectors Y = Q_m S_sel, φ = M^{-1/2} y, in the mesh's order.
    let mut phi = vec![0.0; n * n_conv];
    gemm_nn_halves(&mut phi, &q[..n * m], &ssel, n, m, n_conv);
    let to_mesh_order = |cols: &mut [f64]| {
        let mut y = vec![0.0; n];
        for col in cols.chunks_mut(n) {
            y.copy_from_slice(col);
            for ((&v, &s), &r) in y.iter().zip(ordered.inv_sqrt_m).zip(ordered.order) {
                col[r] = v * s;
            }
        }
    };
    let (phi0, phi1) = phi.split_at_mut(n * (n_conv / 2));
    join_if(worth_two_threads(n, n_conv), || to_mesh_order(phi0), || to_mesh_order(phi1));
    let values: Vec<f64> = (0..n_conv).map(lam).collect();
    Ok((true, Some((phi, values)), n_conv))
}

/// Dense fallback for small problems: the full eigendecomposition of
/// `M^{-1/2} K M^{-1/2}`; returns the lowest `want + 1` (or all) pairs.
fn dense_solve(ctx: &Context<'_>, want: usize) -> Result<Ritz, SpectralError> {
    let n = ctx.mass.len();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        let (cols, vals) = ctx.w.row(i);
        for (&j, &v) in cols.iter().zip(vals) {
            let j = j as usize;
            a[i + j * n] = -v * ctx.inv_sqrt_m[i] * ctx.inv_sqrt_m[j];
        }
    }
    // Exact symmetrisation against rounding asymmetry of the input.
    for j in 0..n {
        for i in 0..j {
            let s = 0.5 * (a[i + j * n] + a[j + i * n]);
            a[i + j * n] = s;
            a[j + i * n] = s;
        }
    }
    let (vals, vecs) = sym_eig(&a, n)?;
    let cnt = (want + 1).min(n);
    let values = vals[..cnt].to_vec();
    let mut phi = vecs[..n * cnt].to_vec();
    for col in phi.chunks_mut(n) {
        for (x, s) in col.iter_mut().zip(&ctx.inv_sqrt_m) {
            *x *= s;
        }
    }
    Ok((phi, values))
}

/// [`finish`] under the best SIMD instruction set of the machine (runtime
/// dispatch: the same operations in the same order, so the same bits).
struct Finish<'a, 'b> {
    ctx: &'a Context<'b>,
    phi: Vec<f64>,
    cnt: usize,
}

impl faer::traits::pulp::WithSimd for Finish<'_, '_> {
    type Output = Eigenpairs;

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) -> Eigenpairs {
        finish(self.ctx, self.phi, self.cnt)
    }
}

/// Rayleigh quotients, sorting, canonical bases, residuals.
#[inline(always)]
fn finish(ctx: &Context<'_>, mut phi: Vec<f64>, cnt: usize) -> Eigenpairs {
    let n = ctx.mass.len();
    // WΦ once; it is rotated / flipped along with Φ below (W(ΦG) = (WΦ)G).
    let mut wphi = spmm(ctx.w, &phi, n, cnt);
    let mass = ctx.mass;
    let rq = |v: &[f64], wv: &[f64]| -> f64 {
        let den = sum_in_order([v, mass], |[x, m]| x * x * m);
        -dot(v, wv) / den
    };
    let values: Vec<f64> = phi
        .chunks(n)
        .zip(wphi.chunks(n))
        .map(|(v, wv)| rq(v, wv))
        .collect();
    // Sort ascending (stable, ties by original position).
    let mut order: Vec<usize> = (0..cnt).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]).then(i.cmp(&j)));
    // (The Ritz values come sorted almost always: then nothing moves.)
    if order.iter().enumerate().any(|(c, &o)| c != o) {
        let mut sorted = vec![0.0; n * cnt];
        let mut wsorted = vec![0.0; n * cnt];
        for (c, &o) in order.iter().enumerate() {
            sorted[c * n..(c + 1) * n].copy_from_slice(&phi[o * n..(o + 1) * n]);
            wsorted[c * n..(c + 1) * n].copy_from_slice(&wphi[o * n..(o + 1) * n]);
        }
        phi = sorted;
        wphi = wsorted;
    }
    let mut values: Vec<f64> = order.iter().map(|&o| values[o]).collect();

    // Clusters and canonical bases.
    let top = values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let mut start = 0;
    while start < cnt {
        let mut end = start + 1;
        while end < cnt
            && values[end] - values[end - 1]
                <= 1e-8 * values[end].abs().max(values[end - 1].abs()) + 1e-12 * top
        {
            end += 1;
        }
        let c = end - start;
        if c == 1 {
            if fix_sign(&mut phi[start * n..(start + 1) * n], ctx.mass) {
                for x in &mut wphi[start * n..(start + 1) * n] {
                    *x = -*x;
                }
            }
        } else {
            let g = canonical_cluster(&mut phi[start * n..end * n], n, c);
            let mut out = vec![0.0; n * c];
            gemm_nn(&mut out, &wphi[start * n..end * n], &g, n, c, c);
            wphi[start * n..end * n].copy_from_slice(&out);
            for j in start..end {
                values[j] = rq(&phi[j * n..(j + 1) * n], &wphi[j * n..(j + 1) * n]);
            }
        }
        start = end;
    }

    let residuals: Vec<f64> = (0..cnt)
        .map(|c| {
            let v = &phi[c * n..(c + 1) * n];
            let wv = &wphi[c * n..(c + 1) * n];
            let lam = values[c];
            let isq = &ctx.inv_sqrt_m;
            let r2 = sum_in_order([wv, v, mass, isq], |[w, x, m, s]| {
                let r = (w + lam * m * x) * s;
                r * r
            });
            let vm = sum_in_order([v, mass], |[x, m]| x * x * m);
            r2.sqrt() / ((ctx.k_norm + lam.abs()) * vm.sqrt())
        })
        .collect();
    Eigenpairs {
        values,
        vectors: phi,
        n,
        k: cnt,
        mass: ctx.mass.to_vec(),
        residuals,
    }
}

/// `W X` for the `c` columns of `x` (`n × c` column-major), by groups of
/// [`SPMM_LANES`] columns: each group is interleaved row by row (320 KB on
/// a camel frame, which stays in L2 while it is gathered from) and one
/// pass over `W` updates all its lanes per entry. Each entry is the same
/// sum, in the same order, as a row-by-row product of its column.
#[inline(always)]
fn spmm(w: &CsrMatrix, x: &[f64], n: usize, c: usize) -> Vec<f64> {
    const L: usize = SPMM_LANES;
    let rp = w.row_ptr();
    let ci = w.col_idx();
    let va = w.values();
    let mut y = vec![0.0; n * c];
    let mut xt = vec![[0.0f64; L]; n];
    let mut yt = vec![[0.0f64; L]; n];
    let mut g0 = 0;
    while g0 < c {
        let lanes = L.min(c - g0);
        for (l, col) in x[g0 * n..(g0 + lanes) * n].chunks(n).enumerate() {
            for (row, &v) in xt.iter_mut().zip(col) {
                row[l] = v;
            }
        }
        for (i, out) in yt.iter_mut().enumerate() {
            let mut acc = [0.0f64; L];
            for (&j, &v) in ci[rp[i]..rp[i + 1]].iter().zip(&va[rp[i]..rp[i + 1]]) {
                let xr = &xt[j as usize];
                for l in 0..L {
                    acc[l] += v * xr[l];
                }
            }
            *out = acc;
        }
        for (l, col) in y[g0 * n..(g0 + lanes) * n].chunks_mut(n).enumerate() {
            for (v, row) in col.iter_mut().zip(&yt) {
                *v = row[l];
            }
        }
        g0 += lanes;
    }
    y
}

/// Columns per group of [`spmm`].
const SPMM_LANES: usize = 8;

impl Eigenpairs {
    fn truncate(&mut self, k: usize) {
        self.values.truncate(k);
        self.vectors.truncate(k * self.n);
        self.residuals.truncate(k);
        self.k = k;
    }
}

/// Index of the largest `|v_i|`, ties within a relative `1e-6` to the lowest index.
#[inline(always)]
fn argmax_abs(v: &[f64]) -> usize {
    // The largest magnitude by eight partial maxima (a maximum does not
    // depend on the order it is taken in).
    let mut part = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for (p, x) in part.iter_mut().zip(c) {
            *p = p.max(x.abs());
        }
    }
    let mx = tail
        .iter()
        .fold(part.iter().fold(0.0f64, |a, &p| a.max(p)), |a, x| a.max(x.abs()));
    v.iter()
        .position(|x| x.abs() >= mx * (1.0 - 1e-6))
        .unwrap_or(0)
}

/// Applies the sign rule to a simple eigenvector; returns whether it flipped.
#[inline(always)]
fn fix_sign(v: &mut [f64], mass: &[f64]) -> bool {
    let s = sum_in_order([v, mass], |[x, m]| x * m);
    let sa = sum_in_order([v, mass], |[x, m]| x.abs() * m);
    let flip = if s.abs() > 1e-6 * sa {
        s < 0.0
    } else {
        v[argmax_abs(v)] < 0.0
    };
    if flip {
        for x in v.iter_mut() {
            *x = -*x;
        }
    }
    flip
}

/// Rotates the `c` M-orthonormal columns of `block` (`n × c`) to the
/// canonical basis of their span (module doc) by an orthogonal `c × c`
/// rotation `G` (so M-orthonormality is kept), which is returned.
fn canonical_cluster(block: &mut [f64], n: usize, c: usize) -> Vec<f64> {
    // Greedy pivoted QR on the rows of the block (c columns): pick the row of
    // largest remaining norm, project it out of every row, repeat.
    let mut work = block.to_vec(); // n × c column-major
    let mut rows = Vec::with_capacity(c);
    for _ in 0..c {
        let norms: Vec<f64> = (0..n)
            .map(|i| {
                if rows.contains(&i) {
                    0.0
                } else {
                    (0..c).map(|j| work[i + j * n].powi(2)).sum::<f64>()
                }
            })
            .collect();
        let p = argmax_abs(&norms);
        rows.push(p);
        let pr: Vec<f64> = (0..c).map(|j| work[p + j * n]).collect();
        let pn = norm(&pr);
        if pn == 0.0 {
            continue;
        }
        let dir: Vec<f64> = pr.iter().map(|x| x / pn).collect();
        for i in 0..n {
            let d: f64 = (0..c).map(|j| work[i + j * n] * dir[j]).sum();
            for j in 0..c {
                work[i + j * n] -= d * dir[j];
            }
        }
    }
    // S = block[rows, :] (c × c); QR of Sᵀ = G R (Householder-free: MGS on
    // the columns of Sᵀ, i.e. the selected rows), then block ← block · G.
    // Columns of G: Gram–Schmidt of the selected rows (as vectors in ℝᶜ).
    let mut g = vec![0.0; c * c]; // c × c column-major, columns orthonormal
    for (t, &p) in rows.iter().enumerate() {
        let mut v: Vec<f64> = (0..c).map(|j| block[p + j * n]).collect();
        for _ in 0..2 {
            for s in 0..t {
                let gs = &g[s * c..(s + 1) * c];
                let d = dot(gs, &v);
                for (x, y) in v.iter_mut().zip(gs) {
                    *x -= d * y;
                }
            }
        }
        let mut nv = norm(&v);
        if nv < 1e-12 {
            // Degenerate selection: complete with a canonical unit vector.
            for e in 0..c {
                v = vec![0.0; c];
                v[e] = 1.0;
                for _ in 0..2 {
                    for s in 0..t {
                        let gs = &g[s * c..(s + 1) * c];
                        let d = dot(gs, &v);
                        for (x, y) in v.iter_mut().zip(gs) {
                            *x -= d * y;
                        }
                    }
                }
                nv = norm(&v);
                if nv > 0.5 {
                    break;
                }
            }
        }
        for (s, x) in v.iter().enumerate() {
            g[s + t * c] = x / nv;
        }
    }
    let mut out = vec![0.0; n * c];
    gemm_nn(&mut out, block, &g, n, c, c);
    block.copy_from_slice(&out);
    g
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::shapes::icosphere;

    #[test]
    fn spmm_is_the_row_by_row_product() {
        let mesh = icosphere(2, 1.0);
        let (w, _) = laplacian_and_mass(&mesh);
        let n = w.n_rows();
        let mut rng = Lcg(7);
        // Fewer columns than a group, a whole group, and a ragged last group.
        for c in [1usize, 3, SPMM_LANES, 2 * SPMM_LANES + 3] {
            let x: Vec<f64> = (0..n * c).map(|_| rng.next()).collect();
            let y = spmm(&w, &x, n, c);
            for (xc, yc) in x.chunks(n).zip(y.chunks(n)) {
                for (i, &yi) in yc.iter().enumerate() {
                    let (cols, vals) = w.row(i);
                    let mut s = 0.0;
                    for (&j, &v) in cols.iter().zip(vals) {
                        s += v * xc[j as usize];
                    }
                    assert_eq!(yi.to_bits(), s.to_bits(), "row {i} of {c} columns");
                }
            }
        }
    }

    #[test]
    fn the_interior_shift_has_about_three_fifths_of_the_wanted_pairs_below_it() {
        // A sphere (Weyl's estimate is good) and a flattened ellipsoid
        // (its low eigenvalues are far from Weyl's): the inertia steers the
        // shift into the band either way.
        let round = icosphere(3, 1.0);
        let mut flat = round.clone();
        let squashed: Vec<[f64; 3]> = flat.vertices().iter().map(|p| [4.0 * p[0], p[1], 0.2 * p[2]]).collect();
        flat = TriMesh::new(squashed, flat.faces().to_vec()).unwrap();
        for (name, mesh) in [("sphere", round), ("ellipsoid", flat)] {
            let (w, mass) = laplacian_and_mass(&mesh);
            let area: f64 = mass.iter().sum();
            for k in [5usize, 30, 100] {
                let (chol, _, sigma) = interior_shift(&w, &mass, area, k).unwrap();
                assert!(sigma < 0.0);
                let kf = k as f64;
                let count = chol.negative_count() as f64;
                assert!(count >= 0.5 * kf && count <= 0.7 * kf + 1.0, "{name}, k = {k}: {count} below −σ = {}", -sigma);
                assert_eq!(count_below(&w, &mass, -sigma).unwrap() as f64, count);
            }
        }
    }

    #[test]
    fn argmax_ties_go_to_lowest_index() {
        assert_eq!(argmax_abs(&[0.1, -0.5, 0.5, 0.2]), 1);
        assert_eq!(argmax_abs(&[0.1, -0.5, 0.5000001, 0.2]), 1);
        assert_eq!(argmax_abs(&[0.1, -0.5, 0.6, 0.2]), 2);
    }

    #[test]
    fn sign_rule() {
        let m = [1.0, 1.0, 1.0];
        let mut v = [-1.0, -2.0, -0.5];
        fix_sign(&mut v, &m);
        assert_eq!(v, [1.0, 2.0, 0.5]);
        // Zero weighted sum: largest entry (first of the tie) positive.
        let mut v = [1.0, -1.0, 0.0];
        fix_sign(&mut v, &m);
        assert_eq!(v, [1.0, -1.0, 0.0]);
        let mut v = [-1.0, 1.0, 0.0];
        fix_sign(&mut v, &m);
        assert_eq!(v, [1.0, -1.0, 0.0]);
    }

    #[test]
    fn canonical_cluster_is_rotation_invariant() {
        // A 3-column orthonormal block and a rotated copy give the same canonical block.
        let n = 7;
        let mut rng = Lcg(3);
        let mut a: Vec<f64> = (0..n * 3).map(|_| rng.next()).collect();
        let mut h = Vec::new();
        orthonormalise(&[], 0, &mut a, 3, n, &mut h, &mut rng, true);
        let (c, s) = (0.6f64, 0.8f64);
        let rot = [c, s, 0.0, -s, c, 0.0, 0.0, 0.0, -1.0]; // column-major 3×3 orthogonal
        let mut b = vec![0.0; n * 3];
        gemm_nn(&mut b, &a, &rot, n, 3, 3);
        canonical_cluster(&mut a, n, 3);
        canonical_cluster(&mut b, n, 3);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-12);
        }
        // Still orthonormal.
        for i in 0..3 {
            for j in 0..3 {
                let d = dot(&a[i * n..(i + 1) * n], &a[j * n..(j + 1) * n]);
                assert!((d - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn dense_and_lanczos_paths_agree() {
        let mesh = icosphere(3, 1.0); // n = 642: Lanczos path
        let (w, m) = laplacian_and_mass(&mesh);
        let ctx = Context::new(&w, &m);
        let (phi, values) = dense_solve(&ctx, 20).unwrap();
        let cnt = values.len();
        let dense = finish(&ctx, phi, cnt);
        let lanczos = eigenpairs_of(&w, &m, 20, &EigenOptions::default()).unwrap();
        for j in 0..20 {
            assert!((dense.values[j] - lanczos.values[j]).abs() < 1e-9, "{j}");
        }
        // Block sizes that are not the interleaved width of the solves.
        for block_size in [5, 12] {
            let opts = EigenOptions {
                block_size,
                ..EigenOptions::default()
            };
            let lanczos = eigenpairs_of(&w, &m, 20, &opts).unwrap();
            for j in 0..20 {
                assert!(
                    (dense.values[j] - lanczos.values[j]).abs() < 1e-9,
                    "block {block_size}, {j}"
                );
            }
        }
    }
}
