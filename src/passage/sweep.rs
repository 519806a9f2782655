//! Speed sweeps: one passage per speed, its figures and error estimate, and the speeds at
//! which the span resonates with or cancels the loads' repetition.

use super::{EnChecks, PassageFigures};
use crate::bridge::en1990::{cancellation_speeds, resonance_speeds};

/// The sweep halves a speed's step until the step-doubling estimate of every figure is below
/// this (relative; the estimate has been 0.6–0.7 of the true error at 200 km/h, so that the
/// figures stay within 1 %).
pub const SWEEP_TARGET: f64 = 5e-3;

/// Most speeds a sweep takes.
pub const MAX_SPEEDS: usize = 10_000;

/// The speeds FROM, FROM + STEP, … ≤ TO (km/h, TO included up to a relative 10⁻⁹ of a step);
/// `None` unless 0 < FROM ≤ TO, STEP > 0, all finite.
pub fn speed_list(from: f64, to: f64, step: f64) -> Option<Vec<f64>> {
    if !(from.is_finite() && to.is_finite() && step.is_finite())
        || from <= 0.0
        || to < from
        || step <= 0.0
    {
        return None;
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    Some((0..n).map(|i| from + i as f64 * step).collect())
}

/// The number of speeds [`speed_list`] gives (to check it against [`MAX_SPEEDS`] first).
pub fn speed_count(from: f64, to: f64, step: f64) -> usize {
    ((to - from) / step + 1e-9).floor() as usize + 1
}

/// One speed of a sweep.
#[derive(Debug, Clone)]
pub struct SweepRow {
    /// V — speed, km/h.
    pub speed_kmh: f64,
    /// The communication (or output) step used, s.
    pub step: f64,
    /// The passage's figures.
    pub fig: PassageFigures,
    /// The figure with the largest step-doubling estimate, and that estimate (relative; ("",
    /// 0) where none was made).
    pub estimate: (&'static str, f64),
    /// The figure with the largest error against the monolithic reference, and that error.
    pub reference: Option<(&'static str, f64)>,
}

/// The columns of a sweep's table ([`SweepRow::values`]), with units in their names.
pub const SWEEP_COLUMNS: [&str; 13] = [
    "speed_kmh",
    "peak_midspan_deflection_m",
    "dynamic_amplification",
    "max_end_rotation_rad",
    "peak_deck_acceleration_en",
    "peak_deck_acceleration",
    "peak_carbody_acceleration",
    "acc_centre_rms",
    "min_wheel_load_n",
    "max_wheel_load_n",
    "estimated_rel_error",
    "reference_rel_error",
    "step_s",
];

impl SweepRow {
    /// The row's values in the order of [`SWEEP_COLUMNS`] (SI units, the reference error NaN
    /// without a reference); φ relative to the static envelope of `en`.
    pub fn values(&self, en: &EnChecks) -> Vec<f64> {
        vec![
            self.speed_kmh,
            self.fig.z_down,
            en.dynamic_amplification(self.fig.z_down),
            self.fig.theta,
            self.fig.deck_acc_en,
            self.fig.deck_acc,
            self.fig.peak_carbody(),
            self.fig.carbody[0].1,
            self.fig.min_load,
            self.fig.max_load,
            self.estimate.1,
            self.reference.map_or(f64::NAN, |x| x.1),
            self.step,
        ]
    }
}

/// The resonance speeds f₁·d/i and the cancellation speeds 2f₁L/(2i + 1) (i ≤ 20, m/s) within
/// [`lo`, `hi`] (m/s), for a mode of `f1` (Hz), loads repeating every `d` (m) and a span `l`
/// (m).
pub fn marker_speeds(f1: f64, d: f64, l: f64, lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let in_range =
        |v: Vec<f64>| -> Vec<f64> { v.into_iter().filter(|&x| x >= lo && x <= hi).collect() };
    (
        in_range(resonance_speeds(f1, d, 20)),
        in_range(cancellation_speeds(f1, l, 20)),
    )
}

/// The row whose step-doubling estimate is largest: (speed km/h, (figure, estimate)).
pub fn worst_estimate(rows: &[SweepRow]) -> Option<(f64, (&'static str, f64))> {
    rows.iter()
        .max_by(|x, y| x.estimate.1.total_cmp(&y.estimate.1))
        .map(|r| (r.speed_kmh, r.estimate))
}

/// The row with the largest EN deck acceleration: (speed km/h, acceleration m/s²).
pub fn peak_deck_acceleration(rows: &[SweepRow]) -> Option<(f64, f64)> {
    rows.iter()
        .max_by(|x, y| x.fig.deck_acc_en.total_cmp(&y.fig.deck_acc_en))
        .map(|r| (r.speed_kmh, r.fig.deck_acc_en))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_lists_include_their_end() {
        assert_eq!(speed_list(100.0, 350.0, 50.0).unwrap().len(), 6);
        let v = speed_list(100.0, 100.3, 0.1).unwrap();
        assert_eq!(v.len(), 4, "{v:?}");
        assert_eq!(speed_count(100.0, 100.3, 0.1), 4);
        assert!(speed_list(0.0, 1.0, 1.0).is_none());
        assert!(speed_list(2.0, 1.0, 1.0).is_none());
        assert!(speed_list(1.0, 2.0, 0.0).is_none());
    }

    #[test]
    fn markers_in_range() {
        // f₁ = 4 Hz, d = 25 m: 100, 50, 33.3, 25 m/s …; L = 20 m: 53.3, 32, 22.9 m/s …
        let (r, c) = marker_speeds(4.0, 25.0, 20.0, 30.0, 60.0);
        assert_eq!(r.len(), 2);
        assert!((r[0] - 50.0).abs() < 1e-12 && (r[1] - 100.0 / 3.0).abs() < 1e-12);
        assert_eq!(c.len(), 2);
        assert!((c[0] - 160.0 / 3.0).abs() < 1e-12 && (c[1] - 32.0).abs() < 1e-12);
    }
}
