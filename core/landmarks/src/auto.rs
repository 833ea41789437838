//! `landmarks: 'auto'`: automatic landmark pairs for one pair of meshes
//! (mesh 1 = source = frame `t_{i−1}`, mesh 2 = target = frame `t_i`).
//!
//! 1. **Sampling** ([`farthest_point_sampling`]): geodesic farthest-point
//!    sampling on mesh 1 (edge-graph Dijkstra, the metric of
//!    `dynmesh_reeb::dijkstra_distance`), restricted to its largest connected
//!    component (most vertices; ties → lowest component id). Start:
//!    `s₀` = the component's vertex nearest (Euclidean) to the component's
//!    centroid; the first landmark is the vertex geodesically farthest from
//!    `s₀` (an extremity, one end of an approximate geodesic diameter), the
//!    second the farthest from the first, and every next one maximises the
//!    geodesic distance to those already chosen — on an animal the legs,
//!    head and tail come first. Ties → lowest vertex index. The sampling
//!    stops early when every vertex is at distance 0 of the samples.
//! 2. **Matching** ([`match_landmarks`]): `'identity'` — the same index
//!    (equal vertex counts required); `'extrinsic'` — the nearest vertex of
//!    mesh 2 in space (vertices used by a face only; ties → lowest index);
//!    `'hybrid'` — among the vertices of mesh 2 within
//!    `search_rel_radius × diag` of the landmark's position, the one whose
//!    descriptor row is nearest to the landmark's (Euclidean, every column
//!    scaled by `1/RMS` of that column over both meshes so that no scale
//!    dominates; ties → nearer in space → lower index); when no vertex lies
//!    in the radius, the nearest vertex (with a warning).
//! 3. **Rejection** ([`filter_candidates`]), in this order:
//!    - displacement `|y − x| / diag > max_rel_dist`;
//!    - duplicated targets (or sources): the better candidate of the group
//!      is kept — smaller descriptor distance when every member has one,
//!      otherwise smaller displacement; ties → the earlier candidate;
//!    - geodesic consistency: for surviving landmarks `a ≠ b`,
//!      `r_ab = |d₂(y_a, y_b) − d₁(x_a, x_b)| / d₁(x_a, x_b)` (edge-graph
//!      Dijkstra on each mesh; `r = ∞` when exactly one of the two is
//!      unreachable or `d₁ = 0 < d₂`, `r = 0` when both are unreachable or
//!      both zero). The distortion of landmark `a` is the **mean** of `r_ab`
//!      over the other survivors (a single bad landmark inflates the mean of
//!      each good one by only `1/(m−1)` of its own error, while its own mean
//!      is large). The worst landmark is the one with the most infinite
//!      terms, then the largest mean of its finite terms (ties → the later
//!      candidate); while its distortion exceeds `max_distortion` it is
//!      removed and the distortions are recomputed;
//!    - fewer than `min_landmarks` survivors: no landmarks for this pair,
//!      every survivor is marked rejected and a warning is returned.
//!
//! `diag` is the bounding-box diagonal of mesh 1 (all its vertices). Meshes
//! may be non-manifold or split into components; unreachable geodesic
//! distances (`+∞`) are handled as above, never as NaN.

use dynmesh_mesh::TriMesh;

use crate::LandmarkError;
use crate::graph::{EdgeGraph, bbox_diagonal, dist, dist2};
use crate::spec::Pair;

/// How a landmark of mesh 1 finds its partner on mesh 2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MatchMode {
    /// Best descriptor match within `search_rel_radius × diag` (default).
    #[default]
    Hybrid,
    /// Nearest vertex in space.
    Extrinsic,
    /// The same vertex index (meshes sharing the connectivity).
    Identity,
}

