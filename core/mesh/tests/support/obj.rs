//! Tiny OBJ reader for tests and benches: only `v x y z` and `f` lines
//! (`f a b c`, `f a/b/c …`, `f a//b …`; polygons are fanned; negative indices
//! are relative). Everything else is ignored. No dependency on dynmesh-meshio.

use dynmesh_mesh::TriMesh;
use std::path::{Path, PathBuf};

pub fn camel_path(frame: usize) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../examples/Mesh_models/scene1/model_{frame}.obj"))
}

pub fn parse_obj(text: &str) -> Result<TriMesh, String> {
    let mut v: Vec<[f64; 3]> = Vec::new();
    let mut f: Vec<[u32; 3]> = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let mut p = [0.0; 3];
                for c in p.iter_mut() {
                    *c = it
                        .next()
                        .ok_or_else(|| format!("line {}: short vertex", ln + 1))?
                        .parse()
                        .map_err(|e| format!("line {}: {e}", ln + 1))?;
                }
                v.push(p);
            }
            Some("f") => {
                let mut idx = Vec::with_capacity(4);
                for tok in it {
                    let first = tok.split('/').next().unwrap_or("");
                    let i: i64 = first.parse().map_err(|e| format!("line {}: {e}", ln + 1))?;
                    let i = if i < 0 { v.len() as i64 + i } else { i - 1 };
                    if i < 0 {
                        return Err(format!("line {}: bad index", ln + 1));
                    }
                    idx.push(i as u32);
                }
                for k in 1..idx.len().saturating_sub(1) {
                    f.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    TriMesh::new(v, f).map_err(|e| e.to_string())
}

pub fn load_obj(path: &Path) -> Result<TriMesh, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    parse_obj(&text)
}
