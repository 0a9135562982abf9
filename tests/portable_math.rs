//! Same bits on every CPU: transcendentals through libm, one FFT path (`slipsim::math`).
//!
//! `math`'s functions are checked against std's (the platform libm: an independent
//! implementation) to ≤ 1 ulp over sweeps of their domains; the complex ones against
//! `num_complex`'s to a few ulps, special cases to the bit; a few values are pinned to the bit,
//! so a CPU or platform that rounds differently fails here.

mod common;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha20Rng;
use slipsim::math::{self, Complex64, fft};

#[allow(clippy::disallowed_methods)] // std is the independent reference here
mod reference {
    use super::Complex64;

    pub fn sin(x: f64) -> f64 {
        x.sin()
    }
    pub fn cos(x: f64) -> f64 {
        x.cos()
    }
    pub fn tan(x: f64) -> f64 {
        x.tan()
    }
    pub fn exp(x: f64) -> f64 {
        x.exp()
    }
    pub fn exp_m1(x: f64) -> f64 {
        x.exp_m1()
    }
    pub fn exp2(x: f64) -> f64 {
        x.exp2()
    }
    pub fn ln(x: f64) -> f64 {
        x.ln()
    }
    pub fn ln_1p(x: f64) -> f64 {
        x.ln_1p()
    }
    pub fn log10(x: f64) -> f64 {
        x.log10()
    }
    pub fn log2(x: f64) -> f64 {
        x.log2()
    }
    pub fn powf(x: f64, y: f64) -> f64 {
        x.powf(y)
    }
    pub fn atan(x: f64) -> f64 {
        x.atan()
    }
    pub fn atan2(y: f64, x: f64) -> f64 {
        y.atan2(x)
    }
    pub fn asin(x: f64) -> f64 {
        x.asin()
    }
    pub fn acos(x: f64) -> f64 {
        x.acos()
    }
    pub fn sinh(x: f64) -> f64 {
        x.sinh()
    }
    pub fn cosh(x: f64) -> f64 {
        x.cosh()
    }
    pub fn tanh(x: f64) -> f64 {
        x.tanh()
    }
    pub fn hypot(x: f64, y: f64) -> f64 {
        x.hypot(y)
    }
    pub fn cbrt(x: f64) -> f64 {
        x.cbrt()
    }
    pub fn norm(z: Complex64) -> f64 {
        z.norm()
    }
    pub fn arg(z: Complex64) -> f64 {
        z.arg()
    }
    pub fn from_polar(r: f64, t: f64) -> Complex64 {
        Complex64::from_polar(r, t)
    }
    pub fn cis(t: f64) -> Complex64 {
        Complex64::cis(t)
    }
    pub fn cexp(z: Complex64) -> Complex64 {
        z.exp()
    }
    pub fn cln(z: Complex64) -> Complex64 {
        z.ln()
    }
    pub fn csqrt(z: Complex64) -> Complex64 {
        z.sqrt()
    }
    pub fn cpowf(z: Complex64, e: f64) -> Complex64 {
        z.powf(e)
    }
}

/// Seed of the random sweeps.
const SEED: u64 = 0x11B_0000;

/// Distance in units in the last place between two finite values, or 0 when both are the same
/// non-finite value (both NaN, or the same infinity); `u64::MAX` otherwise.
fn ulps(a: f64, b: f64) -> u64 {
    if a.is_nan() || b.is_nan() {
        return if a.is_nan() && b.is_nan() {
            0
        } else {
            u64::MAX
        };
    }
    if a == b {
        return 0;
    }
    if a.is_infinite() || b.is_infinite() {
        return u64::MAX;
    }
    // Map the bit patterns onto a line that is monotonic in value (−0 and +0 coincide).
    let key = |x: f64| {
        let b = x.to_bits() as i64;
        if b < 0 { i64::MIN - b } else { b }
    };
    (key(a) as i128 - key(b) as i128).unsigned_abs() as u64
}

