//! Sparse symmetric factorisations (faer's simplicial `LLᵀ` and `LDLᵀ`) of a
//! matrix given in full CSR storage, and the Sylvester inertia count.
//!
//! The CSR arrays of a symmetric matrix are, read as CSC, the same matrix, so
//! faer's sparse view is built straight from our `row_ptr`/`col_idx`/`values`
//! (no triplet sort). Only the entries with `col ≤ row` (the lower triangle
//! of the CSR storage) are read; the caller guarantees symmetry.
//!
//! [`Cholesky::factor`] and the `LDLᵀ` force the simplicial (column by
//! column) variants: on mesh Laplacians faer's supernodal solves are slower
//! for a single right-hand side, and the simplicial triangular solves are
//! sequential and deterministic (same input → same bits).
//! [`Cholesky::factor_two_way`] (the simulator's preconditioners) is
//! supernodal instead: faer's supernodal numeric factorisation (dense
//! kernels: 2–3× faster on one-ring matrices of 2,562–10,242 vertices) in
//! a nested-dissection ordering (`crate::dissection`: 14% fewer factor
//! entries and 43% fewer factorisation flops than AMD at 10,242 vertices)
//! rearranged so that its elimination tree splits into two halves, and its own
//! triangular solves on interleaved columns ([`Cholesky::solve_lanes`]),
//! which run the halves on two threads and treat every supernode as a
//! dense block (one row index per block row instead of one per entry).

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
use crate::dissection::nested_dissection;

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

/// Symbolic analysis (fill-reducing ordering + elimination tree, simplicial) of a
/// symmetric sparsity pattern, shared by the `LLᵀ` and `LDLᵀ` numeric
/// factorisations of matrices with that pattern.
#[derive(Debug, Clone)]
pub(crate) struct Pattern {
    n: usize,
    col_ptr: Vec<u32>,
    row_idx: Arc<[u32]>,
    symbolic: Arc<SymbolicCholesky<u32>>,
    /// A supernodal analysis of the same ordering, cut by its two-way split
    /// ([`Pattern::new_two_way`]): when present, the factor's values are
    /// supernodal (see [`Supernodal`]).
    supernodal: Option<Supernodal>,
}

/// A supernodal symbolic factorisation in the same ordering as the
/// simplicial pattern (faer keeps a given ordering; checked), cut into the
/// pieces of the two-way lanes solve: the parts of every supernode in
/// group A, group B and the top of a [`TwoWay`] split.
#[derive(Debug, Clone)]
struct Supernodal {
    symbolic: Arc<SymbolicCholesky<u32>>,
    split: TwoWay,
    /// Group A's pieces, then group B's from `ends[0]`, then the top's from `ends[1]`.
    pieces: Arc<[Piece]>,
    ends: [usize; 2],
    /// The rows below the diagonal block of every supernode, concatenated.
    below: Arc<[u32]>,
    /// The most rows beyond one piece (scratch size of the solves).
    max_off: usize,
}

/// Columns `[j0, j1)` of the supernode with columns `[s0, s1)`, whose
/// values (column-major, `s1 − s0` diagonal-block rows then the rows
/// `below[b0..b1]`) start at `base`.
#[derive(Debug, Clone, Copy)]
struct Piece {
    s0: usize,
    s1: usize,
    j0: usize,
    j1: usize,
    base: usize,
    b0: usize,
    b1: usize,
    /// How many of the [`Piece::off`] rows are in the piece's own group
    /// (they come first: the rows are ascending); the others are top rows.
    local: usize,
}

impl Piece {
    /// Rows of every column of the supernode.
    fn rows(&self) -> usize {
        self.s1 - self.s0 + self.b1 - self.b0
    }

    /// Rows after the piece's own columns: the rest of the diagonal block
    /// and the rows below it (contiguous in every column's values).
    fn off(&self) -> usize {
        self.s1 - self.j1 + self.b1 - self.b0
    }

