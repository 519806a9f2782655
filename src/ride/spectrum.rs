//! Track vertical irregularity spectra.
//!
//! All densities follow the module convention (see [`crate::ride`]): S(Ω) in m²/(rad/m) is a
//! two-sided density in angular wavenumber Ω (rad/m), σ² = (1/π)∫₀^∞ S dΩ, and the temporal
//! density is G(ω) = S(ω/V)/V in m²/(rad/s) with σ² = (1/π)∫₀^∞ G dω (001 eqs 40–42).
//!
//! # Families
//!
//! **ORE form** (ORE B176; 001 eq 39; 004 eq 27):
//! S(Ω) = A·Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)), A in m²·rad/m (printed "rad·m"), Ω_c = 0.8246,
//! Ω_r = 0.0206 rad/m.
//!
//! | name | A (m²·rad/m) | what it is |
//! |---|---|---|
//! | `ore-b176-low` | 4.032e-7 | ORE B176 vertical level, low irregularity |
//! | `ore-b176-high` | 1.080e-6 | ORE B176 vertical level, high irregularity |
//! | `seed001-good` | 2.119e-7 | the value 001 uses for "good" track (in ORE B176 it is the lateral alignment coefficient, `physics.md` errata) |
//! | `seed001-poor` | 6.124e-7 | the value 001 uses for "poor" track (ORE B176 lateral alignment, high) |
//! | `seed004-class4`, `-class5`, `-class6` | 2.39e-5, 9.35e-6, 1.5e-6 | 004 Table 4.1: the ORE form with Ω_c = 0.825, Ω_r = 0.0206 rad/m and A per US class |
//!
//! Band variances under this module's convention, all wavenumbers (analytic, see
//! [`TrackSpectrum::variance`]): σ² = A·Ω_c / (2·Ω_r·(Ω_c + Ω_r)) = 23.68·A m², i.e.
//! σ = 3.09 mm (`ore-b176-low`), 5.06 mm (`ore-b176-high`), 2.24 mm (`seed001-good`),
//! 3.81 mm (`seed001-poor`).
//!
//! **FRA classes 1–6** (US Federal Railroad Administration track classes; analytical
//! description by Hamid, Rasmussen, Baluja & Yang, *Analytical descriptions of track geometry
//! variations*, DOT/FRA/ORD-83/03, 1983, in the metric form in which it is usually restated,
//! e.g. Garg & Dukkipati, *Dynamics of railway vehicle systems*, 1984):
//!
//! S_v(Ω) = k·A_v·Ω_c² / (Ω²·(Ω² + Ω_c²)), Ω in rad/m, A_v published in cm²·rad/m, k = 0.25,
//! Ω_c = 0.8245 rad/m for every class. Values of A_v (cm²·rad/m): class 1 1.2107, 2 1.0181,
//! 3 0.6816, 4 0.5376, 5 0.2095, 6 0.0339 (class 6 is the best track). They are stored here
//! converted to SI, A_v·10⁻⁴ m²·rad/m, and the density is returned in m²/(rad/m). The 1/Ω²
//! growth at long wavelengths makes the variance diverge at Ω → 0, so every FRA variance needs
//! Ω_min > 0 (wavelengths longer than a vehicle's sensitivity are normally excluded).
//!
//! *How 004 Table 4.1 relates to the FRA table.* 004 quotes classes 4–6 as the ORE form with
//! A = 2.39e-5, 9.35e-6, 1.5e-6 m and Ω_c = 0.825, Ω_r = 0.0206 rad/m ("based on measurements
//! on the railways of the USA"). Those A are 0.445, 0.446, 0.442 × the FRA A_v of the same
//! classes (in m²·rad/m): one constant ratio, ≈ 1.78·k. At short wavelengths (Ω ≫ Ω_r) the two
//! forms coincide up to that constant, so the 004 class-c spectrum is 1.78 × `fra-c` there, and
//! below Ω_r the ORE form levels off where the FRA form keeps rising as 1/Ω². 004 does not state
//! where the factor 1.78 comes from; both families are offered, named for where they come from.
//!
//! The FRA report's own density convention (one- or two-sided) is not restated by the sources
//! used here; its coefficients are read under this module's convention like the ORE ones.
//! Multiply A_v by π to read them as one-sided in Ω (σ larger by √π).
//!
//! **Table**: user data (Ω_i rad/m, S_i m²/(rad/m) in this module's convention), log–log
//! interpolation between rows, zero outside the table; from CSV text with
//! [`PsdTable::from_csv`].

