//! The semi-implicit velocity operator and its solver.
//!
//! `𝒜 = ξM − ηW − θΔt s_max W + θΔt κ_max W M⁻¹ W − θΔt (E_shear + E_area) h W`
//! (spec "Time integration"; `W` negative semi-definite, `M` lumped) is
//! written here as `𝒜 = ξM + c₁W + c₂ W M⁻¹ W` with `c₁ ≤ 0`, `c₂ ≥ 0`.
//!
//! The fourth-order term makes `𝒜` a two-ring matrix whose Cholesky factor
//! is several times denser than a Laplacian's (on 2,562 vertices: 2.4·10⁵
//! factor entries, 4–20 ms per factorisation here). dynmesh never forms it.
//! With `W̃ = −W`, `α = −c₁`, `β = c₂`, the product of two one-ring matrices
//!
//! `P = (√ξ M + a W̃) M⁻¹ (√ξ M + b W̃) = ξM + √ξ(a + b) W̃ + ab W̃M⁻¹W̃`
//!
//! equals `𝒜` exactly when `a + b = α/√ξ` and `ab = β` have real roots
//! (`α² ≥ 4ξβ`); otherwise `a = b = √β` and, in the `M`-weighted
//! eigenbasis of `W̃` (eigenvalue `λ`), `P⁻¹𝒜` has eigenvalues
//! `(ξ + αλ + βλ²)/(√ξ + √βλ)² ∈ [½ + α/(4√(ξβ)), 1]`: a condition number
//! of at most 2. `𝒜V = b` is then solved by conjugate gradients
//! preconditioned with `P` (two one-ring Cholesky solves per iteration,
//! `𝒜` applied matrix-free as two one-ring products) to a relative residual
//! of [`CG_TOLERANCE`]: the solution of the spec's system, at a fraction of
//! the cost of factoring it. The three components are solved in one run
//! (interleaved columns: a triangular solve reads the factor once for all
//! of them), starting from the Galerkin solution in the span of the last
//! velocities (see [`VelocitySolver`]). The one-ring factors are
//! supernodal and ordered for two-thread triangular solves
//! (`Cholesky::factor_two_way`), the two factors of `P` are computed side
//! by side, and they reuse their symbolic analysis while the topology is
//! unchanged. After the first solve, a kept `P` is applied with its
//! factors rounded to single precision (`RoundedCholesky`: half the bytes
//! to read, arithmetic in double precision, exactly SPD factors of
//! matrices within about 10⁻⁷ of `S_a` and `S_b`): the preconditioner only
//! has to be close to `𝒜`, the residual is that of `𝒜` in double
//! precision.

use dynmesh_mesh::CsrMatrix;
use dynmesh_spectral::{Cholesky, RoundedCholesky, mass_plus_stiffness};
use rayon::prelude::*;

use crate::LabError;

/// Relative residual `‖b − 𝒜V‖ ≤ tol ‖b‖` of every column.
pub const CG_TOLERANCE: f64 = 1e-8;
/// A start vector whose part 𝒜-orthogonal to the earlier ones has less
/// than this share of its squared 𝒜-norm adds nothing and is dropped (the
/// Gram matrix of the start, in double precision, resolves shares down to
/// about 10⁻¹⁴).
const GALERKIN_DROP: f64 = 1e-13;

/// Rows per block of the Galerkin start's passes (a block of the basis and
/// its products stays in the first-level cache).
const GALERKIN_BLOCK: usize = 256;

/// Rows per block of the parallel operator products.
const APPLY_BLOCK: usize = 1024;

/// Iterations after which the solve is declared failed (the bound on the
/// condition number makes ~15 the most ever needed at the tolerance).
pub const MAX_CG_ITERATIONS: usize = 200;

/// Interleaved columns: `x[i][c]` is row `i` of column `c`.
type Lanes<const W: usize> = [f64; W];

/// `𝒜 = ξM + c₁W + c₂ W M⁻¹ W` on the current geometry, applied matrix-free.
#[derive(Debug, Clone, Copy)]
pub struct StiffOperator<'a> {
    /// Cotangent stiffness (negative semi-definite).
    pub w: &'a CsrMatrix,
    /// Lumped mass (vertex areas, > 0).
    pub mass: &'a [f64],
    /// Friction ξ.
    pub xi: f64,
    /// Coefficient of `W` (≤ 0: viscosity, implicit tension and elasticity).
    pub c1: f64,
    /// Coefficient of `W M⁻¹ W` (≥ 0: implicit bending).
    pub c2: f64,
}