    /// The row index of each of the [`Piece::off`] rows.
    fn off_rows<'a>(&self, below: &'a [u32]) -> impl Iterator<Item = usize> + 'a {
        (self.j1..self.s1).chain(below[self.b0..self.b1].iter().map(|&r| r as usize))
    }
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
        let symbolic = analyse(&col_ptr, a, SymmetricOrdering::Amd, SupernodalThreshold::FORCE_SIMPLICIAL)?;
        Ok(Self {
            n,
            col_ptr,
            row_idx: a.col_idx().into(),
            symbolic: Arc::new(symbolic),
            supernodal: None,
        })
    }

    /// [`Pattern::new`], or the same analysis in the nested-dissection
    /// order of the graph of `a` (`crate::dissection`) when that has the
    /// smaller factor (on mesh matrices: 6% fewer entries, 30% fewer
    /// factorisation flops at 2,562 vertices; 14% and 43% at 10,242).
    fn nested_or_amd(a: &CsrMatrix) -> Result<Self, SpectralError> {
        let amd = Self::new(a)?;
        let n = amd.n;
        let fwd: Vec<u32> = nested_dissection(a.row_ptr(), a.col_idx()).into_iter().map(|v| v as u32).collect();
        let inv = inverse(&fwd);
        let perm = faer::perm::PermRef::new_checked(&fwd, &inv, n);
        let nested = analyse(&amd.col_ptr, a, SymmetricOrdering::Custom(perm), SupernodalThreshold::FORCE_SIMPLICIAL)?;
        if nested.len_val() < amd.symbolic.len_val() {
            return Ok(Self { symbolic: Arc::new(nested), ..amd });
        }
        Ok(amd)
    }

    /// Like [`Pattern::nested_or_amd`], with its ordering rearranged (a
    /// topological reordering of its elimination tree: the same fill) so
    /// that two halves of the tree are contiguous (see [`TwoWay`]). Falls
    /// back to the plain ordering when the tree has no useful split.
    pub(crate) fn new_two_way(a: &CsrMatrix) -> Result<Self, SpectralError> {
        let base = Self::nested_or_amd(a)?;
        let SymbolicCholeskyRaw::Simplicial(sym) = base.symbolic.raw() else {
            return Ok(base);
        };
        let Some(fwd) = base.symbolic.perm().map(|p| p.arrays().0.to_vec()) else {
            return Ok(base);
        };
        let Some((order, split)) = two_way_order(sym.col_ptr(), sym.row_idx()) else {
            return Ok(base);
        };
        let n = base.n;
        let new_fwd: Vec<u32> = order.iter().map(|&k| fwd[k]).collect();
        let new_inv = inverse(&new_fwd);
        let perm = faer::perm::PermRef::new_checked(&new_fwd, &new_inv, n);
        let symbolic =
            analyse(&base.col_ptr, a, SymmetricOrdering::Custom(perm), SupernodalThreshold::FORCE_SIMPLICIAL)?;
        // Keep the split only when the factor has the block structure (and
        // the fill of the base ordering).
        let SymbolicCholeskyRaw::Simplicial(s2) = symbolic.raw() else {
            return Ok(base);
        };
        let (cp, ri) = (s2.col_ptr(), s2.row_idx());
        let (ea, eb) = (split.a, split.a + split.b);
        // Group A columns reach no group B row (group B columns only have
        // rows below their own, in B or the top, by construction).
        let blocked = (0..ea).all(|j| {
            ri[cp[j] as usize + 1..cp[j + 1] as usize].iter().all(|&r| (r as usize) < ea || (r as usize) >= eb)
        });
        if !blocked || symbolic.len_val() != base.symbolic.len_val() {
            return Ok(base);
        }
        let mut pattern = Self { symbolic: Arc::new(symbolic), ..base };
        // The split's solves are supernodal only: without a supernodal
        // analysis the reordered pattern solves on one thread.
        pattern.supernodal = pattern.supernodal_for(a, perm, split)?;
        Ok(pattern)
    }

    /// The supernodal analysis of `a` in the ordering `perm` of this
    /// (simplicial) pattern, cut into the pieces of `split`; `None` when
    /// faer changed the ordering or a piece of group A reaches a row of
    /// group B (neither happens on the tested meshes).
    fn supernodal_for(
        &self,
        a: &CsrMatrix,
        perm: faer::perm::PermRef<'_, u32>,
        split: TwoWay,
    ) -> Result<Option<Supernodal>, SpectralError> {
        let n = self.n;
        let sn = analyse(&self.col_ptr, a, SymmetricOrdering::Custom(perm), SupernodalThreshold::FORCE_SUPERNODAL)?;
        let SymbolicCholeskyRaw::Supernodal(sup) = sn.raw() else {
            return Ok(None);
        };
        let (Some(simp_perm), Some(sn_perm)) = (self.symbolic.perm(), sn.perm()) else {
            return Ok(None);
        };
        if simp_perm.arrays().0 != sn_perm.arrays().0 {
            return Ok(None);
        }
        let (ea, eb) = (split.a, split.a + split.b);
        let (begin, end, val_ptr) = (sup.supernode_begin(), sup.supernode_end(), sup.col_ptr_for_val());
        let mut below = Vec::new();
        let mut groups: [Vec<Piece>; 3] = Default::default();
        for s in 0..sup.n_supernodes() {
            let (s0, s1) = (begin[s] as usize, end[s] as usize);
            let b0 = below.len();
            below.extend_from_slice(sup.supernode(s).pattern());
            let b1 = below.len();
            for (g, (lo, hi)) in [(0, ea), (ea, eb), (eb, n)].into_iter().enumerate() {
                let (j0, j1) = (s0.max(lo), s1.min(hi));
                if j0 < j1 {
                    let mut p = Piece { s0, s1, j0, j1, base: val_ptr[s] as usize, b0, b1, local: 0 };
                    let own = if g == 2 { n } else { eb };
                    p.local = p.off_rows(&below).filter(|&r| r < own).count();
                    groups[g].push(p);
                }
            }
        }
        let ascending = |p: &Piece| p.off_rows(&below).zip(p.off_rows(&below).skip(1)).all(|(r, q)| r < q);
        if groups[0].iter().any(|p| p.off_rows(&below).any(|r| (ea..eb).contains(&r)))
            || !groups.iter().flatten().all(ascending)
        {
            return Ok(None);
        }
        let max_off = groups.iter().flatten().map(Piece::off).max().unwrap_or(0);
        let ends = [groups[0].len(), groups[0].len() + groups[1].len()];
        let pieces: Vec<Piece> = groups.into_iter().flatten().collect();
        Ok(Some(Supernodal {
            symbolic: Arc::new(sn),
            split,
            pieces: pieces.into(),
            ends,
            below: below.into(),
            max_off,
        }))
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
            let mut values = vec![0.0; sup.symbolic.len_val()];
            numeric_llt(&sup.symbolic, &mut values, self.view(a))?;
            return Ok(values);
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

/// The inverse of the permutation `fwd` (`inv[fwd[k]] = k`).
fn inverse(fwd: &[u32]) -> Vec<u32> {
    let mut inv = vec![0u32; fwd.len()];
    for (k, &r) in fwd.iter().enumerate() {
        inv[r as usize] = k as u32;
    }
    inv
}

/// faer's symbolic Cholesky analysis of the pattern of `a` (column
/// pointers `col_ptr`) in `ordering`, simplicial or supernodal by `kind`.
fn analyse(
    col_ptr: &[u32],
    a: &CsrMatrix,
    ordering: SymmetricOrdering<'_, u32>,
    kind: SupernodalThreshold,
) -> Result<SymbolicCholesky<u32>, SpectralError> {
    let n = a.n_rows();
    let sym = SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, a.col_idx());
    let params = CholeskySymbolicParams { supernodal_flop_ratio_threshold: kind, ..Default::default() };
    factorize_symbolic_cholesky(sym, Side::Upper, ordering, params)
        .map_err(|e| SpectralError::Factorization(format!("symbolic analysis failed: {e:?}")))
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
/// Inside this crate the same type also holds the signed factor
/// `L̃ S L̃ᵀ` of an indefinite matrix ([`Cholesky::signed_from_pattern`]).
#[derive(Debug)]
pub struct Cholesky {
    pattern: Pattern,
    values: Vec<f64>,
    /// `1 / L_jj` of a supernodal factor (empty otherwise).
    inv_diag: Vec<f64>,
    /// `S` of a signed factor `P A Pᵀ = L̃ S L̃ᵀ` ([`Cholesky::signed_from_pattern`]:
    /// ±1 by column, in the factor's ordering); empty for `LLᵀ`.
    signs: Vec<f64>,
}

impl Cholesky {
    fn new(pattern: Pattern, values: Vec<f64>) -> Cholesky {
        let v = &values;
        let inv_diag = match &pattern.supernodal {
            Some(sup) => sup
                .pieces
                .iter()
                .flat_map(|p| (p.j0..p.j1).map(move |j| 1.0 / v[p.base + (j - p.s0) * (p.rows() + 1)]))
                .collect(),
            None => Vec::new(),
        };
        Cholesky { pattern, values, inv_diag, signs: Vec::new() }
    }

    /// The signed factor `P A Pᵀ = L̃ S L̃ᵀ` of a symmetric, possibly
    /// indefinite `a` (the shift-invert operator of the eigensolver with its
    /// shift inside the spectrum): faer's simplicial `LDLᵀ` without pivoting
    /// beyond the fill-reducing ordering, rewritten as `L̃ = L |D|^{1/2}`
    /// and `S = sign D`, so that every solve of this type (the interleaved
    /// substitutions apply `S` between the forward and the backward sweep)
    /// serves it. `Err` ([`SpectralError::Factorization`]) on an exactly
    /// zero or non-finite pivot.
    pub(crate) fn signed_from_pattern(pattern: Pattern, a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        let mut values = pattern.ldlt_values(a)?;
        let col_ptr: Vec<u32> = match pattern.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => s.col_ptr().to_vec(),
            SymbolicCholeskyRaw::Supernodal(_) => {
                return Err(SpectralError::Factorization("signed factor of a supernodal analysis".into()));
            }
        };
        let mut signs = Vec::with_capacity(pattern.n);
        for w in col_ptr.windows(2) {
            let (p0, p1) = (w[0] as usize, w[1] as usize);
            let d = values[p0];
            let r = d.abs().sqrt();
            signs.push(d.signum());
            values[p0] = r;
            for v in &mut values[p0 + 1..p1] {
                *v *= r;
            }
        }
        Ok(Cholesky { pattern, values, inv_diag: Vec::new(), signs })
    }

    /// Number of negative pivots of a signed factor: by Sylvester's law of
    /// inertia, the number of negative eigenvalues of `A` (0 for `LLᵀ`).
    pub(crate) fn negative_count(&self) -> usize {
        self.signs.iter().filter(|&&s| s < 0.0).count()
    }

    /// Factors `a` (`n × n`, symmetric, full CSR storage).
    ///
    /// Errors: [`SpectralError::NotSquare`], [`SpectralError::NonFinite`]
    /// (a NaN/inf entry), [`SpectralError::NotPositiveDefinite`] (a pivot
    /// ≤ 0: `a` is not SPD), [`SpectralError::Factorization`].
    pub fn factor(a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        let pattern = Pattern::new(a)?;
        let values = pattern.llt_values(a)?;
        Ok(Cholesky::new(pattern, values))
    }

    /// Factors `a` like [`Cholesky::factor`], in a nested-dissection
    /// ordering when that fills less than the approximate minimum degree
    /// (on mesh matrices it does), rearranged (same fill) so that [`Cholesky::solve_lanes`]
    /// runs the two halves of the elimination tree on two threads (rayon's
    /// pool) when the factor is large enough; the result does not depend on
    /// the number of threads. Such factors (and their refactorisations) are
    /// supernodal (dense blocks), in an ordering that differs from
    /// [`Cholesky::factor`]'s, and so do the last bits of the solutions.
    pub fn factor_two_way(a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        let pattern = Pattern::new_two_way(a)?;
        let values = pattern.llt_values(a)?;
        Ok(Cholesky::new(pattern, values))
    }

    /// Whether the solves of this factor run on two threads (see
    /// [`Cholesky::factor_two_way`]).
    pub fn is_two_way(&self) -> bool {
        self.pattern.supernodal.is_some()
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
        Ok(Cholesky::new(pattern, values))
    }

    pub(crate) fn from_pattern(pattern: Pattern, a: &CsrMatrix) -> Result<Cholesky, SpectralError> {
        let values = pattern.llt_values(a)?;
        Ok(Cholesky::new(pattern, values))
    }

    /// Dimension `n` of the factored matrix.
    pub fn n(&self) -> usize {
        self.pattern.n
    }

    /// Number of entries of the factor `L` (a measure of fill-in; a
    /// supernodal factor stores some more, the explicit zeros of its blocks).
    pub fn factor_nnz(&self) -> usize {
        self.pattern.symbolic.len_val()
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
        if !self.signs.is_empty() {
            // A signed factor: faer's LLᵀ solve would ignore S.
            let mut x = vec![[0.0; 1]; n];
            let mut scratch = Vec::new();
            for col in b.chunks_mut(n) {
                for (xi, &v) in x.iter_mut().zip(col.iter()) {
                    xi[0] = v;
                }
                self.view().solve_lanes(&mut x, &mut scratch);
                for (v, xi) in col.iter_mut().zip(&x) {
                    *v = xi[0];
                }
            }
            return;
        }
        let par = Par::Seq;
        // Blocks of at most 64 columns keep the permutation buffer small.
        const BLOCK: usize = 64;
        let symbolic = self.pattern.supernodal.as_ref().map_or(&*self.pattern.symbolic, |s| &*s.symbolic);
        let mut mem = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(m.min(BLOCK), par));
        let llt = LltRef::<'_, u32, f64>::new(symbolic, &self.values);
        for chunk in b.chunks_mut(n * BLOCK) {
            let cols = chunk.len() / n;
            let rhs = MatMut::from_column_major_slice_mut(chunk, n, cols);
            llt.solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut mem));
        }
    }
}

