//! The spec's Reeb graph stage for one scene: per frame, the scalar field
//! (`Scalar_T0000.npy`) and its Reeb graph (`Reeb_T0000.json`, node-link JSON
//! that `networkx.node_link_graph` reads) in `<out>/<scene>/Reeb_Graphs/`.
//!
//! The vertex options of the spec are resolved here, per frame: an index
//! for every mesh, `'mass_center'`, one entry per mesh with `None` holes
//! (and shorter lists) filled with the documented defaults, and
//! `'precomputed'` files (`sources.npy`, `source_sink.npy`, `vert_ref_geo.npy`
//! in `<out>/<scene>/`; the defaults when a file is missing, as the spec says).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use dynmesh_mesh::TriMesh;

use crate::graph_stage::REEB_DIR;
use crate::pipeline::{FrameStage, StageOutput};
use crate::progress::{Event, LogLevel, Sink};
use crate::reeb_config::{ReebParams, VertexChoice};
use crate::scenes::Scene;

/// Name of the stage and of its row table.
pub const STAGE: &str = "Reeb_Graph";

/// Which precomputed file a vertex option reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Precomputed {
    /// `sources.npy`: heat_diffusion, matern_kernel.
    Sources,
    /// `source_sink.npy`: harmonic.
    SourceSink,
    /// `vert_ref_geo.npy`: geodesic.
    VertRefGeo,
}

impl Precomputed {
    fn file(self) -> &'static str {
        match self {
            Precomputed::Sources => "sources.npy",
            Precomputed::SourceSink => "source_sink.npy",
            Precomputed::VertRefGeo => "vert_ref_geo.npy",
        }
    }
}

pub(crate) struct ReebStage<'a> {
    scene: &'a Scene,
    params: &'a ReebParams,
    out_root: &'a Path,
    sink: &'a dyn Sink,
    /// Per-frame entries of the precomputed file, when one is used and exists.
    precomputed: Option<Vec<Option<Vec<u32>>>>,
    done: Mutex<Done>,
}

#[derive(Default)]
struct Done {
    artifacts: Vec<(usize, PathBuf)>,
    errors: Vec<(usize, String)>,
}

impl<'a> ReebStage<'a> {
    /// Checks the parameters that do not depend on a frame, and reads a
    /// precomputed vertex file if one is asked for.
    pub(crate) fn new(scene: &'a Scene, params: &'a ReebParams, out_root: &'a Path, sink: &'a dyn Sink) -> Result<Self, String> {
        if params.source_follow_map {
            return Err("Reeb_Graph.source_follow: 'map' carries vertices through the point-to-point maps of the \
                        Functional_Map analysis, which is not implemented yet in this version"
                .into());
        }
        fields::check_name(params)?;
        let which = match fields::base_name(&params.scalar) {
            "harmonic" => Some(Precomputed::SourceSink),
            "geodesic" => Some(Precomputed::VertRefGeo),
            "heat_diffusion" | "matern_kernel" => Some(Precomputed::Sources),
            _ => None,
        };
        let wants = |c: &Option<VertexChoice>| matches!(c, Some(VertexChoice::Precomputed));
        let mut precomputed = None;
        if let Some(which) = which.filter(|_| wants(&params.source) || wants(&params.vertex_ref)) {
            let path = out_root.join(&scene.name).join(which.file());
            if path.exists() {
                let array = dynmesh_report::npy::read_npy(&path).map_err(|e| e.to_string())?;
                let lists = array.to_index_lists().map_err(|e| format!("{}: {e}", path.display()))?;
                let mut per_frame = Vec::with_capacity(lists.len());
                for entry in lists {
                    per_frame.push(match entry {
                        None => None,
                        Some(v) => Some(
                            v.into_iter()
                                .map(|x| u32::try_from(x).map_err(|_| format!("{}: vertex index {x} is not valid", path.display())))
                                .collect::<Result<Vec<u32>, String>>()?,
                        ),
                    });
                }
                precomputed = Some(per_frame);
            } else {
                sink.emit(Event::Log {
                    level: LogLevel::Warn,
                    scene: scene.name.clone(),
                    message: format!("{} not found: the default vertices are used ('precomputed', as the spec says)", path.display()),
                });
            }
        }
        Ok(Self { scene, params, out_root, sink, precomputed, done: Mutex::new(Done::default()) })
    }

