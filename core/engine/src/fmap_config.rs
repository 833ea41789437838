//! The `Functional_Map` block of the config (the spec's "Functional Map
//! Parameters", "Landmark Options" and `fm_params` keys).
//!
//! The `fm_params` keys may sit in `Functional_Map.fm_params` (the spec's
//! `run_pipeline` keyword) or directly in the block; a key given in both
//! places is an error. Every error names the key path
//! (`Functional_Map.fm_params.fit_params.w_lap`).

use serde_norway::Value;

use dynmesh_landmarks::{LandmarkParams, LandmarkSpec, MatchMode, Nested};
use dynmesh_maps::{
    DescriptorSpec, EXTRINSIC_DEFAULT_WEIGHT, EXTRINSIC_POLISH_ITERATIONS, Family, FitWeights,
    ICP_MAX_ITERATIONS, Refine,
};

use crate::config::{ConfigError, Cx, describe};

/// `fm_params['symmetry_mode']`, a `+` combination.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SymmetryMode {
    pub landmarks: bool,
    pub orientation: bool,
    pub extrinsic: bool,
}

impl SymmetryMode {
    /// The spec's spelling (`'landmarks+orientation+extrinsic'`, `'none'`).
    pub fn name(&self) -> String {
        let mut parts = Vec::new();
        if self.landmarks {
            parts.push("landmarks");
        }
        if self.orientation {
            parts.push("orientation");
        }
        if self.extrinsic {
            parts.push("extrinsic");
        }
        if parts.is_empty() {
            "none".into()
        } else {
            parts.join("+")
        }
    }
}

/// The spec's `Functional_Map` block.
#[derive(Debug, Clone, PartialEq)]
pub struct FunctionalMapParams {
    /// `matrix_tranformation` (the spec's spelling; `matrix_transformation` is accepted too).
    pub compute: bool,
    /// `diagonal_analysis`.
    pub diagonal_analysis: bool,
    /// `isometric_analysis`.
    pub isometric_analysis: bool,
    /// `compute_physic_fields`.
    pub physical_fields: bool,
    /// `k_eigenfunctions` `(k1, k2)`: `C` is `k2 × k1` (default `(10, 10)`).
    pub k1: usize,
    pub k2: usize,
    /// `k_eigenvalues` (default 100), extended when the refinement needs more.
    pub k_eigenvalues: usize,
    /// `descriptor` (default `'WKS'`).
    pub descriptor: DescriptorSpec,
    /// The text of `descriptor` as given (for logs and `params`).
    pub descriptor_text: String,
    /// `landmarks` (default `None`).
    pub landmarks: LandmarkSpec,
    pub symmetry: SymmetryMode,
    /// `n_descr` (default 100).
    pub n_descr: usize,
    /// `subsample_step` (default 1).
    pub subsample_step: usize,
    pub landmark_params: LandmarkParams,
    /// `descr_params['nu']` (default 1.5).
    pub nu: f64,
    /// `descr_params['min_l']`, `['max_l']` (default mesh-adaptive).
    pub min_l: Option<f64>,
    pub max_l: Option<f64>,
    /// `descr_params['k_smooth']` (default 30).
    pub k_smooth: usize,
    /// `xyz_weight` (default 0.3): share of the XYZ block added by `extrinsic`.
    pub xyz_weight: f64,
    /// `extrinsic_weight` (default 1.0, a dynmesh key): with `extrinsic`, the
    /// weight of the rigidly re-aligned vertex coordinates (relative to √area)
    /// in the nearest-neighbour searches of the refinement
    /// (`dynmesh_maps::refine_extrinsic`); 0 refines on the spectral rows alone.
    pub extrinsic_weight: f64,
    /// `extrinsic_polish` (default 5, a dynmesh key): with `extrinsic` and a
    /// positive `extrinsic_weight`, the most rounds of the deformation polish
    /// after the refinement (`dynmesh_maps::ExtrinsicTerm::polish`); 0 = none.
    pub extrinsic_polish: usize,
    /// `fit_params` (pyFM's defaults; the orientation term is on only with `symmetry_mode: orientation`).
    pub fit: FitWeights,
    /// `refine` (default `'auto'`).
    pub refine: Refine,
    /// `dt` (default 1.0): time between frames, scales velocities and accelerations.
    pub dt: f64,
    /// `verbose`: log the descriptor plan and the landmarks of every pair.
    pub verbose: bool,
}