use crate::math;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

use super::{Result, RideError};

/// ORE B176 cut-off wavenumber Ω_c, rad/m (001 eq 39).
pub const ORE_OMEGA_C: f64 = 0.8246;
/// ORE B176 cut-off wavenumber Ω_r, rad/m (001 eq 39).
pub const ORE_OMEGA_R: f64 = 0.0206;
/// FRA break wavenumber Ω_c, rad/m, the same for classes 1–6.
pub const FRA_OMEGA_C: f64 = 0.8245;
/// FRA safety/scale factor k applied to A_v in the metric form of the FRA formula.
pub const FRA_K: f64 = 0.25;
/// FRA vertical-profile roughness A_v for classes 1…6, cm²·rad/m (index 0 = class 1).
pub const FRA_A_V_CM2: [f64; 6] = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];

/// Names accepted by [`TrackSpectrum::by_name`].
pub const SPECTRUM_NAMES: [&str; 13] = [
    "ore-b176-low",
    "ore-b176-high",
    "seed001-good",
    "seed001-poor",
    "fra-1",
    "fra-2",
    "fra-3",
    "fra-4",
    "fra-5",
    "fra-6",
    "seed004-class4",
    "seed004-class5",
    "seed004-class6",
];

/// A model of the vertical track irregularity spectrum.
///
/// Every variant gives the density in the module convention (two-sided in Ω,
/// σ² = (1/π)∫₀^∞ S dΩ); see the [module documentation](self) for the families and sources.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrackSpectrum {
    /// ORE B176 form S = A·Ω_c²/((Ω²+Ω_r²)(Ω²+Ω_c²)) (001 eq 39).
    Ore {
        /// A, m²·rad/m (printed "rad·m" in the seeds).
        a: f64,
        /// Ω_c, rad/m.
        omega_c: f64,
        /// Ω_r, rad/m.
        omega_r: f64,
    },
    /// FRA form S = k·A_v·Ω_c²/(Ω²(Ω²+Ω_c²)) (Hamid et al. 1983, metric form).
    Fra {
        /// A_v in SI, m²·rad/m (the published cm²·rad/m value × 10⁻⁴).
        a_v: f64,
        /// Ω_c, rad/m.
        omega_c: f64,
        /// Dimensionless factor k (0.25 in the usual restatement).
        k: f64,
    },
    /// A user table with log–log interpolation, zero outside its wavenumber range.
    Table(PsdTable),
}

impl TrackSpectrum {
    /// The ORE B176 form with the standard Ω_c = 0.8246, Ω_r = 0.0206 rad/m and the given A
    /// (m²·rad/m).
    pub fn ore(a: f64) -> Self {
        TrackSpectrum::Ore {
            a,
            omega_c: ORE_OMEGA_C,
            omega_r: ORE_OMEGA_R,
        }
    }

    /// FRA class `class` (1 = worst … 6 = best), k = 0.25, Ω_c = 0.8245 rad/m.
    pub fn fra_class(class: u8) -> Result<Self> {
        if !(1..=6).contains(&class) {
            return Err(RideError::InvalidSpectrum(format!(
                "FRA track class must be 1..=6, got {class}"
            )));
        }
        Ok(TrackSpectrum::Fra {
            a_v: FRA_A_V_CM2[usize::from(class - 1)] * 1e-4,
            omega_c: FRA_OMEGA_C,
            k: FRA_K,
        })
    }