/// `n` points evenly spaced on [lo, hi], `n` random points on it, and the given extras.
fn linear(lo: f64, hi: f64, n: usize, rng: &mut ChaCha20Rng, extras: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    v.extend((0..n).map(|_| lo + (hi - lo) * rng.random::<f64>()));
    v.extend_from_slice(extras);
    v
}

/// `n` points evenly spaced in log₁₀ on [10^lo, 10^hi], `n` random ones, both signs if asked.
fn logarithmic(lo: f64, hi: f64, n: usize, signed: bool, rng: &mut ChaCha20Rng) -> Vec<f64> {
    let mut e = linear(lo, hi, n, rng, &[]);
    let mut v: Vec<f64> = e.drain(..).map(|e| reference::powf(10.0, e)).collect();
    if signed {
        let neg: Vec<f64> = v.iter().map(|x| -x).collect();
        v.extend(neg);
    }
    v
}

/// Worst ulp distance of `f` against `g` over `xs`, with the worst input.
fn worst1(f: fn(f64) -> f64, g: fn(f64) -> f64, xs: &[f64]) -> (u64, f64) {
    xs.iter()
        .map(|&x| (ulps(f(x), g(x)), x))
        .max_by_key(|&(u, _)| u)
        .unwrap()
}

#[track_caller]
fn check1(name: &str, f: fn(f64) -> f64, g: fn(f64) -> f64, xs: &[f64]) {
    check_within(name, 1, f, g, xs)
}

#[track_caller]
fn check_within(name: &str, max: u64, f: fn(f64) -> f64, g: fn(f64) -> f64, xs: &[f64]) {
    let (u, x) = worst1(f, g, xs);
    let differ = xs.iter().filter(|&&x| ulps(f(x), g(x)) != 0).count();
    eprintln!(
        "{name}: {} points, {differ} not the same bits, worst {u} ulp at {x:e}",
        xs.len()
    );
    assert!(
        u <= max,
        "{name}({x:e}): math {:e}, std {:e}: {u} ulp apart",
        f(x),
        g(x)
    );
}

#[track_caller]
fn check2(name: &str, f: fn(f64, f64) -> f64, g: fn(f64, f64) -> f64, xy: &[(f64, f64)]) {
    let (u, (x, y)) = xy
        .iter()
        .map(|&(x, y)| (ulps(f(x, y), g(x, y)), (x, y)))
        .max_by_key(|&(u, _)| u)
        .unwrap();
    eprintln!(
        "{name}: {} points, worst {u} ulp at ({x:e}, {y:e})",
        xy.len()
    );
    assert!(
        u <= 1,
        "{name}({x:e}, {y:e}): math {:e}, std {:e}: {u} ulp apart",
        f(x, y),
        g(x, y)
    );
}

const SPECIAL: [f64; 8] = [
    0.0,
    -0.0,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    f64::MIN_POSITIVE,
    5e-324,
    f64::MAX,
];

#[test]
fn trigonometric_functions_agree_with_std_to_one_ulp() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED);
    let mut xs = linear(-10.0, 10.0, 100_000, &mut rng, &SPECIAL);
    xs.extend(logarithmic(-300.0, 22.0, 20_000, true, &mut rng));
    check1("sin", math::sin, reference::sin, &xs);
    check1("cos", math::cos, reference::cos, &xs);
    check1("tan", math::tan, reference::tan, &xs);
    // sin_cos is sin and cos to the bit.
    for &x in &xs {
        let (s, c) = math::sin_cos(x);
        assert_eq!(ulps(s, math::sin(x)), 0, "sin_cos({x:e}).0");
        assert_eq!(ulps(c, math::cos(x)), 0, "sin_cos({x:e}).1");
    }
    let mut ys = linear(-1.0, 1.0, 100_000, &mut rng, &SPECIAL);
    ys.extend(logarithmic(-300.0, 0.0, 10_000, true, &mut rng));
    check1("asin", math::asin, reference::asin, &ys);
    check1("acos", math::acos, reference::acos, &ys);
    let mut zs = logarithmic(-300.0, 300.0, 50_000, true, &mut rng);
    zs.extend_from_slice(&SPECIAL);
    check1("atan", math::atan, reference::atan, &zs);
    // atan2 on every quadrant, on the axes and at mixed scales.
    let mut pairs = Vec::new();
    for &y in zs.iter().step_by(97) {
        for &x in zs.iter().step_by(89) {
            pairs.push((y, x));
        }
    }
    for k in 0..20_000 {
        let t = -4.0 + 8.0 * k as f64 / 20_000.0;
        pairs.push((reference::sin(t), reference::cos(t)));
    }
    check2("atan2", math::atan2, reference::atan2, &pairs);
    check2("hypot", math::hypot, reference::hypot, &pairs);
}

