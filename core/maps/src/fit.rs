//! The functional-map fit: the map `C` (`k2 × k1`, column-major,
//! `C[i + k2·j]`) that carries spectral coefficients of mesh 1 (the source,
//! frame `t_{i−1}`) onto those of mesh 2 (the target, frame `t_i`):
//! `C · A ≈ B` with `A = Φ1ᵀ M1 Ψ1`, `B = Φ2ᵀ M2 Ψ2`.
//!
//! # Energy (pyFM's `FunctionalMapping.fit`, same normalisations)
//! ```text
//! E(C) = w_descr  · ½ ‖C A − B‖²_F
//!      + w_lap    · ½ Σ_ij C_ij² (λ1_j − λ2_i)² / Σ_ij (λ1_j − λ2_i)²
//!      + w_dcomm  · Σ_m ½ ‖C D1_m − D2_m C‖²_F
//!      + w_orient'· Σ_m ½ ‖C O1_m − O2_m C‖²_F
//! ```
//! with `D_m` the descriptor multiplication operators and `O_m` the
//! orientation operators ([`crate::operators`]; `O2_m` negated for an
//! orientation-reversing map), and `w_orient' = w_orient · E_rest(I)/E_orient(I)`
//! evaluated at `I = eye(k2, k1)` (pyFM's rescaling, so that `w_orient = 1`
//! weighs the orientation term like the rest of the energy at the identity).
//! The descriptor matrices are used as given: with [`crate::compute_descriptors`]
//! their total `L²(M)` energy is 1 (pyFM's unit-norm columns give `p`).
//! As in pyFM, the first column of `C` (the image of the constant function)
//! is fixed to `(s·√(area2/area1), 0, …, 0)` with `s` the sign of the
//! product of the two constant eigenvectors, and the operators are built
//! only for the terms whose weight is positive.
//!
//! # Solution
//! Every term is quadratic in `C`, so `E(C) = ½ xᵀ H x − bᵀ x + const` in
//! `x = vec(C)` and the minimiser solves `H x = b` exactly (pyFM runs
//! L-BFGS on the same energy). `H` is assembled from Kronecker blocks
//! (`Σ_m X1_m ⊗ X2_m` is one GEMM `(k1² × p)(p × k2²)`) and factored by a
//! dense Cholesky; a singular `H` (e.g. only the Laplacian term between
//! meshes with equal eigenvalues) falls back to the minimum-norm solution
//! by a symmetric eigendecomposition — the point that a gradient method
//! started from zero converges to. Above [`DIRECT_MAX_UNKNOWNS`] unknowns,
//! or on request, a Jacobi-preconditioned conjugate gradient on the
//! matrix-free operator (four stacked GEMMs per product) is used instead.

use crate::MapsError;
use crate::operators::{
    ReducedOperators, basis, descriptor_columns, descriptor_operators, orientation_operators,
    spectral_coefficients,
};
use dynmesh_mesh::TriMesh;
use dynmesh_spectral::Eigenpairs;
use faer::linalg::matmul::matmul;
use faer::prelude::Solve;
use faer::{Accum, Mat, MatMut, MatRef, Par, Side};

/// Largest number of unknowns `k1·k2` solved by the dense Cholesky in
/// [`Solver::Auto`] (`k = 50`); above, conjugate gradients.
pub const DIRECT_MAX_UNKNOWNS: usize = 2500;

/// Orientation of the sought map (the `O2_m` operators are negated for
/// [`Orientation::Reversing`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Orientation {
    /// Orientation-preserving map (the default; a frame of a sequence to the next).
    #[default]
    Preserving,
    /// Orientation-reversing map (e.g. a shape onto its mirror image).
    Reversing,
}

/// Weights of the energy terms (the spec's `fit_params`) and fit options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitWeights {
    /// Descriptor preservation (default `1e-1`).
    pub w_descr: f64,
    /// Laplacian commutativity (default `1e-3`).
    pub w_lap: f64,
    /// Descriptor-operator commutativity (default `1.0`).
    pub w_dcomm: f64,
    /// Orientation term (default `1.0`; `0` disables it), relative to the
    /// rest of the energy at the identity (module doc).
    pub w_orient: f64,
    /// Orientation-preserving (default) or reversing.
    pub orientation: Orientation,
    /// Fix the first column of `C` as pyFM does (default `true`).
    pub fix_constant: bool,
    /// Rescale `w_orient` by `E_rest(I)/E_orient(I)` as pyFM does (default `true`).
    pub rescale_orientation: bool,
}

impl Default for FitWeights {
    fn default() -> Self {
        Self {
            w_descr: 1e-1,
            w_lap: 1e-3,
            w_dcomm: 1.0,
            w_orient: 1.0,
            orientation: Orientation::Preserving,
            fix_constant: true,
            rescale_orientation: true,
        }
    }
}

/// One side of the map: the mesh, its eigenpairs, the number `k` of
/// eigenfunctions used, and its descriptor matrix (`n × p` column-major,
/// the same `p` columns on both sides).
#[derive(Debug, Clone, Copy)]
pub struct MapSide<'a> {
    /// The mesh (needed by the orientation operators only).
    pub mesh: &'a TriMesh,
    /// Its eigenpairs (at least `k`).
    pub eigenpairs: &'a Eigenpairs,
    /// Eigenfunctions used (`k1` for the source, `k2` for the target).
    pub k: usize,
    /// Descriptors, `n × p` column-major.
    pub descriptors: &'a [f64],
}

