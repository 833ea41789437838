//! Frame writing throughput: 10 frames of a 10,242-vertex icosphere with 14
//! point fields (13 scalars + velocity), as OBJ + `.npz` side-car and as VTP
//! (fields inside); then reading them back.
//!
//! Run with `cargo bench -p dynmesh-trajectory --bench frames`.

use std::time::Instant;

use dynmesh_trajectory::{FrameFormat, PointField, load_trajectory, write_frame};

const FRAMES: usize = 10;

fn fields(n: usize, k: usize) -> Vec<PointField> {
    let names = [
        "concentration",
        "mean_curvature",
        "gaussian_curvature",
        "speed",
        "normal_velocity",
        "active_tension",
        "active_torque",
        "tension",
        "normal_force",
        "strain_rate",
        "stimulus",
        "reference_curvature",
        "inhibitor",
    ];
    let mut out: Vec<PointField> = names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            PointField::scalar(*name, (0..n).map(|i| ((i * 31 + j * 7 + k) as f64 * 0.618_033_988_7).sin()).collect())
        })
        .collect();
    out.push(PointField::vector(
        "velocity",
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.1 + k as f64;
                [t.cos(), t.sin(), (0.5 * t).cos() / 3.0]
            })
            .collect(),
    ));
    out
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mesh = dynmesh_mesh::shapes::icosphere(5, 1.0);
    let n = mesh.n_vertices();
    let all: Vec<Vec<PointField>> = (0..FRAMES).map(|k| fields(n, k)).collect();
    println!("{FRAMES} frames, {n} vertices, {} faces, {} fields", mesh.n_faces(), all[0].len());
    for (label, formats) in [("obj+npz", vec![FrameFormat::Obj]), ("vtp", vec![FrameFormat::Vtp])] {
        let dir = tempfile::tempdir()?;
        let t = Instant::now();
        let mut bytes = 0u64;
        for (k, f) in all.iter().enumerate() {
            for p in write_frame(dir.path(), k, &mesh, f, &formats, true)? {
                bytes += std::fs::metadata(&p)?.len();
            }
        }
        let write_ms = t.elapsed().as_secs_f64() * 1e3 / FRAMES as f64;
        let t = Instant::now();
        let frames = load_trajectory(dir.path(), formats.first().copied())?;
        let read_ms = t.elapsed().as_secs_f64() * 1e3 / FRAMES as f64;
        assert_eq!(frames.len(), FRAMES);
        assert_eq!(frames[FRAMES - 1].fields, all[FRAMES - 1]);
        println!(
            "{label:>8}: write {write_ms:7.1} ms/frame, read {read_ms:7.1} ms/frame, {:.2} MB/frame",
            bytes as f64 / FRAMES as f64 / 1e6
        );
    }
    Ok(())
}
