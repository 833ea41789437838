//! Accuracy of the Functional_Map stage against KNOWN correspondences.
//!
//! `CARGO_TARGET_DIR=/work/target-acc cargo bench -p dynmesh-engine --bench fmap_accuracy`
//! (optional arguments: substrings; only the cases / configurations whose
//! name contains one of them run, e.g. `-- deformed recommended`;
//! `--swing=RAD` sets the leg swing of the articulated cases, 0.8 by
//! default).
//!
//! The pair pipeline is the engine stage's (`src/fmap_stage.rs`), step by
//! step, with the library crates: eigenpairs (`k_eigenvalues` 100), the
//! frame descriptors (with the XYZ block at `xyz_weight` 0.3 when
//! `extrinsic`), automatic landmarks (`LandmarkParams::default()`, hybrid
//! matching on the whole frame descriptor), the landmark-localised block
//! (same scales on both frames, energy `weight` 1), the exact fit
//! (`k = 20`, `fit_params` defaults, `w_orient` only with `orientation`),
//! then the refinement (with `extrinsic`, `refine_extrinsic` at
//! `extrinsic_weight`, as the engine does). `n_descr` 100,
//! `subsample_step` 4 everywhere (the recommended configuration of the
//! spec).
//!
//! Cases (mesh 1 = source = camel frame, mesh 2 = the other one; the map
//! is `p2p_21`, one vertex of mesh 1 per vertex of mesh 2):
//! - `deformed`: frame 0 and a smoothly non-rigidly deformed (amplitude 3 %
//!   of the diagonal), vertex-shuffled copy; truth = the permutation;
//! - `articulated`: frame 0 with its hind legs swung by +0.8 rad and its
//!   fore legs by −0.8 rad about the tops of the legs
//!   (`tests/support/articulate.rs`: a gallop-like large motion,
//!   rigid except a joint at the top of each leg, that the 3-D nearest
//!   vertex gets wrong), shuffled; truth = the permutation;
//! - `mirrored`: frame 0 and its mirror image `x → −x`, faces re-oriented,
//!   shuffled. `truth=id` is the vertex identity (the intrinsic isometry,
//!   orientation-REVERSING: every point goes to the other side in space);
//!   `truth=spatial` is the vertex of frame 0 nearest in space to the
//!   mirrored point. The camel's body is symmetric about `x = 0` but its
//!   galloping legs are not, so `spatial` is NOT an isometry here: neither
//!   truth is reachable by an orientation-preserving near-isometric map,
//!   and the row shows how a configuration behaves in that situation;
//! - `symmetric mirrored`: the same on an exactly mirror-symmetric surface
//!   (a deformed icosphere, 2,562 vertices) deformed symmetrically: now
//!   `spatial` is an orientation-preserving isometry and `id` an
//!   orientation-reversing one, and intrinsic descriptors cannot tell them
//!   apart; the symmetry terms must pick `spatial`;
//! - `remeshed`: frame 0 and `data/camel0_remeshed.obj` (a different
//!   triangulation of the same surface, `make_remesh.py`); truth = the
//!   closest point on frame 0 (triangle + barycentric coordinates);
//! - `remeshed+deformed`: the same, deformed by the field of `deformed`
//!   (the truth does not move);
//! - `remeshed+articulated`: the remeshed copy with its legs swung as in
//!   `articulated` (another triangulation and a large motion at once, the
//!   known-truth case nearest to a pair of camel frames; `core/engine/tests/
//!   fmap_known_truth.rs` checks the recommended configuration on it);
//! - `camel t→t+1`: consecutive frames, whose true correspondences are not
//!   in the repository. Two partial truths: the PROXY truth is the 3-D
//!   nearest vertex of frame t (so the Euclidean baseline scores 0 by
//!   definition; it says how far a map is from "small motion"), and the
//!   HAND-PICKED truth is the 17 vertex pairs per pair of the Python
//!   tool's `examples/landmarks/landmark_int64.npy` (picked by a person on
//!   hooves, knees, head, ears, hump and belly; only those 17 target
//!   vertices are scored, and the picking itself is uncertain by about an
//!   edge, 0.016·√area). No configuration uses that file.
//!
//! Metrics: `mean` = mean geodesic error / √area(mesh 1), `>0.1` = share of
//! the vertices of mesh 2 whose error exceeds 0.1·√area. Geodesics are
//! shortest paths on the edge graph of mesh 1 (`dynmesh_landmarks::EdgeGraph`
//! with its early stop, an overestimate
//! of a few percent); for a truth inside a triangle, the distance is the
//! minimum over its corners `c` of `d(pred, c) + |c − x|`.
#![allow(clippy::unwrap_used, clippy::too_many_arguments)]

