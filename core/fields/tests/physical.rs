//! Tests of the physical fields against closed-form deformations, map
//! permutations, collapsed maps, the writers and the camel sequence.

#![allow(clippy::unwrap_used)]

mod support;

use dynmesh_fields::*;
use dynmesh_mesh::TriMesh;
use dynmesh_mesh::operators::{mean_curvature, vertex_normals};
use dynmesh_mesh::shapes::{icosphere, planar_grid};

fn identity(n: usize) -> Vec<u32> {
    (0..n as u32).collect()
}

fn mapped(mesh: &TriMesh, f: impl Fn([f64; 3]) -> [f64; 3]) -> TriMesh {
    mesh.with_vertices(mesh.vertices().iter().map(|p| f(*p)).collect())
        .unwrap()
}

fn assert_all(name: &str, values: &[f64], expected: impl Fn(usize) -> f64, tol: f64) {
    for (j, v) in values.iter().enumerate() {
        let e = expected(j);
        assert!(
            (v - e).abs() <= tol * (1.0 + e.abs()),
            "{name}[{j}] = {v}, expected {e}"
        );
    }
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

#[test]
fn uniform_scaling_with_identity_map() {
    let s = 1.7;
    let dt = 0.5;
    let prev = icosphere(3, 1.3);
    let cur = mapped(&prev, |p| [s * p[0], s * p[1], s * p[2]]);
    let n = prev.n_vertices();
    let t = compute_transition(&prev, &cur, &identity(n), None, dt).unwrap();
    let f = &t.fields;
    let tol = 1e-12;
    assert_all("area_ratio", &f.area_ratio, |_| s * s, tol);
    assert_all("stretch_max", &f.stretch_max, |_| s, tol);
    assert_all("stretch_min", &f.stretch_min, |_| s, tol);
    assert_all("shear_anisotropy", &f.shear_anisotropy, |_| 0.0, tol);
    assert_all("max_shear_strain", &f.max_shear_strain, |_| 0.0, tol);
    assert_all("strain", &f.strain, |_| s - 1.0, tol);
    assert_all("area_strain", &f.area_strain, |_| s * s - 1.0, tol);
    assert_all("dilatation_log", &f.dilatation_log, |_| 2.0 * s.ln(), tol);
    assert_all(
        "principal_strain_max",
        &f.principal_strain_max,
        |_| 0.5 * (s * s - 1.0),
        tol,
    );
    assert_all(
        "principal_strain_min",
        &f.principal_strain_min,
        |_| 0.5 * (s * s - 1.0),
        tol,
    );
    assert_all(
        "elastic_energy_density",
        &f.elastic_energy_density,
        |_| 2.0 * (s - 1.0).powi(2),
        tol,
    );
    let pv = prev.vertices();
    assert_all(
        "velocity",
        &f.velocity,
        |j| (s - 1.0) * norm(pv[j]) / dt,
        tol,
    );
    assert_all("acceleration", &f.acceleration, |_| 0.0, 0.0);
    assert_all("normal_rotation", &f.normal_rotation, |_| 0.0, 1e-7);
    // On the sphere the normal is nearly radial: d·N ≈ (s − 1)|v|.
    let normals = vertex_normals(&cur);
    assert_all(
        "normal_flow",
        &f.normal_flow,
        |j| {
            (s - 1.0)
                * (pv[j][0] * normals[j][0] + pv[j][1] * normals[j][1] + pv[j][2] * normals[j][2])
        },
        tol,
    );
    let h = mean_curvature(&prev);
    assert_all(
        "curvature_change",
        &f.curvature_change,
        |j| h[j] * (1.0 / s - 1.0),
        1e-10,
    );
    let m = t.metrics;
    assert!((m.area_ratio - s * s).abs() < 1e-12);
    assert!((m.volume_ratio - s.powi(3)).abs() < 1e-12);
    assert_eq!(m.p2p_injectivity, 1.0);
    assert_eq!(m.collapsed_faces_fraction, 0.0);
    assert!((m.mean_abs_strain - (s - 1.0)).abs() < 1e-12);
    assert!((m.mean_abs_area_strain - (s * s - 1.0)).abs() < 1e-12);
    assert!(m.mean_shear_anisotropy.abs() < 1e-12);
    assert!((m.mean_elastic_energy_density - 2.0 * (s - 1.0).powi(2)).abs() < 1e-12);
    // total energy = density × reference area.
    let a0 = dynmesh_mesh::operators::area(&prev);
    assert!((m.total_elastic_energy - 2.0 * (s - 1.0).powi(2) * a0).abs() < 1e-10);
    assert!((m.max_speed - (s - 1.0) * 1.3 / dt).abs() < 1e-12);
    assert!((m.mean_speed - (s - 1.0) * 1.3 / dt).abs() < 1e-12);
    assert!(m.mean_normal_rotation_deg.abs() < 1e-5);
    for v in m.values() {
        assert!(v.is_finite());
    }
}

/// Rotation by `theta` about the unit axis `a` (Rodrigues).
fn rotate(p: [f64; 3], a: [f64; 3], theta: f64) -> [f64; 3] {
    let (c, s) = (theta.cos(), theta.sin());
    let d = a[0] * p[0] + a[1] * p[1] + a[2] * p[2];
    let x = [
        a[1] * p[2] - a[2] * p[1],
        a[2] * p[0] - a[0] * p[2],
        a[0] * p[1] - a[1] * p[0],
    ];
    [0, 1, 2].map(|k| p[k] * c + x[k] * s + a[k] * d * (1.0 - c))
}

#[test]
fn rigid_motion_with_identity_map() {
    let len = (1.0f64 + 4.0 + 9.0).sqrt();
    let axis = [1.0 / len, 2.0 / len, 3.0 / len];
    let theta = 0.4;
    let shift = [0.3, -1.2, 2.5];
    let prev = icosphere(3, 0.8);
    let cur = mapped(&prev, |p| {
        let r = rotate(p, axis, theta);
        [r[0] + shift[0], r[1] + shift[1], r[2] + shift[2]]
    });
    let n = prev.n_vertices();
    let t = compute_transition(&prev, &cur, &identity(n), None, 1.0).unwrap();
    let f = &t.fields;
    let tol = 1e-12;
    for (name, expected) in [
        ("strain", 0.0),
        ("area_strain", 0.0),
        ("stretch_max", 1.0),
        ("stretch_min", 1.0),
        ("principal_strain_max", 0.0),
        ("principal_strain_min", 0.0),
        ("shear_anisotropy", 0.0),
        ("max_shear_strain", 0.0),
        ("elastic_energy_density", 0.0),
        ("area_ratio", 1.0),
        ("dilatation_log", 0.0),
        ("curvature_change", 0.0),
    ] {
        assert_all(
            name,
            f.get(name).unwrap(),
            |_| expected,
            if name == "curvature_change" {
                1e-10
            } else {
                tol
            },
        );
    }
    let pv = prev.vertices();
    let cv = cur.vertices();
    assert_all(
        "velocity",
        &f.velocity,
        |j| norm([0, 1, 2].map(|k| cv[j][k] - pv[j][k])),
        tol,
    );
    // The angle between N and R N for a rotation by theta about a:
    // cos φ = cos θ + (1 − cos θ)(N·a)².
    let n0 = vertex_normals(&prev);
    assert_all(
        "normal_rotation",
        &f.normal_rotation,
        |j| {
            let na = n0[j][0] * axis[0] + n0[j][1] * axis[1] + n0[j][2] * axis[2];
            (theta.cos() + (1.0 - theta.cos()) * na * na)
                .clamp(-1.0, 1.0)
                .acos()
        },
        1e-7,
    );
    let max_rot = f.normal_rotation.iter().copied().fold(0.0, f64::max);
    assert!(
        (max_rot - theta).abs() < 0.02,
        "max normal rotation {max_rot} vs {theta}"
    );
    let m = t.metrics;
    assert!(m.total_elastic_energy.abs() < 1e-20);
    assert!((m.area_ratio - 1.0).abs() < 1e-12 && (m.volume_ratio - 1.0).abs() < 1e-12);
    assert!(m.mean_normal_rotation_deg > 5.0 && m.mean_normal_rotation_deg < theta.to_degrees());
}

/// A smooth non-rigid deformation, so that every field is non-trivial.
fn wobble(p: [f64; 3], a: f64) -> [f64; 3] {
    [
        p[0] * (1.0 + 0.3 * a * p[1]) + 0.1 * a,
        p[1] + 0.2 * a * (2.0 * p[2]).sin(),
        p[2] * (1.0 - 0.25 * a * p[0] * p[0]),
    ]
}

/// `mesh` with its vertices relabelled (`new vertex k = old vertex perm[k]`)
/// and its faces reversed in order and rotated in their corners.
fn shuffled(mesh: &TriMesh, perm: &[u32]) -> TriMesh {
    let mut inv = vec![0u32; perm.len()];
    for (k, &p) in perm.iter().enumerate() {
        inv[p as usize] = k as u32;
    }
    let v = perm.iter().map(|&p| mesh.vertices()[p as usize]).collect();
    let f = mesh
        .faces()
        .iter()
        .rev()
        .map(|f| [inv[f[1] as usize], inv[f[2] as usize], inv[f[0] as usize]])
        .collect();
    TriMesh::new(v, f).unwrap()
}

fn permutation(n: usize, seed: u64) -> Vec<u32> {
    let mut p: Vec<u32> = (0..n as u32).collect();
    let mut x = seed;
    for i in (1..n).rev() {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        p.swap(i, ((x >> 33) % (i as u64 + 1)) as usize);
    }
    p
}

#[test]
fn shuffled_copy_gives_the_permuted_fields() {
    let m0 = icosphere(3, 1.0);
    let m1 = mapped(&m0, |p| wobble(p, 1.0));
    let m2 = mapped(&m0, |p| wobble(p, 1.8));
    let n = m0.n_vertices();
    let plain = compute_sequence(
        &[m0.clone(), m1.clone(), m2.clone()],
        &[identity(n), identity(n)],
        0.7,
    )
    .unwrap();

    let s1 = permutation(n, 1);
    let s2 = permutation(n, 2);
    let mut inv1 = vec![0u32; n];
    for (k, &p) in s1.iter().enumerate() {
        inv1[p as usize] = k as u32;
    }
    let map1: Vec<u32> = s1.clone();
    let map2: Vec<u32> = s2.iter().map(|&p| inv1[p as usize]).collect();
    let shuf = compute_sequence(
        &[m0.clone(), shuffled(&m1, &s1), shuffled(&m2, &s2)],
        &[map1, map2],
        0.7,
    )
    .unwrap();

    for (t, perm) in [(1usize, &s1), (2, &s2)] {
        let a = &plain.frames[t];
        let b = &shuf.frames[t];
        for ((name, fa), (_, fb)) in a
            .fields
            .scalar_fields()
            .iter()
            .zip(b.fields.scalar_fields().iter())
        {
            let nontrivial = fa.iter().any(|x| x.abs() > 1e-6 && (x - 1.0).abs() > 1e-6);
            assert!(
                nontrivial || *name == "acceleration" && t == 1,
                "{name} is trivial at frame {t}"
            );
            for k in 0..n {
                let (x, y) = (fa[perm[k] as usize], fb[k]);
                assert!(
                    (x - y).abs() <= 1e-10 * (1.0 + x.abs()),
                    "frame {t} {name}[{k}]: {y} vs {x}"
                );
            }
        }
        for (k, &p) in perm.iter().enumerate() {
            assert_eq!(a.color_transfer[p as usize], b.color_transfer[k]);
        }
        let (ma, mb) = (a.metrics.unwrap().values(), b.metrics.unwrap().values());
        for (i, (x, y)) in ma.iter().zip(&mb).enumerate() {
            assert!(
                (x - y).abs() <= 1e-10 * (1.0 + x.abs()),
                "frame {t} {}: {y} vs {x}",
                METRIC_COLUMNS[i]
            );
        }
    }
}

#[test]
fn collapsed_faces_are_excluded_and_counted() {
    let prev = icosphere(2, 1.0);
    let cur = mapped(&prev, |p| wobble(p, 0.5));
    let n = prev.n_vertices();
    let (j, k) = {
        let f = prev.faces()[7];
        (f[0], f[1])
    };
    let mut p2p = identity(n);
    p2p[j as usize] = k;
    let t = compute_transition(&prev, &cur, &p2p, None, 1.0).unwrap();
    let sharing: Vec<usize> = prev
        .faces()
        .iter()
        .enumerate()
        .filter(|(_, f)| f.contains(&j) && f.contains(&k))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(sharing.len(), 2);
    let collapsed: Vec<usize> = (0..prev.n_faces())
        .filter(|&i| t.faces.collapsed[i])
        .collect();
    assert_eq!(collapsed, sharing);
    assert_eq!(t.faces.n_collapsed(), 2);
    assert!((t.metrics.collapsed_faces_fraction - 2.0 / prev.n_faces() as f64).abs() < 1e-15);
    assert!((t.metrics.p2p_injectivity - (n - 1) as f64 / n as f64).abs() < 1e-15);
    assert_eq!(t.n_collapsed_edges, 1);
    for (name, values) in t.fields.scalar_fields() {
        for (i, v) in values.iter().enumerate() {
            assert!(v.is_finite(), "{name}[{i}] = {v}");
        }
    }
    for v in t.metrics.values() {
        assert!(v.is_finite());
    }
    // The faces around j now span from k: stretched, but finite.
    assert!(t.fields.stretch_max[j as usize] > 1.0);

    // A vertex all of whose faces collapse gets NaN in the face fields.
    let tri = TriMesh::new(
        vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        vec![[0, 1, 2]],
    )
    .unwrap();
    let t = compute_transition(&tri, &tri, &[0, 0, 2], None, 1.0).unwrap();
    assert_eq!(t.metrics.collapsed_faces_fraction, 1.0);
    assert!(t.fields.stretch_max.iter().all(|v| v.is_nan()));
    assert!(t.fields.strain[0].is_finite() && t.fields.strain[1].is_finite());
    assert!(t.metrics.mean_shear_anisotropy.is_nan() && t.metrics.total_elastic_energy == 0.0);
}

#[test]
fn simple_shear_of_a_planar_grid() {
    let g = 0.6;
    let prev = planar_grid(8, 6, 2.0);
    let cur = mapped(&prev, |p| [p[0] + g * p[1], p[1], 0.0]);
    let n = prev.n_vertices();
    let t = compute_transition(&prev, &cur, &identity(n), None, 1.0).unwrap();
    let l1 = (1.0 + g * g / 4.0).sqrt() + g / 2.0;
    let l2 = 1.0 / l1;
    for i in 0..prev.n_faces() {
        assert!((t.faces.stretch_max[i] - l1).abs() < 1e-13);
        assert!((t.faces.stretch_min[i] - l2).abs() < 1e-13);
    }
    let f = &t.fields;
    let tol = 1e-12;
    assert_all("stretch_max", &f.stretch_max, |_| l1, tol);
    assert_all("stretch_min", &f.stretch_min, |_| l2, tol);
    assert_all("area_ratio", &f.area_ratio, |_| 1.0, tol);
    assert_all("dilatation_log", &f.dilatation_log, |_| 0.0, tol);
    assert_all("area_strain", &f.area_strain, |_| 0.0, tol);
    assert_all(
        "shear_anisotropy",
        &f.shear_anisotropy,
        |_| 2.0 * (g / 2.0).asinh(),
        tol,
    );
    assert_all(
        "max_shear_strain",
        &f.max_shear_strain,
        |_| 0.5 * g * (1.0 + g * g / 4.0).sqrt(),
        tol,
    );
    assert_all(
        "principal_strain_max",
        &f.principal_strain_max,
        |_| 0.5 * (l1 * l1 - 1.0),
        tol,
    );
    assert_all(
        "elastic_energy_density",
        &f.elastic_energy_density,
        |_| (l1 - 1.0).powi(2) + (l2 - 1.0).powi(2),
        tol,
    );
    assert_all("normal_flow", &f.normal_flow, |_| 0.0, tol);
    assert_all("normal_rotation", &f.normal_rotation, |_| 0.0, tol);
    let pv = prev.vertices();
    assert_all("tangential_flow", &f.tangential_flow, |j| g * pv[j][1], tol);
    assert!(
        t.metrics.volume_ratio.is_nan(),
        "a flat grid encloses no volume"
    );
    assert!((t.metrics.area_ratio - 1.0).abs() < 1e-12);
}

#[test]
fn reference_frame_and_colour_chain() {
    let m0 = icosphere(2, 1.0);
    let n = m0.n_vertices();
    let m1 = mapped(&m0, |p| wobble(p, 1.0));
    // A map that sends every vertex to vertex 0 except itself for vertex 5.
    let mut p2p = vec![0u32; n];
    p2p[5] = 5;
    let seq = compute_sequence(&[m0.clone(), m1], &[p2p], 1.0).unwrap();
    let f0 = &seq.frames[0];
    assert!(f0.metrics.is_none() && f0.faces.is_none());
    for (name, values) in f0.fields.scalar_fields() {
        let expect = if name.starts_with("stretch") || name == "area_ratio" {
            1.0
        } else {
            0.0
        };
        assert!(values.iter().all(|v| *v == expect), "{name}");
    }
    let c0 = reference_colors(&m0);
    assert_eq!(f0.color_transfer, c0);
    assert!(c0.iter().flatten().all(|c| (0.0..=1.0).contains(c)));
    let c1 = &seq.frames[1].color_transfer;
    assert_eq!(c1[5], c0[5]);
    assert_eq!(c1[7], c0[0]);
    let m = seq.frames[1].metrics.unwrap();
    assert!((m.p2p_injectivity - 2.0 / n as f64).abs() < 1e-15);
    assert_eq!(m.collapsed_faces_fraction, 1.0);
}

#[test]
fn acceleration_of_a_uniform_and_a_changing_motion() {
    let m0 = icosphere(1, 1.0);
    let n = m0.n_vertices();
    let shift = |m: &TriMesh, x: f64| mapped(m, |p| [p[0] + x, p[1], p[2]]);
    let dt = 0.5;
    // Uniform motion: 0.1 per frame ⇒ zero acceleration.
    let seq = compute_sequence(
        &[m0.clone(), shift(&m0, 0.1), shift(&m0, 0.2)],
        &[identity(n), identity(n)],
        dt,
    )
    .unwrap();
    assert!(seq.frames[1].fields.acceleration.iter().all(|a| *a == 0.0));
    assert_all(
        "acceleration",
        &seq.frames[2].fields.acceleration,
        |_| 0.0,
        1e-12,
    );
    assert_all(
        "velocity",
        &seq.frames[2].fields.velocity,
        |_| 0.1 / dt,
        1e-12,
    );
    // Speeding up: 0.1 then 0.3 ⇒ ‖Δd‖/dt² = 0.2/0.25.
    let seq = compute_sequence(
        &[m0.clone(), shift(&m0, 0.1), shift(&m0, 0.4)],
        &[identity(n), identity(n)],
        dt,
    )
    .unwrap();
    assert_all(
        "acceleration",
        &seq.frames[2].fields.acceleration,
        |_| 0.2 / (dt * dt),
        1e-12,
    );
}

#[test]
fn bad_inputs_are_errors_naming_the_transition() {
    let m0 = icosphere(1, 1.0);
    let n = m0.n_vertices();
    let m1 = icosphere(1, 1.1);
    let err = compute_sequence(
        &[m0.clone(), m1.clone(), m1.clone()],
        &[identity(n), identity(n - 1)],
        1.0,
    )
    .unwrap_err();
    assert!(matches!(err, FieldsError::MapLength { .. }));
    assert!(err.to_string().contains("T0001_T0002"), "{err}");
    let mut bad = identity(n);
    bad[3] = n as u32;
    let err = compute_sequence(&[m0.clone(), m1.clone()], &[bad], 1.0).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("T0000_T0001") && msg.contains("entry 3"),
        "{msg}"
    );
    assert!(matches!(
        compute_sequence(&[m0.clone(), m1.clone()], &[identity(n)], 0.0),
        Err(FieldsError::BadDt(_))
    ));
    assert!(matches!(
        compute_sequence(std::slice::from_ref(&m0), &[identity(n)], 1.0),
        Err(FieldsError::MapCount { .. })
    ));
    assert!(matches!(
        compute_sequence::<Vec<u32>>(&[], &[], 1.0),
        Err(FieldsError::EmptySequence)
    ));
    assert!(compute_transition(&m0, &m1, &identity(n), Some(&[[0.0; 3]]), 1.0).is_err());
    // The stepper is unchanged by a failed step.
    let (mut stepper, _) = PhysicsStepper::new(&m0, 1.0).unwrap();
    assert!(stepper.step(&m1, &identity(n + 1)).is_err());
    assert_eq!(stepper.frame(), 0);
    assert!(stepper.step(&m1, &identity(n)).is_ok());
    assert_eq!(stepper.frame(), 1);
}

