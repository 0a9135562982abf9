//! One FFT path on every CPU: complex FFTs from `rustfft`'s scalar planner, and the real
//! transforms built over them here.
//!
//! `rustfft::FftPlanner::new()` and `realfft::RealFftPlanner` choose AVX, SSE4.1, NEON or scalar
//! kernels at run time, and those round differently, so a spectrum's bits would depend on the
//! CPU. Every FFT in slipsim is planned here, with [`rustfft::FftPlannerScalar`] (the algorithm
//! then depends on the length only); `clippy.toml` disallows the auto-detecting planners.
//!
//! # Conventions
//!
//! - Forward: `X_k = Σ_n x_n e^{−2πikn/N}`; inverse: `x_n = Σ_k X_k e^{+2πikn/N}`. Neither is
//!   normalized: an inverse after a forward transform multiplies by `N` (as `rustfft`).
//! - A real signal of `N` samples has the `N/2 + 1` lines `k = 0..=N/2` ([`RealFft::n_lines`]);
//!   the others follow from `X_{N−k} = conj(X_k)`. [`RealIfft`] takes those lines and ignores the
//!   imaginary parts of DC and (for even `N`) of the Nyquist line, as if they were 0.
//!
//! # How the real transforms work
//!
//! For even `N = 2M` the samples are packed in pairs `z_m = x_{2m} + i·x_{2m+1}` and one complex
//! FFT of length `M` gives `Z_k`. From the DFT's definition, with `E_k`, `O_k` the transforms of
//! the even and odd samples and `W = e^{−2πi/N}`:
//! `E_k = (Z_k + conj Z_{M−k}) / 2`, `O_k = (Z_k − conj Z_{M−k}) / 2i`, `X_k = E_k + W^k·O_k`,
//! and `X_{M−k} = conj(E_k − W^k·O_k)` (since `E`, `O` are Hermitian and `W^{M−k} = −conj W^k`).
//! The ends are `X_0 = Re Z_0 + Im Z_0`, `X_M = Re Z_0 − Im Z_0`, and for even `M` the middle line
//! is `X_{M/2} = conj Z_{M/2}`. The inverse runs the same steps backwards:
//! `Z_k = A + i·conj(W^k)·D` and `Z_{M−k} = conj(A − i·conj(W^k)·D)` with
//! `A = X_k + conj X_{M−k}`, `D = X_k − conj X_{M−k}`, then an inverse FFT of length `M` gives
//! `x_{2m} + i·x_{2m+1}`. Odd `N` uses one complex FFT of length `N`. The twiddles `W^k` come
//! from [`super::scalar::sin_cos`]. `tests/portable_math.rs` checks both against a naive DFT.

use std::sync::Arc;

use rustfft::FftPlannerScalar;
pub use rustfft::{Fft, FftDirection};

use rustfft::num_complex::Complex64;

/// A complex FFT of length `n` in `direction`, from the scalar planner (the same algorithm and
/// bits on every CPU).
pub fn plan(n: usize, direction: FftDirection) -> Arc<dyn Fft<f64>> {
    FftPlannerScalar::new().plan_fft(n, direction)
}

/// An inverse (unnormalized) complex FFT of length `n` (see [`plan`]).
pub fn plan_inverse(n: usize) -> Arc<dyn Fft<f64>> {
    plan(n, FftDirection::Inverse)
}

/// What the forward and the inverse real transform share: the inner complex FFT and the
/// twiddles `W^k`, `k = 1..=(M−1)/2`, of the even case.
struct Plan {
    n: usize,
    fft: Arc<dyn Fft<f64>>,
    twiddles: Vec<Complex64>,
    scratch_len: usize,
}