#[test]
fn exponentials_and_logarithms_agree_with_std_to_one_ulp() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 1);
    let xs = linear(-746.0, 710.0, 100_000, &mut rng, &SPECIAL);
    check1("exp", math::exp, reference::exp, &xs);
    check1(
        "exp2",
        math::exp2,
        reference::exp2,
        &linear(-1080.0, 1025.0, 100_000, &mut rng, &SPECIAL),
    );
    let mut small = logarithmic(-300.0, 2.85, 50_000, true, &mut rng);
    small.extend(linear(-40.0, 710.0, 50_000, &mut rng, &SPECIAL));
    check1("exp_m1", math::exp_m1, reference::exp_m1, &small);
    // glibc's sinh, cosh and tanh are themselves up to 2 ulp off (its documented bound; e.g.
    // tanh(−0.5312527871410846): glibc 1.66 ulp, libm 0.34 ulp from the 200-bit value;
    // sinh(−709.8208158387073): glibc 1.49, libm 0.51), so against them 2 ulp apart is allowed.
    let h = linear(-711.0, 711.0, 100_000, &mut rng, &SPECIAL);
    check_within("sinh", 2, math::sinh, reference::sinh, &h);
    check_within("cosh", 2, math::cosh, reference::cosh, &h);
    let mut t = linear(-20.0, 20.0, 100_000, &mut rng, &SPECIAL);
    t.extend(logarithmic(-300.0, 0.0, 10_000, true, &mut rng));
    check_within("tanh", 2, math::tanh, reference::tanh, &t);

    let mut pos = logarithmic(-307.0, 308.0, 100_000, false, &mut rng);
    pos.extend(linear(0.5, 2.0, 100_000, &mut rng, &SPECIAL));
    pos.extend([-1.0, -0.0, 1.0, 10.0, 100.0, 2.0, 1024.0, 1e-310]);
    check1("ln", math::ln, reference::ln, &pos);
    check_within("log10", 2, math::log10, reference::log10, &pos);
    check1("log2", math::log2, reference::log2, &pos);
    let mut p1 = logarithmic(-300.0, 300.0, 50_000, false, &mut rng);
    p1.extend(linear(-1.0, 1.0, 100_000, &mut rng, &SPECIAL));
    p1.extend(
        logarithmic(-300.0, 0.0, 10_000, false, &mut rng)
            .iter()
            .map(|x| -x),
    );
    check1("ln_1p", math::ln_1p, reference::ln_1p, &p1);
    let mut c = logarithmic(-307.0, 308.0, 100_000, true, &mut rng);
    c.extend_from_slice(&SPECIAL);
    check1("cbrt", math::cbrt, reference::cbrt, &c);
}

#[test]
fn exp2_of_an_integer_is_exact() {
    for k in -1074..=1023 {
        let want = if k >= -1022 {
            f64::from_bits(((k + 1023) as u64) << 52)
        } else {
            f64::from_bits(1u64 << (k + 1074))
        };
        assert_eq!(math::exp2(k as f64).to_bits(), want.to_bits(), "2^{k}");
    }
}