#[test]
fn written_files_read_back() {
    let m0 = icosphere(2, 1.0);
    let n = m0.n_vertices();
    let meshes = vec![
        m0.clone(),
        mapped(&m0, |p| wobble(p, 0.6)),
        mapped(&m0, |p| wobble(p, 1.2)),
    ];
    let seq = compute_sequence(&meshes, &[identity(n), identity(n)], 1.0).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join(PHYSICAL_FIELDS_DIR);
    let files = write_physical_fields(&dir, &meshes, &seq, true).unwrap();
    assert_eq!(files.frames.len(), 3);
    assert_eq!(files.frames[2], dir.join("frame_0002.npz"));
    assert_eq!(files.plots.len(), METRIC_COLUMNS.len() + 1);
    for p in &files.plots {
        assert!(p.starts_with(dir.join(PLOTS_DIR)) && std::fs::metadata(p).unwrap().len() > 1000);
    }

    let arrays = support::read_npz(&files.frames[1]).unwrap();
    let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
    let mut expected = vec!["vertices", "faces", "color_transfer"];
    expected.extend(SCALAR_FIELD_NAMES);
    assert_eq!(names, expected);
    let get = |name: &str| &arrays.iter().find(|(n, _)| n == name).unwrap().1;
    assert_eq!(get("vertices").shape(), &[n, 3]);
    assert_eq!(
        get("vertices").as_f64().unwrap()[3..6],
        meshes[1].vertices()[1]
    );
    assert_eq!(get("faces").shape(), &[m0.n_faces(), 3]);
    assert_eq!(
        get("faces").dtype_name(),
        dynmesh_report::NpyArray::I64 {
            shape: vec![0],
            data: vec![]
        }
        .dtype_name()
    );
    assert_eq!(
        get("faces").as_i64().unwrap()[..3],
        meshes[1].faces()[0].map(i64::from)
    );
    assert_eq!(get("color_transfer").shape(), &[n, 3]);
    for (name, values) in seq.frames[1].fields.scalar_fields() {
        assert_eq!(get(name).shape(), &[n]);
        assert_eq!(get(name).as_f64().unwrap(), values, "{name}");
    }

    let csv = read_global_metrics_csv(&files.csv).unwrap();
    assert_eq!(csv.labels, ["T0000_T0001", "T0001_T0002"]);
    assert_eq!(csv.frame_to, [1.0, 2.0]);
    assert_eq!(csv.metrics, seq.global_metrics());
    let text = std::fs::read_to_string(&files.csv).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        format!(
            "transition,frame_from,frame_to,{}",
            METRIC_COLUMNS.join(",")
        )
    );

    // Plots from the CSV alone, next to it.
    let other = tmp.path().join("copy");
    std::fs::create_dir_all(&other).unwrap();
    std::fs::copy(&files.csv, other.join(GLOBAL_METRICS_CSV)).unwrap();
    let plots = plot_global_physical_metrics(&other.join(GLOBAL_METRICS_CSV)).unwrap();
    assert!(
        plots
            .iter()
            .all(|p| p.starts_with(other.join(PLOTS_DIR)) && p.exists())
    );

    // A CSV without a column: the error names the file and the column.
    let cut: String = text
        .lines()
        .map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(3 + 6); // mean_abs_strain (after the label, the 2 frame columns and 6 metrics)
            cells.join(",") + "\n"
        })
        .collect();
    let bad = tmp.path().join("bad.csv");
    std::fs::write(&bad, cut).unwrap();
    let err = plot_global_physical_metrics(&bad).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("bad.csv") && msg.contains("mean_abs_strain"),
        "{msg}"
    );
}