/// Linear solver of [`FitProblem::solve_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Dense Cholesky up to [`DIRECT_MAX_UNKNOWNS`] unknowns, else CG.
    Auto,
    /// Dense Cholesky (minimum-norm eigen-solve if `H` is singular).
    Direct,
    /// Jacobi-preconditioned conjugate gradients, stopped when the residual
    /// drops below `tol · ‖b‖` or after `max_iter` iterations.
    ConjugateGradient {
        /// Relative residual tolerance.
        tol: f64,
        /// Iteration cap.
        max_iter: usize,
    },
}

/// A functional map `C` (`k2 × k1`, column-major `c[i + k2·j]`) from
/// mesh 1 (source) to mesh 2 (target): `C · a₁ = a₂` for coefficient vectors.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionalMap {
    /// Source basis size (columns).
    pub k1: usize,
    /// Target basis size (rows).
    pub k2: usize,
    /// `k2 · k1` entries, column-major.
    pub c: Vec<f64>,
}

impl FunctionalMap {
    /// `eye(k2, k1)`.
    pub fn identity(k2: usize, k1: usize) -> Self {
        let mut c = vec![0.0; k2 * k1];
        for i in 0..k1.min(k2) {
            c[i + k2 * i] = 1.0;
        }
        Self { k1, k2, c }
    }

    /// Entry `C[i, j]` (row `i` of mesh 2's basis, column `j` of mesh 1's).
    /// Panics if out of range.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        assert!(
            i < self.k2 && j < self.k1,
            "C[{i}, {j}] of a {}×{} map",
            self.k2,
            self.k1
        );
        self.c[i + self.k2 * j]
    }

    /// Checks the size of `c`.
    pub(crate) fn check(&self) -> Result<(), MapsError> {
        if self.k1 == 0 || self.k2 == 0 || self.c.len() != self.k1 * self.k2 {
            return Err(MapsError::LengthMismatch {
                what: "functional map (k2 × k1)",
                expected: self.k1 * self.k2,
                got: self.c.len(),
            });
        }
        if self.c.iter().any(|x| !x.is_finite()) {
            return Err(MapsError::NonFinite("functional map"));
        }
        Ok(())
    }
}

/// The weighted terms of the energy at some `C` ([`FitProblem::energy`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyTerms {
    /// `w_descr · ½‖CA − B‖²`.
    pub descr: f64,
    /// `w_lap · ½ Σ C² ∘ ev_sqdiff` (normalised).
    pub lap: f64,
    /// `w_dcomm · Σ ½‖C D1 − D2 C‖²`.
    pub dcomm: f64,
    /// `w_orient' · Σ ½‖C O1 − O2 C‖²` (effective weight).
    pub orient: f64,
    /// The sum.
    pub total: f64,
}

/// A pair of operator lists `(X1_m k1×k1, X2_m k2×k2)` with their weight.
#[derive(Debug, Clone)]
struct OpPair {
    w: f64,
    x1: ReducedOperators,
    x2: ReducedOperators,
}

/// The assembled fit: reduced descriptors, eigenvalue differences and
/// operators, ready to be solved or evaluated.
#[derive(Debug, Clone)]
pub struct FitProblem {
    k1: usize,
    k2: usize,
    p: usize,
    /// `k1 × p`.
    a: Vec<f64>,
    /// `k2 × p`.
    b: Vec<f64>,
    /// `k2 × k1`, normalised to sum 1.
    ev_sqdiff: Vec<f64>,
    dcomm: Option<OpPair>,
    orient: Option<OpPair>,
    weights: FitWeights,
    /// First column of `C` when fixed (`k2`).
    c0: Vec<f64>,
}

fn mm(
    dst: &mut [f64],
    m: usize,
    n: usize,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    accum: Accum,
    alpha: f64,
) {
    matmul(
        MatMut::from_column_major_slice_mut(dst, m, n),
        accum,
        a,
        b,
        alpha,
        Par::Seq,
    );
}

fn sqnorm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn check_weight(name: &'static str, w: f64) -> Result<(), MapsError> {
    if !w.is_finite() || w < 0.0 {
        return Err(MapsError::BadParameter {
            name,
            value: w.to_string(),
            reason: "must be finite and ≥ 0",
        });
    }
    Ok(())
}

/// Stacks `count` operators `k × k` vertically: `(count·k) × k` column-major.
fn vstack(ops: &ReducedOperators) -> Vec<f64> {
    let (k, p) = (ops.k, ops.count);
    let rows = k * p;
    let mut out = vec![0.0; rows * k];
    for m in 0..p {
        let x = ops.op(m);
        for b in 0..k {
            for a in 0..k {
                out[(m * k + a) + rows * b] = x[a + k * b];
            }
        }
    }
    out
}

