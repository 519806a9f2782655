//! The summary figures of a passage and its errors against a reference.

use super::{min_of, peak_abs, rel_diff, rel_error, rms, PassageError};
use crate::bridge::coupled::TrainPassage;

/// The carbody and wheel signals of one coach, sampled on the passage's time grid.
#[derive(Debug, Clone, Copy)]
pub struct CoachSignals<'a> {
    /// Carbody vertical acceleration at the centre, above bogie 1 and above bogie 2, m/s²
    /// (the vehicle FMU's `acc_centre`, `acc_bogie1`, `acc_bogie2`).
    pub carbody: [&'a [f64]; 3],
    /// Total wheel load of wheelsets 1 … 4, N, positive in compression (`wheel_load[j]`).
    pub wheel_load: [&'a [f64]; 4],
    /// Contact-loss flags of wheelsets 1 … 4, non-zero where the wheel load is below 0
    /// (`contact_lost[j]`).
    pub contact_lost: [&'a [f64]; 4],
}

/// The sampled signals of a passage (of the co-simulation, or of anything else), every one
/// on the grid `time`.
#[derive(Debug, Clone)]
pub struct PassageSignals<'a> {
    /// t — sample times, s.
    pub time: &'a [f64],
    /// z(L/2) — bridge midspan displacement, m, upward (`z_midspan`).
    pub z_midspan: &'a [f64],
    /// Midspan acceleration of every mode, m/s² (`acc_midspan`).
    pub acc_midspan: &'a [f64],
    /// Midspan acceleration of the EN 1991-2 modes (up to max(30 Hz, 1.5 f₁, f₃)), m/s²
    /// (`acc_midspan_en`).
    pub acc_midspan_en: &'a [f64],
    /// End rotations ∂z/∂x at x = 0 and x = L, rad (`theta_left`, `theta_right`).
    pub theta: [&'a [f64]; 2],
    /// Rail displacement under load l = 4(c − 1) + j (coach c, wheelset j), m, upward, 0 off
    /// the span (`rail_z[l]`).
    pub rail_z: Vec<&'a [f64]>,
    /// The coaches from the front.
    pub coaches: Vec<CoachSignals<'a>>,
}

impl PassageSignals<'_> {
    /// The number of samples at times t ≤ `t_end` (s), up to a relative 10⁻¹² (the longer
    /// run of a step-doubling pair is cut to the shorter one's end).
    pub fn samples_up_to(&self, t_end: f64) -> usize {
        self.time
            .iter()
            .take_while(|&&t| t <= t_end * (1.0 + 1e-12) + 1e-12)
            .count()
    }
}

/// The coach (1-based, 1 = leading) each worst-coach figure of [`PassageFigures`] is from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WorstCoach {
    /// (peak, rms) of the centre, bogie-1 and bogie-2 carbody accelerations.
    pub carbody: [(usize, usize); 3],
    /// The smallest wheel load.
    pub min_load: usize,
    /// The largest wheel load.
    pub max_load: usize,
}

/// The figures of a passage: bridge deflection, rotation and acceleration, and the worst
/// coach's carbody accelerations and wheel loads.
#[derive(Debug, Clone, PartialEq)]
pub struct PassageFigures {
    /// δ_dyn — peak downward midspan deflection, m (−min z(L/2)).
    pub z_down: f64,
    /// Largest end rotation |θ| at either support, rad.
    pub theta: f64,
    /// Peak |acceleration| at midspan, every mode, m/s².
    pub deck_acc: f64,
    /// Peak |acceleration| at midspan, the EN 1991-2 modes, m/s² (the one EN 1990 A2 limits).
    pub deck_acc_en: f64,
    /// (peak |a|, rms a) at the carbody centre, above bogie 1, above bogie 2, m/s², each the
    /// largest of every coach.
    pub carbody: [(f64, f64); 3],
    /// Smallest wheel load of every wheelset of every coach, N.
    pub min_load: f64,
    /// Largest wheel load, N.
    pub max_load: f64,
    /// Whether any wheel lost contact (a wheel load below 0).
    pub contact_lost: bool,
    /// Which coach each worst-coach figure is from.
    pub coach: WorstCoach,
}

