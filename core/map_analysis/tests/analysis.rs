#![allow(clippy::unwrap_used)]

use std::path::Path;

use dynmesh_map_analysis::{
    AnalysisError, DIAGONAL_DIR, ISOMETRIC_DIR, Matrix, diagonal_analysis, diagonality,
    isometric_analysis, pair_label, similarity,
};
use dynmesh_report::read_table;

/// A near-diagonal signed `k2 × k1` map whose off-diagonal spread grows with `t`.
fn sample_map(k2: usize, k1: usize, t: usize) -> Matrix {
    let width = 0.6 + 0.4 * t as f64;
    let mut data = Vec::with_capacity(k2 * k1);
    for i in 0..k2 {
        for j in 0..k1 {
            let d = i as f64 - j as f64;
            let sign = [-1.0, 1.0, 1.0][(i + j + t) % 3];
            data.push(sign * (-d * d / (2.0 * width * width)).exp());
        }
    }
    Matrix::new(k2, k1, data).unwrap()
}

fn sequence() -> Vec<(String, Matrix)> {
    // ZoomOut-like growing sizes for the last maps.
    let sizes = [(10, 10), (10, 10), (10, 10), (12, 11), (30, 30)];
    sizes
        .iter()
        .enumerate()
        .map(|(t, &(k2, k1))| (pair_label(t, t + 1), sample_map(k2, k1, t)))
        .collect()
}

fn decode_png(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", path.display());
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    // Not a blank image.
    let data = &buf[..info.buffer_size()];
    assert!(data.iter().any(|b| *b < 200), "{} is blank", path.display());
    (info.width, info.height)
}

#[test]
fn diagonal_analysis_writes_heatmaps_csvs_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let maps = sequence();
    let report = diagonal_analysis(dir.path(), &maps).unwrap();
    let out = dir.path().join(DIAGONAL_DIR);
    for (label, _) in &maps {
        let (w, h) = decode_png(&out.join(format!("{label}.png")));
        assert_eq!((w, h), (1100, 900));
    }
    decode_png(&out.join("diagonal_metrics.png"));
    decode_png(&out.join("cdf_bandwidth.png"));
    assert_eq!(report.files.len(), maps.len() + 4);
    assert!(report.files.iter().all(|f| f.exists()));

    let t = read_table(&out.join("diagonal_metrics.csv")).unwrap();
    assert_eq!(t.label_header, "pair");
    let names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "k2",
            "k1",
            "moment_of_inertia",
            "exponential_decay",
            "diagonal_energy",
            "bandwidth_90",
            "bandwidth_95",
            "bandwidth_99"
        ]
    );
    assert_eq!(
        t.labels(),
        maps.iter().map(|m| m.0.clone()).collect::<Vec<_>>()
    );
    assert_eq!(t.column("k2").unwrap(), vec![10.0, 10.0, 10.0, 12.0, 30.0]);
    assert_eq!(t.column("k1").unwrap(), vec![10.0, 10.0, 10.0, 11.0, 30.0]);
    let mi = t.column("moment_of_inertia").unwrap();
    for ((_, c), (row_mi, m)) in maps.iter().zip(mi.iter().zip(&report.metrics)) {
        let m = m.as_ref().unwrap();
        assert_eq!(*row_mi, m.moment_of_inertia);
        assert_eq!(*m, diagonality(c).unwrap());
    }
    // The spread grows with t: ED falls (same size for the first three).
    let ed = t.column("exponential_decay").unwrap();
    assert!(ed[0] > ed[1] && ed[1] > ed[2]);

    let cdf = read_table(&out.join("cdf_bandwidth.csv")).unwrap();
    assert_eq!(cdf.label_header, "k");
    assert_eq!(cdf.rows.len(), 30);
    assert_eq!(cdf.labels()[..3], ["0", "1", "2"]);
    let first = cdf.column(&maps[0].0).unwrap();
    assert_eq!(first[..10], report.metrics[0].as_ref().unwrap().cdf[..]);
    // Beyond its own d_max a smaller map's band holds all the energy.
    assert!(first[10..].iter().all(|v| *v == 1.0));
}

