//! The EN 1990 Annex A2 / EN 1991-2 checks of a passage's figures: the deck acceleration
//! against its limits, the dynamic amplification against the static envelope, the deflection
//! and end rotation, and the passenger comfort of the carbody's peak acceleration.

use super::PassageFigures;
use crate::bridge::analytic::static_midspan_envelope;
use crate::bridge::coupled::Train;
use crate::bridge::en1990::{Comfort, DECK_ACC_LIMIT_BALLASTED, DECK_ACC_LIMIT_DIRECT_FASTENED};
use crate::bridge::{Bridge, BridgeParams};
use crate::model::{Model, TrackModel, G};
use crate::params::{ParamError, Params};

/// The EN 1990 A2 / EN 1991-2 figures of a passage of `train` over a bridge.
#[derive(Debug, Clone, PartialEq)]
pub struct EnChecks {
    /// N_EN — the modes up to f_max that EN 1991-2 6.4.6.5(3) counts in the deck acceleration.
    pub n_en: usize,
    /// n_modes — every mode of the bridge model.
    pub n_modes: usize,
    /// f_max = max(30 Hz, 1.5 f₁, f₃), Hz.
    pub f_max: f64,
    /// f_N — the highest mode's frequency, Hz.
    pub f_n: f64,
    /// δ_stat — the static envelope of the midspan deflection under the train's static wheel
    /// loads, m.
    pub delta_stat: f64,
    /// b_v — peak carbody vertical acceleration (the worst of the three points), m/s².
    pub b_v: f64,
    /// The coach b_v is from (1-based), and the number of coaches.
    pub b_v_coach: (usize, usize),
    /// L — span, m.
    pub span: f64,
}

impl EnChecks {
    /// The checks of the figures `f` of `train` (coaches of `vehicle`) over the span `bridge`.
    ///
    /// Errors: invalid vehicle or bridge parameters.
    pub fn new(
        vehicle: &Params,
        bridge: &BridgeParams,
        train: &Train,
        f: &PassageFigures,
    ) -> Result<EnChecks, ParamError> {
        let b = Bridge::new(bridge)?;
        let model = Model::build(vehicle, TrackModel::External)?;
        let q0 = model.static_wheel_loads(G);
        let pos = vehicle.wheelset_positions();
        let loads: Vec<(f64, f64)> = (0..train.coaches)
            .flat_map(|c| {
                (0..4).map(move |j| (q0[j], c as f64 * train.coach_length + pos[0] - pos[j]))
            })
            .collect();
        Ok(EnChecks {
            n_en: b.en1991_modes(),
            n_modes: b.n_modes(),
            f_max: bridge.en1991_max_frequency_hz(),
            f_n: b.frequencies_hz()[b.n_modes() - 1],
            delta_stat: static_midspan_envelope(&loads, bridge.l, bridge.ei),
            b_v: f.peak_carbody(),
            b_v_coach: (
                (0..3)
                    .max_by(|&i, &k| f.carbody[i].0.total_cmp(&f.carbody[k].0))
                    .map_or(1, |i| f.coach.carbody[i].0),
                train.coaches,
            ),
            span: bridge.l,
        })
    }

    /// φ = δ_dyn/δ_stat — the dynamic amplification of the midspan deflection `z_down` (m).
    pub fn dynamic_amplification(&self, z_down: f64) -> f64 {
        z_down / self.delta_stat
    }

    /// The passenger-comfort level of b_v (EN 1990 A2.4.4.3.2).
    pub fn comfort(&self) -> Comfort {
        Comfort::of(self.b_v)
    }

    /// The summary's label of a figure: for the deck accelerations the mode range counted,
    /// else `f.label`.
    pub fn label(&self, f: &super::NamedFigure) -> String {
        match f.key {
            "peak_deck_acceleration_en" => format!(
                "peak deck acc. EN 1991-2, modes 1–{} ≤ {:.0} Hz [m/s²]",
                self.n_en, self.f_max
            ),
            "peak_deck_acceleration" => format!(
                "peak deck acc. all {} modes ≤ {:.0} Hz [m/s²]",
                self.n_modes, self.f_n
            ),
            _ => f.label.to_string(),
        }
    }
}

/// Whether a peak EN deck acceleration `acc` (m/s²) is within the limit for a ballasted
/// track (3.5 m/s²) and for direct fastening (5 m/s²), EN 1990 A2.4.4.2.1.
pub fn deck_acceleration_within(acc: f64) -> (bool, bool) {
    (
        acc <= DECK_ACC_LIMIT_BALLASTED,
        acc <= DECK_ACC_LIMIT_DIRECT_FASTENED,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::passage::WorstCoach;

    #[test]
    fn limits_and_static_envelope() {
        assert_eq!(deck_acceleration_within(3.5), (true, true));
        assert_eq!(deck_acceleration_within(3.51), (false, true));
        assert_eq!(deck_acceleration_within(5.01), (false, false));
        let p = crate::params::preset("seed001").unwrap();
        let b = BridgeParams::default();
        let f = PassageFigures {
            z_down: 0.0,
            theta: 0.0,
            deck_acc: 0.0,
            deck_acc_en: 0.0,
            carbody: [(0.2, 0.1), (1.1, 0.3), (0.9, 0.2)],
            min_load: 0.0,
            max_load: 0.0,
            contact_lost: false,
            coach: WorstCoach {
                carbody: [(1, 1), (2, 2), (3, 3)],
                min_load: 1,
                max_load: 1,
            },
        };
        let train = Train {
            coaches: 3,
            coach_length: 26.4,
        };
        let en = EnChecks::new(&p, &b, &train, &f).unwrap();
        // b_v is the worst point's peak, above bogie 1, from coach 2: "good" (1.0 … 1.3).
        assert_eq!(en.b_v, 1.1);
        assert_eq!(en.b_v_coach, (2, 3));
        assert_eq!(en.comfort(), Comfort::Good);
        // One load P at midspan deflects a simply supported span by PL³/(48EI); the envelope
        // of the 12 static loads is at least the largest one's and at most their sum's.
        let model = Model::build(&p, TrackModel::External).unwrap();
        let q = model.static_wheel_loads(G);
        let one = q[0] * b.l.powi(3) / (48.0 * b.ei);
        let total: f64 = 3.0 * q.iter().sum::<f64>() * b.l.powi(3) / (48.0 * b.ei);
        assert!(
            en.delta_stat > one && en.delta_stat < total,
            "{}",
            en.delta_stat
        );
        assert!((en.dynamic_amplification(2.0 * en.delta_stat) - 2.0).abs() < 1e-15);
        // f₃ = 9 f₁ for a uniform simply supported span: f_max = max(30 Hz, 9 f₁).
        let f1 = b.omega(1) / (2.0 * std::f64::consts::PI);
        assert!(
            (en.f_max - 30f64.max(9.0 * f1)).abs() < 1e-9,
            "{}",
            en.f_max
        );
        assert!(en.n_en <= en.n_modes);
        assert_eq!(en.span, b.l);
    }
}
