//! The analyses of a scene's Reeb graphs, run after the frames: the spec's
//! "Time Graph Analysis" (`time_graph_analysis`) and "Graph Similarity
//! Metrics" (`Graph_similarity`).
//!
//! Both read the graphs from `<out>/<scene>/Reeb_Graphs/Reeb_T*.json`, the
//! files the Reeb stage just wrote (or an earlier run, or hand-edited ones:
//! `dynmesh reeb analyze DIR` runs the same code on any folder of graphs).
//!
//! Files:
//! - `<out>/<scene>/Graph_time_analysis/graph_time_analysis.csv` and the
//!   plots `structure.png` (nodes, edges), `distances.png` (Wasserstein,
//!   spectral Laplacian and graph edit distance to the previous frame),
//!   `cycles_diameter.png` (Betti-1, diameter of the largest component);
//! - `<out>/<scene>/Graph_analysis/graph_similarity.csv` and
//!   `graph_similarity.png` (one row per consecutive pair `T0000_T0001`).

use std::path::{Path, PathBuf};

use dynmesh_graph::{GraphMetric, ReebGraph};
use dynmesh_meshio::natural_cmp;
use dynmesh_report::{Column, ColumnKind, Panel, Row, Series, Table};

use crate::config::SceneParams;
use crate::pipeline::StageOutput;
use crate::progress::{Event, LogLevel, Sink};
use crate::scenes::Scene;

/// Result folder of the Reeb stage, where the graphs are.
pub const REEB_DIR: &str = "Reeb_Graphs";
/// Result folder of the time graph analysis.
pub const TIME_DIR: &str = "Graph_time_analysis";
/// Result folder of the graph similarity metrics.
pub const SIMILARITY_DIR: &str = "Graph_analysis";

/// What to run on the graphs of a scene.
pub(crate) struct GraphAnalysis {
    time_analysis: bool,
    similarity: Option<Vec<GraphMetric>>,
}

impl GraphAnalysis {
    /// `None` when neither analysis is requested.
    pub(crate) fn requested(params: &SceneParams) -> Option<Self> {
        let time_analysis = params.reeb.as_ref().is_some_and(|r| r.time_analysis);
        let similarity = params.graph_similarity.as_ref().filter(|g| g.compute).map(|g| {
            g.metrics.iter().filter_map(|n| GraphMetric::from_name(n)).collect::<Vec<_>>()
        });
        (time_analysis || similarity.is_some()).then_some(Self { time_analysis, similarity })
    }

    /// Runs on `<out>/<scene>/Reeb_Graphs/`.
    pub(crate) fn run(&self, scene: &Scene, out_root: &Path, sink: &dyn Sink) -> StageOutput {
        let scene_dir = PathBuf::from(&scene.name);
        let mut out = StageOutput { artifacts: Vec::new(), errors: Vec::new() };
        let graphs = match load_graphs(&out_root.join(&scene_dir).join(REEB_DIR)) {
            Ok(g) => g,
            Err(e) => {
                sink.emit(Event::Log { level: LogLevel::Error, scene: scene.name.clone(), message: e.clone() });
                out.errors.push(e);
                return out;
            }
        };
        let mut jobs: Vec<(&str, PathBuf)> = Vec::new();
        if self.time_analysis {
            jobs.push(("time", scene_dir.join(TIME_DIR)));
        }
        if self.similarity.is_some() {
            jobs.push(("similarity", scene_dir.join(SIMILARITY_DIR)));
        }
        for (job, rel_dir) in jobs {
            let stage = if job == "time" { "Graph_time_analysis" } else { "Graph_similarity" };
            // Progress counts graphs (one per frame), like the per-frame stages.
            let total = graphs.len() as u64;
            sink.emit(Event::StageStarted { scene: scene.name.clone(), stage: stage.into(), total });
            let result = if job == "time" {
                write_time_analysis(&graphs, &out_root.join(&rel_dir))
            } else {
                write_similarity(&graphs, self.similarity.as_deref().unwrap_or(&[]), &out_root.join(&rel_dir))
            };
            match result {
                Ok((names, table)) => {
                    for (i, row) in table.rows.iter().enumerate() {
                        sink.emit(Event::MetricRow {
                            scene: scene.name.clone(),
                            table: stage.into(),
                            frame: row.label.clone(),
                            frame_index: i,
                            columns: table.columns.iter().map(|c| c.name.clone()).collect(),
                            values: row.values.clone(),
                        });
                    }
                    for n in names {
                        let rel = rel_dir.join(n);
                        let kind = if n.ends_with(".png") { "png" } else { "csv" };
                        sink.emit(Event::Artifact { scene: scene.name.clone(), path: rel.clone(), kind: kind.into() });
                        out.artifacts.push(rel);
                    }
                }
                Err(e) => {
                    sink.emit(Event::Log { level: LogLevel::Error, scene: scene.name.clone(), message: e.clone() });
                    out.errors.push(e);
                }
            }
            sink.emit(Event::Progress { scene: scene.name.clone(), stage: stage.into(), done: total, total });
            sink.emit(Event::StageFinished { scene: scene.name.clone(), stage: stage.into() });
        }
        out
    }
}