impl FitProblem {
    /// Builds the problem: `A`, `B`, the normalised eigenvalue differences,
    /// and the descriptor / orientation operators of the terms with a
    /// positive weight (the orientation operators need the meshes).
    ///
    /// Errors: too few eigenpairs, descriptor matrices of other shapes or
    /// column counts, non-finite input, negative weights.
    pub fn new(
        src: MapSide<'_>,
        tgt: MapSide<'_>,
        weights: &FitWeights,
    ) -> Result<Self, MapsError> {
        let (k1, k2) = (src.k, tgt.k);
        let phi1 = basis(src.eigenpairs, k1, "fit (source k1)")?;
        let phi2 = basis(tgt.eigenpairs, k2, "fit (target k2)")?;
        let p = descriptor_columns(
            src.descriptors,
            src.eigenpairs.n,
            "source descriptors (n1 × p)",
        )?;
        let p2 = descriptor_columns(
            tgt.descriptors,
            tgt.eigenpairs.n,
            "target descriptors (n2 × p)",
        )?;
        if p != p2 {
            return Err(MapsError::LengthMismatch {
                what: "descriptor columns of the target",
                expected: p,
                got: p2,
            });
        }
        for (name, w) in [
            ("w_descr", weights.w_descr),
            ("w_lap", weights.w_lap),
            ("w_dcomm", weights.w_dcomm),
            ("w_orient", weights.w_orient),
        ] {
            check_weight(name, w)?;
        }
        let ev1 = &src.eigenpairs.values[..k1];
        let ev2 = &tgt.eigenpairs.values[..k2];
        if ev1.iter().chain(ev2).any(|x| !x.is_finite()) {
            return Err(MapsError::NonFinite("eigenvalues"));
        }
        let a = spectral_coefficients(src.eigenpairs, k1, src.descriptors)?;
        let b = spectral_coefficients(tgt.eigenpairs, k2, tgt.descriptors)?;
        let mut ev_sqdiff = vec![0.0; k2 * k1];
        for j in 0..k1 {
            for i in 0..k2 {
                ev_sqdiff[i + k2 * j] = (ev1[j] - ev2[i]).powi(2);
            }
        }
        let s: f64 = ev_sqdiff.iter().sum();
        if s > 0.0 {
            for x in &mut ev_sqdiff {
                *x /= s;
            }
        }
        // The operators of both meshes, in parallel.
        let want_d = weights.w_dcomm > 0.0 && p > 0;
        let want_o = weights.w_orient > 0.0 && p > 0;
        let reversing = weights.orientation == Orientation::Reversing;
        type Ops = Result<(Option<ReducedOperators>, Option<ReducedOperators>), MapsError>;
        let side_ops = |s: &MapSide<'_>, rev: bool| -> Ops {
            let (d, o) = rayon::join(
                || {
                    want_d
                        .then(|| descriptor_operators(s.eigenpairs, s.k, s.descriptors))
                        .transpose()
                },
                || {
                    want_o
                        .then(|| {
                            orientation_operators(s.mesh, s.eigenpairs, s.k, s.descriptors, rev)
                        })
                        .transpose()
                },
            );
            Ok((d?, o?))
        };
        let (ops1, ops2) = rayon::join(|| side_ops(&src, false), || side_ops(&tgt, reversing));
        let ((d1, o1), (d2, o2)) = (ops1?, ops2?);
        let dcomm = match (d1, d2) {
            (Some(x1), Some(x2)) => Some(OpPair {
                w: weights.w_dcomm,
                x1,
                x2,
            }),
            _ => None,
        };
        let orient = match (o1, o2) {
            (Some(x1), Some(x2)) => Some(OpPair {
                w: weights.w_orient,
                x1,
                x2,
            }),
            _ => None,
        };
        // The constant functions: φ₀ = ±1/√area on a connected mesh.
        let sign = |ep: &Eigenpairs, phi: &[f64]| {
            let s: f64 = phi[..ep.n].iter().zip(&ep.mass).map(|(x, m)| x * m).sum();
            if s < 0.0 { -1.0 } else { 1.0 }
        };
        let area1: f64 = src.eigenpairs.mass.iter().sum();
        let area2: f64 = tgt.eigenpairs.mass.iter().sum();
        if !(area1 > 0.0 && area2 > 0.0) {
            return Err(MapsError::BadParameter {
                name: "mass",
                value: format!("{area1}, {area2}"),
                reason: "total mass must be positive",
            });
        }
        let mut c0 = vec![0.0; k2];
        c0[0] = sign(src.eigenpairs, phi1) * sign(tgt.eigenpairs, phi2) * (area2 / area1).sqrt();
        let mut problem = Self {
            k1,
            k2,
            p,
            a,
            b,
            ev_sqdiff,
            dcomm,
            orient,
            weights: *weights,
            c0,
        };
        if weights.rescale_orientation {
            let id = FunctionalMap::identity(k2, k1);
            if let Some(o) = problem.orient.as_ref() {
                let raw = op_energy(&id.c, k2, k1, &o.x1, &o.x2);
                let mut rest = problem.energy_unchecked(&id.c);
                rest.orient = 0.0;
                let native = rest.descr + rest.lap + rest.dcomm;
                if raw > 0.0 && native > 0.0 {
                    let w = weights.w_orient * native / raw;
                    if let Some(o) = problem.orient.as_mut() {
                        o.w = w;
                    }
                }
            }
        }
        Ok(problem)
    }

    /// Source basis size.
    pub fn k1(&self) -> usize {
        self.k1
    }

    /// Target basis size.
    pub fn k2(&self) -> usize {
        self.k2
    }

    /// Number of descriptor columns.
    pub fn n_descriptors(&self) -> usize {
        self.p
    }

    /// The weight the orientation term enters with after pyFM's rescaling
    /// (0 when the term is off).
    pub fn effective_orientation_weight(&self) -> f64 {
        self.orient.as_ref().map_or(0.0, |o| o.w)
    }

    /// The reduced descriptors `A = Φ1ᵀ M1 Ψ1` (`k1 × p`) and `B` (`k2 × p`).
    pub fn reduced_descriptors(&self) -> (&[f64], &[f64]) {
        (&self.a, &self.b)
    }

    /// The fixed first column of `C` (pyFM's `x0[:, 0]`), `k2` entries.
    pub fn constant_column(&self) -> &[f64] {
        &self.c0
    }

    fn check_c(&self, c: &[f64]) -> Result<(), MapsError> {
        FunctionalMap {
            k1: self.k1,
            k2: self.k2,
            c: c.to_vec(),
        }
        .check()
    }

    /// The weighted energy terms at `c` (`k2 × k1` column-major).
    pub fn energy(&self, c: &[f64]) -> Result<EnergyTerms, MapsError> {
        self.check_c(c)?;
        Ok(self.energy_unchecked(c))
    }

    fn energy_unchecked(&self, c: &[f64]) -> EnergyTerms {
        let (k1, k2, p) = (self.k1, self.k2, self.p);
        let w = &self.weights;
        let mut e = EnergyTerms::default();
        if w.w_descr > 0.0 && p > 0 {
            let mut r: Vec<f64> = self.b.iter().map(|x| -x).collect();
            mm(
                &mut r,
                k2,
                p,
                MatRef::from_column_major_slice(c, k2, k1),
                MatRef::from_column_major_slice(&self.a, k1, p),
                Accum::Add,
                1.0,
            );
            e.descr = w.w_descr * 0.5 * sqnorm(&r);
        }
        if w.w_lap > 0.0 {
            e.lap = w.w_lap
                * 0.5
                * c.iter()
                    .zip(&self.ev_sqdiff)
                    .map(|(x, d)| x * x * d)
                    .sum::<f64>();
        }
        if let Some(o) = &self.dcomm {
            e.dcomm = o.w * op_energy(c, k2, k1, &o.x1, &o.x2);
        }
        if let Some(o) = &self.orient {
            e.orient = o.w * op_energy(c, k2, k1, &o.x1, &o.x2);
        }
        e.total = e.descr + e.lap + e.dcomm + e.orient;
        e
    }

    /// The full gradient `∂E/∂C` at `c` (`k2 × k1` column-major; pyFM
    /// zeroes its first column when the constant column is fixed, this
    /// does not).
    pub fn gradient(&self, c: &[f64]) -> Result<Vec<f64>, MapsError> {
        self.check_c(c)?;
        let mut g = self.apply_h(c);
        if self.weights.w_descr > 0.0 && self.p > 0 {
            // − w_descr · B Aᵀ
            mm(
                &mut g,
                self.k2,
                self.k1,
                MatRef::from_column_major_slice(&self.b, self.k2, self.p),
                MatRef::from_column_major_slice(&self.a, self.k1, self.p).transpose(),
                Accum::Add,
                -self.weights.w_descr,
            );
        }
        Ok(g)
    }

    /// `H · vec(c)`, the linear part of the gradient.
    fn apply_h(&self, c: &[f64]) -> Vec<f64> {
        let (k1, k2, p) = (self.k1, self.k2, self.p);
        let w = &self.weights;
        let cm = MatRef::from_column_major_slice(c, k2, k1);
        let mut g = vec![0.0; k2 * k1];
        if w.w_descr > 0.0 && p > 0 {
            // w (C A) Aᵀ
            let mut ca = vec![0.0; k2 * p];
            mm(
                &mut ca,
                k2,
                p,
                cm,
                MatRef::from_column_major_slice(&self.a, k1, p),
                Accum::Replace,
                1.0,
            );
            mm(
                &mut g,
                k2,
                k1,
                MatRef::from_column_major_slice(&ca, k2, p),
                MatRef::from_column_major_slice(&self.a, k1, p).transpose(),
                Accum::Add,
                w.w_descr,
            );
        }
        if w.w_lap > 0.0 {
            for ((gv, x), d) in g.iter_mut().zip(c).zip(&self.ev_sqdiff) {
                *gv += w.w_lap * d * x;
            }
        }
        for o in [&self.dcomm, &self.orient].into_iter().flatten() {
            op_grad_add(&mut g, c, k2, k1, o);
        }
        g
    }

    /// Diagonal of `H` (Jacobi preconditioner).
    fn diag_h(&self) -> Vec<f64> {
        let (k1, k2, p) = (self.k1, self.k2, self.p);
        let w = &self.weights;
        let mut d = vec![0.0; k2 * k1];
        if w.w_descr > 0.0 {
            for j in 0..k1 {
                let s: f64 = (0..p).map(|m| self.a[j + k1 * m].powi(2)).sum();
                for i in 0..k2 {
                    d[i + k2 * j] += w.w_descr * s;
                }
            }
        }
        if w.w_lap > 0.0 {
            for (x, e) in d.iter_mut().zip(&self.ev_sqdiff) {
                *x += w.w_lap * e;
            }
        }
        for o in [&self.dcomm, &self.orient].into_iter().flatten() {
            // (X1X1ᵀ)_jj + (X2ᵀX2)_ii − 2 X1_jj X2_ii, summed over m.
            for m in 0..o.x1.count {
                let x1 = o.x1.op(m);
                let x2 = o.x2.op(m);
                let r1: Vec<f64> = (0..k1)
                    .map(|j| (0..k1).map(|b| x1[j + k1 * b].powi(2)).sum())
                    .collect();
                let c2: Vec<f64> = (0..k2)
                    .map(|i| (0..k2).map(|a| x2[a + k2 * i].powi(2)).sum())
                    .collect();
                for j in 0..k1 {
                    for i in 0..k2 {
                        d[i + k2 * j] +=
                            o.w * (r1[j] + c2[i] - 2.0 * x1[j + k1 * j] * x2[i + k2 * i]);
                    }
                }
            }
        }
        d
    }

    /// The dense normal matrix `H` (`k1k2 × k1k2`, column-major) in
    /// `x = vec(C)` (index `i + k2·j`).
    pub fn normal_matrix(&self) -> Vec<f64> {
        let (k1, k2, p) = (self.k1, self.k2, self.p);
        let nu = k1 * k2;
        let w = &self.weights;
        let mut h = vec![0.0; nu * nu];
        // S1 ⊗ I_k2 (+ lap diagonal) and I_k1 ⊗ S2 accumulate here.
        let mut s1 = vec![0.0; k1 * k1];
        let mut s2 = vec![0.0; k2 * k2];
        if w.w_descr > 0.0 && p > 0 {
            let am = MatRef::from_column_major_slice(&self.a, k1, p);
            mm(&mut s1, k1, k1, am, am.transpose(), Accum::Add, w.w_descr);
        }
        for o in [&self.dcomm, &self.orient].into_iter().flatten() {
            let h1 = MatRef::from_column_major_slice(&o.x1.data, k1, k1 * o.x1.count);
            mm(&mut s1, k1, k1, h1, h1.transpose(), Accum::Add, o.w);
            let v2 = vstack(&o.x2);
            let v2m = MatRef::from_column_major_slice(&v2, k2 * o.x2.count, k2);
            mm(&mut s2, k2, k2, v2m.transpose(), v2m, Accum::Add, o.w);
            // K = F1 F2ᵀ, K[(j + k1 j'), (i + k2 i')] = Σ_m X1[j,j'] X2[i,i'].
            let mut kf = vec![0.0; k1 * k1 * k2 * k2];
            let f1 = MatRef::from_column_major_slice(&o.x1.data, k1 * k1, o.x1.count);
            let f2 = MatRef::from_column_major_slice(&o.x2.data, k2 * k2, o.x2.count);
            mm(
                &mut kf,
                k1 * k1,
                k2 * k2,
                f1,
                f2.transpose(),
                Accum::Replace,
                1.0,
            );
            let kk1 = k1 * k1;
            for jp in 0..k1 {
                for ip in 0..k2 {
                    let col = ip + k2 * jp;
                    let hc = &mut h[col * nu..(col + 1) * nu];
                    for j in 0..k1 {
                        for i in 0..k2 {
                            let t1 = kf[(j + k1 * jp) + kk1 * (i + k2 * ip)];
                            let t2 = kf[(jp + k1 * j) + kk1 * (ip + k2 * i)];
                            hc[i + k2 * j] -= o.w * (t1 + t2);
                        }
                    }
                }
            }
        }
        for jp in 0..k1 {
            for ip in 0..k2 {
                let col = ip + k2 * jp;
                let hc = &mut h[col * nu..(col + 1) * nu];
                for j in 0..k1 {
                    hc[ip + k2 * j] += s1[j + k1 * jp];
                }
                for i in 0..k2 {
                    hc[i + k2 * jp] += s2[i + k2 * ip];
                }
                if w.w_lap > 0.0 {
                    hc[col] += w.w_lap * self.ev_sqdiff[col];
                }
            }
        }
        h
    }

    /// The exact minimiser with [`Solver::Auto`].
    pub fn solve(&self) -> Result<FunctionalMap, MapsError> {
        self.solve_with(Solver::Auto)
    }

    /// The minimiser of `E` (with the first column fixed when
    /// `fix_constant`), by the given solver.
    pub fn solve_with(&self, solver: Solver) -> Result<FunctionalMap, MapsError> {
        let (k1, k2) = (self.k1, self.k2);
        let nu = k1 * k2;
        let fixed = if self.weights.fix_constant { k2 } else { 0 };
        let solver = match solver {
            Solver::Auto if nu <= DIRECT_MAX_UNKNOWNS => Solver::Direct,
            Solver::Auto => Solver::ConjugateGradient {
                tol: 1e-12,
                max_iter: 10 * nu,
            },
            s => s,
        };
        let mut x0 = vec![0.0; nu];
        x0[..fixed].copy_from_slice(&self.c0[..fixed]);
        // b_f − H_f0 c0 = −(gradient at x0) restricted to the free block + H_ff·0.
        let g0 = self.gradient(&x0)?;
        let rhs_f: Vec<f64> = g0[fixed..].iter().map(|v| -v).collect();
        let xf = match solver {
            Solver::Direct | Solver::Auto => {
                let h = self.normal_matrix();
                let nf = nu - fixed;
                let hm = Mat::<f64>::from_fn(nf, nf, |r, c| h[(r + fixed) + nu * (c + fixed)]);
                solve_spd(&hm, &rhs_f)?
            }
            Solver::ConjugateGradient { tol, max_iter } => {
                let diag = self.diag_h();
                self.cg(&rhs_f, fixed, &diag, tol, max_iter)
            }
        };
        let mut c = x0;
        c[fixed..].copy_from_slice(&xf);
        if c.iter().any(|x| !x.is_finite()) {
            return Err(MapsError::NonFinite("fitted functional map"));
        }
        Ok(FunctionalMap { k1, k2, c })
    }

    /// Preconditioned CG on the free block (`x[fixed..]`, the fixed part 0).
    fn cg(&self, b: &[f64], fixed: usize, diag: &[f64], tol: f64, max_iter: usize) -> Vec<f64> {
        let nu = self.k1 * self.k2;
        let nf = nu - fixed;
        let apply = |v: &[f64]| -> Vec<f64> {
            let mut full = vec![0.0; nu];
            full[fixed..].copy_from_slice(v);
            self.apply_h(&full)[fixed..].to_vec()
        };
        let dinv: Vec<f64> = diag[fixed..]
            .iter()
            .map(|d| if *d > 0.0 { 1.0 / d } else { 1.0 })
            .collect();
        let mut x = vec![0.0; nf];
        let mut r = b.to_vec();
        let bnorm = sqnorm(b).sqrt();
        if bnorm == 0.0 {
            return x;
        }
        let mut z: Vec<f64> = r.iter().zip(&dinv).map(|(a, d)| a * d).collect();
        let mut pv = z.clone();
        let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        for _ in 0..max_iter {
            let ap = apply(&pv);
            let pap: f64 = pv.iter().zip(&ap).map(|(a, b)| a * b).sum();
            if pap <= 0.0 {
                break;
            }
            let alpha = rz / pap;
            for i in 0..nf {
                x[i] += alpha * pv[i];
                r[i] -= alpha * ap[i];
            }
            if sqnorm(&r).sqrt() <= tol * bnorm {
                break;
            }
            for i in 0..nf {
                z[i] = r[i] * dinv[i];
            }
            let rz_new: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
            let beta = rz_new / rz;
            rz = rz_new;
            for i in 0..nf {
                pv[i] = z[i] + beta * pv[i];
            }
        }
        x
    }
}

