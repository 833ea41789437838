//! The spec's `descriptor` parameter (grammar and weights) and the
//! combination of the families into one energy-normalised descriptor matrix.
//!
//! # Grammar ([`DescriptorSpec::parse`])
//! ```text
//! spec  := sum | list | dict
//! sum   := term ( '+' term )*            e.g.  WKS+HKS+MKS,  0.7*WKS + 0.3*MKS
//! term  := FAMILY | NUMBER '*' FAMILY
//! list  := '[' item ( ',' item )* ']'    e.g.  ['WKS', 'HKS']
//! item  := FAMILY | 'FAMILY' | "FAMILY"
//! dict  := '{' pair ( ',' pair )* '}'    e.g.  {'WKS': 0.7, 'MKS': 0.3}
//! pair  := item ':' ( NUMBER | None | null )
//! FAMILY := WKS | HKS | MKS | XYZ | NRM  (ASCII case-insensitive)
//! ```
//! Blanks are free around every token; a `NUMBER` is anything Rust's `f64`
//! parser accepts that is finite (`0.7`, `.5`, `1e-1`, `1e+0`). The list and
//! dict forms can also be built from already-parsed YAML values with
//! [`DescriptorSpec::from_weights`].
//!
//! # Weights → energy shares ([`DescriptorSpec::shares`])
//! Let `S` be the sum of the explicit weights and `u` the number of families
//! without one. Weights must be `≥ 0` and `S ≤ 1` (up to `1e-12`); then
//! - `u > 0`: every unweighted family gets `(1 − S)/u` (so `WKS+HKS` is
//!   50 %/50 %; an error if nothing is left);
//! - `u = 0`: the weights are renormalised to sum to one (`0.6*WKS + 0.2*HKS`
//!   is 75 %/25 %).
//!
//! Families with a zero share are dropped. A family may appear only once.
//!
//! # Energy normalisation ([`compute_descriptors`])
//! Each family block `Ψ_j` (`n × m_j`) is scaled so that
//! `Σ_{c ∈ j} ‖ψ_c‖²_{L²(M)} = Σ_c Σ_i M_i ψ_c(i)² = w_j`, the family's
//! share: the descriptor energy of the map is then the share-weighted sum of
//! the family energies, and the total energy of the matrix is one.

use crate::MapsError;
use crate::descriptors::{
    Family, hks, l2_sqnorm_columns, mks, nrm_lowpass, subsample_columns, wks, xyz_lowpass,
};
use dynmesh_mesh::TriMesh;
use dynmesh_spectral::Eigenpairs;

/// Tolerance on `Σ weights ≤ 1` and on the share left to unweighted families.
const SUM_TOL: f64 = 1e-12;

/// Errors of the descriptor grammar and of the weights. `position` is the
/// 0-based byte offset of the token in the string for [`DescriptorSpec::parse`],
/// and the 0-based item index for [`DescriptorSpec::from_weights`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpecError {
    /// Nothing to parse, or no family at all.
    #[error("empty descriptor specification")]
    Empty,
    /// A family name that is not WKS, HKS, MKS, XYZ or NRM.
    #[error(
        "unknown descriptor family '{token}' at position {position} (expected WKS, HKS, MKS, XYZ or NRM)"
    )]
    UnknownFamily { token: String, position: usize },
    /// A token that does not fit the grammar (empty term, bad number, stray character…).
    #[error("malformed descriptor token '{token}' at position {position}: {reason}")]
    Malformed {
        token: String,
        position: usize,
        reason: &'static str,
    },
    /// A weight below zero.
    #[error("negative weight '{token}' at position {position}")]
    NegativeWeight { token: String, position: usize },
    /// The same family twice.
    #[error("descriptor family {family} repeated at position {position}")]
    Duplicate { family: Family, position: usize },
    /// The explicit weights add up to more than one.
    #[error("descriptor weights sum to {sum} > 1")]
    WeightsAboveOne { sum: f64 },
    /// Some families have no weight but the explicit ones already sum to one.
    #[error("the explicit weights sum to {sum}: nothing is left for the unweighted families")]
    NoShareLeft { sum: f64 },
    /// Every family was given a zero weight.
    #[error("every descriptor weight is zero")]
    ZeroTotal,
}

/// A parsed `descriptor`: the families in the order given, each with its
/// optional explicit weight. Always valid (see [`DescriptorSpec::shares`]).
#[derive(Debug, Clone, PartialEq)]
pub struct DescriptorSpec {
    terms: Vec<(Family, Option<f64>)>,
}