    /// Parses a spectrum name (case-insensitive, surrounding blanks ignored); the accepted names
    /// are [`SPECTRUM_NAMES`]. Unknown names give [`RideError::UnknownSpectrum`].
    pub fn by_name(name: &str) -> Result<Self> {
        let key = name.trim().to_ascii_lowercase();
        let ore004 = |a: f64| TrackSpectrum::Ore {
            a,
            omega_c: 0.825,
            omega_r: 0.0206,
        };
        Ok(match key.as_str() {
            "ore-b176-low" => Self::ore(4.032e-7),
            "ore-b176-high" => Self::ore(1.080e-6),
            "seed001-good" => Self::ore(2.119e-7),
            "seed001-poor" => Self::ore(6.124e-7),
            "seed004-class4" => ore004(2.39e-5),
            "seed004-class5" => ore004(9.35e-6),
            "seed004-class6" => ore004(1.5e-6),
            _ => {
                if let Some(c) = key.strip_prefix("fra-") {
                    if let Ok(class) = c.parse::<u8>() {
                        if (1..=6).contains(&class) {
                            return Self::fra_class(class);
                        }
                    }
                }
                return Err(RideError::UnknownSpectrum {
                    name: name.to_string(),
                    known: SPECTRUM_NAMES.join(", "),
                });
            }
        })
    }

    /// Checks that the parameters are physical (A, k > 0, cut-offs > 0, all finite).
    pub fn validate(&self) -> Result<()> {
        let pos = |v: f64, what: &str| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(RideError::InvalidSpectrum(format!(
                    "{what} must be positive and finite, got {v}"
                )))
            }
        };
        match self {
            TrackSpectrum::Ore {
                a,
                omega_c,
                omega_r,
            } => {
                pos(*a, "A (m²·rad/m)")?;
                pos(*omega_c, "Ω_c (rad/m)")?;
                pos(*omega_r, "Ω_r (rad/m)")
            }
            TrackSpectrum::Fra { a_v, omega_c, k } => {
                pos(*a_v, "A_v (m²·rad/m)")?;
                pos(*omega_c, "Ω_c (rad/m)")?;
                pos(*k, "k")
            }
            TrackSpectrum::Table(_) => Ok(()),
        }
    }

    /// Spatial PSD S(Ω) in m²/(rad/m) at angular wavenumber Ω (rad/m), module convention
    /// (two-sided in Ω, σ² = (1/π)∫₀^∞ S dΩ). Even in Ω. The FRA form is +∞ at Ω = 0; a
    /// table is 0 outside its range; a non-finite Ω gives NaN.
    pub fn psd_spatial(&self, omega: f64) -> f64 {
        if !omega.is_finite() {
            return f64::NAN;
        }
        let w = omega.abs();
        let w2 = w * w;
        match self {
            TrackSpectrum::Ore {
                a,
                omega_c,
                omega_r,
            } => a * omega_c * omega_c / ((w2 + omega_r * omega_r) * (w2 + omega_c * omega_c)),
            TrackSpectrum::Fra { a_v, omega_c, k } => {
                if w == 0.0 {
                    f64::INFINITY
                } else {
                    k * a_v * omega_c * omega_c / (w2 * (w2 + omega_c * omega_c))
                }
            }
            TrackSpectrum::Table(t) => t.eval(w),
        }
    }

    /// Temporal PSD G(ω) = S(ω/V)/V in m²/(rad/s) seen at running speed V (m/s), ω in rad/s
    /// (001 eqs 40–41); σ² = (1/π)∫₀^∞ G dω. Errors if V is not positive and finite.
    pub fn psd_temporal(&self, omega_rad_s: f64, speed_m_s: f64) -> Result<f64> {
        check_speed(speed_m_s)?;
        Ok(self.psd_spatial(omega_rad_s / speed_m_s) / speed_m_s)
    }

    /// The same temporal density as a one-sided PSD in frequency, m²/Hz:
    /// 2·G(2πf) = 2·S(2πf/V)/V, so that σ² = ∫₀^∞ (this) df. This is the density to multiply
    /// by |H_a(2πf)|² to get an acceleration PSD for [`crate::ride::comfort`].
    pub fn psd_temporal_one_sided_hz(&self, f_hz: f64, speed_m_s: f64) -> Result<f64> {
        Ok(2.0 * self.psd_temporal(2.0 * PI * f_hz, speed_m_s)?)
    }

    /// Variance σ² (m²) of the irregularity restricted to wavenumbers Ω_min ≤ |Ω| ≤ Ω_max
    /// (rad/m), module convention σ² = (1/π)∫_{Ω_min}^{Ω_max} S dΩ. Ω_max may be +∞.
    ///
    /// Analytic for every family: ORE by partial fractions into arctangents; FRA likewise
    /// (needs Ω_min > 0); tables by exact integration of each log–log (power-law) segment.
    pub fn variance(&self, omega_min: f64, omega_max: f64) -> Result<f64> {
        check_band(omega_min, omega_max)?;
        self.validate()?;
        let integral = match self {
            TrackSpectrum::Ore {
                a,
                omega_c,
                omega_r,
            } => a * ore_shape_integral(*omega_c, *omega_r, omega_min, omega_max),
            TrackSpectrum::Fra { a_v, omega_c, k } => {
                if omega_min <= 0.0 {
                    return Err(RideError::InvalidBand(
                        "the FRA spectrum grows as 1/Ω² at long wavelengths: its variance needs Ω_min > 0 rad/m"
                            .into(),
                    ));
                }
                let c = *omega_c;
                let inv_max = if omega_max.is_infinite() {
                    0.0
                } else {
                    1.0 / omega_max
                };
                // ∫ c²/(Ω²(Ω²+c²)) dΩ = −1/Ω − (1/c)·atan(Ω/c)
                k * a_v
                    * ((1.0 / omega_min - inv_max)
                        - (atan_ratio(omega_max, c) - atan_ratio(omega_min, c)) / c)
            }
            TrackSpectrum::Table(t) => t.integral(omega_min, omega_max),
        };
        Ok(integral / PI)
    }

    /// Standard deviation σ = √variance (m) over the band, see [`Self::variance`].
    pub fn rms(&self, omega_min: f64, omega_max: f64) -> Result<f64> {
        Ok(self.variance(omega_min, omega_max)?.sqrt())
    }
}

