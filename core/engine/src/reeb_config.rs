//! The `Reeb_Graph` and `Graph_similarity` blocks of the config.
//!
//! Scalar-field parameters may sit in `Reeb_Graph.scalar_args` (the spec's
//! example files) or directly in the block (the spec's `run_pipeline`
//! keywords); both forms are read, and a key given twice is an error.

use serde_norway::Value;

use crate::config::{ConfigError, Cx, as_bool, describe};

/// How the Reeb graph is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReebMethod {
    /// The spec's construction: connected pieces of `bins` level bands.
    Binned,
    /// The Reeb graph of the piecewise-linear field (critical points and arcs).
    Exact,
}

/// `geodesic_solver`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeodesicSolverChoice {
    /// Heat method, falling back to Dijkstra when it fails (default).
    Heat,
    /// Exact shortest paths on the edge graph.
    Dijkstra,
}

/// `t` of `heat_diffusion`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeatTimeChoice {
    /// `t = 1/√(λ₁ λ_K)` per mesh (default).
    Auto,
    /// The same `t` for every mesh of the scene.
    Fixed(f64),
}

/// A vertex choice per frame (`source_idx`, `vertex_ref_index`, `sink_idx`).
#[derive(Debug, Clone, PartialEq)]
pub enum VertexChoice {
    /// The vertex nearest to the frame's centre of mass.
    MassCenter,
    /// Read from the scene's results folder (`sources.npy`, `source_sink.npy`,
    /// `vert_ref_geo.npy`); defaults where the file is missing.
    Precomputed,
    /// The same vertex set for every frame.
    Every(Vec<u32>),
    /// One vertex set per frame; `None` (and frames past the end) take the
    /// default (vertex 0; `harmonic`: the pair (0, n−1), given as `[source, sink]`).
    PerFrame(Vec<Option<Vec<u32>>>),
}

/// The spec's `Reeb_Graph` block.
#[derive(Debug, Clone, PartialEq)]
pub struct ReebParams {
    /// `compute_reeb`.
    pub compute: bool,
    /// `time_graph_analysis`: the CSV and plots of "Time Graph Analysis".
    pub time_analysis: bool,
    /// `reeb_scalar` (default `geodesic`).
    pub scalar: String,
    /// `bins` (default 30): number of level bands.
    pub bins: usize,
    /// `reeb_method`: `binned` (default, the spec's) or `exact`.
    pub method: ReebMethod,
    /// `equalize_histogram`; `None` = the field's default.
    pub equalize: Option<bool>,
    /// `geodesic_solver` (default heat).
    pub geodesic_solver: GeodesicSolverChoice,
    /// `source_idx` (default vertex 0).
    pub source: Option<VertexChoice>,
    /// `sink_idx` (harmonic).
    pub sink: Option<VertexChoice>,
    /// `vertex_ref_index` (geodesic; default `[0]`).
    pub vertex_ref: Option<VertexChoice>,
    /// `nu` of the Matérn kernel (default 1.5).
    pub nu: f64,
    /// `lengthscale` of the Matérn kernel (default 1.0, mesh units).
    pub lengthscale: f64,
    /// `t` of heat diffusion.
    pub t: HeatTimeChoice,
    /// `fields` of `multi_pca`.
    pub fields: Vec<String>,
    /// `n` of `lb_eigen_n` (default 1).
    pub eigen_n: usize,
    /// `k_eigen`: eigenpairs used by the spectral fields (default 100).
    pub k_eigen: usize,
    /// `source_follow: 'map'`: carry first-frame vertices through the maps.
    pub source_follow_map: bool,
}

impl Default for ReebParams {
    fn default() -> Self {
        Self {
            compute: false,
            time_analysis: false,
            scalar: "geodesic".into(),
            bins: 30,
            method: ReebMethod::Binned,
            equalize: None,
            geodesic_solver: GeodesicSolverChoice::Heat,
            source: None,
            sink: None,
            vertex_ref: None,
            nu: 1.5,
            lengthscale: 1.0,
            t: HeatTimeChoice::Auto,
            fields: Vec::new(),
            eigen_n: 1,
            k_eigen: 100,
            source_follow_map: false,
        }
    }
}

