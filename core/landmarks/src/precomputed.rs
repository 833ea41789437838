//! `landmarks: 'precomputed'`: the pairs stored in
//! `<results>/<scene>/landmark.npy` by the Python toolbox's graphical
//! selection tools.
//!
//! The file holds one entry per transformation along its first axis: entry
//! `t` is the list of `(source, target)` pairs of the pair `T{t} → T{t+1}`
//! (source = vertex of mesh 1 = frame `T{t}`, target = vertex of mesh 2 =
//! frame `T{t+1}`). The real files are numpy object arrays of shape
//! `(m, n, 2)` (e.g. `(9, 17, 2)`: 9 transformations × 17 pairs); integer
//! arrays of the same shape, object arrays of per-transformation lists or
//! arrays (`(m,)` of `(n_t, 2)`, ragged), and `None` entries (no landmarks
//! for that transformation) are read the same way. An entry that is two
//! lists of equal length `n ≠ 2` is read as `[sources, targets]` (a numpy
//! `(2, n)` block). Fewer entries than pairs: the remaining pairs run
//! without landmarks.

use std::path::{Path, PathBuf};

use dynmesh_report::npy::{NpyArray, PyValue, read_npy};

use crate::LandmarkError;
use crate::spec::{Nested, Pair, check_index, coverage_warnings, pair_list_at};

/// The file name of the precomputed landmarks in a scene's results folder.
pub const PRECOMPUTED_FILE: &str = "landmark.npy";

/// `<scene results folder>/landmark.npy`.
pub fn precomputed_path(scene_results: &Path) -> PathBuf {
    scene_results.join(PRECOMPUTED_FILE)
}

/// Per-transformation landmark pairs read from `landmark.npy`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrecomputedLandmarks {
    /// Entry `t`: the pairs of `T{t} → T{t+1}` (empty: none).
    pub per_pair: Vec<Vec<Pair>>,
    /// Root of the element paths in errors (the file name or path).
    pub label: String,
}

/// An entry of the array as a [`Nested`] value, `None` for a Python `None`.
fn to_nested(v: &PyValue, path: &str, depth: usize) -> Result<Option<Nested>, LandmarkError> {
    let bad = |m: String| LandmarkError::Parse {
        path: path.to_string(),
        message: m,
    };
    if depth > 16 {
        return Err(bad("values nested too deeply".into()));
    }
    Ok(Some(match v {
        PyValue::None => return Ok(None),
        PyValue::Int(i) => Nested::Int(*i),
        PyValue::Float(x) => {
            if x.is_finite() && x.fract() == 0.0 && x.abs() < 9.0e15 {
                Nested::Int(*x as i64)
            } else {
                return Err(bad(format!("expected a vertex index, got {x}")));
            }
        }
        PyValue::List(items) | PyValue::Tuple(items) => {
            let mut out = Vec::with_capacity(items.len());
            for (j, x) in items.iter().enumerate() {
                match to_nested(x, &format!("{path}[{j}]"), depth + 1)? {
                    Some(n) => out.push(n),
                    None => {
                        return Err(LandmarkError::Parse {
                            path: format!("{path}[{j}]"),
                            message: "None inside a landmark list".into(),
                        });
                    }
                }
            }
            Nested::List(out)
        }
        PyValue::Array(a) => {
            if matches!(a, NpyArray::Bool { .. }) {
                return Err(bad("a bool array does not hold vertex indices".into()));
            }
            match to_nested(&a.to_nested(), path, depth + 1)? {
                Some(n) => n,
                None => return Ok(None),
            }
        }
        PyValue::Bool(_) => return Err(bad("expected a vertex index, got a bool".into())),
        PyValue::Str(_) | PyValue::Bytes(_) => {
            return Err(bad("expected a vertex index, got a string".into()));
        }
        PyValue::Dict(_) => return Err(bad("expected a vertex index, got a dict".into())),
    }))
}