use dynmesh_landmarks::{
    DescriptorRows, EdgeGraph, LandmarkParams, Pair, PrecomputedLandmarks, append_with_energy,
};
use dynmesh_maps::fixtures::{
    camel, deformed_with_scale, diagonal, mirror_symmetric_surface, permutation, permuted,
    symmetric_deformation,
};
use dynmesh_maps::{
    DescriptorParams, DescriptorSpec, EXTRINSIC_DEFAULT_WEIGHT, ExtrinsicTerm, Family, FitProblem,
    FitWeights, MapSide, Orientation, Refine, RefineOptions, compute_descriptors,
    refine, refine_extrinsic, required_eigenpairs, spectral_filters,
};
use dynmesh_mesh::TriMesh;
use dynmesh_spectral::{EigenOptions, Eigenpairs, eigenpairs};
use std::path::PathBuf;
use std::time::Instant;

const K: usize = 20;
const K_EIGENVALUES: usize = 100;
const N_DESCR: usize = 100;
const SUBSAMPLE: usize = 4;
const XYZ_WEIGHT: f64 = 0.3;
/// Name of the camel pairs' proxy truth.
const PROXY: &str = "proxy: 3-D NN";
/// Name of the camel pairs' hand-picked truth.
const HAND_PICKED: &str = "hand-picked landmarks";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

// ---------------------------------------------------------------- fixtures

/// Mirror image `x → −x`, faces re-oriented (outward normals stay outward).
fn mirrored(mesh: &TriMesh) -> TriMesh {
    let v: Vec<[f64; 3]> = mesh.vertices().iter().map(|p| [-p[0], p[1], p[2]]).collect();
    let f: Vec<[u32; 3]> = mesh.faces().iter().map(|t| [t[0], t[2], t[1]]).collect();
    TriMesh::new(v, f).unwrap()
}

// ------------------------------------------------------------------ truth

#[path = "../tests/support/articulate.rs"]
mod articulate;
#[path = "../tests/support/truth.rs"]
mod truth;
use articulate::articulated;
use truth::{Truth, nearest_vertex, read_truth, score};

/// Truth-free check of a left/right flip about the plane `x = 0` (the
/// camel's plane of symmetry): the share of the vertices of mesh 2 well off
/// the plane (`|x| > ¼ max|x|`) matched to a vertex well off it on the
/// other side.
fn side_flips(mesh1: &TriMesh, mesh2: &TriMesh, p2p: &[u32]) -> f64 {
    let xmax = |m: &TriMesh| m.vertices().iter().fold(0.0f64, |a, p| a.max(p[0].abs()));
    let (t1, t2) = (0.25 * xmax(mesh1), 0.25 * xmax(mesh2));
    let v1 = mesh1.vertices();
    let off: Vec<(usize, &[f64; 3])> = mesh2
        .vertices()
        .iter()
        .enumerate()
        .filter(|(_, p)| p[0].abs() > t2)
        .collect();
    let flipped = off
        .iter()
        .filter(|(j, p)| {
            let x = v1[p2p[*j] as usize][0];
            x.abs() > t1 && x * p[0] < 0.0
        })
        .count();
    flipped as f64 / off.len().max(1) as f64
}

