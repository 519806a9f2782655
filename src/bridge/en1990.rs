//! The design figures of EN 1990 Annex A2 and EN 1991-2 that a bridge check reads off a
//! passage: the deck-acceleration limits (EN 1990 A2.4.4.2.1), the passenger-comfort levels
//! of the carbody's vertical acceleration (EN 1990 A2.4.4.3), and the speeds at which a train
//! of equal coaches resonates with, or cancels, the span's first mode.
//!
//! The deck acceleration these limits apply to counts the modes up to
//! max(30 Hz, 1.5 f₁, f₃) only (EN 1991-2 6.4.6.5(3)): [`super::Bridge::en1991_modes`],
//! [`super::Bridge::acceleration_up_to`], the bridge FMU's `acc_midspan_en`.

use std::fmt;

/// a_max for a ballasted track, m/s² (EN 1990 A2.4.4.2.1(4): γ_bt = 3.5 m/s²).
pub const DECK_ACC_LIMIT_BALLASTED: f64 = 3.5;

/// a_max for a direct-fastened track, m/s² (EN 1990 A2.4.4.2.1(4): γ_df = 5 m/s²).
pub const DECK_ACC_LIMIT_DIRECT_FASTENED: f64 = 5.0;

/// The upper bounds b_v of the comfort levels of EN 1990 A2.4.4.3.1 (Table A2.9): vertical
/// acceleration inside the coach, m/s² — very good, good, acceptable.
pub const COMFORT_LEVELS: [(Comfort, f64); 3] = [
    (Comfort::VeryGood, 1.0),
    (Comfort::Good, 1.3),
    (Comfort::Acceptable, 2.0),
];

/// The level of comfort of EN 1990 A2.4.4.3.1 a peak vertical carbody acceleration b_v falls in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comfort {
    /// b_v ≤ 1.0 m/s².
    VeryGood,
    /// 1.0 < b_v ≤ 1.3 m/s².
    Good,
    /// 1.3 < b_v ≤ 2.0 m/s².
    Acceptable,
    /// b_v > 2.0 m/s²: none of the levels.
    Beyond,
}

impl Comfort {
    /// The level of a peak vertical acceleration `b_v` (m/s², its magnitude is used).
    pub fn of(b_v: f64) -> Comfort {
        COMFORT_LEVELS
            .iter()
            .find(|(_, bound)| b_v.abs() <= *bound)
            .map_or(Comfort::Beyond, |(c, _)| *c)
    }
}

impl fmt::Display for Comfort {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Comfort::VeryGood => "very good (b_v <= 1.0 m/s²)",
            Comfort::Good => "good (b_v <= 1.3 m/s²)",
            Comfort::Acceptable => "acceptable (b_v <= 2.0 m/s²)",
            Comfort::Beyond => "beyond 'acceptable' (b_v > 2.0 m/s²)",
        })
    }
}

/// V_i = f₁·d/i, m/s, i = 1 … `i_max`: the speeds at which loads repeating every d metres
/// (a train of coaches of length d) excite a mode of frequency `f1` (Hz) once every i of its
/// periods, so that the free vibrations left by successive axle groups add up (resonance).
pub fn resonance_speeds(f1: f64, d: f64, i_max: usize) -> Vec<f64> {
    (1..=i_max).map(|i| f1 * d / i as f64).collect()
}

/// V_i = 2·f₁·L/(2i + 1), m/s, i = 1 … `i_max`: the speeds at which one constant load
/// crossing a span of length `l` (m) leaves its first mode (frequency `f1`, Hz) at rest
/// when it exits (undamped), so that no free vibration builds up whatever the train behind
/// it (cancellation). From the free vibration after the exit of a moving load, whose
/// amplitude is proportional to |cos(π/(2S))| with S = V/(2f₁L).
pub fn cancellation_speeds(f1: f64, l: f64, i_max: usize) -> Vec<f64> {
    (1..=i_max)
        .map(|i| 2.0 * f1 * l / (2 * i + 1) as f64)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comfort_levels_are_the_table_bounds() {
        assert_eq!(Comfort::of(0.0), Comfort::VeryGood);
        assert_eq!(Comfort::of(1.0), Comfort::VeryGood);
        assert_eq!(Comfort::of(1.0001), Comfort::Good);
        assert_eq!(Comfort::of(-1.3), Comfort::Good);
        assert_eq!(Comfort::of(1.31), Comfort::Acceptable);
        assert_eq!(Comfort::of(2.0), Comfort::Acceptable);
        assert_eq!(Comfort::of(2.01), Comfort::Beyond);
    }

    #[test]
    fn resonance_and_cancellation_speeds() {
        // f₁ = 3.554 Hz, d = 26.4 m: V₁ = 93.8 m/s = 338 km/h, V₂ = 169 km/h.
        let v = resonance_speeds(3.554, 26.4, 3);
        assert!((v[0] - 93.8256).abs() < 1e-9 && (v[1] - v[0] / 2.0).abs() < 1e-12);
        let c = cancellation_speeds(3.554, 25.0, 2);
        assert!((c[0] - 2.0 * 3.554 * 25.0 / 3.0).abs() < 1e-12);
        assert!((c[1] - 2.0 * 3.554 * 25.0 / 5.0).abs() < 1e-12);
    }
}