impl Cholesky {
    /// The factor's fill-reducing ordering: row `k` of the factored system
    /// is row `order[k]` of `A` (`None`: the identity).
    pub(crate) fn ordering(&self) -> Option<&[u32]> {
        self.view().fwd()
    }

    /// `dst = D A⁻¹ D src` for `m` columns (`n × m`, column-major),
    /// `D = diag(scale)`, with the rows of both and of `scale` in
    /// the factor's ordering ([`Cholesky::ordering`]): the shift-invert
    /// operator of the Lanczos solver, whose vectors live in that ordering.
    /// The columns are solved eight at a time, interleaved row by row
    /// (`x[i·8 + c]`), so that every factor entry updates eight contiguous
    /// values (vectorised); interleaving rows already in order reads the
    /// columns in order (permuting while interleaving touched eight
    /// scattered cache lines per row). The arithmetic per column is the
    /// same as in [`Cholesky::solve_many`] up to the summation order of the
    /// backward substitution. Deterministic. `scratch` (resized to `n`)
    /// holds the interleaved columns and is reused between calls.
    pub(crate) fn solve_scaled_block_ordered(
        &self,
        src: &[f64],
        dst: &mut [f64],
        m: usize,
        scale: &[f64],
        scratch: &mut Vec<[f64; 8]>,
    ) {
        const W: usize = 8;
        let n = self.pattern.n;
        assert!(
            src.len() == n * m && dst.len() == n * m,
            "solve_scaled_block_ordered: src and dst must hold n·m values"
        );
        assert_eq!(
            scale.len(),
            n,
            "solve_scaled_block_ordered: scale must hold n values"
        );
        let view = self.view();
        let how = view.substitution();
        scratch.resize(n, [0.0; W]);
        for g0 in (0..m).step_by(W) {
            let gw = (m - g0).min(W);
            for (i, (xi, &s)) in scratch.iter_mut().zip(scale).enumerate() {
                *xi = [0.0; W];
                for c in 0..gw {
                    xi[c] = src[i + (g0 + c) * n] * s;
                }
            }
            match how {
                Some(how) => view.substitute(how, &mut scratch[..]),
                None => {
                    // A factor without its own substitution (not built by
                    // this crate): through the mesh's ordering.
                    let fwd = view.fwd();
                    let mut natural = vec![[0.0; W]; n];
                    scatter(fwd, scratch, &mut natural);
                    self.solve_lanes(&mut natural, scratch);
                    gather(fwd, &natural, scratch);
                }
            }
            for (i, (xi, &s)) in scratch.iter().zip(scale).enumerate() {
                for c in 0..gw {
                    dst[i + (g0 + c) * n] = xi[c] * s;
                }
            }
        }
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
        self.view().solve_lanes(x, scratch);
    }

