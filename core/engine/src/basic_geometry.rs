//! The spec's "Global Geometry" pipeline for one scene:
//! `<out>/<scene>/Basic_Geometry/features_computed.csv` (one row per frame,
//! first column `frame` = file name) and `mesh_evolution_summary.png`.
//!
//! Frames are read and measured in parallel; rows are released in frame
//! order as soon as every earlier frame is done, because `cm_displacement`
//! needs the previous frame's centre. A frame that cannot be read is logged
//! and left out of the table (the frame after it gets `cm_displacement` NaN);
//! the other frames are kept.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use dynmesh_mesh::{GlobalGeometry, Metric, TriMesh, global_geometry};
use dynmesh_report::{Column, ColumnKind, Panel, Row as TableRow, Table};

use crate::config::BasicGeometryParams;
use crate::pipeline::{FrameStage, StageOutput};
use crate::progress::{Event, LogLevel, Sink};
use crate::scenes::Scene;

/// Name of the stage and of its result table.
pub const STAGE: &str = "Basic_Geometry";
/// The table's file name.
pub const CSV_NAME: &str = "features_computed.csv";
/// The plot's file name.
pub const PLOT_NAME: &str = "mesh_evolution_summary.png";

/// Columns whose values come from the divergence-theorem volume: frames that
/// are not watertight get a red cross on these panels.
const VOLUME_BASED: &[&str] = &["volume", "sphericity", "convexity", "surface_to_volume"];

/// One measured frame, ready to become a row.
struct Measured {
    geometry: GlobalGeometry,
    center: [f64; 3],
    watertight: bool,
}

/// A finished row of the table.
struct Row {
    frame: String,
    index: usize,
    columns: Vec<(&'static str, f64)>,
    watertight: bool,
}

/// Releases rows in frame order.
struct Release {
    slots: Vec<Option<Result<Measured, String>>>,
    next: usize,
    rows: Vec<Row>,
}

impl Release {
    /// Emits every row whose predecessors are all finished.
    fn drain(&mut self, scene: &Scene, metrics: &[Metric], sink: &dyn Sink, until_gap: bool) {
        while self.next < self.slots.len() {
            let i = self.next;
            let ready = self.slots[i].is_some();
            if !ready && until_gap {
                break;
            }
            self.next += 1;
            let Some(Ok(m)) = &self.slots[i] else { continue };
            let previous = if i == 0 {
                None
            } else {
                match &self.slots[i - 1] {
                    Some(Ok(p)) => Some(Some(p.center)),
                    _ => Some(None), // the previous frame is missing: displacement unknown
                }
            };
            let mut columns = m.geometry.columns(metrics, previous.flatten());
            if previous == Some(None) {
                for (name, v) in columns.iter_mut() {
                    if *name == "cm_displacement" {
                        *v = f64::NAN;
                    }
                }
            }
            let row = Row { frame: scene.frame_name(i), index: i, columns, watertight: m.watertight };
            sink.emit(Event::MetricRow {
                scene: scene.name.clone(),
                table: STAGE.to_string(),
                frame: row.frame.clone(),
                frame_index: row.index,
                columns: row.columns.iter().map(|(n, _)| n.to_string()).collect(),
                values: row.columns.iter().map(|(_, v)| *v).collect(),
            });
            self.rows.push(row);
        }
    }
}

/// The stage for one scene: measures frames as they arrive, writes the
/// table (and plot) at the end.
pub(crate) struct BasicGeometryStage<'a> {
    scene: &'a Scene,
    params: &'a BasicGeometryParams,
    out_root: &'a Path,
    sink: &'a dyn Sink,
    release: Mutex<Release>,
}

impl<'a> BasicGeometryStage<'a> {
    pub(crate) fn new(scene: &'a Scene, params: &'a BasicGeometryParams, out_root: &'a Path, sink: &'a dyn Sink) -> Self {
        let release = Mutex::new(Release { slots: (0..scene.frames.len()).map(|_| None).collect(), next: 0, rows: Vec::new() });
        Self { scene, params, out_root, sink, release }
    }
}