impl MatchMode {
    /// `'hybrid' | 'extrinsic' | 'identity'` (case-insensitive).
    pub fn from_name(name: &str) -> Result<Self, LandmarkError> {
        match name.trim().to_ascii_lowercase().as_str() {
            "hybrid" => Ok(MatchMode::Hybrid),
            "extrinsic" => Ok(MatchMode::Extrinsic),
            "identity" => Ok(MatchMode::Identity),
            _ => Err(LandmarkError::InvalidParameter {
                param: "match",
                message: format!(
                    "unknown value '{name}'; expected 'hybrid', 'extrinsic' or 'identity'"
                ),
            }),
        }
    }

    /// The config spelling.
    pub fn name(self) -> &'static str {
        match self {
            MatchMode::Hybrid => "hybrid",
            MatchMode::Extrinsic => "extrinsic",
            MatchMode::Identity => "identity",
        }
    }
}

/// The spec's `fm_params['landmark_params']`.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkParams {
    /// Farthest-point samples on mesh 1 (12).
    pub n_landmarks: usize,
    /// `match` (`'hybrid'`).
    pub match_mode: MatchMode,
    /// Largest displacement, fraction of the bounding-box diagonal (0.15).
    pub max_rel_dist: f64,
    /// Largest mean relative geodesic distortion of a landmark (0.25).
    pub max_distortion: f64,
    /// Fewest surviving pairs to use landmarks at all (4).
    pub min_landmarks: usize,
    /// Search radius of `'hybrid'`, fraction of the diagonal (0.10).
    pub search_rel_radius: f64,
    /// Energy of the landmark block relative to the point-signature blocks
    /// (1.0; used by the engine, also for explicit and precomputed landmarks).
    pub weight: f64,
    /// Spectral family localised at the landmarks (`'WKS' | 'HKS' | 'MKS'`);
    /// `None` = the first spectral family of the descriptor (engine side).
    pub descriptor: Option<String>,
}

impl Default for LandmarkParams {
    fn default() -> Self {
        Self {
            n_landmarks: 12,
            match_mode: MatchMode::Hybrid,
            max_rel_dist: 0.15,
            max_distortion: 0.25,
            min_landmarks: 4,
            search_rel_radius: 0.10,
            weight: 1.0,
            descriptor: None,
        }
    }
}

/// The keys of `landmark_params`.
pub const LANDMARK_PARAM_KEYS: &[&str] = &[
    "n_landmarks",
    "match",
    "max_rel_dist",
    "max_distortion",
    "min_landmarks",
    "search_rel_radius",
    "weight",
    "descriptor",
];

impl LandmarkParams {
    /// Range checks: `n_landmarks ≥ 1`; `max_rel_dist`, `max_distortion`
    /// `> 0` (`+∞` disables the test); `search_rel_radius ≥ 0` finite;
    /// `weight ≥ 0` finite; `descriptor` one of WKS, HKS, MKS
    /// (case-insensitive) when given.
    pub fn validate(&self) -> Result<(), LandmarkError> {
        let bad = |param: &'static str, message: String| {
            Err(LandmarkError::InvalidParameter { param, message })
        };
        if self.n_landmarks == 0 {
            return bad("n_landmarks", "must be at least 1".into());
        }
        for (param, v) in [
            ("max_rel_dist", self.max_rel_dist),
            ("max_distortion", self.max_distortion),
        ] {
            if v.is_nan() || v <= 0.0 {
                return bad(param, format!("must be > 0, got {v}"));
            }
        }
        if !(self.search_rel_radius.is_finite() && self.search_rel_radius >= 0.0) {
            return bad(
                "search_rel_radius",
                format!(
                    "must be a finite number ≥ 0, got {}",
                    self.search_rel_radius
                ),
            );
        }
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return bad(
                "weight",
                format!("must be a finite number ≥ 0, got {}", self.weight),
            );
        }
        if let Some(d) = &self.descriptor {
            let u = d.trim().to_ascii_uppercase();
            if !matches!(u.as_str(), "WKS" | "HKS" | "MKS") {
                return bad(
                    "descriptor",
                    format!("unknown spectral family '{d}'; expected 'WKS', 'HKS' or 'MKS'"),
                );
            }
        }
        Ok(())
    }
}

