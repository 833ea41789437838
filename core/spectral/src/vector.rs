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
        let len = self.a.len().min(self.b.len());
        let (a, b) = (&self.a[..len], &self.b[..len]);
        let mut acc = [0.0f64; 8];
        let ac = a.chunks_exact(8);
        let bc = b.chunks_exact(8);
        let (ra, rb) = (ac.remainder(), bc.remainder());
        for (x, y) in ac.zip(bc) {
            for l in 0..8 {
                acc[l] += x[l] * y[l];
            }
        }
        combine(&acc, ra.iter().zip(rb).map(|(x, y)| x * y).sum())
    }
}

/// The fixed order in which the eight partial sums of [`dot`] and
/// [`sum_in_order`] are combined, then the tail (summed in order) added.
#[inline(always)]
fn combine(acc: &[f64; 8], tail: f64) -> f64 {
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// The Euclidean norm, by [`dot`].
pub(crate) fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `Σᵢ f([c₀ᵢ, c₁ᵢ, …])` over the rows `i` the columns `cols` share, in
/// [`dot`]'s order: entry `i` goes to partial sum `i mod 8` (in chunks of
/// eight rows, so that no entry needs a bounds check), the partial sums
/// are combined by [`combine`] (so bit-reproducible; [`dot`] is this sum of
/// `aᵢbᵢ`). Inlined, so that it is vectorised under a caller's SIMD
/// dispatch.
#[inline(always)]
pub(crate) fn sum_in_order<const K: usize>(
    cols: [&[f64]; K],
    f: impl Fn([f64; K]) -> f64,
) -> f64 {
    let len = cols.iter().map(|c| c.len()).min().unwrap_or(0);
    let full = len / 8 * 8;
    let mut acc = [0.0f64; 8];
    for base in (0..full).step_by(8) {
        let chunk: [&[f64]; K] = cols.map(|c| &c[base..base + 8]);
        for (l, a) in acc.iter_mut().enumerate() {
            *a += f(chunk.map(|c| c[l]));
        }
    }
    combine(&acc, (full..len).map(|i| f(cols.map(|c| c[i]))).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summation_order_is_the_documented_one() {
        // Lane l sums the terms l, l + 8, …; the lanes are combined as
        // ((0+4) + (1+5)) + ((2+6) + (3+7)), then the tail is added in order.
        let mut rng = Lcg(11);
        for len in [0usize, 1, 5, 8, 13, 100, 1001] {
            let a: Vec<f64> = (0..len).map(|_| rng.next()).collect();
            let b: Vec<f64> = (0..len).map(|_| rng.next()).collect();
            let full = len / 8 * 8;
            let mut lane = [0.0f64; 8];
            for i in 0..full {
                lane[i % 8] += a[i] * b[i];
            }
            let mut tail = 0.0;
            for i in full..len {
                tail += a[i] * b[i];
            }
            let expected = ((lane[0] + lane[4]) + (lane[1] + lane[5]))
                + ((lane[2] + lane[6]) + (lane[3] + lane[7]))
                + tail;
            assert_eq!(dot(&a, &b).to_bits(), expected.to_bits(), "length {len}");
            let s = sum_in_order([&a[..], &b[..]], |[x, y]| x * y);
            assert_eq!(s.to_bits(), expected.to_bits(), "length {len}");
        }
    }
}