/// atan(x/c) with x = +∞ allowed.
fn atan_ratio(x: f64, c: f64) -> f64 {
    if x.is_infinite() {
        PI / 2.0
    } else {
        math::atan(x / c)
    }
}

/// ∫_{w1}^{w2} c²/((Ω²+r²)(Ω²+c²)) dΩ, analytic (w2 may be +∞).
fn ore_shape_integral(c: f64, r: f64, w1: f64, w2: f64) -> f64 {
    if (c - r).abs() <= 1e-9 * c.max(r) {
        // Degenerate c = r: ∫ c²/(Ω²+c²)² dΩ = Ω/(2(Ω²+c²)) + atan(Ω/c)/(2c)
        let prim = |w: f64| {
            if w.is_infinite() {
                PI / (4.0 * c)
            } else {
                w / (2.0 * (w * w + c * c)) + math::atan(w / c) / (2.0 * c)
            }
        };
        return prim(w2) - prim(w1);
    }
    let f = c * c / (c * c - r * r);
    f * ((atan_ratio(w2, r) - atan_ratio(w1, r)) / r - (atan_ratio(w2, c) - atan_ratio(w1, c)) / c)
}

pub(crate) fn check_speed(v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(RideError::NonPositiveSpeed(v))
    }
}

fn check_band(lo: f64, hi: f64) -> Result<()> {
    if !(lo.is_finite() && lo >= 0.0) || hi.is_nan() || hi <= lo {
        return Err(RideError::InvalidBand(format!(
            "need 0 ≤ Ω_min < Ω_max (rad/m), Ω_min finite; got [{lo}, {hi}]"
        )));
    }
    Ok(())
}

