//! Helpers shared by the tests and the bench: camel frames, a nearest-vertex
//! map and a reader for the stored (uncompressed) `.npz` archives we write.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dynmesh_mesh::TriMesh;
use dynmesh_report::NpyArray;

/// Path of camel frame `frame` (`examples/Mesh_models/scene1/model_{frame}.obj`).
pub fn camel_path(frame: usize) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!(
        "../../examples/Mesh_models/scene1/model_{frame}.obj"
    ))
}

/// The camel frames `0..count`, read with dynmesh-meshio.
pub fn camel_frames(count: usize) -> Result<Vec<TriMesh>, String> {
    (0..count)
        .map(|f| {
            dynmesh_meshio::read_mesh(&camel_path(f)).map_err(|e| format!("camel frame {f}: {e}"))
        })
        .collect()
}

/// For every vertex of `cur`, the nearest vertex of `prev` in space
/// (uniform-grid search, exact): a simple stand-in for a functional map.
pub fn nearest_vertex_map(prev: &TriMesh, cur: &TriMesh) -> Vec<u32> {
    let pv = prev.vertices();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in pv {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let res = ((pv.len() as f64).cbrt().ceil() as usize).max(1);
    let cell = (0..3)
        .map(|k| ((hi[k] - lo[k]) / res as f64).max(1e-300))
        .collect::<Vec<_>>();
    let idx = |p: &[f64; 3]| -> [i64; 3] {
        let mut c = [0i64; 3];
        for k in 0..3 {
            c[k] = (((p[k] - lo[k]) / cell[k]).floor() as i64).clamp(0, res as i64 - 1);
        }
        c
    };
    let mut grid: BTreeMap<[i64; 3], Vec<u32>> = BTreeMap::new();
    for (i, p) in pv.iter().enumerate() {
        grid.entry(idx(p)).or_default().push(i as u32);
    }
    let d2 = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
    let min_cell = cell.iter().copied().fold(f64::INFINITY, f64::min);
    cur.vertices()
        .iter()
        .map(|q| {
            let c = idx(q);
            let mut best = (f64::INFINITY, 0u32);
            let mut r = 0i64;
            loop {
                // Visit the shell of cells at Chebyshev distance r.
                for dx in -r..=r {
                    for dy in -r..=r {
                        for dz in -r..=r {
                            if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                                continue;
                            }
                            if let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                                for &i in list {
                                    let d = d2(q, &pv[i as usize]);
                                    if d < best.0 || (d == best.0 && i < best.1) {
                                        best = (d, i);
                                    }
                                }
                            }
                        }
                    }
                }
                // Every point outside the visited block is at least r·cell away.
                let reach = r as f64 * min_cell;
                if (best.0.is_finite() && best.0 <= reach * reach) || r > 3 * res as i64 {
                    break;
                }
                r += 1;
            }
            best.1
        })
        .collect()
}

/// The arrays of a stored (uncompressed) `.npz`, by name, in file order.
pub fn read_npz(path: &Path) -> Result<Vec<(String, NpyArray)>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let u16_at = |o: usize| -> Result<usize, String> {
        bytes
            .get(o..o + 2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]) as usize)
            .ok_or("truncated".to_string())
    };
    let u32_at = |o: usize| -> Result<usize, String> {
        bytes
            .get(o..o + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .ok_or("truncated".to_string())
    };
    let mut out = Vec::new();
    let mut o = 0;
    while u32_at(o)? == 0x0403_4b50 {
        if u16_at(o + 8)? != 0 {
            return Err("compressed entry".into());
        }
        let size = u32_at(o + 18)?;
        let name_len = u16_at(o + 26)?;
        let extra = u16_at(o + 28)?;
        let name = String::from_utf8(bytes[o + 30..o + 30 + name_len].to_vec())
            .map_err(|e| e.to_string())?;
        let start = o + 30 + name_len + extra;
        let data = bytes.get(start..start + size).ok_or("truncated entry")?;
        let array = dynmesh_report::read_npy_bytes(data, path).map_err(|e| e.to_string())?;
        out.push((name.trim_end_matches(".npy").to_string(), array));
        o = start + size;
    }
    Ok(out)
}
