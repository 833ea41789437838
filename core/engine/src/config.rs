//! The run configuration: the spec's YAML (`run_pynamic --config`).
//!
//! Two forms, as in the spec's `examples/config.yaml` and `config_batch.yaml`:
//! - plain: `Data` plus one block per analysis (`Basic_Geometry`,
//!   `Functional_Map`, `Reeb_Graph`, `Graph_similarity`), applied to every scene;
//! - batch (`--batch`): `Data` plus one mapping per scene name holding those
//!   blocks.
//!
//! `Data.path_str` is the folder of scene folders. A relative `path_str`
//! resolves against the folder of the config file (or the `base_dir` given
//! with YAML text). Results go to `Results/` beside the `path_str` folder,
//! as in the spec, unless an output root is set.
//!
//! Every error names the key (`Basic_Geometry.metrics`) and what was expected.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use dynmesh_mesh::Metric;
use serde_norway::Value;

use crate::fmap_config::FunctionalMapParams;
use crate::reeb_config::{GraphSimilarityParams, ReebParams};

/// What the config asks for, once parsed and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    source_name: String,
    data_root: PathBuf,
    out_root: PathBuf,
    batch: bool,
    /// Parameters applied to every scene (plain form).
    global: SceneParams,
    /// Parameters per scene name (batch form).
    per_scene: BTreeMap<String, SceneParams>,
    yaml: String,
}

/// The analyses requested for one scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SceneParams {
    /// The spec's `Basic_Geometry` block; `None` when absent.
    pub basic_geometry: Option<BasicGeometryParams>,
    /// The spec's `Functional_Map` block; `None` when absent.
    pub functional_map: Option<FunctionalMapParams>,
    /// The spec's `Reeb_Graph` block; `None` when absent.
    pub reeb: Option<ReebParams>,
    /// The spec's `Graph_similarity` block; `None` when absent.
    pub graph_similarity: Option<GraphSimilarityParams>,
}

/// The spec's `Basic_Geometry` block ("Global Geometry Parameters").
#[derive(Debug, Clone, PartialEq)]
pub struct BasicGeometryParams {
    /// `compute_basicGeo` (default false).
    pub compute: bool,
    /// `plot_basicGeo` (default false): write `mesh_evolution_summary.png`.
    pub plot: bool,
    /// `metrics`: `'all'` or a list of metric names. The table's columns
    /// always follow the spec's order, whatever the order of this list.
    pub metrics: Vec<Metric>,
}

impl Default for BasicGeometryParams {
    fn default() -> Self {
        Self { compute: false, plot: false, metrics: Metric::ALL.to_vec() }
    }
}

/// A config that cannot be used. `Display` names the source, the key and the
/// expected type or value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file cannot be read.
    #[error("{source_name}: cannot read the config: {reason}")]
    Io { source_name: String, reason: String },
    /// The text is not YAML.
    #[error("{source_name}:{line}:{column}: not valid YAML: {reason}")]
    Syntax { source_name: String, line: usize, column: usize, reason: String },
    /// A key holds a value of the wrong type or an unknown value.
    #[error("{source_name}: {field}: expected {expected}, found {found}")]
    Invalid { source_name: String, field: String, expected: String, found: String },
    /// A required key is missing.
    #[error("{source_name}: {field}: required key is missing ({hint})")]
    Missing { source_name: String, field: String, hint: String },
    /// A key that dynmesh does not know (often a typo).
    #[error("{source_name}: {field}: unknown key; expected one of: {expected}")]
    UnknownKey { source_name: String, field: String, expected: String },
    /// A path in the config does not exist or is not a folder.
    #[error("{source_name}: {field}: {path}: {reason}")]
    Path { source_name: String, field: String, path: String, reason: String },
}

impl ConfigError {
    /// The key path the error is about (`Basic_Geometry.metrics`), if any.
    pub fn field(&self) -> Option<&str> {
        match self {
            ConfigError::Io { .. } | ConfigError::Syntax { .. } => None,
            ConfigError::Invalid { field, .. }
            | ConfigError::Missing { field, .. }
            | ConfigError::UnknownKey { field, .. }
            | ConfigError::Path { field, .. } => Some(field),
        }
    }
}

/// Reads a config or experiment file: its text, the folder its relative
/// paths resolve against, and the name errors give it.
pub(crate) fn read_config_file(path: &Path) -> Result<(String, PathBuf, String), ConfigError> {
    let source_name = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ConfigError::Io { source_name: source_name.clone(), reason: e.to_string() })?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((text, base, source_name))
}