impl Default for FunctionalMapParams {
    fn default() -> Self {
        Self {
            compute: false,
            diagonal_analysis: false,
            isometric_analysis: false,
            physical_fields: false,
            k1: 10,
            k2: 10,
            k_eigenvalues: 100,
            descriptor: DescriptorSpec::from_weights(vec![(Family::Wks, None)])
                .unwrap_or_else(|_| unreachable_spec()),
            descriptor_text: "WKS".into(),
            landmarks: LandmarkSpec::None,
            symmetry: SymmetryMode::default(),
            n_descr: 100,
            subsample_step: 1,
            landmark_params: LandmarkParams::default(),
            nu: 1.5,
            min_l: None,
            max_l: None,
            k_smooth: 30,
            xyz_weight: 0.3,
            extrinsic_weight: EXTRINSIC_DEFAULT_WEIGHT,
            extrinsic_polish: EXTRINSIC_POLISH_ITERATIONS,
            fit: FitWeights::default(),
            refine: Refine::Auto,
            dt: 1.0,
            verbose: false,
        }
    }
}

/// `DescriptorSpec::from_weights` of one unweighted family cannot fail; this
/// keeps `Default` free of `unwrap` all the same.
fn unreachable_spec() -> DescriptorSpec {
    match DescriptorSpec::parse("WKS") {
        Ok(s) => s,
        Err(_) => unreachable!("'WKS' is a valid descriptor"),
    }
}

impl FunctionalMapParams {
    /// Whether any output of the block is requested.
    pub fn any(&self) -> bool {
        self.compute || self.diagonal_analysis || self.isometric_analysis || self.physical_fields
    }

    /// Whether landmarks are used at all (`landmarks` given, or `symmetry_mode` has `landmarks`).
    pub fn effective_landmarks(&self) -> LandmarkSpec {
        match (&self.landmarks, self.symmetry.landmarks) {
            (LandmarkSpec::None, true) => LandmarkSpec::Auto,
            (l, _) => l.clone(),
        }
    }
}

const BLOCK_KEYS: &[&str] = &[
    "matrix_tranformation",
    "matrix_transformation",
    "diagonal_analysis",
    "isometric_analysis",
    "compute_physic_fields",
    "k_eigenfunctions",
    "k_eigenvalues",
    "descriptor",
    "landmarks",
    "fm_params",
];
const FM_PARAMS_KEYS: &[&str] = &[
    "symmetry_mode",
    "n_descr",
    "subsample_step",
    "landmark_params",
    "descr_params",
    "fit_params",
    "refine",
    "dt",
    "verbose",
    "xyz_weight",
    "extrinsic_weight",
    "extrinsic_polish",
];
const LANDMARK_KEYS: &[&str] = &[
    "n_landmarks",
    "match",
    "max_rel_dist",
    "max_distortion",
    "min_landmarks",
    "search_rel_radius",
    "weight",
    "descriptor",
];
const DESCR_KEYS: &[&str] = &["nu", "min_l", "max_l", "k_smooth", "xyz_weight"];
const FIT_KEYS: &[&str] = &["w_descr", "w_lap", "w_dcomm", "w_orient"];