/// A token with its byte offset.
struct Tok<'a> {
    text: &'a str,
    pos: usize,
}

/// Trims blanks, keeping track of the offset of what is left.
fn trim_at(s: &str, pos: usize) -> Tok<'_> {
    let lead = s.len() - s.trim_start().len();
    Tok {
        text: s.trim(),
        pos: pos + lead,
    }
}

/// Splits `s` (starting at byte `pos`) at every `sep`, except a `+` that is
/// a number's exponent sign (`1e+3`).
fn split_at_sep(s: &str, pos: usize, sep: char) -> Vec<Tok<'_>> {
    let b = s.as_bytes();
    let mut out = Vec::new();
    let mut start = 0;
    for (i, ch) in s.char_indices() {
        if ch != sep {
            continue;
        }
        let exponent = sep == '+'
            && i >= 2
            && (b[i - 1] == b'e' || b[i - 1] == b'E')
            && (b[i - 2].is_ascii_digit() || b[i - 2] == b'.');
        if exponent {
            continue;
        }
        out.push(trim_at(&s[start..i], pos + start));
        start = i + ch.len_utf8();
    }
    out.push(trim_at(&s[start..], pos + start));
    out
}

fn family_of(tok: &Tok<'_>) -> Result<Family, SpecError> {
    if tok.text.is_empty() {
        return Err(SpecError::Malformed {
            token: String::new(),
            position: tok.pos,
            reason: "missing family name",
        });
    }
    Family::from_name(tok.text).ok_or_else(|| SpecError::UnknownFamily {
        token: tok.text.to_string(),
        position: tok.pos,
    })
}

fn number_of(tok: &Tok<'_>) -> Result<f64, SpecError> {
    let malformed = |reason| SpecError::Malformed {
        token: tok.text.to_string(),
        position: tok.pos,
        reason,
    };
    if tok.text.is_empty() {
        return Err(malformed("missing weight"));
    }
    let v: f64 = tok
        .text
        .parse()
        .map_err(|_| malformed("weight is not a number"))?;
    if !v.is_finite() {
        return Err(malformed("weight is not finite"));
    }
    if v < 0.0 {
        return Err(SpecError::NegativeWeight {
            token: tok.text.to_string(),
            position: tok.pos,
        });
    }
    Ok(v)
}