#[test]
fn zero_map_gets_a_nan_row_and_bad_labels_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let maps = vec![
        ("a".to_string(), Matrix::identity(4).unwrap()),
        ("z".to_string(), Matrix::new(4, 4, vec![0.0; 16]).unwrap()),
    ];
    let report = diagonal_analysis(dir.path(), &maps).unwrap();
    assert!(report.metrics[1].is_none());
    let t = read_table(&dir.path().join(DIAGONAL_DIR).join("diagonal_metrics.csv")).unwrap();
    assert!(t.column("moment_of_inertia").unwrap()[1].is_nan());
    assert_eq!(t.column("k2").unwrap()[1], 4.0);
    assert_eq!(t.column("moment_of_inertia").unwrap()[0], 1.0);
    decode_png(&dir.path().join(DIAGONAL_DIR).join("z.png"));

    let other = tempfile::tempdir().unwrap();
    for bad in ["../escape", "", "a/b"] {
        let maps = vec![(bad.to_string(), Matrix::identity(2).unwrap())];
        assert!(matches!(
            diagonal_analysis(other.path(), &maps),
            Err(AnalysisError::Label { .. })
        ));
        assert!(matches!(
            isometric_analysis(other.path(), &maps),
            Err(AnalysisError::Label { .. })
        ));
    }
    let dup = vec![
        ("x", Matrix::identity(2).unwrap()),
        ("x", Matrix::identity(2).unwrap()),
    ];
    assert!(diagonal_analysis(other.path(), &dup).is_err());
    assert_eq!(std::fs::read_dir(other.path()).unwrap().count(), 0);
}

#[test]
fn empty_sequence_writes_headers_only() {
    let dir = tempfile::tempdir().unwrap();
    let none: Vec<(String, Matrix)> = Vec::new();
    let r = diagonal_analysis(dir.path(), &none).unwrap();
    assert_eq!(r.files.len(), 2);
    let t = read_table(&dir.path().join(DIAGONAL_DIR).join("diagonal_metrics.csv")).unwrap();
    assert!(t.rows.is_empty());
    let one = vec![("a", Matrix::identity(3).unwrap())];
    let r = isometric_analysis(dir.path(), &one).unwrap();
    assert!(r.comparisons.is_empty());
    assert_eq!(r.files.len(), 1);
}

#[test]
fn isometric_analysis_compares_consecutive_maps() {
    let dir = tempfile::tempdir().unwrap();
    let maps = sequence();
    let report = isometric_analysis(dir.path(), &maps).unwrap();
    let out = dir.path().join(ISOMETRIC_DIR);
    decode_png(&out.join("heatmap_similarity.png"));
    let t = read_table(&out.join("heatmap_similarity.csv")).unwrap();
    assert_eq!(t.label_header, "comparison");
    let names: Vec<&str> = t.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "map_a",
            "map_b",
            "block_rows",
            "block_cols",
            "jensen_shannon",
            "pearson",
            "spearman",
            "l1",
            "l2"
        ]
    );
    assert_eq!(t.rows.len(), maps.len() - 1);
    assert_eq!(t.labels()[0], "FMC_T0000_T0001 vs FMC_T0001_T0002");
    assert_eq!(t.column("map_a").unwrap(), vec![0.0, 1.0, 2.0, 3.0]);
    assert_eq!(t.column("map_b").unwrap(), vec![1.0, 2.0, 3.0, 4.0]);
    // 10×10 vs 12×11 → 10×10; 12×11 vs 30×30 → 12×11.
    assert_eq!(
        t.column("block_rows").unwrap(),
        vec![10.0, 10.0, 10.0, 12.0]
    );
    assert_eq!(
        t.column("block_cols").unwrap(),
        vec![10.0, 10.0, 10.0, 11.0]
    );
    for (k, c) in report.comparisons.iter().enumerate() {
        assert_eq!(c.similarity, similarity(&maps[k].1, &maps[k + 1].1));
        let s = c.similarity;
        assert!((0.0..=1.0).contains(&s.jensen_shannon));
        assert!((-1.0..=1.0).contains(&s.pearson) && (-1.0..=1.0).contains(&s.spearman));
        assert!(s.l1 >= s.l2 && s.l2 > 0.0);
        assert_eq!(t.rows[k].values[4], s.jensen_shannon);
    }
}

#[test]
fn write_samples_when_asked() {
    let Ok(dir) = std::env::var("DYNMESH_MAP_ANALYSIS_SAMPLES") else {
        return;
    };
    let maps = sequence();
    diagonal_analysis(Path::new(&dir), &maps).unwrap();
    isometric_analysis(Path::new(&dir), &maps).unwrap();
}
