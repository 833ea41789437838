//! The experiment file of `dynmesh lab run` (one virtual-lab experiment).
//!
//! ```yaml
//! exp_name: polar_contraction        # folder of the experiment
//! mesh: cell.obj                     # a path (relative to this file), or
//! # mesh: {icosphere: {subdivisions: 4}}
//! # mesh: {ellipsoid: {subdivisions: 4, axes: [1.3, 1.0, 0.8]}}
//! prepare: true                      # or {target_vertices: 2562, remesh: auto, ...}
//! params: cell_contraction           # a preset, or {preset: cell_contraction, zeta: 2.0}
//! config: {cfl: 0.2, refine_ratio: 1.6}
//! c0: {gaussian_cap: {center: [0, 0, 1], width: 0.4, amplitude: 1.0, background: 0.1}}
//! c_eq: null                         # default: the initial field
//! total_time: 1.0
//! dt_max: 0.01                       # null: the automatic estimate
//! save_every: 10
//! save_frames: true
//! save_formats: [obj]                # obj, ply, stl (fields in .npz side-cars), vtp
//! output_root: Results/Virtual_lab   # relative to the working directory
//! ```
//!
//! Initial fields: a number (uniform), `{uniform: v}`, `{gaussian_cap:
//! {center, width, amplitude, background}}`, `{equatorial_ring: {axis,
//! width, amplitude, background, offset}}`, `{noisy: {mean, std, seed}}`,
//! `{expression: "0.5 + 0.5*z"}` (in `x`, `y`, `z`, `r` of the prepared mesh).

use std::path::{Path, PathBuf};

use dynmesh_lab::FieldSpec;
use dynmesh_remesh::{PrepareOptions, RemeshMethod};
use serde_json::{Map, Value as Json};
use serde_norway::Value;

use crate::config::ConfigError;

/// Where the mesh comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshSource {
    /// A mesh file (absolute, or resolved against the experiment file).
    File(PathBuf),
    /// An icosphere of radius 1 with this many subdivisions (10·4ˢ + 2 vertices).
    Icosphere { subdivisions: u32 },
    /// An icosphere scaled along x, y, z.
    Ellipsoid { subdivisions: u32, axes: [f64; 3] },
}

/// One experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct ExperimentConfig {
    /// The file it was read from (for messages).
    pub source_name: String,
    /// Folder name of the experiment.
    pub exp_name: String,
    /// The input surface.
    pub mesh: MeshSource,
    /// `prepare_mesh` options, `None` to use the mesh as given.
    pub prepare: Option<PrepareOptions>,
    /// Preset name, if any.
    pub preset: Option<String>,
    /// Constitutive overrides (spec names).
    pub params: Map<String, Json>,
    /// Numerical settings (spec names).
    pub config: Map<String, Json>,
    /// Initial regulator field (`None` = 0, a passive surface).
    pub c0: Option<FieldSpec>,
    /// Target pattern (`None` = the initial field).
    pub c_eq: Option<FieldSpec>,
    /// Simulated duration.
    pub total_time: f64,
    /// Maximum time step (`None` = automatic).
    pub dt_max: Option<f64>,
    /// Steps between saved frames.
    pub save_every: usize,
    /// Write the frames.
    pub save_frames: bool,
    /// Frame formats.
    pub save_formats: Vec<String>,
    /// Root of the run folders (`Results/Virtual_lab`).
    pub output_root: PathBuf,
}

const KEYS: [&str; 14] = [
    "exp_name",
    "mesh",
    "prepare",
    "params",
    "config",
    "c0",
    "c_eq",
    "total_time",
    "dt_max",
    "save_every",
    "save_frames",
    "save_formats",
    "output_root",
    "description",
];

struct Cx<'a> {
    source: &'a str,
}

