//! The `landmarks` option of the config: [`LandmarkSpec`], its parser from a
//! generic nested list ([`Nested`]) and its resolution per pair of meshes.
//!
//! Pair convention: pair `p` (0-based) is the transformation
//! `T{p} → T{p+1}`; mesh 1 = source = frame `t_{i−1}` = `T{p}`, mesh 2 =
//! target = frame `t_i` = `T{p+1}`. A landmark pair is
//! `(vertex of mesh 1, vertex of mesh 2)`, 0-based `u32`.

use crate::LandmarkError;

/// A landmark pair `(vertex of mesh 1, vertex of mesh 2)`, 0-based.
pub type Pair = (u32, u32);

/// A generic nested list of integers, the shape-agnostic form of the
/// config's `landmarks` list (the engine converts YAML sequences into it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Nested {
    Int(i64),
    List(Vec<Nested>),
}

impl From<i64> for Nested {
    fn from(v: i64) -> Self {
        Nested::Int(v)
    }
}

impl<T: Into<Nested>> From<Vec<T>> for Nested {
    fn from(v: Vec<T>) -> Self {
        Nested::List(v.into_iter().map(Into::into).collect())
    }
}

/// The spec's `landmarks` option.
///
/// The four explicit list shapes of "Landmark Options":
///
/// | config value                         | spec label | variant           |
/// |--------------------------------------|------------|-------------------|
/// | `[1, 2, …, n]`                       | `(n,)`     | [`Shared`]        |
/// | `[[1, …, n1], …, [1, …, nk]]`        | `(n,m)`    | [`PerPairShared`] |
/// | `[[1, 2], …, [j, k]]`                | `(2,n)`    | [`Pairs`]         |
/// | `[[[1, 2], …, [j, k]], …, [[l, m]]]` | `(m,2,n)`  | [`PerPairPairs`]  |
///
/// [`Shared`]: LandmarkSpec::Shared
/// [`PerPairShared`]: LandmarkSpec::PerPairShared
/// [`Pairs`]: LandmarkSpec::Pairs
/// [`PerPairPairs`]: LandmarkSpec::PerPairPairs
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum LandmarkSpec {
    /// `None`: no landmarks.
    #[default]
    None,
    /// `'precomputed'`: the pairs of `<results>/<scene>/landmark.npy`
    /// (see [`crate::PrecomputedLandmarks`]).
    Precomputed,
    /// `'auto'`: automatic selection per pair (see [`crate::auto_landmarks`]).
    Auto,
    /// `(n,)`: the same vertex indices on both meshes, for every pair
    /// (landmark `j` is the pair `(v_j, v_j)`).
    Shared(Vec<u32>),
    /// `(n,m)`: one index list per transformation (each index used on both
    /// meshes); pairs beyond the last list have no landmarks.
    PerPairShared(Vec<Vec<u32>>),
    /// `(2,n)`: the same `[j, k]` pairs for every transformation.
    Pairs(Vec<Pair>),
    /// `(m,2,n)`: one list of `[j, k]` pairs per transformation; pairs
    /// beyond the last list have no landmarks.
    PerPairPairs(Vec<Vec<Pair>>),
}

/// What one top-level element of the list looks like.
enum Shape {
    Index,
    /// A list of integers of this length.
    IndexList(usize),
    /// A list whose elements are lists.
    ListOfLists,
    Empty,
}

fn shape_of(v: &Nested) -> Shape {
    match v {
        Nested::Int(_) => Shape::Index,
        Nested::List(items) if items.is_empty() => Shape::Empty,
        Nested::List(items) => {
            if items.iter().all(|x| matches!(x, Nested::Int(_))) {
                Shape::IndexList(items.len())
            } else {
                Shape::ListOfLists
            }
        }
    }
}

fn err(path: &str, message: impl Into<String>) -> LandmarkError {
    LandmarkError::Parse {
        path: path.to_string(),
        message: message.into(),
    }
}

/// One vertex index (`≥ 0`, fits in `u32`).
pub(crate) fn index_at(v: &Nested, path: &str) -> Result<u32, LandmarkError> {
    match v {
        Nested::Int(i) if *i < 0 => Err(err(path, format!("expected a vertex index ≥ 0, got {i}"))),
        Nested::Int(i) => u32::try_from(*i).map_err(|_| {
            err(
                path,
                format!("vertex index {i} is too large (at most {})", u32::MAX),
            )
        }),
        Nested::List(_) => Err(err(path, "expected a vertex index ≥ 0, got a list")),
    }
}

