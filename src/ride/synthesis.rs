//! Time/space-domain realisation of a track spectrum: a seeded sum of cosines.
//!
//! # Method (spectral representation)
//!
//! The wavenumber band [Ω_min, Ω_max] (rad/m) is cut into N sub-bands with edges e_0 < … < e_N,
//! spaced logarithmically (default: equal resolution per octave, which suits spectra that fall
//! as Ω⁻² … Ω⁻⁴) or linearly. Sub-band k carries one cosine
//!
//! ```text
//! η(x) = Σ_k a_k cos(Ω_k x + φ_k),     a_k = √(2 σ_k²),   σ_k² = (1/π) ∫_{e_k}^{e_{k+1}} S dΩ
//! ```
//!
//! * σ_k² is the exact band variance of the spectrum in the module convention
//!   ([`TrackSpectrum::variance`]), so Σ a_k²/2 equals the band variance exactly and a long
//!   record's sample variance matches the frequency-domain value;
//! * Ω_k is drawn uniformly inside its sub-band (jitter), so the line frequencies are
//!   incommensurate and the profile does not repeat with the period 2π/ΔΩ of an equally spaced
//!   comb;
//! * φ_k is uniform in [0, 2π).
//!
//! Amplitudes are deterministic (not Rayleigh-distributed): by the central limit theorem η is
//! close to Gaussian for large N, and its variance does not scatter from seed to seed.
//!
//! # Random numbers
//!
//! A small self-contained generator: SplitMix64 expands the user's 64-bit seed into the state
//! of xoshiro256** (Blackman & Vigna, 2018); doubles in [0, 1) are taken from the top 53 bits.
//! It is not cryptographic; it is reproducible across platforms, which is what a simulation
//! seed needs. No external crate is involved.
//!
//! # Use in an FMU
//!
//! All allocation happens in [`IrregularityGenerator::new`]; [`IrregularityGenerator::eval`]
//! and [`IrregularityGenerator::eval_time`] only read the stored lines (`&self`, no heap use),
//! so they can run inside `fmi2DoStep`. Wheelset j, at longitudinal coordinate s_j in the
//! vehicle (positive forwards, so the leading wheelset has the largest s_j), is at track position
//! x_j = V·t + s_j and sees η(V·t + s_j): a trailing wheelset sees what the leading one saw
//! (s_1 − s_j)/V earlier. The input rate is dη/dt = V·dη/dx.

use crate::math;
use std::f64::consts::PI;

use super::spectrum::check_speed;
use super::{Result, RideError, TrackSpectrum};

/// How the limits of the synthesis band are given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BandLimits {
    /// Angular wavenumbers, rad/m.
    Wavenumber {
        /// Ω_min, rad/m (> 0).
        min_rad_per_m: f64,
        /// Ω_max, rad/m (> Ω_min, finite).
        max_rad_per_m: f64,
    },
    /// Temporal frequencies at the generator's speed, Hz: Ω = 2πf/V.
    FrequencyHz {
        /// f_min, Hz (> 0).
        min_hz: f64,
        /// f_max, Hz (> f_min, finite).
        max_hz: f64,
    },
}

/// Spacing of the N sub-bands inside the synthesis band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LineSpacing {
    /// Edges in geometric progression (constant relative resolution). Default.
    #[default]
    Logarithmic,
    /// Equally spaced edges.
    Linear,
}

/// The synthesis band: limits, number of cosines N, spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SynthesisBand {
    /// Band limits.
    pub limits: BandLimits,
    /// Number of cosines N (≥ 1).
    pub n_lines: usize,
    /// Spacing of the sub-bands.
    pub spacing: LineSpacing,
}

impl SynthesisBand {
    /// Band given in wavenumber (rad/m), logarithmic spacing.
    pub fn wavenumber(min_rad_per_m: f64, max_rad_per_m: f64, n_lines: usize) -> Self {
        SynthesisBand {
            limits: BandLimits::Wavenumber {
                min_rad_per_m,
                max_rad_per_m,
            },
            n_lines,
            spacing: LineSpacing::Logarithmic,
        }
    }

    /// Band given in temporal frequency (Hz) at the generator's speed, logarithmic spacing.
    pub fn frequency_hz(min_hz: f64, max_hz: f64, n_lines: usize) -> Self {
        SynthesisBand {
            limits: BandLimits::FrequencyHz { min_hz, max_hz },
            n_lines,
            spacing: LineSpacing::Logarithmic,
        }
    }