    /// The vertices an option gives frame `i`; `default` for holes.
    fn resolve(&self, choice: Option<&VertexChoice>, i: usize, mesh: &TriMesh, default: &[u32]) -> Vec<u32> {
        match choice {
            None => default.to_vec(),
            Some(VertexChoice::MassCenter) => vec![dynmesh_reeb::mass_center_vertex(mesh)],
            Some(VertexChoice::Every(v)) => v.clone(),
            Some(VertexChoice::PerFrame(per)) => per.get(i).cloned().flatten().unwrap_or_else(|| default.to_vec()),
            Some(VertexChoice::Precomputed) => {
                self.precomputed.as_ref().and_then(|p| p.get(i).cloned().flatten()).unwrap_or_else(|| default.to_vec())
            }
        }
    }

    fn frame(&self, i: usize, mesh: &TriMesh) -> Result<(), String> {
        let p = self.params;
        let n = mesh.n_vertices();
        let last = u32::try_from(n.saturating_sub(1)).unwrap_or(u32::MAX);
        let sources = self.resolve(p.source.as_ref(), i, mesh, &[0]);
        let refs = self.resolve(p.vertex_ref.as_ref(), i, mesh, &[0]);
        // harmonic: [source, sink] pairs per mesh, or source_idx + sink_idx.
        let (h_source, h_sink) = match (&p.source, &p.sink) {
            (Some(VertexChoice::PerFrame(_)) | Some(VertexChoice::Precomputed), _) if sources.len() == 2 => (sources[0], sources[1]),
            _ => {
                let sink = self.resolve(p.sink.as_ref(), i, mesh, &[last]);
                let source = if p.source.is_some() { sources.first().copied().unwrap_or(0) } else { 0 };
                (source, sink.first().copied().unwrap_or(last))
            }
        };
        let field = fields::build(p, &sources, &refs, h_source, h_sink)?;
        let result = dynmesh_reeb::compute_field(mesh, &field).map_err(|e| e.to_string())?;
        for w in &result.notes {
            self.sink.emit(Event::Log { level: LogLevel::Warn, scene: self.scene.name.clone(), message: format!("{}: {w}", self.scene.frame_name(i)) });
        }
        let values = if p.equalize.unwrap_or_else(|| field.equalize_by_default()) {
            dynmesh_reeb::equalize_histogram(&result.values)
        } else {
            result.values
        };
        let graph = match p.method {
            crate::reeb_config::ReebMethod::Binned => dynmesh_reeb::binned_reeb_graph(mesh, &values, p.bins),
            crate::reeb_config::ReebMethod::Exact => dynmesh_reeb::exact_reeb_graph(mesh, &values, p.bins),
        }
        .map_err(|e| e.to_string())?;

        let rel_dir = PathBuf::from(&self.scene.name).join(REEB_DIR);
        let dir = self.out_root.join(&rel_dir);
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: cannot create the folder: {e}", dir.display()))?;
        let scalar = rel_dir.join(format!("Scalar_T{i:04}.npy"));
        dynmesh_report::npy::write_npy_f64(&self.out_root.join(&scalar), &[values.len()], &values).map_err(|e| e.to_string())?;
        let json = rel_dir.join(format!("Reeb_T{i:04}.json"));
        dynmesh_graph::write_json(self.out_root.join(&json), &graph).map_err(|e| e.to_string())?;

        let (lo, hi) = values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        self.sink.emit(Event::MetricRow {
            scene: self.scene.name.clone(),
            table: STAGE.into(),
            frame: self.scene.frame_name(i),
            frame_index: i,
            columns: ["n_nodes", "n_edges", "betti_1", "n_components", "f_min", "f_max"].map(String::from).to_vec(),
            values: vec![
                graph.n_nodes() as f64,
                graph.n_edges() as f64,
                graph.betti_1() as f64,
                graph.n_components() as f64,
                lo,
                hi,
            ],
        });
        let mut done = match self.done.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        for (rel, kind) in [(scalar, "npy"), (json, "json")] {
            self.sink.emit(Event::Artifact { scene: self.scene.name.clone(), path: rel.clone(), kind: kind.into() });
            done.artifacts.push((i, rel));
        }
        Ok(())
    }
}