// --------------------------------------------------------------- pipeline

struct Frame {
    mesh: TriMesh,
    ep: Eigenpairs,
}

fn frame(mesh: TriMesh) -> Frame {
    let k = K_EIGENVALUES.max(required_eigenpairs(&Refine::Auto, K, K, mesh.n_vertices()));
    let ep = eigenpairs(&mesh, k, &EigenOptions::default()).unwrap();
    Frame { mesh, ep }
}

#[derive(Clone)]
struct Config {
    name: &'static str,
    /// `None`: the Euclidean nearest-vertex baseline.
    descriptor: Option<&'static str>,
    landmarks: bool,
    orientation: bool,
    extrinsic: bool,
    refine: Refine,
    opts: RefineOptions,
    /// `Some`: `refine_extrinsic` with this term instead of `refine`.
    extrinsic_refine: Option<ExtrinsicTerm>,
}

fn descriptor_params() -> DescriptorParams {
    DescriptorParams {
        n_descr: N_DESCR,
        subsample_step: SUBSAMPLE,
        ..DescriptorParams::default()
    }
}

/// One pair, as the stage runs it; returns `p2p_21` and the landmark count.
fn run_pair(a: &Frame, b: &Frame, cfg: &Config) -> (Vec<u32>, usize) {
    let Some(descr) = cfg.descriptor else {
        return (nearest_vertex(&a.mesh, b.mesh.vertices()), 0);
    };
    let spec0 = DescriptorSpec::parse(descr).unwrap();
    let spec = if cfg.extrinsic {
        spec0.with_xyz_share(XYZ_WEIGHT).unwrap()
    } else {
        spec0.clone()
    };
    let dp = descriptor_params();
    let da = compute_descriptors(&a.mesh, &a.ep, &spec, &dp).unwrap();
    let db = compute_descriptors(&b.mesh, &b.ep, &spec, &dp).unwrap();
    let mut pairs: Vec<Pair> = Vec::new();
    if cfg.landmarks {
        // As the stage: the hybrid match compares the whole frame descriptor.
        let rows = DescriptorRows {
            source: &da.data,
            target: &db.data,
            n_columns: da.n_columns,
        };
        let lp = LandmarkParams::default();
        pairs = dynmesh_landmarks::auto_landmarks(&a.mesh, &b.mesh, &lp, Some(&rows))
            .unwrap()
            .pairs;
    }
    let (d1, d2) = if pairs.is_empty() {
        (da.data.clone(), db.data.clone())
    } else {
        let family = spec0
            .terms()
            .iter()
            .map(|(f, _)| *f)
            .find(|f| f.is_spectral())
            .unwrap_or(Family::Wks);
        let ns = (N_DESCR / SUBSAMPLE).max(1);
        let f1 = spectral_filters(family, &a.ep.values, &a.ep.values, ns, &dp).unwrap();
        let f2 = spectral_filters(family, &a.ep.values, &b.ep.values, ns, &dp).unwrap();
        let (l1, l2) =
            dynmesh_landmarks::localized_descriptor_pair(&a.ep, &f1, &b.ep, &f2, &pairs).unwrap();
        (
            append_with_energy(&da.data, l1, &a.ep.mass, 1.0).unwrap(),
            append_with_energy(&db.data, l2, &b.ep.mass, 1.0).unwrap(),
        )
    };
    let weights = FitWeights {
        w_orient: if cfg.orientation { 1.0 } else { 0.0 },
        orientation: Orientation::Preserving,
        ..FitWeights::default()
    };
    let src = MapSide {
        mesh: &a.mesh,
        eigenpairs: &a.ep,
        k: K,
        descriptors: &d1,
    };
    let tgt = MapSide {
        mesh: &b.mesh,
        eigenpairs: &b.ep,
        k: K,
        descriptors: &d2,
    };
    let c = FitProblem::new(src, tgt, &weights).unwrap().solve().unwrap();
    let r = refine_pair(&c, a, b, cfg);
    (r, pairs.len())
}