/// The spec's `Graph_similarity` block.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphSimilarityParams {
    /// `graph_sim`.
    pub compute: bool,
    /// `graph_metrics`: `'all'` or a list of names (checked against the metrics of `dynmesh-graph`).
    pub metrics: Vec<String>,
}

const REEB_KEYS: &[&str] = &["compute_reeb", "time_graph_analysis", "reeb_scalar", "bins", "reeb_method", "scalar_args"];
const FIELD_KEYS: &[&str] = &[
    "equalize_histogram",
    "geodesic_solver",
    "source_idx",
    "sink_idx",
    "vertex_ref_index",
    "nu",
    "lengthscale",
    "t",
    "fields",
    "n",
    "k_eigen",
    "source_follow",
];

impl Cx {
    pub(crate) fn reeb(&self, v: &Value, field: &str) -> Result<ReebParams, ConfigError> {
        let mut p = ReebParams::default();
        let m = match v {
            Value::Mapping(m) => m,
            Value::Null => return Ok(p),
            other => return Err(self.invalid(field, "a mapping of Reeb_Graph parameters", other)),
        };
        let mut field_params: Vec<(String, String, &Value)> = Vec::new();
        for (k, val) in m {
            let key = self.key_str(k, field)?;
            let f = format!("{field}.{key}");
            match key.as_str() {
                "compute_reeb" => p.compute = self.bool(val, &f)?,
                "time_graph_analysis" => p.time_analysis = self.bool(val, &f)?,
                "reeb_scalar" => p.scalar = self.string(val, &f, "a scalar field name (str)")?,
                "bins" => p.bins = self.positive_int(val, &f)?,
                "reeb_method" => {
                    p.method = match self.string(val, &f, "'binned' or 'exact'")?.as_str() {
                        "binned" => ReebMethod::Binned,
                        "exact" => ReebMethod::Exact,
                        _ => return Err(self.invalid(&f, "'binned' or 'exact'", val)),
                    }
                }
                "scalar_args" => match val {
                    Value::Mapping(args) => {
                        for (ak, av) in args {
                            let akey = self.key_str(ak, &f)?;
                            field_params.push((akey.clone(), format!("{f}.{akey}"), av));
                        }
                    }
                    Value::Null => {}
                    other => return Err(self.invalid(&f, "a mapping of scalar-field parameters", other)),
                },
                s if FIELD_KEYS.contains(&s) => field_params.push((key.clone(), f, val)),
                _ => {
                    return Err(ConfigError::UnknownKey {
                        source_name: self.source_name.clone(),
                        field: f,
                        expected: format!("{}, {}", REEB_KEYS.join(", "), FIELD_KEYS.join(", ")),
                    });
                }
            }
        }
        let mut seen: Vec<&str> = Vec::new();
        for (key, f, val) in &field_params {
            if seen.contains(&key.as_str()) {
                return Err(self.invalid(f, "the key once (given both in the block and in scalar_args)", val));
            }
            seen.push(key);
            self.field_param(&mut p, key, f, val)?;
        }
        let scalar_field = format!("{field}.reeb_scalar");
        self.field_name(&p.scalar, &scalar_field)?;
        for (i, name) in p.fields.iter().enumerate() {
            self.field_name(name, &format!("{field}.fields[{i}]"))?;
        }
        if p.scalar == "multi_pca" && p.fields.is_empty() {
            return Err(ConfigError::Missing {
                source_name: self.source_name.clone(),
                field: format!("{field}.fields"),
                hint: "multi_pca combines the fields listed in `fields`, e.g. fields: ['x', 'mean_curvature']".into(),
            });
        }
        Ok(p)
    }