/// Per-vertex descriptor rows of both meshes for `'hybrid'` matching:
/// `n₁ × c` and `n₂ × c` column-major slices (`x[i + n·j]`), the same `c`
/// columns (same families and scales) on both.
#[derive(Debug, Clone, Copy)]
pub struct DescriptorRows<'a> {
    pub source: &'a [f64],
    pub target: &'a [f64],
    pub n_columns: usize,
}

/// Why a candidate pair was dropped.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// `|y − x| / diag` above `max_rel_dist`.
    Displacement { relative: f64, max: f64 },
    /// Another candidate with the same target was better; it has this source.
    DuplicateTarget { kept_source: u32 },
    /// Another candidate with the same source was better; it has this target.
    DuplicateSource { kept_target: u32 },
    /// Mean relative geodesic distortion above `max_distortion` when removed
    /// (`+∞` for an unreachable partner).
    Distortion { distortion: f64, max: f64 },
    /// It survived, but too few did: the pair runs without landmarks.
    TooFewLandmarks { survivors: usize, min: usize },
}

/// Kept or rejected.
#[derive(Debug, Clone, PartialEq)]
pub enum CandidateStatus {
    Kept,
    Rejected(Rejection),
}

/// One candidate landmark pair and what became of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Vertex of mesh 1.
    pub source: u32,
    /// Vertex of mesh 2.
    pub target: u32,
    /// `|y − x| / diag` (set by [`filter_candidates`]).
    pub displacement: f64,
    /// Distance in (normalised) descriptor space, `'hybrid'` only.
    pub descriptor_distance: Option<f64>,
    /// Final mean relative geodesic distortion against the other kept
    /// landmarks (set by [`filter_candidates`] for candidates that reach
    /// the consistency test; `None` otherwise).
    pub distortion: Option<f64>,
    pub status: CandidateStatus,
}

impl Candidate {
    /// A fresh candidate (status `Kept`, measures unset).
    pub fn new(source: u32, target: u32, descriptor_distance: Option<f64>) -> Self {
        Self {
            source,
            target,
            displacement: f64::NAN,
            descriptor_distance,
            distortion: None,
            status: CandidateStatus::Kept,
        }
    }

    pub fn is_kept(&self) -> bool {
        self.status == CandidateStatus::Kept
    }
}

/// The result of the automatic selection for one pair of meshes.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoLandmarks {
    /// The pairs to use, `(vertex of mesh 1, vertex of mesh 2)`, in sampling
    /// order; empty when fewer than `min_landmarks` survived.
    pub pairs: Vec<Pair>,
    /// Every candidate, in sampling order, with its fate.
    pub candidates: Vec<Candidate>,
    /// Things the engine should show (too few landmarks, hybrid fallbacks,
    /// several components).
    pub warnings: Vec<String>,
    /// Bounding-box diagonal of mesh 1 (the unit of the relative distances).
    pub diagonal: f64,
}

impl AutoLandmarks {
    /// One line per candidate and per warning, for `fm_params['verbose']`.
    pub fn report_lines(&self) -> Vec<String> {
        let n_kept = self.pairs.len();
        let mut out = vec![format!(
            "landmarks: {} candidates, {} kept",
            self.candidates.len(),
            n_kept
        )];
        for (i, c) in self.candidates.iter().enumerate() {
            let mut line = format!(
                "  #{i:<2} {} -> {}  displacement {:.4} diag",
                c.source, c.target, c.displacement
            );
            if let Some(d) = c.descriptor_distance {
                line.push_str(&format!(", descriptor distance {d:.4}"));
            }
            if let Some(d) = c.distortion {
                line.push_str(&format!(", distortion {d:.4}"));
            }
            line.push_str(": ");
            line.push_str(&match &c.status {
                CandidateStatus::Kept => "kept".to_string(),
                CandidateStatus::Rejected(r) => format!("rejected ({})", rejection_text(r)),
            });
            out.push(line);
        }
        out.extend(self.warnings.iter().map(|w| format!("  warning: {w}")));
        out
    }
}

