//! The spec's Reeb graph stage for one scene: per frame, the scalar field
//! (`Scalar_T0000.npy`) and its Reeb graph (`Reeb_T0000.json`, node-link JSON
//! that `networkx.node_link_graph` reads) in `<out>/<scene>/Reeb_Graphs/`.
//!
//! The vertex options of the spec are resolved here, per frame: an index
//! for every mesh, `'mass_center'`, one entry per mesh with `None` holes
//! (and shorter lists) filled with the documented defaults, and
//! `'precomputed'` files (`sources.npy`, `source_sink.npy`, `vert_ref_geo.npy`
//! in `<out>/<scene>/`; the defaults when a file is missing, as the spec says).
//!
//! Two options use the point-to-point maps between consecutive frames,
//! `<out>/<scene>/Transform_Matrices/FMV_T0001_T0000.npy` (entry j = the
//! vertex of frame 0 matched to vertex j of frame 1, the spec's format):
//! `normal_displacement`, and `source_follow: 'map'`, which carries the
//! vertices chosen for the first frame to every later frame (a vertex goes to
//! the lowest-numbered vertex of the next frame matched to it; when none is,
//! to the vertex whose match lies nearest to it). The Functional_Map
//! analysis that writes these maps is not implemented in this version; maps
//! from the Python toolbox (or any other source) in that folder are used.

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
    /// `source_follow: 'map'`: the vertices of every frame, carried from the first.
    followed: Option<Vec<Followed>>,
    done: Mutex<Done>,
}

/// The vertices a field starts from in one frame.
#[derive(Debug, Clone, PartialEq)]
struct Followed {
    sources: Vec<u32>,
    refs: Vec<u32>,
    /// harmonic (source, sink).
    pair: (u32, u32),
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
        clear_previous_outputs(&out_root.join(&scene.name).join(REEB_DIR))?;
        let mut stage = Self { scene, params, out_root, sink, precomputed, followed: None, done: Mutex::new(Done::default()) };
        if params.source_follow_map {
            stage.followed = Some(stage.follow()?);
        }
        Ok(stage)
    }

    /// `source_follow: 'map'`: the first frame's vertices, carried frame by frame.
    fn follow(&self) -> Result<Vec<Followed>, String> {
        let read = |i: usize| dynmesh_meshio::read_mesh(&self.scene.frames[i]).map_err(|e| e.to_string());
        let first_mesh = read(0)?;
        let mut current = self.vertices_for(0, &first_mesh);
        let mut out = vec![current.clone()];
        let mut previous_mesh = Some(first_mesh);
        for t in 1..self.scene.frames.len() {
            let map = read_map(&map_path(self.out_root, &self.scene.name, t), None)
                .map_err(|e| format!("Reeb_Graph.source_follow: 'map': {e}"))?;
            let prev = match previous_mesh.take() {
                Some(m) => m,
                None => read(t - 1)?,
            };
            let carry = |v: u32| carry_vertex(v, &map, prev.vertices());
            current = Followed {
                sources: current.sources.iter().map(|&v| carry(v)).collect(),
                refs: current.refs.iter().map(|&v| carry(v)).collect(),
                pair: (carry(current.pair.0), carry(current.pair.1)),
            };
            out.push(current.clone());
        }
        Ok(out)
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

    /// The vertices frame `i` starts from, from the config's options.
    fn vertices_for(&self, i: usize, mesh: &TriMesh) -> Followed {
        let p = self.params;
        let last = u32::try_from(mesh.n_vertices().saturating_sub(1)).unwrap_or(u32::MAX);
        let sources = self.resolve(p.source.as_ref(), i, mesh, &[0]);
        let refs = self.resolve(p.vertex_ref.as_ref(), i, mesh, &[0]);
        // harmonic: [source, sink] pairs per mesh, or source_idx + sink_idx.
        let pair = match &p.source {
            Some(VertexChoice::PerFrame(_)) | Some(VertexChoice::Precomputed) if sources.len() == 2 => (sources[0], sources[1]),
            _ => {
                let sink = self.resolve(p.sink.as_ref(), i, mesh, &[last]);
                let source = if p.source.is_some() { sources.first().copied().unwrap_or(0) } else { 0 };
                (source, sink.first().copied().unwrap_or(last))
            }
        };
        Followed { sources, refs, pair }
    }

    fn frame(&self, i: usize, mesh: &TriMesh) -> Result<(), String> {
        let p = self.params;
        let v = match self.followed.as_ref().and_then(|f| f.get(i)) {
            Some(f) => f.clone(),
            None => self.vertices_for(i, mesh),
        };
        let (sources, refs, (h_source, h_sink)) = (v.sources, v.refs, v.pair);
        let field = fields::build(p, &sources, &refs, h_source, h_sink)?;
        let result = if matches!(field, dynmesh_reeb::ScalarField::NormalDisplacement) {
            self.normal_displacement(i, mesh)?
        } else {
            dynmesh_reeb::compute_field(mesh, &field).map_err(|e| e.to_string())?
        };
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

impl ReebStage<'_> {
    /// `normal_displacement` of frame `i` against frame `i − 1` (0 on the first frame).
    fn normal_displacement(&self, i: usize, mesh: &TriMesh) -> Result<dynmesh_reeb::FieldResult, String> {
        if i == 0 {
            return Ok(dynmesh_reeb::FieldResult {
                values: vec![0.0; mesh.n_vertices()],
                solver_used: None,
                notes: vec!["normal_displacement: the first frame has no previous frame; its field is 0".into()],
            });
        }
        let map = read_map(&map_path(self.out_root, &self.scene.name, i), Some(mesh.n_vertices()))
            .map_err(|e| format!("Reeb_Graph.reeb_scalar: 'normal_displacement': {e}"))?;
        let previous = dynmesh_meshio::read_mesh(&self.scene.frames[i - 1]).map_err(|e| e.to_string())?;
        let values = dynmesh_reeb::normal_displacement(mesh, &previous, &map).map_err(|e| e.to_string())?;
        Ok(dynmesh_reeb::FieldResult { values, solver_used: None, notes: Vec::new() })
    }
}

/// Removes the graphs and fields of an earlier run (`Reeb_T*.json`,
/// `Scalar_T*.npy`), so the graph analyses after this run never mix in a
/// frame this run did not write (a frame that failed now, or a scene that
/// had more frames before). Nothing else in the folder is touched.
fn clear_previous_outputs(dir: &Path) -> Result<(), String> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(()) };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let ours = (name.starts_with("Reeb_T") && name.ends_with(".json")) || (name.starts_with("Scalar_T") && name.ends_with(".npy"));
        if ours && entry.path().is_file() {
            std::fs::remove_file(entry.path()).map_err(|e| format!("{}: cannot remove the previous run's file: {e}", entry.path().display()))?;
        }
    }
    Ok(())
}