impl FrameStage for ReebStage<'_> {
    fn name(&self) -> &'static str {
        STAGE
    }

    fn on_frame(&self, i: usize, mesh: Result<&TriMesh, &str>) {
        let Ok(mesh) = mesh else { return };
        if let Err(e) = self.frame(i, mesh) {
            let message = format!("{}: {}: {e}", self.scene.frame_name(i), STAGE);
            self.sink.emit(Event::Log { level: LogLevel::Error, scene: self.scene.name.clone(), message: message.clone() });
            match self.done.lock() {
                Ok(mut g) => g.errors.push((i, message)),
                Err(p) => p.into_inner().errors.push((i, message)),
            }
        }
    }

    fn finish(self: Box<Self>, _cancelled: bool) -> StageOutput {
        let mut done = match self.done.into_inner() {
            Ok(d) => d,
            Err(p) => p.into_inner(),
        };
        done.artifacts.sort_by_key(|(i, _)| *i);
        done.errors.sort_by_key(|(i, _)| *i);
        StageOutput {
            artifacts: done.artifacts.into_iter().map(|(_, p)| p).collect(),
            errors: done.errors.into_iter().map(|(_, e)| e).collect(),
        }
    }
}

/// From the config's names and options to the field of `dynmesh-reeb`.
mod fields {
    use dynmesh_reeb::{FieldParams, GeodesicSolver, HeatTime, ScalarField};

    use crate::reeb_config::{GeodesicSolverChoice, HeatTimeChoice, ReebParams};

    /// `lb_eigen_3` → `lb_eigen_n`; other names unchanged.
    pub(super) fn base_name(name: &str) -> &str {
        if name.starts_with("lb_eigen_") { "lb_eigen_n" } else { name }
    }

    /// Checks the field name and its frame-independent parameters.
    pub(super) fn check_name(p: &ReebParams) -> Result<(), String> {
        build(p, &[0], &[0], 0, 0).map(|_| ())
    }

    /// The field for one frame, with its resolved vertices.
    pub(super) fn build(p: &ReebParams, sources: &[u32], refs: &[u32], h_source: u32, h_sink: u32) -> Result<ScalarField, String> {
        let harmonic = base_name(&p.scalar) == "harmonic";
        let params = FieldParams {
            n: Some(p.eigen_n),
            nu: Some(p.nu),
            lengthscale: Some(p.lengthscale),
            source_idx: Some(if harmonic { vec![h_source] } else { sources.to_vec() }),
            sink_idx: Some(h_sink),
            t: Some(match p.t {
                HeatTimeChoice::Auto => HeatTime::Auto,
                HeatTimeChoice::Fixed(t) => HeatTime::Fixed(t),
            }),
            k_eigen: Some(p.k_eigen),
            vertex_ref_index: Some(refs.to_vec()),
            geodesic_solver: Some(match p.geodesic_solver {
                GeodesicSolverChoice::Heat => GeodesicSolver::Heat,
                GeodesicSolverChoice::Dijkstra => GeodesicSolver::Dijkstra,
            }),
            fields: (!p.fields.is_empty()).then(|| p.fields.clone()),
        };
        ScalarField::from_name(&p.scalar, &params).map_err(|e| format!("Reeb_Graph.reeb_scalar: {e}"))
    }
}