#[test]
fn powers_agree_with_std_to_one_ulp() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 2);
    let mut xy = Vec::new();
    // The library's own uses: 10^(dB/10), 10^(dB/20), ratios to fractional powers.
    for k in 0..40_000 {
        let db = -200.0 + 400.0 * k as f64 / 40_000.0;
        xy.push((10.0, db / 10.0));
        xy.push((10.0, db / 20.0));
    }
    let bases = logarithmic(-300.0, 300.0, 300, false, &mut rng);
    let exps = linear(
        -20.0,
        20.0,
        300,
        &mut rng,
        &[0.0, -0.0, 0.5, 1.0, 2.0, -1.0, 3.0],
    );
    for &x in &bases {
        for &y in &exps {
            // Keep within range: |y·log10 x| ≤ 300.
            if (y * reference::log10(x)).abs() <= 300.0 {
                xy.push((x, y));
            }
        }
    }
    for &x in &linear(-10.0, 10.0, 2000, &mut rng, &[]) {
        for y in [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 7.0] {
            xy.push((x, y));
        }
    }
    for &s in &SPECIAL {
        for &t in &SPECIAL {
            xy.push((s, t));
        }
    }
    check2("powf", math::powf, reference::powf, &xy);
}

/// Complex results within `k`·ε·`scale` per component, or both the same non-finite.
#[track_caller]
fn assert_complex(case: &str, found: Complex64, expected: Complex64, k: f64, scale: f64) {
    for (f, e) in [(found.re, expected.re), (found.im, expected.im)] {
        if !(f.is_finite() && e.is_finite()) {
            assert_eq!(ulps(f, e), 0, "{case}: found {found}, expected {expected}");
        } else {
            assert!(
                (f - e).abs() <= k * f64::EPSILON * scale,
                "{case}: found {found}, expected {expected} ({} ε·|z|)",
                (f - e).abs() / (f64::EPSILON * scale)
            );
        }
    }
}

#[test]
fn complex_functions_follow_num_complex() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 3);
    let mut zs: Vec<Complex64> = (0..50_000)
        .map(|_| {
            let r = reference::powf(10.0, -6.0 + 12.0 * rng.random::<f64>());
            let t = -4.0 + 8.0 * rng.random::<f64>();
            Complex64::new(r * reference::cos(t), r * reference::sin(t))
        })
        .collect();
    for re in [-2.0, -1.0, -0.0, 0.0, 0.5, 3.0] {
        for im in [-2.0, -0.0, 0.0, 1.5] {
            zs.push(Complex64::new(re, im));
        }
    }
    for (i, &z) in zs.iter().enumerate() {
        let case = |f: &str| format!("{f}(z[{i}] = {z})");
        assert!(
            ulps(math::norm(z), reference::norm(z)) <= 1,
            "{}",
            case("norm")
        );
        assert!(
            ulps(math::arg(z), reference::arg(z)) <= 1,
            "{}",
            case("arg")
        );
        assert_eq!(
            math::to_polar(z),
            (math::norm(z), math::arg(z)),
            "{}",
            case("to_polar")
        );
        // Each is num_complex's formula over real functions that are ≤ 1 ulp apart: a few ε of
        // the result's size (ln|z| carries |z|'s relative error as an absolute one).
        let size = |w: Complex64| reference::norm(w);
        let want = reference::cln(z);
        assert_complex(&case("cln"), math::cln(z), want, 2.0, size(want) + 1.0);
        let want = reference::csqrt(z);
        assert_complex(&case("csqrt"), math::csqrt(z), want, 3.0, size(want));
        let want = reference::cpowf(z, 0.37);
        assert_complex(&case("cpowf"), math::cpowf(z, 0.37), want, 4.0, size(want));
        let w = Complex64::new(z.re.clamp(-700.0, 700.0), z.im);
        let want = reference::cexp(w);
        assert_complex(&case("cexp"), math::cexp(w), want, 3.0, size(want));
        let (r, t) = (z.re.abs(), z.im);
        let want = reference::from_polar(r, t);
        assert_complex(&case("from_polar"), math::from_polar(r, t), want, 2.0, r);
        assert_complex(&case("cis"), math::cis(t), reference::cis(t), 2.0, 1.0);
    }
    // Exact on the axes and in num_complex's special cases, to the bit.
    let odd = [
        0.0,
        -0.0,
        4.0,
        -4.0,
        2.25,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for &re in &odd {
        for &im in &odd {
            let z = Complex64::new(re, im);
            let same = |a: Complex64, b: Complex64| ulps(a.re, b.re) == 0 && ulps(a.im, b.im) == 0;
            if z.im == 0.0 || z.re == 0.0 {
                assert!(same(math::csqrt(z), reference::csqrt(z)), "csqrt({z})");
            }
            if !(re.is_finite() && im.is_finite()) {
                assert!(same(math::cexp(z), reference::cexp(z)), "cexp({z})");
            }
            assert!(
                same(math::cpowf(z, 0.0), Complex64::new(1.0, 0.0)),
                "cpowf({z}, 0)"
            );
        }
    }
}

