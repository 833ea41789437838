#![allow(clippy::unwrap_used)]

use std::path::Path;

use dynmesh_report::plot::{BACKGROUND, SummaryLayout};
use dynmesh_report::{
    Column, ColumnKind, Panel, ReportError, Row, Series, Table, evolution_summary, line_plot,
    read_table, write_table,
};

struct Image {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Image {
    fn pixel(&self, x: u32, y: u32) -> (u8, u8, u8) {
        let i = ((y * self.width + x) * 3) as usize;
        (self.rgb[i], self.rgb[i + 1], self.rgb[i + 2])
    }
    fn count(&self, rect: (u32, u32, u32, u32), f: impl Fn((u8, u8, u8)) -> bool) -> usize {
        let mut n = 0;
        for y in rect.1..rect.3.min(self.height) {
            for x in rect.0..rect.2.min(self.width) {
                if f(self.pixel(x, y)) {
                    n += 1;
                }
            }
        }
        n
    }
}

fn decode_png(path: &Path) -> Image {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let rgb = match info.color_type {
        png::ColorType::Rgb => buf[..info.buffer_size()].to_vec(),
        png::ColorType::Rgba => buf[..info.buffer_size()]
            .chunks(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect(),
        other => panic!("unexpected colour type {other:?}"),
    };
    Image {
        width: info.width,
        height: info.height,
        rgb,
    }
}

fn is_red((r, g, b): (u8, u8, u8)) -> bool {
    r > 200 && g < 60 && b < 60
}

fn not_background(p: (u8, u8, u8)) -> bool {
    p != (BACKGROUND.0, BACKGROUND.1, BACKGROUND.2)
}

fn frames(n: usize) -> Vec<String> {
    (0..n).map(|i| format!("model_{i}.obj")).collect()
}

fn sample_panels(n: usize) -> Vec<Panel> {
    let t: Vec<f64> = (0..n).map(|i| i as f64).collect();
    vec![
        Panel::new("n_vertices", vec![3000.0; n]),
        Panel::new("area", t.iter().map(|x| 1.0 + 0.1 * x.sin()).collect()),
        Panel::new("volume", t.iter().map(|x| 0.5 + 0.01 * x).collect()).mark_invalid(true),
        Panel::new(
            "sphericity",
            t.iter().map(|x| 0.8 - 0.001 * x * x).collect(),
        )
        .mark_invalid(true),
        Panel::new(
            "genus",
            t.iter()
                .map(|x| if *x as usize == 2 { f64::NAN } else { 0.0 })
                .collect(),
        ),
        Panel::new(
            "center_mass",
            t.iter()
                .map(|x| if *x == 0.0 { f64::NAN } else { 1e-4 * x })
                .collect(),
        ),
        Panel::new(
            "willmore_energy",
            t.iter().map(|x| 12.566 + 3.0 * x).collect(),
        ),
    ]
}

#[test]
fn csv_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir
        .path()
        .join("Results/scene1/Basic_Geometry/features_computed.csv");
    let columns = vec![
        Column::integer("n_vertices"),
        Column::float("volume"),
        Column::boolean("is_watertight"),
        Column::integer("genus"),
        Column::float("tiny"),
    ];
    let rows = vec![
        Row::new("model_0.obj", vec![3000.0, 0.1 + 0.2, 1.0, 0.0, 1e-300]),
        Row::new(
            "weird, \"name\".obj",
            vec![2998.0, 1.0, 0.0, f64::NAN, -1e20],
        ),
        Row::new(" spaced ", vec![5.0, f64::NAN, 1.0, 2.0, f64::INFINITY]),
    ];
    write_table(&path, "frame", &columns, &rows).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "frame,n_vertices,volume,is_watertight,genus,tiny");
    assert_eq!(
        lines[1],
        "model_0.obj,3000,0.30000000000000004,True,0,1e-300"
    );
    assert_eq!(
        lines[2],
        "\"weird, \"\"name\"\".obj\",2998,1.0,False,nan,-1e20"
    );
    assert_eq!(lines[3], "\" spaced \",5,nan,True,2,inf");

    let table = read_table(&path).unwrap();
    assert_eq!(table.label_header, "frame");
    assert_eq!(table.columns, columns);
    assert_eq!(table.rows.len(), 3);
    for (a, b) in table.rows.iter().zip(&rows) {
        assert_eq!(a.label, b.label);
        for (x, y) in a.values.iter().zip(&b.values) {
            assert!(x == y || (x.is_nan() && y.is_nan()), "{x} vs {y}");
        }
    }
    assert_eq!(
        table.column("n_vertices").unwrap(),
        vec![3000.0, 2998.0, 5.0]
    );
    assert_eq!(table.labels()[1], "weird, \"name\".obj");

    // Table::write writes the same text.
    let again = dir.path().join("again.csv");
    table.write(&again).unwrap();
    assert_eq!(std::fs::read_to_string(&again).unwrap(), text);
}