impl StiffOperator<'_> {
    /// `y = 𝒜 x` for one column.
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        let n = self.mass.len();
        let wx = self.w.mul_vec(x);
        if self.c2 != 0.0 {
            let t: Vec<f64> = wx.iter().zip(self.mass).map(|(v, m)| v / m).collect();
            let wt = self.w.mul_vec(&t);
            for i in 0..n {
                y[i] = self.xi * self.mass[i] * x[i] + self.c1 * wx[i] + self.c2 * wt[i];
            }
        } else {
            for i in 0..n {
                y[i] = self.xi * self.mass[i] * x[i] + self.c1 * wx[i];
            }
        }
    }

    /// `𝒜u` for every `u` of `basis`, side by side (rayon).
    fn products<const W: usize>(&self, basis: &[&[Lanes<W>]]) -> Vec<Vec<Lanes<W>>> {
        basis
            .par_iter()
            .map(|u| {
                let (mut au, mut t) = (vec![[0.0; W]; u.len()], vec![[0.0; W]; u.len()]);
                self.apply_lanes(u, &mut au, &mut t, false);
                au
            })
            .collect()
    }

    /// `y = 𝒜 x` on interleaved columns (`t` is scratch), in two row
    /// passes, each a product by `W` and a row-wise update of the same
    /// block: `t = M⁻¹ W x`, then `y = ξ M x + c₁ M t + c₂ W t`
    /// (`W x = M t`); with `c₂ = 0`, `y = ξ M x + c₁ W x` in one. With
    /// `par`, blocks of rows side by side (rayon; the products of the
    /// conjugate-gradient iterations, which nothing else runs beside), every
    /// row computed as on one thread.
    fn apply_lanes<const W: usize>(&self, x: &[Lanes<W>], y: &mut [Lanes<W>], t: &mut [Lanes<W>], par: bool) {
        let (xi, c1, c2, mass) = (self.xi, self.c1, self.c2, self.mass);
        if c2 != 0.0 {
            for_blocks(t, par, |i0, tb| {
                spmv_rows(self.w, x, tb, i0);
                for (ti, m) in tb.iter_mut().zip(&mass[i0..]) {
                    for v in ti.iter_mut() {
                        *v /= m;
                    }
                }
            });
            let t = &*t;
            for_blocks(y, par, |i0, yb| {
                spmv_rows(self.w, t, yb, i0);
                for (o, yi) in yb.iter_mut().enumerate() {
                    let (i, m) = (i0 + o, mass[i0 + o]);
                    for c in 0..W {
                        yi[c] = xi * m * x[i][c] + c1 * m * t[i][c] + c2 * yi[c];
                    }
                }
            });
        } else {
            for_blocks(y, par, |i0, yb| {
                spmv_rows(self.w, x, yb, i0);
                for (o, yi) in yb.iter_mut().enumerate() {
                    let (i, m) = (i0 + o, mass[i0 + o]);
                    for c in 0..W {
                        yi[c] = xi * m * x[i][c] + c1 * yi[c];
                    }
                }
            });
        }
    }
}

/// `y = (W x)` on the rows `i0..i0 + y.len()`, interleaved columns.
#[inline(always)]
fn spmv_rows<const W: usize>(w: &CsrMatrix, x: &[Lanes<W>], y: &mut [Lanes<W>], i0: usize) {
    let (rp, ci, va) = (w.row_ptr(), w.col_idx(), w.values());
    for (o, yi) in y.iter_mut().enumerate() {
        let i = i0 + o;
        let mut acc = [0.0; W];
        for p in rp[i]..rp[i + 1] {
            let v = va[p];
            let xj = &x[ci[p] as usize];
            for c in 0..W {
                acc[c] += v * xj[c];
            }
        }
        *yi = acc;
    }
}

/// `f(i0, block)` for the blocks of [`APPLY_BLOCK`] rows of `out` (block
/// `block` starting at row `i0`), side by side with `par`, else as one block.
#[inline(always)]
fn for_blocks<const W: usize, F: Fn(usize, &mut [Lanes<W>]) + Sync>(out: &mut [Lanes<W>], par: bool, f: F) {
    if par {
        out.par_chunks_mut(APPLY_BLOCK).enumerate().for_each(|(j, b)| f(j * APPLY_BLOCK, b));
    } else {
        f(0, out);
    }
}

/// The product preconditioner `P = S_a M⁻¹ S_b` (see the module doc).
#[derive(Debug)]
struct Preconditioner {
    /// `S_a`'s factor (its symbolic analysis is reused by the next ones).
    sa: Cholesky,
    /// `S_b`'s factor; `None` when `S_b = S_a`, and dropped after the first
    /// solve when there are rounded factors ([`Preconditioner::release_exact`]).
    sb: Option<Cholesky>,
    /// `S_a`'s and (when it differs) `S_b`'s factors rounded to single
    /// precision (see the module doc), made after the first solve
    /// ([`Preconditioner::release_exact`]), which the solves of a kept
    /// preconditioner then read; `None` before, or when a factor is beyond
    /// the range of `f32`, and then the exact ones are read.
    rounded: Option<(RoundedCholesky, Option<RoundedCholesky>)>,
    mass: Vec<f64>,
    /// The coefficients it was built for.
    c1: f64,
    c2: f64,
}

impl Preconditioner {
    /// Whether it was built for (nearly) the coefficients of `op`: a kept
    /// preconditioner is only a good one for the same `Δt` and stiffness.
    fn fits(&self, op: &StiffOperator<'_>) -> bool {
        let close = |a: f64, b: f64| (a - b).abs() <= COEFFICIENT_TOLERANCE * a.abs().max(b.abs());
        self.sa.n() == op.mass.len() && close(self.c1, op.c1) && close(self.c2, op.c2)
    }

    /// Factors the preconditioner of `op`, on the symbolic analysis of
    /// `reuse` (the previous `S_a`'s factor) when the pattern is the same.
    fn new(op: &StiffOperator<'_>, reuse: Option<&Cholesky>) -> Result<Self, LabError> {
        let alpha = -op.c1;
        let beta = op.c2;
        let sxi = op.xi.sqrt();
        if beta == 0.0 {
            let s = mass_plus_stiffness(op.w, op.mass, op.xi, -alpha);
            let sa = factor(reuse, &s)?;
            return Ok(Self { sa, sb: None, rounded: None, mass: Vec::new(), c1: op.c1, c2: op.c2 });
        }
        let disc = alpha * alpha - 4.0 * op.xi * beta;
        let (a, b) = if disc >= 0.0 {
            let r = disc.sqrt();
            ((alpha + r) / (2.0 * sxi), (alpha - r) / (2.0 * sxi))
        } else {
            (beta.sqrt(), beta.sqrt())
        };
        let (sa, sb) = if a == b {
            (factor(reuse, &mass_plus_stiffness(op.w, op.mass, sxi, -a))?, None)
        } else if let Some(prev) = reuse {
            // Two numeric factorisations on one symbolic analysis, side by side.
            let (sa, sb) = rayon::join(
                || factor(Some(prev), &mass_plus_stiffness(op.w, op.mass, sxi, -a)),
                || factor(Some(prev), &mass_plus_stiffness(op.w, op.mass, sxi, -b)),
            );
            (sa?, Some(sb?))
        } else {
            let sa = factor(None, &mass_plus_stiffness(op.w, op.mass, sxi, -a))?;
            let sb = factor(Some(&sa), &mass_plus_stiffness(op.w, op.mass, sxi, -b))?;
            (sa, Some(sb))
        };
        Ok(Self { sa, sb, rounded: None, mass: op.mass.to_vec(), c1: op.c1, c2: op.c2 })
    }