impl Cx<'_> {
    fn invalid(&self, field: &str, expected: &str, found: &Value) -> ConfigError {
        ConfigError::Invalid {
            source_name: self.source.to_string(),
            field: field.to_string(),
            expected: expected.to_string(),
            found: show(found),
        }
    }
    fn num(&self, field: &str, v: &Value) -> Result<f64, ConfigError> {
        match v {
            Value::Number(n) => n.as_f64().ok_or_else(|| self.invalid(field, "a number", v)),
            _ => Err(self.invalid(field, "a number", v)),
        }
    }
    fn vec3(&self, field: &str, v: &Value) -> Result<[f64; 3], ConfigError> {
        match v {
            Value::Sequence(s) if s.len() == 3 => {
                let mut out = [0.0; 3];
                for (k, x) in s.iter().enumerate() {
                    out[k] = self.num(&format!("{field}[{k}]"), x)?;
                }
                Ok(out)
            }
            _ => Err(self.invalid(field, "a list of three numbers", v)),
        }
    }
    fn uint(&self, field: &str, v: &Value) -> Result<u64, ConfigError> {
        v.as_u64().ok_or_else(|| self.invalid(field, "a non-negative integer", v))
    }
}

fn show(v: &Value) -> String {
    match serde_norway::to_string(v) {
        Ok(s) => s.trim().to_string(),
        Err(_) => format!("{v:?}"),
    }
}

/// YAML → JSON, keeping non-finite floats as the strings `inf`/`-inf`/`nan`
/// (which the lab's parameter parser reads).
pub fn yaml_to_json(v: &Value) -> Json {
    match v {
        Value::Null => Json::Null,
        Value::Bool(b) => Json::Bool(*b),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                Json::from(i)
            } else if let Some(u) = n.as_u64() {
                Json::from(u)
            } else {
                let f = n.as_f64().unwrap_or(f64::NAN);
                if f.is_finite() {
                    Json::from(f)
                } else if f.is_nan() {
                    Json::from("nan")
                } else if f > 0.0 {
                    Json::from("inf")
                } else {
                    Json::from("-inf")
                }
            }
        }
        Value::String(s) => Json::from(s.clone()),
        Value::Sequence(s) => Json::Array(s.iter().map(yaml_to_json).collect()),
        Value::Mapping(m) => Json::Object(
            m.iter()
                .map(|(k, v)| (k.as_str().map(str::to_string).unwrap_or_else(|| show(k)), yaml_to_json(v)))
                .collect(),
        ),
        Value::Tagged(t) => yaml_to_json(&t.value),
    }
}