    /// `solve_lanes` through [`Cholesky::solve_many`] (column-major), for a
    /// factor without its own interleaved substitution.
    fn solve_lanes_generic<const W: usize>(&self, x: &mut [[f64; W]]) {
        let n = self.pattern.n;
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
    }

    /// `x ← B⁻¹ D A⁻¹ x` on interleaved columns, with `A` this factor, `B`
    /// = `then` and `D = diag(scale)`: [`Cholesky::solve_lanes`] by `A`,
    /// the scaling and `solve_lanes` by `B`, with the two substitutions in
    /// the factors' own ordering when they share it (a refactorisation of
    /// the same analysis), which saves putting `x` back in between.
    ///
    /// # Panics
    /// If `x.len()`, `scale.len()` or `then.n()` is not `n`.
    pub fn solve_lanes_then<const W: usize>(
        &self,
        then: &Cholesky,
        scale: &[f64],
        x: &mut [[f64; W]],
        scratch: &mut Vec<[f64; W]>,
    ) {
        self.view().solve_lanes_then(then.view(), scale, x, scratch);
    }

    /// The values this factor's interleaved solves read.
    fn view(&self) -> FactorView<'_, f64> {
        FactorView { pattern: &self.pattern, values: &self.values, inv_diag: &self.inv_diag, signs: &self.signs }
    }

    /// This factor with its values rounded to single precision, for the
    /// interleaved solves of a preconditioner (see [`RoundedCholesky`]);
    /// `None` when an entry is beyond the range of `f32` (it would round to
    /// an infinity).
    pub fn rounded(&self) -> Option<RoundedCholesky> {
        let values: Vec<f32> = self.values.iter().map(|&v| v as f32).collect();
        values.iter().all(|v| v.is_finite()).then(|| RoundedCholesky {
            pattern: self.pattern.clone(),
            values,
            inv_diag: self.inv_diag.clone(),
            signs: self.signs.clone(),
        })
    }
}

/// A [`Cholesky`] factor `L` with its entries rounded to single precision
/// (`L̃`, within 6·10⁻⁸ relative of `L` entry by entry; a supernodal
/// factor keeps its diagonal in double precision), for the interleaved solves of
/// a preconditioner ([`Cholesky::rounded`]). Its solves read about half the
/// bytes of `L`'s, which is what they spend their time on; the arithmetic
/// is in double precision and `L̃L̃ᵀ` is exactly symmetric positive
/// definite: the solves are those of a matrix within about 10⁻⁷ relative
/// of the factored one, deterministic as [`Cholesky::solve_lanes`].
#[derive(Debug)]
pub struct RoundedCholesky {
    pattern: Pattern,
    values: Vec<f32>,
    inv_diag: Vec<f64>,
    signs: Vec<f64>,
}

impl RoundedCholesky {
    /// Dimension `n` of the factored matrix.
    pub fn n(&self) -> usize {
        self.pattern.n
    }

    /// [`Cholesky::solve_lanes`] with the rounded factor.
    ///
    /// # Panics
    /// If `x.len() != n`.
    pub fn solve_lanes<const W: usize>(&self, x: &mut [[f64; W]], scratch: &mut Vec<[f64; W]>) {
        assert_eq!(x.len(), self.pattern.n, "solve_lanes: x must hold n rows");
        self.view().solve_lanes(x, scratch);
    }

    /// [`Cholesky::solve_lanes_then`] with the rounded factors.
    ///
    /// # Panics
    /// If `x.len()`, `scale.len()` or `then.n()` is not `n`.
    pub fn solve_lanes_then<const W: usize>(
        &self,
        then: &RoundedCholesky,
        scale: &[f64],
        x: &mut [[f64; W]],
        scratch: &mut Vec<[f64; W]>,
    ) {
        self.view().solve_lanes_then(then.view(), scale, x, scratch);
    }

    fn view(&self) -> FactorView<'_, f32> {
        FactorView { pattern: &self.pattern, values: &self.values, inv_diag: &self.inv_diag, signs: &self.signs }
    }
}

/// `x[i] *= scale[i]` on interleaved columns.
fn scale_rows<const W: usize>(x: &mut [[f64; W]], scale: &[f64]) {
    for (v, m) in x.iter_mut().zip(scale) {
        for c in v.iter_mut() {
            *c *= m;
        }
    }
}

/// A factor entry: double, or single precision widened on reading.
trait Entry: Copy + Into<f64> + Send + Sync {}
impl Entry for f64 {}
impl Entry for f32 {}

/// What the interleaved solves of a factor read: its analysis, its values
/// (of type `V`), for a supernodal factor `1 / L_jj` by column, and the
/// signs `S` of a signed factor (empty otherwise).
#[derive(Clone, Copy)]
struct FactorView<'a, V> {
    pattern: &'a Pattern,
    values: &'a [V],
    inv_diag: &'a [f64],
    signs: &'a [f64],
}