/// `Σ_m ½‖C X1_m − X2_m C‖²`.
fn op_energy(c: &[f64], k2: usize, k1: usize, x1: &ReducedOperators, x2: &ReducedOperators) -> f64 {
    let r = op_residuals(c, k2, k1, x1, x2);
    0.5 * sqnorm(&r)
}

/// The residuals `R_m = C X1_m − X2_m C` stacked horizontally (`k2 × k1·p`).
fn op_residuals(
    c: &[f64],
    k2: usize,
    k1: usize,
    x1: &ReducedOperators,
    x2: &ReducedOperators,
) -> Vec<f64> {
    let p = x1.count;
    let cm = MatRef::from_column_major_slice(c, k2, k1);
    let mut rh = vec![0.0; k2 * k1 * p];
    mm(
        &mut rh,
        k2,
        k1 * p,
        cm,
        MatRef::from_column_major_slice(&x1.data, k1, k1 * p),
        Accum::Replace,
        1.0,
    );
    let v2 = vstack(x2);
    let mut x2c = vec![0.0; k2 * p * k1];
    mm(
        &mut x2c,
        k2 * p,
        k1,
        MatRef::from_column_major_slice(&v2, k2 * p, k2),
        cm,
        Accum::Replace,
        1.0,
    );
    let rows = k2 * p;
    for m in 0..p {
        for j in 0..k1 {
            for i in 0..k2 {
                rh[i + k2 * (j + k1 * m)] -= x2c[(m * k2 + i) + rows * j];
            }
        }
    }
    rh
}