impl ExperimentConfig {
    /// Reads an experiment file; relative mesh paths resolve against its folder.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let (text, base, source_name) = crate::config::read_config_file(path)?;
        Self::from_yaml_str(&text, &base, &source_name)
    }

    /// Parses YAML text.
    pub fn from_yaml_str(yaml: &str, base_dir: &Path, source_name: &str) -> Result<Self, ConfigError> {
        let cx = Cx { source: source_name };
        let root: Value = serde_norway::from_str(yaml).map_err(|e| {
            let (line, column) = e.location().map(|l| (l.line(), l.column())).unwrap_or((0, 0));
            ConfigError::Syntax { source_name: source_name.to_string(), line, column, reason: e.to_string() }
        })?;
        let Value::Mapping(top) = &root else {
            return Err(cx.invalid("(top level)", "a mapping of experiment keys", &root));
        };
        for k in top.keys() {
            let name = k.as_str().unwrap_or("");
            if !KEYS.contains(&name) {
                return Err(ConfigError::UnknownKey {
                    source_name: source_name.to_string(),
                    field: show(k),
                    expected: KEYS.join(", "),
                });
            }
        }
        let get = |k: &str| top.get(k).filter(|v| !v.is_null());
        let exp_name = match get("exp_name") {
            Some(Value::String(s)) if valid_name(s) => s.clone(),
            Some(v) => return Err(cx.invalid("exp_name", "a folder name (letters, digits, '-', '_', '.')", v)),
            None => "experiment".to_string(),
        };
        let mesh = match get("mesh") {
            None => {
                return Err(ConfigError::Missing {
                    source_name: source_name.to_string(),
                    field: "mesh".into(),
                    hint: "a mesh file, {icosphere: {subdivisions: 4}} or {ellipsoid: {...}}".into(),
                });
            }
            Some(Value::String(p)) => {
                let p = PathBuf::from(p);
                MeshSource::File(if p.is_absolute() { p } else { base_dir.join(p) })
            }
            Some(Value::Mapping(m)) if m.len() == 1 => {
                let (k, v) = m.iter().next().ok_or_else(|| cx.invalid("mesh", "one generator", &Value::Null))?;
                let sub = |v: &Value| -> Result<u32, ConfigError> {
                    let s = v.get("subdivisions").map(|x| cx.uint("mesh.subdivisions", x)).transpose()?.unwrap_or(4);
                    if s > 7 {
                        return Err(cx.invalid("mesh.subdivisions", "at most 7 (163,842 vertices)", &Value::from(s)));
                    }
                    Ok(s as u32)
                };
                match k.as_str() {
                    Some("icosphere") => MeshSource::Icosphere { subdivisions: sub(v)? },
                    Some("ellipsoid") => {
                        let axes = match v.get("axes") {
                            Some(a) => cx.vec3("mesh.ellipsoid.axes", a)?,
                            None => [1.0; 3],
                        };
                        if axes.iter().any(|a| !(a.is_finite() && *a > 0.0)) {
                            return Err(cx.invalid("mesh.ellipsoid.axes", "three positive numbers", &v["axes"]));
                        }
                        MeshSource::Ellipsoid { subdivisions: sub(v)?, axes }
                    }
                    _ => return Err(cx.invalid("mesh", "'icosphere' or 'ellipsoid'", &Value::from(show(k)))),
                }
            }
            Some(v) => return Err(cx.invalid("mesh", "a path or {icosphere: ...} / {ellipsoid: ...}", v)),
        };
        let prepare = match get("prepare") {
            None | Some(Value::Bool(false)) => None,
            Some(Value::Bool(true)) => Some(PrepareOptions::default()),
            Some(Value::Mapping(m)) => {
                let mut o = PrepareOptions::default();
                for (k, v) in m {
                    let key = k.as_str().unwrap_or("");
                    let field = format!("prepare.{key}");
                    match key {
                        "target_vertices" => {
                            o.target_vertices = if v.is_null() { None } else { Some(cx.uint(&field, v)? as usize) }
                        }
                        "normalize_size" => {
                            o.normalize_size = v.as_bool().ok_or_else(|| cx.invalid(&field, "true or false", v))?
                        }
                        "remesh" => {
                            let s = v.as_str().ok_or_else(|| cx.invalid(&field, "auto, acvd, implicit or none", v))?;
                            o.remesh = s.parse::<RemeshMethod>().map_err(|_| cx.invalid(&field, "auto, acvd, implicit or none", v))?;
                        }
                        "relax_iterations" => o.relax_iterations = cx.uint(&field, v)? as usize,
                        "min_quality" => o.min_quality = cx.num(&field, v)?,
                        _ => {
                            return Err(ConfigError::UnknownKey {
                                source_name: source_name.to_string(),
                                field,
                                expected: "target_vertices, normalize_size, remesh, relax_iterations, min_quality".into(),
                            });
                        }
                    }
                }
                Some(o)
            }
            Some(v) => return Err(cx.invalid("prepare", "true, false or a mapping of prepare_mesh options", v)),
        };
        let (preset, params) = match get("params") {
            None => (None, Map::new()),
            Some(Value::String(s)) => (Some(s.clone()), Map::new()),
            Some(v @ Value::Mapping(_)) => {
                let mut m = match yaml_to_json(v) {
                    Json::Object(m) => m,
                    _ => Map::new(),
                };
                let preset = match m.remove("preset") {
                    None | Some(Json::Null) => None,
                    Some(Json::String(s)) => Some(s),
                    Some(other) => {
                        return Err(ConfigError::Invalid {
                            source_name: source_name.to_string(),
                            field: "params.preset".into(),
                            expected: "a preset name".into(),
                            found: other.to_string(),
                        });
                    }
                };
                (preset, m)
            }
            Some(v) => return Err(cx.invalid("params", "a preset name or a mapping of parameters", v)),
        };
        let config = match get("config") {
            None => Map::new(),
            Some(v @ Value::Mapping(_)) => match yaml_to_json(v) {
                Json::Object(m) => m,
                _ => Map::new(),
            },
            Some(v) => return Err(cx.invalid("config", "a mapping of simulation settings", v)),
        };
        let c0 = get("c0").map(|v| field_spec(&cx, "c0", v)).transpose()?;
        let c_eq = get("c_eq").map(|v| field_spec(&cx, "c_eq", v)).transpose()?;
        let total_time = match get("total_time") {
            Some(v) => cx.num("total_time", v)?,
            None => 1.0,
        };
        if !(total_time.is_finite() && total_time > 0.0) {
            return Err(cx.invalid("total_time", "a positive number", &Value::from(total_time)));
        }
        let dt_max = get("dt_max").map(|v| cx.num("dt_max", v)).transpose()?;
        if let Some(d) = dt_max.filter(|d| !(d.is_finite() && *d > 0.0)) {
            return Err(cx.invalid("dt_max", "a positive number or null", &Value::from(d)));
        }
        let save_every = match get("save_every") {
            Some(v) => cx.uint("save_every", v)? as usize,
            None => 1,
        };
        if save_every == 0 {
            return Err(cx.invalid("save_every", "an integer ≥ 1", &Value::from(0)));
        }
        let save_frames = match get("save_frames") {
            Some(v) => v.as_bool().ok_or_else(|| cx.invalid("save_frames", "true or false", v))?,
            None => true,
        };
        let save_formats = match get("save_formats") {
            None => vec!["obj".to_string()],
            Some(Value::String(s)) => vec![s.clone()],
            Some(Value::Sequence(s)) => s
                .iter()
                .map(|x| x.as_str().map(str::to_string).ok_or_else(|| cx.invalid("save_formats", "format names", x)))
                .collect::<Result<_, _>>()?,
            Some(v) => return Err(cx.invalid("save_formats", "a list of obj, ply, stl, vtp", v)),
        };
        if let Err(e) = dynmesh_trajectory::FrameFormat::parse_list(save_formats.iter()) {
            return Err(ConfigError::Invalid {
                source_name: source_name.to_string(),
                field: "save_formats".into(),
                expected: "obj, ply, stl or vtp".into(),
                found: e.to_string(),
            });
        }
        let output_root = match get("output_root") {
            Some(Value::String(s)) => PathBuf::from(s),
            Some(v) => return Err(cx.invalid("output_root", "a folder path", v)),
            None => PathBuf::from("Results/Virtual_lab"),
        };
        Ok(Self {
            source_name: source_name.to_string(),
            exp_name,
            mesh,
            prepare,
            preset,
            params,
            config,
            c0,
            c_eq,
            total_time,
            dt_max,
            save_every,
            save_frames,
            save_formats,
            output_root,
        })
    }
}