    /// The same band with another spacing.
    pub fn with_spacing(mut self, spacing: LineSpacing) -> Self {
        self.spacing = spacing;
        self
    }

    /// Resolves the limits to wavenumbers (rad/m) at speed V (m/s) and checks them.
    pub fn wavenumber_limits(&self, speed_m_s: f64) -> Result<(f64, f64)> {
        check_speed(speed_m_s)?;
        let (lo, hi) = match self.limits {
            BandLimits::Wavenumber {
                min_rad_per_m,
                max_rad_per_m,
            } => (min_rad_per_m, max_rad_per_m),
            BandLimits::FrequencyHz { min_hz, max_hz } => {
                (2.0 * PI * min_hz / speed_m_s, 2.0 * PI * max_hz / speed_m_s)
            }
        };
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(RideError::InvalidBand(format!(
                "synthesis band must satisfy 0 < Ω_min < Ω_max < ∞ (rad/m), got [{lo}, {hi}]"
            )));
        }
        Ok((lo, hi))
    }
}

/// One cosine of the realisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Angular wavenumber Ω_k, rad/m.
    pub omega: f64,
    /// Amplitude a_k, m.
    pub amplitude: f64,
    /// Phase φ_k, rad.
    pub phase: f64,
}

/// A seeded realisation η(x) of a [`TrackSpectrum`] at running speed V, as a sum of cosines
/// (see the [module documentation](self)).
#[derive(Debug, Clone)]
pub struct IrregularityGenerator {
    lines: Vec<Line>,
    speed: f64,
    omega_min: f64,
    omega_max: f64,
    variance: f64,
}

impl IrregularityGenerator {
    /// Builds the realisation: N cosines over the band, amplitudes from the spectrum's exact
    /// band variances, jittered wavenumbers and phases from `seed`.
    ///
    /// Errors: non-positive speed, an invalid band (including `n_lines == 0`), invalid spectrum
    /// parameters, or a band where the spectrum's variance is undefined (FRA at Ω → 0 is
    /// excluded by Ω_min > 0).
    pub fn new(
        spectrum: &TrackSpectrum,
        speed_m_s: f64,
        seed: u64,
        band: SynthesisBand,
    ) -> Result<Self> {
        let (lo, hi) = band.wavenumber_limits(speed_m_s)?;
        if band.n_lines == 0 {
            return Err(RideError::InvalidBand("n_lines must be at least 1".into()));
        }
        spectrum.validate()?;
        let n = band.n_lines;
        let edge = |k: usize| -> f64 {
            if k == 0 {
                return lo;
            }
            if k == n {
                return hi;
            }
            let t = k as f64 / n as f64;
            match band.spacing {
                LineSpacing::Logarithmic => lo * math::powf(hi / lo, t),
                LineSpacing::Linear => lo + (hi - lo) * t,
            }
        };
        let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
        let mut lines = Vec::with_capacity(n);
        let mut variance = 0.0;
        for k in 0..n {
            let (e0, e1) = (edge(k), edge(k + 1));
            let var_k = spectrum.variance(e0, e1)?;
            let omega = e0 + (e1 - e0) * rng.next_f64();
            let phase = 2.0 * PI * rng.next_f64();
            variance += var_k;
            lines.push(Line {
                omega,
                amplitude: (2.0 * var_k).sqrt(),
                phase,
            });
        }
        Ok(IrregularityGenerator {
            lines,
            speed: speed_m_s,
            omega_min: lo,
            omega_max: hi,
            variance,
        })
    }

    /// Profile η (m) and slope dη/dx (m/m) at track position x (m). No allocation.
    #[inline]
    pub fn eval(&self, x: f64) -> (f64, f64) {
        let mut eta = 0.0;
        let mut slope = 0.0;
        for l in &self.lines {
            let (s, c) = math::sin_cos(l.omega * x + l.phase);
            eta += l.amplitude * c;
            slope -= l.amplitude * l.omega * s;
        }
        (eta, slope)
    }

    /// What a wheelset at longitudinal coordinate `s_m` (m, positive forwards in the vehicle)
    /// sees at time `t_s` (s): η(V·t + s) in m and dη/dt = V·dη/dx in m/s. No allocation.
    #[inline]
    pub fn eval_time(&self, t_s: f64, s_m: f64) -> (f64, f64) {
        let (eta, slope) = self.eval(self.speed * t_s + s_m);
        (eta, self.speed * slope)
    }