/// A tabulated spatial PSD: strictly increasing wavenumbers Ω_i > 0 (rad/m) and densities
/// S_i > 0 (m²/(rad/m), module convention: two-sided in Ω, σ² = (1/π)∫₀^∞ S dΩ).
///
/// Between rows the density is interpolated linearly in log S versus log Ω (a power law per
/// segment); outside [Ω_0, Ω_last] it is zero.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawTable", into = "RawTable")]
pub struct PsdTable {
    wavenumber: Vec<f64>,
    psd: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
struct RawTable {
    wavenumber: Vec<f64>,
    psd: Vec<f64>,
}

impl TryFrom<RawTable> for PsdTable {
    type Error = RideError;
    fn try_from(r: RawTable) -> Result<Self> {
        PsdTable::new(r.wavenumber, r.psd)
    }
}

impl From<PsdTable> for RawTable {
    fn from(t: PsdTable) -> Self {
        RawTable {
            wavenumber: t.wavenumber,
            psd: t.psd,
        }
    }
}

impl PsdTable {
    /// Builds a table from wavenumbers (rad/m) and densities (m²/(rad/m), module convention).
    /// Needs at least two rows, equal lengths, finite Ω strictly increasing and > 0, finite
    /// S > 0.
    pub fn new(wavenumber: Vec<f64>, psd: Vec<f64>) -> Result<Self> {
        if wavenumber.len() != psd.len() {
            return Err(RideError::InvalidTable(format!(
                "{} wavenumbers but {} PSD values",
                wavenumber.len(),
                psd.len()
            )));
        }
        if wavenumber.len() < 2 {
            return Err(RideError::InvalidTable(
                "at least two rows are needed".into(),
            ));
        }
        for (i, (&w, &s)) in wavenumber.iter().zip(&psd).enumerate() {
            if !(w.is_finite() && w > 0.0) {
                return Err(RideError::InvalidTable(format!(
                    "row {}: wavenumber must be finite and > 0 rad/m, got {w}",
                    i + 1
                )));
            }
            if !(s.is_finite() && s > 0.0) {
                return Err(RideError::InvalidTable(format!(
                    "row {}: PSD must be finite and > 0 (log–log interpolation), got {s}",
                    i + 1
                )));
            }
            if i > 0 && w <= wavenumber[i - 1] {
                return Err(RideError::InvalidTable(format!(
                    "row {}: wavenumbers must increase strictly ({w} after {})",
                    i + 1,
                    wavenumber[i - 1]
                )));
            }
        }
        Ok(PsdTable { wavenumber, psd })
    }

    /// Builds a table from a density that is **one-sided in Ω** (σ² = ∫₀^∞ S₁ dΩ, as most
    /// measurement software reports in m²/(rad/m)): stores π·S₁ so that the variance is kept.
    pub fn from_one_sided(wavenumber: Vec<f64>, psd_one_sided: Vec<f64>) -> Result<Self> {
        let psd = psd_one_sided.into_iter().map(|s| s * PI).collect();
        Self::new(wavenumber, psd)
    }

    /// Parses CSV text with two numeric columns, wavenumber (rad/m) and PSD (m²/(rad/m),
    /// module convention). Separators: comma, semicolon, tab or blanks. Blank lines and lines
    /// starting with `#` are skipped; a first non-numeric line is taken as a header. Extra
    /// columns are ignored. Errors name the offending line.
    pub fn from_csv(text: &str) -> Result<Self> {
        let mut w = Vec::new();
        let mut s = Vec::new();
        let mut seen_data_or_header = false;
        for (lineno, line) in text.lines().enumerate() {
            let t = line.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = t
                .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
                .filter(|f| !f.is_empty())
                .collect();
            let parsed: Option<(f64, f64)> = if fields.len() >= 2 {
                match (fields[0].parse::<f64>(), fields[1].parse::<f64>()) {
                    (Ok(a), Ok(b)) => Some((a, b)),
                    _ => None,
                }
            } else {
                None
            };
            match parsed {
                Some((a, b)) => {
                    w.push(a);
                    s.push(b);
                }
                None if !seen_data_or_header => {} // header line
                None => {
                    return Err(RideError::InvalidTable(format!(
                    "line {}: expected two numbers (wavenumber rad/m, PSD m²/(rad/m)), got `{t}`",
                    lineno + 1
                )))
                }
            }
            seen_data_or_header = true;
        }
        Self::new(w, s)
    }

    /// Wavenumbers Ω_i, rad/m.
    pub fn wavenumber(&self) -> &[f64] {
        &self.wavenumber
    }

