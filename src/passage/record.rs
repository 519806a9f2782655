//! A passage's signals as owned columns and as the named columns of a CSV file.

use super::{CoachSignals, PassageError, PassageSignals};
use crate::bridge::coupled::TrainPassage;
use crate::bridge::system::{vehicle_name, BRIDGE};

/// The signals of a passage as owned columns (e.g. of the monolithic model), to lend as
/// [`PassageSignals`].
#[derive(Debug, Clone, PartialEq)]
pub struct SampledPassage {
    /// t, s.
    pub time: Vec<f64>,
    /// z(L/2), m.
    pub z_midspan: Vec<f64>,
    /// Midspan acceleration, every mode, m/s².
    pub acc_midspan: Vec<f64>,
    /// Midspan acceleration, EN 1991-2 modes, m/s².
    pub acc_midspan_en: Vec<f64>,
    /// End rotations at x = 0 and L, rad.
    pub theta: [Vec<f64>; 2],
    /// Rail displacement under each load, m.
    pub rail_z: Vec<Vec<f64>>,
    /// Per coach: carbody accelerations (centre, bogie 1, bogie 2), m/s².
    pub carbody: Vec<[Vec<f64>; 3]>,
    /// Per coach: wheel loads of wheelsets 1 … 4, N.
    pub wheel_load: Vec<[Vec<f64>; 4]>,
    /// Per coach: 1 where wheelset j's load is below 0, else 0.
    pub contact_lost: Vec<[Vec<f64>; 4]>,
}

impl SampledPassage {
    /// The columns of a train passage; contact is lost where a wheel load is below 0.
    pub fn of_train(t: &TrainPassage) -> Self {
        let nc = t.carbody.first().map_or(0, |c| c.len());
        let load = |l: usize| t.wheel_load.iter().map(|r| r[l]).collect::<Vec<f64>>();
        let wheel_load: Vec<[Vec<f64>; 4]> = (0..nc)
            .map(|c| [0, 1, 2, 3].map(|j| load(4 * c + j)))
            .collect();
        let contact_lost = wheel_load
            .iter()
            .map(|w| {
                let lost = |y: &Vec<f64>| y.iter().map(|&q| f64::from(u8::from(q < 0.0))).collect();
                [lost(&w[0]), lost(&w[1]), lost(&w[2]), lost(&w[3])]
            })
            .collect();
        SampledPassage {
            time: t.time.clone(),
            z_midspan: t.z_midspan.clone(),
            acc_midspan: t.acc_midspan.clone(),
            acc_midspan_en: t.acc_midspan_en.clone(),
            theta: [0, 1].map(|i| t.theta.iter().map(|th| th[i]).collect()),
            rail_z: (0..4 * nc)
                .map(|l| t.rail_z.iter().map(|r| r[l]).collect())
                .collect(),
            carbody: (0..nc)
                .map(|c| [0, 1, 2].map(|p| t.carbody.iter().map(|a| a[c][p]).collect()))
                .collect(),
            wheel_load,
            contact_lost,
        }
    }

    /// The columns lent as signals.
    pub fn signals(&self) -> PassageSignals<'_> {
        PassageSignals {
            time: &self.time,
            z_midspan: &self.z_midspan,
            acc_midspan: &self.acc_midspan,
            acc_midspan_en: &self.acc_midspan_en,
            theta: [&self.theta[0], &self.theta[1]],
            rail_z: self.rail_z.iter().map(|r| r.as_slice()).collect(),
            coaches: (0..self.carbody.len())
                .map(|c| CoachSignals {
                    carbody: [
                        &self.carbody[c][0],
                        &self.carbody[c][1],
                        &self.carbody[c][2],
                    ],
                    wheel_load: four(&self.wheel_load[c]),
                    contact_lost: four(&self.contact_lost[c]),
                })
                .collect(),
        }
    }
}

/// The four columns lent as slices.
fn four(v: &[Vec<f64>; 4]) -> [&[f64]; 4] {
    [&v[0], &v[1], &v[2], &v[3]]
}

/// The CSV columns of a passage (time not included), in the order and with the names
/// `railvib cosim --csv` writes: z_midspan, acc_midspan, acc_midspan_en, theta_left,
/// theta_right; each coach's acc_centre, acc_bogie1, acc_bogie2 (prefixed `vehicleC_` in a
/// train); rail_z_l; wheel_load_l; contact_lost_l (l = 4(c − 1) + j).
pub fn csv_columns<'a>(s: &PassageSignals<'a>) -> Vec<(String, &'a [f64])> {
    let n = s.coaches.len();
    let mut v: Vec<(String, &'a [f64])> = vec![
        ("z_midspan".into(), s.z_midspan),
        ("acc_midspan".into(), s.acc_midspan),
        ("acc_midspan_en".into(), s.acc_midspan_en),
        ("theta_left".into(), s.theta[0]),
        ("theta_right".into(), s.theta[1]),
    ];
    for (c, coach) in s.coaches.iter().enumerate() {
        for (a, y) in ["acc_centre", "acc_bogie1", "acc_bogie2"]
            .iter()
            .zip(coach.carbody)
        {
            let name = if n == 1 {
                a.to_string()
            } else {
                format!("{}_{a}", vehicle_name(c + 1, n))
            };
            v.push((name, y));
        }
    }
    for (l, y) in s.rail_z.iter().enumerate() {
        v.push((format!("rail_z_{}", l + 1), y));
    }
    for (c, coach) in s.coaches.iter().enumerate() {
        for (j, y) in coach.wheel_load.iter().enumerate() {
            v.push((format!("wheel_load_{}", 4 * c + j + 1), y));
        }
    }
    for (c, coach) in s.coaches.iter().enumerate() {
        for (j, y) in coach.contact_lost.iter().enumerate() {
            v.push((format!("contact_lost_{}", 4 * c + j + 1), y));
        }
    }
    v
}