    /// `z ← P⁻¹ z` on interleaved columns: by the factors themselves until
    /// [`Preconditioner::release_exact`] (the first solve after factoring,
    /// where `P` may be `𝒜` and `P⁻¹b` the solution), then by the rounded
    /// ones (a kept preconditioner, only close to the current `𝒜` anyway).
    fn apply<const W: usize>(&self, z: &mut [Lanes<W>], scratch: &mut Vec<Lanes<W>>) {
        match (self.rounded.as_ref(), self.mass.is_empty()) {
            (None, true) => self.sa.solve_lanes(z, scratch),
            (None, false) => self.sa.solve_lanes_then(self.sb.as_ref().unwrap_or(&self.sa), &self.mass, z, scratch),
            (Some((ra, _)), true) => ra.solve_lanes(z, scratch),
            (Some((ra, rb)), false) => ra.solve_lanes_then(rb.as_ref().unwrap_or(ra), &self.mass, z, scratch),
        }
    }

    /// After the first solve, the factors are rounded and the solves read
    /// the rounded ones: `S_b`'s exact factor is dropped (`S_a`'s stays, for
    /// its symbolic analysis), so that a kept preconditioner holds no more
    /// than two factors' worth of double-precision values. When a factor is
    /// beyond the range of `f32` nothing changes.
    fn release_exact(&mut self) {
        if self.rounded.is_none() {
            self.rounded = rounded(&self.sa, self.sb.as_ref());
            if self.rounded.is_some() {
                self.sb = None;
            }
        }
    }
}

/// The rounded factors of a preconditioner, when both are within the range
/// of `f32`.
fn rounded(sa: &Cholesky, sb: Option<&Cholesky>) -> Option<(RoundedCholesky, Option<RoundedCholesky>)> {
    let ra = sa.rounded()?;
    match sb {
        Some(sb) => Some((ra, Some(sb.rounded()?))),
        None => Some((ra, None)),
    }
}

/// The velocity `V` and the unit-pressure response `V_p` by rows
/// `[x, y, z, 0]` ([`VelocitySolver::solve_lanes`]).
pub type SolvedRows<'a> = (&'a [[f64; 4]], &'a [[f64; 4]]);

/// Solves the velocity systems `𝒜 V = b` (three columns) and the
/// unit-pressure response `𝒜 V_p = M n`.
///
/// The preconditioner is refactored after 5, then 10, then every
/// [`PRECONDITIONER_AGE`] solves,
/// when `Δt` or the stiffness coefficients change by more than
/// [`COEFFICIENT_TOLERANCE`], and when the topology changes; in between, the
/// kept factors of an earlier step still bound the condition number
/// closely, and the conjugate gradients always solve the current `𝒜` to
/// [`CG_TOLERANCE`]. The pressure response is used only for the change of
/// the pressure from the previous step (the flux condition that fixes the
/// pressure is met exactly with any response), so it is recomputed with
/// the preconditioner, in the same conjugate-gradient run as the velocity
/// (interleaved columns: a triangular solve costs about the same for one
/// column as for eight, its time going to reading the factor; the three
/// components are padded to four, and six columns to eight, which keeps
/// every row one or two whole SIMD vectors).
#[derive(Debug, Default)]
pub struct VelocitySolver {
    pre: Option<Preconditioner>,
    /// `V_p`, interleaved (x, y, z).
    pressure_response: Vec<Lanes<4>>,
    age: usize,
    /// Preconditioners built since the topology was set.
    refreshes: usize,
    /// The last [`VELOCITY_HISTORY`] velocities, interleaved (x, y, z),
    /// newest first: the next solve starts from the best combination of
    /// them (the Galerkin solution in their span, at least as good as any
    /// polynomial extrapolation of them).
    previous: Vec<Vec<Lanes<4>>>,
    /// One-ring factorisations so far.
    pub factorizations: u64,
    /// Solves so far.
    pub solves: u64,
    /// Conjugate-gradient iterations so far.
    pub iterations: u64,
}

/// Relative change of `c₁` or `c₂` (a new `Δt`, a new largest tension)
/// beyond which the preconditioner is rebuilt.
pub const COEFFICIENT_TOLERANCE: f64 = 0.05;

/// Velocities kept as the space of the next solve's start.
pub const VELOCITY_HISTORY: usize = 4;

/// Solves between refactorisations of the preconditioner.
pub const PRECONDITIONER_AGE: usize = 20;

impl VelocitySolver {
    /// Solves a preconditioner is kept: 5, 10, then [`PRECONDITIONER_AGE`].
    /// The first ones are built for the state a run starts from, which the
    /// flow leaves fastest.
    fn age_limit(&self) -> usize {
        (5usize << self.refreshes.saturating_sub(1).min(2)).min(PRECONDITIONER_AGE)
    }

    /// Forgets the factorisations and their symbolic analysis (topology change).
    pub fn invalidate(&mut self) {
        self.pre = None;
        self.refreshes = 0;
        self.pressure_response.clear();
        self.previous = Default::default();
    }

