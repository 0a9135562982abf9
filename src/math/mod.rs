//! Portable numerics: elementary functions and FFTs that give the same bits on every CPU.
//!
//! `f64::sin`, `exp`, `ln`, `powf`, `atan2`, `hypot` and the other transcendental methods of
//! `std` call the platform's C library, which picks its code by CPU (glibc has FMA and non-FMA
//! variants on x86-64; aarch64 has its own), so one model gives different bits on different
//! machines. This module routes each of them through the pure-Rust [`libm`] crate (musl's
//! algorithms, under 1 ulp), which computes with plain IEEE operations only and so rounds
//! the same everywhere. The complex functions of `num_complex` (`faer::c64`,
//! [`Complex64`]) — `norm`, `arg`, `exp`, `ln`, `sqrt`, `powf`, `to_polar`, `from_polar`,
//! `cis` — are written here over the same real functions, with `num_complex`'s formulas and
//! special cases. [`fft`] is the one FFT path (no run-time choice of SIMD kernels).
//!
//! The names are std's: `x.ln()` is `math::ln(x)`, `y.atan2(x)` is `math::atan2(y, x)`,
//! `x.powf(y)` is `math::powf(x, y)`; the complex ones that share a name with a real one carry a
//! `c` (`cexp`, `cln`, `csqrt`, `cpowf`). `clippy.toml` disallows the std and `num_complex`
//! methods in `src/`, so a new `x.sin()` fails the lint. Exact or CPU-independent operations
//! (`sqrt`, `abs`, `powi`, `floor`, `ceil`, `round`, `mul_add`, `to_degrees`) stay std's.
//!
//! ```
//! use slipsim::math;
//! let db = 20.0 * math::log10(2.0);
//! assert!((db - 6.0206).abs() < 1e-4);
//! let z = math::from_polar(2.0, 0.5);
//! assert!((math::norm(z) - 2.0).abs() < 1e-15 && (math::arg(z) - 0.5).abs() < 1e-15);
//! ```

pub mod fft;
pub mod scalar;

pub use rustfft::num_complex::Complex64;
pub use scalar::{
    acos, arg, asin, atan, atan2, cbrt, cexp, cis, cln, cos, cosh, cpowf, csqrt, exp, exp_m1, exp2,
    from_polar, hypot, ln, ln_1p, log2, log10, norm, powf, sin, sin_cos, sinh, tan, tanh, to_polar,
};