/// Values pinned to the bit, so that a platform on which `math` rounded differently fails here.
/// Most are points where this machine's glibc gives other bits (found by the sweeps above); the
/// last column is each pinned value's error against a 300-bit evaluation (mpmath), in ulps.
#[test]
fn pinned_values_are_the_same_bits_everywhere() {
    macro_rules! pin {
        ($v:expr, $bits:literal, $err_ulp:literal) => {{
            let v: f64 = $v;
            assert_eq!(
                v.to_bits(),
                $bits,
                "{}: found {v:e} ({:#018x}), pinned {:e} ({} ulp from exact)",
                stringify!($v),
                v.to_bits(),
                f64::from_bits($bits),
                $err_ulp
            );
        }};
    }
    pin!(math::sin(1e22), 0xbfeb453ab76bf397, "+0.061");
    pin!(math::cos(1e22), 0x3fe0be2cef01c8f4, "+0.425");
    pin!(
        math::tan(-2.0048691945174778e10),
        0xbfe7a149e3ed4202,
        "+0.521"
    );
    pin!(math::exp(562.280038942261), 0x72a25c9511fd6090, "-0.542");
    pin!(math::ln(0.5692365022832728), 0xbfe207dbc499e7e6, "-0.524");
    pin!(
        math::log10(1.3032208495246516),
        0x3fbd71d227c429ab,
        "+0.438"
    );
    pin!(math::log2(1.45006024484835), 0x3fe127d61d86a2fc, "+0.509");
    pin!(math::powf(10.0, 0.3), 0x3fffec982d5bb8af, "-0.166");
    pin!(
        math::powf(0.1374211545984867, -2.0),
        0x404a7a04deb8ce12,
        "+0.580"
    );
    pin!(
        math::atan(-14.370887812430238),
        0xbff8056b775417ee,
        "+0.509"
    );
    pin!(
        math::atan2(-0.7562793382902294, -0.6542488536293302),
        0xc002459a16b70bf4,
        "+0.508"
    );
    pin!(
        math::hypot(-0.7518129952606747, -0.659376387321515),
        0x3fefffffffffffff,
        "-0.493"
    );
    pin!(
        math::tanh(-0.5312527871410846),
        0xbfdf202a070b605f,
        "+0.341"
    );
    pin!(math::sinh(-709.8208158387073), 0xffe09f14c61e001e, "+0.507");
    pin!(
        math::exp_m1(-1.5104901995060597e-9),
        0xbe19f334c60c5d15,
        "-0.494"
    );
    pin!(
        math::ln_1p(-1.5104901995060597e-9),
        0xbe19f334c6b4b6ec,
        "-0.497"
    );
}

// ---- One FFT path -------------------------------------------------------------------------

/// Lengths: every one to 64 (odd, even, M = N/2 odd and even), then powers of two, primes and
/// composites up to the sizes Welch and the synthesis use.
fn fft_lengths() -> Vec<usize> {
    let mut v: Vec<usize> = (1..=64).collect();
    v.extend([
        96, 100, 127, 128, 210, 256, 1000, 1024, 1031, 2048, 4096, 4097, 6000,
    ]);
    v
}

fn random_signal(n: usize, rng: &mut ChaCha20Rng) -> Vec<f64> {
    (0..n).map(|_| 2.0 * rng.random::<f64>() - 1.0).collect()
}

