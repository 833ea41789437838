//! Node-link JSON: the format `networkx.node_link_graph` reads.
//!
//! Written document (one line, UTF-8):
//!
//! ```json
//! {"directed": false, "multigraph": true, "graph": {},
//!  "nodes": [{"id": 0, "pos": [x, y, z], "bin": 3, "f_value": 0.1,
//!             "n_vertices": 12, "vertices": [..], "label": "a"}, ...],
//!  "edges": [{"source": 0, "target": 1, "key": 0}, ...]}
//! ```
//!
//! * Node ids are the node indices `0..n`; `label` is written only when set.
//! * JSON has no NaN / ∞: a non-finite `f_value` or `pos` coordinate is
//!   written as `null` (serde_json) and rejected when read back.
//! * `key` numbers the parallel edges of one node pair `0, 1, ...` in the
//!   order of [`ReebGraph::edges`], as networkx numbers multigraph keys.
//! * **Edge list key: `"edges"` only.** networkx 3.6 (the current release,
//!   checked with 3.6.1) reads `data["edges"]` by default and raises
//!   `KeyError: 'edges'` on a document that has only `"links"`; 3.4 and 3.5
//!   read `"links"` by default with a `FutureWarning`, and 3.6 changed the
//!   default. `"edges"` is also what `nx.node_link_data` writes in 3.6.
//!   Writing both keys would make plain `nx.node_link_graph(json.load(f))`
//!   work in old releases too, but doubles the edge list and lets a hand edit
//!   change one copy and not the other, each reader silently seeing a
//!   different graph, so it is not done. With networkx < 3.6 call
//!   `nx.node_link_graph(data, edges="edges")`.
//!
//! Reading ([`read_json`], [`from_node_link_json`]) is lenient:
//! * the edge list may be under `"edges"` or `"links"` (both present: they
//!   must be equal, else an error);
//! * ids may be integers or strings (any JSON scalar; matched by their JSON
//!   text); the node order of the array is kept, edges are mapped through ids;
//! * `directed`, `multigraph`, `graph`, `key` and unknown attributes are
//!   ignored (the graph is always read as an undirected multigraph);
//! * required node fields: `id`, `pos` (3 numbers), `f_value` (number);
//!   optional: `bin` (default 0), `vertices` (default empty), `n_vertices`
//!   (default `vertices.len()`), `label` (string; a number is kept as its
//!   text; `null` or absent: none);
//! * self-loops and edges naming unknown ids are errors.

use std::collections::HashMap;
use std::io::{BufWriter, Write};
use std::path::Path;

use serde_json::{Map, Value, json};

use crate::error::GraphError;
use crate::graph::{ReebGraph, ReebNode};

/// The node-link document of `g` (see the module doc for the layout).
pub fn to_node_link_json(g: &ReebGraph) -> Value {
    let nodes: Vec<Value> = g
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let mut m = Map::new();
            m.insert("id".into(), json!(i));
            m.insert("pos".into(), json!(n.pos));
            m.insert("bin".into(), json!(n.bin));
            m.insert("f_value".into(), json!(n.f_value));
            m.insert("n_vertices".into(), json!(n.n_vertices));
            m.insert("vertices".into(), json!(n.vertices));
            if let Some(l) = &n.label {
                m.insert("label".into(), json!(l));
            }
            Value::Object(m)
        })
        .collect();
    let mut keys: HashMap<[usize; 2], usize> = HashMap::new();
    let edges: Vec<Value> = g
        .edges
        .iter()
        .map(|&[a, b]| {
            let k = keys.entry([a, b]).or_insert(0);
            let v = json!({"source": a, "target": b, "key": *k});
            *k += 1;
            v
        })
        .collect();
    json!({
        "directed": false,
        "multigraph": true,
        "graph": {},
        "nodes": nodes,
        "edges": edges,
    })
}

/// Writes `g` as node-link JSON to `path` (created or truncated).
pub fn write_json(path: impl AsRef<Path>, g: &ReebGraph) -> Result<(), GraphError> {
    let path = path.as_ref();
    let io = |source| GraphError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::create(path).map_err(io)?;
    let mut w = BufWriter::new(file);
    serde_json::to_writer(&mut w, &to_node_link_json(g)).map_err(|source| GraphError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    w.write_all(b"\n").map_err(io)?;
    w.flush().map_err(io)
}

/// Reads a node-link JSON file (see the module doc for what is accepted).
pub fn read_json(path: impl AsRef<Path>) -> Result<ReebGraph, GraphError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|source| GraphError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let v: Value = serde_json::from_str(&text).map_err(|source| GraphError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&v, &path.display().to_string())
}

/// Parses an in-memory node-link document; errors name the source as
/// `<json value>`.
pub fn from_node_link_json(v: &Value) -> Result<ReebGraph, GraphError> {
    parse(v, "<json value>")
}

