//! The real and complex functions (see [`super`]): one pure-Rust implementation each (`libm`),
//! so every platform gives the same bits.

use rustfft::num_complex::Complex64;

/// sin x.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x), as `f64::sin_cos`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// tan x.
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// eˣ.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// eˣ − 1, accurate near 0.
#[inline]
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// 2ˣ (exact for integer x in the normal range).
#[inline]
pub fn exp2(x: f64) -> f64 {
    libm::exp2(x)
}

/// Natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// ln(1 + x), accurate near 0.
#[inline]
pub fn ln_1p(x: f64) -> f64 {
    libm::log1p(x)
}

/// Base-10 logarithm.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// Base-2 logarithm.
#[inline]
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// xʸ, as `x.powf(y)`.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// Arc tangent, in (−π/2, π/2).
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// Four-quadrant arc tangent of y/x, in [−π, π], as `y.atan2(x)`.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// Arc sine.
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// Arc cosine.
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// Hyperbolic sine.
#[inline]
pub fn sinh(x: f64) -> f64 {
    libm::sinh(x)
}

/// Hyperbolic cosine.
#[inline]
pub fn cosh(x: f64) -> f64 {
    libm::cosh(x)
}

/// Hyperbolic tangent.
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// √(x² + y²) without overflow, as `x.hypot(y)`.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// Cube root.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// |z|, as `Complex::norm` (`hypot(re, im)`).
#[inline]
pub fn norm(z: Complex64) -> f64 {
    hypot(z.re, z.im)
}

/// The principal argument of z in [−π, π], as `Complex::arg` (`atan2(im, re)`).
#[inline]
pub fn arg(z: Complex64) -> f64 {
    atan2(z.im, z.re)
}

/// (|z|, arg z), as `Complex::to_polar`.
#[inline]
pub fn to_polar(z: Complex64) -> (f64, f64) {
    (norm(z), arg(z))
}

/// r·e^{iθ}, as `Complex::from_polar`.
#[inline]
pub fn from_polar(r: f64, theta: f64) -> Complex64 {
    let (s, c) = sin_cos(theta);
    Complex64::new(r * c, r * s)
}

/// e^{iθ}, as `Complex::cis`.
#[inline]
pub fn cis(theta: f64) -> Complex64 {
    let (s, c) = sin_cos(theta);
    Complex64::new(c, s)
}

/// e^z, as `Complex::exp` (with its treatment of infinite and NaN real parts).
#[inline]
pub fn cexp(z: Complex64) -> Complex64 {
    let Complex64 { re, mut im } = z;
    if re.is_infinite() {
        if re < 0.0 {
            if !im.is_finite() {
                return Complex64::new(0.0, 0.0);
            }
        } else if im == 0.0 || !im.is_finite() {
            if im.is_infinite() {
                im = f64::NAN;
            }
            return Complex64::new(re, im);
        }
    } else if re.is_nan() && im == 0.0 {
        return z;
    }
    from_polar(exp(re), im)
}

/// The principal natural logarithm ln|z| + i·arg z, as `Complex::ln`.
#[inline]
pub fn cln(z: Complex64) -> Complex64 {
    let (r, theta) = to_polar(z);
    Complex64::new(ln(r), theta)
}

/// The principal square root (branch cut on the negative real axis, continuous from above),
/// as `Complex::sqrt`: exact `sqrt` on the axes, √|z|·e^{i·arg z/2} elsewhere.
#[inline]
pub fn csqrt(z: Complex64) -> Complex64 {
    if z.im == 0.0 {
        if z.re.is_sign_positive() {
            Complex64::new(z.re.sqrt(), z.im)
        } else {
            let im = (-z.re).sqrt();
            if z.im.is_sign_positive() {
                Complex64::new(0.0, im)
            } else {
                Complex64::new(0.0, -im)
            }
        }
    } else if z.re == 0.0 {
        let x = (z.im.abs() / 2.0).sqrt();
        if z.im.is_sign_positive() {
            Complex64::new(x, x)
        } else {
            Complex64::new(x, -x)
        }
    } else {
        let (r, theta) = to_polar(z);
        from_polar(r.sqrt(), theta / 2.0)
    }
}

/// z raised to a real power, |z|ᵉ·e^{i·e·arg z}, as `Complex::powf` (1 for e = 0).
#[inline]
pub fn cpowf(z: Complex64, e: f64) -> Complex64 {
    if e == 0.0 {
        return Complex64::new(1.0, 0.0);
    }
    let (r, theta) = to_polar(z);
    from_polar(powf(r, e), theta * e)
}