fn rejection_text(r: &Rejection) -> String {
    match r {
        Rejection::Displacement { relative, max } => {
            format!("displacement {relative:.4} > max_rel_dist {max}")
        }
        Rejection::DuplicateTarget { kept_source } => {
            format!("duplicated target, kept the pair of source {kept_source}")
        }
        Rejection::DuplicateSource { kept_target } => {
            format!("duplicated source, kept the pair of target {kept_target}")
        }
        Rejection::Distortion { distortion, max } => {
            format!("geodesic distortion {distortion:.4} > max_distortion {max}")
        }
        Rejection::TooFewLandmarks { survivors, min } => {
            format!("only {survivors} survivors < min_landmarks {min}")
        }
    }
}

/// Sampling result: the samples and the full distance field of every sample
/// but (possibly) the last.
struct Sampling {
    samples: Vec<u32>,
    fields: Vec<Vec<f64>>,
    warnings: Vec<String>,
}

fn argmax_in(values: &[f64], verts: &[u32]) -> Option<(u32, f64)> {
    let mut best: Option<(u32, f64)> = None;
    for &v in verts {
        let d = values[v as usize];
        if !d.is_finite() {
            continue;
        }
        if best.is_none_or(|(_, b)| d > b) {
            best = Some((v, d));
        }
    }
    best
}

fn sample(mesh: &TriMesh, g: &EdgeGraph, n: usize) -> Result<Sampling, LandmarkError> {
    let mut warnings = Vec::new();
    let (comp, sizes) = g.components();
    let Some((largest, &size)) = sizes
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(&a.0)))
    else {
        return Err(LandmarkError::DegenerateMesh {
            mesh: 1,
            message: "no vertex is used by a face".into(),
        });
    };
    if sizes.len() > 1 {
        warnings.push(format!(
            "mesh 1 has {} connected components; landmarks are sampled on the largest ({size} of {} vertices)",
            sizes.len(),
            mesh.n_vertices()
        ));
    }
    let verts: Vec<u32> = (0..g.n() as u32)
        .filter(|&v| comp[v as usize] == largest as u32)
        .collect();
    let p = mesh.vertices();
    let mut c = [0.0; 3];
    for &v in &verts {
        for k in 0..3 {
            c[k] += p[v as usize][k];
        }
    }
    for ck in &mut c {
        *ck /= verts.len() as f64;
    }
    let mut s0 = verts[0];
    let mut best = f64::INFINITY;
    for &v in &verts {
        let d = dist2(p[v as usize], c);
        if d < best {
            best = d;
            s0 = v;
        }
    }
    let mut samples = Vec::with_capacity(n);
    let mut fields = Vec::with_capacity(n);
    if n == 0 {
        return Ok(Sampling {
            samples,
            fields,
            warnings,
        });
    }
    let d0 = g.dijkstra(s0, None);
    let first = argmax_in(&d0, &verts).map_or(s0, |(v, _)| v);
    samples.push(first);
    let target = n.min(verts.len());
    let mut mind = Vec::new();
    while samples.len() < target {
        let last = samples[samples.len() - 1];
        let f = g.dijkstra(last, None);
        if mind.is_empty() {
            mind = f.clone();
        } else {
            for (m, &x) in mind.iter_mut().zip(&f) {
                *m = m.min(x);
            }
        }
        fields.push(f);
        match argmax_in(&mind, &verts) {
            Some((v, d)) if d > 0.0 => samples.push(v),
            _ => break,
        }
    }
    if samples.len() < n {
        warnings.push(format!(
            "mesh 1: only {} distinct farthest-point samples (n_landmarks = {n})",
            samples.len()
        ));
    }
    Ok(Sampling {
        samples,
        fields,
        warnings,
    })
}