    /// A scalar field name that this version can compute.
    fn field_name(&self, name: &str, f: &str) -> Result<(), ConfigError> {
        let valid = || format!("one of {} (or lb_eigen_<n>)", dynmesh_reeb::FIELD_NAMES.join(", "));
        match dynmesh_reeb::FieldName::parse(name) {
            Err(_) => Err(ConfigError::Invalid {
                source_name: self.source_name.clone(),
                field: f.to_string(),
                expected: valid(),
                found: format!("unknown scalar field '{name}'"),
            }),
            Ok(_) => Ok(()),
        }
    }

    fn field_param(&self, p: &mut ReebParams, key: &str, f: &str, val: &Value) -> Result<(), ConfigError> {
        match key {
            "equalize_histogram" => p.equalize = Some(self.bool(val, f)?),
            "geodesic_solver" => {
                p.geodesic_solver = match self.string(val, f, "'heat' or 'dijkstra'")?.as_str() {
                    "heat" => GeodesicSolverChoice::Heat,
                    "dijkstra" => GeodesicSolverChoice::Dijkstra,
                    _ => return Err(self.invalid(f, "'heat' or 'dijkstra'", val)),
                }
            }
            "source_idx" => p.source = Some(self.vertex_choice(val, f, ListMeaning::PerFrameSources)?),
            "sink_idx" => p.sink = Some(self.vertex_choice(val, f, ListMeaning::PerFrameSources)?),
            "vertex_ref_index" => p.vertex_ref = Some(self.vertex_choice(val, f, ListMeaning::SameSet)?),
            "nu" => p.nu = self.positive_float(val, f)?,
            "lengthscale" => p.lengthscale = self.positive_float(val, f)?,
            "t" => {
                p.t = match val {
                    Value::String(s) if s.trim() == "auto" => HeatTimeChoice::Auto,
                    _ => HeatTimeChoice::Fixed(self.positive_float(val, f).map_err(|_| {
                        self.invalid(f, "'auto' or a positive number", val)
                    })?),
                }
            }
            "fields" => {
                let Value::Sequence(items) = val else {
                    return Err(self.invalid(f, "a list of scalar field names", val));
                };
                p.fields = items
                    .iter()
                    .enumerate()
                    .map(|(i, it)| self.string(it, &format!("{f}[{i}]"), "a scalar field name (str)"))
                    .collect::<Result<_, _>>()?;
            }
            "n" => p.eigen_n = self.positive_int(val, f)?,
            "k_eigen" => p.k_eigen = self.positive_int(val, f)?,
            "source_follow" => {
                p.source_follow_map = match val {
                    Value::String(s) if s.trim() == "map" => true,
                    Value::String(s) if s.trim() == "none" => false,
                    Value::Null => false,
                    _ => return Err(self.invalid(f, "'map' or 'none'", val)),
                }
            }
            _ => {}
        }
        Ok(())
    }

    /// The index forms of the spec ("source_idx options", "vertex_ref_index options").
    fn vertex_choice(&self, v: &Value, f: &str, meaning: ListMeaning) -> Result<VertexChoice, ConfigError> {
        let expected = match meaning {
            ListMeaning::PerFrameSources => {
                "a vertex index, 'mass_center', 'precomputed', a list with one index (or list of indices, or [source, sink] pair, or None) per mesh"
            }
            ListMeaning::SameSet => "'mass_center', 'precomputed', a list of vertex indices, or a list with one list (or None) per mesh",
        };
        match v {
            Value::String(s) => match s.trim() {
                "mass_center" => Ok(VertexChoice::MassCenter),
                "precomputed" => Ok(VertexChoice::Precomputed),
                _ => Err(self.invalid(f, expected, v)),
            },
            Value::Number(_) => Ok(VertexChoice::Every(vec![self.index(v, f)?])),
            Value::Sequence(items) => {
                let all_ints = items.iter().all(|i| matches!(i, Value::Number(_)));
                if meaning == ListMeaning::SameSet && all_ints {
                    let set = items.iter().enumerate().map(|(i, it)| self.index(it, &format!("{f}[{i}]"))).collect::<Result<_, _>>()?;
                    return Ok(VertexChoice::Every(set));
                }
                let mut per = Vec::with_capacity(items.len());
                for (i, it) in items.iter().enumerate() {
                    let fi = format!("{f}[{i}]");
                    per.push(match it {
                        Value::Null => None,
                        Value::String(s) if s.trim() == "None" => None,
                        Value::Number(_) => Some(vec![self.index(it, &fi)?]),
                        Value::Sequence(inner) => Some(
                            inner.iter().enumerate().map(|(j, x)| self.index(x, &format!("{fi}[{j}]"))).collect::<Result<_, _>>()?,
                        ),
                        other => return Err(self.invalid(&fi, "a vertex index, a list of indices or None", other)),
                    });
                }
                Ok(VertexChoice::PerFrame(per))
            }
            other => Err(self.invalid(f, expected, other)),
        }
    }