/// A list of vertex indices.
pub(crate) fn index_list_at(v: &Nested, path: &str) -> Result<Vec<u32>, LandmarkError> {
    match v {
        Nested::Int(_) => Err(err(
            path,
            "expected a list of vertex indices, got an integer",
        )),
        Nested::List(items) => items
            .iter()
            .enumerate()
            .map(|(j, x)| index_at(x, &format!("{path}[{j}]")))
            .collect(),
    }
}

/// One `[source, target]` pair.
pub(crate) fn pair_at(v: &Nested, path: &str) -> Result<Pair, LandmarkError> {
    match v {
        Nested::List(items) if items.len() == 2 => Ok((
            index_at(&items[0], &format!("{path}[0]"))?,
            index_at(&items[1], &format!("{path}[1]"))?,
        )),
        Nested::List(items) => Err(err(
            path,
            format!(
                "expected a [source, target] pair of vertex indices, got a list of {}",
                items.len()
            ),
        )),
        Nested::Int(_) => Err(err(
            path,
            "expected a [source, target] pair of vertex indices, got an integer",
        )),
    }
}

/// A list of `[source, target]` pairs.
pub(crate) fn pair_list_at(v: &Nested, path: &str) -> Result<Vec<Pair>, LandmarkError> {
    match v {
        Nested::Int(_) => Err(err(
            path,
            "expected a list of [source, target] pairs, got an integer",
        )),
        Nested::List(items) => items
            .iter()
            .enumerate()
            .map(|(j, x)| pair_at(x, &format!("{path}[{j}]")))
            .collect(),
    }
}

impl LandmarkSpec {
    /// The string forms: `'precomputed'`, `'auto'` and `'none'` (also
    /// `'None'`, `'null'`, `''`); case-insensitive, surrounding blanks ignored.
    /// `name` is the key for the error message (e.g. `"landmarks"`).
    pub fn from_keyword(value: &str, name: &str) -> Result<Self, LandmarkError> {
        match value.trim().to_ascii_lowercase().as_str() {
            "precomputed" => Ok(LandmarkSpec::Precomputed),
            "auto" => Ok(LandmarkSpec::Auto),
            "none" | "null" | "" => Ok(LandmarkSpec::None),
            _ => Err(err(
                name,
                format!(
                    "unknown value '{value}'; expected None, 'precomputed', 'auto' or a list of vertex indices"
                ),
            )),
        }
    }

