//! Sparse symmetric factorisations (faer's simplicial `LLᵀ` and `LDLᵀ`) of a
//! matrix given in full CSR storage, and the Sylvester inertia count.
//!
//! The CSR arrays of a symmetric matrix are, read as CSC, the same matrix, so
//! faer's sparse view is built straight from our `row_ptr`/`col_idx`/`values`
//! (no triplet sort). Only the entries with `col ≤ row` (the lower triangle
//! of the CSR storage) are read; the caller guarantees symmetry.
//!
//! The simplicial (column by column) variants are forced: on mesh Laplacians
//! the factors are so sparse that the supernodal ones are slower, and their
//! triangular solves are sequential and deterministic (same input → same bits).
//! [`Cholesky::factor_two_way`] (the simulator's preconditioners) keeps the
//! simplicial layout for its solves, run on two threads, but computes the
//! values with faer's supernodal numeric factorisation (dense kernels: 2–3×
//! faster on one-ring matrices of 2,562–10,242 vertices) and gathers them
//! into that layout.

use std::sync::Arc;

use dynmesh_mesh::CsrMatrix;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LdltRef, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use crate::SpectralError;

/// Checks that `a` is square and finite and returns its column pointers as
/// `u32` (faer wants one index type for pointers and indices).
fn checked_col_ptr(a: &CsrMatrix) -> Result<Vec<u32>, SpectralError> {
    if a.n_rows() != a.n_cols() {
        return Err(SpectralError::NotSquare {
            rows: a.n_rows(),
            cols: a.n_cols(),
        });
    }
    if a.nnz() > u32::MAX as usize {
        return Err(SpectralError::Factorization(format!(
            "{} stored entries exceed the u32 index range",
            a.nnz()
        )));
    }
    if let Some(pos) = a.values().iter().position(|v| !v.is_finite()) {
        return Err(SpectralError::NonFinite(format!(
            "matrix entry #{pos} is {}",
            a.values()[pos]
        )));
    }
    Ok(a.row_ptr().iter().map(|&p| p as u32).collect())
}

/// Symbolic analysis (AMD ordering + elimination tree, simplicial) of a
/// symmetric sparsity pattern, shared by the `LLᵀ` and `LDLᵀ` numeric
/// factorisations of matrices with that pattern.
#[derive(Debug, Clone)]
pub(crate) struct Pattern {
    n: usize,
    col_ptr: Vec<u32>,
    row_idx: Arc<[u32]>,
    symbolic: Arc<SymbolicCholesky<u32>>,
    /// The two-way split of the elimination tree, when the ordering was
    /// built for it ([`Pattern::new_two_way`]).
    split: Option<TwoWay>,
    /// A supernodal analysis of the same ordering, whose numeric
    /// factorisation (dense kernels) is gathered into the simplicial layout.
    supernodal: Option<Supernodal>,
}

/// A supernodal symbolic factorisation and, for every entry of the
/// simplicial factor, its offset in the supernodal values (the two
/// orderings are topological orderings of one elimination tree, so the
/// factors have the same entries).
#[derive(Debug, Clone)]
struct Supernodal {
    symbolic: Arc<SymbolicCholesky<u32>>,
    gather: Arc<[u32]>,
}

/// A split of the elimination tree of the ordered matrix into two groups
/// of whole subtrees, columns `[0, a)` and `[a, a + b)`, and their common
/// ancestors `[a + b, n)`: the factor is
/// `[L_AA 0 0; 0 L_BB 0; L_TA L_TB L_TT]`, so both substitutions run the
/// two groups on two threads.
#[derive(Debug, Clone, Copy)]
struct TwoWay {
    a: usize,
    b: usize,
}