/// The spec's point-to-point map from frame `t` to frame `t − 1`.
fn map_path(out_root: &Path, scene: &str, t: usize) -> PathBuf {
    out_root.join(scene).join("Transform_Matrices").join(format!("FMV_T{t:04}_T{:04}.npy", t.saturating_sub(1)))
}

/// Reads a point-to-point map (`n_vertices` entries when given).
fn read_map(path: &Path, n_vertices: Option<usize>) -> Result<Vec<u32>, String> {
    if !path.exists() {
        return Err(format!(
            "needs the point-to-point map {} (written by the Functional_Map analysis, which is not implemented \
             in this version, or by the Python toolbox)",
            path.display()
        ));
    }
    let array = dynmesh_report::npy::read_npy(path).map_err(|e| e.to_string())?;
    let values = array.as_i64().ok_or_else(|| format!("{}: expected an integer array, found {}", path.display(), array.dtype_name()))?;
    if array.shape().len() != 1 || n_vertices.is_some_and(|n| n != values.len()) {
        return Err(format!(
            "{}: expected one entry per vertex ({}), found shape {:?}",
            path.display(),
            n_vertices.map(|n| n.to_string()).unwrap_or_else(|| "1-D".into()),
            array.shape()
        ));
    }
    values
        .iter()
        .map(|&v| u32::try_from(v).map_err(|_| format!("{}: entry {v} is not a vertex index", path.display())))
        .collect()
}

