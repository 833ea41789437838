//! The global metrics of a transition: one row of
//! `global_physical_metrics.csv`.

use dynmesh_report::{Column, Row, Table};

/// Header of the label column of `global_physical_metrics.csv`.
pub const LABEL_HEADER: &str = "transition";
/// Integer column: index of the previous frame `t_{i-1}`.
pub const FRAME_FROM_COLUMN: &str = "frame_from";
/// Integer column: index of the current frame `t_i`.
pub const FRAME_TO_COLUMN: &str = "frame_to";

/// The spec's global metric columns, in CSV order (after the label and the
/// two frame columns).
pub const METRIC_COLUMNS: [&str; 15] = [
    "area_ratio",
    "volume_ratio",
    "mean_speed",
    "max_speed",
    "total_elastic_energy",
    "mean_elastic_energy_density",
    "mean_abs_strain",
    "mean_abs_area_strain",
    "mean_shear_anisotropy",
    "mean_normal_flow",
    "mean_tangential_flow",
    "mean_normal_rotation_deg",
    "mean_abs_curvature_change",
    "p2p_injectivity",
    "collapsed_faces_fraction",
];

/// The label of the transition `from → to`, zero padded like the map files:
/// `T0000_T0001`.
pub fn transition_label(from: usize, to: usize) -> String {
    format!("T{from:04}_T{to:04}")
}

/// Integrated quantities of one transition `t_{i-1} → t_i`.
///
/// Weights and exclusions (a metric whose denominator is zero is NaN):
/// - *vertex means* (`mean_speed`, `mean_normal_flow`, `mean_tangential_flow`,
///   `mean_normal_rotation_deg`, `mean_abs_curvature_change`) are weighted by
///   the barycentric vertex areas of `M_{t_i}`, over the vertices where the
///   field is defined (not NaN);
/// - *face means* (`mean_elastic_energy_density`, `mean_abs_area_strain`,
///   `mean_shear_anisotropy`) are weighted by the reference (pulled-back)
///   triangle areas, over the faces that are not collapsed;
/// - `mean_abs_strain` is weighted by the reference edge lengths over the
///   edges that are not collapsed: `Σ|l_t − l_ref| / Σ l_ref`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlobalMetrics {
    /// Total area of `M_{t_i}` over total area of `M_{t_{i-1}}` (the meshes
    /// themselves, not the map).
    pub area_ratio: f64,
    /// Signed enclosed volume of `M_{t_i}` over that of `M_{t_{i-1}}`
    /// (meaningful for closed meshes; NaN when the previous volume is 0).
    pub volume_ratio: f64,
    /// Area-weighted mean of the vertex speed `‖d‖/dt`, `u / time`.
    pub mean_speed: f64,
    /// Largest vertex speed, `u / time`.
    pub max_speed: f64,
    /// `Σ_f A_ref,f · W_f` over the valid faces, `u²`
    /// (`W = (λ1−1)² + (λ2−1)²`).
    pub total_elastic_energy: f64,
    /// `total_elastic_energy / Σ_f A_ref,f` (dimensionless).
    pub mean_elastic_energy_density: f64,
    /// Reference-length-weighted mean of `|ε|` over the valid edges.
    pub mean_abs_strain: f64,
    /// Reference-area-weighted mean of `|ε_A|` over the valid faces.
    pub mean_abs_area_strain: f64,
    /// Reference-area-weighted mean of `log(λ1/λ2)` over the valid faces.
    pub mean_shear_anisotropy: f64,
    /// Area-weighted mean of the signed normal displacement `d·N`, `u`.
    pub mean_normal_flow: f64,
    /// Area-weighted mean of `‖d − (d·N)N‖`, `u`.
    pub mean_tangential_flow: f64,
    /// Area-weighted mean of the normal rotation, degrees.
    pub mean_normal_rotation_deg: f64,
    /// Area-weighted mean of `|ΔH|`, `u⁻¹`.
    pub mean_abs_curvature_change: f64,
    /// Fraction of the vertices of `M_{t_{i-1}}` that the map reaches
    /// (1 for a bijection).
    pub p2p_injectivity: f64,
    /// Fraction of the faces of `M_{t_i}` excluded from the deformation
    /// measures (collapsed or degenerate reference, or degenerate face).
    pub collapsed_faces_fraction: f64,
}

impl GlobalMetrics {
    /// The values in the order of [`METRIC_COLUMNS`].
    pub fn values(&self) -> [f64; 15] {
        [
            self.area_ratio,
            self.volume_ratio,
            self.mean_speed,
            self.max_speed,
            self.total_elastic_energy,
            self.mean_elastic_energy_density,
            self.mean_abs_strain,
            self.mean_abs_area_strain,
            self.mean_shear_anisotropy,
            self.mean_normal_flow,
            self.mean_tangential_flow,
            self.mean_normal_rotation_deg,
            self.mean_abs_curvature_change,
            self.p2p_injectivity,
            self.collapsed_faces_fraction,
        ]
    }

    /// The metrics from values in the order of [`METRIC_COLUMNS`].
    pub fn from_values(v: [f64; 15]) -> Self {
        GlobalMetrics {
            area_ratio: v[0],
            volume_ratio: v[1],
            mean_speed: v[2],
            max_speed: v[3],
            total_elastic_energy: v[4],
            mean_elastic_energy_density: v[5],
            mean_abs_strain: v[6],
            mean_abs_area_strain: v[7],
            mean_shear_anisotropy: v[8],
            mean_normal_flow: v[9],
            mean_tangential_flow: v[10],
            mean_normal_rotation_deg: v[11],
            mean_abs_curvature_change: v[12],
            p2p_injectivity: v[13],
            collapsed_faces_fraction: v[14],
        }
    }

    /// The value of the metric column `name`, if it is one.
    pub fn get(&self, name: &str) -> Option<f64> {
        let i = METRIC_COLUMNS.iter().position(|c| *c == name)?;
        Some(self.values()[i])
    }
}

/// The table of `global_physical_metrics.csv`: `metrics[k]` is the
/// transition `k → k+1`, labelled `T000k_T000(k+1)`, with the integer columns
/// `frame_from`, `frame_to` and then [`METRIC_COLUMNS`] (floats).
pub fn global_metrics_table(metrics: &[GlobalMetrics]) -> Table {
    let mut columns = vec![
        Column::integer(FRAME_FROM_COLUMN),
        Column::integer(FRAME_TO_COLUMN),
    ];
    columns.extend(METRIC_COLUMNS.iter().map(|c| Column::float(*c)));
    let mut table = Table::new(LABEL_HEADER, columns);
    for (k, m) in metrics.iter().enumerate() {
        let mut values = vec![k as f64, (k + 1) as f64];
        values.extend(m.values());
        table
            .rows
            .push(Row::new(transition_label(k, k + 1), values));
    }
    table
}