impl Pattern {
    /// Analyses the pattern of `a` (square, finite values).
    pub(crate) fn new(a: &CsrMatrix) -> Result<Self, SpectralError> {
        let col_ptr = checked_col_ptr(a)?;
        let n = a.n_rows();
        let sym = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, a.col_idx());
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        };
        let symbolic =
            factorize_symbolic_cholesky(sym, Side::Upper, SymmetricOrdering::Amd, params).map_err(
                |e| SpectralError::Factorization(format!("symbolic analysis failed: {e:?}")),
            )?;
        Ok(Self {
            n,
            col_ptr,
            row_idx: a.col_idx().into(),
            symbolic: Arc::new(symbolic),
            split: None,
            supernodal: None,
        })
    }

    /// Like [`Pattern::new`], with the AMD ordering rearranged (a
    /// topological reordering of its elimination tree: the same fill) so
    /// that two halves of the tree are contiguous (see [`TwoWay`]). Falls
    /// back to the plain ordering when the tree has no useful split.
    pub(crate) fn new_two_way(a: &CsrMatrix) -> Result<Self, SpectralError> {
        let amd = Self::new(a)?;
        let SymbolicCholeskyRaw::Simplicial(sym) = amd.symbolic.raw() else {
            return Ok(amd);
        };
        let Some(fwd) = amd.symbolic.perm().map(|p| p.arrays().0.to_vec()) else {
            return Ok(amd);
        };
        let Some((order, split)) = two_way_order(sym.col_ptr(), sym.row_idx()) else {
            return Ok(amd);
        };
        let n = amd.n;
        let new_fwd: Vec<u32> = order.iter().map(|&k| fwd[k]).collect();
        let mut new_inv = vec![0u32; n];
        for (k, &r) in new_fwd.iter().enumerate() {
            new_inv[r as usize] = k as u32;
        }
        let sym_a = SymbolicSparseColMatRef::new_checked(n, n, &amd.col_ptr, None, a.col_idx());
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        };
        let perm = faer::perm::PermRef::new_checked(&new_fwd, &new_inv, n);
        let symbolic = factorize_symbolic_cholesky(sym_a, Side::Upper, SymmetricOrdering::Custom(perm), params)
            .map_err(|e| SpectralError::Factorization(format!("symbolic analysis failed: {e:?}")))?;
        // Keep the split only when the factor has the block structure (and
        // the fill of the AMD ordering).
        let SymbolicCholeskyRaw::Simplicial(s2) = symbolic.raw() else {
            return Ok(amd);
        };
        let (cp, ri) = (s2.col_ptr(), s2.row_idx());
        let (ea, eb) = (split.a, split.a + split.b);
        // Group A columns reach no group B row (group B columns only have
        // rows below their own, in B or the top, by construction).
        let blocked = (0..ea).all(|j| {
            ri[cp[j] as usize + 1..cp[j + 1] as usize].iter().all(|&r| (r as usize) < ea || (r as usize) >= eb)
        });
        if !blocked || symbolic.len_val() != amd.symbolic.len_val() {
            return Ok(amd);
        }
        let mut pattern = Self { symbolic: Arc::new(symbolic), split: Some(split), ..amd };
        pattern.supernodal = pattern.supernodal_for(a, perm)?;
        Ok(pattern)
    }

    /// The supernodal analysis of `a` in the ordering `perm` of this
    /// (simplicial) pattern, with the offset of every simplicial entry in
    /// its values; `None` when an entry has no place there (the tests check
    /// that the gathered values are the simplicial factor's).
    fn supernodal_for(&self, a: &CsrMatrix, perm: faer::perm::PermRef<'_, u32>) -> Result<Option<Supernodal>, SpectralError> {
        let SymbolicCholeskyRaw::Simplicial(simp) = self.symbolic.raw() else {
            return Ok(None);
        };
        let n = self.n;
        let sym_a = SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, a.col_idx());
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let sn = factorize_symbolic_cholesky(sym_a, Side::Upper, SymmetricOrdering::Custom(perm), params)
            .map_err(|e| SpectralError::Factorization(format!("symbolic analysis failed: {e:?}")))?;
        let SymbolicCholeskyRaw::Supernodal(sup) = sn.raw() else {
            return Ok(None);
        };
        let (Some(simp_perm), Some(sn_perm)) = (self.symbolic.perm(), sn.perm()) else {
            return Ok(None);
        };
        let simp_fwd = simp_perm.arrays().0;
        let sn_inv = sn_perm.arrays().1;
        let n_super = sup.n_supernodes();
        let begin = sup.supernode_begin();
        let end = sup.supernode_end();
        let mut owner = vec![0usize; n];
        for s in 0..n_super {
            owner[begin[s] as usize..end[s] as usize].fill(s);
        }
        let (cp, ri) = (simp.col_ptr(), simp.row_idx());
        let mut gather = Vec::with_capacity(ri.len());
        for j in 0..n {
            let kj = sn_inv[simp_fwd[j] as usize] as usize;
            let s = owner[kj];
            let (s0, s1) = (begin[s] as usize, end[s] as usize);
            let below = sup.supernode(s).pattern();
            let rows = (s1 - s0) + below.len();
            let base = sup.col_ptr_for_val()[s] as usize + (kj - s0) * rows;
            for &r in &ri[cp[j] as usize..cp[j + 1] as usize] {
                let kr = sn_inv[simp_fwd[r as usize] as usize] as usize;
                let local = if kr < s1 && kr >= kj {
                    kr - s0
                } else if kr >= s1 {
                    match below.binary_search(&(kr as u32)) {
                        Ok(pos) => (s1 - s0) + pos,
                        Err(_) => return Ok(None),
                    }
                } else {
                    return Ok(None);
                };
                gather.push((base + local) as u32);
            }
        }
        if sn.len_val() > u32::MAX as usize {
            return Ok(None);
        }
        Ok(Some(Supernodal { symbolic: Arc::new(sn), gather: gather.into() }))
    }

    /// Numeric `LLᵀ` of `a` through the supernodal analysis, gathered into
    /// the simplicial layout.
    fn supernodal_llt(&self, sup: &Supernodal, a: &CsrMatrix) -> Result<Vec<f64>, SpectralError> {
        let mut sn_values = vec![0.0; sup.symbolic.len_val()];
        numeric_llt(&sup.symbolic, &mut sn_values, self.view(a))?;
        Ok(sup.gather.iter().map(|&g| sn_values[g as usize]).collect())
    }

    /// Whether `a` has exactly the pattern analysed here (same row pointers
    /// and column indices as the matrix given to [`Pattern::new`]).
    pub(crate) fn matches(&self, a: &CsrMatrix) -> bool {
        a.col_idx() == &self.row_idx[..]
            && a.n_rows() == self.n
            && a.n_cols() == self.n
            && a.row_ptr().len() == self.col_ptr.len()
            && a.row_ptr()
                .iter()
                .zip(&self.col_ptr)
                .all(|(&p, &q)| p == q as usize)
    }

    fn view<'a>(&'a self, a: &'a CsrMatrix) -> SparseColMatRef<'a, u32, f64> {
        let sym =
            SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, a.col_idx());
        SparseColMatRef::new(sym, a.values())
    }

    /// Numeric `LLᵀ` of `a` (same pattern, finite): `Err` when a pivot is not positive.
    pub(crate) fn llt_values(&self, a: &CsrMatrix) -> Result<Vec<f64>, SpectralError> {
        if !self.matches(a) {
            return Err(SpectralError::Factorization(
                "matrix pattern differs from the analysed one".into(),
            ));
        }
        checked_col_ptr(a)?;
        if let Some(sup) = &self.supernodal {
            return self.supernodal_llt(sup, a);
        }
        let mut values = vec![0.0; self.symbolic.len_val()];
        numeric_llt(&self.symbolic, &mut values, self.view(a))?;
        Ok(values)
    }

    /// Numeric `LDLᵀ` of `a` without pivoting (besides the fill-reducing
    /// ordering): `Err` on an exactly zero or non-finite pivot.
    pub(crate) fn ldlt_values(&self, a: &CsrMatrix) -> Result<Vec<f64>, SpectralError> {
        if !self.matches(a) {
            return Err(SpectralError::Factorization(
                "matrix pattern differs from the analysed one".into(),
            ));
        }
        checked_col_ptr(a)?;
        let mut values = vec![0.0; self.symbolic.len_val()];
        let par = Par::Seq;
        let mut mem = MemBuffer::try_new(
            self.symbolic
                .factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
        )
        .map_err(|_| SpectralError::Factorization("out of memory".into()))?;
        self.symbolic
            .factorize_numeric_ldlt::<f64>(
                &mut values,
                self.view(a),
                Side::Upper,
                LdltRegularization::default(),
                par,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| match e {
                faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } => {
                    SpectralError::Factorization(format!(
                        "LDLᵀ met a zero or non-finite pivot at step {}",
                        index.saturating_sub(1)
                    ))
                }
            })?;
        Ok(values)
    }

    /// The pivots `D` of an `LDLᵀ` computed by [`Pattern::ldlt_values`]
    /// (stored first in every column of the simplicial factor).
    pub(crate) fn ldlt_pivots<'a>(&'a self, values: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
        let col_ptr: &[u32] = match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => s.col_ptr(),
            // Never built: the simplicial variant is forced in `new`.
            SymbolicCholeskyRaw::Supernodal(_) => &[],
        };
        col_ptr.windows(2).map(move |w| values[w[0] as usize])
    }
}