/// The analysis blocks of the spec.
const SECTIONS: &[&str] = &["Basic_Geometry", "Functional_Map", "Reeb_Graph", "Graph_similarity"];
const BASIC_GEOMETRY_KEYS: &[&str] = &["compute_basicGeo", "plot_basicGeo", "metrics"];

impl RunConfig {
    /// Reads a config file. Relative paths in it resolve against its folder.
    pub fn from_file(path: &Path, batch: bool) -> Result<RunConfig, ConfigError> {
        let (text, base, source_name) = read_config_file(path)?;
        Self::from_yaml_str(&text, &base, batch, &source_name)
    }

    /// Parses YAML text; relative paths resolve against `base_dir`.
    /// `source_name` is how errors refer to the text (a file name).
    pub fn from_yaml_str(
        yaml: &str,
        base_dir: &Path,
        batch: bool,
        source_name: &str,
    ) -> Result<RunConfig, ConfigError> {
        let cx = Cx { source_name: source_name.to_string() };
        let root: Value = serde_norway::from_str(yaml).map_err(|e| {
            let (line, column) = e.location().map(|l| (l.line(), l.column())).unwrap_or((0, 0));
            ConfigError::Syntax { source_name: cx.source_name.clone(), line, column, reason: e.to_string() }
        })?;
        let top = match &root {
            Value::Mapping(m) => m,
            Value::Null => return Err(cx.missing("Data", "the config is empty; it needs at least Data.path_str")),
            other => return Err(cx.invalid("(top level)", "a mapping of sections", other)),
        };

        let mut data = None;
        let mut global = SceneParams::default();
        let mut per_scene = BTreeMap::new();
        let mut sections = Vec::new();
        for (k, v) in top {
            let key = cx.key_str(k, "(top level)")?;
            if key == "Data" {
                data = Some(v);
            } else if batch {
                if SECTIONS.contains(&key.as_str()) {
                    return Err(cx.invalid(
                        &key,
                        "a scene name (with --batch every top-level key other than Data is a scene)",
                        &Value::String(key.clone()),
                    ));
                }
                let scene_map = match v {
                    Value::Mapping(m) => m,
                    other => return Err(cx.invalid(&key, "a mapping of sections for this scene", other)),
                };
                per_scene.insert(key.clone(), cx.scene_params(scene_map, &format!("{key}."))?);
            } else if SECTIONS.contains(&key.as_str()) {
                sections.push((key, v));
            } else {
                return Err(ConfigError::UnknownKey {
                    source_name: cx.source_name.clone(),
                    field: key,
                    expected: format!("Data, {} (use --batch for one block per scene)", SECTIONS.join(", ")),
                });
            }
        }
        if !batch {
            let mut m = serde_norway::Mapping::new();
            for (k, v) in sections {
                m.insert(Value::String(k), v.clone());
            }
            global = cx.scene_params(&m, "")?;
        }

        let data = data.ok_or_else(|| cx.missing("Data", "the root folder of the scenes, e.g. Data: {path_str: './Mesh_models'}"))?;
        let data = match data {
            Value::Mapping(m) => m,
            other => return Err(cx.invalid("Data", "a mapping with path_str", other)),
        };
        let mut path_str = None;
        for (k, v) in data {
            let key = cx.key_str(k, "Data")?;
            match key.as_str() {
                "path_str" => path_str = Some(v),
                _ => {
                    return Err(ConfigError::UnknownKey {
                        source_name: cx.source_name.clone(),
                        field: format!("Data.{key}"),
                        expected: "path_str".into(),
                    });
                }
            }
        }
        let path_str = match path_str {
            Some(Value::String(s)) if !s.trim().is_empty() => s.trim().to_string(),
            Some(other) => return Err(cx.invalid("Data.path_str", "a folder path (str)", other)),
            None => return Err(cx.missing("Data.path_str", "the root folder that contains the scene folders")),
        };
        let joined = base_dir.join(&path_str);
        let data_root = std::fs::canonicalize(&joined).map_err(|e| ConfigError::Path {
            source_name: cx.source_name.clone(),
            field: "Data.path_str".into(),
            path: joined.display().to_string(),
            reason: format!("cannot open the folder ({e})"),
        })?;
        if !data_root.is_dir() {
            return Err(ConfigError::Path {
                source_name: cx.source_name.clone(),
                field: "Data.path_str".into(),
                path: data_root.display().to_string(),
                reason: "is not a folder".into(),
            });
        }
        let out_root = default_out_root(&data_root);
        let config = RunConfig {
            source_name: cx.source_name,
            data_root,
            out_root,
            batch,
            global,
            per_scene,
            yaml: yaml.to_string(),
        };
        config.check_vertex_indices()?;
        Ok(config)
    }