impl Cx {
    pub(crate) fn functional_map(
        &self,
        v: &Value,
        field: &str,
    ) -> Result<FunctionalMapParams, ConfigError> {
        let mut p = FunctionalMapParams::default();
        let m = match v {
            Value::Mapping(m) => m,
            Value::Null => return Ok(p),
            other => {
                return Err(self.invalid(field, "a mapping of Functional_Map parameters", other));
            }
        };
        let mut fm: Vec<(String, String, &Value)> = Vec::new();
        for (k, val) in m {
            let key = self.key_str(k, field)?;
            let f = format!("{field}.{key}");
            match key.as_str() {
                "matrix_tranformation" | "matrix_transformation" => {
                    p.compute = self.bool(val, &f)?
                }
                "diagonal_analysis" => p.diagonal_analysis = self.bool(val, &f)?,
                "isometric_analysis" => p.isometric_analysis = self.bool(val, &f)?,
                "compute_physic_fields" => p.physical_fields = self.bool(val, &f)?,
                "k_eigenfunctions" => (p.k1, p.k2) = self.k_pair(val, &f)?,
                "k_eigenvalues" => p.k_eigenvalues = self.positive_int(val, &f)?,
                "descriptor" => (p.descriptor, p.descriptor_text) = self.descriptor(val, &f)?,
                "landmarks" => p.landmarks = self.landmarks(val, &f)?,
                "fm_params" => match val {
                    Value::Mapping(inner) => {
                        for (ik, iv) in inner {
                            let ikey = self.key_str(ik, &f)?;
                            if !FM_PARAMS_KEYS.contains(&ikey.as_str()) {
                                return Err(ConfigError::UnknownKey {
                                    source_name: self.source_name.clone(),
                                    field: format!("{f}.{ikey}"),
                                    expected: FM_PARAMS_KEYS.join(", "),
                                });
                            }
                            fm.push((ikey.clone(), format!("{f}.{ikey}"), iv));
                        }
                    }
                    Value::Null => {}
                    other => return Err(self.invalid(&f, "a mapping of fm_params keys", other)),
                },
                s if FM_PARAMS_KEYS.contains(&s) => fm.push((key.clone(), f, val)),
                _ => {
                    return Err(ConfigError::UnknownKey {
                        source_name: self.source_name.clone(),
                        field: f,
                        expected: format!(
                            "{}, {}",
                            BLOCK_KEYS.join(", "),
                            FM_PARAMS_KEYS.join(", ")
                        ),
                    });
                }
            }
        }
        let mut seen: Vec<&str> = Vec::new();
        for (key, f, val) in &fm {
            if seen.contains(&key.as_str()) {
                return Err(self.invalid(
                    f,
                    "the key once (given both in the block and in fm_params)",
                    val,
                ));
            }
            seen.push(key);
            self.fm_param(&mut p, key, f, val)?;
        }
        if p.k_eigenvalues < p.k1.max(p.k2) {
            return Err(ConfigError::Invalid {
                source_name: self.source_name.clone(),
                field: format!("{field}.k_eigenvalues"),
                expected: format!(
                    "at least max(k1, k2) = {} (k_eigenfunctions)",
                    p.k1.max(p.k2)
                ),
                found: format!("{}", p.k_eigenvalues),
            });
        }
        if p.descriptor.terms().iter().all(|(f, _)| !f.is_spectral()) {
            return Err(ConfigError::Invalid {
                source_name: self.source_name.clone(),
                field: format!("{field}.descriptor"),
                expected: "at least one spectral family (WKS, HKS or MKS) besides XYZ/NRM".into(),
                found: format!("'{}'", p.descriptor_text),
            });
        }
        Ok(p)
    }