/// faer's numeric `LLᵀ` (sequential) of `a` on `symbolic` into `values`.
fn numeric_llt(
    symbolic: &SymbolicCholesky<u32>,
    values: &mut [f64],
    a: SparseColMatRef<'_, u32, f64>,
) -> Result<(), SpectralError> {
    let par = Par::Seq;
    let mut mem = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
        .map_err(|_| SpectralError::Factorization("out of memory".into()))?;
    symbolic
        .factorize_numeric_llt::<f64>(
            values,
            a,
            Side::Upper,
            LltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| match e {
            faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
                SpectralError::NotPositiveDefinite { pivot: index.saturating_sub(1) }
            }
        })?;
    Ok(())
}

/// Factors below this many stored entries are solved on one thread (the
/// split is not worth a thread hand-off).
const TWO_WAY_MIN_NNZ: usize = 20_000;

/// The elimination tree of a simplicial factor (`parent[j] > j`, or
/// `usize::MAX` at a root) and a reordering for [`TwoWay`]: the subtrees
/// hanging off a heavy path from the root are dealt to two groups by
/// weight (stored entries), the path itself is the top. Returns the new
/// order (`order[k]` = old column at position `k`) and the split, or `None`
/// when no split leaves the critical path below 80% of the work.
fn two_way_order(cp: &[u32], ri: &[u32]) -> Option<(Vec<usize>, TwoWay)> {
    let n = cp.len().saturating_sub(1);
    if n < 4 || (cp[n] as usize) < TWO_WAY_MIN_NNZ {
        return None;
    }
    let mut parent = vec![usize::MAX; n];
    for j in 0..n {
        for &r in &ri[cp[j] as usize + 1..cp[j + 1] as usize] {
            let r = r as usize;
            if r > j && r < parent[j] {
                parent[j] = r;
            }
        }
    }
    let weight: Vec<f64> = (0..n).map(|j| (cp[j + 1] - cp[j]) as f64).collect();
    let mut sub = weight.clone();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut roots = Vec::new();
    for j in 0..n {
        match parent[j] {
            usize::MAX => roots.push(j),
            p => {
                sub[p] += sub[j];
                children[p].push(j);
            }
        }
    }
    let total: f64 = weight.iter().sum();
    // Walk down the heaviest child; at every level the candidate groups are
    // the subtrees already left beside the path plus the current children.
    let mut chain: Vec<usize> = Vec::new();
    let mut chain_weight = 0.0;
    let mut beside: Vec<usize> = Vec::new();
    let mut level: Vec<usize> = roots;
    let mut best: Option<(f64, Vec<usize>, Vec<usize>, usize)> = None; // (cost, A roots, B roots, chain length)
    for _ in 0..n {
        let mut cands: Vec<usize> = beside.iter().chain(&level).copied().collect();
        cands.sort_by(|&x, &y| sub[y].total_cmp(&sub[x]).then(x.cmp(&y)));
        let (mut ga, mut gb, mut wa, mut wb) = (Vec::new(), Vec::new(), 0.0, 0.0);
        for &c in &cands {
            if wa <= wb {
                ga.push(c);
                wa += sub[c];
            } else {
                gb.push(c);
                wb += sub[c];
            }
        }
        let cost = chain_weight + wa.max(wb);
        if !gb.is_empty() && best.as_ref().is_none_or(|b| cost < b.0) {
            best = Some((cost, ga, gb, chain.len()));
        }
        // Descend into the heaviest node of this level.
        let Some(&heavy) = level.iter().max_by(|&&x, &&y| sub[x].total_cmp(&sub[y]).then(y.cmp(&x))) else {
            break;
        };
        if chain_weight + weight[heavy] >= best.as_ref().map_or(total, |b| b.0) || beside.len() > 4096 {
            break; // the top alone would cost more than the best split
        }
        beside.extend(level.iter().copied().filter(|&c| c != heavy));
        chain.push(heavy);
        chain_weight += weight[heavy];
        level = children[heavy].clone();
    }
    let (cost, ga, gb, chain_len) = best?;
    if cost > 0.8 * total {
        return None;
    }
    // Label: 0 = group A, 1 = group B, 2 = top (the chain).
    let mut label = vec![u8::MAX; n];
    for &c in &chain[..chain_len] {
        label[c] = 2;
    }
    for &r in &ga {
        label[r] = 0;
    }
    for &r in &gb {
        label[r] = 1;
    }
    for j in (0..n).rev() {
        if label[j] == u8::MAX {
            label[j] = match parent[j] {
                usize::MAX => 2,
                p => label[p],
            };
        }
    }
    let mut order = Vec::with_capacity(n);
    for g in 0..3u8 {
        order.extend((0..n).filter(|&j| label[j] == g));
    }
    let a = label.iter().filter(|&&l| l == 0).count();
    let b = label.iter().filter(|&&l| l == 1).count();
    Some((order, TwoWay { a, b }))
}