    /// Densities S_i, m²/(rad/m) (module convention).
    pub fn psd(&self) -> &[f64] {
        &self.psd
    }

    /// Log–log interpolated density at Ω ≥ 0 (zero outside the table).
    fn eval(&self, w: f64) -> f64 {
        let n = self.wavenumber.len();
        if w < self.wavenumber[0] || w > self.wavenumber[n - 1] {
            return 0.0;
        }
        // index of the segment [i, i+1] containing w
        let i = match self
            .wavenumber
            .binary_search_by(|probe| probe.total_cmp(&w))
        {
            Ok(i) => return self.psd[i],
            Err(i) => i - 1,
        };
        let (w0, w1) = (self.wavenumber[i], self.wavenumber[i + 1]);
        let (s0, s1) = (self.psd[i], self.psd[i + 1]);
        let p = math::ln(s1 / s0) / math::ln(w1 / w0);
        s0 * math::powf(w / w0, p)
    }

    /// ∫ S dΩ over [lo, hi] ∩ table range, exact for the power-law segments.
    fn integral(&self, lo: f64, hi: f64) -> f64 {
        let mut total = 0.0;
        for i in 0..self.wavenumber.len() - 1 {
            let (w0, w1) = (self.wavenumber[i], self.wavenumber[i + 1]);
            let a = lo.max(w0);
            let b = hi.min(w1);
            if b <= a {
                continue;
            }
            let (s0, s1) = (self.psd[i], self.psd[i + 1]);
            let p = math::ln(s1 / s0) / math::ln(w1 / w0);
            let q = p + 1.0;
            total += if q.abs() < 1e-12 {
                s0 * w0 * math::ln(b / a)
            } else {
                s0 * w0 / q * (math::powf(b / w0, q) - math::powf(a / w0, q))
            };
        }
        total
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Composite Simpson on a log grid, u = ln Ω: ∫ S dΩ = ∫ S(e^u) e^u du.
    fn numeric_integral(s: &TrackSpectrum, lo: f64, hi: f64, n: usize) -> f64 {
        let (u0, u1) = (lo.ln(), hi.ln());
        let h = (u1 - u0) / n as f64;
        let f = |u: f64| s.psd_spatial(u.exp()) * u.exp();
        let mut acc = f(u0) + f(u1);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            acc += w * f(u0 + i as f64 * h);
        }
        acc * h / 3.0
    }

    #[test]
    fn ore_variance_analytic_matches_numeric() {
        for name in [
            "ore-b176-low",
            "ore-b176-high",
            "seed001-good",
            "seed004-class5",
        ] {
            let s = TrackSpectrum::by_name(name).unwrap();
            for &(lo, hi) in &[(1e-4, 1e3), (0.05, 6.0), (0.2, 0.9)] {
                let exact = s.variance(lo, hi).unwrap();
                let num = numeric_integral(&s, lo, hi, 20_000) / PI;
                assert!(
                    ((exact - num) / exact).abs() < 1e-8,
                    "{name} [{lo},{hi}]: {exact} vs {num}"
                );
            }
        }
    }

    #[test]
    fn ore_total_variance_closed_form() {
        // σ² = A Ω_c / (2 Ω_r (Ω_c + Ω_r)) under the 1/π convention.
        let s = TrackSpectrum::by_name("ore-b176-low").unwrap();
        let expected = 4.032e-7 * 0.8246 / (2.0 * 0.0206 * (0.8246 + 0.0206));
        let got = s.variance(0.0, f64::INFINITY).unwrap();
        assert!(((got - expected) / expected).abs() < 1e-12);
        // σ = 3.09 mm (documented in the module docs)
        assert!((got.sqrt() * 1e3 - 3.090).abs() < 0.005, "{}", got.sqrt());
        let high = TrackSpectrum::by_name("ore-b176-high").unwrap();
        assert!((high.rms(0.0, f64::INFINITY).unwrap() * 1e3 - 5.057).abs() < 0.005);
    }