    /// Solves `𝒜 V = b` for `b` given by rows `[b_x, b_y, b_z, 0]` and
    /// returns `V` and the unit-pressure response `V_p` the same way (the
    /// fourth entry 0); `mn` is `M n` of the current geometry, by rows.
    /// Errors: [`LabError::Solver`] when a factorisation fails or the
    /// iterations do not converge.
    pub fn solve_lanes(
        &mut self,
        op: &StiffOperator<'_>,
        b: &[[f64; 4]],
        mn: &[[f64; 4]],
    ) -> Result<SolvedRows<'_>, LabError> {
        let n = op.mass.len();
        if b.len() != n || mn.len() != n {
            return Err(LabError::Internal(format!("{} and {} right-hand rows for {n} vertices", b.len(), mn.len())));
        }
        self.solves += 1;
        let fresh = match &self.pre {
            Some(p) => self.age >= self.age_limit() || !p.fits(op),
            None => true,
        };
        if fresh {
            // Only the old `S_a` factor is kept while the new ones are
            // computed (for its symbolic analysis).
            let reuse = self.pre.take().map(|p| p.sa).filter(|sa| sa.n() == n);
            let p = Preconditioner::new(op, reuse.as_ref())?;
            drop(reuse);
            self.factorizations += if p.sb.is_some() { 2 } else { 1 };
            self.refreshes += 1;
            self.pre = Some(p);
            self.age = 0;
        }
        self.age += 1;
        let pre = self.pre.as_ref().ok_or_else(|| LabError::Internal("no preconditioner".into()))?;
        let guesses: Vec<&Vec<Lanes<4>>> = self.previous.iter().filter(|v| v.len() == n).collect();
        let velocity = if fresh || self.pressure_response.len() != n {
            // Velocity and pressure response in one run; a new preconditioner
            // is worth trying as a start (`P⁻¹b` is exact when `P = 𝒜`).
            let rhs: Vec<Lanes<8>> =
                b.iter().zip(mn).map(|(v, p)| [v[0], v[1], v[2], 0.0, p[0], p[1], p[2], 0.0]).collect();
            let old_p = (self.pressure_response.len() == n).then_some(&self.pressure_response);
            let join = |v: &[Lanes<4>]| -> Vec<Lanes<8>> {
                (0..n)
                    .map(|i| {
                        let p = old_p.map_or([0.0; 4], |p| p[i]);
                        [v[i][0], v[i][1], v[i][2], 0.0, p[0], p[1], p[2], 0.0]
                    })
                    .collect()
            };
            let joined: Vec<Vec<Lanes<8>>> = guesses.iter().map(|g| join(g)).collect();
            let basis: Vec<&[Lanes<8>]> = joined.iter().map(Vec::as_slice).collect();
            let (x, it) = pcg_lanes(op, pre, &rhs, &basis, true)?;
            self.iterations += it as u64;
            self.pressure_response = x.iter().map(|l| [l[4], l[5], l[6], 0.0]).collect();
            x.iter().map(|l| [l[0], l[1], l[2], 0.0]).collect::<Vec<Lanes<4>>>()
        } else {
            let basis: Vec<&[Lanes<4>]> = guesses.iter().map(|g| g.as_slice()).collect();
            let (x, it) = pcg_lanes(op, pre, b, &basis, false)?;
            self.iterations += it as u64;
            x
        };
        if fresh && let Some(p) = self.pre.as_mut() {
            p.release_exact();
        }
        self.previous.insert(0, velocity);
        self.previous.truncate(VELOCITY_HISTORY);
        Ok((&self.previous[0], &self.pressure_response))
    }
}

/// Preconditioned conjugate gradients on the interleaved columns (each
/// column with its own step lengths) until every column has
/// `‖b − 𝒜x‖ ≤ CG_TOLERANCE ‖b‖`. Each column starts from the Galerkin
/// solution in the span of its columns of `basis` (the last solutions:
/// velocities change smoothly from step to step) and, with
/// `try_preconditioned` or an empty basis, of `P⁻¹b`.
/// Returns the solution and the iterations.
fn pcg_lanes<const W: usize>(
    op: &StiffOperator<'_>,
    pre: &Preconditioner,
    b: &[Lanes<W>],
    basis: &[&[Lanes<W>]],
    try_preconditioned: bool,
) -> Result<(Vec<Lanes<W>>, usize), LabError> {
    let mut scratch = Vec::new();
    let scratch = &mut scratch;
    let n = b.len();
    let bn = block_dots(b, b).map(f64::sqrt);
    let converged = |rn: Lanes<W>| (0..W).all(|c| rn[c].sqrt() <= CG_TOLERANCE * bn[c]);
    // The start: the Galerkin solution in the span of the basis (see
    // `galerkin_start`).
    let mut basis: Vec<&[Lanes<W>]> = basis.iter().copied().filter(|v| v.len() == n).collect();
    let preconditioned = (try_preconditioned || basis.is_empty()).then(|| {
        let mut x = b.to_vec();
        pre.apply(&mut x, scratch);
        x
    });
    basis.extend(preconditioned.as_deref());
    let products = op.products(&basis);
    let (mut x, mut r) = galerkin_start(&basis, &products, b);
    if converged(block_dots(&r, &r)) {
        return Ok((x, 0));
    }
    let mut z = r.clone();
    pre.apply(&mut z, scratch);
    let mut p = z.clone();
    let mut rz = block_dots(&r, &z);
    let mut ap = vec![[0.0; W]; n];
    let mut t = vec![[0.0; W]; n];
    for it in 1..=MAX_CG_ITERATIONS {
        op.apply_lanes(&p, &mut ap, &mut t, true);
        let pap = block_dots(&p, &ap);
        let alpha: Lanes<W> = std::array::from_fn(|c| if pap[c] > 0.0 { rz[c] / pap[c] } else { 0.0 });
        if (0..W).any(|c| pap[c] < 0.0 || pap[c].is_nan()) {
            return Err(LabError::Solver(format!("the velocity operator is not positive definite (pᵀ𝒜p = {pap:?})")));
        }
        // x += αp, r −= α𝒜p, z = r and ‖r‖² in one pass, by blocks.
        let rn = sum_blocks(
            x.par_chunks_mut(APPLY_BLOCK)
                .zip(r.par_chunks_mut(APPLY_BLOCK))
                .zip(z.par_chunks_mut(APPLY_BLOCK))
                .zip(p.par_chunks(APPLY_BLOCK).zip(ap.par_chunks(APPLY_BLOCK)))
                .map(|(((xs, rs), zs), (ps, aps))| {
                    let mut acc = [0.0; W];
                    for ((((xi, ri), zi), pi), api) in xs.iter_mut().zip(rs.iter_mut()).zip(zs.iter_mut()).zip(ps).zip(aps) {
                        for c in 0..W {
                            xi[c] += alpha[c] * pi[c];
                            ri[c] -= alpha[c] * api[c];
                            acc[c] += ri[c] * ri[c];
                        }
                        *zi = *ri;
                    }
                    acc
                })
                .collect(),
        );
        if converged(rn) {
            return Ok((x, it));
        }
        pre.apply(&mut z, scratch);
        let rz_new = block_dots(&r, &z);
        let beta: Lanes<W> = std::array::from_fn(|c| if rz[c] > 0.0 { rz_new[c] / rz[c] } else { 0.0 });
        rz = rz_new;
        p.par_chunks_mut(APPLY_BLOCK).zip(z.par_chunks(APPLY_BLOCK)).for_each(|(ps, zs)| {
            for (pi, zi) in ps.iter_mut().zip(zs) {
                for c in 0..W {
                    pi[c] = zi[c] + beta[c] * pi[c];
                }
            }
        });
    }
    Err(LabError::Solver(format!(
        "conjugate gradients did not reach a relative residual of {CG_TOLERANCE:e} in {MAX_CG_ITERATIONS} iterations"
    )))
}