    fn fm_param(
        &self,
        p: &mut FunctionalMapParams,
        key: &str,
        f: &str,
        val: &Value,
    ) -> Result<(), ConfigError> {
        match key {
            "symmetry_mode" => p.symmetry = self.symmetry_mode(val, f)?,
            "n_descr" => p.n_descr = self.positive_int(val, f)?,
            "subsample_step" => p.subsample_step = self.positive_int(val, f)?,
            "landmark_params" => p.landmark_params = self.landmark_params(val, f)?,
            "descr_params" => {
                let Some(m) = mapping_or_null(val)
                    .map_err(|()| self.invalid(f, "a mapping of descriptor options", val))?
                else {
                    return Ok(());
                };
                for (k, v) in m {
                    let key = self.key_str(k, f)?;
                    let fk = format!("{f}.{key}");
                    match key.as_str() {
                        "nu" => p.nu = self.positive_float(v, &fk)?,
                        "min_l" => p.min_l = self.optional_positive(v, &fk)?,
                        "max_l" => p.max_l = self.optional_positive(v, &fk)?,
                        "k_smooth" => p.k_smooth = self.positive_int(v, &fk)?,
                        "xyz_weight" => p.xyz_weight = self.unit_fraction(v, &fk)?,
                        _ => return Err(self.unknown(&fk, DESCR_KEYS)),
                    }
                }
                if let (Some(lo), Some(hi)) = (p.min_l, p.max_l)
                    && lo >= hi
                {
                    return Err(self.invalid(&format!("{f}.max_l"), "a value above min_l", val));
                }
            }
            "fit_params" => {
                let Some(m) = mapping_or_null(val)
                    .map_err(|()| self.invalid(f, "a mapping of energy weights", val))?
                else {
                    return Ok(());
                };
                for (k, v) in m {
                    let key = self.key_str(k, f)?;
                    let fk = format!("{f}.{key}");
                    let w = self.non_negative(v, &fk)?;
                    match key.as_str() {
                        "w_descr" => p.fit.w_descr = w,
                        "w_lap" => p.fit.w_lap = w,
                        "w_dcomm" => p.fit.w_dcomm = w,
                        "w_orient" => p.fit.w_orient = w,
                        _ => return Err(self.unknown(&fk, FIT_KEYS)),
                    }
                }
            }
            "refine" => p.refine = self.refine(val, f)?,
            "dt" => p.dt = self.positive_float(val, f)?,
            "verbose" => p.verbose = self.bool(val, f)?,
            "xyz_weight" => p.xyz_weight = self.unit_fraction(val, f)?,
            "extrinsic_weight" => p.extrinsic_weight = self.non_negative(val, f)?,
            "extrinsic_polish" => p.extrinsic_polish = self.non_negative_int(val, f)?,
            _ => {}
        }
        Ok(())
    }

    fn unknown(&self, field: &str, expected: &[&str]) -> ConfigError {
        ConfigError::UnknownKey {
            source_name: self.source_name.clone(),
            field: field.into(),
            expected: expected.join(", "),
        }
    }

    /// `k` or `(k1, k2)`, also written as the string `'(10,10)'` or a list `[10, 10]`.
    fn k_pair(&self, v: &Value, f: &str) -> Result<(usize, usize), ConfigError> {
        let expected = "a positive integer k or a pair (k1, k2) of them";
        let bad = || self.invalid(f, expected, v);
        let check = |k: usize| {
            if k >= 2 {
                Ok(k)
            } else {
                Err(self.invalid(f, "eigenfunction counts ≥ 2", v))
            }
        };
        match v {
            Value::Number(_) => {
                let k = check(self.positive_int(v, f).map_err(|_| bad())?)?;
                Ok((k, k))
            }
            Value::String(s) => {
                let t = s
                    .trim()
                    .trim_start_matches(['(', '['])
                    .trim_end_matches([')', ']']);
                let parts: Vec<&str> = t
                    .split(',')
                    .map(str::trim)
                    .filter(|p| !p.is_empty())
                    .collect();
                let nums: Vec<usize> = parts
                    .iter()
                    .map(|p| p.parse::<usize>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| bad())?;
                match nums.as_slice() {
                    [k] => Ok((check(*k)?, check(*k)?)),
                    [a, b] => Ok((check(*a)?, check(*b)?)),
                    _ => Err(bad()),
                }
            }
            Value::Sequence(items) if items.len() == 2 => {
                let a = self.positive_int(&items[0], &format!("{f}[0]"))?;
                let b = self.positive_int(&items[1], &format!("{f}[1]"))?;
                Ok((check(a)?, check(b)?))
            }
            _ => Err(bad()),
        }
    }