/// `g += w Σ_m (R_m X1_mᵀ − X2_mᵀ R_m)`.
fn op_grad_add(g: &mut [f64], c: &[f64], k2: usize, k1: usize, o: &OpPair) {
    let p = o.x1.count;
    let rh = op_residuals(c, k2, k1, &o.x1, &o.x2);
    // Σ R_m X1_mᵀ = Rh · H1ᵀ.
    mm(
        g,
        k2,
        k1,
        MatRef::from_column_major_slice(&rh, k2, k1 * p),
        MatRef::from_column_major_slice(&o.x1.data, k1, k1 * p).transpose(),
        Accum::Add,
        o.w,
    );
    // Σ X2_mᵀ R_m = V2ᵀ Rv.
    let rows = k2 * p;
    let mut rv = vec![0.0; rows * k1];
    for m in 0..p {
        for j in 0..k1 {
            for i in 0..k2 {
                rv[(m * k2 + i) + rows * j] = rh[i + k2 * (j + k1 * m)];
            }
        }
    }
    let v2 = vstack(&o.x2);
    mm(
        g,
        k2,
        k1,
        MatRef::from_column_major_slice(&v2, rows, k2).transpose(),
        MatRef::from_column_major_slice(&rv, rows, k1),
        Accum::Add,
        -o.w,
    );
}