fn refine_pair(c: &dynmesh_maps::FunctionalMap, a: &Frame, b: &Frame, cfg: &Config) -> Vec<u32> {
    match &cfg.extrinsic_refine {
        None => refine(c, &a.mesh, &a.ep, &b.ep, &cfg.refine, &cfg.opts),
        Some(term) => refine_extrinsic(
            c, &a.mesh, &b.mesh, &a.ep, &b.ep, &cfg.refine, &cfg.opts, term,
        ),
    }
    .unwrap()
    .p2p_21
}

fn configs() -> Vec<Config> {
    let ext = |w: f64| {
        Some(ExtrinsicTerm {
            weight: w,
            ..ExtrinsicTerm::default()
        })
    };
    // The engine's recommended configuration (extrinsic refinement at the
    // default weight, as `symmetry_mode: extrinsic` does).
    let rec = Config {
        name: "recommended",
        descriptor: Some("0.6*WKS + 0.4*MKS"),
        landmarks: true,
        orientation: true,
        extrinsic: true,
        refine: Refine::Auto,
        opts: RefineOptions::default(),
        extrinsic_refine: ext(EXTRINSIC_DEFAULT_WEIGHT),
    };
    vec![
        Config {
            name: "euclidean-nn",
            descriptor: None,
            ..rec.clone()
        },
        Config {
            name: "intrinsic (WKS+HKS)",
            descriptor: Some("WKS+HKS"),
            landmarks: false,
            orientation: false,
            extrinsic: false,
            extrinsic_refine: None,
            ..rec.clone()
        },
        Config {
            name: "intrinsic + orientation",
            descriptor: Some("0.6*WKS + 0.4*MKS"),
            landmarks: false,
            orientation: true,
            extrinsic: false,
            extrinsic_refine: None,
            ..rec.clone()
        },
        rec.clone(),
        Config {
            name: "recommended, no polish",
            extrinsic_refine: Some(ExtrinsicTerm {
                polish: 0,
                ..ExtrinsicTerm::default()
            }),
            ..rec.clone()
        },
        Config {
            name: "recommended, extrinsic_weight 0",
            extrinsic_refine: None,
            ..rec.clone()
        },
        Config {
            name: "recommended, extrinsic_weight 2",
            extrinsic_refine: ext(2.0),
            ..rec.clone()
        },
        Config {
            name: "recommended, extrinsic_weight 4",
            extrinsic_refine: ext(4.0),
            ..rec.clone()
        },
        Config {
            name: "recommended, no landmarks",
            landmarks: false,
            ..rec.clone()
        },
        Config {
            name: "recommended, icp",
            refine: Refine::Icp { max_iter: 50 },
            ..rec.clone()
        },
        Config {
            name: "recommended, refine none",
            refine: Refine::None,
            ..rec.clone()
        },
    ]
}