#[test]
fn camel_sequence_with_nearest_vertex_maps() {
    let meshes = support::camel_frames(10).unwrap();
    let maps: Vec<Vec<u32>> = meshes
        .windows(2)
        .map(|w| support::nearest_vertex_map(&w[0], &w[1]))
        .collect();
    let seq = compute_sequence(&meshes, &maps, 1.0).unwrap();
    assert_eq!(seq.frames.len(), 10);
    for (k, m) in seq.global_metrics().iter().enumerate() {
        for (name, v) in METRIC_COLUMNS.iter().zip(m.values()) {
            assert!(v.is_finite(), "transition {k}: {name} = {v}");
        }
        assert!(m.p2p_injectivity > 0.3 && m.p2p_injectivity <= 1.0, "{m:?}");
        assert!(m.collapsed_faces_fraction < 0.7, "{m:?}");
        assert!(m.area_ratio > 0.8 && m.area_ratio < 1.25, "{m:?}");
    }
    let face_fields = &SCALAR_FIELD_NAMES[8..];
    for (frame, mesh) in seq.frames.iter().zip(&meshes) {
        let n = mesh.n_vertices();
        let normals = vertex_normals(mesh);
        // Vertices with at least one valid (non-collapsed) face.
        let mut has_face = vec![frame.faces.is_none(); n];
        if let Some(f) = &frame.faces {
            for (i, c) in f.collapsed.iter().enumerate() {
                assert_eq!(*c, f.stretch_max[i].is_nan());
                if !c {
                    for &v in &mesh.faces()[i] {
                        has_face[v as usize] = true;
                    }
                }
            }
        }
        for (name, values) in frame.fields.scalar_fields() {
            assert!(
                values.iter().all(|v| !v.is_infinite()),
                "frame {} {name}",
                frame.frame
            );
            let nan = values.iter().filter(|v| v.is_nan()).count();
            // NaN only where documented: the face fields exactly at the
            // vertices without a valid face, the edge strain at vertices
            // without a valid edge (a subset); the kinematic fields never.
            if face_fields.contains(&name) || name == "area_strain" {
                for (j, v) in values.iter().enumerate() {
                    assert_eq!(
                        v.is_nan(),
                        !has_face[j],
                        "frame {} {name}[{j}]",
                        frame.frame
                    );
                }
            } else if name == "strain" {
                assert!(values.iter().zip(&has_face).all(|(v, h)| !v.is_nan() || !h));
            } else if name == "normal_flow" || name == "tangential_flow" {
                for (j, v) in values.iter().enumerate() {
                    assert_eq!(
                        v.is_nan(),
                        normals[j] == [0.0; 3],
                        "frame {} {name}[{j}]",
                        frame.frame
                    );
                }
            } else if name == "velocity" || name == "acceleration" {
                assert_eq!(nan, 0, "frame {} {name}", frame.frame);
            }
            assert!(nan * 4 < n, "frame {} {name}: {nan} NaN", frame.frame);
        }
        let mut filled = frame.fields.clone();
        filled.fill_undefined();
        for (_, values) in filled.scalar_fields() {
            assert!(values.iter().all(|v| v.is_finite()));
        }
        assert!(
            frame
                .color_transfer
                .iter()
                .flatten()
                .all(|c| (0.0..=1.0).contains(c))
        );
    }
}
