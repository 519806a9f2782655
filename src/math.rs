//! Elementary functions that give the same bits on every platform.
//!
//! `f64::sin`, `exp`, `ln`, … call the platform's C library (glibc, the Windows C runtime,
//! macOS libm), whose results differ in the last bits — and mingw's `sin` of a large argument
//! by far more (measured: the internal irregularity generator's ride differed by 1.5e-11 of its
//! peak between the linux64 and win64 FMUs). The model code that an FMU runs (the track
//! synthesis and its spectra, the bridge's modes, the carbody's beam functions) calls these
//! instead: the `libm` crate (a port of musl's libm, faithful to < 1 ulp) computes them in Rust,
//! so a simulation gives identical outputs on Linux of any glibc and on Windows.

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

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// sinh x.
#[inline]
pub fn sinh(x: f64) -> f64 {
    libm::sinh(x)
}

/// cosh x.
#[inline]
pub fn cosh(x: f64) -> f64 {
    libm::cosh(x)
}

/// tanh x.
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// eˣ.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// ln x.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// xʸ.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// atan x.
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{E, FRAC_PI_4, PI};

    #[test]
    fn known_values() {
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(cos(0.0), 1.0);
        assert!((sin(PI / 6.0) - 0.5).abs() <= f64::EPSILON);
        assert!((atan(1.0) - FRAC_PI_4).abs() <= f64::EPSILON);
        assert!((exp(1.0) - E).abs() <= 2.0 * f64::EPSILON);
        assert!((ln(E) - 1.0).abs() <= f64::EPSILON);
        assert_eq!(powf(2.0, 10.0), 1024.0);
        assert!((cosh(1.0) * cosh(1.0) - sinh(1.0) * sinh(1.0) - 1.0).abs() < 4.0 * f64::EPSILON);
        assert!((tanh(0.5) - sinh(0.5) / cosh(0.5)).abs() < 2.0 * f64::EPSILON);
    }

    /// Large arguments (a wavenumber times a track position of several km) keep their
    /// accuracy: sin² + cos² = 1, and sin_cos agrees with sin and cos.
    #[test]
    fn large_arguments_are_reduced_accurately() {
        for x in [1e3, 12_345.678, 1e6 + 0.25, 2.5e8] {
            let (s, c) = sin_cos(x);
            assert_eq!(s, sin(x));
            assert_eq!(c, cos(x));
            assert!((s * s + c * c - 1.0).abs() < 4.0 * f64::EPSILON, "{x}");
        }
        // sin(a + b) against the addition theorem, with a + b = 1e6 + 0.25 exact in f64 and
        // each part reduced separately: agreement to a few ulp.
        let (a, b) = (1e6, 0.25);
        let s = sin(a) * cos(b) + cos(a) * sin(b);
        assert!((sin(a + b) - s).abs() < 1e-15, "{}", sin(a + b) - s);
    }
}