/// `Σ_n x_n e^{sign·2πikn/N}` term by term, the angle reduced exactly (kn mod N) and its sine
/// and cosine from std: the slow, obviously correct twin of `math::fft`.
fn naive_dft(x: &[Complex64], sign: f64) -> Vec<Complex64> {
    let n = x.len();
    (0..n)
        .map(|k| {
            x.iter()
                .enumerate()
                .fold(Complex64::new(0.0, 0.0), |acc, (j, &v)| {
                    let t = sign * std::f64::consts::TAU * ((k * j) % n) as f64 / n as f64;
                    acc + v * Complex64::new(reference::cos(t), reference::sin(t))
                })
        })
        .collect()
}

/// Largest |a_k − b_k| over the largest |b_k|.
fn rel_err(a: &[Complex64], b: &[Complex64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().map(|&v| reference::norm(v)).fold(0.0, f64::max);
    let err = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| reference::norm(x - y))
        .fold(0.0, f64::max);
    err / scale.max(f64::MIN_POSITIVE)
}

fn forward(x: &[f64]) -> Vec<Complex64> {
    let f = fft::RealFft::new(x.len());
    let mut out = f.make_output_vec();
    f.process(x, &mut out, &mut f.make_scratch_vec());
    out
}

fn inverse(spec: &[Complex64], n: usize) -> Vec<f64> {
    let f = fft::RealIfft::new(n);
    let mut input = spec.to_vec();
    let mut out = f.make_output_vec();
    f.process(&mut input, &mut out, &mut f.make_scratch_vec());
    out
}

/// Relative error allowed against another correct transform: a few ε per stage.
fn fft_tol(n: usize) -> f64 {
    8.0 * f64::EPSILON * reference::log2(n as f64).max(1.0)
}

#[test]
fn real_fft_matches_a_naive_dft() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 10);
    let mut worst = (0.0f64, 0);
    for n in fft_lengths() {
        let x = random_signal(n, &mut rng);
        let full: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v, 0.0)).collect();
        let want = naive_dft(&full, -1.0);
        let got = forward(&x);
        assert_eq!(got.len(), n / 2 + 1, "n = {n}: lines");
        let e = rel_err(&got, &want[..n / 2 + 1]);
        assert!(e <= fft_tol(n), "forward, n = {n}: relative error {e:e}");
        if e > worst.0 {
            worst = (e, n);
        }
        // The DC and (even n) Nyquist lines are real, exactly.
        assert_eq!(got[0].im, 0.0, "n = {n}: DC");
        if n % 2 == 0 {
            assert_eq!(got[n / 2].im, 0.0, "n = {n}: Nyquist");
        }
        // Inverse: the same lines, completed by symmetry, through the naive inverse.
        let mut spec = want[..n / 2 + 1].to_vec();
        spec[0].im = 0.0;
        if n % 2 == 0 {
            spec[n / 2].im = 0.0;
        }
        let mut herm = spec.clone();
        herm.extend((n / 2 + 1..n).map(|k| spec[n - k].conj()));
        let want_x = naive_dft(&herm, 1.0);
        let got_x: Vec<Complex64> = inverse(&spec, n)
            .iter()
            .map(|&v| Complex64::new(v, 0.0))
            .collect();
        let e = rel_err(&got_x, &want_x);
        assert!(e <= fft_tol(n), "inverse, n = {n}: relative error {e:e}");
        if e > worst.0 {
            worst = (e, n);
        }
    }
    eprintln!(
        "math::fft vs naive DFT: worst relative error {:.2e} (n = {})",
        worst.0, worst.1
    );
}

#[test]
fn real_fft_round_trips_and_keeps_parseval() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 11);
    for n in fft_lengths() {
        let x = random_signal(n, &mut rng);
        let spec = forward(&x);
        // Parseval: N·Σx² = |X_0|² + 2·Σ|X_k|² over the interior lines + |X_{N/2}|² (even N).
        let energy: f64 = x.iter().map(|v| v * v).sum::<f64>() * n as f64;
        let lines: f64 = spec
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let twice = k != 0 && !(n % 2 == 0 && k == n / 2);
                c.norm_sqr() * if twice { 2.0 } else { 1.0 }
            })
            .sum();
        assert!(
            (lines - energy).abs() <= 4.0 * fft_tol(n) * energy,
            "Parseval, n = {n}: {lines:e} vs {energy:e}"
        );
        let back = inverse(&spec, n);
        let err = x
            .iter()
            .zip(&back)
            .map(|(a, b)| (a - b / n as f64).abs())
            .fold(0.0, f64::max);
        assert!(err <= fft_tol(n), "round trip, n = {n}: {err:e}");
    }
}

