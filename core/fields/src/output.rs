//! The result files: `Physical_fields/frame_0000.npz` …,
//! `global_physical_metrics.csv` and the plots in `Plots/`.

use std::path::{Path, PathBuf};

use dynmesh_mesh::TriMesh;
use dynmesh_report::{
    NpyArray, Panel, Series, evolution_summary, line_plot, read_table, write_npz,
};

use crate::FieldsError;
use crate::metrics::{FRAME_TO_COLUMN, GlobalMetrics, METRIC_COLUMNS, global_metrics_table};
use crate::sequence::{FrameFields, PhysicalSequence};

/// Name of the results folder of a scene (`Results/<scene>/Physical_fields`).
pub const PHYSICAL_FIELDS_DIR: &str = "Physical_fields";
/// File name of the global metrics table.
pub const GLOBAL_METRICS_CSV: &str = "global_physical_metrics.csv";
/// Folder of the plots, next to the CSV.
pub const PLOTS_DIR: &str = "Plots";
/// File name of the all-metrics summary figure in [`PLOTS_DIR`].
pub const SUMMARY_PLOT: &str = "global_physical_metrics.png";

/// File name of the fields of frame `frame`: `frame_0000.npz`.
pub fn frame_file_name(frame: usize) -> String {
    format!("frame_{frame:04}.npz")
}

/// Writes the fields of one frame as an uncompressed `.npz` (what `np.load`
/// reads): `vertices` (n×3 f64), `faces` (m×3 int64, 0-based), `color_transfer`
/// (n×3 f64, RGB in [0, 1]) and every scalar field by its spec name
/// (`velocity`, …, `dilatation_log`; n f64, NaN where undefined).
pub fn write_frame_npz(
    path: &Path,
    mesh: &TriMesh,
    frame: &FrameFields,
) -> Result<(), FieldsError> {
    let n = mesh.n_vertices();
    let check = |field: &str, got: usize| {
        if got == n {
            Ok(())
        } else {
            Err(FieldsError::FieldLength {
                path: path.to_path_buf(),
                field: field.to_string(),
                got,
                expected: n,
            })
        }
    };
    check("color_transfer", frame.color_transfer.len())?;
    let scalars = frame.fields.scalar_fields();
    for (name, values) in &scalars {
        check(name, values.len())?;
    }
    let vertices = NpyArray::F64 {
        shape: vec![n, 3],
        data: mesh.vertices().iter().flatten().copied().collect(),
    };
    let faces = NpyArray::I64 {
        shape: vec![mesh.n_faces(), 3],
        data: mesh
            .faces()
            .iter()
            .flatten()
            .map(|&i| i64::from(i))
            .collect(),
    };
    let colors = NpyArray::F64 {
        shape: vec![n, 3],
        data: frame.color_transfer.iter().flatten().copied().collect(),
    };
    let scalar_arrays: Vec<(&str, NpyArray)> = scalars
        .iter()
        .map(|(name, v)| {
            (
                *name,
                NpyArray::F64 {
                    shape: vec![n],
                    data: v.to_vec(),
                },
            )
        })
        .collect();
    let mut arrays: Vec<(&str, &NpyArray)> = vec![
        ("vertices", &vertices),
        ("faces", &faces),
        ("color_transfer", &colors),
    ];
    arrays.extend(scalar_arrays.iter().map(|(name, a)| (*name, a)));
    write_npz(path, &arrays)?;
    Ok(())
}

/// Writes `global_physical_metrics.csv` (see
/// [`crate::global_metrics_table`]); `metrics[k]` is the transition `k → k+1`.
pub fn write_global_metrics_csv(path: &Path, metrics: &[GlobalMetrics]) -> Result<(), FieldsError> {
    global_metrics_table(metrics).write(path)?;
    Ok(())
}

/// The files written by [`write_physical_fields`].
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PhysicalFiles {
    /// `frame_0000.npz`, … one per frame.
    pub frames: Vec<PathBuf>,
    /// `global_physical_metrics.csv`.
    pub csv: PathBuf,
    /// The PNG figures (empty when not asked for or with no transition).
    pub plots: Vec<PathBuf>,
}