/// Sparse symmetric positive definite factorisation `P A Pᵀ = L Lᵀ`
/// (faer's simplicial Cholesky with an AMD fill-reducing ordering `P`) of a
/// symmetric matrix given in full CSR storage.
///
/// Only the entries with `col ≤ row` are read (the caller guarantees
/// symmetry). Factoring and solving are sequential and deterministic.
#[derive(Debug)]
pub struct Cholesky {
    pattern: Pattern,
    values: Vec<f64>,
}

impl Cholesky {
    /// Factors `a` (`n × n`, symmetric, full CSR storage).
    ///
    /// Errors: [`SpectralError::NotSquare`], [`SpectralError::NonFinite`]
    /// (a NaN/inf entry), [`SpectralError::NotPositiveDefinite`] (a pivot
    /// ≤ 0: `a` is not SPD), [`SpectralError::Factorization`].
    pub fn factor(a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        let pattern = Pattern::new(a)?;
        let values = pattern.llt_values(a)?;
        Ok(Cholesky { pattern, values })
    }

    /// Factors `a` like [`Cholesky::factor`], with the fill-reducing
    /// ordering rearranged (same fill) so that [`Cholesky::solve_lanes`]
    /// runs the two halves of the elimination tree on two threads (rayon's
    /// pool) when the factor is large enough; the result does not depend on
    /// the number of threads. Such factors (and their refactorisations) are
    /// computed supernodally and stored simplicially. The ordering, and so the last bits of the
    /// solutions, differ from [`Cholesky::factor`]'s.
    pub fn factor_two_way(a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        let pattern = Pattern::new_two_way(a)?;
        let values = pattern.llt_values(a)?;
        Ok(Cholesky { pattern, values })
    }

    /// Whether the solves of this factor run on two threads (see
    /// [`Cholesky::factor_two_way`]).
    pub fn is_two_way(&self) -> bool {
        self.pattern.split.is_some()
    }

    /// Factors `a`, reusing the symbolic analysis of `self` when `a` has the
    /// same pattern (a time sequence with fixed faces); otherwise a fresh
    /// [`Cholesky::factor`].
    pub fn refactor(&self, a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        if !self.pattern.matches(a) {
            return Cholesky::factor(a);
        }
        checked_col_ptr(a)?;
        let pattern = self.pattern.clone();
        let values = pattern.llt_values(a)?;
        Ok(Cholesky { pattern, values })
    }

    pub(crate) fn from_pattern(pattern: Pattern, a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        let values = pattern.llt_values(a)?;
        Ok(Cholesky { pattern, values })
    }

    /// Dimension `n` of the factored matrix.
    pub fn n(&self) -> usize {
        self.pattern.n
    }

    /// Number of stored entries of the factor `L` (a measure of fill-in).
    pub fn factor_nnz(&self) -> usize {
        self.values.len()
    }

    /// Solves `A x = b` (`b`: `n` entries) and returns `x`.
    ///
    /// # Panics
    /// If `b.len() != n`.
    pub fn solve(&self, b: &[f64]) -> Vec<f64> {
        let mut x = b.to_vec();
        self.solve_in_place(&mut x);
        x
    }

    /// Solves `A x = b` in place (`b`: `n` entries, overwritten by `x`).
    ///
    /// # Panics
    /// If `b.len() != n`.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        self.solve_many(b, 1);
    }

    /// Solves `A X = B` in place for `m` right-hand sides: `b` is `n × m`
    /// column-major (`b[i + n·j]` = row `i` of column `j`). The columns are
    /// processed together (four at a time inside faer's sparse triangular
    /// solves), each column giving the same bits as a single [`Cholesky::solve`].
    ///
    /// # Panics
    /// If `b.len() != n·m`.
    pub fn solve_many(&self, b: &mut [f64], m: usize) {
        let n = self.pattern.n;
        assert_eq!(
            b.len(),
            n * m,
            "solve_many: b must hold n·m = {}·{} values",
            n,
            m
        );
        if n == 0 || m == 0 {
            return;
        }
        let par = Par::Seq;
        // Blocks of at most 64 columns keep the permutation buffer small.
        const BLOCK: usize = 64;
        let mut mem = MemBuffer::new(
            self.pattern
                .symbolic
                .solve_in_place_scratch::<f64>(m.min(BLOCK), par),
        );
        let llt = LltRef::<'_, u32, f64>::new(&self.pattern.symbolic, &self.values);
        for chunk in b.chunks_mut(n * BLOCK) {
            let cols = chunk.len() / n;
            let rhs = MatMut::from_column_major_slice_mut(chunk, n, cols);
            llt.solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut mem));
        }
    }
}

impl Cholesky {
    /// `X = D A⁻¹ D B` for the `m` columns of `b` (`n × m`, column-major,
    /// overwritten), `D = diag(scale)`: the shift-invert operator of the
    /// Lanczos solver. The columns are solved eight at a time, interleaved
    /// row by row (`x[i·8 + c]`), so that every factor entry updates eight
    /// contiguous values (vectorised); the arithmetic per column is the
    /// same as in [`Cholesky::solve_many`] up to the summation order of the
    /// backward substitution. Deterministic.
    pub(crate) fn solve_scaled_block(&self, b: &mut [f64], m: usize, scale: &[f64]) {
        const W: usize = 8;
        let n = self.pattern.n;
        assert_eq!(b.len(), n * m, "solve_scaled_block: b must hold n·m values");
        assert_eq!(
            scale.len(),
            n,
            "solve_scaled_block: scale must hold n values"
        );
        let SymbolicCholeskyRaw::Simplicial(sym) = self.pattern.symbolic.raw() else {
            // Not reached (the analysis forces simplicial): the generic path.
            for col in b.chunks_mut(n) {
                for (x, s) in col.iter_mut().zip(scale) {
                    *x *= s;
                }
            }
            self.solve_many(b, m);
            for col in b.chunks_mut(n) {
                for (x, s) in col.iter_mut().zip(scale) {
                    *x *= s;
                }
            }
            return;
        };
        let cp = sym.col_ptr();
        let ri = sym.row_idx();
        let lv = &self.values;
        let perm = self.pattern.symbolic.perm();
        // Row i of the permuted system is row fwd[i] of the original one.
        let fwd: Vec<usize> = match perm {
            Some(p) => p.arrays().0.iter().map(|&i| i as usize).collect(),
            None => (0..n).collect(),
        };
        let mut x = vec![[0.0f64; W]; n];
        faer::traits::pulp::Arch::new().dispatch(BlockSolve {
            b,
            m,
            n,
            scale,
            cp,
            ri,
            lv,
            fwd: &fwd,
            x: &mut x,
        });
    }
}