/// Geodesic farthest-point sampling of `n` vertices of `mesh` (module doc,
/// step 1); fewer when its largest component has fewer distinct points.
pub fn farthest_point_sampling(mesh: &TriMesh, n: usize) -> Result<Vec<u32>, LandmarkError> {
    let g = EdgeGraph::new(mesh);
    Ok(sample(mesh, &g, n)?.samples)
}

fn check_descriptors(d: &DescriptorRows<'_>, n1: usize, n2: usize) -> Result<(), LandmarkError> {
    if d.n_columns == 0 {
        return Err(LandmarkError::InvalidParameter {
            param: "descriptor",
            message: "the descriptor rows for 'hybrid' matching have no column".into(),
        });
    }
    for (what, x, n) in [
        ("descriptors of mesh 1", d.source, n1),
        ("descriptors of mesh 2", d.target, n2),
    ] {
        if x.len() != n * d.n_columns {
            return Err(LandmarkError::LengthMismatch {
                what,
                expected: n * d.n_columns,
                got: x.len(),
            });
        }
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(LandmarkError::NonFinite { what, index, value });
        }
    }
    Ok(())
}

fn match_with(
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    g2: &EdgeGraph,
    sources: &[u32],
    params: &LandmarkParams,
    descriptors: Option<&DescriptorRows<'_>>,
    warnings: &mut Vec<String>,
) -> Result<Vec<Candidate>, LandmarkError> {
    let (n1, n2) = (mesh1.n_vertices(), mesh2.n_vertices());
    if let Some(&s) = sources.iter().find(|&&s| s as usize >= n1) {
        return Err(LandmarkError::Parse {
            path: "landmark sources".into(),
            message: format!("vertex {s} is not a vertex of mesh 1 ({n1} vertices)"),
        });
    }
    let (p1, p2) = (mesh1.vertices(), mesh2.vertices());
    let refs2: Vec<u32> = (0..n2 as u32)
        .filter(|&v| g2.referenced[v as usize])
        .collect();
    let nearest = |x: [f64; 3]| -> u32 {
        let mut best = (f64::INFINITY, 0u32);
        for &v in &refs2 {
            let d = dist2(p2[v as usize], x);
            if d < best.0 {
                best = (d, v);
            }
        }
        best.1
    };
    match params.match_mode {
        MatchMode::Identity => {
            if n1 != n2 {
                return Err(LandmarkError::IdentityMismatch { n1, n2 });
            }
            Ok(sources
                .iter()
                .map(|&s| Candidate::new(s, s, None))
                .collect())
        }
        MatchMode::Extrinsic => Ok(sources
            .iter()
            .map(|&s| Candidate::new(s, nearest(p1[s as usize]), None))
            .collect()),
        MatchMode::Hybrid => {
            let d = descriptors.ok_or(LandmarkError::MissingDescriptors)?;
            check_descriptors(d, n1, n2)?;
            let c = d.n_columns;
            // Per-column 1/RMS over both meshes (0 for an all-zero column).
            let scale: Vec<f64> = (0..c)
                .map(|j| {
                    let s1: f64 = d.source[j * n1..(j + 1) * n1].iter().map(|x| x * x).sum();
                    let s2: f64 = d.target[j * n2..(j + 1) * n2].iter().map(|x| x * x).sum();
                    let ms = (s1 + s2) / (n1 + n2) as f64;
                    if ms > 0.0 { 1.0 / ms.sqrt() } else { 0.0 }
                })
                .collect();
            let radius = params.search_rel_radius * bbox_diagonal(p1);
            let r2 = radius * radius;
            let mut out = Vec::with_capacity(sources.len());
            let mut outside = Vec::new();
            for &s in sources {
                let x = p1[s as usize];
                let row1: Vec<f64> = (0..c)
                    .map(|j| d.source[s as usize + n1 * j] * scale[j])
                    .collect();
                let ddist = |v: u32| -> f64 {
                    (0..c)
                        .map(|j| {
                            let e = d.target[v as usize + n2 * j] * scale[j] - row1[j];
                            e * e
                        })
                        .sum::<f64>()
                };
                // (descriptor distance², spatial distance², index)
                let mut best: Option<(f64, f64, u32)> = None;
                for &v in &refs2 {
                    let sd = dist2(p2[v as usize], x);
                    if sd > r2 {
                        continue;
                    }
                    let dd = ddist(v);
                    if best.is_none_or(|b| (dd, sd) < (b.0, b.1)) {
                        best = Some((dd, sd, v));
                    }
                }
                let (dd, v) = match best {
                    Some((dd, _, v)) => (dd, v),
                    None => {
                        let v = nearest(x);
                        outside.push(s);
                        (ddist(v), v)
                    }
                };
                out.push(Candidate::new(s, v, Some(dd.sqrt())));
            }
            if !outside.is_empty() {
                let list: Vec<String> = outside.iter().map(u32::to_string).collect();
                warnings.push(format!(
                    "hybrid match: no vertex of mesh 2 within search_rel_radius {} of {} landmark(s) ({}); matched to the nearest vertex",
                    params.search_rel_radius,
                    outside.len(),
                    list.join(", ")
                ));
            }
            Ok(out)
        }
    }
}

