//! The one SIMD dispatch of slipsim's own kernels, and what keeps their results the same bits on
//! every CPU.
//!
//! # Contract
//! A kernel gives the same bits whatever vector width it is run at: 1 lane (pulp's scalar
//! fallback, also what a CPU without AVX2 and FMA gets), 2 (aarch64 NEON), 4 (x86-64 AVX2, pulp's
//! V3) or 8 (AVX-512, V4). Three rules make that hold, and every kernel under [`dispatch`] keeps
//! them:
//! - **Every multiply-add is fused**, `mul_add_f64s`, never pulp's `mul_add_e_f64s` (fused on V3
//!   and V4 but a separate multiply and add on the scalar fallback). A scalar loop beside a
//!   vector one uses `f64::mul_add` where the vector one fuses (it is correctly rounded, in
//!   hardware or not).
//! - **Element-wise work is per element**: a lane never sees another lane's value, so the width
//!   only changes how many elements are done at once.
//! - **Sums across elements have one order**: [`LOGICAL_LANES`] (8) logical lanes, element `m`
//!   going to lane `m mod 8` and summed there in increasing `m`, then the eight lanes added as one
//!   fixed tree, `((t0 + t4) + (t2 + t6)) + ((t1 + t5) + (t3 + t7))` ([`reduce8`]). A kernel at
//!   width L keeps 8/L vector accumulators ([`groups`]); every array is padded to a multiple of 8
//!   (`sim::eom::SIMD_PAD`), so there is no tail.
//!
//! Transcendentals and FFTs have one implementation each as well (see `math` and
//! `math::fft`); the dense decompositions that feed the time simulation are ours, scalar and in
//! a fixed order (`linalg`). faer, which dispatches at run time, stays where results are compared
//! at a tolerance (the FE reduction, modal identification).
//!
//! # Choosing the level
//! [`dispatch`] runs at the best level the CPU has, unless the environment variable
//! `SLIPSIM_SIMD` (`scalar`, `v3`, `v4`; `auto` or unset: the best) or [`force`] says otherwise.
//! The level never changes a result, only the speed: `tests/same_bits.rs` runs the kernels at
//! every level this CPU has and compares the bits.

use std::sync::atomic::{AtomicU8, Ordering};

/// Number of logical lanes of every cross-element sum (see the module doc).
pub const LOGICAL_LANES: usize = 8;

/// An instruction-set level of pulp's dispatch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// One lane, no vector instructions (pulp's scalar fallback).
    Scalar,
    /// x86-64-v3: AVX2 and FMA, 4 lanes of f64.
    V3,
    /// x86-64-v4: AVX-512, 8 lanes of f64.
    V4,
    /// aarch64 NEON, 2 lanes of f64.
    Neon,
}

impl Level {
    /// The level's name as `SLIPSIM_SIMD` spells it.
    pub fn name(self) -> &'static str {
        match self {
            Level::Scalar => "scalar",
            Level::V3 => "v3",
            Level::V4 => "v4",
            Level::Neon => "neon",
        }
    }

    /// Lanes of f64 at this level.
    pub fn lanes(self) -> usize {
        match self {
            Level::Scalar => 1,
            Level::Neon => 2,
            Level::V3 => 4,
            Level::V4 => 8,
        }
    }

    fn code(self) -> u8 {
        match self {
            Level::Scalar => 1,
            Level::V3 => 2,
            Level::V4 => 3,
            Level::Neon => 4,
        }
    }

    fn from_code(c: u8) -> Option<Level> {
        match c {
            1 => Some(Level::Scalar),
            2 => Some(Level::V3),
            3 => Some(Level::V4),
            4 => Some(Level::Neon),
            _ => None,
        }
    }

    /// pulp's dispatcher at this level, or `None` when the CPU lacks it.
    fn arch(self) -> Option<pulp::Arch> {
        match self {
            Level::Scalar => Some(pulp::Arch::Scalar),
            #[cfg(target_arch = "x86_64")]
            Level::V3 => pulp::x86::V3::try_new().map(pulp::Arch::V3),
            #[cfg(target_arch = "x86_64")]
            Level::V4 => pulp::x86::V4::try_new().map(pulp::Arch::V4),
            #[cfg(target_arch = "aarch64")]
            Level::Neon => pulp::aarch64::Neon::try_new().map(pulp::Arch::Neon),
            #[allow(unreachable_patterns)] // the levels of other architectures
            _ => None,
        }
    }
}

/// The levels this CPU can run, scalar first.
pub fn available() -> Vec<Level> {
    [Level::Scalar, Level::Neon, Level::V3, Level::V4]
        .into_iter()
        .filter(|l| l.arch().is_some())
        .collect()
}

/// The best level this CPU has.
pub fn best() -> Level {
    *available().last().expect("scalar is always available")
}

/// 0: not chosen yet; otherwise a [`Level::code`].
static LEVEL: AtomicU8 = AtomicU8::new(0);

/// Error of [`force`] and of `SLIPSIM_SIMD`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum LevelError {
    /// The CPU does not have the level asked for.
    #[error("this CPU cannot run SIMD level `{0}` (available: {1})")]
    Unavailable(&'static str, String),
    /// `SLIPSIM_SIMD` names no level.
    #[error("SLIPSIM_SIMD=`{0}` is not a SIMD level (scalar, v3, v4, neon or auto)")]
    Unknown(String),
}