    /// What a wheelset at `s_m` (m) sees at time `t_s` (s) and its time derivatives:
    /// [η, dη/dt, d²η/dt², d³η/dt³] in m, m/s, m/s², m/s³ (each x-derivative times a power of
    /// V). No allocation; for the output derivatives, not the step.
    pub fn eval_time_jet(&self, t_s: f64, s_m: f64) -> [f64; 4] {
        let x = self.speed * t_s + s_m;
        let mut d = [0.0; 4];
        for l in &self.lines {
            let (s, c) = math::sin_cos(l.omega * x + l.phase);
            let w = l.omega * self.speed;
            d[0] += l.amplitude * c;
            d[1] -= l.amplitude * w * s;
            d[2] -= l.amplitude * w * w * c;
            d[3] += l.amplitude * w * w * w * s;
        }
        d
    }

    /// The running speed V (m/s) the generator was built for.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The synthesis band in wavenumber, (Ω_min, Ω_max) in rad/m.
    pub fn band(&self) -> (f64, f64) {
        (self.omega_min, self.omega_max)
    }

    /// Variance of the realisation, Σ a_k²/2 (m²): equals the spectrum's variance over the band
    /// (module convention).
    pub fn variance(&self) -> f64 {
        self.variance
    }

    /// The cosines, in increasing wavenumber.
    pub fn lines(&self) -> &[Line] {
        &self.lines
    }
}

/// SplitMix64 step (Steele, Lea & Flood 2014): used to seed xoshiro256**.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256** 1.0 (Blackman & Vigna 2018), seeded through SplitMix64.
#[derive(Debug, Clone)]
pub(crate) struct Xoshiro256StarStar {
    s: [u64; 4],
}