/// Matches every source vertex of mesh 1 on mesh 2 (module doc, step 2).
/// `descriptors` is required for [`MatchMode::Hybrid`] and ignored
/// otherwise. Errors: identity between meshes of different sizes, missing or
/// malformed descriptors, a source out of range.
pub fn match_landmarks(
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    sources: &[u32],
    params: &LandmarkParams,
    descriptors: Option<&DescriptorRows<'_>>,
) -> Result<(Vec<Candidate>, Vec<String>), LandmarkError> {
    let g2 = EdgeGraph::new(mesh2);
    let mut warnings = Vec::new();
    let c = match_with(
        mesh1,
        mesh2,
        &g2,
        sources,
        params,
        descriptors,
        &mut warnings,
    )?;
    Ok((c, warnings))
}

/// Pairwise geodesic distances among `verts` (`m × m`, row-major), from the
/// cached full fields where available, else by early-stopping Dijkstra.
fn pairwise(g: &EdgeGraph, verts: &[u32], cached: &[(u32, &[f64])]) -> Vec<f64> {
    let m = verts.len();
    let mut out = vec![0.0; m * m];
    for i in 0..m.saturating_sub(1) {
        let rest = &verts[i + 1..];
        let own;
        let f: &[f64] = match cached.iter().find(|c| c.0 == verts[i]) {
            Some(c) => c.1,
            None => {
                own = g.dijkstra(verts[i], Some(rest));
                &own
            }
        };
        for (jj, &v) in rest.iter().enumerate() {
            let j = i + 1 + jj;
            let d = f[v as usize];
            out[i * m + j] = d;
            out[j * m + i] = d;
        }
    }
    out
}