impl Plan {
    fn new(n: usize, direction: FftDirection) -> Plan {
        assert!(n > 0, "a real FFT needs at least one sample");
        if n.is_multiple_of(2) {
            let m = n / 2;
            let fft = plan(m, direction);
            let twiddles = (1..=(m - 1) / 2)
                .map(|k| {
                    let (s, c) =
                        super::scalar::sin_cos(-std::f64::consts::TAU * (k as f64 / n as f64));
                    Complex64::new(c, s)
                })
                .collect();
            let scratch_len = m + fft.get_outofplace_scratch_len();
            Plan {
                n,
                fft,
                twiddles,
                scratch_len,
            }
        } else {
            let fft = plan(n, direction);
            let scratch_len = n + fft.get_inplace_scratch_len();
            Plan {
                n,
                fft,
                twiddles: Vec::new(),
                scratch_len,
            }
        }
    }

    fn n_lines(&self) -> usize {
        self.n / 2 + 1
    }

    fn check(&self, real: usize, lines: usize, scratch: usize) {
        assert_eq!(real, self.n, "real buffer length");
        assert_eq!(lines, self.n_lines(), "spectrum length");
        assert!(
            scratch >= self.scratch_len,
            "scratch of {scratch} < {}",
            self.scratch_len
        );
    }
}

/// The accessors and `Debug` that [`RealFft`] and [`RealIfft`] share over their [`Plan`].
macro_rules! plan_accessors {
    ($t:ident) => {
        impl std::fmt::Debug for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($t))
                    .field("n", &self.0.n)
                    .finish()
            }
        }

        impl $t {
            /// Number of samples `n`.
            pub fn len(&self) -> usize {
                self.0.n
            }

            /// Always false (a plan has at least one sample).
            pub fn is_empty(&self) -> bool {
                false
            }

            /// Number of lines `n/2 + 1`.
            pub fn n_lines(&self) -> usize {
                self.0.n_lines()
            }
        }
    };
}

/// A planned forward FFT of a real signal of `n` samples into its `n/2 + 1` lines.
pub struct RealFft(Plan);

plan_accessors!(RealFft);

impl RealFft {
    /// Plan a forward real FFT of `n` samples.
    ///
    /// # Panics
    /// If `n` is 0.
    pub fn new(n: usize) -> RealFft {
        RealFft(Plan::new(n, FftDirection::Forward))
    }

    /// A zeroed input buffer of `n` samples.
    pub fn make_input_vec(&self) -> Vec<f64> {
        vec![0.0; self.0.n]
    }

    /// A zeroed output buffer of `n/2 + 1` lines.
    pub fn make_output_vec(&self) -> Vec<Complex64> {
        vec![Complex64::new(0.0, 0.0); self.n_lines()]
    }

    /// A scratch buffer long enough for [`RealFft::process`].
    pub fn make_scratch_vec(&self) -> Vec<Complex64> {
        vec![Complex64::new(0.0, 0.0); self.0.scratch_len]
    }

    /// `output[k] = Σ_j input[j]·e^{−2πikj/n}` for `k = 0..=n/2`; the imaginary parts of DC and
    /// (for even `n`) of the Nyquist line are exactly 0.
    ///
    /// # Panics
    /// If `input` is not `n` long, `output` not `n/2 + 1`, or `scratch` shorter than
    /// [`RealFft::make_scratch_vec`]'s.
    pub fn process(&self, input: &[f64], output: &mut [Complex64], scratch: &mut [Complex64]) {
        let p = &self.0;
        p.check(input.len(), output.len(), scratch.len());
        let n = p.n;
        if !n.is_multiple_of(2) {
            let (buf, rest) = scratch.split_at_mut(n);
            for (b, &x) in buf.iter_mut().zip(input) {
                *b = Complex64::new(x, 0.0);
            }
            p.fft.process_with_scratch(buf, rest);
            output.copy_from_slice(&buf[..output.len()]);
            // The sum of real samples is real (the complex FFT may leave a rounding residue).
            output[0].im = 0.0;
            return;
        }
        let m = n / 2;
        let (buf, rest) = scratch.split_at_mut(m);
        for (b, x) in buf.iter_mut().zip(input.chunks_exact(2)) {
            *b = Complex64::new(x[0], x[1]);
        }
        p.fft
            .process_outofplace_with_scratch(buf, &mut output[..m], rest);
        let z0 = output[0];
        output[0] = Complex64::new(z0.re + z0.im, 0.0);
        output[m] = Complex64::new(z0.re - z0.im, 0.0);
        for (i, w) in p.twiddles.iter().enumerate() {
            let k = i + 1;
            let a = output[k];
            let b = output[m - k].conj();
            let e = (a + b) * 0.5;
            // O_k = (a − b) / 2i = −i·(a − b)/2.
            let d = (a - b) * 0.5;
            let o = Complex64::new(d.im, -d.re);
            let t = w * o;
            output[k] = e + t;
            output[m - k] = (e - t).conj();
        }
        if m.is_multiple_of(2) {
            output[m / 2] = output[m / 2].conj();
        }
    }
}