/// The graphs of a folder: every `*.json`, in natural order, labelled by
/// file stem (`Reeb_T0003`).
pub fn load_graphs(dir: &Path) -> Result<Vec<(String, ReebGraph)>, String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: cannot list the graphs: {e}", dir.display()))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x.eq_ignore_ascii_case("json")))
        .collect();
    files.sort_by(|a, b| natural_cmp(&a.to_string_lossy(), &b.to_string_lossy()));
    if files.is_empty() {
        return Err(format!("{}: no graph files (*.json)", dir.display()));
    }
    files
        .iter()
        .map(|p| {
            let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
            let label = stem.strip_prefix("Reeb_").map(str::to_string).unwrap_or(stem);
            dynmesh_graph::read_json(p).map(|g| (label, g)).map_err(|e| e.to_string())
        })
        .collect()
}

/// Time graph analysis table, CSV and plots in `dir`. Returns the file names
/// written and the table.
pub fn write_time_analysis(graphs: &[(String, ReebGraph)], dir: &Path) -> Result<(Vec<&'static str>, Table), String> {
    let a = dynmesh_graph::time_graph_analysis(graphs);
    let mut columns: Vec<Column> = a.columns.iter().map(|c| Column::new(*c, kind_of(c))).collect();
    columns.push(Column::new("ged_exact", ColumnKind::Bool));
    let mut table = Table::new("frame", columns);
    for (i, label) in a.frames.iter().enumerate() {
        let mut values = a.values.get(i).cloned().unwrap_or_default();
        let exact = match a.ged_methods.get(i).map(String::as_str) {
            Some("exact") => 1.0,
            Some("bipartite") => 0.0,
            _ => f64::NAN,
        };
        values.push(exact);
        table.rows.push(Row::new(label.clone(), values));
    }
    let csv = "graph_time_analysis.csv";
    table.write(&dir.join(csv)).map_err(|e| e.to_string())?;
    let x: Vec<f64> = (0..table.rows.len()).map(|i| i as f64).collect();
    // Sizes and cycles share a scale: one chart each. The three distances do
    // not (edit distance ~100, Wasserstein ~0.01): one panel each.
    let line_plots: [(&'static str, &str, &[&str]); 2] = [
        ("structure.png", "Structural complexity", &["n_nodes", "n_edges"]),
        ("cycles_diameter.png", "Cycles and elongation", &["betti_1", "lcc_diameter"]),
    ];
    let mut written = vec![csv];
    for (file, title, names) in line_plots {
        let series: Vec<Series> = names
            .iter()
            .filter_map(|n| table.column(n).map(|ys| Series::new(*n, x.clone(), ys)))
            .collect();
        dynmesh_report::line_plot(&dir.join(file), title, "frame", "value", &series).map_err(|e| e.to_string())?;
        written.push(file);
    }
    let distances = "distances.png";
    let panels: Vec<Panel> = ["wasserstein_distance", "spectral_laplacian_distance", "graph_edit_distance"]
        .iter()
        .filter_map(|n| table.column(n).map(|ys| Panel::new(*n, ys)))
        .collect();
    dynmesh_report::evolution_summary(&dir.join(distances), "Change from the previous frame", &table.labels(), &panels, &[])
        .map_err(|e| e.to_string())?;
    written.push(distances);
    Ok((written, table))
}

/// Graph similarity table, CSV and plot in `dir`.
pub fn write_similarity(
    graphs: &[(String, ReebGraph)],
    metrics: &[GraphMetric],
    dir: &Path,
) -> Result<(Vec<&'static str>, Table), String> {
    let s = dynmesh_graph::graph_similarity(graphs, metrics);
    let columns: Vec<Column> = s.columns.iter().map(|c| Column::new(*c, ColumnKind::Float)).collect();
    let mut table = Table::new("pair", columns);
    for (label, values) in s.pairs.iter().zip(&s.values) {
        table.rows.push(Row::new(label.clone(), values.clone()));
    }
    let csv = "graph_similarity.csv";
    table.write(&dir.join(csv)).map_err(|e| e.to_string())?;
    // The metrics have their own scales: one panel each.
    let panels: Vec<Panel> =
        table.columns.iter().filter_map(|c| table.column(&c.name).map(|ys| Panel::new(c.name.clone(), ys))).collect();
    let png = "graph_similarity.png";
    dynmesh_report::evolution_summary(&dir.join(png), "Graph similarity of consecutive frames", &table.labels(), &panels, &[])
        .map_err(|e| e.to_string())?;
    Ok((vec![csv, png], table))
}

fn kind_of(column: &str) -> ColumnKind {
    match column {
        "n_nodes" | "n_edges" | "betti_1" | "lcc_diameter" => ColumnKind::Integer,
        _ => ColumnKind::Float,
    }
}