    /// Absolute `Data.path_str`: the folder of scene folders.
    pub fn data_root(&self) -> &Path {
        &self.data_root
    }

    /// Absolute output root; default `<parent of data_root>/Results`.
    pub fn out_root(&self) -> &Path {
        &self.out_root
    }

    /// Overrides the output root (made absolute against the current directory).
    pub fn set_out_root(&mut self, out: PathBuf) {
        self.out_root = if out.is_absolute() {
            out
        } else {
            std::env::current_dir().map(|d| d.join(&out)).unwrap_or(out)
        };
    }

    /// Whether this is the per-scene (`--batch`) form.
    pub fn is_batch(&self) -> bool {
        self.batch
    }

    /// How errors refer to the config (its file name).
    pub fn source_name(&self) -> &str {
        &self.source_name
    }

    /// The config as it was given (YAML text).
    pub fn to_yaml(&self) -> String {
        self.yaml.clone()
    }

    /// Scene names the batch form configures (empty in the plain form).
    pub fn configured_scenes(&self) -> Vec<String> {
        self.per_scene.keys().cloned().collect()
    }

    /// The parameters for a scene: the global block in the plain form, the
    /// scene's block in the batch form (`None` when the batch config does not
    /// name the scene).
    pub fn params_for(&self, scene: &str) -> Option<&SceneParams> {
        if self.batch { self.per_scene.get(scene) } else { Some(&self.global) }
    }
}

/// The spec's default: `Results/` beside the folder of scenes.
fn default_out_root(data_root: &Path) -> PathBuf {
    match data_root.parent() {
        Some(p) => p.join("Results"),
        None => data_root.join("Results"),
    }
}

/// Error-building context.
pub(crate) struct Cx {
    pub(crate) source_name: String,
}

impl Cx {
    pub(crate) fn invalid(&self, field: &str, expected: &str, found: &Value) -> ConfigError {
        ConfigError::Invalid {
            source_name: self.source_name.clone(),
            field: field.to_string(),
            expected: expected.to_string(),
            found: describe(found),
        }
    }

    fn missing(&self, field: &str, hint: &str) -> ConfigError {
        ConfigError::Missing { source_name: self.source_name.clone(), field: field.into(), hint: hint.into() }
    }

    pub(crate) fn key_str(&self, k: &Value, parent: &str) -> Result<String, ConfigError> {
        match k {
            Value::String(s) => Ok(s.clone()),
            Value::Number(n) => Ok(n.to_string()),
            Value::Bool(b) => Ok(b.to_string()),
            other => Err(self.invalid(parent, "string keys", other)),
        }
    }

    /// Parses the analysis sections of one scene; `prefix` is `""` or `"scene1."`.
    fn scene_params(&self, m: &serde_norway::Mapping, prefix: &str) -> Result<SceneParams, ConfigError> {
        let mut params = SceneParams::default();
        for (k, v) in m {
            let key = self.key_str(k, prefix.trim_end_matches('.'))?;
            let field = format!("{prefix}{key}");
            match key.as_str() {
                "Basic_Geometry" => params.basic_geometry = Some(self.basic_geometry(v, &field)?),
                "Functional_Map" => params.functional_map = Some(self.functional_map(v, &field)?),
                "Reeb_Graph" => params.reeb = Some(self.reeb(v, &field)?),
                "Graph_similarity" => params.graph_similarity = Some(self.graph_similarity(v, &field)?),
                _ => {
                    return Err(ConfigError::UnknownKey {
                        source_name: self.source_name.clone(),
                        field,
                        expected: SECTIONS.join(", "),
                    });
                }
            }
        }
        Ok(params)
    }