    fn descriptor(&self, v: &Value, f: &str) -> Result<(DescriptorSpec, String), ConfigError> {
        let spec_err = |e: dynmesh_maps::SpecError| {
            ConfigError::Invalid {
            source_name: self.source_name.clone(),
            field: f.to_string(),
            expected: "a descriptor such as 'WKS', 'WKS+HKS+MKS', '0.7*WKS + 0.3*MKS', a list or a dict of families".into(),
            found: e.to_string(),
        }
        };
        let family = |s: &str, fi: &str, item: &Value| {
            Family::from_name(s.trim().trim_matches(['\'', '"'])).ok_or_else(|| {
                ConfigError::Invalid {
                    source_name: self.source_name.clone(),
                    field: fi.to_string(),
                    expected: "a descriptor family (WKS, HKS, MKS, XYZ or NRM)".into(),
                    found: describe(item),
                }
            })
        };
        match v {
            Value::String(s) => Ok((
                DescriptorSpec::parse(s).map_err(spec_err)?,
                s.trim().to_string(),
            )),
            Value::Sequence(items) => {
                let mut terms = Vec::new();
                for (i, it) in items.iter().enumerate() {
                    let fi = format!("{f}[{i}]");
                    let Value::String(s) = it else {
                        return Err(self.invalid(&fi, "a descriptor family name", it));
                    };
                    terms.push((family(s, &fi, it)?, None));
                }
                let text = terms
                    .iter()
                    .map(|(fam, _): &(Family, Option<f64>)| fam.name())
                    .collect::<Vec<_>>()
                    .join("+");
                Ok((DescriptorSpec::from_weights(terms).map_err(spec_err)?, text))
            }
            Value::Mapping(m) => {
                let mut terms = Vec::new();
                for (k, w) in m {
                    let key = self.key_str(k, f)?;
                    let fk = format!("{f}.{key}");
                    let fam = family(&key, &fk, k)?;
                    let weight = match w {
                        Value::Null => None,
                        Value::String(s) if s.trim() == "None" => None,
                        _ => Some(self.non_negative(w, &fk)?),
                    };
                    terms.push((fam, weight));
                }
                let text = terms
                    .iter()
                    .map(|(fam, w): &(Family, Option<f64>)| match w {
                        Some(w) => format!("{w}*{}", fam.name()),
                        None => fam.name().to_string(),
                    })
                    .collect::<Vec<_>>()
                    .join(" + ");
                Ok((DescriptorSpec::from_weights(terms).map_err(spec_err)?, text))
            }
            other => Err(self.invalid(f, "a descriptor string, list or dict", other)),
        }
    }

    fn landmarks(&self, v: &Value, f: &str) -> Result<LandmarkSpec, ConfigError> {
        let expected = "None, 'precomputed', 'auto' or a list of vertex indices / [j, k] pairs (see Landmark Options)";
        let lm_err = |e: dynmesh_landmarks::LandmarkError| ConfigError::Invalid {
            source_name: self.source_name.clone(),
            field: f.to_string(),
            expected: expected.into(),
            found: e.to_string(),
        };
        match v {
            Value::Null => Ok(LandmarkSpec::None),
            Value::String(s) => {
                LandmarkSpec::from_keyword(s, f).map_err(|_| self.invalid(f, expected, v))
            }
            Value::Sequence(_) => LandmarkSpec::from_nested(&self.nested(v, f)?, f).map_err(lm_err),
            other => Err(self.invalid(f, expected, other)),
        }
    }

    fn nested(&self, v: &Value, f: &str) -> Result<Nested, ConfigError> {
        match v {
            Value::Number(n) => n
                .as_i64()
                .map(Nested::Int)
                .ok_or_else(|| self.invalid(f, "a vertex index (int)", v)),
            Value::Sequence(items) => Ok(Nested::List(
                items
                    .iter()
                    .enumerate()
                    .map(|(i, it)| self.nested(it, &format!("{f}[{i}]")))
                    .collect::<Result<_, _>>()?,
            )),
            other => Err(self.invalid(f, "a vertex index or a list", other)),
        }
    }