    fn index(&self, v: &Value, f: &str) -> Result<u32, ConfigError> {
        match v {
            Value::Number(n) => n.as_u64().and_then(|x| u32::try_from(x).ok()).ok_or_else(|| self.invalid(f, "a vertex index (int ≥ 0)", v)),
            other => Err(self.invalid(f, "a vertex index (int ≥ 0)", other)),
        }
    }

    pub(crate) fn bool(&self, v: &Value, f: &str) -> Result<bool, ConfigError> {
        as_bool(v).ok_or_else(|| self.invalid(f, "a bool (True/False)", v))
    }

    pub(crate) fn string(&self, v: &Value, f: &str, expected: &str) -> Result<String, ConfigError> {
        match v {
            Value::String(s) => Ok(s.trim().to_string()),
            other => Err(self.invalid(f, expected, other)),
        }
    }

    pub(crate) fn positive_int(&self, v: &Value, f: &str) -> Result<usize, ConfigError> {
        self.int_at_least(v, f, 1, "a positive integer")
    }

    pub(crate) fn non_negative_int(&self, v: &Value, f: &str) -> Result<usize, ConfigError> {
        self.int_at_least(v, f, 0, "a non-negative integer")
    }

    /// An integer `≥ min` that fits `usize`; otherwise an error saying `what`.
    fn int_at_least(&self, v: &Value, f: &str, min: u64, what: &str) -> Result<usize, ConfigError> {
        v.as_u64()
            .filter(|&x| x >= min)
            .and_then(|x| usize::try_from(x).ok())
            .ok_or_else(|| self.invalid(f, what, v))
    }

    pub(crate) fn positive_float(&self, v: &Value, f: &str) -> Result<f64, ConfigError> {
        let x = match v {
            Value::Number(n) => n.as_f64(),
            Value::String(s) => s.trim().parse::<f64>().ok(),
            _ => None,
        };
        x.filter(|x| x.is_finite() && *x > 0.0).ok_or_else(|| self.invalid(f, "a positive number", v))
    }

    pub(crate) fn graph_similarity(&self, v: &Value, field: &str) -> Result<GraphSimilarityParams, ConfigError> {
        let mut p = GraphSimilarityParams { compute: false, metrics: all_graph_metrics() };
        let m = match v {
            Value::Mapping(m) => m,
            Value::Null => return Ok(p),
            other => return Err(self.invalid(field, "a mapping with graph_sim, graph_metrics", other)),
        };
        for (k, val) in m {
            let key = self.key_str(k, field)?;
            let f = format!("{field}.{key}");
            match key.as_str() {
                "graph_sim" => p.compute = self.bool(val, &f)?,
                "graph_metrics" => p.metrics = self.graph_metrics(val, &f)?,
                _ => {
                    return Err(ConfigError::UnknownKey {
                        source_name: self.source_name.clone(),
                        field: f,
                        expected: "graph_sim, graph_metrics".into(),
                    });
                }
            }
        }
        Ok(p)
    }