/// Strips one pair of matching quotes (`'…'` or `"…"`), adjusting the offset.
fn unquote(tok: Tok<'_>) -> Result<Tok<'_>, SpecError> {
    let t = tok.text;
    let first = t.chars().next();
    if let Some(q @ ('\'' | '"')) = first {
        if t.len() >= 2 && t.ends_with(q) {
            return Ok(trim_at(&t[1..t.len() - 1], tok.pos + 1));
        }
        return Err(SpecError::Malformed {
            token: t.to_string(),
            position: tok.pos,
            reason: "unbalanced quote",
        });
    }
    if t.ends_with('\'') || t.ends_with('"') {
        return Err(SpecError::Malformed {
            token: t.to_string(),
            position: tok.pos,
            reason: "unbalanced quote",
        });
    }
    Ok(tok)
}

impl DescriptorSpec {
    /// Parses the string forms of the spec (module doc grammar):
    /// `'WKS'`, `'WKS+HKS+MKS'`, `'0.7*WKS + 0.3*MKS'`, `"['WKS','HKS']"`,
    /// `"{'WKS': 0.7, 'MKS': 0.3}"`. Errors name the offending token and its
    /// byte offset; the weights are validated as in [`Self::from_weights`].
    pub fn parse(s: &str) -> Result<Self, SpecError> {
        let whole = trim_at(s, 0);
        if whole.text.is_empty() {
            return Err(SpecError::Empty);
        }
        let (open, body_pos) = (whole.text.as_bytes()[0], whole.pos + 1);
        let mut terms: Vec<((Family, Option<f64>), usize)> = Vec::new();
        match open {
            b'[' | b'{' => {
                let close = if open == b'[' { ']' } else { '}' };
                let t = whole.text;
                if !t.ends_with(close) || t.len() < 2 {
                    return Err(SpecError::Malformed {
                        token: t.to_string(),
                        position: whole.pos,
                        reason: "unclosed list or dictionary",
                    });
                }
                let body = &t[1..t.len() - 1];
                if body.trim().is_empty() {
                    return Err(SpecError::Empty);
                }
                for item in split_at_sep(body, body_pos, ',') {
                    if item.text.is_empty() {
                        return Err(SpecError::Malformed {
                            token: String::new(),
                            position: item.pos,
                            reason: "empty item",
                        });
                    }
                    if open == b'[' {
                        let name = unquote(item)?;
                        terms.push(((family_of(&name)?, None), name.pos));
                    } else {
                        let Some(colon) = item.text.find(':') else {
                            return Err(SpecError::Malformed {
                                token: item.text.to_string(),
                                position: item.pos,
                                reason: "expected 'FAMILY': weight",
                            });
                        };
                        let key = unquote(trim_at(&item.text[..colon], item.pos))?;
                        let val = trim_at(&item.text[colon + 1..], item.pos + colon + 1);
                        let fam = family_of(&key)?;
                        let w = if matches!(val.text, "None" | "null" | "~") {
                            None
                        } else {
                            Some(number_of(&val)?)
                        };
                        terms.push(((fam, w), key.pos));
                    }
                }
            }
            _ => {
                for term in split_at_sep(s, 0, '+') {
                    if term.text.is_empty() {
                        return Err(SpecError::Malformed {
                            token: String::new(),
                            position: term.pos,
                            reason: "empty term around '+'",
                        });
                    }
                    let parts = split_at_sep(term.text, term.pos, '*');
                    match parts.as_slice() {
                        [name] => terms.push(((family_of(name)?, None), name.pos)),
                        [num, name] => {
                            let w = number_of(num)?;
                            terms.push(((family_of(name)?, Some(w)), name.pos));
                        }
                        _ => {
                            return Err(SpecError::Malformed {
                                token: term.text.to_string(),
                                position: term.pos,
                                reason: "expected FAMILY or weight*FAMILY",
                            });
                        }
                    }
                }
            }
        }
        Self::build(terms)
    }

    /// Builds a spec from the list / dict forms already split by a YAML or
    /// JSON reader: `[('WKS', None), ('HKS', None)]` for `['WKS','HKS']`,
    /// `[(Wks, Some(0.7)), (Mks, Some(0.3))]` for `{'WKS': 0.7, 'MKS': 0.3}`.
    /// Error positions are item indices.
    pub fn from_weights(items: Vec<(Family, Option<f64>)>) -> Result<Self, SpecError> {
        let mut terms = Vec::with_capacity(items.len());
        for (i, (f, w)) in items.into_iter().enumerate() {
            if let Some(v) = w {
                if !v.is_finite() {
                    return Err(SpecError::Malformed {
                        token: v.to_string(),
                        position: i,
                        reason: "weight is not finite",
                    });
                }
                if v < 0.0 {
                    return Err(SpecError::NegativeWeight {
                        token: v.to_string(),
                        position: i,
                    });
                }
            }
            terms.push(((f, w), i));
        }
        Self::build(terms)
    }

    fn build(terms: Vec<((Family, Option<f64>), usize)>) -> Result<Self, SpecError> {
        if terms.is_empty() {
            return Err(SpecError::Empty);
        }
        let mut seen: Vec<Family> = Vec::new();
        for ((f, _), pos) in &terms {
            if seen.contains(f) {
                return Err(SpecError::Duplicate {
                    family: *f,
                    position: *pos,
                });
            }
            seen.push(*f);
        }
        let spec = Self {
            terms: terms.into_iter().map(|(t, _)| t).collect(),
        };
        spec.shares()?;
        Ok(spec)
    }

    /// The families with their explicit weights, in the order given.
    pub fn terms(&self) -> &[(Family, Option<f64>)] {
        &self.terms
    }

    /// The spec with an XYZ block of energy share `xyz_share` added and the
    /// other families scaled to `1 − xyz_share` (`symmetry_mode:
    /// extrinsic`); unchanged when it already has XYZ or `xyz_share ≤ 0`.
    pub fn with_xyz_share(&self, xyz_share: f64) -> Result<Self, SpecError> {
        if xyz_share <= 0.0 || self.terms.iter().any(|(f, _)| *f == Family::Xyz) {
            return Ok(self.clone());
        }
        let mut terms: Vec<(Family, Option<f64>)> = self
            .shares()?
            .into_iter()
            .map(|(f, s)| (f, Some(s * (1.0 - xyz_share))))
            .collect();
        terms.push((Family::Xyz, Some(xyz_share)));
        Self::from_weights(terms)
    }

    /// The energy share of every family (module doc rules), in the order
    /// given, zero shares dropped; the shares are `> 0` and sum to one.
    pub fn shares(&self) -> Result<Vec<(Family, f64)>, SpecError> {
        let sum: f64 = self.terms.iter().filter_map(|(_, w)| *w).sum();
        if sum > 1.0 + SUM_TOL {
            return Err(SpecError::WeightsAboveOne { sum });
        }
        let unweighted = self.terms.iter().filter(|(_, w)| w.is_none()).count();
        let rest = 1.0 - sum;
        if unweighted > 0 && rest <= SUM_TOL {
            return Err(SpecError::NoShareLeft { sum });
        }
        if unweighted == 0 && sum <= 0.0 {
            return Err(SpecError::ZeroTotal);
        }
        Ok(self
            .terms
            .iter()
            .map(|&(f, w)| match w {
                Some(v) if unweighted == 0 => (f, v / sum),
                Some(v) => (f, v),
                None => (f, rest / unweighted as f64),
            })
            .filter(|(_, s)| *s > 0.0)
            .collect())
    }
}

impl std::str::FromStr for DescriptorSpec {
    type Err = SpecError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

/// Parameters of [`compute_descriptors`] (the spec's `fm_params` keys
/// `n_descr`, `subsample_step` and `descr_params`).
#[derive(Debug, Clone, PartialEq)]
pub struct DescriptorParams {
    /// Scales per spectral family before subsampling (default 100).
    pub n_descr: usize,
    /// Keep every `subsample_step`-th scale of the spectral families (default 1).
    pub subsample_step: usize,
    /// Eigenfunctions of the XYZ / NRM low-pass (default 30).
    pub k_smooth: usize,
    /// Matérn smoothness `ν` (default 1.5).
    pub nu: f64,
    /// Smallest Matérn lengthscale (length); `None`: `√(2ν/λ_K)`.
    pub min_l: Option<f64>,
    /// Largest Matérn lengthscale (length); `None`: `√(2ν/λ₁)`.
    pub max_l: Option<f64>,
    /// Eigenpairs used by the spectral signatures (`None`: all supplied);
    /// pyFM's `k_process`.
    pub k_process: Option<usize>,
    /// Divide every column by its `L²(M)` norm before the family
    /// normalisation (default `true`, pyFM's `descr_normalize`), so that the
    /// columns of a family share its energy equally.
    pub normalize_columns: bool,
}

impl Default for DescriptorParams {
    fn default() -> Self {
        Self {
            n_descr: 100,
            subsample_step: 1,
            k_smooth: 30,
            nu: 1.5,
            min_l: None,
            max_l: None,
            k_process: None,
            normalize_columns: true,
        }
    }
}

/// The columns of one family inside [`Descriptors::data`].
#[derive(Debug, Clone, PartialEq)]
pub struct FamilyBlock {
    /// The family.
    pub family: Family,
    /// Its energy share `w_j` (the shares of all blocks sum to one).
    pub share: f64,
    /// First column.
    pub start: usize,
    /// Number of columns.
    pub len: usize,
    /// The factor every column was multiplied by: `√(w_j / E_j)` with `E_j`
    /// the block's energy after the optional column normalisation.
    pub scale: f64,
}

/// The combined descriptor matrix of one mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptors {
    /// Rows (vertices).
    pub n: usize,
    /// Columns (all families).
    pub n_columns: usize,
    /// `n × n_columns` column-major: `ψ_c(i) = data[i + n·c]`.
    pub data: Vec<f64>,
    /// The family blocks, in the order of the spec.
    pub blocks: Vec<FamilyBlock>,
}

impl Descriptors {
    /// Column `c` (`n` entries). Panics if `c ≥ n_columns`.
    pub fn column(&self, c: usize) -> &[f64] {
        &self.data[c * self.n..(c + 1) * self.n]
    }

    /// The columns of block `b`, `n × len` column-major. Panics if out of range.
    pub fn block(&self, b: usize) -> &[f64] {
        let blk = &self.blocks[b];
        &self.data[blk.start * self.n..(blk.start + blk.len) * self.n]
    }

    /// `Σ_{c ∈ block b} ‖ψ_c‖²_M`, which equals `blocks[b].share` up to
    /// rounding when `mass` is the mass the descriptors were computed with.
    pub fn block_energy(&self, b: usize, mass: &[f64]) -> Result<f64, MapsError> {
        Ok(l2_sqnorm_columns(self.block(b), mass)?.iter().sum())
    }
}

/// Computes and combines the families of `spec` for one mesh.
///
/// For each family (in the order of the spec):
/// 1. the raw block: [`wks`] / [`hks`] with `n_descr` scales, [`mks`] with
///    `n_descr` scales, `nu`, `min_l`, `max_l` (spectral families on the
///    first `k_process` pairs), or [`xyz_lowpass`] / [`nrm_lowpass`] with
///    `k_smooth` (3 columns);
/// 2. spectral families: every `subsample_step`-th column kept;
/// 3. optionally every column divided by its `L²(M)` norm (zero columns kept);
/// 4. the block scaled so that its squared Frobenius norm under `M`,
///    `Σ_c Σ_i M_i ψ_c(i)²`, equals the family's share.
///
/// The mass is `eigenpairs.mass`. Errors: size mismatches, too few
/// eigenpairs (`k ≥ 2`, `k ≥ k_smooth`, `k_process ≤ k`), bad parameters, a
/// family whose block has zero energy, the weight errors of the spec.
pub fn compute_descriptors(
    mesh: &TriMesh,
    eigenpairs: &Eigenpairs,
    spec: &DescriptorSpec,
    params: &DescriptorParams,
) -> Result<Descriptors, MapsError> {
    let n = mesh.n_vertices();
    let ep = eigenpairs;
    if ep.n != n {
        return Err(MapsError::LengthMismatch {
            what: "eigenpairs rows (n_vertices)",
            expected: n,
            got: ep.n,
        });
    }
    if ep.mass.len() != n {
        return Err(MapsError::LengthMismatch {
            what: "mass",
            expected: n,
            got: ep.mass.len(),
        });
    }
    if ep.values.len() != ep.k || ep.vectors.len() != n * ep.k {
        return Err(MapsError::LengthMismatch {
            what: "eigenvectors (n × k)",
            expected: n * ep.k,
            got: ep.vectors.len(),
        });
    }
    if params.subsample_step == 0 {
        return Err(MapsError::BadParameter {
            name: "subsample_step",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    let kp = params.k_process.unwrap_or(ep.k);
    if kp > ep.k {
        return Err(MapsError::TooFewEigenpairs {
            what: "k_process",
            needed: kp,
            got: ep.k,
        });
    }
    let (evals, evecs) = (&ep.values[..kp], &ep.vectors[..n * kp]);
    let shares = spec.shares()?;

    let mut data = Vec::new();
    let mut blocks = Vec::new();
    for (family, share) in shares {
        let mut block = match family {
            Family::Wks => subsample_columns(
                &wks(evals, evecs, params.n_descr)?,
                n,
                params.subsample_step,
            )?,
            Family::Hks => subsample_columns(
                &hks(evals, evecs, params.n_descr)?,
                n,
                params.subsample_step,
            )?,
            Family::Mks => subsample_columns(
                &mks(
                    evals,
                    evecs,
                    params.n_descr,
                    params.nu,
                    params.min_l,
                    params.max_l,
                )?,
                n,
                params.subsample_step,
            )?,
            Family::Xyz => xyz_lowpass(mesh, &ep.vectors, &ep.mass, params.k_smooth)?,
            Family::Nrm => nrm_lowpass(mesh, &ep.vectors, &ep.mass, params.k_smooth)?,
        };
        if params.normalize_columns {
            let norms = l2_sqnorm_columns(&block, &ep.mass)?;
            for (col, nn) in block.chunks_exact_mut(n).zip(norms) {
                if nn > 0.0 {
                    let s = 1.0 / nn.sqrt();
                    col.iter_mut().for_each(|v| *v *= s);
                }
            }
        }
        let energy: f64 = l2_sqnorm_columns(&block, &ep.mass)?.iter().sum();
        if !(energy > 0.0 && energy.is_finite()) {
            return Err(MapsError::ZeroEnergy(family));
        }
        let scale = (share / energy).sqrt();
        block.iter_mut().for_each(|v| *v *= scale);
        let len = block.len() / n;
        blocks.push(FamilyBlock {
            family,
            share,
            start: data.len() / n,
            len,
            scale,
        });
        data.extend_from_slice(&block);
    }
    Ok(Descriptors {
        n,
        n_columns: data.len() / n,
        data,
        blocks,
    })
}