impl<'a, V: Entry> FactorView<'a, V> {
    /// How this factor substitutes in its own ordering: supernodal
    /// blocks, or simplicial columns; `None` for an unforced supernodal
    /// analysis, which is never built.
    fn substitution(&self) -> Option<Substitution<'_>> {
        match (&self.pattern.supernodal, self.pattern.symbolic.raw()) {
            (Some(sup), _) => Some(Substitution::Supernodal(sup)),
            (None, SymbolicCholeskyRaw::Simplicial(sym)) => Some(Substitution::Simplicial(sym.col_ptr(), sym.row_idx())),
            (None, SymbolicCholeskyRaw::Supernodal(_)) => None,
        }
    }

    /// The forward permutation of the factor's ordering.
    fn fwd(&self) -> Option<&'a [u32]> {
        self.pattern.symbolic.perm().map(|p| p.arrays().0)
    }

    /// Forward and backward substitution of `y`, given in the factor's
    /// ordering, as `how` (from [`FactorView::substitution`]) says.
    fn substitute<const W: usize>(&self, how: Substitution<'_>, y: &mut [[f64; W]]) {
        let lv = self.values;
        match how {
            Substitution::Supernodal(sup) => {
                // Signed factors are simplicial (`signed_from_pattern`).
                debug_assert!(self.signs.is_empty(), "a supernodal factor with signs");
                substitute_supernodal(sup, lv, self.inv_diag, y)
            }
            Substitution::Simplicial(cp, ri) => {
                faer::traits::pulp::Arch::new().dispatch(LanesSolve { cp, ri, lv, signs: self.signs, y })
            }
        }
    }

    /// The factor in double precision, for the generic solves of a factor
    /// without its own interleaved substitution (not built by this crate:
    /// its analyses are simplicial or cut two-way).
    fn widened(&self) -> Cholesky {
        let values = self.values.iter().map(|&v| v.into()).collect();
        Cholesky { pattern: self.pattern.clone(), values, inv_diag: self.inv_diag.to_vec(), signs: self.signs.to_vec() }
    }

    /// `x ← A⁻¹ x` (sizes checked by the caller).
    fn solve_lanes<const W: usize>(&self, x: &mut [[f64; W]], scratch: &mut Vec<[f64; W]>) {
        let Some(how) = self.substitution() else {
            return self.widened().solve_lanes_generic(x);
        };
        let fwd = self.fwd();
        gather(fwd, x, scratch);
        self.substitute(how, &mut scratch[..]);
        scatter(fwd, scratch, x);
    }

    /// `x ← B⁻¹ D A⁻¹ x` with `A` this factor and `B` = `then`, in the
    /// shared ordering when they share one (panics when a size is not `n`).
    fn solve_lanes_then<const W: usize>(
        &self,
        then: FactorView<'_, V>,
        scale: &[f64],
        x: &mut [[f64; W]],
        scratch: &mut Vec<[f64; W]>,
    ) {
        let n = self.pattern.n;
        assert!(x.len() == n && scale.len() == n && then.pattern.n == n, "solve_lanes_then: sizes differ from n");
        let shared = match (self.substitution(), then.substitution()) {
            (Some(first), Some(second)) if Arc::ptr_eq(&self.pattern.symbolic, &then.pattern.symbolic) => {
                Some((first, second))
            }
            _ => None,
        };
        let Some((first, second)) = shared else {
            self.solve_lanes(x, scratch);
            scale_rows(x, scale);
            return then.solve_lanes(x, scratch);
        };
        let fwd = self.fwd();
        gather(fwd, x, scratch);
        self.substitute(first, &mut scratch[..]);
        match fwd {
            Some(f) => {
                for (v, &r) in scratch.iter_mut().zip(f) {
                    let m = scale[r as usize];
                    for c in v.iter_mut() {
                        *c *= m;
                    }
                }
            }
            None => scale_rows(&mut scratch[..], scale),
        }
        then.substitute(second, &mut scratch[..]);
        scatter(fwd, scratch, x);
    }
}

/// A factor's own substitution (see [`FactorView::substitution`]).
#[derive(Clone, Copy)]
enum Substitution<'a> {
    Supernodal(&'a Supernodal),
    /// Column pointers and row indices of the simplicial factor.
    Simplicial(&'a [u32], &'a [u32]),
}

/// `scratch = P x` for the forward permutation `fwd` (`scratch[k] = x[fwd[k]]`).
fn gather<const W: usize>(fwd: Option<&[u32]>, x: &[[f64; W]], scratch: &mut Vec<[f64; W]>) {
    scratch.clear();
    match fwd {
        Some(f) => scratch.extend(f.iter().map(|&r| x[r as usize])),
        None => scratch.extend_from_slice(x),
    }
}

/// `x = Pᵀ scratch`, the inverse of [`gather`].
fn scatter<const W: usize>(fwd: Option<&[u32]>, scratch: &[[f64; W]], x: &mut [[f64; W]]) {
    match fwd {
        Some(f) => {
            for (k, &r) in f.iter().enumerate() {
                x[r as usize] = scratch[k];
            }
        }
        None => x.copy_from_slice(scratch),
    }
}

/// Forward (`L y = x`) and backward (`Lᵀ z = y`) substitution in place on
/// `W` interleaved columns, with the simplicial factor `L` given by its
/// column pointers, row indices and values (diagonal first in each column);
/// for a signed factor (`signs` not empty) `y ← S y` in between.
#[inline(always)]
fn substitute_lanes<const W: usize, V: Entry>(cp: &[u32], ri: &[u32], lv: &[V], signs: &[f64], y: &mut [[f64; W]]) {
    let n = y.len();
    for j in 0..n {
        let p0 = cp[j] as usize;
        let p1 = cp[j + 1] as usize;
        let d: f64 = lv[p0].into();
        let mut yj = y[j];
        for v in &mut yj {
            *v /= d;
        }
        y[j] = yj;
        for p in p0 + 1..p1 {
            let l: f64 = lv[p].into();
            let yi = &mut y[ri[p] as usize];
            for c in 0..W {
                yi[c] -= l * yj[c];
            }
        }
    }
    if !signs.is_empty() {
        for (yj, &sj) in y.iter_mut().zip(signs) {
            for v in yj.iter_mut() {
                *v *= sj;
            }
        }
    }
    for j in (0..n).rev() {
        let p0 = cp[j] as usize;
        let p1 = cp[j + 1] as usize;
        let d: f64 = lv[p0].into();
        let mut acc = [0.0f64; W];
        for p in p0 + 1..p1 {
            let l: f64 = lv[p].into();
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

/// Forward and backward substitution in place on `W` interleaved columns
/// with a supernodal factor cut by a [`TwoWay`] split: the pieces of the
/// two groups on two threads (their contributions to the top rows are
/// summed afterwards in a fixed order, so the result does not depend on
/// the threads' timing), the top on one.
fn substitute_supernodal<const W: usize, V: Entry>(sup: &Supernodal, lv: &[V], inv_diag: &[f64], y: &mut [[f64; W]]) {
    let n = y.len();
    let (ea, eb) = (sup.split.a, sup.split.a + sup.split.b);
    let nt = n - eb;
    let (pa, rest) = sup.pieces.split_at(sup.ends[0]);
    let (pb, pt) = rest.split_at(sup.ends[1] - sup.ends[0]);
    let (ya, rest) = y.split_at_mut(ea);
    let (yb, yt) = rest.split_at_mut(sup.split.b);
    let arch = faer::traits::pulp::Arch::new();
    fn group<'a, const W: usize, V>(
        (sup, lv, inv_diag): (&'a Supernodal, &'a [V], &'a [f64]),
        pieces: &'a [Piece],
        lo: usize,
        eb: usize,
        y: &'a mut [[f64; W]],
    ) -> Pieces<'a, W, V> {
        Pieces { pieces, below: &sup.below, lv, inv_diag, lo, eb, y, max_off: sup.max_off }
    }
    let f = (sup, lv, inv_diag);
    let (acc_a, acc_b) = rayon::join(
        || arch.dispatch(PiecesForward { p: group(f, pa, 0, eb, &mut *ya), nt }),
        || arch.dispatch(PiecesForward { p: group(f, pb, ea, eb, &mut *yb), nt }),
    );
    for ((t, a), b) in yt.iter_mut().zip(&acc_a).zip(&acc_b) {
        for c in 0..W {
            t[c] -= a[c] + b[c];
        }
    }
    // The top, whose rows are all its own.
    arch.dispatch(PiecesForward { p: group(f, pt, eb, n, &mut *yt), nt: 0 });
    arch.dispatch(PiecesBackward { p: group(f, pt, eb, n, &mut *yt), top: &[] });
    let yt: &[[f64; W]] = yt;
    rayon::join(
        || arch.dispatch(PiecesBackward { p: group(f, pa, 0, eb, ya), top: yt }),
        || arch.dispatch(PiecesBackward { p: group(f, pb, ea, eb, yb), top: yt }),
    );
}

/// Pieces of a supernodal factor whose rows `r < eb` are held in `y` (at
/// `r − lo`).
struct Pieces<'a, const W: usize, V> {
    pieces: &'a [Piece],
    below: &'a [u32],
    lv: &'a [V],
    /// `1 / L_jj` by column.
    inv_diag: &'a [f64],
    lo: usize,
    eb: usize,
    y: &'a mut [[f64; W]],
    max_off: usize,
}

/// `acc + a·x` on interleaved columns (a fused multiply-add per lane
/// under the dispatched instruction set).
#[inline(always)]
fn fma<const W: usize>(a: f64, x: &[f64; W], acc: [f64; W]) -> [f64; W] {
    std::array::from_fn(|k| a.mul_add(x[k], acc[k]))
}

/// `Σ_i c[i] g[i]` on interleaved columns, with four partial sums.
#[inline(always)]
fn dot_lanes<const W: usize, V: Entry>(c: &[V], g: &[[f64; W]]) -> [f64; W] {
    let (mut s0, mut s1, mut s2, mut s3) = ([0.0f64; W], [0.0f64; W], [0.0f64; W], [0.0f64; W]);
    let (c4, g4) = (c.chunks_exact(4), g.chunks_exact(4));
    let (cr, gr) = (c4.remainder(), g4.remainder());
    for (cc, gg) in c4.zip(g4) {
        s0 = fma(cc[0].into(), &gg[0], s0);
        s1 = fma(cc[1].into(), &gg[1], s1);
        s2 = fma(cc[2].into(), &gg[2], s2);
        s3 = fma(cc[3].into(), &gg[3], s3);
    }
    for (&l, gi) in cr.iter().zip(gr) {
        s0 = fma(l.into(), gi, s0);
    }
    std::array::from_fn(|k| (s0[k] + s1[k]) + (s2[k] + s3[k]))
}

/// Forward substitution of a group's pieces; returns the sums
/// `Σ L_rj y_j` for the `nt` top rows `r ≥ eb`.
struct PiecesForward<'a, const W: usize, V> {
    p: Pieces<'a, W, V>,
    nt: usize,
}