/// Solves `H x = b` for a symmetric positive semi-definite `H`: Cholesky,
/// or the minimum-norm solution by eigendecomposition when it fails.
fn solve_spd(h: &Mat<f64>, b: &[f64]) -> Result<Vec<f64>, MapsError> {
    let n = b.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let scale = (0..n).map(|i| h[(i, i)].abs()).fold(0.0f64, f64::max);
    if let Ok(llt) = h.llt(Side::Lower) {
        // Reject a numerically singular factor (tiny pivots amplify noise).
        let l = llt.L();
        let dmin = (0..n)
            .map(|i| l[(i, i)].powi(2))
            .fold(f64::INFINITY, f64::min);
        if dmin > 1e-13 * scale {
            let mut x = Mat::<f64>::from_fn(n, 1, |i, _| b[i]);
            llt.solve_in_place(x.as_mut());
            return Ok((0..n).map(|i| x[(i, 0)]).collect());
        }
    }
    let evd = h.self_adjoint_eigen(Side::Lower).map_err(|_| {
        MapsError::Solver("eigendecomposition of the normal matrix did not converge")
    })?;
    let u = evd.U();
    let s = evd.S().column_vector();
    let smax = (0..n).map(|i| s[i].abs()).fold(0.0f64, f64::max);
    let cut = smax * 1e-12 * n as f64;
    let mut x = vec![0.0; n];
    for t in 0..n {
        if s[t] > cut {
            let coef: f64 = (0..n).map(|i| u[(i, t)] * b[i]).sum::<f64>() / s[t];
            for (i, xv) in x.iter_mut().enumerate() {
                *xv += coef * u[(i, t)];
            }
        }
    }
    Ok(x)
}