/// A planned inverse FFT from the `n/2 + 1` lines of a real signal to its `n` samples.
pub struct RealIfft(Plan);

plan_accessors!(RealIfft);

impl RealIfft {
    /// Plan an inverse real FFT to `n` samples.
    ///
    /// # Panics
    /// If `n` is 0.
    pub fn new(n: usize) -> RealIfft {
        RealIfft(Plan::new(n, FftDirection::Inverse))
    }

    /// A zeroed input buffer of `n/2 + 1` lines.
    pub fn make_input_vec(&self) -> Vec<Complex64> {
        vec![Complex64::new(0.0, 0.0); self.n_lines()]
    }

    /// A zeroed output buffer of `n` samples.
    pub fn make_output_vec(&self) -> Vec<f64> {
        vec![0.0; self.0.n]
    }

    /// A scratch buffer long enough for [`RealIfft::process`].
    pub fn make_scratch_vec(&self) -> Vec<Complex64> {
        vec![Complex64::new(0.0, 0.0); self.0.scratch_len]
    }

    /// `output[j] = Σ_{k=0}^{n−1} X_k·e^{+2πikj/n}` with `X_k = input[k]` for `k ≤ n/2` and
    /// `X_{n−k} = conj(X_k)`; the imaginary parts of `input[0]` and (for even `n`) of
    /// `input[n/2]` are taken as 0. `input` is used as scratch: its contents are garbage after.
    ///
    /// # Panics
    /// If `input` is not `n/2 + 1` long, `output` not `n`, or `scratch` shorter than
    /// [`RealIfft::make_scratch_vec`]'s.
    pub fn process(&self, input: &mut [Complex64], output: &mut [f64], scratch: &mut [Complex64]) {
        let p = &self.0;
        p.check(output.len(), input.len(), scratch.len());
        let n = p.n;
        if !n.is_multiple_of(2) {
            let (buf, rest) = scratch.split_at_mut(n);
            buf[0] = Complex64::new(input[0].re, 0.0);
            for k in 1..input.len() {
                buf[k] = input[k];
                buf[n - k] = input[k].conj();
            }
            p.fft.process_with_scratch(buf, rest);
            for (o, b) in output.iter_mut().zip(buf.iter()) {
                *o = b.re;
            }
            return;
        }
        let m = n / 2;
        let (x0, xm) = (input[0].re, input[m].re);
        input[0] = Complex64::new(x0 + xm, x0 - xm);
        for (i, w) in p.twiddles.iter().enumerate() {
            let k = i + 1;
            let a = input[k] + input[m - k].conj();
            let d = input[k] - input[m - k].conj();
            // i·conj(W^k)·D.
            let v = w.conj() * d;
            let v = Complex64::new(-v.im, v.re);
            input[k] = a + v;
            input[m - k] = (a - v).conj();
        }
        if m.is_multiple_of(2) {
            input[m / 2] = input[m / 2].conj() * 2.0;
        }
        let (buf, rest) = scratch.split_at_mut(m);
        p.fft
            .process_outofplace_with_scratch(&mut input[..m], buf, rest);
        for (o, b) in output.chunks_exact_mut(2).zip(buf.iter()) {
            o[0] = b.re;
            o[1] = b.im;
        }
    }
}