    /// Parses an explicit list; `name` is the root of the element paths in
    /// the errors (e.g. `"landmarks"` gives `landmarks[2][1]: …`).
    ///
    /// Shape rules (by the nesting depth of the elements):
    /// - every element an integer → [`LandmarkSpec::Shared`] `(n,)`;
    /// - every element a list of integers → if **all** of them have exactly
    ///   two entries, [`LandmarkSpec::Pairs`] (the spec's `(2,n)` example
    ///   `[[1,2],...,[j,k]]`), otherwise [`LandmarkSpec::PerPairShared`]
    ///   `(n,m)`. So `[[1,2],[3,4]]` is two pairs, never two transformations
    ///   with two shared indices each: write the latter as
    ///   `[[[1,1],[2,2]],[[3,3],[4,4]]]`;
    /// - every element a list of lists → [`LandmarkSpec::PerPairPairs`]
    ///   `(m,2,n)`, each innermost list a `[source, target]` pair;
    /// - an empty element `[]` (a transformation without landmarks) is
    ///   accepted in the two per-transformation forms; it makes a depth-2
    ///   list [`LandmarkSpec::PerPairShared`];
    /// - `[]` itself is [`LandmarkSpec::None`]; an integer alone, mixed depths
    ///   or deeper nesting are errors naming the first offending element.
    ///
    /// Indices must be `≥ 0` and fit in `u32`; their range is checked per
    /// pair by [`LandmarkSpec::check`].
    pub fn from_nested(value: &Nested, name: &str) -> Result<Self, LandmarkError> {
        let items = match value {
            Nested::Int(_) => {
                return Err(err(
                    name,
                    "expected None, 'precomputed', 'auto' or a list of vertex indices, got an integer",
                ));
            }
            Nested::List(items) => items,
        };
        if items.is_empty() {
            return Ok(LandmarkSpec::None);
        }
        let shapes: Vec<Shape> = items.iter().map(shape_of).collect();
        let path = |i: usize| format!("{name}[{i}]");
        // The depth is set by the first non-empty element.
        let Some(first) = shapes.iter().position(|s| !matches!(s, Shape::Empty)) else {
            // Only empty lists: transformations without landmarks.
            return Ok(LandmarkSpec::PerPairShared(vec![Vec::new(); items.len()]));
        };
        match shapes[first] {
            Shape::Index => {
                let mut out = Vec::with_capacity(items.len());
                for (i, x) in items.iter().enumerate() {
                    if !matches!(x, Nested::Int(_)) {
                        return Err(err(
                            &path(i),
                            "expected a vertex index ≥ 0 (the list started with indices, the (n,) form), got a list",
                        ));
                    }
                    out.push(index_at(x, &path(i))?);
                }
                Ok(LandmarkSpec::Shared(out))
            }
            Shape::IndexList(_) => {
                for (i, s) in shapes.iter().enumerate() {
                    match s {
                        Shape::IndexList(_) | Shape::Empty => {}
                        Shape::Index => {
                            return Err(err(
                                &path(i),
                                "expected a list of vertex indices (the list started with lists), got an integer",
                            ));
                        }
                        Shape::ListOfLists => {
                            return Err(err(
                                &path(i),
                                "expected a list of vertex indices (the list started with lists of indices), got a list of lists",
                            ));
                        }
                    }
                }
                let all_pairs = shapes.iter().all(|s| matches!(s, Shape::IndexList(2)));
                if all_pairs {
                    let pairs = items
                        .iter()
                        .enumerate()
                        .map(|(i, x)| pair_at(x, &path(i)))
                        .collect::<Result<Vec<_>, _>>()?;
                    Ok(LandmarkSpec::Pairs(pairs))
                } else {
                    let lists = items
                        .iter()
                        .enumerate()
                        .map(|(i, x)| index_list_at(x, &path(i)))
                        .collect::<Result<Vec<_>, _>>()?;
                    Ok(LandmarkSpec::PerPairShared(lists))
                }
            }
            Shape::ListOfLists => {
                for (i, s) in shapes.iter().enumerate() {
                    match s {
                        Shape::ListOfLists | Shape::Empty => {}
                        Shape::Index => {
                            return Err(err(
                                &path(i),
                                "expected a list of [source, target] pairs (the (m,2,n) form), got an integer",
                            ));
                        }
                        Shape::IndexList(_) => {
                            return Err(err(
                                &format!("{}[0]", path(i)),
                                "expected a [source, target] pair (the (m,2,n) form: a list of pair lists), got an integer",
                            ));
                        }
                    }
                }
                let lists = items
                    .iter()
                    .enumerate()
                    .map(|(i, x)| pair_list_at(x, &path(i)))
                    .collect::<Result<Vec<_>, _>>()?;
                Ok(LandmarkSpec::PerPairPairs(lists))
            }
            Shape::Empty => Ok(LandmarkSpec::None), // unreachable: `first` is non-empty
        }
    }

    /// True for the four list forms.
    pub fn is_explicit(&self) -> bool {
        !matches!(
            self,
            LandmarkSpec::None | LandmarkSpec::Precomputed | LandmarkSpec::Auto
        )
    }

    /// The explicit landmark pairs of pair `pair_index` (`T{p} → T{p+1}`),
    /// unchecked; `None` when that pair has no landmarks: for `None`,
    /// `Precomputed` and `Auto` (resolved elsewhere), a per-transformation
    /// list shorter than the pairs, or an empty list.
    pub fn resolve(&self, pair_index: usize) -> Option<Vec<Pair>> {
        let out: Vec<Pair> = match self {
            LandmarkSpec::None | LandmarkSpec::Precomputed | LandmarkSpec::Auto => return None,
            LandmarkSpec::Shared(v) => v.iter().map(|&i| (i, i)).collect(),
            LandmarkSpec::PerPairShared(lists) => {
                lists.get(pair_index)?.iter().map(|&i| (i, i)).collect()
            }
            LandmarkSpec::Pairs(p) => p.clone(),
            LandmarkSpec::PerPairPairs(lists) => lists.get(pair_index)?.clone(),
        };
        (!out.is_empty()).then_some(out)
    }