impl Cholesky {
    /// Solves `A X = B` in place for `W` right-hand sides stored interleaved
    /// row by row (`x[i][c]` = row `i` of column `c`), so that every factor
    /// entry updates `W` contiguous values. `scratch` is reused between
    /// calls (resized to `n`). For the iterative solvers of the simulator,
    /// which apply the same factor to three velocity components at once.
    /// Deterministic; the arithmetic per column is that of
    /// [`Cholesky::solve_many`] up to the summation order of the backward
    /// substitution.
    ///
    /// # Panics
    /// If `x.len() != n`.
    pub fn solve_lanes<const W: usize>(&self, x: &mut [[f64; W]], scratch: &mut Vec<[f64; W]>) {
        let n = self.pattern.n;
        assert_eq!(x.len(), n, "solve_lanes: x must hold n rows");
        let SymbolicCholeskyRaw::Simplicial(sym) = self.pattern.symbolic.raw() else {
            // Not reached (the analysis forces simplicial): the generic path.
            let mut b = vec![0.0; n * W];
            for (i, xi) in x.iter().enumerate() {
                for c in 0..W {
                    b[i + c * n] = xi[c];
                }
            }
            self.solve_many(&mut b, W);
            for (i, xi) in x.iter_mut().enumerate() {
                for c in 0..W {
                    xi[c] = b[i + c * n];
                }
            }
            return;
        };
        let cp = sym.col_ptr();
        let ri = sym.row_idx();
        let lv = &self.values;
        let fwd = self.pattern.symbolic.perm().map(|p| p.arrays().0);
        scratch.clear();
        match fwd {
            Some(f) => scratch.extend(f.iter().map(|&r| x[r as usize])),
            None => scratch.extend_from_slice(x),
        }
        match self.pattern.split {
            Some(split) => substitute_two_way(cp, ri, lv, &mut scratch[..], split),
            None => faer::traits::pulp::Arch::new().dispatch(LanesSolve { cp, ri, lv, y: &mut scratch[..] }),
        }
        match fwd {
            Some(f) => {
                for (k, &r) in f.iter().enumerate() {
                    x[r as usize] = scratch[k];
                }
            }
            None => x.copy_from_slice(scratch),
        }
    }
}

/// Forward (`L y = x`) and backward (`Lᵀ z = y`) substitution in place on
/// `W` interleaved columns, with the simplicial factor `L` given by its
/// column pointers, row indices and values (diagonal first in each column).
#[inline(always)]
fn substitute_lanes<const W: usize>(cp: &[u32], ri: &[u32], lv: &[f64], y: &mut [[f64; W]]) {
    let n = y.len();
    for j in 0..n {
        let p0 = cp[j] as usize;
        let p1 = cp[j + 1] as usize;
        let d = lv[p0];
        let mut yj = y[j];
        for v in &mut yj {
            *v /= d;
        }
        y[j] = yj;
        for p in p0 + 1..p1 {
            let l = lv[p];
            let yi = &mut y[ri[p] as usize];
            for c in 0..W {
                yi[c] -= l * yj[c];
            }
        }
    }
    for j in (0..n).rev() {
        let p0 = cp[j] as usize;
        let p1 = cp[j + 1] as usize;
        let d = lv[p0];
        let mut acc = [0.0f64; W];
        for p in p0 + 1..p1 {
            let l = lv[p];
            let yi = &y[ri[p] as usize];
            for c in 0..W {
                acc[c] += l * yi[c];
            }
        }
        let yj = &mut y[j];
        for c in 0..W {
            yj[c] = (yj[c] - acc[c]) / d;
        }
    }
}

/// [`substitute_lanes`] for a factor with a [`TwoWay`] split: the two
/// groups on two threads (the group A and B contributions to the top rows
/// are summed afterwards in a fixed order, so the result does not depend
/// on the threads' timing), the top on one.
fn substitute_two_way<const W: usize>(cp: &[u32], ri: &[u32], lv: &[f64], y: &mut [[f64; W]], split: TwoWay) {
    let n = y.len();
    let (ea, eb) = (split.a, split.a + split.b);
    let nt = n - eb;
    let (ya, rest) = y.split_at_mut(ea);
    let (yb, yt) = rest.split_at_mut(split.b);
    let arch = faer::traits::pulp::Arch::new();
    let (acc_a, acc_b) = rayon::join(
        || arch.dispatch(GroupForward { g: Group { cp, ri, lv, lo: 0, eb, y: &mut *ya }, nt }),
        || arch.dispatch(GroupForward { g: Group { cp, ri, lv, lo: ea, eb, y: &mut *yb }, nt }),
    );
    for ((t, a), b) in yt.iter_mut().zip(&acc_a).zip(&acc_b) {
        for c in 0..W {
            t[c] -= a[c] + b[c];
        }
    }
    // The top, whose rows are all its own.
    arch.dispatch(GroupForward { g: Group { cp, ri, lv, lo: eb, eb: n, y: &mut *yt }, nt: 0 });
    arch.dispatch(GroupBackward { g: Group { cp, ri, lv, lo: eb, eb: n, y: &mut *yt }, top: &[] });
    let yt: &[[f64; W]] = yt;
    rayon::join(
        || arch.dispatch(GroupBackward { g: Group { cp, ri, lv, lo: 0, eb, y: ya }, top: yt }),
        || arch.dispatch(GroupBackward { g: Group { cp, ri, lv, lo: ea, eb, y: yb }, top: yt }),
    );
}

