//! A gallop-like articulation of a camel frame whose correspondence is
//! known (the vertex identity), shared by the accuracy bench
//! (`benches/fmap_accuracy.rs`) and the tests. Test code: it panics on
//! bad input.
#![allow(dead_code, clippy::unwrap_used)]

use dynmesh_mesh::TriMesh;
use dynmesh_mesh::topology::Topology;

/// A gallop-like articulated motion of a camel frame (`y` up). The legs
/// are the four largest connected pieces of the faces below 40 % of the
/// height, paired along `z` (hind pair, fore pair); each pair turns
/// rigidly about an axis `x` at the top of its legs (40 % of the height,
/// the pair's mean `z`), the hind pair by `+angle`, the fore pair by
/// `−angle`. Above, a vertex follows the pair nearest along the surface
/// (edge-graph shortest paths on the faces below 55 % of the height,
/// [`dynmesh_reeb::dijkstra_distance`]) with a weight that is 1 at the
/// legs and falls smoothly to 0 at 55 % of the height, at 0.2 of the
/// height from the legs and where the vertex is as far from the other pair
/// as from its own. The surface stays continuous: rigid on the legs and on
/// the body, bent and stretched in a joint at the top of each leg (on
/// camel frame 0 at `angle` 0.8, about 9 % of the edges change length by
/// more than 10 %, none by more than a factor 5).
pub fn articulated(mesh: &TriMesh, angle: f64) -> TriMesh {
    let v = mesh.vertices();
    let n = v.len();
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[1]), b.max(p[1]))
        });
    let h = hi - lo;
    let (y_leg, y_body) = (lo + 0.40 * h, lo + 0.55 * h);
    // The faces whose corners all lie below `y`, on the same vertices.
    let faces_below = |y: f64| {
        let faces = mesh.faces().iter().copied();
        let faces = faces
            .filter(|f| f.iter().all(|&i| v[i as usize][1] < y))
            .collect();
        TriMesh::new(v.to_vec(), faces).unwrap()
    };
    let pieces = Topology::new(&faces_below(y_leg));
    let mut size = vec![0usize; pieces.n_components()];
    let mut z_sum = vec![0.0; pieces.n_components()];
    for (i, p) in v.iter().enumerate() {
        if let Some(c) = pieces.vertex_component(i) {
            size[c] += 1;
            z_sum[c] += p[2];
        }
    }
    // The four largest pieces (ties: lower id), sorted along z, in pairs.
    let mut legs: Vec<usize> = (0..size.len()).collect();
    legs.sort_by_key(|&c| std::cmp::Reverse(size[c]));
    legs.truncate(4);
    let mean_z = |c: usize| z_sum[c] / size[c] as f64;
    legs.sort_by(|&a, &b| mean_z(a).total_cmp(&mean_z(b)));
    let hips = faces_below(y_body);
    // (hip z, distance along the surface below the hips) of each pair.
    let pairs: Vec<(f64, Vec<f64>)> = legs
        .chunks(2)
        .map(|pair| {
            let members: Vec<u32> = (0..n)
                .filter(|&i| {
                    pieces
                        .vertex_component(i)
                        .is_some_and(|c| pair.contains(&c))
                })
                .map(|i| i as u32)
                .collect();
            let z = members.iter().map(|&i| v[i as usize][2]).sum::<f64>() / members.len() as f64;
            (z, dynmesh_reeb::dijkstra_distance(&hips, &members).unwrap())
        })
        .collect();
    let smooth = |t: f64| {
        let t = t.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let out: Vec<[f64; 3]> = (0..n)
        .map(|i| {
            let p = v[i];
            let wy = smooth((y_body - p[1]) / (y_body - y_leg));
            // The nearest pair and the distance to the other one.
            let mut order: Vec<usize> = (0..pairs.len()).collect();
            order.sort_by(|&a, &b| pairs[a].1[i].total_cmp(&pairs[b].1[i]));
            let Some(&l) = order.first() else { return p };
            let own = pairs[l].1[i];
            if wy == 0.0 || !own.is_finite() {
                return p;
            }
            let other = order.get(1).map_or(f64::INFINITY, |&m| pairs[m].1[i]);
            let r = if other.is_finite() {
                own / (own + other)
            } else {
                0.0
            };
            let w = wy * smooth(1.0 - 2.0 * r) * smooth(1.0 - own / (0.2 * h));
            let sign = if l % 2 == 0 { 1.0 } else { -1.0 };
            let th = sign * angle * w;
            let (c, s) = (th.cos(), th.sin());
            let hip_z = pairs[l].0;
            let (dy, dz) = (p[1] - y_leg, p[2] - hip_z);
            [p[0], y_leg + c * dy - s * dz, hip_z + s * dy + c * dz]
        })
        .collect();
    mesh.with_vertices(out).unwrap()
}