    fn basic_geometry(&self, v: &Value, field: &str) -> Result<BasicGeometryParams, ConfigError> {
        let mut p = BasicGeometryParams::default();
        let m = match v {
            Value::Mapping(m) => m,
            Value::Null => return Ok(p),
            other => return Err(self.invalid(field, "a mapping with compute_basicGeo, plot_basicGeo, metrics", other)),
        };
        for (k, val) in m {
            let key = self.key_str(k, field)?;
            let f = format!("{field}.{key}");
            match key.as_str() {
                "compute_basicGeo" => p.compute = as_bool(val).ok_or_else(|| self.invalid(&f, "a bool (True/False)", val))?,
                "plot_basicGeo" => p.plot = as_bool(val).ok_or_else(|| self.invalid(&f, "a bool (True/False)", val))?,
                "metrics" => p.metrics = self.metrics(val, &f)?,
                _ => {
                    return Err(ConfigError::UnknownKey {
                        source_name: self.source_name.clone(),
                        field: f,
                        expected: BASIC_GEOMETRY_KEYS.join(", "),
                    });
                }
            }
        }
        Ok(p)
    }

    fn metrics(&self, v: &Value, field: &str) -> Result<Vec<Metric>, ConfigError> {
        let expected_names = || {
            let names: Vec<&str> = Metric::ALL.iter().map(|m| m.name()).collect();
            format!("'all' or a list of metric names ({})", names.join(", "))
        };
        let one = |name: &str, f: &str| -> Result<Vec<Metric>, ConfigError> {
            let name = name.trim();
            if name.eq_ignore_ascii_case("all") {
                return Ok(Metric::ALL.to_vec());
            }
            Metric::from_name(name).map(|m| vec![m]).ok_or_else(|| ConfigError::Invalid {
                source_name: self.source_name.clone(),
                field: f.to_string(),
                expected: expected_names(),
                found: format!("unknown metric '{name}'"),
            })
        };
        match v {
            Value::String(s) => one(s, field),
            Value::Sequence(items) => {
                if items.is_empty() {
                    return Err(self.invalid(field, &expected_names(), v));
                }
                let mut out: Vec<Metric> = Vec::new();
                for (i, item) in items.iter().enumerate() {
                    let f = format!("{field}[{i}]");
                    let name = match item {
                        Value::String(s) => s,
                        other => return Err(self.invalid(&f, "a metric name (str)", other)),
                    };
                    for m in one(name, &f)? {
                        if !out.contains(&m) {
                            out.push(m);
                        }
                    }
                }
                Ok(out)
            }
            other => Err(self.invalid(field, &expected_names(), other)),
        }
    }
}

/// YAML booleans, including the spec's `True`/`False` written as strings.
pub(crate) fn as_bool(v: &Value) -> Option<bool> {
    match v {
        Value::Bool(b) => Some(*b),
        Value::String(s) => match s.trim() {
            "True" | "true" | "TRUE" | "yes" | "Yes" => Some(true),
            "False" | "false" | "FALSE" | "no" | "No" => Some(false),
            _ => None,
        },
        _ => None,
    }
}

/// A short description of a YAML value for error messages.
pub(crate) fn describe(v: &Value) -> String {
    match v {
        Value::Null => "nothing (null)".into(),
        Value::Bool(b) => format!("the bool {b}"),
        Value::Number(n) => format!("the number {n}"),
        Value::String(s) => format!("the string '{s}'"),
        Value::Sequence(s) => format!("a list of {} items", s.len()),
        Value::Mapping(m) => format!("a mapping with {} keys", m.len()),
        Value::Tagged(t) => format!("a tagged value {}", t.tag),
    }
}