impl FrameStage for BasicGeometryStage<'_> {
    fn name(&self) -> &'static str {
        STAGE
    }

    fn on_frame(&self, i: usize, mesh: Result<&TriMesh, &str>) {
        let result = mesh.map_err(str::to_string).map(|mesh| {
            let geometry = global_geometry(mesh, &self.params.metrics);
            Measured { center: geometry.center, watertight: geometry.is_watertight, geometry }
        });
        let mut r = match self.release.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        if let Some(slot) = r.slots.get_mut(i) {
            *slot = Some(result);
        }
        r.drain(self.scene, &self.params.metrics, self.sink, true);
    }

    fn finish(self: Box<Self>) -> StageOutput {
        let (scene, sink) = (self.scene, self.sink);
        let mut release = match self.release.into_inner() {
            Ok(r) => r,
            Err(p) => p.into_inner(),
        };
        release.drain(scene, &self.params.metrics, sink, false);
        let mut errors = Vec::new();
        let mut artifacts = Vec::new();
        let rel_dir = PathBuf::from(&scene.name).join(STAGE);
        let dir = self.out_root.join(&rel_dir);
        if release.rows.is_empty() {
            errors.push(format!("{}: no frame could be measured; no table written", scene.name));
        } else {
            match write_outputs(&release.rows, self.params.plot, &dir) {
                Ok(written) => {
                    for name in written {
                        let rel = rel_dir.join(name);
                        let kind = if name.ends_with(".png") { "png" } else { "csv" };
                        sink.emit(Event::Artifact { scene: scene.name.clone(), path: rel.clone(), kind: kind.into() });
                        artifacts.push(rel);
                    }
                }
                Err(e) => {
                    sink.emit(Event::Log { level: LogLevel::Error, scene: scene.name.clone(), message: e.clone() });
                    errors.push(e);
                }
            }
        }
        StageOutput { artifacts, errors }
    }
}

/// How a column is written in the CSV.
fn kind_of(column: &str) -> ColumnKind {
    match column {
        "n_vertices" | "n_faces" | "euler_number" | "n_boundary_edges" | "n_components" => ColumnKind::Integer,
        "is_watertight" => ColumnKind::Bool,
        _ => ColumnKind::Float,
    }
}

/// Writes the table (and the plot); returns the file names written.
fn write_outputs(rows: &[Row], plot: bool, dir: &Path) -> Result<Vec<&'static str>, String> {
    let names: Vec<&'static str> = match rows.first() {
        Some(r) => r.columns.iter().map(|(n, _)| *n).collect(),
        None => Vec::new(),
    };
    let mut table = Table::new("frame", names.iter().map(|n| Column::new(*n, kind_of(n))).collect());
    table.rows = rows.iter().map(|r| TableRow::new(r.frame.clone(), r.columns.iter().map(|(_, v)| *v).collect())).collect();
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create the folder: {e}", dir.display()))?;
    table.write(&dir.join(CSV_NAME)).map_err(|e| e.to_string())?;
    let mut written = vec![CSV_NAME];
    if plot {
        let frames: Vec<String> = rows.iter().map(|r| r.frame.clone()).collect();
        let invalid: Vec<bool> = rows.iter().map(|r| !r.watertight).collect();
        let panels: Vec<Panel> = names
            .iter()
            .enumerate()
            .map(|(c, name)| {
                Panel::new(*name, rows.iter().map(|r| r.columns[c].1).collect()).mark_invalid(VOLUME_BASED.contains(name))
            })
            .collect();
        dynmesh_report::evolution_summary(&dir.join(PLOT_NAME), "Global geometry over time", &frames, &panels, &invalid)
            .map_err(|e| e.to_string())?;
        written.push(PLOT_NAME);
    }
    Ok(written)
}