fn relative_distortion(d1: f64, d2: f64) -> f64 {
    match (d1.is_finite(), d2.is_finite()) {
        (false, false) => 0.0,
        (false, true) | (true, false) => f64::INFINITY,
        (true, true) => {
            if d1 > 0.0 {
                (d2 - d1).abs() / d1
            } else if d2 > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn filter_with(
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    g1: &EdgeGraph,
    g2: &EdgeGraph,
    mut candidates: Vec<Candidate>,
    params: &LandmarkParams,
    cached1: &[(u32, &[f64])],
    mut warnings: Vec<String>,
) -> Result<AutoLandmarks, LandmarkError> {
    params.validate()?;
    let (n1, n2) = (mesh1.n_vertices(), mesh2.n_vertices());
    for c in &candidates {
        if c.source as usize >= n1 || c.target as usize >= n2 {
            return Err(LandmarkError::Parse {
                path: "landmark candidates".into(),
                message: format!(
                    "pair ({}, {}) is out of range (mesh 1 has {n1} vertices, mesh 2 has {n2})",
                    c.source, c.target
                ),
            });
        }
    }
    let (p1, p2) = (mesh1.vertices(), mesh2.vertices());
    let diag = bbox_diagonal(p1);
    if diag.is_nan() || diag <= 0.0 {
        return Err(LandmarkError::DegenerateMesh {
            mesh: 1,
            message: "all vertices are at one point (zero bounding-box diagonal)".into(),
        });
    }
    // 1. Displacement.
    for c in &mut candidates {
        c.displacement = dist(p2[c.target as usize], p1[c.source as usize]) / diag;
        c.distortion = None;
        c.status = if c.displacement > params.max_rel_dist {
            CandidateStatus::Rejected(Rejection::Displacement {
                relative: c.displacement,
                max: params.max_rel_dist,
            })
        } else {
            CandidateStatus::Kept
        };
    }
    // 2. Duplicates (targets, then sources): keep the better one.
    let better = |a: &Candidate, b: &Candidate| -> bool {
        // Is `a` strictly better than `b`?
        match (a.descriptor_distance, b.descriptor_distance) {
            (Some(x), Some(y)) if x != y => x < y,
            _ => a.displacement < b.displacement,
        }
    };
    for by_target in [true, false] {
        let key = |c: &Candidate| if by_target { c.target } else { c.source };
        let m = candidates.len();
        for i in 0..m {
            if !candidates[i].is_kept() {
                continue;
            }
            let mut best = i;
            for j in i + 1..m {
                if candidates[j].is_kept()
                    && key(&candidates[j]) == key(&candidates[i])
                    && better(&candidates[j], &candidates[best])
                {
                    best = j;
                }
            }
            let (bs, bt) = (candidates[best].source, candidates[best].target);
            let k = key(&candidates[i]);
            for (j, c) in candidates.iter_mut().enumerate().skip(i) {
                if j != best && c.is_kept() && key(c) == k {
                    c.status = CandidateStatus::Rejected(if by_target {
                        Rejection::DuplicateTarget { kept_source: bs }
                    } else {
                        Rejection::DuplicateSource { kept_target: bt }
                    });
                }
            }
        }
    }
    // 3. Geodesic consistency.
    let alive: Vec<usize> = (0..candidates.len())
        .filter(|&i| candidates[i].is_kept())
        .collect();
    if alive.len() >= 2 {
        let src: Vec<u32> = alive.iter().map(|&i| candidates[i].source).collect();
        let tgt: Vec<u32> = alive.iter().map(|&i| candidates[i].target).collect();
        let m = alive.len();
        let d1 = pairwise(g1, &src, cached1);
        let d2 = pairwise(g2, &tgt, &[]);
        let r: Vec<f64> = (0..m * m)
            .map(|k| relative_distortion(d1[k], d2[k]))
            .collect();
        let mut active = vec![true; m];
        loop {
            let n_active = active.iter().filter(|&&a| a).count();
            // Rank by (number of infinite terms, mean of the finite ones):
            // an unreachable partner makes every landmark's mean infinite,
            // but only its own has m − 1 infinite terms.
            let mut worst: Option<(usize, (usize, f64))> = None;
            let mut mean = vec![0.0; m];
            for a in (0..m).filter(|&a| active[a]) {
                let (mut n_inf, mut sum) = (0usize, 0.0);
                for b in (0..m).filter(|&b| b != a && active[b]) {
                    let x = r[a * m + b];
                    if x.is_finite() {
                        sum += x;
                    } else {
                        n_inf += 1;
                    }
                }
                let finite_mean = if n_active > 1 {
                    sum / (n_active - 1) as f64
                } else {
                    0.0
                };
                mean[a] = if n_inf > 0 {
                    f64::INFINITY
                } else {
                    finite_mean
                };
                let key = (n_inf, finite_mean);
                if worst.is_none_or(|(_, w)| key.0 > w.0 || (key.0 == w.0 && key.1 >= w.1)) {
                    worst = Some((a, key));
                }
            }
            for a in (0..m).filter(|&a| active[a]) {
                candidates[alive[a]].distortion = Some(mean[a]);
            }
            match worst {
                Some((a, _)) if n_active >= 2 && mean[a] > params.max_distortion => {
                    let w = mean[a];
                    active[a] = false;
                    candidates[alive[a]].distortion = Some(w);
                    candidates[alive[a]].status =
                        CandidateStatus::Rejected(Rejection::Distortion {
                            distortion: w,
                            max: params.max_distortion,
                        });
                }
                _ => break,
            }
        }
    }
    // 4. Enough survivors?
    let survivors = candidates.iter().filter(|c| c.is_kept()).count();
    let mut pairs: Vec<Pair> = candidates
        .iter()
        .filter(|c| c.is_kept())
        .map(|c| (c.source, c.target))
        .collect();
    if survivors < params.min_landmarks {
        for c in candidates.iter_mut().filter(|c| c.is_kept()) {
            c.status = CandidateStatus::Rejected(Rejection::TooFewLandmarks {
                survivors,
                min: params.min_landmarks,
            });
        }
        pairs.clear();
        warnings.push(format!(
            "only {survivors} of {} landmark candidates survived (min_landmarks = {}); this pair of meshes is processed without landmarks",
            candidates.len(),
            params.min_landmarks
        ));
    }
    Ok(AutoLandmarks {
        pairs,
        candidates,
        warnings,
        diagonal: diag,
    })
}

/// The rejection tests (module doc, step 3) on given candidates; their
/// `displacement`, `distortion` and `status` are recomputed, their
/// `descriptor_distance` (if any) decides duplicates.
pub fn filter_candidates(
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    candidates: Vec<Candidate>,
    params: &LandmarkParams,
) -> Result<AutoLandmarks, LandmarkError> {
    let (g1, g2) = (EdgeGraph::new(mesh1), EdgeGraph::new(mesh2));
    filter_with(mesh1, mesh2, &g1, &g2, candidates, params, &[], Vec::new())
}

/// [`filter_candidates`] for plain pairs (e.g. explicit landmarks to vet).
pub fn filter_pairs(
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    pairs: &[Pair],
    params: &LandmarkParams,
) -> Result<AutoLandmarks, LandmarkError> {
    let c = pairs
        .iter()
        .map(|&(s, t)| Candidate::new(s, t, None))
        .collect();
    filter_candidates(mesh1, mesh2, c, params)
}

/// The whole automatic selection for one pair of meshes: sampling on mesh 1,
/// matching on mesh 2, rejection (module doc). `descriptors` is required for
/// `'hybrid'` matching (per-vertex rows of both meshes, e.g. the first
/// spectral family's point signatures).
pub fn auto_landmarks(
    mesh1: &TriMesh,
    mesh2: &TriMesh,
    params: &LandmarkParams,
    descriptors: Option<&DescriptorRows<'_>>,
) -> Result<AutoLandmarks, LandmarkError> {
    params.validate()?;
    let (n1, n2) = (mesh1.n_vertices(), mesh2.n_vertices());
    if params.match_mode == MatchMode::Identity && n1 != n2 {
        return Err(LandmarkError::IdentityMismatch { n1, n2 });
    }
    if params.match_mode == MatchMode::Hybrid {
        let d = descriptors.ok_or(LandmarkError::MissingDescriptors)?;
        check_descriptors(d, n1, n2)?;
    }
    let (g1, g2) = (EdgeGraph::new(mesh1), EdgeGraph::new(mesh2));
    let s = sample(mesh1, &g1, params.n_landmarks)?;
    let mut warnings = s.warnings;
    let candidates = match_with(
        mesh1,
        mesh2,
        &g2,
        &s.samples,
        params,
        descriptors,
        &mut warnings,
    )?;
    let cached: Vec<(u32, &[f64])> = s
        .samples
        .iter()
        .zip(&s.fields)
        .map(|(&v, f)| (v, f.as_slice()))
        .collect();
    filter_with(
        mesh1, mesh2, &g1, &g2, candidates, params, &cached, warnings,
    )
}
