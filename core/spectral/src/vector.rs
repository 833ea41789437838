//! Dense-vector helpers shared by the solvers: a fixed-order dot product
//! (so that every result is bit-reproducible) and the deterministic
//! generator of their start vectors.

/// A deterministic uniform generator in `[-0.5, 0.5)` (64-bit LCG, top bits).
pub(crate) struct Lcg(pub(crate) u64);

impl Lcg {
    pub(crate) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    }
}

/// `aᵀb` with eight interleaved partial sums (vectorisable, and a fixed
/// summation order, so bit-reproducible), under the best SIMD instruction
/// set of the machine (runtime dispatch: the same operations in the same
/// order, four lanes wide with AVX2 instead of two, so the same bits).
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    faer::traits::pulp::Arch::new().dispatch(Dot { a, b })
}

struct Dot<'a> {
    a: &'a [f64],
    b: &'a [f64],
}

impl faer::traits::pulp::WithSimd for Dot<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: faer::traits::pulp::Simd>(self, _simd: S) -> f64 {
        dot_in_order(self.a, self.b)
    }
}

#[inline(always)]
fn dot_in_order(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut acc = [0.0f64; 8];
    let ac = a.chunks_exact(8);
    let bc = b.chunks_exact(8);
    let (ra, rb) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// The Euclidean norm, by [`dot`].
pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `Σ f(i)` for `i < len` with eight interleaved partial sums, combined as
/// in [`dot`] (a fixed order, so bit-reproducible). Inlined, so that it is
/// vectorised under a caller's SIMD dispatch.
#[inline(always)]
pub(crate) fn sum_in_order(len: usize, f: impl Fn(usize) -> f64) -> f64 {
    let mut acc = [0.0f64; 8];
    let full = len / 8 * 8;
    for base in (0..full).step_by(8) {
        for (l, a) in acc.iter_mut().enumerate() {
            *a += f(base + l);
        }
    }
    let tail: f64 = (full..len).map(&f).sum();
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sum_in_order_is_the_dot_products_order() {
        let mut rng = Lcg(11);
        for len in [0usize, 1, 5, 8, 13, 100, 1001] {
            let a: Vec<f64> = (0..len).map(|_| rng.next()).collect();
            let b: Vec<f64> = (0..len).map(|_| rng.next()).collect();
            let s = sum_in_order(len, |i| a[i] * b[i]);
            assert_eq!(s.to_bits(), dot(&a, &b).to_bits(), "length {len}");
        }
    }
}