impl<const W: usize, V: Entry> faer::traits::pulp::WithSimd for PiecesForward<'_, W, V> {
    type Output = Vec<[f64; W]>;

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) -> Self::Output {
        let Self { p: Pieces { pieces, below, lv, inv_diag, lo, eb, y, max_off }, nt } = self;
        let mut acc = vec![[0.0; W]; nt];
        let mut t = vec![[0.0; W]; max_off];
        for p in pieces {
            let rows = p.rows();
            let col = |j: usize| &lv[p.base + (j - p.s0) * rows..][..rows];
            // The diagonal block: a dense lower triangle.
            for j in p.j0..p.j1 {
                let c = col(j);
                let inv = inv_diag[j];
                let yj = &mut y[j - lo];
                *yj = yj.map(|v| v * inv);
                let yj = *yj;
                for (yr, &l) in y[j + 1 - lo..p.j1 - lo].iter_mut().zip(&c[j + 1 - p.s0..p.j1 - p.s0]) {
                    *yr = fma(-l.into(), &yj, *yr);
                }
            }
            // The rows beyond: t = (block of the piece's values) · y_piece,
            // four columns at a time.
            let off = p.off();
            if off == 0 {
                continue;
            }
            let t = &mut t[..off];
            let o = p.j1 - p.s0;
            let mut j = p.j0;
            let first = col(j);
            let y0 = y[j - lo];
            for (ti, &l) in t.iter_mut().zip(&first[o..]) {
                let l: f64 = l.into();
                *ti = y0.map(|v| l * v);
            }
            j += 1;
            while j + 4 <= p.j1 {
                let (c0, c1, c2, c3) = (&col(j)[o..], &col(j + 1)[o..], &col(j + 2)[o..], &col(j + 3)[o..]);
                let (y0, y1, y2, y3) = (&y[j - lo], &y[j + 1 - lo], &y[j + 2 - lo], &y[j + 3 - lo]);
                for ((((ti, &l0), &l1), &l2), &l3) in t.iter_mut().zip(c0).zip(c1).zip(c2).zip(c3) {
                    *ti = fma(l3.into(), y3, fma(l2.into(), y2, fma(l1.into(), y1, fma(l0.into(), y0, *ti))));
                }
                j += 4;
            }
            for j in j..p.j1 {
                let yj = &y[j - lo];
                for (ti, &l) in t.iter_mut().zip(&col(j)[o..]) {
                    *ti = fma(l.into(), yj, *ti);
                }
            }
            let (own, top) = t.split_at(p.local);
            let mut rows = p.off_rows(below);
            for (ti, r) in own.iter().zip(rows.by_ref()) {
                let yr = &mut y[r - lo];
                *yr = std::array::from_fn(|k| yr[k] - ti[k]);
            }
            for (ti, r) in top.iter().zip(rows) {
                let a = &mut acc[r - eb];
                *a = std::array::from_fn(|k| a[k] + ti[k]);
            }
        }
        acc
    }
}

/// Backward substitution of a group's pieces, reading the solved top rows
/// `r ≥ eb` from `top`.
struct PiecesBackward<'a, const W: usize, V> {
    p: Pieces<'a, W, V>,
    top: &'a [[f64; W]],
}

impl<const W: usize, V: Entry> faer::traits::pulp::WithSimd for PiecesBackward<'_, W, V> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) {
        let Self { p: Pieces { pieces, below, lv, inv_diag, lo, eb, y, max_off }, top } = self;
        let mut g = vec![[0.0; W]; max_off];
        let width = pieces.iter().map(|p| p.j1 - p.j0).max().unwrap_or(0);
        let mut beyond = vec![[0.0; W]; width];
        for p in pieces.iter().rev() {
            let rows = p.rows();
            let col = |j: usize| &lv[p.base + (j - p.s0) * rows..][..rows];
            let off = p.off();
            let g = &mut g[..off];
            let (g_own, g_top) = g.split_at_mut(p.local);
            let mut off_rows = p.off_rows(below);
            for (gi, r) in g_own.iter_mut().zip(off_rows.by_ref()) {
                *gi = y[r - lo];
            }
            for (gi, r) in g_top.iter_mut().zip(off_rows) {
                *gi = top[r - eb];
            }
            let g: &[[f64; W]] = g;
            // The rows beyond: (block of the piece's values)ᵀ · g, four
            // columns at a time.
            let o = p.j1 - p.s0;
            let beyond = &mut beyond[..p.j1 - p.j0];
            let mut j = p.j0;
            while j + 4 <= p.j1 {
                let (c0, c1, c2, c3) = (&col(j)[o..], &col(j + 1)[o..], &col(j + 2)[o..], &col(j + 3)[o..]);
                let (mut a0, mut a1, mut a2, mut a3) = ([0.0f64; W], [0.0f64; W], [0.0f64; W], [0.0f64; W]);
                for ((((gi, &l0), &l1), &l2), &l3) in g.iter().zip(c0).zip(c1).zip(c2).zip(c3) {
                    a0 = fma(l0.into(), gi, a0);
                    a1 = fma(l1.into(), gi, a1);
                    a2 = fma(l2.into(), gi, a2);
                    a3 = fma(l3.into(), gi, a3);
                }
                beyond[j - p.j0..j - p.j0 + 4].copy_from_slice(&[a0, a1, a2, a3]);
                j += 4;
            }
            for j in j..p.j1 {
                beyond[j - p.j0] = dot_lanes(&col(j)[o..], g);
            }
            // The diagonal block, backwards.
            for j in (p.j0..p.j1).rev() {
                let c = col(j);
                let inside = dot_lanes(&c[j + 1 - p.s0..o], &y[j + 1 - lo..p.j1 - lo]);
                let b = beyond[j - p.j0];
                let inv = inv_diag[j];
                let yj = &mut y[j - lo];
                *yj = std::array::from_fn(|k| (yj[k] - (b[k] + inside[k])) * inv);
            }
        }
    }
}