impl Xoshiro256StarStar {
    pub(crate) fn seed_from_u64(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Xoshiro256StarStar { s }
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform double in [0, 1) from the top 53 bits.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate (Box–Muller), for tests of the estimators.
    #[cfg(test)]
    pub(crate) fn next_gaussian(&mut self) -> f64 {
        let u1 = 1.0 - self.next_f64(); // (0, 1]
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ride::welch::welch;

    #[test]
    fn xoshiro_reference_and_uniformity() {
        // SplitMix64 from seed 0: first output is the published reference value.
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
        let mut r = Xoshiro256StarStar::seed_from_u64(42);
        let n = 100_000;
        let mut mean = 0.0;
        let mut min = 1.0f64;
        let mut max = 0.0f64;
        for _ in 0..n {
            let u = r.next_f64();
            mean += u;
            min = min.min(u);
            max = max.max(u);
        }
        mean /= n as f64;
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
        assert!(min >= 0.0 && max < 1.0);
    }

    #[test]
    fn variance_of_lines_equals_band_variance() {
        let s = TrackSpectrum::by_name("ore-b176-high").unwrap();
        let g = IrregularityGenerator::new(&s, 50.0, 7, SynthesisBand::wavenumber(0.05, 6.0, 300))
            .unwrap();
        let direct: f64 = g.lines().iter().map(|l| l.amplitude.powi(2) / 2.0).sum();
        let band = s.variance(0.05, 6.0).unwrap();
        assert!(((direct - band) / band).abs() < 1e-12);
        assert!(((g.variance() - band) / band).abs() < 1e-12);
        // jittered lines stay inside their sub-bands and are increasing
        for w in g.lines().windows(2) {
            assert!(w[1].omega > w[0].omega);
        }
        assert!(g.lines()[0].omega >= 0.05 && g.lines()[299].omega <= 6.0);
    }

    #[test]
    fn derivative_matches_finite_difference_and_time_form() {
        let s = TrackSpectrum::by_name("fra-5").unwrap();
        let v = 30.0;
        let g = IrregularityGenerator::new(&s, v, 1, SynthesisBand::frequency_hz(0.5, 20.0, 200))
            .unwrap();
        let (lo, hi) = g.band();
        assert!(
            (lo - 2.0 * PI * 0.5 / v).abs() < 1e-12 && (hi - 2.0 * PI * 20.0 / v).abs() < 1e-12
        );
        for &x in &[0.0, 13.7, 1234.5] {
            let h = 1e-4;
            let (_, d) = g.eval(x);
            let fd = (g.eval(x + h).0 - g.eval(x - h).0) / (2.0 * h);
            assert!((d - fd).abs() < 1e-6 * d.abs().max(1e-3), "{d} vs {fd}");
        }
        // wheelset at s sees η(Vt + s); rate is V·dη/dx
        let (e, r) = g.eval_time(2.0, -5.0);
        let (e2, d2) = g.eval(v * 2.0 - 5.0);
        assert_eq!(e, e2);
        assert!((r - v * d2).abs() < 1e-15);
    }

    #[test]
    fn seeds_are_reproducible_and_distinct() {
        let s = TrackSpectrum::by_name("ore-b176-low").unwrap();
        let b = SynthesisBand::wavenumber(0.05, 6.0, 100);
        let g1 = IrregularityGenerator::new(&s, 40.0, 3, b).unwrap();
        let g2 = IrregularityGenerator::new(&s, 40.0, 3, b).unwrap();
        let g3 = IrregularityGenerator::new(&s, 40.0, 4, b).unwrap();
        assert_eq!(g1.eval(10.0), g2.eval(10.0));
        assert_ne!(g1.eval(10.0), g3.eval(10.0));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let s = TrackSpectrum::by_name("ore-b176-low").unwrap();
        let b = SynthesisBand::wavenumber(0.05, 6.0, 100);
        assert!(matches!(
            IrregularityGenerator::new(&s, 0.0, 1, b),
            Err(RideError::NonPositiveSpeed(_))
        ));
        assert!(
            IrregularityGenerator::new(&s, 10.0, 1, SynthesisBand::wavenumber(0.0, 6.0, 10))
                .is_err()
        );
        assert!(
            IrregularityGenerator::new(&s, 10.0, 1, SynthesisBand::wavenumber(1.0, 0.5, 10))
                .is_err()
        );
        assert!(IrregularityGenerator::new(
            &s,
            10.0,
            1,
            SynthesisBand::wavenumber(0.1, f64::INFINITY, 10)
        )
        .is_err());
        assert!(
            IrregularityGenerator::new(&s, 10.0, 1, SynthesisBand::wavenumber(0.1, 1.0, 0))
                .is_err()
        );
    }

    /// Long realisation: sample variance ≈ band variance, and its Welch PSD, converted to the
    /// spatial convention (S = P_n/2 with P_n one-sided per cycle/m), matches the spectrum in
    /// octave bands within 10 %.
    #[test]
    fn long_profile_matches_spectrum() {
        let s = TrackSpectrum::by_name("ore-b176-low").unwrap();
        let (lo, hi) = (0.05, 6.0);
        for spacing in [LineSpacing::Logarithmic, LineSpacing::Linear] {
            let band = SynthesisBand::wavenumber(lo, hi, 600).with_spacing(spacing);
            let g = IrregularityGenerator::new(&s, 50.0, 2024, band).unwrap();
            let dx = 0.25; // m → Nyquist 2 cycles/m = 12.6 rad/m
            let n = 1 << 17; // 32.8 km
            let eta: Vec<f64> = (0..n).map(|i| g.eval(i as f64 * dx).0).collect();
            let mean = eta.iter().sum::<f64>() / n as f64;
            let var = eta.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n as f64;
            let band_var = s.variance(lo, hi).unwrap();
            assert!(
                ((var - band_var) / band_var).abs() < 0.04,
                "{spacing:?}: sample variance {var:e} vs band {band_var:e}"
            );
            let (freq, p) = welch(&eta, 1.0 / dx, 1024).unwrap();
            let df = freq[1] - freq[0];
            // octave bands well inside the synthesis band
            let mut w0 = 0.2;
            while w0 * 2.0 <= 5.0 {
                let w1 = w0 * 2.0;
                let est: f64 = freq
                    .iter()
                    .zip(&p)
                    .filter(|(f, _)| {
                        let w = 2.0 * PI * **f;
                        w >= w0 && w < w1
                    })
                    .map(|(_, p)| p * df)
                    .sum();
                // the same bins, integrated from the model: Σ 2·S(2πf)·df
                let model: f64 = freq
                    .iter()
                    .filter(|f| {
                        let w = 2.0 * PI * **f;
                        w >= w0 && w < w1
                    })
                    .map(|f| 2.0 * s.psd_spatial(2.0 * PI * f) * df)
                    .sum();
                let ratio = est / model;
                assert!(
                    (ratio - 1.0).abs() < 0.10,
                    "{spacing:?} band [{w0}, {w1}] rad/m: ratio {ratio}"
                );
                w0 = w1;
            }
        }
    }
}