/// Forward substitution of the columns `[lo, lo + y.len())` of one group
/// (rows `r < eb` are in `y`, at `r − lo`); returns the sums `Σ L_rj y_j`
/// for the `nt` top rows `r ≥ eb`.
struct GroupForward<'a, const W: usize> {
    g: Group<'a, W>,
    nt: usize,
}

/// The columns `[lo, lo + y.len())` of a simplicial factor whose rows
/// `r < eb` are held in `y` (at `r − lo`).
struct Group<'a, const W: usize> {
    cp: &'a [u32],
    ri: &'a [u32],
    lv: &'a [f64],
    lo: usize,
    eb: usize,
    y: &'a mut [[f64; W]],
}

impl<const W: usize> faer::traits::pulp::WithSimd for GroupForward<'_, W> {
    type Output = Vec<[f64; W]>;

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) -> Self::Output {
        let Self { g: Group { cp, ri, lv, lo, eb, y }, nt } = self;
        let mut acc = vec![[0.0; W]; nt];
        for jl in 0..y.len() {
            let j = lo + jl;
            let (p0, p1) = (cp[j] as usize, cp[j + 1] as usize);
            let d = lv[p0];
            let mut yj = y[jl];
            for v in &mut yj {
                *v /= d;
            }
            y[jl] = yj;
            for p in p0 + 1..p1 {
                let r = ri[p] as usize;
                let l = lv[p];
                let t = if r < eb { &mut y[r - lo] } else { &mut acc[r - eb] };
                if r < eb {
                    for c in 0..W {
                        t[c] -= l * yj[c];
                    }
                } else {
                    for c in 0..W {
                        t[c] += l * yj[c];
                    }
                }
            }
        }
        acc
    }
}

/// Backward substitution of the columns `[lo, lo + y.len())` of one group
/// (rows `r < eb` are in `y`, at `r − lo`), reading the solved top rows
/// `r ≥ eb` from `top`.
struct GroupBackward<'a, const W: usize> {
    g: Group<'a, W>,
    top: &'a [[f64; W]],
}

impl<const W: usize> faer::traits::pulp::WithSimd for GroupBackward<'_, W> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) {
        let Self { g: Group { cp, ri, lv, lo, eb, y }, top } = self;
        for jl in (0..y.len()).rev() {
            let j = lo + jl;
            let (p0, p1) = (cp[j] as usize, cp[j + 1] as usize);
            let d = lv[p0];
            let mut acc = [0.0f64; W];
            for p in p0 + 1..p1 {
                let r = ri[p] as usize;
                let l = lv[p];
                let t = if r < eb { &y[r - lo] } else { &top[r - eb] };
                for c in 0..W {
                    acc[c] += l * t[c];
                }
            }
            let yj = &mut y[jl];
            for c in 0..W {
                yj[c] = (yj[c] - acc[c]) / d;
            }
        }
    }
}

/// [`substitute_lanes`] under the best SIMD instruction set of the machine
/// (runtime dispatch), for [`Cholesky::solve_lanes`].
struct LanesSolve<'a, const W: usize> {
    cp: &'a [u32],
    ri: &'a [u32],
    lv: &'a [f64],
    y: &'a mut [[f64; W]],
}

impl<const W: usize> faer::traits::pulp::WithSimd for LanesSolve<'_, W> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) {
        substitute_lanes::<W>(self.cp, self.ri, self.lv, self.y);
    }
}

/// The interleaved substitutions of [`Cholesky::solve_scaled_block`], run
/// under the best SIMD instruction set of the machine (runtime dispatch).
struct BlockSolve<'a> {
    b: &'a mut [f64],
    m: usize,
    n: usize,
    scale: &'a [f64],
    cp: &'a [u32],
    ri: &'a [u32],
    lv: &'a [f64],
    fwd: &'a [usize],
    x: &'a mut [[f64; 8]],
}

impl faer::traits::pulp::WithSimd for BlockSolve<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) {
        const W: usize = 8;
        let BlockSolve {
            b,
            m,
            n,
            scale,
            cp,
            ri,
            lv,
            fwd,
            x,
        } = self;
        for g0 in (0..m).step_by(W) {
            let gw = (m - g0).min(W);
            for (i, xi) in x.iter_mut().enumerate() {
                let r = fwd[i];
                let s = scale[r];
                *xi = [0.0; W];
                for c in 0..gw {
                    xi[c] = b[r + (g0 + c) * n] * s;
                }
            }
            substitute_lanes::<W>(cp, ri, lv, x);
            for (i, xi) in x.iter().enumerate() {
                let r = fwd[i];
                let s = scale[r];
                for c in 0..gw {
                    b[r + (g0 + c) * n] = xi[c] * s;
                }
            }
        }
    }
}

/// A numeric `LDLᵀ` factorisation (no pivoting beyond the fill-reducing
/// ordering), used for inertia counts and indefinite solves.
#[derive(Debug)]
pub(crate) struct Ldlt {
    pattern: Pattern,
    values: Vec<f64>,
}

impl Ldlt {
    pub(crate) fn factor(a: &CsrMatrix) -> Result<Ldlt, SpectralError> {
        let pattern = Pattern::new(a)?;
        Self::from_pattern(pattern, a)
    }

    pub(crate) fn from_pattern(pattern: Pattern, a: &CsrMatrix) -> Result<Ldlt, SpectralError> {
        let values = pattern.ldlt_values(a)?;
        Ok(Ldlt { pattern, values })
    }