#[test]
fn csv_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.csv");
    let err = write_table(
        &path,
        "frame",
        &[Column::float("a")],
        &[Row::new("x", vec![])],
    )
    .unwrap_err();
    assert!(matches!(err, ReportError::Invalid { .. }));
    assert!(err.to_string().contains("bad.csv"), "{err}");

    std::fs::write(&path, "frame,a\nx,1.0\ny,abc\n").unwrap();
    let err = read_table(&path).unwrap_err();
    assert!(matches!(err, ReportError::Parse { line: 3, .. }), "{err:?}");
    assert!(err.to_string().contains("bad.csv"));

    std::fs::write(&path, "frame,a\nx,1.0,2.0\n").unwrap();
    assert!(read_table(&path).is_err());

    let missing = dir.path().join("missing.csv");
    let err = read_table(&missing).unwrap_err();
    assert!(matches!(err, ReportError::Io { .. }));
    assert_eq!(err.path(), missing);
}

#[test]
fn csv_reads_pandas_style_and_infers_kinds() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.csv");
    std::fs::write(
        &path,
        "frame,a,b,c,d\r\nf0,1,1.5,True,NaN\r\nf1,2,2,False,\r\n",
    )
    .unwrap();
    let t = read_table(&path).unwrap();
    let kinds: Vec<ColumnKind> = t.columns.iter().map(|c| c.kind).collect();
    assert_eq!(
        kinds,
        vec![
            ColumnKind::Integer,
            ColumnKind::Float,
            ColumnKind::Bool,
            ColumnKind::Float
        ]
    );
    assert_eq!(t.rows[1].values[2], 0.0);
    assert!(t.rows[1].values[3].is_nan());
    let empty = Table::new("frame", vec![Column::float("x")]);
    let p2 = dir.path().join("empty.csv");
    empty.write(&p2).unwrap();
    assert_eq!(read_table(&p2).unwrap(), empty);
}

#[test]
fn summary_plot_is_a_png_with_every_panel_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir
        .path()
        .join("out/Basic_Geometry/mesh_evolution_summary.png");
    let n = 12;
    let panels = sample_panels(n);
    let mut invalid = vec![false; n];
    invalid[3] = true;
    invalid[7] = true;
    evolution_summary(
        &path,
        "scene1: mesh evolution summary",
        &frames(n),
        &panels,
        &invalid,
    )
    .unwrap();
    let img = decode_png(&path);
    let layout = SummaryLayout::for_panels(panels.len());
    assert_eq!((img.width, img.height), (layout.width, layout.height));
    for i in 0..panels.len() {
        let rect = layout.panel_rect(i);
        let drawn = img.count(rect, not_background);
        assert!(drawn > 2000, "panel {i} looks empty ({drawn} pixels)");
    }
    // Red only in the volume-based panels (and the header's legend cross).
    for (i, p) in panels.iter().enumerate() {
        let red = img.count(layout.panel_rect(i), is_red);
        if p.mark_invalid {
            assert!(
                red > 20,
                "panel {} should have red crosses ({red})",
                p.title
            );
        } else {
            assert_eq!(red, 0, "panel {} should have no red", p.title);
        }
    }
    // Unused grid cell stays blank.
    let blank = layout.panel_rect(panels.len());
    assert_eq!(img.count(blank, not_background), 0);
}

#[test]
fn no_red_when_no_frame_is_invalid() {
    let dir = tempfile::tempdir().unwrap();
    let n = 6;
    let panels = sample_panels(n);
    for invalid in [vec![], vec![false; n]] {
        let path = dir.path().join("clean.png");
        evolution_summary(&path, "clean", &frames(n), &panels, &invalid).unwrap();
        let img = decode_png(&path);
        let red = img.count((0, 0, img.width, img.height), |p| {
            let (r, g, b) = p;
            r > 200 && g < 60 && b < 60
        });
        // Only the legend cross in the header.
        let header = SummaryLayout::for_panels(panels.len()).header_height;
        let red_panels = img.count((0, header, img.width, img.height), is_red);
        assert_eq!(red_panels, 0);
        assert!(red > 0, "legend cross expected in the header");
    }
}

#[test]
fn nan_only_constant_and_single_frame_panels_do_not_fail() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nan.png");
    let panels = vec![
        Panel::new("genus", vec![f64::NAN; 4]).mark_invalid(true),
        Panel::new("zero", vec![0.0; 4]),
        Panel::new("const", vec![-7.25; 4]),
    ];
    evolution_summary(
        &path,
        "nan",
        &frames(4),
        &panels,
        &[true, true, false, true],
    )
    .unwrap();
    let img = decode_png(&path);
    assert_eq!(img.width, 3 * SummaryLayout::PANEL_WIDTH);

    let one = dir.path().join("one.png");
    evolution_summary(
        &one,
        "one",
        &frames(1),
        &[Panel::new("area", vec![1.0])],
        &[],
    )
    .unwrap();
    decode_png(&one);

    let none = dir.path().join("none.png");
    evolution_summary(&none, "none", &[], &[], &[]).unwrap();
    decode_png(&none);
}