/// `[sources, targets]` (two lists of equal length `n ≠ 2`) → pairs.
fn transposed(entry: &Nested) -> Option<Nested> {
    let Nested::List(rows) = entry else {
        return None;
    };
    let [Nested::List(a), Nested::List(b)] = rows.as_slice() else {
        return None;
    };
    if a.len() != b.len() || a.len() == 2 {
        return None;
    }
    if !a.iter().chain(b).all(|x| matches!(x, Nested::Int(_))) {
        return None;
    }
    Some(Nested::List(
        a.iter()
            .zip(b)
            .map(|(x, y)| Nested::List(vec![x.clone(), y.clone()]))
            .collect(),
    ))
}

impl PrecomputedLandmarks {
    /// Converts an array read from `landmark.npy` (object or integer array);
    /// `label` roots the element paths of the errors
    /// (`landmark.npy[3][5]: expected a [source, target] pair …`).
    pub fn from_npy(array: &NpyArray, label: &str) -> Result<Self, LandmarkError> {
        if matches!(array, NpyArray::Bool { .. }) {
            return Err(LandmarkError::Parse {
                path: label.to_string(),
                message: "a bool array does not hold landmark pairs".into(),
            });
        }
        if array.ndim() == 0 && !matches!(array, NpyArray::Object { .. }) {
            return Err(LandmarkError::Parse {
                path: label.to_string(),
                message: "expected one entry per transformation, got a 0-d array".into(),
            });
        }
        let PyValue::List(entries) = array.to_nested() else {
            return Err(LandmarkError::Parse {
                path: label.to_string(),
                message: "expected one list of [source, target] pairs per transformation".into(),
            });
        };
        let mut per_pair = Vec::with_capacity(entries.len());
        for (t, entry) in entries.iter().enumerate() {
            let path = format!("{label}[{t}]");
            // A `None` entry (object array): no landmarks for that pair.
            let Some(entry) = to_nested(entry, &path, 0)? else {
                per_pair.push(Vec::new());
                continue;
            };
            let fixed = transposed(&entry);
            per_pair.push(pair_list_at(fixed.as_ref().unwrap_or(&entry), &path)?);
        }
        Ok(Self {
            per_pair,
            label: label.to_string(),
        })
    }

    /// Reads and converts `path` (usually [`precomputed_path`]).
    pub fn read(path: &Path) -> Result<Self, LandmarkError> {
        let array = read_npy(path).map_err(|e| LandmarkError::Read(e.to_string()))?;
        Self::from_npy(&array, &path.display().to_string())
    }

    /// The pairs of pair `pair_index`; `None` beyond the last entry or for
    /// an empty / `None` entry.
    pub fn resolve(&self, pair_index: usize) -> Option<Vec<Pair>> {
        self.per_pair
            .get(pair_index)
            .filter(|p| !p.is_empty())
            .cloned()
    }

    /// [`PrecomputedLandmarks::resolve`] with the indices checked against
    /// the vertex counts of mesh 1 (`n1`) and mesh 2 (`n2`).
    pub fn check(
        &self,
        pair_index: usize,
        n1: usize,
        n2: usize,
    ) -> Result<Option<Vec<Pair>>, LandmarkError> {
        let Some(pairs) = self.resolve(pair_index) else {
            return Ok(None);
        };
        for (j, &(a, b)) in pairs.iter().enumerate() {
            let base = format!("{}[{pair_index}][{j}]", self.label);
            check_index(pair_index, format!("{base}[0]"), 1, a, n1)?;
            check_index(pair_index, format!("{base}[1]"), 2, b, n2)?;
        }
        Ok(Some(pairs))
    }

    /// Fewer / more entries than the scene's `n_pairs` pairs.
    pub fn coverage_warnings(&self, n_pairs: usize) -> Vec<String> {
        coverage_warnings(Some(self.per_pair.len()), n_pairs, &self.label)
    }
}