impl fmt::Display for BasicGeometryParams {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<&str> = self.metrics.iter().map(|m| m.name()).collect();
        write!(f, "compute={}, plot={}, metrics=[{}]", self.compute, self.plot, names.join(", "))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn tree() -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("Mesh_models/scene1")).unwrap();
        d
    }

    fn parse(yaml: &str, batch: bool) -> Result<RunConfig, ConfigError> {
        let d = tree();
        let r = RunConfig::from_yaml_str(yaml, d.path(), batch, "config.yaml");
        drop(d);
        r
    }

    #[test]
    fn plain_config_with_defaults_and_results_beside_data() {
        let d = tree();
        let c = RunConfig::from_yaml_str(
            "Data:\n  path_str: './Mesh_models'\nBasic_Geometry:\n  compute_basicGeo: True\n  plot_basicGeo: True\n  metrics: 'all'\n",
            d.path(),
            false,
            "config.yaml",
        )
        .unwrap();
        let root = std::fs::canonicalize(d.path()).unwrap();
        assert_eq!(c.data_root(), root.join("Mesh_models"));
        assert_eq!(c.out_root(), root.join("Results"));
        let bg = c.params_for("anything").unwrap().basic_geometry.as_ref().unwrap();
        assert!(bg.compute && bg.plot);
        assert_eq!(bg.metrics, Metric::ALL.to_vec());
    }

    #[test]
    fn metrics_list_keeps_order_and_rejects_unknown_names() {
        let c = parse("Data: {path_str: Mesh_models}\nBasic_Geometry: {compute_basicGeo: true, metrics: [area, volume, area]}\n", false)
            .unwrap();
        let bg = c.params_for("s").unwrap().basic_geometry.clone().unwrap();
        assert_eq!(bg.metrics, vec![Metric::Area, Metric::Volume]);
        assert!(!bg.plot);
        let e = parse("Data: {path_str: Mesh_models}\nBasic_Geometry: {compute_basicGeo: true, metrics: [area, volum]}\n", false)
            .unwrap_err();
        assert_eq!(e.field(), Some("Basic_Geometry.metrics[1]"));
        assert!(e.to_string().contains("unknown metric 'volum'"), "{e}");
    }

    #[test]
    fn type_errors_name_the_key_and_the_type() {
        let e = parse("Data: {path_str: Mesh_models}\nBasic_Geometry: {compute_basicGeo: 3}\n", false).unwrap_err();
        assert_eq!(e.field(), Some("Basic_Geometry.compute_basicGeo"));
        assert!(e.to_string().contains("expected a bool"), "{e}");
        let e = parse("Data: {path_str: Mesh_models}\nBasic_Geometry: {metrics: 3}\n", false).unwrap_err();
        assert!(e.to_string().contains("config.yaml: Basic_Geometry.metrics: expected 'all' or a list"), "{e}");
        let e = parse("Data: {path_str: 5}\n", false).unwrap_err();
        assert_eq!(e.field(), Some("Data.path_str"));
        let e = parse("Basic_Geometry: {compute_basicGeo: true}\n", false).unwrap_err();
        assert_eq!(e.field(), Some("Data"));
        let e = parse("Data: {path_str: Mesh_models}\nBasic_Geometry: {compute_basicgeo: true}\n", false).unwrap_err();
        assert!(matches!(e, ConfigError::UnknownKey { .. }), "{e}");
        let e = parse("Data: {path_str: does_not_exist}\n", false).unwrap_err();
        assert!(matches!(e, ConfigError::Path { .. }), "{e}");
        let e = parse("Data: [1, 2\n", false).unwrap_err();
        assert!(matches!(e, ConfigError::Syntax { .. }), "{e}");
        assert!(e.to_string().starts_with("config.yaml:"), "{e}");
    }

    #[test]
    fn spec_example_configs_parse_whole() {
        // The spec's own example files, read as they are.
        let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/spec/examples");
        for (file, batch) in [("config.yaml", false), ("config_batch.yaml", true)] {
            let Ok(text) = std::fs::read_to_string(spec.join(file)) else { continue };
            let c = parse(&text, batch).unwrap_or_else(|e| panic!("{file}: {e}"));
            if !batch {
                let fm = c.params_for("scene1").unwrap().functional_map.as_ref().unwrap();
                assert!(fm.compute && fm.physical_fields);
                assert_eq!((fm.k1, fm.k2), (10, 10));
            }
        }
    }

    #[test]
    fn batch_form_has_one_block_per_scene() {
        let c = parse(
            "Data:\n  path_str: './Mesh_models'\nscene1:\n  Basic_Geometry:\n    compute_basicGeo: True\n    metrics: [area]\nscene2:\n  Basic_Geometry:\n    compute_basicGeo: False\n",
            true,
        )
        .unwrap();
        assert_eq!(c.configured_scenes(), vec!["scene1".to_string(), "scene2".to_string()]);
        assert_eq!(c.params_for("scene1").unwrap().basic_geometry.as_ref().unwrap().metrics, vec![Metric::Area]);
        assert!(!c.params_for("scene2").unwrap().basic_geometry.as_ref().unwrap().compute);
        assert!(c.params_for("scene3").is_none());
        let e = parse("Data: {path_str: Mesh_models}\nscene1:\n  Basic_Geometry: {metrics: [nope]}\n", true).unwrap_err();
        assert_eq!(e.field(), Some("scene1.Basic_Geometry.metrics[0]"));
        // A plain config given with --batch is a clear error.
        let e = parse("Data: {path_str: Mesh_models}\nBasic_Geometry: {compute_basicGeo: true}\n", true).unwrap_err();
        assert_eq!(e.field(), Some("Basic_Geometry"));
    }
}