/// The signals of a passage of `coaches` coaches a master recorded under the names of
/// [`crate::bridge::system::recorded_outputs`] (`bridge.z_midspan`, `vehicleC.acc_centre`,
/// `bridge.rail_z[l]`, …) at the times `time`: `column(name)` is the recorded column of
/// `name`, if any.
///
/// Errors: [`PassageError::NotRecorded`] naming the first column missing.
pub fn recorded_signals<'a>(
    time: &'a [f64],
    coaches: usize,
    column: impl Fn(&str) -> Option<&'a [f64]>,
) -> Result<PassageSignals<'a>, PassageError> {
    let c = |name: &str| column(name).ok_or_else(|| PassageError::NotRecorded(name.into()));
    let coach = |k: usize| -> Result<CoachSignals<'a>, PassageError> {
        let f = |a: &str| c(&format!("{}.{a}", vehicle_name(k, coaches)));
        let four = |a: &str| -> Result<[&'a [f64]; 4], PassageError> {
            Ok([
                f(&format!("{a}[1]"))?,
                f(&format!("{a}[2]"))?,
                f(&format!("{a}[3]"))?,
                f(&format!("{a}[4]"))?,
            ])
        };
        Ok(CoachSignals {
            carbody: [f("acc_centre")?, f("acc_bogie1")?, f("acc_bogie2")?],
            wheel_load: four("wheel_load")?,
            contact_lost: four("contact_lost")?,
        })
    };
    let b = |a: &str| c(&format!("{BRIDGE}.{a}"));
    Ok(PassageSignals {
        time,
        z_midspan: b("z_midspan")?,
        acc_midspan: b("acc_midspan")?,
        acc_midspan_en: b("acc_midspan_en")?,
        theta: [b("theta_left")?, b("theta_right")?],
        rail_z: (1..=4 * coaches)
            .map(|l| b(&format!("rail_z[{l}]")))
            .collect::<Result<_, _>>()?,
        coaches: (1..=coaches).map(coach).collect::<Result<_, _>>()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_two_coach_train_as_columns() {
        let k = 3;
        let t = TrainPassage {
            time: vec![0.0, 0.1, 0.2],
            z_midspan: vec![0.0, -1e-3, -2e-3],
            acc_midspan: vec![0.0; k],
            acc_midspan_en: vec![0.0; k],
            theta: vec![[-1e-4, 1e-4]; k],
            carbody: vec![vec![[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]; k],
            rail_z: vec![(0..8).map(|l| -(l as f64)).collect(); k],
            wheel_load: vec![vec![1.0, 2.0, 3.0, -4.0, 5.0, 6.0, 7.0, 8.0]; k],
        };
        let s = SampledPassage::of_train(&t);
        let sig = s.signals();
        assert_eq!(sig.coaches.len(), 2);
        assert_eq!(sig.coaches[1].carbody[1][2], 0.5);
        assert_eq!(sig.coaches[0].contact_lost[3], &[1.0, 1.0, 1.0]);
        assert_eq!(sig.coaches[1].wheel_load[0][0], 5.0);
        assert_eq!(sig.theta[1][0], 1e-4);
        let cols = csv_columns(&sig);
        // 5 bridge + 2·3 carbody + 8 rail + 8 loads + 8 flags.
        assert_eq!(cols.len(), 35);
        assert_eq!(cols[5].0, "vehicle1_acc_centre");
        assert_eq!(cols[11].0, "rail_z_1");
        assert_eq!(cols[11 + 8 + 4].0, "wheel_load_5");
        assert_eq!(cols[11 + 8 + 4].1, &[5.0; 3]);
        assert_eq!(cols[34].0, "contact_lost_8");
        let f = crate::passage::PassageFigures::of_signals(&sig, 1.0);
        assert!(f.contact_lost && f.min_load == -4.0 && f.max_load == 8.0);
        assert_eq!((f.coach.min_load, f.coach.max_load), (1, 2));
    }

    #[test]
    fn recorded_columns_as_signals() {
        use crate::bridge::system::recorded_outputs;
        let names = recorded_outputs(2);
        let cols: Vec<Vec<f64>> = (0..names.len()).map(|i| vec![i as f64; 2]).collect();
        let time = [0.0, 0.1];
        let at = |n: &str| {
            names
                .iter()
                .position(|x| x == n)
                .map(|i| cols[i].as_slice())
        };
        let s = recorded_signals(&time, 2, at).unwrap();
        let idx = |n: &str| names.iter().position(|x| x == n).unwrap() as f64;
        assert_eq!(s.z_midspan[0], idx("bridge.z_midspan"));
        assert_eq!(s.theta[1][1], idx("bridge.theta_right"));
        assert_eq!(s.rail_z.len(), 8);
        assert_eq!(s.rail_z[7][0], idx("bridge.rail_z[8]"));
        assert_eq!(s.coaches[1].carbody[2][0], idx("vehicle2.acc_bogie2"));
        assert_eq!(s.coaches[0].wheel_load[3][0], idx("vehicle1.wheel_load[4]"));
        assert_eq!(
            s.coaches[1].contact_lost[0][0],
            idx("vehicle2.contact_lost[1]")
        );
        // One coach is `vehicle`, not `vehicle1`; a missing column is named.
        let e = recorded_signals(&time, 1, at).unwrap_err();
        assert_eq!(
            e.to_string(),
            "internal: vehicle.acc_centre was not recorded"
        );
    }
}
