//! Node-link JSON: round trip, lenient reading, errors; writes the fixture
//! that `check_networkx.py` checks.

mod common;
use common::*;
use dynmesh_graph::*;
use serde_json::json;

/// The fixture `check_networkx.py` expects: 4 nodes, a double arc 1–2,
/// labels on nodes 0 and 3.
pub fn fixture() -> ReebGraph {
    let mut g = graph(&[0.0, 1.25, 2.5, 3.75], &[(0, 1), (1, 2), (2, 1), (2, 3)]);
    for (i, n) in g.nodes.iter_mut().enumerate() {
        n.pos = [i as f64, 0.5 * i as f64, -1.0];
        n.bin = 10 * i;
        n.vertices = (0..=i as u32).map(|v| v + 100).collect();
        n.n_vertices = n.vertices.len();
    }
    g.nodes[0].label = Some("base".into());
    g.nodes[3].label = Some("tip".into());
    g
}

#[test]
fn round_trip_keeps_everything() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("Reeb_T0000.json");
    let g = fixture();
    write_json(&path, &g).expect("write");
    let back = read_json(&path).expect("read");
    assert_eq!(back, g);
    assert_eq!(back.edges.iter().filter(|e| **e == [1, 2]).count(), 2);
    let v = to_node_link_json(&g);
    assert!(v.get("links").is_none());
    assert_eq!(v["multigraph"], json!(true));
    assert_eq!(v["directed"], json!(false));
    let keys: Vec<_> = v["edges"]
        .as_array()
        .expect("edges")
        .iter()
        .map(|e| e["key"].clone())
        .collect();
    assert_eq!(keys, vec![json!(0), json!(0), json!(1), json!(0)]);
    assert!(v["nodes"][1].get("label").is_none());
    assert_eq!(from_node_link_json(&v).expect("parse"), g);
}

#[test]
fn writes_the_networkx_fixture() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"));
    write_json(dir.join("dynmesh_graph_networkx_fixture.json"), &fixture()).expect("write");
}

#[test]
fn reads_hand_edited_graphs() {
    let v = json!({
        "directed": false, "multigraph": true, "graph": {"name": "edited"},
        "nodes": [
            {"id": "a", "pos": [0, 0, 0], "f_value": 0.5, "colour": "red"},
            {"id": 7, "pos": [1.0, 2.0, 3.0], "f_value": 1, "bin": 2, "label": null},
            {"id": "7", "pos": [1, 1, 1], "f_value": 2, "vertices": [4, 5], "label": 3}
        ],
        "links": [{"source": "a", "target": 7, "key": 0, "weight": 2.0},
                  {"source": 7.0, "target": "7"}]
    });
    let g = from_node_link_json(&v).expect("parse");
    assert_eq!(g.n_nodes(), 3);
    assert_eq!(g.edges, vec![[0, 1], [1, 2]]);
    assert_eq!(g.nodes[0].vertices, Vec::<u32>::new());
    assert_eq!(g.nodes[0].n_vertices, 0);
    assert_eq!(g.nodes[0].bin, 0);
    assert_eq!(g.nodes[1].bin, 2);
    assert_eq!(g.nodes[1].label, None);
    assert_eq!(g.nodes[2].n_vertices, 2);
    assert_eq!(g.nodes[2].label.as_deref(), Some("3"));
    // "edges" instead of "links", from a file.
    let mut w = v.clone();
    let links = w
        .as_object_mut()
        .expect("obj")
        .remove("links")
        .expect("links");
    w["edges"] = links.clone();
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("edited.json");
    std::fs::write(&p, w.to_string()).expect("write");
    assert_eq!(read_json(&p).expect("read"), g);
    // Both keys, equal: fine; different: an error.
    w["links"] = links;
    assert_eq!(from_node_link_json(&w).expect("both"), g);
    w["links"] = json!([]);
    let e = from_node_link_json(&w).expect_err("differ").to_string();
    assert!(e.contains("differ"), "{e}");
}

#[test]
fn errors_name_file_node_and_field() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("bad.json");
    let write = |v: serde_json::Value| std::fs::write(&p, v.to_string()).expect("write");
    write(json!({"nodes": [{"id": 0, "pos": [0, 0, 0], "f_value": 0},
                           {"id": "n1", "pos": [0, 0], "f_value": 1}], "edges": []}));
    let e = read_json(&p).expect_err("bad pos").to_string();
    assert!(
        e.contains("bad.json")
            && e.contains("node 1")
            && e.contains("\"n1\"")
            && e.contains("`pos`"),
        "{e}"
    );
    write(json!({"nodes": [{"id": 0, "pos": [0, 0, 0]}], "edges": []}));
    let e = read_json(&p).expect_err("no f").to_string();
    assert!(
        e.contains("node 0") && e.contains("`f_value`") && e.contains("missing"),
        "{e}"
    );
    write(json!({"nodes": [{"id": 0, "pos": [0, 0, 0], "f_value": 0}],
                 "links": [{"source": 0, "target": 9}]}));
    let e = read_json(&p).expect_err("unknown id").to_string();
    assert!(
        e.contains("links[0]") && e.contains("`target`") && e.contains("9"),
        "{e}"
    );
    write(
        json!({"nodes": [{"id": 0, "pos": [0, 0, 0], "f_value": 0}], "edges": [{"source": 0, "target": 0}]}),
    );
    assert!(
        read_json(&p)
            .expect_err("self-loop")
            .to_string()
            .contains("self-loop")
    );
    write(
        json!({"nodes": [{"id": 0, "pos": [0, 0, 0], "f_value": 0, "vertices": [-1]}], "edges": []}),
    );
    assert!(
        read_json(&p)
            .expect_err("vertices")
            .to_string()
            .contains("`vertices`")
    );
    write(json!({"nodes": []}));
    assert!(
        read_json(&p)
            .expect_err("no edges")
            .to_string()
            .contains("no `edges`")
    );
    std::fs::write(&p, "{").expect("write");
    assert!(matches!(read_json(&p), Err(GraphError::Json { .. })));
    assert!(matches!(
        read_json(dir.path().join("missing.json")),
        Err(GraphError::Io { .. })
    ));
}
