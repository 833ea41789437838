//! Time graph analysis (the spec's "Time Graph Analysis"): per-frame size and
//! topology, and distances between consecutive frames.

use crate::ged::graph_edit_distance;
use crate::graph::ReebGraph;
use crate::spectral::{laplacian_spectrum, spectrum_distance};
use crate::structure::{lcc_diameter, wasserstein_1d};

/// The numeric columns of [`TimeAnalysis::values`], in order. The CSV is
/// `frame, <these>, ged_method`.
pub const TIME_COLUMNS: [&str; 7] = [
    "n_nodes",
    "n_edges",
    "betti_1",
    "lcc_diameter",
    "wasserstein_distance",
    "spectral_laplacian_distance",
    "graph_edit_distance",
];

/// One row per frame.
///
/// * `n_nodes`, `n_edges`: counts (parallel edges counted);
/// * `betti_1`: `E − V + C` (independent cycles, parallel edges count);
/// * `lcc_diameter`: hops of the longest shortest path in the largest
///   connected component (ties: the component with the smallest node index;
///   0 for an empty graph) — [`crate::lcc_diameter`];
/// * against the previous frame (NaN on the first row):
///   * `wasserstein_distance`: exact 1-D W1 between the two distributions of
///     node levels `f_value`, each node weighing `1/n_nodes`
///     ([`crate::wasserstein_1d`]); `f_value` units; NaN if one graph is
///     empty;
///   * `spectral_laplacian_distance`: [`crate::spectral_laplacian_distance`];
///   * `graph_edit_distance`: [`crate::graph_edit_distance`] (exact when both
///     graphs have ≤ 10 nodes, else the bipartite upper bound); its method is
///     in `ged_methods` (`"exact"`, `"bipartite"`; `""` on the first row).
///
/// A frame with an empty graph: W1 NaN, spectral distance = the norm of the
/// other spectrum (zero padding), GED = nodes + edges of the other graph.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeAnalysis {
    /// Frame labels, as given (the CSV's `frame` column).
    pub frames: Vec<String>,
    /// [`TIME_COLUMNS`].
    pub columns: Vec<&'static str>,
    /// `values[row][column]`.
    pub values: Vec<Vec<f64>>,
    /// The `ged_method` column.
    pub ged_methods: Vec<String>,
}

/// Analyses `graphs` (`(frame label, graph)`, in time order).
pub fn time_graph_analysis(graphs: &[(String, ReebGraph)]) -> TimeAnalysis {
    let mut t = TimeAnalysis {
        frames: Vec::with_capacity(graphs.len()),
        columns: TIME_COLUMNS.to_vec(),
        values: Vec::with_capacity(graphs.len()),
        ged_methods: Vec::with_capacity(graphs.len()),
    };
    // Each frame's spectrum is used by two rows: compute it once.
    let spectra: Vec<Vec<f64>> = graphs.iter().map(|(_, g)| laplacian_spectrum(g)).collect();
    for (i, (label, g)) in graphs.iter().enumerate() {
        let mut row = vec![
            g.n_nodes() as f64,
            g.n_edges() as f64,
            g.betti_1() as f64,
            lcc_diameter(g) as f64,
        ];
        if i == 0 {
            row.extend([f64::NAN; 3]);
            t.ged_methods.push(String::new());
        } else {
            let prev = &graphs[i - 1].1;
            let levels = |g: &ReebGraph| g.nodes.iter().map(|n| n.f_value).collect::<Vec<_>>();
            let ged = graph_edit_distance(prev, g);
            row.push(wasserstein_1d(&levels(prev), &levels(g)));
            row.push(spectrum_distance(&spectra[i - 1], &spectra[i]));
            row.push(ged.distance);
            t.ged_methods.push(ged.method.as_str().to_string());
        }
        t.frames.push(label.clone());
        t.values.push(row);
    }
    t
}
