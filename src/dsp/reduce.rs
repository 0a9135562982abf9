//! Sums and maxima of long series without one long dependent chain.
//!
//! Element `i` goes to partial result `i mod 8`; the eight partials (which the compiler keeps
//! in SIMD lanes) are combined pairwise at the end, then the remainder's own result. The order
//! is fixed, so the bits are the same on every CPU; the value differs from a left-to-right sum
//! only by rounding (a bound of a few ulps of Σ|x| for the lengths used here; tested).

/// Σ x.
pub fn lane_sum(x: &[f64]) -> f64 {
    lanes(x, 0.0, |a, v| a + v, |a, b| a + b)
}

/// Σ x².
pub fn lane_sum_sq(x: &[f64]) -> f64 {
    lanes(x, 0.0, |a, v| a + v * v, |a, b| a + b)
}

/// max |x| (0 for an empty series; NaN is skipped like `f64::max` does).
pub fn lane_max_abs(x: &[f64]) -> f64 {
    lanes(x, 0.0, |a, v| a.max(v.abs()), f64::max)
}

/// Root mean square (0 for an empty series).
pub fn rms(x: &[f64]) -> f64 {
    (lane_sum_sq(x) / x.len().max(1) as f64).sqrt()
}

#[inline(always)]
fn lanes(
    x: &[f64],
    zero: f64,
    step: impl Fn(f64, f64) -> f64,
    join: impl Fn(f64, f64) -> f64,
) -> f64 {
    let mut acc = [zero; 8];
    let chunks = x.chunks_exact(8);
    let tail = chunks.remainder().iter().fold(zero, |a, &v| step(a, v));
    for c in chunks {
        for (a, &v) in acc.iter_mut().zip(c) {
            *a = step(*a, v);
        }
    }
    let [a0, a1, a2, a3, a4, a5, a6, a7] = acc;
    let body = join(
        join(join(a0, a4), join(a2, a6)),
        join(join(a1, a5), join(a3, a7)),
    );
    join(body, tail)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;

    /// Against left-to-right folds, every length from 0 to 40 and a long one: sums within
    /// 4·n·ε·Σ|x| (the standard bound for both orders together), the maximum exactly (max is
    /// exact in any order); sums of small integers exactly (no rounding at all).
    #[test]
    fn lane_reductions_equal_folds() {
        let x: Vec<f64> = (0..100_003)
            .map(|k| math::sin((k * 37) as f64 * 0.013) * (1.0 + (k % 7) as f64))
            .collect();
        for n in (0..=40).chain([100_003]) {
            let x = &x[..n];
            let abs: f64 = x.iter().map(|v| v.abs()).sum();
            let sq: f64 = x.iter().map(|v| v * v).sum();
            let tol = 4.0 * n as f64 * f64::EPSILON;
            assert!(
                (lane_sum(x) - x.iter().sum::<f64>()).abs() <= tol * abs,
                "sum {n}"
            );
            assert!((lane_sum_sq(x) - sq).abs() <= tol * sq, "sum sq {n}");
            let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert_eq!(lane_max_abs(x), m, "max {n}");
        }
        let ints: Vec<f64> = (0..1001).map(|k| (k % 17) as f64 - 8.0).collect();
        assert_eq!(lane_sum(&ints), ints.iter().sum::<f64>());
        assert_eq!(rms(&[3.0, -4.0, 3.0, -4.0]), (12.5f64).sqrt());
        assert_eq!(rms(&[]), 0.0);
    }
}