/// Writes the whole `Physical_fields` folder `dir` (created if needed):
/// one `frame_XXXX.npz` per frame, `global_physical_metrics.csv` and, when
/// `plots` is true and there is at least one transition, the figures of
/// [`plot_global_physical_metrics`] in `dir/Plots/`. `meshes[k]` must be
/// the mesh of `sequence.frames[k]`.
pub fn write_physical_fields(
    dir: &Path,
    meshes: &[TriMesh],
    sequence: &PhysicalSequence,
    plots: bool,
) -> Result<PhysicalFiles, FieldsError> {
    if meshes.len() != sequence.frames.len() {
        return Err(FieldsError::FrameCount {
            meshes: meshes.len(),
            frames: sequence.frames.len(),
        });
    }
    let mut files = PhysicalFiles::default();
    for (mesh, frame) in meshes.iter().zip(&sequence.frames) {
        let path = dir.join(frame_file_name(frame.frame));
        write_frame_npz(&path, mesh, frame)?;
        files.frames.push(path);
    }
    let metrics = sequence.global_metrics();
    files.csv = dir.join(GLOBAL_METRICS_CSV);
    write_global_metrics_csv(&files.csv, &metrics)?;
    if plots && !metrics.is_empty() {
        files.plots = plot_global_physical_metrics(&files.csv)?;
    }
    Ok(files)
}

/// One parsed `global_physical_metrics.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct GlobalMetricsCsv {
    /// The transition labels (`T0000_T0001`, …).
    pub labels: Vec<String>,
    /// The `frame_to` column, or `1, 2, …` when the file has none.
    pub frame_to: Vec<f64>,
    /// One row of metrics per transition.
    pub metrics: Vec<GlobalMetrics>,
}

/// Reads a `global_physical_metrics.csv`; every column of
/// [`METRIC_COLUMNS`] must be present (an error names the file and the first
/// missing column). Extra columns are ignored.
pub fn read_global_metrics_csv(path: &Path) -> Result<GlobalMetricsCsv, FieldsError> {
    let table = read_table(path)?;
    let mut columns: Vec<Vec<f64>> = Vec::with_capacity(METRIC_COLUMNS.len());
    for name in METRIC_COLUMNS {
        let col = table
            .column(name)
            .ok_or_else(|| FieldsError::MissingColumn {
                path: path.to_path_buf(),
                column: name.to_string(),
            })?;
        columns.push(col);
    }
    let n = table.rows.len();
    let frame_to = table
        .column(FRAME_TO_COLUMN)
        .unwrap_or_else(|| (1..=n).map(|i| i as f64).collect());
    let metrics = (0..n)
        .map(|r| {
            let mut v = [f64::NAN; 15];
            for (slot, col) in v.iter_mut().zip(&columns) {
                *slot = col[r];
            }
            GlobalMetrics::from_values(v)
        })
        .collect();
    Ok(GlobalMetricsCsv {
        labels: table.labels(),
        frame_to,
        metrics,
    })
}

/// Reads a `global_physical_metrics.csv` back and draws its figures in a
/// `Plots/` folder next to it: one `<metric>.png` per column of
/// [`METRIC_COLUMNS`] (the metric against the index of the transition's
/// current frame) and `global_physical_metrics.png`, all metrics as panels of
/// one figure. Returns the paths written (the summary first). A missing
/// column is an error naming the file and the column; a file without rows is
/// [`FieldsError::NoRows`].
pub fn plot_global_physical_metrics(csv_path: &Path) -> Result<Vec<PathBuf>, FieldsError> {
    let csv = read_global_metrics_csv(csv_path)?;
    if csv.metrics.is_empty() {
        return Err(FieldsError::NoRows {
            path: csv_path.to_path_buf(),
        });
    }
    let dir = csv_path
        .parent()
        .map_or_else(|| PathBuf::from(PLOTS_DIR), |p| p.join(PLOTS_DIR));
    let columns: Vec<Vec<f64>> = (0..METRIC_COLUMNS.len())
        .map(|k| csv.metrics.iter().map(|m| m.values()[k]).collect())
        .collect();
    let mut written = Vec::with_capacity(METRIC_COLUMNS.len() + 1);
    let summary = dir.join(SUMMARY_PLOT);
    let panels: Vec<Panel> = METRIC_COLUMNS
        .iter()
        .zip(&columns)
        .map(|(name, c)| Panel::new(*name, c.clone()))
        .collect();
    evolution_summary(
        &summary,
        "Global physical metrics per transition",
        &csv.labels,
        &panels,
        &[],
    )?;
    written.push(summary);
    for (name, ys) in METRIC_COLUMNS.iter().zip(columns) {
        let path = dir.join(format!("{name}.png"));
        line_plot(
            &path,
            name,
            "frame (transition t-1 → t)",
            name,
            &[Series::new(*name, csv.frame_to.clone(), ys)],
        )?;
        written.push(path);
    }
    Ok(written)
}