    fn graph_metrics(&self, v: &Value, f: &str) -> Result<Vec<String>, ConfigError> {
        let names = all_graph_metrics();
        let expected = format!("'all' or a list of graph metric names ({})", names.join(", "));
        let one = |s: &str, fi: &str| -> Result<Vec<String>, ConfigError> {
            let s = s.trim();
            if s.eq_ignore_ascii_case("all") {
                return Ok(names.clone());
            }
            if names.iter().any(|n| n == s) {
                Ok(vec![s.to_string()])
            } else {
                Err(ConfigError::Invalid {
                    source_name: self.source_name.clone(),
                    field: fi.to_string(),
                    expected: expected.clone(),
                    found: format!("unknown graph metric '{s}'"),
                })
            }
        };
        match v {
            Value::String(s) => one(s, f),
            Value::Sequence(items) if !items.is_empty() => {
                let mut out: Vec<String> = Vec::new();
                for (i, it) in items.iter().enumerate() {
                    let fi = format!("{f}[{i}]");
                    let Value::String(s) = it else { return Err(self.invalid(&fi, "a graph metric name (str)", it)) };
                    for m in one(s, &fi)? {
                        if !out.contains(&m) {
                            out.push(m);
                        }
                    }
                }
                Ok(out)
            }
            other => Err(ConfigError::Invalid {
                source_name: self.source_name.clone(),
                field: f.to_string(),
                expected,
                found: describe(other),
            }),
        }
    }
}