/// One figure of a passage with its JSON key, printed label, SI unit, and how the summary
/// shows it (`value · scale` with `decimals` decimals).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFigure {
    /// Key in JSON (`peak_midspan_deflection`, …).
    pub key: &'static str,
    /// Label of the summary table (empty for the deck accelerations, whose labels name the
    /// modes counted: [`super::EnChecks::label`]).
    pub label: &'static str,
    /// SI unit of `value` (`m`, `rad`, `m/s2`, `N`).
    pub unit: &'static str,
    /// The value, SI.
    pub value: f64,
    /// Display scale (1e3 for mm, mrad; 1e-3 for kN).
    pub scale: f64,
    /// Display decimals.
    pub decimals: usize,
}

impl NamedFigure {
    /// `v` as the summary shows this figure.
    pub fn show(&self, v: f64) -> String {
        format!("{:.*}", self.decimals, v * self.scale)
    }
}

/// Folds coach `c`'s value into the worst (largest) so far, remembering the coach.
fn worst(acc: &mut (f64, usize), v: f64, c: usize) {
    if v > acc.0 || acc.1 == 0 {
        *acc = (v, c);
    }
}

impl PassageFigures {
    /// The figures of `s` over its samples up to `t_end` (s; [`PassageSignals::samples_up_to`]);
    /// carbody and wheel-load figures are the worst coach's (the first such coach on a tie).
    pub fn of_signals(s: &PassageSignals, t_end: f64) -> PassageFigures {
        let n = s.samples_up_to(t_end);
        let mut carbody = [((0.0, 0), (0.0, 0)); 3];
        let (mut min_load, mut max_load, mut lost) =
            ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0), false);
        for (i, coach) in s.coaches.iter().enumerate() {
            let c = i + 1;
            for (w, y) in carbody.iter_mut().zip(coach.carbody) {
                worst(&mut w.0, peak_abs(&y[..n]), c);
                worst(&mut w.1, rms(&y[..n]), c);
            }
            for j in 0..4 {
                let w = &coach.wheel_load[j][..n];
                let lo = min_of(w.iter().copied());
                if lo < min_load.0 {
                    min_load = (lo, c);
                }
                let hi = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if hi > max_load.0 {
                    max_load = (hi, c);
                }
                lost |= coach.contact_lost[j][..n].iter().any(|&b| b != 0.0);
            }
        }
        PassageFigures {
            z_down: -min_of(s.z_midspan[..n].iter().copied()),
            theta: peak_abs(&s.theta[0][..n]).max(peak_abs(&s.theta[1][..n])),
            deck_acc: peak_abs(&s.acc_midspan[..n]),
            deck_acc_en: peak_abs(&s.acc_midspan_en[..n]),
            carbody: carbody.map(|(p, r)| (p.0, r.0)),
            min_load: min_load.0,
            max_load: max_load.0,
            contact_lost: lost,
            coach: WorstCoach {
                carbody: carbody.map(|(p, r)| (p.1, r.1)),
                min_load: min_load.1,
                max_load: max_load.1,
            },
        }
    }

    /// The figures of a train passage (the monolithic model) over its first `n` samples:
    /// carbody and wheel-load figures are the worst of every coach; contact is lost where a
    /// wheel load is below 0.
    pub fn of_train(t: &TrainPassage, n: usize) -> PassageFigures {
        let n = n.min(t.time.len());
        let nc = t.carbody.first().map_or(0, |c| c.len());
        let mut carbody = [((0.0, 0), (0.0, 0)); 3];
        for (point, w) in carbody.iter_mut().enumerate() {
            for coach in 0..nc {
                let y: Vec<f64> = t.carbody[..n].iter().map(|a| a[coach][point]).collect();
                worst(&mut w.0, peak_abs(&y), coach + 1);
                worst(&mut w.1, rms(&y), coach + 1);
            }
        }
        let (mut min_load, mut max_load) = ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0));
        for row in &t.wheel_load[..n] {
            for (l, &f) in row.iter().enumerate() {
                if f < min_load.0 {
                    min_load = (f, l / 4 + 1);
                }
                if f > max_load.0 {
                    max_load = (f, l / 4 + 1);
                }
            }
        }
        PassageFigures {
            z_down: -min_of(t.z_midspan[..n].iter().copied()),
            theta: t.theta[..n]
                .iter()
                .fold(0.0f64, |m, x| m.max(x[0].abs()).max(x[1].abs())),
            deck_acc: peak_abs(&t.acc_midspan[..n]),
            deck_acc_en: peak_abs(&t.acc_midspan_en[..n]),
            carbody: carbody.map(|(p, r)| (p.0, r.0)),
            min_load: min_load.0,
            max_load: max_load.0,
            contact_lost: min_load.0 < 0.0,
            coach: WorstCoach {
                carbody: carbody.map(|(p, r)| (p.1, r.1)),
                min_load: min_load.1,
                max_load: max_load.1,
            },
        }
    }

    /// b_v — the peak carbody vertical acceleration, the largest of the three points, m/s².
    pub fn peak_carbody(&self) -> f64 {
        self.carbody.iter().fold(0.0f64, |m, c| m.max(c.0))
    }

    /// Every figure, in the summary's order.
    pub fn named(&self) -> Vec<NamedFigure> {
        let row = |key, label, unit, value, scale, decimals| NamedFigure {
            key,
            label,
            unit,
            value,
            scale,
            decimals,
        };
        let mut v = vec![
            row(
                "peak_midspan_deflection",
                "peak midspan deflection [mm]",
                "m",
                self.z_down,
                1e3,
                4,
            ),
            row(
                "max_end_rotation",
                "max end rotation |θ| [mrad]",
                "rad",
                self.theta,
                1e3,
                4,
            ),
            row(
                "peak_deck_acceleration_en",
                "",
                "m/s2",
                self.deck_acc_en,
                1.0,
                4,
            ),
            row("peak_deck_acceleration", "", "m/s2", self.deck_acc, 1.0, 4),
        ];
        for (i, point) in ["acc_centre", "acc_bogie1", "acc_bogie2"]
            .iter()
            .enumerate()
        {
            let (key_p, key_r, lp, lr) = match *point {
                "acc_centre" => (
                    "acc_centre_peak",
                    "acc_centre_rms",
                    "acc_centre peak [m/s²]",
                    "acc_centre rms [m/s²]",
                ),
                "acc_bogie1" => (
                    "acc_bogie1_peak",
                    "acc_bogie1_rms",
                    "acc_bogie1 peak [m/s²]",
                    "acc_bogie1 rms [m/s²]",
                ),
                _ => (
                    "acc_bogie2_peak",
                    "acc_bogie2_rms",
                    "acc_bogie2 peak [m/s²]",
                    "acc_bogie2 rms [m/s²]",
                ),
            };
            v.push(row(key_p, lp, "m/s2", self.carbody[i].0, 1.0, 4));
            v.push(row(key_r, lr, "m/s2", self.carbody[i].1, 1.0, 4));
        }
        v.push(row(
            "min_wheel_load",
            "min wheel load [kN]",
            "N",
            self.min_load,
            1e-3,
            2,
        ));
        v.push(row(
            "max_wheel_load",
            "max wheel load [kN]",
            "N",
            self.max_load,
            1e-3,
            2,
        ));
        v
    }

    /// The figure with the largest relative difference |F − F_ref|/|F_ref| from `reference`,
    /// and that difference.
    pub fn worst_against(&self, reference: &PassageFigures) -> Option<(&'static str, f64)> {
        self.named()
            .iter()
            .zip(reference.named())
            .map(|(a, b)| (a.key, rel_diff(a.value, b.value)))
            .max_by(|x, y| x.1.total_cmp(&y.1))
    }
}

