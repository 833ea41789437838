//! Timing of the map metrics on 20×20 and 100×100 matrices (no PNG writing).
//! Run with `cargo bench -p dynmesh-map-analysis`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use dynmesh_map_analysis::{
    Matrix, diagonality, jensen_shannon, l1_distance, l2_distance, pearson, ranks, similarity,
    spearman,
};

/// A deterministic near-diagonal signed map with some off-diagonal noise.
fn sample(n: usize, seed: u64) -> Matrix {
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut data = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.1;
            let d = i as f64 - j as f64;
            data.push((-d * d / 4.0).exp() * if (i + j) % 2 == 0 { 1.0 } else { -1.0 } + noise);
        }
    }
    match Matrix::new(n, n, data) {
        Ok(m) => m,
        Err(e) => panic!("sample matrix: {e}"),
    }
}

/// Mean time per call over enough iterations to fill ~0.3 s.
fn time<T>(mut f: impl FnMut() -> T) -> Duration {
    let start = Instant::now();
    let mut iters = 0u32;
    while start.elapsed() < Duration::from_millis(300) || iters < 10 {
        black_box(f());
        iters += 1;
    }
    start.elapsed() / iters
}

fn main() {
    for n in [20, 100] {
        let a = sample(n, 1);
        let b = sample(n, 2);
        let t_diag = time(|| diagonality(black_box(&a)));
        let t_sim = time(|| similarity(black_box(&a), black_box(&b)));
        println!(
            "{n:>4}×{n:<4} diagonality (MI, ED, CDF, bandwidths): {:>10.2?}   similarity (JSD, Pearson, Spearman, L1, L2): {:>10.2?}",
            t_diag, t_sim
        );
        let (x, y) = (a.data(), b.data());
        println!(
            "           jensen_shannon {:>10.2?}   pearson {:>10.2?}   spearman {:>10.2?}   l1 {:>10.2?}   l2 {:>10.2?}",
            time(|| jensen_shannon(black_box(x), black_box(y))),
            time(|| pearson(black_box(x), black_box(y))),
            time(|| spearman(black_box(x), black_box(y))),
            time(|| l1_distance(black_box(x), black_box(y))),
            time(|| l2_distance(black_box(x), black_box(y))),
        );
        println!("           ranks {:>10.2?}", time(|| ranks(black_box(x))));
    }
}
