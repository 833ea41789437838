//! Garbage in, error or valid mesh out: `prepare_mesh` never panics and
//! whatever it returns is a closed, outward, normalised manifold.

use std::f64::consts::PI;

use dynmesh_mesh::{Topology, TriMesh, shapes, signed_volume};
use dynmesh_remesh::{PrepareOptions, RemeshMethod, prepare_mesh};

fn lcg(s: &mut u64) -> u64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    *s >> 33
}

/// Random triangle soups (kind 0) and icospheres damaged by random edits:
/// removed, flipped, repeated and spliced faces, merged vertices, vertices
/// thrown to the origin.
fn damaged(seed: u64) -> TriMesh {
    let mut s = seed * 7919 + 1;
    if seed.is_multiple_of(4) {
        let nv = 4 + (lcg(&mut s) % 40) as usize;
        let v: Vec<[f64; 3]> = (0..nv)
            .map(|_| [0, 1, 2].map(|_| (lcg(&mut s) % 1000) as f64 / 100.0))
            .collect();
        let nf = 1 + (lcg(&mut s) % 80) as usize;
        let f: Vec<[u32; 3]> = (0..nf)
            .map(|_| [0, 1, 2].map(|_| (lcg(&mut s) % nv as u64) as u32))
            .collect();
        return TriMesh::new(v, f).expect("indices in range");
    }
    let m = shapes::icosphere(2 + (seed % 2) as u32, 1.0);
    let (mut v, mut f) = m.into_parts();
    for _ in 0..1 + lcg(&mut s) % 30 {
        let i = (lcg(&mut s) as usize) % f.len();
        match lcg(&mut s) % 6 {
            0 => {
                f.remove(i);
            }
            1 => f[i].swap(0, 1),
            2 => f.push(f[i]),
            3 => {
                let a = f[i][0];
                let b = (lcg(&mut s) as usize % v.len()) as u32;
                for x in f.iter_mut().flatten() {
                    if *x == b {
                        *x = a;
                    }
                }
            }
            4 => {
                let j = (lcg(&mut s) as usize) % v.len();
                v[j] = [0.0; 3];
            }
            _ => {
                let j = (lcg(&mut s) as usize) % f.len();
                f.push([f[i][0], f[i][1], f[j][2]]);
            }
        }
        if f.is_empty() {
            f.push([0, 1, 2]);
        }
    }
    TriMesh::new(v, f).expect("indices in range")
}

#[test]
fn damaged_meshes_never_panic_and_results_are_valid() {
    let mut ok = 0;
    for seed in 0..48u64 {
        let m = damaged(seed);
        for method in [
            RemeshMethod::Auto,
            RemeshMethod::Acvd,
            RemeshMethod::Implicit,
            RemeshMethod::None,
        ] {
            let target = (method != RemeshMethod::None).then_some(200);
            let opts = PrepareOptions {
                target_vertices: target,
                remesh: method,
                ..Default::default()
            };
            let Ok(p) = prepare_mesh(&m, &opts) else {
                continue;
            };
            ok += 1;
            let t = Topology::new(&p.mesh);
            assert!(t.is_watertight(), "seed {seed} {method}");
            let vol = signed_volume(&p.mesh);
            assert!(
                ((3.0 * vol / (4.0 * PI)).cbrt() - 1.0).abs() < 1e-9,
                "seed {seed} {method}: volume {vol}"
            );
        }
        // Auto never fails on a damaged sphere that still bounds a volume.
        if seed % 4 != 0 {
            let r = prepare_mesh(&m, &PrepareOptions::with_target(200));
            assert!(r.is_ok(), "seed {seed}: {:?}", r.err());
        }
    }
    assert!(ok > 90, "{ok}");
}