    fn symmetry_mode(&self, v: &Value, f: &str) -> Result<SymmetryMode, ConfigError> {
        let expected = "'none', 'landmarks', 'orientation', 'extrinsic' or a '+' combination of the last three";
        let Value::String(s) = v else {
            return Err(self.invalid(f, expected, v));
        };
        let mut mode = SymmetryMode::default();
        for part in s.split('+').map(str::trim) {
            match part {
                "none" | "None" if !s.contains('+') => {}
                "landmarks" => mode.landmarks = true,
                "orientation" => mode.orientation = true,
                "extrinsic" => mode.extrinsic = true,
                _ => {
                    return Err(ConfigError::Invalid {
                        source_name: self.source_name.clone(),
                        field: f.to_string(),
                        expected: expected.into(),
                        found: format!("'{part}' in '{s}'"),
                    });
                }
            }
        }
        Ok(mode)
    }

    fn landmark_params(&self, v: &Value, f: &str) -> Result<LandmarkParams, ConfigError> {
        let mut p = LandmarkParams::default();
        let Some(m) =
            mapping_or_null(v).map_err(|()| self.invalid(f, "a mapping of landmark options", v))?
        else {
            return Ok(p);
        };
        for (k, val) in m {
            let key = self.key_str(k, f)?;
            let fk = format!("{f}.{key}");
            match key.as_str() {
                "n_landmarks" => p.n_landmarks = self.positive_int(val, &fk)?,
                "match" => {
                    let name = self.string(val, &fk, "'hybrid', 'extrinsic' or 'identity'")?;
                    p.match_mode = MatchMode::from_name(&name).map_err(|_| {
                        self.invalid(&fk, "'hybrid', 'extrinsic' or 'identity'", val)
                    })?;
                }
                "max_rel_dist" => p.max_rel_dist = self.positive_float(val, &fk)?,
                "max_distortion" => p.max_distortion = self.positive_float(val, &fk)?,
                "min_landmarks" => p.min_landmarks = self.positive_int(val, &fk)?,
                "search_rel_radius" => p.search_rel_radius = self.positive_float(val, &fk)?,
                "weight" => p.weight = self.non_negative(val, &fk)?,
                "descriptor" => {
                    p.descriptor = match val {
                        Value::Null => None,
                        Value::String(s) if s.trim() == "None" => None,
                        Value::String(s) => match Family::from_name(s.trim()) {
                            Some(fam) if fam.is_spectral() => Some(fam.name().to_string()),
                            _ => {
                                return Err(self.invalid(
                                    &fk,
                                    "a spectral family: 'WKS', 'HKS' or 'MKS'",
                                    val,
                                ));
                            }
                        },
                        other => {
                            return Err(self.invalid(
                                &fk,
                                "a spectral family: 'WKS', 'HKS' or 'MKS'",
                                other,
                            ));
                        }
                    }
                }
                _ => return Err(self.unknown(&fk, LANDMARK_KEYS)),
            }
        }
        Ok(p)
    }

    fn refine(&self, v: &Value, f: &str) -> Result<Refine, ConfigError> {
        let expected = "'auto', 'icp', 'none' or a pair (nit, step) of positive integers";
        let r = match v {
            Value::Null => Refine::None,
            Value::String(s) => s
                .parse::<Refine>()
                .map_err(|_| self.invalid(f, expected, v))?,
            Value::Sequence(items) if items.len() == 2 => Refine::ZoomOut {
                nit: self.positive_int(&items[0], &format!("{f}[0]"))?,
                step: self.positive_int(&items[1], &format!("{f}[1]"))?,
            },
            other => return Err(self.invalid(f, expected, other)),
        };
        match r {
            Refine::ZoomOut { nit, step } if nit == 0 || step == 0 => {
                Err(self.invalid(f, expected, v))
            }
            Refine::Icp { .. } => Ok(Refine::Icp {
                max_iter: ICP_MAX_ITERATIONS,
            }),
            r => Ok(r),
        }
    }

    fn number(&self, v: &Value) -> Option<f64> {
        match v {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => s.trim().parse::<f64>().ok(),
            _ => None,
        }
        .filter(|x| x.is_finite())
    }