#[test]
fn summary_rejects_mismatched_lengths_and_bad_names() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");
    let err =
        evolution_summary(&path, "t", &frames(3), &[Panel::new("a", vec![1.0])], &[]).unwrap_err();
    assert!(
        err.to_string().contains("x.png") && err.to_string().contains("\"a\""),
        "{err}"
    );
    let err = evolution_summary(&path, "t", &frames(3), &[], &[true]).unwrap_err();
    assert!(matches!(err, ReportError::Invalid { .. }));
    let err = evolution_summary(&dir.path().join("x.jpg"), "t", &[], &[], &[]).unwrap_err();
    assert!(err.to_string().contains(".png"));
}

#[test]
fn line_plot_draws_series() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sub/line.png");
    let xs: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    let series = vec![
        Series::new("sin", xs.clone(), xs.iter().map(|x| x.sin()).collect()),
        Series::new(
            "cos (gap)",
            xs.clone(),
            xs.iter()
                .enumerate()
                .map(|(i, x)| if i == 20 { f64::NAN } else { x.cos() })
                .collect(),
        ),
    ];
    line_plot(&path, "Two series", "t", "value", &series).unwrap();
    let img = decode_png(&path);
    assert_eq!((img.width, img.height), (1200, 800));
    assert!(
        img.count((0, 0, 1200, 800), |(r, g, b)| r == 31
            && g == 119
            && b == 180)
            > 100
    );
    assert!(
        img.count((0, 0, 1200, 800), |(r, g, b)| r == 255
            && g == 127
            && b == 14)
            > 100
    );
    assert!(
        line_plot(
            &path,
            "bad",
            "x",
            "y",
            &[Series::new("s", vec![1.0], vec![])]
        )
        .is_err()
    );
    line_plot(&dir.path().join("empty.png"), "empty", "x", "y", &[]).unwrap();
}

/// Writes sample figures to $DYNMESH_REPORT_SAMPLES (for looking at them).
#[test]
fn write_samples_when_asked() {
    let Ok(dir) = std::env::var("DYNMESH_REPORT_SAMPLES") else {
        return;
    };
    let dir = Path::new(&dir);
    let n = 30;
    let mut panels = sample_panels(n);
    for k in 0..20 {
        let v: Vec<f64> = (0..n)
            .map(|i| (k as f64 + 1.0) * (i as f64 * 0.3).cos())
            .collect();
        panels.push(Panel::new(format!("metric_{k}"), v).mark_invalid(k == 0));
    }
    let mut invalid = vec![false; n];
    invalid[4] = true;
    invalid[17] = true;
    evolution_summary(
        &dir.join("mesh_evolution_summary.png"),
        "scene1 \u{2014} Basic_Geometry: mesh evolution summary",
        &frames(n),
        &panels,
        &invalid,
    )
    .unwrap();
    let panels = sample_panels(6);
    evolution_summary(
        &dir.join("small_summary.png"),
        "scene1 \u{2014} Basic_Geometry",
        &frames(6),
        &panels[..4],
        &[false, false, true, false, false, false],
    )
    .unwrap();
    let xs: Vec<f64> = (0..50).map(|i| i as f64 * 0.1).collect();
    line_plot(
        &dir.join("line.png"),
        "Two series",
        "t",
        "value",
        &[
            Series::new("sin", xs.clone(), xs.iter().map(|x| x.sin()).collect()),
            Series::new("cos", xs.clone(), xs.iter().map(|x| x.cos()).collect()),
        ],
    )
    .unwrap();
}

/// Plots a features_computed.csv given in $DYNMESH_REPORT_SAMPLE_CSV (as the
/// engine would) into $DYNMESH_REPORT_SAMPLES/from_csv.png.
#[test]
fn plot_sample_csv_when_asked() {
    let (Ok(csv), Ok(dir)) = (
        std::env::var("DYNMESH_REPORT_SAMPLE_CSV"),
        std::env::var("DYNMESH_REPORT_SAMPLES"),
    ) else {
        return;
    };
    let table = read_table(Path::new(&csv)).unwrap();
    let invalid: Vec<bool> = table
        .column("is_watertight")
        .map(|w| w.iter().map(|v| *v == 0.0).collect())
        .unwrap_or_default();
    let panels: Vec<Panel> = table
        .columns
        .iter()
        .map(|c| {
            let volume_based = ["volume", "sphericity", "convexity", "surface_to_volume"]
                .contains(&c.name.as_str());
            Panel::new(c.name.clone(), table.column(&c.name).unwrap()).mark_invalid(volume_based)
        })
        .collect();
    evolution_summary(
        &Path::new(&dir).join("from_csv.png"),
        "Global geometry over time",
        &table.labels(),
        &panels,
        &invalid,
    )
    .unwrap();
}