    /// `(negative, zero, positive)` pivot counts = the inertia of `A`
    /// (Sylvester: `P A Pᵀ = L D Lᵀ` is a congruence).
    pub(crate) fn inertia(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for d in self.pattern.ldlt_pivots(&self.values) {
            if d < 0.0 {
                c.0 += 1;
            } else if d == 0.0 {
                c.1 += 1;
            } else {
                c.2 += 1;
            }
        }
        c
    }

    #[allow(dead_code)]
    pub(crate) fn solve_in_place(&self, b: &mut [f64]) {
        let n = self.pattern.n;
        let par = Par::Seq;
        let mut mem = MemBuffer::new(self.pattern.symbolic.solve_in_place_scratch::<f64>(1, par));
        let ldlt = LdltRef::<'_, u32, f64>::new(&self.pattern.symbolic, &self.values);
        ldlt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(b, n, 1),
            par,
            MemStack::new(&mut mem),
        );
    }
}

/// `alpha·diag(mass) + beta·W`, with the pattern of `w` (`n × n`, which must
/// store its diagonal; `mass`: `n` entries, the lumped mass / vertex areas).
///
/// With the mesh convention (`W` negative semi-definite, `mass > 0`),
/// `mass_plus_stiffness(w, m, σ, −1)` is the SPD matrix `−W + σM` of the
/// shift-invert solves and `(w, m, 1, −t)` the implicit heat step `M − tW`.
///
/// # Panics
/// If `mass.len() != n` or a diagonal entry of `w` is not stored.
pub fn mass_plus_stiffness(w: &CsrMatrix, mass: &[f64], alpha: f64, beta: f64) -> CsrMatrix {
    let n = w.n_rows();
    assert_eq!(
        mass.len(),
        n,
        "mass_plus_stiffness: mass must have n = {n} entries"
    );
    let mut values: Vec<f64> = w.values().iter().map(|&v| beta * v).collect();
    let rp = w.row_ptr();
    let ci = w.col_idx();
    for i in 0..n {
        let row = &ci[rp[i]..rp[i + 1]];
        let k = row.binary_search(&(i as u32)).unwrap_or_else(|_| {
            panic!("mass_plus_stiffness: W does not store its diagonal entry ({i}, {i})")
        });
        values[rp[i] + k] += alpha * mass[i];
    }
    CsrMatrix::from_parts(n, w.n_cols(), rp.to_vec(), ci.to_vec(), values)
        .unwrap_or_else(|e| panic!("mass_plus_stiffness: pattern of W is invalid: {e}"))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use dynmesh_mesh::shapes::icosphere;
    use dynmesh_mesh::{cotan_laplacian, vertex_areas};

    #[allow(clippy::needless_range_loop)]
    fn dense_solve(a: &[Vec<f64>], b: &[f64]) -> Vec<f64> {
        // Gaussian elimination with partial pivoting.
        let n = b.len();
        let mut m: Vec<Vec<f64>> = a
            .iter()
            .zip(b)
            .map(|(r, &bi)| r.iter().copied().chain([bi]).collect())
            .collect();
        for c in 0..n {
            let p = (c..n)
                .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
                .unwrap();
            m.swap(c, p);
            for r in c + 1..n {
                let f = m[r][c] / m[c][c];
                for k in c..=n {
                    m[r][k] -= f * m[c][k];
                }
            }
        }
        let mut x = vec![0.0; n];
        for r in (0..n).rev() {
            let s: f64 = (r + 1..n).map(|k| m[r][k] * x[k]).sum();
            x[r] = (m[r][n] - s) / m[r][r];
        }
        x
    }

    fn spd_matrix() -> CsrMatrix {
        let mesh = icosphere(1, 1.0);
        let w = cotan_laplacian(&mesh);
        let m = vertex_areas(&mesh);
        mass_plus_stiffness(&w, &m, 1.0, -0.1)
    }

    fn rhs(n: usize, seed: u64) -> Vec<f64> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
            })
            .collect()
    }

    #[test]
    fn solve_matches_dense() {
        let a = spd_matrix();
        let n = a.n_rows();
        let chol = Cholesky::factor(&a).unwrap();
        assert_eq!(chol.n(), n);
        let b = rhs(n, 7);
        let x = chol.solve(&b);
        let xd = dense_solve(&a.to_dense(), &b);
        let err = x
            .iter()
            .zip(&xd)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        let xn = xd.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(err <= 1e-12 * xn, "err {err}");
        let r = a.mul_vec(&x);
        let res = r
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        let bn = b.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(res <= 1e-12 * bn, "residual {res}");
    }

    #[test]
    fn solve_lanes_matches_single_solves() {
        let a = spd_matrix();
        let n = a.n_rows();
        let chol = Cholesky::factor(&a).unwrap();
        let cols: Vec<Vec<f64>> = (0..3).map(|k| rhs(n, 11 + k)).collect();
        let mut lanes: Vec<[f64; 4]> = (0..n).map(|i| [cols[0][i], cols[1][i], cols[2][i], 0.0]).collect();
        let mut scratch = Vec::new();
        chol.solve_lanes(&mut lanes, &mut scratch);
        for (k, col) in cols.iter().enumerate() {
            let x = chol.solve(col);
            for i in 0..n {
                assert!((lanes[i][k] - x[i]).abs() <= 1e-13 * (1.0 + x[i].abs()), "column {k} row {i}");
            }
        }
        assert!(lanes.iter().all(|l| l[3] == 0.0));
    }

    #[test]
    fn two_way_factor_has_the_same_fill_and_solves_identically_on_any_thread_count() {
        let mesh = icosphere(4, 1.0);
        let a = mass_plus_stiffness(&cotan_laplacian(&mesh), &vertex_areas(&mesh), 1.0, -0.01);
        let n = a.n_rows();
        let plain = Cholesky::factor(&a).unwrap();
        let split = Cholesky::factor_two_way(&a).unwrap();
        assert!(split.is_two_way() && !plain.is_two_way());
        assert!(split.pattern.supernodal.is_some(), "factored through the supernodal analysis");
        // The gathered supernodal values are the simplicial factor's.
        let mut simplicial = split.pattern.clone();
        simplicial.supernodal = None;
        let reference = simplicial.llt_values(&a).unwrap();
        let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert_eq!(reference.len(), split.values.len());
        for (x, y) in reference.iter().zip(&split.values) {
            assert!((x - y).abs() <= 1e-12 * scale, "{x} vs {y}");
        }
        assert_eq!(split.factor_nnz(), plain.factor_nnz(), "a topological reordering keeps the fill");
        let cols: Vec<Vec<f64>> = (0..3).map(|k| rhs(n, 5 + k)).collect();
        let lanes: Vec<[f64; 3]> = (0..n).map(|i| [cols[0][i], cols[1][i], cols[2][i]]).collect();
        let solve_on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut x = lanes.clone();
            pool.install(|| split.solve_lanes(&mut x, &mut Vec::new()));
            x
        };
        let (one, two) = (solve_on(1), solve_on(2));
        assert_eq!(one, two, "the result does not depend on the threads");
        for (k, col) in cols.iter().enumerate() {
            let x = plain.solve(col);
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                assert!((two[i][k] - x[i]).abs() <= 1e-12 * scale, "column {k} row {i}");
            }
        }
        // Refactoring keeps the ordering; small factors are not split.
        assert!(split.refactor(&a).unwrap().is_two_way());
        assert!(!Cholesky::factor_two_way(&spd_matrix()).unwrap().is_two_way());
    }

    #[test]
    fn solve_scaled_block_matches_solve_many() {
        let a = spd_matrix();
        let n = a.n_rows();
        let chol = Cholesky::factor(&a).unwrap();
        let scale: Vec<f64> = (0..n).map(|i| 0.5 + (i % 7) as f64 * 0.25).collect();
        for m in [1usize, 3, 8, 11, 16] {
            let b = rhs(n * m, 7 + m as u64);
            let mut x = b.clone();
            chol.solve_scaled_block(&mut x, m, &scale);
            let mut y = b.clone();
            for col in y.chunks_mut(n) {
                for (v, s) in col.iter_mut().zip(&scale) {
                    *v *= s;
                }
            }
            chol.solve_many(&mut y, m);
            for col in y.chunks_mut(n) {
                for (v, s) in col.iter_mut().zip(&scale) {
                    *v *= s;
                }
            }
            let ymax = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for (p, q) in x.iter().zip(&y) {
                assert!((p - q).abs() <= 1e-13 * ymax, "{p} vs {q} (m = {m})");
            }
        }
    }

    #[test]
    fn solve_many_equals_repeated_solve() {
        let a = spd_matrix();
        let n = a.n_rows();
        let chol = Cholesky::factor(&a).unwrap();
        for m in [1usize, 3, 5, 8, 70] {
            let b = rhs(n * m, m as u64);
            let mut x = b.clone();
            chol.solve_many(&mut x, m);
            for j in 0..m {
                let single = chol.solve(&b[j * n..(j + 1) * n]);
                assert_eq!(&x[j * n..(j + 1) * n], &single[..], "column {j} of {m}");
            }
        }
        let mut y = rhs(n, 3);
        let z = chol.solve(&y);
        chol.solve_in_place(&mut y);
        assert_eq!(y, z);
    }

    #[test]
    fn rejects_bad_input() {
        let mesh = icosphere(1, 1.0);
        let w = cotan_laplacian(&mesh);
        let m = vertex_areas(&mesh);
        // W itself is negative semi-definite.
        assert!(matches!(
            Cholesky::factor(&w),
            Err(SpectralError::NotPositiveDefinite { .. })
        ));
        // −W is only semi-definite: singular (a tiny or zero last pivot) or an error, never a silent success with garbage.
        let indefinite = mass_plus_stiffness(&w, &m, -1.0, -1.0);
        assert!(Cholesky::factor(&indefinite).is_err());
        let mut bad = spd_matrix();
        bad.values_mut()[3] = f64::NAN;
        assert!(matches!(
            Cholesky::factor(&bad),
            Err(SpectralError::NonFinite(_))
        ));
        let rect = CsrMatrix::from_triplets(2, 3, &[(0, 0, 1.0)]).unwrap();
        assert!(matches!(
            Cholesky::factor(&rect),
            Err(SpectralError::NotSquare { .. })
        ));
    }

    #[test]
    fn refactor_reuses_pattern() {
        let mesh = icosphere(2, 1.0);
        let w = cotan_laplacian(&mesh);
        let m = vertex_areas(&mesh);
        let a1 = mass_plus_stiffness(&w, &m, 1.0, -1.0);
        let a2 = mass_plus_stiffness(&w, &m, 2.0, -0.5);
        let c1 = Cholesky::factor(&a1).unwrap();
        let c2 = c1.refactor(&a2).unwrap();
        let b = rhs(a2.n_rows(), 11);
        assert_eq!(c2.solve(&b), Cholesky::factor(&a2).unwrap().solve(&b));
    }

    #[test]
    fn ldlt_inertia() {
        let mesh = icosphere(2, 1.0);
        let w = cotan_laplacian(&mesh);
        let m = vertex_areas(&mesh);
        // −W − σM with σ between λ₀ = 0 and λ₁ ≈ 2: one negative pivot.
        let a = mass_plus_stiffness(&w, &m, -1.0, -1.0);
        let l = Ldlt::factor(&a).unwrap();
        let (neg, zero, pos) = l.inertia();
        assert_eq!((neg, zero, pos), (1, 0, a.n_rows() - 1));
        let b = rhs(a.n_rows(), 5);
        let mut x = b.clone();
        l.solve_in_place(&mut x);
        let r = a.mul_vec(&x);
        let res = r
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(res < 1e-10, "{res}");
    }
}