    #[test]
    fn fra_variance_analytic_matches_numeric() {
        for class in 1..=6u8 {
            let s = TrackSpectrum::fra_class(class).unwrap();
            let exact = s.variance(0.06, 6.0).unwrap();
            let num = numeric_integral(&s, 0.06, 6.0, 20_000) / PI;
            assert!(((exact - num) / exact).abs() < 1e-8);
        }
        // FRA needs Ω_min > 0
        let s = TrackSpectrum::by_name("fra-6").unwrap();
        assert!(matches!(
            s.variance(0.0, 1.0),
            Err(RideError::InvalidBand(_))
        ));
    }

    #[test]
    fn fra_values_and_units() {
        // class 6 at Ω = 1 rad/m: 0.25·0.0339e-4·0.8245²/(1·(1+0.8245²)) m²/(rad/m)
        let s = TrackSpectrum::by_name("FRA-6").unwrap();
        let c2 = 0.8245f64 * 0.8245;
        let expected = 0.25 * 0.0339e-4 * c2 / (1.0 + c2);
        assert!((s.psd_spatial(1.0) - expected).abs() < 1e-18);
        assert!(s.psd_spatial(0.0).is_infinite());
        assert!(TrackSpectrum::fra_class(0).is_err());
        assert!(TrackSpectrum::fra_class(7).is_err());
    }

    #[test]
    fn seed004_relates_to_fra_by_constant_ratio() {
        // Documented relation: A_004 / A_v(FRA) ≈ 0.444 for classes 4–6 (within 1 %).
        for (class, a004) in [(4u8, 2.39e-5), (5, 9.35e-6), (6, 1.5e-6)] {
            let a_v = FRA_A_V_CM2[usize::from(class - 1)] * 1e-4;
            let ratio = a004 / a_v;
            assert!((ratio - 0.444).abs() < 0.005, "class {class}: {ratio}");
        }
    }

    #[test]
    fn temporal_density_and_speed_errors() {
        let s = TrackSpectrum::by_name("seed001-poor").unwrap();
        let v = 200.0 / 3.6;
        let w = 2.0 * PI * 1.5;
        let g = s.psd_temporal(w, v).unwrap();
        // 001 eq 41 written out
        let (a, c, r) = (6.124e-7, 0.8246, 0.0206);
        let eq41 = a * c * c * v.powi(3) / ((w * w + (v * c).powi(2)) * (w * w + (v * r).powi(2)));
        assert!(((g - eq41) / eq41).abs() < 1e-12);
        assert_eq!(
            s.psd_temporal(w, 0.0),
            Err(RideError::NonPositiveSpeed(0.0))
        );
        assert!(s.psd_temporal(w, -3.0).is_err());
        assert!(s.psd_temporal(w, f64::NAN).is_err());
        // one-sided Hz density integrates to the same variance as the spatial one
        let (f0, f1) = (0.05 * v / (2.0 * PI), 6.0 * v / (2.0 * PI));
        let n = 20_000;
        let h = (f1.ln() - f0.ln()) / n as f64;
        let mut acc = 0.0;
        for i in 0..=n {
            let f = (f0.ln() + i as f64 * h).exp();
            let wgt = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            acc += wgt * s.psd_temporal_one_sided_hz(f, v).unwrap() * f;
        }
        acc *= h / 3.0;
        let var = s.variance(0.05, 6.0).unwrap();
        assert!(((acc - var) / var).abs() < 1e-8);
    }

    #[test]
    fn unknown_name_is_a_clear_error() {
        let e = TrackSpectrum::by_name("ore-b176-medium").unwrap_err();
        match e {
            RideError::UnknownSpectrum { name, known } => {
                assert_eq!(name, "ore-b176-medium");
                assert!(known.contains("fra-6"));
            }
            other => panic!("{other:?}"),
        }
        assert!(TrackSpectrum::by_name("fra-7").is_err());
        assert!(TrackSpectrum::by_name("fra-").is_err());
        for n in SPECTRUM_NAMES {
            assert!(TrackSpectrum::by_name(n).is_ok(), "{n}");
        }
    }