#[test]
fn real_ifft_ignores_the_imaginary_parts_of_dc_and_nyquist() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 12);
    for n in [1, 2, 3, 8, 9, 1000, 1001] {
        let spec = forward(&random_signal(n, &mut rng));
        let mut dirty = spec.clone();
        dirty[0].im = 5.0;
        if n % 2 == 0 {
            dirty[n / 2].im = -7.0;
        }
        let (a, b) = (inverse(&spec, n), inverse(&dirty, n));
        assert!(
            a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()),
            "n = {n}"
        );
    }
}

/// The transform slipsim used before (realfft over rustfft's auto-detecting planner) agrees
/// to rounding: the change of path moves bits, not values.
#[test]
#[allow(clippy::disallowed_types)] // the old, CPU-dependent path is the reference here
fn real_fft_agrees_with_the_previous_realfft_path() {
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 13);
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let mut worst = (0.0f64, 0);
    for n in fft_lengths() {
        let x = random_signal(n, &mut rng);
        let r2c = planner.plan_fft_forward(n);
        let mut old = r2c.make_output_vec();
        r2c.process(&mut x.clone(), &mut old).unwrap();
        let got = forward(&x);
        let e = rel_err(&got, &old);
        assert!(e <= fft_tol(n), "forward, n = {n}: relative error {e:e}");
        if e > worst.0 {
            worst = (e, n);
        }

        let c2r = planner.plan_fft_inverse(n);
        let mut old_x = c2r.make_output_vec();
        c2r.process(&mut old.clone(), &mut old_x).unwrap();
        let new_x = inverse(&old, n);
        let as_c = |v: &[f64]| {
            v.iter()
                .map(|&r| Complex64::new(r, 0.0))
                .collect::<Vec<_>>()
        };
        let e = rel_err(&as_c(&new_x), &as_c(&old_x));
        assert!(e <= fft_tol(n), "inverse, n = {n}: relative error {e:e}");
        if e > worst.0 {
            worst = (e, n);
        }
    }
    eprintln!(
        "math::fft vs realfft: worst relative error {:.2e} (n = {})",
        worst.0, worst.1
    );
}

/// Welch's spectrum is `math::fft`'s, to the bit: one boxcar segment without detrending is
/// |X_k|² times the density scale (doubled off DC and Nyquist), in Welch's order of operations.
/// A Welch that planned another FFT (the auto-detecting planner's AVX or NEON kernels, realfft)
/// would give other bits.
#[test]
fn welch_transforms_through_math_fft() {
    use slipsim::dsp::{Detrend, Welch, WelchParams, Window, density_scale};
    let mut rng = ChaCha20Rng::seed_from_u64(SEED + 14);
    let fs = 4096.0;
    for n in [1000, 1024, 4096, 4097] {
        let x = random_signal(n, &mut rng);
        let params = WelchParams {
            nperseg: n,
            noverlap: Some(0),
            window: Window::Boxcar,
            detrend: Detrend::None,
        };
        let psd = Welch::new(fs, &params).unwrap().psd(&x).unwrap();
        let scale = density_scale(&vec![1.0; n], fs);
        for (k, c) in forward(&x).iter().enumerate() {
            let edge = k == 0 || (n % 2 == 0 && k == n / 2);
            let want = (c.re * c.re + c.im * c.im) * if edge { scale } else { 2.0 * scale };
            assert_eq!(
                psd[k].to_bits(),
                want.to_bits(),
                "n = {n}, line {k}: {} vs {want}",
                psd[k]
            );
        }
    }
}