/// Every graph-similarity metric name, the spec's six first.
pub fn all_graph_metrics() -> Vec<String> {
    dynmesh_graph::GraphMetric::ALL.iter().map(|m| m.name().to_string()).collect()
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ListMeaning {
    /// A flat list gives one vertex per mesh (`source_idx`).
    PerFrameSources,
    /// A flat list is one vertex set for every mesh (`vertex_ref_index`).
    SameSet,
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::config::RunConfig;

    fn reeb(block: &str) -> Result<ReebParams, ConfigError> {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("M")).unwrap();
        let yaml = format!("Data: {{path_str: M}}\nReeb_Graph:\n{block}\n");
        RunConfig::from_yaml_str(&yaml, d.path(), false, "c.yaml").map(|c| c.params_for("s").unwrap().reeb.clone().unwrap())
    }

    #[test]
    fn spec_example_block_and_defaults() {
        let p = reeb("  compute_reeb: True\n  time_graph_analysis: True\n  reeb_scalar: 'geodesic'\n  bins: 30\n  scalar_args:\n    vertex_ref_index: [4896]").unwrap();
        assert!(p.compute && p.time_analysis);
        assert_eq!(p.vertex_ref, Some(VertexChoice::Every(vec![4896])));
        assert_eq!((p.bins, p.method, p.geodesic_solver), (30, ReebMethod::Binned, GeodesicSolverChoice::Heat));
        let p = reeb("  compute_reeb: True").unwrap();
        assert_eq!(p.scalar, "geodesic");
        assert_eq!(p.vertex_ref, None);
    }

    #[test]
    fn every_vertex_option_form_parses() {
        let src = |v: &str| reeb(&format!("  reeb_scalar: heat_diffusion\n  source_idx: {v}")).unwrap().source.unwrap();
        assert_eq!(src("3"), VertexChoice::Every(vec![3]));
        assert_eq!(src("'mass_center'"), VertexChoice::MassCenter);
        assert_eq!(src("'precomputed'"), VertexChoice::Precomputed);
        assert_eq!(src("[0, None, 3]"), VertexChoice::PerFrame(vec![Some(vec![0]), None, Some(vec![3])]));
        assert_eq!(src("[0, null, [3, 4]]"), VertexChoice::PerFrame(vec![Some(vec![0]), None, Some(vec![3, 4])]));
        let pairs = reeb("  reeb_scalar: harmonic\n  source_idx: [[1, 2], None]").unwrap();
        assert_eq!(pairs.source, Some(VertexChoice::PerFrame(vec![Some(vec![1, 2]), None])));
        let h = reeb("  reeb_scalar: harmonic\n  source_idx: 1\n  sink_idx: 9").unwrap();
        assert_eq!((h.source, h.sink), (Some(VertexChoice::Every(vec![1])), Some(VertexChoice::Every(vec![9]))));
        let refs = |v: &str| reeb(&format!("  vertex_ref_index: {v}")).unwrap().vertex_ref.unwrap();
        assert_eq!(refs("[0, 1, 2]"), VertexChoice::Every(vec![0, 1, 2]), "a flat list is one set for every mesh");
        assert_eq!(refs("[[0, 1], None, [2]]"), VertexChoice::PerFrame(vec![Some(vec![0, 1]), None, Some(vec![2])]));
        assert_eq!(refs("'mass_center'"), VertexChoice::MassCenter);
    }

    #[test]
    fn field_parameters_and_their_errors() {
        let p = reeb("  reeb_scalar: matern_kernel\n  nu: 0.15\n  lengthscale: 1.0\n  source_idx: 2\n  equalize_histogram: False").unwrap();
        assert_eq!((p.nu, p.lengthscale, p.equalize), (0.15, 1.0, Some(false)));
        let p = reeb("  reeb_scalar: heat_diffusion\n  t: 0.5").unwrap();
        assert_eq!(p.t, HeatTimeChoice::Fixed(0.5));
        assert_eq!(reeb("  reeb_scalar: heat_diffusion\n  t: 'auto'").unwrap().t, HeatTimeChoice::Auto);
        assert_eq!(reeb("  reeb_scalar: lb_eigen_3").unwrap().scalar, "lb_eigen_3");
        assert_eq!(reeb("  reeb_scalar: multi_pca\n  fields: [x, mean_curvature]").unwrap().fields, vec!["x", "mean_curvature"]);
        for (block, field) in [
            ("  reeb_scalar: nope", "Reeb_Graph.reeb_scalar"),
            ("  reeb_scalar: multi_pca", "Reeb_Graph.fields"),
            ("  reeb_scalar: multi_pca\n  fields: [x, nope]", "Reeb_Graph.fields[1]"),
            ("  geodesic_solver: fast", "Reeb_Graph.geodesic_solver"),
            ("  bins: 0", "Reeb_Graph.bins"),
            ("  t: -1", "Reeb_Graph.t"),
            ("  nu: 0", "Reeb_Graph.nu"),
            ("  reeb_method: smooth", "Reeb_Graph.reeb_method"),
            ("  vertex_ref_index: [-1]", "Reeb_Graph.vertex_ref_index[0]"),
            ("  source_idx: [0, 'x']", "Reeb_Graph.source_idx[1]"),
            ("  vertex_ref_index: [1]\n  scalar_args: {vertex_ref_index: [2]}", "Reeb_Graph.scalar_args.vertex_ref_index"),
            ("  compute_reb: True", "Reeb_Graph.compute_reb"),
        ] {
            let e = reeb(block).unwrap_err();
            assert_eq!(e.field(), Some(field), "{block}: {e}");
        }
    }

    #[test]
    fn graph_similarity_block() {
        let d = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(d.path().join("M")).unwrap();
        let parse = |b: &str| {
            RunConfig::from_yaml_str(&format!("Data: {{path_str: M}}\nGraph_similarity:\n{b}\n"), d.path(), false, "c.yaml")
                .map(|c| c.params_for("s").unwrap().graph_similarity.clone().unwrap())
        };
        let all = parse("    graph_sim: True\n    graph_metrics: all").unwrap();
        assert!(all.compute);
        assert_eq!(all.metrics.len(), 7);
        assert_eq!(all.metrics.last().map(String::as_str), Some("extended_persistence_bottleneck"));
        let some = parse("    graph_sim: True\n    graph_metrics: [spectral_laplacian, degree_wasserstein]").unwrap();
        assert_eq!(some.metrics, vec!["spectral_laplacian", "degree_wasserstein"]);
        let e = parse("    graph_sim: True\n    graph_metrics: [spectral]").unwrap_err();
        assert_eq!(e.field(), Some("Graph_similarity.graph_metrics[0]"));
    }
}