    /// [`LandmarkSpec::resolve`], with every index checked against the
    /// vertex counts of mesh 1 (`n1`) and mesh 2 (`n2`); the error names the
    /// pair and the element path under `name` (e.g. `landmarks[3][0][1]`).
    pub fn check(
        &self,
        pair_index: usize,
        n1: usize,
        n2: usize,
        name: &str,
    ) -> Result<Option<Vec<Pair>>, LandmarkError> {
        let Some(pairs) = self.resolve(pair_index) else {
            return Ok(None);
        };
        for (j, &(a, b)) in pairs.iter().enumerate() {
            let (path_a, path_b) = match self {
                LandmarkSpec::Shared(_) => (format!("{name}[{j}]"), format!("{name}[{j}]")),
                LandmarkSpec::PerPairShared(_) => (
                    format!("{name}[{pair_index}][{j}]"),
                    format!("{name}[{pair_index}][{j}]"),
                ),
                LandmarkSpec::Pairs(_) => (format!("{name}[{j}][0]"), format!("{name}[{j}][1]")),
                _ => (
                    format!("{name}[{pair_index}][{j}][0]"),
                    format!("{name}[{pair_index}][{j}][1]"),
                ),
            };
            check_index(pair_index, path_a, 1, a, n1)?;
            check_index(pair_index, path_b, 2, b, n2)?;
        }
        Ok(Some(pairs))
    }

    /// Number of per-transformation lists (`None` for the forms that apply
    /// to every pair).
    pub fn n_lists(&self) -> Option<usize> {
        match self {
            LandmarkSpec::PerPairShared(l) => Some(l.len()),
            LandmarkSpec::PerPairPairs(l) => Some(l.len()),
            _ => None,
        }
    }

    /// Warnings about the per-transformation forms for a scene of `n_pairs`
    /// pairs: fewer lists (the rest run without landmarks, as the spec says)
    /// or more lists (the extra ones are ignored).
    pub fn coverage_warnings(&self, n_pairs: usize, name: &str) -> Vec<String> {
        coverage_warnings(self.n_lists(), n_pairs, name)
    }
}

pub(crate) fn coverage_warnings(n_lists: Option<usize>, n_pairs: usize, name: &str) -> Vec<String> {
    match n_lists {
        Some(m) if m < n_pairs => vec![format!(
            "{name}: {m} landmark lists for {n_pairs} pairs of meshes; pairs {m}..{} (T{m:04}→T{:04} onwards) run without landmarks",
            n_pairs - 1,
            m + 1
        )],
        Some(m) if m > n_pairs => vec![format!(
            "{name}: {m} landmark lists for {n_pairs} pairs of meshes; the last {} are ignored",
            m - n_pairs
        )],
        _ => Vec::new(),
    }
}

pub(crate) fn check_index(
    pair: usize,
    path: String,
    mesh: u8,
    index: u32,
    n_vertices: usize,
) -> Result<(), LandmarkError> {
    if index as usize >= n_vertices {
        return Err(LandmarkError::VertexOutOfRange {
            pair,
            path,
            mesh,
            index,
            n_vertices,
        });
    }
    Ok(())
}

/// The lenient alternative to the `check` methods: keeps the pairs whose
/// indices are vertices of both meshes (`n1`, `n2` vertices) and returns one
/// warning naming the dropped ones (e.g. a `landmark.npy` made on another
/// version of the meshes).
pub fn retain_in_range(
    pair_index: usize,
    pairs: &[Pair],
    n1: usize,
    n2: usize,
) -> (Vec<Pair>, Vec<String>) {
    let (kept, dropped): (Vec<Pair>, Vec<Pair>) = pairs
        .iter()
        .partition(|&&(a, b)| (a as usize) < n1 && (b as usize) < n2);
    let mut warnings = Vec::new();
    if !dropped.is_empty() {
        let list: Vec<String> = dropped.iter().map(|(a, b)| format!("({a}, {b})")).collect();
        warnings.push(format!(
            "landmarks of pair {pair_index} (T{pair_index:04}→T{:04}): {} of {} pairs dropped, not vertices of the meshes ({n1} and {n2} vertices): {}",
            pair_index + 1,
            dropped.len(),
            pairs.len(),
            list.join(", ")
        ));
    }
    (kept, warnings)
}