/// `Σ_i x_i y_i` per lane, with four accumulators (independent chains of
/// additions).
fn dot_lanes<const W: usize>(x: &[Lanes<W>], y: &[Lanes<W>]) -> Lanes<W> {
    let mut acc = [[0.0f64; W]; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a4, b4) in xc.zip(yc) {
        for j in 0..4 {
            for l in 0..W {
                acc[j][l] += a4[j][l] * b4[j][l];
            }
        }
    }
    for (j, (a, b)) in xr.iter().zip(yr).enumerate() {
        for l in 0..W {
            acc[j][l] += a[l] * b[l];
        }
    }
    std::array::from_fn(|l| (acc[0][l] + acc[1][l]) + (acc[2][l] + acc[3][l]))
}

/// [`dot_lanes`] by blocks of [`APPLY_BLOCK`] rows side by side, summed in
/// block order (the same bits on any thread count).
fn block_dots<const W: usize>(x: &[Lanes<W>], y: &[Lanes<W>]) -> Lanes<W> {
    sum_blocks(x.par_chunks(APPLY_BLOCK).zip(y.par_chunks(APPLY_BLOCK)).map(|(xs, ys)| dot_lanes(xs, ys)).collect())
}

/// The sum, in order, of per-block partial sums.
fn sum_blocks<const W: usize>(blocks: Vec<Lanes<W>>) -> Lanes<W> {
    blocks.iter().fold([0.0; W], |mut s, b| {
        for c in 0..W {
            s[c] += b[c];
        }
        s
    })
}

/// The Galerkin solution `x = U y` of `𝒜x = b` in the span of the basis
/// `U` (per column: the 𝒜-orthogonal projection of the solution on it) and
/// its residual `r = b − 𝒜x`, from the products `products = 𝒜U`: the
/// Gram matrix `G = Uᵀ𝒜U` and `Uᵀb` in one pass, the small system
/// `G y = Uᵀb` by a Cholesky factorisation of the diagonally scaled `G`
/// that drops a vector whose pivot is below [`GALERKIN_DROP`] (it adds
/// nothing new to that column: it is nearly in the span of the earlier
/// ones), and `x`, `r` in a second pass. Two passes over the basis instead
/// of the many of a Gram–Schmidt orthogonalisation; the scaled pivots of
/// the velocity histories stay above 10⁻⁷, where `G` is accurate.
fn galerkin_start<const W: usize>(
    basis: &[&[Lanes<W>]],
    products: &[Vec<Lanes<W>>],
    b: &[Lanes<W>],
) -> (Vec<Lanes<W>>, Vec<Lanes<W>>) {
    let k = basis.len();
    let n = b.len();
    // g[p·k + q] = u_pᵀ 𝒜 u_q for p ≤ q; c[p] = u_pᵀ b: per block of rows
    // (fixed blocks, summed in order: the same bits on any thread count),
    // each entry a dot product with its accumulator in registers.
    let partial = |rows: std::ops::Range<usize>| -> (Vec<Lanes<W>>, Vec<Lanes<W>>) {
        let mut g = vec![[0.0f64; W]; k * k];
        let mut c = vec![[0.0f64; W]; k];
        for p in 0..k {
            let up = &basis[p][rows.clone()];
            for q in p..k {
                g[p * k + q] = dot_lanes(up, &products[q][rows.clone()]);
            }
            c[p] = dot_lanes(up, &b[rows.clone()]);
        }
        (g, c)
    };
    let blocks: Vec<_> = (0..n.div_ceil(GALERKIN_BLOCK))
        .into_par_iter()
        .map(|j| partial(j * GALERKIN_BLOCK..((j + 1) * GALERKIN_BLOCK).min(n)))
        .collect();
    let mut g = vec![[0.0f64; W]; k * k];
    let mut c = vec![[0.0f64; W]; k];
    for (gb, cb) in &blocks {
        for (s, t) in g.iter_mut().zip(gb).chain(c.iter_mut().zip(cb)) {
            for l in 0..W {
                s[l] += t[l];
            }
        }
    }
    // Per column: y = S (S G S)⁻¹ S c with S = diag(G)^(−1/2), dropped
    // vectors given y = 0.
    let mut y = vec![[0.0f64; W]; k];
    for l in 0..W {
        let scale: Vec<f64> = (0..k)
            .map(|p| {
                let d = g[p * k + p][l];
                if d > 0.0 && d.is_finite() { 1.0 / d.sqrt() } else { 0.0 }
            })
            .collect();
        let gs = |p: usize, q: usize| {
            let (p, q) = if p <= q { (p, q) } else { (q, p) };
            g[p * k + q][l] * scale[p] * scale[q]
        };
        // Lower-triangular factor, row by row; a dropped row stays zero.
        let mut f = vec![0.0f64; k * k];
        let mut kept = vec![false; k];
        for m in 0..k {
            if scale[m] == 0.0 {
                continue;
            }
            for q in 0..m {
                if kept[q] {
                    let s: f64 = (0..q).map(|j| f[m * k + j] * f[q * k + j]).sum();
                    f[m * k + q] = (gs(m, q) - s) / f[q * k + q];
                }
            }
            let pivot = gs(m, m) - (0..m).map(|j| f[m * k + j] * f[m * k + j]).sum::<f64>();
            if pivot > GALERKIN_DROP && pivot.is_finite() {
                f[m * k + m] = pivot.sqrt();
                kept[m] = true;
            } else {
                f[m * k..m * k + m].fill(0.0);
            }
        }
        let mut z = vec![0.0f64; k];
        for m in 0..k {
            if kept[m] {
                let s: f64 = (0..m).map(|j| f[m * k + j] * z[j]).sum();
                z[m] = (c[m][l] * scale[m] - s) / f[m * k + m];
            }
        }
        for m in (0..k).rev() {
            if kept[m] {
                let s: f64 = (m + 1..k).map(|j| f[j * k + m] * z[j]).sum();
                z[m] = (z[m] - s) / f[m * k + m];
                y[m][l] = z[m] * scale[m];
            }
        }
    }
    let mut x = vec![[0.0f64; W]; n];
    let mut r = b.to_vec();
    x.par_chunks_mut(GALERKIN_BLOCK).zip(r.par_chunks_mut(GALERKIN_BLOCK)).enumerate().for_each(|(j, (xs, rs))| {
        let i0 = j * GALERKIN_BLOCK;
        for (o, (xi, ri)) in xs.iter_mut().zip(rs.iter_mut()).enumerate() {
            let i = i0 + o;
            for p in 0..k {
                let (up, aup) = (&basis[p][i], &products[p][i]);
                for l in 0..W {
                    xi[l] += y[p][l] * up[l];
                    ri[l] -= y[p][l] * aup[l];
                }
            }
        }
    });
    (x, r)
}