/// Fits the functional map of `src` onto `tgt` ([`FitProblem::new`] then
/// [`FitProblem::solve`]).
pub fn fit_functional_map(
    src: MapSide<'_>,
    tgt: MapSide<'_>,
    weights: &FitWeights,
) -> Result<FunctionalMap, MapsError> {
    FitProblem::new(src, tgt, weights)?.solve()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::p2p::{fm_to_p2p, p2p_to_fm};
    use crate::fixtures::{camel, mirror_symmetric_surface, symmetric_deformation};
    use crate::{DescriptorParams, DescriptorSpec, compute_descriptors};
    use dynmesh_spectral::{EigenOptions, eigenpairs};

    fn descr(mesh: &TriMesh, ep: &Eigenpairs, spec: &str, n_descr: usize, step: usize) -> Vec<f64> {
        let spec = DescriptorSpec::parse(spec).unwrap();
        let params = DescriptorParams {
            n_descr,
            subsample_step: step,
            ..Default::default()
        };
        compute_descriptors(mesh, ep, &spec, &params).unwrap().data
    }

    fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn self_map_of_a_camel_frame_is_the_identity() {
        let mesh = camel(0);
        let ep = eigenpairs(&mesh, 30, &EigenOptions::default()).unwrap();
        let d = descr(&mesh, &ep, "0.6*WKS+0.4*MKS", 40, 2);
        let side = MapSide {
            mesh: &mesh,
            eigenpairs: &ep,
            k: 20,
            descriptors: &d,
        };
        let problem = FitProblem::new(side, side, &FitWeights::default()).unwrap();
        assert!(problem.effective_orientation_weight() > 0.0);
        let c = problem.solve().unwrap();
        let id = FunctionalMap::identity(20, 20);
        let err = max_abs_diff(&c.c, &id.c);
        assert!(err < 1e-8, "|C − I| = {err}");
        let p2p = fm_to_p2p(&c, &ep, &ep).unwrap();
        assert!(p2p.iter().enumerate().all(|(j, &i)| i as usize == j));
    }

    #[test]
    fn exact_solve_has_zero_gradient_and_matches_cg_and_finite_differences() {
        let m1 = dynmesh_mesh::shapes::torus(1.0, 0.4, 20, 10);
        let v2: Vec<[f64; 3]> = m1
            .vertices()
            .iter()
            .map(|p| {
                [
                    p[0] * 1.1 + 0.05 * p[1].sin(),
                    p[1],
                    p[2] * 0.9 + 0.03 * p[0],
                ]
            })
            .collect();
        let m2 = m1.with_vertices(v2).unwrap();
        let ep1 = eigenpairs(&m1, 32, &EigenOptions::default()).unwrap();
        let ep2 = eigenpairs(&m2, 32, &EigenOptions::default()).unwrap();
        let d1 = descr(&m1, &ep1, "WKS+HKS+XYZ", 10, 1);
        let d2 = descr(&m2, &ep2, "WKS+HKS+XYZ", 10, 1);
        let (k1, k2) = (9, 7);
        let s1 = MapSide {
            mesh: &m1,
            eigenpairs: &ep1,
            k: k1,
            descriptors: &d1,
        };
        let s2 = MapSide {
            mesh: &m2,
            eigenpairs: &ep2,
            k: k2,
            descriptors: &d2,
        };
        for fix in [true, false] {
            let w = FitWeights {
                fix_constant: fix,
                ..Default::default()
            };
            let pb = FitProblem::new(s1, s2, &w).unwrap();
            let c = pb.solve_with(Solver::Direct).unwrap();
            let g = pb.gradient(&c.c).unwrap();
            let free = if fix { k2 } else { 0 };
            let g0 = pb.gradient(&vec![0.0; k1 * k2]).unwrap();
            let gscale = g0.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-30);
            let gmax = g[free..].iter().fold(0.0f64, |a, x| a.max(x.abs()));
            assert!(gmax < 1e-9 * gscale, "gradient {gmax} vs {gscale}");
            if fix {
                assert_eq!(&c.c[..k2], pb.constant_column());
            }
            // Any perturbation of the free entries raises the energy.
            let e0 = pb.energy(&c.c).unwrap().total;
            for t in [free, free + 3, k1 * k2 - 1] {
                let mut cp = c.c.clone();
                cp[t] += 1e-3;
                assert!(pb.energy(&cp).unwrap().total > e0);
            }
            let cg = pb
                .solve_with(Solver::ConjugateGradient {
                    tol: 1e-13,
                    max_iter: 10_000,
                })
                .unwrap();
            let cscale = c.c.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            assert!(
                max_abs_diff(&cg.c, &c.c) < 1e-7 * cscale,
                "cg {}",
                max_abs_diff(&cg.c, &c.c)
            );
        }
        // Energy / gradient consistency by central differences at a random point.
        let pb = FitProblem::new(s1, s2, &FitWeights::default()).unwrap();
        let mut rng = crate::fixtures::Lcg(11);
        let x: Vec<f64> = (0..k1 * k2).map(|_| rng.next() - 0.5).collect();
        let g = pb.gradient(&x).unwrap();
        let h = 1e-5;
        for t in [0, 5, 17, k1 * k2 - 1] {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[t] += h;
            xm[t] -= h;
            let fd = (pb.energy(&xp).unwrap().total - pb.energy(&xm).unwrap().total) / (2.0 * h);
            assert!(
                (fd - g[t]).abs() < 1e-6 * (1.0 + g[t].abs()),
                "entry {t}: fd {fd} vs {}",
                g[t]
            );
        }
        // The dense normal matrix is the linear part of the gradient.
        let hm = pb.normal_matrix();
        let nu = k1 * k2;
        let gx = pb.gradient(&x).unwrap();
        let g0 = pb.gradient(&vec![0.0; nu]).unwrap();
        for r in 0..nu {
            let hx: f64 = (0..nu).map(|c| hm[r + nu * c] * x[c]).sum();
            assert!((hx - (gx[r] - g0[r])).abs() < 1e-10 * (1.0 + hx.abs()));
        }
    }

    #[test]
    fn singular_system_gives_the_minimum_norm_solution() {
        // Only the Laplacian term, between a mesh and itself: H is diagonal
        // with zeros where the eigenvalues coincide (the diagonal of C).
        let m = dynmesh_mesh::shapes::torus(1.0, 0.3, 16, 8);
        let ep = eigenpairs(&m, 8, &EigenOptions::default()).unwrap();
        let d = vec![1.0; ep.n];
        let s = MapSide {
            mesh: &m,
            eigenpairs: &ep,
            k: 6,
            descriptors: &d,
        };
        let w = FitWeights {
            w_descr: 0.0,
            w_dcomm: 0.0,
            w_orient: 0.0,
            ..Default::default()
        };
        let c = FitProblem::new(s, s, &w).unwrap().solve().unwrap();
        assert!((c.get(0, 0) - 1.0).abs() < 1e-12);
        assert!(c.c[6..].iter().all(|x| x.abs() < 1e-12));
        assert!(FitProblem::new(s, s, &FitWeights { w_lap: -1.0, ..w }).is_err());
        let short = vec![1.0; ep.n - 1];
        assert!(
            FitProblem::new(
                s,
                MapSide {
                    descriptors: &short,
                    ..s
                },
                &w
            )
            .is_err()
        );
        assert!(FitProblem::new(s, MapSide { k: 9, ..s }, &w).is_err());
    }

    #[test]
    fn orientation_term_breaks_the_mirror_ambiguity() {
        let (m1, sigma) = mirror_symmetric_surface(3);
        // Mesh 2: a mirror-symmetric non-rigid deformation of mesh 1 (same
        // connectivity), so the true map is the identity of the vertices and
        // `sigma` is its mirror.
        let m2 = symmetric_deformation(&m1);
        let k = 12;
        let ep1 = eigenpairs(&m1, 30, &EigenOptions::default()).unwrap();
        let ep2 = eigenpairs(&m2, 30, &EigenOptions::default()).unwrap();
        let n = ep1.n;
        let truth: Vec<u32> = (0..n as u32).collect();
        let mirror: Vec<u32> = sigma.iter().map(|&i| i as u32).collect();
        let c_true = p2p_to_fm(&truth, &ep1, k, &ep2, k).unwrap();
        let c_mirror = p2p_to_fm(&mirror, &ep1, k, &ep2, k).unwrap();
        let energies = |spec: &str, w: &FitWeights| {
            let d1 = descr(&m1, &ep1, spec, 30, 3);
            let d2 = descr(&m2, &ep2, spec, 30, 3);
            let pb = FitProblem::new(
                MapSide {
                    mesh: &m1,
                    eigenpairs: &ep1,
                    k,
                    descriptors: &d1,
                },
                MapSide {
                    mesh: &m2,
                    eigenpairs: &ep2,
                    k,
                    descriptors: &d2,
                },
                w,
            )
            .unwrap();
            let fit = pb.solve().unwrap();
            (
                pb.energy(&c_true.c).unwrap(),
                pb.energy(&c_mirror.c).unwrap(),
                fit,
            )
        };
        let dist = |a: &FunctionalMap, b: &FunctionalMap| {
            a.c.iter()
                .zip(&b.c)
                .map(|(x, y)| (x - y).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        // Share of the vertices off the symmetry plane that the fitted map
        // sends to the correct side (1: true map, 0: mirror).
        let x = |i: usize| m1.vertices()[i][0];
        let side = |fit: &FunctionalMap| {
            let p2p = fm_to_p2p(fit, &ep1, &ep2).unwrap();
            let off: Vec<usize> = (0..n).filter(|&j| x(j).abs() > 0.2).collect();
            off.iter()
                .filter(|&&j| x(p2p[j] as usize) * x(j) > 0.0)
                .count() as f64
                / off.len() as f64
        };
        // Intrinsic descriptors only: the mirror is exactly as good.
        let intrinsic = FitWeights {
            w_orient: 0.0,
            ..Default::default()
        };
        let (et, em, _) = energies("0.6*WKS+0.4*MKS", &intrinsic);
        assert!(et.total > 0.0);
        assert!(
            (et.total - em.total).abs() <= 1e-8 * et.total,
            "true {et:?} mirror {em:?}"
        );
        // The orientation term: the true map wins by far, and so does the fit.
        let (et, em, fit) = energies("0.6*WKS+0.4*MKS", &FitWeights::default());
        assert!((et.descr - em.descr).abs() <= 1e-8 * et.descr.max(1e-30));
        assert!(
            em.orient > 10.0 * et.orient,
            "orient true {} mirror {}",
            et.orient,
            em.orient
        );
        assert!(em.total > 2.0 * et.total);
        assert!(
            dist(&fit, &c_true) < dist(&fit, &c_mirror),
            "{} {}",
            dist(&fit, &c_true),
            dist(&fit, &c_mirror)
        );
        assert!(side(&fit) > 0.9, "correct side {}", side(&fit));
        // An orientation-reversing fit prefers the mirror instead.
        let rev = FitWeights {
            orientation: Orientation::Reversing,
            ..Default::default()
        };
        let (et, em, fit) = energies("0.6*WKS+0.4*MKS", &rev);
        assert!(et.orient > 10.0 * em.orient);
        assert!(dist(&fit, &c_mirror) < dist(&fit, &c_true));
        assert!(side(&fit) < 0.1, "correct side {}", side(&fit));
        // Extrinsic XYZ descriptors also break the tie, without the orientation term.
        let (et, em, fit) = energies("0.7*WKS+0.3*XYZ", &intrinsic);
        assert!(
            em.descr > 10.0 * et.descr,
            "descr true {} mirror {}",
            et.descr,
            em.descr
        );
        assert!(dist(&fit, &c_true) < dist(&fit, &c_mirror));
        assert!(side(&fit) > 0.9, "correct side {}", side(&fit));
    }
}