/// The errors of a passage's time series against a reference on the same grid: max error /
/// reference peak of each series ([`super::rel_error`]), and the relative errors of two
/// summary figures.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceErrors {
    /// Midspan deflection.
    pub z_midspan: f64,
    /// Carbody acceleration at the centre, the worst coach.
    pub acc_centre: f64,
    /// Midspan acceleration, every mode.
    pub acc_midspan: f64,
    /// Midspan acceleration, the EN 1991-2 modes.
    pub acc_midspan_en: f64,
    /// The largest of the 4·N_c wheel loads' errors.
    pub wheel_load: f64,
    /// Peak |deck acceleration| (every mode), relative.
    pub peak_deck_acceleration: f64,
    /// Smallest wheel load, relative.
    pub min_wheel_load: f64,
}

impl ReferenceErrors {
    /// The errors of `s` against `reference` over their common samples.
    ///
    /// Errors: [`PassageError::TimeMismatch`] where a sample time differs by more than
    /// 10⁻⁹·(1 + t).
    pub fn between(s: &PassageSignals, reference: &TrainPassage) -> Result<Self, PassageError> {
        let p = reference;
        let n = p.time.len().min(s.time.len());
        if let Some(k) = (0..n).find(|&k| (p.time[k] - s.time[k]).abs() > 1e-9 * (1.0 + s.time[k]))
        {
            return Err(PassageError::TimeMismatch {
                index: k,
                reference: p.time[k],
                passage: s.time[k],
            });
        }
        let deck = s.acc_midspan;
        let mut load_err = 0.0f64;
        let mut min_load = f64::INFINITY;
        let mut acc_err = 0.0f64;
        for (c, coach) in s.coaches.iter().enumerate() {
            let r: Vec<f64> = p.carbody.iter().map(|a| a[c][0]).collect();
            acc_err = acc_err.max(rel_error(coach.carbody[0], &r));
            for j in 0..4 {
                let w = coach.wheel_load[j];
                let r: Vec<f64> = p.wheel_load.iter().map(|l| l[4 * c + j]).collect();
                load_err = load_err.max(rel_error(w, &r));
                min_load = min_load.min(min_of(w.iter().copied()));
            }
        }
        let ref_min_load = min_of(p.wheel_load[..n].iter().flat_map(|l| l.iter().copied()));
        Ok(ReferenceErrors {
            z_midspan: rel_error(s.z_midspan, &p.z_midspan),
            acc_centre: acc_err,
            acc_midspan: rel_error(deck, &p.acc_midspan),
            acc_midspan_en: rel_error(s.acc_midspan_en, &p.acc_midspan_en),
            wheel_load: load_err,
            peak_deck_acceleration: rel_diff(peak_abs(&deck[..n]), peak_abs(&p.acc_midspan[..n])),
            min_wheel_load: rel_diff(min_load, ref_min_load),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A one-coach passage of analytic signals over t = k/1000 s, k = 0 … 2000.
    struct Analytic {
        time: Vec<f64>,
        z: Vec<f64>,
        acc: Vec<f64>,
        acc_en: Vec<f64>,
        th: [Vec<f64>; 2],
        car: [Vec<f64>; 3],
        load: [Vec<f64>; 4],
        lost: Vec<f64>,
    }

    impl Analytic {
        fn new() -> Self {
            let time: Vec<f64> = (0..=2000).map(|k| k as f64 / 1000.0).collect();
            let sine = |a: f64, f: f64| time.iter().map(|t| a * (2.0 * PI * f * t).sin()).collect();
            Analytic {
                z: time
                    .iter()
                    .map(|t| -1e-3 * (PI * t).sin().powi(2))
                    .collect(),
                acc: sine(2.0, 5.0),
                acc_en: sine(1.5, 5.0),
                th: [sine(-2e-4, 1.0), sine(3e-4, 1.0)],
                car: [sine(0.3, 2.0), sine(0.5, 2.0), sine(0.4, 2.0)],
                load: [0, 1, 2, 3].map(|j| {
                    time.iter()
                        .map(|t| 80e3 + (10e3 + 1e3 * j as f64) * (2.0 * PI * 5.0 * t).sin())
                        .collect()
                }),
                lost: vec![0.0; time.len()],
                time,
            }
        }

        fn signals(&self) -> PassageSignals<'_> {
            PassageSignals {
                time: &self.time,
                z_midspan: &self.z,
                acc_midspan: &self.acc,
                acc_midspan_en: &self.acc_en,
                theta: [&self.th[0], &self.th[1]],
                rail_z: vec![&self.lost; 4],
                coaches: vec![CoachSignals {
                    carbody: [&self.car[0], &self.car[1], &self.car[2]],
                    wheel_load: [&self.load[0], &self.load[1], &self.load[2], &self.load[3]],
                    contact_lost: [&self.lost, &self.lost, &self.lost, &self.lost],
                }],
            }
        }
    }

    #[test]
    fn figures_of_sines_are_their_amplitudes_and_rms() {
        let a = Analytic::new();
        let f = PassageFigures::of_signals(&a.signals(), 2.0);
        assert!((f.z_down - 1e-3).abs() < 1e-15);
        assert!((f.theta - 3e-4).abs() < 1e-12);
        assert!((f.deck_acc - 2.0).abs() < 1e-9);
        assert!((f.deck_acc_en - 1.5).abs() < 1e-9);
        // Peak 0.5 above bogie 1; rms A/√2 over the 2 s (4 whole periods; one extra sample
        // at sin = 0 changes the mean square by a factor 2000/2001).
        assert!((f.carbody[1].0 - 0.5).abs() < 1e-9);
        let rms = 0.3 / 2f64.sqrt() * (2000.0f64 / 2001.0).sqrt();
        assert!((f.carbody[0].1 - rms).abs() < 1e-12, "{}", f.carbody[0].1);
        assert!((f.peak_carbody() - 0.5).abs() < 1e-9);
        // Wheelset 4 swings the most: 80 ± 13 kN.
        assert!((f.min_load - 67e3).abs() < 1e-6 && (f.max_load - 93e3).abs() < 1e-6);
        assert!(!f.contact_lost);
        assert_eq!(f.coach.min_load, 1);
        // Cut at 0.25 s: the deflection sin²(πt) is 1/2 there.
        let g = PassageFigures::of_signals(&a.signals(), 0.25);
        assert!((g.z_down - 0.5e-3).abs() < 1e-15);
        let named = f.named();
        assert_eq!(named.len(), 12);
        assert_eq!(named[10].key, "min_wheel_load");
        assert_eq!(named[10].show(f.min_load), "67.00");
        assert_eq!(named[0].show(f.z_down), "1.0000");
    }

    #[test]
    fn errors_against_a_reference_scaled_by_one_percent() {
        let a = Analytic::new();
        let s = a.signals();
        let reference = TrainPassage {
            time: a.time.clone(),
            z_midspan: a.z.iter().map(|v| v / 1.01).collect(),
            acc_midspan: a.acc.clone(),
            acc_midspan_en: a.acc_en.clone(),
            theta: (0..a.time.len())
                .map(|k| [a.th[0][k], a.th[1][k]])
                .collect(),
            carbody: (0..a.time.len())
                .map(|k| vec![[a.car[0][k], a.car[1][k], a.car[2][k]]])
                .collect(),
            rail_z: vec![vec![0.0; 4]; a.time.len()],
            wheel_load: (0..a.time.len())
                .map(|k| (0..4).map(|j| a.load[j][k] - 100.0).collect())
                .collect(),
        };
        let e = ReferenceErrors::between(&s, &reference).unwrap();
        assert!((e.z_midspan - 0.01).abs() < 1e-12, "{}", e.z_midspan);
        assert_eq!(e.acc_centre, 0.0);
        assert_eq!(e.acc_midspan, 0.0);
        // 100 N against the smallest peak, wheelset 1's 90 kN − 100 N.
        assert!(
            (e.wheel_load - 100.0 / 89.9e3).abs() < 1e-12,
            "{}",
            e.wheel_load
        );
        assert!((e.min_wheel_load - 100.0 / 66.9e3).abs() < 1e-12);
        let worst = PassageFigures::of_signals(&s, 2.0)
            .worst_against(&PassageFigures::of_train(&reference, usize::MAX))
            .unwrap();
        assert_eq!(worst.0, "peak_midspan_deflection");
        assert!((worst.1 - 0.01).abs() < 1e-12);
        // A shifted grid is refused.
        let mut shifted = reference.clone();
        shifted.time[3] += 1e-6;
        assert!(matches!(
            ReferenceErrors::between(&s, &shifted),
            Err(PassageError::TimeMismatch { index: 3, .. })
        ));
    }
}