/// Solves `(M + βW) x = b` (the screened systems of implicit diffusion,
/// `β = −Δt D`, with `M = diag(mass)` and `W` the cotangent stiffness) by
/// conjugate gradients with a Jacobi preconditioner, matrix-free, from `x`
/// as the initial guess, to `‖b − Ax‖ ≤ tol ‖b‖`. Each iteration is one
/// pass for the product (with `pᵀAp` beside it) and one for the updates
/// (with both dot products). Returns the iterations used, or `None` when
/// `max_iter` was not enough or `A` is not positive definite on the way
/// (the caller then factors `A`).
pub fn screened_cg(
    w: &CsrMatrix,
    mass: &[f64],
    beta: f64,
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    max_iter: usize,
) -> Option<usize> {
    let n = mass.len();
    if w.n_rows() != n || w.n_cols() != n || b.len() != n || x.len() != n {
        return None;
    }
    let diag: Vec<f64> = w.diagonal().iter().zip(mass).map(|(d, m)| m + beta * d).collect();
    if diag.iter().any(|d| !(*d > 0.0)) {
        return None;
    }
    let (rp, ci, va) = (w.row_ptr(), w.col_idx(), w.values());
    // y = A v; returns vᵀy.
    let apply = |v: &[f64], y: &mut [f64]| -> f64 {
        let mut vy = 0.0;
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = 0.0;
            for k in rp[i]..rp[i + 1] {
                s += va[k] * v[ci[k] as usize];
            }
            *yi = mass[i] * v[i] + beta * s;
            vy += v[i] * *yi;
        }
        vy
    };
    let bn = b.iter().map(|v| v * v).sum::<f64>().sqrt();
    if bn == 0.0 {
        x.iter_mut().for_each(|v| *v = 0.0);
        return Some(0);
    }
    let mut ap = vec![0.0; n];
    apply(x, &mut ap);
    let mut r: Vec<f64> = b.iter().zip(&ap).map(|(b, y)| b - y).collect();
    let mut z: Vec<f64> = r.iter().zip(&diag).map(|(r, d)| r / d).collect();
    let mut p = z.clone();
    let mut rz: f64 = r.iter().zip(&z).map(|(r, z)| r * z).sum();
    let mut rr: f64 = r.iter().map(|r| r * r).sum();
    for it in 0..=max_iter {
        if rr.sqrt() <= tol * bn {
            return Some(it);
        }
        if it == max_iter {
            break;
        }
        let pap = apply(&p, &mut ap);
        if !(pap > 0.0) {
            return None;
        }
        let alpha = rz / pap;
        let (mut rz_new, mut rr_new) = (0.0, 0.0);
        for i in 0..n {
            x[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
            z[i] = r[i] / diag[i];
            rz_new += r[i] * z[i];
            rr_new += r[i] * r[i];
        }
        let step = rz_new / rz;
        rz = rz_new;
        rr = rr_new;
        for (pi, zi) in p.iter_mut().zip(&z) {
            *pi = zi + step * *pi;
        }
    }
    None
}