/// Where vertex `v` of the previous frame goes in the next one, through
/// `map` (next vertex j ↦ previous vertex `map[j]`): the lowest j with
/// `map[j] == v`, else the j whose match is nearest to `v`.
fn carry_vertex(v: u32, map: &[u32], previous: &[[f64; 3]]) -> u32 {
    if let Some(j) = map.iter().position(|&m| m == v) {
        return j as u32;
    }
    let Some(p) = previous.get(v as usize) else { return 0 };
    let d2 = |m: u32| previous.get(m as usize).map_or(f64::INFINITY, |q| (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f64>());
    let mut best = (f64::INFINITY, 0u32);
    for (j, &m) in map.iter().enumerate() {
        let d = d2(m);
        if d < best.0 {
            best = (d, j as u32);
        }
    }
    best.1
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

    fn finish(self: Box<Self>) -> StageOutput {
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::progress::CollectingSink;
    use crate::reeb_config::ReebParams;

    fn scene(dir: &Path, frames: usize) -> Scene {
        Scene { name: "s".into(), dir: dir.to_path_buf(), frames: (0..frames).map(|i| dir.join(format!("f{i}.obj"))).collect() }
    }

    fn params(scalar: &str, source: Option<VertexChoice>, sink: Option<VertexChoice>, refs: Option<VertexChoice>) -> ReebParams {
        ReebParams { compute: true, scalar: scalar.into(), source, sink, vertex_ref: refs, ..ReebParams::default() }
    }

    #[test]
    fn every_vertex_option_form_resolves_per_frame() {
        let d = tempfile::tempdir().unwrap();
        let sc = scene(d.path(), 4);
        let mesh = dynmesh_mesh::shapes::icosphere(1, 1.0);
        let last = mesh.n_vertices() as u32 - 1;
        let sink = CollectingSink::default();
        let check = |p: ReebParams, expect: &[(Vec<u32>, Vec<u32>, (u32, u32))]| {
            let stage = ReebStage::new(&sc, &p, d.path(), &sink).unwrap();
            for (i, e) in expect.iter().enumerate() {
                let v = stage.vertices_for(i, &mesh);
                assert_eq!((v.sources, v.refs, v.pair), e.clone(), "{} frame {i}", p.scalar);
            }
        };
        // Defaults: vertex 0; harmonic (0, n−1).
        check(params("geodesic", None, None, None), &[(vec![0], vec![0], (0, last))]);
        // An int for every mesh, and 'mass_center'.
        let mc = dynmesh_reeb::mass_center_vertex(&mesh);
        check(
            params("heat_diffusion", Some(VertexChoice::Every(vec![3])), None, Some(VertexChoice::MassCenter)),
            &[(vec![3], vec![mc], (3, last)), (vec![3], vec![mc], (3, last))],
        );
        // Per-mesh lists with None holes; shorter lists take the default.
        let per = VertexChoice::PerFrame(vec![Some(vec![1]), None, Some(vec![2, 3])]);
        check(
            params("heat_diffusion", Some(per.clone()), None, Some(per)),
            &[
                (vec![1], vec![1], (1, last)),
                (vec![0], vec![0], (0, last)),
                (vec![2, 3], vec![2, 3], (2, 3)),
                (vec![0], vec![0], (0, last)),
            ],
        );
        // harmonic: source_idx + sink_idx for every mesh, or [source, sink] pairs per mesh.
        check(
            params("harmonic", Some(VertexChoice::Every(vec![4])), Some(VertexChoice::Every(vec![7])), None),
            &[(vec![4], vec![0], (4, 7))],
        );
        let pairs = VertexChoice::PerFrame(vec![Some(vec![1, 2]), None]);
        check(params("harmonic", Some(pairs), None, None), &[(vec![1, 2], vec![0], (1, 2)), (vec![0], vec![0], (0, last))]);
    }

    #[test]
    fn precomputed_files_are_read_and_missing_ones_give_the_defaults() {
        let d = tempfile::tempdir().unwrap();
        let sc = scene(d.path(), 2);
        let mesh = dynmesh_mesh::shapes::icosphere(1, 1.0);
        let sink = CollectingSink::default();
        let p = params("geodesic", None, None, Some(VertexChoice::Precomputed));
        let stage = ReebStage::new(&sc, &p, d.path(), &sink).unwrap();
        assert_eq!(stage.vertices_for(1, &mesh).refs, vec![0]);
        assert!(sink.events().iter().any(|e| matches!(e, Event::Log { message, .. } if message.contains("vert_ref_geo.npy not found"))));

        std::fs::create_dir_all(d.path().join("s")).unwrap();
        dynmesh_report::npy::write_npy_i64(&d.path().join("s/vert_ref_geo.npy"), &[2, 2], &[5, 6, 7, 8]).unwrap();
        let stage = ReebStage::new(&sc, &p, d.path(), &sink).unwrap();
        assert_eq!(stage.vertices_for(0, &mesh).refs, vec![5, 6]);
        assert_eq!(stage.vertices_for(1, &mesh).refs, vec![7, 8]);
        // A frame past the file's end takes the default.
        assert_eq!(stage.vertices_for(2, &mesh).refs, vec![0]);
        // heat_diffusion reads sources.npy, not vert_ref_geo.npy.
        let p = params("heat_diffusion", Some(VertexChoice::Precomputed), None, None);
        let stage = ReebStage::new(&sc, &p, d.path(), &sink).unwrap();
        assert_eq!(stage.vertices_for(0, &mesh).sources, vec![0]);
    }

    #[test]
    fn carrying_a_vertex_prefers_an_exact_preimage_then_the_nearest_match() {
        let prev = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]];
        assert_eq!(carry_vertex(1, &[2, 1, 1], &prev), 1);
        // Vertex 1 has no preimage: the next vertex matched nearest to it (vertex 0 or 2, first wins).
        assert_eq!(carry_vertex(1, &[2, 0], &prev), 0);
    }
}