    fn non_negative(&self, v: &Value, f: &str) -> Result<f64, ConfigError> {
        self.number(v)
            .filter(|x| *x >= 0.0)
            .ok_or_else(|| self.invalid(f, "a number ≥ 0", v))
    }

    fn unit_fraction(&self, v: &Value, f: &str) -> Result<f64, ConfigError> {
        self.number(v)
            .filter(|x| (0.0..1.0).contains(x))
            .ok_or_else(|| self.invalid(f, "a share in [0, 1)", v))
    }

    fn optional_positive(&self, v: &Value, f: &str) -> Result<Option<f64>, ConfigError> {
        match v {
            Value::Null => Ok(None),
            Value::String(s) if s.trim() == "None" => Ok(None),
            _ => Ok(Some(self.positive_float(v, f)?)),
        }
    }
}

fn mapping_or_null(v: &Value) -> Result<Option<&serde_norway::Mapping>, ()> {
    match v {
        Value::Mapping(m) => Ok(Some(m)),
        Value::Null => Ok(None),
        _ => Err(()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn parse(yaml: &str) -> Result<FunctionalMapParams, ConfigError> {
        let cx = Cx {
            source_name: "config.yaml".into(),
        };
        let v: Value = serde_norway::from_str(yaml).unwrap();
        cx.functional_map(&v, "Functional_Map")
    }

    #[test]
    fn the_spec_example_block_parses_with_defaults() {
        let p = parse(
            "matrix_tranformation: True\ndiagonal_analysis: True\nisometric_analysis: True\nk_eigenfunctions: (10,10)\n\
             k_eigenvalues: 100\ndescriptor: 'WKS+HKS'\nlandmarks: 'precomputed'\ncompute_physic_fields: True\n",
        )
        .unwrap();
        assert!(p.compute && p.diagonal_analysis && p.isometric_analysis && p.physical_fields);
        assert_eq!((p.k1, p.k2, p.k_eigenvalues), (10, 10, 100));
        assert_eq!(p.landmarks, LandmarkSpec::Precomputed);
        assert_eq!(
            p.descriptor.shares().unwrap(),
            vec![(Family::Wks, 0.5), (Family::Hks, 0.5)]
        );
        assert_eq!(p.refine, Refine::Auto);
        assert_eq!(p.fit, FitWeights::default());
        assert_eq!(p.landmark_params, LandmarkParams::default());
        assert_eq!(p.symmetry.name(), "none");
    }

    #[test]
    fn fm_params_in_the_block_or_nested_and_every_key() {
        let p = parse(
            "matrix_tranformation: true\nk_eigenfunctions: [20, 30]\ndescriptor: {WKS: 0.6, MKS: 0.4}\nlandmarks: auto\n\
             fm_params:\n  symmetry_mode: 'landmarks+orientation+extrinsic'\n  n_descr: 50\n  subsample_step: 4\n\
             \x20 landmark_params: {n_landmarks: 8, match: extrinsic, max_rel_dist: 0.2, max_distortion: 0.3, min_landmarks: 3,\
              search_rel_radius: 0.05, weight: 0.5, descriptor: HKS}\n\
             \x20 descr_params: {nu: 2.5, min_l: 0.01, max_l: 1.0, k_smooth: 20, xyz_weight: 0.2}\n\
             \x20 fit_params: {w_descr: 1.0, w_lap: 0.01, w_dcomm: 0.5, w_orient: 2}\n  refine: (10, 5)\n  dt: 0.5\n  verbose: True\n\
             \x20 extrinsic_weight: 2.5\n  extrinsic_polish: 0\n",
        )
        .unwrap();
        assert_eq!(p.extrinsic_weight, 2.5);
        assert_eq!(p.extrinsic_polish, 0);
        assert_eq!((p.k1, p.k2), (20, 30));
        assert!(p.symmetry.landmarks && p.symmetry.orientation && p.symmetry.extrinsic);
        assert_eq!((p.n_descr, p.subsample_step, p.k_smooth), (50, 4, 20));
        assert_eq!(p.landmark_params.match_mode, MatchMode::Extrinsic);
        assert_eq!(p.landmark_params.descriptor.as_deref(), Some("HKS"));
        assert_eq!(
            (p.nu, p.min_l, p.max_l, p.xyz_weight),
            (2.5, Some(0.01), Some(1.0), 0.2)
        );
        assert_eq!(
            p.fit,
            FitWeights {
                w_descr: 1.0,
                w_lap: 0.01,
                w_dcomm: 0.5,
                w_orient: 2.0,
                ..FitWeights::default()
            }
        );
        assert_eq!(p.refine, Refine::ZoomOut { nit: 10, step: 5 });
        assert!(p.verbose && p.dt == 0.5);
        let q = parse("symmetry_mode: landmarks\nrefine: icp\nk_eigenfunctions: 15\n").unwrap();
        assert_eq!(q.effective_landmarks(), LandmarkSpec::Auto);
        assert_eq!(
            q.refine,
            Refine::Icp {
                max_iter: ICP_MAX_ITERATIONS
            }
        );
        assert_eq!((q.k1, q.k2), (15, 15));
        assert_eq!(q.extrinsic_weight, EXTRINSIC_DEFAULT_WEIGHT);
        assert!(parse("extrinsic_weight: -1\n").is_err());
        assert_eq!(q.extrinsic_polish, EXTRINSIC_POLISH_ITERATIONS);
        assert!(parse("extrinsic_polish: -1\n").is_err());
        assert!(parse("extrinsic_polish: 2.5\n").is_err());
    }

    #[test]
    fn explicit_landmarks_take_the_spec_shapes() {
        let p = parse("landmarks: [[1, 2], [3, 4]]\n").unwrap();
        assert!(p.landmarks.is_explicit());
        assert_eq!(p.landmarks.resolve(0), Some(vec![(1, 2), (3, 4)]));
        let p = parse("landmarks: [5, 6, 7]\n").unwrap();
        assert_eq!(p.landmarks.resolve(3), Some(vec![(5, 5), (6, 6), (7, 7)]));
    }

    #[test]
    fn errors_name_the_key() {
        for (yaml, field) in [
            (
                "descriptor: '0.7*WKS + 0.3*MSK'\n",
                "Functional_Map.descriptor",
            ),
            ("descriptor: XYZ\n", "Functional_Map.descriptor"),
            (
                "fm_params: {symmetry_mode: 'landmarks+mirror'}\n",
                "Functional_Map.fm_params.symmetry_mode",
            ),
            (
                "fm_params: {fit_params: {w_lap: -1}}\n",
                "Functional_Map.fm_params.fit_params.w_lap",
            ),
            (
                "fm_params: {fit_params: {w_lapp: 1}}\n",
                "Functional_Map.fm_params.fit_params.w_lapp",
            ),
            (
                "fm_params: {landmark_params: {match: fuzzy}}\n",
                "Functional_Map.fm_params.landmark_params.match",
            ),
            (
                "fm_params:\n  refine: (0, 5)\n",
                "Functional_Map.fm_params.refine",
            ),
            ("fm_params: {nope: 1}\n", "Functional_Map.fm_params.nope"),
            (
                "k_eigenfunctions: (10,x)\n",
                "Functional_Map.k_eigenfunctions",
            ),
            (
                "k_eigenfunctions: 30\nk_eigenvalues: 20\n",
                "Functional_Map.k_eigenvalues",
            ),
            ("landmarks: [[1, x]]\n", "Functional_Map.landmarks[0][1]"),
            ("landmarks: 'manual'\n", "Functional_Map.landmarks"),
            ("dt: 0\n", "Functional_Map.dt"),
            (
                "n_descr: 10\nfm_params: {n_descr: 20}\n",
                "Functional_Map.fm_params.n_descr",
            ),
        ] {
            let e = parse(yaml).unwrap_err();
            assert_eq!(e.field(), Some(field), "{yaml}: {e}");
        }
        let e = parse("descriptor: '0.7*WKS + 0.3*MSK'\n").unwrap_err();
        assert!(e.to_string().contains("MSK"), "{e}");
    }
}