fn parse(v: &Value, file: &str) -> Result<ReebGraph, GraphError> {
    let doc = |message: String| GraphError::Document {
        file: file.to_string(),
        message,
    };
    let obj = v
        .as_object()
        .ok_or_else(|| doc("the document is not a JSON object".into()))?;
    let nodes_v = obj
        .get("nodes")
        .and_then(Value::as_array)
        .ok_or_else(|| doc("no `nodes` array".into()))?;
    let (list, edges_v) = match (obj.get("edges"), obj.get("links")) {
        (Some(e), Some(l)) if e != l => {
            return Err(doc("`edges` and `links` are both present and differ".into()));
        }
        (Some(e), _) => ("edges", e),
        (None, Some(l)) => ("links", l),
        (None, None) => return Err(doc("no `edges` (or `links`) array".into())),
    };
    let edges_v = edges_v
        .as_array()
        .ok_or_else(|| doc(format!("`{list}` is not an array")))?;

    let mut ids: HashMap<String, usize> = HashMap::new();
    let mut nodes = Vec::with_capacity(nodes_v.len());
    for (index, nv) in nodes_v.iter().enumerate() {
        let id_text = nv
            .get("id")
            .map(|i| i.to_string())
            .unwrap_or_else(|| "?".into());
        let err = |field: &'static str, message: &str| GraphError::Node {
            file: file.to_string(),
            index,
            id: id_text.clone(),
            field,
            message: message.to_string(),
        };
        let o = nv
            .as_object()
            .ok_or_else(|| err("id", "the node entry is not an object"))?;
        let id = match o.get("id") {
            Some(i @ (Value::Number(_) | Value::String(_) | Value::Bool(_))) => id_key(i),
            Some(_) => return Err(err("id", "expected an integer or a string")),
            None => return Err(err("id", "missing")),
        };
        if ids.insert(id, index).is_some() {
            return Err(err("id", "duplicate id"));
        }
        let pos = match o.get("pos") {
            Some(Value::Array(a)) if a.len() == 3 => {
                let mut p = [0.0; 3];
                for (k, c) in a.iter().enumerate() {
                    p[k] = c.as_f64().ok_or_else(|| err("pos", "expected 3 numbers"))?;
                }
                p
            }
            Some(_) => return Err(err("pos", "expected an array of 3 numbers")),
            None => return Err(err("pos", "missing")),
        };
        let f_value = match o.get("f_value") {
            Some(x) => x
                .as_f64()
                .ok_or_else(|| err("f_value", "expected a number"))?,
            None => return Err(err("f_value", "missing")),
        };
        let bin = match o.get("bin") {
            None | Some(Value::Null) => 0,
            Some(x) => as_index(x).ok_or_else(|| err("bin", "expected a non-negative integer"))?,
        };
        let vertices = match o.get("vertices") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Array(a)) => a
                .iter()
                .map(|x| as_index(x).and_then(|i| u32::try_from(i).ok()))
                .collect::<Option<Vec<u32>>>()
                .ok_or_else(|| err("vertices", "expected an array of vertex indices"))?,
            Some(_) => return Err(err("vertices", "expected an array of vertex indices")),
        };
        let n_vertices = match o.get("n_vertices") {
            None | Some(Value::Null) => vertices.len(),
            Some(x) => {
                as_index(x).ok_or_else(|| err("n_vertices", "expected a non-negative integer"))?
            }
        };
        let label = match o.get("label") {
            None | Some(Value::Null) => None,
            Some(Value::String(s)) => Some(s.clone()),
            Some(x @ (Value::Number(_) | Value::Bool(_))) => Some(x.to_string()),
            Some(_) => return Err(err("label", "expected a string")),
        };
        nodes.push(ReebNode {
            pos,
            bin,
            f_value,
            n_vertices,
            vertices,
            label,
        });
    }

    let mut g = ReebGraph {
        nodes,
        edges: Vec::with_capacity(edges_v.len()),
    };
    for (index, ev) in edges_v.iter().enumerate() {
        let err = |field: &'static str, message: String| GraphError::Edge {
            file: file.to_string(),
            list,
            index,
            field,
            message,
        };
        let end = |field: &'static str| -> Result<usize, GraphError> {
            let x = ev.get(field).ok_or_else(|| err(field, "missing".into()))?;
            ids.get(&id_key(x))
                .copied()
                .ok_or_else(|| err(field, format!("no node has id {x}")))
        };
        let (a, b) = (end("source")?, end("target")?);
        if a == b {
            return Err(err("target", "self-loop (a Reeb graph has none)".into()));
        }
        g.add_edge(a, b);
    }
    Ok(g)
}

/// Ids are matched by their JSON text, with integral floats (`3.0`) and
/// integers (`3`) identified; strings keep their quotes so `"3"` ≠ `3`.
fn id_key(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if x.fract() == 0.0 && x.abs() < 9.0e15 => format!("{}", x as i64),
            _ => n.to_string(),
        },
        other => other.to_string(),
    }
}

fn as_index(v: &Value) -> Option<usize> {
    if let Some(u) = v.as_u64() {
        return usize::try_from(u).ok();
    }
    match v.as_f64() {
        Some(x) if x >= 0.0 && x.fract() == 0.0 && x < 9.0e15 => Some(x as usize),
        _ => None,
    }
}