/// [`substitute_lanes`] under the best SIMD instruction set of the machine
/// (runtime dispatch), for [`Cholesky::solve_lanes`].
struct LanesSolve<'a, const W: usize, V> {
    cp: &'a [u32],
    ri: &'a [u32],
    lv: &'a [V],
    signs: &'a [f64],
    y: &'a mut [[f64; W]],
}

impl<const W: usize, V: Entry> faer::traits::pulp::WithSimd for LanesSolve<'_, W, V> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) {
        substitute_lanes::<W, V>(self.cp, self.ri, self.lv, self.signs, self.y);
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
        let mut rng = crate::vector::Lcg(seed);
        (0..n).map(|_| rng.next()).collect()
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
    fn a_pair_of_solves_in_the_shared_ordering_is_the_two_solves() {
        let mesh = icosphere(4, 1.0);
        let (w, mass) = (cotan_laplacian(&mesh), vertex_areas(&mesh));
        let a = Cholesky::factor_two_way(&mass_plus_stiffness(&w, &mass, 1.0, -0.01)).unwrap();
        let b = a.refactor(&mass_plus_stiffness(&w, &mass, 1.0, -0.03)).unwrap();
        let other = Cholesky::factor(&mass_plus_stiffness(&w, &mass, 1.0, -0.03)).unwrap();
        let n = mass.len();
        let x0: Vec<[f64; 4]> = (0..n).map(|i| std::array::from_fn(|c| ((i * (c + 2)) as f64 * 0.13).cos())).collect();
        for then in [&b, &a, &other] {
            let mut expected = x0.clone();
            let mut scratch = Vec::new();
            a.solve_lanes(&mut expected, &mut scratch);
            for (v, m) in expected.iter_mut().zip(&mass) {
                for c in v.iter_mut() {
                    *c *= m;
                }
            }
            then.solve_lanes(&mut expected, &mut scratch);
            let mut x = x0.clone();
            a.solve_lanes_then(then, &mass, &mut x, &mut scratch);
            assert_eq!(x, expected, "the same bits");
        }
    }

    #[test]
    fn two_way_factor_has_the_same_fill_and_solves_identically_on_any_thread_count() {
        let mesh = icosphere(4, 1.0);
        let a = mass_plus_stiffness(&cotan_laplacian(&mesh), &vertex_areas(&mesh), 1.0, -0.01);
        let n = a.n_rows();
        let plain = Cholesky::factor(&a).unwrap();
        let split = Cholesky::factor_two_way(&a).unwrap();
        assert!(split.is_two_way() && !plain.is_two_way());
        let sup = split.pattern.supernodal.as_ref().expect("factored supernodally");
        assert!(sup.ends[0] > 0 && sup.ends[1] > sup.ends[0] && sup.pieces.len() > sup.ends[1], "three non-empty groups");
        // The split is a topological reordering of the nested-dissection
        // order: the same fill, below the approximate minimum degree's.
        let nested = Pattern::nested_or_amd(&a).unwrap();
        assert_eq!(split.factor_nnz(), nested.symbolic.len_val(), "a topological reordering keeps the fill");
        assert!(split.factor_nnz() < plain.factor_nnz(), "{} vs AMD {}", split.factor_nnz(), plain.factor_nnz());
        // The supernodal solves are the simplicial factor's of the same
        // ordering (and faer's own supernodal solve agrees).
        let mut pattern = split.pattern.clone();
        pattern.supernodal = None;
        let simplicial = Cholesky::from_pattern(pattern, &a).unwrap();
        assert!(simplicial.values.len() < split.values.len(), "the supernodal blocks hold explicit zeros");
        fn check<const W: usize>(f: &Cholesky, g: &Cholesky, n: usize) {
            let b: Vec<[f64; W]> = (0..n).map(|i| std::array::from_fn(|c| ((i * (c + 3)) as f64 * 0.37).sin())).collect();
            let (mut x, mut y) = (b.clone(), b.clone());
            f.solve_lanes(&mut x, &mut Vec::new());
            g.solve_lanes(&mut y, &mut Vec::new());
            let scale = y.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            for (xi, yi) in x.iter().flatten().zip(y.iter().flatten()) {
                assert!((xi - yi).abs() <= 1e-12 * scale, "{W} lanes: {xi} vs {yi}");
            }
        }
        check::<1>(&split, &simplicial, n);
        check::<4>(&split, &simplicial, n);
        check::<8>(&split, &simplicial, n);
        let b = rhs(n, 3);
        let (x, y) = (split.solve(&b), plain.solve(&b));
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(x.iter().zip(&y).all(|(p, q)| (p - q).abs() <= 1e-12 * scale), "solve_many on the supernodal factor");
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
    fn rounded_factor_solves_are_the_rounded_matrix_solves() {
        // A two-way supernodal factor (icosphere 4) and a simplicial one
        // (icosphere 1, too small to split).
        let big = {
            let mesh = icosphere(4, 1.0);
            mass_plus_stiffness(&cotan_laplacian(&mesh), &vertex_areas(&mesh), 1.0, -0.01)
        };
        for a in [big, spd_matrix()] {
            let n = a.n_rows();
            let exact = Cholesky::factor_two_way(&a).unwrap();
            let then = exact.refactor(&mass_plus_stiffness(&a, &vec![0.0; n], 0.0, 2.0)).unwrap();
            let (r, rt) = (exact.rounded().unwrap(), then.rounded().unwrap());
            assert_eq!(r.n(), n);
            // Widened back to double precision, the rounded factor solves
            // bit for bit as a factor of those values.
            let widened = r.view().widened();
            assert!(r.values.iter().zip(&exact.values).all(|(&f, &d)| (f64::from(f) - d).abs() <= 6e-8 * d.abs()));
            let scale: Vec<f64> = (0..n).map(|i| 1.0 + 0.1 * (i as f64).sin()).collect();
            let b: Vec<[f64; 4]> = (0..n).map(|i| std::array::from_fn(|c| ((i * (c + 2)) as f64 * 0.29).cos())).collect();
            let solve_on = |threads: usize, f: &(dyn Fn(&mut Vec<[f64; 4]>) + Sync)| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let mut x = b.clone();
                pool.install(|| f(&mut x));
                x
            };
            let one = solve_on(1, &|x| r.solve_lanes(x, &mut Vec::new()));
            assert_eq!(one, solve_on(2, &|x| r.solve_lanes(x, &mut Vec::new())), "independent of the threads");
            assert_eq!(one, solve_on(1, &|x| widened.solve_lanes(x, &mut Vec::new())), "the rounded factor's solve");
            let pair = solve_on(2, &|x| r.solve_lanes_then(&rt, &scale, x, &mut Vec::new()));
            let mut composed = b.clone();
            widened.solve_lanes(&mut composed, &mut Vec::new());
            scale_rows(&mut composed, &scale);
            rt.view().widened().solve_lanes(&mut composed, &mut Vec::new());
            let top = composed.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(pair.iter().flatten().zip(composed.iter().flatten()).all(|(p, q)| (p - q).abs() <= 1e-12 * top));
            // And close to the exact factor's solve: a nearby matrix.
            let mut x = b.clone();
            exact.solve_lanes(&mut x, &mut Vec::new());
            let top = x.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = one.iter().flatten().zip(x.iter().flatten()).fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
            assert!(err > 0.0 && err <= 1e-5 * top, "rounding error {err} of {top}");
        }
        // Entries beyond f32's range have no rounded factor.
        let huge = mass_plus_stiffness(&spd_matrix(), &vec![0.0; spd_matrix().n_rows()], 0.0, 1e80);
        assert!(Cholesky::factor_two_way(&huge).unwrap().rounded().is_none());
    }

    #[test]
    fn solve_scaled_block_ordered_matches_solve_many() {
        // The simplicial factor (the eigensolver's) and a supernodal one
        // (the generic path), both with a non-trivial ordering.
        let mesh = icosphere(4, 1.0);
        let w = cotan_laplacian(&mesh);
        let mass = vertex_areas(&mesh);
        let a = mass_plus_stiffness(&w, &mass, 1.0, -0.1);
        let n = a.n_rows();
        let two_way = Cholesky::factor_two_way(&a).unwrap();
        assert!(two_way.is_two_way());
        let mut scratch = Vec::new();
        for chol in [Cholesky::factor(&a).unwrap(), two_way] {
            let order: Vec<usize> = chol.ordering().unwrap().iter().map(|&i| i as usize).collect();
            assert!(order.iter().enumerate().any(|(k, &r)| k != r));
            let scale: Vec<f64> = (0..n).map(|i| 0.5 + (i % 7) as f64 * 0.25).collect();
            let scale_ordered: Vec<f64> = order.iter().map(|&r| scale[r]).collect();
            for m in [1usize, 3, 8, 11, 16] {
                let b = rhs(n * m, 7 + m as u64);
                let mut x = vec![0.0; n * m];
                for c in 0..m {
                    for (k, &r) in order.iter().enumerate() {
                        x[k + c * n] = b[r + c * n];
                    }
                }
                let src = x.clone();
                chol.solve_scaled_block_ordered(&src, &mut x, m, &scale_ordered, &mut scratch);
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
                for c in 0..m {
                    for (k, &r) in order.iter().enumerate() {
                        let (p, q) = (x[k + c * n], y[r + c * n]);
                        assert!((p - q).abs() <= 1e-13 * ymax, "{p} vs {q} (m = {m})");
                    }
                }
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

    #[test]
    fn signed_factor_solves_an_indefinite_system_and_counts_its_negative_eigenvalues() {
        // −W − σM on the sphere with σ = 7 between λ₃ ≈ 6 and λ₄ (l = 2:
        // λ ≈ 6 with multiplicity 5, l = 3: ≈ 12): 1 + 3 + 5 = 9 negative pivots.
        let mesh = icosphere(2, 1.0);
        let w = cotan_laplacian(&mesh);
        let m = vertex_areas(&mesh);
        let a = mass_plus_stiffness(&w, &m, -7.0, -1.0);
        let n = a.n_rows();
        let f = Cholesky::signed_from_pattern(Pattern::new(&a).unwrap(), &a).unwrap();
        assert_eq!(f.negative_count(), 9);
        assert_eq!(Ldlt::factor(&a).unwrap().inertia().0, 9);
        let cols = 3;
        let b = rhs(n * cols, 11);
        let dense = a.to_dense();
        let bmax = b.iter().fold(0.0f64, |x, v| x.max(v.abs()));
        let residual = |x: &[f64], c: usize| {
            let r = a.mul_vec(x);
            r.iter().zip(&b[c * n..(c + 1) * n]).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max)
        };
        // solve_many (column by column through the signed substitution).
        let mut x = b.clone();
        f.solve_many(&mut x, cols);
        for c in 0..cols {
            let xd = dense_solve(&dense, &b[c * n..(c + 1) * n]);
            let xn = xd.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = x[c * n..(c + 1) * n].iter().zip(&xd).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max);
            assert!(err <= 1e-10 * xn, "column {c}: {err} against {xn}");
            assert!(residual(&x[c * n..(c + 1) * n], c) <= 1e-10 * bmax);
        }
        // The eigensolver's interleaved, scaled solve in the factor's ordering.
        let order: Vec<usize> = f.ordering().unwrap().iter().map(|&i| i as usize).collect();
        let ones = vec![1.0; n];
        let mut src = vec![0.0; n * cols];
        for c in 0..cols {
            for (k, &r) in order.iter().enumerate() {
                src[k + c * n] = b[r + c * n];
            }
        }
        let mut dst = vec![0.0; n * cols];
        f.solve_scaled_block_ordered(&src, &mut dst, cols, &ones, &mut Vec::new());
        let xmax = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for c in 0..cols {
            for (k, &r) in order.iter().enumerate() {
                assert!((dst[k + c * n] - x[r + c * n]).abs() <= 1e-12 * xmax);
            }
        }
        // A rounded copy keeps the signs: it solves a nearby indefinite system.
        let rounded = f.rounded().unwrap();
        let mut y: Vec<[f64; 1]> = b[..n].iter().map(|&v| [v]).collect();
        rounded.solve_lanes(&mut y, &mut Vec::new());
        let flat: Vec<f64> = y.iter().map(|v| v[0]).collect();
        assert!(residual(&flat, 0) <= 1e-4 * bmax, "{}", residual(&flat, 0));
    }
}