fn valid_name(s: &str) -> bool {
    !s.is_empty() && s != "." && s != ".." && s.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
}

fn field_spec(cx: &Cx<'_>, field: &str, v: &Value) -> Result<FieldSpec, ConfigError> {
    if let Value::Number(_) = v {
        return Ok(FieldSpec::Uniform { value: cx.num(field, v)? });
    }
    let expected = "a number, {uniform}, {gaussian_cap}, {equatorial_ring}, {noisy} or {expression}";
    let Value::Mapping(m) = v else { return Err(cx.invalid(field, expected, v)) };
    if m.len() != 1 {
        return Err(cx.invalid(field, expected, v));
    }
    let Some((k, body)) = m.iter().next() else { return Err(cx.invalid(field, expected, v)) };
    let name = k.as_str().unwrap_or("");
    let f = |key: &str, default: f64| -> Result<f64, ConfigError> {
        match body.get(key) {
            Some(x) => cx.num(&format!("{field}.{name}.{key}"), x),
            None => Ok(default),
        }
    };
    let vec = |key: &str, default: [f64; 3]| -> Result<[f64; 3], ConfigError> {
        match body.get(key) {
            Some(x) => cx.vec3(&format!("{field}.{name}.{key}"), x),
            None => Ok(default),
        }
    };
    Ok(match name {
        "uniform" => FieldSpec::Uniform {
            value: match body {
                Value::Number(_) => cx.num(&format!("{field}.uniform"), body)?,
                _ => f("value", 1.0)?,
            },
        },
        "gaussian_cap" => FieldSpec::GaussianCap {
            center: vec("center", [0.0, 0.0, 1.0])?,
            width: f("width", 0.3)?,
            amplitude: f("amplitude", 1.0)?,
            background: f("background", 0.0)?,
        },
        "equatorial_ring" => FieldSpec::EquatorialRing {
            axis: vec("axis", [0.0, 0.0, 1.0])?,
            width: f("width", 0.15)?,
            amplitude: f("amplitude", 1.0)?,
            background: f("background", 0.0)?,
            offset: f("offset", 0.0)?,
        },
        "noisy" => FieldSpec::Noisy {
            mean: f("mean", 1.0)?,
            std: f("std", 0.1)?,
            seed: match body.get("seed") {
                Some(x) => cx.uint(&format!("{field}.noisy.seed"), x)?,
                None => 0,
            },
        },
        "expression" => match body {
            Value::String(s) => {
                dynmesh_lab::Expr::parse(s).map_err(|e| cx.invalid(&format!("{field}.expression"), "a valid expression", &Value::from(e.to_string())))?;
                FieldSpec::Expression(s.clone())
            }
            _ => return Err(cx.invalid(&format!("{field}.expression"), "an expression string in x, y, z", body)),
        },
        _ => return Err(cx.invalid(field, expected, v)),
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_full_file_parses() {
        let y = r#"
exp_name: ring_test
mesh: {ellipsoid: {subdivisions: 3, axes: [1.2, 1.0, 0.9]}}
prepare: {target_vertices: 642, remesh: none}
params: {preset: cell_ring, zeta: 2.0, tau_remodel: .inf}
config: {cfl: 0.1}
c0: {equatorial_ring: {axis: [0, 0, 1], width: 0.2}}
total_time: 0.5
dt_max: 0.01
save_every: 5
save_formats: [obj, vtp]
"#;
        let c = ExperimentConfig::from_yaml_str(y, Path::new("."), "x.yaml").unwrap();
        assert_eq!(c.exp_name, "ring_test");
        assert_eq!(c.preset.as_deref(), Some("cell_ring"));
        assert_eq!(c.params["tau_remodel"], Json::from("inf"));
        assert_eq!(c.prepare.unwrap().target_vertices, Some(642));
        assert!(matches!(c.c0, Some(FieldSpec::EquatorialRing { width, .. }) if width == 0.2));
        assert_eq!((c.save_every, c.save_formats.len()), (5, 2));
    }

    #[test]
    fn errors_name_the_field() {
        for (y, field) in [
            ("mesh: a.obj\ntotal_time: -1", "total_time"),
            ("mesh: a.obj\nsave_formats: [gif]", "save_formats"),
            ("mesh: a.obj\nc0: {expression: 'x +'}", "c0.expression"),
            ("mesh: a.obj\nc0: {gaussian_cap: {width: wide}}", "c0.gaussian_cap.width"),
            ("mesh: a.obj\nprepare: {target: 3}", "prepare.target"),
            ("mesh: a.obj\nwobble: 1", "wobble"),
            ("total_time: 1", "mesh"),
            ("mesh: {torus: {}}", "mesh"),
        ] {
            let e = ExperimentConfig::from_yaml_str(y, Path::new("."), "e.yaml").unwrap_err();
            assert_eq!(e.field(), Some(field), "{y}: {e}");
            assert!(e.to_string().starts_with("e.yaml"), "{e}");
        }
    }
}