fn names(levels: &[Level]) -> String {
    levels
        .iter()
        .map(|l| l.name())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Run every later kernel at `level` (`None`: the best this CPU has), in every thread. For tests
/// and benchmarks: results do not depend on it.
pub fn force(level: Option<Level>) -> Result<(), LevelError> {
    let level = level.unwrap_or_else(best);
    if level.arch().is_none() {
        return Err(LevelError::Unavailable(level.name(), names(&available())));
    }
    LEVEL.store(level.code(), Ordering::Relaxed);
    Ok(())
}

/// The level `SLIPSIM_SIMD` asks for (`None` when unset or `auto`).
pub fn from_env() -> Result<Option<Level>, LevelError> {
    let Ok(v) = std::env::var("SLIPSIM_SIMD") else {
        return Ok(None);
    };
    let v = v.trim().to_ascii_lowercase();
    let level = match v.as_str() {
        "" | "auto" => return Ok(None),
        "scalar" => Level::Scalar,
        "v3" | "avx2" => Level::V3,
        "v4" | "avx512" => Level::V4,
        "neon" => Level::Neon,
        _ => return Err(LevelError::Unknown(v)),
    };
    match level.arch() {
        Some(_) => Ok(Some(level)),
        None => Err(LevelError::Unavailable(level.name(), names(&available()))),
    }
}

/// The level in force: [`force`]'s, else `SLIPSIM_SIMD`'s (an unusable value falls back to the
/// best level; the binary checks it at start-up and refuses it), else the best.
pub fn level() -> Level {
    if let Some(l) = Level::from_code(LEVEL.load(Ordering::Relaxed)) {
        return l;
    }
    let l = from_env().ok().flatten().unwrap_or_else(best);
    LEVEL.store(l.code(), Ordering::Relaxed);
    l
}

/// Run `op` at the level in force.
#[inline]
pub fn dispatch<Op: pulp::WithSimd>(op: Op) -> Op::Output {
    level()
        .arch()
        .expect("the level in force was checked available")
        .dispatch(op)
}

/// Lanes of f64 in one vector of `S`.
#[inline(always)]
pub const fn lanes<S: pulp::Simd>() -> usize {
    std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>()
}

/// Number of vector accumulators of `S` that hold the [`LOGICAL_LANES`] logical lanes
/// (8 / lanes: 8 scalar, 4 NEON, 2 AVX2, 1 AVX-512). Vector `i` of an array adds into
/// accumulator `i mod groups`.
#[inline(always)]
pub const fn groups<S: pulp::Simd>() -> usize {
    LOGICAL_LANES / lanes::<S>()
}

/// The sum of the eight logical lanes held in `acc[..groups::<S>()]` (lane `j` is lane
/// `j mod L` of vector `j / L`), as the fixed tree of the module doc, so equal at every width.
#[inline(always)]
pub fn reduce8<S: pulp::Simd>(simd: S, acc: &[S::f64s; LOGICAL_LANES]) -> f64 {
    let g = groups::<S>();
    // Vector-level halving: lanes j and j + 4, then j and j + 2, … while they sit in different
    // vectors.
    let mut v = *acc;
    let mut h = g;
    while h > 1 {
        h /= 2;
        for k in 0..h {
            v[k] = simd.add_f64s(v[k], v[k + h]);
        }
    }
    // Within the vector, the same halving on its L lanes.
    let mut t = [0.0f64; LOGICAL_LANES];
    let l = lanes::<S>();
    t[..l].copy_from_slice(pulp::bytemuck::cast_slice(std::slice::from_ref(&v[0])));
    let mut h = l;
    while h > 1 {
        h /= 2;
        for k in 0..h {
            t[k] += t[k + h];
        }
    }
    t[0]
}

/// Σ a_m·b_m over slices whose length is a multiple of [`LOGICAL_LANES`], in the order of the
/// module doc (per logical lane: the first product, then fused multiply-adds; then
/// [`reduce8`]). The slow twin of every cross-element sum, for tests.
pub fn dot_reference(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    assert_eq!(a.len() % LOGICAL_LANES, 0);
    let mut t = [0.0f64; LOGICAL_LANES];
    for (m, (x, y)) in a.iter().zip(b).enumerate() {
        let j = m % LOGICAL_LANES;
        t[j] = if m < LOGICAL_LANES {
            x * y
        } else {
            x.mul_add(*y, t[j])
        };
    }
    ((t[0] + t[4]) + (t[2] + t[6])) + ((t[1] + t[5]) + (t[3] + t[7]))
}

/// Σ a_m·b_m at `S` by the logical-lane rule: the vector kernel [`dot_reference`] describes.
#[inline(always)]
pub fn dot<S: pulp::Simd>(simd: S, a: &[f64], b: &[f64]) -> f64 {
    let (a, _) = S::as_simd_f64s(a);
    let (b, _) = S::as_simd_f64s(b);
    let g = groups::<S>();
    let mut acc = [simd.splat_f64s(0.0); LOGICAL_LANES];
    for i in 0..a.len() {
        acc[i % g] = if i < g {
            simd.mul_f64s(a[i], b[i])
        } else {
            simd.mul_add_f64s(a[i], b[i], acc[i % g])
        };
    }
    reduce8(simd, &acc)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Dot<'a>(&'a [f64], &'a [f64]);
    impl pulp::WithSimd for Dot<'_> {
        type Output = f64;
        fn with_simd<S: pulp::Simd>(self, simd: S) -> f64 {
            dot(simd, self.0, self.1)
        }
    }

    /// The vector dot product equals its scalar description to the bit at every level here.
    #[test]
    fn dot_is_the_same_at_every_level() {
        let a: Vec<f64> = (0..40).map(|i| (i as f64 * 0.37).fract() - 0.4).collect();
        let b: Vec<f64> = (0..40).map(|i| 1.0 / (1.0 + i as f64)).collect();
        let want = dot_reference(&a, &b);
        for l in available() {
            let got = l.arch().unwrap().dispatch(Dot(&a, &b));
            assert_eq!(got.to_bits(), want.to_bits(), "{}", l.name());
        }
    }
}