struct Case {
    name: String,
    a: usize,
    b: usize,
    truths: Vec<(&'static str, Vec<Truth>)>,
}

fn main() {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let wanted = |s: &str| filters.is_empty() || filters.iter().any(|f| s.contains(f.as_str()));
    let swing: f64 = std::env::args()
        .find_map(|a| a.strip_prefix("--swing=").map(|v| v.parse().expect("--swing=RAD")))
        .unwrap_or(0.8);
    let t0 = Instant::now();
    let m0 = camel(0);
    let n0 = m0.n_vertices();
    let l0 = diagonal(&m0);
    let mut meshes: Vec<TriMesh> = Vec::new();
    let mut cases: Vec<Case> = Vec::new();
    meshes.push(m0.clone()); // 0: frame 0

    // (a) deformed + shuffled.
    let perm = permutation(n0, 42);
    meshes.push(permuted(&deformed_with_scale(&m0, 0.03, l0), &perm));
    cases.push(Case {
        name: "deformed".into(),
        a: 0,
        b: 1,
        truths: vec![("perm", perm.iter().map(|&i| Truth::Vertex(i as u32)).collect())],
    });
    // (a') articulated (legs swung like a gallop) + shuffled.
    let perm_a = permutation(n0, 5);
    let art_index = meshes.len();
    meshes.push(permuted(&articulated(&m0, swing), &perm_a));
    cases.push(Case {
        name: "articulated".into(),
        a: 0,
        b: art_index,
        truths: vec![("perm", perm_a.iter().map(|&i| Truth::Vertex(i as u32)).collect())],
    });
    // (b) mirrored + shuffled.
    let perm_b = permutation(n0, 7);
    let mir = mirrored(&m0);
    let sigma = nearest_vertex(&m0, mir.vertices());
    let mir_index = meshes.len();
    meshes.push(permuted(&mir, &perm_b));
    cases.push(Case {
        name: "mirrored".into(),
        a: 0,
        b: mir_index,
        truths: vec![
            ("id", perm_b.iter().map(|&i| Truth::Vertex(i as u32)).collect()),
            (
                "spatial",
                perm_b.iter().map(|&i| Truth::Vertex(sigma[i])).collect(),
            ),
        ],
    });
    // (b') an exactly symmetric surface vs its deformed, shuffled mirror image.
    let (sym, sym_sigma) = mirror_symmetric_surface(4);
    let ns = sym.n_vertices();
    let perm_s = permutation(ns, 11);
    let sym_index = meshes.len();
    meshes.push(sym.clone());
    meshes.push(permuted(&mirrored(&symmetric_deformation(&sym)), &perm_s));
    cases.push(Case {
        name: "symmetric mirrored".into(),
        a: sym_index,
        b: sym_index + 1,
        truths: vec![
            ("id", perm_s.iter().map(|&i| Truth::Vertex(i as u32)).collect()),
            (
                "spatial",
                perm_s.iter().map(|&i| Truth::Vertex(sym_sigma[i] as u32)).collect(),
            ),
        ],
    });
    // (c) remeshed (and remeshed + deformed).
    let data = root().join("core/engine/benches/data");
    let rm = dynmesh_meshio::read_mesh(&data.join("camel0_remeshed.obj")).unwrap();
    let truth_c = read_truth(&data.join("camel0_remeshed_truth.txt"));
    assert_eq!(truth_c.len(), rm.n_vertices());
    assert!(
        truth_c
            .iter()
            .all(|t| matches!(t, Truth::Point(f, _) if (*f as usize) < m0.faces().len()))
    );
    meshes.push(rm.clone());
    cases.push(Case {
        name: "remeshed".into(),
        a: 0,
        b: meshes.len() - 1,
        truths: vec![("closest point", truth_c.clone())],
    });
    meshes.push(deformed_with_scale(&rm, 0.03, l0));
    cases.push(Case {
        name: "remeshed+deformed".into(),
        a: 0,
        b: meshes.len() - 1,
        truths: vec![("closest point", truth_c.clone())],
    });
    // The known-truth case nearest to a pair of camel frames: another
    // triangulation AND a large motion (the legs of the remeshed copy swung
    // as in `articulated`; the truth moves with the surface).
    meshes.push(articulated(&rm, swing));
    cases.push(Case {
        name: "remeshed+articulated".into(),
        a: 0,
        b: meshes.len() - 1,
        truths: vec![("closest point", truth_c)],
    });
    // (d) consecutive camel frames: the proxy truth, and the hand-picked
    // correspondences of the Python tool's landmark file (17 per pair).
    let base = meshes.len();
    for f in 1..10 {
        meshes.push(camel(f));
    }
    let picked =
        PrecomputedLandmarks::read(&root().join("examples/landmarks/landmark_int64.npy")).unwrap();
    for t in 0..9 {
        let ia = if t == 0 { 0 } else { base + t - 1 };
        let ib = base + t;
        let nn = nearest_vertex(&meshes[ia], meshes[ib].vertices());
        let mut hand = vec![Truth::Unknown; meshes[ib].n_vertices()];
        for (j, k) in picked.resolve(t).unwrap() {
            hand[k as usize] = Truth::Vertex(j);
        }
        cases.push(Case {
            name: format!("camel {t}->{}", t + 1),
            a: ia,
            b: ib,
            truths: vec![
                (PROXY, nn.iter().map(|&i| Truth::Vertex(i)).collect()),
                (HAND_PICKED, hand),
            ],
        });
    }
    let cases: Vec<Case> = cases.into_iter().collect();
    let cfgs: Vec<Config> = configs().into_iter().filter(|c| wanted(c.name)).collect();
    let any_case = cases.iter().any(|c| wanted(&c.name));
    let run_cases: Vec<&Case> = cases
        .iter()
        .filter(|c| !any_case || wanted(&c.name))
        .collect();
    let mut needed = vec![false; meshes.len()];
    for c in &run_cases {
        needed[c.a] = true;
        needed[c.b] = true;
    }
    let frames: Vec<Option<Frame>> = meshes
        .into_iter()
        .zip(&needed)
        .map(|(m, &n)| n.then(|| frame(m)))
        .collect();
    eprintln!("eigenpairs: {:.1} s", t0.elapsed().as_secs_f64());
    let graphs: Vec<Option<EdgeGraph>> = frames
        .iter()
        .map(|f| f.as_ref().map(|f| EdgeGraph::new(&f.mesh)))
        .collect();

    println!(
        "| case | truth | configuration | landmarks | mean err/√A | share > 0.1√A | side flips | seconds |"
    );
    println!("|---|---|---|---:|---:|---:|---:|---:|");
    // Per configuration: sums over the camel pairs, [proxy, hand-picked].
    let mut camel_sum: Vec<[(f64, f64, usize); 2]> = vec![[(0.0, 0.0, 0); 2]; cfgs.len()];
    for case in &run_cases {
        let (a, b) = (
            frames[case.a].as_ref().unwrap(),
            frames[case.b].as_ref().unwrap(),
        );
        for (ci, cfg) in cfgs.iter().enumerate() {
            let t = Instant::now();
            let (p2p, nl) = run_pair(a, b, cfg);
            let secs = t.elapsed().as_secs_f64();
            for (tn, truth) in &case.truths {
                let (m, s) = score(&a.mesh, graphs[case.a].as_ref().unwrap(), &p2p, truth);
                let flips = side_flips(&a.mesh, &b.mesh, &p2p);
                if case.name.starts_with("camel") {
                    let sum = &mut camel_sum[ci][usize::from(*tn == HAND_PICKED)];
                    sum.0 += m;
                    sum.1 += s;
                    sum.2 += 1;
                }
                println!(
                    "| {} | {tn} | {} | {nl} | {m:.4} | {:.1}% | {:.1}% | {secs:.2} |",
                    case.name,
                    cfg.name,
                    100.0 * s,
                    100.0 * flips
                );
            }
        }
    }
    if camel_sum.iter().any(|c| c[0].2 > 0) {
        println!("\nMean over the camel pairs (every pair has 17 hand-picked points):\n");
        println!(
            "| configuration | {PROXY}: mean err/√A | share > 0.1√A | {HAND_PICKED}: mean err/√A | share > 0.1√A |"
        );
        println!("|---|---:|---:|---:|---:|");
        for (cfg, sums) in cfgs.iter().zip(&camel_sum) {
            let [(pm, ps, pn), (hm, hs, hn)] = sums.map(|(m, s, n)| (m, s, n.max(1) as f64));
            println!(
                "| {} | {:.4} | {:.1}% | {:.4} | {:.1}% |",
                cfg.name,
                pm / pn,
                100.0 * ps / pn,
                hm / hn,
                100.0 * hs / hn
            );
        }
    }
    eprintln!("total: {:.1} s", t0.elapsed().as_secs_f64());
}