/// Factors `a`, reusing the symbolic analysis of `previous` when the pattern
/// is the same.
pub fn factor(previous: Option<&Cholesky>, a: &CsrMatrix) -> Result<Cholesky, LabError> {
    let r = match previous {
        Some(c) => c.refactor(a),
        None => Cholesky::factor_two_way(a),
    };
    r.map_err(|e| LabError::Solver(e.to_string()))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::{laplacian_and_mass, shapes::icosphere};

    /// [`VelocitySolver::solve_lanes`] on `n × 3` column-major data.
    fn solve_columns(
        s: &mut VelocitySolver,
        op: &StiffOperator<'_>,
        b: &[f64],
        mn: &[f64],
    ) -> Result<(Vec<f64>, Vec<f64>), LabError> {
        let n = op.mass.len();
        let rows = |src: &[f64]| -> Vec<[f64; 4]> { (0..n).map(|i| [src[i], src[n + i], src[2 * n + i], 0.0]).collect() };
        let columns = |lanes: &[[f64; 4]]| -> Vec<f64> { (0..3 * n).map(|k| lanes[k % n][k / n]).collect() };
        let (v, vp) = s.solve_lanes(op, &rows(b), &rows(mn))?;
        Ok((columns(v), columns(vp)))
    }

    fn dense_operator(w: &CsrMatrix, mass: &[f64], xi: f64, c1: f64, c2: f64) -> Vec<Vec<f64>> {
        let wd = w.to_dense();
        let n = mass.len();
        let mut a = vec![vec![0.0; n]; n];
        for i in 0..n {
            for k in 0..n {
                let mut p = 0.0;
                for j in 0..n {
                    p += wd[i][j] * wd[j][k] / mass[j];
                }
                a[i][k] = if i == k { xi * mass[i] } else { 0.0 } + c1 * wd[i][k] + c2 * p;
            }
        }
        a
    }

    #[test]
    fn matrix_free_operator_is_the_spec_matrix() {
        let m = icosphere(2, 1.0);
        let (w, mass) = laplacian_and_mass(&m);
        let op = StiffOperator { w: &w, mass: &mass, xi: 1.3, c1: -0.02, c2: 3e-4 };
        let a = dense_operator(&w, &mass, 1.3, -0.02, 3e-4);
        let n = mass.len();
        let x: Vec<f64> = (0..n).map(|i| (0.37 * i as f64).sin()).collect();
        let mut y = vec![0.0; n];
        op.apply(&x, &mut y);
        for i in 0..n {
            let e: f64 = (0..n).map(|k| a[i][k] * x[k]).sum();
            assert!((y[i] - e).abs() < 1e-12, "row {i}");
        }
    }

    #[test]
    fn a_solution_in_the_span_of_the_last_ones_needs_no_iteration() {
        // Velocities quadratic in the step index: from the fourth solve on,
        // the exact solution is in the span of the last velocities, and the
        // Galerkin start finds it up to the tolerance of the earlier solves
        // (the fourth velocity of the history is then in the span of the
        // other three but for their 1e-8 errors, below what the Gram matrix
        // resolves, and is dropped): at most one iteration, none once the
        // history holds exact-enough solves.
        let m = icosphere(3, 1.0);
        let (w, mass) = laplacian_and_mass(&m);
        let n = mass.len();
        let op = StiffOperator { w: &w, mass: &mass, xi: 1.0, c1: -0.01, c2: 3e-4 };
        let mn: Vec<f64> = (0..3 * n).map(|i| mass[i % n]).collect();
        let field = |k: f64| -> Vec<f64> {
            (0..3 * n).map(|i| (0.3 * i as f64).sin() + k * (0.7 * i as f64).cos() + k * k * 0.01 * (i % 5) as f64).collect()
        };
        let mut s = VelocitySolver::default();
        let mut iterations = Vec::new();
        for k in 0..6 {
            let v = field(k as f64);
            let mut b = vec![0.0; 3 * n];
            for c in 0..3 {
                op.apply(&v[c * n..(c + 1) * n], &mut b[c * n..(c + 1) * n]);
            }
            let before = s.iterations;
            let (x, _) = solve_columns(&mut s, &op, &b, &mn).unwrap();
            iterations.push(s.iterations - before);
            let err = x.iter().zip(&v).map(|(a, b)| (a - b).abs()).fold(0.0f64, f64::max);
            assert!(err < 1e-6, "solve {k}: error {err:e}");
        }
        assert!(iterations[0] > 0, "{iterations:?}");
        assert!(iterations[3..].iter().all(|&i| i <= 1) && iterations[5] == 0, "{iterations:?}");
    }

    #[test]
    fn galerkin_start_is_the_projection_and_drops_a_dependent_vector() {
        let m = icosphere(3, 1.0);
        let (w, mass) = laplacian_and_mass(&m);
        let n = mass.len();
        let op = StiffOperator { w: &w, mass: &mass, xi: 1.0, c1: -0.01, c2: 3e-4 };
        let field = |f: f64| -> Vec<Lanes<4>> {
            (0..n).map(|i| std::array::from_fn(|c| ((i as f64) * f * (c + 1) as f64).sin())).collect()
        };
        let (u1, u2, u3) = (field(0.11), field(0.37), field(0.53));
        let sum: Vec<Lanes<4>> = u1.iter().zip(&u2).map(|(a, b)| std::array::from_fn(|c| a[c] + 2.0 * b[c])).collect();
        let basis: Vec<&[Lanes<4>]> = vec![&u1, &u2, &sum, &u3];
        let products = op.products(&basis);
        let b = field(0.71);
        let (x, r) = galerkin_start(&basis, &products, &b);
        let mut ax = vec![[0.0; 4]; n];
        op.apply_lanes(&x, &mut ax, &mut vec![[0.0; 4]; n], false);
        for c in 0..4 {
            let bn: f64 = b.iter().map(|v| v[c] * v[c]).sum::<f64>().sqrt();
            // r = b − 𝒜x, and the Galerkin condition Uᵀr = 0.
            for i in 0..n {
                assert!((r[i][c] - (b[i][c] - ax[i][c])).abs() <= 1e-12 * bn, "column {c} row {i}");
            }
            for u in &basis {
                let un: f64 = u.iter().map(|v| v[c] * v[c]).sum::<f64>().sqrt();
                let ur: f64 = u.iter().zip(&r).map(|(a, b)| a[c] * b[c]).sum();
                assert!(ur.abs() <= 1e-10 * un * bn, "column {c}: uᵀr = {ur:e}");
            }
            assert!(x.iter().all(|v| v[c].is_finite()));
        }
    }

    #[test]
    fn screened_cg_solves_the_diffusion_system_or_says_it_cannot() {
        let m = icosphere(3, 1.0);
        let (w, mass) = laplacian_and_mass(&m);
        let n = mass.len();
        let b: Vec<f64> = (0..n).map(|i| mass[i] * (1.0 + (i as f64 * 0.37).sin())).collect();
        let exact = Cholesky::factor(&mass_plus_stiffness(&w, &mass, 1.0, -0.05)).unwrap().solve(&b);
        for start in [vec![0.0; n], exact.iter().map(|v| v * 1.01).collect()] {
            let mut x = start;
            let it = screened_cg(&w, &mass, -0.05, &b, &mut x, 1e-12, 200).unwrap();
            assert!(it > 0 && it < 60, "{it} iterations");
            let err = x.iter().zip(&exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-9, "max error {err:e}");
        }
        // A good start needs fewer iterations; a zero right-hand side none.
        let mut x = exact.clone();
        assert_eq!(screened_cg(&w, &mass, -0.05, &b, &mut x, 1e-8, 200), Some(0));
        let mut x = vec![1.0; n];
        assert_eq!(screened_cg(&w, &mass, -0.05, &vec![0.0; n], &mut x, 1e-12, 200), Some(0));
        assert!(x.iter().all(|&v| v == 0.0));
        // Not positive definite (a negative diagonal), too few iterations,
        // mismatched sizes: None, for the caller to factor instead.
        assert_eq!(screened_cg(&w, &mass, 10.0, &b, &mut vec![0.0; n], 1e-12, 200), None);
        assert_eq!(screened_cg(&w, &mass, -0.05, &b, &mut vec![0.0; n], 1e-12, 2), None);
        assert_eq!(screened_cg(&w, &mass[1..], -0.05, &b, &mut vec![0.0; n], 1e-12, 200), None);
    }

    /// Asserts `‖b − 𝒜v‖ ≤ 2·CG_TOLERANCE ‖b‖` for the three columns of
    /// `v` and `b` (`n × 3`, column-major).
    fn assert_solved(op: &StiffOperator<'_>, v: &[f64], b: &[f64], what: &str) {
        let n = op.mass.len();
        for c in 0..3 {
            let mut y = vec![0.0; n];
            op.apply(&v[c * n..(c + 1) * n], &mut y);
            let r: f64 = y.iter().zip(&b[c * n..]).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
            let bn: f64 = b[c * n..(c + 1) * n].iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(r <= 2.0 * CG_TOLERANCE * bn, "{what}: column {c} residual {r:e} of {bn:e}");
        }
    }

    #[test]
    fn factors_beyond_single_precision_are_applied_exactly() {
        // ξ = 10¹⁶⁰: factor entries near 10⁷⁹, beyond f32 (no rounded
        // factors); the kept preconditioner then reads the exact ones.
        let m = icosphere(2, 1.0);
        let (w, mass) = laplacian_and_mass(&m);
        let n = mass.len();
        let xi = 1e160;
        let op = StiffOperator { w: &w, mass: &mass, xi, c1: 0.0, c2: 1e-4 * xi };
        let mut s = VelocitySolver::default();
        let mn: Vec<f64> = (0..3 * n).map(|i| mass[i % n]).collect();
        for k in 0..2 {
            let b: Vec<f64> = (0..3 * n).map(|i| mass[i % n] * ((i + k) as f64 * 0.1).cos()).collect();
            let (v, _) = solve_columns(&mut s, &op, &b, &mn).unwrap();
            assert!(s.pre.as_ref().is_some_and(|p| p.rounded.is_none()));
            assert_solved(&op, &v, &b, &format!("solve {k}"));
        }
        assert_eq!(s.factorizations, 1, "one preconditioner (a = b), kept");
    }

    #[test]
    fn solves_to_the_tolerance_in_both_preconditioner_regimes() {
        let m = icosphere(3, 1.0);
        let (w, mass) = laplacian_and_mass(&m);
        let n = mass.len();
        let mn: Vec<f64> = (0..3 * n).map(|i| mass[i % n]).collect();
        let b: Vec<f64> = (0..3 * n).map(|i| mass[i % n] * ((i as f64) * 0.1).cos()).collect();
        // (c1, c2): bending-dominated (complex roots, CG) and tension-dominated (exact product).
        for (c1, c2, exact) in [(-0.0, 2e-4, false), (-0.02, 2e-4, false), (-0.2, 1e-4, true), (-0.05, 0.0, true)] {
            let op = StiffOperator { w: &w, mass: &mass, xi: 1.0, c1, c2 };
            let mut s = VelocitySolver::default();
            let (v, vp) = solve_columns(&mut s, &op, &b, &mn).unwrap();
            assert_solved(&op, &v, &b, &format!("c1 {c1} c2 {c2}"));
            for c in 0..3 {
                let mut y = vec![0.0; n];
                op.apply(&vp[c * n..(c + 1) * n], &mut y);
                let r: f64 = y.iter().zip(&mn[c * n..]).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
                assert!(r <= 1e-8, "pressure response residual {r:e}");
            }
            if exact {
                assert_eq!(s.iterations, 0, "P = 𝒜 needs no iteration (c1 {c1}, c2 {c2})");
            } else {
                assert!(s.iterations <= 6 * 20, "{} iterations", s.iterations);
            }
            // After the first solve only the rounded factors (and S_a's) are kept.
            assert!(s.pre.as_ref().is_some_and(|p| p.rounded.is_some() && p.sb.is_none()), "exact factors released");
            // A second solve keeps the preconditioner and applies it with
            // the rounded factors: still the tolerance of 𝒜 in double precision.
            let b2: Vec<f64> = b.iter().enumerate().map(|(i, v)| v * (1.0 + 0.3 * (i as f64 * 0.7).sin())).collect();
            let (v2, _) = solve_columns(&mut s, &op, &b2, &mn).unwrap();
            assert_eq!(s.factorizations, if c2 == 0.0 || !exact { 1 } else { 2 }, "kept");
            assert_solved(&op, &v2, &b2, &format!("second solve, c1 {c1} c2 {c2}"));
        }
    }
}