    #[test]
    fn table_loglog_interpolation_and_exact_integral() {
        // A pure power law S = 1e-6·Ω^-2 sampled at three points is reproduced exactly.
        let csv = "# test table\nOmega_rad_per_m, S\n0.1, 1e-4\n1.0; 1e-6\n10\t1e-8\n";
        let t = PsdTable::from_csv(csv).unwrap();
        let s = TrackSpectrum::Table(t);
        for &w in &[0.1, 0.3, 1.0, 2.5, 10.0] {
            let exact = 1e-6 / (w * w);
            assert!(((s.psd_spatial(w) - exact) / exact).abs() < 1e-12);
        }
        assert_eq!(s.psd_spatial(0.05), 0.0);
        assert_eq!(s.psd_spatial(11.0), 0.0);
        // ∫_{0.2}^{5} 1e-6 Ω^-2 dΩ = 1e-6 (1/0.2 − 1/5)
        let v = s.variance(0.2, 5.0).unwrap();
        let exact = 1e-6 * (5.0 - 0.2) / PI;
        assert!(((v - exact) / exact).abs() < 1e-12);
        // a band beyond the table contributes nothing
        assert_eq!(s.variance(20.0, 30.0).unwrap(), 0.0);
        // the p = −1 branch
        let t = PsdTable::new(vec![1.0, 10.0], vec![1.0, 0.1]).unwrap();
        let v = TrackSpectrum::Table(t).variance(1.0, 10.0).unwrap();
        assert!((v - 10f64.ln() / PI).abs() < 1e-12);
    }

    #[test]
    fn bad_tables_are_rejected() {
        assert!(PsdTable::from_csv("").is_err());
        assert!(PsdTable::from_csv("1, 2\n").is_err());
        assert!(PsdTable::from_csv("1, 2\n0.5, 3\n").is_err()); // decreasing
        assert!(PsdTable::from_csv("1, 2\n2, 0\n").is_err()); // zero PSD
        assert!(PsdTable::from_csv("1, 2\n2, x\n").is_err()); // garbage after data
        assert!(PsdTable::from_csv("0, 2\n2, 1\n").is_err()); // Ω = 0
        assert!(PsdTable::new(vec![1.0, 2.0], vec![1.0]).is_err());
        let e = PsdTable::from_csv("w,s\n1,1\n2,oops\n").unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        // serde round trip keeps validation
        let t = PsdTable::new(vec![1.0, 2.0], vec![1.0, 0.5]).unwrap();
        let js = serde_json::to_string(&TrackSpectrum::Table(t.clone())).unwrap();
        let back: TrackSpectrum = serde_json::from_str(&js).unwrap();
        assert_eq!(back, TrackSpectrum::Table(t));
        let bad = r#"{"kind":"table","wavenumber":[2.0,1.0],"psd":[1.0,1.0]}"#;
        assert!(serde_json::from_str::<TrackSpectrum>(bad).is_err());
        // one-sided input keeps the variance
        let t1 = PsdTable::from_one_sided(vec![1.0, 2.0], vec![1.0, 1.0]).unwrap();
        let v = TrackSpectrum::Table(t1).variance(1.0, 2.0).unwrap();
        assert!((v - 1.0).abs() < 1e-12);
    }

    #[test]
    fn invalid_bands_and_parameters() {
        let s = TrackSpectrum::ore(4.032e-7);
        assert!(s.variance(1.0, 1.0).is_err());
        assert!(s.variance(-1.0, 1.0).is_err());
        assert!(s.variance(f64::NAN, 1.0).is_err());
        let bad = TrackSpectrum::Ore {
            a: -1.0,
            omega_c: 0.8,
            omega_r: 0.02,
        };
        assert!(matches!(
            bad.variance(0.1, 1.0),
            Err(RideError::InvalidSpectrum(_))
        ));
        // degenerate Ω_c = Ω_r still integrates correctly
        let d = TrackSpectrum::Ore {
            a: 1.0,
            omega_c: 0.5,
            omega_r: 0.5,
        };
        let exact = d.variance(0.01, 50.0).unwrap();
        let num = numeric_integral(&d, 0.01, 50.0, 20_000) / PI;
        assert!(((exact - num) / exact).abs() < 1e-8);
    }
}
